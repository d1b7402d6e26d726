"""Drawing on the camera's frames (OpenCV): C-obstacles, planned path, robot trail, a text overlay."""

from __future__ import annotations

import math

import cv2
import numpy as np
import shapely

from planner.cspace import configuration_space
from planner.scene import Scene


class Overlay:
    """Precomputes the static drawings in pixel coordinates of one camera; draws them and the header line
    (what is running, the time, the speed, the robot's exact clearance now and the least of the frames so
    far, contacts, overlap pixels) on each frame."""

    def __init__(
        self, camera, scene: Scene, waypoints: np.ndarray, draw_path: bool = True, label: str | None = None
    ) -> None:
        self.camera = camera
        self.scene = scene
        self.label = label or scene.name
        """The header's first words: the scene and the agent (``u_trap [bug2]``)."""
        self.least = math.inf
        """The least clearance of the frames drawn so far [m]."""
        self.c_rings = []
        self.arena = None
        if scene.footprint is None:  # a polygon's C-obstacles depend on its heading: none are drawn
            cs = configuration_space(scene)
            ox, oy = cs.origin
            for poly in shapely.get_parts(cs.c_obstacles):
                for ring in [poly.exterior, *poly.interiors]:
                    pts = np.asarray(ring.coords) + (ox, oy)
                    self.c_rings.append(self._px(pts))
            arena = np.asarray(cs.arena.exterior.coords) + (ox, oy) if not cs.arena.is_empty else None
            self.arena = None if arena is None else self._px(arena)
        self.path = self._px(waypoints) if draw_path else None
        self.goal = self._px(np.array([scene.goal]))[0]
        self.start = self._px(np.array([scene.start[:2]]))[0]

    def _px(self, pts: np.ndarray) -> np.ndarray:
        return np.round(self.camera.to_pixels(pts) * 4).astype(np.int32)  # 2 fractional bits (shift=2)

    def clearance(self, pose, t: float) -> float:
        """The robot's exact clearance at ``pose`` (x, y, theta) and time ``t`` (the geometric proof's
        measure, :func:`sim.proofs.clearance.clearances`) [m]; the least so far is kept."""
        from sim.proofs.clearance import clearances

        scene = self.scene
        c = clearances(scene, np.array([pose], float), scene.robot_radius, np.array([t]), scene.footprint)
        self.least = min(self.least, float(c[0]))
        return float(c[0])

    def draw(
        self, rgb: np.ndarray, rows: list, t: float, v: float, overlap: int | None, contacts: int, pose
    ) -> np.ndarray:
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
            img, (int(self.start[0] / 4), int(self.start[1] / 4)), (42, 157, 143), cv2.MARKER_SQUARE, 10, 2
        )
        cv2.drawMarker(
            img, (int(self.goal[0] / 4), int(self.goal[1] / 4)), (255, 200, 0), cv2.MARKER_STAR, 14, 2
        )
        now = 100 * self.clearance(pose, t)
        least = 100 * self.least
        overlap_txt = "n/a" if overlap is None else f"{overlap}px"
        text = (
            f"{self.label}   t {t:5.1f} s   v {v:4.2f} m/s   clearance {now:.1f} cm (least {least:.1f})   "
            f"contacts {contacts}   overlap {overlap_txt}"
        )
        compact = (
            f"{self.label}  t {t:.1f}s  v {v:.2f}  clear {now:.1f}/{least:.1f}cm  contacts {contacts}  "
            f"ovl {overlap_txt}"
        )
        bare = f"t {t:.1f}s  clear {now:.1f}/{least:.1f}cm  contacts {contacts}  ovl {overlap_txt}"
        header(img, text, compact, bare)
        return img


HEADER_PX = 20
"""Rows at the top of every frame kept for the text line; the camera's view starts below them [px]."""


def header(img: np.ndarray, *texts: str) -> None:
    """The first of ``texts`` that fits the frame's width (at the largest scale that fits) on the top strip.

    Hershey fonts hardly narrow below scale 0.4 (strokes are whole pixels), so a narrow frame gets the
    compact wording rather than a smaller font."""
    font = cv2.FONT_HERSHEY_SIMPLEX
    room = img.shape[1] - 8
    choice = (texts[-1], 0.3)
    for text in texts:
        scale = next(
            (sc for sc in (0.42, 0.38, 0.34, 0.3) if cv2.getTextSize(text, font, sc, 1)[0][0] <= room), None
        )
        if scale is not None:  # the largest that fits (measured from the largest down, up to the first fit)
            choice = (text, scale)
            break
    cv2.rectangle(img, (0, 0), (img.shape[1], HEADER_PX), (255, 255, 255), -1)
    cv2.putText(img, choice[0], (4, 14), font, choice[1], (20, 20, 20), 1, cv2.LINE_AA)


class FlatCamera:
    """The top-down camera's pixel mapping for the kinematic world (no renderer): the same framing, the
    arena below the header strip."""

    def __init__(self, scene: Scene, size: tuple[int, int], pad: float = 0.25) -> None:
        self.w, self.h = size
        xmin, ymin, xmax, ymax = scene.bounds
        self.mpp = max((xmax - xmin + 2 * pad) / self.w, (ymax - ymin + 2 * pad) / (self.h - HEADER_PX))
        self.cx = (xmin + xmax) / 2
        self.cy = (ymin + ymax) / 2 + HEADER_PX * self.mpp / 2

    def to_pixels(self, xy: np.ndarray, z: float = 0.0) -> np.ndarray:
        xy = np.atleast_2d(np.asarray(xy, float))
        col = self.w / 2 + (xy[:, 0] - self.cx) / self.mpp
        row = self.h / 2 - (xy[:, 1] - self.cy) / self.mpp
        return np.column_stack([col, row])
