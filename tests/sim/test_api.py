"""The public Python API (``sim.api``), ``qfree check`` with JUnit XML, and ``assert_q_free`` in a project of
its own: the README's examples run here as they are written."""

import json
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from junitparser import Failure, JUnitXml

from planner.scene import load_scene
from sim.api import Contact, Report, assert_q_free, failure_message, run
from sim.cli import main
from sim.proofs.clearance import clearances, first_overlap
from tests.helpers import ROOT
from tests.scenegen import closed_room, make, pillars, rotated_u_trap

README = ROOT / "README.md"


def _section(title: str) -> str:
    text = README.read_text()
    start = text.index(f"\n## {title}\n")
    end = text.find("\n## ", start + 1)
    return text[start : end if end > 0 else None]


def _python_blocks(title: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", _section(title), re.S)


# ---- the API


def test_public_names_are_listed_and_importable_from_sim():
    import sim.api

    assert set(sim.__all__) == set(sim.api.__all__)
    for name in sim.api.__all__:
        assert getattr(sim, name) is getattr(sim.api, name)
    with pytest.raises(AttributeError):
        sim.no_such_name  # noqa: B018


def test_plan_is_exact_for_a_disc_unless_a_graph_is_asked_for():
    from planner.errors import UsageError
    from sim.api import plan

    exact, polygonal = plan("u_trap"), plan("u_trap", cspace="polygonal")
    assert exact.cspace == "exact" and polygonal.cspace == "polygonal"
    assert exact.length < polygonal.length  # the 32-gons' detour at each corner turned
    naive = plan("u_trap", method="naive", search="dijkstra")
    assert naive.length == pytest.approx(polygonal.length, rel=1e-9)
    for kwargs, problem in (
        ({"cspace": "arcs"}, "cspace: must be one of"),
        ({"method": "bogus"}, "method: must be one of"),
        ({"search": "bfs"}, "search: must be one of"),
        ({"cspace": "exact", "method": "naive"}, "takes no method or search"),
    ):
        with pytest.raises(UsageError, match=problem):
            plan("u_trap", **kwargs)


def test_run_and_check_take_the_c_space(tmp_path):
    from planner.errors import UsageError

    with pytest.raises(UsageError, match="cspace: must be one of"):
        run("u_trap", cspace="arcs")
    polygonal = run("u_trap", cspace="polygonal", max_time=1.0, size=(160, 120))
    exact = run("u_trap", max_time=1.0, size=(160, 120))
    assert polygonal.data["cspace"] == "polygonal" and exact.data["cspace"] == "exact"
    assert exact.data["optimal_length_m"] < polygonal.data["optimal_length_m"]
    assert main(["check", "u_trap", "--cspace", "polygonal", "--max-time", "1", "--out", str(tmp_path)]) == 4
    assert json.loads((tmp_path / "u_trap.json").read_text())["cspace"] == "polygonal"


def test_run_report_is_the_json_report_typed(tmp_path):
    report = run("u_trap", out=tmp_path)
    on_disk = json.loads((tmp_path / "u_trap.json").read_text())
    assert isinstance(report, Report)
    assert report.passed and report.reached and report.exit_code == 0 and report.failure is None
    assert report.checks_run == ("contacts", "geometry", "camera")
    for key in ("outcome", "contacts", "overlap_pixels", "frames_checked", "min_clearance_m", "sim_time_s"):
        assert getattr(report, key) == on_disk[key], key
    assert np.array_equal(np.array(report.trajectory), np.array(on_disk["trajectory"]))
    assert set(report.files) == {"json", "png", "mp4"}
    assert all(p.parent == tmp_path and p.stat().st_size > 0 for p in report.files.values())
    assert report.first_contact is None and report.contacts == 0 and report.min_clearance_m >= 0
    with pytest.raises(AttributeError):
        report.passed = False  # frozen


def test_a_contact_run_names_its_first_contact():
    report = run("u_trap", controller="plain", video=False)
    first = report.data["contact_events"][0]
    assert not report.passed and report.exit_code == 4 and report.contacts >= 1
    assert report.first_contact == Contact(first["t"], first["body"], tuple(first["position"]))
    x, y = first["position"][:2]
    assert report.failure.startswith(
        f"contact with `{first['body']}` at t={first['t']:.1f} s, ({x:.2f}, {y:.2f})"
    )
    assert report.files == {}  # no out: nothing written


def test_the_same_run_gives_the_same_report():
    a, b = (run(pillars(), agent="bug2", video=False) for _ in range(2))
    assert a == b
    assert {k: v for k, v in a.data.items() if k != "timing"} == {
        k: v for k, v in b.data.items() if k != "timing"
    }


def test_run_rejects_bad_input_with_one_line():
    from planner.errors import QfreeError

    with pytest.raises(QfreeError, match="agent: unknown agent 'bug9'"):
        run("u_trap", agent="bug9")
    with pytest.raises(QfreeError, match="max_time: must be a positive"):
        run("u_trap", max_time=float("nan"))
    with pytest.raises(QfreeError, match="no such scene"):
        run("no_such_scene_here")


def test_the_map_is_what_the_agent_is_given():
    """An agent given a map without the pillars plans straight through them: the world stops it."""
    world = pillars()
    empty = make(
        [], world.start[:2], world.goal, bounds=world.bounds, radius=0.18, margin=0.05, name="pillars"
    )
    report = run(world, map=empty, video=False, max_time=40)
    assert not report.passed
    assert report.data["planned_length_m"] == pytest.approx(np.hypot(7.0, 0.4), abs=1e-6)


# ---- where each proof first fails


def _report(**over) -> dict:
    base = {
        "passed": False,
        "contact_events": [],
        "contacts": 0,
        "geometry_first_overlap": None,
        "camera_first_overlap": None,
        "outcome": "timeout",
        "checks_run": ["contacts", "geometry", "camera"],
        "reached": False,
        "sim_time_s": 300.0,
        "final_distance_m": 2.5,
    }
    return base | over


def test_failure_message_is_the_earliest_failed_proof():
    contact = [{"t": 12.4, "body": "u_back", "position": [6.02, 2.31, 0.1]}]
    geometry = {"t": 12.45, "position": [6.0, 2.3], "depth_m": 0.004, "body": "u_back"}
    camera = {"t": 11.9, "position": [5.9, 2.3], "pixels": 3}
    assert failure_message(_report(contact_events=contact, contacts=1)) == (
        "contact with `u_back` at t=12.4 s, (6.02, 2.31) (contact proof)"
    )
    both = _report(contact_events=contact, contacts=2, geometry_first_overlap=geometry)
    assert failure_message(both).startswith("contact with `u_back` at t=12.4 s")
    assert "2 contacts in all" in failure_message(both)
    three = _report(
        contact_events=contact, contacts=1, geometry_first_overlap=geometry, camera_first_overlap=camera
    )
    assert (
        failure_message(three) == "3 robot pixels on obstacle pixels at t=11.9 s, (5.90, 2.30) (camera proof)"
    )
    assert failure_message(_report(geometry_first_overlap=geometry)) == (
        "the footprint overlaps `u_back` by 4.0 mm at t=12.4 s, (6.00, 2.30) (geometric proof)"
    )
    assert failure_message(_report()) == "did not reach the goal: timeout at t=300.0 s, 2.50 m from it"
    assert failure_message(_report(outcome="no_path", checks_run=[])).startswith("no path")
    assert failure_message(_report(passed=True)) is None


def test_first_overlap_finds_the_first_pose_inside_and_names_the_body():
    scene = make([[(4, 4), (6, 4), (6, 6), (4, 6)]], (1, 5), (9, 5), bounds=(0, 0, 10, 10), radius=0.2)
    xs = 1.05 + 0.1 * np.arange(41)  # the disc meets the square's face at x = 3.8: first inside at 3.85
    poses = np.column_stack([xs, np.full_like(xs, 5.0), np.zeros_like(xs)])
    hit = first_overlap(scene, poses, 0.2, dt=0.5)
    k = int(np.flatnonzero(clearances(scene, poses, 0.2) < 0)[0])
    assert k == 28 and xs[k] == pytest.approx(3.85)
    assert hit == {
        "t": 14.0,
        "position": [round(xs[k], 6), 5.0],
        "depth_m": pytest.approx(0.05),
        "body": "obstacle0",
    }
    near_wall = np.array([[0.1, 5.0, 0.0]])
    assert first_overlap(scene, near_wall, 0.2, dt=1.0)["body"] == "wall_west"
    assert first_overlap(scene, poses[:5], 0.2, dt=1.0) is None


# ---- qfree check and JUnit XML


def _held_out(folder: Path, scenes) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for s in scenes:
        (folder / f"{s.name}.json").write_text(json.dumps(s.to_dict()))
    return folder


def _u(name: str, angle: float):
    from dataclasses import replace

    return replace(rotated_u_trap(2.0, 2.0, 0.2, angle, 1.5, 1.5, 0.2), name=name)


def _cases(xml: Path) -> dict:
    suite = next(iter(JUnitXml.fromfile(str(xml))))
    return {case.name: case for case in suite}


def test_check_a_folder_that_passes_exits_0_with_junit(tmp_path, capsys):
    folder = _held_out(tmp_path / "scenes", [pillars(), _u("u_low", 0.3), _u("u_steep", 1.2)])
    code = main(["check", str(folder), "--junit", str(tmp_path / "r.xml"), "--workers", "2"])
    out = capsys.readouterr().out.splitlines()
    assert code == 0
    assert [line.split()[:2] for line in out] == [["PASS", "pillars"], ["PASS", "u_low"], ["PASS", "u_steep"]]
    root = ET.parse(tmp_path / "r.xml").getroot()
    assert root.tag == "testsuites" and root.get("tests") == "3" and root.get("failures") == "0"
    cases = _cases(tmp_path / "r.xml")
    assert sorted(cases) == ["pillars", "u_low", "u_steep"]
    assert all(case.is_passed for case in cases.values())
    assert all(float(case.time) > 0 for case in cases.values())


def test_check_with_contacts_exits_4_and_junit_names_them(tmp_path, capsys):
    folder = _held_out(tmp_path / "scenes", [pillars(), _u("u_low", 0.3), _u("u_steep", 1.2)])
    xml = tmp_path / "r.xml"
    code = main(
        ["check", str(folder), "--controller", "plain", "--junit", str(xml), "--out", str(tmp_path / "o")]
    )
    out = capsys.readouterr().out.splitlines()
    failed = {line.split()[1]: line for line in out if line.startswith("FAIL")}
    assert code == 4
    assert {"u_low", "u_steep"} <= set(failed)  # plain pure pursuit cuts the U's inner corners
    cases = _cases(xml)
    assert len(cases) == 3
    failures = {name: case.result[0] for name, case in cases.items() if not case.is_passed}
    assert set(failures) == set(failed)
    for name, f in failures.items():
        assert isinstance(f, Failure) and len(cases[name].result) == 1
        report = json.loads((tmp_path / "o" / f"{name}.json").read_text())
        assert f.message == failure_message(report)
        assert f.message in failed[name]
        assert f.type == "contacts" and re.match(r"contact with `obstacle\d` at t=\d+\.\d s, \(", f.message)
    root = ET.parse(xml).getroot()
    assert int(root.get("failures")) == len(failed) == len(root.findall(".//failure"))
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == sorted(
        f"{s}.{k}" for s in ("pillars", "u_low", "u_steep") for k in ("json", "mp4", "png")
    )


def test_check_no_path_exits_3_and_bad_input_exits_2_before_any_run(tmp_path, capsys):
    room = closed_room(6, 2.0, 0.2)
    folder = _held_out(tmp_path / "scenes", [pillars(), room])
    xml = tmp_path / "r.xml"
    assert main(["check", str(folder), "--junit", str(xml)]) == 3
    out = capsys.readouterr().out
    assert "NO PATH room planned: no path: the start and the goal are in separate parts of the free" in out
    assert _cases(xml)["room"].result[0].type == "no_path"
    (folder / "broken.json").write_text('{"format": "qfree-scene/1", "name": "b", "bounds": [0, 0, 1]}')
    xml.unlink()
    assert main(["check", str(folder), "--junit", str(xml)]) == 2
    err = capsys.readouterr()
    assert err.out == "" and not xml.exists()
    assert "broken.json" in err.err and len(err.err.strip().splitlines()) == 1
    (folder / "broken.json").unlink()
    (folder / "twin.json").write_text(json.dumps(pillars().to_dict()))
    assert main(["check", str(folder)]) == 2
    assert "is also the name of" in capsys.readouterr().err
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["check", str(empty)]) == 2
    assert "no *.json scene files" in capsys.readouterr().err
    assert main(["check", str(folder), "--junit", str(tmp_path / "r.txt")]) == 2
    assert main(["check", str(folder), "--max-time", "0"]) == 2


