"""The disc robot's exact tangent graph (planner/arcs.py): lengths between an inscribed 256-gon's (a lower
bound) and the circumscribed 32-gon's (an upper bound), computed by the independent polygonal planner on
bundled and held-out scenes; exact arc distances against dense sampling; a controller polyline that keeps
the margin."""

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Polygon

from planner.arcs import TangentGraph, arc_segment_distance
from planner.cspace import Footprint, regular_polygon
from planner.generate import generate_scene
from planner.plan import Planner
from planner.scene import load_scene
from planner.tolerance import Tolerance


def _exact(scene):
    xmin, ymin, xmax, ymax = scene.bounds
    ox, oy = (xmin + xmax) / 2, (ymin + ymax) / 2
    R = scene.robot_radius + scene.margin
    obs = [Polygon([(x - ox, y - oy) for x, y in o.vertices]) for o in scene.as_map().obstacles]
    arena = (xmin - ox + R, ymin - oy + R, xmax - ox - R, ymax - oy - R)
    g = TangentGraph.build(obs, arena, R, Tolerance.for_bounds(scene.bounds).eps)
    path = g.shortest((scene.start[0] - ox, scene.start[1] - oy), (scene.goal[0] - ox, scene.goal[1] - oy))
    return path, obs, R


def _bounds(scene):
    R = scene.robot_radius + scene.margin
    m = scene.as_map()
    up = Planner.prepare(m).query(m.start[:2], m.goal)
    inscribed = Footprint(pieces=(regular_polygon(R, 256, circumscribed=False),), extent=(-R, -R, R, R))
    lo = Planner.prepare(m, footprint=inscribed).query(m.start[:2], m.goal)
    return lo, up


BUNDLED = ("lecture_convex", "collinear_rects", "touching_overlapping", "maze", "spiral")
FAMILIES = ("convex-dense", "concave-traps", "rooms-corridors")
SCENES = [load_scene(n) for n in BUNDLED] + [generate_scene(f, 8181, i) for f in FAMILIES for i in range(3)]


@pytest.mark.parametrize("scene", SCENES, ids=lambda s: s.name)
def test_the_exact_length_lies_between_the_inscribed_and_circumscribed_polygons(scene):
    path, obs, R = _exact(scene)
    lo, up = _bounds(scene)
    if path is None:
        assert not up.solved  # the circumscribed C-obstacles are larger: no path there either
        return
    assert lo.solved
    tol = 1e-9 * scene.scale
    assert lo.length - tol <= path.length <= up.length + tol
    # the length is the length of its pieces, and every piece keeps the disc off every obstacle
    pieces = sum(
        math.dist(a, b) if arc is None else arc.length
        for a, b, arc in zip(path.points[:-1], path.points[1:], path.arcs, strict=True)
    )
    assert pieces == pytest.approx(path.length, rel=1e-12)
    line = LineString(path.waypoints(chord=1e-3)) if len(path.points) > 1 else None
    if line is not None and line.length > 0:
        assert min(o.distance(line) for o in obs) >= R - 1e-9 * scene.scale


def _pentagons(count, seed, size=60.0):
    """Random disjoint pentagons, some far apart and some crowded (a corner alone or not)."""
    rng = np.random.default_rng(seed)
    polys = []
    while len(polys) < count:
        c = rng.uniform(2, size - 2, 2)
        ang = np.sort(rng.uniform(0, 2 * math.pi, 5))
        r = rng.uniform(0.2, 1.5, 5)
        p = Polygon(np.column_stack([c[0] + r * np.cos(ang), c[1] + r * np.sin(ang)]))
        if p.is_valid and all(p.distance(q) > 0.05 for q in polys):
            polys.append(p)
    return polys


def _graph_of(obs, size, R=0.23):
    eps = Tolerance.for_bounds((0.0, 0.0, size, size)).eps
    return TangentGraph.build(obs, (R, R, size - R, size - R), R, eps)


CHEAP_CASES = [("pentagons", s) for s in (11, 12)] + [
    (n, 0) for n in ("touching_overlapping", "maze", "spiral")
]


