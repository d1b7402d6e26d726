"""``qfree/Nav-v0``: a Gymnasium navigation environment on the PyBullet world (or the kinematic double).

Make it with the module-qualified id ``gymnasium.make("sim:qfree/Nav-v0", ...)``: Gymnasium 1.x has no
entry-point discovery, so the plain id ``"qfree/Nav-v0"`` exists only in a process that has imported ``sim``;
the ``"sim:"`` prefix makes Gymnasium import it first, which is what a worker started with spawn or
forkserver (Stable-Baselines3's ``SubprocVecEnv``) needs.

The env itself is the step, the observation and the reward; around it, each one concern: the scene of each
reset (:mod:`sim.env.scenes`), what stands between the world and the agent (the noise, the bump ring, the
localiser: :mod:`sim.env.senses`), the frames drawn for the MP4 (:mod:`sim.env.recorder`) and the proofs'
report (:mod:`sim.proofs.report`).

Observation (``Dict``): ``lidar`` ranges [m] (N rays, ray 0 ahead, counter-clockwise, measured from the
robot's centre; cast exactly in the scan plane against the world's prisms, or with PyBullet's ray casts,
see :class:`PyBulletBackend`), ``goal`` (distance [m], bearing [rad]) in the robot frame,
``pose`` (x [m], y [m], theta [rad] in [-pi, pi]) from odometry, ``twist`` (v [m/s], omega [rad/s]),
``bump`` (contact during the last step); with ``bumper`` (:mod:`sim.world.bumper`) the robot has no lidar,
and ``lidar`` holds its contact switches instead (the skirt's radius where one is closed). Action:
``Box(-1, 1, (2,))`` scaled to (v, omega) within the robot's limits; an action of another shape or with a
non-finite value is a ``ValueError``. Control at ``control_hz`` (10 Hz) with 240 Hz physics substeps.

Reward: progress toward the goal [m] each step, +10 on success, -1 per step in contact. An episode
terminates on success (within ``goal_tolerance``; a footprint robot whose scene gives a goal heading also
within ``heading_tolerance`` of it) or on ``collision`` (in contact for ``STUCK_S`` without a
break), and is truncated at the step limit (the registered ``max_episode_steps``, 3000 = 300 s, or the
``max_steps`` argument). ``info`` (nothing from the wall clock):

- ``outcome``: ``running``, ``success``, ``collision`` or ``timeout`` (the vocabulary of ``qfree compare``);
- with ``localize=True``, ``pose`` (and the goal's distance and bearing, read from it) is a particle
  filter's estimate on the scene's map, fed the odometry and the lidar (:mod:`sim.agents.localise`), seeded
  from the reset's generator after the noise's draws;
- with ``arrival="declared"`` (the episode loop's: the agent, not the env, says when it has arrived; the env
  then never ends an episode on success), ``at_goal``: whether the true pose meets the success test, and
  ``goal_distance``: its true distance to the goal [m];
- ``is_success``; ``contact_onsets``: contacts begun so far (a touch held over many steps counts once);
- ``cost``: 1 for a step with any contact, else 0 (the safety-gymnasium convention: ``sum(cost)`` is the
  number of steps in contact);
- ``path_length`` [m] driven so far, ``optimal_path_length`` [m] (the visibility-graph optimum for the
  robot's radius + margin; for a footprint robot the length driven by its (x, y, theta) lattice plan, at that
  plan's resolution: not a proven optimum; ``None`` when there is no path), ``sim_time`` [s] simulated so far.

Robots: a disc (``robot.radius``) or a polygon footprint (``robot.footprint``), built in PyBullet from it
(:mod:`sim.world.robot`); the lidar sits at the axle's midpoint (the pose's origin) either way, and the
geometric
proof places the footprint polygon at every recorded pose. In the kinematic world a footprint robot's move is
refused when the polygon at the new pose would overlap something.

Scenes: ``scene=NAME_OR_PATH_OR_SCENE`` (fixed), or ``family=F`` (a generated scene per ``reset(seed=...)``),
or ``reset(options={"scene": NAME_OR_PATH, a scene dict or a Scene})`` to replay one. On a fixed scene every
reset is the same episode unless ``random_start=True`` (and optionally ``random_goal=True``): then the seed
draws the start pose (and the goal) uniformly from the free space of the robot's C-space.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from planner.generate import FAMILIES
from planner.optimum import optimum
from planner.plan import CSPACES, DISC_CSPACE
from planner.scene import MAX_COORDINATE, Scene
from sim.constants import (
    BACKEND_NAMES,
    COMMAND_OMEGA,
    COMMAND_SPEED,
    CONTROL_HZ,
    MAX_EPISODE_S,
    PHYSICS_HZ,
    Outcome,
)
from sim.env.kinematic import KinematicEnvBackend
from sim.env.pybullet import PyBulletBackend
from sim.env.recorder import FrameRecorder
from sim.env.scenes import SceneSource
from sim.env.senses import BumpRing, NoisySenses, Reading, layers
from sim.proofs.report import proof_report
from sim.world.bumper import Bumper
from sim.world.lidar import LidarConfig
from sim.world.noise import Noise
from sim.world.spec import PROFILES, RobotSpec, profile

PROOFS = ("contacts", "geometry", "camera")
"""The proofs of Q_free an env can record: contact polling (always on), the exact geometric clearance of the
footprint at every physics substep, and the camera's overlap count (PyBullet only)."""
WORLD = MAX_COORDINATE
"""Bound of the pose and goal-distance observations [m] (scenes may sit far from the origin)."""
STUCK_S = 5.0
"""An episode ends as ``collision`` after this long in continuous contact [s]."""


