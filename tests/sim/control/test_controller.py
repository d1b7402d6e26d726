"""Regulated pure pursuit against a kinematic unicycle (no physics): the regulation rules hold."""

import math

import numpy as np
import pytest

from sim.control.pursuit import PlainPursuit, PursuitConfig, RegulatedPurePursuit, TrackedPath


def simulate(ctrl, pose, dt=1 / 30, steps=3000):
    x, y, th = pose
    log = []
    for _ in range(steps):
        cmd = ctrl.step((x, y, th), dt)
        log.append((x, y, th, cmd.v, cmd.omega, cmd.progress, cmd.blocked))
        if cmd.done:
            break
        th += cmd.omega * dt / 2
        x += cmd.v * math.cos(th) * dt
        y += cmd.v * math.sin(th) * dt
        th += cmd.omega * dt / 2
    return np.array(log, float), cmd


L_PATH = np.array([[0, 0], [4, 0], [4, 3], [1, 3]], float)


def test_reaches_the_goal_with_small_cross_track_error():
    ctrl = RegulatedPurePursuit(L_PATH)
    log, cmd = simulate(ctrl, (0.0, 0.0, 0.0))
    assert cmd.done
    assert math.hypot(log[-1, 0] - 1, log[-1, 1] - 3) <= ctrl.cfg.goal_tolerance
    path = TrackedPath(L_PATH)
    xtrack = max(path.distance(p) for p in log[:, :2])
    assert xtrack < 0.05


def test_progress_never_goes_backwards_and_speed_limits_hold():
    cfg = PursuitConfig()
    ctrl = RegulatedPurePursuit(L_PATH, cfg)
    log, _ = simulate(ctrl, (0.0, 0.0, 0.0))
    dt = 1 / 30
    assert np.all(np.diff(log[:, 5]) >= -1e-12)
    dv = np.diff(log[:, 3])
    assert dv.max() <= cfg.max_accel * dt + 1e-9 and dv.min() >= -cfg.max_decel * dt - 1e-9
    assert np.abs(np.diff(log[:, 4])).max() <= cfg.max_angular_accel * dt + 1e-9
    assert log[:, 3].max() <= cfg.max_speed + 1e-9


def test_rotates_in_place_when_the_path_is_behind():
    ctrl = RegulatedPurePursuit(L_PATH)
    log, cmd = simulate(ctrl, (0.0, 0.0, math.pi))
    first = log[:20]
    assert np.all(first[:, 3] == 0) and np.all(np.abs(first[1:, 4]) > 0)
    assert cmd.done


def test_slows_on_tight_curvature_and_near_the_goal():
    cfg = PursuitConfig()
    ctrl = RegulatedPurePursuit(L_PATH, cfg)
    log, _ = simulate(ctrl, (0.0, 0.0, 0.0))
    corner = np.hypot(log[:, 0] - 4, log[:, 1] - 0) < 0.15
    assert log[corner, 3].min() < 0.6 * cfg.max_speed
    end = np.hypot(log[:, 0] - 1, log[:, 1] - 3) < 0.1
    assert log[end, 3].max() < 0.25 * cfg.max_speed


def test_forward_collision_check_stops_before_an_unexpected_wall():
    wall_x = 2.0

    def is_free(x, y):
        return x < wall_x

    ctrl = RegulatedPurePursuit(np.array([[0, 0], [5, 0]], float), is_free=is_free)
    log, cmd = simulate(ctrl, (0.0, 0.0, 0.0), steps=600)
    assert not cmd.done and cmd.blocked
    assert log[:, 0].max() < wall_x


def test_plain_pursuit_cuts_corners_more():
    plain, _ = simulate(PlainPursuit(L_PATH), (0.0, 0.0, 0.0))
    reg, _ = simulate(RegulatedPurePursuit(L_PATH), (0.0, 0.0, 0.0))
    path = TrackedPath(L_PATH)
    err = [max(path.distance(p) for p in log[:, :2]) for log in (plain, reg)]
    assert err[0] > 2 * err[1]


def test_path_interpolation():
    p = TrackedPath(L_PATH)
    assert p.length == pytest.approx(10.0)
    assert p.at(5.0).tolist() == pytest.approx([4.0, 1.0])
    s, d = p.project(np.array([2.0, 0.5]), 0.0, p.length)
    assert s == pytest.approx(2.0) and d == pytest.approx(0.5)
    s, _ = p.project(np.array([2.0, 0.5]), 3.0, p.length)  # the window is honoured
    assert s == pytest.approx(3.0)
