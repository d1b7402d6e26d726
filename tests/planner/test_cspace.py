"""C-space: Minkowski sums against their definition, conservative disc inflation, footprints, slices."""

import math

import numpy as np
import pytest
import shapely
import shapely.affinity
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import MultiPoint, Point, Polygon

from planner.cspace import (
    CSpaceConfig,
    Footprint,
    configuration_space,
    convex_decomposition,
    cspace_slices,
    is_convex,
    minkowski_sum,
    minkowski_sum_convex,
    regular_polygon,
)
from planner.scene import load_scene, parse_scene


@st.composite
def convex_polygons(draw, max_vertices=10):
    """Convex polygons built from angles and radii (bounded floats), as CCW arrays."""
    k = draw(st.integers(3, max_vertices))
    angles = sorted(
        draw(st.lists(st.floats(0, 2 * math.pi, exclude_max=True), min_size=k, max_size=k, unique=True))
    )
    radius = draw(st.floats(0.1, 5.0))
    cx, cy = draw(st.floats(-10, 10)), draw(st.floats(-10, 10))
    pts = np.array([[cx + radius * math.cos(a), cy + radius * math.sin(a)] for a in angles])
    hull = MultiPoint(pts).convex_hull
    if not isinstance(hull, Polygon) or hull.area < 1e-3:
        pts = regular_polygon(radius, 5) + (cx, cy)
        hull = Polygon(pts)
    return np.asarray(shapely.geometry.polygon.orient(hull, 1.0).exterior.coords)[:-1]


