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

import numpy as np
import shapely
import shapely.affinity
from shapely.geometry import Polygon, box

from planner.scene import Scene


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
    """Distance of points to a region, negative inside (minus the distance to its boundary).

    A region of many parts (the union of a cluttered world's obstacles) is measured part by part through an
    R-tree: the nearest part's distance is the region's, and a point inside a part (distance 0) is inside
    the region, its depth the distance to that part's boundary (any other part lies beyond it); the same
    values, at a fraction of the cost of one distance to the whole union per point."""
    parts = shapely.get_parts(region)
    if len(parts) < PARTS_BY_TREE:
        shapely.prepare(region)
        d = shapely.distance(pts, region)
        return np.where(shapely.contains(region, pts), -shapely.distance(pts, region.boundary), d)
    tree = shapely.STRtree(parts)
    (at, part), d = tree.query_nearest(pts, return_distance=True, all_matches=False)
    out = np.empty(len(pts))
    out[at] = d
    inside = at[d == 0.0]
    out[inside] = -shapely.distance(pts[inside], shapely.boundary(parts[part[d == 0.0]]))
    return out


def _polygon_distances(region, polys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each polygon's distance to a region, and which of them overlap it. A region of many parts is measured
    part by part through an R-tree, as :func:`_signed_distance` measures points: the nearest part's distance
    is the region's, and only a polygon at distance 0 can overlap it."""
    parts = shapely.get_parts(region)
    if len(parts) < PARTS_BY_TREE:
        shapely.prepare(region)
        return shapely.distance(polys, region), np.flatnonzero(shapely.intersects(polys, region))
    tree = shapely.STRtree(parts)
    (at, _), d = tree.query_nearest(polys, return_distance=True, all_matches=False)
    out = np.empty(len(polys))
    out[at] = d
    zero = np.flatnonzero(out == 0.0)
    return out, zero[shapely.intersects(polys[zero], region)]


PARTS_BY_TREE = 16
"""From this many parts on, a region's distances are taken part by part through an R-tree [-]."""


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
        d, hit = _polygon_distances(region, polys)
        for i in hit:
            d[i] = -_depth(polys[i], region)
        exact = np.minimum(exact, d)
    out[todo] = exact
    return out
