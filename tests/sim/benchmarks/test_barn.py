"""The BARN protocol's numbers are run.py's: its grid-to-metres conversion, its optimal time and its metric,
and its files are read as untrusted input (no pickles, one-line errors)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from planner.errors import SceneError
from sim.benchmarks.barn import (
    GOAL,
    LOCAL_TEST,
    START,
    cell_to_metres,
    find_worlds,
    optimal_time,
    read_path,
    score,
    world_list,
)


def test_cells_convert_to_metres_as_run_py_does():
    # run.py: RADIUS 0.075; r_shift = -RADIUS - 30 * RADIUS * 2; c_shift = RADIUS + 5
    for row, col in [(0, 0), (26, 0), (18, 29), (29, 29)]:
        x, y = cell_to_metres(row, col)
        assert x == pytest.approx(row * 0.15 - 0.075 - 4.5) and y == pytest.approx(col * 0.15 + 5.075)


def test_the_optimal_time_is_the_reference_path_over_2_m_s():
    cells = np.array([[15, 0], [15, 29]])  # straight up the field's middle column
    a, b = cell_to_metres(15, 0), cell_to_metres(15, 29)
    length = math.dist(START[:2], a) + math.dist(a, b) + math.dist(b, GOAL)
    assert optimal_time(cells) == pytest.approx(length / 2.0)


def test_a_success_scores_between_an_eighth_and_a_half():
    ot = 6.0
    assert score(True, 1.0, ot) == 0.5  # faster than 2 OT is clipped to 2 OT
    assert score(True, 3 * ot, ot) == pytest.approx(1 / 3)
    assert score(True, 100.0, ot) == 0.125  # slower than 8 OT is clipped to 8 OT
    assert score(False, 1.0, ot) == 0.0
    assert score(True, 1.0, ot, floor=4.0) == 0.25  # the metric before 2024: clip(AT, 4 OT, 8 OT)
    assert score(True, 5 * ot, ot, floor=4.0) == pytest.approx(0.2)


def test_the_local_test_is_every_sixth_world():
    assert len(LOCAL_TEST) == 50 and LOCAL_TEST[:3] == (0, 6, 12) and LOCAL_TEST[-1] == 294


CYLINDER = """<model name='unit_cylinder_{k}'><static>1</static>
  <pose frame=''>{x:.6f} {y:.6f} 0 0 0 0</pose>
  <link name='link'><collision name='collision'><geometry><cylinder><radius>0.075000</radius>
  <length>1</length></cylinder></geometry></collision></link></model>"""


def world_text(cylinders) -> str:
    """A world in the BARN worlds' form: a ground plane and static unit cylinders of radius 0.075 m."""
    ground = (
        "<model name='ground_plane'><static>1</static><link name='link'><collision name='collision'>"
        "<geometry><plane><normal>0 0 1</normal><size>100 100</size></plane></geometry></collision>"
        "</link></model>"
    )
    models = "".join(CYLINDER.format(k=k, x=x, y=y) for k, (x, y) in enumerate(cylinders))
    return f"<sdf version='1.6'><world name='default'>{ground}{models}</world></sdf>"


def _world(folder, n, cells=((26, 0), (18, 29)), cylinders=((-1.0, 7.0), (-3.5, 6.0))):
    (folder / f"world_{n}.world").write_text(world_text(cylinders))
    (folder / "path_files").mkdir(exist_ok=True)
    np.save(folder / "path_files" / f"path_{n}.npy", np.array(cells, np.int64))


def test_worlds_are_found_in_a_clone_or_a_folder(tmp_path):
    clone = tmp_path / "the-barn-challenge" / "jackal_helper" / "worlds" / "BARN"
    clone.mkdir(parents=True)
    for n in (0, 6, 7):
        _world(clone, n)
    found = find_worlds(tmp_path / "the-barn-challenge")
    assert sorted(found) == [0, 6, 7] and found[6].path.name == "path_6.npy"
    assert find_worlds(clone).keys() == found.keys()
    assert world_list("0,6-7", found) == (0, 6, 7)
    with pytest.raises(ValueError, match="--worlds: 48 not found"):
        world_list("local", found)
    with pytest.raises(ValueError, match="indices like"):
        world_list("six", found)


