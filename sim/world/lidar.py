"""The lidar's geometry: rays cast exactly in the scan plane against a scene's edges (every obstacle and wall
is a vertical prism that rises above the plane), shared by PyBullet's geometric caster and the kinematic
world.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.scene import Scene
from sim.constants import LIDAR_RANGE, LIDAR_RAYS


@dataclass(frozen=True, slots=True)
class LidarConfig:
    rays: int = LIDAR_RAYS
    """Number of rays over the field of view, counter-clockwise [-] (all round: ray 0 straight ahead, 5 degree
    steps; in PyBullet 72 rays took about 90 us a control step on ``rooms_doors``, profiled once)."""
    range_max: float = LIDAR_RANGE
    """Maximum range, measured from the robot's centre [m]."""
    fov: float = 2 * math.pi
    """Field of view, centred straight ahead [rad]: all round (2 pi), the rays 2 pi / rays apart; narrower,
    from its right edge to its left inclusive, fov / (rays - 1) apart (a ROS ``LaserScan``'s angle_min to
    angle_max)."""
    mount: tuple[float, float] = (0.0, 0.0)
    """Where the scan's origin sits on the base, (x forward, y left) [m]: every range is measured from it (a
    robot's lidar mount, :class:`~sim.world.spec.LidarSpec`; qfree's disc: the axle's midpoint)."""
    yaw: float = 0.0
    """The scan's heading on the base [rad]: :attr:`angles` are turned by it."""
    caster: str = "geometry"
    """How PyBullet's lidar is cast: ``geometry``, exactly in the scan plane against the world's prisms'
    cross-sections (the obstacles and walls, all taller than the plane: the same distances, about a
    quarter of the cost), or ``bullet``, with ``rayTestBatch`` against the simulated bodies (the
    reference a test holds it to)."""

    @property
    def angles(self) -> np.ndarray:
        """Ray bearings in the robot frame [rad]."""
        if self.fov >= 2 * math.pi - 1e-9:
            out = np.arange(self.rays) * (2 * math.pi / self.rays)
        else:
            out = np.linspace(-self.fov / 2, self.fov / 2, self.rays)
        return out + self.yaw if self.yaw else out

    @property
    def mounted(self) -> bool:
        """The scan's origin is not the axle's midpoint."""
        return self.mount != (0.0, 0.0)

    def origin(self, x: float, y: float, theta: float) -> tuple[float, float]:
        """The scan's origin in the frame of the pose (x, y, theta) of the base."""
        if not self.mounted:
            return (x, y)
        mx, my = self.mount
        c, s = math.cos(theta), math.sin(theta)
        return (x + c * mx - s * my, y + s * mx + c * my)


def scene_edges(scene: Scene) -> np.ndarray:
    """All still obstacle and wall edges as rows ``[ax, ay, bx, by]`` (the moving ones:
    :class:`sim.world.moving.Movers`)."""
    rows = []
    xmin, ymin, xmax, ymax = scene.bounds
    rings = [[(xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax)]]
    rings += [list(o.vertices) for o in scene.obstacles if o.motion is None]
    for ring in rings:
        for i in range(len(ring)):
            (ax, ay), (bx, by) = ring[i], ring[(i + 1) % len(ring)]
            rows.append((ax, ay, bx, by))
    return np.array(rows, float)


def cast_rays(origin, angles: np.ndarray, range_max: float, edges: np.ndarray) -> np.ndarray:
    """Distance from ``origin`` along each world angle to the first edge, capped at ``range_max``."""
    return cast_along(origin, np.cos(angles), np.sin(angles), range_max, edges)


COMPILED_FROM = 100_000
"""Ray-edge tests a scan from which the compiled kernel casts it (:mod:`sim.world._lidar_kernel`, the same
bits; below, the array form, which needs no compiler: qfree's 72-ray lidar among tens of edges) [-]."""


def cast_along(origin, cos: np.ndarray, sin: np.ndarray, range_max: float, edges: np.ndarray) -> np.ndarray:
    """Distance from ``origin`` along each direction (cos, sin) to the first edge, capped at ``range_max``."""
    if len(cos) * len(edges) < COMPILED_FROM:
        return cast_arrays(origin, cos, sin, range_max, edges)
    from planner import compiled
    from sim.world import _lidar_kernel

    compiled.announce("sim.world._lidar_kernel", "the lidar's ray casts")
    c, s, e = (np.ascontiguousarray(v, np.float64) for v in (cos, sin, edges))
    return _lidar_kernel.cast(float(origin[0]), float(origin[1]), c, s, float(range_max), e)


def cast_arrays(origin, cos: np.ndarray, sin: np.ndarray, range_max: float, edges: np.ndarray) -> np.ndarray:
    """:func:`cast_along` as array operations (every ray against every edge at once)."""
    ox, oy = origin
    dx, dy = cos[:, None], sin[:, None]
    ax, ay, bx, by = (edges[:, k][None, :] for k in range(4))
    ex, ey = bx - ax, by - ay
    den = dx * ey - dy * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((ax - ox) * ey - (ay - oy) * ex) / den
        u = ((ax - ox) * dy - (ay - oy) * dx) / den
    hit = (np.abs(den) > 1e-15) & (t >= 0) & (u >= 0) & (u <= 1)
    t = np.where(hit, t, np.inf)
    return np.minimum(t.min(axis=1, initial=np.inf), range_max)
