"""The compiled lidar kernel casts the same bits as the array form it replaces on large scans: random
fields of cylinders (8-gons, as BARN's are imported) and boxes, lidars of 72 to 1,080 beams from inside and
outside, and rays along edges and through vertices; and, since the kernel tests a ray only against the edges
whose angle at the origin holds its bearing, origins where that angle is hardest to bound: on a vertex, on
an edge, on an edge's line, a hair off it, and edges of no length."""

from __future__ import annotations

import numpy as np
import pytest

from sim.world import _lidar_kernel
from sim.world.lidar import COMPILED_FROM, cast_along, cast_arrays


def _field(rng, count: int) -> np.ndarray:
    rows = []
    for _ in range(count):
        cx, cy = rng.uniform(-5, 5, 2)
        if rng.random() < 0.7:  # a cylinder's 8-gon
            a = np.linspace(0, 2 * np.pi, 9)[:-1] + np.pi / 8
            ring = np.column_stack([cx + 0.081 * np.cos(a), cy + 0.081 * np.sin(a)])
        else:  # an axis-aligned box: rays along its edges from the grid's points
            w, h = rng.uniform(0.1, 1.0, 2)
            ring = np.array([[cx, cy], [cx + w, cy], [cx + w, cy + h], [cx, cy + h]])
        rows += [(*ring[i], *ring[(i + 1) % len(ring)]) for i in range(len(ring))]
    return np.array(rows, float)


@pytest.mark.parametrize("seed", range(6))
def test_the_kernel_casts_the_array_forms_bits(seed):
    rng = np.random.default_rng(seed)
    edges = _field(rng, 200)
    for beams in (72, 360, 720, 1080):
        for _ in range(5):
            origin = rng.uniform(-6, 6, 2)
            if rng.random() < 0.3:
                origin = np.round(origin, 1)  # on the boxes' grid: rays along edges, through corners
            angles = rng.uniform(-np.pi, np.pi) + np.linspace(-2.356, 2.356, beams)
            c, s = np.cos(angles), np.sin(angles)
            want = cast_arrays(origin, c, s, 30.0, edges)
            got = _lidar_kernel.cast(float(origin[0]), float(origin[1]), c, s, 30.0, edges)
            assert np.array_equal(got, want)
            assert np.array_equal(cast_along(origin, c, s, 30.0, edges), want)
    assert 720 * len(edges) >= COMPILED_FROM  # the large scans went through the kernel


@pytest.mark.parametrize("seed", range(4))
def test_origins_on_and_beside_edges_cast_the_array_forms_bits(seed):
    rng = np.random.default_rng(100 + seed)
    edges = _field(rng, 120)
    edges = np.vstack([edges, [[1.0, 1.0, 1.0, 1.0], [-2.0, 3.0, -2.0, 3.0]]])  # two edges of no length
    for _ in range(40):
        ax, ay, bx, by = edges[rng.integers(len(edges) - 2)]
        u = rng.choice([0.0, 1.0, 0.5, rng.uniform(), -0.7, 1.9])  # a vertex, on the edge, on its line
        off = rng.choice([0.0, 1e-12, 1e-9, 1e-7, 1e-6, 1e-5, 1e-3])  # a hair beside the line
        n = np.array([-(by - ay), bx - ax]) / max(np.hypot(bx - ax, by - ay), 1e-300)
        origin = np.array([ax + u * (bx - ax), ay + u * (by - ay)]) + off * n
        angles = np.linspace(-np.pi, np.pi, 720, endpoint=False) + rng.uniform(0, 0.01)
        if rng.random() < 0.5:  # a ray exactly along the edge and through its ends
            angles[:3] = [
                np.arctan2(by - ay, bx - ax),
                np.arctan2(ay - origin[1], ax - origin[0]),
                np.arctan2(by - origin[1], bx - origin[0]),
            ]
        c, s = np.cos(angles), np.sin(angles)
        want = cast_arrays(origin, c, s, 30.0, edges)
        got = _lidar_kernel.cast(float(origin[0]), float(origin[1]), c, s, 30.0, edges)
        assert np.array_equal(got, want)
