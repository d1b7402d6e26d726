"""The command line as a new user, a careless script and an attacker use it: every file stays inside --out,
every mistake is one line with exit 2, interrupted runs leave complete files or none."""

from __future__ import annotations

import json
import os
import signal
import threading
import time

import pytest

from sim.cli import main
from sim.output.files import Terminated, _raise_terminated, signals_held
from tests.helpers import ROOT, files_under, one_error_line, run_cli

SCENE = json.loads((ROOT / "scenes" / "doorway.json").read_text())


EVIL_NAMES = ["../../pwned", "/abs/x", "a\nb", "..", "x" * 300, "sub/dir", "\x1b[2J", "\ud800"]


@pytest.mark.parametrize("name", EVIL_NAMES, ids=range(len(EVIL_NAMES)))
def test_an_unsafe_scene_name_writes_nothing_anywhere(tmp_path, capsys, name):
    scene = dict(SCENE, name=name)
    path = tmp_path / "in" / "s.json"
    path.parent.mkdir()
    path.write_text(json.dumps(scene))
    out = tmp_path / "a" / "b" / "c"
    before = files_under(tmp_path)
    for argv in (
        ["run", str(path), "--out", str(out), "--no-video"],
        ["compare", "--scenes", str(path), "--agents", "bug0", "--out", str(out), "--max-steps", "5"],
    ):
        assert main(argv) == 2
        assert ": name: must be" in one_error_line(capsys.readouterr().err)
    assert files_under(tmp_path) == before


