"""The agent protocol, its configuration, and the one registry of agents.

An agent is reset with the first observation and what it is given (:class:`Given`: the map, for an agent that
uses one), then asked for an action every control step. It reports its :attr:`Agent.status`, an
:class:`~sim.constants.Outcome`: ``running``, or what it declares (``loop``, ``declared_unreachable``,
``no_path``, ``blocked``); the episode ends it on ``success``, ``collision`` or ``timeout``. The CLI,
``qfree compare``, the env's docs and the tests read the registry
(:data:`REGISTRY`); adding an agent is one decorated class.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from typing import Protocol, runtime_checkable

import numpy as np

from planner.plan import DISC_CSPACE
from planner.scene import DEFAULT_ROBOT_RADIUS, Scene
from sim.constants import COMMAND_OMEGA, COMMAND_SPEED, LIDAR_RANGE, LIDAR_RAYS, Outcome
from sim.control.pursuit import PursuitConfig


@dataclass(frozen=True, slots=True)
class Given:
    """What an agent is given at reset besides the observation: the map (``None`` for a reactive agent) and
    the episode's seed (for an agent that draws at random)."""

    map: Scene | None = None
    seed: int = 0


@dataclass(frozen=True, slots=True)
class AgentConfig:
    """What an agent knows of its body and sensor, and every gain and distance of its behaviour.

    A sweep can vary any field (``AgentConfig.with_overrides``); the defaults are the measured ones in the
    README.
    """

    # body and sensor (set from the env by the episode)
    radius: float = DEFAULT_ROBOT_RADIUS
    """Robot radius [m] (a footprint robot's circumscribed radius)."""
    footprint: tuple[tuple[float, float], ...] | None = None
    """A polygon robot's footprint in its frame (None: a disc of ``radius``)."""
    angles: tuple[float, ...] = tuple(np.arange(LIDAR_RAYS) * (2 * math.pi / LIDAR_RAYS))
    """Lidar ray bearings in the robot frame [rad]."""
    range_max: float = LIDAR_RANGE
    """Lidar range [m]."""
    sensor: str = "lidar"
    """``lidar``, or ``bump``: ``angles`` are a bump ring's switches, and a value short of ``range_max`` is a
    closed one (:mod:`sim.world.bumper`)."""
    max_speed: float = COMMAND_SPEED
    """Speed at action +1 [m/s]."""
    max_omega: float = COMMAND_OMEGA
    """Turn rate at action +1 [rad/s]."""
    dt: float = 0.1
    """Control period [s]."""
    goal_tolerance: float = 0.1
    """The agent declares its arrival when it believes itself this near the goal (the env's tolerance) [m]."""
    goal_heading: float | None = None
    """... and, for a footprint robot whose scene gives one, facing this heading [rad] (None: any)."""
    heading_tolerance: float = 0.05
    """... within this [rad]."""
    # the planned agent
    cspace: str = DISC_CSPACE
    """How the planned agent draws its map's C-obstacles: ``polygonal`` or ``exact`` (:mod:`planner.arcs`)."""
    controller: str = "regulated"
    """Path tracker of the planned agent: ``regulated`` or ``plain`` pure pursuit."""
    pursuit: PursuitConfig | None = None
    """The tracker's tunables (None: the controller's defaults, with ``max_speed`` and ``max_omega``)."""
    blocked_s: float = 3.0
    """The planned agent declares ``blocked`` after its path has been blocked this long [s]."""
    map_explains: float = 0.03
    """The planned agent: a sensed point this near an obstacle or wall of its map is that obstacle, which
    its map's own check answers for; only the others (what the map lacks) are kept clear of [m]."""
    # the hybrid agent
    sense_pad: float = 0.03
    """Sensed returns the map does not explain become obstacles this thick about them [m]."""
    explained: float = 0.15
    """A return this near a map obstacle or wall is that obstacle [m]."""
    lookahead_check: float = 2.5
    """The path this far ahead is checked against what is sensed: blocked means replan [m]."""
    retry_s: float = 3.0
    """In boundary following, the hybrid agent retries its planner this often [s]."""
    # reactive motion
    cruise: float = 0.3
    """Reactive agents' speed [m/s]."""
    heading_gain: float = 2.5
    """Turn rate per radian of heading error when driving to a point [1/s]."""
    steer_gain: float = 3.0
    """Turn rate per radian of heading error when steering round sensed points [1/s]."""
    approach: float = 0.4
    """Driving to a point slows down over this last distance [m]."""
    body_margin: float = 0.03
    """Clearance the body keeps from every sensed point when it moves [m]."""
    steer_ahead: float = 0.08
    """How far ahead a candidate heading is tested for that clearance [m]."""
    goal_reach: float = 1.0
    """A goal this near, with a straight line to it that the body fits along, is driven to directly [m]."""
    # the vector field histogram
    vfh_window: float = 2.0
    """VFH counts returns within this range [m]."""
    vfh_threshold: float = 1.0
    """A sector whose smoothed density falls below this becomes free (VFH+'s tau_low) [-]."""
    vfh_threshold_high: float = 2.0
    """A sector whose smoothed density rises above this becomes blocked (tau_high); between the two it keeps
    its state [-]."""
    vfh_weights: tuple[float, float, float] = (5.0, 2.0, 2.0)
    """VFH+'s cost weights mu1, mu2, mu3 on a candidate's angle from the goal, from the robot's heading and
    from the last chosen direction (the paper's goal-oriented set, mu1 > mu2 + mu3) [-]."""
    vfh_stall_s: float = 5.0
    """VFH stops with ``loop`` after this long without forward motion [s]."""
    vfh_cycle_s: float = 10.0
    """VFH stops with ``loop`` when its state repeats at least this long after [s]."""
    vfh_smoothing: int = 2
    """Half-width l of VFH's smoothing window [sectors]."""
    vfh_wide: int = 18
    """A valley wider than this is wide (the paper's s_max) [sectors]."""
    vfh_slow: float = 3.0
    """The density ahead at which VFH stops (h_m) [-]."""
    # the doubling search
    search_unit: float = 1.2
    """The doubling agent's first excursion along the wall, u; then 2u the other way, 4u, ... [m]."""
    search_speed: float = 0.5
    """The doubling agent's speed along the wall [m/s]."""
    # the scan
    pass_margin: float = 0.08
    """Clearance each side the robot keeps when it passes between two boundaries [m]."""
    spacing: float = 0.08
    """Neighbouring lidar returns are joined into the scan polygon with points this dense [m]."""
    # boundary following
    follow_distance: float = 0.42
    """Boundary following keeps the closest followed point this far from the centre [m]."""
    follow_gain: float = 2.5
    """Heading correction per metre of following-distance error [rad/m]."""
    track_radius: float = 0.5
    """The followed point is the return nearest the previous one within this distance [m]."""
    hit_repeat: float = 0.3
    """Bug0: a hit this near an earlier hit point is a loop [m]."""
    leave_after: float = 0.3
    """Bug0 and Bug2 leave a boundary only after following it this far [m]."""
    # closing a loop around a boundary
    anchor_s: float = 0.3
    """The loop is closed at the point this far along the boundary from the hit point [m]."""
    loop_away: float = 0.35
    """The robot must have gone this far from the anchor before it can be back at it [m]."""
    loop_near: float = 0.2
    """Back at the anchor means within this distance [m]..."""
    loop_min: float = 1.0
    """...after walking at least this far past it [m]."""
    best_near: float = 0.15
    """Bug1 is at its best point within this distance [m]."""
    improve: float = 0.1
    """Bug2 leaves at an M-line point this much closer to the goal than the hit point [m]."""
    mline_near: float = 0.02
    """Bug2 is on the M-line within this distance [m]."""
    # TangentBug
    directions: int = 180
    """TangentBug evaluates the free-corridor length at this many world-fixed directions [-]."""
    jump: float = 0.4
    """A rise of the free length between neighbouring directions this big is a discontinuity [m]."""
    h_slack: float = 0.2
    """Rise of the heuristic tolerated before a local minimum is declared [m]."""
    switch: float = 0.3
    """A node on the other side of the goal ray must beat the current side by this much [m]."""
    stall_s: float = 4.0
    """Motion to goal that has not translated for this long is a local minimum too [s]."""
    leave: float = 0.1
    """TangentBug leaves the boundary once d_reach is this much below d_followed [m]."""

    @property
    def side_clearance(self) -> float:
        """Half-width of the corridor that must be free ahead: the radius plus the passing margin [m]."""
        return self.radius + self.pass_margin

    @property
    def passing(self) -> float:
        """The robot passes between two boundaries this far apart or more [m]."""
        return 2 * self.side_clearance

    def with_overrides(self, overrides: dict) -> AgentConfig:
        """A copy with some fields changed; an unknown field or a value of the wrong kind is a ValueError."""
        known = {f.name: f for f in fields(self)}
        clean = {}
        for k, v in overrides.items():
            if k not in known:
                raise ValueError(f"unknown agent setting {k!r} (known: {', '.join(sorted(known))})")
            want = PursuitConfig if k == "pursuit" else type(getattr(self, k))
            if k == "pursuit" and v is None:
                clean[k] = v
                continue
            if want is float and isinstance(v, int) and not isinstance(v, bool):
                v = float(v)
            if not isinstance(v, want) or isinstance(v, bool) and want is not bool:
                raise ValueError(f"agent setting {k}: expected {want.__name__}, got {v!r}")
            if isinstance(v, float) and not math.isfinite(v):
                raise ValueError(f"agent setting {k}: expected a finite number, got {v!r}")
            clean[k] = v
        return replace(self, **clean)


