"""The README says what the program does: every Python block runs and prints what the README shows after
it, and the counts of things in the repository it quotes (bundled scenes, agents, tests) are the counts here
(the documentation site's pages: tests/test_docs.py)."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest

from tests.helpers import ROOT

README = ROOT / "README.md"
FENCE = re.compile(r"^```(\w*)\n(.*?)^```[ \t]*$", re.S | re.M)


def blocks(text: str) -> list[tuple[str, str, int]]:
    """The fenced blocks of a markdown text: (info string, content, line of the opening fence)."""
    return [(m.group(1), m.group(2), text.count("\n", 0, m.start()) + 1) for m in FENCE.finditer(text)]


def examples(text: str) -> list[tuple[int, str, str | None]]:
    """Each Python block that is not a test file (``# test_...``): (line, code, the output the ``text`` block
    right after it shows, or None)."""
    found = blocks(text)
    out = []
    for k, (info, code, line) in enumerate(found):
        if info == "python" and not code.startswith("# test_"):
            after = found[k + 1] if k + 1 < len(found) else None
            out.append((line, code, after[1] if after and after[0] == "text" else None))
    return out


EXAMPLES = examples(README.read_text(encoding="utf-8"))


def test_the_readme_has_examples_with_output():
    assert EXAMPLES and any(expected is not None for *_, expected in EXAMPLES)


@pytest.mark.parametrize("line,code,expected", EXAMPLES, ids=[f"README.md:{e[0]}" for e in EXAMPLES])
def test_a_readme_example_prints_what_the_readme_shows(tmp_path, line, code, expected):
    check_example(f"README.md:{line}", code, expected, tmp_path)


def check_example(where: str, code: str, expected: str | None, folder) -> None:
    """Run a page's Python block in a fresh interpreter in ``folder``; it must succeed and, where the page
    shows its output, print exactly that."""
    env = {k: v for k, v in os.environ.items() if k != "PYTEST_ADDOPTS"} | {"PYTHONPATH": str(ROOT)}
    p = subprocess.run(
        [sys.executable, "-c", code], cwd=folder, env=env, capture_output=True, text=True, timeout=600
    )
    assert p.returncode == 0, f"{where}: the example failed:\n{p.stderr}"
    if expected is not None:
        assert p.stdout == expected, f"{where}: it printed\n{p.stdout}\nthe page shows\n{expected}"


def test_the_bundled_scenes_are_those_the_readme_counts_and_names():
    from planner.scene import bundled_scene_names

    text = README.read_text(encoding="utf-8")
    m = re.search(r"^Bundled \((\d+)\): (.*?)\n\n", text, re.S | re.M)
    assert m, "the README's list of bundled scenes is missing"
    names = bundled_scene_names()
    assert int(m.group(1)) == len(names)
    assert sorted(set(re.findall(r"`(\w+)`", m.group(2)))) == names


def test_the_commands_table_lists_every_agent():
    from sim.agents import AGENTS

    reference = (ROOT / "docs" / "reference" / "cli.md").read_text(encoding="utf-8")
    m = re.search(r"`qfree compare --agents ([\w,]+) ", reference)
    assert m and sorted(m.group(1).split(",")) == sorted(AGENTS)
    text = README.read_text(encoding="utf-8")
    m = re.search(r"`qfree run SCENE \[--agent ([\w\\|]+)\]", text)
    assert m and sorted(m.group(1).split("\\|")) == sorted(AGENTS)


def test_the_readme_counts_the_tests_the_default_suite_collects():
    text = README.read_text(encoding="utf-8")
    m = re.search(r"runs the default test suite \((\d+) tests", text)
    assert m, "the README's count of tests is missing"
    env = {k: v for k, v in os.environ.items() if k != "PYTEST_ADDOPTS"} | {"PYTHONPATH": str(ROOT)}
    p = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider"],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    counted = re.search(r"^(\d+)(?:/\d+)? tests? collected", p.stdout, re.M)
    assert counted, p.stdout[-2000:]
    assert int(m.group(1)) == int(counted.group(1)), "update the README's count of tests"


def test_no_install_line_names_a_package_that_resolves_to_another_project():
    """The name qfree on the public package index is another project: every ``pip install`` the README, a
    docstring or an error message shows installs this one (from its folder, a wheel built from it, or a
    VCS URL), never the bare name."""
    texts = {"README.md": README.read_text(encoding="utf-8")}
    for path in [*(ROOT / "sim").rglob("*.py"), *(ROOT / "planner").rglob("*.py")]:
        texts[path.relative_to(ROOT).as_posix()] = path.read_text(encoding="utf-8")
    from tests.sim.test_cli import _options

    texts["--help"] = "\n".join(action.help or "" for _, action in _options())
    lines = 0
    for where, text in texts.items():
        for m in re.finditer(r"pip install ([^\n`]*)", text):
            lines += 1
            targets = [t.strip("\"'\\") for t in m.group(1).split() if not t.startswith("-")]
            assert targets, (where, m.group(0))
            for t in targets:
                if t.startswith(("&&", "#")) or t in ("&&",):
                    break
                package = re.split(r"[\[<>=]", t)[0]
                assert package not in ("qfree", "planner", "sim"), (where, m.group(0))
    assert lines >= 4
