"""The robot's description in one value (:class:`RobotSpec`): its footprint, its drive, its limits and its
lidar, and the built-in profiles of robots people own (:data:`PROFILES`), each from its maker's published
numbers.

Frames follow REP-103: x forward, y left, the origin at the axle's midpoint (the base frame); a footprint is
a polygon in that frame, counter-clockwise. Where a number comes from is in the profile's ``sources``
(tests/sim/world/test_spec.py holds each footprint to its maker's size and the Husky's to its URDF).

A profile reaches every room whole (``--robot``, the env's ``robot=``, ``sim.api.run(robot=)``): its
footprint is the scene's robot, its limits the env's (its acceleration limits :class:`sim.env.senses.Ramp`'s),
its lidar the simulated one, cast from its mount. In PyBullet a profile runs qfree's robot generated on its
footprint and wheels; a differential drive's own URDF file is loaded as itself.

- ``disc``: qfree's own robot, the default (a 0.18 m disc, the generated URDF of :mod:`sim.world.robot`,
  a 360-degree 72-ray 4 m lidar); every number from :mod:`sim.constants`, so its results are today's.
- ``turtlebot3_burger`` and ``turtlebot3_waffle_pi``: ROBOTIS's TurtleBot3 (its e-Manual's specification,
  turtlebot3_description's URDF and turtlebot3_navigation2's footprint), with the LDS-01 lidar.
- ``jackal``: Clearpath's Jackal (its specification sheet; jackal_control's limits), with the Hokuyo
  UST-10LX as the BARN Challenge's simulation configures it (``run.py``: 270 degrees, 720 beams).
- ``husky``: Clearpath's Husky as pybullet_data's ``husky/husky.urdf`` describes it (its chassis and wheel
  collision shapes), 1.0 m/s.
"""

from __future__ import annotations

import difflib
import functools
import math
from dataclasses import dataclass, field

import numpy as np

from sim.constants import COMMAND_OMEGA, COMMAND_SPEED, LIDAR_RANGE, LIDAR_RAYS, RADIUS
from sim.world.lidar import LidarConfig

DRIVES = ("differential", "skid_steer")
"""How the wheels steer the robot: two driven wheels (and casters), or four driven wheels that slip sideways
when the robot turns."""
FULL_TURN = 2 * math.pi


@dataclass(frozen=True, slots=True)
class LidarSpec:
    """A planar lidar: its field of view, beams, ranges, rate and noise, and where it sits on the base."""

    fov: float = FULL_TURN
    """Field of view [rad], centred on the mount's heading (2 pi: all round)."""
    beams: int = LIDAR_RAYS
    """Rays per scan [-]: all round, 2 pi / beams apart with no ray repeated; over a narrower field, from one
    edge to the other inclusive, fov / (beams - 1) apart (a ROS ``LaserScan``'s ``angle_min`` to
    ``angle_max``)."""
    range_min: float = 0.0
    """Returns nearer than this are not reported [m]."""
    range_max: float = LIDAR_RANGE
    """Farthest return [m]."""
    rate_hz: float = 10.0
    """Scans per second [Hz]."""
    sigma: float = 0.0
    """Gaussian range noise, standard deviation [m]."""
    mount: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """The scan's origin on the base (x, y, z) [m]."""
    yaw: float = 0.0
    """The scan's heading on the base [rad]."""

    def __post_init__(self) -> None:
        if not 0.0 < self.fov <= FULL_TURN + 1e-9:
            raise ValueError(f"lidar fov: above 0 and at most 2 pi rad, got {self.fov!r}")
        if isinstance(self.beams, bool) or not isinstance(self.beams, int) or self.beams < 2:
            raise ValueError(f"lidar beams: a whole number of at least 2, got {self.beams!r}")
        if not 0.0 <= self.range_min < self.range_max or not math.isfinite(self.range_max):
            raise ValueError(
                "lidar ranges: 0 <= range_min < range_max, finite, "
                f"got {self.range_min!r}, {self.range_max!r}"
            )
        if not self.rate_hz > 0 or not self.sigma >= 0:
            raise ValueError(
                f"lidar: rate_hz above 0 and sigma at least 0, got {self.rate_hz!r}, {self.sigma!r}"
            )

    @property
    def full_turn(self) -> bool:
        return self.fov >= FULL_TURN - 1e-9

    @property
    def angles(self) -> np.ndarray:
        """The rays' bearings in the base frame [rad], counter-clockwise (all round: ray 0 on the mount's
        heading; else from its right edge to its left): :class:`~sim.world.lidar.LidarConfig`'s."""
        return self.config().angles

    def config(self) -> LidarConfig:
        """The simulated lidar: these beams over this field of view, to ``range_max``, cast from the mount
        (its x and y on the base; its height is the scan plane's, which every obstacle rises above)."""
        return LidarConfig(
            rays=self.beams,
            range_max=self.range_max,
            fov=min(self.fov, FULL_TURN),
            mount=(float(self.mount[0]), float(self.mount[1])),
            yaw=self.yaw,
        )


