"""The env's PyBullet world: World, Robot, the contact monitor, the lidar, built at every reset
(:class:`PyBulletBackend`).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from planner.scene import Scene
from sim.constants import (
    PHYSICS_HZ,
)
from sim.world.lidar import LidarConfig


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

    def __init__(
        self,
        scene: Scene,
        lidar: LidarConfig,
        drive: tuple[float, float] | None = None,
        urdf=None,
        wheels: tuple[float, float, float] | None = None,
    ) -> None:
        from sim.proofs.contacts import ContactMonitor
        from sim.world.bullet import pb
        from sim.world.lidar import scene_edges
        from sim.world.physics import WALL_HEIGHT, World
        from sim.world.robot import LoadedRobot, Robot, RobotConfig

        self.scene = scene
        self.lidar = lidar
        self.world = World(scene)
        body = RobotConfig(radius=scene.robot_radius, footprint=scene.footprint)
        if drive is not None:  # the robot's own top speed and turn rate, where its profile gives them
            body = replace(body, max_speed=drive[0], max_omega=drive[1])
        if wheels is not None:  # a differential-drive profile's own wheels: (radius, track, width)
            body = replace(body, wheel_radius=wheels[0], axle=wheels[1], wheel_width=wheels[2])
        # a robot's own URDF (sim.world.urdf.UrdfRobot) is loaded as itself; else qfree's generated robot
        self.robot = (
            Robot(self.world, scene.start, body)
            if urdf is None
            else LoadedRobot(self.world, scene.start, body, urdf)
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
        # Bullet's rays start just outside the robot's own body
        self._r0 = _ray_starts(scene, lidar.angles, lidar.mount)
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
        from sim.world.moving import Movers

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
        from sim.proofs.camera import TopDownCamera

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
        pose = robot.pose
        for k in range(substeps):
            world.step(observe=k >= first or k == substeps - 1)
            if poses is not None:
                poses.append(pose())
            if camera is not None:
                self._substeps += 1
                if self._substeps % self.camera_every == 0:
                    self.capture()
        self.bump = self.monitor.contact_steps > before
        self._sense()

    def _ranges_geometry(self) -> np.ndarray:
        """The scan cast in the scan plane against the edges within the sensor's reach (local frame)."""
        from sim.world.lidar import cast_along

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
        return cast_along(self.lidar.origin(x, y, self._pose[2]), cos, sin, r, edges)

    def _ranges_bullet(self) -> np.ndarray:
        from sim.world.bullet import pb

        x, y = self.world.to_local(self._pose[0], self._pose[1])  # rays are cast in the local frame
        th = self._pose[2]
        ct, st = math.cos(th), math.sin(th)
        u = np.zeros((len(self._cos), 3))
        u[:, 0] = self._cos * ct - self._sin * st
        u[:, 1] = self._sin * ct + self._cos * st
        centre = np.array([*self.lidar.origin(x, y, th), self.lidar_z])
        r0, r1 = self._r0, self.lidar.range_max
        froms, tos = (centre + r0[:, None] * u).tolist(), (centre + r1 * u).tolist()
        hits = pb.rayTestBatch(froms, tos, physicsClientId=self.world.client)
        frac = np.array([h[2] for h in hits])  # a miss reports fraction 1.0
        return r0 + frac * (r1 - r0)

    def render(self, size: tuple[int, int], trail, label: str | None = None) -> np.ndarray:
        from sim.output.overlay import Overlay
        from sim.proofs.camera import TopDownCamera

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


def _ray_starts(scene: Scene, angles: np.ndarray, mount=(0.0, 0.0)) -> np.ndarray:
    """Where each lidar ray from ``mount`` (on the base) leaves the robot's body, plus 5 mm [m]: the disc's
    edge, or along each bearing the farthest crossing of the footprint's boundary (a long body's sides are
    nearer than its reach)."""
    angles = np.asarray(angles, float)
    if scene.footprint is None:
        if mount == (0.0, 0.0):
            return np.full(len(angles), scene.robot_radius + 0.005)
        m = np.asarray(mount, float)
        along = m[0] * np.cos(angles) + m[1] * np.sin(angles)
        return -along + np.sqrt(along**2 - m @ m + scene.robot_radius**2) + 0.005
    import shapely
    from shapely.geometry import LineString

    from planner.footprint import footprint_polygon

    edge = footprint_polygon(scene.footprint).boundary
    far = 2 * scene.robot_radius + 1.0
    mx, my = mount
    out = []
    for a in angles:
        ray = LineString([(mx, my), (mx + far * math.cos(a), my + far * math.sin(a))])
        pts = shapely.get_coordinates(ray.intersection(edge))
        out.append(float(np.max(np.hypot(pts[:, 0] - mx, pts[:, 1] - my))) if len(pts) else 0.0)
    return np.array(out) + 0.005
