"""A polygon robot's disc bounds (planner/footprint.py): the inscribed disc lies inside the footprint and the
footprint inside the circumscribed disc; no path for the first is no path at all, a path for the second is
valid at any heading (checked exactly along it); between them the bounds say nothing."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Point
from shapely.ops import nearest_points

from planner.cspace import footprint_at
from planner.footprint import (
    circumscribed_radius,
    disc_bounds,
    footprint_polygon,
    gap,
    inscribed_radius,
)
from planner.scene import parse_scene
from tests.scenegen import L_SHAPE, RECT, two_rooms


def test_the_radii_of_a_rectangle_an_l_shape_and_a_footprint_whose_origin_is_outside():
    assert inscribed_radius(RECT) == pytest.approx(0.15)
    assert circumscribed_radius(RECT) == pytest.approx(math.hypot(0.45, 0.15))
    assert inscribed_radius(L_SHAPE) == pytest.approx(0.1)  # the inner corner (0.1, 0) is nearest
    assert circumscribed_radius(L_SHAPE) == pytest.approx(math.hypot(0.5, 0.2))
    assert inscribed_radius([(0.1, -0.1), (0.5, -0.1), (0.5, 0.1), (0.1, 0.1)]) == 0.0
    with pytest.raises(ValueError, match="simple polygon"):
        footprint_polygon([(0, 0), (1, 1), (1, 0), (0, 1)])  # a bow tie


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(0.05, 0.6), min_size=3, max_size=12),
    st.floats(0, 2 * math.pi),
)
def test_the_inscribed_disc_is_inside_and_the_footprint_inside_the_circumscribed_disc(radii, phase):
    """Star-shaped footprints about the origin, concave ones included."""
    n = len(radii)
    vertices = [
        (r * math.cos(phase + 2 * math.pi * k / n), r * math.sin(phase + 2 * math.pi * k / n))
        for k, r in enumerate(radii)
    ]
    poly = footprint_polygon(vertices)
    r_in, r_out = inscribed_radius(vertices), circumscribed_radius(vertices)
    assert 0 < r_in <= r_out
    circle = [(math.cos(a), math.sin(a)) for a in np.linspace(0, 2 * math.pi, 720, endpoint=False)]
    assert all(poly.covers(Point(r_in * (1 - 1e-9) * c, r_in * (1 - 1e-9) * s)) for c, s in circle)
    q = nearest_points(poly.exterior, Point(0, 0))[0]  # the largest: a touch point, just past it is outside
    assert math.hypot(q.x, q.y) == pytest.approx(r_in) and not poly.contains(Point(q.x * 1.001, q.y * 1.001))
    edges = np.asarray(poly.exterior.coords)
    dense = [
        a + t * (b - a) for a, b in zip(edges[:-1], edges[1:], strict=True) for t in np.linspace(0, 1, 50)
    ]
    assert max(math.hypot(*p) for p in dense) == pytest.approx(r_out, abs=1e-12)


def test_a_corridor_narrower_than_the_inscribed_disc_has_no_path_at_all():
    bounds = disc_bounds(parse_scene(two_rooms(0.38)), RECT)  # 2 x (0.15 + 0.05) = 0.40 m do not fit
    assert bounds.verdict == "no_path" and bounds.outer is None and bounds.path is None
    assert bounds.inner.status.value == "no_path"


def test_a_corridor_between_the_discs_is_undecided_and_a_wide_one_is_free_at_any_heading():
    middle = disc_bounds(
        parse_scene(two_rooms(0.7)), RECT
    )  # fits the rectangle lengthwise, not the 1.05 m disc
    assert middle.verdict == "undecided" and middle.path is None
    assert middle.inner.status.value == "solved" and middle.outer.status.value == "no_path"
    scene = parse_scene(two_rooms(1.6))
    wide = disc_bounds(scene, RECT)
    assert wide.verdict == "any_heading" and wide.path is not None
    # exactly along the path, at headings all round: the footprint keeps the margin (to the arcs' chords)
    path = np.asarray(wide.path)
    worst = min(
        gap(scene, footprint_at(RECT, *(a + t * (b - a)), theta))
        for a, b in zip(path[:-1], path[1:], strict=True)
        for t in np.linspace(0, 1, 25)
        for theta in np.linspace(0, 2 * math.pi, 24, endpoint=False)
    )
    assert worst >= scene.margin - 2e-3


def test_an_invalid_start_for_the_inscribed_disc_is_no_path():
    data = two_rooms(1.6)
    data["start"] = [4.1, 0.1, 0.0]  # inside a wall's reach for a 0.2 m disc
    bounds = disc_bounds(parse_scene(data), RECT)
    assert bounds.verdict == "no_path" and bounds.inner.status.value == "invalid_start"


def test_a_scene_naming_its_robot_plans_its_two_discs_apart():
    """A scene that names a profile is written (and digested) as the profile's name, not its shape: the
    planner's store still keeps the inscribed disc's planner and the circumscribed one's apart, so the
    circumscribed path keeps that disc's radius plus the margin from every obstacle."""
    from dataclasses import replace

    from shapely.geometry import LineString
    from shapely.ops import unary_union

    scene = parse_scene(
        {
            "format": "qfree-scene/1",
            "name": "one_box",
            "bounds": [0, 0, 6, 4],
            "robot": {"radius": 0.18},
            "margin": 0.05,
            "start": [0.8, 1.5, 0.0],
            "goal": [5.2, 1.5],
            "obstacles": [{"name": "box", "vertices": [[2.5, 0.8], [3.5, 0.8], [3.5, 2.0], [2.5, 2.0]]}],
        }
    )  # the way round the box's lower corners: each disc's path touches them at its own radius
    named = replace(scene, robot_profile="some_profile", footprint=tuple(RECT), robot_radius=0.5)
    assert named.to_dict()["robot"] == {"profile": "some_profile"}
    wide = disc_bounds(named, RECT)
    assert wide.verdict == "any_heading"
    bodies = unary_union([o.polygon for o in named.obstacles])
    clearance = bodies.distance(LineString(wide.outer.waypoints))
    inner = bodies.distance(LineString(wide.inner.waypoints))
    assert clearance >= circumscribed_radius(RECT) + named.margin - 1e-6 > inner
