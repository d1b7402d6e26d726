"""The footprint guard: any agent drives a polygon robot, and no command it gives brings the footprint nearer
than ``body_margin`` to what the robot has sensed.

A reactive agent decides from its scan with the robot's own distances (its passing width from the
footprint's width, its boundary-following distance beyond the footprint's reach: :func:`body_relative`);
the guard then checks its command (v, omega), held for ``guard_horizon`` seconds, with the footprint's
collision checker (:class:`planner.checker.FootprintChecker`, a proof to within its resolution) against the
sensed points. A command that would come nearer than ``body_margin`` (or nearer than the robot already is,
where it already is) is replaced by its turn alone, the footprint swept over the turn checked the same way
(a rectangle's corners reach further than its sides); where that is blocked too, by the same turn on a
short arc backward or forward, else by backing or creeping straight, at ``guard_escape``, else by the turn
the other way round (in place or on the short arcs: the corner that blocked the turn swings away), of each
tier the clear one that keeps farthest; where none keeps the margin, the first that keeps :data:`WEDGED`
(1 cm); else by a stop. So a long robot turns in place only where its
corners swing clear, and the agent's own logic is unchanged. The ways out (the agent's own command first)
are checked at :data:`FINE`: a robot already inside the margin takes one that comes no nearer, to within
that resolution, than it is, and ends no nearer; never one nearer than :data:`CONTACT`.

A robot with acceleration limits (``Body.max_accel``) does not follow a new command at once: each command is
checked after its present motion (``obs["twist"]``) held for a control period, and the guard speeds it up
no faster than :data:`sim.control.tracker.GRIP`, the rate at which the simulated tyres hold it to the arcs
the checker assumes.

A lidar that does not look all round (a Jackal's 270 degrees) leaves a sector behind the robot unseen, and
a turn swings the rear corners into it: the guard keeps the points it sensed in the last ``guard_memory``
control steps (placed by the odometry) in the sector the lidar does not cover now, and checks against
those too. A point the lidar covers now is read from the scan only, so a moving obstacle leaves no trail.

The guard is the reactive layer of Nav2's collision monitor, and its checker is the footprint collision
checker every Nav2 controller uses; the agents' decisions are theirs, as they were for the disc.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from planner.checker import FootprintChecker, after
from planner.scene import DEFAULT_ROBOT_RADIUS
from sim.agents.base import believes_arrived, normalised, stopping_time
from sim.agents.scan import Scan
from sim.control.tracker import GRIP

if TYPE_CHECKING:
    from sim.agents.base import Agent, Given
    from sim.agents.config import AgentConfig


@dataclass(frozen=True, slots=True)
class GuardConfig:
    """How the footprint guard checks an agent's commands."""

    PREFIX = "guard_"

    horizon: float = 0.3
    """A command must keep the margin while it is held this long: three control steps at 10 Hz, or its
    stopping time (:func:`~sim.agents.base.stopping_time`) if that is longer [s]."""
    escape: float = 0.1
    """The speed of the guard's own way out when the agent's turn is blocked: a turn on a short arc back or
    forward, or straight back or forward [m/s]."""
    memory: int = 50
    """Control steps for which points sensed in a sector the lidar no longer covers are remembered [-]."""


def body_relative(cfg: AgentConfig, given: dict) -> dict:
    """The boundary-following distance of a footprint robot, measured beyond its reach (its circumscribed
    radius) by as much as the disc's is beyond the disc, so it turns anywhere on its track: the settings to
    add to ``given`` (a setting a sweep names is left as it is)."""
    fp = cfg.body.footprint
    if fp is None or "follow_distance" in given:
        return {}
    reach = FootprintChecker(fp).reach
    return {"follow_distance": cfg.follow.follow_distance - DEFAULT_ROBOT_RADIUS + reach}


WEDGED = 0.01
"""Where every way out would come nearer than ``body_margin`` (a long robot beside a wall, its corners
swinging in whichever way it turns), the guard takes the first that keeps this [m]: the checker's bound is a
proof, so the footprint still touches nothing."""
FINE = 0.002
"""The resolution the ways out are checked at: a motion's bound is its least sampled distance less half this,
where the control rate's checks use :data:`planner.checker.RESOLUTION` (1 cm, half of it lost), which
inside the margin no motion could pass, every bound below the clearance the robot has [m]."""
CONTACT = 0.005
"""No way out may come nearer than this (PyBullet reports contacts between convex shapes a few millimetres
apart, within its collision margin) [m]."""
LOOK = 0.3
"""The guard tells clearances apart up to this; the points farther from the footprint's motion are not
looked at [m]."""
REMEMBERED = 1.0
"""Points are remembered out to this beyond the footprint's reach: more than a held command travels (0.3 s
at 2 m/s, 0.6 m) plus :data:`LOOK` [m]."""


