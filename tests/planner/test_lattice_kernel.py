"""The compiled lattice search (planner/_lattice_kernel.py) gives shapely's answers and the former Python
search's plans: its point and segment tests against ``shapely.intersects_xy`` and ``covers`` on random
points and segments and on the degenerate ones (free sets' vertices, points on their edges, drives along
them), and whole searches against the Python search kept in tests/planner/lattice_reference.py, motion for
motion and node for node, with and without a goal heading."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString

from planner import rotation
from planner.rotation import Slices, asking
from planner.scene import parse_scene
from tests.planner import lattice_reference
from tests.scenegen import L_SHAPE, RECT, random_polygons, two_bends, two_rooms


@pytest.fixture(scope="module")
def slices():
    return Slices(parse_scene(two_rooms(0.5)), RECT, 36)


def probe_points(free, rng, count: int = 400) -> np.ndarray:
    """Random points of the bounds, the free set's vertices, its edges' midpoints and points a hair off
    them, and points on the lattice rows the vertices lie on."""
    xy = shapely.get_coordinates(shapely.boundary(free))
    xmin, ymin, xmax, ymax = free.bounds
    mids = 0.5 * (xy[:-1] + xy[1:])
    near = mids + rng.normal(0.0, 1e-12, mids.shape)
    rows = np.column_stack([rng.uniform(xmin, xmax, len(xy)), xy[:, 1]])
    wide = rng.uniform((xmin - 0.5, ymin - 0.5), (xmax + 0.5, ymax + 0.5), (count, 2))
    return np.vstack([xy, mids, near, rows, wide])


def test_a_point_is_in_a_slice_exactly_when_shapely_says_so(slices):
    rng = np.random.default_rng(0)
    edges, first, starts, filed, status, grid = slices.filed()
    with asking(slices) as kernel:
        for k in range(0, slices.k_count, 5):
            free = slices.free[k]
            pts = probe_points(free, rng)
            want = shapely.intersects_xy(free, pts[:, 0], pts[:, 1])
            got = [kernel.point_free(edges, first, starts, filed, status, grid, k, x, y) for x, y in pts]
            assert np.array_equal(np.array(got, bool), want), k


def test_a_segment_is_free_exactly_when_shapely_says_the_free_set_covers_it(slices):
    rng = np.random.default_rng(1)
    edges, _, starts, filed, _, grid = slices.filed()
    seen = np.zeros(len(edges) + 1, np.int64)
    asked = 0
    with asking(slices) as kernel:
        for k in range(0, slices.k_count, 5):
            free = slices.free[k]
            pts = probe_points(free, rng, 200)
            pts = pts[shapely.intersects_xy(free, pts[:, 0], pts[:, 1])]
            ring = shapely.get_coordinates(shapely.boundary(free))
            pairs = [(pts[i], pts[j]) for i, j in rng.integers(0, len(pts), (600, 2))]
            pairs += [(ring[i], ring[i + 1]) for i in range(len(ring) - 1)]  # along the boundary
            pairs += [(ring[i], ring[i + 1] + 0.5 * (ring[i + 1] - ring[i])) for i in range(len(ring) - 1)]
            for a, b in pairs:
                want = bool(free.covers(LineString([a, b])))
                v = kernel.segment_scan(edges, starts, filed, grid, seen, k, *a, *b)
                asked += v == kernel.UNSURE
                got = kernel.segment_free(edges, starts, filed, grid, seen, k, *a, *b)
                assert got == want, (k, a, b)
    assert asked > 0  # the boundary's own edges are the unsure cases shapely decides


CASES = [
    (two_rooms(0.5), 36, None),
    (two_rooms(0.7), 36, math.pi / 2),
    (two_bends(0.6), 36, None),
    (two_bends(0.6), 72, -2.5),
]


@pytest.mark.parametrize(("scene", "k_count", "heading"), CASES)
def test_the_compiled_search_is_the_python_search_motion_for_motion(scene, k_count, heading):
    scene = parse_scene(scene)
    sl = Slices(scene, RECT, k_count)
    args = (sl, scene.start, scene.goal[:2], heading, rotation.RESOLUTION)
    got, want = rotation._search(*args), lattice_reference.search(*args)
    assert got[2] == want[2] and got[1] == want[1]  # nodes expanded; (length, turned) to the bit
    assert [m.to_dict() for m in got[0]] == [m.to_dict() for m in want[0]]


def test_a_search_stopped_at_its_node_limit_stops_where_the_python_one_does(monkeypatch):
    monkeypatch.setattr(rotation, "MAX_NODES", 20)
    scene = parse_scene(two_rooms(0.5))
    sl = Slices(scene, RECT, 36)
    args = (sl, scene.start, scene.goal[:2], None, rotation.RESOLUTION)
    got, want = rotation._search(*args), lattice_reference.search(*args)
    assert got[0] is None and want[0] is None and got[2] == want[2] == 21


@pytest.mark.parametrize(("buckets", "width"), [(1, 1 / 32), (2, 1 / 32), (3, 1.0), (7, 1 / 256)])
def test_the_queue_pops_in_the_python_heaps_order_whatever_its_buckets(monkeypatch, buckets, width):
    """One bucket is a plain heap; two put every entry beyond the current bucket in the overflow, filed
    again each time the heap runs dry; three and seven, wide and narrow, go through the overflow too (a
    refiling that loses every other entry fails all three). Each search is the Python one, node for
    node."""
    monkeypatch.setattr(rotation, "QUEUE_BUCKETS", buckets)
    monkeypatch.setattr(rotation, "BUCKET_WIDTH", width)
    scene = parse_scene(two_rooms(0.7))
    sl = Slices(scene, RECT, 36)
    args = (sl, scene.start, scene.goal[:2], math.pi / 2, rotation.RESOLUTION)
    got, want = rotation._search(*args), lattice_reference.search(*args)
    assert got[2] == want[2] and got[1] == want[1]
    assert [m.to_dict() for m in got[0]] == [m.to_dict() for m in want[0]]


def star_world(seed: int) -> dict:
    """Star-shaped obstacles (concave, acute tips) in a 12 m box, the rectangle's margin 5 cm."""
    d = random_polygons(seed, count=9, star=True).to_dict()  # in a 100 m box: scaled to 12 m
    d["obstacles"] = [{"vertices": [[0.12 * x, 0.12 * y] for x, y in o["vertices"]]} for o in d["obstacles"]]
    d["bounds"] = [0.12 * v for v in d["bounds"]]
    d["start"] = [0.12 * d["start"][0], 0.12 * d["start"][1], 0.0]
    d["goal"] = [0.12 * v for v in d["goal"]]
    d["margin"] = 0.05
    return d


