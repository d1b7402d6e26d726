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
import time
from collections import defaultdict
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from planner.generate import generate_scene
from planner.perturb import parse_ops
from sim.agents import REGISTRY
from sim.constants import DECLARED, Outcome
from sim.experiments.engines import run_all
from sim.experiments.grid import (
    AGENT_ORDER,
    ARCHITECTURES,
    COMPLICATION_SEEDS,
    RANGE_SEEDS,
    Grid,
    knowledge_levels,
    seeds_said,
)
from sim.experiments.rows import FIELDS, Job, episode, job, row_of
from sim.experiments.stats import wilson
from sim.output.files import OutputSet, output_path, prepare_dir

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
    return REGISTRY[agent].uses_map


def grid_jobs(grid: Grid) -> tuple[list[Job], dict[int, list[tuple[str, float]]]]:
    """The grid's distinct jobs (keyed by what they share) and, per job, the (map error, range) cells it
    stands for."""
    distinct: dict[tuple, int] = {}
    jobs: list[Job] = []
    cells: dict[int, list[tuple[str, float]]] = defaultdict(list)
    knowledge = [e for e in grid.knowledge if e not in grid.errors]
    for family in grid.families:
        for i in range(grid.episodes):
            scene_seed = grid.seed + i
            scene = generate_scene(family, grid.seed, i)
            first = i < COMPLICATION_SEEDS and family != "enclosed"  # enclosed: scored on correctness only
            extra = [c for c in grid.complications if c not in grid.errors] if first else []
            for error in (*grid.errors, *knowledge, *extra):
                ops = parse_ops(error) if error else ()
                # a blocker or a moving disc changes the world, noise every agent's episode: not shared
                world_changes = any(o.name in ("blocker", "dynamic") or o.is_noise for o in ops)
                for agent in AGENT_ORDER:
                    ranges = (4.0,) + (grid.ranges if error == "" and i < RANGE_SEEDS else ())
                    for lidar in ranges:
                        shared = _uses_map(agent) or world_changes
                        key = (family, i, agent, lidar, error if shared else "")
                        if key not in distinct:
                            j = job(
                                agent, scene, family, scene_seed, grid.backend, perturb=ops if shared else ()
                            )
                            if lidar != 4.0:
                                j = replace(j, config=replace(j.config, lidar_range=lidar))
                            distinct[key] = len(jobs)
                            jobs.append(j)
                        cells[distinct[key]].append((error, lidar))
    return jobs, cells


def _run(j: Job) -> tuple[dict, dict]:
    r = episode(j)
    act = r.timing["act_ms"]
    timing = {
        "agent": j.config.agent,
        "first_motion_ms": r.timing["first_motion_ms"],
        "reset_ms": r.timing["reset_ms"],
        "act_p50": float(np.percentile(act, 50)) if act else None,
        "act_p99": float(np.percentile(act, 99)) if act else None,
        "acts": act,
    }
    return row_of(j, r), timing


@dataclass(frozen=True)
class Criteria:
    """What one grid gave: ``criteria.md``'s table, the rows of ``episodes.csv`` (one per grid cell) and the
    distinct episodes run."""

    table: str
    rows: tuple[dict, ...]
    episodes: int
    """Distinct episodes run [-]."""
    wall_s: float
    timing: str = field(repr=False)
    """``timing.md``'s text (wall clock: machine-dependent)."""


