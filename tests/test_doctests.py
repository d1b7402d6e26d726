"""The planner's docstring examples run as tests (against the installed package, not the source tree)."""

import doctest
import importlib
import pkgutil

import pytest

import planner

MODULES = sorted(m.name for m in pkgutil.walk_packages(planner.__path__, "planner."))


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    failures, _ = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert failures == 0


def test_examples_exist():
    found = sum(doctest.testmod(importlib.import_module(n)).attempted for n in MODULES)
    assert found >= 3
