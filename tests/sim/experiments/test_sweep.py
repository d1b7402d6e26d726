"""Sweeps that survive their workers: the same episodes.csv, byte for byte, with one worker, two, a local Dask
cluster and a Dask scheduler's address; a worker killed mid-sweep and ``qfree compare`` itself killed and
resumed lose and repeat no episode; episodes that raise or kill their worker become ``error`` rows after one
retry; ``--resume`` refuses another sweep's folder; report.html renders in headless Chromium."""

from __future__ import annotations

import csv
import io
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil
import pytest

from sim.cli import main
from sim.experiments.architectures import _run as real_run
from sim.experiments.engines import Dask, Failure, Pool, run_job, sweep
from tests.helpers import ROOT, interrupt, rows_in, run_cli, wait_rows

DONE_WHEN = ["compare", "--agents", "planned,bug2", "--family", "convex-sparse", "--episodes", "20"]
DONE_WHEN += ["--seed", "3", "--no-video"]
"""The issue's sweep: 40 PyBullet episodes (``test_the_pybullet_sweep_is_byte_identical_on_every_engine``,
``-m slow``)."""
ENGINES_SWEEP = ["compare", "--agents", "planned,bug2", "--family", "convex-sparse", "--episodes", "10"]
ENGINES_SWEEP += ["--seed", "3", "--no-video", "--backend", "kinematic"]
"""Its first 20 episodes (10 scenes) on the kinematic backend: what the engine tests run. The engines neither
know nor care which backend steps an episode or how many there are (a worker is killed, or compare itself,
after 3 or 4 rows, with 16 or more still to run); the PyBullet sweep of 40 on every engine is the slow test
below, and PyBullet episodes through the pool with videos are
``test_videos_come_back_to_the_sweeps_folder_as_bytes``'s."""
SMALL_BASE = [
    "compare",
    "--agents",
    "planned,bug0,bug2",
    "--scenes",
    "doorway,u_trap",
    "--backend",
    "kinematic",
]
SMALL = [*SMALL_BASE, "--max-steps", "200"]
"""Six short kinematic episodes."""


