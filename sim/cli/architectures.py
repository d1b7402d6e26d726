"""``qfree architectures``: the lecture's Criteria For Selection table, measured on a grid of scene families,
map errors and complications (:func:`sim.experiments.architectures.architectures`)."""

from __future__ import annotations

import math
import sys
from pathlib import Path

from planner.errors import UsageError
from sim.cli.args import SEED, add_robot, cluster_address, int_at_least
from sim.constants import BACKEND_NAMES
from sim.episode.think import THINK_MODES
from sim.experiments.grid import PRESETS, Grid


def add(sub) -> None:
    a = sub.add_parser("architectures", help="the lecture's Criteria For Selection table, measured")
    a.set_defaults(handler=main)
    default = Grid()
    a.add_argument(
        "--out", type=Path, required=True, help="folder for criteria.md, episodes.csv, ... (required)"
    )
    _grid_options(a, default)
    _seed_options(a, default)
    _run_options(a, default)


def _grid_options(a, default: Grid) -> None:
    """What the grid holds: families, map errors, knowledge levels, sensors, complications, the preset."""
    a.add_argument(
        "--families",
        default=",".join(default.families),
        help="scene families, ','-separated (default: %(default)s)",
    )
    a.add_argument(
        "--errors",
        default=None,
        help=("map errors of the table, ';'-separated, none: the exact map (default: {})").format(
            ";".join(e or "none" for e in default.errors)
        ),
    )
    a.add_argument(
        "--knowledge",
        default=None,
        help=("map errors run only for knowledge.png, ';'-separated, or none (default: {})").format(
            ";".join(default.knowledge)
        ),
    )
    a.add_argument(
        "--ranges",
        default=None,
        help=(
            "lidar ranges [m] besides the standard sensor's (4 m; --robot: its lidar's), exact map, first "
            "--range-seeds seeds; ','-separated, or none "
            "(default: {})"
        ).format(",".join(f"{r:g}" for r in default.ranges)),
    )
    a.add_argument(
        "--complications",
        default=None,
        help=(
            "complications with the exact map on the first --complication-seeds seeds of each family, "
            "';'-separated, or none (default: {})"
        ).format(";".join(default.complications)),
    )
    a.add_argument(
        "--rays",
        default=None,
        help=(
            "lidar ray counts besides the standard sensor's (72 of 4 m; --robot: its lidar's), exact map, "
            "first --range-seeds seeds; ','-separated, or none "
            "(default: {})"
        ).format(",".join(str(n) for n in default.rays)),
    )
    a.add_argument(
        "--no-bump",
        action="store_true",
        help="leave out the hardware row's bump-ring runs of Bug0, Bug1 and Bug2 (no lidar: contact switches "
        "only; default: run them on the first --range-seeds seeds, exact map)",
    )
    add_robot(a)  # a profile's lidar is the standard sensor; the bump ring (the disc's) is left out
    a.add_argument(
        "--preset",
        choices=tuple(PRESETS),
        default="default",
        help="complications: the complications the default grid leaves out (map displacements, mover "
        "speeds, wheel noise, delay, a combined cell; with --localize), run apart; an option given stands "
        "over the preset's value (default: %(default)s)",
    )


def _seed_options(a, default: Grid) -> None:
    """How many seeds each part of the grid runs on, and the latencies run on the first ones."""
    a.add_argument(
        "--episodes",
        type=int_at_least(1),
        default=None,
        help=f"seeds per family (default: {default.episodes})",
    )
    for option, n, what in (
        ("--complication-seeds", default.complication_seeds, "the complications and latencies"),
        ("--range-seeds", default.range_seeds, "the short lidar ranges"),
    ):
        a.add_argument(
            option,
            type=int_at_least(1),
            default=None,
            help=f"{what} run on this many first seeds of each family, at most --episodes (default: "
            f"{n}; the full grid: 5 with --episodes 20)",
        )
    a.add_argument(
        "--latencies",
        default=None,
        help=(
            f"latencies [s] added to every decision, run under {default.latency_under} on the first "
            "--complication-seeds seeds; ','-separated, or none (default: {})"
        ).format(",".join(f"{v:g}" for v in default.latencies)),
    )


