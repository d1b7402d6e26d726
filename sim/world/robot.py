"""A differential-drive robot built from the scene's robot: a disc body (``robot.radius``) or an extruded
polygon (``robot.footprint``), two driven wheels, two casters.

The URDF is generated for each radius. What makes it track commanded (v, omega), as measured in PyBullet: real
cylinders (``URDF_USE_IMPLICIT_CYLINDER``); wheel lateral friction 1 and no spinning/rolling friction;
frictionless casters; three-point support (front caster on the ground, rear caster a few mm above it) with the
centre of mass ahead of the axle. The wheels sit inside the disc, so the disc is the whole footprint and its
centre (the base frame origin, on the axle) is the configuration (x, y, theta) the planner reasons about.

A footprint robot's body is the footprint extruded, one convex collision mesh per piece of its convex
decomposition (a concave footprint stays concave; Bullet hulls each mesh). Its wheels sit on the axle at the
origin, inside the footprint's inscribed disc, and its casters on the x axis inside that disc too; the
footprint is the whole outline.

A visual-only copy of the footprint (the disc, or the polygon's pieces) rides above the tallest obstacle: the
top-down camera always sees the robot, and its pixels are the footprint in the overlap check.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

from sim.constants import (
    MAX_FOOTPRINT_RADIUS,
    MAX_OMEGA,
    MAX_RADIUS,
    MAX_SPEED,
    MIN_INSCRIBED,
    MIN_RADIUS,
    RADIUS,
)
from sim.world.bullet import pb, quiet

WHEEL_INSET = 0.01
"""A footprint robot's wheels keep this far inside its inscribed disc [m]."""
CASTER_INSET = 0.025
"""A profile's generated robot has its casters' centres this far inside the footprint's reach along its x
axis (a caster is a 0.02 m sphere) [m]."""

ROBOT_RGBA = (0.85, 0.15, 0.15, 1.0)
EMPTY_ARENA = {
    "format": "qfree-scene/1",
    "name": "empty",
    "bounds": [-15, -15, 15, 15],
    "start": [0, 0, 0.3],
    "goal": [1, 1],
    "obstacles": [],
}
"""A 30 m arena with no obstacles, for measuring the robot by itself."""


@dataclass(frozen=True, slots=True)
class RobotConfig:
    """Geometry and drive limits of the differential-drive robot."""

    radius: float = RADIUS
    """Footprint (disc) radius [m]; for a polygon footprint its circumscribed radius."""
    footprint: tuple[tuple[float, float], ...] | None = None
    """The polygon footprint in the robot frame (x forward, y left, origin on the axle) [m]; None: a disc."""
    wheel_radius: float = 0.05
    """Driven wheel radius [m]."""
    wheel_width: float = 0.025
    """Driven wheel width [m]."""
    body_height: float = 0.10
    """Disc body height [m]."""
    mass: float = 3.0
    """Body mass [kg]."""
    wheel_torque: float = 3.0
    """Wheel motor torque limit [N m]."""
    max_speed: float = MAX_SPEED
    """Forward speed limit [m/s]."""
    max_omega: float = MAX_OMEGA
    """Turn rate limit [rad/s]."""
    axle: float | None = None
    """The track a robot's profile gives (its wheels where its maker puts them, inside the footprint)
    [m]; None: the wheels inside the disc, or a footprint's inscribed disc."""

    @property
    def inner(self) -> float:
        """The radius of the disc about the axle's midpoint inside the body [m]."""
        if self.footprint is None:
            return self.radius
        from planner.footprint import inscribed_radius

        return inscribed_radius(self.footprint)

    @property
    def track(self) -> float:
        """Distance between the wheel contact centres [m]."""
        if self.axle is not None:
            return self.axle
        if self.footprint is None:
            return 2 * (self.radius - 0.03 - self.wheel_width / 2)
        # the wheel's rectangle (2 wheel radii long, its width wide) inside the inscribed disc
        outer = math.sqrt(max(self.inner**2 - self.wheel_radius**2, 0.0)) - WHEEL_INSET
        return 2 * (outer - self.wheel_width / 2)


