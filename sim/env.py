"""``qfree/Nav-v0``: a Gymnasium navigation environment on the PyBullet world (or the kinematic double).

Make it with the module-qualified id ``gymnasium.make("sim:qfree/Nav-v0", ...)``: Gymnasium 1.x has no
entry-point discovery, so the plain id ``"qfree/Nav-v0"`` exists only in a process that has imported ``sim``;
the ``"sim:"`` prefix makes Gymnasium import it first, which is what a worker started with spawn or
forkserver (Stable-Baselines3's ``SubprocVecEnv``) needs.

Observation (``Dict``): ``lidar`` ranges [m] (N rays, ray 0 ahead, counter-clockwise, measured from the
robot's centre; cast exactly in the scan plane against the world's prisms, or with PyBullet's ray casts,
see :class:`PyBulletBackend`), ``goal`` (distance [m], bearing [rad]) in the robot frame,
``pose`` (x [m], y [m], theta [rad] in [-pi, pi]) from odometry, ``twist`` (v [m/s], omega [rad/s]),
``bump`` (contact during the last step). Action: ``Box(-1, 1, (2,))`` scaled to (v, omega) within the
robot's limits; an action of another shape or with a non-finite value is a ``ValueError``. Control at
``control_hz`` (10 Hz) with 240 Hz physics substeps.

Reward: progress toward the goal [m] each step, +10 on success, -1 per step in contact. An episode
terminates on success (within ``goal_tolerance``; a footprint robot whose scene gives a goal heading also
within ``heading_tolerance`` of it) or on ``collision`` (in contact for ``STUCK_S`` without a
break), and is truncated at the step limit (the registered ``max_episode_steps``, 3000 = 300 s, or the
``max_steps`` argument). ``info`` (nothing from the wall clock):

- ``outcome``: ``running``, ``success``, ``collision`` or ``timeout`` (the vocabulary of ``qfree compare``);
- ``is_success``; ``contact_onsets``: contacts begun so far (a touch held over many steps counts once);
- ``cost``: 1 for a step with any contact, else 0 (the safety-gymnasium convention: ``sum(cost)`` is the
  number of steps in contact);
- ``path_length`` [m] driven so far, ``optimal_path_length`` [m] (the visibility-graph optimum for the
  robot's radius + margin; for a footprint robot the length driven by its (x, y, theta) lattice plan, at that
  plan's resolution: not a proven optimum; ``None`` when there is no path), ``sim_time`` [s] simulated so far.

Robots: a disc (``robot.radius``) or a polygon footprint (``robot.footprint``), built in PyBullet from it
(:mod:`sim.robot`); the lidar sits at the axle's midpoint (the pose's origin) either way, and the geometric
proof places the footprint polygon at every recorded pose. In the kinematic world a footprint robot's move is
refused when the polygon at the new pose would overlap something.

Scenes: ``scene=NAME_OR_PATH_OR_SCENE`` (fixed), or ``family=F`` (a generated scene per ``reset(seed=...)``),
or ``reset(options={"scene": NAME_OR_PATH, a scene dict or a Scene})`` to replay one. On a fixed scene every
reset is the same episode unless ``random_start=True`` (and optionally ``random_goal=True``): then the seed
draws the start pose (and the goal) uniformly from the free space of the robot's C-space.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass, replace
from pathlib import Path

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from planner.generate import FAMILIES, generate_scene
from planner.plan import DISC_CSPACE
from planner.scene import MAX_COORDINATE, Scene, load_scene, parse_scene
from sim.kinematic import KinematicBackend, LidarConfig
from sim.limits import (  # noqa: F401  (CONTROL_HZ and MAX_EPISODE_STEPS re-exported)
    COMMAND_OMEGA,
    COMMAND_SPEED,
    CONTROL_HZ,
    MAX_EPISODE_S,
    MAX_EPISODE_STEPS,
    PHYSICS_HZ,
)

PROOFS = ("contacts", "geometry", "camera")
"""The proofs of Q_free an env can record: contact polling (always on), the exact geometric clearance of the
footprint at every physics substep, and the camera's overlap count (PyBullet only)."""
WORLD = MAX_COORDINATE
"""Bound of the pose and goal-distance observations [m] (scenes may sit far from the origin)."""
STUCK_S = 5.0
"""An episode ends as ``collision`` after this long in continuous contact [s]."""
PLAN_CACHE = 256
"""Optimal lengths remembered (least recently used first out) [-]."""
RESET_OPTIONS = frozenset({"scene"})
"""The keys ``reset(options=...)`` understands."""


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


