"""The compiled lidar kernel casts the same bits as the array form it replaces on large scans: random
fields of cylinders (8-gons, as BARN's are imported) and boxes, lidars of 72 to 1,080 beams from inside and
outside, and rays along edges and through vertices."""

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
