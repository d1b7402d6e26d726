"""Where a scene's moving obstacles are at a time: their polygons and edges, for the backends."""

from __future__ import annotations

import numpy as np
from shapely.geometry import Polygon

from planner.scene import Obstacle, Scene


class Movers:
    """The moving obstacles of one scene (:class:`planner.scene.Motion`)."""

    def __init__(self, scene: Scene) -> None:
        self.obstacles: list[Obstacle] = [o for o in scene.obstacles if o.motion is not None]
        rings = [np.asarray(o.vertices, float) for o in self.obstacles]
        self._edges = [np.column_stack([r, np.roll(r, -1, axis=0)]) for r in rings]
        """Each obstacle's edges ``[ax, ay, bx, by]`` where its polygon is given (t = 0's offset is 0)."""

    def __bool__(self) -> bool:
        return bool(self.obstacles)

    def offsets(self, t: float) -> np.ndarray:
        """Each obstacle's translation at time ``t``, shape (m, 2) [m]."""
        if not self.obstacles:
            return np.zeros((0, 2))
        return np.array([o.motion.offset(float(t)) for o in self.obstacles])  # type: ignore[union-attr]

    def edges(self, t: float, shift=(0.0, 0.0)) -> np.ndarray:
        """Every moving edge at time ``t`` (rows ``[ax, ay, bx, by]``), moved by ``shift`` (to another
        frame)."""
        if not self.obstacles:
            return np.zeros((0, 4))
        out = []
        for e, (dx, dy) in zip(self._edges, self.offsets(t), strict=True):
            d = np.array([dx + shift[0], dy + shift[1], dx + shift[0], dy + shift[1]])
            out.append(e + d)
        return np.vstack(out)

    def polygons(self, t: float) -> list[Polygon]:
        return [o.polygon_at(t) for o in self.obstacles]
