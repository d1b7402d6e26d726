"""Seeing what moves in a lidar scan, predicting it, and keeping out of its way.

A static world never puts a return where an earlier ray saw free space; a moving one does. The watch keeps
the last two seconds of scans and calls a return *moving* when at least two scans 0.3 to 2.0 s old saw its
place as free: its distance from that scan's origin was short, by ``0.1 m + d * gap``, of both rays that
bracket its bearing there (``d`` its distance, ``gap`` the angle between the two rays: a corner of a still
obstacle can stand that far proud of the chord between two rays), and it lay more than :data:`INSIDE` from
that scan's polygon's boundary, the returns joined in ray order (a wall seen at a grazing angle has far
returns on both sides of a near one; the polygon is star-shaped about the scan's origin, so a place the
bracketing rays saw free is inside it, and deep when it is that far from every edge). A ray that saw
nothing counts as free to the sensor's reach only where a neighbour saw nothing too (:attr:`Scan.trusted`):
a lost return is not free space.

Moving returns near each other (``CLUSTER`` m) are one mover; a mover is matched to a track by its
predicted centroid, and a track's velocity is the least-squares slope of its centroids over the last
``FIT`` sightings. :meth:`MoverWatch.evade` rolls the commanded (v, omega) forward ``HORIZON`` s at constant
command, against every tracked mover's returns moved at its velocity, and keeps the command if the body
stays ``KEEP`` m clear of them after ``GRACE`` s; otherwise it takes the nearest candidate command (slower,
stopped, reversing, turning) that does, never one that brings the body within ``body_margin`` of a still
return in the first ``STATIC_S`` s; with none it takes the one that stays farthest from the movers. That is a
velocity-obstacle test (Fiorini and Shiller 1998) over a sampled command set, as in the dynamic window
approach (Fox, Burgard and Thrun 1997).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import shapely

from sim.agents.scan import Scan

if TYPE_CHECKING:
    from sim.agents.config import AgentConfig

LAGS = (3, 20)
"""The scans that can testify that a place was free: 3 to 20 control steps old [steps]."""
WITNESSES = 2
"""Scans that must have seen a return's place free for it to be moving [-]."""
CLUSTER = 0.4
"""Moving returns closer than this are one mover [m]."""
MATCH = 0.6
"""A mover's centroid this near a track's predicted centroid continues that track [m]."""
FIT = 15
"""Sightings a track's velocity is fitted over [-]."""
FORGET_S = 0.6
"""A track not seen for this long is dropped [s]."""
INSIDE = 0.15
"""A moving return lies this deep inside an old scan polygon: a wall seen at a grazing angle puts far
returns on both sides of a near one, so the bracketing rays alone would call a still wall free [m]."""
MIN_RETURNS = 2
"""A cluster of fewer moving returns is not tracked: one return on a thin obstacle seen end-on, which older
scans' rays passed on both sides of, would look like a mover sliding along its edge [-]."""
MIN_SPEED = 0.08
"""A track slower than this is not confirmed: returns wrongly called moving (a small obstacle that fell
between the rays of older scans) stay where they are [m/s]."""
MIN_TRAVEL = 0.1
"""... and a track must have moved this far (at its fitted speed) over the sightings fitted: 2 cm of range
noise jitters a still cluster's centroid by as much over a few steps [m]."""
MAX_SPEED = 2.0
"""Fitted speeds are clipped to this (the scene format's limit for a moving obstacle) [m/s]."""
HORIZON = 2.0
GRACE = 0.2
KEEP = 0.15
STATIC_S = 1.0
"""Evasion: the roll-out's length, the part of it not judged (the body cannot turn away at once), the
clearance kept from a mover's returns beyond the body's radius [s, s, m], and how far ahead a candidate
is checked against still returns [s]."""


@dataclass(eq=False)
class Track:
    """One mover followed from scan to scan."""

    times: list[float] = field(default_factory=list)
    centroids: list[np.ndarray] = field(default_factory=list)
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    """Its returns when last seen (world) [m]."""
    confirmed: bool = False
    """:meth:`moved`: a mover (until then its returns are still)."""

    def velocity(self) -> np.ndarray:
        """Least-squares velocity of the last :data:`FIT` centroids (zero with fewer than three) [m/s]."""
        if len(self.times) < 3:
            return np.zeros(2)
        t = np.array(self.times[-FIT:])
        c = np.array(self.centroids[-FIT:])
        t = t - t.mean()
        u = (t[:, None] * (c - c.mean(axis=0))).sum(axis=0) / max(float((t * t).sum()), 1e-9)
        speed = float(np.hypot(*u))
        return u * (MAX_SPEED / speed) if speed > MAX_SPEED else u

    def moved(self) -> bool:
        """Seen three times or more, at :data:`MIN_SPEED` or more, over :data:`MIN_TRAVEL` or more."""
        if len(self.times) < 3:
            return False
        speed = float(np.hypot(*self.velocity()))
        span = self.times[-1] - self.times[max(0, len(self.times) - FIT)]
        return speed >= MIN_SPEED and speed * span >= MIN_TRAVEL

    def predicted(self, now: float) -> np.ndarray:
        """Its centroid now, if it kept its velocity since it was last seen."""
        return self.centroids[-1] + self.velocity() * (now - self.times[-1])


