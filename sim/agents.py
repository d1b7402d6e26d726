"""Navigation agents with one interface: the planned agent and reactive Bug-family agents.

Each agent sees only the observation (lidar, goal distance and bearing, odometry pose and twist, bump),
except the planned agent, which is given the map. Pure Python and numpy: they run unchanged in the
PyBullet environment and in the kinematic test world.

- ``planned``: C-space + visibility graph, planned once, tracked with regulated pure pursuit.
- ``bug0``: go to the goal; on an obstacle follow its boundary until the goal direction is free (no memory:
  it can loop, which it reports when it hits the same point twice).
- ``bug1`` (Lumelsky & Stepanov 1987): on a hit, circumnavigate the obstacle, remember the boundary point
  closest to the goal, return to it the shorter way, leave; unreachable if the goal is blocked from there.
- ``bug2`` (Lumelsky & Stepanov 1987): follow the M-line (start-goal); on a hit, follow the boundary until the
  M-line is met closer to the goal than the hit point; unreachable on returning to the hit point.
- ``tangentbug`` (Kamon, Rivlin & Rimon 1998): with the range sensor, head for the goal or for the sensed
  discontinuity minimising d(x, O) + d(O, goal); at a local minimum follow the boundary, leave when
  d_reach < d_followed; unreachable after a full loop.

Boundary following keeps the closest sensed obstacle point at ``follow_distance`` from the robot's centre,
on the agent's chosen hand.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.cspace import configuration_space, free_point_test
from planner.plan import Planner
from planner.scene import Scene
from sim.controller import PursuitConfig, RegulatedPurePursuit

AGENTS = ("planned", "bug0", "bug1", "bug2", "tangentbug")


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


@dataclass(frozen=True, slots=True)
class AgentConfig:
    """What an agent knows of its own body and sensor, and its behaviour tunables."""

    radius: float = 0.18
    """Robot radius [m]."""
    angles: tuple[float, ...] = tuple(np.arange(72) * (2 * math.pi / 72))
    """Lidar ray bearings in the robot frame [rad]."""
    range_max: float = 4.0
    """Lidar range [m]."""
    max_speed: float = 0.5
    """Speed at action +1 [m/s]."""
    max_omega: float = 2.0
    """Turn rate at action +1 [rad/s]."""
    dt: float = 0.1
    """Control period [s]."""
    follow_distance: float = 0.42
    """Boundary following: closest obstacle point kept this far from the centre [m]."""
    cruise: float = 0.3
    """Reactive agents' speed [m/s]."""
    side_clearance: float = 0.26
    """Half-width of the corridor that must be free ahead [m]."""


class Agent:
    """Interface: :meth:`reset` with the first observation, then :meth:`act` every step.

    ``status`` is ``running``, or what the agent declares: ``declared_unreachable``, ``loop``, ``no_path``.
    ``hits`` are the hit points (world) where boundary following began, for the Bug bounds.
    """

    name = "agent"

    def __init__(self, cfg: AgentConfig = AgentConfig()) -> None:
        self.cfg = cfg
        self.status = "running"
        self.hits: list[tuple[float, float]] = []

    def reset(self, obs: dict, scene: Scene | None = None) -> None:
        self.status = "running"
        self.hits = []
        x, y, th = obs["pose"]
        d, b = obs["goal"]
        self.goal = np.array([x + d * math.cos(th + b), y + d * math.sin(th + b)])
        self.start = np.array([x, y])

    def act(self, obs: dict) -> np.ndarray:
        raise NotImplementedError

    def _action(self, v: float, omega: float) -> np.ndarray:
        c = self.cfg
        return np.array([np.clip(v / c.max_speed, -1, 1), np.clip(omega / c.max_omega, -1, 1)], np.float32)


class PlannedAgent(Agent):
    """Knows the map: plans once with the visibility graph, tracks with regulated pure pursuit."""

    name = "planned"

    def reset(self, obs: dict, scene: Scene | None = None) -> None:
        super().reset(obs, scene)
        if scene is None:
            raise ValueError("the planned agent needs the map (scene)")
        planner = Planner.prepare(scene)
        x, y, _ = obs["pose"]
        result = planner.query((x, y), tuple(self.goal))
        self.controller = None
        if not result.solved:
            self.status = "no_path"
            return
        self.plan = result
        cfg = PursuitConfig(max_speed=min(0.5, self.cfg.max_speed), max_omega=self.cfg.max_omega)
        bare = free_point_test(configuration_space(scene, margin=0.0))
        self.controller = RegulatedPurePursuit(np.array(result.waypoints), cfg, is_free=bare)

    def act(self, obs: dict) -> np.ndarray:
        if self.controller is None:
            return self._action(0.0, 0.0)
        cmd = self.controller.step(tuple(obs["pose"]), self.cfg.dt)
        return self._action(cmd.v, cmd.omega)


