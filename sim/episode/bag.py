"""An episode as a ROS 2 bag: one MCAP file (rosbag2 storage format 9) of standard ROS 2 messages in CDR,
which Foxglove opens and ``ros2 bag play FILE.mcap`` replays.

Written with ``rosbags`` (pure Python, no ROS installation), the message definitions ROS 2 Jazzy's
(:data:`DISTRO`). Frames as REP-105 has them: ``map``, ``odom``, ``base_link`` and the lidar's
:data:`LASER`. Stamps are simulated time from 0 at the reset [ns]; every message is logged at its stamp, in
time order, ``/tf`` before the scan and odometry of the same step. The topics:

- ``/tf_static`` (``tf2_msgs/msg/TFMessage``): ``base_link -> laser``, the lidar's mount (x, y, z, yaw);
  once, transient-local.
- ``/robot_description`` (``std_msgs/msg/String``): the robot's own URDF, or a URDF of qfree's robot (the
  disc's cylinder; a footprint robot without a URDF: its base and lidar links, its shape on
  ``/footprint``); once, transient-local.
- ``/footprint`` (``geometry_msgs/msg/PolygonStamped``): the robot's outline in ``base_link`` (a disc as a
  32-gon through its rim); once, transient-local.
- ``/map`` (``nav_msgs/msg/OccupancyGrid``): the map the agent was given, rasterised at
  :data:`MAP_RESOLUTION` (:func:`planner.exporters.rosmap.occupancy`: 0 free, 100 occupied); once,
  transient-local; none for an agent given no map.
- ``/obstacles`` (``visualization_msgs/msg/MarkerArray``): the world's true prisms and walls as triangle
  lists in ``map``, at the reset; the moving ones again at every step, where they are.
- ``/plan`` (``nav_msgs/msg/Path``): the agent's plan in ``map``, at the reset and whenever a decision
  changes it.
- ``/tf`` (``tf2_msgs/msg/TFMessage``): ``odom -> base_link`` from the odometry and ``map -> odom`` from
  the localiser (the identity without one), each step.
- ``/odom`` (``nav_msgs/msg/Odometry``): the odometry the agent observes, its pose in ``odom`` and its
  twist in ``base_link``, each step.
- ``/scan`` (``sensor_msgs/msg/LaserScan``): the scan as the agent received it (its noise included), in the
  lidar's frame, no return as ``+inf`` (REP-117), each step; none with the bump ring.
- ``/cmd_vel`` (``geometry_msgs/msg/Twist``): the command executed through each step [m/s, rad/s], logged
  at the step's start.
- ``/qfree/ground_truth`` (``nav_msgs/msg/Odometry``): the true pose in ``map``, each step.
- ``/qfree/contacts`` (``diagnostic_msgs/msg/DiagnosticArray``): at each step where a new contact began,
  level ERROR, its value ``contacts`` the onsets so far.
- ``/qfree/outcome`` (``std_msgs/msg/String``): at the end, JSON with ``outcome``, ``steps``,
  ``sim_time_s`` and ``proofs`` (:meth:`sim.env.nav.NavEnv.proof_report`).

The bag is written into a scratch folder beside its path and moved to the path when the episode ends: a
bag is complete or absent (an episode that raises leaves none).
"""

from __future__ import annotations

import json
import math
import shutil
import tempfile
from pathlib import Path

import numpy as np
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from planner.cspace import convex_decomposition
from planner.exporters import wall_rings
from planner.exporters.rosmap import occupancy
from sim.episode.observe import Decision, End, Observer, Start, Step
from sim.world.moving import Movers
from sim.world.physics import WALL_HEIGHT, WALL_THICKNESS

DISTRO = "jazzy"
"""The ROS 2 distribution whose message definitions the bag carries."""
LASER = "laser"
"""The lidar's frame."""
MAP_RESOLUTION = 0.05
"""``/map``'s cell size [m]."""
DISC_SIDES = 32
_STORE = get_typestore(Stores.ROS2_JAZZY)
_T = _STORE.types