class PyBulletBackend:
    """The env's physics: World, Robot, contact monitor, lidar. Built at every reset.

    The lidar (``caster="geometry"``, the default) is cast exactly in its scan plane against the world's
    obstacle and wall edges within its range: every body is a vertical prism standing on the ground and
    taller than the plane, so the plane's cross-section is the scene's polygons. With ``caster="bullet"``
    the rays are PyBullet's ``rayTestBatch`` against the simulated bodies: the same distances but for
    Bullet's 1 mm collision margin on convex pieces (tested), at about four times the cost. The plane is
    mounted just above the robot's body (as a 2-D lidar on a real base is) when every obstacle
    and wall is taller than that mount, so its rays never cross the robot's own bounding box (Bullet tests
    every ray that starts inside that box against the robot's shapes: twice the cost); a scene with lower
    obstacles gets the lidar at half the lowest height, where it still sees them.

    Contacts are polled after every physics substep at which the robot could be touching something. At
    the start of each control step the robot's exact 2-D clearance from the scene's polygons and walls is
    known; its body moves at most ``reach`` per substep (``SPEED_SLACK`` times the fastest point of its body
    at the larger of its measured twist, the previous and the new command, capped by the robot's limits), and
    Bullet reports a contact from ``CONTACT_MARGIN`` apart; so no contact can begin before substep
    ``(clearance - CONTACT_MARGIN) / reach``, and the substeps before it run without the poll (the last
    substep of a control step is always polled). A test checks this gives the same contacts, step by step,
    as polling after every substep.
    """

    HAS_CAMERA = True
    """Renders frames with PyBullet's camera: the camera proof can run."""
    COPYABLE = False
    """Owns a physics client: a reset env cannot be copied or pickled."""

    CONTACT_MARGIN = 0.05
    """Distance at which a contact may be reported: Bullet's 0.02 m contact breaking threshold, the body's
    collision cylinder 1 mm wider than the scene's radius, and slack [m]."""
    SPEED_SLACK = 1.5
    """Factor on the fastest wheel rim speed bounding the body's speed (velocity-control overshoot) [-]."""

    def __init__(self, scene: Scene, lidar: LidarConfig) -> None:
        from sim.bullet import pb
        from sim.kinematic import scene_edges
        from sim.proofs import ContactMonitor
        from sim.robot import Robot, RobotConfig
        from sim.world import WALL_HEIGHT, World

        self.scene = scene
        self.lidar = lidar
        self.world = World(scene)
        self.robot = Robot(
            self.world, scene.start, RobotConfig(radius=scene.robot_radius, footprint=scene.footprint)
        )
        self.monitor = ContactMonitor(self.robot.id, self.world.bodies, clearance_every=10**9)
        self.world.subscribe(self.monitor)
        self.physics_hz = PHYSICS_HZ
        self.radius = scene.robot_radius
        cid = self.world.client
        top = max(
            pb.getAABB(self.robot.id, link, physicsClientId=cid)[1][2]
            for link in range(-1, pb.getNumJoints(self.robot.id, physicsClientId=cid))
            if pb.getCollisionShapeData(self.robot.id, link, physicsClientId=cid)
        )
        lowest = min([WALL_HEIGHT, *(o.height for o in scene.obstacles)])
        self.lidar_z = top + 0.01 if lowest > top + 0.03 else 0.5 * lowest
        """Height of the lidar's scan plane [m]."""
        self._cos, self._sin = np.cos(lidar.angles), np.sin(lidar.angles)
        self._r0 = _ray_starts(scene, lidar.angles)  # Bullet's rays start just outside the robot's own body
        casters = {"geometry": self._ranges_geometry, "bullet": self._ranges_bullet}
        if lidar.caster not in casters:
            raise ValueError(f"lidar caster must be one of {', '.join(casters)}, got {lidar.caster!r}")
        self.ranges = casters[lidar.caster]
        self._step_bare = pb.stepSimulation
        edges = scene_edges(scene)  # the clearance bound's segments, and the geometric lidar's
        ox, oy = self.world.origin
        self._local_edges = edges - np.array([ox, oy, ox, oy])
        self._edge_lo = np.minimum(self._local_edges[:, :2], self._local_edges[:, 2:])
        self._edge_hi = np.maximum(self._local_edges[:, :2], self._local_edges[:, 2:])
        a, b = edges[:, :2], edges[:, 2:]
        self._ea, self._eab = a, b - a
        self._eab2 = np.maximum((self._eab * self._eab).sum(axis=1), 1e-300)
        self.bump = False
        self._camera = None
        self._overlay = None
        cfg = self.robot.cfg
        # a disc's rim is near its wheels (SPEED_SLACK covers it, tested); a footprint's farthest point may be
        # far outside the track, so its circumscribed radius is the lever
        lever = cfg.track / 2 if scene.footprint is None else max(cfg.track / 2, self.radius)
        self.reach = self.SPEED_SLACK * (cfg.max_speed + cfg.max_omega * lever) / PHYSICS_HZ
        """Bound on the body's travel in one physics substep [m]."""
        from sim.moving import Movers

        self.movers = Movers(scene)
        self.gate = not self.movers
        """Skip the contact poll on substeps that cannot hold a contact (False: poll after every one; always
        with moving obstacles, which the clearance bound does not follow)."""
        self.poses: list[tuple[float, float, float]] | None = None
        """With the geometric proof on: the base pose after every physics substep (world frame)."""
        self.pose_dt = 1.0 / PHYSICS_HZ
        """Time between recorded poses [s]."""
        self.camera = None
        self.camera_every = 0
        self.first_overlap: tuple[float, float, float, int] | None = None
        """The first camera frame with robot pixels on obstacle pixels: (t, x, y, pixels)."""
        self.on_frame = None
        """Called with (rgb, overlap pixels) for every proof camera frame."""
        self._substeps = 0
        self._last_cmd = 0.0
        self._sense()
        self._clear, self._clear_pose = -math.inf, self._pose[:2].copy()

    def reset(self) -> None:  # the world is new: nothing to reset
        pass

    def record(self, geometry: bool, camera_size: tuple[int, int] | None, camera_every: int) -> None:
        """Turn on the geometric proof (a pose per substep) and the camera proof (a frame every
        ``camera_every`` substeps and one now)."""
        from sim.proofs import TopDownCamera

        if geometry:
            self.poses = [tuple(self._pose)]
            self.monitor.clearance_every = 8  # and Bullet's own distance, every 8 polled substeps
        if camera_size is not None:
            self.camera = TopDownCamera(self.world, self.robot.id, camera_size, self.robot.marker_link)
            self.camera_every = camera_every
            self.capture()

    def capture(self) -> None:
        """One proof camera frame: render the robot's window, count its pixels on obstacle pixels."""
        x, y, _ = self.robot.pose()
        rgb, robot_px = self.camera.render((x, y, self.radius + 0.02))
        overlap = self.camera.check(robot_px)
        if overlap and self.first_overlap is None:
            self.first_overlap = (self.world.time, x, y, overlap)
        if self.on_frame is not None:
            self.on_frame(rgb, overlap)

    def _sense(self) -> None:  # once per control step: the observation reads these
        self._pose = np.array(self.robot.pose())
        self._twist = np.array(self.robot.twist())

    @property
    def pose(self) -> np.ndarray:
        return self._pose.copy()

    @property
    def twist(self) -> np.ndarray:
        return self._twist.copy()

    @property
    def contacts(self) -> int:
        return self.monitor.count

    @property
    def time(self) -> float:
        return self.world.time

    def clearance(self) -> float:
        """Exact 2-D clearance of the robot's disc from the scene's obstacles and walls [m]."""
        ap = self._pose[:2] - self._ea
        t = np.clip((ap * self._eab).sum(axis=1) / self._eab2, 0.0, 1.0)
        d = np.hypot(*(ap - t[:, None] * self._eab).T)
        # distance to the nearest edge: the centre cannot get inside an obstacle without first coming
        # within the gate of its boundary, so this is the clearance wherever the gate can be open
        return float(d.min()) - self.radius

    def apply(self, v: float, omega: float, dt: float) -> None:
        robot = self.robot
        robot.command(v, omega)
        before = self.monitor.contact_steps
        substeps = round(dt * self.physics_hz)
        first = 0  # the first substep at which a contact could exist
        if self.gate and not self.monitor.touching:
            # clearance is 1-Lipschitz in the position: the last exact value, less the distance moved since,
            # bounds it; the exact value is recomputed only when that bound could matter
            moved = math.hypot(*(self._pose[:2] - self._clear_pose))
            clear = self._clear - moved
            if clear <= self.CONTACT_MARGIN + substeps * self.reach:
                clear = self._clear = self.clearance()
                self._clear_pose = self._pose[:2].copy()
            # the body's fastest point moves at |v| + |omega| r; over this step the wheels go from their
            # speeds now toward the new command, so the larger of the speed now (measured), the previous
            # and the new command bounds it, with SPEED_SLACK for the motors' overshoot
            r = self.radius
            fastest = max(
                abs(self._twist[0]) + abs(self._twist[1]) * r,
                abs(robot.v_cmd) + abs(robot.omega_cmd) * r,
                self._last_cmd,
            )
            reach = min(self.reach, self.SPEED_SLACK * fastest / self.physics_hz + 1e-6)
            first = max(0, math.floor((clear - self.CONTACT_MARGIN) / reach))
        self._last_cmd = abs(robot.v_cmd) + abs(robot.omega_cmd) * self.radius
        poses, camera, world = self.poses, self.camera, self.world
        if poses is None and camera is None and not self.movers:  # the substeps before ``first`` run bare
            bare = min(first, substeps - 1)
            step, cid = self._step_bare, world.client
            for _ in range(bare):
                step(physicsClientId=cid)
            world.step_count += bare
            for _ in range(substeps - bare):
                world.step()
            substeps = 0
        for k in range(substeps):
            world.step(observe=k >= first or k == substeps - 1)
            if poses is not None:
                poses.append(self.robot.pose())
            if camera is not None:
                self._substeps += 1
                if self._substeps % self.camera_every == 0:
                    self.capture()
        self.bump = self.monitor.contact_steps > before
        self._sense()

    def _ranges_geometry(self) -> np.ndarray:
        """The scan cast in the scan plane against the edges within the sensor's reach (local frame)."""
        from sim.kinematic import cast_along

        x, y = self.world.to_local(self._pose[0], self._pose[1])
        r = self.lidar.range_max
        near = np.all((self._edge_lo <= (x + r, y + r)) & (self._edge_hi >= (x - r, y - r)), axis=1)
        ct, st = math.cos(self._pose[2]), math.sin(self._pose[2])
        cos = self._cos * ct - self._sin * st
        sin = self._sin * ct + self._cos * st
        edges = self._local_edges[near]
        if self.movers:  # where they are now, in the local frame
            ox, oy = self.world.origin
            edges = np.vstack([edges, self.movers.edges(self.world.time, (-ox, -oy))])
        return cast_along((x, y), cos, sin, r, edges)

    def _ranges_bullet(self) -> np.ndarray:
        from sim.bullet import pb

        x, y = self.world.to_local(self._pose[0], self._pose[1])  # rays are cast in the local frame
        th = self._pose[2]
        ct, st = math.cos(th), math.sin(th)
        u = np.zeros((len(self._cos), 3))
        u[:, 0] = self._cos * ct - self._sin * st
        u[:, 1] = self._sin * ct + self._cos * st
        centre = np.array([x, y, self.lidar_z])
        r0, r1 = self._r0, self.lidar.range_max
        froms, tos = (centre + r0[:, None] * u).tolist(), (centre + r1 * u).tolist()
        hits = pb.rayTestBatch(froms, tos, physicsClientId=self.world.client)
        frac = np.array([h[2] for h in hits])  # a miss reports fraction 1.0
        return r0 + frac * (r1 - r0)

    def render(self, size: tuple[int, int], trail, label: str | None = None) -> np.ndarray:
        from sim.overlay import Overlay
        from sim.proofs import TopDownCamera

        if self._camera is None:
            self._camera = TopDownCamera(self.world, self.robot.id, size, self.robot.marker_link)
            ends = np.array([self.scene.start[:2], self.scene.goal])
            self._overlay = Overlay(self._camera, self.scene, ends, draw_path=False, label=label)
        pose = self.robot.pose()
        rgb, mask = self._camera.render((pose[0], pose[1], self.radius + 0.02))
        self._camera.check(mask)
        v = float(self.robot.twist()[0])
        return self._overlay.draw(rgb, trail, self.world.time, v, 0, self.monitor.count, pose)

    def close(self) -> None:
        self.world.close()


class NavEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": CONTROL_HZ}

    def __init__(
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
    ) -> None:
        if scene is not None and family is not None:
            raise ValueError("give scene or family, not both (a family draws a new scene each reset)")
        if scene is None and family is None:
            scene = "u_trap"
        if family is not None and family not in FAMILIES:
            raise ValueError(f"unknown family {family!r} (choose from {', '.join(FAMILIES)})")
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {', '.join(map(repr, BACKENDS))}, got {backend!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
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
                f"control_hz must be a whole number dividing the physics rate {PHYSICS_HZ}, "
                f"got {control_hz!r}"
            )
        proofs = tuple(proofs)
        unknown = sorted(set(proofs) - set(PROOFS))
        if unknown or "contacts" not in proofs:
            raise ValueError(f"proofs must include 'contacts' and be among {PROOFS}, got {proofs!r}")
        if "camera" in proofs and not BACKENDS[backend].HAS_CAMERA:
            raise ValueError("the camera proof needs backend='pybullet' (the kinematic world has no camera)")
        if isinstance(fps, bool) or not isinstance(fps, int) or fps < 1 or PHYSICS_HZ % fps:
            raise ValueError(
                f"fps must be a whole number dividing the physics rate {PHYSICS_HZ}, got {fps!r}"
            )
        from planner.plan import CSPACES

        if cspace not in CSPACES:
            raise ValueError(f"cspace must be one of {', '.join(CSPACES)}, got {cspace!r}")
        self.cspace = cspace
        """How L* draws the disc's C-obstacles (``polygonal`` or ``exact``)."""
        self.label = label
        """What the frames' header names first (the episode loop gives ``scene [agent]``; None: the scene)."""
        self.fixed_scene = None if scene is None else _as_scene(scene)
        """The scene every reset uses (validated here, not at the first reset), or None for a family."""
        self.family = family
        self.backend_kind = backend
        self.render_mode = render_mode
        self.lidar = lidar or LidarConfig()
        self.limits = limits or EnvLimits()
        self.size = size
        self.random_start = bool(random_start)
        self.random_goal = bool(random_goal)
        self.max_steps = max_steps
        self.control_hz = control_hz
        self.metadata = {**self.metadata, "render_fps": control_hz}
        self.dt = 1.0 / control_hz
        self.proofs = tuple(p for p in PROOFS if p in proofs)
        self.fps = fps
        self.frame_sink = frame_sink
        """Called with each proof camera frame, drawn with the overlay (an MP4 writer's ``write``)."""
        from sim.noise import Noise

        self.noise = noise if noise is not None else Noise()
        """What the agent's senses and wheels get wrong (:mod:`sim.noise`; off by default)."""
        self._noise = None
        self.shown_path = None
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.observation_space = spaces.Dict(
            {
                "lidar": spaces.Box(0.0, self.lidar.range_max, (self.lidar.rays,), np.float32),
                "goal": spaces.Box(np.array([0.0, -math.pi]), np.array([WORLD, math.pi]), dtype=np.float64),
                "pose": spaces.Box(
                    np.array([-WORLD, -WORLD, -math.pi]), np.array([WORLD, WORLD, math.pi]), dtype=np.float64
                ),
                "twist": spaces.Box(-10.0, 10.0, (2,), np.float64),
                "bump": spaces.MultiBinary(1),
            }
        )
        self.backend = None
        self.scene: Scene | None = None
        self._pending = None
        self._resetting = False
        self._plan_cache: OrderedDict[str, float | None] = OrderedDict()
        self._free_cache: OrderedDict[str, object] = OrderedDict()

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

    def _pick_scene(self, seed: int | None, options: dict | None) -> Scene:
        if options is not None:
            if not isinstance(options, dict):
                raise TypeError(f"options must be a dict, got {type(options).__name__}")
            unknown = sorted(set(options) - RESET_OPTIONS)
            if unknown:
                raise ValueError(f"unknown reset option(s) {unknown} (known: {sorted(RESET_OPTIONS)})")
        chosen = (options or {}).get("scene")
        if chosen is not None:
            scene = _as_scene(chosen)
        elif self.fixed_scene is not None:
            scene = self.fixed_scene
        else:
            scene_seed = seed if seed is not None else int(self.np_random.integers(0, 2**31 - 1))
            return generate_scene(self.family, scene_seed, 0)
        scene = scene.as_world()  # the world is simulated; an agent's map is its own business
        if self.random_start or self.random_goal:
            scene = self._randomised(scene)
        return scene

    def _randomised(self, scene: Scene) -> Scene:
        """The scene with its start pose (and goal) drawn from the free space with the env's generator."""
        from planner.cspace import configuration_space, free_point_test

        key = repr(scene.to_dict())
        if key not in self._free_cache:
            self._free_cache[key] = free_point_test(configuration_space(scene))
            while len(self._free_cache) > 16:
                self._free_cache.popitem(last=False)
        is_free = self._free_cache[key]
        xmin, ymin, xmax, ymax = scene.bounds

        def draw() -> tuple[float, float]:
            for _ in range(10_000):
                x, y = self.np_random.uniform((xmin, ymin), (xmax, ymax))
                if is_free(float(x), float(y)):
                    return float(x), float(y)
            raise ValueError(f"scene {scene.name!r}: no free configuration found in 10000 draws")

        start = scene.start
        if self.random_start:
            x, y = draw()
            start = (x, y, float(self.np_random.uniform(-math.pi, math.pi)))
        goal = draw() if self.random_goal else scene.goal
        return replace(scene, start=start, goal=goal)

    def optimal_length(self, scene: Scene) -> float | None:
        key = repr(scene.to_dict())
        if key in self._plan_cache:
            self._plan_cache.move_to_end(key)
        else:
            if scene.footprint is not None:  # the lattice plan's length, at its resolution
                from planner.rotation import plan_footprint

                f = plan_footprint(scene, scene.footprint, scene.goal_heading)
                self._plan_cache[key] = f.length if f.motions else None
            else:
                from planner.plan import prepare

                r = prepare(scene, self.cspace).query(scene.start[:2], scene.goal)
                self._plan_cache[key] = r.length if r.solved else None
            while len(self._plan_cache) > PLAN_CACHE:
                self._plan_cache.popitem(last=False)
        return self._plan_cache[key]

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        scene = self._pick_scene(seed, options)
        if self.backend is not None:
            self.backend.close()
            self.backend = None
        self.scene = scene
        self.backend = BACKENDS[self.backend_kind](self.scene, self.lidar)
        self.backend.reset()
        self._overlay = None
        self._pending = None
        self.backend.on_frame = self._frame
        self._resetting = True  # the frame at reset is drawn once the path to show is known
        self.backend.record(
            "geometry" in self.proofs, self.size if "camera" in self.proofs else None, PHYSICS_HZ // self.fps
        )
        self._resetting = False
        self.optimal = self.optimal_length(self.scene)
        self.path_length = 0.0
        self.steps = 0
        self.stuck = 0
        self.outcome = "running"
        self.trail = [[0.0, *(float(q) for q in self.backend.pose)]]
        self._last_dist = self._goal_distance()
        self._noise = None
        if self.noise.active:
            from sim.noise import NoiseState
            from sim.robot import RobotConfig

            track = RobotConfig(radius=self.scene.robot_radius, footprint=self.scene.footprint).track
            self._noise = NoiseState(self.noise, np.random.default_rng(self.np_random.integers(2**63)), track)
        return self._obs(), self._info(0)

    def noise_report(self) -> dict | None:
        """What the episode's noise drew (wheel gains, the pose observation's drift now), or None."""
        return None if self._noise is None else self._noise.record()

    # ------------------------------------------------------------------ proofs

    def show_path(self, waypoints) -> None:
        """Draw this path in the proof camera's frames (the planned agent's plan)."""
        self.shown_path = None if waypoints is None else np.asarray(waypoints, float)
        self._overlay = None

    def _frame(self, rgb: np.ndarray, overlap: int) -> None:
        if self.frame_sink is None:
            return
        b = self.backend
        state = (b.world.time, float(b.twist[0]), b.robot.pose())  # of the instant the frame shows
        if self._resetting:
            self._pending = (rgb, overlap, *state)
            return
        self._draw(rgb, overlap, *state)

    def flush_frames(self) -> None:
        """Draw a frame still held back (the one at reset, when the episode ends before its first step)."""
        if self._pending is not None:
            self._draw(*self._pending)
            self._pending = None

    def _draw(self, rgb: np.ndarray, overlap: int, t: float, v: float, pose) -> None:
        if self._overlay is None:
            from sim.overlay import Overlay

            path = self.shown_path
            ends = np.array([self.scene.start[:2], self.scene.goal])
            self._overlay = Overlay(
                self.backend.camera,
                self.scene,
                ends if path is None else path,
                draw_path=path is not None,
                label=self.label,
            )
        contacts = self.backend.monitor.count
        self.frame_sink(self._overlay.draw(rgb, self.trail, t, v, overlap, contacts, pose))

    def proof_report(self) -> dict:
        """The episode's proofs so far: contacts always; the exact geometric clearance of the footprint at
        every recorded pose [m] (negative: an overlap) with the geometric proof; the most robot pixels on
        obstacle pixels in one frame, and the frames checked, with the camera proof (else ``None``). Where
        each proof first failed: ``contact_events[0]``, ``geometry_first_overlap`` (t, position, depth_m,
        body) and ``camera_first_overlap`` (t, position, pixels), None where it did not."""
        from sim.proofs import first_overlap, trajectory_clearance

        b = self.backend
        poses = b.poses
        clearance = overlap = None
        if poses is not None:
            xy = np.asarray(poses, float)
            fp = self.scene.footprint
            clearance, _ = trajectory_clearance(self.scene, xy, self.scene.robot_radius, b.pose_dt, fp)
            if clearance < 0.0:
                overlap = first_overlap(self.scene, xy, self.scene.robot_radius, b.pose_dt, fp)
        camera = getattr(b, "camera", None)
        monitor = getattr(b, "monitor", None)
        seen = getattr(b, "first_overlap", None)
        return {
            "checks_run": list(self.proofs),
            "contacts": int(b.contacts),
            "contact_steps": int(monitor.contact_steps) if monitor is not None else None,
            "contact_events": [e.to_dict() for e in monitor.events] if monitor is not None else [],
            "min_clearance_m": clearance,
            "min_clearance_physics_m": (
                None if monitor is None or math.isinf(monitor.min_clearance) else float(monitor.min_clearance)
            ),
            "overlap_pixels": None if camera is None else int(camera.max_overlap),
            "frames_checked": 0 if camera is None else int(camera.frames_checked),
            "geometry_first_overlap": overlap,
            "camera_first_overlap": None
            if seen is None
            else {
                "t": round(seen[0], 6),
                "position": [round(seen[1], 6), round(seen[2], 6)],
                "pixels": int(seen[3]),
            },
        }

    def _goal_distance(self) -> float:
        x, y, _ = self.backend.pose
        return math.hypot(self.scene.goal[0] - x, self.scene.goal[1] - y)

    def _obs(self, pose=None) -> dict:
        x, y, th = self.backend.pose if pose is None else pose
        ranges = self.backend.ranges()
        if self._noise is not None:  # what the agent senses: its odometry drifts, its lidar is noisy
            x, y = x + float(self._noise.drift[0]), y + float(self._noise.drift[1])
            ranges = self._noise.ranges(ranges, self.lidar.range_max)
        th = math.atan2(math.sin(th), math.cos(th))  # inside the observation space whatever the start theta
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
            "is_success": self.outcome == "success",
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
        if self._noise is not None:
            v, omega = self._noise.command(v, omega)
        self.backend.apply(v, omega, self.dt)
        self.steps += 1
        x, y, th = (float(q) for q in self.backend.pose)
        self.path_length += math.hypot(x - bx, y - by)
        if self._noise is not None:
            self._noise.moved(math.hypot(x - bx, y - by))
        self.trail.append([self.steps * self.dt, x, y, th])
        dist = math.hypot(self.scene.goal[0] - x, self.scene.goal[1] - y)
        cost = int(self.backend.bump)
        self.stuck = self.stuck + 1 if cost else 0
        terminated = truncated = False
        if dist <= self.limits.goal_tolerance and self._heading_reached(th):
            self.outcome, terminated = "success", True
        elif self.stuck * self.dt >= STUCK_S - 1e-9:
            self.outcome, terminated = "collision", True
        elif self.steps >= self.step_limit:
            self.outcome, truncated = "timeout", True
        reward = (self._last_dist - dist) - 1.0 * cost + (10.0 if self.outcome == "success" else 0.0)
        self._last_dist = dist
        return self._obs((x, y, th)), float(reward), terminated, truncated, self._info(cost)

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