def test_junit_text_is_valid_xml_whatever_the_names(tmp_path):
    from sim.check import Checked, junit_xml

    scene = load_scene("u_trap")
    report = run(scene, controller="plain", video=False).data
    weird = dict(report, contact_events=[dict(report["contact_events"][0], body="a\x01b<&>\"'")])
    xml = junit_xml([Checked(scene, weird, {}, 4, 1.0)], "planned")
    root = ET.fromstring(xml)
    assert root.find(".//failure").get("message").startswith("contact with `a\ufffdb<&>\"'`")


# ---- the README's example test file, as written (its Python examples run in test_readme.py)


def test_readme_test_file_in_a_fresh_project_gives_one_pass_and_one_named_failure(tmp_path):
    """The README's example test file, in a folder outside this repository, run by pytest with qfree as
    installed: the plugin loads through its entry point."""
    blocks = [b for b in _python_blocks("Use from Python") if b.startswith("# test_")]
    assert len(blocks) == 1, "the README's example test file is missing"
    project = tmp_path / "their_project"
    project.mkdir()
    (project / "test_scenes.py").write_text(blocks[0])
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTEST_ADDOPTS")}
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", f"--basetemp={tmp_path / 'bt'}"],
        cwd=project,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    out = proc.stdout
    assert proc.returncode == 1, out + proc.stderr
    assert re.search(r"\b1 failed, 1 passed\b", out), out
    assert "sim/api.py" not in out and "sim/pytest_plugin.py" not in out  # qfree hides its own frames
    m = re.search(
        r"AssertionError: u_trap \(planned\): (contact with `u_\w+` at t=\d+\.\d s, \([\d.]+, [\d.]+\)).*"
        r"the run is saved as (\S+\.json), (\S+\.png), (\S+\.mp4)",
        out,
    )
    assert m, out
    shown = re.search(r"```text\n(AssertionError: .*?)\n```", _section("Use from Python")).group(1)
    said = re.search(r"(AssertionError: u_trap \(planned\): .*?; the run is saved as) ", out).group(1)
    assert shown.startswith(said + " ")  # the README quotes the failure as pytest prints it
    for saved in m.groups()[1:]:
        path = Path(saved.rstrip(","))
        assert path.is_file() and path.is_relative_to(tmp_path / "bt"), saved
    assert sorted(p.name for p in (tmp_path / "bt").rglob("*.json")) == ["u_trap.json", "u_trap.json"]