def prism_pieces(footprint, z0: float, height: float) -> list[str]:
    """OBJ texts, one closed convex prism per convex piece of the footprint, from z0 to z0 + height (a file
    each: one collision mesh per piece)."""
    from planner.cspace import convex_decomposition
    from planner.footprint import footprint_polygon
    from sim.world.physics import prism_obj

    return [prism_obj([piece], height, z0) for piece in convex_decomposition(footprint_polygon(footprint))]


def robot_urdf(cfg: RobotConfig, marker_z: float, meshes: Path | None = None) -> str:
    """The robot's URDF; a footprint robot's meshes are written into the directory ``meshes``."""
    r = cfg.radius if cfg.footprint is None else cfg.inner
    wr, ww = cfg.wheel_radius, cfg.wheel_width
    y = cfg.track / 2
    caster_r = 0.02
    front, back = 0.65 * r, -0.65 * r
    if cfg.axle is not None:  # just inside the footprint's own reach along its x axis, ahead and behind
        ahead, behind = _on_axis(cfg.footprint)
        front, back = ahead - CASTER_INSET, behind + CASTER_INSET
    caster_z = -wr + caster_r  # sphere centre height relative to the axle, touching the ground
    body_z = -wr + 0.03 + cfg.body_height / 2  # 3 cm ground clearance under the disc
    com_x = 0.25 * front  # ahead of the axle: the front caster carries the load
    m = cfg.mass
    ixx = m * (3 * r * r + cfg.body_height**2) / 12
    izz = m * r * r / 2
    body = f"""<collision><origin xyz="0 0 {body_z:.6f}"/><geometry><cylinder radius="{r}" length="{cfg.body_height}"/></geometry></collision>
    <visual><origin xyz="0 0 {body_z:.6f}"/><geometry><cylinder radius="{r}" length="{cfg.body_height}"/></geometry></visual>"""
    marker = f'<visual><geometry><cylinder radius="{r}" length="0.002"/></geometry></visual>'
    if cfg.footprint is not None:
        if meshes is None:
            raise ValueError("a footprint robot's URDF needs a directory for its meshes")
        izz, ixx = _polygon_inertia(cfg.footprint, m)
        ixx += m * cfg.body_height**2 / 12
        body, marker = "", ""
        bottom = body_z - cfg.body_height / 2
        for k, text in enumerate(prism_pieces(cfg.footprint, bottom, cfg.body_height)):
            path = meshes / f"body{k}.obj"
            path.write_text(text)
            mesh = f'<geometry><mesh filename="{path}"/></geometry>'
            body += f"<collision>{mesh}</collision><visual>{mesh}</visual>"
        for k, text in enumerate(prism_pieces(cfg.footprint, 0.0, 0.002)):
            path = meshes / f"marker{k}.obj"
            path.write_text(text)
            marker += f'<visual><geometry><mesh filename="{path}"/></geometry></visual>'

    def wheel(name: str, side: float) -> str:
        return f"""
  <link name="{name}">
    <inertial><mass value="0.2"/><inertia ixx="0.0002" iyy="0.0002" izz="0.0003" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin rpy="1.5707963 0 0"/><geometry><cylinder radius="{wr}" length="{ww}"/></geometry></collision>
    <visual><origin rpy="1.5707963 0 0"/><geometry><cylinder radius="{wr}" length="{ww}"/></geometry></visual>
  </link>
  <joint name="{name}_joint" type="continuous">
    <parent link="base"/><child link="{name}"/><origin xyz="0 {side * y:.6f} 0"/><axis xyz="0 1 0"/>
  </joint>"""

    return f"""<?xml version="1.0"?>
<robot name="qfree_diffdrive">
  <link name="base">
    <inertial><origin xyz="{com_x:.6f} 0 {body_z:.6f}"/><mass value="{m}"/>
      <inertia ixx="{ixx:.6f}" iyy="{ixx:.6f}" izz="{izz:.6f}" ixy="0" ixz="0" iyz="0"/></inertial>
    {body}
    <collision><origin xyz="{front:.6f} 0 {caster_z:.6f}"/><geometry><sphere radius="{caster_r}"/></geometry></collision>
    <collision><origin xyz="{back:.6f} 0 {caster_z + 0.003:.6f}"/><geometry><sphere radius="{caster_r}"/></geometry></collision>
  </link>{wheel("wheel_left", 1.0)}{wheel("wheel_right", -1.0)}
  <link name="marker">
    <inertial><mass value="0.001"/><inertia ixx="1e-7" iyy="1e-7" izz="1e-7" ixy="0" ixz="0" iyz="0"/></inertial>
    {marker}
  </link>
  <joint name="marker_joint" type="fixed">
    <parent link="base"/><child link="marker"/><origin xyz="0 0 {marker_z - wr:.6f}"/>
  </joint>
</robot>
"""


