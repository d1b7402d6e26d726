"""A scene's obstacles as an occupancy grid, and as a ROS ``map_server`` map (a YAML file and a PGM image).

A cell is occupied when an obstacle's interior meets the cell's (an obstacle that only touches a cell's edge
leaves it free), so the occupied cells cover every obstacle: the grid never has less obstacle than the scene,
and no occupied cell lies farther than a cell's diagonal (``resolution * sqrt(2)``) from one. The grid spans
the scene's bounds from their lower-left corner, ``ceil(width / resolution)`` by ``ceil(height /
resolution)`` cells (the last column and row may reach past the bounds by less than a cell). O(cells log
obstacles): one R-tree query of every cell's square.

The map is what Nav2's ``map_saver`` writes in trinary mode: a binary PGM (``P5``) whose top row is the map's
far edge, 0 for an occupied cell and 254 for a free one (no cell is unknown: the scene says what is where),
and a YAML with ``image``, ``mode: trinary``, ``resolution``, ``origin`` (the lower-left corner, yaw 0),
``negate: 0``, ``occupied_thresh: 0.65`` and ``free_thresh: 0.25`` (map_saver's defaults).
:func:`planner.importers.rosmap.read_ros_map` reads it back cell for cell.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import shapely

from planner.scene import Scene

MAX_CELLS = 25_000_000
"""The most cells a grid may have (as many as the importer reads: 5000 x 5000) [-]."""
OCCUPIED_THRESH = 0.65
FREE_THRESH = 0.25


def grid_shape(bounds, resolution: float) -> tuple[int, int]:
    """(rows, columns) of the grid over ``bounds`` at ``resolution`` [-]; ``ValueError`` when the resolution
    is not a positive finite number or the grid would have more than :data:`MAX_CELLS` cells."""
    if not (isinstance(resolution, int | float) and math.isfinite(resolution) and resolution > 0):
        raise ValueError(f"resolution: a finite number above 0 [m/cell], got {resolution!r}")
    xmin, ymin, xmax, ymax = bounds
    cols = max(1, math.ceil((xmax - xmin) / resolution - 1e-9))
    rows = max(1, math.ceil((ymax - ymin) / resolution - 1e-9))
    if rows * cols > MAX_CELLS:
        raise ValueError(
            f"resolution: {resolution:g} m makes {cols} x {rows} cells over the scene's bounds; at most "
            f"{MAX_CELLS:,} (a coarser resolution)"
        )
    return rows, cols


def occupancy(scene: Scene, resolution: float, moving: bool = False, mapped: bool = False) -> np.ndarray:
    """The scene's occupancy grid: ``cells[i, j]`` (row i from the bottom, column j from the left) is True
    where an obstacle's interior meets the cell's. ``moving``: the moving obstacles too, where they are at
    t = 0; ``mapped``: only the obstacles the scene's map holds (``in_map``), else those of its world."""
    rows, cols = grid_shape(scene.bounds, resolution)
    polys = [
        o.polygon
        for o in scene.obstacles
        if (o.in_map if mapped else o.in_world) and (moving or o.motion is None)
    ]
    cells = np.zeros((rows, cols), bool)
    if not polys:
        return cells
    x0, y0 = scene.bounds[0], scene.bounds[1]
    jj, ii = np.meshgrid(np.arange(cols), np.arange(rows))
    jj, ii = jj.ravel(), ii.ravel()
    squares = shapely.box(
        x0 + jj * resolution, y0 + ii * resolution, x0 + (jj + 1) * resolution, y0 + (ii + 1) * resolution
    )
    tree = shapely.STRtree(polys)
    cell, poly = tree.query(squares, predicate="intersects")
    inside = ~shapely.touches(squares[cell], np.asarray(polys, dtype=object)[poly])
    cells[ii[cell[inside]], jj[cell[inside]]] = True
    return cells


def pgm_bytes(cells: np.ndarray) -> bytes:
    """A binary PGM of the grid in trinary shades: 0 occupied, 254 free; its top row the grid's last."""
    rows, cols = cells.shape
    image = np.where(cells[::-1], 0, 254).astype(np.uint8)
    return f"P5\n{cols} {rows}\n255\n".encode() + image.tobytes()


def map_yaml(image: str, resolution: float, origin: tuple[float, float]) -> str:
    """The map's YAML, as ``map_saver`` writes it (the image's name relative to the YAML's folder)."""
    return (
        f"image: {image}\n"
        "mode: trinary\n"
        f"resolution: {resolution!r}\n"
        f"origin: [{float(origin[0])!r}, {float(origin[1])!r}, 0.0]\n"
        "negate: 0\n"
        f"occupied_thresh: {OCCUPIED_THRESH}\n"
        f"free_thresh: {FREE_THRESH}\n"
    )


def ros_map_files(scene: Scene, yaml_path: Path, resolution: float) -> dict[Path, bytes]:
    """The map's two files, by path: the YAML at ``yaml_path`` and the PGM beside it (the same stem)."""
    cells = occupancy(scene, resolution)
    pgm = yaml_path.with_suffix(".pgm")
    text = map_yaml(pgm.name, resolution, scene.bounds[:2])
    return {pgm: pgm_bytes(cells), yaml_path: text.encode()}
