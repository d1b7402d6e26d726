"""The BARN benchmark's cost: ``qfree benchmark barn`` (or ``dynabarn``) through its real code path, timed.

Runs the benchmark (:func:`sim.benchmarks.sweep.benchmark`, the engines, the episode loop, every proof)
into a temporary folder, ``--repeats`` times, and reports the median wall time, the time a run, the
simulated time the runs took (what the challenge's Gazebo, which runs in real time, spends on the same runs:
its anchor), the ratio of the two, and what the benchmark's full sizes would take at that rate on the same
workers: BARN's local test (50 worlds x 10 runs) and all 300 worlds x 10 runs, or DynaBARN's 60 x 10::

    python scripts/bench_barn.py PATH --worlds local --runs 1 --agent hybrid --workers 2
    python scripts/bench_barn.py --dynabarn --worlds all --runs 1 --agent hybrid --workers 2

PATH is a clone of github.com/Daffan/the-barn-challenge (not needed with ``--dynabarn``). Writes
``bench-out/barn.md`` (``dynabarn.md``) with the command, the commit and the machine.
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sim.benchmarks.sweep import BarnOptions, benchmark, dynabarn_worlds, load_worlds  # noqa: E402
from sim.output.provenance import machine, short_commit  # noqa: E402

SIZES = {
    "barn": (("the local test", 500), ("all 300 worlds x 10", 3000)),
    "dynabarn": (("DynaBARN 60 x 10", 600),),
}
"""The benchmark's full sizes [runs], projected at the measured rate."""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("path", nargs="?", type=Path, help="a clone of the-barn-challenge (required for BARN)")
    ap.add_argument("--dynabarn", action="store_true", help="DynaBARN's distribution (default: BARN)")
    ap.add_argument("--worlds", default=None, help="the worlds (default: local for BARN, all for DynaBARN)")
    ap.add_argument("--runs", type=int, default=1, help="runs a world (default: %(default)s)")
    ap.add_argument("--agent", default="hybrid", help="the agent (default: %(default)s)")
    ap.add_argument("--map", default="none", choices=("none", "exact"), help="(default: %(default)s)")
    ap.add_argument("--workers", type=int, default=2, help="(default: %(default)s)")
    ap.add_argument(
        "--videos",
        type=int,
        default=0,
        help="the failed runs re-run with video, at most (default: %(default)s: the runs alone; the "
        "benchmark re-runs at most its --videos whatever its size, so they are not projected)",
    )
    ap.add_argument("--repeats", type=int, default=1, help="timed repeats, median reported (default: 1)")
    ap.add_argument("--out", type=Path, default=ROOT / "bench-out", help="(default: bench-out)")
    args = ap.parse_args(argv)
    kind = "dynabarn" if args.dynabarn else "barn"
    if kind == "barn" and args.path is None:
        ap.error("PATH is required for BARN")
    which = args.worlds or ("all" if args.dynabarn else "local")
    worlds = dynabarn_worlds(which, 0) if args.dynabarn else load_worlds(args.path, which)
    walls, sim_s, runs = [], 0.0, 0
    for _ in range(args.repeats):
        with tempfile.TemporaryDirectory() as tmp:
            options = BarnOptions(
                worlds=worlds,
                agents=(args.agent,),
                runs=args.runs,
                workers=args.workers,
                out=Path(tmp) / "out",
                benchmark=kind,
                map=args.map,
                videos=args.videos,
            )
            t0 = time.perf_counter()
            result = benchmark(options)
            walls.append(time.perf_counter() - t0)
            with open(Path(tmp) / "out" / "episodes.csv", newline="") as f:
                rows = list(csv.DictReader(f))
        sim_s = sum(float(r["sim_time"] or 0.0) for r in rows)
        runs = len(rows)
        if result.errors:
            print(f"error: {result.errors} runs ended in an error", file=sys.stderr)
            return 1
    wall = statistics.median(walls)
    per = wall / runs
    command = "python scripts/bench_barn.py " + " ".join(argv if argv is not None else sys.argv[1:])
    lines = [
        f"# {kind}: the benchmark's cost",
        "",
        f"`{command}` at commit {short_commit()} on {machine()}, {args.workers} workers, "
        f"agent {args.agent}, map {args.map}, {args.videos} video re-runs: median of {args.repeats} repeat"
        + ("s." if args.repeats > 1 else "."),
        "",
        "| runs | wall [s] | wall a run [s] | simulated [s] (Gazebo's wall, real time) | qfree / Gazebo |",
        "|---|---|---|---|---|",
        f"| {runs} | {wall:.1f} | {per:.2f} | {sim_s:.1f} | {sim_s / wall:.1f}x faster |",
        "",
        "| at this rate | runs | wall [min] |",
        "|---|---|---|",
    ]
    lines += [f"| {name} | {n} | {n * per / 60:.1f} |" for name, n in SIZES[kind]]
    text = "\n".join(lines) + "\n"
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / f"{kind}.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
