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
from collections import Counter, defaultdict
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import LineString, Point, box

from planner.scene import Scene, load_scene
from sim.agents import AGENTS, AgentConfig, ReactiveAgent, make_agent
from sim.env import CONTROL_HZ, MAX_EPISODE_STEPS, NavEnv

FIELDS = [
    "family",
    "scene",
    "seed",
    "agent",
    "outcome",
    "path_length",
    "optimal_length",
    "path_ratio",
    "spl",
    "contacts",
    "min_clearance",
    "sim_time",
    "steps",
    "bug1_bound",
    "bug1_bound_held",
    "bug2_bound",
    "bug2_bound_held",
]


@dataclass(frozen=True, slots=True)
class Job:
    agent: str
    scene: Scene
    family: str
    seed: int
    backend: str = "pybullet"
    video: str | None = None
    max_steps: int = MAX_EPISODE_STEPS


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


def run_episode(job: Job) -> dict:
    """One episode of one agent; returns its CSV row (and writes an MP4 if asked)."""
    env = NavEnv(
        scene=job.scene,
        backend=job.backend,
        render_mode="rgb_array" if job.video else None,
        max_steps=job.max_steps,
    )
    obs, info = env.reset(seed=job.seed)
    cfg = AgentConfig(
        radius=job.scene.robot_radius,
        angles=tuple(env.lidar.angles.tolist()),
        range_max=env.lidar.range_max,
        max_speed=env.limits.max_speed,
        max_omega=env.limits.max_omega,
        dt=env.dt,
    )
    agent = make_agent(job.agent, cfg)
    agent.reset(obs, job.scene if job.agent == "planned" else None)
    writer = None
    files = None
    if job.video:
        from sim.outputs import OutputSet
        from sim.video import Mp4Writer

        files = OutputSet(Path(job.video).parent)
        writer = Mp4Writer(files.temp(Path(job.video)), env.size, CONTROL_HZ)
        writer.write(env.render())
    outcome = None
    min_clear = math.inf
    steps = 0
    try:
        while True:
            if agent.status != "running":
                outcome = agent.status  # what the agent declared: loop, declared_unreachable, no_path
                break
            obs, _, terminated, truncated, info = env.step(agent.act(obs))
            steps += 1
            min_clear = min(min_clear, float(np.min(obs["lidar"])) - job.scene.robot_radius)
            if writer is not None:
                writer.write(env.render())
            if terminated or truncated:
                outcome = info["outcome"]  # success, collision or timeout, as the env ends episodes
                break
        if writer is not None:
            writer.close()
            files.commit()
    except BaseException:
        if writer is not None:
            writer.abort()
        raise
    finally:
        if files is not None:
            files.discard()
        env.close()
    optimal = info["optimal_path_length"]
    path = info["path_length"]
    success = outcome == "success"
    row = {
        "family": job.family,
        "scene": job.scene.name,
        "seed": job.seed,
        "agent": job.agent,
        "outcome": outcome,
        "path_length": round(path, 6),
        "optimal_length": None if optimal is None else round(optimal, 6),
        "path_ratio": None if not (success and optimal) else round(path / optimal, 6),
        "spl": (round(optimal / max(path, optimal), 6) if success and optimal else 0.0),
        "contacts": info["contact_onsets"],
        "min_clearance": round(min_clear, 6),
        "sim_time": round(steps * env.dt, 3),
        "steps": steps,
    }
    met = agent.hits + agent.walked[::10]  # the points of the boundaries followed
    b1, b2 = bug_bounds(job.scene, met, cfg.follow_distance, cfg.radius + ReactiveAgent.PASS_MARGIN)
    row["bug1_bound"] = round(b1, 6) if job.agent == "bug1" else None
    row["bug1_bound_held"] = (path <= b1) if job.agent == "bug1" and success else None
    row["bug2_bound"] = round(b2, 6) if job.agent == "bug2" else None
    row["bug2_bound_held"] = (path <= b2) if job.agent == "bug2" and success else None
    return row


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
        "contacts | outcomes |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for (fam, agent), rs in sorted(groups.items(), key=lambda kv: (kv[0][0], AGENTS.index(kv[0][1]))):
        n = len(rs)
        k = sum(r["outcome"] == "success" for r in rs)
        lo, hi = wilson(k, n)
        ratios = [r["path_ratio"] for r in rs if r["path_ratio"] is not None]
        spl = statistics.mean(r["spl"] for r in rs) if rs else 0.0

        def q(p, ratios=ratios):
            return f"{np.quantile(ratios, p):.2f}" if ratios else "-"

        outcomes = ", ".join(f"{o} {c}" for o, c in sorted(Counter(r["outcome"] for r in rs).items()))
        lines.append(
            f"| {fam} | {agent} | {n} | {100 * k / n:.0f} [{100 * lo:.0f}, {100 * hi:.0f}] | {spl:.3f} | "
            f"{q(0.5)} | {q(0.9)} | {max(ratios) if ratios else '-'} | "
            f"{sum(r['contacts'] for r in rs)} | {outcomes} |"
        )
    held = [r for r in rows if r["bug1_bound_held"] is not None or r["bug2_bound_held"] is not None]
    ok = sum(bool(r["bug1_bound_held"] or r["bug2_bound_held"]) for r in held)
    lines += ["", f"Bug bounds held on {ok} of {len(held)} successful Bug1/Bug2 episodes.", ""]
    return "\n".join(lines) + "\n"