@dataclass(frozen=True)
class _Past:
    origin: np.ndarray
    """The lidar's origin, world frame: where its ranges are measured from (a mounted lidar's is not the
    axle's midpoint)."""
    heading: float
    ranges: np.ndarray
    outline: object
    """Its scan polygon's boundary (the returns joined in ray order), a prepared ring."""


def unicycle(pose: tuple[float, float, float], v: float, omega: float, times: np.ndarray) -> np.ndarray:
    """Positions at ``times`` of a body that holds (v, omega) from ``pose`` [m]."""
    x, y, th = pose
    if abs(omega) < 1e-6:
        return np.column_stack([x + v * times * math.cos(th), y + v * times * math.sin(th)])
    a = th + omega * times
    r = v / omega
    return np.column_stack([x + r * (np.sin(a) - math.sin(th)), y - r * (np.cos(a) - math.cos(th))])


class MoverWatch:
    """Finds moving returns in a stream of scans, tracks them, and vets commands against them."""

    def __init__(self, cfg: AgentConfig):
        self.cfg = cfg
        angles = np.mod(np.asarray(cfg.body.angles, float), 2 * math.pi)
        self.order = np.argsort(angles)
        self.sorted = angles[self.order]
        self.history: deque[_Past] = deque(maxlen=LAGS[1])
        self.tracks: list[Track] = []
        self.now = 0.0
        self.evasions = 0
        """Control steps on which :meth:`evade` changed the command."""
        self.movers_seen = 0
        """Tracks confirmed as movers."""

    def seen_free(self, pts: np.ndarray, past: _Past) -> np.ndarray:
        """Which world points ``past`` saw as free space (see the module docstring)."""
        return self.seen_free_by(pts, [past])[0]

    def seen_free_by(self, pts: np.ndarray, pasts: list[_Past]) -> np.ndarray:
        """:meth:`seen_free` for each of ``pasts`` (rows) at once: the same operations on stacked arrays."""
        origin = np.array([p.origin for p in pasts], float)
        heading = np.array([p.heading for p in pasts], float)
        dx, dy = pts[None, :, 0] - origin[:, 0:1], pts[None, :, 1] - origin[:, 1:2]
        d = np.hypot(dx, dy)
        b = np.mod(np.arctan2(dy, dx) - heading[:, None], 2 * math.pi)
        n = len(self.sorted)
        hi = np.searchsorted(self.sorted, b) % n
        lo = (hi - 1) % n
        gap = np.mod(self.sorted[hi] - self.sorted[lo], 2 * math.pi)
        r = np.array([p.ranges for p in pasts], float)[:, self.order]
        free = np.minimum(np.take_along_axis(r, lo, axis=1), np.take_along_axis(r, hi, axis=1))
        ahead = (d > self.cfg.body.radius) & (d < free - (0.1 + d * gap)) & (gap < 0.5)
        for row, past in zip(ahead, pasts, strict=True):  # the depth test for the points ahead only
            k = np.flatnonzero(row)
            row[k] = ~shapely.dwithin(past.outline, shapely.points(pts[k]), INSIDE)
        return ahead

    def observe(self, scan: Scan) -> np.ndarray:
        """Which rays returned a moving obstacle; updates the tracks. Call once per control step."""
        self.now += self.cfg.body.dt
        moving = np.zeros(len(scan.ranges), bool)
        hit = np.flatnonzero(scan.hit)
        old = list(self.history)[: max(0, len(self.history) - LAGS[0] + 1)]
        if len(hit) and len(old) >= WITNESSES:
            world = scan.world[hit]
            votes = np.count_nonzero(self.seen_free_by(world, old), axis=0)
            core = votes >= WITNESSES
            if core.any():  # and the returns next to them: the same body's face
                near = np.hypot(*(world[:, None, :] - world[None, core, :]).transpose(2, 0, 1)) < 0.25
                moving[hit[near.any(axis=1)]] = True
        trusted = scan.trusted
        outline = shapely.linearrings(scan.to_world(scan.returns(trusted)))  # rays in bearing order
        shapely.prepare(outline)
        self.history.append(_Past(np.asarray(scan.origin, float), scan.pose[2], trusted.copy(), outline))
        rays = np.flatnonzero(moving)
        confirmed = self._track(scan.world[rays])
        moving[:] = False
        moving[rays[confirmed]] = True
        return moving

    def _track(self, pts: np.ndarray) -> np.ndarray:
        """Continue or start tracks with the clusters of ``pts``; which points belong to a confirmed
        mover."""
        clusters: list[list[int]] = []
        left = list(range(len(pts)))
        while left:  # single-link clusters, seeded in ray order
            group = [left.pop(0)]
            grew = True
            while grew:
                grew = False
                for j in list(left):
                    if np.min(np.hypot(*(pts[group] - pts[j]).T)) < CLUSTER:
                        group.append(j)
                        left.remove(j)
                        grew = True
            clusters.append(group)
        confirmed = np.zeros(len(pts), bool)
        free = list(self.tracks)
        for group in clusters:
            if len(group) < MIN_RETURNS:
                continue
            c = pts[group]
            centroid = c.mean(axis=0)
            best = min(free, key=lambda t: float(np.hypot(*(t.predicted(self.now) - centroid))), default=None)
            if best is None or np.hypot(*(best.predicted(self.now) - centroid)) > MATCH:
                best = Track()
                self.tracks.append(best)
            else:
                free.remove(best)
            best.times.append(self.now)
            best.centroids.append(centroid)
            best.points = c
            if not best.confirmed and best.moved():
                best.confirmed = True
                self.movers_seen += 1
            confirmed[group] = best.confirmed
        self.tracks = [t for t in self.tracks if self.now - t.times[-1] < FORGET_S - 1e-9]
        return confirmed

    def evade(self, scan: Scan, v: float, omega: float, still: np.ndarray) -> tuple[float, float]:
        """The command to send instead of (v, omega): itself unless it runs into a tracked mover
        (``still``: the still returns, world frame)."""
        tracks = [t for t in self.tracks if t.confirmed]
        if not tracks:
            return v, omega
        c = self.cfg
        times = np.arange(1, int(round(HORIZON / c.body.dt)) + 1) * c.body.dt
        judged = times > GRACE + 1e-9
        movers = [
            (t.points[None, :, :] + (times + (self.now - t.times[-1]))[:, None, None] * t.velocity())
            for t in tracks
        ]
        ahead = np.concatenate(movers, axis=1)  # (time, point, xy)
        keep = c.body.radius + KEEP

        def mover_clearance(cv: float, cw: float) -> float:
            path = unicycle(scan.pose, cv, cw, times)
            gaps = np.hypot(*(ahead - path[:, None, :]).transpose(2, 0, 1)).min(axis=1)
            return float(gaps[judged].min())

        if mover_clearance(v, omega) >= keep:
            return v, omega
        wide = times <= STATIC_S + 1e-9

        def still_clear(cv: float, cw: float) -> bool:
            if not len(still) or (cv == 0.0 and cw == 0.0):
                return True
            path = unicycle(scan.pose, cv, cw, times[wide])
            near = np.hypot(*(still[None, :, :] - path[:, None, :]).transpose(2, 0, 1)).min()
            return bool(near >= c.body.radius + c.motion.body_margin)

        speeds = sorted(
            {
                v,
                0.5 * v,
                c.body.max_speed,
                0.5 * c.body.max_speed,
                0.0,
                -0.5 * c.body.max_speed,
                -c.body.max_speed,
            }
        )
        turns = sorted(
            {omega, 0.0, 0.5 * c.body.max_omega, -0.5 * c.body.max_omega, c.body.max_omega, -c.body.max_omega}
        )
        best, best_cost, fallback, fallback_gap = None, math.inf, (0.0, 0.0), -math.inf
        for cv in speeds:
            for cw in turns:
                if not still_clear(cv, cw):
                    continue
                gap = mover_clearance(cv, cw)
                if gap > fallback_gap:
                    fallback, fallback_gap = (cv, cw), gap
                cost = abs(cv - v) / c.body.max_speed + 0.5 * abs(cw - omega) / c.body.max_omega
                if gap >= keep and cost < best_cost:
                    best, best_cost = (cv, cw), cost
        self.evasions += 1
        return best if best is not None else fallback
