"""A scan's boundaries, compiled by numba (``cache=True``): each return's label, the least return of its
connected component under "closer than ``within``", the relation :attr:`sim.agents.scan.Scan.boundaries`
tests densely for short scans (``np.hypot(...) < within``, the same comparison here, pair by pair).

The returns are hashed into square cells ``within`` wide (two returns closer than that lie in the same or
neighbouring cells), each return is compared with the returns of its own and the eight neighbouring cells,
and the near pairs are joined in a union-find whose every root is the least index of its set: the labels
depend on the components only, so they are the dense test's labels. A 720-beam scan is compared in about
its count of near pairs instead of 720 x 720."""

from __future__ import annotations

import math

import numba
import numpy as np

MAX_CELLS = 2**62
"""The most cells the hash may number (its keys are 64-bit integers) [-]."""


def fits(xy: np.ndarray, within: float) -> bool:
    """Whether the points' cells ``within`` wide can be numbered by :func:`components`' 64-bit keys (a
    spread of kilometres at a hair's width cannot: label those densely)."""
    if not len(xy):
        return True
    span = (np.max(xy, axis=0) - np.min(xy, axis=0)) / within + 3
    return bool(np.all(np.isfinite(span)) and float(span[0]) * float(span[1]) <= MAX_CELLS)


@numba.njit(cache=True)
def _root(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@numba.njit(cache=True)
def components(xy: np.ndarray, within: float) -> np.ndarray:
    """For each point (rows of ``xy``), the least index of its component under ``hypot(a - b) < within``
    (the points' cells must fit the keys: :func:`fits`)."""
    n = len(xy)
    parent = np.arange(n)
    if n == 0:
        return parent
    cx = np.empty(n, np.int64)
    cy = np.empty(n, np.int64)
    for i in range(n):
        cx[i] = math.floor(xy[i, 0] / within)
        cy[i] = math.floor(xy[i, 1] / within)
    x0, y0 = cx.min() - 1, cy.min() - 1
    height = cy.max() - y0 + 2
    key = (cx - x0) * height + (cy - y0)
    order = np.argsort(key, kind="mergesort")
    keys = key[order]
    for i in range(n):
        for ddx in range(-1, 2):
            for ddy in range(-1, 2):
                k = (cx[i] + ddx - x0) * height + (cy[i] + ddy - y0)
                lo = np.searchsorted(keys, k, "left")
                hi = np.searchsorted(keys, k, "right")
                for q in range(lo, hi):
                    j = order[q]
                    if j <= i:
                        continue
                    if np.hypot(xy[i, 0] - xy[j, 0], xy[i, 1] - xy[j, 1]) < within:
                        a, b = _root(parent, i), _root(parent, j)
                        if a != b:
                            if a < b:
                                parent[b] = a
                            else:
                                parent[a] = b
    for i in range(n):
        parent[i] = _root(parent, i)
    return parent