@pytest.mark.parametrize("case", CHEAP_CASES, ids=lambda c: f"{c[0]}-{c[1]}")
def test_the_cheap_tests_decide_every_candidate_as_the_exact_distance_does(case):
    """The tangent graph decides candidate tangents by one march of an edge grid (exact distances to the
    edges it meets, its corners' own edges skipped) and most arc pieces by a lone corner's geometry
    (no edge near its arc):
    on every candidate of these scenes the answer is the GEOS distance test's (>= R - eps to every
    obstacle, in the shrunk arena), and on random arc pieces the exact distance to every edge's."""
    name, seed = case
    if name == "pentagons":
        g = _graph_of(_pentagons(70, seed), 60.0)
    else:
        path, obs, R = _exact(load_scene(name))
        scene = load_scene(name)
        xmin, ymin, xmax, ymax = scene.bounds
        hx, hy = (xmax - xmin) / 2, (ymax - ymin) / 2
        g = TangentGraph.build(
            obs, (-hx + R, -hy + R, hx - R, hy - R), R, Tolerance.for_bounds(scene.bounds).eps
        )
    if name == "pentagons":  # some corners alone, some not (thin walls leave none alone in the maze)
        assert g._alone.any() and not g._alone.all()
    blocks = list(g._candidates())
    ki, kj, wi, wj = (np.concatenate([b[m] for b in blocks]) for m in range(4))
    p = g.centres[ki] + g.R * np.column_stack([np.cos(wi), np.sin(wi)])
    q = g.centres[kj] + g.R * np.column_stack([np.cos(wj), np.sin(wj)])
    cheap = g._free_segments(p, q, ki, kj)
    x0, y0, x1, y1 = g.arena
    e = g.eps
    inside = np.all(
        [
            (a[:, 0] >= x0 - e) & (a[:, 0] <= x1 + e) & (a[:, 1] >= y0 - e) & (a[:, 1] <= y1 + e)
            for a in (p, q)
        ],
        axis=0,
    )
    lines = shapely.linestrings(np.stack([p, q], axis=1))
    close, _ = shapely.STRtree(g.obstacles).query(lines, predicate="dwithin", distance=g.R - g.eps)
    truth = inside.copy()
    truth[close] = False
    assert truth.any() and (~truth).any()
    assert np.array_equal(cheap, truth), f"{int(np.sum(cheap != truth))} of {len(p)} candidates differ"
    # arc pieces: random sub-ranges of every circle's arc, against every edge
    rng = np.random.default_rng(seed)
    k = np.repeat(np.arange(len(g.centres)), 4)
    t0, t1 = np.sort(rng.uniform(0, 1, (2, len(k))), axis=0)
    a0, sweep = g.starts[k] + t0 * g.sweeps[k], (t1 - t0) * g.sweeps[k]
    cheap_arcs = g._free_arcs(k, a0, sweep)
    n_e = len(g._edges)
    rows = np.repeat(np.arange(len(k)), n_e)
    d = arc_segment_distance(
        g.centres[k][rows], g.R, a0[rows], sweep[rows], *np.tile(g._edges, (len(k), 1, 1)).transpose(1, 0, 2)
    )
    near = (d < g.R - e).reshape(len(k), n_e).any(axis=1)
    ends = [g.centres[k] + g.R * np.column_stack([np.cos(a), np.sin(a)]) for a in (a0, a0 + sweep)]
    in_arena = np.all(
        [(a[:, 0] >= x0 - e) & (a[:, 0] <= x1 + e) & (a[:, 1] >= y0 - e) & (a[:, 1] <= y1 + e) for a in ends],
        axis=0,
    )
    assert np.array_equal(cheap_arcs & in_arena, ~near & in_arena)


BURIED_CASES = [generate_scene("cylinder-field", 31, i) for i in range(2)] + [
    load_scene(n) for n in ("touching_overlapping", "maze")
]