def coincide(a: Polygon, b: Polygon, tol: float) -> bool:
    """Whether two convex polygons that should be one up to rounding are: each one's vertices within ``tol``
    of the other's boundary (GEOS' discrete Hausdorff distance; for convex polygons an edge that cuts a
    corner of the other leaves that corner's vertex far from it, so vertices suffice). An edge of 1e-238 m,
    which hypothesis draws, has a squared length that underflows to 0 and GEOS divides by it: the warning
    is silenced here, as the distance stays right (on the case drawn, 0 to the hull and 1e-6 to the hull
    moved by 1e-6). Not by an overlay: GEOS 3.14.1 found the intersection of two valid convex
    hexagons a few ulps apart empty (their symmetric difference the sum of their areas), the case kept in
    test_two_polygons_a_few_ulps_apart_coincide."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return shapely.hausdorff_distance(a.exterior, b.exterior) <= tol


@settings(max_examples=150, deadline=None)
@given(convex_polygons(), convex_polygons())
def test_convex_minkowski_sum_equals_hull_of_vertex_sums(p, q):
    got = Polygon(minkowski_sum_convex(p, q))
    want = MultiPoint((p[:, None, :] + q[None, :, :]).reshape(-1, 2)).convex_hull
    assert got.is_valid
    assert coincide(got, want, 1e-9)
    assert is_convex(np.asarray(got.exterior.coords))


def test_nearly_parallel_tiny_edges_give_a_convex_sum():
    """Found by hypothesis in a clean CI run: two 1e-7 m edges, parallel to within rounding, merged in the
    wrong order left a vertex turning right by a rounding error."""
    p = np.array([[2.999999999999999, 0.0], [3.0000000000000004, 1.84316264e-07], [1.62090692, 2.52441295]])
    p = np.vstack([p, [-1.24844051, 2.72789228]])
    q = np.array([[1.75, 0.0], [1.7500000000000007, 1.0751782e-07], [0.945529035, 1.47257422]])
    q = np.vstack([q, [-0.728256964, 1.5912705]])
    got = minkowski_sum_convex(p, q)
    assert is_convex(got)
    want = MultiPoint((p[:, None, :] + q[None, :, :]).reshape(-1, 2)).convex_hull
    assert Polygon(got).symmetric_difference(want).area <= 1e-9 * want.area


@settings(max_examples=80, deadline=None)
@given(convex_polygons(), convex_polygons(), st.floats(-50, 50), st.floats(-50, 50))
def test_minkowski_sum_commutes_with_translation(p, q, dx, dy):
    a = Polygon(minkowski_sum_convex(p + (dx, dy), q))
    b = shapely.affinity.translate(Polygon(minkowski_sum_convex(p, q)), dx, dy)
    assert coincide(a, b, 1e-9)


def test_two_polygons_a_few_ulps_apart_coincide():
    """The example hypothesis found for the test above (it failed by a GEOS overlay, not by the sum)."""
    p = np.array([[-1.2255817891192724, -1.4190046787023654], [1.6147357821778516, -0.9530232703111094],
                  [-0.780275318525892, 1.7049326752981533]])  # fmt: skip
    q = np.array([[-0.38517618958754646, -1.7861898906242133], [0.518321143124485, -1.752192402387206],
                  [-0.7604034484699264, 1.6615118470683155]])  # fmt: skip
    a = Polygon(minkowski_sum_convex(p + (3.0937808069712876e-06, 16.0), q))
    b = shapely.affinity.translate(Polygon(minkowski_sum_convex(p, q)), 3.0937808069712876e-06, 16.0)
    assert coincide(a, b, 1e-9)
    assert not coincide(a, shapely.affinity.translate(b, 1e-6, 0.0), 1e-9)


STAR = Polygon([(0, 3), (1, 1), (3, 0), (1, -1), (0, -3), (-1, -1), (-3, 0), (-1, 1)])
U = Polygon([(0, 0), (4, 0), (4, 3), (3, 3), (3, 1), (1, 1), (1, 3), (0, 3)])


@pytest.mark.parametrize("poly", [STAR, U], ids=["star", "U"])
def test_convex_decomposition_covers_polygon_exactly(poly):
    pieces = convex_decomposition(poly)
    assert all(is_convex(p) for p in pieces)
    union = shapely.union_all([Polygon(p) for p in pieces])
    assert union.symmetric_difference(poly).area < 1e-9
    assert sum(Polygon(p).area for p in pieces) == pytest.approx(poly.area)  # no overlaps


@pytest.mark.parametrize("obstacle", [STAR, U], ids=["star", "U"])
def test_nonconvex_minkowski_matches_brute_force(obstacle):
    robot = np.array([[-0.4, -0.2], [0.5, -0.1], [0.1, 0.6]])
    got = minkowski_sum(obstacle, [robot])
    # an oracle that does not decompose: for a convex robot R, x is in O + R iff x - R meets O, so either
    # x - R meets O's boundary (x in some edge + R, the hull of six points) or lies inside O (x in O + r)
    ring = np.asarray(Polygon(obstacle).exterior.coords)
    edge_sums = [
        MultiPoint(np.vstack([a + robot, b + robot])).convex_hull
        for a, b in zip(ring[:-1], ring[1:], strict=True)
    ]
    oracle = shapely.union_all([*edge_sums, shapely.affinity.translate(Polygon(obstacle), *robot[0])])
    assert got.symmetric_difference(oracle).area < 1e-9
    assert got.area > Polygon(obstacle).area


def test_disc_inflation_is_conservative_and_tight():
    scene = load_scene("concave_star")
    cfg = CSpaceConfig(arc_segments=16)
    cs = configuration_space(scene, config=cfg)
    r = scene.robot_radius + scene.margin
    rng = np.random.default_rng(1)
    for o in cs.obstacles:
        x0, y0, x1, y1 = o.buffer(r).bounds
        pts = rng.uniform((x0, y0), (x1, y1), size=(4000, 2))
        near = [Point(p) for p in pts if 0 < o.distance(Point(p)) < r]
        assert len(near) > 100
        # every point closer than r to the obstacle is in the C-obstacle (circumscribed, not inscribed)
        assert all(cs.c_obstacles.covers(p) for p in near)
    # and no point of the C-obstacle boundary lies farther than r + overshoot from the obstacles
    boundary = cs.c_obstacles.boundary
    samples = [boundary.interpolate(d) for d in np.linspace(0, boundary.length, 5000)]
    union = shapely.union_all(cs.obstacles)
    far = max(union.distance(p) for p in samples) - r
    assert 0 < far <= cfg.disc_overshoot(r) + 1e-9
    assert cfg.disc_overshoot(r) == pytest.approx(r * (1 / math.cos(math.pi / 16) - 1))


def test_arena_shrinks_by_the_inflation():
    scene = load_scene("lecture_convex")
    cs = configuration_space(scene)
    r = scene.robot_radius + scene.margin
    x0, y0, x1, y1 = cs.arena.bounds
    assert (x1 - x0) == pytest.approx(scene.bounds[2] - scene.bounds[0] - 2 * r)
    assert (y1 - y0) == pytest.approx(scene.bounds[3] - scene.bounds[1] - 2 * r)


def test_overlapping_c_obstacles_leave_an_enclosed_pocket():
    # a ring of four walls: the pocket inside is free space, separate from the outside
    d = {
        "format": "qfree-scene/1",
        "name": "p",
        "bounds": [0, 0, 10, 10],
        "robot": {"radius": 0.2},
        "margin": 0,
        "start": [1, 1, 0],
        "goal": [5, 5],
        "obstacles": [
            {"vertices": [[3, 3], [7, 3], [7, 3.3], [3, 3.3]]},
            {"vertices": [[6.7, 3], [7, 3], [7, 7], [6.7, 7]]},
            {"vertices": [[3, 6.7], [7, 6.7], [7, 7], [3, 7]]},
            {"vertices": [[3, 3], [3.3, 3], [3.3, 7], [3, 7]]},
        ],
    }
    cs = configuration_space(parse_scene(d))
    assert len(cs.free.geoms) == 2
    pocket = min(cs.free.geoms, key=lambda g: g.area)
    assert pocket.covers(Point(0, 0))  # the goal (5, 5) in local coordinates


def test_polygon_footprint_cspace_against_definition():
    scene = load_scene("lecture_convex")
    robot = np.array([[-0.3, -0.15], [0.3, -0.15], [0.3, 0.15], [-0.3, 0.15]])
    theta = 0.7
    fp = Footprint.polygon(robot, theta=theta, margin=0.0)
    cs = configuration_space(scene, footprint=fp)
    rot = robot @ np.array([[math.cos(theta), math.sin(theta)], [-math.sin(theta), math.cos(theta)]])
    # q is in the C-obstacle iff the robot placed at q overlaps an obstacle (sampled check)
    rng = np.random.default_rng(0)
    for q in rng.uniform(cs.arena.bounds[:2], cs.arena.bounds[2:], size=(300, 2)):
        body = Polygon(rot + q)
        hits = any(body.intersection(o).area > 1e-9 for o in cs.obstacles)
        inside = cs.c_obstacles.contains(Point(q))
        on_edge = cs.c_obstacles.boundary.distance(Point(q)) < 1e-6
        assert hits == inside or on_edge


def test_cspace_slices_change_with_theta():
    scene = load_scene("lecture_convex")
    slices = cspace_slices(scene, np.array([[-0.5, -0.1], [0.5, -0.1], [0.5, 0.1], [-0.5, 0.1]]), 4)
    assert [round(t, 6) for t, _ in slices] == [
        0.0,
        round(math.pi / 2, 6),
        round(math.pi, 6),
        round(3 * math.pi / 2, 6),
    ]
    a, b = slices[0][1].c_obstacles, slices[1][1].c_obstacles
    assert a.symmetric_difference(b).area > 0.1
    # a symmetric rectangle gives the same slice at theta and theta + pi
    assert a.symmetric_difference(slices[2][1].c_obstacles).area < 1e-9
