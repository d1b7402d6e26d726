"""The exact visibility predicates every construction shares (a proper crossing with an edge; the wedge
test at a vertex on the segment; a segment end inside an edge leaving to the obstacle side), with a
float32 filter and a float64 decision, and the all-edges test of a batch of segments."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.tolerance import REL_TOL
from planner.visibility.boundary import F32_SLACK, Boundary, _cross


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

    The edge (0, 0) -> (1, 0) has free space above it; a segment across it is blocked, one grazing it
    from above is not, one entering the obstacle below through its end is:

    >>> import numpy as np
    >>> A, B, C = np.array([[0.0, 0.0]] * 3), np.array([[1.0, 0.0]] * 3), np.array([[-1.0, -1.0]] * 3)
    >>> P = np.array([[0.5, 1.0], [0.0, 1.0], [0.5, 0.0]])
    >>> Q = np.array([[0.5, -1.0], [1.0, 1.0], [0.5, -1.0]])
    >>> segments_blocked(P, Q, A, B, C, 1e-9).tolist()
    [True, False, True]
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


def _straddling(S, Ed, seg, edge, side, skip) -> np.ndarray:
    """The pairs (indices into ``seg``, ``edge``) whose edge is not wholly on one side of the segment's line
    beyond the packed margin (float32 signed distances times |d| of the edge's ends), less the edges
    ``skip[seg]`` names (any number a segment, -1 for none)."""
    s = S[1][seg] if side is None else side
    e = Ed[1][edge]
    dx, dy, c, tl = s[:, 0], s[:, 1], s[:, 2], s[:, 3]
    o1 = dx * e[:, 1] - dy * e[:, 0] - c
    o2 = dx * e[:, 3] - dy * e[:, 2] - c
    k = np.flatnonzero(((o1 <= tl) | (o2 <= tl)) & ((o1 >= -tl) | (o2 >= -tl)))
    if skip is not None and len(k):
        k = k[np.all(skip[seg[k]] != edge[k][:, None], axis=1)]
    return k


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
    # an edge on one side of the segment's line by more than the rounding margin can do none of the three
    # things; the rest (a small fraction) is decided below in float64 from scratch
    k = _straddling(S, Ed, seg, edge, side, skip)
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


def _point_segment(px, py, ax, ay, bx, by):
    ex, ey = bx - ax, by - ay
    L2 = ex * ex + ey * ey
    t = np.minimum(np.maximum(((px - ax) * ex + (py - ay) * ey) / np.where(L2 > 0, L2, 1.0), 0.0), 1.0)
    return np.hypot(px - ax - t * ex, py - ay - t * ey)


def _near_pairs(
    S: tuple[np.ndarray, np.ndarray],
    Ed: tuple[np.ndarray, np.ndarray],
    seg: np.ndarray,
    edge: np.ndarray,
    within: float,
    side: np.ndarray | None = None,
    skip: np.ndarray | None = None,
) -> np.ndarray:
    """For pairs (segment seg[i], edge edge[i]): closer than ``within``? ``S`` packed with a margin of
    ``within`` (:meth:`EdgeGrid.near`): an edge wholly on one side of the segment's line beyond it cannot
    be; nor can the edges ``skip[seg]`` names (-1: none); the rest is decided by exact float64 distances (0
    where they cross; else the least of the four end-to-segment distances)."""
    out = np.zeros(len(seg), bool)
    k = _straddling(S, Ed, seg, edge, side, skip)
    if not len(k):
        return out
    s, e = S[0][seg[k]], Ed[0][edge[k]]
    px, py, qx, qy = s[:, 0], s[:, 1], s[:, 2], s[:, 3]
    ax, ay, bx, by = e[:, 0], e[:, 1], e[:, 2], e[:, 3]
    d1 = _cross(qx - px, qy - py, ax - px, ay - py)
    d2 = _cross(qx - px, qy - py, bx - px, by - py)
    d3 = _cross(bx - ax, by - ay, px - ax, py - ay)
    d4 = _cross(bx - ax, by - ay, qx - ax, qy - ay)
    crossing = (((d1 > 0) & (d2 < 0)) | ((d1 < 0) & (d2 > 0))) & (
        ((d3 > 0) & (d4 < 0)) | ((d3 < 0) & (d4 > 0))
    )
    out[k[crossing]] = True
    r = np.flatnonzero(~crossing)
    px, py, qx, qy, ax, ay, bx, by = (a[r] for a in (px, py, qx, qy, ax, ay, bx, by))
    near = _point_segment(ax, ay, px, py, qx, qy) < within
    near |= _point_segment(bx, by, px, py, qx, qy) < within
    near |= _point_segment(px, py, ax, ay, bx, by) < within
    near |= _point_segment(qx, qy, ax, ay, bx, by) < within
    out[k[r[near]]] = True
    return out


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