def _wheels_problem(footprint, radius: float, track: float, width: float) -> str | None:
    """What of the profile's wheels (and the casters on the x axis) the footprint does not hold, or None."""
    from shapely.geometry import Point, Polygon, box

    poly = Polygon(footprint).buffer(1e-9)
    for side in (1.0, -1.0):
        y = side * track / 2
        if not poly.contains(box(-radius, y - width / 2, radius, y + width / 2)):
            return f"the wheel at y = {y:+.3f} m (radius {radius:g}, width {width:g})"
    ahead, behind = _on_axis(footprint)
    casters = (ahead - CASTER_INSET, behind + CASTER_INSET)
    if (
        ahead < CASTER_INSET
        or -behind < CASTER_INSET
        or not all(poly.contains(Point(x, 0.0).buffer(0.02)) for x in casters)
    ):
        return "a caster (0.02 m) on its x axis"
    return None


def _on_axis(footprint) -> tuple[float, float]:
    """How far the footprint reaches along its x axis from the origin: ahead (> 0) and behind (< 0) [m]."""
    from shapely.geometry import LineString, Polygon

    poly = Polygon(footprint)
    far = 2 * max(abs(c) for v in footprint for c in v) + 1.0
    ahead = poly.intersection(LineString([(0.0, 0.0), (far, 0.0)])).length
    behind = poly.intersection(LineString([(0.0, 0.0), (-far, 0.0)])).length
    return ahead, -behind


def _polygon_inertia(footprint, mass: float) -> tuple[float, float]:
    """(izz, ixx) of a uniform plate of ``mass`` with the footprint's outline, about the axle's midpoint
    (izz) and the x axis (ixx) [kg m^2]."""
    p = [(float(x), float(y)) for x, y in footprint]
    area = jx = jy = 0.0
    for (x0, y0), (x1, y1) in zip(p, p[1:] + p[:1], strict=True):
        c = x0 * y1 - x1 * y0
        area += c / 2
        jx += c * (y0 * y0 + y0 * y1 + y1 * y1) / 12  # second moment about the x axis
        jy += c * (x0 * x0 + x0 * x1 + x1 * x1) / 12
    density = mass / area
    return density * (jx + jy), density * jx