shares_reference = pytest.mark.xdist_group("sweep-reference")
"""On the tests that read the module's reference sweep: one pytest-xdist worker runs them, so the fixture is
built once (the module's other tests go to any worker)."""


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The engines' sweep on one worker, uninterrupted: its episodes.csv's bytes."""
    out = tmp_path_factory.mktemp("ref")
    assert main([*ENGINES_SWEEP, "--workers", "1", "--out", str(out)]) == 0
    data = (out / "episodes.csv").read_bytes()
    assert data.count(b"\n") == 21
    return data


@shares_reference
def test_the_csv_is_byte_identical_on_two_workers_and_on_a_local_dask_cluster(reference, tmp_path, capsys):
    for engine in (["--workers", "2"], ["--cluster", "local:2"]):
        out = tmp_path / engine[1].replace(":", "")
        assert main([*ENGINES_SWEEP, *engine, "--out", str(out)]) == 0
        assert (out / "episodes.csv").read_bytes() == reference, engine
        assert "20 episodes run" in capsys.readouterr().err


@shares_reference
def test_a_worker_killed_mid_sweep_loses_and_repeats_no_episode(reference, tmp_path):
    out = tmp_path / "o"
    p = run_cli(*ENGINES_SWEEP, "--workers", "2", "--out", str(out))
    wait_rows(out / "episodes.csv", 3, p)
    workers = psutil.Process(p.pid).children()
    assert len(workers) == 2
    workers[0].kill()
    _, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    assert "Traceback" not in err
    assert (out / "episodes.csv").read_bytes() == reference


@shares_reference
def test_compare_killed_outright_resumes_to_the_same_csv_and_leaves_no_worker(reference, tmp_path):
    out = tmp_path / "o"
    p = run_cli(*ENGINES_SWEEP, "--workers", "2", "--out", str(out))
    wait_rows(out / "episodes.csv", 4, p)
    workers = psutil.Process(p.pid).children()
    p.send_signal(signal.SIGKILL)
    p.communicate(timeout=60)
    _, alive = psutil.wait_procs(workers, timeout=10)
    assert not alive, "a pool worker outlived the sweep that started it"
    kept = rows_in(out / "episodes.csv")
    assert 4 <= kept < 20
    assert not (out / "summary.md").exists()  # the sweep did not finish: no summary of it
    p = run_cli(*ENGINES_SWEEP, "--workers", "2", "--out", str(out), "--resume")
    _, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    assert f"{20 - kept} episodes run" in err and f"{kept} resumed" in err
    assert (out / "episodes.csv").read_bytes() == reference
    keys = [tuple(r[:5]) for r in csv.reader(io.StringIO((out / "episodes.csv").read_text()))][1:]
    assert len(keys) == len(set(keys)) == 20


@pytest.mark.slow
def test_the_pybullet_sweep_is_byte_identical_on_every_engine(tmp_path, capsys):
    """The issue's own sweep, 40 PyBullet episodes: one worker, two, and a local Dask cluster write the same
    episodes.csv."""
    outs = []
    for engine in (["--workers", "1"], ["--workers", "2"], ["--cluster", "local:2"]):
        out = tmp_path / engine[1].replace(":", "")
        assert main([*DONE_WHEN, *engine, "--out", str(out)]) == 0
        assert "40 episodes run" in capsys.readouterr().err
        outs.append((out / "episodes.csv").read_bytes())
    assert outs[0].count(b"\n") == 41 and outs[1] == outs[0] and outs[2] == outs[0]


@shares_reference
@pytest.mark.parametrize("group", [False, True], ids=["to-compare", "to-its-process-group"])
def test_an_interrupted_sweep_keeps_its_rows_in_one_line_and_resumes(reference, tmp_path, group):
    """Ctrl-C (SIGINT to compare alone, or to its whole process group as a terminal sends it): exit 130 with
    one line, no traceback, the finished rows kept, no summary, no worker left; --resume then gives the
    uninterrupted sweep's CSV (PyBullet workers signalled with their group: tests/sim/test_hardening.py's
    parallel check)."""
    argv = [*ENGINES_SWEEP, "--workers", "2"]
    out = tmp_path / "o"
    p = run_cli(*argv, "--out", str(out), start_new_session=group)
    wait_rows(out / "episodes.csv", 2, p)
    interrupt(p, group)
    assert 2 <= rows_in(out / "episodes.csv") < 20 and not (out / "summary.md").exists()
    assert main([*argv, "--out", str(out), "--resume"]) == 0
    assert (out / "episodes.csv").read_bytes() == reference


def test_an_architectures_episode_that_fails_twice_is_an_error_row_left_out_of_every_rate(
    tmp_path, monkeypatch
):
    import sim.experiments.architectures as arch

    monkeypatch.setattr(arch, "_run", bug0_fails)  # the pool's forked workers inherit it
    argv = ["architectures", "--out", str(tmp_path), "--families", "u-trap", "--errors", "none"]
    argv += ["--episodes", "1", "--knowledge", "none", "--ranges", "none", "--complications", "none"]
    argv += ["--rays", "none", "--no-bump"]
    assert main([*argv, "--latencies", "none", "--backend", "kinematic", "--max-time", "5"]) == 0
    rows = list(csv.DictReader(io.StringIO((tmp_path / "episodes.csv").read_text())))
    bad = [r for r in rows if r["outcome"] == "error"]
    assert [r["agent"] for r in bad] == ["bug0"] and bad[0]["error"] == "RuntimeError: a simulated crash"
    table = (tmp_path / "criteria.md").read_text()
    assert "1 episode ended in an error (no result): left out of every rate." in table
    success = next(line for line in table.splitlines() if line.startswith("| success, map: exact |"))
    assert success.split(" | ")[2] == "-"  # bug0's column: no episode with a result


def bug0_fails(job):
    """The architectures grid's episode, but bug0's raises every time (module level: workers import it)."""
    if job.config.agent == "bug0":
        raise RuntimeError("a simulated crash")
    return real_run(job)


def raising(job):
    raise MemoryError("simulated")


def test_a_sweep_whose_every_episode_errs_still_writes_its_summary_chart_and_report(
    tmp_path, monkeypatch, capsys
):
    import sim.experiments.compare

    monkeypatch.setattr(sim.experiments.compare, "run_job", raising)
    out = tmp_path / "o"
    assert main([*SMALL, "--out", str(out)]) == 5
    rows = list(csv.DictReader(io.StringIO((out / "episodes.csv").read_text())))
    assert [r["outcome"] for r in rows] == ["error"] * 6 and rows[0]["error"] == "MemoryError: simulated"
    assert "6 episodes ended in an error" in (out / "summary.md").read_text()
    assert (out / "compare.png").stat().st_size > 5_000 and (out / "report.html").exists()
    assert '"complete": true' in (out / "sweep.json").read_text()
    assert "6 errors" in capsys.readouterr().err


# the sweep engine alone, with jobs that raise or kill their worker (module level: the workers import them)


def flaky(job):
    """Raises or dies on its first try (the marker file remembers across processes), then returns k."""
    k, how, marker = job
    if how and not os.path.exists(marker):
        Path(marker).write_text("tried")
        if how == "raise":
            raise RuntimeError(f"first try of {k}\nsecond line")
        os.kill(os.getpid(), signal.SIGKILL)
    return k


def broken(job):
    """Raises, or kills its worker, every time."""
    k, how, _ = job
    if how == "raise":
        raise ValueError(f"episode {k} always raises")
    if how == "die":
        os.kill(os.getpid(), signal.SIGKILL)
    time.sleep(0.05)
    return k


def test_the_pool_retries_once_then_makes_an_error_and_goes_on(tmp_path):
    jobs = [(k, "", "") for k in range(8)]
    jobs[2] = (2, "raise", str(tmp_path / "a"))
    jobs[5] = (5, "die", str(tmp_path / "b"))
    engine = Pool(2)
    try:
        got = dict(sweep(flaky, jobs, engine, range(8)))
        assert got == {k: k for k in range(8)}  # a raise and a death on the first try: retried, no error
        got = list(
            sweep(
                broken,
                [(k, "raise" if k == 1 else "die" if k == 4 else "", "") for k in range(8)],
                engine,
                range(8),
            )
        )
    finally:
        engine.close()
    assert sorted(k for k, _ in got) == list(range(8))  # each once
    results = dict(got)
    assert results[1] == Failure("ValueError: episode 1 always raises")
    assert isinstance(results[4], Failure) and results[4].error.startswith(
        "its worker died (BrokenProcessPool"
    )
    assert all(results[k] == k for k in (0, 2, 3, 5, 6, 7))  # in flight beside the dying one: not blamed


def test_dask_retries_a_dead_worker_once_then_makes_an_error(tmp_path):
    jobs = [(k, "", "") for k in range(6)]
    jobs[1] = (1, "die", str(tmp_path / "a"))
    jobs[3] = (3, "raise", str(tmp_path / "b"))
    engine = Dask("local:2")
    try:
        assert dict(sweep(flaky, jobs, engine, range(6))) == {k: k for k in range(6)}
        got = dict(sweep(broken, [(k, "die" if k == 2 else "", "") for k in range(4)], engine, range(4)))
    finally:
        engine.close()
    assert got[2].error.startswith("its worker died (KilledWorker") and [got[k] for k in (0, 1, 3)] == [
        0,
        1,
        3,
    ]


def test_a_dask_scheduler_address_gives_the_same_rows_as_the_pool(tmp_path, capsys):
    from distributed import LocalCluster

    assert main([*SMALL, "--no-video", "--out", str(tmp_path / "pool")]) == 0
    with LocalCluster(n_workers=1, threads_per_worker=2, dashboard_address=None, scheduler_port=0) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        assert main([*SMALL, "--no-video", "--out", str(tmp_path / "tcp"), "--cluster", address]) == 0
    assert (tmp_path / "tcp" / "episodes.csv").read_bytes() == (
        tmp_path / "pool" / "episodes.csv"
    ).read_bytes()
    assert f"on Dask({address})" in capsys.readouterr().err


def test_videos_come_back_to_the_sweeps_folder_as_bytes(tmp_path, capsys, monkeypatch):
    """The workers write each MP4 in a folder of their own and return its bytes: on a Dask cluster too, the
    videos land in --out, identical to the pool's, and no worker-side file is left (in a temporary folder of
    this test's own, which the pool's forked workers and the cluster's spawned ones both use: the shared one
    holds other tests' sweeps' folders while they run)."""
    private = tmp_path / "tmp"
    private.mkdir()
    monkeypatch.setenv("TMPDIR", str(private))
    monkeypatch.setattr(tempfile, "tempdir", str(private))
    outs = []
    for engine in (["--workers", "2"], ["--cluster", "local:2"]):
        out = tmp_path / engine[1].replace(":", "")
        assert main([*SMALL, *engine, "--out", str(out)]) == 0
        outs.append({p.name: p.read_bytes() for p in (out / "videos").iterdir()})
    assert len(outs[0]) == 6 and all(v[4:8] == b"ftyp" for v in outs[0].values())
    assert outs[0] == outs[1]
    assert not list(private.glob("qfree-video-*"))
    capsys.readouterr()


def failing(job):
    """``run_job``, but bug0 on u_trap raises every time."""
    if job.config.agent == "bug0" and job.config.world.name == "u_trap":
        raise RuntimeError("a simulated crash")
    return run_job(job)


def test_an_error_row_is_written_reported_and_run_again_by_resume(tmp_path, capsys, monkeypatch):
    """An episode that raises twice is an ``error`` row; the sweep goes on, exits 5 and says so; --resume
    runs that episode again (and only it)."""
    import sim.experiments.compare

    monkeypatch.setattr(sim.experiments.compare, "run_job", failing)
    out = tmp_path / "o"
    assert main([*SMALL, "--no-video", "--workers", "1", "--out", str(out)]) == 5
    rows = list(csv.DictReader(io.StringIO((out / "episodes.csv").read_text())))
    bad = [r for r in rows if r["outcome"] == "error"]
    assert len(rows) == 6 and len(bad) == 1 and bad[0]["error"] == "RuntimeError: a simulated crash"
    text = (out / "summary.md").read_text()
    assert "1 episode ended in an error" in text and "runs it again" in text and "error 1" in text
    capsys.readouterr()
    monkeypatch.setattr(sim.experiments.compare, "run_job", run_job)
    assert main([*SMALL, "--no-video", "--workers", "1", "--out", str(out), "--resume"]) == 0
    assert "1 episodes run" in capsys.readouterr().err
    again = list(csv.DictReader(io.StringIO((out / "episodes.csv").read_text())))
    assert [r["outcome"] for r in again if r["outcome"] == "error"] == []
    fresh = tmp_path / "f"
    assert main([*SMALL, "--no-video", "--out", str(fresh)]) == 0
    assert (out / "episodes.csv").read_bytes() == (fresh / "episodes.csv").read_bytes()


def test_resume_drops_a_torn_last_line_and_reruns_a_missing_video(tmp_path, capsys):
    out = tmp_path / "o"
    assert main([*SMALL, "--out", str(out)]) == 0
    full = (out / "episodes.csv").read_bytes()
    lines = full.splitlines(keepends=True)
    (out / "episodes.csv").write_bytes(b"".join(lines[:4]) + lines[4][:20])  # killed mid-line
    (out / "videos" / "doorway-bug2.mp4").unlink()
    capsys.readouterr()
    assert main([*SMALL, "--out", str(out), "--resume"]) == 0
    err = capsys.readouterr().err
    assert "4 episodes run" in err and "2 resumed" in err  # line 4 torn, doorway-bug2 without its video
    assert (out / "episodes.csv").read_bytes() == full
    assert (out / "videos" / "doorway-bug2.mp4").exists()


@pytest.mark.parametrize(
    "change,problem",
    [
        (["--max-steps", "150"], "max_steps: the sweep there had 200, this one 150"),
        (["--cspace", "polygonal"], "cspace: the sweep there had 'exact'"),
        (["--no-video"], "video: the sweep there had True"),
    ],
)
def test_resume_refuses_a_folder_of_another_sweep(tmp_path, capsys, change, problem):
    out = tmp_path / "o"
    assert main([*SMALL, "--out", str(out), "--agents", "bug0"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    capsys.readouterr()
    second = SMALL_BASE + (change if change[0] == "--max-steps" else ["--max-steps", "200", *change])
    assert main([*second, "--out", str(out), "--agents", "bug0", "--resume"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and problem in err[0] and "sweep.json" in err[0], err
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before


def test_resume_refuses_a_log_with_an_episode_of_another_sweep(tmp_path, capsys):
    out = tmp_path / "o"
    assert main([*SMALL, "--no-video", "--out", str(out)]) == 0
    text = (out / "episodes.csv").read_text()
    (out / "episodes.csv").write_text(text.replace("u_trap", "u_trap_2", 1), newline="")
    capsys.readouterr()
    assert main([*SMALL, "--no-video", "--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err.strip()
    assert "episodes.csv: line" in err and "is not in this sweep" in err and "\n" not in err


@pytest.mark.parametrize(
    "extra,problem",
    [
        (["--cluster", "local:0"], "local:K needs a whole number of workers from 1 to 256"),
        (["--cluster", "local:x"], "local:K needs a whole number"),
        (["--cluster", "http://h:1"], "expected local:K or tcp://HOST:PORT"),
        (["--cluster", "tcp://h:99999"], "port 99999 is not from 1 to 65535"),
        (["--workers", "257"], "must be at most 256"),
        (["--scenes", "doorway,doorway"], "two scenes are named 'doorway'"),
        (["--agents", "bug0,bug0"], "bug0 is named twice"),
    ],
)
def test_sweep_options_are_checked_in_one_line(tmp_path, capsys, extra, problem):
    argv = [*SMALL, "--out", str(tmp_path / "o")]
    if extra[0] == "--scenes":
        argv[argv.index("--scenes") + 1] = extra[1]
        extra = []
    if extra and extra[0] == "--agents":
        argv[argv.index("--agents") + 1] = extra[1]
        extra = []
    assert main([*argv, *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and problem in err[0], err
    assert not (tmp_path / "o" / "episodes.csv").exists()


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_progress_bar_shows_done_failed_and_time_left(tmp_path, capsys, monkeypatch):
    tty = Terminal()
    monkeypatch.setattr(sys, "stderr", tty)
    assert main([*SMALL, "--no-video", "--out", str(tmp_path / "o")]) == 0
    shown = tty.getvalue().split("\r")
    assert any("episodes: 6/6 done, failed 0" in s and " left, " in s for s in shown), shown[-3:]
    assert any("episodes: 0/6 done" in s for s in shown)


def _chromium() -> str | None:
    """A Chromium for the report test: $QFREE_CHROMIUM, one on PATH, or (as root with apt) Debian's package,
    installed here: Playwright's own browser download needs a network this project's machines lack."""
    for c in (os.environ.get("QFREE_CHROMIUM"), shutil.which("chromium"), shutil.which("chromium-browser")):
        if c:
            return c
    if os.geteuid() == 0 and shutil.which("apt-get"):
        env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
        for step in (["apt-get", "update", "-qq"], ["apt-get", "install", "-y", "-qq", "chromium"]):
            subprocess.run(step, env=env, capture_output=True, timeout=900, check=False)
    return shutil.which("chromium")


def test_report_html_renders_tables_charts_and_a_playing_video_in_headless_chromium(tmp_path, capsys):
    out = tmp_path / "o"
    assert main([*SMALL, "--out", str(out)]) == 0
    capsys.readouterr()
    page_text = (out / "report.html").read_text()
    assert "http://" not in page_text and "https://" not in page_text  # nothing to fetch at view time
    browser_path = _chromium()
    if browser_path is None:
        pytest.skip("no Chromium: set QFREE_CHROMIUM, or install Debian's chromium package (needs root)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=browser_path, args=["--no-sandbox"])
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            requests = []
            page.on("request", lambda r: requests.append(r.url))
            page.goto((out / "report.html").as_uri())
            summary = page.locator("#summary table").first
            assert summary.locator("tbody tr").count() == 3  # one row per agent
            assert "success %" in summary.locator("thead").inner_text()
            assert page.locator("#episodes tbody tr").count() == 6
            assert page.locator("#episodes tbody tr").first.locator("td").first.inner_text() == "bundled"
            chart = page.locator("#charts img")
            page.wait_for_function(
                "img => img.complete && img.naturalWidth > 1000", arg=chart.element_handle()
            )
            # the videos are where a reader looks: cards within the first 1280 px of width, and they play
            assert page.locator("#videos .card video").count() == 6
            first = page.locator("#videos .card video").first
            box = first.bounding_box()
            assert box is not None and box["x"] >= 0 and box["x"] + box["width"] <= 1280, box
            assert page.locator("#videos .card").first.inner_text().startswith("doorway")
            page.evaluate("v => v.play()", first.element_handle())
            page.wait_for_function(
                "v => v.readyState >= 2 && v.currentTime > 0", arg=first.element_handle(), timeout=20_000
            )
            page.select_option("#filter-agent", "bug0")
            assert page.locator("#videos .card:visible").count() == 2
            assert page.locator("#shown").inner_text() == "2 of 6"
            outcome = page.locator("#videos .card:visible").first.get_attribute("data-outcome")
            page.select_option("#filter-outcome", outcome)
            visible = page.locator("#videos .card:visible")
            assert visible.count() >= 1
            cards = [visible.nth(i) for i in range(visible.count())]
            assert all(c.get_attribute("data-outcome") == outcome for c in cards)
            assert all(c.get_attribute("data-agent") == "bug0" for c in cards)
            page.select_option("#filter-agent", "")
            page.select_option("#filter-outcome", "")
            assert page.locator("#videos .card:visible").count() == 6
            assert page.locator("#episodes a[href^='videos/']").count() == 6  # the wide table links them
            assert all(u.startswith(("file://", "data:")) for u in requests), requests
        finally:
            browser.close()


def test_a_worker_running_another_qfree_stops_the_sweep_in_one_line(tmp_path, capsys):
    """A Dask worker that imports a qfree whose source differs by one comment (another version, on another
    machine): ``qfree compare --cluster`` refuses it before any episode runs or any file is written."""
    import re

    from distributed import Client, LocalCluster

    from sim.output.provenance import source_digest

    other = tmp_path / "other-qfree"
    for package in ("planner", "sim", "scenes"):
        shutil.copytree(ROOT / package, other / package, ignore=shutil.ignore_patterns("__pycache__"))
    with open(other / "sim" / "limits.py", "a") as f:
        f.write("\n# another qfree\n")
    with LocalCluster(n_workers=0, dashboard_address=None, scheduler_port=0) as cluster:
        address = cluster.scheduler_address
        env = {**os.environ, "PYTHONPATH": str(other)}
        cmd = [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1"]
        worker = subprocess.Popen([*cmd, "--no-dashboard"], env=env, cwd=tmp_path, stderr=subprocess.DEVNULL)
        try:
            with Client(address) as client:
                client.wait_for_workers(1, timeout=60)
                (theirs,) = client.run(source_digest).values()  # pickled by name: the copy's
            code = main([*SMALL, "--no-video", "--out", str(tmp_path / "o"), "--cluster", address])
        finally:
            worker.terminate()
            worker.wait(30)
    assert theirs != source_digest()  # the worker really imported the other copy
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert re.fullmatch(
        rf"error: qfree compare: --cluster: worker tcp://\S+ runs qfree \S+ \(source {theirs}\), this "
        rf"machine qfree \S+ \(source {source_digest()}\): install the same wheel on every worker "
        r"\(README: Sweeps\)",
        err[0],
    ), err[0]
    assert not any(p.is_file() for p in (tmp_path / "o").rglob("*"))  # nothing written


def test_version_names_the_distribution_the_commit_and_the_source(capsys):
    import importlib.metadata
    import re

    from sim.output.provenance import commit, source_digest, versions

    version = importlib.metadata.version("qfree")
    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0
    line = capsys.readouterr().out.strip()
    where = f"commit {commit()}" if commit() else "not a git checkout"
    assert line == f"qfree {version} ({where}; source {source_digest()})"
    assert re.fullmatch(r"[0-9a-f]{16}", source_digest())
    v = versions()
    assert (v["qfree"], v["commit"], v["source"]) == (version, commit(), source_digest())