@runtime_checkable
class Agent(Protocol):
    """What the episode loop needs of an agent."""

    name: str
    status: Outcome
    hits: list[tuple[float, float]]
    """Hit points (world) where boundary following began."""
    walked: list[tuple[float, float]]
    """Boundary points followed (world, one per step of following): the Bug bounds count their obstacles."""

    def reset(self, obs: dict, given: Given) -> None: ...

    def act(self, obs: dict) -> np.ndarray: ...


def believes_arrived(obs: dict, cfg: AgentConfig) -> bool:
    """Whether the observation's pose (the odometry: the agent's estimate unless it localises) is within
    ``cfg.goal_tolerance`` of the goal, facing ``cfg.goal_heading`` if there is one. With exact odometry it
    is the env's own test of the true pose, number for number."""
    if float(obs["goal"][0]) > cfg.goal_tolerance:
        return False
    h = cfg.goal_heading
    return h is None or abs(math.remainder(float(obs["pose"][2]) - h, 2 * math.pi)) <= cfg.heading_tolerance


class AgentBase:
    """Shared state and helpers of the bundled agents (optional: the protocol is the contract)."""

    name = "agent"

    def __init__(self, cfg: AgentConfig = AgentConfig()) -> None:
        self.cfg = cfg
        self.status = Outcome.RUNNING
        self.hits: list[tuple[float, float]] = []
        self.walked: list[tuple[float, float]] = []

    def reset(self, obs: dict, given: Given) -> None:
        self.status = Outcome.RUNNING
        self.hits = []
        self.walked = []
        x, y, th = obs["pose"]
        d, b = obs["goal"]
        self.goal = np.array([x + d * math.cos(th + b), y + d * math.sin(th + b)])
        self.start = np.array([x, y])

    def arrived(self, obs: dict) -> bool:
        """The agent's declaration that it has arrived, from its own estimate of its pose (the episode loop
        asks after every step; an agent that keeps its own estimate answers from it)."""
        return believes_arrived(obs, self.cfg)

    def action(self, v: float, omega: float) -> np.ndarray:
        """(v, omega) as the env's normalised action."""
        c = self.cfg
        return np.array([np.clip(v / c.max_speed, -1, 1), np.clip(omega / c.max_omega, -1, 1)], np.float32)