@dataclass(frozen=True, slots=True)
class EnvLimits:
    max_speed: float = COMMAND_SPEED
    """Action +1 on the first axis [m/s]."""
    max_omega: float = COMMAND_OMEGA
    """Action +1 on the second axis [rad/s]."""
    goal_tolerance: float = 0.1
    """Success within this distance of the goal [m]."""
    heading_tolerance: float = 0.05
    """... and, for a footprint robot whose scene gives a goal heading, within this of it [rad]."""


@dataclass(frozen=True, slots=True)
class Rules:
    """How an episode ends, where a benchmark's rules are not qfree's (the default is qfree's: success within
    the limits' goal tolerance, ``collision`` after :data:`STUCK_S` in continuous contact, ``timeout`` at
    the step limit). The BARN Challenge's (:mod:`sim.benchmarks.barn`): success within 1 m, the first
    contact a collision, 100 s counted from when the robot has moved 0.1 m."""

    goal_tolerance: float | None = None
    """Success within this distance of the goal [m] (None: :attr:`EnvLimits.goal_tolerance`)."""
    contact_ends: bool = False
    """The first control step with a contact ends the episode as ``collision`` (checked before success, as
    the challenge's ``run.py`` does)."""
    clock_from: float = 0.0
    """The clock starts at the first control step where the robot is this far from its start [m]."""
    time_limit: float | None = None
    """``timeout`` once the clock has run this long [s] (None: only the step limit)."""

    def __post_init__(self) -> None:
        for name in ("goal_tolerance", "clock_from", "time_limit"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value >= 0):
                raise ValueError(f"Rules.{name} must be a finite number >= 0, got {value!r}")


def _check_world(scene, family, backend: str, render_mode, cspace: str) -> None:
    """The env's world: a scene or a family (not both), a known backend, render mode and C-space."""
    if scene is not None and family is not None:
        raise ValueError("give scene or family, not both (a family draws a new scene each reset)")
    if family is not None and family not in FAMILIES:
        raise ValueError(f"unknown family {family!r} (choose from {', '.join(FAMILIES)})")
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {', '.join(map(repr, BACKENDS))}, got {backend!r}")
    if render_mode not in (None, "rgb_array"):
        raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
    if cspace not in CSPACES:
        raise ValueError(f"cspace must be one of {', '.join(CSPACES)}, got {cspace!r}")


def _check_rates(max_steps, control_hz, fps) -> None:
    """The step limit, and the control and camera rates: whole numbers, the rates dividing the physics'."""
    if max_steps is not None and (
        isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1
    ):
        raise ValueError(f"max_steps must be a whole number >= 1, got {max_steps!r}")
    if (
        isinstance(control_hz, bool)
        or not isinstance(control_hz, int)
        or control_hz < 1
        or PHYSICS_HZ % control_hz
    ):
        raise ValueError(
            f"control_hz must be a whole number dividing the physics rate {PHYSICS_HZ}, got {control_hz!r}"
        )
    if isinstance(fps, bool) or not isinstance(fps, int) or fps < 1 or PHYSICS_HZ % fps:
        raise ValueError(f"fps must be a whole number dividing the physics rate {PHYSICS_HZ}, got {fps!r}")


