"""One episode's configuration: everything that decides it, validated once, where it is built.

``qfree run``, ``qfree check``, ``qfree compare``, ``qfree architectures`` and the Python API all build an
:class:`EpisodeConfig`; the episode loop (:func:`sim.episode.loop.run_episode`) makes the env from it. A
value that is wrong (an unknown agent, a robot the simulator cannot build or the agent cannot drive, a
rate that does not divide the physics rate, an odd frame size, an agent setting of the wrong kind) is a
:class:`~planner.errors.UsageError` when the config is built, in one line: nothing below checks again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from planner.errors import UsageError
from planner.plan import CSPACES, DISC_CSPACE
from planner.scene import Scene
from sim.agents import REGISTRY, AgentConfig
from sim.constants import CONTROL_HZ, LIDAR_RANGE, LIDAR_RAYS, PHYSICS_HZ, VIDEO_FPS, VIDEO_SIZE
from sim.env.nav import ARRIVALS, BACKENDS, Rules
from sim.episode.think import MAX_LATENCY, THINK_MODES
from sim.proofs.clearance import clearances
from sim.world.noise import Noise
from sim.world.robot import robot_problem
from sim.world.spec import FULL_TURN, PROFILES, RobotSpec, dress, robot_spec, scene_robot

TIME_LIMITS = ("fixed", "theory")
"""How an episode's time limit is set (:attr:`EpisodeConfig.time_limit`)."""

MIN_LIDAR_RANGE, MAX_LIDAR_RANGE = 0.5, 30.0
"""The lidar ranges an episode may have [m]."""

SENSORS = ("lidar", "bump")
"""What an episode's robot senses its surroundings with (:attr:`EpisodeConfig.sensor`)."""

MIN_LIDAR_RAYS, MAX_LIDAR_RAYS = 4, 1440
"""The lidar ray counts an episode may have (a quarter turn apart to a quarter degree) [-]."""


