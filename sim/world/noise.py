"""Noisy senses and wheels: what ``lidar_noise``, ``odom`` and ``actuation`` (:mod:`planner.perturb`) do to an
episode, seeded by the env's reset seed and applied the same way in PyBullet and the kinematic world.

The proofs and the outcome are always computed on the true motion; only what the agent observes (the lidar,
the pose, the goal's distance and bearing read from that pose) and how its commands reach the wheels change.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class Noise:
    lidar_sigma: float = 0.0
    """Gaussian noise on every lidar return (a ray that saw nothing still reads the maximum) [m]."""
    lidar_dropout: float = 0.0
    """Probability that a ray is lost (reads the lidar's maximum range) [-]."""
    odom_sigma: float = 0.0
    """Random-walk drift of the pose observation per square root of metre travelled [m/sqrt(m)]."""
    wheel_gain: float = 0.0
    """Each wheel's speed is off by a gain error drawn once per episode, uniform in ``[-G, G]`` [-]."""
    wheel_sigma: float = 0.0
    """... and by one drawn again every control step, Gaussian with this standard deviation [-]."""
    delay_s: float = 0.0
    """Every command reaches the wheels this late (rounded to whole control steps) [s]."""

    @classmethod
    def from_ops(cls, ops) -> Noise:
        """The noise of ``lidar_noise``, ``odom`` and ``actuation`` operations (others are ignored)."""
        kw: dict[str, float] = {}
        for op in ops:
            if op.name == "lidar_noise":
                kw["lidar_sigma"], kw["lidar_dropout"] = op.value, float(op.value2 or 0.0)
            elif op.name == "odom":
                kw["odom_sigma"] = op.value
            elif op.name == "actuation":
                kw["wheel_gain"] = op.value
            elif op.name == "wheel_noise":
                kw["wheel_sigma"] = op.value
            elif op.name == "delay":
                kw["delay_s"] = op.value
        return cls(**kw)

    @property
    def active(self) -> bool:
        return any(
            (
                self.lidar_sigma,
                self.lidar_dropout,
                self.odom_sigma,
                self.wheel_gain,
                self.wheel_sigma,
                self.delay_s,
            )
        )


class NoiseState:
    """One episode's draws: the wheel gains at reset, then the lidar noise and the drift step by step."""

    def __init__(self, noise: Noise, rng: np.random.Generator, track: float, dt: float = 0.1) -> None:
        self.noise = noise
        self.rng = rng
        self.track = track
        self.late: deque[tuple[float, float]] = deque([(0.0, 0.0)] * round(noise.delay_s / dt))
        """Commands given and not yet at the wheels, oldest first (``delay``): the robot stands at first."""
        g = noise.wheel_gain
        self.gains = (0.0, 0.0) if g == 0 else tuple(float(v) for v in rng.uniform(-g, g, 2))
        """(left, right) wheel gain errors [-]."""
        self.drift = np.zeros(2)
        """The pose observation's offset from the truth now [m]."""

    def command(self, v: float, omega: float) -> tuple[float, float]:
        """(v, omega) as the wheels execute it: the command given ``delay`` ago, each wheel's speed scaled
        by 1 + its gain error (the episode's, plus this step's draw)."""
        if self.late:
            self.late.append((v, omega))
            v, omega = self.late.popleft()
        gl, gr = self.gains
        s = self.noise.wheel_sigma
        if s > 0:  # drawn every step, whether it moves or not: the draws do not depend on the commands
            dl, dr = self.rng.normal(0.0, s, 2)
            gl, gr = gl + float(dl), gr + float(dr)
        if gl == gr == 0.0:
            return v, omega
        b = self.track
        left, right = (v - omega * b / 2) * (1 + gl), (v + omega * b / 2) * (1 + gr)
        return (left + right) / 2, (right - left) / b

    def moved(self, distance: float) -> None:
        """The robot travelled ``distance``: the drift takes a random-walk step."""
        s = self.noise.odom_sigma
        if s > 0 and distance > 0:
            self.drift = self.drift + self.rng.normal(0.0, s * math.sqrt(distance), 2)

    def ranges(self, ranges: np.ndarray, range_max: float) -> np.ndarray:
        n = self.noise
        if n.lidar_sigma == 0 and n.lidar_dropout == 0:
            return ranges
        out = np.asarray(ranges, float)
        if n.lidar_sigma > 0:  # a ray that saw nothing reads the maximum, noise or not
            seen = out < range_max - 1e-6
            out = np.where(
                seen, np.minimum(out + self.rng.normal(0.0, n.lidar_sigma, len(out)), range_max - 1e-3), out
            )
        if n.lidar_dropout > 0:
            out = np.where(self.rng.random(len(out)) < n.lidar_dropout, range_max, out)
        return np.clip(out, 0.0, range_max)

    def record(self) -> dict:
        """What was drawn, for the report."""
        return {
            "wheel_gains": [round(g, 9) for g in self.gains],
            "final_drift_m": [round(float(d), 9) for d in self.drift],
        }
