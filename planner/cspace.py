"""Configuration space of a translating robot: C-obstacles as Minkowski sums (Lozano-Perez 1983).

For a robot ``R`` (its footprint around its reference point, at a fixed orientation) and an obstacle ``O``,
the C-obstacle is ``O (+) (-R)``: the set of reference points at which the robot overlaps ``O``.

- Convex pieces: the O(n + m) edge-angle merge (de Berg et al., *Computational Geometry*, ch. 13).
- Non-convex obstacles or robots: convex decomposition (constrained Delaunay triangulation, then greedy
  merging of neighbours while the union stays convex), pairwise sums, union.
- Disc robot: the disc is replaced by a *circumscribed* regular polygon, so the C-obstacle contains every
  point within ``radius + margin`` of the obstacle (conservative); the overshoot is at most
  ``r * (1 / cos(pi / n) - 1)`` for ``n = CSpaceConfig.arc_segments`` (0.48 % of r at n = 32).
- The arena: the bounds shrunk by the robot's extent (exact for any footprint).

The free space Q_free is closed: configurations on a C-obstacle boundary are free.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon, box
from shapely.geometry.base import BaseGeometry

from planner.scene import Scene
from planner.tolerance import REL_TOL


@dataclass(frozen=True, slots=True)
class CSpaceConfig:
    """How C-obstacles are approximated."""

    arc_segments: int = 32
    """Sides of the regular polygon circumscribing a disc [-]; overshoot r*(1/cos(pi/n) - 1)."""

    def __post_init__(self) -> None:
        if self.arc_segments < 3:
            raise ValueError("arc_segments must be at least 3")

    def disc_overshoot(self, radius: float) -> float:
        """Largest distance by which the circumscribed polygon exceeds the disc [m]."""
        return radius * (1.0 / math.cos(math.pi / self.arc_segments) - 1.0)


DEFAULT_CSPACE = CSpaceConfig()


# --------------------------------------------------------------------------------------------------
# convex pieces


def _next(a: np.ndarray) -> np.ndarray:
    """``np.roll(a, -1, axis=0)``: each row's successor, cyclically (without roll's generality)."""
    return np.concatenate((a[1:], a[:1]))


def _closes(p: np.ndarray, q: np.ndarray) -> bool:
    """Whether a ring's last vertex repeats its first (a closed ring's coordinates): equal, not merely
    close (a vertex 1e-5 away is a vertex; :func:`_drop_duplicates` removes those within rounding)."""
    return p[0] == q[0] and p[1] == q[1]


def _ccw_array(points: np.ndarray) -> np.ndarray:
    pts = np.asarray(points, dtype=float)
    if len(pts) > 1 and _closes(pts[0], pts[-1]):
        pts = pts[:-1]
    x, y = pts[:, 0], pts[:, 1]
    area2 = np.sum(x * _next(y) - _next(x) * y)
    return pts if area2 >= 0 else pts[::-1]


def is_convex(points: np.ndarray, tol: float = REL_TOL) -> bool:
    """Whether a simple polygon's vertex ring (either orientation) is convex (turn sines >= -tol)."""
    pts = _ccw_array(points)
    d = _next(pts) - pts
    dn = _next(d)
    cross = d[:, 0] * dn[:, 1] - d[:, 1] * dn[:, 0]
    scale = np.linalg.norm(d, axis=1) * np.linalg.norm(dn, axis=1)
    return bool(np.all(cross >= -tol * scale))


