"""The Criteria For Selection grid: the lecture's architectures and the agents that stand for them, and what
one run of the table measures (:class:`Grid`: exactly these cells, validated when built). Light on purpose:
the command line reads its defaults.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from planner.errors import UsageError
from planner.generate import FAMILIES
from planner.perturb import parse_ops
from sim.constants import LIDAR_RANGE, LIDAR_RAYS

ARCHITECTURES = (
    ("deliberative", ("planned",)),
    ("reactive", ("bug0", "vfh")),
    ("behavior-based", ("bug1", "bug2", "tangentbug", "subsumption")),
    ("hybrid", ("hybrid",)),
)
"""The lecture's architectures and the agents that stand for them."""


AGENT_ORDER = tuple(a for _, agents in ARCHITECTURES for a in agents)

LOCALISED_AGENTS = ("planned", "hybrid")
"""The map users that ``--localize`` runs a second time, localising on their map (``planned+loc``)."""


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


COMPLICATION_SEEDS = 2
"""Seeds per family of the complication and latency runs by default (every agent's episode there is its
own, and a moving world's episodes are long; the full grid's 5 is ``--complication-seeds 5``) [-]."""


EPISODES = 8
"""Seeds per family by default, so that the default grid fits in about 45 min on two workers
(docs/results.md has the run of 8); the full grid's 20 is ``--episodes 20`` [-]."""


RANGES = (1.0, 2.0)
"""Lidar ranges of the hardware row besides the default 4 m [m]."""


LATENCIES = (0.1, 0.5)
"""Latencies added to every decision [s], run under :data:`LATENCY_UNDER` on the complication seeds."""


LATENCY_UNDER = "dynamic:3,0.3"
"""The complication the latency sweep runs under (moving discs: where being late matters)."""


RAYS = (8, 18)
"""Lidar ray counts of the hardware row besides the default 72 (4 m range, exact map) [-]."""


RANGE_SEEDS = 2
"""Seeds per family of the hardware row's short-range runs by default [-]."""


