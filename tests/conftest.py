"""The fixtures every test may use: the command line as a subprocess (``run_cli``, running; ``cli``, run to
completion) and one episode's CSV row (``one_row``, the kinematic world by default). The helpers behind
them are in :mod:`tests.helpers`."""

import pytest

from tests import helpers


@pytest.fixture
def run_cli():
    """``run_cli(*args, cwd=None)``: ``python -m sim.cli ARGS`` as a ``subprocess.Popen`` (text pipes)."""
    return helpers.run_cli


@pytest.fixture
def cli():
    """``cli(*args, cwd=None)``: ``python -m sim.cli ARGS`` run to completion (a ``CompletedProcess``)."""
    return helpers.cli


@pytest.fixture
def one_row():
    """``one_row(agent, scene, family="test", seed=0, backend="kinematic", **options)``: an episode's row."""
    return helpers.one_row
