"""Drawing on the camera's frames (OpenCV): C-obstacles, planned path, robot trail, a text overlay."""

from __future__ import annotations

import cv2
import numpy as np
import shapely

from planner.cspace import configuration_space
from planner.scene import Scene


class Overlay:
    """Precomputes the static drawings in pixel coordinates of one camera."""

    def __init__(self, camera, scene: Scene, waypoints: np.ndarray, draw_path: bool = True) -> None:
        self.camera = camera
        cs = configuration_space(scene)
        ox, oy = cs.origin
        self.c_rings = []
        for poly in shapely.get_parts(cs.c_obstacles):
            for ring in [poly.exterior, *poly.interiors]:
                pts = np.asarray(ring.coords) + (ox, oy)
                self.c_rings.append(self._px(pts))
        arena = np.asarray(cs.arena.exterior.coords) + (ox, oy) if not cs.arena.is_empty else None
        self.arena = None if arena is None else self._px(arena)
        self.path = self._px(waypoints) if draw_path else None
        self.goal = self._px(np.array([scene.goal]))[0]

    def _px(self, pts: np.ndarray) -> np.ndarray:
        return np.round(self.camera.to_pixels(pts) * 4).astype(np.int32)  # 2 fractional bits (shift=2)

    def draw(self, rgb: np.ndarray, rows: list, t: float, v: float, overlap: int, monitor) -> np.ndarray:
        img = rgb  # a fresh frame; colours below are RGB
        aa = cv2.LINE_AA
        cv2.polylines(img, self.c_rings, True, (244, 162, 97), 1, aa, shift=2)
        if self.arena is not None:
            cv2.polylines(img, [self.arena], True, (244, 162, 97), 1, aa, shift=2)
        if self.path is not None:
            cv2.polylines(img, [self.path], False, (214, 40, 40), 2, aa, shift=2)
        if len(rows) > 1:
            trail = self._px(np.array(rows)[:, 1:3])
            cv2.polylines(img, [trail], False, (29, 53, 87), 2, aa, shift=2)
        cv2.drawMarker(
            img, (int(self.goal[0] / 4), int(self.goal[1] / 4)), (255, 200, 0), cv2.MARKER_STAR, 14, 2
        )
        clear = monitor.min_clearance
        clear_txt = "n/a" if not np.isfinite(clear) else f"{clear * 100:.1f} cm"
        text = (
            f"t {t:5.1f} s   v {v:4.2f} m/s   min clearance {clear_txt}   "
            f"contacts {monitor.count}   overlap {overlap}px"
        )
        cv2.rectangle(img, (0, 0), (img.shape[1], 20), (255, 255, 255), -1)
        cv2.putText(img, text, (6, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (20, 20, 20), 1, aa)
        return img