class OutcomeAtTimeLimit(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """``info["outcome"]`` is ``"timeout"`` when a wrapper inside this one truncates an episode that the env
    itself still calls ``"running"``: Gymnasium's ``TimeLimit``, which ``gymnasium.make`` adds with the
    registered ``max_episode_steps`` (3000) or the one given to it, counts steps outside the env. The env's
    own limit (``max_steps``) says ``"timeout"`` itself. Registered as ``qfree/Nav-v0``'s additional wrapper,
    so ``make`` puts it outermost."""

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if truncated and not terminated and info.get("outcome") == "running":
            info = {**info, "outcome": "timeout"}
        return obs, reward, terminated, truncated, info


class KinematicEnvBackend(KinematicBackend):
    """The kinematic double as an env backend: poses recorded per control step, frames drawn in 2-D."""

    HAS_CAMERA = False
    COPYABLE = True

    def record(self, geometry: bool, camera_size, camera_every: int) -> None:
        self.poses = [tuple(self.pose)] if geometry else None
        self.pose_dt = 0.0

    def apply(self, v: float, omega: float, dt: float) -> None:
        super().apply(v, omega, dt)
        self.pose_dt = dt  # a pose per control step
        if self.poses is not None:
            self.poses.append(tuple(self.pose))

    def render(self, size, trail, label: str | None = None) -> np.ndarray:
        frame, self._least = _kinematic_frame(
            self.scene, self, trail, size, label, getattr(self, "_least", None)
        )
        return frame


def _kinematic_frame(scene: Scene, backend, trail, size, label=None, least=None) -> tuple[np.ndarray, float]:
    """The kinematic world drawn as the PyBullet camera frames it: walls, obstacles, trail, robot, start,
    goal and the same overlay line; and the least clearance of the frames so far (``least`` and this one)."""
    import cv2

    from sim.overlay import FlatCamera, Overlay

    cam = FlatCamera(scene, size)

    def px(pts):
        return np.round(cam.to_pixels(pts)).astype(np.int32)

    w, h = size
    img = np.full((h, w, 3), 255, np.uint8)
    xmin, ymin, xmax, ymax = scene.bounds
    t = max(1, round(0.2 / cam.mpp))  # the walls' thickness outside the bounds, as in the World
    (c0, r0), (c1, r1) = px([[xmin, ymax], [xmax, ymin]])
    cv2.rectangle(img, (int(c0) - t, int(r0) - t), (int(c1) + t, int(r1) + t), (38, 38, 38), -1)
    cv2.rectangle(img, (int(c0), int(r0)), (int(c1), int(r1)), (255, 255, 255), -1)
    for o in scene.obstacles:
        cv2.fillPoly(img, [px(o.vertices)], (77, 77, 84))
    x, y, th = backend.pose
    if scene.footprint is not None:
        from planner.footprint import footprint_at

        body = footprint_at(scene.footprint, x, y, th)
        cv2.fillPoly(img, [px(np.asarray(body.exterior.coords))], (217, 38, 38))
    else:
        c = px([[x, y]])[0]
        cv2.circle(img, (int(c[0]), int(c[1])), max(1, int(scene.robot_radius / cam.mpp)), (217, 38, 38), -1)

    overlay = Overlay(cam, scene, np.array([scene.start[:2], scene.goal]), draw_path=False, label=label)
    if least is not None:
        overlay.least = least
    frame = overlay.draw(
        img, trail, float(backend.time), float(backend.twist[0]), None, backend.contacts, (x, y, th)
    )
    return frame, overlay.least


def _ray_starts(scene: Scene, angles: np.ndarray) -> np.ndarray:
    """Where each lidar ray leaves the robot's body, plus 5 mm [m]: the disc's radius, or along each bearing
    the farthest crossing of the footprint's boundary (a long body's sides are nearer than its reach)."""
    if scene.footprint is None:
        return np.full(len(angles), scene.robot_radius + 0.005)
    import shapely
    from shapely.geometry import LineString

    from planner.footprint import footprint_polygon

    edge = footprint_polygon(scene.footprint).boundary
    far = 2 * scene.robot_radius + 1.0
    out = []
    for a in np.asarray(angles, float):
        cut = LineString([(0.0, 0.0), (far * math.cos(a), far * math.sin(a))]).intersection(edge)
        pts = shapely.get_coordinates(cut)
        out.append(float(np.max(np.hypot(pts[:, 0], pts[:, 1]))) if len(pts) else 0.0)
    return np.array(out) + 0.005


BACKENDS = {"pybullet": PyBulletBackend, "kinematic": KinematicEnvBackend}
"""The env's worlds by name: PyBullet, and its kinematic 2-D test double."""


def _as_scene(spec) -> Scene:
    """A scene from a bundled name or path, a ``qfree-scene/1`` dict, or a Scene; anything else is refused."""
    if isinstance(spec, Scene):
        scene = spec
    elif isinstance(spec, dict):
        scene = parse_scene(spec, "<scene dict>")
    elif isinstance(spec, str | Path):
        scene = load_scene(spec)
    else:
        raise TypeError(
            f"a scene is a bundled name, a path, a scene dict or a Scene, got {type(spec).__name__}"
        )
    if scene.footprint is not None:  # (a disc of any radius runs; the CLI refuses what it cannot build)
        from sim.limits import robot_problem

        problem = robot_problem(scene, "qfree/Nav-v0")
        if problem:
            raise ValueError(problem)
    return scene
