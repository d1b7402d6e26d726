""":meth:`planner.visibility.grid.EdgeGrid.near` compiled by numba (``cache=True``): each segment walks the
edge grid's cells from its start to its end (Amanatides & Woo 1987), its far end's cell first, and stops at
the first edge closer than ``within``. The distance test is :func:`planner.visibility.predicates._near_pairs`'
float64 part, operation for operation (a proper crossing, else the least of the four end-to-segment
distances); the float32 band filter in front of it there only prunes pairs this test also rejects, so the
answers are the same (tests/planner/test_near_kernel.py holds the two to them). Imported only where a query
is large (:data:`planner.visibility.grid.EdgeGrid.COMPILED_FROM`), so a small plan never loads numba.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True, inline="always")
def _point_segment(px, py, ax, ay, bx, by):
    ex, ey = bx - ax, by - ay
    L2 = ex * ex + ey * ey
    t = ((px - ax) * ex + (py - ay) * ey) / (L2 if L2 > 0 else 1.0)
    t = min(max(t, 0.0), 1.0)
    return math.hypot(px - ax - t * ex, py - ay - t * ey)


@numba.njit(cache=True, inline="always")
def _near(px, py, qx, qy, ax, ay, bx, by, within):
    d1 = (qx - px) * (ay - py) - (qy - py) * (ax - px)
    d2 = (qx - px) * (by - py) - (qy - py) * (bx - px)
    d3 = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
    d4 = (bx - ax) * (qy - ay) - (by - ay) * (qx - ax)
    if ((d1 > 0 and d2 < 0) or (d1 < 0 and d2 > 0)) and ((d3 > 0 and d4 < 0) or (d3 < 0 and d4 > 0)):
        return True
    if _point_segment(ax, ay, px, py, qx, qy) < within:
        return True
    if _point_segment(bx, by, px, py, qx, qy) < within:
        return True
    if _point_segment(px, py, ax, ay, bx, by) < within:
        return True
    return _point_segment(qx, qy, ax, ay, bx, by) < within


@numba.njit(cache=True, inline="always")
def _cell_near(c, px, py, qx, qy, A, B, start, items, within, skip, i):
    for m in range(start[c], start[c + 1]):
        e = items[m]
        skipped = False
        for s in range(skip.shape[1]):
            if skip[i, s] == e:
                skipped = True
        if not skipped and _near(px, py, qx, qy, A[e, 0], A[e, 1], B[e, 0], B[e, 1], within):
            return True
    return False


@numba.njit(cache=True)
def near(P, Q, A, B, start, items, x0, y0, h, nx, ny, within, skip):
    """For each segment ``P[i] -> Q[i]``: does an edge ``A[e] -> B[e]`` of the grid's cells it crosses come
    closer than ``within`` (``skip[i]`` lists edges not to test, -1 for none)?"""
    n = len(P)
    out = np.zeros(n, np.bool_)
    for i in range(n):
        px, py, qx, qy = P[i, 0], P[i, 1], Q[i, 0], Q[i, 1]
        fx, fy = (px - x0) / h, (py - y0) / h
        gx, gy = (qx - x0) / h, (qy - y0) / h
        ix = min(max(int(math.floor(fx)), 0), nx - 1)
        iy = min(max(int(math.floor(fy)), 0), ny - 1)
        jx = min(max(int(math.floor(gx)), 0), nx - 1)
        jy = min(max(int(math.floor(gy)), 0), ny - 1)
        if _cell_near(jx * ny + jy, px, py, qx, qy, A, B, start, items, within, skip, i):
            out[i] = True
            continue
        dx, dy = gx - fx, gy - fy
        sx = 1 if dx > 0 else -1
        sy = 1 if dy > 0 else -1
        tdx = 1.0 / abs(dx) if dx != 0 else np.inf
        tdy = 1.0 / abs(dy) if dy != 0 else np.inf
        tmx = (ix + 1 - fx) * tdx if dx > 0 else ((fx - ix) * tdx if dx < 0 else np.inf)
        tmy = (iy + 1 - fy) * tdy if dy > 0 else ((fy - iy) * tdy if dy < 0 else np.inf)
        for _ in range(nx + ny + 2):
            if _cell_near(ix * ny + iy, px, py, qx, qy, A, B, start, items, within, skip, i):
                out[i] = True
                break
            if (ix == jx and iy == jy) or min(tmx, tmy) > 1.0:
                break
            if tmx < tmy:
                ix = min(max(ix + sx, 0), nx - 1)
                tmx += tdx
            else:
                iy = min(max(iy + sy, 0), ny - 1)
                tmy += tdy
    return out