def minkowski_sum_convex(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Minkowski sum of two convex polygons by merging their edges by angle, O(n + m).

    Both inputs are vertex rings in either orientation; the result is counter-clockwise.

    Examples:
        >>> sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
        >>> minkowski_sum_convex(sq, sq).tolist()
        [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]
    """
    return _merge_rings(convex_ring(p), convex_ring(q))


def convex_ring(p: np.ndarray) -> np.ndarray:
    """A convex polygon's vertex ring as :func:`minkowski_sum_convex` merges it: counter-clockwise, without
    repeated vertices, from its lowest-leftmost vertex (for many sums of one polygon: make it once)."""
    return _start_lowest(_drop_duplicates(_ccw_array(p)))


def _merge_rings(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The Minkowski sum of two :func:`convex_ring` rings: their edges merged by angle, in Python floats (the
    same operations as on numpy scalars, without their per-operation overhead)."""
    A, B = a.tolist(), b.tolist()
    n, m = len(A), len(B)
    out = []
    i = j = 0
    # each polygon's edges, taken from its lowest-leftmost vertex, come in increasing polar angle
    while i < n or j < m:
        ax, ay = A[i % n]
        bx, by = B[j % m]
        out.append((ax + bx, ay + by))
        a1x, a1y = A[(i + 1) % n]
        b1x, b1y = B[(j + 1) % m]
        cross = (a1x - ax) * (b1y - by) - (a1y - ay) * (b1x - bx)
        if j >= m or (i < n and cross > 0):
            i += 1
        elif i >= n or cross < 0:
            j += 1
        else:
            i += 1
            j += 1
    return _drop_collinear(out)


def _drop_duplicates(pts: np.ndarray) -> np.ndarray:
    """Drop vertices equal to their predecessor (to rounding): a zero-length edge would stall the merge."""
    scale = max(float(np.max(np.abs(pts))), 1e-300)
    step = np.linalg.norm(pts - np.concatenate((pts[-1:], pts[:-1])), axis=1)  # from each predecessor
    keep = step > 1e-12 * scale
    return pts[keep] if keep.sum() >= 3 else pts


def _start_lowest(pts: np.ndarray) -> np.ndarray:
    k = int(np.lexsort((pts[:, 0], pts[:, 1]))[0])
    return np.concatenate((pts[k:], pts[:k]))


def _drop_collinear(pts: list[tuple[float, float]]) -> np.ndarray:
    """Keep the vertices of a counter-clockwise convex ring that turn left by more than rounding.

    Two nearly parallel edges of the inputs can be merged in either order when their angles differ by less
    than the rounding of their coordinates; the vertex between them then turns by a rounding error, either
    way. The turn's cross product carries an error of a few ulps of the coordinates times the edge lengths,
    so a vertex is kept only when its turn exceeds that and ``REL_TOL``.
    """
    n = len(pts)
    ulps = 8 * float(np.finfo(float).eps) * max(max(max(abs(x), abs(y)) for x, y in pts), 1e-300)
    keep = []
    for k in range(n):
        (ax, ay), (bx, by), (cx, cy) = pts[k - 1], pts[k], pts[(k + 1) % n]
        cross = (bx - ax) * (cy - by) - (by - ay) * (cx - bx)
        # |b - a| and |c - b| as numpy's norm takes them (the square root of the sum of squares)
        ab = math.sqrt((bx - ax) * (bx - ax) + (by - ay) * (by - ay))
        bc = math.sqrt((cx - bx) * (cx - bx) + (cy - by) * (cy - by))
        if ab > 0 and cross > REL_TOL * ab * bc + ulps * (ab + bc):
            keep.append(pts[k])
    return np.array(keep if len(keep) >= 3 else pts, float).reshape(-1, 2)


def convex_decomposition(polygon: Polygon) -> list[np.ndarray]:
    """Convex pieces whose union is ``polygon`` (holes allowed).

    Constrained Delaunay triangles, then each triangle is merged into a neighbouring piece whenever the
    union of the two is still convex (Hertel-Mehlhorn style, greedy). Returns CCW vertex arrays.
    """
    polygon = shapely.normalize(polygon)
    if is_convex(np.asarray(polygon.exterior.coords)) and not polygon.interiors:
        return [_ccw_array(np.asarray(polygon.exterior.coords))]
    triangles = [Polygon(t) for t in shapely.get_parts(shapely.constrained_delaunay_triangles(polygon))]
    pieces: list[Polygon] = [t for t in triangles if t.area > 0]
    merged = True
    while merged:
        merged = False
        for i in range(len(pieces)):
            for j in range(i + 1, len(pieces)):
                a, b = pieces[i], pieces[j]
                shared = a.boundary.intersection(b.boundary)
                if shared.length <= 0:
                    continue
                union = a.union(b)
                if not isinstance(union, Polygon) or union.interiors:
                    continue
                hull = union.convex_hull
                if hull.area - union.area <= 1e-12 * max(hull.area, 1e-300):
                    pieces[i] = shapely.simplify(union, 0.0)
                    del pieces[j]
                    merged = True
                    break
            if merged:
                break
    return [_ccw_array(np.asarray(p.exterior.coords)) for p in pieces]


def regular_polygon(radius: float, sides: int, circumscribed: bool = True) -> np.ndarray:
    """A regular polygon centred at the origin; ``circumscribed`` means it contains the disc."""
    r = radius / math.cos(math.pi / sides) if circumscribed else radius
    ang = (np.arange(sides) + 0.5) * (2 * math.pi / sides)
    return np.column_stack([r * np.cos(ang), r * np.sin(ang)])


def rotate(points: np.ndarray, theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.asarray(points, float) @ np.array([[c, s], [-s, c]])


def minkowski_sum(
    a: Polygon, b_pieces: list[np.ndarray], b_rings: list[np.ndarray] | None = None
) -> BaseGeometry:
    """``a (+) B`` for a polygon ``a`` and a set ``B`` given as convex pieces: union of convex sums.
    ``b_rings``, the pieces' :func:`convex_ring` rings, spares remaking them for many sums with one ``B``."""
    rings = [convex_ring(pb) for pb in b_pieces] if b_rings is None else b_rings
    sums = [Polygon(_merge_rings(convex_ring(pa), rb)) for pa in convex_decomposition(a) for rb in rings]
    return shapely.union_all(sums)


# --------------------------------------------------------------------------------------------------
# the configuration space of a scene


@dataclass(frozen=True, slots=True)
class Footprint:
    """The robot's shape around its reference point, as convex pieces at orientation theta = 0."""

    pieces: tuple[np.ndarray, ...]
    extent: tuple[float, float, float, float]
    """Bounding box of the footprint ``(xmin, ymin, xmax, ymax)`` [m]."""

    @classmethod
    def disc(cls, radius: float, config: CSpaceConfig = DEFAULT_CSPACE) -> Footprint:
        if radius <= 0:
            return cls(pieces=(), extent=(0.0, 0.0, 0.0, 0.0))
        poly = regular_polygon(radius, config.arc_segments)
        # the box test is exact for the true disc: the walls only need the disc's extent
        return cls(pieces=(poly,), extent=(-radius, -radius, radius, radius))

    @classmethod
    def polygon(
        cls,
        vertices: np.ndarray,
        theta: float = 0.0,
        margin: float = 0.0,
        config: CSpaceConfig = DEFAULT_CSPACE,
    ) -> Footprint:
        """A polygonal footprint rotated by ``theta`` and grown by ``margin`` (circumscribed arcs)."""
        poly = Polygon(rotate(np.asarray(vertices, float), theta))
        if not poly.is_valid or poly.area <= 0:
            raise ValueError("footprint polygon must be simple with positive area")
        pieces = convex_decomposition(poly)
        if margin > 0:
            disc = regular_polygon(margin, config.arc_segments)
            pieces = [minkowski_sum_convex(p, disc) for p in pieces]
        allpts = np.vstack(pieces)
        return cls(pieces=tuple(pieces), extent=(*allpts.min(axis=0), *allpts.max(axis=0)))

    def reflected(self) -> list[np.ndarray]:
        return [-p for p in self.pieces]


@dataclass(frozen=True)
class CSpace:
    """C-obstacles and the closed free space of one scene for one footprint, in the local frame."""

    origin: tuple[float, float]
    """World coordinates of the local frame's origin (centre of the bounds) [m]."""
    arena: Polygon
    """Reference points at which the robot lies inside the bounds (local frame)."""
    obstacles: tuple[Polygon, ...]
    """The scene's obstacles in the local frame."""
    c_obstacles: BaseGeometry
    """Union of all C-obstacles (local frame)."""
    free: MultiPolygon
    """Q_free = arena minus C-obstacles, as a closed region (local frame)."""
    overshoot: float
    """Largest outward error of the polygonal approximation [m] (conservative)."""

    def to_world(self, pts: np.ndarray) -> np.ndarray:
        return np.asarray(pts, float) + np.asarray(self.origin)

    def to_local(self, pts: np.ndarray) -> np.ndarray:
        return np.asarray(pts, float) - np.asarray(self.origin)


def configuration_space(
    scene: Scene,
    footprint: Footprint | None = None,
    config: CSpaceConfig = DEFAULT_CSPACE,
    radius: float | None = None,
    margin: float | None = None,
) -> CSpace:
    """The C-space of ``scene`` for a disc of ``radius + margin`` (default) or a polygon footprint."""
    xmin, ymin, xmax, ymax = scene.bounds
    origin = (0.5 * (xmin + xmax), 0.5 * (ymin + ymax))
    r = scene.robot_radius if radius is None else radius
    m = scene.margin if margin is None else margin
    overshoot = 0.0
    if footprint is None:
        footprint = Footprint.disc(r + m, config)
        overshoot = config.disc_overshoot(r + m)
    ox, oy = origin
    local_obstacles = tuple(  # a moving obstacle is not planned around: where it will be is not known
        Polygon([(x - ox, y - oy) for x, y in o.vertices]) for o in scene.obstacles if o.motion is None
    )
    fx0, fy0, fx1, fy1 = footprint.extent
    ax0, ay0 = xmin - ox - fx0, ymin - oy - fy0
    ax1, ay1 = xmax - ox - fx1, ymax - oy - fy1
    empty = MultiPolygon()
    if ax1 <= ax0 or ay1 <= ay0:
        arena = Polygon()
        return CSpace(origin, arena, local_obstacles, shapely.union_all(local_obstacles), empty, overshoot)
    arena = box(ax0, ay0, ax1, ay1)
    if footprint.pieces:
        reflected = footprint.reflected()
        rings = [convex_ring(pb) for pb in reflected]
        grown = [minkowski_sum(o, reflected, rings) for o in local_obstacles]
    else:
        grown = list(local_obstacles)
    c_obs = shapely.union_all(grown) if grown else Polygon()
    free = arena.difference(c_obs) if not c_obs.is_empty else arena
    scale = max(xmax - xmin, ymax - ymin)
    parts = [
        shapely.geometry.polygon.orient(p, 1.0)
        for p in shapely.get_parts(free)
        if isinstance(p, Polygon) and p.area > (1e-9 * scale) ** 2
    ]
    return CSpace(origin, arena, local_obstacles, c_obs, MultiPolygon(parts), overshoot)


def free_point_test(cs: CSpace):
    """A fast ``is_free(x, y)`` on world coordinates: is the point in the closed free space of ``cs``?"""
    free = cs.free
    shapely.prepare(free)
    ox, oy = cs.origin

    def is_free(x: float, y: float) -> bool:
        return bool(shapely.intersects_xy(free, x - ox, y - oy))

    return is_free


def cspace_slices(
    scene: Scene, footprint_vertices: np.ndarray, count: int, config: CSpaceConfig = DEFAULT_CSPACE
) -> list[tuple[float, CSpace]]:
    """C-space slices of (x, y, theta) for a polygon robot at ``count`` orientations in [0, 2 pi)."""
    out = []
    for k in range(count):
        theta = 2 * math.pi * k / count
        fp = Footprint.polygon(footprint_vertices, theta, scene.margin, config)
        out.append((theta, configuration_space(scene, footprint=fp, config=config)))
    return out


def footprint_at(vertices, x: float, y: float, theta: float) -> Polygon:
    """The footprint placed at (x, y) with heading ``theta`` (world frame)."""
    c, s = math.cos(theta), math.sin(theta)
    return Polygon([(x + c * px - s * py, y + s * px + c * py) for px, py in vertices])
