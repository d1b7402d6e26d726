"""A pure 2-D kinematic world (no PyBullet): a unicycle disc robot, an exact 2-D lidar, bumps.

The test double of the PyBullet backend: same interface (:class:`Backend`), same scene geometry, so the
reactive agents' logic can be unit-tested in milliseconds. Motion is integrated exactly along arcs; a move
that would make the footprint disc overlap an obstacle or leave the arena is refused (the robot stays,
``bump`` is set and a contact onset is counted).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import box

from planner.cspace import footprint_at
from planner.scene import Scene
from sim.world.lidar import LidarConfig, cast_rays, scene_edges


@dataclass
class KinematicBackend:
    """The kinematic world of one scene: :meth:`reset`, :meth:`apply` (v, omega) for ``dt``, sense."""

    scene: Scene
    lidar: LidarConfig = field(default_factory=LidarConfig)
    radius: float = 0.0
    pose: np.ndarray = field(default_factory=lambda: np.zeros(3))
    twist: np.ndarray = field(default_factory=lambda: np.zeros(2))
    bump: bool = False
    contacts: int = 0
    time: float = 0.0
    poses: list | None = None
    """Poses recorded for the geometric proof (None: not recording)."""
    on_frame: object = None
    drive: tuple[float, float] | None = None
    """The robot's top speed and turn rate [m/s, rad/s]: commands beyond are clipped (None: none are)."""

    def __post_init__(self) -> None:
        from sim.world.moving import Movers

        self.radius = self.scene.robot_radius
        self.edges = scene_edges(self.scene)
        self.movers = Movers(self.scene)
        xmin, ymin, xmax, ymax = self.scene.bounds
        still = [o.polygon for o in self.scene.obstacles if o.motion is None]
        obstacles = shapely.union_all(still) if still else None
        walls = box(xmin - 1, ymin - 1, xmax + 1, ymax + 1).difference(box(xmin, ymin, xmax, ymax))
        self.solid = walls if obstacles is None else shapely.union_all([walls, obstacles])
        shapely.prepare(self.solid)

    def reset(self) -> None:
        self.pose = np.array(self.scene.start, float)
        self.twist = np.zeros(2)
        self.bump = False
        self.contacts = 0
        self.time = 0.0
        self._touching = False

    def _free(self, x: float, y: float, t: float | None = None, theta: float | None = None) -> bool:
        fp = self.scene.footprint
        if fp is not None:  # the polygon at the pose, not the disc that holds it
            body = footprint_at(fp, x, y, self.pose[2] if theta is None else theta)
            if self.solid.intersects(body):
                return False
            return not self.movers or not any(
                poly.intersects(body) for poly in self.movers.polygons(self.time if t is None else t)
            )
        p = shapely.Point(x, y)
        if self.solid.distance(p) < self.radius:
            return False
        return not self.movers or all(
            poly.distance(p) >= self.radius for poly in self.movers.polygons(self.time if t is None else t)
        )

    def apply(self, v: float, omega: float, dt: float) -> None:
        if self.drive is not None:
            top, turn = self.drive
            v, omega = max(-top, min(top, v)), max(-turn, min(turn, omega))
        x, y, th = self.pose
        if abs(omega) > 1e-9:
            r = v / omega
            nx = x + r * (math.sin(th + omega * dt) - math.sin(th))
            ny = y - r * (math.cos(th + omega * dt) - math.cos(th))
        else:
            nx, ny = x + v * math.cos(th) * dt, y + v * math.sin(th) * dt
        nth = math.atan2(math.sin(th + omega * dt), math.cos(th + omega * dt))
        self.time += dt
        # a moving obstacle that ran into the robot where it stands is a contact, as a refused move is
        if (not self.movers or self._free(x, y)) and self._free(nx, ny, theta=nth):
            self.pose = np.array([nx, ny, nth])
            self.twist = np.array([v, omega])
            self.bump = False
            self._touching = False
        else:  # refuse the translation, allow turning in place (a footprint: if the turn is free)
            turn = self.scene.footprint is None or self._free(x, y, theta=nth)
            self.pose = np.array([x, y, nth if turn else th])
            self.twist = np.array([0.0, omega if turn else 0.0])
            self.bump = True
            if not self._touching:
                self.contacts += 1
            self._touching = True

    def ranges(self) -> np.ndarray:
        x, y, th = self.pose
        edges = self.edges if not self.movers else np.vstack([self.edges, self.movers.edges(self.time)])
        return cast_rays(self.lidar.origin(x, y, th), th + self.lidar.angles, self.lidar.range_max, edges)

    def close(self) -> None:
        pass