@dataclass(frozen=True, slots=True)
class EpisodeConfig:
    """Everything that decides an episode; the same config gives the same episode, bit for bit."""

    world: Scene
    """The scene simulated and checked: its ``in_world`` obstacles (a scene with ``in_map``/``in_world``
    flags gives its world here and its map below)."""
    agent: str = "planned"
    """A registered agent (:data:`sim.agents.REGISTRY`)."""
    map: Scene | None = None
    """What a map-using agent is given: its ``in_map`` obstacles (None: the map of ``world``)."""
    seed: int = 0
    """The env's reset seed: noise, random starts [-]."""
    backend: str = "pybullet"
    """The world: ``pybullet``, or ``kinematic`` (the 2-D test double)."""
    control_hz: int = CONTROL_HZ
    """The agent's control rate [Hz]; divides the physics rate."""
    max_steps: int | None = None
    """Episode limit in control steps (None: the env's, 300 s of simulated time)."""
    geometry: bool = True
    """Record the exact geometric clearance of the footprint at every physics substep."""
    camera: bool = False
    """Record the camera proof (PyBullet only; a video turns it on, its frames are the camera's)."""
    video: bool = False
    """Record the episode's frames as an MP4 (the camera's in PyBullet, drawn ones in the kinematic world);
    where it is written is the caller's (:func:`sim.episode.loop.run_episode`'s ``video_to``)."""
    fps: int = VIDEO_FPS
    """Camera (and PyBullet video) frames per simulated second [Hz]; divides the physics rate."""
    size: tuple[int, int] = VIDEO_SIZE
    """Frame width and height [px], even (H.264 yuv420p)."""
    agent_settings: tuple[tuple[str, object], ...] = ()
    """Overrides of :class:`~sim.agents.AgentConfig` fields, as (name, value) pairs (``controller`` and
    ``pursuit`` for the planned agent's tracker)."""
    lidar_range: float = LIDAR_RANGE
    """The lidar's range [m] (the agent is told it)."""
    lidar_rays: int = LIDAR_RAYS
    """The lidar's rays, evenly spaced over its field of view (all round: ray 0 ahead; the agent is told their
    bearings)."""
    lidar_fov: float = FULL_TURN
    """The lidar's field of view, centred ahead [rad] (:class:`~sim.world.lidar.LidarConfig`)."""
    robot: str = "disc"
    """The robot's profile (:data:`sim.world.spec.PROFILES`): ``disc`` is qfree's robot with the world's
    radius or footprint; another's footprint is the world's (:func:`with_robot` makes the config's fields
    agree) and its limits are the env's."""
    sensor: str = "lidar"
    """``lidar``; or ``bump``: no lidar, only a ring of contact switches (:mod:`sim.world.bumper`), for the
    agents that can work with touch alone (the Bug family) on a disc robot."""
    noise: Noise = Noise()
    """What the agent's senses and wheels get wrong (:mod:`sim.world.noise`), drawn from the seed."""
    perturb: str = ""
    """The perturbations the world and the noise were made with (``planner.perturb.describe``, e.g.
    ``"unmapped:0.25,odom:0.01"``; empty for none), as the report names them."""
    cspace: str = DISC_CSPACE
    """How L* and the planned agent draw the disc's C-obstacles: ``exact`` or ``polygonal``."""
    think: str = "none"
    """How deliberation is charged to simulated time (:mod:`sim.episode.think`): ``none``, ``model`` (the
    counted-work model, deterministic) or ``measured`` (the wall clock)."""
    latency: float = 0.0
    """A fixed cost added to every decision when thinking is charged [s]."""
    time_limit: str = "fixed"
    """``fixed``: every episode ends at ``max_steps`` (300 s by default); ``theory``: an agent whose algorithm
    bounds its path (Bug1, Bug2, planned) ends at the limit its bound gives (:mod:`sim.episode.budget`)."""
    localize: bool = False
    """The map-using agent reads its pose from a particle filter on its map (:mod:`sim.agents.localise`)
    instead of the odometry."""
    arrival: str = "declared"
    """``declared``: the episode ends when the agent declares its arrival from its own estimate
    (``success`` if its true pose is then within the goal tolerance, else ``false_arrival``); ``truth``: when
    the true pose reaches the goal, as the gym env ends it. With exact odometry the two are the same episode,
    step for step."""
    optimum: bool = True
    """Compute L* (the env's ``optimal_path_length``; False for a benchmark with its own reference path)."""
    rules: Rules = Rules()
    """How the episode ends where a benchmark's rules are not qfree's (:class:`~sim.env.nav.Rules`: the
    BARN Challenge's goal radius, its first contact a collision, its clock)."""
    by: str = field(default="the simulator", compare=False)
    """Who builds it, named in its errors (``qfree run``)."""

    def __post_init__(self) -> None:
        problem = self.problem()
        if problem:
            raise UsageError(problem)

    def problem(self) -> str | None:  # noqa: C901 (a validator: each branch one check and its error)
        """What is wrong with this config, in one line, or None."""
        if self.agent not in REGISTRY:
            return f"{self.by}: agent: unknown agent {self.agent!r} (choose from {', '.join(REGISTRY)})"
        if self.robot not in PROFILES and not str(self.robot).endswith(".urdf"):
            return f"{self.by}: robot: unknown robot profile {self.robot!r} (built in: {', '.join(PROFILES)})"
        if self.robot != "disc" and any(
            s is not None and dress(s, self.robot_spec) != s for s in (self.world, self.map)
        ):
            return (
                f"{self.by}: robot: the world's or map's robot is not the {self.robot} profile's (with_robot)"
            )
        where = None if self.robot == "disc" else f"{self.by}: robot {self.robot}"
        robot = robot_problem(self.world, self.by, where, self.robot_spec)
        if robot:
            return robot
        if self.backend not in BACKENDS:
            return f"{self.by}: backend: must be one of {', '.join(BACKENDS)}, got {self.backend!r}"
        for name, rate in (("control_hz", self.control_hz), ("fps", self.fps)):
            if isinstance(rate, bool) or not isinstance(rate, int) or rate < 1 or PHYSICS_HZ % rate:
                return f"{self.by}: {name}: must be a whole number dividing the physics rate {PHYSICS_HZ} Hz"
        if self.max_steps is not None and (
            isinstance(self.max_steps, bool) or not isinstance(self.max_steps, int) or self.max_steps < 1
        ):
            return f"{self.by}: max_steps: must be a whole number >= 1, got {self.max_steps!r}"
        w, h = self.size
        if not (16 <= w <= 4096 and 16 <= h <= 4096) or w % 2 or h % 2:
            return f"{self.by}: size: an even width and height of 16 to 4096 px, got {w}x{h}"
        if not (isinstance(self.lidar_fov, int | float) and 0.0 < self.lidar_fov <= FULL_TURN):
            return f"{self.by}: lidar_fov: above 0 and at most 2 pi rad, got {self.lidar_fov!r}"
        if not (
            isinstance(self.lidar_range, int | float)
            and MIN_LIDAR_RANGE <= self.lidar_range <= MAX_LIDAR_RANGE
        ):
            return f"{self.by}: lidar_range: must be {MIN_LIDAR_RANGE:g} to {MAX_LIDAR_RANGE:g} m"
        if (
            isinstance(self.lidar_rays, bool)
            or not isinstance(self.lidar_rays, int)
            or not MIN_LIDAR_RAYS <= self.lidar_rays <= MAX_LIDAR_RAYS
        ):
            return (
                f"{self.by}: lidar_rays: a whole number of {MIN_LIDAR_RAYS} to {MAX_LIDAR_RAYS} rays, "
                f"got {self.lidar_rays!r}"
            )
        if self.sensor not in SENSORS:
            return f"{self.by}: sensor: must be one of {', '.join(SENSORS)}, got {self.sensor!r}"
        if self.sensor == "bump":
            touch = ", ".join(a for a, spec in REGISTRY.items() if spec.touch)
            if not REGISTRY[self.agent].touch:
                return f"{self.by}: sensor: agent {self.agent} needs a lidar (a bump ring is for {touch})"
            if self.world.footprint is not None:
                return f"{self.by}: sensor: a bump ring is for a disc robot; the scene gives a footprint"
            if self.localize:
                return f"{self.by}: sensor: a bump ring gives no scan to localise with"
            if (self.lidar_range, self.lidar_rays, self.lidar_fov) != (LIDAR_RANGE, LIDAR_RAYS, FULL_TURN):
                return f"{self.by}: sensor: a robot with a bump ring has no lidar to give a range or rays"
        if self.cspace not in CSPACES:
            return f"{self.by}: cspace: must be one of {', '.join(CSPACES)}, got {self.cspace!r}"
        if self.think not in THINK_MODES:
            return f"{self.by}: think: must be one of {', '.join(THINK_MODES)}, got {self.think!r}"
        if not (
            isinstance(self.latency, int | float)
            and not isinstance(self.latency, bool)
            and 0.0 <= self.latency <= MAX_LATENCY
        ):
            return f"{self.by}: latency: must be 0 to {MAX_LATENCY:g} s, got {self.latency!r}"
        if self.latency and self.think == "none":
            return f"{self.by}: latency: a latency needs thinking charged (think model or measured)"
        if self.time_limit not in TIME_LIMITS:
            return f"{self.by}: time_limit: must be one of {', '.join(TIME_LIMITS)}, got {self.time_limit!r}"
        if self.localize and not REGISTRY[self.agent].uses_map:
            using = ", ".join(a for a, spec in REGISTRY.items() if spec.uses_map)
            return f"{self.by}: localize: agent {self.agent} has no map to localise against ({using} have)"
        if self.arrival not in ARRIVALS:
            return f"{self.by}: arrival: must be one of {', '.join(ARRIVALS)}, got {self.arrival!r}"
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            return f"{self.by}: seed: must be a whole number >= 0, got {self.seed!r}"
        try:
            AgentConfig().with_overrides(dict(self.agent_settings))
        except ValueError as exc:
            return f"{self.by}: {exc}"
        return None

    @property
    def robot_spec(self) -> RobotSpec:
        """The robot's description: a built-in profile, or a URDF's (:func:`sim.world.spec.robot_spec`)."""
        return PROFILES[self.robot] if self.robot in PROFILES else robot_spec(self.robot)

    @property
    def agent_map(self) -> Scene:
        """What a map-using agent is given."""
        return (self.world if self.map is None else self.map).as_map()

    @property
    def proofs(self) -> tuple[str, ...]:
        """The proofs the env records: contacts always, the geometric one, and the camera's (a PyBullet video
        is the camera's frames, so it records the camera proof too)."""
        camera = self.camera or (self.video and self.backend == "pybullet")
        return ("contacts",) + (("geometry",) if self.geometry else ()) + (("camera",) if camera else ())

    @property
    def controller(self) -> str:
        """The planned agent's path tracker (``regulated`` unless the settings say otherwise)."""
        return str(dict(self.agent_settings).get("controller", "regulated"))

    @staticmethod
    def steps(max_time: float | None, control_hz: int = CONTROL_HZ) -> int | None:
        """A simulated time budget [s] as a step limit (None: the env's)."""
        if max_time is None:
            return None
        if not (math.isfinite(max_time) and max_time > 0):
            raise UsageError(f"max_time: must be a positive number of seconds, got {max_time!r}")
        return max(1, math.ceil(max_time * control_hz - 1e-9))


