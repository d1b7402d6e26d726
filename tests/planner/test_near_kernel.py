"""The edge grid's compiled clearance test gives the vectorised march's answers: on random segments among a
BARN-like field of cylinders (8-gons), with and without skipped edges, segments that touch, cross, run
along and end on edges, at the distances where the answer flips."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from planner.arcs import _grid
from planner.visibility.grid import EdgeGrid


def _field(seed: int):
    rng = np.random.default_rng(seed)
    centres = rng.uniform(0.0, 4.5, (150, 2))
    polys = [shapely.Point(c).buffer(0.075 / np.cos(np.pi / 8), quad_segs=2) for c in centres]
    return _grid(polys, (-0.5, -0.5, 5.0, 5.0), 0.3, 1e-9, reach=0.3)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("within", [0.05, 0.2999])
def test_the_compiled_clearance_test_gives_the_marchs_answers(seed, within):
    bd, grid = _field(seed)
    rng = np.random.default_rng(100 + seed)
    n = 4000
    P = rng.uniform(-0.5, 5.0, (n, 2))
    Q = P + rng.normal(0.0, 1.5, (n, 2)) * rng.uniform(0, 1, (n, 1))
    # segments from edge ends and along edges: the touching cases
    k = rng.integers(0, bd.size, 1000)
    P[:1000], Q[:1000] = bd.A[k], bd.A[k] + rng.normal(0.0, 0.5, (1000, 2))
    P[1000:1300], Q[1000:1300] = bd.A[k[:300]], bd.B[k[:300]]
    skip = np.where(rng.uniform(size=(n, 4)) < 0.5, rng.integers(0, bd.size, (n, 4)), -1)
    skip[:1000, 0] = k
    for s in (None, skip):
        compiled = grid.near(bd, P, Q, within, s)
        assert grid.COMPILED_FROM <= n * bd.size  # the query above runs the kernel
        assert np.array_equal(compiled, grid.near_arrays(bd, P, Q, within, s))
        assert 0.05 < compiled.mean() < 0.95  # both answers are common


def test_small_queries_stay_in_numpy():
    bd, grid = _field(0)
    P, Q = np.array([[0.0, 0.0]]), np.array([[4.0, 4.0]])
    assert 1 * bd.size < EdgeGrid.COMPILED_FROM
    assert np.array_equal(grid.near(bd, P, Q, 0.1), grid.near_arrays(bd, P, Q, 0.1))
