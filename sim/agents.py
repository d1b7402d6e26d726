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

Boundary following (:meth:`ReactiveAgent.follow`) keeps the boundary that was hit on the agent's chosen
hand at ``follow_distance`` from the robot's centre (midway in a narrower passage); a gap narrower than the
robot plus ``PASS_MARGIN`` each side is part of the boundary, a wider one is passed through.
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
    ``hits`` are the hit points (world) where boundary following began, and ``walked`` the boundary points
    followed (world, one per step of boundary following): the Bug bounds count the obstacles they lie on.
    """

    name = "agent"

    def __init__(self, cfg: AgentConfig = AgentConfig()) -> None:
        self.cfg = cfg
        self.status = "running"
        self.hits: list[tuple[float, float]] = []
        self.walked: list[tuple[float, float]] = []

    def reset(self, obs: dict, scene: Scene | None = None) -> None:
        self.status = "running"
        self.hits = []
        self.walked: list[tuple[float, float]] = []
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

    def act(self, obs: dict) -> np.ndarray:
        if self.goal_in_reach(obs):  # the last stretch, whatever the mode
            return self._action(*self.to_goal(obs))
        return self.decide(obs)

    def decide(self, obs: dict) -> np.ndarray:
        """The algorithm's own step (the goal is not yet in straight reach)."""
        raise NotImplementedError

    def reset(self, obs: dict, scene: Scene | None = None) -> None:
        super().reset(obs, scene)
        self.angles = np.asarray(self.cfg.angles)
        self.mode = "to_goal"
        self.follow_point: np.ndarray | None = None

    # ---- sensing

    GOAL_REACH = 1.0
    """A goal this near, with a straight line to it the body fits along, is driven to directly [m]."""
    PASS_MARGIN = 0.08
    """Clearance each side the robot keeps when it passes between two boundaries [m]."""
    SPACING = 0.08
    """Scan points are interpolated along each pair of neighbouring returns this densely [m]."""

    def returned(self, r: np.ndarray) -> np.ndarray:
        """Which rays returned something (a ray that saw nothing reads the sensor's range)."""
        return r < self.cfg.range_max - 1e-6

    def returns(self, r: np.ndarray) -> np.ndarray:
        """Every ray's return point in the robot frame."""
        return np.column_stack([r * np.cos(self.angles), r * np.sin(self.angles)])

    def to_world(self, obs, pts: np.ndarray) -> np.ndarray:
        """Robot-frame points in the world frame."""
        x, y, th = obs["pose"]
        c, s = math.cos(th), math.sin(th)
        return np.column_stack([x + c * pts[:, 0] - s * pts[:, 1], y + s * pts[:, 0] + c * pts[:, 1]])

    def in_corridor(self, pts: np.ndarray, bearing: float, length: float, half: float) -> np.ndarray:
        """Which robot-frame points lie in the corridor of half-width ``half`` from the centre along
        ``bearing``, within ``length`` of the centre."""
        c, s = math.cos(bearing), math.sin(bearing)
        along = pts[:, 0] * c + pts[:, 1] * s
        across = -pts[:, 0] * s + pts[:, 1] * c
        return (along > 0) & (along < length) & (np.abs(across) < half)

    @property
    def passing(self) -> float:
        """The robot passes between two boundaries this far apart or more: its width plus margins [m]."""
        return 2 * (self.cfg.radius + self.PASS_MARGIN)

    def points(self, obs) -> np.ndarray:
        """The sensed boundary in the robot frame: lidar returns, joined where neighbouring rays both hit.

        Neighbouring returns are read as one boundary (the scan polygon): a gap between them that no ray
        passed through is not known to be free. A passable gap (wider than the robot) is crossed by a ray
        anywhere within the sensor's range, so joining never closes one; joining does stop a corridor test
        from slipping between sparse returns on a wall seen at a grazing angle.
        """
        r = obs["lidar"]
        if getattr(self, "_scan_of", None) is r:
            return self._scan
        r = np.asarray(r, float)
        hit = self.returned(r)
        xy = self.returns(r)
        nxt = np.roll(xy, -1, axis=0)
        joined = hit & np.roll(hit, -1)
        count = np.where(joined, np.ceil(np.hypot(*(nxt - xy).T) / self.SPACING), 1).astype(int)
        count[~hit] = 0
        idx = np.repeat(np.arange(len(r)), count)
        frac = np.arange(len(idx)) - np.repeat(np.cumsum(count) - count, count)
        frac = frac / np.repeat(np.maximum(count, 1), count)
        pts = xy[idx] + frac[:, None] * (nxt[idx] - xy[idx])
        self._scan_of, self._scan = obs["lidar"], pts
        return pts

    def corridor_free(self, obs, bearing: float, length: float, half: float | None = None) -> bool:
        """No sensed point in the corridor of half-width ``half`` (default ``side_clearance``) from the
        centre along ``bearing`` for ``length`` from the centre."""
        pts = self.points(obs)
        if not len(pts):
            return True
        half = self.cfg.side_clearance if half is None else half
        return not np.any(self.in_corridor(pts, bearing, length, half))

    def clear_after(self, obs, bearing: float, ahead: float, margin: float = 0.03) -> bool:
        """Whether the robot's body, moved ``ahead`` along ``bearing``, keeps ``margin`` from every
        sensed point."""
        pts = self.points(obs)
        if not len(pts):
            return True
        c = np.array([ahead * math.cos(bearing), ahead * math.sin(bearing)])
        return bool(np.min(np.hypot(*(pts - c).T)) >= self.cfg.radius + margin)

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

    def components(self, r: np.ndarray) -> np.ndarray:
        """Label the lidar returns by boundary; ``-1`` for a ray that saw nothing.

        Two returns closer together than the robot passes between (its width plus ``PASS_MARGIN`` each
        side) belong to one boundary, and so, transitively, do their neighbours: boundaries are the
        connected components of that relation.
        """
        labels = np.full(len(r), -1)
        idx = np.flatnonzero(self.returned(r))
        if not len(idx):
            return labels
        xy = self.returns(r)[idx]
        near = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1)) < self.passing
        lab = np.arange(len(idx))
        while True:  # propagate the least label through the relation until it settles
            new = np.where(near, lab[None, :], len(idx)).min(axis=1)
            if np.array_equal(new, lab):
                break
            lab = new
        labels[idx] = lab
        return labels

    def follow(self, obs, hand: str) -> tuple[float, float]:
        """Keep the followed boundary on the ``hand`` side at ``follow_distance`` (less in a passage too
        narrow for that: then midway between it and whatever is across).

        The followed boundary is the run of returns (:meth:`components`) that holds the point followed in
        the previous step; when starting, the one holding the closest return on the hand side or ahead of
        it (up to 45 degrees across). Away from any boundary the robot first closes in on the nearest
        return. Keeping to one boundary is what takes the robot through a doorway wider than itself instead
        of turning back along the far door post.
        """
        r = np.asarray(obs["lidar"], float)
        hit = self.returned(r)
        sign = -1.0 if hand == "right" else 1.0  # the side the boundary is kept on
        bearing = np.array([_wrap(float(a)) for a in self.angles]) * sign  # > 0: toward the hand side
        mine = bearing > -math.pi / 4
        if not hit.any():
            return self.cfg.cruise, 0.0
        if self.follow_point is None and float(r.min()) > self.cfg.follow_distance + 0.1:
            # not at a boundary yet: head for the nearest one
            near = np.flatnonzero(r < float(r.min()) + 0.05)  # of near ties, the one most nearly ahead
            beta = _wrap(float(self.angles[near[np.argmin(np.abs(bearing[near]))]]))
            return self.cfg.cruise * max(0.0, math.cos(beta)) ** 2, 3.0 * beta
        x, y, th = obs["pose"]
        world = self.to_world(obs, self.returns(r))
        labels = self.components(r)
        comp = -1
        if self.follow_point is not None:
            gap = np.where(hit, np.hypot(*(world - self.follow_point).T), np.inf)
            if gap.min() < 0.5:
                comp = labels[int(np.argmin(gap))]
            elif math.dist((x, y), self.follow_point) < self.cfg.follow_distance + 0.3:
                # no return near the followed point: a thin edge seen end-on can fall between rays for a
                # step or two; keep to the point itself rather than jump to another boundary
                dx, dy = self.follow_point[0] - x, self.follow_point[1] - y
                d, beta = math.hypot(dx, dy), _wrap(math.atan2(dy, dx) - th)
                self.walked.append((float(self.follow_point[0]), float(self.follow_point[1])))
                return self._keep(obs, d, beta, self.cfg.follow_distance, sign)
        if comp < 0:
            cand = np.flatnonzero(mine & hit)
            comp = labels[cand[np.argmin(r[cand])]] if len(cand) else labels[int(np.argmin(r))]
        ours = labels == comp
        pick = ours & mine if (ours & mine).any() else ours  # its returns across a passage are not followed
        i = int(np.flatnonzero(pick)[np.argmin(r[pick])])
        d = float(r[i])
        self.follow_point = world[i]
        self.walked.append((float(world[i][0]), float(world[i][1])))
        others = hit & ~(ours & mine)  # other boundaries, and this one's returns across the passage
        target = self.cfg.follow_distance
        if others.any():
            target = min(target, 0.5 * (d + float(r[others].min())))
        return self._keep(obs, d, _wrap(float(self.angles[i])), target, sign)

    def _keep(self, obs, d: float, beta: float, target: float, sign: float) -> tuple[float, float]:
        """Steer along the boundary point at distance ``d``, robot-frame bearing ``beta``, at ``target``."""
        tangent = beta - sign * math.pi / 2
        err = d - target
        # steer toward the boundary when too far (up to straight at it), away when too near
        correction = max(-1.0, min(math.pi / 2, 2.5 * err))
        return self.steer(obs, _wrap(tangent + sign * correction))

    def steer(self, obs, heading: float) -> tuple[float, float]:
        """Drive toward the robot-frame ``heading``, or the nearest heading to it along which the body
        keeps clear of every sensed point; turn in place if there is none."""
        for offset in np.arange(0.0, math.pi, 0.1):
            for h in (heading + offset, heading - offset) if offset else (heading,):
                if self.clear_after(obs, h, 0.08):
                    h = _wrap(h)
                    v = self.cfg.cruise * max(0.0, math.cos(h)) ** 2
                    if not self.clear_after(obs, 0.0, v * self.cfg.dt + 0.03):
                        v = 0.0  # the robot moves along its current heading: turn first
                    return v, 3.0 * h
        return 0.0, 3.0 * heading

    def chains(self, r: np.ndarray) -> np.ndarray:
        """Label the lidar returns by surface: runs of neighbouring rays whose returns are closer together
        than the robot passes between; ``-1`` for a ray that saw nothing."""
        n = len(r)
        hit = self.returned(r)
        labels = np.full(n, -1)
        if not hit.any():
            return labels
        xy = self.returns(r)
        gap = np.hypot(*(np.roll(xy, -1, axis=0) - xy).T)
        joined = hit & np.roll(hit, -1) & (gap < self.passing)  # ray k joined to ray k + 1
        breaks = np.flatnonzero(~joined)
        first = int(breaks[0]) + 1 if len(breaks) else 0
        label = 0
        for step in range(n):
            k = (first + step) % n
            if hit[k]:
                labels[k] = label
            if not joined[k]:
                label += 1
        return labels

    def blocked_by_followed(self, obs, bearing: float, length: float) -> bool:
        """Whether the surface being followed (the :meth:`chains` run holding ``follow_point``) has a
        return in the corridor of the robot's width along ``bearing`` within ``length`` of the centre.
        Another obstacle in the way is not the followed one: leaving toward it makes a new hit point."""
        r = np.asarray(obs["lidar"], float)
        ours = self.followed_chain(obs)
        if self.follow_point is None or not ours.any():
            return not self.corridor_free(obs, bearing, length)
        return bool(
            np.any(ours & self.in_corridor(self.returns(r), bearing, length, self.cfg.side_clearance))
        )

    def followed_chain(self, obs) -> np.ndarray:
        """Which rays returned points of the surface being followed: the :meth:`chains` run holding the
        return nearest ``follow_point`` (or, before there is one, the nearest return)."""
        r = np.asarray(obs["lidar"], float)
        hit = self.returned(r)
        if not hit.any():
            return hit
        if self.follow_point is None:
            k = int(np.argmin(r))
        else:
            k = int(
                np.argmin(
                    np.where(
                        hit, np.hypot(*(self.to_world(obs, self.returns(r)) - self.follow_point).T), np.inf
                    )
                )
            )
        labels = self.chains(r)
        return labels == labels[k]

    def goal_in_reach(self, obs) -> bool:
        """The goal is near (``GOAL_REACH``) and the robot's body fits all the way to it in a straight line.

        The Bug algorithms are stated for a point robot; this one keeps ``follow_distance`` from
        boundaries, so a goal closer than that to an obstacle would lie off every path it follows.
        """
        d, b = self.goal_dist_bearing(obs)
        return d < self.GOAL_REACH and self.corridor_free(obs, b, d, half=self.cfg.radius + 0.03)

    def blocked_ahead(self, obs) -> bool:
        """Something in the way to the goal, short of it, within the following distance."""
        d, b = self.goal_dist_bearing(obs)
        if self.goal_in_reach(obs):
            return False
        return not self.corridor_free(obs, b, min(d, self.cfg.follow_distance + 0.08))

    # ---- hit points and the walk along a boundary

    ANCHOR_S = 0.3
    """The loop around a boundary is closed at the point this far along the walk from the hit point,
    where the robot is following the boundary, not still turning onto it [m]."""

    def blocking_point(self, obs) -> np.ndarray | None:
        """The nearest sensed point (world) in the robot-wide corridor toward the goal: the obstacle hit."""
        d, b = self.goal_dist_bearing(obs)
        pts = self.points(obs)
        inside = np.flatnonzero(self.in_corridor(pts, b, d, self.cfg.side_clearance)) if len(pts) else []
        if not len(inside):
            return None
        return self.to_world(obs, pts[inside[np.argmin(np.hypot(*pts[inside].T))]][None, :])[0]

    def begin_boundary(self, p: np.ndarray, obs: dict | None = None) -> None:
        """Record a hit point and start measuring the boundary walk ``s`` from it; with ``obs``, the
        boundary to follow is the obstacle in the way to the goal."""
        self.hits.append((float(p[0]), float(p[1])))
        self.hit = p.copy()
        self.s = 0.0
        self.anchor: tuple[np.ndarray, float] | None = None
        self.anchor_s = 0.0
        self.away = False
        self.follow_point = None if obs is None else self.blocking_point(obs)

    def back_at_hit(self, p: np.ndarray, step: float, heading: float) -> bool:
        """Advance the walk by ``step``; True once the robot has gone round the boundary: back at the
        loop's anchor point, heading the same way (a passage walked the other way, on another stretch of
        the same boundary, is not a closed loop)."""
        self.s += step
        if self.anchor is None:
            if self.s >= self.ANCHOR_S:
                self.anchor, self.anchor_s = (p.copy(), heading), self.s
            return False
        at, was = self.anchor
        if math.dist(p, at) > 0.35:
            self.away = True
        return (
            self.away
            and self.s - self.anchor_s > 1.0
            and math.dist(p, at) < 0.2
            and abs(_wrap(heading - was)) < math.pi / 2
        )


