"""A polygon footprint's collision checker against sensed points: its distance at a pose, and over a motion.

One checker serves every reactive agent that drives a polygon robot (as Nav2's ``FootprintCollisionChecker``
serves every Nav2 plugin): the footprint F (robot frame, x forward, y left, the origin at the axle's
midpoint) is placed at a robot-frame pose (x, y, theta), and its distance to a set of points is the least
distance from a point to F's boundary, 0 for a point inside F. That is O(n m) for n points and m edges.

A motion from the origin along a constant command (an arc of the differential drive, a turn in place when
the speed is 0) is checked at samples s_0 .. s_k of its parameter. Between two samples every point of F moves
at most ``step = |dt| + r_out |dtheta|`` (dt the sample's translation, r_out F's circumscribed radius), and
the distance from a fixed point to the placed F changes at most as much, so a point whose distance is at
least ``margin + step / 2`` at both samples keeps ``margin`` all the way between them: the check is a proof,
not an estimate. Samples are spaced so that ``step`` is at most ``resolution``.

Examples:
    >>> square = FootprintChecker([(-0.2, -0.2), (0.2, -0.2), (0.2, 0.2), (-0.2, 0.2)])
    >>> float(square.distance(np.array([[0.5, 0.0]]))[0])
    0.3
    >>> bool(square.turn_clear(np.array([[0.25, 0.0]]), math.pi / 4, margin=0.0))  # a corner reaches 0.28
    False
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from planner.footprint import circumscribed_radius, footprint_polygon, inscribed_radius

RESOLUTION = 0.01
"""The most any point of the footprint moves between two samples of a checked motion [m]."""
PRUNE_SLACK = 1e-9
"""What :meth:`FootprintChecker.least` keeps beyond its bound, for the rounding of the distances it compares
[m]."""
FAR = 1.0
"""Clearances are reported up to this by default (a call's ``cap``); one beyond it reads the cap (the points
that far are not looked at) [m]."""


@dataclass(frozen=True)
class FootprintChecker:
    """The footprint ``vertices`` (a simple polygon, robot frame), its distance to points at a pose and over
    a motion."""

    vertices: tuple[tuple[float, float], ...]
    resolution: float = RESOLUTION
    reach: float = field(init=False)
    """The circumscribed radius r_out: no point of F is farther from the origin [m]."""
    half_width: float = field(init=False)
    """The most F reaches to either side of its forward axis (max |y|) [m]."""
    inner: float = field(init=False)
    """The inscribed radius r_in: the disc about the origin inside F (0 when the origin is not inside) [m]."""
    _a: np.ndarray = field(init=False, repr=False)
    _b: np.ndarray = field(init=False, repr=False)

    def __init__(self, vertices, resolution: float = RESOLUTION) -> None:
        poly = footprint_polygon(vertices)  # refuses a polygon that is not simple
        pts = np.asarray(poly.exterior.coords, float)[:-1]
        set_ = object.__setattr__
        set_(self, "vertices", tuple((float(x), float(y)) for x, y in pts))
        set_(self, "resolution", float(resolution))
        set_(self, "reach", circumscribed_radius(pts))
        set_(self, "half_width", float(np.max(np.abs(pts[:, 1]))))
        set_(self, "inner", inscribed_radius(pts))
        set_(self, "_a", pts)
        set_(self, "_b", np.roll(pts, -1, axis=0))

    def distance(self, points: np.ndarray, pose: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> np.ndarray:
        """Each robot-frame point's distance to the footprint placed at ``pose`` (robot frame): to its
        boundary, 0 inside [m]."""
        p = _into(np.asarray(points, float).reshape(-1, 2), pose)
        a, b = self._a, self._b
        ab = b - a  # (m, 2)
        ap = p[:, None, :] - a[None, :, :]  # (n, m, 2)
        t = np.clip(np.einsum("nmk,mk->nm", ap, ab) / np.einsum("mk,mk->m", ab, ab), 0.0, 1.0)
        gap = ap - t[:, :, None] * ab[None, :, :]
        d = np.sqrt(np.einsum("nmk,nmk->nm", gap, gap)).min(axis=1)
        # even-odd rule: a rightward ray from p crosses the boundary an odd number of times iff p is inside
        ya, yb = a[None, :, 1], b[None, :, 1]
        py = p[:, 1:2]
        spans = (ya > py) != (yb > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            cross_x = a[None, :, 0] + (py - ya) * (ab[None, :, 0] / (yb - ya))
        inside = np.count_nonzero(spans & (p[:, 0:1] < cross_x), axis=1) % 2 == 1
        return np.where(inside, 0.0, d)

    def clearance(
        self, points: np.ndarray, pose: tuple[float, float, float] = (0.0, 0.0, 0.0), cap: float = FAR
    ) -> float:
        """The least distance from the placed footprint to any of ``points``, at most ``cap`` [m]."""
        near = self._near(points, pose[:2], 0.0, cap)
        return min(cap, self.least(_into(near, pose))) if len(near) else cap

    def motion_clearance(
        self, points: np.ndarray, v: float, omega: float, duration: float, cap: float = FAR
    ) -> float:
        """A lower bound on the least distance from the footprint to ``points`` while it drives the
        constant command (v [m/s], omega [rad/s]) from the origin for ``duration`` [s]: the least sampled
        distance less half the most any footprint point moves between samples (see the module docstring), at
        most ``cap`` (the points farther than that from every placed footprint are not looked at)."""
        length, turn = abs(v) * duration, abs(omega) * duration
        n = max(1, math.ceil((length + self.reach * turn) / self.resolution))
        near = self._near(points, (0.0, 0.0), length, cap)
        if not len(near):
            return cap
        poses = _arc(v, omega, np.linspace(0.0, duration, n + 1))
        step = (length + self.reach * turn) / n
        # every point in every sampled pose's frame, one call: (poses x points) rows
        c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
        dx, dy = near[None, :, 0] - poses[:, 0:1], near[None, :, 1] - poses[:, 1:2]
        local = np.column_stack([(c * dx + s * dy).ravel(), (-s * dx + c * dy).ravel()])
        return min(cap, self.least(local) - step / 2)

    def clearance_after(
        self, points: np.ndarray, v: float, omega: float, duration: float, cap: float = FAR
    ) -> float:
        """The footprint's distance to ``points`` (at most ``cap``) where the constant command (v [m/s],
        omega [rad/s]) held for ``duration`` [s] from the origin leaves it: exact, at that pose only."""
        return self.clearance(after(points, v, omega, duration), cap=cap)

    def least(self, local: np.ndarray) -> float:
        """The least distance from the footprint at the origin to any of the (robot-frame, non-empty)
        points ``local`` [m]: :meth:`distance`'s least, computed for the points that can attain it only.

        A point at distance c from the origin is at least c - r_out from F (F lies in the disc r_out) and,
        when F holds the disc r_in about the origin, at most max(0, c - r_in) (its segment to the origin
        leaves F within c - r_in of it). So with c_min the least c, no point farther than
        max(0, c_min - r_in) + r_out can be the nearest, and the least over the others is the same number,
        to the bit (each point's distance is computed as :meth:`distance` computes it)."""
        if self.inner > 0.0 and len(local) > 1:
            c = np.hypot(local[:, 0], local[:, 1])
            bound = max(0.0, float(c.min()) - self.inner) + self.reach + PRUNE_SLACK
            local = local[c <= bound]
        return float(self.distance(local).min())

    def turn_clear(self, points: np.ndarray, turn: float, margin: float) -> bool:
        """Whether the footprint turned in place by ``turn`` [rad] (either sign) keeps ``margin`` from every
        point all the way."""
        return self.motion_clearance(points, 0.0, turn, 1.0) >= margin

    def _near(self, points: np.ndarray, centre, travel: float, cap: float) -> np.ndarray:
        """The points that a footprint placed within ``travel`` of ``centre`` could come within ``cap`` of."""
        pts = np.asarray(points, float).reshape(-1, 2)
        if not len(pts):
            return pts
        d = np.hypot(pts[:, 0] - centre[0], pts[:, 1] - centre[1])
        return pts[d <= self.reach + travel + cap]


def _into(points: np.ndarray, pose) -> np.ndarray:
    """``points`` in the frame of a footprint placed at ``pose``."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    dx, dy = points[:, 0] - x, points[:, 1] - y
    return np.column_stack([c * dx + s * dy, -s * dx + c * dy])


def after(points: np.ndarray, v: float, omega: float, duration: float) -> np.ndarray:
    """Robot-frame ``points`` in the frame the robot reaches from the origin by the command (v, omega) held
    for ``duration`` [s]."""
    x, y, th = _arc(v, omega, np.array([duration]))[0]
    return _into(np.asarray(points, float).reshape(-1, 2), (float(x), float(y), float(th)))


def _arc(v: float, omega: float, s: np.ndarray) -> np.ndarray:
    """The poses (x, y, theta) reached from the origin by the command (v, omega) after times ``s``."""
    th = omega * s
    if abs(omega) < 1e-9:
        return np.column_stack([v * s, np.zeros_like(s), th])
    r = v / omega
    return np.column_stack([r * np.sin(th), r * (1 - np.cos(th)), th])