@dataclass(frozen=True, slots=True)
class AgentSpec:
    name: str
    factory: Callable[[AgentConfig], Agent]
    uses_map: bool
    """Given the map at reset (a map-using agent); a reactive agent is given nothing but observations."""
    summary: str = ""
    order: int = field(default=0, compare=False)
    footprints: bool = False
    """Drives a polygon footprint robot (``robot.footprint``); the others keep their distances from a disc."""
    touch: bool = False
    """Works with a bump ring alone (``sensor="bump"``: contact switches, no lidar)."""


REGISTRY: dict[str, AgentSpec] = {}
"""Every agent by name, in its ``order`` (the order of tables and charts)."""


def register(
    name: str, *, uses_map: bool = False, order: int = 100, footprints: bool = False, touch: bool = False
):
    """Class decorator: add an agent class to :data:`REGISTRY` under ``name`` (``order`` places it in
    tables and charts; ties keep registration order; ``touch``: it works with a bump ring alone)."""

    def add(cls):
        if name in REGISTRY:
            raise ValueError(f"agent {name!r} is registered twice")
        doc = (cls.__doc__ or "").strip().splitlines()
        cls.name = name
        REGISTRY[name] = AgentSpec(name, cls, uses_map, doc[0] if doc else "", order, footprints, touch)
        ordered = sorted(REGISTRY.values(), key=lambda a: a.order)  # sorted() is stable
        REGISTRY.clear()
        REGISTRY.update((a.name, a) for a in ordered)
        return cls

    return add


