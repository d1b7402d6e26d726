"""qfree's pytest plugin (the ``pytest11`` entry point ``qfree``; disable with ``-p no:qfree``).

While a test runs, :func:`sim.assert_q_free` saves each run's MP4, PNG and JSON in a fresh folder under the
temporary folder of pytest's run (``--basetemp``; pytest keeps the last three runs'), named for the test.
The ``q_free`` fixture is :func:`sim.assert_q_free` with the files saved under the test's ``tmp_path``.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from sim.output import files


@pytest.fixture(autouse=True)
def _qfree_test_folder(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[None]:
    """Tell :func:`sim.assert_q_free` where this test's runs go (a folder is made only when one runs)."""
    test = re.sub(r"[^A-Za-z0-9_-]+", "_", request.node.name)[:40] or "test"

    def folder(scene: str) -> Path:
        return tmp_path_factory.mktemp(f"{test}-{scene[:40]}", numbered=True)

    files.test_folder = folder
    try:
        yield
    finally:
        files.test_folder = None


@pytest.fixture
def q_free(tmp_path: Path) -> Callable:
    """``q_free(scene, **options)``: :func:`sim.assert_q_free` saving its files under ``tmp_path``/<scene>."""
    import sim.api  # when a test asks for it: the plugin loads with every pytest run

    def check(scene, **options):
        __tracebackhide__ = True  # pytest shows the test's line, not this one
        world = sim.api.as_scene(scene)
        options.setdefault("out", tmp_path / world.name)
        return sim.api.assert_q_free(world, **options)

    return check
