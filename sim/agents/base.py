"""The agent protocol, the body an agent is given, and the one registry of agents.

An agent is reset with the first observation and what it is given (:class:`Given`: the map, for an agent that
uses one), then asked for an action every control step. It reports its :attr:`Agent.status`, an
:class:`~sim.constants.Outcome`: ``running``, or what it declares (``loop``, ``declared_unreachable``,
``no_path``, ``blocked``); the episode ends it on ``success``, ``collision`` or ``timeout``. The CLI,
``qfree compare``, the env's docs and the tests read the registry
(:data:`REGISTRY`); adding an agent is one decorated class. An agent is made with an
:class:`~sim.agents.config.AgentConfig`: its :class:`Body` and the gains of every behaviour, each group beside
the code that reads it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from planner.scene import DEFAULT_ROBOT_RADIUS, Scene
from sim.constants import COMMAND_OMEGA, COMMAND_SPEED, LIDAR_RANGE, LIDAR_RAYS, Outcome

if TYPE_CHECKING:
    from sim.agents.config import AgentConfig


@dataclass(frozen=True, slots=True)
class Given:
    """What an agent is given at reset besides the observation: the map (``None`` for a reactive agent) and
    the episode's seed (for an agent that draws at random)."""

    map: Scene | None = None
    seed: int = 0


@dataclass(frozen=True, slots=True)
class Body:
    """What an agent knows of its body, its sensor and its rates: set from the env by the episode, the same
    for every agent (each agent's gains are its own configuration, beside it: :class:`AgentConfig`)."""

    radius: float = DEFAULT_ROBOT_RADIUS
    """Robot radius [m] (a footprint robot's circumscribed radius)."""
    footprint: tuple[tuple[float, float], ...] | None = None
    """A polygon robot's footprint in its frame (None: a disc of ``radius``)."""
    angles: tuple[float, ...] = tuple(np.arange(LIDAR_RAYS) * (2 * math.pi / LIDAR_RAYS))
    """Lidar ray bearings in the robot frame [rad]."""
    range_max: float = LIDAR_RANGE
    """Lidar range [m]."""
    lidar_mount: tuple[float, float] = (0.0, 0.0)
    """Where the lidar's rays start on the base, (x forward, y left) [m]: a range is measured from here."""
    sensor: str = "lidar"
    """``lidar``, or ``bump``: ``angles`` are a bump ring's switches, and a value short of ``range_max`` is a
    closed one (:mod:`sim.world.bumper`)."""
    max_speed: float = COMMAND_SPEED
    """Speed at action +1 [m/s]."""
    max_omega: float = COMMAND_OMEGA
    """Turn rate at action +1 [rad/s]."""
    max_accel: float | None = None
    """The robot's acceleration limit, the rate its speed may fall at too [m/s^2] (None: the wheels follow a
    command at once)."""
    dt: float = 0.1
    """Control period [s]."""
    goal_tolerance: float = 0.1
    """The agent declares its arrival when it believes itself this near the goal (the env's tolerance) [m]."""
    goal_heading: float | None = None
    """... and, for a footprint robot whose scene gives one, facing this heading [rad] (None: any)."""
    heading_tolerance: float = 0.05
    """... within this [rad]."""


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


def believes_arrived(obs: dict, body: Body) -> bool:
    """Whether the observation's pose (the odometry: the agent's estimate unless it localises) is within
    ``body.goal_tolerance`` of the goal, facing ``body.goal_heading`` if there is one. With exact odometry it
    is the env's own test of the true pose, number for number."""
    if float(obs["goal"][0]) > body.goal_tolerance:
        return False
    h = body.goal_heading
    return h is None or abs(math.remainder(float(obs["pose"][2]) - h, 2 * math.pi)) <= body.heading_tolerance


def stopping_time(body: Body, v: float) -> float:
    """How long a command of speed ``v`` [m/s] must be checked ahead for the robot to stop short of what it
    senses [s]: one control period (the command holds until the next decision), then its braking at
    ``body.max_accel`` (v / 2a of travel at v: the braking distance v^2 / 2a)."""
    return body.dt + (0.0 if body.max_accel is None else abs(v) / (2 * body.max_accel))


def normalised(v: float, omega: float, body: Body) -> np.ndarray:
    """(v [m/s], omega [rad/s]) as the env's normalised action for ``body``'s speed and turn rate."""
    return np.array([np.clip(v / body.max_speed, -1, 1), np.clip(omega / body.max_omega, -1, 1)], np.float32)


class AgentBase:
    """Shared state and helpers of the bundled agents (optional: the protocol is the contract)."""

    name = "agent"

    def __init__(self, cfg: AgentConfig) -> None:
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
        return believes_arrived(obs, self.cfg.body)

    def action(self, v: float, omega: float) -> np.ndarray:
        """(v, omega) as the env's normalised action."""
        return normalised(v, omega, self.cfg.body)


@dataclass(frozen=True, slots=True)
class AgentSpec:
    name: str
    factory: Callable[[AgentConfig], Agent]
    uses_map: bool
    """Given the map at reset (a map-using agent); a reactive agent is given nothing but observations."""
    summary: str = ""
    order: int = field(default=0, compare=False)
    own_footprint: bool = False
    """Checks a polygon robot's footprint itself (the planned agent's lattice plan and swept check); every
    other agent drives one behind the footprint guard (:mod:`sim.agents.guard`)."""
    touch: bool = False
    """Works with a bump ring alone (``sensor="bump"``: contact switches, no lidar)."""


REGISTRY: dict[str, AgentSpec] = {}
"""Every agent by name, in its ``order`` (the order of tables and charts)."""


def register(
    name: str, *, uses_map: bool = False, order: int = 100, own_footprint: bool = False, touch: bool = False
):
    """Class decorator: add an agent class to :data:`REGISTRY` under ``name`` (``order`` places it in
    tables and charts; ties keep registration order; ``touch``: it works with a bump ring alone)."""

    def add(cls):
        if name in REGISTRY:
            raise ValueError(f"agent {name!r} is registered twice")
        doc = (cls.__doc__ or "").strip().splitlines()
        cls.name = name
        REGISTRY[name] = AgentSpec(name, cls, uses_map, doc[0] if doc else "", order, own_footprint, touch)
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