def test_every_file_written_lands_under_out(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", "doorway", "--out", str(out / "run"), "--size", "160x120"]) == 0
    assert (
        main(
            [
                "compare",
                "--scenes",
                "doorway",
                "--agents",
                "bug0",
                "--out",
                str(out / "cmp"),
                "--max-steps",
                "30",
            ]
        )
        == 0
    )
    assert main(["plan", "doorway", "--png", str(out / "plan.png")]) == 0
    assert main(["cspace", "doorway", "--slices", "2", "--png", str(out / "cs.png")]) == 0
    assert (
        main(
            [
                "scenes",
                "generate",
                "--family",
                "mazes",
                "--seed",
                "1",
                "--count",
                "2",
                "--out",
                str(out / "gen"),
            ]
        )
        == 0
    )
    capsys.readouterr()
    written = files_under(tmp_path)
    assert all(out.resolve() in p.parents for p in written)
    names = {p.name for p in written}
    assert {
        "doorway.json",
        "doorway.png",
        "doorway.mp4",
        "episodes.csv",
        "summary.md",
        "compare.png",
    } <= names
    assert {"doorway-bug0.mp4", "plan.png", "cs.png"} <= names
    assert not any(n.startswith(".qfree-tmp-") for n in names)


@pytest.mark.parametrize(
    "argv,problem",
    [
        (
            ["scenes", "generate", "--family", "mazes", "--seed", "-1", "--out", "{tmp}/d"],
            "--seed: must be at least 0",
        ),
        (
            ["compare", "--family", "mazes", "--seed", "-3", "--no-video", "--out", "{tmp}/d"],
            "--seed: must be at least 0",
        ),
        (
            ["compare", "--family", "mazes", "--episodes", "0", "--no-video", "--out", "{tmp}/d"],
            "--episodes: must be at least 1",
        ),
        (
            ["compare", "--family", "mazes", "--workers", "0", "--out", "{tmp}/d"],
            "--workers: must be at least 1",
        ),
        (
            ["compare", "--family", "mazes", "--workers", "-1", "--out", "{tmp}/d"],
            "--workers: must be at least 1",
        ),
        (
            ["compare", "--family", "mazes", "--max-steps", "0", "--out", "{tmp}/d"],
            "--max-steps: must be at least 1",
        ),
        (
            ["compare", "--family", "mazes", "--max-steps", "-5", "--out", "{tmp}/d"],
            "--max-steps: must be at least 1",
        ),
        (
            ["compare", "--scenes", "u_trap", "--family", "mazes", "--out", "{tmp}/d"],
            "not allowed with argument",
        ),
        (["compare", "--agents", ",", "--family", "mazes", "--out", "{tmp}/d"], "name at least one agent"),
        (["run", "doorway", "--size", "641x481", "--out", "{tmp}/d"], "even width and height"),
        (["run", "doorway", "--out", "{tmp}/afile"], "exists and is not a folder"),
        (
            ["scenes", "generate", "--family", "mazes", "--seed", "1", "--out", "{tmp}/afile"],
            "exists and is not a folder",
        ),
        (["run", "doorway", "--no-video", "--out", "/proc/qfree-test"], "cannot write to /proc/qfree-test"),
        (["plan", "doorway", "--png", "/nonexistent/x.png"], "--png: folder /nonexistent does not exist"),
        (["plan", "doorway", "--png", "{tmp}/x.foo"], "ending in .png"),
        (["cspace", "doorway", "--png", "/nonexistent/x.png"], "does not exist"),
        (["cspace", "doorway", "--png", "{tmp}/x.foo"], "ending in .png"),
        (["plan", ""], "scene argument is empty"),
    ],
)
def test_bad_arguments_are_one_line_and_exit_2(tmp_path, capsys, argv, problem):
    (tmp_path / "afile").write_text("x")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    assert main(argv) == 2
    assert problem in one_error_line(capsys.readouterr().err)
    assert not (tmp_path / "d").exists()


def test_a_read_only_out_is_refused_before_simulating(capsys, monkeypatch):
    """Checked by writing (root writes through file modes): a folder on a read-only file system. Planning
    is made to fail loudly, so the refusal must come before it."""
    from planner.plan import Planner

    def no_work(*args, **kwargs):
        raise AssertionError("planned before checking --out")

    monkeypatch.setattr(Planner, "prepare", classmethod(no_work))
    assert main(["run", "spiral", "--out", "/sys/qfree-test"]) == 2
    assert "cannot write to /sys/qfree-test" in one_error_line(capsys.readouterr().err)


def test_a_robot_too_small_to_build_is_refused_by_run(tmp_path, capsys):
    for radius in (0.0, 1e-12, 0.05):
        path = tmp_path / "s.json"
        path.write_text(json.dumps(dict(SCENE, robot={"radius": radius})))
        assert main(["run", str(path), "--no-video", "--out", str(tmp_path / "o")]) == 2
        assert ": robot.radius: qfree run builds robots of 0.1 to 1 m radius" in one_error_line(
            capsys.readouterr().err
        )
        assert main(["plan", str(path)]) in (0, 3)  # a point robot is fine for planning
    capsys.readouterr()


def test_the_smallest_supported_robot_runs_cleanly(tmp_path):
    path = tmp_path / "s.json"
    path.write_text(json.dumps(dict(SCENE, robot={"radius": 0.1})))
    assert main(["run", str(path), "--no-video", "--out", str(tmp_path / "o")]) == 0


def test_a_centred_footprint_is_passed_the_natural_way(tmp_path, capsys):
    fp = "-0.3,-0.15;0.3,-0.15;0.3,0.15;-0.3,0.15"
    assert (
        main(["cspace", "u_trap", "--footprint", fp, "--slices", "2", "--png", str(tmp_path / "c.png")]) == 0
    )
    assert (tmp_path / "c.png").read_bytes()[:4] == b"\x89PNG"


def test_no_command_prints_the_usage_with_the_commands(capsys):
    assert main([]) == 2
    err = capsys.readouterr().err
    for command in ("plan", "run", "compare", "scenes", "cspace"):
        assert command in err


def test_names_are_printed_without_control_characters(tmp_path):
    path = tmp_path / "we\x1bird\nname.json"
    path.write_text("{")
    p = run_cli("plan", str(path))
    _, err = p.communicate(timeout=60)
    assert p.returncode == 2
    line = one_error_line(err)
    assert "\x1b" not in line and "\\x1b" in line


def test_a_signal_the_kernel_hands_to_another_thread_still_waits_for_the_held_block():
    """A process-directed SIGTERM goes to any thread that does not mask it (a qfree run has OpenBLAS
    threads; here a bystander waits); Python then runs the handler in the main thread at its next bytecode,
    so a mask on the main thread alone does not hold it (it did not: CI failed so). Held, it runs when the
    block ends."""
    seen = []
    old = signal.signal(signal.SIGTERM, lambda signum, frame: seen.append(signum))
    release = threading.Event()
    bystander = threading.Thread(target=release.wait, args=(10,))
    bystander.start()
    try:
        with signals_held():
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(50):
                time.sleep(0.001)
            inside = list(seen)
        assert inside == [] and seen == [signal.SIGTERM]
    finally:
        release.set()
        bystander.join()
        signal.signal(signal.SIGTERM, old)


def test_sigterm_is_not_renamed_by_code_that_catches_exception():
    """imageio-ffmpeg turns any ``Exception`` raised inside its frame write into an ``OSError``: the exception
    SIGTERM becomes must pass through such code as itself."""

    def writer():
        while True:
            yield
            try:
                signal.raise_signal(signal.SIGTERM)
            except Exception as err:
                raise OSError(f"FFMPEG: {err}") from err

    old = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        gen = writer()
        gen.send(None)
        with pytest.raises(Terminated):
            gen.send(b"frame")
        gen = writer()
        gen.send(None)
        with pytest.raises(Terminated):  # held: raised after the frame, outside the writer
            with signals_held():
                gen.send(b"frame")
                survived = True
        assert survived
    finally:
        signal.signal(signal.SIGTERM, old)


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupted_run_leaves_the_previous_complete_set(tmp_path, sig, code):
    """A first run completes; a second, interrupted mid-run, leaves the first run's files as they were and no
    temporary file or world folder behind."""
    out = tmp_path / "o"
    first = run_cli("run", "spiral", "--out", str(out), "--size", "160x120")
    first.communicate(timeout=300)
    assert first.returncode == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert set(before) == {"spiral.json", "spiral.png", "spiral.mp4"}
    private = tmp_path / "tmp"  # the run's own temporary folder: other tests' worlds are not in it
    private.mkdir()
    # a slow second run (120 camera frames a second at 320x240: about 11 s here, against 3.5 s for the first)
    second = run_cli(
        "run", "spiral", "--out", str(out), "--size", "320x240", "--fps", "120", env={"TMPDIR": str(private)}
    )
    deadline = time.time() + 60
    while time.time() < deadline and not any(p.name.startswith(".qfree-tmp-") for p in out.iterdir()):
        time.sleep(0.05)
    time.sleep(1.0)  # inside the episode; had the run ended before the signal, the exit code below would be 0
    second.send_signal(sig)
    _, err = second.communicate(timeout=60)
    assert second.returncode == code, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert not list(private.iterdir())  # no world folder left behind


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_to_the_whole_process_group_of_a_parallel_check_ends_in_one_line(tmp_path, sig, code):
    """Ctrl-C in a terminal (or a CI runner's timeout) signals every process of the group: the workers and
    their encoders too. The command still ends with one line and its exit code, and writes no report."""
    out = tmp_path / "o"
    p = run_cli(
        "check",
        "scenes/",
        "--workers",
        "2",
        "--out",
        str(out),
        "--junit",
        str(tmp_path / "r.xml"),
        start_new_session=True,
    )
    deadline = time.time() + 60
    while time.time() < deadline and not (out.exists() and any(out.glob("*.json"))):
        time.sleep(0.05)  # the first scene's files are written: the others are running on the workers
    time.sleep(1.0)
    os.killpg(p.pid, sig)
    _, err = p.communicate(timeout=60)
    assert p.returncode == code, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "r.xml").exists()
    names = [q.name for q in out.iterdir()]
    assert 0 < len(names) < 3 * 15 and not any(n.startswith(".qfree-tmp-") for n in names), names
    for stem in {n.rsplit(".", 1)[0] for n in names}:  # whole sets only
        assert {f"{stem}.json", f"{stem}.png"} <= set(names), names