def _checked_proofs(proofs, backend: str) -> tuple[str, ...]:
    """The proofs asked for: known ones, the contact proof among them, the camera only where there is one."""
    proofs = tuple(proofs)
    unknown = sorted(set(proofs) - set(PROOFS))
    if unknown or "contacts" not in proofs:
        raise ValueError(f"proofs must include 'contacts' and be among {PROOFS}, got {proofs!r}")
    if "camera" in proofs and not BACKENDS[backend].HAS_CAMERA:
        raise ValueError("the camera proof needs backend='pybullet' (the kinematic world has no camera)")
    return proofs


def _check_sensing(arrival: str, bumper, lidar, localize: bool) -> None:
    """How the episode ends on arrival, and the sensors: a bump ring, or a lidar (and a localiser)."""
    if arrival not in ARRIVALS:
        raise ValueError(f"arrival must be one of {', '.join(map(repr, ARRIVALS))}, got {arrival!r}")
    if bumper is not None and (lidar is not None or localize):
        raise ValueError("a robot with a bumper has no lidar: give bumper, or lidar and localize, not both")


class NavEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": CONTROL_HZ}

    def __init__(  # noqa: PLR0913 (its keyword options are the env's Gymnasium API, gymnasium.make)
        self,
        scene: str | Path | Scene | dict | None = None,
        family: str | None = None,
        backend: str = "pybullet",
        render_mode: str | None = None,
        lidar: LidarConfig | None = None,
        limits: EnvLimits | None = None,
        size: tuple[int, int] = (320, 240),
        random_start: bool = False,
        random_goal: bool = False,
        max_steps: int | None = None,
        control_hz: int = CONTROL_HZ,
        proofs: tuple[str, ...] = ("contacts",),
        fps: int = 30,
        frame_sink=None,
        noise=None,
        cspace: str = DISC_CSPACE,
        label: str | None = None,
        arrival: str = "truth",
        localize: bool = False,
        bumper: Bumper | None = None,
        robot: RobotSpec | str | None = None,
        rules: Rules | None = None,
        optimum: bool = True,
    ) -> None:
        if scene is None and family is None:
            scene = "u_trap"
        _check_world(scene, family, backend, render_mode, cspace)
        _check_rates(max_steps, control_hz, fps)
        proofs = _checked_proofs(proofs, backend)
        _check_sensing(arrival, bumper, lidar, localize)
        if robot is None and scene is not None:  # the robot a scene names (robot.profile, robot.urdf)
            from sim.env.scenes import as_scene
            from sim.world.spec import scene_robot

            robot = scene_robot(as_scene(scene, check=False))
        self.robot = _as_robot(robot, bumper)
        """The robot (:mod:`sim.world.spec`): its shape is every scene's, its lidar and limits the env's
        where ``lidar`` and ``limits`` are not given (``disc``: qfree's robot, in each scene's own shape; by
        default the robot the scene names, if it names one)."""
        own = self.robot.name != "disc"
        if own and lidar is None and bumper is None:
            lidar = self.robot.lidar.config()
        elif (
            own and bumper is None and not lidar.mounted
        ):  # rays and range given: cast from the robot's mount
            mounted = self.robot.lidar.config()
            lidar = replace(lidar, mount=mounted.mount, yaw=mounted.yaw)
        if own and limits is None:
            limits = EnvLimits(max_speed=self.robot.limits.max_speed, max_omega=self.robot.limits.max_omega)
        self.drive = (self.robot.limits.max_speed, self.robot.limits.max_omega) if own else None
        """The robot's top speed and turn rate in both worlds (None: the generated disc's own)."""
        self.bumper = bumper
        """The robot's only range sensor is this bump ring (:mod:`sim.world.bumper`): the observation's
        ``lidar`` holds its switches, sampled by :attr:`Bumper.rays` rays of 1 m (None: the lidar)."""
        if bumper is not None:
            lidar = BumpRing(bumper).lidar()
        self.arrival = arrival
        """``truth``: the episode ends when the true pose reaches the goal; ``declared``: the caller ends it
        when the agent declares its arrival, and ``info["at_goal"]`` says whether the true pose is there."""
        self.localize = bool(localize)
        """The observation's pose is a particle filter's on the scene's map (:mod:`sim.agents.localise`), fed
        the odometry and the lidar, instead of the odometry's."""
        self.cspace = cspace
        """How L* draws the disc's C-obstacles (``polygonal`` or ``exact``)."""
        self.label = label
        """What the frames' header names first (the episode loop gives ``scene [agent]``; None: the scene)."""
        self.scenes = SceneSource(scene, family, random_start, random_goal, self.robot)
        """Which scene each reset simulates (:mod:`sim.env.scenes`)."""
        self.backend_kind = backend
        self.render_mode = render_mode
        self.lidar = lidar or LidarConfig()
        self.optimum = bool(optimum)
        """Compute L* at each reset (``info["optimal_path_length"]``; False: None, for a benchmark that
        scores against its own reference path and need not build the exact C-space of the world)."""
        self.rules = rules or Rules()
        """How an episode ends where a benchmark's rules are not qfree's (:class:`Rules`)."""
        self.limits = limits or EnvLimits()
        if self.rules.goal_tolerance is not None:
            self.limits = replace(self.limits, goal_tolerance=self.rules.goal_tolerance)
        self.size = size
        self.max_steps = max_steps
        self.control_hz = control_hz
        self.metadata = {**self.metadata, "render_fps": control_hz}
        self.dt = 1.0 / control_hz
        self.proofs = tuple(p for p in PROOFS if p in proofs)
        self.fps = fps
        self.recorder = FrameRecorder(self, frame_sink, label)
        """Draws each proof camera frame with the overlay for ``frame_sink`` (an MP4 writer's ``write``)."""
        self.noise = noise if noise is not None else Noise()
        """What the agent's senses and wheels get wrong (:mod:`sim.world.noise`; off by default)."""
        accel = (self.robot.limits.max_accel, self.robot.limits.max_alpha)
        self.senses = layers(self.noise, bumper, self.localize, self.lidar, accel)
        """What the readings pass through on their way to the agent, and the commands on theirs to the wheels
        (:mod:`sim.env.senses`: the robot's acceleration limits, the noise, the bump ring, the localiser)."""
        self.action_space, self.observation_space = self._spaces()
        self.backend = None
        self.scene: Scene | None = None

    def _spaces(self) -> tuple[spaces.Box, spaces.Dict]:
        """The action (forward speed, turn rate, each in [-1, 1]) and the observation's spaces."""
        action = spaces.Box(-1.0, 1.0, (2,), np.float32)
        observation = spaces.Dict(
            {
                "lidar": spaces.Box(0.0, self.lidar.range_max, (len(self.sensed_angles),), np.float32),
                "goal": spaces.Box(np.array([0.0, -math.pi]), np.array([WORLD, math.pi]), dtype=np.float64),
                "pose": spaces.Box(
                    np.array([-WORLD, -WORLD, -math.pi]), np.array([WORLD, WORLD, math.pi]), dtype=np.float64
                ),
                "twist": spaces.Box(-10.0, 10.0, (2,), np.float64),
                "bump": spaces.MultiBinary(1),
            }
        )
        return action, observation

    def __getstate__(self):
        if self.backend is not None and not BACKENDS[self.backend_kind].COPYABLE:
            raise TypeError(
                "a reset PyBullet NavEnv cannot be copied or pickled: it owns a physics client that a copy "
                "would share; make a new env with the same arguments and reset it with the same seed"
            )
        return self.__dict__.copy()

    @property
    def step_limit(self) -> int:
        """The step at which an episode is truncated [-]."""
        if self.max_steps is not None:
            return self.max_steps
        spec = getattr(self, "spec", None)
        limit = getattr(spec, "max_episode_steps", None)
        return int(limit) if limit else round(MAX_EPISODE_S * self.control_hz)

    # ------------------------------------------------------------------ episode

    def optimal_length(self, scene: Scene) -> float | None:
        """L* of the scene (:func:`planner.optimum.optimum`, the env's C-space) [m]; None without a path."""
        result = optimum(scene, self.cspace)
        return result.length if result.solved else None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        scene = self.scenes.pick(self.np_random, seed, options)
        if self.backend is not None:
            self.backend.close()
            self.backend = None
        self.scene = scene
        loads = self.backend_kind == "pybullet" and self.robot.urdf and self.robot.simulate_urdf
        own = {"urdf": self.robot.loaded()} if loads else {}
        if self.backend_kind == "pybullet" and not loads and self.robot.wheels is not None:
            own["wheels"] = self.robot.wheels
        self.backend = BACKENDS[self.backend_kind](self.scene, self.lidar, drive=self.drive, **own)
        self.backend.reset()
        self.recorder.reset()
        self.backend.on_frame = self.recorder.frame
        self.recorder.holding = True  # the frame at reset is drawn once the path to show is known
        self.backend.record(
            "geometry" in self.proofs, self.size if "camera" in self.proofs else None, PHYSICS_HZ // self.fps
        )
        self.recorder.holding = False
        self.optimal = self.optimal_length(self.scene) if self.optimum else None
        self.path_length = 0.0
        self.steps = 0
        self.stuck = 0
        self.outcome = Outcome.RUNNING
        self.trail = [[0.0, *(float(q) for q in self.backend.pose)]]
        self.clock_start = 0.0 if self.rules.clock_from == 0 else None
        """When the rules' clock started [s of simulated time] (None: not yet)."""
        self._last_dist = self._goal_distance()
        for sense in self.senses:  # each draws from the generator in turn: the noise before the filter
            sense.reset(self)
        return self._obs(first=True), self._info(0)

    def noise_report(self) -> dict | None:
        """What the episode's noise drew (wheel gains, the pose observation's drift now), or None."""
        noisy = [sense for sense in self.senses if isinstance(sense, NoisySenses)]
        return noisy[0].record() if noisy else None

    # ------------------------------------------------------------------ proofs

    def show_path(self, waypoints) -> None:
        """Draw this path in the proof camera's frames (the planned agent's plan)."""
        self.recorder.show_path(waypoints)

    def flush_frames(self) -> None:
        """Draw a frame still held back (the one at reset, when the episode ends before its first step)."""
        self.recorder.flush()

    def proof_report(self) -> dict:
        """The episode's proofs so far (:func:`sim.proofs.report.proof_report`)."""
        return proof_report(self.backend, self.scene, self.proofs)

    @property
    def sensed_angles(self) -> np.ndarray:
        """The bearings of the observation's ``lidar`` values in the robot frame: the lidar's rays, or the
        bumper's switches [rad]."""
        return self.lidar.angles if self.bumper is None else self.bumper.angles

    def sensed_range(self, radius: float) -> float:
        """What the observation's ``lidar`` reads where nothing is sensed, for a robot of ``radius``: the
        lidar's range, or an open switch's reading [m]."""
        return self.lidar.range_max if self.bumper is None else self.bumper.open_reading(radius)

    def _goal_distance(self) -> float:
        x, y, _ = self.backend.pose
        return math.hypot(self.scene.goal[0] - x, self.scene.goal[1] - y)

    def _obs(self, pose=None, first: bool = False) -> dict:
        x, y, th = self.backend.pose if pose is None else pose
        th = math.atan2(math.sin(th), math.cos(th))  # inside the observation space whatever the start theta
        reading = Reading(x, y, th, self.backend.ranges())
        for sense in self.senses:  # what the agent is told: noisy, switches, the filter's pose
            reading = sense.observe(reading, first)
        x, y, th, ranges = reading.x, reading.y, reading.th, reading.ranges
        gx, gy = self.scene.goal
        bearing = math.atan2(gy - y, gx - x) - th
        bearing = math.atan2(math.sin(bearing), math.cos(bearing))
        return {
            "lidar": np.asarray(ranges, np.float32).clip(0, self.lidar.range_max),
            "goal": np.array([math.hypot(gx - x, gy - y), bearing], np.float64),
            "pose": np.array([x, y, th], np.float64),
            "twist": np.array(self.backend.twist, np.float64).clip(-10.0, 10.0),
            "bump": np.array([int(self.backend.bump)], np.int8),
        }

    def _info(self, cost: int) -> dict:
        return {
            "is_success": self.outcome == Outcome.SUCCESS,
            "outcome": self.outcome,
            "contact_onsets": int(self.backend.contacts),
            "cost": int(cost),
            "path_length": float(self.path_length),
            "optimal_path_length": None if self.optimal is None else float(self.optimal),
            "sim_time": float(self.steps * self.dt),
        }

    def step(self, action):
        if self.backend is None or self.scene is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (2,):
            raise ValueError(f"action must have shape (2,) (v, omega in [-1, 1]), got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a.tolist()}")
        a = np.clip(a, -1.0, 1.0)
        v, omega = float(a[0]) * self.limits.max_speed, float(a[1]) * self.limits.max_omega
        bx, by = self.trail[-1][1:3]
        self.flush_frames()
        for sense in self.senses:
            v, omega = sense.command(v, omega)
        self.backend.apply(v, omega, self.dt)
        self.steps += 1
        x, y, th = (float(q) for q in self.backend.pose)
        self.path_length += math.hypot(x - bx, y - by)
        for sense in self.senses:
            sense.moved(math.hypot(x - bx, y - by))
        self.trail.append([self.steps * self.dt, x, y, th])
        dist = math.hypot(self.scene.goal[0] - x, self.scene.goal[1] - y)
        cost = int(self.backend.bump)
        self.stuck = self.stuck + 1 if cost else 0
        terminated = truncated = False
        at_goal = dist <= self.limits.goal_tolerance and self._heading_reached(th)
        rules, now = self.rules, self.steps * self.dt
        if self.clock_start is None:
            x0, y0 = self.trail[0][1:3]
            if math.hypot(x - x0, y - y0) >= rules.clock_from:
                self.clock_start = now
        if rules.contact_ends and cost:
            self.outcome, terminated = Outcome.COLLISION, True
        elif at_goal and self.arrival == "truth":
            self.outcome, terminated = Outcome.SUCCESS, True
        elif self.stuck * self.dt >= STUCK_S - 1e-9:
            self.outcome, terminated = Outcome.COLLISION, True
        elif (
            rules.time_limit is not None
            and self.clock_start is not None
            and now - self.clock_start >= rules.time_limit - 1e-9
        ):
            self.outcome, truncated = Outcome.TIMEOUT, True
        elif self.steps >= self.step_limit:
            self.outcome, truncated = Outcome.TIMEOUT, True
        reward = (self._last_dist - dist) - 1.0 * cost + (10.0 if self.outcome == Outcome.SUCCESS else 0.0)
        self._last_dist = dist
        info = self._info(cost)
        if self.arrival != "truth":
            info |= {"at_goal": at_goal, "goal_distance": dist}
        return self._obs((x, y, th)), float(reward), terminated, truncated, info

    def _heading_reached(self, theta: float) -> bool:
        """A footprint robot with a goal heading must also face it (a disc turns freely: its goal heading is
        not part of success)."""
        h = self.scene.goal_heading
        if h is None or self.scene.footprint is None:
            return True
        return abs(math.remainder(theta - h, 2 * math.pi)) <= self.limits.heading_tolerance

    def render(self):
        if self.render_mode != "rgb_array" or self.backend is None:
            return None
        return self.backend.render(self.size, self.trail, self.label)

    def close(self) -> None:
        if self.backend is not None:
            self.backend.close()
            self.backend = None


ARRIVALS = ("truth", "declared")
"""How an episode reaches its goal (:attr:`NavEnv.arrival`)."""

BACKENDS = {"pybullet": PyBulletBackend, "kinematic": KinematicEnvBackend}
assert tuple(BACKENDS) == BACKEND_NAMES
"""The env's worlds by name: PyBullet, and its kinematic 2-D test double."""


def _as_robot(robot, bumper) -> RobotSpec:
    """The env's robot: a :class:`RobotSpec`, a profile's name, or None (``disc``); a bump ring is for the
    disc."""
    spec = PROFILES["disc"] if robot is None else profile(robot) if isinstance(robot, str) else robot
    if not isinstance(spec, RobotSpec):
        raise TypeError(f"robot is a RobotSpec or a profile's name, got {type(robot).__name__}")
    if bumper is not None and spec.name != "disc":
        raise ValueError(f"a bump ring is for qfree's disc robot, not the {spec.name} profile")
    return spec
