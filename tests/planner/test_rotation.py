"""Planning a rectangular robot in (x, y, theta) (planner/rotation.py): it turns in a room and drives through
a corridor its circumscribed disc cannot enter, and along a corridor with two bends; every motion is
re-checked against the true obstacles by placing the footprint every millimetre and every tenth of a degree;
a corridor narrower than the inscribed disc is no path, proved by the disc."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import box

from planner.cspace import footprint_at
from planner.footprint import disc_bounds
from planner.plan import Status
from planner.rotation import plan_footprint
from planner.scene import parse_scene
from tests.scenegen import RECT, two_bends, two_rooms


def placements(vertices, motions, start) -> list:
    """The footprint placed every 1 mm of driving and every 0.1 degree of turning along the motions."""
    x, y, theta = start
    out = [footprint_at(vertices, x, y, theta)]
    for m in motions:
        if m.kind == "rotate":
            assert math.hypot(m.x - x, m.y - y) < 1e-9, "a turn must happen where the robot is"
            sweep = (m.theta - theta) % (2 * math.pi) if m.turn > 0 else -((theta - m.theta) % (2 * math.pi))
            for a in np.linspace(0, sweep, max(2, int(abs(sweep) / math.radians(0.1)) + 1)):
                out.append(footprint_at(vertices, x, y, theta + a))
            theta = m.theta
        else:
            d = math.hypot(m.x - x, m.y - y)
            assert d < 1e-12 or abs(math.remainder(math.atan2(m.y - y, m.x - x) - theta, 2 * math.pi)) < 1e-9
            for t in np.linspace(0, 1, max(2, int(d / 1e-3) + 1)):
                out.append(footprint_at(vertices, x + t * (m.x - x), y + t * (m.y - y), theta))
            x, y = m.x, m.y
    return out


def replay(scene, vertices, motions, start) -> float:
    """The least gap [m] of the footprint to the obstacles and walls over the motions (0: a touch or an
    overlap), each placement checked exactly, independently of the planner's slices."""
    placed = np.array(placements(vertices, motions, start), dtype=object)
    arena = box(*scene.bounds)
    assert all(shapely.contains(arena, placed)), "the footprint left the arena"
    bodies = shapely.union_all([shapely.Polygon(o.vertices) for o in scene.obstacles] + [arena.exterior])
    shapely.prepare(bodies)
    assert not any(shapely.intersects(bodies, placed)), "the footprint overlaps an obstacle"
    return float(np.min(shapely.distance(bodies, placed)))


@pytest.mark.parametrize("width", [0.5, 0.7])
def test_a_robot_across_a_corridor_its_disc_cannot_enter_turns_and_drives_through(width):
    scene = parse_scene(two_rooms(width))
    assert disc_bounds(scene, RECT).verdict == "undecided"  # the circumscribed disc has no path
    plan = plan_footprint(scene, RECT)
    assert plan.status is Status.SOLVED and plan.how == "slices", plan.meaning
    assert plan.motions[0].kind == "rotate" and plan.motions[-1].kind == "drive"
    assert (plan.motions[-1].x, plan.motions[-1].y) == pytest.approx(scene.goal[:2])
    assert replay(scene, RECT, plan.motions, scene.start) >= scene.margin - 1e-9
    assert plan.length == pytest.approx(7.0, abs=0.2) and plan.turned == pytest.approx(math.pi / 2, abs=0.2)


@pytest.mark.slow  # 7 s here: a 14 x 8 m lattice of 72 slices
def test_a_corridor_with_two_bends_turning_at_the_junctions():
    scene = parse_scene(two_bends(0.6))
    assert disc_bounds(scene, RECT).verdict == "undecided"
    plan = plan_footprint(scene, RECT, goal_heading=math.pi)
    assert plan.status is Status.SOLVED, plan.meaning
    assert replay(scene, RECT, plan.motions, scene.start) >= scene.margin - 1e-9
    last = plan.motions[-1]
    assert last.kind == "rotate" and (last.x, last.y) == pytest.approx(scene.goal[:2])
    assert math.remainder(last.theta - math.pi, 2 * math.pi) == pytest.approx(0, abs=1e-12)
    turns = [m for m in plan.motions if m.kind == "rotate"]
    assert len(turns) >= 3  # out of the first room's heading, at each junction, and to the goal's heading