def _run_options(a, default: Grid) -> None:
    """How the episodes run: thinking charged, time limits, localisation, seed, engine, resume, backend."""
    a.add_argument(
        "--think",
        choices=THINK_MODES,
        default=default.think,
        help="charge deliberation to simulated time: by the counted-work model (deterministic), by the "
        "wall clock, or not at all (default: %(default)s)",
    )
    a.add_argument(
        "--time-limit",
        choices=("theory", "fixed"),
        default=default.time_limit,
        help="theory: Bug1, Bug2 and planned end where their path bound says they must have finished; fixed: "
        "every agent at --max-time (default: %(default)s)",
    )
    a.add_argument(
        "--max-time",
        type=float,
        default=None,
        help="every episode's limit in simulated seconds (default: the env's, 300 s)",
    )
    a.add_argument(
        "--localize",
        action="store_true",
        help="run planned and hybrid a second time localising on their map (columns planned+loc, "
        "hybrid+loc; default: odometry only)",
    )
    a.add_argument("--seed", type=SEED, default=default.seed, help="the first seed (default: %(default)s)")
    a.add_argument(
        "--workers", type=int_at_least(1), default=2, help="worker processes (default: %(default)s)"
    )
    a.add_argument(
        "--cluster",
        type=cluster_address,
        default=None,
        help='run on Dask (pip install ".[cluster]" in qfree\'s folder; every worker must run the same '
        "qfree): local:K starts K workers here, tcp://HOST:8786 uses a running scheduler (--workers is then "
        "unused; default: the pool of --workers)",
    )
    a.add_argument(
        "--resume",
        action="store_true",
        help="keep the episodes an interrupted run of the same grid left in --out, run the rest "
        "(default: off)",
    )
    a.add_argument(
        "--backend",
        choices=BACKEND_NAMES,
        default=default.backend,
        help="the simulator (default: %(default)s)",
    )


def listed(text: str, option: str) -> tuple[str, ...]:
    """A ';'-separated list of perturbations; ``none`` alone empties it, and in ``--errors`` ``none`` (or
    ``exact``) is the exact map."""
    items = tuple(t.strip() for t in text.split(";"))
    if option == "--errors":
        return tuple("" if t in ("", "none", "exact") else t for t in items)
    return tuple(t for t in items if t and t != "none")


def ranges(text: str, option: str = "--ranges", unit: str = "m") -> tuple[float, ...]:
    """``--ranges`` (lidar ranges [m]) or ``--latencies`` [s]: numbers, ','-separated, or none."""
    if text.strip() in ("", "none"):
        return ()
    out = []
    for part in text.split(","):
        try:
            v = float(part)
        except ValueError:
            raise UsageError(
                f"qfree architectures: {option}: expected numbers [{unit}], got {part!r}"
            ) from None
        if not math.isfinite(v):
            raise UsageError(f"qfree architectures: {option}: expected finite numbers [{unit}], got {part!r}")
        out.append(v)
    return tuple(out)


def rays(text: str) -> tuple[int, ...]:
    """``--rays``: whole numbers, ','-separated, or none."""
    if text.strip() in ("", "none"):
        return ()
    out = []
    for part in text.split(","):
        try:
            out.append(int(part))
        except ValueError:
            raise UsageError(f"qfree architectures: --rays: expected whole numbers, got {part!r}") from None
    return tuple(out)


def grid_of(args) -> Grid:
    """The grid the parsed options name: each option given, else its ``--preset``'s value, else the default
    grid's."""
    preset, default = PRESETS[args.preset], Grid()

    def pick(key: str, text, parse):
        """The option's value if given, else the preset's, else the default grid's."""
        if text is not None:
            return parse(text)
        return preset.get(key, getattr(default, key))

    return Grid(
        families=tuple(f for f in args.families.split(",") if f),
        errors=pick("errors", args.errors, lambda t: listed(t, "--errors")),
        knowledge=pick("knowledge", args.knowledge, lambda t: listed(t, "--knowledge")),
        ranges=pick("ranges", args.ranges, ranges),
        rays=pick("rays", args.rays, rays),
        latencies=pick("latencies", args.latencies, lambda t: ranges(t, "--latencies", "s")),
        complications=pick("complications", args.complications, lambda t: listed(t, "--complications")),
        episodes=pick("episodes", args.episodes, int),
        complication_seeds=pick("complication_seeds", args.complication_seeds, int),
        range_seeds=pick("range_seeds", args.range_seeds, int),
        seed=args.seed,
        backend=args.backend,
        think=args.think,
        max_time=args.max_time,
        time_limit=args.time_limit,
        localize=args.localize or preset.get("localize", False),
        bump=not args.no_bump and preset.get("bump", True) and args.robot == "disc",
        robot=args.robot,
    )


def main(args) -> int:
    grid = grid_of(args)
    from sim.experiments.architectures import architectures  # the simulator, when a grid runs

    result = architectures(grid, args.out, args.workers, args.cluster, args.resume)
    print(result.table)
    resumed = f", {result.episodes - result.ran} resumed" if result.ran < result.episodes else ""
    print(
        f"{result.episodes} episodes ({len(result.cells)} grid cells{resumed}) in "
        f"{result.wall_s / 60:.1f} min on {result.engine}",
        file=sys.stderr,
    )
    return 0