class FootprintGuard:
    """An agent (``inner``) driving a polygon robot, its commands checked against the footprint (see the
    module docstring)."""

    def __init__(self, inner: Agent, cfg: AgentConfig) -> None:
        self.inner = inner
        self.cfg = cfg
        self.name = inner.name
        self.checker = FootprintChecker(cfg.body.footprint)
        self.fine = FootprintChecker(cfg.body.footprint, resolution=FINE)
        """The same footprint checked at :data:`FINE`, for the guard's ways out (its bound loses less)."""
        self.pad = ray_gap(cfg.body.angles) * self.checker.reach
        """What a corner between two rays may reach beyond the line joining their returns, near the body:
        half the rays' spacing there (a right angle's corner; sharper ones reach further) [m]."""
        self.vetoes = 0
        """Commands the guard replaced by its own (a turn, an arc, a straight move or a stop) [-]."""
        self._blind = _blind_bins(np.asarray(cfg.body.angles, float))
        self._seen: deque[np.ndarray] = deque(maxlen=cfg.guard.memory if self._blind.any() else 0)

    @property
    def status(self):
        return self.inner.status

    @property
    def hits(self):
        return self.inner.hits

    @property
    def walked(self):
        return self.inner.walked

    def __getattr__(self, name: str):
        """What the episode reads of an agent (its ``plan``, ``waypoints``) is the agent's own."""
        if name == "inner":  # not set yet: no agent to ask
            raise AttributeError(name)
        return getattr(self.inner, name)

    def stats(self) -> dict:
        """The agent's own statistics and the guard's vetoes."""
        own = getattr(self.inner, "stats", None)
        return (dict(own()) if own is not None else {}) | {"guard_vetoes": self.vetoes}

    def arrived(self, obs: dict) -> bool:
        own = getattr(self.inner, "arrived", None)
        return bool(own(obs)) if own is not None else believes_arrived(obs, self.cfg.body)

    def reset(self, obs: dict, given: Given) -> None:
        self.inner.reset(obs, given)
        self._seen.clear()
        self.vetoes = 0

    def act(self, obs: dict) -> np.ndarray:
        action = np.asarray(self.inner.act(obs), np.float32)
        scan = Scan.of(obs, self.cfg)
        pts = np.vstack([scan.sensed, self._remembered(scan)])
        if self._seen.maxlen:
            close = scan.sensed[np.hypot(*scan.sensed.T) < self.checker.reach + REMEMBERED]
            self._seen.append(scan.to_world(close))
        body = self.cfg.body
        v, omega = float(action[0]) * body.max_speed, float(action[1]) * body.max_omega
        if body.max_accel is not None and body.max_accel > GRIP and "twist" in obs:
            now_v = float(obs["twist"][0])
            step = GRIP * body.dt
            if abs(v) > abs(now_v) + step:  # speeding up: no faster than the tyres hold
                v = math.copysign(abs(now_v) + step, v) if v * now_v >= 0 else math.copysign(step, v)
                action = normalised(v, omega, body)
        goal = self.cfg.motion.body_margin + self.pad
        now = self.checker.clearance(pts, cap=LOOK)
        horizon = max(self.cfg.guard.horizon, stopping_time(body, v))
        lag = self._lag(obs)
        if self._clearance(self.checker, pts, lag, v, omega, horizon) >= min(goal, now - 1e-9):
            return action
        self.vetoes += 1
        back = self.cfg.guard.escape
        tiers = (
            ((v, omega),),
            ((0.0, omega),),
            ((-back, omega), (back, omega)),
            ((-back, 0.0), (back, 0.0)),
            ((0.0, -omega),),
            ((-back, -omega), (back, -omega)),
        )
        fine = self.fine
        gap: dict[tuple[float, float], float] = {}  # each command's clearance, computed once

        def keeps(cmd: tuple[float, float], least: float) -> bool:
            if cmd not in gap:
                gap[cmd] = self._clearance(fine, pts, lag, *cmd, horizon)
            d = gap[cmd]
            if d >= least:
                return True
            # inside the margin already: no nearer than it is, to within the proof's own resolution, and
            # no nearer where the held command ends
            return (
                least == goal
                and now < goal
                and d >= max(now - fine.resolution, CONTACT + self.pad)
                and fine.clearance_after(
                    pts if lag is None else after(pts, *lag, body.dt), *cmd, horizon, LOOK
                )
                >= now - 1e-9
            )

        for least in (goal, WEDGED + self.pad):  # wedged: the first way out that keeps WEDGED
            for tier in tiers:
                free = [(gap[cmd], cmd) for cmd in tier if any(cmd) and keeps(cmd, least)]
                if free:
                    return normalised(*max(free)[1], body)
        return np.zeros(2, np.float32)

    def _lag(self, obs: dict) -> tuple[float, float] | None:
        """A robot with acceleration limits goes on as it moves (``obs["twist"]``) for a control period before
        a new command takes hold (its wheels ramp to it): that motion, or None for a robot that follows a
        command at once."""
        if self.cfg.body.max_accel is None or "twist" not in obs:
            return None
        v, omega = (float(q) for q in obs["twist"])
        return (v, omega) if (v or omega) else None

    def _clearance(self, checker, pts, lag, v: float, omega: float, horizon: float) -> float:
        """A lower bound on the footprint's clearance from ``pts`` over the command held for ``horizon``,
        after the lag (its present motion for a control period) where there is one."""
        if lag is None:
            return checker.motion_clearance(pts, v, omega, horizon, LOOK)
        first = checker.motion_clearance(pts, *lag, self.cfg.body.dt, LOOK)
        then = checker.motion_clearance(after(pts, *lag, self.cfg.body.dt), v, omega, horizon, LOOK)
        return min(first, then)

    def _remembered(self, scan: Scan) -> np.ndarray:
        """The points sensed in earlier steps (world) that lie, in the robot frame now, where no ray
        looks (bearings from the lidar's mount)."""
        if not self._seen:
            return np.empty((0, 2))
        x, y, th = scan.pose
        world = np.vstack(self._seen)
        c, s = math.cos(th), math.sin(th)
        dx, dy = world[:, 0] - x, world[:, 1] - y
        local = np.column_stack([c * dx + s * dy, -s * dx + c * dy])
        local = local[np.hypot(local[:, 0], local[:, 1]) < self.checker.reach + REMEMBERED]
        mx, my = self.cfg.body.lidar_mount  # the lidar looks from its mount
        bearing = np.arctan2(local[:, 1] - my, local[:, 0] - mx)
        bins = ((bearing + math.pi) / (2 * math.pi) * BINS).astype(int) % BINS
        return local[self._blind[bins]]


