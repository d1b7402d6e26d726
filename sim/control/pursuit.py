"""Path tracking: regulated pure pursuit (Macenski et al. 2023, Nav2's Regulated Pure Pursuit) and plain.

Pure pursuit (Coulter 1992) steers toward a carrot on the path at lookahead distance L, on the arc of
curvature ``kappa = 2 y / L^2`` (y the carrot's lateral offset in the robot frame). The regulated form adds:
a carrot at integrated path distance (the robot's progress s only moves forward, the carrot is interpolated
at s + L), a lookahead proportional to speed, speed reduced on tight curvature and near the goal,
rotate-in-place when the carrot is far off the nose, acceleration limits on v and omega, and a forward
collision check of the commanded arc against the C-space of the bare footprint.

Pure python and numpy: the controller is also used by the agents against a kinematic test world.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from sim.constants import COMMAND_OMEGA, COMMAND_SPEED


@dataclass(frozen=True, slots=True)
class PursuitConfig:
    """Regulated pure pursuit tunables (SI units)."""

    max_speed: float = COMMAND_SPEED
    """Cruise speed [m/s]."""
    lookahead_time: float = 0.5
    """Lookahead = speed * lookahead_time, clamped [s]."""
    min_lookahead: float = 0.12
    """Smallest lookahead [m]."""
    max_lookahead: float = 0.45
    """Largest lookahead [m]."""
    min_radius: float = 0.7
    """Curvature regulation: below this turning radius speed scales with radius [m]."""
    min_regulated_speed: float = 0.07
    """Floor of the curvature-regulated speed [m/s]."""
    approach_distance: float = 0.5
    """Slow-down begins this far (along the path) from the goal [m]."""
    min_approach_speed: float = 0.05
    """Speed floor while approaching the goal [m/s]."""
    rotate_threshold: float = 0.6
    """Rotate in place while the carrot is more than this off the nose [rad]."""
    rotate_speed: float = 1.6
    """Turn rate while rotating in place [rad/s]."""
    max_accel: float = 0.8
    """Acceleration limit [m/s^2]."""
    max_decel: float = 1.5
    """Deceleration limit [m/s^2]."""
    max_angular_accel: float = 5.0
    """Angular acceleration limit [rad/s^2]."""
    max_omega: float = COMMAND_OMEGA
    """Turn rate limit [rad/s]."""
    goal_tolerance: float = 0.03
    """Goal reached within this distance [m]."""
    collision_horizon: float = 0.6
    """Forward collision check looks this far ahead along the commanded arc [s]..."""
    min_check: float = 0.1
    """...and at least this far [m]: a robot blocked at a crawl does not creep up on what blocks it."""

    @classmethod
    def for_robot(
        cls, max_speed: float, max_omega: float, stop_s: float = 0.0, dt: float = 0.1
    ) -> PursuitConfig:
        """The defaults, for a robot with this top speed and turn rate that needs ``stop_s`` [s] of travel at
        its top speed to stop after a control period ``dt`` (:func:`sim.agents.base.stopping_time`): the
        slow-down to the goal begins where the deceleration limit can still follow it, and the collision check
        looks ahead at least that stopping time; each is the default's where that is larger (qfree's disc:
        exactly the defaults). The lookahead keeps its 0.45 m cap: one of 0.5 s at a Jackal's 2 m/s (1 m)
        cut the corners of u-trap scenes in PyBullet and left its hybrid wedged at 1 cm from a wall on one
        of them (``qfree compare --family u-trap --episodes 4 --seed 700 --robot jackal``)."""
        base = cls()
        return cls(
            max_speed=max_speed,
            max_omega=max_omega,
            approach_distance=max(
                base.approach_distance, max_speed**2 / (2 * base.max_decel) + max_speed * dt
            ),
            collision_horizon=max(base.collision_horizon, stop_s),
        )


CONTROLLERS = ("regulated", "plain")
"""The planned agent's trackers, by name (:class:`RegulatedPurePursuit`, :class:`PlainPursuit`)."""
PLAIN = PursuitConfig(max_speed=0.4, min_lookahead=0.5, max_lookahead=0.5)
"""The baseline: fixed 0.5 m lookahead, constant 0.4 m/s, no regulation (see :class:`PlainPursuit`)."""


