"""The qfree command line: exit codes, one-line errors, JSON output, figures, generated scenes."""

import json

import numpy as np
import pytest

from sim.cli import main
from tests.helpers import ROOT, cli


def test_plan_json_fields_and_exit_codes(capsys):
    assert main(["plan", "u_trap", "--json"]) == 0
    exact = json.loads(capsys.readouterr().out)
    assert exact["status"] == "solved" and exact["cspace"] == "exact"
    assert main(["plan", "u_trap", "--json", "--method", "reduced"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "solved" and out["method"] == "reduced" and out["cspace"] == "polygonal"
    assert exact["length"] < out["length"]  # the circumscribed polygons' detour
    assert set(out) >= {"status", "length", "path", "method", "graph", "timing"}
    assert set(out["graph"]) == {"vertices", "edges"} and set(out["timing"]) == {
        "cspace_s",
        "graph_s",
        "query_s",
    }
    assert out["path"][0] == [1.5, 4.0] and out["path"][-1] == [8.5, 4.0]
    for method in ("sweep", "naive"):
        assert main(["plan", "u_trap", "--json", "--method", method, "--search", "dijkstra"]) == 0
        assert json.loads(capsys.readouterr().out)["length"] == pytest.approx(out["length"], rel=1e-9)
    assert main(["plan", "enclosed_goal", "--json"]) == 3
    assert json.loads(capsys.readouterr().out)["status"] == "no_path"
    assert main(["plan", "narrow_passage"]) == 3
    assert main(["plan", "narrow_passage", "--margin", "0", "--radius", "0.15"]) == 0


def test_radius_override_can_make_the_start_invalid(capsys):
    assert main(["plan", "lost_cow", "--radius", "1.5", "--json"]) == 3
    assert json.loads(capsys.readouterr().out)["status"] in ("invalid_start", "invalid_goal")


@pytest.mark.parametrize(
    "content,field",
    [
        ('{"format": "qfree-scene/1"}', "name: missing"),
        ("not json", "not valid JSON"),
        (
            '{"format":"qfree-scene/1","name":"x","bounds":[0,0,5,5],"start":[1,1,0],"goal":[4,4],'
            '"obstacles":[{"vertices":[[1,1],[3,3],[3,1],[1,3]]}]}',
            "obstacles[0].vertices: polygon is self-intersecting",
        ),
        (
            '{"format":"qfree-scene/1","name":"x","bounds":[0,0,5,5],"start":[1,1,0],"goal":[4,4],'
            '"obstacles":[],"robot":{"radius":-1}}',
            "robot.radius: must not be negative",
        ),
    ],
)
def test_bad_scene_exits_2_with_one_line(tmp_path, content, field):
    path = tmp_path / "bad.json"
    path.write_text(content)
    res = cli("plan", str(path))
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and field in lines[0]
    assert "Traceback" not in res.stderr


def test_bad_arguments_exit_2_with_one_line():
    for args in (
        ["plan", "u_trap", "--method", "magic"],
        ["plan", "no_such_scene"],
        ["plan", "u_trap", "--radius", "-1"],
        ["run", "u_trap", "--size", "big"],
    ):
        res = cli(*args)
        assert res.returncode == 2, args
        assert len(res.stderr.strip().splitlines()) == 1 and "Traceback" not in res.stderr


def _emptied(tmp_path, name):
    """The bundled scene ``name`` with its obstacles removed, as a file."""
    from planner.scene import load_scene

    data = load_scene(name).to_dict() | {"obstacles": []}
    path = tmp_path / f"{name}_empty.json"
    path.write_text(json.dumps(data))
    return path


def _pixels(path):
    import cv2

    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    assert img is not None, path
    return img[:, :, ::-1]  # RGB


def _share_of(img, hex_colour, tol=12):
    rgb = np.array([int(hex_colour[i : i + 2], 16) for i in (1, 3, 5)])
    return float(np.mean(np.all(np.abs(img.astype(int) - rgb) <= tol, axis=2)))


def test_plan_png_draws_the_obstacles(tmp_path):
    """The figure holds the obstacles' fill; the same figure of the scene emptied of its obstacles has no
    obstacle pixels, and differs from it."""
    from sim.output.figures import OBSTACLE

    for cspace in ("exact", "polygonal"):  # the tangent graph's figure and the visibility graph's
        png, empty = tmp_path / f"plan-{cspace}.png", tmp_path / f"empty-{cspace}.png"
        assert main(["plan", "rooms_doors", "--cspace", cspace, "--png", str(png)]) == 0
        emptied = str(_emptied(tmp_path, "rooms_doors"))
        assert main(["plan", emptied, "--cspace", cspace, "--png", str(empty)]) == 0
        full, bare = _pixels(png), _pixels(empty)
        assert full.shape == bare.shape
        # the bare figure's few are anti-aliased text
        share = _share_of(full, OBSTACLE)
        assert share > 0.02 and _share_of(bare, OBSTACLE) < 0.05 * share
        assert np.mean(np.any(full != bare, axis=2)) > 0.05


def test_cspace_figure(tmp_path):
    from sim.output.figures import OBSTACLE

    png, empty = tmp_path / "cs.png", tmp_path / "empty.png"
    assert main(["cspace", "lecture_convex", "--slices", "6", "--png", str(png)]) == 0
    assert (
        main(["cspace", str(_emptied(tmp_path, "lecture_convex")), "--slices", "6", "--png", str(empty)]) == 0
    )
    full, bare = _pixels(png), _pixels(empty)
    assert full.shape == bare.shape and np.mean(np.any(full != bare, axis=2)) > 0.02
    assert _share_of(full, OBSTACLE) > 0.005 and _share_of(bare, OBSTACLE) < 0.001
    res = cli("cspace", "lecture_convex", "--footprint", "0,0;1,1", "--png", str(png))
    assert res.returncode == 2 and "footprint" in res.stderr


def test_scenes_generate_is_deterministic(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    for out in (a, b):
        assert (
            main(
                [
                    "scenes",
                    "generate",
                    "--family",
                    "concave-traps",
                    "--seed",
                    "5",
                    "--count",
                    "3",
                    "--out",
                    str(out),
                ]
            )
            == 0
        )
    files = sorted(p.name for p in a.iterdir())
    assert len(files) == 3
    for name in files:
        assert (a / name).read_bytes() == (b / name).read_bytes()
    # generated files are valid scenes the planner accepts
    assert main(["plan", str(a / files[0])]) in (0, 3)


def test_scene_reachable_by_name_from_another_directory(tmp_path):
    res = cli("plan", "maze", "--json", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["status"] == "solved"


def test_plan_and_run_name_the_obstacle_an_invalid_goal_is_in(tmp_path, capsys):
    import json as json_

    d = json_.loads((ROOT / "scenes" / "u_trap.json").read_text())
    d["goal"], d["name"] = [6.2, 4.0], "goal_in_obst"
    scene = tmp_path / "goal_in_obst.json"
    scene.write_text(json_.dumps(d))
    said = "goal (6.2, 4) is inside obstacle 'u_back' (0.2 m deep)"
    assert main(["plan", str(scene)]) == 3
    assert capsys.readouterr().out.startswith(f"goal_in_obst: invalid_goal: {said} [")
    assert main(["plan", str(scene), "--json"]) == 3
    assert json_.loads(capsys.readouterr().out)["detail"] == said
    assert main(["run", str(scene), "--no-video", "--out", str(tmp_path / "o")]) == 3
    report = json_.loads((tmp_path / "o" / "goal_in_obst.json").read_text())
    assert report["status_detail"] == said and report["outcome"] == "no_path"
    from sim.api import failure_message

    assert failure_message(report) == f"no path: {said}"


def test_a_footprint_start_in_a_wall_names_the_wall_and_the_depth(tmp_path, capsys):
    import json as json_

    d = json_.loads((ROOT / "scenes" / "long_robot_corridor.json").read_text())
    d["start"] = [0.1, 2.0, 0.0]
    scene = tmp_path / "fp.json"
    scene.write_text(json_.dumps(d))
    assert main(["plan", str(scene), "--json"]) == 3
    out = json_.loads(capsys.readouterr().out)
    assert out["status"] == "invalid_start"
    assert out["detail"] == "start (0.1, 2, 0 rad) puts the footprint 0.05 m into wall_west"


def _options():
    """(command, option) of every option and positional of every qfree command."""
    import argparse

    from sim.cli import build_parser

    def walk(parser, words):
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    yield from walk(sub, [*words, name])
            elif not isinstance(action, argparse._HelpAction):
                yield " ".join(words) or "qfree", action

    return list(walk(build_parser(), []))


def test_every_option_has_a_help_line_with_its_default_and_unit():
    seen = 0
    for command, action in _options():
        flag = "/".join(action.option_strings) or action.dest
        text = action.help or ""
        assert text and text.strip() == text and "\n" not in text, (command, flag)
        if action.option_strings and action.dest != "version":
            assert "default" in text or "required" in text, (command, flag, text)
        if getattr(action.type, "__name__", "") in ("_positive_float", "_lidar_range"):
            assert "[m]" in text or "[s]" in text, (command, flag, text)  # a number with a unit
        if action.type is not None and getattr(action.type, "__name__", "") == "_divides_physics":
            assert "[Hz]" in text, (command, flag, text)
        seen += 1
    assert seen > 60