def test_the_disc_bounds_of_one_world_are_built_once_whatever_the_query():
    """Many queries of one world (the bench's, a run's) share the two disc planners' builds, and get the
    plans a fresh build gives."""
    from dataclasses import replace

    from planner.plan import BUILDS, ExactPlanner

    scene = parse_scene(two_rooms(0.55, room=3.6))  # a world no other test prepares
    before = BUILDS["exact"]
    first = disc_bounds(scene, RECT)
    moved = replace(scene, start=(1.0, 1.0, 0.0))
    second = disc_bounds(moved, RECT)
    assert first.verdict == second.verdict == "undecided"
    assert BUILDS["exact"] - before == 2  # the inscribed disc and the circumscribed one, once each
    fresh = ExactPlanner.prepare(moved, radius=second.inscribed, margin=moved.margin)
    direct = fresh.query(moved.start[:2], moved.goal[:2])
    assert second.inner.waypoints == direct.waypoints and second.inner.length == direct.length


def test_a_corridor_narrower_than_the_inscribed_disc_is_no_path_proved_by_the_disc():
    plan = plan_footprint(parse_scene(two_rooms(0.38)), RECT)
    assert plan.status is Status.NO_PATH and plan.how == "inscribed_disc" and "a proof" in plan.meaning
    assert plan.motions == () and plan.expanded == 0


def test_a_corridor_the_swept_slices_cannot_pass_is_no_path_at_that_resolution():
    """0.42 m: wider than the footprint plus margin (0.40 m) but not than its sweep over a 5-degree slice;
    1-degree slices pass it."""
    scene = parse_scene(two_rooms(0.42, room=2.2))
    plan = plan_footprint(scene, RECT)
    assert plan.status is Status.NO_PATH and plan.how == "slices"
    assert "no path in 72 orientation slices on a 0.05 m lattice" in plan.meaning
    finer = plan_footprint(scene, RECT, k_count=360)
    assert finer.status is Status.SOLVED and finer.how == "slices"
    assert replay(scene, RECT, finer.motions, scene.start) >= scene.margin - 1e-9


def test_a_search_stopped_at_its_node_limit_says_undecided(monkeypatch):
    import planner.rotation

    monkeypatch.setattr(planner.rotation, "MAX_NODES", 1000)
    plan = plan_footprint(parse_scene(two_rooms(0.42, room=2.2)), RECT)
    assert plan.status is Status.NO_PATH and plan.expanded == 1001
    assert "before the search's limit of 1,000 nodes" in plan.meaning and "undecided" in plan.meaning


def test_a_goal_heading_the_footprint_cannot_take_there_is_an_invalid_goal():
    data = two_rooms(0.7, room=2.2)
    data["goal"] = [3.2, 1.1]  # in the corridor: across it the rectangle does not fit
    plan = plan_footprint(parse_scene(data), RECT, goal_heading=math.pi / 2)
    assert plan.status is Status.INVALID_GOAL and plan.how == "slices"
    along = plan_footprint(parse_scene(data), RECT, goal_heading=0.0)
    assert along.status is Status.SOLVED
    assert replay(parse_scene(data), RECT, along.motions, tuple(data["start"])) >= 0.05 - 1e-9


def test_an_open_scene_follows_the_circumscribed_disc_at_any_heading():
    scene = parse_scene(two_rooms(1.6))
    plan = plan_footprint(scene, RECT, goal_heading=-math.pi / 2)
    assert plan.status is Status.SOLVED and plan.how == "circumscribed_disc"
    assert replay(scene, RECT, plan.motions, scene.start) >= scene.margin - 2e-3  # the arcs' chords
    assert plan.motions[-1].theta == pytest.approx(-math.pi / 2)


# the scene format and the command line