class Robot:
    """The robot in a World: spawn, command (v, omega) through the wheel motors, read the base-frame pose."""

    def __init__(self, world, pose: tuple[float, float, float], cfg: RobotConfig) -> None:
        self.world = world
        self.cfg = cfg
        cid = world.client
        self._tmp = tempfile.TemporaryDirectory(prefix="qfree-robot-")
        path = Path(self._tmp.name) / "robot.urdf"
        path.write_text(robot_urdf(cfg, world.max_height + 0.05, Path(self._tmp.name)))
        x, y = world.to_local(pose[0], pose[1])
        theta = pose[2]
        self._load(path, (x, y, cfg.wheel_radius + 0.001), theta)
        self.left, self.right = self.joints["wheel_left_joint"], self.joints["wheel_right_joint"]
        self.marker_link = self.joints["marker_joint"]
        pb.changeDynamics(
            self.id, -1, lateralFriction=0.0, spinningFriction=0.0, rollingFriction=0.0, physicsClientId=cid
        )
        for j in (self.left, self.right):
            pb.changeDynamics(
                self.id,
                j,
                lateralFriction=1.0,
                spinningFriction=0.0,
                rollingFriction=0.0,
                physicsClientId=cid,
            )
        info = pb.getDynamicsInfo(self.id, -1, physicsClientId=cid)
        self._inertial_pos, self._inertial_orn = info[3], info[4]
        self._to_base = pb.invertTransform(self._inertial_pos, self._inertial_orn)
        self.command(0.0, 0.0)
        self.v_cmd = 0.0
        self.omega_cmd = 0.0

    def _load(self, path: Path, at: tuple[float, float, float], theta: float) -> None:
        """Load the URDF at ``path`` at ``at`` (local frame) facing ``theta``, its folder then removed, and
        name its joints."""
        cid = self.world.client
        with quiet():  # a URDF without inertial data draws a warning per link on stdout
            self.id = pb.loadURDF(
                str(path),
                list(at),
                pb.getQuaternionFromEuler([0, 0, theta]),
                flags=pb.URDF_USE_IMPLICIT_CYLINDER,
                physicsClientId=cid,
            )
        self._tmp.cleanup()
        self.joints = {
            pb.getJointInfo(self.id, j, physicsClientId=cid)[1].decode(): j
            for j in range(pb.getNumJoints(self.id, physicsClientId=cid))
        }

    def command(self, v: float, omega: float) -> None:
        """Drive at forward speed v [m/s] and turn rate omega [rad/s] (clipped to the limits)."""
        cfg = self.cfg
        v = max(-cfg.max_speed, min(cfg.max_speed, v))
        omega = max(-cfg.max_omega, min(cfg.max_omega, omega))
        self.v_cmd, self.omega_cmd = v, omega
        half = cfg.track / 2
        wl = (v - omega * half) / cfg.wheel_radius
        wr = (v + omega * half) / cfg.wheel_radius
        pb.setJointMotorControlArray(
            self.id,
            [self.left, self.right],
            pb.VELOCITY_CONTROL,
            targetVelocities=[wl, wr],
            forces=[cfg.wheel_torque] * 2,
            physicsClientId=self.world.client,
        )

    def pose(self) -> tuple[float, float, float]:
        """Base-frame pose (x, y, theta) in world coordinates: the inertial frame that PyBullet reports,
        moved back to the base and out of the simulation's local frame."""
        cid = self.world.client
        pos, orn = pb.getBasePositionAndOrientation(self.id, physicsClientId=cid)
        bpos, born = pb.multiplyTransforms(pos, orn, *self._to_base)
        yaw = pb.getEulerFromQuaternion(born)[2]
        x, y = self.world.to_world(bpos[0], bpos[1])
        return x, y, yaw

    def twist(self) -> tuple[float, float]:
        """Measured forward speed [m/s] and turn rate [rad/s] in the base frame."""
        cid = self.world.client
        lin, ang = pb.getBaseVelocity(self.id, physicsClientId=cid)
        _, _, theta = self.pose()
        return lin[0] * math.cos(theta) + lin[1] * math.sin(theta), ang[2]


def steady_state_twist(v: float, omega: float, cfg: RobotConfig = RobotConfig()) -> tuple[float, float]:
    """Measured (v, omega) for a commanded (v, omega): ramped in over 1 s, settled 2 s, measured over 2 s.

    In an empty arena; v is the base displacement projected on the heading, omega the heading's rate.
    """
    import numpy as np

    p = steady_poses(v, omega, lambda world: Robot(world, (0.0, 0.0, 0.3), cfg))
    heading = np.unwrap(p[:, 2])
    steps = np.diff(p[:, :2], axis=0)
    v_m = float(np.sum(steps[:, 0] * np.cos(heading[:-1]) + steps[:, 1] * np.sin(heading[:-1]))) / 2.0
    return v_m, float(heading[-1] - heading[0]) / 2.0


def steady_poses(v: float, omega: float, make):
    """The poses (x, y, theta) of the robot ``make(world)`` builds in an empty arena, commanded (v, omega):
    ramped in over 1 s, settled 2 s, then every physics step for 2 s (an array of 480 rows)."""
    import numpy as np

    from planner.scene import parse_scene
    from sim.world.physics import World

    with World(parse_scene(EMPTY_ARENA)) as world:
        robot = make(world)
        for k in range(720):
            a = min(1.0, k / 240)
            robot.command(v * a, omega * a)
            world.step()
        poses = []
        for _ in range(480):
            world.step()
            poses.append(robot.pose())
    return np.array(poses)