@dataclass
class TrackedPath:
    """A polyline with cumulative arc length, for interpolation by path distance."""

    points: np.ndarray
    cum: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, float)
        keep = np.ones(len(pts), bool)
        keep[1:] = np.hypot(*np.diff(pts, axis=0).T) > 1e-12
        self.points = pts[keep] if keep.sum() >= 2 else pts[[0, -1]]
        seg = np.hypot(*np.diff(self.points, axis=0).T)
        self.cum = np.concatenate([[0.0], np.cumsum(seg)])

    @property
    def length(self) -> float:
        return float(self.cum[-1])

    def at(self, s: float) -> np.ndarray:
        s = min(max(s, 0.0), self.length)
        k = int(np.searchsorted(self.cum, s, side="right") - 1)
        k = min(k, len(self.points) - 2)
        seg = self.cum[k + 1] - self.cum[k]
        t = 0.0 if seg <= 0 else (s - self.cum[k]) / seg
        return self.points[k] + t * (self.points[k + 1] - self.points[k])

    def project(self, p: np.ndarray, s_from: float, s_to: float) -> tuple[float, float]:
        """Path distance of the point of path[s_from, s_to] nearest to p, and that distance."""
        a = self.points[:-1]
        b = self.points[1:]
        d = b - a
        l2 = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
        t = np.clip(np.einsum("ij,ij->i", p - a, d) / l2, 0.0, 1.0)
        s = self.cum[:-1] + t * np.sqrt(l2)
        s = np.clip(s, s_from, s_to)
        # positions at the (window-clipped) path distances
        k = np.clip(np.searchsorted(self.cum, s, side="right") - 1, 0, len(self.points) - 2)
        seg = np.maximum(self.cum[k + 1] - self.cum[k], 1e-300)
        q = self.points[k] + ((s - self.cum[k]) / seg)[:, None] * (self.points[k + 1] - self.points[k])
        dist = np.hypot(*(q - p).T)
        i = int(np.argmin(dist))
        return float(s[i]), float(dist[i])

    def distance(self, p: np.ndarray) -> float:
        """Distance from p to the whole polyline (cross-track error) [m]."""
        return self.project(np.asarray(p, float), 0.0, self.length)[1]


@dataclass
class Command:
    v: float
    omega: float
    carrot: tuple[float, float]
    lookahead: float
    progress: float
    """Path distance reached [m]."""
    done: bool
    blocked: bool = False
    """The forward collision check stopped the robot."""


