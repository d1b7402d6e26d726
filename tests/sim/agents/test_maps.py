"""Maps that are wrong: the scene flags, the seeded perturbations, the planned agent failing honestly, the
hybrid agent reaching the goal anyway, and the measured Criteria For Selection table."""

import csv
import io
import json

import pytest

from planner.errors import SceneError, UsageError
from planner.generate import generate_scene
from planner.perturb import parse_ops, perturb
from planner.plan import Status, plan
from planner.scene import load_scene, parse_scene
from sim.cli import main
from sim.episode.config import EpisodeConfig
from sim.episode.loop import run_episode
from sim.episode.report import run_scene
from sim.episode.think import rates_said


def scene_dict(obstacles, start=(1.0, 3.0), goal=(9.0, 3.0), bounds=(0, 0, 10, 6), name="held"):
    return {
        "format": "qfree-scene/1",
        "name": name,
        "bounds": list(bounds),
        "robot": {"radius": 0.18},
        "margin": 0.05,
        "start": [start[0], start[1], 0.0],
        "goal": list(goal),
        "obstacles": obstacles,
    }


def rect(x0, y0, x1, y1, **flags):
    return {"vertices": [[x0, y0], [x1, y0], [x1, y1], [x0, y1]], **flags}


# ---- the format


def test_the_flags_split_world_and_map_and_old_files_read_as_before():
    s = parse_scene(
        scene_dict([rect(4, 1, 5, 2), rect(4, 3, 5, 4, in_map=False), rect(6, 1, 7, 2, in_world=False)])
    )
    assert [o.name for o in s.as_world().obstacles] == ["obstacle0", "obstacle1"]
    assert [o.name for o in s.as_map().obstacles] == ["obstacle0", "obstacle2"]
    assert parse_scene(s.to_dict()) == s
    plain = load_scene("u_trap")
    assert plain.map_is_world and "in_map" not in json.dumps(plain.to_dict())
    with pytest.raises(
        SceneError, match=r"obstacles\[0\]: obstacle 'ghost' is in neither the map nor the world"
    ):
        parse_scene(scene_dict([rect(4, 1, 5, 2, name="ghost", in_map=False, in_world=False)]))
    with pytest.raises(SceneError, match=r"obstacles\[0\]\.in_map: expected true or false"):
        parse_scene(scene_dict([rect(4, 1, 5, 2, in_map=0)]))


# ---- the perturbations


@pytest.mark.parametrize(
    "ops", ["unmapped:0.5", "blocker:1", "phantom:1", "jitter:0.05", "shift:0.3", "rotate:4", "no_map"]
)
def test_perturbations_are_seeded_and_keep_the_world(ops):
    scene = generate_scene("rooms-corridors", 9, 1)
    a, b, c = perturb(scene, ops, 1), perturb(scene, ops, 1), perturb(scene, ops, 2)
    assert a.to_dict() == b.to_dict()
    world = a.as_world()
    if not ops.startswith("blocker"):  # every op but blocker leaves the world as it was
        assert [o.vertices for o in world.obstacles] == [o.vertices for o in scene.obstacles]
    assert plan(world).solved  # the world keeps a path
    if ops.startswith("blocker"):  # the blocker is in the world only: the map is the original
        assert [o.vertices for o in a.as_map().obstacles] == [o.vertices for o in scene.obstacles]
        assert len(world.obstacles) == len(scene.obstacles) + 1
    else:
        assert [o.vertices for o in a.as_map().obstacles] != [o.vertices for o in scene.obstacles]
    if ops not in ("no_map", "rotate:4"):  # no_map has nothing to draw; rotate draws only the sign
        assert a.to_dict() != c.to_dict()  # another seed, another perturbation


def test_each_perturbation_does_what_it_says():
    scene = generate_scene("convex-sparse", 4, 0)
    n = len(scene.obstacles)
    half = perturb(scene, "unmapped:0.5", 0)
    assert len(half.as_map().obstacles) == n - round(n / 2 + 1e-9) and len(half.as_world().obstacles) == n
    assert perturb(scene, "no_map", 0).as_map().obstacles == ()
    blocked = perturb(scene, "blocker:1", 0)
    blocker = [o for o in blocked.obstacles if not o.in_map]
    assert len(blocker) == 1
    from shapely.geometry import LineString

    assert LineString(plan(scene).waypoints).intersects(blocker[0].polygon)  # across the map's path
    assert plan(blocked.as_world()).length > plan(scene).length  # the world still has a (longer) path
    rooms = generate_scene("rooms-corridors", 9, 1)
    shut = perturb(rooms, "phantom:1", 0)
    ghost = [o for o in shut.obstacles if not o.in_world]
    assert len(ghost) == 1
    m = plan(shut.as_map())
    assert m.status is Status.NO_PATH or m.length > plan(rooms).length + 0.5  # a door the map shows closed