def agent_names() -> tuple[str, ...]:
    return tuple(REGISTRY)


LOCALISED = "+loc"
"""The suffix that names a map-using agent run with the localiser (``planned+loc``)."""


def split_localised(name: str) -> tuple[str, bool]:
    """``planned+loc`` -> (``planned``, True); ``planned`` -> (``planned``, False)."""
    return (name[: -len(LOCALISED)], True) if name.endswith(LOCALISED) else (name, False)


def localised_problem(name: str) -> str | None:
    """Why ``name`` (an agent, perhaps with :data:`LOCALISED`) names no agent to run, or None."""
    base, loc = split_localised(name)
    if base not in REGISTRY:
        named = ", ".join([*REGISTRY, *(a + LOCALISED for a, s in REGISTRY.items() if s.uses_map)])
        return f"unknown agent {name!r} (choose from {named})"
    if loc and not REGISTRY[base].uses_map:
        using = ", ".join(a for a, s in REGISTRY.items() if s.uses_map)
        return f"agent {base} has no map to localise against (only {using} take {LOCALISED})"
    return None


def agent_rank(name: str) -> tuple[int, bool]:
    """Where ``name`` sorts among the agents: the registry's order, a localised agent after its plain self."""
    base, loc = split_localised(name)
    return list(REGISTRY).index(base), loc


def make_agent(name: str, cfg: AgentConfig = AgentConfig()) -> Agent:
    if name not in REGISTRY:
        raise ValueError(f"unknown agent {name!r} (choose from {', '.join(REGISTRY)})")
    return REGISTRY[name].factory(cfg)


def footprint_problem(scene: Scene, agents) -> str | None:
    """Why one of ``agents`` (names) cannot drive the scene's footprint robot, in one line, or None (a disc,
    or agents that drive footprints: :attr:`AgentSpec.footprints`)."""
    if scene.footprint is None:
        return None
    refused = [a for a in agents or () if a in REGISTRY and not REGISTRY[a].footprints]
    if not refused:
        return None
    able = ", ".join(a for a, spec in REGISTRY.items() if spec.footprints)
    return (
        f"{scene.source}: robot.footprint: agent {refused[0]} keeps its distances from a disc robot; "
        f"a footprint robot is driven by {able} only"
    )