def architectures(grid: Grid, out: Path, workers: int = 2) -> Criteria:
    """Run the grid on the crash-safe pool of ``workers`` processes and write ``episodes.csv``,
    ``criteria.md``, ``timing.md`` and (with two knowledge levels or more) ``knowledge.png`` into ``out``,
    all or none."""
    out = prepare_dir(out)
    wall0 = time.perf_counter()
    jobs, cells = grid_jobs(grid)
    results: list[tuple[dict, dict]] = run_all(_run, jobs, workers)
    rows = []
    for k, (row, _) in enumerate(results):
        for error, lidar in cells[k]:
            rows.append(row | {"map_error": error, "lidar_range": lidar})
    rows.sort(
        key=lambda r: (
            grid.families.index(r["family"]),
            r["seed"],
            _order(grid, r["map_error"]),
            r["lidar_range"],
            AGENT_ORDER.index(r["agent"]),
        )
    )
    wall = time.perf_counter() - wall0
    text = io.StringIO(newline="")
    w = csv.DictWriter(text, fieldnames=FIELDS_ALL)
    w.writeheader()
    w.writerows(rows)
    table = criteria(rows, grid)
    timing = timing_table([t for _, t in results], wall, len(jobs), workers, grid.backend)
    chart = output_path(out, "knowledge", ".png")
    with OutputSet(out) as files:
        files.temp(output_path(out, "episodes", ".csv")).write_text(text.getvalue())
        if len(knowledge_levels(grid)) >= 2:
            knowledge_chart(rows, grid, files.temp(chart))
        files.temp(output_path(out, "timing", ".md")).write_text(timing)
        files.temp(output_path(out, "criteria", ".md")).write_text(table)
        files.commit(replaces=[chart])  # a grid without a knowledge curve leaves no old chart behind
    return Criteria(table=table, rows=tuple(rows), episodes=len(jobs), wall_s=wall, timing=timing)


def _order(grid: Grid, e: str) -> int:
    known = [*grid.errors, *grid.knowledge, *grid.complications]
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


def _scope(grid: Grid) -> str:
    """What the rows without a map error in their label pool."""
    if len(grid.errors) == 1:
        return f"map `{grid.errors[0]}`" if grid.errors[0] else "exact map"
    return f"pooled over the {len(grid.errors)} map errors"


def _header(grid: Grid) -> list[str]:
    """The sentences above the table, each said of this grid."""
    errors = ", ".join(f"`{e}`" if e else "exact" for e in grid.errors)
    seeds = f"{grid.episodes} seed{'s' if grid.episodes > 1 else ''} from {grid.seed}"
    fams = ", ".join(f"`{f}`" for f in grid.families)
    said = [
        f"`{grid.command()}`: {len(AGENT_ORDER)} agents on the same seeded scenes ({fams}; {seeds} each), "
        f"paired, on the {grid.backend} backend, under the map error{'s' if len(grid.errors) > 1 else ''} "
        f"{errors}."
    ]
    open_families = [f for f in grid.families if f != "enclosed"]
    if "enclosed" in grid.families:
        said.append("`enclosed` is scored only under correctness (its goals are unreachable).")
    if grid.complications and open_families:
        listed = ", ".join(f"`{c}`" for c in grid.complications)
        said.append(
            f"The complications {listed} run with the exact map on {seeds_said(grid.complication_seeds)} of "
            "each family" + (" but `enclosed`." if "enclosed" in grid.families else ".")
        )
    if grid.ranges:
        listed = ", ".join(f"{r:g} m" for r in grid.ranges)
        said.append(
            f"Lidar ranges {listed} (besides 4 m) run with the exact map on {seeds_said(grid.range_seeds)}."
        )
    levels = knowledge_levels(grid)
    if len(levels) >= 2:
        extra = [e for e in grid.knowledge if e not in grid.errors]
        more = f" (`{'`, `'.join(extra)}` run for it only)" if extra else ""
        said.append(f"`knowledge.png` plots success against {len(levels)} levels of map knowledge{more}.")
    said.append(f"Rows that name no map error: {_scope(grid)}.")
    return said


