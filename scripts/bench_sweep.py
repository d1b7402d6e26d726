"""Sweep benchmark: episodes per second on the crash-safe pool (1 and 2 workers) and on a local Dask cluster.

The sweep of the issue (``qfree compare --agents planned,bug2 --family convex-sparse --episodes 20 --seed 3
--no-video``: 40 PyBullet episodes) through the code path ``qfree compare`` takes
(:func:`sim.experiments.engines.sweep` of :func:`sim.experiments.engines.run_job` on
:class:`sim.experiments.engines.Pool` or :class:`sim.experiments.engines.Dask`), every engine once a round,
in turn, ``--repeats`` rounds. Starting an engine (forking the pool, starting the local cluster) is timed
apart from the sweep: it is paid once a sweep, not once an episode. Dask's overhead per episode is the median
over rounds of (Dask's seconds per episode) / (the 2-worker pool's, same round) - 1; both have 2 workers.

    python scripts/bench_sweep.py                  # writes bench-out/sweep.md
    python scripts/bench_sweep.py --episodes 5 --repeats 2
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from planner.generate import generate_scene  # noqa: E402
from sim.experiments.engines import Dask, Failure, Pool, run_job, sweep  # noqa: E402
from sim.experiments.rows import job  # noqa: E402

ENGINES = {
    "pool, 1 worker": lambda: Pool(1),
    "pool, 2 workers": lambda: Pool(2),
    "Dask local:2": lambda: Dask("local:2"),
}


def jobs_of(args) -> list:
    """The jobs ``qfree compare`` builds for this sweep (no video)."""
    out = []
    for i in range(args.episodes):
        scene = generate_scene(args.family, args.seed, i)
        for agent in args.agents.split(","):
            out.append(job(agent, scene, args.family, args.seed + i, args.backend))
    return out


def one(name: str, jobs: list) -> tuple[float, float, list]:
    """(start-up s, sweep s, rows) of one engine on the jobs."""
    t0 = time.perf_counter()
    engine = ENGINES[name]()
    t1 = time.perf_counter()
    try:
        results = dict(sweep(run_job, jobs, engine, range(len(jobs))))
    finally:
        t2 = time.perf_counter()
        engine.close()
    failed = [k for k, r in results.items() if isinstance(r, Failure)]
    if failed:
        raise SystemExit(f"{name}: {len(failed)} episodes failed, e.g. {results[failed[0]].error}")
    return t1 - t0, t2 - t1, [results[k][0] for k in range(len(jobs))]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--agents", default="planned,bug2")
    ap.add_argument("--family", default="convex-sparse")
    ap.add_argument("--episodes", type=int, default=20, help="scenes (each run by every agent)")
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--backend", default="pybullet")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", type=Path, default=ROOT / "bench-out" / "sweep.md")
    args = ap.parse_args()
    jobs = jobs_of(args)
    n = len(jobs)
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in ENGINES}
    reference = None
    for r in range(args.repeats):
        for name in ENGINES:
            start, wall, rows = one(name, jobs)
            if reference is None:
                reference = rows
            assert rows == reference, f"{name} gave other rows than the first engine"
            times[name].append((start, wall))
            print(
                f"round {r + 1}: {name}: start {start:.2f} s, {n} episodes in {wall:.1f} s", file=sys.stderr
            )
    pool2 = [w for _, w in times["pool, 2 workers"]]
    dask = [w for _, w in times["Dask local:2"]]
    overhead = statistics.median(d / p - 1 for d, p in zip(dask, pool2, strict=True))
    lines = [
        f"# Sweep engines: {n} episodes ({args.agents} x {args.episodes} {args.family} scenes, "
        f"seed {args.seed}, {args.backend}, no video)",
        "",
        f"`python scripts/bench_sweep.py --episodes {args.episodes} --repeats {args.repeats}` on "
        f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}; medians of "
        f"{args.repeats} rounds, engines in turn; every engine gave the same rows.",
        "",
        "| engine | start [s] | sweep [s] | episodes/s | s per episode |",
        "|---|---|---|---|---|",
    ]
    for name, ts in times.items():
        start = statistics.median(s for s, _ in ts)
        wall = statistics.median(w for _, w in ts)
        lines.append(f"| {name} | {start:.2f} | {wall:.1f} | {n / wall:.2f} | {wall / n:.3f} |")
    lines += [
        "",
        "Dask's overhead per episode against the 2-worker pool (median of paired rounds): "
        f"{100 * overhead:+.1f} %.",
        "",
    ]
    text = "\n".join(lines)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