@pytest.mark.parametrize("scene", BURIED_CASES, ids=lambda s: s.name)
def test_a_buried_circle_is_dropped_and_the_graph_is_the_same_without_it(scene, monkeypatch):
    """A circle whose whole arc lies inside other obstacles' C-obstacles is dropped before pairing: every
    sampled point of such an arc is nearer than R - eps to an edge, and the graph built without the drop
    has the same tangents and the same shortest paths."""
    path, obs, R = _exact(scene)
    xmin, ymin, xmax, ymax = scene.bounds
    hx, hy = (xmax - xmin) / 2, (ymax - ymin) / 2
    args = (obs, (-hx + R, -hy + R, hx - R, hy - R), R, Tolerance.for_bounds(scene.bounds).eps)
    pruned = TangentGraph.build(*args)
    monkeypatch.setattr(TangentGraph, "_buried", lambda self: np.zeros(len(self.centres), bool))
    full = TangentGraph.build(*args)
    if scene.name.startswith("cylinder"):
        assert pruned.buried > len(pruned.centres)  # most corners of a field are buried
    assert len(full.centres) == len(pruned.centres) + pruned.buried
    kept = {tuple(c) for c in pruned.centres}
    gone = np.array([i for i, c in enumerate(map(tuple, full.centres)) if c not in kept], int)
    t = np.linspace(0.0, 1.0, 257)
    ang = full.starts[gone, None] + full.sweeps[gone, None] * t
    pts = full.centres[gone, None, :] + R * np.stack([np.cos(ang), np.sin(ang)], axis=-1)
    d = shapely.distance(shapely.union_all(obs).boundary, shapely.points(pts.reshape(-1, 2)))
    assert np.all(d < R - args[3]), "a dropped circle has a free point"
    assert pruned.tangents == full.tangents
    rng = np.random.default_rng(5)
    free = [
        p
        for p in rng.uniform((-hx, -hy), (hx, hy), (400, 2))
        if min(o.distance(shapely.Point(p)) for o in obs) > R
    ]
    assert len(free) >= 16  # eight pairs of free points
    for a, b in zip(free[:8], free[8:16], strict=True):
        pa, fa = pruned.shortest(tuple(a), tuple(b)), full.shortest(tuple(a), tuple(b))
        assert (pa is None) == (fa is None)
        if pa is not None:
            assert pa.length == pytest.approx(fa.length, rel=1e-12)


def test_arc_segment_distance_is_exact():
    rng = np.random.default_rng(5)
    n = 400
    c = rng.uniform(-1, 1, (n, 2))
    start = rng.uniform(-math.pi, math.pi, n)
    sweep = rng.uniform(0.05, math.pi, n)
    a = rng.uniform(-2, 2, (n, 2))
    b = rng.uniform(-2, 2, (n, 2))
    r = 0.7
    d = arc_segment_distance(c, r, start, sweep, a, b)
    t = np.linspace(0, 1, 2001)
    for k in range(n):
        arc = c[k] + r * np.column_stack([np.cos(start[k] + sweep[k] * t), np.sin(start[k] + sweep[k] * t)])
        sampled = LineString(arc).distance(LineString([a[k], b[k]]))
        sagitta = r * (1 - math.cos(sweep[k] / 4000))  # the sampled polyline is off the arc by at most this
        assert abs(d[k] - sampled) <= sagitta + 1e-12


def test_qfree_plan_exact_lists_its_arcs_and_keeps_its_exit_codes(capsys):
    import json

    from sim.cli import main

    assert main(["plan", "u_trap", "--json"]) == 0  # exact is the default for a disc
    out = json.loads(capsys.readouterr().out)
    assert out["cspace"] == "exact"
    arcs = [p["arc"] for p in out["pieces"] if p["arc"] is not None]
    assert arcs and all(a["radius"] == pytest.approx(0.23) for a in arcs)
    total = sum(
        math.dist(p["from"], p["to"]) if p["arc"] is None else p["arc"]["radius"] * abs(p["arc"]["sweep"])
        for p in out["pieces"]
    )
    assert total == pytest.approx(out["length"], rel=1e-12)
    lo, up = _bounds(load_scene("u_trap"))
    assert lo.length <= out["length"] <= up.length
    assert main(["plan", "narrow_passage", "--cspace", "exact"]) == 3  # no path: an outcome
    capsys.readouterr()
    # a point has no arcs: its visibility graph is the exact answer, with or without --cspace exact
    assert main(["plan", "u_trap", "--cspace", "exact", "--radius", "0", "--margin", "0", "--json"]) == 0
    point = json.loads(capsys.readouterr().out)
    assert main(["plan", "u_trap", "--method", "naive", "--radius", "0", "--margin", "0", "--json"]) == 0
    assert point["length"] == pytest.approx(json.loads(capsys.readouterr().out)["length"], rel=1e-12)
    assert main(["plan", "u_trap", "--method", "naive", "--json"]) == 0  # a graph option: polygonal
    assert json.loads(capsys.readouterr().out)["cspace"] == "polygonal"
    assert main(["plan", "u_trap", "--cspace", "exact", "--search", "dijkstra"]) == 2
    assert "takes no --method or --search" in capsys.readouterr().err


