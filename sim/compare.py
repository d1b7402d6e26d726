"""``qfree compare``: every agent on every scene (paired), episodes.csv, summary.md, charts, MP4s.

Outcomes: ``success``, ``timeout``, ``loop`` (Bug0 back at an earlier hit point), ``declared_unreachable``,
``no_path`` (the planned agent's planner found none), ``collision`` (stuck in contact for 5 s).

Bug bounds (Lumelsky & Stepanov 1987), for a robot that passes between two bodies only where its half-width
plus margin fits and follows boundaries at up to ``follow_distance``: the obstacles it meets are the connected
parts of the bodies grown by that half-width, nearest to its hit points; p_i bounds the walk around one (its
ring's length, plus 2 pi times the extra following distance for an outer ring) and n_i is the number of times
the M-line crosses its ring (:func:`met_rings`). Bug1: length <= D + 1.5 sum p_i; Bug2: length <= D + 0.5
sum n_i p_i.

Success rates carry a 95 % Wilson interval; SPL follows Anderson et al. 2018.
"""

from __future__ import annotations

import csv
import math
import statistics
import sys
import time
from collections import Counter, defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import LineString, Point, box

from planner.plan import DISC_CSPACE
from planner.scene import Scene, load_scene, printable
from sim.agents import AGENTS, AgentConfig
from sim.env import CONTROL_HZ
from sim.episode import EpisodeResult, EpisodeSpec, run_episode
from sim.progress import episodes_bar

FIELDS = [
    "family",
    "scene",
    "seed",
    "map_error",
    "agent",
    "outcome",
    "path_length",
    "optimal_length",
    "path_ratio",
    "spl",
    "contacts",
    "contact_steps",
    "overlap_pixels",
    "min_clearance",
    "checks_run",
    "near_time",
    "first_motion",
    "replans",
    "sim_time",
    "steps",
    "bug1_bound",
    "bug1_bound_held",
    "bug2_bound",
    "bug2_bound_held",
    "search_ratio",
    "error",
]
"""The CSV's columns. ``min_clearance`` is the exact geometric clearance of the footprint over the episode
[m], signed (negative: an overlap); ``overlap_pixels`` is empty when no video (camera) was recorded;
``search_ratio`` is the lost cow's W/|x| on a long-wall scene (:func:`wall_search`), else empty; ``error`` is
the one-line reason of an episode whose outcome is ``error`` (it raised, or its worker died, twice)."""

KEY_FIELDS = ("family", "scene", "seed", "agent", "map_error")
"""The columns that name an episode: one row each in a sweep, the key ``--resume`` skips by."""
INT_FIELDS = frozenset({"seed", "contacts", "contact_steps", "overlap_pixels", "replans", "steps"})
BOOL_FIELDS = frozenset({"bug1_bound_held", "bug2_bound_held"})
TEXT_FIELDS = frozenset({"family", "scene", "map_error", "agent", "outcome", "checks_run", "error"})


@dataclass(frozen=True, slots=True)
class Job:
    """One row of the comparison: an episode and the family it was drawn from."""

    spec: EpisodeSpec
    family: str
    map_error: str = ""
    """The perturbations that made the scene's map wrong (``""``: the map is the world)."""


def job(
    agent: str,
    scene: Scene,
    family: str,
    seed: int,
    backend: str = "pybullet",
    video: Path | None = None,
    max_steps: int | None = None,
    control_hz: int = CONTROL_HZ,
    agent_settings: tuple = (),
    perturb: tuple = (),
    lidar_range: float = 4.0,
    cspace: str = DISC_CSPACE,
) -> Job:
    """A :class:`Job` of one agent on one scene, its map perturbed by ``perturb`` (seeded by ``seed``)."""
    from planner.perturb import describe
    from planner.perturb import perturb as apply
    from sim.noise import Noise

    if perturb:
        scene = apply(scene, tuple(perturb), seed)
    spec = EpisodeSpec(
        world=scene,
        agent=agent,
        seed=seed,
        backend=backend,
        control_hz=control_hz,
        max_steps=max_steps,
        geometry=True,
        camera=video is not None and backend == "pybullet",
        video=video,
        size=(320, 240),
        agent_settings=tuple(agent_settings),
        lidar_range=lidar_range,
        noise=Noise.from_ops(perturb),
        cspace=cspace,
    )
    return Job(spec, family, describe(tuple(perturb)))


