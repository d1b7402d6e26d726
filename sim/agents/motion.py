"""Motion primitives of the reactive agents: each returns (v [m/s], omega [rad/s]) from a :class:`Scan`."""

from __future__ import annotations

import math

import numpy as np

from sim.agents.scan import Scan, wrap


def drive_toward(scan: Scan, bearing: float, distance: float) -> tuple[float, float]:
    """Head for a point at robot-frame ``bearing`` and ``distance``: turn toward it, speed falling with the
    heading error and over the last ``approach`` metres."""
    c = scan.cfg
    v = c.cruise * max(0.0, math.cos(bearing)) ** 2 * min(1.0, distance / c.approach + 0.2)
    return v, c.heading_gain * bearing


def to_goal(scan: Scan) -> tuple[float, float]:
    """Head for the goal."""
    return drive_toward(scan, scan.goal_bearing, scan.goal_distance)


def head(scan: Scan, bearing: float) -> tuple[float, float]:
    """Head along robot-frame ``bearing`` at cruise speed (slowed by the heading error only)."""
    c = scan.cfg
    return c.cruise * max(0.0, math.cos(bearing)) ** 2, c.heading_gain * bearing


def steer(scan: Scan, heading: float) -> tuple[float, float]:
    """Drive toward the robot-frame ``heading``, or the nearest heading to it along which the body keeps
    clear of every sensed point; turn in place if there is none. The robot moves only if its current
    heading is clear for the coming step."""
    c = scan.cfg
    for offset in np.arange(0.0, math.pi, 0.1):
        for h in (heading + offset, heading - offset) if offset else (heading,):
            if scan.clear_after(h, c.steer_ahead):
                h = wrap(h)
                v = c.cruise * max(0.0, math.cos(h)) ** 2
                if not scan.clear_after(0.0, v * c.dt + c.body_margin):
                    v = 0.0  # the robot moves along its current heading: turn first
                return v, c.steer_gain * h
    return 0.0, c.steer_gain * heading


def keep(scan: Scan, d: float, beta: float, target: float, sign: float) -> tuple[float, float]:
    """Steer along a boundary point at distance ``d`` and robot-frame bearing ``beta``, keeping it at
    ``target`` on the ``sign`` side (-1 right, +1 left)."""
    tangent = beta - sign * math.pi / 2
    err = d - target
    # toward the boundary when too far (up to straight at it), away when too near
    correction = max(-1.0, min(math.pi / 2, scan.cfg.follow_gain * err))
    return steer(scan, wrap(tangent + sign * correction))
