"""DynaBARN's distribution drawn by its generator's method: the tiers' obstacle counts and speeds, the
trajectories from edge to edge of the arena, a run's obstacles started where their loops are at its own
time; ``qfree benchmark dynabarn`` end to end, and bad input refused in one line."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from planner.scene import scene_digest
from sim.benchmarks import dynabarn
from sim.benchmarks.sweep import BarnOptions, dynabarn_worlds, jobs_of
from sim.cli import main


def _stretches(m: dynabarn.Mover) -> list[tuple[float, float]]:
    """Each stretch between keyframes: (its length [m], its time [s])."""
    pairs = zip(m.waypoints, m.waypoints[1:], m.times, m.times[1:], strict=False)
    return [(math.dist(a, b), tb - ta) for a, b, ta, tb in pairs]


@pytest.mark.parametrize("seed", [0, 11])
def test_every_world_has_its_tiers_obstacles_moving_from_edge_to_edge_at_its_speeds(seed):
    for world in range(dynabarn.WORLDS):
        tier = dynabarn.tier_of(world)
        assert tier.name == ("easy", "medium", "hard")[world // 20]
        movers = dynabarn.world_movers(world, seed)
        assert tier.obstacles[0] <= len(movers) <= tier.obstacles[1]
        for m in movers:
            w = np.array(m.waypoints)
            assert np.all(np.abs(w) <= dynabarn.HALF + 1e-9)
            assert dynabarn._on_edge(m.waypoints[0]) or np.isclose(np.abs(w[0]).max(), dynabarn.HALF)
            assert np.isclose(np.abs(w[-1]).max(), dynabarn.HALF)
            assert m.times[0] == 0.0 and all(b >= a for a, b in zip(m.times, m.times[1:], strict=False))
            lo, fastest = tier.speeds[0], tier.speed_grid()[-1]  # within 1 mm: keyframes rounded to 0.1 mm
            assert all(lo * t - 1e-3 <= d <= fastest * t + 1e-3 for d, t in _stretches(m))


def test_an_order_one_trajectory_is_a_straight_line_across_the_arena():
    rng = np.random.Generator(np.random.PCG64(5))
    for _ in range(20):
        way = np.array(dynabarn.trajectory(rng, 1))
        d = way - way[0]
        cross = d[:, 0] * d[-1, 1] - d[:, 1] * d[-1, 0]
        assert np.allclose(cross, 0.0, atol=1e-6) and len(way) >= 2


def test_the_worlds_are_the_seeds_and_a_run_meets_the_loops_at_its_own_time():
    a, b, c = (dynabarn.dynabarn_scene(45, s) for s in (0, 0, 1))
    assert scene_digest(a) == scene_digest(b) != scene_digest(c)
    t0 = dynabarn.run_start_time(0, 45, 3)
    assert 0 <= t0 < dynabarn.START_SPREAD and t0 != dynabarn.run_start_time(0, 45, 4)
    started = dynabarn.dynabarn_scene(45, 0, t0)
    movers = dynabarn.world_movers(45, 0)
    moving = [o for o in started.obstacles if o.motion is not None]
    assert len(moving) == len(movers)
    for o, m in zip(moving, movers, strict=True):
        for t in (0.0, 1.7, 12.5, m.times[-1] - t0 + 0.01, 2.5 * m.times[-1]):
            cx, cy = o.polygon_at(t).centroid.coords[0]
            assert (cx, cy) == pytest.approx(m.at(t0 + t), abs=2e-3)  # 0.1 mm rounding of the keyframes


def test_benchmark_dynabarn_runs_the_worlds_under_the_rules(tmp_path):
    out = tmp_path / "out"
    args = ["benchmark", "dynabarn", "--worlds", "3", "--runs", "1", "--agents", "planned"]
    assert main([*args, "--backend", "kinematic", "--seed", "2", "--out", str(out)]) == 0
    again = tmp_path / "again"  # the same seed, the same bytes
    assert main([*args, "--backend", "kinematic", "--seed", "2", "--out", str(again)]) == 0
    for name in ("episodes.csv", "dynabarn.md", "report.html"):
        assert (again / name).read_bytes() == (out / name).read_bytes()
    with open(out / "episodes.csv", newline="") as f:
        (row,) = list(csv.DictReader(f))
    assert row["world"] == "3" and float(row["optimal_time"]) == dynabarn.OPTIMAL_TIME
    assert row["status"] in ("succeeded", "collided", "timeout") and row["robot"] == "jackal"
    if row["status"] == "succeeded":
        assert float(row["score"]) == pytest.approx(10.0 / min(max(float(row["actual_time"]), 20), 80), 1e-5)
    table = (out / "dynabarn.md").read_text()
    assert "not the challenge's 60 official worlds" in table and "DWA" not in table
    assert (out / "dynabarn.png").stat().st_size > 0 and not (out / "barn.md").exists()


def test_the_same_options_give_the_same_runs_and_each_run_its_own_obstacles():
    worlds = dynabarn_worlds("0,41", 4)
    assert [w.index for w in worlds] == [0, 41] and worlds[1].difficulty >= 20
    opts = BarnOptions(worlds=worlds, agents=("hybrid",), runs=3, seed=4, benchmark="dynabarn")
    jobs = jobs_of(opts)
    assert [(j.world, j.run) for j in jobs] == [(w, r) for w in (0, 41) for r in range(3)]
    assert jobs == jobs_of(opts)
    assert len({scene_digest(j.config.world) for j in jobs}) == 6


@pytest.mark.parametrize("worlds", ["60", "0,x", ""])
def test_bad_worlds_are_one_line_exit_2_and_nothing_written(tmp_path, capsys, worlds):
    out = tmp_path / "out"
    code = main(["benchmark", "dynabarn", "--worlds", worlds, "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "--worlds" in err and "\n" not in err and not out.exists()