def robot_problem(scene, command: str = "the simulator", where: str | None = None, spec=None) -> str | None:
    """Why ``command`` cannot build the scene's robot, as one line naming the file and the field (or
    ``where`` the robot came from, ``--robot jackal``), or None: a disc of :data:`~sim.constants.MIN_RADIUS`
    to :data:`~sim.constants.MAX_RADIUS`, or a footprint whose inscribed disc about the axle holds the
    wheels and casters (or that holds the wheels a ``spec``'s differential drive gives,
    :attr:`~sim.world.spec.RobotSpec.wheels`, and casters on its x axis) and whose reach the motors can
    turn. A ``spec`` whose URDF is loaded as itself is not built by qfree: None."""
    if spec is not None and spec.simulate_urdf:
        return None
    wheels = None if spec is None else spec.wheels
    if scene.footprint is not None:
        where = where or f"{scene.source}: robot.footprint"
        from planner.footprint import inscribed_radius

        r_in = inscribed_radius(scene.footprint)
        if wheels is not None:
            held = _wheels_problem(scene.footprint, *wheels)
            if held:
                return f"{where}: {command} puts {held} inside the footprint, and it does not hold them"
        elif r_in < MIN_INSCRIBED:
            return (
                f"{where}: {command} puts the wheels and casters inside the disc of "
                f"{MIN_INSCRIBED:g} m about the axle's midpoint, but the footprint holds only "
                f"{r_in:.3g} m (qfree plan takes any footprint)"
            )
        if scene.robot_radius > MAX_FOOTPRINT_RADIUS:
            return (
                f"{where}: {command} builds footprints reaching at most "
                f"{MAX_FOOTPRINT_RADIUS:g} m from the axle, got {scene.robot_radius:.3g} m (qfree plan takes "
                "any footprint)"
            )
        return None
    if not (MIN_RADIUS <= scene.robot_radius <= MAX_RADIUS):
        return (
            f"{scene.source}: robot.radius: {command} builds robots of {MIN_RADIUS:g} to {MAX_RADIUS:g} m "
            f"radius, got {scene.robot_radius:g} (qfree plan takes any radius)"
        )
    return None


