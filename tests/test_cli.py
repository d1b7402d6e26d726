"""The qfree command line: exit codes, one-line errors, JSON output, figures, generated scenes."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from sim.cli import main

ROOT = Path(__file__).resolve().parents[1]


def run_cli(*args, cwd=None):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-m", "sim.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd or ROOT,
        env=env,
        timeout=300,
    )


def test_plan_json_fields_and_exit_codes(capsys):
    assert main(["plan", "u_trap", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "solved" and out["method"] == "reduced"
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
    res = run_cli("plan", str(path))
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
        res = run_cli(*args)
        assert res.returncode == 2, args
        assert len(res.stderr.strip().splitlines()) == 1 and "Traceback" not in res.stderr


def test_plan_png_is_written(tmp_path):
    png = tmp_path / "plan.png"
    assert main(["plan", "rooms_doors", "--png", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000


def test_cspace_figure(tmp_path):
    png = tmp_path / "cs.png"
    assert main(["cspace", "lecture_convex", "--slices", "6", "--png", str(png)]) == 0
    assert png.stat().st_size > 20_000
    res = run_cli("cspace", "lecture_convex", "--footprint", "0,0;1,1", "--png", str(png))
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
    res = run_cli("plan", "maze", "--json", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["status"] == "solved"
