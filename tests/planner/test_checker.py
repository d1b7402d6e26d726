"""The footprint collision checker against shapely: distances at a pose, and over arcs and turns."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely import affinity
from shapely.geometry import Polygon

from planner.checker import FAR, FootprintChecker, _arc

RECT = [(-0.2, -0.215), (0.308, -0.215), (0.308, 0.215), (-0.2, 0.215)]
"""A Jackal-like rectangle, the axle behind its middle."""
L_SHAPE = [(-0.3, -0.2), (0.3, -0.2), (0.3, 0.0), (0.0, 0.0), (0.0, 0.25), (-0.3, 0.25)]
"""A concave footprint, the origin on its boundary's inner corner."""


def placed(vertices, pose) -> Polygon:
    x, y, th = pose
    return affinity.translate(affinity.rotate(Polygon(vertices), th, origin=(0, 0), use_radians=True), x, y)


@pytest.mark.parametrize("vertices", [RECT, L_SHAPE], ids=["rect", "L"])
def test_distance_is_shapelys(vertices):
    rng = np.random.default_rng(3)
    checker = FootprintChecker(vertices)
    for pose in [(0.0, 0.0, 0.0), (0.4, -0.1, 1.1), (-0.2, 0.3, -2.5)]:
        pts = rng.uniform(-1.2, 1.2, (400, 2))
        got = checker.distance(pts, pose)
        body = placed(vertices, pose)
        want = np.array([body.distance(shapely.Point(p)) for p in pts])
        assert np.allclose(got, want, atol=1e-12)
        assert (got == 0).any() and (got > 0).any()  # points inside and outside both tested


def test_clearance_is_capped_at_far():
    checker = FootprintChecker(RECT)
    assert checker.clearance(np.array([[5.0, 0.0]])) == FAR
    assert checker.clearance(np.empty((0, 2))) == FAR
    assert checker.clearance(np.array([[0.5, 0.0]])) == pytest.approx(0.192)
    assert checker.clearance(np.array([[0.5, 0.0]]), cap=0.1) == 0.1  # a call's own cap
    assert checker.motion_clearance(np.array([[0.5, 0.0]]), 0.0, 1.0, 0.5, cap=0.05) == 0.05


def swept_distance(vertices, v, omega, duration, point, samples=600) -> float:
    """The least distance from ``point`` to the footprint over the motion, from a dense shapely sweep."""
    return min(
        placed(vertices, tuple(q)).distance(shapely.Point(point))
        for q in _arc(v, omega, np.linspace(0.0, duration, samples))
    )


@pytest.mark.parametrize("vertices", [RECT, L_SHAPE], ids=["rect", "L"])
@pytest.mark.parametrize("command", [(0.5, 0.0), (0.0, 1.5), (0.4, -1.0), (-0.3, 0.6)])
def test_motion_clearance_is_a_lower_bound_within_its_resolution(vertices, command):
    """The bound is never above the swept distance (it is a proof) and at most one resolution below it (the
    truth: a 600-pose shapely sweep, no point of the footprint moving 1.5 mm between two of them)."""
    rng = np.random.default_rng(11)
    checker = FootprintChecker(vertices)
    v, omega = command
    for point in rng.uniform(-0.9, 0.9, (25, 2)):
        bound = checker.motion_clearance(point[None, :], v, omega, 1.0)
        true = swept_distance(vertices, v, omega, 1.0, point)
        assert bound <= true + 1e-9
        assert bound >= min(true, FAR) - checker.resolution - 1e-9


def test_a_turn_in_place_sweeps_the_corners():
    """A point beside the rectangle's side, nearer than its corners reach, is hit by a turn, not by
    standing still; one beyond the corners' reach is clear of any turn."""
    checker = FootprintChecker(RECT)
    beside = np.array([[0.0, 0.3]])  # 0.085 m from the side, inside the corners' 0.377 m reach
    assert checker.clearance(beside) == pytest.approx(0.085)
    assert not checker.turn_clear(beside, math.pi / 2, margin=0.03)
    assert not checker.turn_clear(beside, -math.pi / 2, margin=0.03)
    assert checker.turn_clear(beside, 0.05, margin=0.03)  # a small turn keeps the side beside it
    far = np.array([[checker.reach * math.cos(2.0) + 0.0, checker.reach * math.sin(2.0)]]) * 1.12
    assert checker.turn_clear(far, 2 * math.pi, margin=0.03)


def test_refuses_a_footprint_that_is_not_simple():
    with pytest.raises(ValueError, match="simple polygon"):
        FootprintChecker([(0, 0), (1, 1), (1, 0), (0, 1)])
    assert FootprintChecker(RECT).half_width == pytest.approx(0.215)
    assert FootprintChecker(RECT).reach == pytest.approx(math.hypot(0.308, 0.215))


STAR = [(0.3, 0.0), (0.1, 0.1), (0.0, 0.3), (-0.1, 0.1), (-0.3, 0.0), (-0.1, -0.1), (0.0, -0.3), (0.1, -0.1)]
"""A concave footprint holding a disc about the origin (r_in > 0, so ``least`` prunes)."""


@pytest.mark.parametrize("vertices", [RECT, L_SHAPE, STAR], ids=["rect", "L", "star"])
def test_least_is_the_least_distance_to_the_bit(vertices):
    """``least`` looks only at the points that can be nearest: the same float as the least of every
    point's distance, on point sets near, inside and far from the footprint."""
    rng = np.random.default_rng(11)
    checker = FootprintChecker(vertices)
    for _ in range(400):
        scale = rng.choice([0.1, 0.4, 1.0, 3.0])
        pts = rng.uniform(-scale, scale, (int(rng.integers(1, 300)), 2))
        assert checker.least(pts) == float(checker.distance(pts).min())
    assert (checker.inner > 0) == (vertices is not L_SHAPE)  # the L's origin is on its boundary: no pruning
