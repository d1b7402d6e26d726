"""Observers of an episode: what records a run (its MP4, its progress, its samples) without
being the loop.

:func:`sim.episode.loop.run_episode` is the one loop, in either backend; it tells each observer, in the
order given, what happened:

- :meth:`EpisodeObserver.reset` once, with a :class:`Start`: the world, the robot's description, the map
  the agent was given, its first plan and first observation;
- :meth:`EpisodeObserver.calling` just before each call into the agent (its reset, each ``act()``) and
  :meth:`EpisodeObserver.returned` as soon as it returns; :meth:`EpisodeObserver.decided` after each
  ``act()``, with a :class:`Decision`;
- :meth:`EpisodeObserver.stepped` after each control step, with a :class:`Step`: the time, the true and the
  estimated pose, the odometry, the scan as the agent received it, the command executed, the contacts, the
  agent's declared state;
- :meth:`EpisodeObserver.ended` once, with an :class:`End`: the outcome and the proofs; or
  :meth:`EpisodeObserver.aborted` if the episode raised (an observer that writes a file removes it there).

An observer sees the episode; it does not change it (the episode's report is the same with or without
one). :class:`Observer` does nothing at every call: a user's observer overrides what it needs::

    class Speeds(Observer):
        def __init__(self):
            self.v = []

        def stepped(self, step):
            self.v.append(step.obs["twist"][0])

    run_episode(config, observers=[Speeds()])

qfree's own: :class:`Video` (the MP4), :class:`Progress` (a callback of the simulated time),
:class:`Samples` (the agent's memory and look-ahead between decisions), :class:`MemoryTrace`
(:mod:`tracemalloc`'s peak over each call into the agent), :class:`LocaliserError` (the filter's position
error each control step).
"""

from __future__ import annotations

import math
import tracemalloc
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from planner.scene import Scene
from sim.agents.state import EVERY as STATE_EVERY
from sim.agents.state import look_ahead_m, state_bytes
from sim.constants import Outcome


@dataclass(frozen=True, slots=True)
class Start:
    """The episode as it begins, after the agent's reset."""

    config: object
    """The :class:`sim.episode.config.EpisodeConfig` being run."""
    env: object
    """The :class:`sim.env.nav.NavEnv` it runs in (its ``scene`` is the true world; ``render()`` a frame)."""
    world: Scene
    """The true world (what is simulated and what the proofs check against)."""
    robot: object
    """The robot's description (:class:`sim.world.spec.RobotSpec`)."""
    agent_map: Scene | None
    """The map the agent was given (None: an agent that uses no map)."""
    agent: object
    """The agent."""
    agent_config: object
    """Its :class:`sim.agents.AgentConfig`: its body, its sensor's bearings, range and mount, its rates."""
    plan: tuple[tuple[float, float], ...]
    """The agent's plan at the start (empty: it has none) [m]."""
    obs: dict
    """The first observation."""
    dt: float
    """The control step [s]."""


@dataclass(frozen=True, slots=True)
class Decision:
    """One call of the agent's ``act()``."""

    index: int
    """How many decisions came before it [-]."""
    step: int
    """The control step it was asked at [-]."""
    obs: dict
    action: np.ndarray
    """What it answered: (forward speed, turn rate), each in [-1, 1]."""
    agent: object


@dataclass(frozen=True, slots=True)
class Step:
    """One control step, as it ended."""

    index: int
    """The step's number, from 1 [-]."""
    t: float
    """Simulated time at its end [s]."""
    pose: tuple[float, float, float]
    """The true pose (x, y, theta) [m, m, rad]."""
    estimate: tuple[float, float, float]
    """The pose the agent goes by: its localiser's, or its odometry's [m, m, rad]."""
    obs: dict
    """What the agent observes: ``pose`` its odometry, ``twist`` (v, omega), ``lidar`` the scan it
    receives (its noise and clipping included), ``goal``, ``bump``."""
    command: np.ndarray
    """What the robot executed through the step: (forward speed, turn rate), each in [-1, 1]."""
    contacts: int
    """Contact onsets so far (the physics' contact proof) [-]."""
    status: str
    """The agent's declared state (``running``, or what it declared)."""
    info: dict
    """The env's ``info`` of the step."""


@dataclass(frozen=True, slots=True)
class End:
    """The episode as it ended."""

    outcome: Outcome
    steps: int
    t: float
    """Simulated time [s]."""
    proofs: dict
    """:meth:`sim.env.nav.NavEnv.proof_report`."""
    agent: object