def test_qfree_plan_exact_draws_its_tangent_graph(tmp_path):
    from sim.cli import main

    png = tmp_path / "t.png"
    assert main(["plan", "lecture_convex", "--cspace", "exact", "--png", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000


@pytest.mark.parametrize(
    "scene",
    [load_scene("slalom"), load_scene("touching_overlapping"), generate_scene("concave-traps", 8282, 0)],
    ids=lambda s: s.name,
)
def test_qfree_run_on_the_exact_path_keeps_every_proof(scene, tmp_path):
    from sim.episode.config import EpisodeConfig
    from sim.episode.report import run_scene

    report, code = run_scene(
        EpisodeConfig(world=scene, size=(320, 240), cspace="exact", video=True), tmp_path
    )
    path, _, _ = _exact(scene)
    assert code == 0 and report["passed"] and report["contacts"] == 0 and report["overlap_pixels"] == 0
    assert report["min_clearance_m"] >= 0 and report["optimal_length_m"] == pytest.approx(path.length)
    assert report["cspace"] == "exact"
    lo, up = _bounds(scene)
    assert lo.length - 1e-9 <= report["optimal_length_m"] <= up.length + 1e-9


@pytest.mark.parametrize("seed", [1, 2])
def test_the_lazy_tangents_give_the_eager_paths_and_test_few_of_them(seed, monkeypatch):
    """The start's and goal's tangents are tested lazily, by a lower bound on the paths through them: the
    same path, piece for piece and bit for bit, as testing every tangent first, with fewer than half of
    them tested on a 400-vertex scene."""
    from dataclasses import replace

    from planner.arcs import TangentGraph
    from planner.generate import benchmark_scene, random_free_points
    from planner.plan import ExactPlanner

    scene = replace(benchmark_scene(400, seed), robot_radius=0.18, margin=0.05)
    planner = ExactPlanner.prepare(scene)
    g = planner.graph
    tested = []
    segments = TangentGraph._free_segments

    def counted(self, p, q, kp=None, kq=None):
        tested.append(len(p))
        return segments(self, p, q, kp, kq)

    monkeypatch.setattr(TangentGraph, "_free_segments", counted)
    pts = random_free_points(scene, 12, seed)
    for s, t in zip(pts[:6], pts[6:], strict=True):
        a, b = tuple(planner._local(s)), tuple(planner._local(t))
        tested.clear()
        lazy = g.shortest(a, b)
        lazy_tested = sum(tested)
        tested.clear()
        eager = g.shortest(a, b, lazy=False)
        assert lazy == eager
        assert lazy_tested < 0.5 * sum(tested)


# ---- the output-sensitive candidate set, against every pair and every edge


def _near_circle(n, r=3.0, centre=(10.0, 10.0)):
    a = 2 * math.pi * np.arange(n) / n
    return Polygon(np.column_stack([centre[0] + r * np.cos(a), centre[1] + r * np.sin(a)]))


def _scene_graph(scene):
    _, obs, R = _exact(scene)
    xmin, ymin, xmax, ymax = scene.bounds
    hx, hy = (xmax - xmin) / 2, (ymax - ymin) / 2
    return TangentGraph.build(
        obs, (-hx + R, -hy + R, hx - R, hy - R), R, Tolerance.for_bounds(scene.bounds).eps
    )


SENSITIVE_CASES = {
    "pentagons": lambda: _graph_of(_pentagons(60, 3), 60.0),
    "near-circle and squares": lambda: _graph_of(
        [_near_circle(400)]
        + [shapely.box(x, 2, x + 0.6, 2.6) for x in (2.0, 5.0, 14.0)]
        + [shapely.box(12.9, 9.0, 13.5, 9.6), shapely.box(9.8, 6.6, 10.3, 6.8)],  # within 2R of the circle
        20.0,
    ),
    "two near-circles, touching": lambda: _graph_of(
        [_near_circle(300, 2.0, (6, 10)), _near_circle(301, 2.0, (10, 10.5)), _near_circle(7, 1.0, (15, 4))],
        20.0,
    ),
    "touching_overlapping": lambda: _scene_graph(load_scene("touching_overlapping")),
}


@pytest.mark.parametrize("case", sorted(SENSITIVE_CASES))
def test_the_cone_filter_keeps_every_candidate_of_every_pair_in_order(case, monkeypatch):
    """The candidate tangents from the pairs the cones' intervals keep are those from every pair (the
    quadratic set), the same arrays in the same order; and on convex chains the filter does drop pairs."""
    import planner.arcs

    g = SENSITIVE_CASES[case]()
    pairs = g.pairs  # those the build constructed tangents for
    kept = [np.concatenate(x) for x in zip(*g._candidates(), strict=True)]
    monkeypatch.setattr(planner.arcs._Cones, "pairs", lambda self, i, j: (i, j))
    g_all = SENSITIVE_CASES[case]()
    every_pair = g_all.pairs
    every = [np.concatenate(x) for x in zip(*g_all._candidates(), strict=True)]
    assert len(kept[0]) > 0
    for a, b in zip(kept, every, strict=True):
        assert np.array_equal(a, b)
    n = len(g.centres)
    assert every_pair == n * (n - 1) // 2
    if "circle" in case:
        assert pairs < every_pair / 10, (pairs, every_pair)
    assert g.tangents == g_all.tangents and g.node_angle == g_all.node_angle


@pytest.mark.parametrize("case", sorted(SENSITIVE_CASES))
def test_the_edges_near_an_arc_are_every_edge_that_covers_part_of_it(case, monkeypatch):
    """The covered parts of every arc found from the edges near it (its disc, those behind it dropped) are
    those found from every edge of the scene; and a lone corner's arc has no part nearer than R - eps to
    any edge."""
    import planner.arcs

    g = SENSITIVE_CASES[case]()
    rho = [g.R - g.eps, g.R - 2 * g.eps]
    near = [g._covered(r) for r in rho]
    E = len(g._edges)
    monkeypatch.setattr(
        planner.arcs.TangentGraph,
        "_near_edges",
        lambda self, todo, rho: (np.repeat(todo, E), np.tile(np.arange(E), len(todo))),
    )
    for r, found in zip(rho, near, strict=True):
        every = g._covered(r)
        assert len(every[0]) > 0
        for a, b in zip(found, every, strict=True):
            assert np.array_equal(a, b)
    covered_circles = set(g._covered(g.R - g.eps)[0].tolist())
    alone = set(np.flatnonzero(g._alone).tolist())
    assert alone and not alone & covered_circles


def test_one_obstacle_of_5000_vertices_builds_in_bounded_memory():
    """A 5000-vertex near-circle with the default disc: the tangent graph's pairs and edges near each arc
    grow with the corners, not their square, and the build's peak allocation stays far under 500 MB."""
    import tracemalloc

    from planner.plan import Status, shortest
    from planner.scene import parse_scene

    poly = _near_circle(5000)
    scene = parse_scene(
        {
            "format": "qfree-scene/1",
            "name": "circle5000",
            "bounds": [0, 0, 20, 20],
            "start": [5, 10, 0],
            "goal": [15, 10.5],
            "obstacles": [{"name": "disc", "vertices": np.asarray(poly.exterior.coords)[:-1].tolist()}],
        }
    )
    tracemalloc.start()
    _, result = shortest(scene, cspace="exact")
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert result.status is Status.SOLVED and result.length > 10.0
    assert peak < 300e6, f"{peak / 1e6:.0f} MB"
