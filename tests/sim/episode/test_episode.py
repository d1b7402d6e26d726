"""The one episode pipeline: every registered agent through ``qfree run`` with the three proofs, a run and
the matching compare row agree, world and map apart, workers do not change rows, a new agent needs only the
protocol, and the kinematic double moves as PyBullet does."""

import csv
import json
import math

import numpy as np
import pytest

from planner.scene import load_scene
from sim.agents import REGISTRY, register
from sim.cli import main
from sim.episode.config import EpisodeConfig
from sim.episode.loop import run_episode
from sim.episode.report import run_scene
from sim.output.video import read_frame_count
from tests.helpers import Ram, one_row
from tests.scenegen import make, pillars, rotated_u_trap


@pytest.mark.parametrize("agent", list(REGISTRY))
def test_every_registered_agent_runs_through_qfree_run_with_three_proofs(agent, tmp_path, capsys):
    path = tmp_path / "pillars.json"
    path.write_text(json.dumps(pillars().to_dict()))
    out = tmp_path / "out"
    code = main(["run", str(path), "--agent", agent, "--out", str(out), "--size", "160x120"])
    report = json.loads((out / "pillars.json").read_text())
    assert code == 0, report["outcome"]
    assert report["agent"] == agent and report["outcome"] == "success" and report["passed"] is True
    assert report["checks_run"] == ["contacts", "geometry", "camera"]
    assert report["contacts"] == 0 and report["overlap_pixels"] == 0 and report["min_clearance_m"] >= 0
    frames, codec = read_frame_count(out / "pillars.mp4")
    assert codec.startswith("h264") and frames == report["frames_checked"] > 50
    assert (out / "pillars.png").stat().st_size > 10_000
    assert (report["waypoints"] != []) == REGISTRY[agent].uses_map


def test_a_run_and_the_matching_compare_row_report_the_same_episode(tmp_path):
    """``qfree run --agent bug2`` (camera on) and ``qfree compare`` (camera off) on one held-out U-trap and
    seed: same path length, contacts and clearance, so the camera does not touch the physics either."""
    scene = rotated_u_trap(1.8, 2.0, 0.25, 0.6, 1.2, 1.4)
    path = tmp_path / "u.json"
    path.write_text(json.dumps(scene.to_dict()))
    report, code = run_scene(
        EpisodeConfig(world=scene, agent="bug2", size=(160, 120), seed=3, video=True), None
    )
    assert code == 0
    out = tmp_path / "cmp"
    argv = [
        "compare",
        "--agents",
        "bug2",
        "--scenes",
        str(path),
        "--seed",
        "3",
        "--out",
        str(out),
        "--no-video",
    ]
    assert main(argv) == 0
    (row,) = list(csv.DictReader((out / "episodes.csv").open()))
    assert row["outcome"] == report["outcome"] == "success"
    assert float(row["path_length"]) == pytest.approx(report["executed_length_m"], abs=1e-6)
    assert int(row["contacts"]) == report["contacts"] == 0
    assert float(row["min_clearance"]) == pytest.approx(report["min_clearance_m"], abs=1e-6)
    assert int(row["steps"]) == len(report["trajectory"]) - 1
    assert row["checks_run"] == "contacts+geometry" and row["overlap_pixels"] == ""


def test_world_and_map_are_two_values():
    """The map the planned agent is given decides its plan; the world decides what it meets and what the
    proofs check: on a map without the U the plan runs straight at the U's back wall."""
    from dataclasses import replace

    world = load_scene("u_trap")
    seen = run_episode(EpisodeConfig(world=world, agent="planned", backend="kinematic"))
    told = run_episode(
        EpisodeConfig(world=world, agent="planned", map=replace(world, obstacles=()), max_steps=300)
    )
    assert seen.outcome == "success" and len(seen.waypoints) > 2 and seen.proofs["contacts"] == 0
    assert len(told.waypoints) == 2  # a straight line on an empty map
    # its lidar-checked arc stops it before the wall the map lacks: blocked, never through it
    assert told.outcome == "blocked" and told.proofs["contacts"] == 0
    assert 0 <= told.proofs["min_clearance_m"] < 0.2  # stopped just short of it


def test_rows_are_identical_with_one_and_two_workers(tmp_path):
    outs = []
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        argv = [
            "compare",
            "--agents",
            "planned,bug1,tangentbug",
            "--family",
            "convex-sparse",
            "--episodes",
            "2",
        ]
        argv += [
            "--seed",
            "5",
            "--backend",
            "kinematic",
            "--workers",
            str(workers),
            "--out",
            str(out),
            "--no-video",
        ]
        assert main(argv) == 0
        outs.append((out / "episodes.csv").read_text())
    assert outs[0] == outs[1] and len(outs[0].splitlines()) == 7