BINS = 720
"""The bearings round the robot, in half-degree bins, that the guard tells seen from unseen [-]."""


def ray_gap(angles) -> float:
    """tan of half the largest angle between neighbouring rays (over a narrower field than all round, its
    edges are not neighbours) [-]."""
    a = np.sort(np.asarray(angles, float))
    if len(a) < 2:
        return 1.0
    gaps = np.diff(a)
    if a[-1] - a[0] + gaps.min() >= 2 * math.pi - 1e-6:  # all round: the last ray's neighbour is the first
        gaps = np.append(gaps, 2 * math.pi - (a[-1] - a[0]))
    return math.tan(min(float(gaps.max()), math.pi / 2) / 2)


def _blind_bins(angles: np.ndarray) -> np.ndarray:
    """Which of :data:`BINS` bearing bins (from -pi) hold no ray within one and a half ray spacings: the
    sector the lidar does not look at."""
    if not len(angles):
        return np.ones(BINS, bool)
    a = np.sort(np.arctan2(np.sin(angles), np.cos(angles)))
    spacing = np.diff(np.concatenate([a, a[:1] + 2 * math.pi]))
    cover = 1.5 * float(np.min(spacing)) if len(a) > 1 else math.pi
    centres = -math.pi + (np.arange(BINS) + 0.5) * (2 * math.pi / BINS)
    gap = np.abs(np.arctan2(np.sin(centres[:, None] - a), np.cos(centres[:, None] - a))).min(axis=1)
    return gap > cover


def guarded(agent: Agent, cfg: AgentConfig) -> Agent:
    """``agent`` behind a :class:`FootprintGuard` when its body is a polygon, else itself."""
    return agent if cfg.body.footprint is None else FootprintGuard(agent, cfg)
