"""The tutorials' shell commands, as written, each from a fresh folder outside the repository: every
``qfree`` line exits as its comment says ("exit N"; 0 when it says none), with qfree as installed. The lines
that are not ``qfree`` commands are the install lines and the pytest step, which other tests run as
written (tests/sim/test_api.py runs the regression tutorial's test file in a fresh project)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TUTORIALS = sorted((ROOT / "docs" / "tutorial").glob("*.md"))
FENCE = re.compile(r"^```bash\n(.*?)^```", re.S | re.M)
OTHERS = (
    "python3 -m venv .venv && . .venv/bin/activate && pip install . && qfree run u_trap",
    "pip install pytest && python -m pytest test_scenes.py",
)
"""The lines run elsewhere: the install (every test runs with qfree installed; the README's and this first
``qfree run u_trap`` are the same run as the tutorial's first command below) and the pytest step."""


def commands(page: Path) -> list[tuple[str, int]]:
    """The page's shell lines, continuation lines joined: (command, expected exit code)."""
    out = []
    for block in FENCE.findall(page.read_text(encoding="utf-8")):
        for line in block.replace("\\\n", " ").splitlines():
            command, _, comment = line.partition("#")
            command = " ".join(command.split())
            if not command:
                continue
            said = re.search(r"\bexit (\d+)\b", comment)
            out.append((command, int(said.group(1)) if said else 0))
    return out


CASES = [(page.stem, command, code) for page in TUTORIALS for command, code in commands(page)]


def test_every_tutorial_line_is_a_qfree_command_or_run_elsewhere():
    assert {page.stem for page in TUTORIALS} == {"first-run", "first-comparison", "first-regression-test"}
    others = [command for _, command, _ in CASES if not command.startswith("qfree ")]
    assert sorted(others) == sorted(OTHERS)
    assert any(
        command == "qfree run u_trap" or command.endswith("&& qfree run u_trap") for _, command, _ in CASES
    )


RUN = [c for c in CASES if c[1].startswith("qfree ")] + [("first-run", "qfree run u_trap", 0)]


@pytest.mark.parametrize("page,command,code", RUN, ids=[f"{p}: {c}" for p, c, _ in RUN])
def test_a_tutorial_command_exits_as_the_page_says_in_a_fresh_folder(tmp_path, page, command, code):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTEST_ADDOPTS")}
    args = command.split()[1:]
    p = subprocess.run(
        [sys.executable, "-m", "sim.cli", *args],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert p.returncode == code, f"{command}: exit {p.returncode}\n{p.stdout[-2000:]}\n{p.stderr[-2000:]}"
    if args[0] == "run":
        assert p.stdout.splitlines()[-1].split()[0] in ("PASS", "FAIL", "NO")
        written = list((tmp_path / "runs").rglob("*.json"))
        assert len(written) == 1 and written[0].parent.parent.name == args[1]
    if args[0] == "check":  # every bundled scene ends as it expects, the unreachable ones with no path
        lines = p.stdout.splitlines()
        expecting = {line.split()[1] for line in lines if "no path, as the scene expects: " in line}
        assert expecting == {"narrow_passage", "enclosed_goal"}
        assert len(lines) == 15 and all(line.startswith("PASS ") for line in lines), p.stdout
        assert 'failures="0"' in (tmp_path / "qfree-check.xml").read_text()