class LoadedRobot(Robot):
    """A robot loaded from its own URDF (:mod:`sim.world.urdf`): its links, collision shapes and wheel joints
    as the file gives them, every wheel on a side velocity-controlled alike (a skid-steer robot's four), and
    a visual-only copy of the footprint riding above the obstacles for the camera proof, fixed to its root
    link in a copy of the file that qfree writes (its mesh paths made absolute)."""

    WHEEL_GRIP = 1.0
    """Each wheel's torque limit, as a share of the weight it carries times its radius [-]."""
    SKID = 0.1
    """A skid-steer robot's wheels slide along their axles with this share of their friction (Bullet's
    anisotropic friction), as a skid-steer's tyres scrub: the Husky, commanded 1 rad/s in place on an empty
    floor, turns at 0.88 rad/s (with the full friction, 0.15), and its axle's midpoint drifts 0.23 m in
    those 2 s: it turns about a point 0.15 m behind the axle, where its weight puts its turning centre
    (``tests/sim/world/test_urdf.py``). qfree's planners and trackers turn a robot about its base frame's
    origin, so a skid-steer URDF (the ``husky`` profile, ``--robot husky.urdf``) runs qfree's generated
    robot, whose two wheels turn it there [-]."""

    def __init__(self, world, pose, cfg: RobotConfig, urdf) -> None:  # noqa: PLR0913 - the robot and its file
        self.world = world
        self.cfg = cfg
        self.urdf = urdf
        cid = world.client
        self._tmp = tempfile.TemporaryDirectory(prefix="qfree-urdf-")
        path = Path(self._tmp.name) / "robot.urdf"
        path.write_text(
            _with_marker(urdf, cfg.footprint, world.max_height + 0.05 - urdf.floor, Path(self._tmp.name))
        )
        x, y = world.to_local(pose[0], pose[1])
        self._load(path, (x, y, -urdf.floor + 0.002), pose[2])
        self.lefts = [self.joints[n] for n in urdf.left]
        self.rights = [self.joints[n] for n in urdf.right]
        self.marker_link = self.joints[MARKER_JOINT]
        mass = sum(
            pb.getDynamicsInfo(self.id, link, physicsClientId=cid)[0]
            for link in range(-1, pb.getNumJoints(self.id, physicsClientId=cid))
        )
        wheels = len(self.lefts) + len(self.rights)
        self.torque = self.WHEEL_GRIP * mass * 9.81 / wheels * urdf.wheel_radius
        if urdf.kind == "skid_steer":
            for j in self.lefts + self.rights:  # the wheel's axle is its joint's y axis
                pb.changeDynamics(self.id, j, anisotropicFriction=[1.0, self.SKID, 1.0], physicsClientId=cid)
        else:  # a differential drive's other contacts are its casters: they roll (slide) freely
            wheels = set(self.lefts + self.rights)
            for link in range(-1, pb.getNumJoints(self.id, physicsClientId=cid)):
                if link not in wheels:
                    pb.changeDynamics(
                        self.id,
                        link,
                        lateralFriction=0.0,
                        rollingFriction=0.0,
                        spinningFriction=0.0,
                        physicsClientId=cid,
                    )
        info = pb.getDynamicsInfo(self.id, -1, physicsClientId=cid)
        self._inertial_pos, self._inertial_orn = info[3], info[4]
        self._to_base = pb.invertTransform(self._inertial_pos, self._inertial_orn)
        self.command(0.0, 0.0)

    def command(self, v: float, omega: float) -> None:
        """Drive at forward speed v [m/s] and turn rate omega [rad/s] (clipped to the limits): each side's
        wheels at the rim speed of a differential drive of the URDF's track."""
        cfg, u = self.cfg, self.urdf
        v = max(-cfg.max_speed, min(cfg.max_speed, v))
        omega = max(-cfg.max_omega, min(cfg.max_omega, omega))
        self.v_cmd, self.omega_cmd = v, omega
        wl = (v - omega * u.track / 2) / u.wheel_radius
        wr = (v + omega * u.track / 2) / u.wheel_radius
        joints = self.lefts + self.rights
        pb.setJointMotorControlArray(
            self.id,
            joints,
            pb.VELOCITY_CONTROL,
            targetVelocities=[wl] * len(self.lefts) + [wr] * len(self.rights),
            forces=[self.torque] * len(joints),
            physicsClientId=self.world.client,
        )


MARKER_JOINT = "qfree_marker_joint"
"""The fixed joint by which the camera proof's footprint marker rides on a loaded robot."""


def _with_marker(urdf, footprint, marker_z: float, meshes: Path) -> str:
    """The URDF's text with its mesh paths made absolute and the footprint marker fixed to its root link."""
    from lxml import etree

    from sim.world.urdf import visual_mesh

    root = etree.fromstring(urdf.text.encode())
    for mesh in list(root.iter("mesh")):
        name = mesh.get("filename")
        if name in urdf.meshes:
            mesh.set("filename", str(urdf.meshes[name]))
            continue
        found = visual_mesh(urdf, name)
        if found is not None:
            mesh.set("filename", str(found))
        else:  # a visual mesh that is not there: the camera sees the marker, not the robot's looks
            visual = next(a for a in mesh.iterancestors() if a.tag == "visual")
            visual.getparent().remove(visual)
    marker = etree.SubElement(root, "link", name="qfree_marker")
    inertial = etree.SubElement(marker, "inertial")
    etree.SubElement(inertial, "mass", value="0.001")
    etree.SubElement(inertial, "inertia", ixx="1e-7", iyy="1e-7", izz="1e-7", ixy="0", ixz="0", iyz="0")
    for k, text in enumerate(prism_pieces(footprint, 0.0, 0.002)):
        path = meshes / f"marker{k}.obj"
        path.write_text(text)
        visual = etree.SubElement(marker, "visual")
        etree.SubElement(etree.SubElement(visual, "geometry"), "mesh", filename=str(path))
    joint = etree.SubElement(root, "joint", name=MARKER_JOINT, type="fixed")
    etree.SubElement(joint, "parent", link=urdf.root)
    etree.SubElement(joint, "child", link="qfree_marker")
    etree.SubElement(joint, "origin", xyz=f"0 0 {marker_z:.6f}")
    return etree.tostring(root, encoding="unicode")
