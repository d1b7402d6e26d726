"""One word per concept: how an episode ends is :class:`sim.constants.Outcome`, never a bare string compared
or assigned in ``sim/``; the constants that name a default live in :mod:`sim.constants`."""

import ast

import pytest

from sim.constants import Outcome
from tests.helpers import ROOT

WORDS = {o.value for o in Outcome}


def bare_outcomes(source: str) -> list[tuple[int, str]]:
    """(line, word) of every outcome word compared as a string (``==``, ``!=``, ``in`` a tuple of them), or
    assigned as one to something named for an outcome, or gathered in a tuple of outcome words alone."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Compare):
            for side in (node.left, *node.comparators):
                items = side.elts if isinstance(side, ast.Tuple | ast.List | ast.Set) else [side]
                found += [
                    (node.lineno, c.value) for c in items if isinstance(c, ast.Constant) and c.value in WORDS
                ]
        elif isinstance(node, ast.Assign):
            named = any("outcome" in ast.unparse(t) for t in node.targets)
            values = node.value.elts if isinstance(node.value, ast.Tuple) else [node.value]
            words = [v.value for v in values if isinstance(v, ast.Constant) and v.value in WORDS]
            only = words and len(words) == len(values)
            if words and (named or only):
                found += [(node.lineno, w) for w in words]
    return found


def test_no_outcome_is_a_bare_string_in_sim():
    found = {
        f"{p.relative_to(ROOT)}:{line}: {word!r}": None
        for p in sorted((ROOT / "sim").rglob("*.py"))
        if p.name != "constants.py"
        for line, word in bare_outcomes(p.read_text())
    }
    assert not found, sorted(found)


@pytest.mark.parametrize(
    "planted",
    [
        'if r["outcome"] == "success":\n    pass\n',
        'ok = row.get("outcome") in ("no_path", "declared_unreachable")\n',
        'self.outcome = "timeout"\n',
        'declared = ("no_path", "declared_unreachable")\n',
    ],
)
def test_the_check_catches_a_planted_bare_outcome(planted):
    assert bare_outcomes(planted)


def test_outcomes_are_the_words_of_every_report_and_csv():
    assert str(Outcome.SUCCESS) == "success" and f"{Outcome.DECLARED_UNREACHABLE}" == "declared_unreachable"
    import json

    assert json.dumps({"outcome": Outcome.LOOP}) == '{"outcome": "loop"}'
