"""DynaBARN's official worlds read from a clone's files, written here in the challenge's forms (a world file
whose XML Gazebo alone accepts; obstacle plugins laid out as its compiler lays them out): the keyframes
back, bit for bit; a run of them through ``qfree benchmark dynabarn PATH``; a file that is not such a plugin
or world refused in one line."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from planner.errors import SceneError
from sim.benchmarks import dynabarn
from sim.benchmarks.plugins import keyframes
from sim.cli import main
from tests.sim.benchmarks.elf import plugin_bytes, write_clone

LOOP = [(0.0, 10.0, -6.0), (6.29, 7.78, -3.78), (12.57, 5.56, 0.0), (13.2, 4.9, 0.5), (20.0, -1.11, 5.11)]
ACROSS = [(0.0, -10.0, 9.0), (5.0, -3.0, 9.0), (10.0, 4.0, 9.0), (10.0, -10.0, 9.0), (14.0, -10.0, 5.0)]


def test_a_plugins_keyframes_come_back_bit_for_bit(tmp_path):
    path = tmp_path / "easylibobs_3.so"
    path.write_bytes(plugin_bytes(LOOP))
    assert np.array_equal(keyframes(path), np.array(LOOP))


@pytest.mark.parametrize(
    ("make", "says"),
    [
        (lambda: b"not an elf at all", "not a 64-bit little-endian ELF"),
        (lambda: plugin_bytes(LOOP)[:600], "do not fit the file"),
        (lambda: plugin_bytes(LOOP, name=b"_ZN6gazebo5obs_06UnloadEv"), r"no \.\.\.::Load function"),
        (lambda: plugin_bytes(LOOP, drop=3), r"literals, not 1 \+ 7 a keyframe"),
    ],
)
def test_a_file_that_is_not_a_dynabarn_plugin_is_one_line(tmp_path, make, says):
    path = tmp_path / "obs.so"
    path.write_bytes(make())
    with pytest.raises(SceneError, match=says) as info:
        keyframes(path)
    assert "obs.so" in str(info.value) and "\n" not in str(info.value)


def test_the_official_worlds_become_the_arena_with_their_loops(tmp_path):
    root = write_clone(tmp_path, {0: [LOOP, ACROSS], 41: [ACROSS]})
    worlds = dynabarn.official_worlds(root, (0, 41))
    assert [len(worlds[0]), len(worlds[41])] == [2, 1]
    assert worlds[0][0].times == tuple(t for t, _, _ in LOOP)
    scene = dynabarn.movers_scene("dynabarn_0", worlds[0], start_time=3.0)
    moving = [o for o in scene.obstacles if o.motion is not None]
    assert len(moving) == 2 and {o.name for o in scene.obstacles} >= {"back_wall", "top_wall", "bottom_wall"}
    cx, cy = moving[0].polygon_at(0.0).centroid.coords[0]
    assert (cx, cy) == pytest.approx(worlds[0][0].at(3.0), abs=2e-3)


def _evil(root: Path) -> None:
    """A world naming a plugin outside the plugins' folder."""
    (root / "jackal_helper/plugins").mkdir(parents=True)
    world = root / "jackal_helper/worlds/DynaBARN/world_0.world"
    world.parent.mkdir(parents=True)
    world.write_text("<plugin name='x' filename='../../evil.so'/>")


def _empty(root: Path) -> None:
    write_clone(root, {})
    (root / "jackal_helper/worlds/DynaBARN/world_0.world").write_text("<sdf><world></world></sdf>")


@pytest.mark.parametrize(
    ("clone", "says"),
    [
        (lambda d: write_clone(d, {0: [LOOP]}, radius="0.3000"), "radius"),
        (_evil, "is not a plain NAME.so"),
        (_empty, "names no obstacle plugin"),
        (lambda d: d, "no jackal_helper/worlds/DynaBARN"),
    ],
)
def test_a_clone_that_is_not_the_challenges_is_one_line_exit_2_and_nothing_written(
    tmp_path, capsys, clone, says
):
    root = tmp_path / "clone"
    root.mkdir()
    clone(root)
    out = tmp_path / "out"
    code = main(["benchmark", "dynabarn", str(root), "--worlds", "0", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and says in err and "\n" not in err and not out.exists()


def test_benchmark_dynabarn_runs_the_official_worlds_of_a_clone(tmp_path):
    root = write_clone(tmp_path / "clone", {5: [ACROSS]})
    out = tmp_path / "out"
    args = ["benchmark", "dynabarn", str(root), "--worlds", "5", "--runs", "1", "--agents", "planned"]
    assert main([*args, "--map", "exact", "--backend", "kinematic", "--out", str(out)]) == 0
    with open(out / "episodes.csv", newline="") as f:
        (row,) = list(csv.DictReader(f))
    assert row["world"] == "5" and row["status"] in ("succeeded", "collided", "timeout")
    assert "the challenge's own DynaBARN worlds" in (out / "dynabarn.md").read_text()
