"""What many tests share: the repository's root, the command line run as a user runs it (a subprocess), and
the checks on its one-line errors and its files."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
"""The repository's root."""


def _default_sigint() -> None:
    # a test suite started in the background (``cmd &``) inherits SIGINT ignored, and Python then installs no
    # KeyboardInterrupt handler: give the command the default disposition a user's terminal gives it
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def run_cli(*args, cwd=None, env=None, **kw):
    """``qfree *args`` in a subprocess; ``env``: variables added to this process's."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), **(env or {})}
    return subprocess.Popen(
        [sys.executable, "-m", "sim.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=cwd or ROOT,
        env=env,
        preexec_fn=_default_sigint,
        **kw,
    )


def files_under(folder: Path) -> set[Path]:
    return {p.resolve() for p in folder.rglob("*") if p.is_file()}


def one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert lines[0].isprintable(), err
    return lines[0]


def cli(*args, cwd=None, timeout: float = 300) -> subprocess.CompletedProcess:
    """``python -m sim.cli ARGS``, run to completion (text output captured)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-m", "sim.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd or ROOT,
        env=env,
        timeout=timeout,
    )


def one_row(
    agent: str, scene, family: str = "test", seed: int = 0, backend: str = "kinematic", **options
) -> dict:
    """One episode's CSV row, as ``qfree compare`` makes it (:func:`sim.experiments.rows.job`'s arguments;
    the kinematic world unless ``backend`` says otherwise)."""
    from sim.experiments.rows import episode_row, job  # at use: the CLI helpers import no simulator

    return episode_row(job(agent, scene, family, seed, backend, **options))


def rows_in(path: Path) -> int:
    """Rows of a CSV log so far (0 before it exists)."""
    try:
        return max(0, path.read_text().count("\n") - 1)
    except FileNotFoundError:
        return 0


def wait_rows(path: Path, n: int, p: subprocess.Popen, timeout: float = 120) -> None:
    """Wait until the sweep ``p`` has logged ``n`` rows in ``path`` (it must still be running)."""
    import time

    deadline = time.time() + timeout
    while rows_in(path) < n:
        assert p.poll() is None, p.communicate()
        assert time.time() < deadline, "the sweep wrote too few rows in time"
        time.sleep(0.05)


def interrupt(p: subprocess.Popen, group: bool = False) -> None:
    """Ctrl-C a running sweep (SIGINT to it, or to its whole process group as a terminal sends it): it exits
    130 with one line and no traceback, and leaves no worker behind."""
    import psutil

    workers = psutil.Process(p.pid).children()
    if group:
        os.killpg(p.pid, signal.SIGINT)
    else:
        p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    _, alive = psutil.wait_procs(workers, timeout=10)
    assert not alive


class Ram:
    """An agent of the bare protocol that drives straight ahead at full speed, whatever it senses (register it
    to have a collision)."""

    def __init__(self, cfg):
        from sim.constants import Outcome

        self.status, self.hits, self.walked = Outcome.RUNNING, [], []

    def reset(self, obs, given):
        pass

    def act(self, obs):
        import numpy as np

        return np.array([1.0, 0.0], np.float32)