class ReactiveAgent(Agent):
    """Sensing and motion primitives shared by the Bug family."""

    def reset(self, obs: dict, scene: Scene | None = None) -> None:
        super().reset(obs, scene)
        self.angles = np.asarray(self.cfg.angles)
        self.mode = "to_goal"

    # ---- sensing

    def points(self, obs) -> np.ndarray:
        """Lidar returns that hit something, in the robot frame."""
        r = np.asarray(obs["lidar"], float)
        hit = r < self.cfg.range_max - 1e-6
        return np.column_stack([r[hit] * np.cos(self.angles[hit]), r[hit] * np.sin(self.angles[hit])])

    def corridor_free(self, obs, bearing: float, length: float) -> bool:
        """No sensed point in the corridor of the robot's width from the centre along ``bearing``."""
        pts = self.points(obs)
        if not len(pts):
            return True
        c, s = math.cos(bearing), math.sin(bearing)
        along = pts[:, 0] * c + pts[:, 1] * s
        across = -pts[:, 0] * s + pts[:, 1] * c
        return not np.any((along > 0) & (along < length) & (np.abs(across) < self.cfg.side_clearance))

    def goal_dist_bearing(self, obs) -> tuple[float, float]:
        return float(obs["goal"][0]), float(obs["goal"][1])

    def position(self, obs) -> np.ndarray:
        return np.asarray(obs["pose"][:2], float)

    def sense(self, obs) -> tuple[np.ndarray, float, float]:
        """Position, distance to the goal, and the distance driven in the last control step [m]."""
        return self.position(obs), float(obs["goal"][0]), abs(float(obs["twist"][0])) * self.cfg.dt

    # ---- motion

    def to_goal(self, obs) -> tuple[float, float]:
        d, b = self.goal_dist_bearing(obs)
        omega = 2.5 * b
        v = self.cfg.cruise * max(0.0, math.cos(b)) ** 2 * min(1.0, d / 0.4 + 0.2)
        return v, omega

    def follow(self, obs, hand: str) -> tuple[float, float]:
        """Keep the closest obstacle point at ``follow_distance`` on the ``hand`` side."""
        r = np.asarray(obs["lidar"], float)
        i = int(np.argmin(r))
        d = float(r[i])
        beta = _wrap(float(self.angles[i]))
        sign = -1.0 if hand == "right" else 1.0  # where the obstacle should be
        tangent = beta - sign * math.pi / 2
        err = d - self.cfg.follow_distance
        correction = max(-1.0, min(1.0, 2.5 * err))  # steer toward the wall when too far, away when too near
        heading = _wrap(tangent + sign * correction)
        omega = 3.0 * heading
        v = self.cfg.cruise * max(0.0, math.cos(heading)) ** 2
        if d < self.cfg.radius + 0.06:
            v = 0.0
        return v, omega

    def blocked_ahead(self, obs) -> bool:
        _, b = self.goal_dist_bearing(obs)
        return not self.corridor_free(obs, b, self.cfg.follow_distance + 0.08)

    # ---- hit points and the walk along a boundary

    def begin_boundary(self, p: np.ndarray) -> None:
        """Record a hit point and start measuring the boundary walk ``s`` from it."""
        self.hits.append((float(p[0]), float(p[1])))
        self.hit = p.copy()
        self.s = 0.0
        self.away = False

    def back_at_hit(self, p: np.ndarray, step: float) -> bool:
        """Advance the walk by ``step``; True once the robot, having left, is back at the hit point."""
        self.s += step
        if math.dist(p, self.hit) > 0.5:
            self.away = True
        return self.away and self.s > 1.0 and math.dist(p, self.hit) < 0.25


