"""``qfree architectures``: the lecture's Criteria For Selection table, measured on a grid of scene families,
map errors and complications (:func:`sim.experiments.architectures.architectures`)."""

from __future__ import annotations

import sys
from pathlib import Path

from planner.errors import UsageError
from sim.cli.args import SEED, int_at_least
from sim.constants import BACKEND_NAMES
from sim.experiments.grid import COMPLICATION_SEEDS, RANGE_SEEDS, Grid


def add(sub) -> None:
    a = sub.add_parser("architectures", help="the lecture's Criteria For Selection table, measured")
    a.set_defaults(handler=main)
    default = Grid()
    a.add_argument(
        "--out", type=Path, required=True, help="folder for criteria.md, episodes.csv, ... (required)"
    )
    a.add_argument(
        "--families",
        default=",".join(default.families),
        help="scene families, ','-separated (default: %(default)s)",
    )
    a.add_argument(
        "--errors",
        default=";".join(e or "none" for e in default.errors),
        help="map errors of the table, ';'-separated, none: the exact map (default: %(default)s)",
    )
    a.add_argument(
        "--knowledge",
        default=";".join(default.knowledge),
        help="map errors run only for knowledge.png, ';'-separated, or none (default: %(default)s)",
    )
    a.add_argument(
        "--ranges",
        default=",".join(f"{r:g}" for r in default.ranges),
        help=f"lidar ranges [m] besides 4 m, exact map, first {RANGE_SEEDS} seeds; ','-separated, or none "
        "(default: %(default)s)",
    )
    a.add_argument(
        "--complications",
        default=";".join(default.complications),
        help=f"complications with the exact map on the first {COMPLICATION_SEEDS} seeds of each family, "
        "';'-separated, or none (default: %(default)s)",
    )
    a.add_argument(
        "--episodes",
        type=int_at_least(1),
        default=default.episodes,
        help="seeds per family (default: %(default)s)",
    )
    a.add_argument("--seed", type=SEED, default=default.seed, help="the first seed (default: %(default)s)")
    a.add_argument(
        "--workers", type=int_at_least(1), default=2, help="worker processes (default: %(default)s)"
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


def ranges(text: str) -> tuple[float, ...]:
    """``--ranges``: lidar ranges [m], ','-separated, or none."""
    if text.strip() in ("", "none"):
        return ()
    out = []
    for part in text.split(","):
        try:
            out.append(float(part))
        except ValueError:
            raise UsageError(f"qfree architectures: --ranges: expected numbers [m], got {part!r}") from None
    return tuple(out)


def main(args) -> int:
    grid = Grid(
        families=tuple(f for f in args.families.split(",") if f),
        errors=listed(args.errors, "--errors"),
        knowledge=listed(args.knowledge, "--knowledge"),
        ranges=ranges(args.ranges),
        complications=listed(args.complications, "--complications"),
        episodes=args.episodes,
        seed=args.seed,
        backend=args.backend,
    )
    from sim.experiments.architectures import architectures  # the simulator, when a grid runs

    result = architectures(grid, args.out, args.workers)
    print(result.table)
    print(
        f"{result.episodes} episodes ({len(result.rows)} grid cells) in {result.wall_s / 60:.1f} min on "
        f"{args.workers} workers",
        file=sys.stderr,
    )
    return 0
