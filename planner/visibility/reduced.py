"""The reduced (bitangent) visibility graph (Latombe 1991, ch. 4): only edges that can lie on a shortest
path, between convex corners of C-obstacles, tangent at both ends, found visible by the grid march.
O(n^2) candidate pairs in the worst case, each marched through the grid, :data:`BLOCK` at a time."""

from __future__ import annotations

import numpy as np

from planner.tolerance import REL_TOL
from planner.visibility.boundary import Boundary, _cross
from planner.visibility.grid import EdgeGrid

BLOCK = 1 << 15
"""Candidate edges marched through the grid at once: the march's arrays grow with the batch [-]."""


def reduced_edges(bd: Boundary, grid: EdgeGrid, chunk: int = 1 << 21) -> tuple[np.ndarray, np.ndarray]:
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
    vis = np.zeros(len(pairs), bool)
    if len(node_ids) < len(conv_occ):  # a pinch point: several corners share a node; test every edge
        pairs = np.unique(pairs, axis=0)
        pairs = pairs[pairs[:, 0] != pairs[:, 1]]
        vis = np.zeros(len(pairs), bool)
        for s in range(0, len(pairs), BLOCK):
            b = pairs[s : s + BLOCK]
            vis[s : s + BLOCK] = ~grid.blocked(bd, bd.nodes[b[:, 0]], bd.nodes[b[:, 1]])
    else:
        # edge k leaves occurrence k: the edges leaving the two tangent end corners cannot block
        for s in range(0, len(pairs), BLOCK):
            part = slice(s, s + BLOCK)
            skip = np.column_stack([oi[part], oj[part]])
            vis[part] = ~grid.blocked(bd, bd.nodes[ci[part]], bd.nodes[cj[part]], skip=skip)
    pairs = pairs[vis]
    remap = np.full(len(bd.nodes), -1, np.int64)
    remap[node_ids] = np.arange(len(node_ids))
    return node_ids, remap[pairs]


def _tangent(c1: np.ndarray, c2: np.ndarray, tol: np.ndarray) -> np.ndarray:
    """Both neighbours on one closed side of the line: signed distances ``c1``, ``c2`` agree or vanish."""
    return (c1 * c2 >= 0) | (np.abs(c1) <= tol) | (np.abs(c2) <= tol)