def charts(rows: list[dict], out: Path) -> None:
    """The success-rate and path-ratio charts, as a PNG at ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    agents = [a for a in AGENTS if any(r["agent"] == a for r in rows)]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    rates = [100 * np.mean([r["outcome"] == "success" for r in rows if r["agent"] == a]) for a in agents]
    axes[0].bar(agents, rates, color="#457b9d")
    axes[0].set_ylabel("success %")
    axes[0].set_ylim(0, 100)
    axes[0].set_title("success rate")
    data = [
        [r["path_ratio"] for r in rows if r["agent"] == a and r["path_ratio"] is not None] for a in agents
    ]
    axes[1].boxplot([d if d else [np.nan] for d in data], tick_labels=agents)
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
    from planner.errors import UsageError
    from sim.outputs import OutputSet, output_path, prepare_dir

    agents = [a for a in args.agents.split(",") if a]
    if not agents:
        raise UsageError("qfree compare: --agents: name at least one agent")
    for a in agents:
        if a not in AGENTS:
            raise UsageError(
                f"qfree compare: --agents: unknown agent {a!r} (choose from {', '.join(AGENTS)})"
            )
    out = prepare_dir(args.out)
    scenes = scenes_from(args)
    if not scenes:
        raise UsageError("qfree compare: --scenes: name at least one scene")
    videos = None if args.no_video else prepare_dir(out / "videos", "--out (videos)")
    jobs = []
    for family, scene, seed in scenes:
        for a in agents:
            video = None if videos is None else str(output_path(videos, f"{scene.name}-{a}", ".mp4"))
            jobs.append(Job(a, scene, family, seed, args.backend, video, args.max_steps))
    from tqdm import tqdm

    rows = []
    bar = tqdm(total=len(jobs), desc="episodes", file=sys.stderr, disable=not sys.stderr.isatty())
    if args.workers > 1:
        pool = ProcessPoolExecutor(args.workers)
        try:
            for row in pool.map(run_episode, jobs):
                rows.append(row)
                bar.update()
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
    else:
        for job in jobs:
            rows.append(run_episode(job))
            bar.update()
    bar.close()
    import io

    text = io.StringIO(newline="")
    w = csv.DictWriter(text, fieldnames=FIELDS)
    w.writeheader()
    w.writerows(rows)
    with OutputSet(out) as files:
        files.temp(output_path(out, "episodes", ".csv")).write_text(text.getvalue())
        charts(rows, files.temp(output_path(out, "compare", ".png")))
        files.temp(output_path(out, "summary", ".md")).write_text(summary(rows))
        files.commit()
    print(summary(rows))
    return 0
