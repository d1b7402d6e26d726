"""``qfree benchmark barn`` end to end on worlds made in the BARN worlds' form: each run under the challenge's
rules through the episode loop and its proofs, its row, the table, the same bytes for the same seed, the
resume, and bad input refused in one line with nothing written."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from sim.benchmarks import barn
from sim.cli import main
from tests.sim.benchmarks.test_barn import world_text

CYLINDERS = [(-1.0, 7.0), (-3.5, 6.0), (-2.0, 8.0), (-2.9, 10.5)]
PATH = [(15, c) for c in range(30)]  # straight up the field's middle column


def make_worlds(folder, worlds=(0, 6), cylinders=CYLINDERS, cells=PATH):
    (folder / "path_files").mkdir(parents=True, exist_ok=True)
    for n in worlds:
        (folder / f"world_{n}.world").write_text(world_text(cylinders))
        np.save(folder / "path_files" / f"path_{n}.npy", np.array(cells, np.int64))
    return folder


def rows(out):
    with open(out / "episodes.csv", newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def ran(tmp_path_factory):
    root = make_worlds(tmp_path_factory.mktemp("barn") / "worlds")
    out = tmp_path_factory.mktemp("barn") / "out"
    args = ["benchmark", "barn", str(root), "--worlds", "0,6", "--runs", "2", "--agents", "hybrid,bug2"]
    code = main([*args, "--backend", "kinematic", "--out", str(out)])
    return root, out, args, code


def test_every_run_is_scored_by_the_challenges_rules(ran):
    root, out, _, code = ran
    assert code == 0
    got = rows(out)
    assert [(r["world"], r["run"], r["agent"]) for r in got] == [
        (w, k, a) for w in ("0", "6") for k in ("0", "1") for a in ("hybrid", "bug2")
    ]
    ot = barn.optimal_time(np.array(PATH))
    for r in got:
        assert (
            r["robot"] == "jackal"
            and r["map"] == "none"
            and float(r["optimal_time"]) == pytest.approx(ot, abs=1e-6)
        )
        assert r["checks_run"] == "contacts+geometry"
        at, started = float(r["actual_time"]), float(r["clock_start"])
        assert at == pytest.approx(float(r["sim_time"]) - started)
        assert r["status"] in ("succeeded", "collided", "timeout")
        if r["status"] == "succeeded":
            assert r["outcome"] == "success" and 0.125 <= float(r["score"]) <= 0.5
            assert float(r["score"]) == pytest.approx(barn.score(True, at, ot), abs=1e-6)
            assert float(r["score_4ot"]) == pytest.approx(barn.score(True, at, ot, floor=4.0), abs=1e-6)
        else:
            assert float(r["score"]) == 0.0
        if r["status"] == "collided":
            assert int(r["contacts"]) >= 1
    hybrid = [r for r in got if r["agent"] == "hybrid"]  # with no map: its lidar only
    assert all(r["status"] == "succeeded" and r["contacts"] == "0" for r in hybrid)
    assert len({r["seed"] for r in got}) == 4  # each (world, run) its own seed; the agents paired
    table = (out / "barn.md").read_text()
    assert "| hybrid | 4 | 1.000 | 0.000 | 0.000 |" in table and "given no map" in table
    assert "DWA (move_base)" in table and (out / "barn.png").stat().st_size > 0


def test_the_same_seed_gives_the_same_bytes_and_resume_keeps_what_ran(ran, tmp_path):
    root, out, args, _ = ran
    again = tmp_path / "again"
    assert main([*args, "--backend", "kinematic", "--out", str(again)]) == 0
    assert (again / "episodes.csv").read_bytes() == (out / "episodes.csv").read_bytes()
    assert (again / "barn.md").read_bytes() == (out / "barn.md").read_bytes()
    lines = (again / "episodes.csv").read_text().splitlines(keepends=True)
    (again / "episodes.csv").write_text("".join(lines[:3]))  # two runs kept, six lost
    assert main([*args, "--backend", "kinematic", "--out", str(again), "--resume"]) == 0
    assert (again / "episodes.csv").read_bytes() == (out / "episodes.csv").read_bytes()


@pytest.mark.parametrize(
    ("make", "says"),
    [
        (lambda d: d, "holds no BARN world"),
        (lambda d: make_worlds(d, cells=[(17, c) for c in range(30)]), "the reference path runs through"),
        (lambda d: (make_worlds(d), (d / "world_6.world").write_text("<sdf><world>"))[0], "world_6.world"),
        (lambda d: make_worlds(d, worlds=(0,)), "--worlds: 1 not found"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_nothing_written(tmp_path, capsys, make, says):
    root = tmp_path / "worlds"
    root.mkdir()
    make(root)
    out = tmp_path / "out"
    args = ["benchmark", "barn", str(root), "--worlds", "0,6", "--backend", "kinematic", "--out", str(out)]
    code = main(args)
    err = capsys.readouterr().err.strip()
    assert code == 2 and says in err and "\n" not in err and err.startswith("error: ")
    assert not out.exists()


def test_the_planned_agent_on_an_exact_map_of_a_barn_world_reaches_its_goal(tmp_path):
    """BARN's world 0 (its 209 cylinders; the scene names the ``jackal`` profile), the Jackal with its 30 m
    lidar, the planned agent with the exact map: it tracks its circumscribed disc's path to the goal, no
    contact, keeping more than the margin (with the inscribed disc's path in that disc's place, the arc
    check stopped it ``blocked`` 3 m from the start)."""
    from pathlib import Path

    from sim.benchmarks.sweep import barn_job, load_worlds
    from sim.episode.loop import run_episode

    data = Path(__file__).parent / "data"
    centres = np.load(data / "world_0_cylinders.npy")
    cells = np.load(data / "path_files" / "path_0.npy")
    root = make_worlds(tmp_path, worlds=(0,), cylinders=[tuple(c) for c in centres], cells=cells)
    (world,) = load_worlds(root, "0")
    job = barn_job(world.scene, 0, 0, "planned", world.optimal_time, backend="kinematic", map="exact")
    assert len(job.config.agent_map.obstacles) == len(centres)
    blind = barn_job(world.scene, 0, 0, "planned", world.optimal_time, backend="kinematic")
    assert (
        blind.config.agent_map.obstacles == ()
        and blind.config.world.as_world() == job.config.world.as_world()
    )
    result = run_episode(job.config)
    assert result.outcome == "success" and result.proofs["contacts"] == 0
    assert result.proofs["min_clearance_m"] > 0.05
