"""Executing a footprint robot's plan in (x, y, theta): rotate in place in the planned direction, drive
straight holding the segment's heading.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class TrackerConfig:
    """Tunables of :class:`MotionTracker`, the executor of rotate-in-place and drive-straight motions."""

    cruise: float = 0.4
    """Cruise speed on a straight drive [m/s]: :data:`CRUISE_SHARE` of qfree's disc's top speed."""
    max_accel: float = 0.5
    """Speed-up limit [m/s^2]."""
    approach_gain: float = 1.5
    """Speed per metre still to drive, near a drive's end [1/s] (with ``dt`` < 1/gain it never overshoots)."""
    min_speed: float = 0.02
    """Least speed while a drive is not done [m/s]."""
    end_tolerance: float = 0.005
    """A drive is done within this distance of its end, along its line [m]."""
    turn_speed: float = 0.8
    """Turn rate of a rotation in place [rad/s] (slow: a fast spin slips the wheels off the spot)."""
    turn_gain: float = 2.0
    """Turn rate per radian still to turn, near a rotation's end [1/s]."""
    min_turn: float = 0.04
    """Least turn rate while a rotation is not done [rad/s]."""
    heading_tolerance: float = 0.01
    """A rotation is done within this heading error [rad] (well inside a 72-slice plan's 0.044 rad
    half-slice)."""
    heading_gain: float = 3.0
    """On a drive, turn rate per radian of heading error [1/s]."""
    lateral_gain: float = 2.0
    """On a drive, the heading aimed at leans back toward the line by this much per metre off it [rad/m]."""
    max_lean: float = 0.015
    """... but never more than this off the segment's heading [rad] (the slice's heading interval holds the
    motion only so far)."""

    brake: float | None = None
    """Where set, a drive's end is also approached as a robot braking at this rate does (the speed
    sqrt(2 brake d) at d still to drive, never more than half of d a control period), not by
    ``approach_gain`` alone [m/s^2]."""
    turn_brake: float | None = None
    """... and a rotation's end likewise, at this rate [rad/s^2]."""

    @classmethod
    def for_robot(
        cls, max_speed: float, max_accel: float | None, max_omega: float | None = None
    ) -> TrackerConfig:
        """The defaults for a robot with this top speed and acceleration limit (None: the default's): it
        cruises at :data:`CRUISE_SHARE` of its top speed (qfree's disc, and a robot with no acceleration
        limit: exactly the defaults). A robot with an acceleration limit speeds up at it, or at :data:`GRIP`
        if that is less, brakes to a drive's end at half that, and turns in place at half its top turn rate
        (at least the default's), braking to the rotation's end at twice that rate per second."""
        if max_accel is None:
            return cls(cruise=CRUISE_SHARE * max_speed, max_accel=cls().max_accel)
        accel = min(max_accel, GRIP)
        turn = cls().turn_speed if max_omega is None else max(cls().turn_speed, 0.5 * max_omega)
        return cls(
            cruise=CRUISE_SHARE * max_speed,
            max_accel=accel,
            brake=accel / 2,
            turn_speed=turn,
            turn_brake=2 * turn,
        )


GRIP = 4.0
"""A robot is sped up no faster than this [m/s^2] (the footprint guard's and the plan tracker's rate). The
simulated Jackal at rest, commanded its top speed at once (its 20 m/s^2), slid 21 mm sideways in the first
0.1 s and 108 mm in 0.6 s; raised 0.4 m/s a step (this rate), 0.6 mm and 9 mm (``python
scripts/measure_grip.py --robot jackal``): the arcs the checks assume it drives are the ones it drives."""
CRUISE_SHARE = 0.8
"""A drive cruises at this share of the robot's top speed: the rest is the heading correction's, the
wheel on the outside of a turn going faster than the axle's midpoint [-]."""


@dataclass
class MotionCommand:
    v: float
    omega: float
    done: bool
    """Every motion is done (v and omega are 0)."""


class MotionTracker:
    """Executes a footprint plan's motions (:class:`planner.rotation.Motion`): a rotation turns in place to
    its heading, in its planned direction, until within ``heading_tolerance``; a drive holds the segment's
    heading (leaning back toward its line by at most ``max_lean``) at a speed that ramps up and slows to the
    end, until within ``end_tolerance`` of the end along the line. Call :meth:`step` at the control rate."""

    def __init__(self, start, motions, config: TrackerConfig = TrackerConfig()) -> None:
        self.cfg = config
        self.motions = list(motions)
        self.index = 0
        self.v = 0.0
        self.origin = (float(start[0]), float(start[1]))
        """Where the current drive starts (the previous motion's end)."""
        self.max_lateral = 0.0
        """The largest distance off a drive's line so far [m]."""

    @property
    def done(self) -> bool:
        return self.index >= len(self.motions)

    def _advance(self) -> None:
        m = self.motions[self.index]
        self.origin = (m.x, m.y)
        self.index += 1
        self.v = 0.0

    def step(self, pose, dt: float) -> MotionCommand:
        c = self.cfg
        x, y, th = (float(q) for q in pose)
        while not self.done:
            m = self.motions[self.index]
            if m.kind == "rotate":
                # the error the planned direction still has to turn; a small overshoot turns back
                turn = 1.0 if m.turn >= 0 else -1.0
                err = turn * (((turn * (m.theta - th) + 0.5) % (2 * math.pi)) - 0.5)
                if abs(err) <= c.heading_tolerance:
                    self._advance()
                    continue
                rate = c.turn_gain * abs(err)
                if c.turn_brake is not None:
                    rate = max(rate, min(math.sqrt(2 * c.turn_brake * abs(err)), 0.5 * abs(err) / dt))
                omega = math.copysign(min(c.turn_speed, max(c.min_turn, rate)), err)
                return MotionCommand(0.0, omega, False)
            ox, oy = self.origin
            ux, uy = math.cos(m.theta), math.sin(m.theta)
            length = (m.x - ox) * ux + (m.y - oy) * uy
            along = (x - ox) * ux + (y - oy) * uy
            lateral = -(x - ox) * uy + (y - oy) * ux  # left of the line positive
            self.max_lateral = max(self.max_lateral, abs(lateral))
            remaining = length - along
            if remaining <= c.end_tolerance:
                self._advance()
                continue
            approach = c.approach_gain * remaining
            if c.brake is not None:
                approach = max(approach, min(math.sqrt(2 * c.brake * remaining), 0.5 * remaining / dt))
            v = min(c.cruise, self.v + c.max_accel * dt, max(c.min_speed, approach))
            lean = max(-c.max_lean, min(c.max_lean, -c.lateral_gain * lateral))
            herr = math.atan2(math.sin(m.theta + lean - th), math.cos(m.theta + lean - th))
            omega = c.heading_gain * herr
            self.v = v
            return MotionCommand(v, omega, False)
        return MotionCommand(0.0, 0.0, True)
