"""The planner's docstring examples run as tests (against the installed package, not the source tree)."""

import doctest
import importlib
import pkgutil

import pytest

import planner

MODULES = sorted(m.name for m in pkgutil.walk_packages(planner.__path__, "planner."))
WITH_EXAMPLES = {
    "planner.cspace": 2,
    "planner.errors": 1,
    "planner.generate": 2,
    "planner.plan": 3,
    "planner.scene": 4,
    "planner.tolerance": 2,
    "planner.visibility.predicates": 5,
}
"""Modules whose docstrings hold examples, with how many: a module that loses its examples fails."""


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    failures, attempted = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert failures == 0
    assert attempted >= WITH_EXAMPLES.get(name, 0), f"{name}: {attempted} examples ran"


def test_the_example_list_names_real_modules():
    assert set(WITH_EXAMPLES) <= set(MODULES)
