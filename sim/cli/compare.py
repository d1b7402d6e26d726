"""``qfree compare``: every agent on every scene, paired; a crash-safe, resumable sweep on this machine or on
Dask (:func:`sim.experiments.compare.compare`)."""

from __future__ import annotations

import sys
from pathlib import Path

from planner.generate import FAMILIES
from sim.agents import AGENTS, REGISTRY
from sim.agents.base import LOCALISED
from sim.cli.args import (
    RATE_HELP,
    SEED,
    add_cspace,
    add_engine,
    add_localize,
    add_robot,
    divides_physics,
    int_at_least,
    lidar_range,
    perturbations,
)
from sim.constants import (
    BACKEND_NAMES,
    CONTROL_HZ,
    LIDAR_RANGE,
    MAX_EPISODE_S,
    MAX_EPISODE_STEPS,
)


def add(sub) -> None:
    m = sub.add_parser("compare", help="planned vs reactive agents on the same seeded scenes")
    m.set_defaults(handler=main)
    m.add_argument(
        "--agents",
        default=",".join(AGENTS),
        help="agents, ','-separated (default: all %(default)s; each episode with video unless --no-video)",
    )
    which = m.add_mutually_exclusive_group(required=True)
    which.add_argument("--scenes", help="bundled names or paths, ','-separated (required: this or --family)")
    which.add_argument(
        "--family", choices=FAMILIES, help="--episodes scenes from this generator (required: or --scenes)"
    )
    m.add_argument(
        "--episodes",
        type=int_at_least(1),
        default=10,
        help="scenes drawn from --family (default: %(default)s)",
    )
    m.add_argument("--seed", type=SEED, default=0, help="the first scene's seed (default: %(default)s)")
    add_engine(m)
    m.add_argument(
        "--out", type=Path, default=Path("compare-out"), help="output folder (default: %(default)s)"
    )
    m.add_argument(
        "--backend", choices=BACKEND_NAMES, default="pybullet", help="the simulator (default: %(default)s)"
    )
    m.add_argument("--control-hz", type=divides_physics, default=CONTROL_HZ, help=RATE_HELP)
    m.add_argument(
        "--lidar-range",
        type=lidar_range,
        default=LIDAR_RANGE,
        help="the lidar's range, 0.5 to 30 [m] (default: %(default)s)",
    )
    m.add_argument(
        "--max-steps",
        type=int_at_least(1),
        default=None,
        help=f"episode limit in control steps (default: {MAX_EPISODE_S:g} s, {MAX_EPISODE_STEPS} at "
        f"{CONTROL_HZ} Hz)",
    )
    m.add_argument(
        "--no-video",
        action="store_true",
        help="skip the MP4 of each agent on each scene (default: write them)",
    )
    m.add_argument(
        "--bag",
        action="store_true",
        help="also write each episode as a ROS 2 bag, bags/<scene>-<agent>.mcap (default: no bags)",
    )
    m.add_argument(
        "--perturb",
        type=perturbations,
        default=(),
        help="make every scene's map wrong, or its senses and wheels: OP[,OP] (default: none)",
    )
    add_cspace(m)
    add_localize(m)
    add_robot(m)


def main(args) -> int:
    from sim.experiments.compare import CompareOptions, compare  # the simulator, when the command runs

    agents = tuple(a for a in args.agents.split(",") if a)
    if args.localize:  # the map users localise: planned -> planned+loc
        agents = tuple(a + LOCALISED if REGISTRY.get(a) and REGISTRY[a].uses_map else a for a in agents)
    options = dict(
        agents=agents,
        out=args.out,
        backend=args.backend,
        control_hz=args.control_hz,
        lidar_range=args.lidar_range,
        max_steps=args.max_steps,
        perturb=tuple(args.perturb),
        cspace=args.cspace,
        video=not args.no_video,
        bag=args.bag,
        workers=args.workers,
        cluster=args.cluster,
        resume=args.resume,
        robot=args.robot,
    )
    if args.scenes:
        chosen = CompareOptions.of_scenes(args.scenes.split(","), args.seed, **options)
    else:
        chosen = CompareOptions.of_family(args.family, args.episodes, args.seed, **options)
    result = compare(chosen)
    print(result.summary)
    print(
        f"{result.ran} episodes run in {result.wall_s:.1f} s ({result.resumed} resumed, "
        f"{result.errors} errors) on {result.engine}",
        file=sys.stderr,
    )
    return result.exit_code
