"""What stands between the world and the agent: the layers an env's observation and command pass through.

The env's core (:class:`~sim.env.nav.NavEnv`) reads the true pose and the backend's ranges and hands them,
as a :class:`Reading`, through its layers in order; each layer is one concern and may change the reading,
the command on its way to the wheels, or both:

- :class:`Ramp`: the robot's controller lets the commanded speed and turn rate change only as fast as its
  acceleration limits allow (as ``diff_drive_controller``'s ``max_acceleration`` does on a ROS robot);
- :class:`NoisySenses`: the odometry drifts, the lidar is noisy, the wheels err (:mod:`sim.world.noise`);
- :class:`BumpRing`: the robot has no lidar, only a ring of contact switches (:mod:`sim.world.bumper`);
- :class:`Localisation`: the pose is a particle filter's estimate on the scene's map
  (:mod:`sim.agents.localise`), fed the (noisy) odometry and the (noisy) ranges.

The proofs, the reward and the outcome are the core's, on the true motion; a layer changes only what the
agent is told and how its command reaches the wheels. A layer that draws at random draws from the env's
generator at reset, in the layers' order (the noise before the filter: the noise is the same with or
without it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from sim.world.bumper import Bumper
from sim.world.lidar import LidarConfig
from sim.world.noise import Noise, NoiseState

BUMPER_CAST = 1.0
"""How far a bumper's skirt rays are cast: beyond any skirt a scene's robot has [m]."""


@dataclass(slots=True)
class Reading:
    """One observation on its way to the agent: the pose (x, y [m], theta [rad] in [-pi, pi]) and the range
    sensor's values [m]."""

    x: float
    y: float
    th: float
    ranges: np.ndarray


class Sense(Protocol):
    """A layer: reset with the env at each reset, then asked for every command, move and observation."""

    def reset(self, env) -> None: ...

    def command(self, v: float, omega: float) -> tuple[float, float]: ...

    def moved(self, distance: float) -> None: ...

    def observe(self, reading: Reading, first: bool) -> Reading: ...


class Ramp:
    """The robot's acceleration limits (:class:`~sim.world.spec.Limits`): each control step the command
    reaching the wheels moves from the last one toward the agent's by at most ``max_accel * dt`` in speed
    and ``max_alpha * dt`` in turn rate (a limit that is None: at once), starting from rest at reset."""

    def __init__(self, max_accel: float | None, max_alpha: float | None) -> None:
        self.max_accel = max_accel
        self.max_alpha = max_alpha
        self.dt = 0.0
        self.v = self.omega = 0.0

    def reset(self, env) -> None:
        self.dt = env.dt
        self.v = self.omega = 0.0

    def command(self, v: float, omega: float) -> tuple[float, float]:
        self.v = _toward(self.v, v, self.max_accel, self.dt)
        self.omega = _toward(self.omega, omega, self.max_alpha, self.dt)
        return self.v, self.omega

    def moved(self, distance: float) -> None:
        pass

    def observe(self, reading: Reading, first: bool) -> Reading:
        return reading


def _toward(now: float, want: float, rate: float | None, dt: float) -> float:
    """``want``, or as near it from ``now`` as ``rate`` allows over ``dt``."""
    if rate is None:
        return want
    step = rate * dt
    return min(now + step, max(now - step, want))


class NoisySenses:
    """The episode's noise (:class:`~sim.world.noise.Noise`): drawn at reset from the env's generator, it
    offsets the pose the agent is told by the odometry's drift, adds noise and dropouts to the lidar, and
    delays and scales the wheels' speeds."""

    def __init__(self, noise: Noise, range_max: float) -> None:
        self.noise = noise
        self.range_max = range_max
        self.state: NoiseState | None = None

    def reset(self, env) -> None:
        from sim.world.robot import RobotConfig  # PyBullet's module: only when the noise needs the track

        track = RobotConfig(radius=env.scene.robot_radius, footprint=env.scene.footprint).track
        rng = np.random.default_rng(env.np_random.integers(2**63))
        self.state = NoiseState(self.noise, rng, track, env.dt)

    def command(self, v: float, omega: float) -> tuple[float, float]:
        return self.state.command(v, omega)

    def moved(self, distance: float) -> None:
        self.state.moved(distance)

    def observe(self, reading: Reading, first: bool) -> Reading:
        drift = self.state.drift
        reading.x, reading.y = reading.x + float(drift[0]), reading.y + float(drift[1])
        reading.ranges = self.state.ranges(reading.ranges, self.range_max)
        return reading

    def record(self) -> dict:
        """What the episode's noise drew (wheel gains, the pose observation's drift now)."""
        return self.state.record()


class BumpRing:
    """A robot with a bump ring and no lidar: the backend casts :attr:`Bumper.rays` rays of
    :data:`BUMPER_CAST` (:meth:`lidar`) and the observation's ``lidar`` holds the switches they close."""

    def __init__(self, bumper: Bumper) -> None:
        self.bumper = bumper
        self.radius = 0.0

    def lidar(self) -> LidarConfig:
        """The rays the backend casts for the ring's switches."""
        return LidarConfig(rays=self.bumper.rays, range_max=BUMPER_CAST)

    def reset(self, env) -> None:
        self.radius = env.scene.robot_radius

    def command(self, v: float, omega: float) -> tuple[float, float]:
        return v, omega

    def moved(self, distance: float) -> None:
        pass

    def observe(self, reading: Reading, first: bool) -> Reading:
        reading.ranges = self.bumper.read(reading.ranges, self.radius)
        return reading


class Localisation:
    """The pose the agent is told is a particle filter's (:class:`~sim.agents.localise.ParticleFilter`) on
    the scene's map, started at the true pose at reset and fed each step's reading (its odometry pose and
    ranges, as the layers before this one left them)."""

    def __init__(self, lidar: LidarConfig) -> None:
        self.lidar = lidar
        self.filter = None

    def reset(self, env) -> None:
        from sim.agents.localise import ParticleFilter

        x, y, th = (float(q) for q in env.backend.pose)
        self.filter = ParticleFilter(
            env.scene.as_map(),
            (x, y, math.atan2(math.sin(th), math.cos(th))),
            self.lidar.angles,
            self.lidar.range_max,
            int(env.np_random.integers(2**63)),
            mount=self.lidar.mount,
        )

    def command(self, v: float, omega: float) -> tuple[float, float]:
        return v, omega

    def moved(self, distance: float) -> None:
        pass

    def observe(self, reading: Reading, first: bool) -> Reading:
        pose = (reading.x, reading.y, reading.th)
        est = self.filter.estimate() if first else self.filter.step(pose, reading.ranges)
        reading.x, reading.y, reading.th = (float(v) for v in est)
        return reading


def layers(
    noise: Noise, bumper: Bumper | None, localize: bool, lidar: LidarConfig, accel=(None, None)
) -> list[Sense]:
    """The layers an env with these options passes its readings through, in order (the robot's acceleration
    limits ``accel``, (linear, angular) or None each, first: they shape the command the wheels then err
    on; the noise next; the filter last: it reads what the robot senses)."""
    out: list[Sense] = []
    if any(a is not None for a in accel):
        out.append(Ramp(*accel))
    if noise.active:
        out.append(NoisySenses(noise, lidar.range_max))
    if bumper is not None:
        out.append(BumpRing(bumper))
    if localize:
        out.append(Localisation(lidar))
    return out
