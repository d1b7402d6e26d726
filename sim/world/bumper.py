"""A bump ring: contact switches round a disc robot's body, for the agents born with touch sensors (the Bug
family: Lumelsky and Stepanov's robot senses an obstacle only where it touches it).

The ring is a skirt that stands ``reach`` beyond the body, cut into ``switches`` equal sectors; a switch
closes when an obstacle reaches the skirt anywhere in its sector. The robot has no lidar: what the agent
reads in the observation's ``lidar`` slot is one value a switch, on the bearing of its sector's centre: the
skirt's radius (``radius + reach``, an obstacle there) when closed, :meth:`Bumper.open_reading` when open.
No distance is sensed, only which switches are closed. The skirt is sampled by :attr:`Bumper.rays` rays
from the centre (a corner that stands between two of them by less than their spacing at the skirt, under
5 mm, is missed), cast as the lidar's are.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

OPEN_MARGIN = 0.02
"""An open switch reads this beyond the skirt: the agent's sensor range, that a closed one is short of [m]."""


@dataclass(frozen=True, slots=True)
class Bumper:
    switches: int = 8
    """Contact switches round the body, equal sectors, the first centred straight ahead [-]."""
    reach: float = 0.05
    """How far the skirt stands beyond the body: a switch closes this far from the collision shape, so a
    robot that stops within it has not touched [m]."""
    rays: int = 360
    """Rays the skirt is sampled with, over the full turn (a multiple of ``switches``) [-]."""

    def __post_init__(self) -> None:
        if self.switches < 2 or self.rays % self.switches:
            raise ValueError(f"a bumper's rays ({self.rays}) split evenly into its {self.switches} switches")
        if not 0.0 < self.reach <= 0.5:
            raise ValueError(f"a bumper's reach is above 0 and at most 0.5 m, got {self.reach!r}")

    @property
    def angles(self) -> np.ndarray:
        """The switches' centre bearings in the robot frame [rad]."""
        return np.arange(self.switches) * (2 * math.pi / self.switches)

    def skirt(self, radius: float) -> float:
        """The skirt's radius about the robot's centre [m]."""
        return radius + self.reach

    def open_reading(self, radius: float) -> float:
        """What an open switch reads, the sensor's range as the agent is told it [m]."""
        return self.skirt(radius) + OPEN_MARGIN

    def read(self, ranges: np.ndarray, radius: float) -> np.ndarray:
        """The switches from the skirt's rays (``rays`` ranges from the centre, ray 0 ahead,
        counter-clockwise): closed ones read the skirt's radius, open ones :meth:`open_reading`."""
        r = np.asarray(ranges, float)
        if r.shape != (self.rays,):
            raise ValueError(f"a bumper reads {self.rays} rays, got {r.shape}")
        per = self.rays // self.switches
        # sector k spans the rays within half a sector of its centre: rotate by half a sector first
        sectors = np.roll(r, per // 2).reshape(self.switches, per)
        closed = sectors.min(axis=1) <= self.skirt(radius)
        return np.where(closed, self.skirt(radius), self.open_reading(radius))