def test_a_run_killed_outright_leaves_only_hidden_temporaries_that_the_next_run_removes(tmp_path):
    """SIGKILL gives no chance to clean up: what is left are hidden .qfree-tmp-* files (never a half-written
    file under a final name), and the next run into the folder removes them."""
    out = tmp_path / "o"
    p = run_cli("run", "spiral", "--out", str(out), "--size", "160x120")
    deadline = time.time() + 60
    while time.time() < deadline and not (out.exists() and any(out.iterdir())):
        time.sleep(0.05)
    time.sleep(1.0)
    p.kill()
    p.communicate(timeout=60)
    left = [q.name for q in out.iterdir()]
    assert left and all(n.startswith(".qfree-tmp-") for n in left), left
    assert main(["run", "doorway", "--out", str(out), "--no-video"]) == 0
    assert sorted(q.name for q in out.iterdir()) == ["doorway.json", "doorway.png"]


def test_another_runs_temporaries_are_left_alone(tmp_path):
    from sim.output.files import TMP_PREFIX, prepare_dir

    live = tmp_path / f"{TMP_PREFIX}1-0-x.json"  # pid 1 is always alive
    dead = tmp_path / f"{TMP_PREFIX}999999999-0-x.json"
    live.write_text("")
    dead.write_text("")
    prepare_dir(tmp_path)
    assert live.exists() and not dead.exists()


# ---- outputs that cannot be written: one line naming the path, exit 2, before any work

