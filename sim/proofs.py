"""Three independent proofs that executed motion stayed in Q_free.

1. :class:`ContactMonitor`, a World step observer: after every physics step, the contact points between the
   robot and every obstacle or wall (``getContactPoints``; PyBullet has no callbacks). A contact *event* is
   the first step of a contact with one body; the monitor also tracks the minimum signed distance with
   ``getClosestPoints`` on the bodies whose AABBs come near the robot.
2. :class:`TopDownCamera`: a near-orthographic off-screen camera; the robot's footprint marker pixels (its
   segmentation id) must never fall on obstacle pixels of the static obstacle mask.
3. :func:`trajectory_clearance`: each recorded base pose's footprint (the disc, or the polygon placed at the
   pose's heading) against the scene's true polygons and walls (shapely), the exact minimum clearance along
   the trajectory.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
import shapely
import shapely.affinity
from shapely.geometry import Polygon, box

from planner.scene import Scene
from sim.bullet import pb


@dataclass(frozen=True, slots=True)
class ContactEvent:
    t: float
    """Simulated time of the first step of the contact [s]."""
    body: str
    position: tuple[float, float, float]
    """Contact point on the robot, world frame [m]."""

    def to_dict(self) -> dict:
        return {"t": round(self.t, 6), "body": self.body, "position": [round(v, 6) for v in self.position]}


@dataclass
class ContactMonitor:
    """Observer of every physics step: robot-obstacle contacts and minimum physical clearance."""

    robot_id: int
    bodies: dict
    """body id -> Body (name, kind) of the static obstacles and walls."""
    clearance_every: int = 8
    """Distance queries every this many physics steps [-] (contacts are polled every step)."""
    clearance_range: float = 0.5
    """Distances beyond this are not resolved [m]."""
    events: list[ContactEvent] = field(default_factory=list)
    contact_steps: int = 0
    min_clearance: float = math.inf
    _touching: set = field(default_factory=set)

    def __call__(self, world) -> None:
        cid = world.client
        points = pb.getContactPoints(bodyA=self.robot_id, physicsClientId=cid)
        if points or self._touching:
            now = set()
            for c in points:
                other = c[2]
                if other in self.bodies:
                    if other not in now and other not in self._touching:
                        x, y = world.to_world(c[5][0], c[5][1])
                        self.events.append(ContactEvent(world.time, self.bodies[other].name, (x, y, c[5][2])))
                    now.add(other)
                    self.min_clearance = min(self.min_clearance, c[8])
            if now:
                self.contact_steps += 1
            self._touching = now
        if world.step_count % self.clearance_every == 0:
            self._clearance(cid)

    def _clearance(self, cid: int) -> None:
        lo, hi = pb.getAABB(self.robot_id, -1, physicsClientId=cid)
        r = self.clearance_range
        near = (
            pb.getOverlappingObjects(
                [lo[0] - r, lo[1] - r, lo[2]], [hi[0] + r, hi[1] + r, hi[2] + r], physicsClientId=cid
            )
            or []
        )
        for body, _ in {(b, 0) for b, _ in near}:
            if body in self.bodies:
                pts = pb.getClosestPoints(self.robot_id, body, r, physicsClientId=cid)
                for p in pts:
                    self.min_clearance = min(self.min_clearance, p[8])

    @property
    def count(self) -> int:
        return len(self.events)

    @property
    def touching(self) -> bool:
        """In contact with something at the last polled step."""
        return bool(self._touching)


class TopDownCamera:
    """A near-orthographic top view: a pinhole camera far above the arena with a tiny field of view.

    (A true orthographic projection renders an empty image in PyBullet, bullet3 issue 2628.)

    The obstacles never move, so they are rendered once: that frame gives the static picture and the
    obstacle mask (segmentation ids of every obstacle and wall, robot hidden). Every later frame is rendered
    with the static bodies transparent, so PyBullet rasterises only the robot; its segmentation pixels are
    the robot's (the footprint marker rides above every obstacle), composited over the static picture.
    """

    HEIGHT = 500.0
    """Camera height above the ground [m]."""

    def __init__(
        self, world, robot_id: int, size: tuple[int, int] = (640, 480), marker_link: int = -1
    ) -> None:
        self.world = world
        self.robot_id = robot_id
        self.marker_link = marker_link
        self.w, self.h = size
        xmin, ymin, xmax, ymax = world.local.bounds  # the camera looks at the simulation's local frame
        from sim.overlay import HEADER_PX

        pad = 0.25
        aspect = self.w / self.h
        # metres per pixel so that the arena fits below the overlay's header strip
        mpp = max((xmax - xmin + 2 * pad) / self.w, (ymax - ymin + 2 * pad) / (self.h - HEADER_PX))
        half_h = mpp * self.h / 2
        self.cx, self.cy = (xmin + xmax) / 2, (ymin + ymax) / 2 + HEADER_PX * mpp / 2
        top = world.max_height + 0.2
        fov = math.degrees(2 * math.atan(half_h / (self.HEIGHT - top)))
        self.view = pb.computeViewMatrix([self.cx, self.cy, self.HEIGHT], [self.cx, self.cy, 0], [0, 1, 0])
        self.near, self.far = self.HEIGHT - top - 1.0, self.HEIGHT + 1.0
        self.proj = pb.computeProjectionMatrixFOV(fov, aspect, self.near, self.far)
        self._top = self.near * math.tan(math.radians(fov) / 2)  # frustum half-height at the near plane
        self._right = self._top * aspect
        self._V = np.array(self.view).reshape(4, 4).T
        self._P = np.array(self.proj).reshape(4, 4).T
        self.static_rgb, self.obstacle_mask = self._static_layer()
        self.moving_mask = np.zeros_like(self.obstacle_mask)
        """This frame's moving-obstacle pixels (all False in a world without one)."""
        self.max_overlap = 0
        self.frames_checked = 0

    def _raw(self, window: tuple[int, int, int, int] | None = None):
        """Render the whole frame, or only pixel columns c0:c1 and rows r0:r1 of it.

        A window is rendered through the matching off-axis part of the same frustum, so its pixels are
        the frame's pixels (same centres, same rays), at a fraction of the cost.
        """
        w, h, proj = self.w, self.h, self.proj
        if window is not None:
            c0, c1, r0, r1 = window
            w, h = c1 - c0, r1 - r0
            sx, sy = 2 * self._right / self.w, 2 * self._top / self.h
            proj = pb.computeProjectionMatrix(
                -self._right + c0 * sx,
                -self._right + c1 * sx,
                self._top - r1 * sy,
                self._top - r0 * sy,
                self.near,
                self.far,
            )
        _, _, rgb, _, seg = pb.getCameraImage(
            w,
            h,
            self.view,
            proj,
            renderer=pb.ER_TINY_RENDERER,
            flags=pb.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX,
            physicsClientId=self.world.client,
        )
        rgb = np.asarray(rgb, np.uint8).reshape(h, w, 4)[:, :, :3]
        seg = np.asarray(seg, np.int32).reshape(h, w)
        # seg = body id + ((link + 1) << 24), -1 for background: the low 24 bits are the body id
        return rgb, seg & 0xFFFFFF, seg >= 0

    def _static_layer(self):
        from sim.robot import ROBOT_RGBA

        cid = self.world.client
        nlinks = pb.getNumJoints(self.robot_id, physicsClientId=cid)
        for link in range(-1, nlinks):
            pb.changeVisualShape(self.robot_id, link, rgbaColor=[0, 0, 0, 0], physicsClientId=cid)
        for body in self.world.moving_ids:  # not in the static picture: each frame renders them
            pb.changeVisualShape(body, -1, rgbaColor=[0, 0, 0, 0], physicsClientId=cid)
        rgb, obj, hit = self._raw()
        mask = hit & np.isin(obj, np.array(self.world.static_ids))
        for link in range(-1, nlinks):
            rgba = ROBOT_RGBA if link in (-1, self.marker_link) else (0.1, 0.1, 0.1, 1.0)
            pb.changeVisualShape(self.robot_id, link, rgbaColor=list(rgba), physicsClientId=cid)
        for body in self.world.static_ids:
            pb.changeVisualShape(body, -1, rgbaColor=[0, 0, 0, 0], physicsClientId=cid)
        return rgb.copy(), mask

    def render(self, near: tuple[float, float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """This frame's RGB picture and its robot mask (pixels whose segmentation id is the robot's).

        ``near = (x, y, r)`` says the robot lies within r of (x, y): then only that pixel window is rendered.
        If the window holds no robot pixel, or robot pixels reach its border (the robot is not where it was
        said to be), the whole frame is rendered instead, so the mask never misses a robot pixel.
        """
        frame = self.static_rgb.copy()
        robot = np.zeros((self.h, self.w), bool)
        if self.world.moving_ids:
            self._moving_layer(frame)
        if near is not None:
            x, y, r = near
            (c0, r0), (c1, r1) = self.to_pixels(np.array([[x - r, y + r], [x + r, y - r]]), z=0.0)
            pad = 3
            c0, r0 = max(0, int(c0) - pad), max(0, int(r0) - pad)
            c1, r1 = min(self.w, int(c1) + pad + 1), min(self.h, int(r1) + pad + 1)
            if c1 > c0 and r1 > r0:
                rgb, obj, hit = self._raw((c0, c1, r0, r1))
                win = (obj == self.robot_id) & hit
                inner = (
                    win.any()
                    and (c0 == 0 or not win[:, 0].any())
                    and (c1 == self.w or not win[:, -1].any())
                    and (r0 == 0 or not win[0].any())
                    and (r1 == self.h or not win[-1].any())
                )
                if inner:
                    robot[r0:r1, c0:c1] = win
                    np.copyto(frame[r0:r1, c0:c1], rgb, where=win[:, :, None])
                    return frame, robot
        rgb, obj, hit = self._raw()
        robot = (obj == self.robot_id) & hit
        np.copyto(frame, rgb, where=robot[:, :, None])
        return frame, robot

    def _moving_layer(self, frame: np.ndarray) -> None:
        """Render the moving obstacles alone (robot hidden, the static bodies already transparent): their
        pixels go into ``frame`` and ``moving_mask``; then hide them again for the robot's render."""
        from sim.robot import ROBOT_RGBA
        from sim.world import OBSTACLE_RGBA

        cid = self.world.client
        nlinks = pb.getNumJoints(self.robot_id, physicsClientId=cid)
        for link in range(-1, nlinks):
            pb.changeVisualShape(self.robot_id, link, rgbaColor=[0, 0, 0, 0], physicsClientId=cid)
        for body in self.world.moving_ids:
            pb.changeVisualShape(body, -1, rgbaColor=list(OBSTACLE_RGBA), physicsClientId=cid)
        rgb, obj, hit = self._raw()
        self.moving_mask = hit & np.isin(obj, np.array(self.world.moving_ids))
        np.copyto(frame, rgb, where=self.moving_mask[:, :, None])
        for body in self.world.moving_ids:
            pb.changeVisualShape(body, -1, rgbaColor=[0, 0, 0, 0], physicsClientId=cid)
        for link in range(-1, nlinks):
            rgba = ROBOT_RGBA if link in (-1, self.marker_link) else (0.1, 0.1, 0.1, 1.0)
            pb.changeVisualShape(self.robot_id, link, rgbaColor=list(rgba), physicsClientId=cid)

    def check(self, robot: np.ndarray) -> int:
        """Robot pixels on obstacle pixels (still or moving) in this frame; tracks the maximum over frames."""
        overlap = int(np.count_nonzero(robot & (self.obstacle_mask | self.moving_mask)))
        self.max_overlap = max(self.max_overlap, overlap)
        self.frames_checked += 1
        return overlap

    def to_pixels(self, xy: np.ndarray, z: float = 0.0) -> np.ndarray:
        """World points (ground plane unless z given) to pixel coordinates (column, row)."""
        xy = np.atleast_2d(np.asarray(xy, float)) - np.asarray(self.world.origin)
        pts = np.column_stack([xy, np.full(len(xy), z), np.ones(len(xy))])
        clip = (self._P @ self._V @ pts.T).T
        ndc = clip[:, :2] / clip[:, 3:4]
        col = (ndc[:, 0] + 1) / 2 * self.w
        row = (1 - ndc[:, 1]) / 2 * self.h
        return np.column_stack([col, row])


def trajectory_clearance(
    scene: Scene, poses: np.ndarray, radius: float, dt: float | None = None, footprint=None
) -> tuple[float, int]:
    """Exact minimum clearance of the footprint (the disc of ``radius``, or the polygon ``footprint`` at
    each pose's heading) over all poses (negative = overlap), and its index (pose k taken at t = k dt:
    needed when obstacles move)."""
    times = None if dt is None else np.arange(len(poses)) * dt
    clearance = clearances(scene, poses, radius, times, footprint=footprint)
    k = int(np.argmin(clearance))
    return float(clearance[k]), k


def first_overlap(scene: Scene, poses: np.ndarray, radius: float, dt: float, footprint=None) -> dict | None:
    """Where the geometric proof first fails: the first pose whose footprint (disc or polygon) overlaps an
    obstacle or a wall, as {t, position, depth_m, body} (pose k is taken at t = k dt), or None if none
    does."""
    clearance = clearances(scene, poses, radius, np.arange(len(poses)) * dt, footprint=footprint)
    bad = np.flatnonzero(clearance < 0.0)
    if not len(bad):
        return None
    k = int(bad[0])
    x, y = (float(v) for v in np.asarray(poses, float)[k, :2])
    return {
        "t": round(k * dt, 6),
        "position": [round(x, 6), round(y, 6)],
        "depth_m": round(float(-clearance[k]), 6),
        "body": nearest_body(scene, (x, y), k * dt),
    }


def nearest_body(scene: Scene, xy: tuple[float, float], t: float = 0.0) -> str:
    """The name of the obstacle (where it is at time ``t``) or wall (``wall_south`` ... as the World names
    them) nearest a point."""
    from shapely.geometry import Point

    p = Point(xy)
    xmin, ymin, xmax, ymax = scene.bounds
    walls = {
        "wall_south": xy[1] - ymin,
        "wall_north": ymax - xy[1],
        "wall_west": xy[0] - xmin,
        "wall_east": xmax - xy[0],
    }
    best, name = min((d, n) for n, d in walls.items())
    for o in scene.obstacles:
        d = o.polygon_at(t).distance(p)
        if d < best:
            best, name = d, o.name
    return name


def still_union(scene: Scene):
    """The union of the scene's still obstacles, prepared (None without any), built once for the last few
    scenes asked: the proofs, the frames' clearance and the near-time measure ask for it again and again."""
    return _union(tuple(o.vertices for o in scene.obstacles if o.motion is None))


@functools.lru_cache(maxsize=8)
def _union(polygons: tuple):
    if not polygons:
        return None
    union = shapely.union_all([Polygon(v) for v in polygons])
    if union.is_empty:
        return None
    shapely.prepare(union)
    return union


def _signed_distance(region, pts) -> np.ndarray:
    """Distance of points to a region, negative inside (minus the distance to its boundary)."""
    shapely.prepare(region)
    d = shapely.distance(pts, region)
    return np.where(shapely.contains(region, pts), -shapely.distance(pts, region.boundary), d)


def clearances(
    scene: Scene,
    poses: np.ndarray,
    radius: float,
    times: np.ndarray | None = None,
    footprint=None,
    exact_below: float = 0.0,
) -> np.ndarray:
    """The exact clearance of the footprint disc at each pose (negative = overlap) [m].

    Clearance = distance from the disc centre to the nearest obstacle or outside-of-bounds point, minus the
    radius, computed on the scene's true polygons; a moving obstacle where it is at each pose's time
    (``times`` [s], required when one moves). With ``footprint`` (robot-frame polygon vertices), the
    polygon placed at each pose (x, y, theta) instead: :func:`footprint_clearances`.
    """
    if footprint is not None:
        return footprint_clearances(scene, poses, footprint, times, exact_below)
    xmin, ymin, xmax, ymax = scene.bounds
    moving = [o for o in scene.obstacles if o.motion is not None]
    arena = box(xmin, ymin, xmax, ymax)
    xy = np.asarray(poses, float)[:, :2]
    pts = shapely.points(xy)
    wall = shapely.distance(pts, arena.exterior)
    inside = shapely.contains(arena, pts)
    dist = np.where(inside, wall, -wall)
    obstacles = still_union(scene)
    if obstacles is not None:
        dist = np.minimum(dist, _signed_distance(obstacles, pts))
    if moving:
        if times is None or len(times) != len(xy):
            raise ValueError("clearances: a scene with moving obstacles needs each pose's time")
        for o in moving:  # the pose relative to the obstacle is the pose moved back by its offset
            rel = shapely.points(xy - o.motion.offset(np.asarray(times, float)))
            dist = np.minimum(dist, _signed_distance(o.polygon, rel))
    return dist - radius


def _placed(footprint, poses: np.ndarray) -> np.ndarray:
    """Shapely polygons of the footprint at each pose (x, y, theta)."""
    f = np.asarray(footprint, float)
    x, y, th = poses[:, 0:1], poses[:, 1:2], poses[:, 2:3]
    c, s = np.cos(th), np.sin(th)
    ring = np.stack([x + c * f[:, 0] - s * f[:, 1], y + s * f[:, 0] + c * f[:, 1]], axis=2)
    return shapely.polygons(np.concatenate([ring, ring[:, :1]], axis=1))


def _depth(polygon, region) -> float:
    """How deep an overlapping footprint is in a region: the deepest vertex of either inside the other [m]."""
    inter = polygon.intersection(region)
    if inter.is_empty:
        return 0.0
    pts = shapely.points(np.asarray(shapely.get_coordinates(inter)))
    return float(
        max(
            np.max(shapely.distance(pts, region.boundary), initial=0.0),
            np.max(shapely.distance(pts, polygon.boundary), initial=0.0),
        )
    )


def footprint_clearances(
    scene: Scene, poses: np.ndarray, footprint, times: np.ndarray | None = None, exact_below: float = 0.0
) -> np.ndarray:
    """The exact clearance of a polygon footprint at each pose (x, y, theta) [m]: its distance to the nearest
    obstacle or the arena's boundary; where it overlaps one or leaves the arena, minus how deep it is (the
    deepest vertex of the intersection inside either polygon's boundary).

    Exact at every pose that can be the minimum: the footprint lies between its inscribed and circumscribed
    discs about the axle's midpoint, so the disc clearances bound it (below: centre distance minus r_out;
    above: minus r_in), and the polygon is measured only where the lower bound reaches the least upper bound
    (or ``exact_below``, at least zero). Elsewhere the lower bound is returned: never the minimum, and above
    ``exact_below`` like the true value.
    """
    from planner.footprint import circumscribed_radius, inscribed_radius

    poses = np.asarray(poses, float)
    if poses.ndim != 2 or poses.shape[1] < 3:
        raise ValueError("footprint_clearances: poses need a heading column (x, y, theta)")
    centre = clearances(scene, poses, 0.0, times)
    r_in, r_out = inscribed_radius(footprint), circumscribed_radius(footprint)
    lower = centre - r_out
    # the inscribed disc bounds the clearance above only about an origin inside the footprint
    upper = centre - r_in if r_in > 0 else np.full(len(poses), np.inf)
    out = lower.copy()
    todo = np.flatnonzero(lower <= max(float(upper.min()), exact_below, 0.0))  # all of them without r_in
    if not len(todo):
        return out
    placed = _placed(footprint, poses[todo])
    xmin, ymin, xmax, ymax = scene.bounds
    arena = box(xmin, ymin, xmax, ymax)
    moving = [o for o in scene.obstacles if o.motion is not None]
    if moving and (times is None or len(times) != len(poses)):
        raise ValueError("clearances: a scene with moving obstacles needs each pose's time")
    outside = box(xmin - 1, ymin - 1, xmax + 1, ymax + 1).difference(arena)
    regions: list[tuple[object, np.ndarray]] = [(outside, placed)]
    obstacles = still_union(scene)
    if obstacles is not None:
        regions.append((obstacles, placed))
    for o in moving:  # the footprint relative to the obstacle: moved back by its offset at each pose's time
        off = o.motion.offset(np.asarray(times, float)[todo])
        rel = np.array(
            [shapely.affinity.translate(p, -dx, -dy) for p, (dx, dy) in zip(placed, off, strict=True)]
        )
        regions.append((o.polygon, rel))
    exact = np.full(len(todo), np.inf)
    for region, polys in regions:
        shapely.prepare(region)
        d = shapely.distance(polys, region)
        hit = np.flatnonzero(shapely.intersects(polys, region))
        for i in hit:
            d[i] = -_depth(polys[i], region)
        exact = np.minimum(exact, d)
    out[todo] = exact
    return out
