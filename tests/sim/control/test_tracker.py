"""The footprint plan's tracker: rotations and drives executed to their ends, at the robot's own rates."""

from __future__ import annotations

import math

import pytest

from planner.rotation import Motion
from sim.control.tracker import GRIP, MotionTracker, TrackerConfig
from sim.world.spec import PROFILES

DT = 0.1
PLAN = (
    Motion("rotate", 0.0, 0.0, 1.5, 1),
    Motion("drive", 0.0, 1.2, 1.5, 0),
    Motion("rotate", 0.0, 1.2, -0.2, -1),
    Motion("drive", 0.9, 1.02, -0.2, 0),
)


def drive(cfg: TrackerConfig, plan=PLAN, limit: int = 2000):
    """The plan tracked by a robot that does exactly what it is told (unicycle, exact pose): the time it took,
    the commands and the poses at each motion's end."""
    tracker = MotionTracker((0.0, 0.0), plan, cfg)
    x = y = th = 0.0
    commands, ends, done_at = [], [], None
    for k in range(limit):
        index = tracker.index
        cmd = tracker.step((x, y, th), DT)
        if tracker.index != index:
            ends.append((x, y, th))
        if cmd.done:
            done_at = k * DT
            break
        commands.append((cmd.v, cmd.omega))
        x += cmd.v * DT * math.cos(th)
        y += cmd.v * DT * math.sin(th)
        th += cmd.omega * DT
    return done_at, commands, ends


def test_a_robot_with_acceleration_limits_brakes_to_each_end_without_overshooting():
    """The Jackal's tracker: every rotation and drive ends within its tolerances, no speed above cruise,
    speeding up no faster than GRIP, braking no harder than twice its ``brake`` (the discrete profile's
    one-step lag), never driving past a drive's end."""
    spec = PROFILES["jackal"]
    cfg = TrackerConfig.for_robot(spec.limits.max_speed, spec.limits.max_accel, spec.limits.max_omega)
    assert cfg.max_accel == GRIP and cfg.brake == GRIP / 2 and cfg.turn_speed == spec.limits.max_omega / 2
    t, commands, ends = drive(cfg)
    assert t is not None
    for m, (x, y, th) in zip(PLAN, ends, strict=True):
        if m.kind == "rotate":
            assert abs(math.remainder(th - m.theta, math.tau)) <= cfg.heading_tolerance
        else:
            ux, uy = math.cos(m.theta), math.sin(m.theta)
            assert (m.x - x) * ux + (m.y - y) * uy == pytest.approx(0.0, abs=cfg.end_tolerance)
    speeds = [v for v, _ in commands]
    assert max(speeds) <= cfg.cruise + 1e-12 and min(speeds) >= 0.0
    for a, b in zip(speeds, speeds[1:], strict=False):
        assert b - a <= cfg.max_accel * DT + 1e-12
        assert a - b <= 2 * cfg.brake * DT + 1e-12 or b == 0.0
    assert max(abs(w) for _, w in commands) <= cfg.turn_speed + 1e-12


def test_the_jackal_tracks_a_plan_in_less_than_half_the_defaults_time():
    """The same two turns and two drives: the Jackal's tracker at its rates against the defaults (qfree's
    disc's, which slow to a drive's end by 1.5 per second and turn at 0.8 rad/s) at the same cruise."""
    spec = PROFILES["jackal"]
    fast = TrackerConfig.for_robot(spec.limits.max_speed, spec.limits.max_accel, spec.limits.max_omega)
    slow = TrackerConfig(cruise=fast.cruise, max_accel=fast.max_accel)
    t_fast, t_slow = drive(fast)[0], drive(slow)[0]
    assert t_fast < 0.5 * t_slow, (t_fast, t_slow)


def test_a_robot_without_acceleration_limits_keeps_the_defaults():
    assert TrackerConfig.for_robot(0.5, None, 4.0) == TrackerConfig(cruise=0.4)
    t, _, _ = drive(TrackerConfig())
    assert t is not None
