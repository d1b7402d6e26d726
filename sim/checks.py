"""Three independent proofs that executed motion stayed in Q_free.

1. :class:`ContactMonitor`, a World step observer: after every physics step, the contact points between the
   robot and every obstacle or wall (``getContactPoints``; PyBullet has no callbacks). A contact *event* is
   the first step of a contact with one body; the monitor also tracks the minimum signed distance with
   ``getClosestPoints`` on the bodies whose AABBs come near the robot.
2. :class:`TopDownCamera`: a near-orthographic off-screen camera; the robot's footprint marker pixels (its
   segmentation id) must never fall on obstacle pixels of the static obstacle mask.
3. :func:`trajectory_clearance`: each recorded base pose's footprint disc against the scene's true polygons
   and walls (shapely), the exact minimum clearance along the trajectory.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import Point, box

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
        now = set()
        for c in pb.getContactPoints(bodyA=self.robot_id, physicsClientId=cid):
            other = c[2]
            if other in self.bodies:
                if other not in now and other not in self._touching:
                    pos = c[5]
                    self.events.append(ContactEvent(world.time, self.bodies[other].name, tuple(pos)))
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
        xmin, ymin, xmax, ymax = world.scene.bounds
        pad = 0.25
        self.cx, self.cy = (xmin + xmax) / 2, (ymin + ymax) / 2
        half_w = (xmax - xmin) / 2 + pad
        half_h = (ymax - ymin) / 2 + pad
        aspect = self.w / self.h
        half_h = max(half_h, half_w / aspect)
        self.half_h = half_h
        top = world.max_height + 0.2
        fov = math.degrees(2 * math.atan(half_h / (self.HEIGHT - top)))
        self.view = pb.computeViewMatrix([self.cx, self.cy, self.HEIGHT], [self.cx, self.cy, 0], [0, 1, 0])
        self.proj = pb.computeProjectionMatrixFOV(fov, aspect, self.HEIGHT - top - 1.0, self.HEIGHT + 1.0)
        self._V = np.array(self.view).reshape(4, 4).T
        self._P = np.array(self.proj).reshape(4, 4).T
        self.static_rgb, self.obstacle_mask = self._static_layer()
        self.max_overlap = 0
        self.frames_checked = 0

    def _raw(self):
        _, _, rgb, _, seg = pb.getCameraImage(
            self.w,
            self.h,
            self.view,
            self.proj,
            renderer=pb.ER_TINY_RENDERER,
            flags=pb.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX,
            physicsClientId=self.world.client,
        )
        rgb = np.asarray(rgb, np.uint8).reshape(self.h, self.w, 4)[:, :, :3]
        seg = np.asarray(seg, np.int64).reshape(self.h, self.w)
        obj = np.where(seg >= 0, seg & ((1 << 24) - 1), -1)
        return rgb, obj

    def _static_layer(self):
        from sim.robot import ROBOT_RGBA

        cid = self.world.client
        nlinks = pb.getNumJoints(self.robot_id, physicsClientId=cid)
        for link in range(-1, nlinks):
            pb.changeVisualShape(self.robot_id, link, rgbaColor=[0, 0, 0, 0], physicsClientId=cid)
        rgb, obj = self._raw()
        mask = np.isin(obj, np.array(self.world.static_ids))
        for link in range(-1, nlinks):
            rgba = ROBOT_RGBA if link in (-1, self.marker_link) else (0.1, 0.1, 0.1, 1.0)
            pb.changeVisualShape(self.robot_id, link, rgbaColor=list(rgba), physicsClientId=cid)
        for body in self.world.static_ids:
            pb.changeVisualShape(body, -1, rgbaColor=[0, 0, 0, 0], physicsClientId=cid)
        return rgb.copy(), mask

    def render(self) -> tuple[np.ndarray, np.ndarray]:
        """This frame's RGB picture and its robot mask (pixels whose segmentation id is the robot's)."""
        rgb, obj = self._raw()
        robot = obj == self.robot_id
        frame = self.static_rgb.copy()
        frame[robot] = rgb[robot]
        return frame, robot

    def check(self, robot: np.ndarray) -> int:
        """Robot pixels on obstacle pixels in this frame; tracks the maximum over frames."""
        overlap = int(np.count_nonzero(robot & self.obstacle_mask))
        self.max_overlap = max(self.max_overlap, overlap)
        self.frames_checked += 1
        return overlap

    def to_pixels(self, xy: np.ndarray, z: float = 0.0) -> np.ndarray:
        """World points (ground plane unless z given) to pixel coordinates (column, row)."""
        xy = np.atleast_2d(np.asarray(xy, float))
        pts = np.column_stack([xy, np.full(len(xy), z), np.ones(len(xy))])
        clip = (self._P @ self._V @ pts.T).T
        ndc = clip[:, :2] / clip[:, 3:4]
        col = (ndc[:, 0] + 1) / 2 * self.w
        row = (1 - ndc[:, 1]) / 2 * self.h
        return np.column_stack([col, row])


def trajectory_clearance(scene: Scene, poses: np.ndarray, radius: float) -> tuple[float, int]:
    """Exact minimum clearance of the footprint disc over all poses (negative = overlap), and its index.

    Clearance = distance from the disc centre to the nearest obstacle or outside-of-bounds point, minus the
    radius, computed on the scene's true polygons.
    """
    xmin, ymin, xmax, ymax = scene.bounds
    obstacles = shapely.union_all([o.polygon for o in scene.obstacles]) if scene.obstacles else None
    arena = box(xmin, ymin, xmax, ymax)
    pts = shapely.points(np.asarray(poses, float)[:, :2])
    wall = shapely.distance(pts, arena.exterior)
    inside = shapely.contains(arena, pts)
    wall = np.where(inside, wall, -wall)
    if obstacles is not None and not obstacles.is_empty:
        shapely.prepare(obstacles)
        d = shapely.distance(pts, obstacles)
        d = np.where(shapely.contains(obstacles, pts), -shapely.distance(pts, obstacles.boundary), d)
        dist = np.minimum(d, wall)
    else:
        dist = wall
    clearance = dist - radius
    k = int(np.argmin(clearance))
    return float(clearance[k]), k


_ = Point
