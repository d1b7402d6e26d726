"""One lidar observation, read once: returns, the scan polygon, boundaries, corridor tests, free lengths.

A :class:`Scan` is built per observation and never changes; every reactive agent's decision reads it. Its
parts are computed on first use and kept (``functools.cached_property``), so an agent that asks twice pays
once.

Boundaries are defined once, here (:attr:`Scan.boundaries`): two returns closer together than the robot
passes between (its width plus ``pass_margin`` each side) lie on one boundary, and so, transitively, do
their neighbours. That is the C-space reading of the scan: the robot cannot pass between them, so for it
they are one obstacle (the Bug bounds of ``qfree compare`` count obstacles the same way).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from sim.agents.work import count

if TYPE_CHECKING:
    from sim.agents.config import AgentConfig

LOST_MARGIN = 0.2
"""A ray that saw nothing is not trusted to be free this near the sensor's reach [m]."""


@dataclass(frozen=True, slots=True)
class ScanConfig:
    """How a scan is read: what the robot passes between, how its polygon is joined, when a goal is near."""

    pass_margin: float = 0.08
    """Clearance each side the robot keeps when it passes between two boundaries [m]."""
    spacing: float = 0.08
    """Neighbouring lidar returns are joined into the scan polygon with points this dense [m]."""
    goal_reach: float = 1.0
    """A goal this near, with a straight line to it that the body fits along, is driven to directly [m]."""


def wrap(a: float) -> float:
    """An angle in [-pi, pi]."""
    return math.atan2(math.sin(a), math.cos(a))


def in_corridor(pts: np.ndarray, bearing: float, length: float, half: float) -> np.ndarray:
    """Which robot-frame points lie in the corridor of half-width ``half`` from the centre along ``bearing``,
    within ``length`` of the centre."""
    c, s = math.cos(bearing), math.sin(bearing)
    along = pts[:, 0] * c + pts[:, 1] * s
    across = -pts[:, 0] * s + pts[:, 1] * c
    return (along > 0) & (along < length) & (np.abs(across) < half)


def free_length(pts: np.ndarray, dirs: np.ndarray, half: float, range_max: float) -> np.ndarray:
    """How far a body of half-width ``half`` moves from the centre along each robot-frame direction before it
    touches one of ``pts`` (at most the sensor's reach less ``half``)."""
    reach = range_max - half
    if not len(pts):
        return np.full(len(dirs), reach)
    c, s = np.cos(dirs)[:, None], np.sin(dirs)[:, None]
    along = pts[:, 0][None, :] * c + pts[:, 1][None, :] * s
    across = -pts[:, 0][None, :] * s + pts[:, 1][None, :] * c
    inside = np.abs(across) < half
    contact = along - np.sqrt(np.clip(half * half - across * across, 0.0, None))
    contact = np.where(inside & (along > -half), np.maximum(contact, 0.0), np.inf)
    return np.minimum(contact.min(axis=1), reach)