@dataclass(frozen=True, slots=True)
class Drive:
    """The wheels: their radius, the track between the driven wheels' contact centres, the kind of drive."""

    kind: str = "differential"
    wheel_radius: float = 0.05
    """[m]"""
    track: float = 0.305
    """[m]"""
    wheel_width: float = 0.025
    """[m]"""

    def __post_init__(self) -> None:
        if self.kind not in DRIVES:
            raise ValueError(f"drive kind: one of {', '.join(DRIVES)}, got {self.kind!r}")
        if not (self.wheel_radius > 0 and self.track > 0):
            raise ValueError(
                f"drive: wheel_radius and track above 0, got {self.wheel_radius!r}, {self.track!r}"
            )


@dataclass(frozen=True, slots=True)
class Limits:
    """What the robot's controller lets an agent command: top speed and turn rate, and how fast either may
    change (None: as fast as the wheels' torque allows)."""

    max_speed: float = COMMAND_SPEED
    """[m/s]"""
    max_omega: float = COMMAND_OMEGA
    """[rad/s]"""
    max_accel: float | None = None
    """[m/s^2]"""
    max_alpha: float | None = None
    """[rad/s^2]"""

    def __post_init__(self) -> None:
        for name in ("max_speed", "max_omega", "max_accel", "max_alpha"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ValueError(f"limits {name}: a finite number above 0, got {v!r}")


@dataclass(frozen=True, slots=True)
class RobotSpec:
    """Everything about one robot: its shape (a disc of ``radius``, or ``footprint``), drive, limits and
    lidar, and where each number comes from."""

    name: str
    radius: float = RADIUS
    """A disc robot's radius [m] (for a footprint robot: ignored, :attr:`reach` is its circumscribed
    radius)."""
    footprint: tuple[tuple[float, float], ...] | None = None
    """The footprint polygon in the base frame, counter-clockwise [m] (None: a disc of ``radius``)."""
    drive: Drive = Drive()
    limits: Limits = Limits()
    lidar: LidarSpec = LidarSpec()
    urdf: str | None = None
    """The robot's own URDF (a path inside pybullet_data for a built-in profile), or None: qfree generates
    one from the footprint (:mod:`sim.world.robot`)."""
    sources: tuple[str, ...] = field(default=(), compare=False)
    """Where the numbers come from, one line each."""
    simulate_urdf: bool = False
    """PyBullet loads ``urdf`` as itself (:class:`sim.world.robot.LoadedRobot`) rather than qfree's robot
    generated from the footprint: a differential drive's URDF file (:func:`urdf_spec`). A skid-steer's keeps
    the generated robot (the ``husky`` profile, ``--robot husky.urdf``): loaded, it turns about a point behind
    its axle (:attr:`sim.world.robot.LoadedRobot.SKID`), where qfree's planners turn a robot about its base
    frame's origin."""
    urdf_folder: str | None = None
    """The folder ``urdf`` must lie in (a scene's own, for a URDF a scene names; None: a built-in
    profile's, in pybullet_data, or a file named on the command line)."""

    def __post_init__(self) -> None:
        if self.footprint is None:
            if not (math.isfinite(self.radius) and self.radius > 0):
                raise ValueError(f"robot {self.name}: radius above 0, got {self.radius!r}")
            return
        from shapely.geometry import Point, Polygon

        poly = Polygon(self.footprint)
        if len(self.footprint) < 3 or not poly.is_valid or poly.area <= 0:
            raise ValueError(f"robot {self.name}: footprint is not a simple polygon")
        if not poly.exterior.is_ccw:
            raise ValueError(
                f"robot {self.name}: footprint runs clockwise (REP-103 frames: counter-clockwise)"
            )
        if not poly.contains(Point(0.0, 0.0)):
            raise ValueError(f"robot {self.name}: footprint does not hold the base frame's origin (the axle)")

    @property
    def wheels(self) -> tuple[float, float, float] | None:
        """The wheels qfree's generated robot is built with (radius, track, width) [m]: a differential drive
        profile's own; None for the disc and for a skid-steer profile, whose generated robot has its two
        wheels at the axle's midpoint, inside the footprint's inscribed disc (as a skid-steer's turning
        centre is)."""
        if self.name == "disc" or self.drive.kind != "differential":
            return None
        return (self.drive.wheel_radius, self.drive.track, self.drive.wheel_width)

    def loaded(self):
        """The robot's own URDF, read (:func:`sim.world.urdf.read_urdf`; a built-in profile's from
        pybullet_data), or None."""
        if self.urdf is None:
            return None
        return _read(self.urdf, self.urdf_folder)

    @property
    def reach(self) -> float:
        """The farthest the body reaches from the base frame's origin: the disc's radius, or the footprint's
        circumscribed radius [m]."""
        if self.footprint is None:
            return self.radius
        return max(math.hypot(x, y) for x, y in self.footprint)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """The body's bounds in the base frame (xmin, ymin, xmax, ymax) [m]."""
        if self.footprint is None:
            r = self.radius
            return (-r, -r, r, r)
        xs, ys = zip(*self.footprint, strict=True)
        return (min(xs), min(ys), max(xs), max(ys))


def _rect(back: float, front: float, half_width: float) -> tuple[tuple[float, float], ...]:
    return ((back, -half_width), (front, -half_width), (front, half_width), (back, half_width))


def _hull(*rings) -> tuple[tuple[float, float], ...]:
    """The convex hull of the shapes' corners, counter-clockwise (a chassis and the wheels that stick out
    of it)."""
    from shapely.geometry import MultiPoint

    hull = MultiPoint([p for ring in rings for p in ring]).convex_hull
    coords = list(hull.exterior.coords)[:-1]
    if not hull.exterior.is_ccw:
        coords.reverse()
    return tuple((round(x, 6), round(y, 6)) for x, y in coords)


def _wheel(x: float, y: float, radius: float, width: float) -> tuple[tuple[float, float], ...]:
    """A wheel seen from above: its radius along x, its width along y, centred at (x, y)."""
    return tuple((px, py + y) for px, py in _rect(x - radius, x + radius, width / 2))


LDS_01 = dict(fov=FULL_TURN, beams=360, range_min=0.12, range_max=3.5, rate_hz=5.0, sigma=0.01)
"""ROBOTIS's LDS-01 (the TurtleBot3's lidar): 360 degrees at 1 degree, 120-3,500 mm, 300 rpm; sigma as
turtlebot3_gazebo's sensor model (0.01 m)."""

PROFILES: dict[str, RobotSpec] = {
    "disc": RobotSpec(
        "disc",
        sources=(
            "qfree's own robot: sim.constants (RADIUS, COMMAND_SPEED, COMMAND_OMEGA, LIDAR_RAYS,"
            " LIDAR_RANGE)",
        ),
    ),
    "turtlebot3_burger": RobotSpec(
        "turtlebot3_burger",
        footprint=_hull(
            _rect(-0.102, 0.038, 0.07), _wheel(0.0, 0.08, 0.033, 0.018), _wheel(0.0, -0.08, 0.033, 0.018)
        ),
        drive=Drive("differential", 0.033, 0.160, 0.018),
        limits=Limits(max_speed=0.22, max_omega=2.84),
        lidar=LidarSpec(**LDS_01, mount=(-0.032, 0.0, 0.172)),
        sources=(
            "ROBOTIS e-Manual, TurtleBot3 specifications: 138 x 178 x 192 mm, 0.22 m/s, 2.84 rad/s",
            "turtlebot3_description/urdf/turtlebot3_burger.urdf: base collision box 0.140 x 0.140 m at"
            " x = -0.032; wheels at y = +/-0.08, radius 0.033, width 0.018; base_scan at (-0.032, 0, 0.172)",
            "LDS-01 specification: 360 samples, 0.12-3.5 m, 5 Hz",
        ),
    ),
    "turtlebot3_waffle_pi": RobotSpec(
        "turtlebot3_waffle_pi",
        footprint=_rect(-0.205, 0.077, 0.155),
        drive=Drive("differential", 0.033, 0.287, 0.018),
        limits=Limits(max_speed=0.26, max_omega=1.82),
        lidar=LidarSpec(**LDS_01, mount=(-0.064, 0.0, 0.122)),
        sources=(
            "ROBOTIS e-Manual, TurtleBot3 specifications: 281 x 306 x 141 mm, 0.26 m/s, 1.82 rad/s",
            "turtlebot3_navigation2/param/waffle_pi.yaml: footprint [[-0.205, -0.155], [-0.205, 0.155],"
            " [0.077, 0.155], [0.077, -0.155]]",
            "turtlebot3_description/urdf/turtlebot3_waffle_pi.urdf: wheel separation 0.287, radius 0.033;"
            " base_scan at (-0.064, 0, 0.122)",
        ),
    ),
    "jackal": RobotSpec(
        "jackal",
        footprint=_rect(-0.254, 0.254, 0.215),
        drive=Drive("skid_steer", 0.098, 0.37559),
        limits=Limits(max_speed=2.0, max_omega=4.0, max_accel=20.0, max_alpha=25.0),
        lidar=LidarSpec(
            fov=math.radians(270),
            beams=720,
            range_min=0.1,
            range_max=30.0,
            rate_hz=50.0,
            sigma=0.001,
            mount=(0.055, 0.0, 0.2414),
        ),
        sources=(
            "Clearpath Jackal specifications: 508 x 430 x 250 mm, 2.0 m/s",
            "jackal_control/config/control.yaml: linear 2.0 m/s, 20.0 m/s^2; angular 4.0 rad/s,"
            " 25.0 rad/s^2; jackal_description/urdf/jackal.urdf.xacro: wheel_radius 0.098, track 0.37559",
            "the BARN Challenge's run.py: JACKAL_LASER_MODEL ust10 (Hokuyo UST-10LX, 270 degrees, 0.1-30 m),"
            " 720 samples at 50 Hz, noise 0.001 m; JACKAL_LASER_OFFSET (-0.065, 0, 0.01) from the front"
            " mount, which jackal.urdf.xacro puts at (0.120, 0, 0.184) on the base (mount_spacing 0.120,"
            " chassis_height 0.184), and hokuyo_ust10.urdf.xacro's laser 0.0474 above its mount: the scan's"
            " origin at (0.055, 0, 0.2414)",
        ),
    ),
    "husky": RobotSpec(
        "husky",
        footprint=_hull(
            _rect(-0.5037, 0.5037, 0.28545),
            *(_wheel(x, y, 0.17775, 0.1143) for x in (0.256, -0.256) for y in (0.2854, -0.2854)),
        ),
        drive=Drive("skid_steer", 0.17775, 0.5708),
        limits=Limits(max_speed=1.0, max_omega=2.0, max_accel=3.0, max_alpha=6.0),
        lidar=LidarSpec(
            fov=math.radians(270),
            beams=720,
            range_min=0.1,
            range_max=30.0,
            rate_hz=50.0,
            sigma=0.001,
            mount=(0.337, 0.0, 0.308),
        ),
        urdf="husky/husky.urdf",
        sources=(
            "pybullet_data husky/husky.urdf: base collision box 1.0074 x 0.5709 m; wheels (cylinders of"
            " radius 0.17775, length 0.1143) at x = +/-0.256, y = +/-0.2854",
            "Clearpath Husky specifications: 990 x 670 x 390 mm, 1.0 m/s; husky_control/config/control.yaml"
            " (husky 0.6.10): linear 1.0 m/s, 3.0 m/s^2; angular 2.0 rad/s, 6.0 rad/s^2",
            "husky_description (husky 0.6.10): the optional front SICK LMS1xx (HUSKY_LMS1XX_ENABLED) on its"
            " tower, at top_plate_joint (0.0812, 0, 0.245) + HUSKY_LMS1XX_XYZ (0.2206, 0, 0.00635) + the"
            " tower's laser joint (0.0352, 0, 0.0566); LMS1xx/urdf/sick_lms1xx.urdf.xacro: 720 samples over"
            " 270 degrees, 0.1-30 m, 50 Hz, noise 0.001 m",
        ),
    ),
}
"""The built-in profiles by name (``disc`` is the default)."""


@functools.lru_cache(maxsize=16)
def _read(urdf: str, folder: str | None):
    """The URDF ``urdf`` read once per process: a relative path is pybullet_data's when no folder holds it."""
    from pathlib import Path

    from sim.world.urdf import read_urdf

    path = Path(urdf)
    if folder is None and not path.is_absolute():
        import pybullet_data

        path = Path(pybullet_data.getDataPath()) / path
    return read_urdf(path, folder=folder)


def dress(scene, spec: RobotSpec):
    """``scene`` with ``spec``'s body: its footprint (and the circumscribed radius the planner keeps beside
    it), or its disc. The ``disc`` profile leaves the scene's own robot (a scene's ``robot.radius`` or
    ``robot.footprint`` is qfree's robot with that shape)."""
    from dataclasses import replace

    from planner.footprint import circumscribed_radius

    if spec.name == "disc":
        return scene
    if spec.footprint is None:
        return replace(scene, footprint=None, robot_radius=spec.radius)
    return replace(scene, footprint=spec.footprint, robot_radius=circumscribed_radius(spec.footprint))


def urdf_spec(path, folder=None) -> RobotSpec:
    """A robot described by its own URDF (:func:`sim.world.urdf.read_urdf`, inside ``folder`` if given): its
    footprint, wheels and drive from the file; qfree's default limits and lidar (a URDF gives neither a
    controller's limits nor, in a form qfree reads, a lidar's). Its name is the file's resolved path."""
    from pathlib import Path

    robot = _read(str(Path(path).resolve()), None if folder is None else str(Path(folder).resolve()))
    return RobotSpec(
        str(robot.path),
        footprint=robot.footprint,
        drive=Drive(robot.kind, robot.wheel_radius, robot.track, robot.wheel_width),
        urdf=str(robot.path),
        simulate_urdf=robot.kind == "differential",
        urdf_folder=None if folder is None else str(Path(folder).resolve()),
        sources=(
            f"{robot.path}: its collision geometry projected on the ground (the footprint), its wheel joints "
            f"{', '.join(robot.left + robot.right)} (radius {robot.wheel_radius:g}, track {robot.track:g})",
            "qfree's default limits and lidar",
        ),
    )


def scene_robot(scene) -> RobotSpec | None:
    """The robot a scene names (``robot.profile``, or ``robot.urdf`` read from inside the scene's folder),
    or None; a name that is no profile is a :class:`~planner.errors.SceneError` naming the nearest."""
    from pathlib import Path

    from planner.errors import SceneError
    from planner.scene import scenes_dir

    if scene.robot_profile is not None:
        try:
            return profile(scene.robot_profile)
        except ValueError as exc:
            raise SceneError(scene.source, "robot.profile", str(exc)) from None
    if scene.robot_urdf is None:
        return None
    source = str(scene.source)
    if source.startswith("bundled:"):
        folder = scenes_dir()
    elif Path(source).is_file():
        folder = Path(source).resolve().parent
    else:  # a scene given as a dict: the working folder is its folder
        folder = Path.cwd()
    path = folder / scene.robot_urdf
    if not path.is_file():
        raise SceneError(source, "robot.urdf", f"no such file {scene.robot_urdf!r} in {folder}")
    return urdf_spec(path, folder)


def robot_spec(name: str, folder=None) -> RobotSpec:
    """A built-in profile by name, or the robot of a URDF file (a name ending ``.urdf``)."""
    if name.endswith(".urdf"):
        return urdf_spec(name, folder)
    return profile(name)


def profile(name: str) -> RobotSpec:
    """The built-in profile ``name``; an unknown one is a ValueError that names the nearest."""
    if name in PROFILES:
        return PROFILES[name]
    near = difflib.get_close_matches(name, PROFILES, n=1)
    hint = f" (did you mean {near[0]!r}?)" if near else ""
    raise ValueError(f"unknown robot profile {name!r}{hint}; built in: {', '.join(PROFILES)}")
