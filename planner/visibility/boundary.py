"""The free space's boundary as flat edge arrays: what every construction reads."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from shapely.geometry import MultiPolygon

from planner.tolerance import REL_TOL

F32_SLACK = 2e-5
"""Side-test margin per unit of coordinate size [-]: covers float32 rounding of ``dx*Ay - dy*Ax - c`` (inputs
rounded to 2^-24 relative, a few operations) with a factor of about 10 to spare."""


def _cross(ax, ay, bx, by):
    return ax * by - ay * bx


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