def footprint_scene(width: float, room: float = 2.2, heading: float | None = None) -> dict:
    data = two_rooms(width, room=room)
    data["robot"] = {"footprint": [list(v) for v in RECT]}
    if heading is not None:
        data["goal"] = [*data["goal"], heading]
    return data


def test_a_footprint_scene_round_trips_and_names_its_bad_fields(tmp_path):
    import json

    from planner.errors import SceneError

    scene = parse_scene(footprint_scene(0.7, heading=1.0))
    assert scene.footprint == tuple(RECT) and scene.goal_heading == 1.0
    assert scene.robot_radius == pytest.approx(math.hypot(0.45, 0.15))  # the disc that holds it
    assert parse_scene(json.loads(json.dumps(scene.to_dict()))) == scene
    assert scene.transformed(2.0).footprint == tuple((2 * x, 2 * y) for x, y in RECT)
    bad = [
        ({"footprint": [[0, 0], [1, 1], [1, 0], [0, 1]]}, "robot.footprint: polygon is not simple"),
        ({"footprint": [[0, 0], [1, 0]]}, "robot.footprint: needs 3 to 64 vertices, got 2"),
        ({"footprint": [[0, 0], [1, 0], [0, "x"]]}, "robot.footprint[2][1]: expected a number"),
        ({"footprint": [[0, 0], [1, 0], [2, 0]]}, "robot.footprint: polygon"),
        ({"footprint": [list(v) for v in RECT], "radius": 0.2}, "robot: give radius (a disc) or footprint"),
        ({"footprint": [[0, 0], [90, 0], [0, 1]]}, "robot.footprint: reaches 90 m from the axle"),
    ]
    for robot, problem in bad:
        data = footprint_scene(0.7)
        data["robot"] = robot
        with pytest.raises(SceneError) as caught:
            parse_scene(data, "s.json")
        assert str(caught.value).startswith("s.json: ") and problem in str(caught.value)
    data = footprint_scene(0.7)
    data["goal"] = [1, 2, 3, 4]
    with pytest.raises(SceneError, match=r"goal: expected \[x, y\] or \[x, y, heading\]"):
        parse_scene(data, "s.json")


