"""The disc robot exactly: C-obstacles bounded by offset edges and circular arcs, shortest paths made of
tangent segments and arc pieces.

A disc of radius R (robot radius + margin) touches a polygon where its centre lies at distance R from it, so
the C-obstacle of a polygon is the polygon grown by R: its edges pushed out by R and, at each convex corner,
an arc of radius R about the corner spanning the corner's exterior angle (from the outward normal of the
incoming edge to that of the outgoing edge). Overlapping obstacles are unioned first, so an arc that would
end inside a neighbour's C-obstacle is cut there by the visibility tests below.

A shortest path among such generalized polygons is a sequence of straight segments tangent to the arcs and of
arc pieces between tangent points (the tangent graph of Liu and Arimoto, "Path planning using a tangent
graph for mobile robots among polygonal and curved obstacles", IJRR 11(4), 1992; the structure is that of
shortest paths among curved obstacles, Latombe 1991 ch. 4). Its nodes are the tangent points, on the circles
of convex corners, of the free common tangents of two circles (two outer tangents of equal circles, and two
inner ones when the circles are more than 2R apart) whose tangent points lie inside both arcs' angular
ranges; its edges are those tangent segments and the arc pieces between angularly neighbouring tangent points
on one arc. The start and the goal join by their tangents to the circles (and by the straight segment between
them). An offset edge is the outer tangent of its two end corners' circles, so paths along it are included.

Exact tests, one tolerance (:mod:`planner.tolerance`): a segment is free when its distance to every
obstacle edge is at least R - eps (float64 segment distances to the edges an edge grid's march meets; an
end is a free point or within R of a corner outside every other obstacle, so a segment inside an obstacle
comes within R of its edges) and its ends lie in the arena shrunk by R; an
arc piece is free when its exact distance to every obstacle edge is at least R - eps and it stays in the
shrunk arena, decided by the parts of its circle's arc nearer than that to an edge, cut exactly where the arc
crosses each edge's capsule (:meth:`TangentGraph._covered`, once per circle; :func:`arc_segment_distance`,
the distance itself, is what the tests hold it to). Candidate pairs of circles are generated and tested in
blocks of :data:`BLOCK`, so memory stays bounded on large scenes. Before pairing, a circle whose whole arc
lies inside other obstacles' C-obstacles (:meth:`TangentGraph._buried`, exact) is dropped: in a field of
touching cylinders that is four corners in five, and the pairs fall with the square.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

TAU = 2.0 * math.pi
BLOCK = 1 << 18
"""Pairs of circles generated at once [-]."""
TEST = 1 << 15
"""Candidate tangents tested at once (the grid march's arrays grow with the batch) [-]."""
CONE_SLACK = 1e-7
"""The cross-product prefilter of a tangent's normal against a corner's normal cone admits normals up to
about this far outside it (in angle, rad), a superset of :data:`ANGLE_EPS` [-]."""
ANGLE_EPS = 1e-9
"""A tangent point this close (in angle) to the end of an arc's range is on the arc [rad]."""


@dataclass(frozen=True, slots=True)
class Arc:
    """A piece of a circle: from ``start`` turning by ``sweep`` (counter-clockwise if positive) [m, rad]."""

    centre: tuple[float, float]
    radius: float
    start: float
    sweep: float

    @property
    def length(self) -> float:
        return abs(self.sweep) * self.radius

    def points(self, step: float) -> np.ndarray:
        """Points along the arc, ends included, at most ``step`` apart along the circle."""
        n = max(1, math.ceil(self.length / step))
        a = self.start + self.sweep * np.arange(n + 1) / n
        return np.column_stack(
            [self.centre[0] + self.radius * np.cos(a), self.centre[1] + self.radius * np.sin(a)]
        )

    def to_dict(self) -> dict:
        return {
            "centre": [float(self.centre[0]), float(self.centre[1])],
            "radius": float(self.radius),
            "start_angle": float(self.start),
            "sweep": float(self.sweep),
        }


@dataclass(frozen=True, slots=True)
class ArcPath:
    """A path of straight segments and arcs, in order (local frame unless shifted)."""

    length: float
    points: tuple[tuple[float, float], ...]
    """The ends of its pieces: start, tangent points ..., goal."""
    arcs: tuple[Arc | None, ...]
    """Per piece (between points k and k+1): the arc it follows, or None for a straight segment."""

    def shifted(self, dx: float, dy: float) -> ArcPath:
        pts = tuple((x + dx, y + dy) for x, y in self.points)
        arcs = tuple(
            None if a is None else Arc((a.centre[0] + dx, a.centre[1] + dy), a.radius, a.start, a.sweep)
            for a in self.arcs
        )
        return ArcPath(self.length, pts, arcs)

    def waypoints(self, chord: float = 1e-3) -> list[tuple[float, float]]:
        """The path as a polyline for a controller: each arc replaced by a polyline *circumscribing* it
        (its vertices at R / cos(delta / 2), so every chord is tangent to the arc and the polyline keeps at
        least R from the arc's centre), its outward error at most ``chord`` [m]."""
        out = [self.points[0]]
        for k, arc in enumerate(self.arcs):
            end = self.points[k + 1]
            if arc is None or arc.length == 0.0:
                out.append(end)
                continue
            # sagitta of the circumscribed polyline: R (1 / cos(d / 2) - 1) <= chord
            delta = 2.0 * math.acos(1.0 / (1.0 + chord / arc.radius))
            n = max(1, math.ceil(abs(arc.sweep) / delta))
            d = arc.sweep / n
            r_out = arc.radius / math.cos(d / 2)
            for i in range(n):
                a = arc.start + d * (i + 0.5)
                out.append((arc.centre[0] + r_out * math.cos(a), arc.centre[1] + r_out * math.sin(a)))
            out.append(end)
        clean = [out[0]]
        for p in out[1:]:
            if math.dist(p, clean[-1]) > 1e-12:
                clean.append(p)
        return [(float(x), float(y)) for x, y in clean]


def _unit(a: np.ndarray) -> np.ndarray:
    return np.column_stack([np.cos(a), np.sin(a)])


def _offset(angle: np.ndarray, start: np.ndarray) -> np.ndarray:
    """Angle measured counter-clockwise from ``start``, in [0, 2 pi)."""
    return np.mod(angle - start, TAU)


def _on_arc(angle: np.ndarray, start: np.ndarray, sweep: np.ndarray) -> np.ndarray:
    """The offset of a tangent point on its arc, in [0, sweep] (a point just outside an end, within
    :data:`ANGLE_EPS`, is put on that end)."""
    off = _offset(angle, start)
    return np.where(off <= sweep, off, np.where(off > 0.5 * (sweep + TAU), 0.0, sweep))


def _in_range(angle: np.ndarray, start: np.ndarray, sweep: np.ndarray) -> np.ndarray:
    off = _offset(angle, start)
    return (off <= sweep + ANGLE_EPS) | (off >= TAU - ANGLE_EPS)


def point_arc_distance(
    p: np.ndarray, c: np.ndarray, r: float, start: np.ndarray, sweep: np.ndarray
) -> np.ndarray:
    """Distance from points ``p`` to arcs (centres ``c``, radius ``r``, ranges ``start`` + [0, sweep])."""
    v = p - c
    d = np.hypot(v[:, 0], v[:, 1])
    inside = _in_range(np.arctan2(v[:, 1], v[:, 0]), start, sweep)
    e0 = c + r * _unit(start)
    e1 = c + r * _unit(start + sweep)
    ends = np.minimum(np.hypot(*(p - e0).T), np.hypot(*(p - e1).T))
    return np.where(inside, np.abs(d - r), ends)


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    L2 = np.maximum((ab * ab).sum(axis=1), 1e-300)
    t = np.clip(((p - a) * ab).sum(axis=1) / L2, 0.0, 1.0)
    q = a + t[:, None] * ab
    return np.hypot(*(p - q).T)


def _point_segment_xy(px, py, ax, ay, bx, by) -> np.ndarray:
    """Distance from points (px, py) to segments a-b, element by element (arrays of one shape)."""
    ex, ey = bx - ax, by - ay
    L2 = np.maximum(ex * ex + ey * ey, 1e-300)
    t = np.clip(((px - ax) * ex + (py - ay) * ey) / L2, 0.0, 1.0)
    return np.hypot(px - ax - t * ex, py - ay - t * ey)


def arc_segment_distance(
    c: np.ndarray, r: float, start: np.ndarray, sweep: np.ndarray, a: np.ndarray, b: np.ndarray
) -> np.ndarray:
    """Exact distance between arcs and segments a-b, row by row.

    The minimum lies at an end of one of them, or where the line joining them is normal to both (on the
    radius through the foot of the centre on the segment), or is zero where the segment crosses the arc.
    """
    e0 = c + r * _unit(start)
    e1 = c + r * _unit(start + sweep)
    best = np.minimum(point_segment_distance(e0, a, b), point_segment_distance(e1, a, b))
    best = np.minimum(best, point_arc_distance(a, c, r, start, sweep))
    best = np.minimum(best, point_arc_distance(b, c, r, start, sweep))
    ab = b - a
    L2 = np.maximum((ab * ab).sum(axis=1), 1e-300)
    t = ((c - a) * ab).sum(axis=1) / L2
    foot = a + np.clip(t, 0.0, 1.0)[:, None] * ab
    fv = foot - c
    fd = np.hypot(fv[:, 0], fv[:, 1])
    on = (t >= 0) & (t <= 1) & _in_range(np.arctan2(fv[:, 1], fv[:, 0]), start, sweep)
    best = np.where(on, np.minimum(best, np.abs(fd - r)), best)
    # crossings of the circle within the arc's range
    line = a + t[:, None] * ab - c  # from the centre to the foot on the segment's line
    h2 = r * r - (line * line).sum(axis=1)
    cross = h2 >= 0
    h = np.sqrt(np.maximum(h2, 0.0) / L2)
    for sign in (-1.0, 1.0):
        tt = t + sign * h
        q = a + tt[:, None] * ab
        ok = (
            cross
            & (tt >= 0)
            & (tt <= 1)
            & _in_range(np.arctan2(q[:, 1] - c[:, 1], q[:, 0] - c[:, 0]), start, sweep)
        )
        best = np.where(ok, 0.0, best)
    return best


def _grid(polys: list[Polygon], arena, R: float, eps: float, reach: float = 0.0):
    """The boundary of the region outside ``polys`` (within the arena grown by 2R) and its edge grid, for
    the point robot's crossing test (:mod:`planner.visibility`)."""
    from planner.visibility.boundary import Boundary
    from planner.visibility.grid import EdgeGrid

    x0, y0, x1, y1 = arena
    room = shapely.box(x0 - 2 * R, y0 - 2 * R, x1 + 2 * R, y1 + 2 * R)
    free = room.difference(shapely.union_all(polys)) if polys else room
    parts = [orient(g, 1.0) for g in shapely.get_parts(free) if isinstance(g, Polygon) and not g.is_empty]
    bd = Boundary.from_free(shapely.MultiPolygon(parts), max(x1 - x0, y1 - y0) + 4 * R)
    bd = replace(bd, eps=eps)
    return bd, EdgeGrid.build(bd, reach=reach)


class _Cones:
    """The pairs of circles whose normal cones can hold a common tangent's normals, found by the cones'
    angular intervals rather than by testing every pair.

    An outer tangent has one normal w at both tangent points, so w lies in both cones; an inner one has w at
    circle i and w + pi at circle j, so w lies in cone i and in cone j turned by pi. Each cone is an interval
    of angles [start, start + sweep], widened by :data:`CONE_SLACK` at both ends (the tests that follow admit
    :data:`ANGLE_EPS`). Two such intervals overlap exactly when one's start lies in the other: for the rows
    of a block, the starts in a row's interval are one range of the sorted starts, and the intervals holding
    a row's start are found class by class of widths (each class's widths within a factor of two, so a
    class's range holds at most about twice the intervals that do hold it). A convex chain's corners have
    narrow cones: a 5000-vertex near-circle keeps a few pairs per corner, not 5000. A block whose filtered
    pairs would be more than half of it is kept whole (the filter would cost more than it saves). The pairs
    kept are in the block's order, so the candidates are those of every pair, in the same order."""

    CLASSES = 40
    """Classes of cone widths: class k holds widths in (pi / 2^(k+1), pi / 2^k], the last all narrower."""

    def __init__(self, starts: np.ndarray, sweeps: np.ndarray) -> None:
        self.n = len(starts)
        self.lo = np.mod(starts - CONE_SLACK, TAU)
        self.width = sweeps + 2.0 * CONE_SLACK
        k = np.floor(np.log2(math.pi / np.maximum(self.width, 1e-300)))
        self.klass = np.clip(k, 0, self.CLASSES - 1).astype(int)
        self.shifted = []
        for shift in (0.0, math.pi):  # outer tangents: cone j itself; inner: cone j turned by pi
            lo = np.mod(starts + shift - CONE_SLACK, TAU)
            order = np.argsort(lo, kind="stable")
            every = (np.r_[lo[order], lo[order] + TAU], np.r_[order, order])
            by_class = []
            for c in np.unique(self.klass):
                ids = order[self.klass[order] == c]
                by_class.append(
                    (float(self.width[ids].max()), np.r_[lo[ids], lo[ids] + TAU], np.r_[ids, ids])
                )
            self.shifted.append((lo, every, by_class))

    @staticmethod
    def _ranges(rows: np.ndarray, first: np.ndarray, last: np.ndarray, ids: np.ndarray):
        """(row, id) for each row and each ``ids[first:last]``."""
        count = np.maximum(last - first, 0)
        r = np.repeat(rows, count)
        at = np.arange(len(r)) - np.repeat(np.cumsum(count) - count, count) + np.repeat(first, count)
        return r, ids[at]

    def pairs(self, i: np.ndarray, j: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The pairs of the block (i, j), rows ascending and j > i, whose cones overlap (either kind)."""
        if not len(i):
            return i, j
        rows = np.unique(i)
        a, w = self.lo[rows], self.width[rows]
        found_i, found_j = [], []
        total = 0
        for lo, (sorted_lo, sorted_ids), by_class in self.shifted:
            # cone j's start inside row i's interval
            first = np.searchsorted(sorted_lo, a, "left")
            last = np.searchsorted(sorted_lo, a + w, "right")
            total += int(np.maximum(last - first, 0).sum())
            found_i.append((rows, first, last, sorted_ids, None))
            # row i's start inside cone j: cone j starts within its class's widest width before it
            for widest, class_lo, class_ids in by_class:
                first = np.searchsorted(class_lo, a + TAU - widest, "left")
                last = np.searchsorted(class_lo, a + TAU, "right")
                total += int(np.maximum(last - first, 0).sum())
                found_i.append((rows, first, last, class_ids, lo))
            if 2 * total > len(i):
                return i, j
        for rows_, first, last, ids, lo in found_i:
            r, c = self._ranges(rows_, first, last, ids)
            if lo is not None:  # the range is a superset: keep the cones that do hold the row's start
                hold = np.mod(self.lo[r] - lo[c], TAU) <= self.width[c]
                r, c = r[hold], c[hold]
            found_j.append(r * self.n + c)
        key = np.unique(np.concatenate(found_j))
        key = key[key % self.n > key // self.n]  # j > i
        return key // self.n, key % self.n


@dataclass
class TangentGraph:
    """The tangent graph of a scene for a disc of radius ``R`` (local frame)."""

    R: float
    eps: float
    arena: tuple[float, float, float, float]
    """Where the disc's centre may be: the bounds shrunk by R (local frame)."""
    centres: np.ndarray
    """Convex corners, one circle each [m]."""
    starts: np.ndarray
    sweeps: np.ndarray
    """Each circle's arc: from angle ``starts`` counter-clockwise by ``sweeps`` [rad]."""
    obstacles: list[Polygon]
    node_circle: list[int] = field(default_factory=list)
    node_angle: list[float] = field(default_factory=list)
    _indptr: Any = field(default=None, repr=False)
    _nbr: Any = field(default=None, repr=False)
    _len: Any = field(default=None, repr=False)
    _kind: Any = field(default=None, repr=False)
    _lists: Any = field(default=None, repr=False)
    """The graph, compressed: node u's edges are rows ``_indptr[u]:_indptr[u + 1]`` (neighbour, length,
    kind: 0 a tangent segment, 1 an arc piece)."""
    on_circle: dict[int, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    """Per circle: its nodes' angle offsets from the arc's start (sorted) and node ids."""
    tangents: int = 0
    """Free tangent segments between circles [-]."""
    buried: int = 0
    """Circles dropped before pairing: their whole arc lies inside other obstacles' C-obstacles [-]."""
    candidates: int = 0
    """Candidate tangents tested for freedom [-]."""
    pairs: int = 0
    """Pairs of circles whose tangents were constructed, after the cones' filter (:class:`_Cones`) [-]."""
    _tree: Any = field(default=None, repr=False)
    _bd: Any = field(default=None, repr=False)
    _grid: Any = field(default=None, repr=False)
    _edges: Any = field(default=None, repr=False)
    _edge_tree: Any = field(default=None, repr=False)
    _corner_edges: Any = field(default=None, repr=False)
    _alone: Any = field(default=None, repr=False)
    """Per circle: its corner is alone, no edge within R of its arc (:meth:`_corners_alone`)."""
    _near_parts: dict = field(default_factory=dict, repr=False)
    """Per circle (after the buried are dropped): the open intervals of its arc nearer than R - eps to an
    edge (:meth:`_covered`), found when an arc piece on it is first tested."""

    # ---- construction

    @classmethod
    def build(
        cls, obstacles: list[Polygon], arena: tuple[float, float, float, float], R: float, eps: float
    ) -> TangentGraph:
        union = shapely.union_all(obstacles) if obstacles else Polygon()
        centres, starts, sweeps = [], [], []
        for poly in shapely.get_parts(union):
            if not isinstance(poly, Polygon) or poly.is_empty:
                continue
            poly = orient(poly, 1.0)  # exterior counter-clockwise, holes clockwise: the obstacle on the left
            for ring in (poly.exterior, *poly.interiors):
                pts = np.asarray(ring.coords)[:-1]
                if len(pts) < 3:
                    continue
                d_in = pts - np.roll(pts, 1, axis=0)
                d_out = np.roll(pts, -1, axis=0) - pts
                n_in = np.hypot(*d_in.T)
                n_out = np.hypot(*d_out.T)
                keep = (n_in > eps) & (n_out > eps)
                cross = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
                dot = (d_in * d_out).sum(axis=1)
                turn = np.arctan2(cross, dot)
                convex = keep & (cross > 1e-9 * np.maximum(n_in * n_out, 1e-300))
                theta_in = np.arctan2(-d_in[:, 0], d_in[:, 1])  # outward (right) normal of the incoming edge
                centres.append(pts[convex])
                starts.append(theta_in[convex])
                sweeps.append(turn[convex])
        g = cls(
            R=R,
            eps=eps,
            arena=arena,
            centres=np.vstack(centres) if centres else np.zeros((0, 2)),
            starts=np.concatenate(starts) if starts else np.zeros(0),
            sweeps=np.concatenate(sweeps) if sweeps else np.zeros(0),
            obstacles=list(shapely.get_parts(union)) if not union.is_empty else [],
        )
        g._tree = shapely.STRtree(g.obstacles)
        # one grid over the obstacle edges, each listed in every cell within R of it: a segment's march meets
        # every edge that could come within R of it
        g._bd, g._grid = _grid(g.obstacles, arena, R, eps, reach=R)
        edges = [np.asarray(ls.coords) for p in g.obstacles for ls in (p.exterior, *p.interiors)]
        segs = [np.stack([e[:-1], e[1:]], axis=1) for e in edges]
        g._edges = np.vstack(segs) if segs else np.zeros((0, 2, 2))
        g._edge_tree = shapely.STRtree(shapely.linestrings(g._edges)) if len(g._edges) else None
        g._alone = g._corners_alone()
        keep = g._alone | ~g._buried()
        if not keep.all():  # a buried circle is no tangent's end: every pair with it would be tested in vain
            g.centres, g.starts, g.sweeps = g.centres[keep], g.starts[keep], g.sweeps[keep]
            g._alone = g._alone[keep]
        g.buried = int((~keep).sum())
        g._corner_edges = g._edges_at_corners()
        g._connect_circles()
        return g

    def _arc_discs(self, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per circle of ``ids``: a disc holding its whole arc (centre, radius). An arc of sweep s < pi lies
        within R sin(s / 2) of its chord's midpoint (the farthest points are its ends), so an edge nearer
        than rho to the arc is nearer than rho + R sin(s / 2) to that midpoint: a query box the size of the
        arc, not of the circle."""
        half = 0.5 * self.sweeps[ids]
        mid = self.centres[ids] + (self.R * np.cos(half))[:, None] * _unit(self.starts[ids] + half)
        return mid, self.R * np.sin(half) + self.eps

    def _behind(self, ci: np.ndarray, ei: np.ndarray) -> np.ndarray:
        """Per (circle, edge) pair: the edge lies behind both tangent lines of the circle's arc ends (each
        end of it within ``tau`` ahead of the lines through the corner normal to a and to b, the cone's unit
        vectors). Then every arc point x = c + R u (u in the cone) has (p - c) . u <= tau / cos(s / 2) for
        every point p of the edge, so |x - p|^2 >= R^2 - 2 R tau / cos(s / 2) = R^2 - R eps / 2 with
        tau = eps cos(s / 2) / 4: farther than R - eps, exactly, so the edge covers no part of the arc. A
        convex obstacle's own edges are all behind each of its corners."""
        c, start, sweep = self.centres[ci], self.starts[ci], self.sweeps[ci]
        tau = 0.25 * self.eps * np.cos(0.5 * sweep)
        out = np.ones(len(ci), bool)
        for cone in (_unit(start), _unit(start + sweep)):
            for end in (0, 1):
                d = self._edges[ei, end] - c
                out &= d[:, 0] * cone[:, 0] + d[:, 1] * cone[:, 1] <= tau
        return out

    def _near_edges(self, todo: np.ndarray, rho: float) -> tuple[np.ndarray, np.ndarray]:
        """(circle, edge) pairs, circles ``todo``, where the edge may come nearer than ``rho`` to the arc:
        every such pair, and few more (the arc's disc, :meth:`_arc_discs`; the edges behind the arc dropped,
        :meth:`_behind`). Output-sensitive: a corner of a 5000-vertex near-circle meets a handful of edges,
        not the hundreds within R of it."""
        mid, reach = self._arc_discs(todo)
        ci, ei = self._edge_tree.query(shapely.points(mid), predicate="dwithin", distance=reach + rho)
        ci = todo[ci]
        keep = ~self._behind(ci, ei)
        return ci[keep], ei[keep]

    def _corners_alone(self) -> np.ndarray:
        """Per circle: no edge can come within R of its arc (every edge near it lies behind it,
        :meth:`_near_edges`), so every point of the arc keeps R from every obstacle, decided without a test
        of its pieces."""
        n = len(self.centres)
        if not n or self._edge_tree is None:
            return np.ones(n, bool)
        ci, _ = self._near_edges(np.arange(n), self.R)
        return np.bincount(ci, minlength=n) == 0

    def _buried(self) -> np.ndarray:
        """Per circle: every point of its arc lies within R - 2 eps of some obstacle edge (so nearer than the
        R - eps a free segment keeps): no free tangent touches it, no arc piece of it is free."""
        n = len(self.centres)
        circle, lo, hi = self._covered(self.R - 2 * self.eps)
        out = np.zeros(n, bool)
        # one interval from 0 to the sweep: merged intervals are apart or touch, and touching ones leave the
        # point between them uncovered
        whole = (lo <= 0.0) & (hi >= self.sweeps[circle])
        out[circle[whole]] = True
        return out

    def _covered(self, rho: float, only: np.ndarray | None = None):
        """The parts of each circle's arc that lie nearer than ``rho`` to some obstacle edge: open intervals
        of offsets from the arc's start, merged where they overlap, as arrays (circle, lo, hi) sorted by
        circle then lo. ``only``: the circles to do (default all).

        Exact, by pieces: for each edge that may come nearer than ``rho`` (:meth:`_near_edges`), the arc is
        cut where it crosses the boundary of the edge's capsule of radius ``rho`` (the two offset lines and
        the two end circles, taken whole: a spare cut is harmless); each piece lies wholly inside or outside
        the capsule, as its midpoint does."""
        none = (np.zeros(0, int), np.zeros(0), np.zeros(0))
        n = len(self.centres)
        if not n or self._edge_tree is None:
            return none
        R = self.R
        todo = np.arange(n) if only is None else np.asarray(only, int)
        if not len(todo):
            return none
        ci, ei = self._near_edges(todo, rho)
        if not len(ci):
            return none
        c, a, b = self.centres[ci], self._edges[ei, 0], self._edges[ei, 1]
        start, sweep = self.starts[ci], self.sweeps[ci]
        ab = b - a
        L = np.hypot(ab[:, 0], ab[:, 1])
        t = ab / np.where(L > 0, L, 1.0)[:, None]
        nrm = np.column_stack([-t[:, 1], t[:, 0]])
        cuts = []
        with np.errstate(invalid="ignore", divide="ignore"):
            for sgn in (1.0, -1.0):  # the offset lines: (c + R u - a) . n = sgn rho
                k = (sgn * rho - ((c - a) * nrm).sum(axis=1)) / R
                base = np.arctan2(nrm[:, 1], nrm[:, 0])
                ok = (np.abs(k) <= 1.0) & (L > 0)
                cuts += [np.where(ok, base + s * np.arccos(np.clip(k, -1, 1)), np.nan) for s in (1, -1)]
            for end in (a, b):  # the end circles: |c + R u - end| = rho
                d = end - c
                D = np.hypot(d[:, 0], d[:, 1])
                k = (R * R + D * D - rho * rho) / (2 * R * D)
                base = np.arctan2(d[:, 1], d[:, 0])
                ok = (np.abs(k) <= 1.0) & (D > 0)
                cuts += [np.where(ok, base + s * np.arccos(np.clip(k, -1, 1)), np.nan) for s in (1, -1)]
        off = np.column_stack([_offset(x, start) for x in cuts])
        off = np.where(
            np.isnan(off) | (off >= sweep[:, None]), sweep[:, None], off
        )  # outside the arc: its end
        off = np.sort(np.column_stack([np.zeros(len(ci)), off, sweep]), axis=1)
        lo, hi = off[:, :-1], off[:, 1:]
        mid = start[:, None] + 0.5 * (lo + hi)
        x = c[:, 0, None] + R * np.cos(mid)
        y = c[:, 1, None] + R * np.sin(mid)
        ex, ey = (np.broadcast_to(v[:, None], x.shape) for v in (a[:, 0], a[:, 1]))
        fx, fy = (np.broadcast_to(v[:, None], x.shape) for v in (b[:, 0], b[:, 1]))
        inside = (_point_segment_xy(x, y, ex, ey, fx, fy) < rho) & (hi > lo)
        row, col = np.nonzero(inside)
        if not len(row):
            return none
        circle, plo, phi = ci[row], lo[row, col], hi[row, col]
        order = np.lexsort((plo, circle))
        circle, plo, phi = circle[order], plo[order], phi[order]
        # the pieces of one circle in order of their starts: one that starts before the farthest end so far
        # (a running maximum within each circle's run, by doubling: exact) overlaps the interval being merged
        reach = phi.copy()
        shift = 1
        while shift < len(reach):
            same = circle[shift:] == circle[:-shift]
            if not same.any():
                break
            reach[shift:] = np.where(same, np.maximum(reach[shift:], reach[:-shift]), reach[shift:])
            shift *= 2
        first = np.r_[True, circle[1:] != circle[:-1]]
        opens = first | (plo >= np.r_[0.0, reach[:-1]])  # apart from, or touching, what came before
        group = np.cumsum(opens) - 1
        ends = np.zeros(int(group[-1]) + 1)
        np.maximum.at(ends, group, phi)
        return circle[opens], plo[opens], ends

    def _edges_at_corners(self) -> np.ndarray:
        """Per circle: the ids (in the grid's boundary) of the two edges that meet at its corner, -1 where
        the corner is not one ring vertex of the boundary (a pinch)."""
        bd = self._bd
        starts: dict[tuple[float, float], list[int]] = {}
        ends: dict[tuple[float, float], list[int]] = {}
        for k, (a, b) in enumerate(zip(map(tuple, bd.A), map(tuple, bd.B), strict=True)):
            starts.setdefault(a, []).append(k)
            ends.setdefault(b, []).append(k)
        out = np.full((len(self.centres) + 1, 2), -1)  # the extra row: no circle (index -1)
        for i, c in enumerate(map(tuple, self.centres)):
            s, e = starts.get(c, []), ends.get(c, [])
            if len(s) == 1 and len(e) == 1:
                out[i] = (s[0], e[0])
        return out

    def _free_segments(
        self, p: np.ndarray, q: np.ndarray, kp: np.ndarray | None = None, kq: np.ndarray | None = None
    ) -> np.ndarray:
        """Which segments p-q keep the disc clear of every obstacle and inside the arena; ``kp``, ``kq``: the
        circle each end is the tangent point of (-1 or None: a free point)."""
        x0, y0, x1, y1 = self.arena
        e = self.eps
        inside = np.ones(len(p), bool)
        for pts in (p, q):
            inside &= (
                (pts[:, 0] >= x0 - e) & (pts[:, 0] <= x1 + e) & (pts[:, 1] >= y0 - e) & (pts[:, 1] <= y1 + e)
            )
        free = inside.copy()
        idx = np.flatnonzero(inside)
        if len(idx) and self.obstacles:
            none = np.full(len(p), -1)
            kp, kq = (none if k is None else np.asarray(k) for k in (kp, kq))
            free[idx[~self._clear(p[idx], q[idx], kp[idx], kq[idx])]] = False
        return free

    def _clear(self, p: np.ndarray, q: np.ndarray, kp: np.ndarray, kq: np.ndarray) -> np.ndarray:
        """Which segments keep R - eps from every obstacle edge, by one march of the edge grid. The two edges
        of the corner a tangent touches lie behind its tangent line (its normal is in the corner's normal
        cone), at R or more: they need no test."""
        skip = np.concatenate([self._corner_edges[kp], self._corner_edges[kq]], axis=1)  # row -1: none
        return ~self._grid.near(self._bd, p, q, self.R - self.eps, skip)

    def _free_arcs(self, k: np.ndarray, a0: np.ndarray, sweep: np.ndarray) -> np.ndarray:
        """Which arc pieces on circles ``k`` (from angle ``a0`` by ``sweep`` >= 0) keep the disc clear."""
        free = np.ones(len(k), bool)
        if not len(k):
            return free
        c = self.centres[k]
        R, e = self.R, self.eps
        x0, y0, x1, y1 = self.arena
        # the arena: the arc's extreme points (its ends and any axis direction it passes)
        for ang in (a0, a0 + sweep):
            q = c + R * _unit(ang)
            free &= (q[:, 0] >= x0 - e) & (q[:, 0] <= x1 + e) & (q[:, 1] >= y0 - e) & (q[:, 1] <= y1 + e)
        for axis, lim in (
            (0.0, (x1, 0)),
            (math.pi / 2, (y1, 1)),
            (math.pi, (x0, 0)),
            (-math.pi / 2, (y0, 1)),
        ):
            passes = _offset(np.full(len(k), axis), a0) <= sweep
            q = c + R * _unit(np.full(len(k), axis))
            bound, dim = lim
            out = q[:, dim] > bound + e if axis in (0.0, math.pi / 2) else q[:, dim] < bound - e
            free &= ~(passes & out)
        if self._edge_tree is None:
            return free
        crowded = np.flatnonzero(~self._alone[k])  # a lone corner's arc keeps R from everything
        if not len(crowded):
            return free
        # a piece is free when it meets no open interval of its arc nearer than R - e to an edge
        circles = np.unique(k[crowded])
        cached = self._near_parts
        todo = circles[[int(q) not in cached for q in circles]]
        if len(todo):
            cc, lo, hi = self._covered(R - e, todo)
            bounds = np.searchsorted(cc, todo, "left"), np.searchsorted(cc, todo, "right")
            for q, i0, i1 in zip(todo.tolist(), *bounds, strict=True):
                cached[q] = (lo[i0:i1], hi[i0:i1])
        for j in crowded.tolist():
            lo, hi = cached[int(k[j])]
            if len(lo):
                o0 = float(_offset(np.asarray(a0[j]), np.asarray(self.starts[k[j]])))
                o1 = o0 + float(sweep[j])
                i = int(np.searchsorted(hi, o0, "right"))  # the first interval ending after the piece starts
                if i < len(lo) and lo[i] < o1:
                    free[j] = False
        return free

    def _pairs(self):
        """Every pair of circles (i < j), about :data:`BLOCK` pairs at a time."""
        n = len(self.centres)
        i0 = 0
        while i0 < n - 1:
            i1 = i0 + 1
            count = n - 1 - i0
            while i1 < n - 1 and count + (n - 1 - i1) <= BLOCK:
                count += n - 1 - i1
                i1 += 1
            rows = np.arange(i0, i1)
            lengths = n - 1 - rows
            i = np.repeat(rows, lengths)
            j = np.arange(len(i)) - np.repeat(np.cumsum(lengths) - lengths, lengths) + i + 1
            yield i, j
            i0 = i1

    def _candidates(self):
        """The candidate tangents, a block at a time: circles ``ki``, ``kj`` and the normals ``wi``, ``wj`` at
        their tangent points, for every pair of circles whose common tangent touches both arcs."""
        R = self.R
        # a tangent's normal must lie in both corners' normal cones (from unit vector a to unit vector b,
        # less than pi): first a cheap, slightly loose test by cross products, written with the pair's
        # direction u (no angles; most pairs fail it), then the exact one (:func:`_in_range`) on the rest
        a_cone, b_cone = _unit(self.starts), _unit(self.starts + self.sweeps)
        ax, ay, bx, by = (np.ascontiguousarray(c) for c in (*a_cone.T, *b_cone.T))
        slack = -CONE_SLACK
        cones = _Cones(self.starts, self.sweeps)

        for i, j in self._pairs():
            i, j = cones.pairs(i, j)
            self.pairs += len(i)
            v = self.centres[j] - self.centres[i]
            d = np.hypot(v[:, 0], v[:, 1])
            ok = d > self.eps
            i, j, v, d = i[ok], j[ok], v[ok], d[ok]
            ux, uy = v[:, 0] / d, v[:, 1] / d
            # per end: a.u, a x u, b.u, u x b
            ends_uv = []
            for k in (i, j):
                kax, kay, kbx, kby = ax[k], ay[k], bx[k], by[k]
                ends_uv.append(
                    (kax * ux + kay * uy, kax * uy - kay * ux, kbx * ux + kby * uy, ux * kby - uy * kbx)
                )
            (au_i, axu_i, bu_i, uxb_i), (au_j, axu_j, bu_j, uxb_j) = ends_uv
            kinds = []
            for sign in (1.0, -1.0):  # outer tangents: the same normal at both ends, sign * perp(u)
                m = np.flatnonzero(
                    (sign * au_i >= slack)
                    & (-sign * bu_i >= slack)
                    & (sign * au_j >= slack)
                    & (-sign * bu_j >= slack)
                )
                w = np.arctan2(v[m, 1], v[m, 0]) + sign * math.pi / 2
                kinds.append((i[m], j[m], w, w))
            far = np.flatnonzero(d > 2 * R + self.eps)
            if len(far):
                cos_a = np.clip(2 * R / d[far], -1.0, 1.0)
                sin_a = np.sqrt(1.0 - cos_a * cos_a)
                fa_i, fx_i, fb_i, fu_i = au_i[far], axu_i[far], bu_i[far], uxb_i[far]
                fa_j, fx_j, fb_j, fu_j = au_j[far], axu_j[far], bu_j[far], uxb_j[far]
                for sign in (1.0, -1.0):  # inner tangents: n = u turned by sign * alpha at i, -n at j
                    ss = sign * sin_a
                    m = np.flatnonzero(
                        (ss * fa_i + cos_a * fx_i >= slack)
                        & (cos_a * fu_i - ss * fb_i >= slack)
                        & (-(ss * fa_j + cos_a * fx_j) >= slack)
                        & (-(cos_a * fu_j - ss * fb_j) >= slack)
                    )
                    w = np.arctan2(v[far[m], 1], v[far[m], 0]) + sign * np.arccos(cos_a[m])
                    kinds.append((i[far[m]], j[far[m]], w, w + math.pi))
            for ki, kj, wi, wj in kinds:
                ok = _in_range(wi, self.starts[ki], self.sweeps[ki])
                ki, kj, wi, wj = ki[ok], kj[ok], wi[ok], wj[ok]
                ok = _in_range(wj, self.starts[kj], self.sweeps[kj])
                if ok.any():
                    yield ki[ok], kj[ok], wi[ok], wj[ok]

    def _connect_circles(self) -> None:
        R = self.R
        ends: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
        pending: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []

        def flush() -> None:
            ki, kj, wi, wj = (np.concatenate([c[m] for c in pending]) for m in range(4))
            pending.clear()
            p = self.centres[ki] + R * _unit(wi)
            q = self.centres[kj] + R * _unit(wj)
            self.candidates += len(ki)
            free = np.concatenate(
                [
                    self._free_segments(p[s : s + TEST], q[s : s + TEST], ki[s : s + TEST], kj[s : s + TEST])
                    for s in range(0, len(p), TEST)
                ]
            )
            ends.append((ki[free], kj[free], wi[free], wj[free], np.hypot(*(q[free] - p[free]).T)))

        waiting = 0
        for block in self._candidates():
            pending.append(block)
            waiting += len(block[0])
            if waiting >= TEST:
                flush()
                waiting = 0
        if pending:
            flush()
        ki = np.concatenate([e[0] for e in ends]) if ends else np.zeros(0, int)
        kj = np.concatenate([e[1] for e in ends]) if ends else np.zeros(0, int)
        wi = np.concatenate([e[2] for e in ends]) if ends else np.zeros(0)
        wj = np.concatenate([e[3] for e in ends]) if ends else np.zeros(0)
        tl = np.concatenate([e[4] for e in ends]) if ends else np.zeros(0)
        t = len(ki)
        self.tangents = t
        # tangent t joins nodes 2t (on circle ki) and 2t + 1 (on circle kj)
        circles = np.empty(2 * t, int)
        circles[0::2], circles[1::2] = ki, kj
        angles = np.empty(2 * t)
        angles[0::2], angles[1::2] = wi, wj
        self.node_circle, self.node_angle = circles.tolist(), angles.tolist()
        eu = [np.arange(0, 2 * t, 2), np.arange(1, 2 * t, 2)]
        ev = [np.arange(1, 2 * t, 2), np.arange(0, 2 * t, 2)]
        el = [tl, tl]
        ek = [np.zeros(t, np.int8), np.zeros(t, np.int8)]
        # arc pieces between neighbouring tangent points on each circle
        off = _on_arc(angles, self.starts[circles], self.sweeps[circles]) if t else np.zeros(0)
        order = np.lexsort((off, circles))
        c_sorted, o_sorted = circles[order], off[order]
        bounds = np.flatnonzero(np.diff(c_sorted)) + 1
        for lo, hi in zip(np.r_[0, bounds], np.r_[bounds, len(order)], strict=True):
            if hi > lo:
                self.on_circle[int(c_sorted[lo])] = (o_sorted[lo:hi], order[lo:hi])
        same = np.flatnonzero(c_sorted[1:] == c_sorted[:-1]) if len(order) > 1 else np.zeros(0, int)
        if len(same):
            k = c_sorted[same]
            a0 = self.starts[k] + o_sorted[same]
            sweep = o_sorted[same + 1] - o_sorted[same]
            free = self._free_arcs(k, a0, sweep)
            a, b, L = order[same][free], order[same + 1][free], self.R * sweep[free]
            eu += [a, b]
            ev += [b, a]
            el += [L, L]
            ek += [np.ones(len(a), np.int8), np.ones(len(a), np.int8)]
        u, v = np.concatenate(eu), np.concatenate(ev)
        srt = np.argsort(u, kind="stable")
        self._indptr = np.searchsorted(u[srt], np.arange(2 * t + 1))
        self._nbr = v[srt]
        self._len = np.concatenate(el)[srt]
        self._kind = np.concatenate(ek)[srt]

    # ---- queries

    def _off(self, k: int, angle: float) -> float:
        return float(_on_arc(np.array([angle]), self.starts[k : k + 1], self.sweeps[k : k + 1])[0])

    def point_free(self, p: np.ndarray) -> bool:
        x0, y0, x1, y1 = self.arena
        e = self.eps
        if not (x0 - e <= p[0] <= x1 + e and y0 - e <= p[1] <= y1 + e):
            return False
        if not self.obstacles:
            return True
        hit = self._tree.query(shapely.points(p[0], p[1]), predicate="dwithin", distance=self.R - e)
        return len(hit) == 0

    def _point_tangents(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The tangents from point ``p`` to the circles, free or not: circle, angle of the tangent point, and
        the tangent point."""
        R = self.R
        v = p - self.centres
        d = np.hypot(v[:, 0], v[:, 1])
        ok = d > R + self.eps
        k = np.flatnonzero(ok)
        base = np.arctan2(v[k, 1], v[k, 0])
        beta = np.arccos(np.clip(R / d[k], -1.0, 1.0))
        ks, ws = [], []
        for sign in (1.0, -1.0):
            w = base + sign * beta
            good = _in_range(w, self.starts[k], self.sweeps[k])
            ks.append(k[good])
            ws.append(w[good])
        # a point on a circle (d == R): the point itself is the tangent point
        at = np.flatnonzero(np.abs(d - R) <= self.eps)
        if len(at):
            w = np.arctan2(v[at, 1], v[at, 0])
            good = _in_range(w, self.starts[at], self.sweeps[at])
            ks.append(at[good])
            ws.append(w[good])
        kk, ww = np.concatenate(ks), np.concatenate(ws)
        return kk, ww, self.centres[kk] + R * _unit(ww)

    def shortest(self, s: tuple[float, float], g: tuple[float, float], lazy: bool = True) -> ArcPath | None:
        """The shortest path from ``s`` to ``g`` (local frame), or None (both ends must be free).

        A* over the tangent graph and the tangents from ``s`` and ``g``. The tangents are candidates whose
        segment is tested lazily (as the point robot's query edges, :mod:`planner.search`): in the order
        of a lower bound on the length of any path through them (|s t| + |t g|), in doubling batches, each
        batch before the search pops an entry whose f-value reaches it; a free tangent then joins the graph
        with its arcs, and the nodes already expanded relax into it. A node is therefore expanded only once
        every tangent that could lead to it more cheaply is in the graph: the same lengths as testing every
        tangent first, with most of them never tested (``lazy=False`` tests them all first: the reference the
        tests hold the lazy search to).
        """
        return _TangentQuery(self, s, g, lazy).run()

    def search_lists(self) -> tuple[list, ...]:
        """The graph as Python lists for the search (neighbours, lengths, kinds, row starts, node x, node y),
        made once."""
        if self._lists is None:
            xy = self.centres[np.asarray(self.node_circle, int)] + self.R * _unit(np.asarray(self.node_angle))
            self._lists = (
                self._nbr.tolist(),
                self._len.tolist(),
                self._kind.tolist(),
                self._indptr.tolist(),
                xy[:, 0].tolist(),
                xy[:, 1].tolist(),
            )
        return self._lists


START, GOAL = -1, -2
"""The query's two end nodes (the graph's own nodes are numbered from 0)."""


class _TangentQuery:
    """One query of a :class:`TangentGraph` (:meth:`TangentGraph.shortest`): the A* search over the graph
    and the tangents of the start and the goal, which join the graph lazily, in doubling batches, in the
    order of the lower bound |s t| + |t g| of a path through them."""

    def __init__(self, graph: TangentGraph, s, g, lazy: bool) -> None:
        self.graph = graph
        self.s, self.g = np.asarray(s, float), np.asarray(g, float)
        self.gx, self.gy = float(self.g[0]), float(self.g[1])
        self.n0 = len(graph.node_circle)
        self.extra: dict[int, list[tuple[int, float, int]]] = {}
        self.angle: dict[int, tuple[int, float]] = {}
        if graph._free_segments(self.s[None], self.g[None])[0]:
            self.link(START, GOAL, float(np.hypot(*(self.g - self.s))), 0)
        self._candidates(lazy)
        self.next_c, self.batch, self.next_id = 0, 32, self.n0
        self.by_circle: dict[int, list[int]] = {}  # the query nodes on each circle
        self.nbr, self.lens, self.kinds, self.indptr, self.node_x, self.node_y = graph.search_lists()
        self.dist = {START: 0.0}
        self.prev: dict[int, tuple[int, int]] = {}
        self.heap = [(self.h(START), 0.0, START)]
        self.done: set[int] = set()

    def _candidates(self, lazy: bool) -> None:
        """The candidate tangents of both ends, by the lower bound |s t| + |t g| of a path through them."""
        c_end, c_k, c_w, c_q, c_len = [], [], [], [], []
        for end, p in ((START, self.s), (GOAL, self.g)):
            ks, ws, qs = self.graph._point_tangents(p)
            c_end.append(np.full(len(ks), end))
            c_k.append(ks)
            c_w.append(ws)
            c_q.append(qs)
            c_len.append(np.hypot(qs[:, 0] - p[0], qs[:, 1] - p[1]))
        self.cand_end, self.cand_k, self.cand_w = (
            np.concatenate(c_end),
            np.concatenate(c_k),
            np.concatenate(c_w),
        )
        self.cand_q, self.cand_len = np.concatenate(c_q), np.concatenate(c_len)
        q = self.cand_q
        bound = np.hypot(q[:, 0] - self.s[0], q[:, 1] - self.s[1]) + np.hypot(
            q[:, 0] - self.gx, q[:, 1] - self.gy
        )
        self.order = np.argsort(bound, kind="stable")
        # a little early: rounding never makes a tangent late
        self.bound_l = (bound[self.order] - self.graph.eps).tolist()
        if not lazy:
            self.bound_l = [-math.inf] * len(self.bound_l)

    def link(self, a: int, b: int, L: float, kind: int) -> None:
        self.extra.setdefault(a, []).append((b, L, kind))
        self.extra.setdefault(b, []).append((a, L, kind))

    def circle_angle(self, node: int) -> tuple[int, float]:
        """A node's circle and the angle of its point on it."""
        if node >= self.n0:
            return self.angle[node]
        return self.graph.node_circle[node], self.graph.node_angle[node]

    def pos(self, node: int) -> np.ndarray:
        if node == START:
            return self.s
        if node == GOAL:
            return self.g
        k, w = self.circle_angle(node)
        return self.graph.centres[k] + self.graph.R * np.array([math.cos(w), math.sin(w)])

    def neighbours(self, node: int):
        if 0 <= node < self.n0:
            for e in range(self.indptr[node], self.indptr[node + 1]):
                yield self.nbr[e], self.lens[e], self.kinds[e]
        yield from self.extra.get(node, ())

    def h(self, node: int) -> float:
        if 0 <= node < self.n0:
            return math.hypot(self.node_x[node] - self.gx, self.node_y[node] - self.gy)
        x, y = self.pos(node)
        return math.hypot(float(x) - self.gx, float(y) - self.gy)

    def relax(self, u: int, v: int, L: float, kind: int) -> None:
        nd = self.dist[u] + L
        if nd < self.dist.get(v, math.inf) - 1e-15:
            self.dist[v] = nd
            self.prev[v] = (u, kind)
            heapq.heappush(self.heap, (nd + self.h(v), nd, v))

    def add_tangents(self, take: np.ndarray) -> None:
        """Test the candidates ``take``; join the free ones to the graph with their arcs."""
        graph = self.graph
        P = np.where((self.cand_end[take] == START)[:, None], self.s, self.g)
        free = graph._free_segments(P, self.cand_q[take])
        new = []  # the free tangents' nodes
        added = []  # the links they bring: (a, b, length, kind), their ends' segments first
        for c in take[free].tolist():
            node = self.next_id
            self.next_id += 1
            self.angle[node] = (int(self.cand_k[c]), float(self.cand_w[c]))
            new.append(node)
            added.append((int(self.cand_end[c]), node, float(self.cand_len[c]), 0))
        arcs_k, arcs_a0, arcs_sw, arcs_pair = [], [], [], []
        for node in new:
            k, w = self.angle[node]
            off = graph._off(k, w)
            offs, ids = graph.on_circle.get(k, (np.zeros(0), np.zeros(0, int)))
            at = int(np.searchsorted(offs, off))
            for m in (at - 1, at):
                if 0 <= m < len(ids):
                    lo, hi = sorted((off, float(offs[m])))
                    arcs_k.append(k)
                    arcs_a0.append(graph.starts[k] + lo)
                    arcs_sw.append(hi - lo)
                    arcs_pair.append((node, int(ids[m])))
            # the query nodes already on this circle (of the start or of the goal)
            for other in self.by_circle.get(k, []):
                lo, hi = sorted((graph._off(k, self.angle[other][1]), off))
                arcs_k.append(k)
                arcs_a0.append(graph.starts[k] + lo)
                arcs_sw.append(hi - lo)
                arcs_pair.append((other, node))
            self.by_circle.setdefault(k, []).append(node)
        if arcs_k:
            ok = graph._free_arcs(np.asarray(arcs_k), np.asarray(arcs_a0), np.asarray(arcs_sw))
            for (a, b), sw, f in zip(arcs_pair, arcs_sw, ok.tolist(), strict=True):
                if f:
                    added.append((a, b, graph.R * sw, 1))
        for a, b, L, kind in added:
            self.link(a, b, L, kind)
            # a node expanded already relaxes into the new one (its distance is final)
            if a in self.done:
                self.relax(a, b, L, kind)
            elif b in self.done:
                self.relax(b, a, L, kind)

    def run(self) -> ArcPath | None:
        heap, bound_l = self.heap, self.bound_l
        while heap or self.next_c < len(bound_l):
            # every tangent whose bound the next pop reaches joins the graph first
            while self.next_c < len(bound_l) and (not heap or bound_l[self.next_c] <= heap[0][0]):
                take = self.order[self.next_c : self.next_c + self.batch]
                self.next_c += len(take)
                self.batch *= 2
                self.add_tangents(take)
            if not heap:
                continue
            _, _, u = heapq.heappop(heap)
            if u in self.done:
                continue
            self.done.add(u)
            if u == GOAL:
                break
            for v, L, kind in self.neighbours(u):
                self.relax(u, v, L, kind)  # a node's first pop carries its least distance, dist[u]
        return self.path() if GOAL in self.done else None

    def path(self) -> ArcPath:
        """The path the search found, from the goal back along ``prev``."""
        graph = self.graph
        route = [GOAL]
        kinds = []
        while route[-1] != START:
            u, kind = self.prev[route[-1]]
            kinds.append(kind)
            route.append(u)
        route.reverse()
        kinds.reverse()
        points = [(float(self.pos(u)[0]), float(self.pos(u)[1])) for u in route]
        arcs: list[Arc | None] = []
        for (u, v), kind in zip(zip(route[:-1], route[1:], strict=True), kinds, strict=True):
            if kind == 0:
                arcs.append(None)
                continue
            ku, wu = self.circle_angle(u)
            _, wv = self.circle_angle(v)
            ou, ov = graph._off(ku, wu), graph._off(ku, wv)
            c = graph.centres[ku]
            arcs.append(Arc((float(c[0]), float(c[1])), graph.R, float(graph.starts[ku] + ou), ov - ou))
        return ArcPath(float(self.dist[GOAL]), tuple(points), tuple(arcs))
