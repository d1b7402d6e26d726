"""Visibility graphs and shortest paths, checked against an independent reference (GEOS + networkx)."""

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import Point

from planner.cspace import configuration_space
from planner.plan import Planner, Status, plan
from planner.scene import bundled_scene_names, load_scene
from planner.visibility import METHODS, visibility_graph
from tests.oracle import path_stays_free, reference_free, reference_length
from tests.scenegen import make, nearly_collinear, random_polygons, touching_rectangles

REL = 1e-6


def check_against_reference(scene, methods=METHODS):
    free, origin = reference_free(scene)
    want = reference_length(scene, free, origin)
    for method in methods:
        for search in ("astar", "dijkstra"):
            got = plan(scene, method, search)
            if want is None:
                assert got.status is not Status.SOLVED, (method, search)
            else:
                assert got.status is Status.SOLVED, (method, search, got.status)
                assert got.length == pytest.approx(want, rel=REL), (method, search)
                assert path_stays_free(got, free, origin, 1e-9 * scene.scale), (method, search)
                assert math.dist(got.waypoints[0], scene.start[:2]) < 1e-9 * scene.scale
                assert math.dist(got.waypoints[-1], scene.goal) < 1e-9 * scene.scale
                length = sum(math.dist(a, b) for a, b in zip(got.waypoints, got.waypoints[1:], strict=False))
                assert length == pytest.approx(got.length, rel=1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_random_convex_scenes_match_reference(seed):
    check_against_reference(random_polygons(seed, count=9))


@pytest.mark.parametrize("seed", range(4))
def test_random_star_scenes_match_reference(seed):
    check_against_reference(random_polygons(100 + seed, count=7, star=True))


@pytest.mark.parametrize("seed", range(5))
def test_touching_rectangles_match_reference(seed):
    check_against_reference(touching_rectangles(seed))


@pytest.mark.parametrize("offset,scale", [((1e6, -1e6), 1.0), ((0.0, 0.0), 1e-3), ((-3e5, 7e5), 1e-3)])
def test_offset_and_scaled_scenes_give_transformed_lengths(offset, scale):
    for seed in range(3):
        base = touching_rectangles(10 + seed) if seed % 2 else random_polygons(20 + seed, count=8, star=True)
        want = plan(base, "naive").length
        moved = base.transformed(scale=scale, offset=offset)
        for method in METHODS:
            got = plan(moved, method)
            assert got.status is Status.SOLVED
            assert got.length == pytest.approx(want * scale, rel=REL), method
        check_against_reference(moved, methods=("reduced",))


def test_start_on_a_vertex_and_goal_on_an_edge():
    square = [(40, 40), (60, 40), (60, 60), (40, 60)]
    tri = [(20, 70), (35, 70), (27, 85)]
    for start, goal in [
        ((40, 40), (60, 50)),
        ((60, 60), (20, 70)),
        ((27, 85), (50, 40)),
        ((50, 60), (50, 40)),
    ]:
        scene = make([square, tri], start, goal)
        check_against_reference(scene)
    # the path from one side of the square to the other goes around it, never through
    r = plan(make([square], (50, 60), (50, 40)))
    assert r.length == pytest.approx(10 + 20 + 10)


def test_enclosed_goal_and_blocked_start():
    ring = [
        [(30, 30), (70, 30), (70, 33), (30, 33)],
        [(67, 30), (70, 30), (70, 70), (67, 70)],
        [(30, 67), (70, 67), (70, 70), (30, 70)],
        [(30, 30), (33, 30), (33, 70), (30, 70)],
    ]
    enclosed = make(ring, (10, 10), (50, 50))
    for method in METHODS:
        assert plan(enclosed, method).status is Status.NO_PATH
    assert plan(make(ring, (50, 50), (10, 10))).status is Status.NO_PATH
    assert plan(make(ring, (31, 50), (10, 10))).status is Status.INVALID_START
    assert plan(make(ring, (10, 10), (31, 50))).status is Status.INVALID_GOAL
    assert plan(make(ring, (10, 10), (50, 50)), radius=0.0).status is Status.NO_PATH


@pytest.mark.parametrize("seed", range(4))
def test_naive_and_sweep_give_identical_edge_sets(seed):
    for scene in (
        random_polygons(200 + seed, count=8),
        random_polygons(300 + seed, count=6, star=True),
        touching_rectangles(400 + seed, n=4),
    ):
        cs = configuration_space(scene)
        naive = visibility_graph(cs.free, scene.scale, "naive").edge_set()
        sweep = visibility_graph(cs.free, scene.scale, "sweep").edge_set()
        assert naive == sweep


def test_the_sweep_decides_most_targets_itself_and_leaves_few_to_the_exact_predicate(monkeypatch):
    """The near-degenerate filter is a filter: on a general-position scene the sweep's own comparison
    decides nearly every (vertex, target) pair, and the few it hands to the segment predicate are batched
    per vertex (one call each), not one call a target. The edge set is naive's either way."""
    import planner.visibility.sweep as sweep_module
    from planner.generate import benchmark_scene
    from planner.visibility.boundary import Boundary

    scene = benchmark_scene(400, 1)
    bd = Boundary.from_free(configuration_space(scene).free, scene.scale)
    calls, targets = [], []
    exact = sweep_module._blocked_all_edges

    def counted(bd_, P, Q):
        calls.append(1)
        targets.append(len(P))
        return exact(bd_, P, Q)

    monkeypatch.setattr(sweep_module, "_blocked_all_edges", counted)
    _, edges = sweep_module.sweep_edges(bd)
    n = len(bd.nodes)
    assert len(calls) <= n  # at most one call a vertex
    assert sum(targets) < 0.01 * n * (n - 1)  # under 1 % of the ordered pairs
    want = visibility_graph(configuration_space(scene).free, scene.scale, "naive").edge_set()
    monkeypatch.undo()
    assert visibility_graph(configuration_space(scene).free, scene.scale, "sweep").edge_set() == want
    assert len(edges) == len(want)


@pytest.mark.parametrize("name", bundled_scene_names())
def test_bundled_scenes_methods_agree_with_reference_on_their_cspace(name):
    scene = load_scene(name)
    cs = configuration_space(scene)
    free = shapely.union_all(list(cs.free.geoms)) if len(cs.free.geoms) else cs.free
    want = reference_length(scene, free, cs.origin)
    for method in METHODS:
        got = plan(scene, method)
        if want is None:
            assert got.status in (Status.NO_PATH, Status.INVALID_START, Status.INVALID_GOAL)
        else:
            assert got.status is Status.SOLVED
            assert got.length == pytest.approx(want, rel=REL), method
            assert path_stays_free(got, free, cs.origin, 1e-9 * scene.scale)
            # the inflated path keeps the robot's disc off every real obstacle
            obstacles = shapely.union_all([o.polygon for o in scene.obstacles])
            line = shapely.LineString(got.waypoints)
            assert line.distance(obstacles) >= scene.robot_radius + scene.margin - 1e-9


def test_reduced_graph_is_smaller_with_the_same_lengths():
    scene = random_polygons(7, count=12, star=True)
    full = Planner.prepare(scene, "naive")
    reduced = Planner.prepare(scene, "reduced")
    assert len(reduced.graph.edges) < len(full.graph.edges) / 2
    rng = np.random.default_rng(3)
    free, origin = reference_free(scene)
    shapely.prepare(free)
    pts = [
        p for p in rng.uniform(0, 100, (200, 2)) if free.covers(Point(p[0] - origin[0], p[1] - origin[1]))
    ][:20]
    for a, b in zip(pts[:10], pts[10:], strict=False):
        assert reduced.query(a, b).length == pytest.approx(full.query(a, b).length, rel=REL)


def test_prepared_graph_serves_many_queries_unchanged():
    scene = random_polygons(8, count=10)
    planner = Planner.prepare(scene, "reduced")
    edges_before = planner.graph.edges.copy()
    adjacency_before = [list(a) for a in planner.graph.adjacency]
    rng = np.random.default_rng(4)
    results = []
    for _ in range(15):
        a, b = rng.uniform(0, 100, 2), rng.uniform(0, 100, 2)
        results.append((planner.query(a, b), plan(make([o.vertices for o in scene.obstacles], a, b))))
    for reused, fresh in results:
        assert reused.status == fresh.status
        if fresh.solved:
            assert reused.length == pytest.approx(fresh.length, rel=1e-12)
    assert np.array_equal(planner.graph.edges, edges_before)
    assert [list(a) for a in planner.graph.adjacency] == adjacency_before


def test_pyvisgraph_agrees_on_random_convex_scenes():
    pyvisgraph = pytest.importorskip("pyvisgraph", reason="pyvisgraph is a test extra ([test])")
    for seed in range(4):
        scene = random_polygons(500 + seed, count=10)
        g = pyvisgraph.VisGraph()
        g.build(
            [[pyvisgraph.Point(*v) for v in o.vertices] for o in scene.obstacles], workers=1, status=False
        )
        path = g.shortest_path(pyvisgraph.Point(*scene.start[:2]), pyvisgraph.Point(*scene.goal))
        want = sum(math.hypot(a.x - b.x, a.y - b.y) for a, b in zip(path, path[1:], strict=False))
        assert plan(scene).length == pytest.approx(want, rel=REL)


def test_results_are_deterministic():
    scene = load_scene("maze")
    a, b = plan(scene), plan(scene)
    assert a.waypoints == b.waypoints and a.length == b.length


@pytest.mark.parametrize("size", [1.0, 100.0, 500.0, 1e4])
def test_constructions_agree_near_collinear_vertices(size):
    """Naive and sweep give one edge set, and reduced a subset with the same shortest lengths, when
    vertices lie on or within a few tolerances of the lines through their neighbours (the case that left
    a stale edge in the sweep's active list)."""
    rng = np.random.default_rng(int(size))
    for seed in range(6):
        scene = nearly_collinear(1000 + seed, count=4, size=size, offset=tuple(rng.uniform(-1e3, 1e3, 2)))
        cs = configuration_space(scene)
        graphs = {m: visibility_graph(cs.free, scene.scale, m) for m in METHODS}
        naive = graphs["naive"].edge_set()
        assert graphs["sweep"].edge_set() == naive, (size, seed)
        assert graphs["reduced"].edge_set() <= naive, (size, seed)
        full, reduced = Planner.prepare(scene, "naive"), Planner.prepare(scene, "reduced")
        a, b = full.query(scene.start[:2], scene.goal), reduced.query(scene.start[:2], scene.goal)
        assert a.status == b.status
        if a.solved:
            assert b.length == pytest.approx(a.length, rel=REL)


def test_sweep_keeps_the_edges_of_a_vertex_next_to_a_nearly_collinear_one():
    """The minimal case from the issue: naive and reduced give 34.97693132491012; the sweep gave 40.58
    because it lost three edges at (-13.808968, -11.011475)."""
    scene = make(
        [
            [
                (-27.447628, -27.625782),
                (-26.16431, -11.112088),
                (-14.250227, -11.015068),
                (-13.808968, -11.011475),
                (-13.807747, -11.16147),
                (-26.132084, -11.779874),
                (-11.415367, -32.528362),
            ]
        ],
        (-20.197222, -18.893484),
        (-32.41096, -21.870886),
        bounds=(-250, -250, 250, 250),
    )
    lengths = {m: plan(scene, m).length for m in METHODS}
    assert lengths["sweep"] == pytest.approx(34.97693132491012, rel=1e-12)
    assert lengths["naive"] == pytest.approx(lengths["sweep"], rel=1e-12)
    cs = configuration_space(scene)
    assert (
        visibility_graph(cs.free, scene.scale, "sweep").edge_set()
        == visibility_graph(cs.free, scene.scale, "naive").edge_set()
    )


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("method", ["reduced", "naive"])
def test_lazy_query_edges_give_the_eager_result(seed, method):
    """The search tests start and goal edges lazily, in batches; testing every candidate first and running
    networkx's Dijkstra on the whole graph gives the same length for random queries on random scenes."""
    import networkx as nx

    from planner.search import GOAL, START

    scene = random_polygons(100 + seed, count=10, star=seed % 2 == 1)
    planner = Planner.prepare(scene, method)
    g = planner.graph
    rng = np.random.default_rng(seed)
    free = planner.cspace.free
    base = nx.Graph()
    base.add_weighted_edges_from(
        (i, j, w) for (i, j), w in zip(g.edges.tolist(), g.weights.tolist(), strict=True)
    )
    checked = 0
    while checked < 8:
        pts = rng.uniform(scene.bounds[:2], scene.bounds[2:], (2, 2))
        s, q = planner.cspace.to_local(pts)
        if not (free.covers(Point(s)) and free.covers(Point(q))):
            continue
        checked += 1
        G = base.copy()
        if not g.blocked(s[None], q[None])[0]:
            G.add_edge(START, GOAL, weight=float(np.hypot(*(q - s))))
        for end, p in ((START, s), (GOAL, q)):
            cand = g.query_candidates(p)
            seen = cand[g.visible_from(p, cand)]
            G.add_weighted_edges_from((end, int(v), float(np.hypot(*(g.nodes[v] - p)))) for v in seen)
        try:
            eager = nx.dijkstra_path_length(G, START, GOAL)
        except (nx.NetworkXNoPath, nx.NodeNotFound):
            eager = math.inf
        for search in ("astar", "dijkstra"):
            lazy = planner.query(tuple(pts[0]), tuple(pts[1]), search)
            assert lazy.length == pytest.approx(eager, rel=1e-12), (search, lazy.status)
            assert lazy.stats.query_edges <= len(g.query_candidates(s)) + len(g.query_candidates(q)) + 1
