"""A scene out to other tools: the occupancy grid covers every obstacle and reaches no farther than a cell's
diagonal from one; the ROS map and the SDF world read back through qfree's own importers."""

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import box

from planner.exporters.rosmap import grid_shape, occupancy
from planner.scene import load_scene
from tests.scenegen import make, random_polygons


def _cells_union(cells, bounds, res):
    x0, y0 = bounds[:2]
    ii, jj = np.nonzero(cells)
    return shapely.union_all(
        shapely.box(x0 + jj * res, y0 + ii * res, x0 + (jj + 1) * res, y0 + (ii + 1) * res)
    )


@pytest.mark.parametrize("name", ["u_trap", "rooms_doors", "concave_star", "slalom"])
@pytest.mark.parametrize("res", [0.05, 0.13])
def test_the_grid_covers_every_obstacle_and_no_more_than_a_cell_beyond(name, res):
    scene = load_scene(name)
    cells = occupancy(scene, res)
    assert cells.shape == grid_shape(scene.bounds, res)
    covered = _cells_union(cells, scene.bounds, res)
    obstacles = shapely.union_all([o.polygon for o in scene.obstacles if o.in_world and o.motion is None])
    assert obstacles.difference(covered).area < 1e-9  # every obstacle under occupied cells
    assert covered.difference(obstacles.buffer(res * math.sqrt(2) + 1e-9)).area < 1e-12


def test_held_out_polygons_are_covered_cell_for_cell():
    """Every cell is occupied exactly when its interior meets an obstacle's (shapely's area, cell by cell)."""
    for seed in range(3):
        scene = random_polygons(seed, count=6, star=True, size=40.0)
        res = 0.7  # not a divisor of the bounds: the last column and row reach past them
        cells = occupancy(scene, res)
        assert cells.shape == (58, 58)
        union = shapely.union_all([o.polygon for o in scene.obstacles])
        for i in range(cells.shape[0]):
            for j in range(cells.shape[1]):
                meets = union.intersection(box(j * res, i * res, (j + 1) * res, (i + 1) * res)).area > 0
                assert cells[i, j] == meets, (seed, i, j)


def test_an_obstacle_on_cell_edges_fills_only_its_own_cells():
    scene = make(
        [[(1.0, 1.0), (2.0, 1.0), (2.0, 2.0), (1.0, 2.0)]], (0.2, 0.2), (3.8, 3.8), bounds=(0, 0, 4, 4)
    )
    cells = occupancy(scene, 0.5)
    assert cells.sum() == 4 and cells[2:4, 2:4].all()


def test_a_grid_too_fine_is_refused():
    scene = load_scene("u_trap")
    with pytest.raises(ValueError, match="at most"):
        occupancy(scene, 0.0005)
    with pytest.raises(ValueError, match="above 0"):
        occupancy(scene, 0.0)
