"""``qfree architectures``: the second lecture's "Criteria For Selection" table, filled with measurements.

MIT 6.141 "Control Architectures" names four architectures and leaves its selection table empty. Here each
is represented by agents (deliberative: ``planned``; reactive: ``bug0``, ``vfh``; behavior-based: ``bug1``,
``bug2``, ``tangentbug``, ``subsumption``; hybrid: ``hybrid``), run paired over a grid of scene families x
map errors (seeded perturbations of the map, :mod:`planner.perturb`) and, on the first
``COMPLICATION_SEEDS`` seeds of each family with the exact map, the complications beyond the map (moving
discs, noisy lidar, odometry drift, wheel-gain error), and the four criteria are measured:

- task and environment: success % [95 % Wilson], SPL and median path/L*, contact onsets per 100 episodes,
  % of time within 0.1 m of an obstacle;
- run-time constraints: simulated time to first motion, replans per episode (deterministic, in
  ``criteria.md``); wall-clock ms to first motion and p50/p99 ms per ``act()`` (in ``timing.md``: machine-
  dependent, so kept out of the deterministic files);
- correctness and completeness: correct ``no_path``/``declared_unreachable`` on ``enclosed``, false ones
  where the world has a path (under phantoms, and in all), Bug bound violations;
- hardware: what each needs, success with a lidar of 1, 2 and 4 m range, and success against odometry
  drift and lidar noise.

A reactive agent ignores the map, so its episode on a world is run once and shared by every map error that
leaves that world unchanged (all but ``blocker``, which adds obstacles to the world). ``episodes.csv``,
``criteria.md`` and ``knowledge.png`` are the same, byte for byte, for the same arguments.
"""

from __future__ import annotations

import csv
import io
import statistics
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

from sim.compare import FIELDS, Job, episode, job, row_of, run_all, wilson

ARCHITECTURES = (
    ("deliberative", ("planned",)),
    ("reactive", ("bug0", "vfh")),
    ("behavior-based", ("bug1", "bug2", "tangentbug", "subsumption")),
    ("hybrid", ("hybrid",)),
)
"""The lecture's architectures and the agents that stand for them."""
AGENT_ORDER = tuple(a for _, agents in ARCHITECTURES for a in agents)
DEFAULT_FAMILIES = ("convex-sparse", "concave-traps", "rooms-corridors", "mazes", "u-trap", "enclosed")
DEFAULT_ERRORS = ("", "unmapped:0.25", "unmapped:0.5", "blocker:1", "phantom:1", "no_map")
"""Map errors of the grid (``""``: the map is the world)."""
KNOWLEDGE = (
    ("no_map", 0.0),
    ("unmapped:0.75", 0.25),
    ("unmapped:0.5", 0.5),
    ("unmapped:0.25", 0.75),
    ("", 1.0),
)
"""Map errors by the fraction of the world's obstacles the map knows, for ``knowledge.png``."""
COMPLICATIONS = ("dynamic:3,0.3", "lidar_noise:0.02,0.05", "odom:0.05", "actuation:0.1")
"""Complications beyond the map, each run with the exact map (none of them shares an episode)."""
COMPLICATION_SEEDS = 5
"""Seeds per family of the complication runs (every agent's episode is its own: 5 keeps the default grid
within an hour on two workers) [-]."""
RANGES = (1.0, 2.0)
"""Lidar ranges of the hardware row besides the default 4 m [m]."""
RANGE_SEEDS = 5
"""Seeds per family of the hardware row's short-range runs [-]."""
NEEDS = {
    "planned": "a map, localisation (pose), lidar (arc check)",
    "bug0": "goal bearing, odometry, lidar",
    "bug1": "goal bearing, odometry, lidar",
    "bug2": "goal bearing, odometry, lidar",
    "tangentbug": "goal bearing, odometry, lidar (range matters)",
    "vfh": "goal bearing, odometry, lidar",
    "subsumption": "goal bearing, odometry, lidar",
    "hybrid": "a map (may be wrong or empty), localisation, lidar",
}
FIELDS_ALL = [*FIELDS[:5], "lidar_range", *FIELDS[5:]]


def _uses_map(agent: str) -> bool:
    from sim.agents import REGISTRY

    return REGISTRY[agent].uses_map