def test_assert_q_free_outside_pytest_saves_to_a_new_folder(monkeypatch):
    import sim.output.files

    monkeypatch.setattr(sim.output.files, "test_folder", None)
    with pytest.raises(AssertionError, match=r"u_trap \(planned\): contact with `u_\w+`") as info:
        assert_q_free("u_trap", controller="plain", video=False)
    saved = re.search(r"saved as (\S+\.json)", str(info.value)).group(1).rstrip(",")
    assert Path(saved).is_file() and "qfree-u_trap-" in saved
    import shutil

    shutil.rmtree(Path(saved).parent)


def test_a_bundled_scene_is_named_bundled_in_errors_junit_and_reports(tmp_path, capsys):
    """Wherever qfree is installed (a site-packages path differs per machine), a bundled scene is named
    ``bundled:NAME``; a scene file elsewhere keeps the path given."""
    from planner.scene import scenes_dir

    assert load_scene("u_trap").source == "bundled:u_trap"
    assert load_scene(scenes_dir() / "u_trap.json").source == "bundled:u_trap"
    copy = tmp_path / "u_trap.json"
    copy.write_text((scenes_dir() / "u_trap.json").read_text())
    assert load_scene(copy).source == str(copy)
    argv = ["run", "long_robot_corridor", "--max-time", "1", "--no-video", "--out", str(tmp_path / "x")]
    assert main(argv) == 4  # not reached in 1 s: the check failed, the report written
    report = json.loads((tmp_path / "x" / "long_robot_corridor.json").read_text())
    assert report["scene_source"] == "bundled:long_robot_corridor"
    capsys.readouterr()
    xml = tmp_path / "r.xml"
    assert main(["check", "doorway", str(copy), "--max-time", "0.5", "--junit", str(xml)]) == 4
    files = {case.name: case._elem.get("file") for case in next(iter(JUnitXml.fromfile(str(xml))))}
    assert files == {"doorway": "bundled:doorway", "u_trap": str(copy)}
