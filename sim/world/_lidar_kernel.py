"""The 2-D lidar's ray casts, compiled by numba (``cache=True``): the operations of
:func:`sim.world.lidar.cast_along`'s array form, operation for operation, for the ray-edge pairs that can
meet, so the two give the same bits (tests/sim/world/test_lidar_kernel.py holds them to it). A 720-beam lidar
among a BARN world's 1,700 edges is 1.2 million ray-edge pairs a scan, of which a few thousand can meet.

Which pairs can meet: an edge AB that does not lie on a line through the scan's origin O (within
:data:`ON_LINE`) subtends an angle below pi at O, and a ray meets it only if the ray's bearing lies in that
angle. Each edge's angle is widened by :data:`MARGIN` (against the rounding of the bearings, and of the
array form's test where a ray grazes A or B: both are below 1e-8 rad when O is 1e-6 m or more off the edge's
line), and only the rays with bearings inside it are tested, found by bisection among the rays sorted by
bearing. An edge on or near a line through O is tested against every ray."""

from __future__ import annotations

import math

import numba
import numpy as np

MARGIN = 1e-6
"""How far beyond an edge's angle at the origin a ray is still tested [rad]."""
ON_LINE = 1e-6
"""An edge whose line passes this close to the origin is tested against every ray [m]."""


@numba.njit(cache=True)
def _meet(ox, oy, dx, dy, ax, ay, bx, by):
    """The array form's ray-edge test: the distance along the ray to the edge, or inf."""
    ex, ey = bx - ax, by - ay
    den = dx * ey - dy * ex
    if not abs(den) > 1e-15:
        return np.inf
    t = ((ax - ox) * ey - (ay - oy) * ex) / den
    u = ((ax - ox) * dy - (ay - oy) * dx) / den
    if t >= 0 and u >= 0 and u <= 1:
        return t
    return np.inf


@numba.njit(cache=True)
def cast(ox: float, oy: float, cos: np.ndarray, sin: np.ndarray, range_max: float, edges: np.ndarray):
    """Distance from (ox, oy) along each direction (cos, sin) to the first edge, capped at ``range_max``."""
    n, m = len(cos), len(edges)
    best = np.full(n, np.inf)
    bearing = np.empty(n)
    for i in range(n):
        bearing[i] = math.atan2(sin[i], cos[i])
    order = np.argsort(bearing)
    sorted_bearing = bearing[order]
    for j in range(m):
        ax, ay, bx, by = edges[j, 0], edges[j, 1], edges[j, 2], edges[j, 3]
        ex, ey = bx - ax, by - ay
        length = math.hypot(ex, ey)
        if length == 0.0:
            continue  # no ray meets a point-edge (the array form's den is 0)
        if abs((ax - ox) * ey - (ay - oy) * ex) / length < ON_LINE:
            for i in range(n):
                t = _meet(ox, oy, cos[i], sin[i], ax, ay, bx, by)
                if t < best[i]:
                    best[i] = t
            continue
        a1 = math.atan2(ay - oy, ax - ox)
        a2 = math.atan2(by - oy, bx - ox)
        d = a2 - a1
        if d > math.pi:
            d -= 2 * math.pi
        elif d <= -math.pi:
            d += 2 * math.pi
        lo = a1 if d >= 0 else a2
        lo -= MARGIN
        hi = lo + abs(d) + 2 * MARGIN
        # the bearings in [lo, hi], as at most two intervals of [-pi, pi]
        spans = ((lo, hi), (lo + 2 * math.pi, hi + 2 * math.pi), (lo - 2 * math.pi, hi - 2 * math.pi))
        for p, q in spans:
            if q < -math.pi or p > math.pi:
                continue
            i0 = np.searchsorted(sorted_bearing, p, "left")
            i1 = np.searchsorted(sorted_bearing, q, "right")
            for k in range(i0, i1):
                i = order[k]
                t = _meet(ox, oy, cos[i], sin[i], ax, ay, bx, by)
                if t < best[i]:
                    best[i] = t
    out = np.empty(n)
    for i in range(n):
        out[i] = min(best[i], range_max)
    return out