def met_rings(scene: Scene, hits, follow: float, passing: float) -> list[tuple[LineString, float]]:
    """The obstacles the robot met, as (ring, p): their boundary rings and the length p of a walk around them.

    The robot passes between two bodies only where its half-width plus margin (``passing``) fits on both
    sides, so the obstacles it can circle are the connected parts of the bodies grown by ``passing`` (the
    arena's walls are one body), and their boundaries are the rings of that union: the C-space boundary of the
    lecture, for a robot whose reference distance is ``passing``. The ring met at a hit point or a followed
    boundary point is the one nearest to it. The robot walks that ring at up to ``follow``
    instead: an offset of delta outward lengthens a closed curve by at most 2 pi delta (an outer ring) and an
    offset inward only shortens it (a ring round a room), so p = length + 2 pi (follow - passing) for an
    outer ring and the length for an inner one.
    """
    xmin, ymin, xmax, ymax = scene.bounds
    walls = box(xmin - 1, ymin - 1, xmax + 1, ymax + 1).difference(box(xmin, ymin, xmax, ymax))
    grown = shapely.get_parts(
        shapely.union_all(
            [b.buffer(passing, quad_segs=16) for b in (walls, *(o.polygon for o in scene.obstacles))]
        )
    )
    rings = [
        (ring, outer)
        for g in grown
        for ring, outer in [(g.exterior, True)] + [(i, False) for i in g.interiors]
    ]
    met: dict[int, tuple[LineString, float]] = {}
    for h in hits:
        k = min(range(len(rings)), key=lambda i: rings[i][0].distance(Point(h)))
        ring, outer = rings[k]
        met[k] = (ring, ring.length + (2 * math.pi * max(0.0, follow - passing) if outer else 0.0))
    return list(met.values())


def bug_bounds(scene: Scene, hits, follow: float, passing: float) -> tuple[float, float]:
    """(Bug1 bound, Bug2 bound) for an episode's hit points and followed boundary points."""
    d = math.dist(scene.start[:2], scene.goal)
    met = met_rings(scene, hits, follow, passing)
    mline = LineString([scene.start[:2], scene.goal])
    b1 = d + 1.5 * sum(p for _, p in met)
    b2 = d
    for ring, p in met:
        inter = mline.intersection(ring)
        n = len(shapely.get_parts(inter)) if not inter.is_empty else 0
        b2 += 0.5 * n * p
    return b1, b2


def episode_row(job: Job) -> dict:
    """One episode of one agent through :func:`sim.episode.run_episode`; returns its CSV row (and writes its
    MP4, all or nothing, if the spec asks for one)."""
    return row_of(job, episode(job))


def episode(job: Job) -> EpisodeResult:
    """One episode of one agent (its MP4 written all or nothing if the spec asks for one)."""
    spec = job.spec
    files = None
    if spec.video is not None:
        from dataclasses import replace

        from sim.outputs import OutputSet

        files = OutputSet(Path(spec.video).parent)
        spec = replace(spec, video=files.temp(Path(spec.video)))
    try:
        r = run_episode(spec)
        if files is not None:
            files.commit()
    finally:
        if files is not None:
            files.discard()
    return r


def row_of(job: Job, r: EpisodeResult) -> dict:
    """The CSV row of an episode's result."""
    spec = job.spec
    optimal, path = r.optimal_length, r.path_length
    p = r.proofs
    row = {
        "family": job.family,
        "scene": spec.world.name,
        "seed": spec.seed,
        "map_error": job.map_error,
        "agent": spec.agent,
        "outcome": r.outcome,
        "path_length": round(path, 6),
        "optimal_length": None if optimal is None else round(optimal, 6),
        "path_ratio": None if not (r.success and optimal) else round(path / optimal, 6),
        "spl": (round(optimal / max(path, optimal), 6) if r.success and optimal else 0.0),
        "contacts": p["contacts"],
        "contact_steps": p["contact_steps"],
        "overlap_pixels": p["overlap_pixels"],
        "min_clearance": None if p["min_clearance_m"] is None else round(p["min_clearance_m"], 6),
        "checks_run": "+".join(p["checks_run"]),
        "near_time": round(r.near_s, 3),
        "first_motion": None if r.first_motion_s is None else round(r.first_motion_s, 3),
        "replans": r.agent_stats.get("replans"),
        "sim_time": round(r.sim_time, 3),
        "steps": r.steps,
    }
    cfg = AgentConfig().with_overrides(dict(spec.agent_settings))
    met = r.hits + r.walked[::10]  # the points of the boundaries followed
    world = spec.world.as_world()
    still = all(o.motion is None for o in world.obstacles)  # the bounds are for a world that stands still
    b1, b2 = bug_bounds(world, met, cfg.follow_distance, world.robot_radius + cfg.pass_margin)
    row["bug1_bound"] = round(b1, 6) if spec.agent == "bug1" and still else None
    row["bug1_bound_held"] = (path <= b1) if spec.agent == "bug1" and r.success and still else None
    row["bug2_bound"] = round(b2, 6) if spec.agent == "bug2" and still else None
    row["bug2_bound_held"] = (path <= b2) if spec.agent == "bug2" and r.success and still else None
    search = wall_search(world, r.trajectory)
    row["search_ratio"] = None if search is None else round(search[0] / search[1], 6)
    return row