def criteria(rows: list[dict], grid: Grid) -> str:
    errors = grid.errors
    grid_rows = [r for r in rows if r["lidar_range"] == 4.0 and r["map_error"] in errors]
    open_rows = [r for r in grid_rows if r["family"] != "enclosed"]
    by = defaultdict(list)
    for r in open_rows:
        by[r["agent"]].append(r)
    header = ["criterion"] + [f"{arch}: {a}" for arch, agents in ARCHITECTURES for a in agents]
    lines = [
        "# Criteria For Selection, measured",
        "",
        " ".join(_header(grid)),
        "",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
    ]
    scope = _scope(grid)

    def row(label, fn):
        lines.append("| " + label + " | " + " | ".join(fn(a) for a in AGENT_ORDER) + " |")

    def success(a):
        rs = by[a]
        return _pct(sum(r["outcome"] == Outcome.SUCCESS for r in rs), len(rs))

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

    open_families = [f for f in grid.families if f != "enclosed"]
    lines.append("| **task and environment** |" + " |" * len(AGENT_ORDER))
    if open_families:
        if len(errors) > 1:
            row(f"success ({scope})", success)
        row(f"SPL, median path/L* ({scope})", spl)
        row(f"contact onsets per 100 episodes ({scope})", contacts)
        row(f"time within 0.1 m of an obstacle ({scope})", near)
        for e in errors:

            def cell(a, e=e):
                rs = [r for r in by[a] if r["map_error"] == e]
                return _pct(sum(r["outcome"] == Outcome.SUCCESS for r in rs), len(rs))

            row(f"success, map: {e or 'exact'}", cell)

    def first_seeds(a, e):
        return [
            r
            for r in rows
            if r["agent"] == a
            and r["map_error"] == e
            and r["lidar_range"] == 4.0
            and r["family"] != "enclosed"
            and int(r["seed"]) - grid.seed < COMPLICATION_SEEDS
        ]

    def complication(e, clean=False):
        def cell(a):
            rs = first_seeds(a, e)
            ok = [r["outcome"] == Outcome.SUCCESS and (not clean or int(r["contacts"]) == 0) for r in rs]
            return _pct(sum(ok), len(rs))

        return cell

    first = seeds_said(grid.complication_seeds)
    complications = grid.complications if open_families else ()
    if complications and "" in errors:
        row(f"success, exact map ({first})", complication(""))
    for e in complications:
        if e.startswith("dynamic") or e.startswith("actuation"):
            row(f"success, exact map + `{e}` ({first})", complication(e))
        if e.startswith("dynamic"):
            row(f"success with 0 contacts, `{e}` ({first})", complication(e, clean=True))

    def first_motion(a):
        v = [_num(r, "first_motion") for r in by[a] if _num(r, "first_motion") is not None]
        return f"{statistics.median(v):.1f} s" if v else "-"

    def replans(a):
        v = [_num(r, "replans") for r in by[a] if _num(r, "replans") is not None]
        return f"{statistics.mean(v):.2f}" if v else "none"

    lines.append("| **run-time constraints** |" + " |" * len(AGENT_ORDER))
    if open_families:
        row(f"time to first motion (simulated, median; {scope})", first_motion)
        row(f"replans per episode (mean; {scope})", replans)
    row("ms to first motion, ms per act() p50 / p99", lambda a: "in timing.md (wall clock)")

    enclosed = [r for r in grid_rows if r["family"] == "enclosed" and r["map_error"] == ""]

    def correct(a):
        rs = [r for r in enclosed if r["agent"] == a]
        return _pct(sum(r["outcome"] in DECLARED for r in rs), len(rs))

    def false_under(e):
        def cell(a):
            rs = [
                r
                for r in by[a]
                if (e is None or r["map_error"] == e) and r["optimal_length"] not in (None, "")
            ]
            return _pct(sum(r["outcome"] in DECLARED for r in rs), len(rs))

        return cell

    def bounds(a):
        rs = [r for r in by[a] if r.get(f"{a}_bound_held") not in (None, "")]
        if not rs:
            return "-"
        bad = sum(str(r[f"{a}_bound_held"]) == "False" for r in rs)
        return f"{bad} of {len(rs)}"

    lines.append("| **correctness and completeness** |" + " |" * len(AGENT_ORDER))
    if "enclosed" in grid.families and "" in errors:
        row("correct no_path / declared_unreachable on `enclosed` (exact map)", correct)
    if open_families:
        if "phantom:1" in errors and len(errors) > 1:
            row("false no_path / unreachable under `phantom:1`", false_under("phantom:1"))
        row(f"false no_path / unreachable ({scope})", false_under(None))
        row(f"Bug bound violations (successful Bug1/Bug2 episodes; {scope})", bounds)

    lines.append("| **hardware** |" + " |" * len(AGENT_ORDER))
    row("needs", lambda a: NEEDS.get(a, "-"))
    if open_families and "" in errors and grid.ranges:
        for rng in (*grid.ranges, 4.0):

            def at(a, rng=rng):
                rs = [
                    r
                    for r in rows
                    if r["agent"] == a
                    and r["lidar_range"] == rng
                    and r["map_error"] == ""
                    and r["family"] != "enclosed"
                    and int(r["seed"]) - grid.seed < RANGE_SEEDS
                ]
                return _pct(sum(r["outcome"] == Outcome.SUCCESS for r in rs), len(rs))

            row(f"success, exact map, lidar {rng:g} m ({seeds_said(grid.range_seeds)})", at)
    for e in complications:
        if e.startswith("odom") or e.startswith("lidar_noise"):
            row(f"success, exact map + `{e}` ({first})", complication(e))
    counts = defaultdict(lambda: defaultdict(int))
    for r in open_rows:
        counts[r["agent"]][r["outcome"]] += 1
    if open_rows:
        excluded = ", `enclosed` excluded" if "enclosed" in grid.families else ""
        lines += ["", f"Outcomes ({scope}{excluded}):", ""]
        for a in AGENT_ORDER:
            lines.append(f"- {a}: " + ", ".join(f"{o} {n}" for o, n in sorted(counts[a].items())))
    return "\n".join(lines) + "\n"