class Bug0(ReactiveAgent):
    name = "bug0"

    def reset(self, obs, scene=None):
        super().reset(obs, scene)
        self.followed = 0.0

    def act(self, obs):
        p = self.position(obs)
        if self.mode == "to_goal":
            if self.blocked_ahead(obs):
                if any(math.dist(p, h) < 0.3 for h in self.hits):
                    self.status = "loop"  # back at an earlier hit point: Bug0 will circle forever
                self.hits.append((float(p[0]), float(p[1])))
                self.mode, self.followed = "follow", 0.0
            else:
                return self._action(*self.to_goal(obs))
        self.followed += self.sense(obs)[2]
        d, b = self.goal_dist_bearing(obs)
        if self.followed > 0.3 and self.corridor_free(obs, b, min(d, self.cfg.follow_distance + 0.3)):
            self.mode = "to_goal"
            return self._action(*self.to_goal(obs))
        return self._action(*self.follow(obs, "right"))


class Bug1(ReactiveAgent):
    name = "bug1"

    def act(self, obs):
        p, d_goal, step = self.sense(obs)
        if self.mode == "to_goal":
            if self.blocked_ahead(obs):
                self.begin_boundary(p)
                self.best = (d_goal, 0.0, p.copy())
                self.mode = "circumnavigate"
            else:
                return self._action(*self.to_goal(obs))
        if self.mode == "circumnavigate":
            back = self.back_at_hit(p, step)
            if d_goal < self.best[0] - 1e-9:
                self.best = (d_goal, self.s, p.copy())
            if back:
                perimeter = self.s
                s_best = self.best[1]
                self.hand = "right" if s_best <= perimeter / 2 else "left"
                self.to_go = s_best if self.hand == "right" else perimeter - s_best
                self.travel = 0.0
                self.mode = "to_best"
            else:
                return self._action(*self.follow(obs, "right"))
        if self.mode == "to_best":
            self.travel += step
            if self.travel >= self.to_go or math.dist(p, self.best[2]) < 0.15:
                _, b = self.goal_dist_bearing(obs)
                if not self.corridor_free(obs, b, self.cfg.follow_distance + 0.15):
                    self.status = "declared_unreachable"
                    return self._action(0.0, 0.0)
                self.mode = "to_goal"
                return self._action(*self.to_goal(obs))
            return self._action(*self.follow(obs, self.hand))
        return self._action(0.0, 0.0)


class Bug2(ReactiveAgent):
    name = "bug2"

    def m_side(self, p) -> float:
        """Signed distance of p from the M-line (start -> goal)."""
        d = self.goal - self.start
        n = math.hypot(*d)
        return float(((p[0] - self.start[0]) * d[1] - (p[1] - self.start[1]) * d[0]) / n)

    def act(self, obs):
        p, d_goal, step = self.sense(obs)
        if self.mode == "to_goal":
            if self.blocked_ahead(obs):
                self.begin_boundary(p)
                self.d_hit = d_goal
                self.last_side = self.m_side(p)
                self.mode = "follow"
            else:
                # steer toward the M-line's goal end: the M-line is the path while nothing is in the way
                return self._action(*self.to_goal(obs))
        back = self.back_at_hit(p, step)
        side = self.m_side(p)
        crossed = (side == 0.0) or (side * self.last_side < 0) or abs(side) < 0.02
        self.last_side = side if side != 0.0 else self.last_side
        if back:
            self.status = "declared_unreachable"
            return self._action(0.0, 0.0)
        _, b = self.goal_dist_bearing(obs)
        if (
            crossed
            and self.s > 0.3
            and d_goal < self.d_hit - 0.1
            and self.corridor_free(obs, b, min(d_goal, self.cfg.follow_distance + 0.3))
        ):
            self.mode = "to_goal"
            return self._action(*self.to_goal(obs))
        return self._action(*self.follow(obs, "right"))