def with_robot(world: Scene, robot: str, by: str = "the simulator") -> dict:
    """The :class:`EpisodeConfig` fields that run ``robot`` (a profile's name or a ``.urdf`` file; ``disc``:
    the robot the scene names, else the scene's own shape) on ``world``: the world in its shape
    (:func:`sim.world.spec.dress`), its name and its lidar's rays, range and field of view; an unknown
    profile is a :class:`~planner.errors.UsageError` naming the nearest."""
    named = scene_robot(world) if robot == "disc" else None  # the scene's own, unless --robot names one
    try:
        spec = named or robot_spec(robot)
    except ValueError as exc:
        raise UsageError(f"{by}: robot: {exc}") from None
    lidar = spec.lidar
    fields = {"world": dress(world, spec), "robot": spec.name}
    if spec.name == "disc":
        return fields
    problem = robot_problem(fields["world"], by, f"{by}: robot {spec.name}", spec)
    if problem:
        raise UsageError(problem)
    start = fields["world"].as_world()
    at = np.array([start.start])
    gap = float(clearances(start, at, start.robot_radius, np.zeros(1), footprint=start.footprint)[0])
    if gap < 0:
        x, y, _ = start.start
        raise UsageError(
            f"{by}: robot {spec.name}: it does not fit at {world.source}'s start ({x:g}, {y:g}): its "
            f"footprint reaches {-gap:.3f} m into an obstacle or wall there"
        )
    return fields | {"lidar_rays": lidar.beams, "lidar_range": lidar.range_max, "lidar_fov": lidar.fov}
