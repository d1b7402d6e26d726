"""The 2-D lidar's ray casts, compiled by numba (``cache=True``): every ray against every edge, the
operations of :func:`sim.world.lidar.cast_along`'s array form, operation for operation, so the two give the
same bits (tests/sim/world/test_lidar_kernel.py holds them to it). A 720-beam lidar among a BARN world's
1,700 edges is 1.2 million ray-edge tests a scan: the array form builds six arrays that size."""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def cast(ox: float, oy: float, cos: np.ndarray, sin: np.ndarray, range_max: float, edges: np.ndarray):
    """Distance from (ox, oy) along each direction (cos, sin) to the first edge, capped at ``range_max``."""
    n, m = len(cos), len(edges)
    out = np.empty(n)
    for i in range(n):
        dx, dy = cos[i], sin[i]
        best = np.inf
        for j in range(m):
            ax, ay, bx, by = edges[j, 0], edges[j, 1], edges[j, 2], edges[j, 3]
            ex, ey = bx - ax, by - ay
            den = dx * ey - dy * ex
            if not abs(den) > 1e-15:
                continue
            t = ((ax - ox) * ey - (ay - oy) * ex) / den
            u = ((ax - ox) * dy - (ay - oy) * dx) / den
            if t >= 0 and u >= 0 and u <= 1 and t < best:
                best = t
        out[i] = min(best, range_max)
    return out
