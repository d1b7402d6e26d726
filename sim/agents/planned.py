"""The planned agent: given the map, it plans once (C-space + visibility graph) and tracks the path with
regulated (or plain) pure pursuit, the forward collision check testing the map's bare-footprint C-space."""

from __future__ import annotations

import numpy as np

from planner.cspace import configuration_space, free_point_test
from planner.plan import Planner, PlanResult
from sim.agents.base import AgentBase, Given, Status, register
from sim.controller import PLAIN, PlainPursuit, PursuitConfig, RegulatedPurePursuit


@register("planned", uses_map=True, order=0)
class PlannedAgent(AgentBase):
    """Planned: the visibility-graph shortest path on the map, tracked with regulated pure pursuit."""

    def reset(self, obs: dict, given: Given) -> None:
        super().reset(obs, given)
        if given.map is None:
            raise ValueError("the planned agent needs the map")
        scene = given.map
        x, y, _ = obs["pose"]
        self.plan: PlanResult = Planner.prepare(scene).query((float(x), float(y)), tuple(self.goal))
        self.controller = None
        if not self.plan.solved:
            self.status = Status.NO_PATH
            return
        waypoints = np.array(self.plan.waypoints)
        if self.cfg.controller == "plain":
            self.controller = PlainPursuit(waypoints, self.cfg.pursuit or PLAIN)
        elif self.cfg.controller == "regulated":
            cfg = self.cfg.pursuit or PursuitConfig(
                max_speed=self.cfg.max_speed, max_omega=self.cfg.max_omega
            )
            bare = free_point_test(configuration_space(scene, margin=0.0))
            self.controller = RegulatedPurePursuit(waypoints, cfg, is_free=bare)
        else:
            raise ValueError(f"unknown controller {self.cfg.controller!r} (regulated or plain)")

    def act(self, obs: dict) -> np.ndarray:
        if self.controller is None:
            return self.action(0.0, 0.0)
        cmd = self.controller.step(tuple(float(q) for q in obs["pose"]), self.cfg.dt)
        return self.action(cmd.v, cmd.omega)
