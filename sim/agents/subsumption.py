"""A subsumption agent (Brooks 1986): layers of behaviours, the higher ones subsuming the lower.

Each layer is a small module that reads the scan and proposes a command, or nothing. Brooks' two ways for a
higher layer to subsume a lower one are both here:

- **suppression** (a node on an output line): when a higher layer proposes a command it replaces the lower
  layer's on the way to the motors;
- **inhibition** (a node on a line, without a replacement): a layer silences a line, and nothing flows.

The layers, from the bottom:

0. ``avoid``: ``runaway`` turns away from the nearest return within ``danger`` (the reflex of the bottom
   level), and ``collide`` *inhibits* forward motion of whatever command reaches the motors when the body
   would come within ``body_margin`` of a return in the next step (it sits last, so no layer can override it);
1. ``follow``: when the way to the goal is blocked, keeps the blocking boundary on the right at
   ``follow_distance`` (a :class:`~sim.agents.follower.BoundaryFollower`) and *suppresses* ``runaway``;
2. ``seek``: when the corridor toward the goal is free, heads for it and *suppresses* ``follow``; while
   ``follow`` has followed for less than ``leave_after`` it *inhibits* ``seek`` (a boundary is not left
   the moment it is met).

Nothing plans and nothing is remembered beyond the follower's boundary point and how far it has followed: the
agent behaves like Bug0 and loops in the same traps, which it reports as Bug0 does (a second hit within
``hit_repeat`` of an earlier one).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.agents.base import AgentBase, Given, register
from sim.agents.follower import BoundaryFollower
from sim.agents.motion import to_goal
from sim.agents.scan import Scan
from sim.constants import Outcome

DANGER = 0.3
"""Returns nearer than this to the centre make ``runaway`` turn away [m]."""


@dataclass(frozen=True, slots=True)
class Command:
    v: float
    omega: float
    source: str


class Runaway:
    """Layer 0: turn away from the nearest return inside ``DANGER``."""

    def propose(self, scan: Scan) -> Command | None:
        if not scan.hit.any() or float(scan.ranges.min()) >= DANGER:
            return None
        k = int(np.argmin(scan.ranges))
        away = scan.bearings[k] + math.pi
        away = math.atan2(math.sin(away), math.cos(away))
        return Command(0.05 * max(0.0, math.cos(away)), scan.cfg.steer_gain * away, "runaway")


class Follow:
    """Layer 1: follow the boundary in the way to the goal, on the right hand."""

    def __init__(self) -> None:
        self.follower = BoundaryFollower()
        self.active = False
        self.followed = 0.0

    def propose(self, scan: Scan, hits: list) -> Command | None:
        c = scan.cfg
        if not self.active:
            if not scan.blocked_ahead():
                return None
            p = scan.position
            hits.append((float(p[0]), float(p[1])))
            self.active, self.followed = True, 0.0
            self.follower.start(scan.blocking_point())
        self.followed += abs(scan.speed) * c.dt
        v, omega = self.follower.step(scan, "right")
        return Command(v, omega, "follow")


class Seek:
    """Layer 2: head for the goal while the corridor to it is free."""

    def propose(self, scan: Scan) -> Command | None:
        c = scan.cfg
        d, b = scan.goal_distance, scan.goal_bearing
        if scan.goal_in_reach() or scan.corridor_free(b, min(d, c.follow_distance + 0.3)):
            v, omega = to_goal(scan)
            return Command(v, omega, "seek")
        return None


@register("subsumption", order=45)
class Subsumption(AgentBase):
    """Subsumption (Brooks 1986): avoid < follow < seek, by suppression and inhibition."""

    def reset(self, obs: dict, given: Given) -> None:
        super().reset(obs, given)
        self.runaway, self.follow, self.seek = Runaway(), Follow(), Seek()
        self.walked = self.follow.follower.walked
        self.sources: dict[str, int] = {}

    def act(self, obs: dict) -> np.ndarray:
        c = self.cfg
        scan = Scan.of(obs, c)
        out = self.runaway.propose(scan)  # layer 0
        hits = len(self.hits)
        follow = self.follow.propose(scan, self.hits)  # layer 1
        if len(self.hits) > hits and any(math.dist(self.hits[-1], h) < c.hit_repeat for h in self.hits[:-1]):
            self.status = Outcome.LOOP  # met the same boundary point again: the Bug0 trap
        if follow is not None:
            out = follow  # suppression: follow replaces runaway
        inhibited = self.follow.active and self.follow.followed <= c.leave_after
        seek = None if inhibited else self.seek.propose(scan)  # layer 2 (inhibited just after a hit)
        if seek is not None:
            out = seek  # suppression: seek replaces follow
            self.follow.active = False
        if out is None:
            out = Command(c.cruise, 0.0, "forward")
        v = out.v
        if not scan.clear_after(0.0, max(v, 0.0) * c.dt + c.body_margin):  # collide inhibits forward motion
            v = 0.0
        self.sources[out.source] = self.sources.get(out.source, 0) + 1
        return self.action(v, out.omega)

    def stats(self) -> dict:
        """Control steps won by each behaviour (``runaway``, ``follow``, ``seek``, ``forward``)."""
        return {"behaviours": dict(sorted(self.sources.items()))}