class RegulatedPurePursuit:
    """Regulated pure pursuit on one path. Call :meth:`step` at the control rate."""

    def __init__(
        self,
        waypoints,
        config: PursuitConfig = PursuitConfig(),
        is_free: Callable[[float, float], bool] | None = None,
    ) -> None:
        self.path = TrackedPath(np.asarray(waypoints, float))
        self.cfg = config
        self.is_free = is_free
        self.s = 0.0
        self.v = 0.0
        self.omega = 0.0
        self.done = False

    def _limit(self, v: float, omega: float, dt: float) -> tuple[float, float]:
        c = self.cfg
        dv = v - self.v
        dv = min(dv, c.max_accel * dt) if dv > 0 else max(dv, -c.max_decel * dt)
        dw = max(-c.max_angular_accel * dt, min(c.max_angular_accel * dt, omega - self.omega))
        return self.v + dv, max(-c.max_omega, min(c.max_omega, self.omega + dw))

    def _arc_free(self, pose, v: float, omega: float) -> bool:
        if self.is_free is None or v <= 0:
            return True
        x, y, th = pose
        dt = 0.05
        scale = max(1.0, self.cfg.min_check / (v * self.cfg.collision_horizon))
        v, omega = v * scale, omega * scale  # the same arc, checked at least min_check far
        for _ in range(int(self.cfg.collision_horizon / dt)):
            th += omega * dt / 2
            x += v * math.cos(th) * dt
            y += v * math.sin(th) * dt
            th += omega * dt / 2
            if not self.is_free(x, y):
                return False
        return True

    def step(self, pose: tuple[float, float, float], dt: float) -> Command:
        c = self.cfg
        x, y, th = pose
        p = np.array([x, y])
        path = self.path
        # progress along the path: never backwards, searched a little ahead of the last value
        self.s, _ = path.project(p, self.s, min(path.length, self.s + max(1.0, 3 * c.max_lookahead)))
        goal = path.points[-1]
        to_goal = float(np.hypot(*(goal - p)))
        remaining = path.length - self.s
        if self.done or (to_goal <= c.goal_tolerance and remaining <= c.max_lookahead + c.goal_tolerance):
            self.done = True
            self.v, self.omega = 0.0, 0.0
            return Command(0.0, 0.0, tuple(goal), 0.0, self.s, True)
        lookahead = min(max(abs(self.v) * c.lookahead_time, c.min_lookahead), c.max_lookahead)
        carrot = path.at(self.s + lookahead)
        if remaining <= lookahead:
            carrot = goal
        dx, dy = carrot - p
        cx = math.cos(th) * dx + math.sin(th) * dy
        cy = -math.sin(th) * dx + math.cos(th) * dy
        heading_error = math.atan2(cy, cx)
        if abs(heading_error) > c.rotate_threshold:
            v, omega = self._limit(0.0, math.copysign(c.rotate_speed, heading_error), dt)
            v = max(v, 0.0) if self.v >= 0 else v
        else:
            l2 = max(cx * cx + cy * cy, 1e-12)
            kappa = 2.0 * cy / l2
            v = c.max_speed
            radius = 1.0 / abs(kappa) if kappa != 0 else math.inf
            if radius < c.min_radius:
                v = max(c.max_speed * radius / c.min_radius, c.min_regulated_speed)
            if remaining < c.approach_distance:
                v = min(v, max(c.max_speed * remaining / c.approach_distance, c.min_approach_speed))
            v, _ = self._limit(v, 0.0, dt)
            omega = v * kappa
            omega = max(-c.max_omega, min(c.max_omega, omega))
            # omega follows the arc for the (rate-limited) speed; limit its change as well
            dw = max(-c.max_angular_accel * dt, min(c.max_angular_accel * dt, omega - self.omega))
            omega = self.omega + dw
            if abs(omega) >= c.max_omega and kappa != 0:
                v = min(v, abs(omega / kappa))
        blocked = not self._arc_free(pose, v, omega)
        if blocked:
            v = 0.0
        self.v, self.omega = v, omega
        return Command(v, omega, (float(carrot[0]), float(carrot[1])), lookahead, self.s, False, blocked)


class PlainPursuit(RegulatedPurePursuit):
    """Plain pure pursuit: fixed lookahead, constant speed, no regulation, limits or collision check."""

    def __init__(self, waypoints, config: PursuitConfig = PLAIN, is_free=None) -> None:
        super().__init__(waypoints, config, None)

    def step(self, pose, dt: float) -> Command:
        c = self.cfg
        x, y, th = pose
        p = np.array([x, y])
        path = self.path
        self.s, _ = path.project(p, self.s, min(path.length, self.s + 2.0))
        goal = path.points[-1]
        if self.done or (float(np.hypot(*(goal - p))) <= c.goal_tolerance):
            self.done = True
            return Command(0.0, 0.0, tuple(goal), 0.0, self.s, True)
        carrot = path.at(self.s + c.min_lookahead)
        dx, dy = carrot - p
        cx = math.cos(th) * dx + math.sin(th) * dy
        cy = -math.sin(th) * dx + math.cos(th) * dy
        kappa = 2.0 * cy / max(cx * cx + cy * cy, 1e-12)
        v = c.max_speed if path.length - self.s > c.goal_tolerance else c.min_approach_speed
        omega = max(-c.max_omega, min(c.max_omega, v * kappa))
        self.v, self.omega = v, omega
        return Command(v, omega, (float(carrot[0]), float(carrot[1])), c.min_lookahead, self.s, False)