LONG_WALL_BAND = 0.8
"""On a long-wall scene the search begins at the first trajectory row this near the wall's face [m]."""


def wall_search(world: Scene, trajectory) -> tuple[float, float] | None:
    """The lost cow's (W, |x|) on a long-wall scene: W is the walk along the wall (the sum of |dx| over the
    trajectory's rows) from the first row within ``LONG_WALL_BAND`` of the wall's face until the first row
    whose x has reached the opening's near edge, x that edge's offset from the start's foot point. None for
    another scene, or a trajectory that never reached the opening along the wall."""
    from planner.generate import long_wall_gate

    names = {o.name for o in world.obstacles}
    if not {"fence_a", "fence_b"} <= names or not trajectory:
        return None
    gate = long_wall_gate(world)
    face = min(y for o in world.obstacles if o.name == "fence_a" for _, y in o.vertices)
    foot = world.start[0]
    rows = np.asarray(trajectory, float)
    near = np.flatnonzero(rows[:, 2] >= face - LONG_WALL_BAND)
    if not len(near):
        return None
    rows = rows[near[0] :]
    reached = np.flatnonzero(math.copysign(1.0, gate) * (rows[:, 1] - foot) >= abs(gate))
    if not len(reached) or np.any(rows[: reached[0] + 1, 2] > face):  # along the wall, not round its back
        return None
    walk = float(np.sum(np.abs(np.diff(rows[: reached[0] + 1, 1]))))
    return walk, abs(gate)


def run_all(fn, jobs: list, workers: int) -> list:
    """``[fn(j) for j in jobs]``, in order, on the crash-safe pool of ``workers`` processes
    (:func:`sim.sweep.sweep`: an episode that raises, or whose worker dies, runs again), with a progress bar
    on a terminal. An episode that fails twice ends the run with a one-line error naming it."""
    from sim.sweep import Failure, Pool, sweep

    out: list = [None] * len(jobs)
    bar = episodes_bar(len(jobs))
    pool = Pool(workers)
    try:
        results = sweep(fn, jobs, pool, range(len(jobs)))
        try:
            for k, result in results:
                if isinstance(result, Failure):
                    name = "/".join(key_of(jobs[k])) if isinstance(jobs[k], Job) else str(k)
                    raise RuntimeError(f"episode {name} failed twice: {result.error}")
                out[k] = result
                bar.update()
        finally:
            results.close()
    finally:
        pool.close()
        bar.close()
    return out


def error_row(job: Job, error: str) -> dict:
    """The row of an episode that gave no result: its key, outcome ``error`` and the reason."""
    spec = job.spec
    return {
        "family": job.family,
        "scene": spec.world.name,
        "seed": spec.seed,
        "map_error": job.map_error,
        "agent": spec.agent,
        "outcome": "error",
        "error": error,
    }


def parse_row(values: dict[str, str]) -> dict:
    """A row read back from episodes.csv with its types: what :func:`row_of` made (empty cells are None)."""
    row: dict = {}
    for f, v in values.items():
        if f in TEXT_FIELDS:
            row[f] = v
        elif v == "":
            row[f] = None
        elif f in INT_FIELDS:
            row[f] = int(v)
        elif f in BOOL_FIELDS:
            row[f] = v == "True"
        else:
            row[f] = float(v)
    return row


def key_of(job: Job) -> tuple[str, ...]:
    """An episode's key as its CSV cells read (:data:`KEY_FIELDS`)."""
    spec = job.spec
    return (job.family, spec.world.name, str(spec.seed), spec.agent, job.map_error)


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a proportion k/n."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, centre - half), min(1.0, centre + half)


