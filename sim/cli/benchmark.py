"""``qfree benchmark barn`` and ``qfree benchmark dynabarn``: the BARN Challenge's worlds, protocol and
metric, and worlds of DynaBARN's distribution under the same rules (:mod:`sim.benchmarks.sweep`)."""

from __future__ import annotations

import sys
from pathlib import Path

from sim.agents import AGENTS, REGISTRY
from sim.cli.args import SEED, Parser, add_engine, int_in, robot_profile
from sim.constants import BACKEND_NAMES

MAX_RUNS = 100
"""``--runs`` at most (the challenge runs each world 10 times)."""


def add(sub) -> None:
    b = sub.add_parser("benchmark", help="a public benchmark scored its way (BARN, DynaBARN)")
    b.set_defaults(handler=main)
    bsub = b.add_subparsers(dest="benchmark", required=True, parser_class=Parser)
    m = bsub.add_parser("barn", help="the BARN Challenge: its 300 worlds, the Jackal, its score")
    m.add_argument(
        "path",
        type=Path,
        metavar="PATH",
        help="a clone of github.com/Daffan/the-barn-challenge, or a folder of world_N.world and "
        "path_files/path_N.npy (required)",
    )
    m.add_argument(
        "--worlds",
        default="local",
        help="local (worlds 0, 6, ..., 294: the challenge's local test), all, or indices like 0,6,10-20 "
        "(default: %(default)s)",
    )
    _common(m, "barn")
    d = bsub.add_parser(
        "dynabarn", help="worlds of DynaBARN's distribution (moving cylinders), the Jackal, BARN's rules"
    )
    d.add_argument(
        "path",
        type=Path,
        nargs="?",
        metavar="PATH",
        help="a clone of github.com/Daffan/the-barn-challenge: run its own 60 worlds, their cylinders read "
        "from its compiled plugins (default: none, worlds drawn from DynaBARN's distribution by --seed)",
    )
    d.add_argument(
        "--worlds",
        default="all",
        help="all (60: 0-19 easy, 20-39 medium, 40-59 hard) or indices like 0,20-24 (default: %(default)s)",
    )
    _common(d, "dynabarn")


def _common(m, kind: str) -> None:
    m.add_argument(
        "--runs", type=int_in(1, MAX_RUNS), default=10, help="runs of each world (default: %(default)s)"
    )
    m.add_argument(
        "--agents",
        default="hybrid",
        help=f"agents, ','-separated, of {', '.join(AGENTS)} (default: %(default)s)",
    )
    m.add_argument(
        "--robot",
        type=robot_profile,
        default="jackal",
        help="the robot: a profile or a URDF file (default: %(default)s, the challenge's)",
    )
    m.add_argument(
        "--map",
        choices=("none", "exact"),
        default="none",
        help="what a map-using agent (planned, hybrid) is given: none, as the challenge's robot (its lidar "
        "and its goal only), or exact, every static obstacle (the oracle row) (default: %(default)s)",
    )
    seeds = "the runs' seeds start here" + (", and it draws the worlds" if kind == "dynabarn" else "")
    m.add_argument("--seed", type=SEED, default=0, help=f"{seeds} (default: %(default)s)")
    m.add_argument(
        "--backend", choices=BACKEND_NAMES, default="pybullet", help="the simulator (default: %(default)s)"
    )
    m.add_argument(
        "--no-camera", action="store_true", help="skip the camera proof (default: run it on every run)"
    )
    m.add_argument(
        "--videos",
        type=int_in(0, 10_000),
        default=20,
        help="run again with a video, for report.html, at most this many of the runs that did not succeed, "
        "collisions first (PyBullet; 0: none) (default: %(default)s)",
    )
    m.add_argument(
        "--bag",
        action="store_true",
        help="each run run again with a video also writes its ROS 2 bag, bags/world_N-run_K-AGENT.mcap "
        "(default: no bags)",
    )
    add_engine(m, "runs", "benchmark")
    m.add_argument(
        "--out", type=Path, default=Path(f"{kind}-out"), help="output folder (default: %(default)s)"
    )


def main(args) -> int:
    from planner.errors import UsageError
    from sim.benchmarks.sweep import BarnOptions, benchmark, dynabarn_worlds, load_worlds

    kind = args.benchmark
    agents = tuple(a for a in args.agents.split(",") if a)
    for a in agents:
        if a not in REGISTRY:
            raise UsageError(
                f"qfree benchmark {kind}: --agents: unknown agent {a!r} (choose from {', '.join(REGISTRY)})"
            )
    if kind == "barn":
        worlds = load_worlds(args.path, args.worlds)
    else:
        worlds = dynabarn_worlds(args.worlds, args.seed, args.path)
    options = BarnOptions(
        worlds=worlds,
        agents=agents,
        runs=args.runs,
        seed=args.seed,
        robot=args.robot,
        backend=args.backend,
        camera=not args.no_camera,
        out=args.out,
        workers=args.workers,
        cluster=args.cluster,
        resume=args.resume,
        benchmark=kind,
        map=args.map,
        videos=args.videos,
        bag=args.bag,
        official=kind == "dynabarn" and args.path is not None,
    )
    result = benchmark(options)
    print(result.table)
    print(
        f"{result.ran} runs in {result.wall_s:.1f} s ({result.resumed} resumed, {result.errors} errors) on "
        f"{result.engine}",
        file=sys.stderr,
    )
    return result.exit_code
