"""The planned agent: given the map, it plans once (C-space + visibility graph) and tracks the path with
regulated (or plain) pure pursuit.

The regulated tracker's forward collision check tests the commanded arc against the map's bare-footprint
C-space and against the lidar's sensed points: under a wrong map the agent stops before an obstacle its map
lacks (and declares ``blocked`` after ``blocked_s``), never drives through it; on a map with no path (a
phantom wall) it declares ``no_path``. The plain tracker, the baseline, has no collision check.
"""

from __future__ import annotations

import numpy as np

from planner.cspace import configuration_space, free_point_test
from planner.plan import PlanResult, prepare
from sim.agents.base import AgentBase, AgentConfig, Given, Status, register
from sim.agents.scan import Scan
from sim.controller import PLAIN, PlainPursuit, PursuitConfig, RegulatedPurePursuit


def track(waypoints: np.ndarray, cfg: AgentConfig, is_free):
    """The path tracker ``cfg.controller`` names, with the forward arc check ``is_free``."""
    trackers = {
        "regulated": lambda: RegulatedPurePursuit(
            waypoints,
            cfg.pursuit or PursuitConfig(max_speed=cfg.max_speed, max_omega=cfg.max_omega),
            is_free=is_free,
        ),
        "plain": lambda: PlainPursuit(waypoints, cfg.pursuit or PLAIN),
    }
    if cfg.controller not in trackers:
        raise ValueError(f"unknown controller {cfg.controller!r} (choose from {', '.join(trackers)})")
    return trackers[cfg.controller]()


def clear_of(points: np.ndarray, x: float, y: float, keep: float) -> bool:
    """The body at (x, y) keeps ``keep`` (its radius plus a margin) from every point."""
    if not len(points):
        return True
    return bool(np.min((points[:, 0] - x) ** 2 + (points[:, 1] - y) ** 2) >= keep * keep)


@register("planned", uses_map=True, order=0)
class PlannedAgent(AgentBase):
    """Planned: the visibility-graph shortest path on the map, tracked with regulated pure pursuit."""

    def reset(self, obs: dict, given: Given) -> None:
        super().reset(obs, given)
        if given.map is None:
            raise ValueError("the planned agent needs the map")
        scene = given.map
        x, y, _ = obs["pose"]
        planner = prepare(scene, self.cfg.cspace)
        self.plan: PlanResult = planner.query((float(x), float(y)), tuple(self.goal))
        self.controller = None
        self.sensed = np.zeros((0, 2))
        self.blocked_for = 0.0
        self.waypoints = list(self.plan.waypoints)
        """The path it follows (empty without one)."""
        if not self.plan.solved:
            self.status = Status.NO_PATH
            return
        bare = free_point_test(configuration_space(scene, margin=0.0))
        keep = self.cfg.radius + self.cfg.body_margin
        self.controller = track(
            np.array(self.plan.waypoints),
            self.cfg,
            lambda x, y: bare(x, y) and clear_of(self.sensed, x, y, keep),
        )

    def act(self, obs: dict) -> np.ndarray:
        if self.controller is None:
            return self.action(0.0, 0.0)
        scan = Scan.of(obs, self.cfg)
        self.sensed = scan.to_world(scan.points)
        cmd = self.controller.step(scan.pose, self.cfg.dt)
        self.blocked_for = self.blocked_for + self.cfg.dt if cmd.blocked else 0.0
        if self.blocked_for >= self.cfg.blocked_s - 1e-9:
            self.status = Status.BLOCKED  # the path is blocked by something the map lacks: no replanning
            return self.action(0.0, 0.0)
        return self.action(cmd.v, cmd.omega)