def test_qfree_plan_lists_a_footprints_motions_and_proves_no_path_in_json(tmp_path, capsys):
    import json

    from sim.cli import main

    path = tmp_path / "rooms.json"
    path.write_text(json.dumps(footprint_scene(0.7)))
    assert main(["plan", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "solved" and out["robot"] == "footprint" and out["how"] == "slices"
    assert [m["motion"] for m in out["motions"]] == ["rotate", "drive"] and out["motions"][0]["turn"] in (
        "cw",
        "ccw",
    )
    assert out["slices"] == 72 and out["resolution"] == 0.05
    narrow = tmp_path / "narrow.json"
    narrow.write_text(json.dumps(footprint_scene(0.38)))
    assert main(["plan", str(narrow)]) == 3
    assert "no path at all: the inscribed disc about the axle has none (a proof)" in capsys.readouterr().out
    for extra, flag in ((["--radius", "0.2"], "--radius"), (["--method", "naive"], "--method")):
        assert main(["plan", str(path), *extra]) == 2
        assert f"qfree plan: {flag}: " in capsys.readouterr().err
    assert main(["plan", str(path), "--resolution", "0.0001"]) == 2
    assert "take a coarser lattice" in capsys.readouterr().err


def test_qfree_cspace_draws_a_footprint_scenes_slices_with_its_path(tmp_path, capsys):
    import json

    from sim.cli import main

    path = tmp_path / "rooms.json"
    path.write_text(json.dumps(footprint_scene(0.7)))
    png = tmp_path / "cs.png"
    assert main(["cspace", str(path), "--slices", "8", "--path", "--png", str(png)]) == 0
    assert "path: solved (slices: " in capsys.readouterr().out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 30_000
    assert main(["cspace", str(path), "--slices", "721", "--png", str(png)]) == 2


# an independent cross-check: OMPL's RRT-Connect in SE(2) with an exact validity checker


_SEEDED: list[bool] = []


def ompl_path(scene, vertices, goal_heading: float, budget: float = 2.0):
    """OMPL's RRT-Connect path in SE(2) for the footprint (clear by the margin), re-checked exactly along
    its interpolation; None when OMPL found none in ``budget`` s or its path fails the exact check (its
    discrete motion checks can miss a thin obstacle)."""
    from ompl import util as ou

    from tests.oracle import ompl_se2_setup

    if not _SEEDED:  # OMPL takes a seed once per process, before it first samples: the same runs every time
        ou.RNG.setSeed(14)
        _SEEDED.append(True)
    setup, valid = ompl_se2_setup(scene, vertices, goal_heading)
    if not setup.solve(budget) or not setup.haveExactSolutionPath():
        return None
    path = setup.getSolutionPath()
    path.interpolate(3000)
    states = [
        (path.getState(i).getX(), path.getState(i).getY(), path.getState(i).getYaw())
        for i in range(path.getStateCount())
    ]
    return states if all(valid(*s) for s in states) else None


RESOLVED_WIDTH = 0.52
"""At 72 slices and 0.05 m the rectangle's sweep over a slice needs about 0.463 m of corridor; from here on
the strip of free positions is wider than one lattice spacing, so a lattice row always lies in it."""


def test_whenever_ompl_finds_a_path_qfree_finds_one_and_every_qfree_path_replays_clear():
    """On 8 random two-room scenes. Where the corridor leaves less than one lattice spacing beyond the
    sweep (narrower than ``RESOLVED_WIDTH``) qfree's answer is the resolution's and is not compared."""
    rng = np.random.default_rng(14)
    ompl_found = both_failed = compared = 0
    for case in range(8):
        width = float(rng.uniform(0.34, 0.9))
        data = two_rooms(width, room=2.2)
        data["start"] = [*rng.uniform(0.6, 1.6, 2).tolist(), float(rng.uniform(-math.pi, math.pi))]
        data["goal"] = [float(rng.uniform(4.8, 5.8)), float(rng.uniform(0.6, 1.6))]
        heading = float(rng.uniform(-math.pi, math.pi))
        scene = parse_scene(data)
        plan = plan_footprint(scene, RECT, goal_heading=heading)
        if plan.status is Status.SOLVED:
            assert replay(scene, RECT, plan.motions, scene.start) >= scene.margin - 1e-9, case
        other = ompl_path(scene, RECT, heading)
        if other is not None:
            ompl_found += 1
            if width >= RESOLVED_WIDTH:
                compared += 1
                assert plan.status is Status.SOLVED, (case, width, plan.meaning)
        elif plan.status is not Status.SOLVED:
            both_failed += 1
    assert compared >= 3 and both_failed >= 1, (ompl_found, compared, both_failed)  # neither side is vacuous


def test_the_compiled_sums_are_minkowski_sum_convex_bit_for_bit():
    """The slices' compiled batch of Minkowski sums gives :func:`minkowski_sum_convex`'s vertices exactly, on
    random convex polygons from 3 to 40 vertices, nearly parallel edges and degenerate slivers included."""
    import shapely

    from planner._minkowski_kernel import sums_with
    from planner.cspace import convex_ring, minkowski_sum_convex

    rng = np.random.default_rng(5)
    polys = []
    for i in range(300):
        pts = rng.normal(size=(int(rng.integers(3, 41)), 2)) * rng.uniform(1e-3, 1e3)
        if i % 7 == 0:
            pts[:, 1] *= 1e-7  # a sliver: nearly every edge nearly parallel
        hull = np.asarray(shapely.convex_hull(shapely.multipoints(pts)).exterior.coords)[:-1]
        if len(hull) >= 3:
            polys.append(hull)
    rings = [convex_ring(p) for p in polys]
    starts = np.cumsum([0] + [len(r) for r in rings]).astype(np.int64)
    for t in polys[:20]:
        got, at = sums_with(np.vstack(rings), starts, convex_ring(t))
        for q, p in enumerate(polys):
            want = minkowski_sum_convex(p, t)
            assert np.array_equal(got[at[q] : at[q + 1]], want)
