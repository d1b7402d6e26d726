"""Thinking charged to simulated time (``think``): the agent's clock, what the robot does while it thinks,
the counted-work model (deterministic, charging the plan), and the config's checks."""

from __future__ import annotations

import numpy as np
import pytest

from planner.errors import UsageError
from planner.generate import generate_scene
from sim.agents import work
from sim.episode.config import EpisodeConfig
from sim.episode.loop import run_episode
from sim.episode.think import RATES, Clock, model_seconds


def test_a_command_applies_from_the_control_step_in_which_its_thinking_ends():
    c = Clock(0.1)
    assert c.free(0)
    assert c.decided(0, "a", 0.05) == pytest.approx(0.05)
    assert c.due(0) == "a"  # ready within step 0: applies for all of it
    assert c.free(1)
    c.decided(1, "b", 0.25)  # ready at 0.35 s, in step 3
    assert [c.free(k) for k in (2, 3, 4)] == [False, False, True]
    assert c.due(1) is None and c.due(2) is None and c.due(3) == "b"
    c.decided(4, "c", 0.1)  # ready at 0.5 s exactly: step 5
    assert c.due(4) is None and c.due(5) == "c"
    s = c.summary(1.0)
    assert s["decisions"] == 3 and s["thinking_s"] == pytest.approx(0.4) and s["share"] == pytest.approx(0.4)
    assert s["max_s"] == 0.25 and s["p50_s"] == 0.1


def test_a_last_decision_cut_by_the_end_counts_up_to_it():
    c = Clock(0.1)
    c.decided(0, "a", 5.0)
    assert c.summary(1.0)["share"] == pytest.approx(1.0)


SCENE = generate_scene("convex-sparse", 0, 0)


def episode(agent="bug0", **kw):
    return run_episode(EpisodeConfig(world=SCENE, agent=agent, backend="kinematic", geometry=False, **kw))


def first_change(r) -> int:
    """The first trajectory row whose pose (x, y, theta) differs from the start's."""
    pose = np.asarray(r.trajectory)[:, 1:4]
    return int(np.flatnonzero(np.abs(pose - pose[0]).max(axis=1) > 1e-6)[0])


def test_while_it_thinks_the_robot_stands_before_its_first_command():
    r = episode(think="model", latency=0.5)
    assert first_change(r) == 6  # commands apply from step 5 (0.5 s and the model's sub-ms cost): row 6
    none = episode()
    assert first_change(none) == 1
    assert r.first_motion_s == pytest.approx(0.5, abs=0.01) and none.first_motion_s == 0.0
    assert r.think["p50_s"] >= 0.5 and r.think["decisions"] < r.steps / 4  # one decision per 6 steps


def test_decisions_cheaper_than_a_period_leave_the_motion_as_it_was():
    a, b = episode(), episode(think="model")
    assert a.trajectory == b.trajectory and a.outcome == b.outcome
    assert b.think["decisions"] == b.steps and 0 < b.think["share"] < 0.05


def test_the_model_is_deterministic_and_charges_the_plan():
    a, b = episode("planned", think="model"), episode("planned", think="model")
    assert a.think == b.think and a.trajectory == b.trajectory
    reactive = episode("bug0", think="model")
    assert a.think["max_s"] > reactive.think["max_s"]  # the first decision holds the plan
    assert a.first_motion_s > reactive.first_motion_s > 0


def test_a_plan_is_counted_as_work():
    before = work.snapshot()
    episode("planned", think="model", max_steps=2)
    done = work.since(before)
    assert done["graph_vertices"] > 0 and done["map_vertices"] > 0 and done["rays"] > 0
    assert model_seconds(done) == pytest.approx(sum(RATES[k] * n for k, n in done.items()), rel=1e-12)


def test_measured_thinking_traces_each_decision():
    r = episode(think="measured", max_steps=20)
    costs = [c for c, _ in r.timing["decisions"]]
    assert len(costs) == r.think["decisions"] and all(c > 0 for c in costs)


def test_the_config_checks_think_and_latency():
    with pytest.raises(UsageError, match="think: must be one of none, model, measured"):
        EpisodeConfig(world=SCENE, think="fast")
    with pytest.raises(UsageError, match="latency: a latency needs thinking charged"):
        EpisodeConfig(world=SCENE, latency=0.1)
    with pytest.raises(UsageError, match="latency: must be 0 to 10 s"):
        EpisodeConfig(world=SCENE, think="model", latency=11.0)