@dataclass(frozen=True, slots=True)
class Grid:
    """What one ``qfree architectures`` run measures: exactly these cells, and every sentence of
    ``criteria.md`` is said of them."""

    families: tuple[str, ...] = DEFAULT_FAMILIES
    errors: tuple[str, ...] = DEFAULT_ERRORS
    """Map errors of the table (``""``: the exact map), in this order."""
    knowledge: tuple[str, ...] = ("unmapped:0.75",)
    """Map errors run only for ``knowledge.png`` (not in the table)."""
    ranges: tuple[float, ...] = RANGES
    """Lidar ranges of the hardware row besides the standard sensor's (4 m; exact map, the first
    ``range_seeds`` seeds) [m]."""
    rays: tuple[int, ...] = RAYS
    """Lidar ray counts of the hardware row besides the standard sensor's (72 rays of 4 m; exact map, the same
    seeds; not ``enclosed``)."""
    bump: bool = True
    """The hardware row runs the agents that can work with touch alone (Bug0, Bug1, Bug2) with a bump ring
    and no lidar (:mod:`sim.world.bumper`) on the same episodes' worlds (``lidar_rays`` 0)."""
    complications: tuple[str, ...] = COMPLICATIONS
    """Complications beyond the map, with the exact map on the first ``complication_seeds`` seeds."""
    latencies: tuple[float, ...] = LATENCIES
    """Latencies added to every decision, each run under ``latency_under`` on the complication seeds [s]."""
    latency_under: str = LATENCY_UNDER
    episodes: int = EPISODES
    """Seeds per family [-]."""
    complication_seeds: int = COMPLICATION_SEEDS
    """The complications and latencies run on this many first seeds of each family (at most ``episodes``)."""
    range_seeds: int = RANGE_SEEDS
    """The short lidar ranges run on this many first seeds of each family (at most ``episodes``)."""
    seed: int = 0
    backend: str = "pybullet"
    think: str = "model"
    """How deliberation is charged to simulated time (:mod:`sim.episode.think`)."""
    time_limit: str = "theory"
    """``theory``: Bug1, Bug2 and planned end at the limit their bound gives (:mod:`sim.episode.budget`);
    ``fixed``: every agent at ``max_time``."""
    max_time: float | None = None
    """Every episode's limit in simulated time (None: the env's, 300 s) [s]."""
    localize: bool = False
    """Run the map users a second time localising on their map (``planned+loc``, ``hybrid+loc``)."""
    robot: str = "disc"
    """The robot every episode drives (a profile of :data:`sim.world.spec.PROFILES` or a ``.urdf`` file;
    ``disc``: qfree's, in each scene's own shape): its footprint, limits and lidar, whose range and beams are
    the grid's standard sensor (:attr:`lidar_range`, :attr:`lidar_rays`). Each family's scenes are the first
    ``episodes`` it fits (:func:`sim.experiments.rows.drawn`)."""

    @property
    def lidar_range(self) -> float:
        """The standard sensor's range: every cell's but the hardware row's shorter ones [m]."""
        return LIDAR_RANGE if self.robot == "disc" else self._spec().lidar.range_max

    @property
    def lidar_rays(self) -> int:
        """The standard sensor's rays [-]."""
        return LIDAR_RAYS if self.robot == "disc" else self._spec().lidar.beams

    def _spec(self):
        from sim.world.spec import robot_spec

        return robot_spec(self.robot)

    @property
    def architectures(self) -> tuple[tuple[str, tuple[str, ...]], ...]:
        """:data:`ARCHITECTURES`, with each localised agent beside its unlocalised self under ``localize``."""
        if not self.localize:
            return ARCHITECTURES
        return tuple(
            (arch, tuple(b for a in agents for b in ((a, a + "+loc") if a in LOCALISED_AGENTS else (a,))))
            for arch, agents in ARCHITECTURES
        )

    @property
    def agents(self) -> tuple[str, ...]:
        """The grid's agents, in the table's order."""
        return tuple(a for _, agents in self.architectures for a in agents)

    def __post_init__(self) -> None:  # noqa: C901 (a validator: each branch one check and its error)
        if not self.families:
            raise UsageError("qfree architectures: --families: name at least one family")
        for f in self.families:
            if f not in FAMILIES:
                known = ", ".join(FAMILIES)
                raise UsageError(
                    f"qfree architectures: --families: unknown family {f!r} (choose from {known})"
                )
        for option, items in (
            ("--errors", self.errors),
            ("--knowledge", self.knowledge),
            ("--complications", self.complications),
        ):
            for e in items:
                if e:
                    parse_ops(e, option)
            twice = [e for k, e in enumerate(items) if e in items[:k]]
            if twice:
                raise UsageError(f"qfree architectures: {option}: {twice[0] or 'none'} is named twice")
        if self.robot != "disc":
            try:
                self._spec()
            except ValueError as exc:
                raise UsageError(f"qfree architectures: --robot: {exc}") from None
            if self.bump:
                raise UsageError(
                    f"qfree architectures: --robot {self.robot}: the bump ring is qfree's disc's "
                    "(add --no-bump)"
                )
        for r in self.ranges:
            if not 0.5 <= r <= 30.0 or r == self.lidar_range:
                raise UsageError(
                    "qfree architectures: --ranges: each is 0.5 to 30 m and not the standard "
                    f"{self.lidar_range:g} m, got {r:g}"
                )
        from sim.episode.config import MAX_LIDAR_RAYS, MIN_LIDAR_RAYS

        for n in self.rays:
            if isinstance(n, bool) or not isinstance(n, int) or not MIN_LIDAR_RAYS <= n <= MAX_LIDAR_RAYS:
                raise UsageError(
                    f"qfree architectures: --rays: each a whole number of {MIN_LIDAR_RAYS} to "
                    f"{MAX_LIDAR_RAYS}, got {n!r}"
                )
            if n == self.lidar_rays:
                raise UsageError(f"qfree architectures: --rays: {n} is the standard sensor's, run anyway")
        if len(set(self.rays)) != len(self.rays):
            raise UsageError("qfree architectures: --rays: a ray count is named twice")
        from sim.episode.think import MAX_LATENCY, THINK_MODES

        if self.think not in THINK_MODES:
            raise UsageError(
                f"qfree architectures: --think: one of {', '.join(THINK_MODES)}, got {self.think!r}"
            )
        for v in self.latencies:
            if not 0.0 < v <= MAX_LATENCY:
                raise UsageError(
                    f"qfree architectures: --latencies: each above 0 and at most {MAX_LATENCY:g} s, got {v:g}"
                )
        if len(set(self.latencies)) != len(self.latencies):
            raise UsageError("qfree architectures: --latencies: a latency is named twice")
        if self.latencies and self.think == "none":
            raise UsageError(
                "qfree architectures: --latencies: a latency needs thinking charged (--think model or "
                "measured); add --latencies none"
            )
        parse_ops(self.latency_under, "--latency-under")
        from sim.episode.config import TIME_LIMITS

        if self.time_limit not in TIME_LIMITS:
            raise UsageError(
                f"qfree architectures: --time-limit: one of {', '.join(TIME_LIMITS)}, got {self.time_limit!r}"
            )
        if self.max_time is not None and not (
            math.isfinite(self.max_time) and 1.0 <= self.max_time <= 3600.0
        ):
            raise UsageError(f"qfree architectures: --max-time: 1 to 3600 s, got {self.max_time:g}")
        if self.episodes < 1:
            raise UsageError(f"qfree architectures: --episodes: at least 1, got {self.episodes}")
        for option, n in (
            ("--complication-seeds", self.complication_seeds),
            ("--range-seeds", self.range_seeds),
        ):
            if n < 1:
                raise UsageError(f"qfree architectures: {option}: at least 1, got {n}")
        # the first seeds of the grid's seeds: at most all of them
        object.__setattr__(self, "complication_seeds", min(self.complication_seeds, self.episodes))
        object.__setattr__(self, "range_seeds", min(self.range_seeds, self.episodes))

    def command(self) -> str:
        """The command line that runs this grid."""

        def listed(values, sep=";") -> str:
            return sep.join(v or "none" for v in values) or "none"

        ranges = ",".join(f"{r:g}" for r in self.ranges) or "none"
        rays = ",".join(str(n) for n in self.rays) or "none"
        latencies = ",".join(f"{v:g}" for v in self.latencies) or "none"
        return (
            f'qfree architectures --out DIR --families {",".join(self.families)} --errors "'
            f'{listed(self.errors)}" --knowledge "{listed(self.knowledge)}" --ranges {ranges} --rays {rays} '
            f'--complications "{listed(self.complications)}" --episodes {self.episodes} --complication-seeds '
            f"{self.complication_seeds} --range-seeds {self.range_seeds} --seed {self.seed} "
            f"--latencies {latencies} --backend {self.backend} --think {self.think} "
            f"--time-limit {self.time_limit}"
            + ("" if self.bump else " --no-bump")
            + ("" if self.max_time is None else f" --max-time {self.max_time:g}")
            + (" --localize" if self.localize else "")
            + ("" if self.robot == "disc" else f" --robot {self.robot}")
        )