class TangentBug(ReactiveAgent):
    name = "tangentbug"

    STALL_S = 3.0
    """Motion-to-goal that has not translated for this long is a local minimum [s]."""
    H_SLACK = 0.25
    """Heuristic increase tolerated before a local minimum is declared (5 degree rays jitter it) [m]."""

    def reset(self, obs, scene=None):
        super().reset(obs, scene)
        self.h_min = math.inf
        self.since_leave = math.inf
        self.hit = None
        self.idle = 0

    def world_points(self, obs) -> np.ndarray:
        x, y, th = obs["pose"]
        pts = self.points(obs)
        c, s = math.cos(th), math.sin(th)
        return np.column_stack([x + c * pts[:, 0] - s * pts[:, 1], y + s * pts[:, 0] + c * pts[:, 1]])

    def blocking_endpoints(self, obs, bearing: float) -> list[tuple[float, float]]:
        """(bearing, range) of both ends of the continuous sensed interval that blocks ``bearing``,
        turned outward by the robot's width (the candidates O_i of motion-to-goal)."""
        r = np.asarray(obs["lidar"], float)
        n = len(r)
        hit = r < self.cfg.range_max - 1e-6
        k = int(np.argmin(np.abs([_wrap(a - bearing) for a in self.angles])))
        if not hit[k]:  # the goal ray sees nothing: take the nearest ray that does
            near = [i for i in range(n) if hit[i]]
            if not near:
                return []
            k = min(near, key=lambda i: abs(_wrap(self.angles[i] - bearing)))
        ends = []
        for step in (1, -1):
            i = k
            for _ in range(n):
                j = (i + step) % n
                if not hit[j] or abs(r[j] - r[i]) > 0.5:
                    break
                i = j
            rho = float(r[i])
            pad = math.asin(min(1.0, self.cfg.follow_distance / max(rho, 1e-6)))
            ends.append((_wrap(float(self.angles[i]) + step * pad), rho))
        return ends

    def d_reach(self, obs) -> float:
        """Closest distance to the goal of a point the robot sees it could reach (within sensor range)."""
        x, y, th = obs["pose"]
        r = np.clip(np.asarray(obs["lidar"], float) - self.cfg.follow_distance, 0.0, None)
        px = x + r * np.cos(th + self.angles)
        py = y + r * np.sin(th + self.angles)
        return float(np.min(np.hypot(px - self.goal[0], py - self.goal[1])))

    def act(self, obs):
        p, d_goal, step = self.sense(obs)
        b_goal = float(obs["goal"][1])
        if self.mode == "to_goal":
            self.since_leave += step
            self.idle = self.idle + 1 if step < 0.005 else 0
            if self.corridor_free(obs, b_goal, min(d_goal, self.cfg.range_max - 0.3)):
                self.h_min = min(self.h_min, d_goal)
                return self._action(*self.to_goal(obs))
            # head for the discontinuity minimising the heuristic distance d(x, O) + d(O, goal)
            x, y, th = obs["pose"]
            best, best_h = None, math.inf
            for bearing, rho in self.blocking_endpoints(obs, b_goal):
                o = np.array([x + rho * math.cos(th + bearing), y + rho * math.sin(th + bearing)])
                h = math.dist(p, o) + math.dist(o, self.goal)
                if h < best_h and self.corridor_free(obs, bearing, min(rho, 0.8)):
                    best, best_h = bearing, h
            near = float(np.min(obs["lidar"])) < self.cfg.follow_distance + 0.15
            if best is not None and (
                best_h <= self.h_min + self.H_SLACK or self.since_leave < 1.0 or not near
            ):
                self.h_min = min(self.h_min, best_h)
                v = self.cfg.cruise * max(0.0, math.cos(best)) ** 2
                return self._action(v, 2.5 * best)
            # a local minimum of the heuristic: follow the boundary in the direction of the last choice
            self.hand = "right" if (best if best is not None else b_goal) >= 0 else "left"
            if self.hit is None:
                self.begin_boundary(p)
            self.d_followed = d_goal
            self.idle = 0
            self.mode = "follow"
        if self.hit is None:  # leaving was followed by a new local minimum on the same boundary
            self.begin_boundary(p)
        back = self.back_at_hit(p, step)
        pts = self.world_points(obs)
        if len(pts):
            self.d_followed = min(self.d_followed, float(np.min(np.hypot(*(pts - self.goal).T))))
        if back:
            self.status = "declared_unreachable"  # a full loop around the obstacle without a leave point
            return self._action(0.0, 0.0)
        if self.d_reach(obs) < self.d_followed - 0.1:
            self.mode = "to_goal"
            self.h_min = math.inf
            self.since_leave = 0.0
            self.hit = None
            return self._action(*self.to_goal(obs))
        return self._action(*self.follow(obs, self.hand))


def make_agent(name: str, cfg: AgentConfig = AgentConfig()) -> Agent:
    classes = {"planned": PlannedAgent, "bug0": Bug0, "bug1": Bug1, "bug2": Bug2, "tangentbug": TangentBug}
    if name not in classes:
        raise ValueError(f"unknown agent {name!r} (choose from {', '.join(AGENTS)})")
    return classes[name](cfg)