def grid_jobs(
    families, errors, episodes: int, seed: int, backend: str, complications=COMPLICATIONS
) -> tuple[list[Job], dict[int, list[tuple[str, float]]]]:
    """The grid's distinct jobs (keyed by what they share) and, per job, the (map error, range) cells it
    stands for; the complications run on the first :data:`COMPLICATION_SEEDS` seeds."""
    from planner.generate import generate_scene
    from planner.perturb import parse_ops

    distinct: dict[tuple, int] = {}
    jobs: list[Job] = []
    cells: dict[int, list[tuple[str, float]]] = defaultdict(list)
    knowledge = [e for e, _ in KNOWLEDGE if e not in errors]
    for family in families:
        for i in range(episodes):
            scene_seed = seed + i
            scene = generate_scene(family, seed, i)
            first = i < COMPLICATION_SEEDS and family != "enclosed"  # enclosed: scored on correctness only
            extra = [c for c in complications if c not in errors] if first else []
            for error in (*errors, *knowledge, *extra):
                ops = parse_ops(error) if error else ()
                # a blocker or a moving disc changes the world, noise every agent's episode: not shared
                world_changes = any(o.name in ("blocker", "dynamic") or o.is_noise for o in ops)
                for agent in AGENT_ORDER:
                    ranges = (4.0,) + (RANGES if error == "" and i < RANGE_SEEDS else ())
                    for lidar in ranges:
                        shared = _uses_map(agent) or world_changes
                        key = (family, i, agent, lidar, error if shared else "")
                        if key not in distinct:
                            j = job(agent, scene, family, scene_seed, backend, perturb=ops if shared else ())
                            if lidar != 4.0:
                                from dataclasses import replace

                                j = replace(j, spec=replace(j.spec, lidar_range=lidar))
                            distinct[key] = len(jobs)
                            jobs.append(j)
                        cells[distinct[key]].append((error, lidar))
    return jobs, cells


def _run(j: Job) -> tuple[dict, dict]:
    r = episode(j)
    act = r.timing["act_ms"]
    timing = {
        "agent": j.spec.agent,
        "first_motion_ms": r.timing["first_motion_ms"],
        "reset_ms": r.timing["reset_ms"],
        "act_p50": float(np.percentile(act, 50)) if act else None,
        "act_p99": float(np.percentile(act, 99)) if act else None,
        "acts": act,
    }
    return row_of(j, r), timing


def architectures_command(args) -> int:
    from planner.errors import UsageError
    from planner.generate import FAMILIES
    from planner.perturb import parse_ops
    from sim.outputs import OutputSet, output_path, prepare_dir

    families = [f for f in args.families.split(",") if f]
    for f in families:
        if f not in FAMILIES:
            raise UsageError(
                f"qfree architectures: --families: unknown family {f!r} (choose from {', '.join(FAMILIES)})"
            )
    errors = [e.strip() for e in args.errors.split(";")]
    errors = ["" if e in ("", "none") else e for e in errors]
    for e in errors:
        if e:
            parse_ops(e, "--errors")
    if "" not in errors:
        errors.insert(0, "")
    out = prepare_dir(args.out)
    wall0 = time.perf_counter()
    complications = _complications(args)
    jobs, cells = grid_jobs(families, errors, args.episodes, args.seed, args.backend, complications)
    results: list[tuple[dict, dict]] = run_all(_run, jobs, args.workers)
    rows = []
    for k, (row, _) in enumerate(results):
        for error, lidar in cells[k]:
            rows.append(row | {"map_error": error, "lidar_range": lidar})
    rows.sort(
        key=lambda r: (
            families.index(r["family"]),
            r["seed"],
            _order(errors, r["map_error"]),
            r["lidar_range"],
            AGENT_ORDER.index(r["agent"]),
        )
    )
    wall = time.perf_counter() - wall0
    text = io.StringIO(newline="")
    w = csv.DictWriter(text, fieldnames=FIELDS_ALL)
    w.writeheader()
    w.writerows(rows)
    table = criteria(rows, errors, args, complications)
    with OutputSet(out) as files:
        files.temp(output_path(out, "episodes", ".csv")).write_text(text.getvalue())
        knowledge_chart(rows, files.temp(output_path(out, "knowledge", ".png")))
        files.temp(output_path(out, "timing", ".md")).write_text(
            timing_table([t for _, t in results], wall, len(jobs), args)
        )
        files.temp(output_path(out, "criteria", ".md")).write_text(table)
        files.commit()
    print(table)
    print(
        f"{len(jobs)} episodes ({len(rows)} grid cells) in {wall / 60:.1f} min on {args.workers} workers",
        file=sys.stderr,
    )
    return 0


def _complications(args) -> tuple[str, ...]:
    from planner.perturb import parse_ops

    text = getattr(args, "complications", ";".join(COMPLICATIONS))
    out = tuple(c.strip() for c in text.split(";") if c.strip() and c.strip() != "none")
    for c in out:
        parse_ops(c, "--complications")
    return out


def _order(errors, e: str) -> int:
    known = [*errors, *(k for k, _ in KNOWLEDGE if k not in errors), *COMPLICATIONS]
    return known.index(e) if e in known else len(known)


# --------------------------------------------------------------------------------------------------
# the table


