"""The agents at the robot's own limits: the trackers' speeds and look-aheads from its top speed and
acceleration, each check looking as far ahead as the robot needs to stop, and a Jackal at top speed
stopping short of a wall its map lacks."""

from __future__ import annotations

import numpy as np
import pytest

from planner.scene import parse_scene
from sim.agents.base import Body, stopping_time
from sim.agents.guard import GuardConfig
from sim.agents.motion import MotionConfig
from sim.agents.planned import FOOTPRINT_CHECK, pursuit_for
from sim.constants import COMMAND_OMEGA, COMMAND_SPEED
from sim.control.pursuit import PursuitConfig
from sim.control.tracker import TrackerConfig
from sim.episode.config import EpisodeConfig, with_robot
from sim.episode.loop import run_episode
from sim.world.spec import PROFILES


def profile_body(name: str) -> Body:
    limits = PROFILES[name].limits
    return Body(max_speed=limits.max_speed, max_omega=limits.max_omega, max_accel=limits.max_accel)


def braking(body: Body, v: float) -> float:
    """Travel from a command of speed v to rest: a control period at v, then v^2 / 2a [m]."""
    return v * body.dt + (0.0 if body.max_accel is None else v * v / (2 * body.max_accel))


def test_qfree_s_disc_gets_the_trackers_defaults():
    assert pursuit_for(Body()) == PursuitConfig()
    assert PursuitConfig.for_robot(COMMAND_SPEED, COMMAND_OMEGA) == PursuitConfig()
    assert TrackerConfig.for_robot(COMMAND_SPEED, None) == TrackerConfig()


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_every_check_looks_as_far_as_the_robot_needs_to_stop(name):
    body = profile_body(name)
    top = body.max_speed
    pursuit = pursuit_for(body)
    assert pursuit.max_speed == top and pursuit.max_omega == body.max_omega
    # the regulated pursuit's arc check: collision_horizon seconds at the commanded speed, at every speed
    for v in np.linspace(0.05, top, 20):
        assert v * pursuit.collision_horizon >= braking(body, v) - 1e-12, (name, v)
    # its slow-down to the goal begins where its own deceleration limit can follow it from top speed
    assert pursuit.approach_distance >= top**2 / (2 * pursuit.max_decel)
    # the footprint plan's tracker: its slow-down to a drive's end never asks more than the robot's limit
    tracker = TrackerConfig.for_robot(top, body.max_accel)
    assert tracker.cruise <= top
    if body.max_accel is not None:
        assert tracker.approach_gain * tracker.cruise <= body.max_accel
        assert tracker.brake <= tracker.max_accel <= body.max_accel
    tracker = TrackerConfig.for_robot(top, body.max_accel, body.max_omega)
    assert tracker.turn_speed <= body.max_omega
    # the footprint plan's forward check and the guard's
    reach = max(
        FOOTPRINT_CHECK, tracker.cruise * stopping_time(body, tracker.cruise) + MotionConfig().body_margin
    )
    assert reach >= braking(body, tracker.cruise)
    for v in (MotionConfig().cruise, top):
        held = max(GuardConfig().horizon, stopping_time(body, v))
        assert v * held >= braking(body, v) - 1e-12


def corridor_with_a_wall(wall: bool) -> dict:
    """A 16 m x 3 m hall, the robot heading down it toward the goal, a wall across it at x = 10 (or not)."""
    obstacles = [{"name": "wall", "vertices": [[10, 0], [10.3, 0], [10.3, 3], [10, 3]]}] if wall else []
    return {
        "format": "qfree-scene/1",
        "name": "hall",
        "bounds": [0, 0, 16, 3],
        "robot": {"radius": 0.18},
        "margin": 0.05,
        "start": [1.0, 1.5, 0.0],
        "goal": [15.0, 1.5],
        "obstacles": obstacles,
    }


@pytest.mark.parametrize("agent", ["planned", "hybrid"])
def test_a_jackal_at_top_speed_stops_short_of_a_wall_its_map_lacks(agent):
    fields = with_robot(parse_scene(corridor_with_a_wall(True)), "jackal", "test")
    given = with_robot(parse_scene(corridor_with_a_wall(False)), "jackal", "test")["world"]
    config = EpisodeConfig(**fields, map=given, agent=agent, backend="kinematic", max_steps=400)
    result = run_episode(config)
    t = np.asarray(result.trajectory)
    speeds = np.hypot(*np.diff(t[:, 1:3], axis=0).T) / np.diff(t[:, 0])
    # it drove at its own speeds (the lattice tracker cruises at 0.8 of the top speed; the pursuit at it)
    assert speeds.max() >= (1.9 if agent == "hybrid" else 1.55), speeds.max()
    assert result.proofs["contacts"] == 0 and result.proofs["min_clearance_m"] > 0
    assert result.outcome.value != "success"
    assert t[:, 1].max() < 10.0 - 0.254  # the front never reached the wall