@dataclass(frozen=True)
class Scan:
    """One observation as a reactive agent reads it. Robot-frame points unless a name says world."""

    ranges: np.ndarray
    """Lidar ranges [m]; a ray that saw nothing reads ``range_max``."""
    angles: np.ndarray
    """Ray bearings in the robot frame [rad]."""
    pose: tuple[float, float, float]
    """Odometry (x, y, theta) [m, m, rad]."""
    goal_distance: float
    goal_bearing: float
    """Goal distance [m] and bearing in the robot frame [rad]."""
    speed: float
    """Measured forward speed [m/s]."""
    cfg: AgentConfig

    @classmethod
    def of(cls, obs: dict, cfg: AgentConfig) -> Scan:
        x, y, th = (float(q) for q in obs["pose"])
        ranges = np.asarray(obs["lidar"], float)
        count("rays", len(ranges))
        return cls(
            ranges,
            np.asarray(cfg.body.angles, float),
            (x, y, th),
            float(obs["goal"][0]),
            float(obs["goal"][1]),
            float(obs["twist"][0]),
            cfg,
        )

    # ---- returns

    @property
    def position(self) -> np.ndarray:
        return np.array(self.pose[:2])

    @cached_property
    def hit(self) -> np.ndarray:
        """Which rays returned something."""
        return self.ranges < self.cfg.body.range_max - 1e-6

    @cached_property
    def trusted(self) -> np.ndarray:
        """How far each ray is known to be free [m]: to its return; a ray that saw nothing may have lost
        its return (lidar dropout), so it is trusted only as far as a neighbour that saw something, and
        never into the sensor's last ``LOST_MARGIN`` (where a neighbour may see nothing for real)."""
        seen = np.where(self.hit, self.ranges, np.inf)
        beside = np.minimum(np.roll(seen, 1), np.roll(seen, -1))
        return np.where(self.hit, self.ranges, np.minimum(self.ranges - LOST_MARGIN, beside))

    def returns(self, r: np.ndarray | None = None) -> np.ndarray:
        """Every ray's return point (or the point at range ``r`` along each ray), from the lidar's mount."""
        r = self.ranges if r is None else r
        out = np.column_stack([r * np.cos(self.angles), r * np.sin(self.angles)])
        mount = self.cfg.body.lidar_mount
        return out if mount == (0.0, 0.0) else out + np.asarray(mount, float)

    @property
    def origin(self) -> tuple[float, float]:
        """The lidar's origin, world frame."""
        mount = self.cfg.body.lidar_mount
        if mount == (0.0, 0.0):
            return self.pose[:2]
        ((x, y),) = self.to_world(np.array([mount], float))
        return (float(x), float(y))

    @cached_property
    def xy(self) -> np.ndarray:
        """Every ray's return point."""
        return self.returns()

    def to_world(self, pts: np.ndarray) -> np.ndarray:
        x, y, th = self.pose
        c, s = math.cos(th), math.sin(th)
        return np.column_stack([x + c * pts[:, 0] - s * pts[:, 1], y + s * pts[:, 0] + c * pts[:, 1]])

    @cached_property
    def world(self) -> np.ndarray:
        """Every ray's return point, world frame."""
        return self.to_world(self.xy)

    @cached_property
    def all_round(self) -> bool:
        """The rays look all round (the last one's neighbour is the first), not over a narrower field."""
        a = self.angles
        if len(a) < 2:
            return False
        return bool(a[-1] - a[0] + (a[1] - a[0]) >= 2 * math.pi - 1e-6)

    @cached_property
    def bearings(self) -> np.ndarray:
        """Ray bearings wrapped to [-pi, pi]."""
        return np.arctan2(np.sin(self.angles), np.cos(self.angles))

    # ---- the scan polygon

    @cached_property
    def points(self) -> np.ndarray:
        """The sensed boundary: lidar returns, joined where neighbouring rays both hit.

        Neighbouring returns are read as one boundary (the scan polygon): a gap between them that no ray
        passed through is not known to be free. A passable gap (wider than the robot) is crossed by a ray
        anywhere within the sensor's range, so joining never closes one; joining does stop a corridor test
        from slipping between sparse returns on a wall seen at a grazing angle.
        """
        return self.joined(self.hit)

    @cached_property
    def sensed(self) -> np.ndarray:
        """:attr:`points` with the last ray joined to the first only where they are neighbours (a lidar that
        looks all round): what a check of the body against what is there reads. (:attr:`points`, which the
        agents' decisions read, closes a narrower field's blind sector with the line between its edges.)"""
        return self.joined(self.hit, wrap=self.all_round)

    def joined(self, hit: np.ndarray, wrap: bool = True) -> np.ndarray:
        """:attr:`points` of the rays in ``hit`` only (a subset of :attr:`hit`): an agent that sets some
        returns apart, a moving obstacle's, reads the rest with this."""
        xy = self.xy
        nxt = np.concatenate((xy[1:], xy[:1]))  # the next ray's point (np.roll's, without its overhead)
        joined = hit & np.concatenate((hit[1:], hit[:1]))
        if not wrap:  # the last ray and the first are the field's two edges: not neighbours
            joined[-1] = False
        count = np.where(joined, np.ceil(np.hypot(*(nxt - xy).T) / self.cfg.scan.spacing), 1).astype(int)
        count[~hit] = 0
        idx = np.repeat(np.arange(len(xy)), count)
        frac = np.arange(len(idx)) - np.repeat(np.cumsum(count) - count, count)
        frac = frac / np.repeat(np.maximum(count, 1), count)
        return xy[idx] + frac[:, None] * (nxt[idx] - xy[idx])

    def corridor_free(self, bearing: float, length: float, half: float | None = None) -> bool:
        """No sensed point in the corridor of half-width ``half`` (default: the side clearance) from the
        centre along ``bearing`` for ``length``."""
        pts = self.points
        if not len(pts):
            return True
        half = self.cfg.side_clearance if half is None else half
        return not np.any(in_corridor(pts, bearing, length, half))

    def clear_after(self, bearing: float, ahead: float) -> bool:
        """Whether the body, moved ``ahead`` along ``bearing``, keeps ``body_margin`` from every sensed
        point."""
        pts = self.points
        if not len(pts):
            return True
        c = np.array([ahead * math.cos(bearing), ahead * math.sin(bearing)])
        return bool(np.min(np.hypot(*(pts - c).T)) >= self.cfg.body.radius + self.cfg.motion.body_margin)

    def free_length(self, dirs: np.ndarray, half: float) -> np.ndarray:
        """:func:`free_length` of the scan polygon along robot-frame ``dirs``."""
        count("free_pairs", len(dirs) * len(self.points))
        return free_length(self.points, dirs, half, self.cfg.body.range_max)

    def blocking_point(self) -> np.ndarray | None:
        """The nearest sensed point (world) in the robot-wide corridor toward the goal: the obstacle hit."""
        pts = self.points
        if not len(pts):
            return None
        inside = np.flatnonzero(
            in_corridor(pts, self.goal_bearing, self.goal_distance, self.cfg.side_clearance)
        )
        if not len(inside):
            return None
        return self.to_world(pts[inside[np.argmin(np.hypot(*pts[inside].T))]][None, :])[0]

    # ---- boundaries

    @cached_property
    def boundaries(self) -> np.ndarray:
        """Each ray's boundary label; ``-1`` for a ray that saw nothing (see the module docstring)."""
        labels = np.full(len(self.ranges), -1)
        idx = np.flatnonzero(self.hit)
        if not len(idx):
            return labels
        xy = self.xy[idx]
        from sim.agents import _boundary_kernel

        if len(xy) <= DENSE_UP_TO or not _boundary_kernel.fits(xy, self.cfg.passing):
            near = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1)) < self.cfg.passing
            labels[idx] = least_in_component(near)
            return labels
        from planner import compiled

        compiled.announce("sim.agents._boundary_kernel", "a long scan's boundaries")
        labels[idx] = _boundary_kernel.components(
            np.ascontiguousarray(xy, np.float64), float(self.cfg.passing)
        )
        return labels

    def nearest_return(self, point: np.ndarray) -> tuple[int, float]:
        """The ray whose return lies nearest the world ``point``, and that distance [m] (inf without
        returns)."""
        gap = np.where(self.hit, np.hypot(*(self.world - point).T), np.inf)
        k = int(np.argmin(gap))
        return k, float(gap[k])

    def boundary_of(self, ray: int) -> np.ndarray:
        """Which rays returned points of the boundary that ray ``ray``'s return lies on."""
        labels = self.boundaries
        return labels == labels[ray] if labels[ray] >= 0 else np.zeros(len(labels), bool)

    # ---- the goal

    def goal_in_reach(self) -> bool:
        """The goal is near (``goal_reach``) and the body fits all the way to it in a straight line.

        The Bug algorithms are stated for a point robot; this one keeps ``follow_distance`` from
        boundaries, so a goal closer than that to an obstacle would lie off every path it follows.
        """
        d, b = self.goal_distance, self.goal_bearing
        return d < self.cfg.scan.goal_reach and self.corridor_free(
            b, d, half=self.cfg.body.radius + self.cfg.motion.body_margin
        )

    def blocked_ahead(self) -> bool:
        """Something in the way to the goal, short of it, within the following distance."""
        if self.goal_in_reach():
            return False
        d, b = self.goal_distance, self.goal_bearing
        return not self.corridor_free(b, min(d, self.cfg.follow.follow_distance + self.cfg.scan.pass_margin))


DENSE_UP_TO = 200
"""Up to this many returns the boundaries are labelled from the dense distance matrix; beyond, by the
compiled cell hash of :mod:`sim.agents._boundary_kernel` (the same pairs, so the same labels) [-]."""


def least_in_component(near: np.ndarray) -> np.ndarray:
    """For each node of the symmetric, reflexive relation ``near`` (n x n booleans), the least node of its
    connected component.

    Labels start as the nodes themselves; each round takes the least label among a node's neighbours, then
    jumps to its label's label (which lies in the same component and is no greater). A round that changes
    nothing leaves every label no greater than its neighbours', so constant on a component: its least node,
    whose label never moves. The jump halves a chain's remaining length, so a chain of n needs about
    log2(n) rounds rather than n.
    """
    n = len(near)
    lab = np.arange(n)
    while True:
        new = np.where(near, lab[None, :], n).min(axis=1)
        new = new[new]
        if np.array_equal(new, lab):
            return lab
        lab = new