@pytest.mark.parametrize(
    ("make", "says"),
    [
        (lambda d: None, "holds no BARN world"),
        (lambda d: (d / "world_3.world").write_text("<sdf/>"), "no path_files/path_3.npy beside it"),
    ],
)
def test_a_folder_without_worlds_or_paths_is_one_line(tmp_path, make, says):
    make(tmp_path)
    with pytest.raises(SceneError, match=says) as err:
        find_worlds(tmp_path)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    ("array", "says"),
    [
        (np.array([{"a": 1}], dtype=object), "not a NumPy array file"),  # a pickle is never loaded
        (np.zeros((4, 3), np.int64), r"expected \(n, 2\) grid cells"),
        (np.zeros((4, 2), np.float64), "whole-number grid cells"),
        (np.array([[0, 0], [500, 2]]), "outside the world's grid"),
    ],
)
def test_a_bad_path_file_is_one_line(tmp_path, array, says):
    path = tmp_path / "path_0.npy"
    np.save(path, array, allow_pickle=True)
    with pytest.raises(SceneError, match=says):
        read_path(path)
    assert read_path_ok(tmp_path)


def read_path_ok(folder):
    good = folder / "good.npy"
    np.save(good, np.array([[26, 0], [18, 29]], np.int64))
    return read_path(good).tolist() == [[26, 0], [18, 29]]


def test_a_world_becomes_a_scene_with_the_protocols_start_goal_and_robot(tmp_path):
    from sim.benchmarks.barn import barn_scene

    _world(tmp_path, 4, cylinders=[(-1.0, 7.0), (-3.5, 6.0), (-2.25, 8.0)])
    scene = barn_scene(find_worlds(tmp_path)[4])
    assert scene.name == "barn_4" and scene.robot_profile == "jackal"
    assert scene.start == pytest.approx(START) and scene.goal == pytest.approx(GOAL)
    assert len(scene.obstacles) == 3
    for o, (x, y) in zip(scene.obstacles, [(-1.0, 7.0), (-3.5, 6.0), (-2.25, 8.0)], strict=True):
        assert len(o.vertices) == 8 and o.polygon.centroid.distance(shapely.Point(x, y)) < 1e-6
        assert o.polygon.contains(shapely.Point(x, y).buffer(0.075 - 1e-6, 64))  # it holds the circle


def test_a_world_that_does_not_parse_is_one_line(tmp_path):
    from sim.benchmarks.barn import barn_scene

    _world(tmp_path, 5)
    (tmp_path / "world_5.world").write_text("<sdf><world name='default'><model name='x'>")
    with pytest.raises(SceneError) as err:
        barn_scene(find_worlds(tmp_path)[5])
    assert "world_5.world" in str(err.value) and "\n" not in str(err.value)


def test_the_published_dwa_row_is_what_the_challenges_own_log_gives():
    """The challenge's DWA log (res/dwa_out.txt) scored as its report_test.py scores it: per-world means,
    then the mean over worlds; the mean time over each world's successes; report_test.py's start x is -2
    (run.py's -2.25) in the optimal time. The PUBLISHED row quotes these figures."""
    from pathlib import Path

    from sim.benchmarks import barn
    from sim.benchmarks.table import PUBLISHED

    data = Path(__file__).parent / "data"
    log = [line.split() for line in (data / "dwa_out.txt").read_text().splitlines()]
    assert len(log) == 500 and sorted({int(r[0]) for r in log}) == list(LOCAL_TEST)

    def ot(n: int) -> float:
        cells = read_path(data / "path_files" / f"path_{n}.npy")
        pts = np.vstack([(-2.0, 3.0), [barn.cell_to_metres(a, b) for a, b in cells], (-2.0, 13.0)])
        return float(np.sum(np.hypot(*np.diff(pts, axis=0).T))) / 2

    by: dict[int, list] = {}
    for w, s, c, t, at, _ in log:
        by.setdefault(int(w), []).append((int(s), int(c), int(t), float(at)))

    def mean_over_worlds(f):
        return float(np.mean([np.mean([f(n, r) for r in runs]) for n, runs in by.items()]))

    new = mean_over_worlds(lambda n, r: score(bool(r[0]), r[3], ot(n)))
    old = mean_over_worlds(lambda n, r: score(bool(r[0]), r[3], ot(n), floor=4.0))
    times = [np.mean([r[3] for r in runs if r[0]]) for runs in by.values() if any(r[0] for r in runs)]
    ((_, source, published),) = [p for p in PUBLISHED if "log" in p[0]]
    assert published["score"] == round(new, 4) and f"{old:.4f}" in source
    assert published["success"] == round(mean_over_worlds(lambda n, r: r[0]), 3)
    assert published["collided"] == round(mean_over_worlds(lambda n, r: r[1]), 3)
    assert published["timeout"] == round(mean_over_worlds(lambda n, r: r[2]), 3)
    assert published["time"] == round(float(np.mean(times)), 4)