@pytest.mark.parametrize(
    ("world", "footprint", "k_count"),
    [
        (star_world(4), RECT, 36),
        (star_world(5), L_SHAPE, 24),
        (two_rooms(0.7), RECT, 36),
    ],
    ids=["stars-rect", "stars-L", "rooms-rect"],
)
def test_any_free_is_the_union_of_the_slices_and_its_shortcut_is_proven(world, footprint, k_count):
    """On a 0.1 m lattice over the bounds: a point is free in some slice by any_free exactly when shapely
    says one of the free sets holds it; every mask entry any_free wrote, its shortcut's included, is
    shapely's answer; and the shortcut was taken (points within the reach of an obstacle, found here by
    shapely's own distance, exist and are free in no slice)."""
    scene = parse_scene(world)
    sl = Slices(scene, footprint, k_count)
    assert sl.dead_reach > 0.05
    xmin, ymin, xmax, ymax = scene.bounds
    h, sx, sy = 0.1, xmin + 0.013, ymin + 0.029
    ni, nj = int((xmax - xmin) / h), int((ymax - ymin) / h)
    geo = sl.filed()
    with asking(sl) as kernel:
        mask = np.full((k_count, ni, nj), kernel.UNKNOWN, np.int8)
        out = kernel.any_free(*geo, mask, sx, sy, h, 0, 0, sl.near())
    xs, ys = np.meshgrid(sx + h * np.arange(ni), sy + h * np.arange(nj), indexing="ij")
    truth = np.array([shapely.intersects_xy(f, xs, ys) for f in sl.free])  # (k, i, j)
    assert np.array_equal(out, truth.any(axis=0))
    known = mask != kernel.UNKNOWN
    assert np.array_equal(mask[known] == 1, truth[known])
    walls = shapely.union_all([shapely.Polygon(o.vertices).boundary for o in scene.obstacles])
    near = shapely.distance(walls, shapely.points(xs, ys)) < 0.999 * sl.dead_reach
    assert near.sum() > 100 and not truth[:, near].any()
    # the shortcut was taken: it writes 0 in every slice, where the slices tried in turn skip those whose
    # free set leaves the point's whole cell out (a point known from its cell has no entry written)
    asked = near & known.any(axis=0)
    assert asked.sum() > 50 and (mask[:, asked] == 0).all()


def test_no_shortcut_when_the_axle_is_outside_the_footprint():
    ahead = [(0.1, -0.1), (0.5, -0.1), (0.5, 0.1), (0.1, 0.1)]  # the axle 0.1 m behind the body
    sl = Slices(parse_scene(two_rooms(0.7)), ahead, 12)
    assert sl.dead_reach == 0.0 and sl.near()[3] == 0.0
