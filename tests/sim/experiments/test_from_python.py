"""The experiments are functions of typed options: ``compare(CompareOptions) -> Sweep`` and
``architectures(Grid, out) -> Criteria`` run from Python without argparse, and give what the command line
writes, byte for byte."""

from __future__ import annotations

import pytest

from planner.errors import UsageError
from sim.cli import main
from sim.constants import Outcome
from sim.experiments.architectures import architectures
from sim.experiments.compare import CompareOptions, compare
from sim.experiments.grid import Grid


def test_compare_from_python_writes_what_the_command_line_writes(tmp_path):
    out = str(tmp_path / "py")  # a str is a path too
    options = CompareOptions.of_family(
        "u-trap", 2, 500, agents=("planned", "bug0"), backend="kinematic", video=False, out=out
    )
    sweep = compare(options)
    argv = ["compare", "--agents", "planned,bug0", "--family", "u-trap", "--episodes", "2", "--seed", "500"]
    assert main([*argv, "--backend", "kinematic", "--no-video", "--out", str(tmp_path / "cli")]) == 0
    for name in ("episodes.csv", "summary.md"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    assert (tmp_path / "py" / "summary.md").read_text() == sweep.summary
    assert [(r["agent"], r["outcome"]) for r in sweep.rows] == [
        ("planned", Outcome.SUCCESS),
        ("bug0", Outcome.LOOP),
    ] * 2
    assert sweep.ran == 4 and sweep.resumed == 0 and sweep.exit_code == 0


def test_compare_options_are_checked_when_built(tmp_path):
    with pytest.raises(UsageError, match="unknown agent 'bug9'"):
        CompareOptions.of_family("u-trap", 1, 0, agents=("bug9",), out=tmp_path)
    with pytest.raises(UsageError, match="bug0 is named twice"):
        CompareOptions.of_family("u-trap", 1, 0, agents=("bug0", "bug0"), out=tmp_path)


def test_architectures_from_python_writes_what_the_command_line_writes(tmp_path):
    grid = Grid(
        families=("u-trap",),
        errors=("", "no_map"),
        knowledge=(),
        ranges=(),
        rays=(),
        bump=False,
        complications=(),
        latencies=(),
        episodes=1,
        backend="kinematic",
        max_time=60.0,
    )
    result = architectures(grid, tmp_path / "py", workers=1)
    argv = ["architectures", "--families", "u-trap", "--errors", "none;no_map", "--knowledge", "none"]
    argv += ["--ranges", "none", "--complications", "none", "--latencies", "none", "--episodes", "1"]
    argv += ["--rays", "none", "--no-bump", "--backend", "kinematic", "--max-time", "60"]
    assert main([*argv, "--workers", "1", "--out", str(tmp_path / "cli")]) == 0
    for name in ("criteria.md", "episodes.csv", "cells.csv"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    assert (tmp_path / "py" / "criteria.md").read_text() == result.table
    assert result.episodes == len(result.rows) == 10 and len(result.cells) == 16  # a reactive agent's
    # episode stands for both map errors: one row, two cells
