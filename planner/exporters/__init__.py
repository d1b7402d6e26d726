"""A scene out to other tools: a ROS ``map_server`` map (:mod:`~planner.exporters.rosmap`) and a Gazebo SDF
world (:mod:`~planner.exporters.sdf`), each read back by qfree's importers (:mod:`planner.importers`); and the
arena's walls as the simulator builds them (:func:`wall_rings`), which the SDF world and a run's ROS 2 bag
draw."""

from __future__ import annotations

import numpy as np


def wall_rings(bounds, thickness: float) -> dict[str, np.ndarray]:
    """The arena's four walls outside ``bounds``, ``thickness`` thick, by name (``wall_south``,
    ``wall_north``, ``wall_west``, ``wall_east``, as PyBullet names them), each a counter-clockwise
    rectangle whose corners are the bounds' own numbers (its inner face lies on the bounds exactly) [m]."""
    xmin, ymin, xmax, ymax = bounds
    t = thickness
    boxes = {
        "wall_south": (xmin - t, ymin - t, xmax + t, ymin),
        "wall_north": (xmin - t, ymax, xmax + t, ymax + t),
        "wall_west": (xmin - t, ymin, xmin, ymax),
        "wall_east": (xmax, ymin, xmax + t, ymax),
    }
    return {
        name: np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], float)
        for name, (x0, y0, x1, y1) in boxes.items()
    }
