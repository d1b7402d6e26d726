"""Every package of the source tree is installed: a subpackage missing from the build fails here."""

import importlib
import pkgutil

import planner
import sim
from tests.helpers import ROOT


def test_every_source_package_is_importable_from_the_installed_tree():
    for top in ("planner", "sim"):
        for init in sorted((ROOT / top).rglob("__init__.py")):
            name = ".".join(init.parent.relative_to(ROOT).parts)
            assert importlib.import_module(name) is not None, name
    found = {
        m.name for pkg in (planner, sim) for m in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + ".")
    }
    assert {"planner.visibility.sweep", "sim.agents.hybrid", "sim.episode.loop"} <= found
