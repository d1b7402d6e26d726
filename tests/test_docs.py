"""The documentation site says what the code does: it builds with warnings as errors, its Python reference
lists every public name of ``planner`` and ``sim``, every command has its ``--help`` there, every Python block
of its pages runs and prints what the page shows after it, and its layout table names every module."""

from __future__ import annotations

import ast
import importlib.util
import os
import re
import subprocess
import sys
import zlib

import pytest

from tests.helpers import ROOT
from tests.test_readme import check_example, examples

DOCS = ROOT / "docs"
PAGES = sorted(DOCS.rglob("*.md"))
NEEDS = re.compile(r"^# needs: ([\w.]+)\n")


def _examples():
    found = []
    for page in PAGES:
        for line, code, expected in examples(page.read_text(encoding="utf-8")):
            found.append((f"{page.relative_to(ROOT).as_posix()}:{line}", code, expected))
    return found


EXAMPLES = _examples()


def test_the_pages_have_examples_with_output():
    assert len(EXAMPLES) >= 4 and sum(expected is not None for *_, expected in EXAMPLES) >= 3


@pytest.mark.parametrize("where,code,expected", EXAMPLES, ids=[e[0] for e in EXAMPLES])
def test_a_python_block_of_the_docs_prints_what_the_page_shows(tmp_path, where, code, expected):
    needs = NEEDS.match(code)
    if needs and importlib.util.find_spec(needs.group(1)) is None:
        pytest.skip(f"{where} needs {needs.group(1)}, which is not installed (not one of qfree's extras)")
    check_example(where, code, expected, tmp_path)


def _modules(package: str) -> list[str]:
    out = []
    for path in sorted((ROOT / package).rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__main__":
            continue
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out.append(".".join(parts))
    return out


def public_names(module: str) -> set[str]:
    """What a module makes public: its ``__all__``, or else what it defines at top level (functions, classes,
    assigned names) without a leading underscore, read from its source (no import)."""
    spec = importlib.util.find_spec(module)
    assert spec and spec.origin
    tree = ast.parse(open(spec.origin, encoding="utf-8").read())
    names: set[str] = set()
    for node in tree.body:
        targets = []
        if isinstance(node, ast.Assign):
            targets = [t.id for t in node.targets if isinstance(t, ast.Name)]
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            targets = [node.target.id]
        if "__all__" in targets:
            return set(ast.literal_eval(node.value))
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            names.add(node.name)
        names.update(targets)
    return {n for n in names if not n.startswith("_")}


def _inventory(site) -> set[str]:
    data = (site / "objects.inv").read_bytes()
    header = data.split(b"\n", 4)
    assert header[0].startswith(b"# Sphinx inventory version 2"), header[0]
    return {line.split(" ", 1)[0] for line in zlib.decompress(header[4]).decode().splitlines()}


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The site, built as CI builds it: ``mkdocs build --strict`` (a warning is an error)."""
    if importlib.util.find_spec("mkdocs") is None:
        pytest.fail('mkdocs is missing: pip install ".[test]" installs it (the docs extra)')
    out = tmp_path_factory.mktemp("site")
    env = {k: v for k, v in os.environ.items() if k != "PYTEST_ADDOPTS"} | {"NO_MKDOCS_2_WARNING": "1"}
    p = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(out)],  # not -q: it hides warnings
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert p.returncode == 0, p.stderr[-4000:]
    return out


def test_the_site_builds_strictly_and_its_reference_lists_every_public_name(site):
    names = _inventory(site)
    missing = [
        f"{module}.{name}"
        for package in ("planner", "sim")
        for module in _modules(package)
        for name in sorted(public_names(module))
        if f"{module}.{name}" not in names
    ]
    assert missing == [], "public names the reference does not list"
    assert {m for p in ("planner", "sim") for m in _modules(p)} <= names


def test_the_site_holds_only_the_site(site):
    """The build's own helpers (the hooks, the doctest extension) stay in docs/, out of the site."""
    assert sorted(p.name for p in site.rglob("*.py")) == []
    assert (site / "glossary" / "index.html").exists() and (site / "run_rooms_doors.gif").exists()


def test_the_cli_reference_holds_every_commands_help(site):
    import argparse

    from sim.cli import build_parser

    page = (site / "reference" / "cli" / "index.html").read_text(encoding="utf-8")
    commands = []
    for action in build_parser()._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                commands.append(name)
                for inner in sub._actions:
                    if isinstance(inner, argparse._SubParsersAction):
                        commands.extend(f"{name} {n}" for n in inner.choices)
    assert len(commands) >= 10
    for command in commands:
        assert f"usage: qfree {command}" in page, command


def test_the_layering_table_names_every_module_of_sim():
    text = (DOCS / "development.md").read_text(encoding="utf-8")
    table = text[text.index("| room | modules | what |") :]
    table = table[: table.index("\n\n")]
    named = set()
    for row in table.splitlines()[2:]:
        cells = row.split("|")
        room = re.findall(r"`(sim/[\w/]*/)`", cells[1])
        for f in re.findall(r"`([\w/]+(?:\.py|/))`", cells[1] + cells[2]):
            named.add((f if f.startswith("sim/") else f"{room[0]}{f}").rstrip("/"))
    modules = {
        p.relative_to(ROOT).as_posix() for p in (ROOT / "sim").rglob("*.py") if p.name != "__init__.py"
    }
    cli = {m for m in modules if m.startswith("sim/cli/")}
    assert "sim/cli" in named  # the command line: one module a command, named in its own docstring
    assert modules - cli - named == set(), "modules the layout table does not name"


def test_the_example_test_file_of_the_docs_is_the_one_the_suite_runs():
    """A ``# test_...`` block is a pytest file, not a script: the tutorial's is the README's, which
    tests/sim/test_api.py runs in a fresh project with qfree installed."""
    from tests.test_readme import README, blocks

    text = README.read_text(encoding="utf-8")
    readme = [code for _, code, _ in blocks(text) if code.startswith("# test_")]
    assert len(readme) == 1
    for page in PAGES:
        for info, code, line in blocks(page.read_text(encoding="utf-8")):
            if info == "python" and code.startswith("# test_"):
                assert code == readme[0], f"{page.relative_to(ROOT)}:{line}"