def _pct(k: int, n: int) -> str:
    if n == 0:
        return "-"
    lo, hi = wilson(k, n)
    return f"{100 * k / n:.0f} % [{100 * lo:.0f}, {100 * hi:.0f}]"


def _f(x, fmt=".2f") -> str:
    return "-" if x is None else format(x, fmt)


def _num(r, key):
    v = r.get(key)
    return None if v in (None, "") else float(v)


def criteria(rows: list[dict], errors: list[str], args, complications=()) -> str:
    grid = [r for r in rows if r["lidar_range"] == 4.0 and r["map_error"] in errors]
    open_rows = [r for r in grid if r["family"] != "enclosed"]
    by = defaultdict(list)
    for r in open_rows:
        by[r["agent"]].append(r)
    header = ["criterion"] + [f"{arch}: {a}" for arch, agents in ARCHITECTURES for a in agents]
    lines = [
        "# Criteria For Selection, measured",
        "",
        f'`qfree architectures --out DIR --families {args.families} --errors "{args.errors}" --episodes '
        f'{args.episodes} --seed {args.seed} --backend {args.backend} --complications "'
        f'{";".join(complications) or "none"}"`: every agent on the same seeded scenes and map errors; '
        "`enclosed` is scored only under correctness (its goals are unreachable); the complications run with "
        f"the exact map on the first {COMPLICATION_SEEDS} seeds of each family.",
        "",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
    ]

    def row(label, fn):
        lines.append("| " + label + " | " + " | ".join(fn(a) for a in AGENT_ORDER) + " |")

    def success(a):
        rs = by[a]
        return _pct(sum(r["outcome"] == "success" for r in rs), len(rs))

    def spl(a):
        rs = by[a]
        ratios = [_num(r, "path_ratio") for r in rs if _num(r, "path_ratio") is not None]
        med = statistics.median(ratios) if ratios else None
        return f"SPL {statistics.mean(float(r['spl']) for r in rs):.2f}, path/L* {_f(med)}" if rs else "-"

    def contacts(a):
        rs = by[a]
        return f"{100 * sum(int(r['contacts']) for r in rs) / max(len(rs), 1):.1f}" if rs else "-"

    def near(a):
        rs = by[a]
        t = sum(float(r["sim_time"]) for r in rs)
        return f"{100 * sum(float(r['near_time']) for r in rs) / t:.1f} %" if t else "-"

    lines.append("| **task and environment** |" + " |" * len(AGENT_ORDER))
    row("success (all map errors)", success)
    row("SPL, median path/L*", spl)
    row("contact onsets per 100 episodes", contacts)
    row("time within 0.1 m of an obstacle", near)
    for e in errors:

        def cell(a, e=e):
            rs = [r for r in by[a] if r["map_error"] == e]
            return _pct(sum(r["outcome"] == "success" for r in rs), len(rs))

        row(f"success, map: {e or 'exact'}", cell)

    def first_seeds(a, e):
        return [
            r
            for r in rows
            if r["agent"] == a
            and r["map_error"] == e
            and r["lidar_range"] == 4.0
            and r["family"] != "enclosed"
            and int(r["seed"]) - args.seed < COMPLICATION_SEEDS
        ]

    def complication(e, clean=False):
        def cell(a):
            rs = first_seeds(a, e)
            ok = [r["outcome"] == "success" and (not clean or int(r["contacts"]) == 0) for r in rs]
            return _pct(sum(ok), len(rs))

        return cell

    if complications:
        row(f"success, exact map (first {COMPLICATION_SEEDS} seeds)", complication(""))
    for e in complications:
        if e.startswith("dynamic") or e.startswith("actuation"):
            row(f"success, exact map + `{e}` (first {COMPLICATION_SEEDS} seeds)", complication(e))
        if e.startswith("dynamic"):
            row(f"success with 0 contacts, `{e}`", complication(e, clean=True))

    def first_motion(a):
        v = [_num(r, "first_motion") for r in by[a] if _num(r, "first_motion") is not None]
        return f"{statistics.median(v):.1f} s" if v else "-"

    def replans(a):
        v = [_num(r, "replans") for r in by[a] if _num(r, "replans") is not None]
        return f"{statistics.mean(v):.2f}" if v else "none"

    lines.append("| **run-time constraints** |" + " |" * len(AGENT_ORDER))
    row("time to first motion (simulated, median)", first_motion)
    row("replans per episode (mean)", replans)
    row("ms to first motion, ms per act() p50 / p99", lambda a: "in timing.md (wall clock)")

    enclosed = [r for r in grid if r["family"] == "enclosed" and r["map_error"] == ""]
    declared = ("no_path", "declared_unreachable")

    def correct(a):
        rs = [r for r in enclosed if r["agent"] == a]
        return _pct(sum(r["outcome"] in declared for r in rs), len(rs))

    def false_under(e):
        def cell(a):
            rs = [
                r
                for r in by[a]
                if (e is None or r["map_error"] == e) and r["optimal_length"] not in (None, "")
            ]
            return _pct(sum(r["outcome"] in declared for r in rs), len(rs))

        return cell

    def bounds(a):
        rs = [r for r in by[a] if r.get(f"{a}_bound_held") not in (None, "")]
        if not rs:
            return "-"
        bad = sum(str(r[f"{a}_bound_held"]) == "False" for r in rs)
        return f"{bad} of {len(rs)}"

    lines.append("| **correctness and completeness** |" + " |" * len(AGENT_ORDER))
    row("correct no_path / declared_unreachable on `enclosed` (exact map)", correct)
    if "phantom:1" in errors:
        row("false no_path / unreachable under `phantom:1`", false_under("phantom:1"))
    row("false no_path / unreachable, all map errors", false_under(None))
    row("Bug bound violations (successful Bug1/Bug2 episodes)", bounds)

    lines.append("| **hardware** |" + " |" * len(AGENT_ORDER))
    row("needs", lambda a: NEEDS.get(a, "-"))
    for rng in (*RANGES, 4.0):

        def at(a, rng=rng):
            rs = [
                r
                for r in rows
                if r["agent"] == a
                and r["lidar_range"] == rng
                and r["map_error"] == ""
                and r["family"] != "enclosed"
                and int(r["seed"]) - args.seed < RANGE_SEEDS
            ]
            return _pct(sum(r["outcome"] == "success" for r in rs), len(rs))

        row(f"success, exact map, lidar {rng:g} m (first {RANGE_SEEDS} seeds)", at)
    for e in complications:
        if e.startswith("odom") or e.startswith("lidar_noise"):
            row(f"success, exact map + `{e}` (first {COMPLICATION_SEEDS} seeds)", complication(e))
    counts = defaultdict(lambda: defaultdict(int))
    for r in open_rows:
        counts[r["agent"]][r["outcome"]] += 1
    lines += ["", "Outcomes (all map errors, `enclosed` excluded):", ""]
    for a in AGENT_ORDER:
        lines.append(f"- {a}: " + ", ".join(f"{o} {n}" for o, n in sorted(counts[a].items())))
    return "\n".join(lines) + "\n"