def summary(rows: list[dict]) -> str:
    groups = defaultdict(list)
    for r in rows:
        groups[(r["family"], r["agent"])].append(r)
    lines = [
        "# qfree compare",
        "",
        "| family | agent | episodes | success % [95 % Wilson] | SPL | path/L* median | p90 | max | "
        "contacts | least clearance [m] | overlap px | outcomes |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    errors = 0
    for (fam, agent), every in sorted(groups.items(), key=lambda kv: (kv[0][0], AGENTS.index(kv[0][1]))):
        rs = [r for r in every if r["outcome"] != "error"]
        errors += len(every) - len(rs)
        n = len(rs)
        k = sum(r["outcome"] == "success" for r in rs)
        lo, hi = wilson(k, n)
        ratios = [r["path_ratio"] for r in rs if r["path_ratio"] is not None]
        spl = statistics.mean(r["spl"] for r in rs) if rs else 0.0

        def q(p, ratios=ratios):
            return f"{np.quantile(ratios, p):.2f}" if ratios else "-"

        outcomes = ", ".join(f"{o} {c}" for o, c in sorted(Counter(r["outcome"] for r in every).items()))
        rate = f"{100 * k / n:.0f} [{100 * lo:.0f}, {100 * hi:.0f}]" if n else "-"
        lines.append(
            f"| {fam} | {agent} | {n} | {rate} | {spl:.3f} | "
            f"{q(0.5)} | {q(0.9)} | {max(ratios) if ratios else '-'} | "
            f"{sum(r['contacts'] for r in rs)} | {_least(rs, 'min_clearance', '.3f')} | "
            f"{_most(rs, 'overlap_pixels')} | {outcomes} |"
        )
    if errors:
        lines += [
            "",
            f"{errors} episode{'' if errors == 1 else 's'} ended in an error (raised, or lost its worker, "
            "twice: see the error column of episodes.csv), left out of the table; `--resume` runs "
            f"{'it' if errors == 1 else 'them'} again.",
        ]
    searched = [r for r in rows if r.get("search_ratio") not in (None, "")]
    if searched:
        lines += [
            "",
            "The lost cow's ratio on long-wall scenes, W/|x| (the walk along the wall until the opening, "
            "over the opening's offset; the doubling search's bound is 9 - 2u/|x|):",
            "",
            "| agent | episodes reaching the opening along the wall | W/\\|x\\| median | max |",
            "|---|---|---|---|",
        ]
        by_agent = defaultdict(list)
        for r in searched:
            by_agent[r["agent"]].append(float(r["search_ratio"]))
        for agent, ratios in sorted(by_agent.items(), key=lambda kv: AGENTS.index(kv[0])):
            n = sum(r["agent"] == agent and r["family"] == "long-wall" for r in rows)
            med, top = statistics.median(ratios), max(ratios)
            lines.append(f"| {agent} | {len(ratios)} of {n} | {med:.2f} | {top:.2f} |")
    held = [r for r in rows if r["bug1_bound_held"] is not None or r["bug2_bound_held"] is not None]
    ok = sum(bool(r["bug1_bound_held"] or r["bug2_bound_held"]) for r in held)
    lines += ["", f"Bug bounds held on {ok} of {len(held)} successful Bug1/Bug2 episodes.", ""]
    return "\n".join(lines) + "\n"


def _least(rows: list[dict], key: str, fmt: str) -> str:
    values = [float(r[key]) for r in rows if r.get(key) not in (None, "")]
    return format(min(values), fmt) if values else "-"


def _most(rows: list[dict], key: str) -> str:
    values = [int(r[key]) for r in rows if r.get(key) not in (None, "")]
    return str(max(values)) if values else "-"


def charts(rows: list[dict], out: Path) -> None:
    """The success-rate and path-ratio charts, as a PNG at ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in rows if r["outcome"] != "error"]
    agents = [a for a in AGENTS if any(r["agent"] == a for r in rows)]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    counts = [
        (sum(r["outcome"] == "success" for r in rows if r["agent"] == a), sum(r["agent"] == a for r in rows))
        for a in agents
    ]
    rates = [100 * k / n for k, n in counts]
    bounds = [wilson(k, n) for k, n in counts]
    below = [rate - 100 * lo for rate, (lo, _) in zip(rates, bounds, strict=True)]
    above = [100 * hi - rate for rate, (_, hi) in zip(rates, bounds, strict=True)]
    axes[0].bar(agents, rates, color="#457b9d", yerr=[below, above], capsize=4, ecolor="#1d3557")
    axes[0].set_ylabel("success [%], with its 95 % Wilson interval")
    axes[0].set_ylim(0, 105)
    scenes = len({(r["family"], r["scene"], r["seed"]) for r in rows})
    families = ", ".join(sorted({str(r["family"]) for r in rows})) or "no episodes"
    axes[0].set_title(f"success rate: {families} ({scenes} scene{'s' if scenes != 1 else ''})")
    for ax in axes:
        ax.tick_params(axis="x", labelrotation=30)
    data = [
        [r["path_ratio"] for r in rows if r["agent"] == a and r["path_ratio"] is not None] for a in agents
    ]
    if agents:
        axes[1].boxplot([d if d else [np.nan] for d in data], tick_labels=agents)
    else:
        for ax in axes:
            ax.text(0.5, 0.5, "no episode gave a result", ha="center", va="center", transform=ax.transAxes)
    axes[1].axhline(1.0, color="k", lw=0.8, ls="--")
    axes[1].set_ylabel("path length / L*")
    axes[1].set_title("empirical competitive ratio (successful episodes)")
    fig.tight_layout()
    fig.savefig(out, dpi=120, format="png")
    plt.close(fig)


def scenes_from(args) -> list[tuple[str, Scene, int]]:
    from planner.generate import generate_scene

    if args.scenes:
        return [
            ("bundled" if "/" not in s and not s.endswith(".json") else "file", load_scene(s), args.seed)
            for s in args.scenes.split(",")
            if s
        ]
    return [
        (args.family, generate_scene(args.family, args.seed, i), args.seed + i) for i in range(args.episodes)
    ]


def compare_command(args) -> int:
    import json

    from planner.errors import EXIT_OK, EXIT_SWEEP_ERRORS, UsageError
    from planner.perturb import describe
    from sim.outputs import OutputSet, output_path, prepare_dir
    from sim.report import report_html
    from sim.sweep import Failure, csv_line, engine, read_log, run_job, same_qfree, sweep

    agents = [a for a in args.agents.split(",") if a]
    if not agents:
        raise UsageError("qfree compare: --agents: name at least one agent")
    for a in agents:
        if a not in AGENTS:
            raise UsageError(
                f"qfree compare: --agents: unknown agent {a!r} (choose from {', '.join(AGENTS)})"
            )
    for a in agents:
        if agents.count(a) > 1:
            raise UsageError(f"qfree compare: --agents: {a} is named twice")
    out = prepare_dir(args.out)
    scenes = scenes_from(args)
    if not scenes:
        raise UsageError("qfree compare: --scenes: name at least one scene")
    from sim.limits import robot_problem

    for _, scene, _ in scenes:
        problem = robot_problem(scene, "qfree compare", agents)
        if problem:
            raise UsageError(problem)
    videos = None if args.no_video else prepare_dir(out / "videos", "--out (videos)")
    jobs = []
    for family, scene, seed in scenes:
        for a in agents:
            video = None if videos is None else output_path(videos, f"{scene.name}-{a}", ".mp4")
            jobs.append(
                job(
                    a,
                    scene,
                    family,
                    seed,
                    args.backend,
                    video,
                    args.max_steps,
                    args.control_hz,
                    perturb=args.perturb,
                    lidar_range=args.lidar_range,
                    cspace=args.cspace,
                )
            )
    index: dict[tuple, int] = {}
    for k, j in enumerate(jobs):
        if index.setdefault(key_of(j), k) != k:
            raise UsageError(
                f"qfree compare: --scenes: two scenes are named {printable(repr(j.spec.world.name))}"
                f" (an episode is keyed by family, scene, seed, agent and map error)"
            )
    manifest = {
        "agents": agents,
        "scenes": [[family, scene.name, seed, _digest(scene)] for family, scene, seed in scenes],
        "backend": args.backend,
        "control_hz": args.control_hz,
        "max_steps": args.max_steps,
        "lidar_range": args.lidar_range,
        "perturb": describe(tuple(args.perturb)),
        "cspace": args.cspace,
        "video": videos is not None,
        "fields": FIELDS,
    }
    log_path = output_path(out, "episodes", ".csv")
    state_path = output_path(out, "sweep", ".json")
    done: dict[int, str] = {}
    if args.resume and (log_path.exists() or state_path.exists()):
        _same_sweep(state_path, manifest)
        if log_path.exists():
            done = read_log(log_path, FIELDS, KEY_FIELDS, index)
        if videos is not None:  # an episode whose video is gone runs again
            done = {k: line for k, line in done.items() if Path(jobs[k].spec.video).exists()}
    header = csv_line(dict(zip(FIELDS, FIELDS, strict=True)), FIELDS)
    stale = [output_path(out, *f) for f in (("summary", ".md"), ("compare", ".png"), ("report", ".html"))]
    # the engine first: a cluster whose workers run another qfree is refused before any file is written
    runner = engine(args.workers, args.cluster)
    try:
        with OutputSet(out) as files:
            files.temp(state_path).write_text(json.dumps(manifest | {"complete": False}, indent=1) + "\n")
            files.temp(log_path).write_text(header + "".join(done[k] for k in sorted(done)), newline="")
            files.commit(replaces=stale)
        todo = [k for k in range(len(jobs)) if k not in done]
        failed = 0  # error rows of an earlier run were dropped from the log: they run again
        wall0 = time.perf_counter()
        bar = episodes_bar(len(jobs), len(done))
        try:
            with open(log_path, "a", newline="", encoding="utf-8") as log:
                results = sweep(run_job, jobs, runner, todo)
                try:
                    for k, result in results:
                        if isinstance(result, Failure):
                            row, mp4 = error_row(jobs[k], result.error), None
                            failed += 1
                        else:
                            row, mp4, ran = result
                            same_qfree(f"the worker that ran episode {'/'.join(key_of(jobs[k]))}", ran)
                        if mp4 is not None:  # the video first, so a row in the log has its video
                            with OutputSet(videos) as clip:
                                clip.temp(Path(jobs[k].spec.video)).write_bytes(mp4)
                                clip.commit()
                        done[k] = csv_line(row, FIELDS)
                        log.write(done[k])
                        log.flush()
                        bar.update()
                        bar.set_postfix_str(f"failed {failed}", refresh=False)
                finally:
                    results.close()
        finally:
            bar.close()
    finally:
        runner.close()
    text = header + "".join(done[k] for k in range(len(jobs)))
    rows = [parse_row(r) for r in csv.DictReader(text.splitlines())]
    table = summary(rows)
    with OutputSet(out) as files:
        files.temp(log_path).write_text(text, newline="")
        chart = files.temp(output_path(out, "compare", ".png"))
        charts(rows, chart)
        files.temp(output_path(out, "summary", ".md")).write_text(table)
        files.temp(output_path(out, "report", ".html")).write_text(
            report_html(rows, table, chart.read_bytes(), manifest, [j.spec.video for j in jobs], out)
        )
        files.temp(state_path).write_text(json.dumps(manifest | {"complete": True}, indent=1) + "\n")
        files.commit()
    print(table)
    errors = sum(r["outcome"] == "error" for r in rows)
    print(
        f"{len(todo)} episodes run in {time.perf_counter() - wall0:.1f} s ({len(done) - len(todo)} resumed"
        f", {errors} errors) on {runner!r}",
        file=sys.stderr,
    )
    return EXIT_SWEEP_ERRORS if errors else EXIT_OK


def _digest(scene: Scene) -> str:
    import hashlib
    import json

    return hashlib.sha256(json.dumps(scene.to_dict(), sort_keys=True).encode()).hexdigest()[:16]


def _same_sweep(state_path: Path, manifest: dict) -> None:
    """Refuse ``--resume`` into a folder whose sweep had other parameters (rows of two sweeps would mix)."""
    import json

    from planner.errors import UsageError

    shown = printable(str(state_path), 200)
    try:
        old = json.loads(state_path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise UsageError(f"--resume: {shown}: missing, so the episodes beside it cannot be trusted") from None
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise UsageError(f"--resume: {shown}: unreadable ({exc.__class__.__name__})") from None
    if not isinstance(old, dict):
        raise UsageError(f"--resume: {shown}: not a sweep's state")
    for name, value in manifest.items():
        if json.loads(json.dumps(value)) != old.get(name):
            raise UsageError(
                f"--resume: {shown}: {name}: the sweep there had {printable(repr(old.get(name)), 60)}, "
                f"this one {printable(repr(value), 60)}"
            )
