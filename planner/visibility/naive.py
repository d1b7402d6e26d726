"""Method 1 of the lecture: every pair of boundary nodes tested against every boundary edge, O(n^3),
vectorised (Lozano-Perez & Wesley 1979)."""

from __future__ import annotations

import numpy as np

from planner.visibility.boundary import Boundary
from planner.visibility.predicates import _blocked_all_edges


def naive_edges(bd: Boundary) -> tuple[np.ndarray, np.ndarray]:
    """Method 1: every pair of boundary nodes tested against every boundary edge."""
    n = len(bd.nodes)
    ii, jj = np.triu_indices(n, 1)
    blocked = _blocked_all_edges(bd, bd.nodes[ii], bd.nodes[jj])
    keep = ~blocked
    return np.arange(n), np.column_stack([ii[keep], jj[keep]]).astype(np.int64)
