"""The bump ring: a switch closes where an obstacle reaches the skirt in its sector, and only there; a robot
with it has no lidar; the Bug agents, born with touch sensors, reach goals with it alone."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.errors import UsageError
from planner.generate import generate_scene
from planner.scene import Obstacle, load_scene
from sim.env.nav import NavEnv
from sim.episode.config import EpisodeConfig
from sim.episode.loop import run_episode
from sim.world.bumper import Bumper
from sim.world.lidar import LidarConfig


def test_a_switch_closes_where_the_skirt_meets_an_obstacle_and_nowhere_else():
    b = Bumper()
    radius = 0.18
    angles = np.arange(b.rays) * (2 * math.pi / b.rays)
    for k in range(b.switches):
        # a wall square to the bearing of switch k's centre, 3 cm inside the skirt: only switch k and
        # perhaps its neighbours (the wall is wide) close; the one across stays open
        centre = k * 2 * math.pi / b.switches
        d = b.skirt(radius) - 0.03
        ranges = np.full(b.rays, 4.0)
        off = np.abs(np.remainder(angles - centre + math.pi, 2 * math.pi) - math.pi)
        facing = off < math.pi / 2
        ranges[facing] = d / np.cos(off[facing])
        read = b.read(ranges, radius)
        closed = read < b.open_reading(radius)
        assert closed[k] and not closed[(k + b.switches // 2) % b.switches], (k, closed)
        assert set(np.round(read, 9)) <= {round(b.skirt(radius), 9), round(b.open_reading(radius), 9)}
    # an obstacle beyond the skirt closes nothing; one just within a sector's edge closes that sector only
    assert not np.any(b.read(np.full(b.rays, b.skirt(radius) + 0.001), radius) < b.open_reading(radius))
    ranges = np.full(b.rays, 4.0)
    ranges[22] = b.skirt(radius)  # the last ray of sector 0 (bearings within 22 degrees of ahead)
    assert np.flatnonzero(b.read(ranges, radius) < b.open_reading(radius)).tolist() == [0]
    ranges[22], ranges[23] = 4.0, b.skirt(radius)  # the first of sector 1
    assert np.flatnonzero(b.read(ranges, radius) < b.open_reading(radius)).tolist() == [1]
    with pytest.raises(ValueError, match="split evenly"):
        Bumper(switches=7)


def test_the_env_observes_the_switches_instead_of_a_lidar():
    """A box 2 cm ahead of the body: the front switch is closed, the one behind open; the observation holds
    the 8 switches, not a scan."""
    from dataclasses import replace

    scene = load_scene("u_trap")
    x, y, theta = scene.start
    c, s = math.cos(theta), math.sin(theta)
    front = scene.robot_radius + 0.02

    def at(u, v):  # robot frame to world
        return (x + c * u - s * v, y + s * u + c * v)

    box = Obstacle("box", (at(front, -0.3), at(front + 0.2, -0.3), at(front + 0.2, 0.3), at(front, 0.3)), 0.5)
    near = replace(scene, obstacles=scene.obstacles + (box,))
    env = NavEnv(scene=near, backend="kinematic", bumper=Bumper())
    obs, _ = env.reset(seed=0)
    assert env.observation_space["lidar"].shape == (8,) and env.observation_space.contains(obs)
    closed = obs["lidar"] < env.sensed_range(near.robot_radius) - 1e-6
    assert closed[0] and not closed[4], obs["lidar"]
    assert np.allclose(obs["lidar"][closed], Bumper().skirt(near.robot_radius))
    env.close()
    with pytest.raises(ValueError, match="a robot with a bumper has no lidar"):
        NavEnv(scene=scene, backend="kinematic", bumper=Bumper(), lidar=LidarConfig())


def test_only_the_touch_agents_take_a_bump_ring():
    scene = load_scene("u_trap")
    with pytest.raises(
        UsageError, match="agent planned needs a lidar \\(a bump ring is for bug0, bug1, bug2\\)"
    ):
        EpisodeConfig(world=scene, agent="planned", sensor="bump")
    with pytest.raises(UsageError, match="a robot with a bump ring has no lidar to give a range or rays"):
        EpisodeConfig(world=scene, agent="bug0", sensor="bump", lidar_range=2.0)
    with pytest.raises(UsageError, match="sensor: must be one of lidar, bump"):
        EpisodeConfig(world=scene, agent="bug0", sensor="sonar")


@pytest.mark.parametrize(("agent", "family"), [("bug0", "convex-sparse"), ("bug1", "u-trap")])
def test_a_bug_reaches_the_goal_by_touch_alone(agent, family):
    """Bug0 on ``convex-sparse`` scene 0 and Bug1 round the ``u-trap`` scene 0's cup (kinematic) reach the
    goal with only the bump ring and without a contact (the switches close 5 cm before the body touches)."""
    config = EpisodeConfig(
        world=generate_scene(family, 0, 0),
        agent=agent,
        backend="kinematic",
        sensor="bump",
        think="model",
        time_limit="theory",  # as the grid runs it: Bug1 walks the cup round, past 300 s at its speed
    )
    r = run_episode(config)
    assert r.outcome == "success" and r.proofs["contacts"] == 0, r.outcome
    assert r.hits  # it met an obstacle it could only have felt
