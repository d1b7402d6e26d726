"""Long commands on a terminal show progress (tqdm), and print nothing extra when stderr is not a terminal:
``qfree run`` (simulated time against the episode's limit), ``qfree check`` (scenes done, with the time
left); ``qfree compare`` and ``architectures`` are covered in test_sweep."""

from __future__ import annotations

import fcntl
import os
import pty
import select
import struct
import subprocess
import sys
import termios
from pathlib import Path

import pytest

from tests.helpers import ROOT


def on_a_terminal(args: list[str], cwd: Path, columns: int = 0, rows: int = 0) -> tuple[int, str, str]:
    """Run ``qfree ARGS`` with stderr on a pseudo-terminal of the given size (0: unsized, as a harness gives);
    returns (exit code, what the terminal showed, stdout)."""
    master, slave = pty.openpty()
    if columns or rows:
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", rows, columns, 0, 0))
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.Popen(
        [sys.executable, "-m", "sim.cli", *args], stdout=subprocess.PIPE, stderr=slave, cwd=cwd, env=env
    )
    os.close(slave)
    shown = b""
    while True:
        ready, _, _ = select.select([master], [], [], 0.5)
        if ready:
            try:
                data = os.read(master, 65536)
            except OSError:  # the other end closed
                break
            if not data:
                break
            shown += data
        elif p.poll() is not None:
            break
    os.close(master)
    out = p.stdout.read().decode()
    return p.wait(), shown.decode(errors="replace"), out


@pytest.mark.parametrize("size", [(0, 0), (120, 40)], ids=["unsized", "120x40"])
def test_a_long_run_shows_simulated_time_against_its_limit_on_a_terminal(tmp_path, size):
    args = ["run", "u_trap", "--agent", "vfh", "--no-video", "--max-time", "20", "--out", str(tmp_path)]
    code, shown, out = on_a_terminal(args, tmp_path, *size)
    assert code == 4  # vfh does not get round the U in 20 s
    frames = shown.split("\r")
    assert any(f.startswith("u_trap [vfh]: ") and "/20 s simulated |" in f and " left" in f for f in frames)
    assert any("u_trap [vfh]: 1" in f for f in frames)  # it moved on while the episode ran
    assert shown.endswith(f"wrote u_trap.json, u_trap.png in {tmp_path}\r\n")
    assert out.startswith("FAIL u_trap vfh: did not reach the goal: timeout at t=20.0 s")


def test_without_a_terminal_a_run_prints_only_its_own_lines(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    args = ["run", "u_trap", "--agent", "vfh", "--no-video", "--max-time", "20", "--out", str(tmp_path)]
    p = subprocess.run([sys.executable, "-m", "sim.cli", *args], capture_output=True, text=True, env=env)
    assert p.returncode == 4
    assert p.stderr == f"wrote u_trap.json, u_trap.png in {tmp_path}\n"


def test_check_shows_the_scenes_done_and_the_time_left_on_a_terminal(tmp_path):
    code, shown, out = on_a_terminal(["check", "u_trap", "doorway", "--max-time", "3"], tmp_path)
    assert code == 4
    assert any(f.startswith("scenes: 2/2 done, failed 2 |") and " left, " in f for f in shown.split("\r"))
    assert out.splitlines()[0].startswith("FAIL u_trap planned: did not reach the goal: timeout")
    assert len(out.splitlines()) == 2  # one line a scene on stdout, the bar on stderr