def test_bad_perturbations_are_one_line_errors():
    for text, problem in [
        ("unmapped", "needs a number"),
        ("unmapped:2", "fraction"),
        ("blocker:1.5", "whole number"),
        ("teleport:1", "unknown perturbation"),
        ("no_map:1", "no value"),
        ("jitter:nan", "finite"),
    ]:
        with pytest.raises(UsageError, match=problem):
            parse_ops(text)


def test_qfree_scenes_perturb_writes_a_replayable_scene(tmp_path, capsys):
    out = tmp_path / "p.json"
    assert (
        main(["scenes", "perturb", "u_trap", "--perturb", "blocker:1", "--seed", "3", "--out", str(out)]) == 0
    )
    again = tmp_path / "q.json"
    assert (
        main(["scenes", "perturb", "u_trap", "--perturb", "blocker:1", "--seed", "3", "--out", str(again)])
        == 0
    )
    assert out.read_bytes() == again.read_bytes()
    data = json.loads(out.read_text())
    assert sum(o.get("in_map") is False for o in data["obstacles"]) == 1
    assert main(["plan", str(out), "--map", "--json"]) == 0 and main(["plan", str(out), "--json"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    on_map, on_world = json.loads(lines[-2]), json.loads(lines[-1])
    # the blocker lies across the map's optimal path; the world's avoids it (here by the U's mirror image,
    # of the same length: the world's optimum is never shorter than the map's)
    from shapely.geometry import LineString, Polygon

    blocker = Polygon(next(o["vertices"] for o in data["obstacles"] if o.get("in_map") is False))
    assert LineString(on_map["path"]).intersects(blocker)
    r = data["robot"]["radius"] + data["margin"]
    assert LineString(on_world["path"]).distance(blocker) >= r - 1e-6
    assert on_world["length"] >= on_map["length"] - 1e-9


# ---- the agents under wrong maps (held-out scenes, PyBullet, all three proofs)


def run_both(tmp_path, data):
    path = tmp_path / f"{data['name']}.json"
    path.write_text(json.dumps(data))
    scene = load_scene(path)
    out = {}
    for agent in ("planned", "hybrid"):
        out[agent] = run_scene(
            EpisodeConfig(world=scene, agent=agent, size=(160, 120), video=True), tmp_path / agent
        )
    return out


def clean(report):
    return report["contacts"] == 0 and report["overlap_pixels"] == 0 and report["min_clearance_m"] >= 0


def test_an_unmapped_obstacle_across_the_short_way(tmp_path):
    """A wall with a gap on each side; the map lacks the box that closes the near gap."""
    data = scene_dict(
        [rect(4.8, 0.0, 5.2, 2.2), rect(4.8, 3.4, 5.2, 4.6), rect(4.55, 2.2, 5.45, 3.4, in_map=False)],
        start=(1.5, 2.8),
        goal=(8.5, 2.6),
        bounds=(0, 0, 10, 6),
        name="unmapped_gap",
    )
    (planned, _), (hybrid, code) = run_both(tmp_path, data).values()
    assert planned["outcome"] != "success" and clean(planned)  # stops before the box, never touches it
    assert code == 0 and hybrid["outcome"] == "success" and clean(hybrid)
    assert hybrid["checks_run"] == ["contacts", "geometry", "camera"]


def test_a_phantom_wall_closing_the_only_opening(tmp_path):
    data = scene_dict(
        [
            rect(4.8, 0.0, 5.2, 2.5),
            rect(4.8, 3.5, 5.2, 6.0),
            rect(4.7, 2.4, 5.3, 3.6, name="ghost", in_world=False),
        ],
        start=(1.5, 1.5),
        goal=(8.5, 4.5),
        name="phantom_door",
    )
    runs = run_both(tmp_path, data)
    (planned, planned_code), (hybrid, hybrid_code) = runs.values()
    assert planned_code == 3 and planned["outcome"] == "no_path"
    assert hybrid_code == 0 and hybrid["outcome"] == "success" and clean(hybrid)


def test_unmapped_clutter_on_the_straight_line(tmp_path):
    boxes = [
        rect(x, y, x + 0.3, y + 0.3, in_map=False)
        for x, y in ((3.0, 2.8), (4.6, 2.6), (6.2, 3.0), (7.4, 2.7))
    ]
    data = scene_dict(boxes, start=(1.0, 3.0), goal=(9.0, 3.0), name="clutter")
    (planned, _), (hybrid, code) = run_both(tmp_path, data).values()
    assert planned["contacts"] == 0 and planned["min_clearance_m"] >= 0  # planned never touches anything
    assert code == 0 and clean(hybrid)


@pytest.mark.parametrize(
    "family,index", [("convex-sparse", 0), ("concave-traps", 1), ("rooms-corridors", 2), ("mazes", 0)]
)
def test_with_a_perfect_map_hybrid_matches_planned(family, index):
    scene = generate_scene(family, 31, index)
    a = run_episode(EpisodeConfig(world=scene, agent="planned", backend="kinematic"))
    b = run_episode(EpisodeConfig(world=scene, agent="hybrid", backend="kinematic"))
    assert a.outcome == b.outcome == "success"
    assert b.path_length == pytest.approx(a.path_length, rel=0.05)
    assert b.agent_stats["replans"] == 0


def test_the_criteria_table_is_deterministic(tmp_path):
    """Two runs of one grid give the same bytes; the table names its agents and conditions, and its first
    line is the command line of the grid run (the default ranges, rays and bump ring, said of a grid built
    from the same flags without them: those cells are the Criteria tests', tests/sim/experiments)."""
    from sim.cli import build_parser
    from sim.cli.architectures import grid_of
    from sim.experiments.cells import grid_jobs

    outs = []
    names = ("episodes.csv", "cells.csv", "criteria.md", "knowledge.png")
    base = ["architectures", "--families", "u-trap", "--episodes", "1", "--workers", "2"]
    base += ["--errors", "none;no_map", "--backend", "kinematic"]
    base += ["--complications", "odom:0.05", "--latencies", "none"]
    for k in range(2):
        out = tmp_path / str(k)
        argv = [base[0], "--out", str(out), *base[1:], "--ranges", "none", "--rays", "none", "--no-bump"]
        assert main(argv) == 0
        outs.append([(out / f).read_bytes() for f in names])
    assert outs[0] == outs[1]
    table = outs[0][2].decode()
    assert "| **correctness and completeness** |" in table and "hybrid: hybrid" in table
    assert "reactive: vfh" in table and "behavior-based: subsumption" in table
    assert "**behavior-based** (best; median)" in table
    assert "| success, exact map + `odom:0.05` (the first seed) |" in table
    assert "| success, pooled (1 family; pooled over the 2 map errors) |" in table
    assert "`enclosed`" not in table and "first 5" not in table  # said of this grid only
    assert "counted-work model (`--think model`)" in table
    assert table.startswith(
        "# Criteria For Selection, measured\n\n`qfree architectures --out DIR --families u-trap --errors "
        '"none;no_map" --knowledge "unmapped:0.75" --ranges none --rays none --complications "odom:0.05" '
        "--episodes 1 "
        "--complication-seeds 1 --range-seeds 1 --seed 0 --latencies none --backend kinematic --think model "
        "--time-limit theory --no-bump`: 8 agents on the "
        "same seeded scenes (`u-trap`; 1 seed from 0 each)"
    )
    defaults = grid_of(build_parser().parse_args([*base, "--out", str(tmp_path / "unused")]))
    assert defaults.command().startswith(
        'qfree architectures --out DIR --families u-trap --errors "none;no_map" --knowledge "unmapped:0.75" '
        '--ranges 1,2 --rays 8,18 --complications "odom:0.05" --episodes 1 --complication-seeds 1'
    )
    rows = list(csv.DictReader(io.StringIO(outs[0][0].decode())))
    assert list(rows[0])[:8] == [
        "episode",
        "family",
        "scene",
        "seed",
        "map_error",
        "agent",
        "lidar_range",
        "lidar_rays",
    ]
    assert [int(r["episode"]) for r in rows] == list(range(len(rows)))  # one row per distinct episode
    cells = list(csv.DictReader(io.StringIO(outs[0][1].decode())))
    assert {(c["condition"], c["lidar_range"], c["lidar_rays"]) for c in cells} == {
        ("", "4.0", "72"),
        ("no_map", "4.0", "72"),
        ("unmapped:0.75", "4.0", "72"),
        ("odom:0.05", "4.0", "72"),
    }
    assert {(c.condition, c.lidar, c.rays) for c in grid_jobs(defaults)[1]} == {
        ("", 4.0, 72),
        ("no_map", 4.0, 72),
        ("unmapped:0.75", 4.0, 72),
        ("", 1.0, 72),
        ("", 2.0, 72),
        ("", 4.0, 8),
        ("", 4.0, 18),
        ("", 4.0, 0),  # the bump ring's
        ("odom:0.05", 4.0, 72),
    }  # the flags' defaults add the short ranges, the few-ray lidars and the bump ring
    by = {int(r["episode"]): r for r in rows}
    for c in cells:  # each cell names an episode of its agent, run with the map error it stands for or none
        r = by[int(c["episode"])]
        run = (r["agent"], r["family"], r["lidar_range"], r["lidar_rays"])
        assert run == (c["agent"], c["family"], c["lidar_range"], c["lidar_rays"])
        assert r["map_error"] in (c["condition"], "")
    reactive = [
        c for c in cells if c["agent"] == "bug0" and c["lidar_range"] == "4.0" and c["lidar_rays"] == "72"
    ]
    assert len(reactive) == 4 and len({c["episode"] for c in reactive}) == 2  # map errors share; odom not


def test_architectures_runs_exactly_the_cells_its_flags_ask_for(tmp_path, capsys):
    """The smallest grid the flags allow: one family, one seed, the exact map, no knowledge curve, no short
    lidars, no complications: one episode per agent, and criteria.md says nothing of what did not run."""
    (tmp_path / "knowledge.png").write_bytes(b"a chart of an earlier grid")
    argv = ["architectures", "--out", str(tmp_path), "--families", "convex-sparse", "--errors", "none"]
    argv += ["--episodes", "1", "--knowledge", "none", "--ranges", "none", "--complications", "none"]
    argv += ["--rays", "none", "--no-bump"]
    argv += ["--max-time", "60"]  # the kinds of cells are the point, not how long an episode may last
    assert main([*argv, "--latencies", "none", "--backend", "kinematic", "--workers", "1"]) == 0
    assert "8 episodes (8 grid cells) in" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "cells.csv",
        "criteria.md",
        "episodes.csv",
        "sweep.json",
        "timing.csv",
        "timing.md",
    ]
    table = (tmp_path / "criteria.md").read_text()
    command = table.split("`")[1]
    assert command.startswith("qfree architectures --out DIR --families convex-sparse --errors")
    table = table.replace(command, "").replace(rates_said(), "")  # the model's calibration is not the grid's
    for unsaid in (
        "pooled",
        "enclosed",
        "complication",
        "lidar 1",
        "knowledge.png",
        "first 5",
        "seeds",
        "latency",
    ):
        assert unsaid not in table, unsaid
    assert "under the map error exact." in table and "| success, map: exact |" in table


def test_the_hybrids_sensed_pieces_are_the_buffered_runs_hulls_to_the_byte():
    """padded_hulls (each point's padded disc, hulled per run) gives, byte for byte, what
    ``MultiPoint(run).buffer(pad, quad_segs=2).convex_hull`` gives: runs of one to four returns along a
    boundary, spread or bunched, with repeated returns."""
    import numpy as np
    from shapely.geometry import MultiPoint

    from sim.agents.hybrid import padded_hulls

    rng = np.random.default_rng(4)
    pts = np.cumsum(rng.normal(0, 0.04, (3000, 2)), axis=0) + rng.uniform(-10, 10, 2)
    pts[rng.random(3000) < 0.05] = pts[0]  # repeated returns
    runs, k = [], 0
    while k < len(pts) - 4:
        n = int(rng.integers(1, 5))
        runs.append(np.arange(k, k + n))
        k += n
    for pad in (0.03, 0.1):
        want = [MultiPoint(pts[r]).buffer(pad, quad_segs=2).convex_hull.wkb for r in runs]
        assert [g.wkb for g in padded_hulls(pts, runs, pad)] == want
    assert padded_hulls(pts, [], 0.1) == []
