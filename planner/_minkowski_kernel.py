"""The Minkowski sums of many convex rings with one, compiled by numba (``cache=True``): the orientation
slices of a footprint robot sum every convex piece of every obstacle with each swept footprint piece, tens of
thousands of small merges a build. The operations are :func:`planner.cspace._merge_rings` and
:func:`planner.cspace._drop_collinear`'s, operation for operation (tests/planner/test_rotation.py holds the
two to the same bits); :class:`planner.rotation.Slices` imports this module, so only a footprint plan
loads numba.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from planner.tolerance import REL_TOL

_ULPS = 8 * float(np.finfo(float).eps)


@numba.njit(cache=True)
def sums_with(rings: np.ndarray, starts: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each ring ``rings[starts[q]:starts[q + 1]]`` summed with ring ``t`` (all
    :func:`~planner.cspace.convex_ring` rings): the sums' vertices one after another, and where each starts
    (a last entry for the end)."""
    count = len(starts) - 1
    m = len(t)
    out = np.empty((len(rings) + count * m, 2))
    where = np.zeros(count + 1, np.int64)
    longest = 0
    for q in range(count):
        longest = max(longest, starts[q + 1] - starts[q])
    tmp = np.empty((longest + m, 2))
    w = 0
    for q in range(count):
        a = rings[starts[q] : starts[q + 1]]
        n = len(a)
        i = j = c = 0
        # each polygon's edges, taken from its lowest-leftmost vertex, come in increasing polar angle
        while i < n or j < m:
            ax, ay = a[i % n, 0], a[i % n, 1]
            bx, by = t[j % m, 0], t[j % m, 1]
            tmp[c, 0] = ax + bx
            tmp[c, 1] = ay + by
            c += 1
            a1x, a1y = a[(i + 1) % n, 0], a[(i + 1) % n, 1]
            b1x, b1y = t[(j + 1) % m, 0], t[(j + 1) % m, 1]
            cross = (a1x - ax) * (b1y - by) - (a1y - ay) * (b1x - bx)
            if j >= m or (i < n and cross > 0):
                i += 1
            elif i >= n or cross < 0:
                j += 1
            else:
                i += 1
                j += 1
        # keep the vertices that turn left by more than rounding
        big = 0.0
        for k in range(c):
            big = max(big, max(abs(tmp[k, 0]), abs(tmp[k, 1])))
        ulps = _ULPS * max(big, 1e-300)
        kept = 0
        for k in range(c):
            p = k - 1 if k > 0 else c - 1
            s = k + 1 if k + 1 < c else 0
            ax, ay = tmp[p, 0], tmp[p, 1]
            bx, by = tmp[k, 0], tmp[k, 1]
            cx, cy = tmp[s, 0], tmp[s, 1]
            cross = (bx - ax) * (cy - by) - (by - ay) * (cx - bx)
            ab = math.sqrt((bx - ax) * (bx - ax) + (by - ay) * (by - ay))
            bc = math.sqrt((cx - bx) * (cx - bx) + (cy - by) * (cy - by))
            if ab > 0 and cross > REL_TOL * ab * bc + ulps * (ab + bc):
                out[w + kept, 0] = bx
                out[w + kept, 1] = by
                kept += 1
        if kept < 3:
            for k in range(c):
                out[w + k, 0] = tmp[k, 0]
                out[w + k, 1] = tmp[k, 1]
            kept = c
        w += kept
        where[q + 1] = w
    return out[:w], where
