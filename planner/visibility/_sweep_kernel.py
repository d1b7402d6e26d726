"""The rotational sweep's loop over the targets of one vertex, compiled by numba (``cache=True``: compiled
once per machine, in ``__pycache__``). :mod:`planner.visibility.sweep` prepares its arrays and imports this
module on first use, so a plan that does not sweep never loads numba.

The active edges (those the sweep ray crosses, nearest first) live in a sorted array: a binary search on
the ray's crossing distances finds where an edge goes (O(log k) for k active edges) and a shift of the
edges behind makes room (O(k), a memory move); the floating-point operations are those of the former pure
Python loop, operation for operation.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def ray_distance(e, px, py, dx, dy, nx, ny, ea, eb):
    ax, ay = nx[ea[e]], ny[ea[e]]
    bx, by = nx[eb[e]], ny[eb[e]]
    ex, ey = bx - ax, by - ay
    den = dx * ey - dy * ex
    if den == 0.0:
        return min(math.hypot(ax - px, ay - py), math.hypot(bx - px, by - py))
    return ((ax - px) * ey - (ay - py) * ex) / den


@numba.njit(cache=True)
def insert_at(act, na, e, o, w, px, py, ux, uy, dw, eps, nx, ny, ea, eb):
    """Where edge e (from w to o) goes in the sorted active edges: binary search on the ray's
    crossing distances, ties at w broken by which edge turns towards p."""
    lo, hi = 0, na
    ox, oy = nx[o], ny[o]
    wx, wy = nx[w], ny[w]
    while lo < hi:
        mid = (lo + hi) // 2
        f = act[mid]
        t = ray_distance(f, px, py, ux, uy, nx, ny, ea, eb)
        if t < dw - eps:
            lo = mid + 1
        elif t > dw + eps:
            hi = mid
        else:
            # both meet the ray at w: f is farther than the new edge iff f's other end lies on the
            # far side of the new edge
            fo = eb[f] if ea[f] == w else ea[f]
            fx, fy = nx[fo], ny[fo]
            s_new = (ox - wx) * (fy - wy) - (oy - wy) * (fx - wx)
            s_p = (ox - wx) * (py - wy) - (oy - wy) * (px - wx)
            if (s_new > 0) != (s_p > 0):
                hi = mid
            else:
                lo = mid + 1
    return lo


@numba.njit(cache=True)
def sweep_one(
    px, py, others, vx, vy, dist, walled, ask, nx, ny, ea, eb, inc_ptr, inc_idx,
    first, second, across, active0, eps, margin,
):  # fmt: skip
    n_t = len(others)
    status = np.zeros(n_t, np.int8)
    act = np.empty(len(ea), np.int64)  # the active edges, nearest first
    inact = np.zeros(len(ea), np.bool_)
    na = len(active0)
    for k in range(na):
        act[k] = active0[k]
        inact[active0[k]] = True
    ins = np.empty(8, np.int64)
    for j in range(n_t):
        w = others[j]
        dw = dist[j]
        ux, uy = vx[j] / dw, vy[j] / dw
        if not walled[j]:
            # the nearest active edge not ending at w (those that end at w meet the ray at w and
            # cannot cross p-w; entering an obstacle at w is the wedge test's)
            t = np.inf
            for k in range(na):
                f = act[k]
                if ea[f] != w and eb[f] != w:
                    t = ray_distance(f, px, py, ux, uy, nx, ny, ea, eb)
                    break
            # the statuses of planner.visibility.sweep: 0 hidden, 1 seen, 2 left to the exact predicate
            if ask[j] or abs(t - dw) <= margin:
                status[j] = 2
            elif not t < dw - eps:
                status[j] = 1
        # at w: drop the edges that end at w in sweep order, then insert those that start there
        n_ins = 0
        for q in range(inc_ptr[w], inc_ptr[w + 1]):
            e = inc_idx[q]
            if first[e] < 0:
                continue
            if (w == first[e]) != across[e]:  # the edge starts at w
                if not inact[e]:
                    if n_ins == len(ins):
                        ins = np.concatenate((ins, np.empty(len(ins), np.int64)))
                    ins[n_ins] = e
                    n_ins += 1
            elif inact[e]:
                k = 0
                while act[k] != e:
                    k += 1
                act[k : na - 1] = act[k + 1 : na].copy()
                na -= 1
                inact[e] = False
        for q in range(n_ins):
            e = ins[q]
            o = second[e] if w == first[e] else first[e]
            at = insert_at(act, na, e, o, w, px, py, ux, uy, dw, eps, nx, ny, ea, eb)
            act[at + 1 : na + 1] = act[at:na].copy()
            act[at] = e
            na += 1
            inact[e] = True
    return status