def _qos(durability: QosDurability) -> list[Qos]:
    never = QosTime(0x7FFFFFFF, 0xFFFFFFFF)
    return [
        Qos(
            QosHistory.KEEP_LAST,
            1,
            QosReliability.RELIABLE,
            durability,
            never,
            never,
            QosLiveliness.AUTOMATIC,
            never,
            False,
        )
    ]


LATCHED = _qos(QosDurability.TRANSIENT_LOCAL)
VOLATILE = _qos(QosDurability.VOLATILE)

TOPICS = {
    "/tf_static": ("tf2_msgs/msg/TFMessage", LATCHED),
    "/robot_description": ("std_msgs/msg/String", LATCHED),
    "/footprint": ("geometry_msgs/msg/PolygonStamped", LATCHED),
    "/map": ("nav_msgs/msg/OccupancyGrid", LATCHED),
    "/obstacles": ("visualization_msgs/msg/MarkerArray", VOLATILE),
    "/plan": ("nav_msgs/msg/Path", VOLATILE),
    "/tf": ("tf2_msgs/msg/TFMessage", VOLATILE),
    "/odom": ("nav_msgs/msg/Odometry", VOLATILE),
    "/scan": ("sensor_msgs/msg/LaserScan", VOLATILE),
    "/cmd_vel": ("geometry_msgs/msg/Twist", VOLATILE),
    "/qfree/ground_truth": ("nav_msgs/msg/Odometry", VOLATILE),
    "/qfree/contacts": ("diagnostic_msgs/msg/DiagnosticArray", VOLATILE),
    "/qfree/outcome": ("std_msgs/msg/String", VOLATILE),
}
"""Every topic a bag may hold: its type and QoS (transient-local for what is sent once)."""


def _stamp(ns: int):
    return _T["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _header(ns: int, frame: str):
    return _T["std_msgs/msg/Header"](stamp=_stamp(ns), frame_id=frame)


def _vec(x=0.0, y=0.0, z=0.0):
    return _T["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))


def _quat(theta: float):
    return _T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(theta / 2), w=math.cos(theta / 2))


def _pose(x: float, y: float, theta: float, z: float = 0.0):
    P = _T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=float(z))
    return _T["geometry_msgs/msg/Pose"](position=P, orientation=_quat(theta))


def _transform(ns: int, parent: str, child: str, x: float, y: float, theta: float, z: float = 0.0):
    tf = _T["geometry_msgs/msg/Transform"](translation=_vec(x, y, z), rotation=_quat(theta))
    return _T["geometry_msgs/msg/TransformStamped"](
        header=_header(ns, parent), child_frame_id=child, transform=tf
    )


def _compose_inverse(e, o) -> tuple[float, float, float]:
    """``map -> odom`` = E o O^-1, for E the pose in ``map`` and O the pose in ``odom`` (x, y, theta)."""
    th = e[2] - o[2]
    c, s = math.cos(th), math.sin(th)
    return (e[0] - (c * o[0] - s * o[1]), e[1] - (s * o[0] + c * o[1]), math.remainder(th, 2 * math.pi))


def _odometry(ns: int, frame: str, pose, twist):
    cov = np.zeros(36, np.float64)
    Twist = _T["geometry_msgs/msg/Twist"]
    return _T["nav_msgs/msg/Odometry"](
        header=_header(ns, frame),
        child_frame_id="base_link",
        pose=_T["geometry_msgs/msg/PoseWithCovariance"](pose=_pose(*pose), covariance=cov),
        twist=_T["geometry_msgs/msg/TwistWithCovariance"](
            twist=Twist(linear=_vec(twist[0]), angular=_vec(0.0, 0.0, twist[1])), covariance=cov
        ),
    )


