"""Visibility graphs of a closed polygonal free space: naive, rotational sweep, reduced (bitangent).

Nodes are vertices of the free-space boundary. Two nodes see each other when the closed segment between
them lies in the closed free space: it may run along or touch the boundary, never cross the interior of a
C-obstacle (Lozano-Perez & Wesley 1979). All three constructions decide with the same predicates:

- *proper crossing* of the segment with a boundary edge (both strictly on opposite sides);
- at a boundary vertex on the segment, whether the segment enters the obstacle's wedge there;
- at a segment end lying inside a boundary edge, whether it leaves to the obstacle side.

Constructions (n boundary vertices, E = n boundary edges):

- ``naive``: every vertex pair against every edge, O(n^3) (the lecture's Method 1), vectorised.
- ``sweep``: Lee's rotational sweep (Lee 1978; de Berg et al. ch. 15), per vertex an angular sort and a
  sorted list of the edges the sweep ray crosses, O(n^2 log n) (Method 2).
- ``reduced``: only edges that can lie on a shortest path (Latombe 1991, ch. 4): between convex corners of
  C-obstacles, tangent at both ends (the line does not poke into the obstacle), found visible by a
  vectorised grid march that stops each segment at its first blocking edge.

Start and goal are joined per query (:meth:`VisibilityGraph.query_candidates`, tested lazily by the search);
the prepared graph is never copied or changed.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field
from typing import ClassVar, Literal

import numpy as np
from shapely.geometry import MultiPolygon

from planner.tolerance import REL_TOL

Method = Literal["naive", "sweep", "reduced"]

F32_SLACK = 2e-5
"""Side-test margin per unit of coordinate size [-]: covers float32 rounding of ``dx*Ay - dy*Ax - c`` (inputs
rounded to 2^-24 relative, a few operations) with a factor of about 10 to spare."""
METHODS: tuple[Method, ...] = ("reduced", "sweep", "naive")


def _cross(ax, ay, bx, by):
    return ax * by - ay * bx


# --------------------------------------------------------------------------------------------------
# the boundary of the free space


@dataclass(frozen=True)
class Boundary:
    """The free space's boundary rings as flat arrays, oriented with free space on the left.

    Every ring vertex *occurrence* k starts the edge ``A[k] -> B[k]``; ``C[k]`` is its previous vertex.
    A point where rings touch (a pinch) has several occurrences sharing one node.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    node_of: np.ndarray
    """Node index of each occurrence."""
    nodes: np.ndarray
    """Distinct boundary points (local frame) [m]."""
    convex: np.ndarray
    """Per occurrence: the obstacle corner there is strictly convex (free-space reflex)."""
    eps: float
    """Length tolerance [m]."""

    @classmethod
    def from_free(cls, free: MultiPolygon, scale: float) -> Boundary:
        rings = []
        for poly in free.geoms:
            rings.append(np.asarray(poly.exterior.coords)[:-1])
            rings.extend(np.asarray(r.coords)[:-1] for r in poly.interiors)
        rings = [r for r in rings if len(r) >= 3]
        if not rings:
            empty = np.zeros((0, 2))
            return cls(empty, empty, empty, np.zeros(0, int), empty, np.zeros(0, bool), REL_TOL * scale)
        A = np.vstack(rings)
        B = np.vstack([np.roll(r, -1, axis=0) for r in rings])
        C = np.vstack([np.roll(r, 1, axis=0) for r in rings])
        nodes, node_of = np.unique(A, axis=0, return_inverse=True)
        e1 = C - A
        e2 = B - A
        n1 = np.linalg.norm(e1, axis=1)
        n2 = np.linalg.norm(e2, axis=1)
        sin12 = _cross(e1[:, 0], e1[:, 1], e2[:, 0], e2[:, 1]) / (n1 * n2)
        return cls(A, B, C, node_of.ravel(), nodes, sin12 > REL_TOL, REL_TOL * scale)

    @property
    def size(self) -> int:
        return len(self.A)

    @functools.cached_property
    def extent(self) -> float:
        """Largest absolute coordinate of the boundary [m] (bounds float32 rounding)."""
        return float(np.max(np.abs(self.A), initial=0.0))

    @functools.cached_property
    def packed(self) -> tuple[np.ndarray, np.ndarray]:
        """Edge rows ``[Ax, Ay, Bx, By, Cx, Cy]``, and the side test's float32 ``[Ax, Ay, Bx, By]``."""
        return np.column_stack([self.A, self.B, self.C]), np.column_stack([self.A, self.B]).astype(np.float32)


def _in_obstacle_wedge(W, Cp, Bn, dx, dy, sin_eps):
    """Whether direction (dx, dy) at corner W (previous C, next B) points strictly into the obstacle.

    Free space lies counter-clockwise from (B - W) to (C - W); the obstacle counter-clockwise from
    (C - W) to (B - W).
    """
    e1x, e1y = Cp[..., 0] - W[..., 0], Cp[..., 1] - W[..., 1]
    e2x, e2y = Bn[..., 0] - W[..., 0], Bn[..., 1] - W[..., 1]
    n1 = np.hypot(e1x, e1y)
    n2 = np.hypot(e2x, e2y)
    nd = np.hypot(dx, dy)
    nd = np.where(nd > 0, nd, 1.0)
    s1 = _cross(e1x, e1y, dx, dy) / (n1 * nd)
    s2 = _cross(dx, dy, e2x, e2y) / (nd * n2)
    convex = _cross(e1x, e1y, e2x, e2y) >= 0
    inside_convex = (s1 > sin_eps) & (s2 > sin_eps)
    inside_reflex = ~((-s2 >= -sin_eps) & (-s1 >= -sin_eps))
    return np.where(convex, inside_convex, inside_reflex)