def timing_table(timings: list[dict], wall: float, episodes: int, args) -> str:
    by = defaultdict(list)
    for t in timings:
        by[t["agent"]].append(t)
    lines = [
        "# Run-time figures (wall clock: machine-dependent)",
        "",
        f"{episodes} episodes in {wall / 60:.1f} min on {args.workers} workers ({args.backend}).",
        "",
        "| agent | ms to first motion (median) | ms per act() p50 | p99 | reset ms (median) |",
        "|---|---|---|---|---|",
    ]
    for a in AGENT_ORDER:
        ts = by[a]
        if not ts:
            continue
        first = [t["first_motion_ms"] for t in ts if t["first_motion_ms"] is not None]
        acts = [x for t in ts for x in t["acts"]]
        lines.append(
            f"| {a} | {_f(statistics.median(first) if first else None, '.1f')} | "
            f"{_f(float(np.percentile(acts, 50)) if acts else None, '.2f')} | "
            f"{_f(float(np.percentile(acts, 99)) if acts else None, '.2f')} | "
            f"{statistics.median(t['reset_ms'] for t in ts):.1f} |"
        )
    return "\n".join(lines) + "\n"


def knowledge_chart(rows: list[dict], path: Path) -> None:
    """Success and contact onsets against the fraction of the map known, one line per agent."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for a in AGENT_ORDER:
        xs, succ, cont = [], [], []
        for error, known in KNOWLEDGE:
            rs = [
                r
                for r in rows
                if r["agent"] == a
                and r["map_error"] == error
                and r["lidar_range"] == 4.0
                and r["family"] != "enclosed"
            ]
            if not rs:
                continue
            xs.append(100 * known)
            succ.append(100 * np.mean([r["outcome"] == "success" for r in rs]))
            cont.append(100 * np.mean([int(r["contacts"]) for r in rs]))
        if xs:
            axes[0].plot(xs, succ, marker="o", label=a)
            axes[1].plot(xs, cont, marker="o", label=a)
    axes[0].set_xlabel("obstacles in the map [%]")
    axes[0].set_ylabel("success [%]")
    axes[0].set_ylim(-3, 103)
    axes[1].set_xlabel("obstacles in the map [%]")
    axes[1].set_ylabel("contact onsets per 100 episodes")
    axes[0].legend(fontsize=8)
    axes[0].set_title("success against map knowledge")
    axes[1].set_title("contacts against map knowledge")
    fig.tight_layout()
    fig.savefig(path, dpi=110, format="png", metadata={"Software": None})
    plt.close(fig)