def seeds_said(n: int) -> str:
    return "the first seed" if n == 1 else f"the first {n} seeds"


def knowledge_levels(grid: Grid) -> list[tuple[str, float]]:
    """The map errors of the grid that are levels of map knowledge, with the fraction of obstacles known."""
    ran = {*grid.errors, *grid.knowledge}
    return [(e, known) for e, known in KNOWLEDGE if e in ran]


COMPLICATIONS_GRID = {
    "errors": ("", "jitter:0.05", "shift:0.2", "rotate:3"),
    "knowledge": (),
    "ranges": (),
    "rays": (),
    "bump": False,
    "latencies": (),
    "complications": (
        "dynamic:3,0.1",
        "dynamic:3,0.3",
        "dynamic:3,0.6",
        "wheel_noise:0.05",
        "delay:0.2",
        "actuation:0.1",
        "odom:0.05",
        "lidar_noise:0.02,0.05",
        "dynamic:3,0.3,lidar_noise:0.02,0.05,odom:0.05,unmapped:0.25",
    ),
    "episodes": 2,
    "complication_seeds": 2,
    "localize": True,
}
"""``--preset complications``: the complications the default grid leaves out, run apart from it: map errors
that displace the map's obstacles (vertex jitter of 5 cm, a shift of 20 cm, a turn of 3 degrees about the
map's centre), moving discs at 0.1, 0.3 and 0.6 m/s, per-step wheel noise, commands 0.2 s late, the
default grid's four, and all of moving discs, lidar noise, odometry drift and an unmapped obstacle in one
cell, with the localised map users beside the others."""


PRESETS = {"default": {}, "complications": COMPLICATIONS_GRID}
"""The grids ``qfree architectures --preset`` names: a preset's values stand where an option is not given."""