def timing_table(timings: list[dict], wall: float, episodes: int, workers: int, backend: str) -> str:
    by = defaultdict(list)
    for t in timings:
        by[t["agent"]].append(t)
    lines = [
        "# Run-time figures (wall clock: machine-dependent)",
        "",
        f"{episodes} episodes in {wall / 60:.1f} min on {workers} workers ({backend}).",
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


MARKERS = ("o", "s", "^", "D")
"""One marker per agent within an architecture's panel."""


def knowledge_chart(rows: list[dict], grid: Grid, path: Path) -> None:
    """Success and contact onsets against the fraction of the map known: one panel per architecture (its
    agents side by side, offset a little along x so that equal values do not hide each other), success
    above, contacts below (their axis starts at 0)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    levels = knowledge_levels(grid)
    fig, axes = plt.subplots(2, len(ARCHITECTURES), figsize=(13, 6), sharex=True, sharey="row")
    top = 1.0
    for col, (arch, agents) in enumerate(ARCHITECTURES):
        ax_s, ax_c = axes[0, col], axes[1, col]
        for k, a in enumerate(agents):
            xs, succ, cont, ns = [], [], [], []
            for error, known in levels:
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
                xs.append(100 * known + 3.0 * (k - (len(agents) - 1) / 2))
                succ.append(100 * np.mean([r["outcome"] == Outcome.SUCCESS for r in rs]))
                cont.append(100 * np.mean([int(r["contacts"]) for r in rs]))
                ns.append(len(rs))
            if xs:
                style = {
                    "marker": MARKERS[k % len(MARKERS)],
                    "ms": 6,
                    "mfc": "none",
                    "mew": 1.4,
                    "lw": 1.0,
                    "label": a,
                    "clip_on": False,  # a marker on an axis' limit (0 contacts, 100 % success) shows whole
                }
                ax_s.plot(xs, succ, **style)
                ax_c.plot(xs, cont, **style)
                top = max(top, *cont)
        ax_s.set_title(arch)
        ax_s.legend(fontsize=8, loc="lower right")
        ax_c.set_xlabel("obstacles in the map [%]")
        ax_s.set_xticks([100 * known for _, known in levels])
    axes[0, 0].set_ylabel("success [%]")
    axes[0, 0].set_ylim(-3, 103)
    axes[1, 0].set_ylabel("contact onsets per 100 episodes")
    axes[1, 0].set_ylim(0, 1.1 * top)
    n = grid.episodes * len([f for f in grid.families if f != "enclosed"])
    fig.suptitle(f"Success and contacts against map knowledge ({n} scenes per point)", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110, format="png", metadata={"Software": None})
    plt.close(fig)