UNWRITABLE_FILE = [
    ["plan", "u_trap", "--png", "{x}.png"],
    ["cspace", "u_trap", "--png", "{x}.png"],
    ["scenes", "perturb", "u_trap", "--perturb", "unmapped:0.5", "--out", "{x}.json"],
    ["check", "doorway", "--junit", "{x}.xml"],
]
UNWRITABLE_DIR = [
    ["scenes", "generate", "--family", "mazes", "--seed", "0", "--out", "{x}"],
    ["run", "doorway", "--no-video", "--out", "{x}"],
    ["check", "doorway", "--out", "{x}"],
    ["compare", "--agents", "bug0", "--scenes", "doorway", "--backend", "kinematic", "--out", "{x}"],
    ["architectures", "--families", "convex-sparse", "--episodes", "1", "--out", "{x}"],
]


@pytest.mark.parametrize("place", ["proc", "under_a_file"])
@pytest.mark.parametrize("argv", UNWRITABLE_FILE + UNWRITABLE_DIR, ids=lambda a: " ".join(a[:2]))
def test_an_output_that_cannot_be_written_is_one_line_and_exit_2(tmp_path, capsys, argv, place):
    """Every command that writes a file, given a place in /proc (where nothing can be created, even as
    root) or a path under a regular file: exit 2 and one line naming the output, before any work."""
    regular = tmp_path / "regular"
    regular.write_text("a file, not a folder")
    base = "/proc/qfree-test" if place == "proc" else str(regular / "qfree-test")
    t0 = time.perf_counter()
    code = main([a.format(x=base) for a in argv])
    err = one_error_line(capsys.readouterr().err)
    assert code == 2, err
    assert "internal error" not in err
    option = next(a for a in argv if a.startswith("--") and "{x}" in argv[argv.index(a) + 1])
    assert err.startswith(f"error: {option}: "), err
    assert ("/proc" if place == "proc" else str(regular)) in err, err
    assert time.perf_counter() - t0 < 10  # refused before the run, the sweep or the grid


def test_an_output_that_fails_while_it_is_written_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch):
    """A disk that fills after the checks: the OSError on qfree's temporary file is reported as the file it
    was to become, exit 2, and nothing half-written stays."""
    import errno

    import sim.episode.report

    def full(scene, planner, plan, trajectory, report, path):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(sim.episode.report, "run_figure", full)
    out = tmp_path / "o"
    assert main(["run", "doorway", "--no-video", "--out", str(out)]) == 2
    err = one_error_line(capsys.readouterr().err)
    assert err == f"error: cannot write {out / 'doorway.png'} (No space left on device)", err
    assert not out.exists()  # the run made the folder, and removes it with nothing in it


def test_qfree_debug_prints_the_traceback_and_keeps_exit_70(capsys, monkeypatch):
    import sim.cli.plan

    def broken(args):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(sim.cli.plan, "main", broken)
    assert main(["plan", "u_trap"]) == 70
    assert capsys.readouterr().err == "error: internal error, please report: ZeroDivisionError: a bug\n"
    monkeypatch.setenv("QFREE_DEBUG", "1")
    assert main(["plan", "u_trap"]) == 70
    err = capsys.readouterr().err
    assert err.startswith("Traceback (most recent call last):") and "ZeroDivisionError: a bug" in err
    assert err.endswith("error: internal error, please report: ZeroDivisionError: a bug\n")


@pytest.mark.parametrize("ops", ["lidar_noise:0.02,0.05", "unmapped:0.5,odom:0.05", "actuation:0.1"])
def test_scenes_perturb_refuses_what_a_scene_file_cannot_hold(tmp_path, capsys, ops):
    out = tmp_path / "s.json"
    assert main(["scenes", "perturb", "u_trap", "--perturb", ops, "--out", str(out)]) == 2
    err = one_error_line(capsys.readouterr().err)
    named = [op for op in ops.replace("0.02,0.05", "0.02;0.05").split(",") if not op.startswith("unmapped")]
    assert all(op.replace(";", ",") in err for op in named), err
    assert "not the scene" in err and not out.exists()


def test_scenes_perturb_writes_map_errors_and_movers_it_can_replay(tmp_path, capsys):
    from planner.scene import load_scene

    out = tmp_path / "s.json"
    ops = "unmapped:0.5,dynamic:1,0.3"
    assert main(["scenes", "perturb", "u_trap", "--perturb", ops, "--out", str(out)]) == 0
    scene = load_scene(out)
    assert any(not o.in_map and o.motion is None for o in scene.obstacles)
    assert sum(o.motion is not None for o in scene.obstacles) == 1