def segments_blocked(P, Q, A, B, C, eps):
    """Element-wise: is segment P->Q blocked by boundary edge A->B (with previous vertex C of A)?

    Blocked means the segment enters the interior of the obstacle at this edge: a proper crossing, or
    at vertex A (if A lies on the segment) a direction strictly inside the obstacle wedge, or an end of
    the segment lying inside the edge and leaving to the obstacle side (free space is on the left).
    """
    S = _pack_segments(P, Q, eps, float(max(np.max(np.abs(A), initial=0.0), np.max(np.abs(B), initial=0.0))))
    Ed = (np.column_stack([A, B, C]), np.column_stack([A, B]).astype(np.float32))
    k = np.arange(len(P))
    return _blocked_pairs(S, Ed, k, k, eps)


def _pack_segments(
    P: np.ndarray, Q: np.ndarray, eps: float, extent: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``[Px, Py, Qx, Qy, dx, dy, eps*|d|]`` and the side test's ``[dx, dy, dx*Py - dy*Px, eps*|d|]``."""
    d = Q - P
    ln = np.hypot(d[:, 0], d[:, 1])
    c = d[:, 0] * P[:, 1] - d[:, 1] * P[:, 0]
    # the side test runs in float32 with a margin that covers float32 rounding (see _blocked_pairs)
    # rounding grows with the largest coordinate of the segments and of the edges (``extent``)
    scale = max(float(np.max(np.abs(P), initial=0.0)), float(np.max(np.abs(Q), initial=0.0)), extent, 1e-300)
    margin = eps * ln + F32_SLACK * scale * ln
    return np.column_stack([P, Q, d, eps * ln]), np.column_stack([d, c, margin]).astype(np.float32)


def _blocked_pairs(
    S: tuple[np.ndarray, np.ndarray],
    Ed: tuple[np.ndarray, np.ndarray],
    seg: np.ndarray,
    edge: np.ndarray,
    eps: float,
    side: np.ndarray | None = None,
    skip: np.ndarray | None = None,
) -> np.ndarray:
    """For pairs (segment seg[i], edge edge[i]): blocked? ``Ed`` rows are ``[Ax, Ay, Bx, By, Cx, Cy]``.

    ``side`` may pass ``S[1][seg]`` already expanded (the march builds it with a cheap ``repeat``);
    ``skip[s]`` lists two edges that cannot block segment s (see :meth:`EdgeGrid.blocked`).
    """
    out = np.zeros(len(seg), bool)
    s = S[1][seg] if side is None else side
    e = Ed[1][edge]
    dx, dy, c, tl = s[:, 0], s[:, 1], s[:, 2], s[:, 3]
    # signed distances (times |d|) of the edge's ends from the segment's line, in float32: an edge that is
    # on one side by more than the rounding margin can do none of the three things; the rest (a small
    # fraction) is decided below in float64 from scratch
    o1 = dx * e[:, 1] - dy * e[:, 0] - c
    o2 = dx * e[:, 3] - dy * e[:, 2] - c
    k = np.flatnonzero(((o1 <= tl) | (o2 <= tl)) & ((o1 >= -tl) | (o2 >= -tl)))
    if skip is not None and len(k):
        sk = skip[seg[k]]
        ek = edge[k]
        k = k[(ek != sk[:, 0]) & (ek != sk[:, 1])]
    if not len(k):
        return out
    s, e = S[0][seg[k]], Ed[0][edge[k]]
    P, Q = s[:, 0:2], s[:, 2:4]
    dx, dy, tl = s[:, 4], s[:, 5], s[:, 6]
    A, B, C = e[:, 0:2], e[:, 2:4], e[:, 4:6]
    o1 = _cross(dx, dy, A[:, 0] - P[:, 0], A[:, 1] - P[:, 1])
    o2 = _cross(dx, dy, B[:, 0] - P[:, 0], B[:, 1] - P[:, 1])
    ln = np.hypot(dx, dy)
    ex, ey = B[:, 0] - A[:, 0], B[:, 1] - A[:, 1]
    le = np.hypot(ex, ey)
    o3 = _cross(ex, ey, P[:, 0] - A[:, 0], P[:, 1] - A[:, 1])
    o4 = _cross(ex, ey, Q[:, 0] - A[:, 0], Q[:, 1] - A[:, 1])
    te = eps * le
    proper = (((o1 > tl) & (o2 < -tl)) | ((o1 < -tl) & (o2 > tl))) & (
        ((o3 > te) & (o4 < -te)) | ((o3 < -te) & (o4 > te))
    )
    # an end of the segment inside edge A->B (not at its ends): leaving to its right enters the obstacle
    le2 = np.where(le > 0, le * le, 1.0)
    sp = ((P[:, 0] - A[:, 0]) * ex + (P[:, 1] - A[:, 1]) * ey) / le2
    sq = ((Q[:, 0] - A[:, 0]) * ex + (Q[:, 1] - A[:, 1]) * ey) / le2
    inner_p = (np.abs(o3) <= te) & (sp * le > eps) & ((1 - sp) * le > eps)
    inner_q = (np.abs(o4) <= te) & (sq * le > eps) & ((1 - sq) * le > eps)
    hit = proper | (inner_p & (o4 < -te)) | (inner_q & (o3 < -te))
    # vertex A on the segment: test the wedge in the direction(s) the segment leaves A
    ln2 = np.where(ln > 0, ln * ln, 1.0)
    t = ((A[:, 0] - P[:, 0]) * dx + (A[:, 1] - P[:, 1]) * dy) / ln2
    on_line = (np.abs(o1) <= tl) & (t * ln >= -eps) & ((1 - t) * ln >= -eps)
    v = np.flatnonzero(on_line & ~hit)
    if len(v):
        Av, Cv, Bv = A[v], C[v], B[v]
        at_p = np.hypot(Av[:, 0] - P[v, 0], Av[:, 1] - P[v, 1]) <= eps
        at_q = np.hypot(Av[:, 0] - Q[v, 0], Av[:, 1] - Q[v, 1]) <= eps
        fwd = _in_obstacle_wedge(Av, Cv, Bv, dx[v], dy[v], REL_TOL)
        bwd = _in_obstacle_wedge(Av, Cv, Bv, -dx[v], -dy[v], REL_TOL)
        hit[v] = (at_p & ~at_q & fwd) | (at_q & ~at_p & bwd) | (~at_p & ~at_q & (fwd | bwd))
    out[k] = hit
    return out


# --------------------------------------------------------------------------------------------------
# a uniform grid over the boundary edges, marched segment by segment


@dataclass(frozen=True)
class EdgeGrid:
    """Boundary edges bucketed into square cells by their (slightly padded) bounding boxes."""

    x0: float
    y0: float
    h: float
    nx: int
    ny: int
    start: np.ndarray
    items: np.ndarray
    MAX_STEPS: ClassVar[int] = 16
    """Most cells a segment walks between two batched tests [-]."""
    TAIL_PAIRS: ClassVar[int] = 1 << 14
    """Below this many (segment, edge) pairs the march hands over to one all-edges test [-]."""

    @classmethod
    def build(cls, bd: Boundary, cells_per_edge: float = 2.0) -> EdgeGrid:
        pts = np.vstack([bd.A, bd.B]) if bd.size else np.zeros((1, 2))
        lo = pts.min(axis=0)
        hi = pts.max(axis=0)
        span = max(float(np.max(hi - lo)), bd.eps * 1e3)
        side = max(1, int(math.sqrt(max(bd.size, 1) * cells_per_edge)))
        h = span / side * (1 + 1e-9)
        pad = span * 1e-7
        x0, y0 = lo[0] - pad, lo[1] - pad
        nx = int((hi[0] - x0 + pad) / h) + 1
        ny = int((hi[1] - y0 + pad) / h) + 1
        if not bd.size:
            return cls(x0, y0, h, nx, ny, np.zeros(nx * ny + 1, np.int64), np.zeros(0, np.int64))
        ex0 = np.floor((np.minimum(bd.A[:, 0], bd.B[:, 0]) - pad - x0) / h).astype(np.int64).clip(0, nx - 1)
        ex1 = np.floor((np.maximum(bd.A[:, 0], bd.B[:, 0]) + pad - x0) / h).astype(np.int64).clip(0, nx - 1)
        ey0 = np.floor((np.minimum(bd.A[:, 1], bd.B[:, 1]) - pad - y0) / h).astype(np.int64).clip(0, ny - 1)
        ey1 = np.floor((np.maximum(bd.A[:, 1], bd.B[:, 1]) + pad - y0) / h).astype(np.int64).clip(0, ny - 1)
        cells, owners = [], []
        for k in range(bd.size):
            xs = np.arange(ex0[k], ex1[k] + 1)
            ys = np.arange(ey0[k], ey1[k] + 1)
            c = (xs[:, None] * ny + ys[None, :]).ravel()
            cells.append(c)
            owners.append(np.full(len(c), k))
        cell = np.concatenate(cells)
        owner = np.concatenate(owners)
        order = np.argsort(cell, kind="stable")
        counts = np.bincount(cell, minlength=nx * ny)
        start = np.concatenate([[0], np.cumsum(counts)])
        return cls(x0, y0, h, nx, ny, start, owner[order])

    def _gather(self, seg: np.ndarray, cell: np.ndarray):
        """(segment, edge) pairs for segments in cells, and the per-(segment, cell) counts."""
        s = self.start[cell]
        cnt = self.start[cell + 1] - s
        total = int(cnt.sum())
        if total == 0:
            return seg[:0], self.items[:0], cnt
        rep = np.repeat(seg, cnt)
        offs = np.repeat(s - np.concatenate([[0], np.cumsum(cnt)[:-1]]), cnt)
        return rep, self.items[offs + np.arange(total)], cnt

    def blocked(
        self, bd: Boundary, P: np.ndarray, Q: np.ndarray, skip: np.ndarray | None = None
    ) -> np.ndarray:
        """For each segment P[i] -> Q[i]: is it blocked by any boundary edge?

        ``skip[i]`` (optional, two edge ids per segment) names edges that cannot block segment i and need
        no test: for a bitangent candidate, the edges leaving its two end corners.

        All segments advance through the grid together, one cell per round (Amanatides & Woo 1987,
        vectorised); a segment leaves the march at its first blocking edge or at its last cell.
        """
        n = len(P)
        out = np.zeros(n, bool)
        if n == 0 or bd.size == 0:
            return out
        h, x0, y0, nx, ny = self.h, self.x0, self.y0, self.nx, self.ny
        fx = (P[:, 0] - x0) / h
        fy = (P[:, 1] - y0) / h
        gx = (Q[:, 0] - x0) / h
        gy = (Q[:, 1] - y0) / h
        ix = np.floor(fx).astype(np.int64).clip(0, nx - 1)
        iy = np.floor(fy).astype(np.int64).clip(0, ny - 1)
        jx = np.floor(gx).astype(np.int64).clip(0, nx - 1)
        jy = np.floor(gy).astype(np.int64).clip(0, ny - 1)
        dx = gx - fx
        dy = gy - fy
        sx = np.where(dx > 0, 1, -1)
        sy = np.where(dy > 0, 1, -1)
        with np.errstate(divide="ignore", invalid="ignore"):
            tdx = np.where(dx != 0, 1.0 / np.abs(dx), np.inf)
            tdy = np.where(dy != 0, 1.0 / np.abs(dy), np.inf)
            tmx = np.where(dx > 0, (ix + 1 - fx) * tdx, np.where(dx < 0, (fx - ix) * tdx, np.inf))
            tmy = np.where(dy > 0, (iy + 1 - fy) * tdy, np.where(dy < 0, (fy - iy) * tdy, np.inf))

        S = _pack_segments(P, Q, bd.eps, bd.extent)
        Ed = bd.packed

        def test(seg, cell):
            rep, edge, cnt = self._gather(seg, cell)
            if not len(rep):
                return
            side = np.repeat(S[1][seg], cnt, axis=0)  # runs, not a random gather
            hit = _blocked_pairs(S, Ed, rep, edge, bd.eps, side, skip)
            out[rep[hit]] = True

        def finish(segs):
            # a few segments left: one vectorised test against every edge beats many small rounds
            m = bd.size
            rep = np.repeat(segs, m)
            edge = np.tile(np.arange(m), len(segs))
            hit = _blocked_pairs(S, Ed, rep, edge, bd.eps, None, skip)
            out[segs] = hit.reshape(len(segs), m).any(axis=1)

        idx = np.arange(n)
        if n * bd.size <= self.TAIL_PAIRS:
            finish(idx)
            return out
        test(idx, jx * ny + jy)  # the last cell first: the far end is where floor() and stepping may disagree
        alive = idx[~out]
        ix, iy, tmx, tmy = ix[alive], iy[alive], tmx[alive], tmy[alive]
        steps = 1
        for _ in range(nx + ny + 2):
            if not len(alive):
                break
            if len(alive) * bd.size <= self.TAIL_PAIRS:
                finish(alive)
                break
            # walk every live segment `steps` cells, then test all the cells walked in one batch
            segs, cells = [], []
            walking = alive
            for _ in range(steps):
                if not len(walking):
                    break
                segs.append(walking)
                cells.append(ix * ny + iy)
                done = ((ix == jx[walking]) & (iy == jy[walking])) | (np.minimum(tmx, tmy) > 1.0)
                keep = ~done
                walking, ix, iy, tmx, tmy = walking[keep], ix[keep], iy[keep], tmx[keep], tmy[keep]
                stepx = tmx < tmy
                ix = np.where(stepx, ix + sx[walking], ix).clip(0, nx - 1)
                iy = np.where(stepx, iy, iy + sy[walking]).clip(0, ny - 1)
                tmx = np.where(stepx, tmx + tdx[walking], tmx)
                tmy = np.where(stepx, tmy, tmy + tdy[walking])
            test(np.concatenate(segs), np.concatenate(cells))
            keep = ~out[walking]
            alive, ix, iy, tmx, tmy = walking[keep], ix[keep], iy[keep], tmx[keep], tmy[keep]
            # while many segments live, one cell a round wastes least; the sparse tail is batched
            steps = 1 if len(alive) > 2048 else min(2 * steps, self.MAX_STEPS)
        return out


# --------------------------------------------------------------------------------------------------
# the graph


@dataclass
class VisibilityGraph:
    """A prepared visibility graph over the free-space boundary (local frame)."""

    method: Method
    boundary: Boundary
    nodes: np.ndarray
    """Graph node coordinates [m] (local frame); a subset of the boundary's nodes for ``reduced``."""
    node_ids: np.ndarray
    """Boundary-node index of each graph node."""
    edges: np.ndarray
    """Undirected edges as pairs of graph-node indices, ``i < j``."""
    weights: np.ndarray
    """Euclidean edge lengths [m]."""
    build_s: float
    grid: EdgeGrid
    adjacency: list[list[tuple[int, float]]] = field(repr=False, default_factory=list)

    def __post_init__(self) -> None:
        adj: list[list[tuple[int, float]]] = [[] for _ in range(len(self.nodes))]
        for (i, j), w in zip(self.edges.tolist(), self.weights.tolist(), strict=True):
            adj[i].append((j, w))
            adj[j].append((i, w))
        self.adjacency = adj

    def edge_set(self) -> set[tuple[tuple[float, float], tuple[float, float]]]:
        """Edges as unordered pairs of coordinates, for comparing constructions."""
        out = set()
        for i, j in self.edges.tolist():
            a, b = tuple(self.nodes[i]), tuple(self.nodes[j])
            out.add((a, b) if a <= b else (b, a))
        return out

    def blocked(self, P: np.ndarray, Q: np.ndarray) -> np.ndarray:
        """Whether each segment P[i] -> Q[i] (local frame) leaves the closed free space."""
        return self.grid.blocked(self.boundary, np.atleast_2d(P), np.atleast_2d(Q))

    def query_candidates(self, p: np.ndarray) -> np.ndarray:
        """Graph nodes an edge from point ``p`` (local frame) may join on a shortest path.

        For ``reduced``, the nodes where the line from ``p`` is tangent to the obstacle; for the full
        graphs every node. Visibility is not tested here (see :meth:`visible_from`).
        """
        cand = np.arange(len(self.nodes))
        if self.method == "reduced" and len(cand):
            cand = cand[self._tangent_at_nodes(p, cand)]
        return cand

    def visible_from(self, p: np.ndarray, nodes: np.ndarray) -> np.ndarray:
        """Which of the graph ``nodes`` the point ``p`` (local frame) sees."""
        Q = self.nodes[nodes]
        P = np.broadcast_to(p, Q.shape)
        if self.method == "reduced":
            vis = ~self.grid.blocked(self.boundary, P, Q)
        else:
            vis = ~_blocked_all_edges(self.boundary, P, Q)
        return vis | (np.hypot(Q[:, 0] - p[0], Q[:, 1] - p[1]) <= self.boundary.eps)

    def _tangent_at_nodes(self, p: np.ndarray, cand: np.ndarray) -> np.ndarray:
        """Whether the line from ``p`` through each candidate node is tangent to the obstacle there."""
        bd = self.boundary
        occ = _node_occurrences(bd, self.node_ids[cand])
        W = bd.A[occ.occ]
        dx = W[:, 0] - p[0]
        dy = W[:, 1] - p[1]
        e1 = bd.C[occ.occ] - W
        e2 = bd.B[occ.occ] - W
        tl = REL_TOL * np.hypot(dx, dy)
        c1 = _cross(dx, dy, e1[:, 0], e1[:, 1]) / np.hypot(e1[:, 0], e1[:, 1])
        c2 = _cross(dx, dy, e2[:, 0], e2[:, 1]) / np.hypot(e2[:, 0], e2[:, 1])
        ok = _tangent(c1, c2, tl) & bd.convex[occ.occ]
        res = np.zeros(len(cand), bool)
        np.logical_or.at(res, occ.owner, ok)
        return res


@dataclass(frozen=True)
class _Occ:
    occ: np.ndarray
    owner: np.ndarray


def _node_occurrences(bd: Boundary, node_ids: np.ndarray) -> _Occ:
    """All occurrences of the given boundary nodes, with the position in ``node_ids`` they belong to."""
    order = np.argsort(bd.node_of, kind="stable")
    sorted_nodes = bd.node_of[order]
    lo = np.searchsorted(sorted_nodes, node_ids, "left")
    hi = np.searchsorted(sorted_nodes, node_ids, "right")
    cnt = hi - lo
    owner = np.repeat(np.arange(len(node_ids)), cnt)
    offs = np.repeat(lo - np.concatenate([[0], np.cumsum(cnt)[:-1]]), cnt)
    return _Occ(order[offs + np.arange(int(cnt.sum()))], owner)


def _blocked_all_edges(bd: Boundary, P: np.ndarray, Q: np.ndarray, chunk: int = 1 << 21) -> np.ndarray:
    """Segments tested against every boundary edge (the naive test), in memory-bounded chunks."""
    n, m = len(P), bd.size
    out = np.zeros(n, bool)
    if m == 0:
        return out
    S = _pack_segments(P, Q, bd.eps, bd.extent)
    per = max(1, chunk // m)
    for s in range(0, n, per):
        e = min(n, s + per)
        k = e - s
        hit = _blocked_pairs(S, bd.packed, np.repeat(np.arange(s, e), m), np.tile(np.arange(m), k), bd.eps)
        out[s:e] = hit.reshape(k, m).any(axis=1)
    return out


# --------------------------------------------------------------------------------------------------
# constructions


def visibility_graph(free: MultiPolygon, scale: float, method: Method = "reduced") -> VisibilityGraph:
    """Build the visibility graph of the closed free space ``free`` (local frame) by ``method``."""
    t0 = time.perf_counter()
    bd = Boundary.from_free(free, scale)
    grid = EdgeGrid.build(bd)
    if method == "naive":
        ids, edges = _naive_edges(bd)
    elif method == "sweep":
        ids, edges = _sweep_edges(bd)
    elif method == "reduced":
        ids, edges = _reduced_edges(bd, grid)
    else:
        raise ValueError(f"unknown visibility-graph method {method!r} (choose from {', '.join(METHODS)})")
    nodes = bd.nodes[ids]
    if len(edges):
        w = np.hypot(*(nodes[edges[:, 0]] - nodes[edges[:, 1]]).T)
    else:
        w = np.zeros(0)
        edges = np.zeros((0, 2), np.int64)
    return VisibilityGraph(method, bd, nodes, ids, edges, w, time.perf_counter() - t0, grid)


def _naive_edges(bd: Boundary) -> tuple[np.ndarray, np.ndarray]:
    """Method 1: every pair of boundary nodes tested against every boundary edge."""
    n = len(bd.nodes)
    ii, jj = np.triu_indices(n, 1)
    blocked = _blocked_all_edges(bd, bd.nodes[ii], bd.nodes[jj])
    keep = ~blocked
    return np.arange(n), np.column_stack([ii[keep], jj[keep]]).astype(np.int64)


def _reduced_edges(bd: Boundary, grid: EdgeGrid, chunk: int = 1 << 21) -> tuple[np.ndarray, np.ndarray]:
    """Bitangent edges between convex corners, then the grid march for visibility."""
    conv_occ = np.flatnonzero(bd.convex)
    node_ids = np.unique(bd.node_of[conv_occ])
    if len(conv_occ) < 2:
        return node_ids, np.zeros((0, 2), np.int64)
    # an edge between corners u and v is useful only if the line is tangent at both ends: the two
    # neighbours of each corner lie on one (closed) side of it. Signs only; the march checks the rest.
    W = bd.A[conv_occ]
    e1 = bd.C[conv_occ] - W
    e2 = bd.B[conv_occ] - W
    e1 /= np.hypot(e1[:, 0], e1[:, 1])[:, None]
    e2 /= np.hypot(e2[:, 0], e2[:, 1])[:, None]
    k = len(conv_occ)
    pairs_i, pairs_j = [], []
    rows = max(1, chunk // k)
    for s in range(0, k - 1, rows):
        e = min(k - 1, s + rows)
        i = np.repeat(np.arange(s, e), k)
        j = np.tile(np.arange(k), e - s)
        m = j > i
        i, j = i[m], j[m]
        dx = W[j, 0] - W[i, 0]
        dy = W[j, 1] - W[i, 1]
        d2 = dx * dx + dy * dy
        tl = REL_TOL * np.sqrt(d2)
        ok = _tangent(_cross(dx, dy, e1[i, 0], e1[i, 1]), _cross(dx, dy, e2[i, 0], e2[i, 1]), tl) & _tangent(
            _cross(dx, dy, e1[j, 0], e1[j, 1]), _cross(dx, dy, e2[j, 0], e2[j, 1]), tl
        )
        ok &= d2 > bd.eps * bd.eps
        pairs_i.append(i[ok])
        pairs_j.append(j[ok])
    oi = conv_occ[np.concatenate(pairs_i)]
    oj = conv_occ[np.concatenate(pairs_j)]
    ci, cj = bd.node_of[oi], bd.node_of[oj]
    lo, hi = np.minimum(ci, cj), np.maximum(ci, cj)
    pairs = np.column_stack([lo, hi])
    if len(node_ids) < len(conv_occ):  # a pinch point: several corners share a node; test every edge
        pairs = np.unique(pairs, axis=0)
        pairs = pairs[pairs[:, 0] != pairs[:, 1]]
        vis = ~grid.blocked(bd, bd.nodes[pairs[:, 0]], bd.nodes[pairs[:, 1]])
    else:
        # edge k leaves occurrence k: the edges leaving the two tangent end corners cannot block
        vis = ~grid.blocked(bd, bd.nodes[ci], bd.nodes[cj], skip=np.column_stack([oi, oj]))
    pairs = pairs[vis]
    remap = np.full(len(bd.nodes), -1, np.int64)
    remap[node_ids] = np.arange(len(node_ids))
    return node_ids, remap[pairs]


def _tangent(c1: np.ndarray, c2: np.ndarray, tol: np.ndarray) -> np.ndarray:
    """Both neighbours on one closed side of the line: signed distances ``c1``, ``c2`` agree or vanish."""
    return (c1 * c2 >= 0) | (np.abs(c1) <= tol) | (np.abs(c2) <= tol)


def _sweep_edges(bd: Boundary) -> tuple[np.ndarray, np.ndarray]:
    """Method 2: Lee's rotational sweep from every node."""
    sweeper = _Sweep(bd)
    edges = []
    for p in range(len(bd.nodes)):
        for w in sweeper.visible_from(p):
            if w > p:
                edges.append((p, w))
    return np.arange(len(bd.nodes)), np.array(edges, np.int64).reshape(-1, 2)


class _Sweep:
    """Lee's rotational plane sweep over the boundary (de Berg et al. 2008, algorithm VISIBLEVERTICES).

    The sweep ray turns counter-clockwise around p; ``active`` holds the boundary edges that cross the
    current ray, sorted by the distance of the crossing from p. Edges never cross each other (they are
    edges of a valid polygonal region), so the order holds as the ray turns and a binary search keeps it.
    """

    NEAR = 1e3
    """Decisions within this many length tolerances of a degenerate case go to the shared predicate [-]."""

    def __init__(self, bd: Boundary) -> None:
        self.bd = bd
        self.eps = bd.eps
        self.nodes = bd.nodes.tolist()
        n = len(bd.nodes)
        # edges as (node_a, node_b); incident edges per node; occurrences (wedges) per node
        self.ea = bd.node_of.tolist()
        if bd.size:
            b_node = {tuple(pt): i for i, pt in enumerate(self.nodes)}
            self.eb = [b_node[tuple(pt)] for pt in bd.B.tolist()]
        else:
            self.eb = []
        self.incident: list[list[int]] = [[] for _ in range(n)]
        for e, (a, b) in enumerate(zip(self.ea, self.eb, strict=True)):
            self.incident[a].append(e)
            self.incident[b].append(e)
        self.occ: list[list[int]] = [[] for _ in range(n)]
        for k, a in enumerate(self.ea):
            self.occ[a].append(k)

    # ---- geometry helpers on Python floats (the sweep is sequential by nature)

    def _ray_distance(self, e: int, px: float, py: float, dx: float, dy: float) -> float:
        """Distance from p along unit direction d to edge e's supporting line (inf if parallel)."""
        ax, ay = self.nodes[self.ea[e]]
        bx, by = self.nodes[self.eb[e]]
        ex, ey = bx - ax, by - ay
        den = dx * ey - dy * ex
        if den == 0.0:
            return min(math.hypot(ax - px, ay - py), math.hypot(bx - px, by - py))
        return ((ax - px) * ey - (ay - py) * ex) / den

    def _wedge_blocks(self, node: int, dx: float, dy: float) -> bool:
        bd = self.bd
        for k in self.occ[node]:
            if _in_obstacle_wedge(bd.A[k], bd.C[k], bd.B[k], np.float64(dx), np.float64(dy), REL_TOL):
                return True
        return False

    def visible_from(self, p: int) -> list[int]:
        bd, eps = self.bd, self.eps
        px, py = self.nodes[p]
        n = len(self.nodes)
        if n < 2:
            return []
        others = np.array([i for i in range(n) if i != p])
        vx = bd.nodes[others, 0] - px
        vy = bd.nodes[others, 1] - py
        dist = np.hypot(vx, vy)
        keep = dist > eps
        others, vx, vy, dist = others[keep], vx[keep], vy[keep], dist[keep]
        ang = np.arctan2(vy, vx)
        ang = np.where(ang < 0, ang + 2 * math.pi, ang)
        # the initial ray uses the tolerance (see _initial_active): points on it must come first
        ang[(np.abs(vy) <= eps) & (vx > 0)] = 0.0
        order = np.argsort(ang, kind="stable")
        others, vx, vy, dist, ang = others[order], vx[order], vy[order], dist[order], ang[order]
        # directions collinear within the tolerance form one ray, visited nearest first
        ux, uy = vx / dist, vy / dist
        new_ray = np.ones(len(ux), bool)
        new_ray[1:] = (np.abs(ux[1:] * uy[:-1] - uy[1:] * ux[:-1]) > REL_TOL) | (
            ux[1:] * ux[:-1] + uy[1:] * uy[:-1] <= 0
        )
        group = np.cumsum(new_ray)
        order = np.lexsort((dist, group))
        others, vx, vy, dist, ang, group = (
            others[order],
            vx[order],
            vy[order],
            dist[order],
            ang[order],
            group[order],
        )
        # Insertion and removal follow the visit order, never a second tolerance test: an edge whose ends
        # lie on different rays enters the active list at the end visited first and leaves it at the
        # other (the other way round for an edge across the initial ray). Deciding each end by its own
        # side test can insert an edge at one end and keep it at the other when one end is within the
        # tolerance of the ray through the other but not vice versa (a stale edge then hides everything).
        rank = np.full(n, -1)
        rank[others] = np.arange(len(others))
        ray = np.full(n, -1)
        ray[others] = group
        angle = np.zeros(n)
        angle[others] = ang
        ray_l = ray.tolist()
        roles = self._roles(p, rank.tolist(), ray_l, angle.tolist())
        near = self._near_degenerate(others, ang, dist)
        active = sorted(
            (e for e, role in enumerate(roles) if role is not None and role[2]),
            key=lambda e: self._ray_distance(e, px, py, 1.0, 0.0),
        )  # the edges across the initial ray (+x), nearest first
        visible = []
        prev_w = -1
        margin = self.NEAR * eps
        for w, wx, wy, dw in zip(others.tolist(), vx.tolist(), vy.tolist(), dist.tolist(), strict=True):
            ux, uy = wx / dw, wy / dw
            if self._wedge_blocks(p, wx, wy) or self._wedge_blocks(w, -wx, -wy):
                vis = False
            elif (
                (prev_w >= 0 and ray_l[prev_w] == ray_l[w])
                or w in near
                or (active and abs(self._ray_distance(active[0], px, py, ux, uy) - dw) <= margin)
            ):
                # behind another vertex on its ray, or a comparison within the margin of a degenerate
                # case: the shared segment predicate decides, exactly as for naive
                vis = not bool(_blocked_all_edges(bd, bd.nodes[p][None], bd.nodes[w][None])[0])
            else:
                vis = not (active and self._ray_distance(active[0], px, py, ux, uy) < dw - eps)
            if vis:
                visible.append(w)
            self._update(active, w, px, py, ux, uy, dw, roles)
            prev_w = w
        return visible

    def _near_degenerate(self, others: np.ndarray, ang: np.ndarray, dist: np.ndarray) -> set[int]:
        """Targets w with another vertex within ``NEAR * eps`` of the segment from p to w.

        For them the sweep's angular order and the segment predicate's length tolerance may disagree
        (a vertex can be on the segment within eps and still on a ray of its own), so the sweep hands
        them to the shared predicate (a floating-point filter, as in adaptive geometric predicates).
        A vertex u is within m of the segment only if its angle from w is at most about m / |pu|, so
        each w looks at the vertices in an angular window of m / (closest vertex distance).
        """
        m = self.NEAR * self.eps
        if len(others) < 2:
            return set()
        order = np.argsort(ang, kind="stable")
        sa, so, sd = ang[order], others[order], dist[order]
        width = min(math.pi, 1.01 * m / max(float(sd.min()), m))
        ext = np.concatenate([sa - 2 * math.pi, sa, sa + 2 * math.pi])
        lo = np.searchsorted(ext, sa - width, "left")
        hi = np.searchsorted(ext, sa + width, "right")
        flagged = set()
        n = len(sa)
        for i in np.flatnonzero(hi - lo > 1).tolist():
            ks = np.arange(lo[i], hi[i]) % n
            ks = ks[ks != i]
            # perpendicular distance of each u from the line p-w, and whether it lies before w's end
            off = sd[ks] * np.abs(np.sin(sa[ks] - sa[i]))
            along = sd[ks] * np.cos(sa[ks] - sa[i])
            if np.any((off <= m) & (along <= sd[i] + m) & (along >= -m)):
                flagged.add(int(so[i]))
        return flagged

    def _roles(self, p: int, rank, ray, angle) -> list[tuple[int, int, bool] | None]:
        """Each edge as the sweep from p meets it: (first end, second end, across the initial ray), or None
        for an edge the sweep never crosses (incident to p, or along one ray)."""
        roles: list[tuple[int, int, bool] | None] = []
        for a, b in zip(self.ea, self.eb, strict=True):
            if a == p or b == p or rank[a] < 0 or rank[b] < 0 or ray[a] == ray[b]:
                roles.append(None)
                continue
            lo, hi = (a, b) if rank[a] < rank[b] else (b, a)
            # an edge subtends less than half a turn from p: a wider angle between the ends in sweep order
            # means it spans the initial ray
            roles.append((lo, hi, angle[hi] - angle[lo] > math.pi))
        return roles

    def _update(self, active, w, px, py, ux, uy, dw, roles) -> None:
        """At vertex w: drop the edges that end at w in sweep order, insert those that start there."""
        inserts = []
        for e in self.incident[w]:
            if roles[e] is None:
                continue
            first, second, across = roles[e]
            if (w == first) != across:  # the edge starts at w
                if e not in active:
                    inserts.append((e, second if w == first else first))
            elif e in active:
                active.remove(e)
        for e, o in inserts:
            self._insert(active, e, o, w, px, py, ux, uy, dw)

    def _insert(self, active, e, o, w, px, py, ux, uy, dw) -> None:
        lo, hi = 0, len(active)
        ox, oy = self.nodes[o]
        wx, wy = self.nodes[w]
        while lo < hi:
            mid = (lo + hi) // 2
            f = active[mid]
            t = self._ray_distance(f, px, py, ux, uy)
            if t < dw - self.eps:
                lo = mid + 1
            elif t > dw + self.eps:
                hi = mid
            else:
                # both meet the ray at w: the one turning towards p is closer just after the ray
                fa, fb = self.ea[f], self.eb[f]
                fo = fb if fa == w else fa
                fx, fy = self.nodes[fo]
                s_new = (ox - wx) * (fy - wy) - (oy - wy) * (fx - wx)
                s_p = (ox - wx) * (py - wy) - (oy - wy) * (px - wx)
                # f is farther than the new edge iff f's other end lies on the far side of the new edge
                if (s_new > 0) != (s_p > 0):
                    hi = mid
                else:
                    lo = mid + 1
        active.insert(lo, e)


__all__ = [
    "METHODS",
    "Boundary",
    "EdgeGrid",
    "Method",
    "VisibilityGraph",
    "segments_blocked",
    "visibility_graph",
]