def _prism_triangles(ring: np.ndarray, height: float) -> list:
    """A vertical prism's surface as triangles (each convex piece's top and bottom as fans, the sides as
    quads), points in the ring's frame."""
    P = _T["geometry_msgs/msg/Point"]
    out = []
    from shapely.geometry import Polygon

    for piece in convex_decomposition(Polygon(ring)):
        for k in range(1, len(piece) - 1):
            for z in (0.0, height):
                out += [P(x=float(p[0]), y=float(p[1]), z=z) for p in (piece[0], piece[k], piece[k + 1])]
    n = len(ring)
    for k in range(n):
        (ax, ay), (bx, by) = ring[k], ring[(k + 1) % n]
        a0, b0 = P(x=float(ax), y=float(ay), z=0.0), P(x=float(bx), y=float(by), z=0.0)
        a1, b1 = P(x=float(ax), y=float(ay), z=height), P(x=float(bx), y=float(by), z=height)
        out += [a0, b0, b1, a0, b1, a1]
    return out


class Bag(Observer):
    """Writes the episode's bag to ``path`` (complete when the episode ends; none if it raises); ``name`` is
    the file's name once it is in place, which the bag's own metadata records (default: ``path``'s)."""

    def __init__(self, path: Path, name: str | None = None):
        self.path = Path(path)
        self.name = Path(name or self.path.name)
        if self.name.suffix != ".mcap" or self.name.name != str(self.name):
            raise ValueError(f"a bag's name is a file name ending .mcap, got {str(self.name)!r}")
        self.scratch: Path | None = None
        self.writer: Writer | None = None
        self.conns: dict = {}
        self.mover_points: dict[int, list] = {}  # a moving obstacle's triangles, in its own frame

    # ------------------------------------------------------------------ writing

    def _write(self, topic: str, ns: int, msg) -> None:
        if topic not in self.conns:
            kind, qos = TOPICS[topic]
            self.conns[topic] = self.writer.add_connection(
                topic, kind, typestore=_STORE, offered_qos_profiles=qos
            )
        self.writer.write(self.conns[topic], ns, _STORE.serialize_cdr(msg, TOPICS[topic][0]))

    def _ns(self, t: float) -> int:
        return round(t * 1e9)

    # ------------------------------------------------------------------ the episode

    def reset(self, start: Start) -> None:
        self.scratch = Path(tempfile.mkdtemp(prefix=".bag-", dir=self.path.parent))
        # rosbags names the file <folder>/<folder>.mcap: the folder takes the bag's stem
        self.writer = Writer(self.scratch / self.name.stem, version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        env, config = start.env, start.config
        self.dt, self.agent, self.world = start.dt, start.agent, start.world
        self.max_speed, self.max_omega = env.limits.max_speed, env.limits.max_omega
        self.lidar = None if env.bumper is not None else env.lidar
        self.movers = Movers(start.world)
        self.contacts, self.plan = 0, tuple(start.plan)
        self.plan_obj = getattr(start.agent, "waypoints", None)
        spec = start.robot
        z = spec.lidar.mount[2] if config.robot != "disc" else 0.0
        mount = (0.0, 0.0) if self.lidar is None else self.lidar.mount
        yaw = 0.0 if self.lidar is None else self.lidar.yaw
        TF = _T["tf2_msgs/msg/TFMessage"]
        self._write("/tf_static", 0, TF(transforms=[_transform(0, "base_link", LASER, *mount, yaw, z)]))
        body = start.agent_config.body
        urdf = _urdf(spec, body.footprint, body.radius, mount, yaw, z)
        self._write("/robot_description", 0, _T["std_msgs/msg/String"](data=urdf))
        self._write("/footprint", 0, self._footprint(start))
        if start.agent_map is not None:
            self._write("/map", 0, _grid(start.agent_map))
        self._write("/obstacles", 0, self._obstacles(0, everything=True))
        if self.plan:
            self._write("/plan", 0, _path(0, self.plan))
        pose = tuple(float(q) for q in start.obs["pose"])
        self._state(0, start.obs, pose, tuple(float(q) for q in env.trail[0][1:4]))

    def _state(self, ns: int, obs: dict, estimate, truth) -> None:
        """One step's ``/tf``, ``/odom``, ``/scan`` and ground truth."""
        odom = tuple(float(q) for q in obs["pose"])
        TF = _T["tf2_msgs/msg/TFMessage"]
        tfs = [
            _transform(ns, "map", "odom", *_compose_inverse(estimate, odom)),
            _transform(ns, "odom", "base_link", *odom),
        ]
        self._write("/tf", ns, TF(transforms=tfs))
        twist = [float(v) for v in obs["twist"]]
        self._write("/odom", ns, _odometry(ns, "odom", odom, twist))
        if self.lidar is not None:
            self._write("/scan", ns, self._scan(ns, obs["lidar"]))
        self._write("/qfree/ground_truth", ns, _odometry(ns, "map", truth, twist))

    def _scan(self, ns: int, ranges):
        lidar = self.lidar
        n = lidar.rays
        full = lidar.fov >= 2 * math.pi - 1e-9
        inc = 2 * math.pi / n if full else lidar.fov / (n - 1)
        lo = 0.0 if full else -lidar.fov / 2
        r = np.asarray(ranges, np.float32).copy()
        r[r >= np.float32(lidar.range_max)] = np.inf  # no return (REP-117)
        return _T["sensor_msgs/msg/LaserScan"](
            header=_header(ns, LASER),
            angle_min=lo,
            angle_max=lo + (n - 1) * inc,
            angle_increment=inc,
            time_increment=0.0,
            scan_time=self.dt,
            range_min=0.0,
            range_max=float(lidar.range_max),
            ranges=r,
            intensities=np.zeros(0, np.float32),
        )

    def _footprint(self, start: Start):
        body = start.agent_config.body
        if body.footprint is not None:
            ring = [(float(x), float(y)) for x, y in body.footprint]
        else:
            r, k = body.radius, DISC_SIDES
            ring = [(r * math.cos(2 * math.pi * i / k), r * math.sin(2 * math.pi * i / k)) for i in range(k)]
        P = _T["geometry_msgs/msg/Point32"]
        polygon = _T["geometry_msgs/msg/Polygon"](points=[P(x=x, y=y, z=0.0) for x, y in ring])
        return _T["geometry_msgs/msg/PolygonStamped"](header=_header(0, "base_link"), polygon=polygon)

    def _obstacles(self, ns: int, everything: bool):
        """The prisms as markers: all of them (``everything``), or the moving ones where they are now."""
        Marker, C = _T["visualization_msgs/msg/Marker"], _T["std_msgs/msg/ColorRGBA"]
        markers = []
        offsets = self.movers.offsets(ns / 1e9)
        moving = iter(offsets)
        for k, o in enumerate(self.world.obstacles):
            if not o.in_world or (o.motion is None and not everything):
                continue
            dx, dy = next(moving) if o.motion is not None else (0.0, 0.0)
            if everything:
                points = _prism_triangles(np.asarray(o.vertices, float), o.height)
                if o.motion is not None:
                    self.mover_points[k] = points
            else:
                points = self.mover_points[k]
            color = C(r=0.9, g=0.45, b=0.1, a=1.0) if o.motion is not None else C(r=0.4, g=0.4, b=0.45, a=1.0)
            markers.append(_marker(ns, "obstacles", k, _pose(dx, dy, 0.0), points, color, Marker))
        if everything:
            for k, ring in enumerate(wall_rings(self.world.bounds, WALL_THICKNESS).values()):
                grey = C(r=0.15, g=0.15, b=0.15, a=1.0)
                markers.append(
                    _marker(ns, "walls", k, _pose(0, 0, 0), _prism_triangles(ring, WALL_HEIGHT), grey, Marker)
                )
        return _T["visualization_msgs/msg/MarkerArray"](markers=markers)

    def decided(self, decision: Decision) -> None:
        now = getattr(self.agent, "waypoints", None)
        if now is self.plan_obj:
            return
        self.plan_obj = now
        plan = tuple((float(x), float(y)) for x, y in (now if now is not None else ()))
        if plan != self.plan:
            self.plan = plan
            self._write(
                "/plan", self._ns(decision.step * self.dt), _path(self._ns(decision.step * self.dt), plan)
            )

    def stepped(self, step: Step) -> None:
        ns, before = self._ns(step.t), self._ns((step.index - 1) * self.dt)
        v, w = (float(c) for c in np.clip(np.asarray(step.command, float), -1.0, 1.0))  # as the env reads it
        Twist = _T["geometry_msgs/msg/Twist"]
        self._write(
            "/cmd_vel", before, Twist(linear=_vec(v * self.max_speed), angular=_vec(0, 0, w * self.max_omega))
        )
        self._state(ns, step.obs, step.estimate, step.pose)
        if self.movers:
            self._write("/obstacles", ns, self._obstacles(ns, everything=False))
        if step.contacts > self.contacts:
            self.contacts = step.contacts
            self._write("/qfree/contacts", ns, _contacts(ns, step.contacts))

    def ended(self, end: End) -> None:
        report = {"outcome": str(end.outcome), "steps": end.steps, "sim_time_s": end.t, "proofs": end.proofs}
        text = json.dumps(report, default=_plain, sort_keys=True)
        self._write("/qfree/outcome", self._ns(end.t), _T["std_msgs/msg/String"](data=text))
        self.writer.close()
        self.writer = None
        (self.scratch / self.name.stem / self.name.name).replace(self.path)
        shutil.rmtree(self.scratch)
        self.scratch = None

    def aborted(self) -> None:
        if self.writer is not None:
            try:
                self.writer.close()
            except Exception:  # the episode already failed; the bag is dropped either way
                pass
            self.writer = None
        if self.scratch is not None:
            shutil.rmtree(self.scratch, ignore_errors=True)
            self.scratch = None
        self.path.unlink(missing_ok=True)


def _plain(v):
    """A proof's number as JSON has it (numpy's scalars)."""
    if isinstance(v, np.generic):
        return v.item()
    raise TypeError(f"not JSON: {type(v).__name__}")


def _marker(ns: int, space: str, k: int, pose, points, color, Marker):
    return Marker(
        header=_header(ns, "map"),
        ns=space,
        id=k,
        type=Marker.TRIANGLE_LIST,
        action=Marker.ADD,
        pose=pose,
        scale=_vec(1.0, 1.0, 1.0),
        color=color,
        lifetime=_T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
        frame_locked=False,
        points=points,
        colors=[],
        texture_resource="",
        texture=_T["sensor_msgs/msg/CompressedImage"](
            header=_header(0, ""), format="", data=np.zeros(0, np.uint8)
        ),
        uv_coordinates=[],
        text="",
        mesh_resource="",
        mesh_file=_T["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(0, np.uint8)),
        mesh_use_embedded_materials=False,
    )


def _path(ns: int, plan):
    poses = [
        _T["geometry_msgs/msg/PoseStamped"](header=_header(ns, "map"), pose=_pose(x, y, 0.0)) for x, y in plan
    ]
    return _T["nav_msgs/msg/Path"](header=_header(ns, "map"), poses=poses)


def _grid(scene):
    cells = occupancy(scene, MAP_RESOLUTION, mapped=True)
    rows, cols = cells.shape
    info = _T["nav_msgs/msg/MapMetaData"](
        map_load_time=_stamp(0),
        resolution=MAP_RESOLUTION,
        width=cols,
        height=rows,
        origin=_pose(scene.bounds[0], scene.bounds[1], 0.0),
    )
    data = np.where(cells, 100, 0).astype(np.int8).ravel()  # row-major from the lower-left cell
    return _T["nav_msgs/msg/OccupancyGrid"](header=_header(0, "map"), info=info, data=data)


def _contacts(ns: int, onsets: int):
    KV, S = _T["diagnostic_msgs/msg/KeyValue"], _T["diagnostic_msgs/msg/DiagnosticStatus"]
    status = S(
        level=S.ERROR,
        name="qfree/contacts",
        message="a contact began",
        hardware_id="",
        values=[KV(key="contacts", value=str(onsets))],
    )
    return _T["diagnostic_msgs/msg/DiagnosticArray"](header=_header(ns, "map"), status=[status])


def _urdf(spec, footprint, radius: float, mount, yaw: float, z: float) -> str:  # noqa: PLR0913
    """The robot's description: its own URDF's text, else a URDF of the body qfree generates for the
    episode's ``footprint`` or disc of ``radius`` (the disc's cylinder; a footprint's convex pieces that are
    rectangles, as boxes: 10 cm tall, 3 cm above the ground, as PyBullet builds it) with the lidar's link at
    its mount."""
    if spec.urdf is not None:
        return spec.loaded().path.read_text("utf-8")  # read and checked as UTF-8 URDF when it was loaded
    if footprint is None:
        shapes = [((0.0, 0.0, 0.0), f'<cylinder radius="{_f(radius)}" length="{BODY_HEIGHT!r}"/>')]
    else:
        shapes = [
            (centre, f'<box size="{_f(a)} {_f(b)} {BODY_HEIGHT!r}"/>') for centre, a, b in _boxes(footprint)
        ]
    zc = BODY_CLEARANCE + BODY_HEIGHT / 2
    body = "".join(
        f'<visual><origin xyz="{_f(x)} {_f(y)} {_f(zc)}" rpy="0 0 {_f(th)}"/>'
        f"<geometry>{g}</geometry></visual>"
        for (x, y, th), g in shapes
    )
    return (
        f'<?xml version="1.0"?>\n<robot name="{spec.name}">\n'
        f'  <link name="base_link">{body}</link>\n'
        f'  <link name="{LASER}"/>\n'
        f'  <joint name="{LASER}_joint" type="fixed"><parent link="base_link"/><child link="{LASER}"/>'
        f'<origin xyz="{_f(mount[0])} {_f(mount[1])} {_f(z)}" rpy="0 0 {_f(yaw)}"/></joint>\n'
        "</robot>\n"
    )


def _f(v: float) -> str:
    """A length or angle in the URDF: to a nanometre, without float noise such as 0.42999999999999994."""
    return repr(round(float(v), 9) + 0.0)


BODY_HEIGHT = 0.10
"""The generated robot's body height [m] (:class:`sim.world.robot.RobotConfig`)."""
BODY_CLEARANCE = 0.03
"""Its body's height above the ground [m]."""


def _boxes(footprint) -> list[tuple[tuple[float, float, float], float, float]]:
    """The footprint's convex pieces that are rectangles: (centre x, y and its turn, length, width) [m]."""
    from shapely.geometry import Polygon

    out = []
    for piece in convex_decomposition(Polygon(footprint)):
        poly = Polygon(piece)
        rect = poly.minimum_rotated_rectangle
        if abs(rect.area - poly.area) > 1e-9 * max(poly.area, 1e-12):
            continue  # not a rectangle: no URDF primitive is its shape
        c = np.asarray(rect.exterior.coords)[:4]
        e1, e2 = c[1] - c[0], c[2] - c[1]
        centre = c.mean(axis=0)
        out.append(
            (
                (float(centre[0]), float(centre[1]), math.atan2(e1[1], e1[0])),
                float(np.hypot(*e1)),
                float(np.hypot(*e2)),
            )
        )
    return out
