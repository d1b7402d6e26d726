"""No tunnelling at the Jackal's top speed: driven at full throttle (2 m/s, its 20 m/s^2) into one BARN
cylinder (0.15 m across), the 240 Hz physics stops it at the cylinder's face and the contact proof calls it
a collision at once (a substep moves it 8.3 mm)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.scene import FORMAT, parse_scene
from sim.constants import Outcome
from sim.env.nav import NavEnv, Rules
from sim.episode.config import with_robot

R8 = 0.075 / math.cos(math.pi / 8)
"""The 8-gon that contains a BARN cylinder reaches this far at its corners [m]."""


@pytest.mark.parametrize("offset", [0.0, 0.15])
def test_the_jackal_at_top_speed_stops_at_a_barn_cylinders_face(offset):
    cylinder = [
        [
            offset + R8 * math.cos(2 * math.pi * (k + 0.5) / 8),
            6.0 + R8 * math.sin(2 * math.pi * (k + 0.5) / 8),
        ]
        for k in range(8)
    ]
    scene = parse_scene(
        {
            "format": FORMAT,
            "name": "ram",
            "bounds": [-3, -1, 3, 12],
            "robot": {"profile": "jackal"},
            "start": [0, 0, math.pi / 2],
            "goal": [0, 11],
            "obstacles": [{"name": "cylinder", "vertices": cylinder, "height": 1}],
        }
    )
    world = with_robot(scene, "jackal")["world"]
    env = NavEnv(world, robot="jackal", rules=Rules(contact_ends=True), optimum=False)
    env.reset(seed=0)
    fastest = 0.0
    try:
        for _ in range(100):
            _, _, done, cut, _ = env.step(np.array([1.0, 0.0]))
            trail = np.array(env.trail)
            fastest = max(fastest, math.hypot(*(trail[-1, 1:3] - trail[-2, 1:3])) / env.dt)
            if done or cut:
                break
        front = env.trail[-1][2] + 0.508 / 2  # the bumper's face, the cylinder's centre within its width
        assert env.outcome == Outcome.COLLISION
        assert fastest > 1.9  # it was at its top speed
        assert front < 6.0 - 0.075 + 0.02  # within 2 cm of its near side: a substep, a glancing yaw
    finally:
        env.close()