@pytest.fixture
def ram():
    register("ram", order=99)(Ram)
    yield "ram"
    REGISTRY.pop("ram")


def test_a_new_agent_needs_only_the_protocol_and_a_collision_is_an_outcome(ram):
    row = one_row(ram, load_scene("u_trap"), "test", 0, "pybullet")
    assert row["outcome"] == "collision" and row["contacts"] >= 1
    assert row["min_clearance"] < 0.003  # touching, within Bullet's collision margin
    assert row["sim_time"] == pytest.approx(5.0 + (6.0 - 1.5 - 0.18) / 0.5, abs=1.5)  # drive there, 5 s stuck


def test_kinematic_motion_matches_pybullet_on_the_same_commands():
    """The kinematic double is the PyBullet robot without dynamics: after a ramp it follows the same
    commands to within 5 cm and 3 degrees over 6 s of driving (the robot's own lag and slip)."""
    from sim.env.nav import NavEnv

    scene = make([], (2.0, 2.0), (18.0, 18.0), bounds=(0, 0, 20, 20), radius=0.18, margin=0.05)
    envs = [NavEnv(scene=scene, backend=b) for b in ("pybullet", "kinematic")]
    for e in envs:
        e.reset(seed=0)
    worst = [0.0, 0.0]
    for k in range(60):
        a = np.array([0.6, 0.4 * math.sin(k / 10)]) * min(1.0, (k + 1) / 5)
        poses = [e.step(a)[0]["pose"] for e in envs]
        worst[0] = max(worst[0], math.dist(poses[0][:2], poses[1][:2]))
        worst[1] = max(worst[1], abs(math.remainder(poses[0][2] - poses[1][2], 2 * math.pi)))
    for e in envs:
        e.close()
    assert worst[0] < 0.05 and worst[1] < math.radians(3), worst


def held_out(seed):
    """A scene no test or bundle holds: 3 to 5 random convex or L-shaped obstacles in a 12 x 9 arena, at
    least 1.2 m apart and from the walls, start and goal on opposite sides."""
    from shapely.geometry import MultiPoint, Polygon

    rng = np.random.default_rng(seed)
    polys = []
    while len(polys) < rng.integers(3, 6) and len(polys) < 5:
        c = rng.uniform((3.0, 1.8), (9.0, 7.2))
        if rng.random() < 0.3:  # an L
            a, b, t = rng.uniform(0.8, 1.8), rng.uniform(0.8, 1.8), rng.uniform(0.2, 0.4)
            p = Polygon([(0, 0), (a, 0), (a, t), (t, t), (t, b), (0, b)])
            ang = rng.uniform(0, 2 * math.pi)
            from shapely import affinity

            p = affinity.translate(affinity.rotate(p, ang, origin=(0, 0), use_radians=True), *c)
        else:
            p = MultiPoint(c + rng.uniform(-0.8, 0.8, (7, 2))).convex_hull
        inside = Polygon([(1.2, 1.2), (10.8, 1.2), (10.8, 7.8), (1.2, 7.8)]).contains(p)
        if p.area > 0.2 and inside and all(p.distance(q) > 1.2 for q in polys):
            polys.append(p)
    start, goal = (1.0, float(rng.uniform(1.5, 7.5))), (11.0, float(rng.uniform(1.5, 7.5)))
    return make(
        [np.asarray(p.exterior.coords)[:-1] for p in polys],
        start,
        goal,
        bounds=(0, 0, 12, 9),
        radius=0.18,
        margin=0.05,
        name=f"held{seed}",
    )


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(6))
def test_held_out_scenes_every_agent_but_bug0_reaches_the_goal_in_q_free(seed, tmp_path):
    """Through ``qfree run --agent`` with all three proofs, and the same outcomes through compare."""
    scene = held_out(7000 + seed)
    path = tmp_path / f"{scene.name}.json"
    path.write_text(json.dumps(scene.to_dict()))
    agents = ("planned", "bug1", "bug2", "tangentbug")
    outcomes = {}
    for a in agents:
        report, code = run_scene(
            EpisodeConfig(world=scene, agent=a, size=(160, 120), video=True), tmp_path / a
        )
        assert code == 0, (a, report["outcome"])
        assert report["contacts"] == 0 and report["overlap_pixels"] == 0 and report["min_clearance_m"] >= 0
        outcomes[a] = report["outcome"]
    out = tmp_path / "cmp"
    assert (
        main(
            ["compare", "--agents", ",".join(agents), "--scenes", str(path), "--out", str(out), "--no-video"]
        )
        == 0
    )
    rows = {r["agent"]: r for r in csv.DictReader((out / "episodes.csv").open())}
    assert {a: rows[a]["outcome"] for a in agents} == outcomes