class Bug0(ReactiveAgent):
    name = "bug0"

    def reset(self, obs, scene=None):
        super().reset(obs, scene)
        self.followed = 0.0

    def decide(self, obs):
        p = self.position(obs)
        if self.mode == "to_goal":
            if self.blocked_ahead(obs):
                if any(math.dist(p, h) < 0.3 for h in self.hits):
                    self.status = "loop"  # back at an earlier hit point: Bug0 will circle forever
                self.hits.append((float(p[0]), float(p[1])))
                self.mode, self.followed, self.follow_point = "follow", 0.0, self.blocking_point(obs)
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

    def decide(self, obs):
        p, d_goal, step = self.sense(obs)
        if self.mode == "to_goal":
            if self.blocked_ahead(obs):
                self.begin_boundary(p, obs)
                self.best = (d_goal, 0.0, p.copy())
                self.mode = "circumnavigate"
            else:
                return self._action(*self.to_goal(obs))
        if self.mode == "circumnavigate":
            back = self.back_at_hit(p, step, float(obs["pose"][2]))
            if d_goal < self.best[0] - 1e-9:
                self.best = (d_goal, self.s, p.copy())
            if back:  # at the anchor, anchor_s along the walk: the best point is ahead or behind
                perimeter = self.s - self.anchor_s
                ahead = (self.best[1] - self.anchor_s) % perimeter
                self.hand = "right" if ahead <= perimeter / 2 else "left"
                self.to_go = ahead if self.hand == "right" else perimeter - ahead
                self.travel = 0.0
                self.mode = "to_best"
            else:
                return self._action(*self.follow(obs, "right"))
        if self.mode == "to_best":
            self.travel += step
            if self.travel >= self.to_go or math.dist(p, self.best[2]) < 0.15:
                _, b = self.goal_dist_bearing(obs)
                if self.blocked_by_followed(obs, b, min(d_goal, self.cfg.follow_distance + 0.3)):
                    self.status = "declared_unreachable"  # the circled obstacle stands in the way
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

    def decide(self, obs):
        p, d_goal, step = self.sense(obs)
        if self.mode == "to_goal":
            if self.blocked_ahead(obs):
                self.begin_boundary(p, obs)
                self.d_hit = d_goal
                self.last_side = self.m_side(p)
                self.mode = "follow"
            else:
                # steer toward the M-line's goal end: the M-line is the path while nothing is in the way
                return self._action(*self.to_goal(obs))
        back = self.back_at_hit(p, step, float(obs["pose"][2]))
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
            and not self.blocked_by_followed(obs, b, min(d_goal, self.cfg.follow_distance + 0.3))
        ):  # leave along the M-line (another obstacle ahead is a new hit point, not a reason to stay)
            self.mode = "to_goal"
            return self._action(*self.to_goal(obs))
        return self._action(*self.follow(obs, "right"))