class EpisodeObserver(Protocol):
    """What :func:`sim.episode.loop.run_episode` calls on each observer (:class:`Observer` does nothing)."""

    def reset(self, start: Start) -> None: ...
    def calling(self) -> None: ...
    def returned(self) -> None: ...
    def decided(self, decision: Decision) -> None: ...
    def stepped(self, step: Step) -> None: ...
    def ended(self, end: End) -> None: ...
    def aborted(self) -> None: ...


class Observer:
    """An observer that does nothing at every call: subclass it and override what you record."""

    def reset(self, start: Start) -> None:
        pass

    def calling(self) -> None:
        pass

    def returned(self) -> None:
        pass

    def decided(self, decision: Decision) -> None:
        pass

    def stepped(self, step: Step) -> None:
        pass

    def ended(self, end: End) -> None:
        pass

    def aborted(self) -> None:
        pass


class Video(Observer):
    """The episode's MP4 (:class:`sim.output.video.Mp4Writer`): complete when the episode ends, removed if it
    raises. PyBullet's camera hands its frames to :attr:`sink` at the video's rate; the kinematic world's
    frames are rendered here, one at reset and one each control step (``render``)."""

    def __init__(self, writer, render: bool):
        self.writer, self.render, self.env = writer, render, None

    @property
    def sink(self):
        """Where PyBullet's camera writes its frames (None: the frames are rendered here)."""
        return None if self.render else self.writer.write

    def reset(self, start: Start) -> None:
        self.env = start.env
        if self.render:
            self.writer.write(self.env.render())

    def stepped(self, step: Step) -> None:
        if self.render:
            self.writer.write(self.env.render())

    def ended(self, end: End) -> None:
        self.writer.close()

    def aborted(self) -> None:
        self.writer.abort()


class Progress(Observer):
    """Calls ``callback`` with the simulated time after every control step (a progress bar's)."""

    def __init__(self, callback):
        self.callback = callback

    def stepped(self, step: Step) -> None:
        self.callback(step.t)


class Samples(Observer):
    """The most memory the agent holds between decisions (:func:`sim.agents.state.state_bytes`) and the
    farthest point of a path it committed to (:func:`sim.agents.state.look_ahead_m`): at reset, every
    :data:`sim.agents.state.EVERY` decisions and (memory) at the end."""

    def __init__(self):
        self.held, self.ahead = 0, 0.0

    def reset(self, start: Start) -> None:
        self.held, self.ahead = state_bytes(start.agent), look_ahead_m(start.agent, start.obs["pose"])

    def decided(self, decision: Decision) -> None:
        if (decision.index + 1) % STATE_EVERY == 1:
            self.held = max(self.held, state_bytes(decision.agent))
            self.ahead = max(self.ahead, look_ahead_m(decision.agent, decision.obs["pose"]))

    def ended(self, end: End) -> None:
        self.held = max(self.held, state_bytes(end.agent))


class MemoryTrace(Observer):
    """:mod:`tracemalloc` from just before the agent's reset: :attr:`peak` is the most one call into the
    agent (its reset or an ``act()``) held at once above what was allocated when the call began [B]."""

    def __init__(self):
        self.peak, self.base = None, 0

    def calling(self) -> None:
        if not tracemalloc.is_tracing():
            tracemalloc.start()
        else:
            tracemalloc.reset_peak()
        self.base = tracemalloc.get_traced_memory()[0]

    def returned(self) -> None:
        grown = tracemalloc.get_traced_memory()[1] - self.base
        self.peak = grown if self.peak is None else max(self.peak, grown)

    def ended(self, end: End) -> None:
        tracemalloc.stop()

    def aborted(self) -> None:
        if tracemalloc.is_tracing():
            tracemalloc.stop()


class LocaliserError(Observer):
    """The localiser's position error against the true pose after every control step [m]."""

    def __init__(self):
        self.errors: list[float] = []

    def stepped(self, step: Step) -> None:
        (ex, ey, _), (x, y, _) = step.estimate, step.pose
        self.errors.append(math.hypot(ex - x, ey - y))

    def report(self, agent) -> dict:
        """What the episode reports of its localiser (:attr:`sim.episode.loop.EpisodeResult.localisation`)."""
        e = np.asarray(self.errors, float)
        stat = (lambda f: round(float(f(e)), 6)) if len(e) else (lambda f: None)
        return {
            "particles": len(agent.filter.particles),
            "updates": agent.filter.updates,
            "median_m": stat(np.median),
            "p95_m": stat(lambda v: np.percentile(v, 95)),
            "max_m": stat(np.max),
            "error_m": [round(v, 4) for v in self.errors],
        }
