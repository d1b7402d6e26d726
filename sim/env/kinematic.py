"""The env's kinematic world: the 2-D double (:class:`sim.world.kinematic.KinematicBackend`) with poses
recorded per control step and frames drawn in 2-D.
"""

from __future__ import annotations

import numpy as np

from planner.cspace import footprint_at
from planner.scene import Scene
from sim.world.kinematic import KinematicBackend


class KinematicEnvBackend(KinematicBackend):
    """The kinematic double as an env backend: poses recorded per control step, frames drawn in 2-D."""

    HAS_CAMERA = False
    COPYABLE = True
    monitor = None
    """No contact monitor: contacts are counted by the double itself."""
    camera = None
    first_overlap = None
    on_frame = None
    _least: float | None = None

    def record(self, geometry: bool, camera_size, camera_every: int) -> None:
        self.poses = [tuple(self.pose)] if geometry else None
        self.pose_dt = 0.0

    def apply(self, v: float, omega: float, dt: float) -> None:
        super().apply(v, omega, dt)
        self.pose_dt = dt  # a pose per control step
        if self.poses is not None:
            self.poses.append(tuple(self.pose))

    def render(self, size, trail, label: str | None = None) -> np.ndarray:
        frame, self._least = _kinematic_frame(self.scene, self, trail, size, label, self._least)
        return frame


def _kinematic_frame(scene: Scene, backend, trail, size, label=None, least=None) -> tuple[np.ndarray, float]:
    """The kinematic world drawn as the PyBullet camera frames it: walls, obstacles, trail, robot, start,
    goal and the same overlay line; and the least clearance of the frames so far (``least`` and this one)."""
    import cv2

    from sim.output.overlay import FlatCamera, Overlay

    cam = FlatCamera(scene, size)

    def px(pts):
        return np.round(cam.to_pixels(pts)).astype(np.int32)

    w, h = size
    img = np.full((h, w, 3), 255, np.uint8)
    xmin, ymin, xmax, ymax = scene.bounds
    t = max(1, round(0.2 / cam.mpp))  # the walls' thickness outside the bounds, as in the World
    (c0, r0), (c1, r1) = px([[xmin, ymax], [xmax, ymin]])
    cv2.rectangle(img, (int(c0) - t, int(r0) - t), (int(c1) + t, int(r1) + t), (38, 38, 38), -1)
    cv2.rectangle(img, (int(c0), int(r0)), (int(c1), int(r1)), (255, 255, 255), -1)
    for o in scene.obstacles:
        cv2.fillPoly(img, [px(o.vertices)], (77, 77, 84))
    x, y, th = backend.pose
    if scene.footprint is not None:
        body = footprint_at(scene.footprint, x, y, th)
        cv2.fillPoly(img, [px(np.asarray(body.exterior.coords))], (217, 38, 38))
    else:
        c = px([[x, y]])[0]
        cv2.circle(img, (int(c[0]), int(c[1])), max(1, int(scene.robot_radius / cam.mpp)), (217, 38, 38), -1)

    overlay = Overlay(cam, scene, np.array([scene.start[:2], scene.goal]), draw_path=False, label=label)
    if least is not None:
        overlay.least = least
    frame = overlay.draw(
        img, trail, float(backend.time), float(backend.twist[0]), None, backend.contacts, (x, y, th)
    )
    return frame, overlay.least