class TangentBug(ReactiveAgent):
    """Motion to goal through the local tangent graph of the scan, boundary following at a local minimum.

    The scan is read as the free-corridor length L(phi): how far the robot's body (half-width: its radius
    plus ``PASS_MARGIN``) can travel along each direction before touching a sensed point. The goal is a
    node when its corridor is free up to the goal (or up to the sensor's reach); the other nodes are the
    discontinuities of L, where a blocked direction meets a free one: the robot passes the end of a sensed
    boundary there, at the body's width. Motion to goal heads for the node minimising the heuristic
    d(x, O) + d(O, goal); once that minimum rises (a local minimum of the heuristic) the robot follows the
    boundary in the direction it was heading, keeps d_followed (the closest a followed boundary came to the
    goal), and leaves when d_reach (the closest reachable sensed point to the goal) beats it, driving to
    that point; a full loop around the boundary without leaving is ``declared_unreachable``.
    """

    name = "tangentbug"

    DIRECTIONS = 180
    """Directions at which the free-corridor length is evaluated (2 degree steps) [-]."""
    JUMP = 0.4
    """Rise of the free length between neighbouring directions that marks a discontinuity [m]."""
    H_SLACK = 0.2
    """Rise of the heuristic tolerated before a local minimum is declared (scan sampling jitter) [m]."""
    SWITCH = 0.3
    """A node on the other side of the goal ray must beat the current side by this much [m]."""
    STALL_S = 4.0
    """Motion to goal that has not translated for this long is a local minimum as well [s]."""
    LEAVE = 0.1
    """Leave the boundary once d_reach is this much below d_followed [m]."""

    def reset(self, obs, scene=None):
        super().reset(obs, scene)
        self.dirs = np.arange(self.DIRECTIONS) * (2 * math.pi / self.DIRECTIONS)
        self.h_min = math.inf
        self.side = 0.0
        self.hit = None
        self.hit_pending = False
        self.d_followed = math.inf
        self.target = None
        self.idle = 0.0

    def free_length(self, pts: np.ndarray, dirs: np.ndarray, half: float) -> np.ndarray:
        """How far a body of half-width ``half`` moves along each robot-frame direction before touching."""
        reach = self.cfg.range_max - half
        if not len(pts):
            return np.full(len(dirs), reach)
        c, s = np.cos(dirs)[:, None], np.sin(dirs)[:, None]
        along = pts[:, 0][None, :] * c + pts[:, 1][None, :] * s
        across = -pts[:, 0][None, :] * s + pts[:, 1][None, :] * c
        inside = np.abs(across) < half
        contact = along - np.sqrt(np.clip(half * half - across * across, 0.0, None))
        contact = np.where(inside & (along > -half), np.maximum(contact, 0.0), np.inf)
        return np.minimum(contact.min(axis=1), reach)

    def nodes(self, obs) -> list[tuple[float, float]]:
        """(robot-frame direction, heuristic distance) of every tangent node of the scan."""
        x, y, th = obs["pose"]
        dirs = self.dirs - th  # fixed world directions: the nodes do not move when the robot turns
        half = self.cfg.radius + self.PASS_MARGIN
        length = self.free_length(self.points(obs), dirs, half)
        out = []
        for step in (1, -1):
            nxt = np.roll(length, -step)  # the neighbour in the direction of ``step``
            for k in np.flatnonzero(nxt - length > self.JUMP):
                j = (k + step) % len(length)
                reach = min(float(length[j]), float(length[k]) + 2 * half)
                o = np.array([x + reach * math.cos(self.dirs[j]), y + reach * math.sin(self.dirs[j])])
                out.append((_wrap(float(dirs[j])), reach + float(np.hypot(*(o - self.goal)))))
        return out

    def goal_free(self, obs) -> bool:
        d, b = self.goal_dist_bearing(obs)
        pts = self.points(obs)
        free = float(self.free_length(pts, np.array([b]), self.cfg.side_clearance)[0])
        return free >= min(d, self.cfg.range_max - 0.5)

    def reach_point(self, obs) -> tuple[float, np.ndarray]:
        """d_reach and the point attaining it: the closest to the goal of the points the robot sees it can
        drive to in a straight line (along each ray, short of the return by ``follow_distance`` and as far
        as the robot's body fits)."""
        if self.goal_free(obs):
            return 0.0, self.goal.copy()
        free = self.free_length(self.points(obs), self.angles, self.cfg.side_clearance)
        r = np.clip(np.minimum(np.asarray(obs["lidar"], float) - self.cfg.follow_distance, free), 0.0, None)
        world = self.to_world(obs, self.returns(r))
        d = np.hypot(*(world - self.goal).T)
        k = int(np.argmin(d))
        return float(d[k]), world[k]

    def decide(self, obs):
        p, d_goal, step = self.sense(obs)
        if self.mode == "follow":
            if self.hit_pending and float(np.min(obs["lidar"])) < self.cfg.follow_distance + 0.1:
                self.begin_boundary(p)  # the loop is closed where the robot reached the boundary
                self.hit_pending = False
            back = not self.hit_pending and self.back_at_hit(p, step, float(obs["pose"][2]))
            self.d_followed = min(self.d_followed, self.boundary_to_goal(obs))
            if back:
                self.status = "declared_unreachable"  # a full loop around the boundary, no leave point
                return self._action(0.0, 0.0)
            d_reach, target = self.reach_point(obs)
            if d_reach >= self.d_followed - self.LEAVE:
                return self._action(*self.follow(obs, self.hand))
            # leave: the robot sees free space closer to the goal than any boundary came; drive there
            self.mode, self.target = "leave", target
            self.hit, self.hit_pending = None, False  # the next local minimum starts a new loop
        if self.mode == "leave":
            bearing = _wrap(math.atan2(*(self.target - p)[::-1]) - float(obs["pose"][2]))
            left = math.dist(p, self.target)
            if (
                d_goal >= self.d_followed - self.LEAVE
                and left > 0.15
                and self.corridor_free(obs, bearing, left)
            ):
                v = self.cfg.cruise * max(0.0, math.cos(bearing)) ** 2 * min(1.0, left / 0.4 + 0.2)
                return self._action(v, 2.5 * bearing)
            self.mode = "to_goal"  # closer to the goal than the boundary came: motion to goal again
            self.h_min, self.idle, self.side = math.inf, 0.0, 0.0
        if self.goal_free(obs):
            self.h_min = min(self.h_min, d_goal)
            self.side = 0.0
            return self._action(*self.to_goal(obs))
        choice = self.choose(obs)
        turning = step < 0.2 * self.cfg.cruise * self.cfg.dt  # the heuristic is judged on the move
        rising = choice is None or (choice[1] > self.h_min + self.H_SLACK and not turning)
        self.idle = self.idle + self.cfg.dt if turning else 0.0
        if not rising and self.idle < self.STALL_S:
            bearing, h = choice
            self.h_min = min(self.h_min, h)
            self.side = math.copysign(1.0, _wrap(bearing - obs["goal"][1]))
            v = self.cfg.cruise * max(0.0, math.cos(bearing)) ** 2
            return self._action(v, 2.5 * bearing)
        # a local minimum of the heuristic: follow the boundary the way the robot was heading
        if self.hit is None and not self.hit_pending:
            side = self.side or (math.copysign(1.0, _wrap(choice[0] - obs["goal"][1])) if choice else 1.0)
            self.hand = "right" if side > 0 else "left"
            self.hit_pending, self.follow_point = True, self.blocking_point(obs)
        if self.hit is None:  # a new boundary: d_followed starts again
            self.d_followed = math.inf
        self.d_followed = min(self.d_followed, d_goal, self.boundary_to_goal(obs))
        self.mode = "follow"
        return self._action(*self.follow(obs, self.hand))

    def choose(self, obs) -> tuple[float, float] | None:
        """The node with the least heuristic distance, keeping to the current side of the goal ray."""
        nodes = self.nodes(obs)
        if not nodes:
            return None
        b_goal = float(obs["goal"][1])
        best = min(nodes, key=lambda n: n[1])
        if self.side:
            same = [n for n in nodes if math.copysign(1.0, _wrap(n[0] - b_goal)) == self.side]
            if same:
                kept = min(same, key=lambda n: n[1])
                if kept[1] <= best[1] + self.SWITCH:
                    return kept
        return best

    def boundary_to_goal(self, obs) -> float:
        """Closest distance to the goal of the sensed points of the boundary being followed."""
        ours = self.followed_chain(obs)
        if not ours.any():
            return math.inf
        world = self.to_world(obs, self.returns(np.asarray(obs["lidar"], float))[ours])
        return float(np.min(np.hypot(*(world - self.goal).T)))


def make_agent(name: str, cfg: AgentConfig = AgentConfig()) -> Agent:
    classes = {"planned": PlannedAgent, "bug0": Bug0, "bug1": Bug1, "bug2": Bug2, "tangentbug": TangentBug}
    if name not in classes:
        raise ValueError(f"unknown agent {name!r} (choose from {', '.join(AGENTS)})")
    return classes[name](cfg)
