"""What an agent keeps between decisions and how far ahead it commits, measured (:mod:`sim.agents.state`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.generate import generate_scene
from sim.agents import AgentConfig, make_agent
from sim.agents.state import look_ahead_m, state_bytes
from sim.episode.config import EpisodeConfig
from sim.episode.loop import run_episode


class Holder:
    def __init__(self):
        self.cfg = AgentConfig()
        self.walked = [(0.0, 0.0)] * 10_000  # a record for the report: not state


def test_state_counts_arrays_once_and_leaves_out_the_config_and_the_records():
    h = Holder()
    base = state_bytes(h)
    assert base == 0
    h.a = np.zeros(1000)
    h.b = h.a  # the same array, held twice
    with_array = state_bytes(h)
    assert 8000 <= with_array < 8400
    h.points = [(1.0, 2.0)] * 3
    assert state_bytes(h) > with_array


def test_a_closure_holds_what_it_captures():
    h = Holder()
    big = np.zeros(500)
    h.test = lambda x: big[0] + x
    assert state_bytes(h) >= 4000


def test_look_ahead_is_the_farthest_committed_point():
    class A:
        waypoints = [(0.0, 0.0), (3.0, 4.0), (1.0, 0.0)]

    assert look_ahead_m(A(), (0.0, 0.0, 0.0)) == pytest.approx(5.0)
    assert look_ahead_m(make_agent("bug0", AgentConfig()), (0.0, 0.0, 0.0)) == 0.0


def test_the_episode_reports_what_places_each_agent():
    scene = generate_scene("convex-sparse", 0, 0)

    def run(agent):
        return run_episode(EpisodeConfig(world=scene, agent=agent, backend="kinematic", geometry=False))

    planned, vfh, bug1 = run("planned"), run("vfh"), run("bug1")
    d = math.dist(scene.start[:2], scene.goal)
    assert planned.look_ahead_m >= d - 0.5 and vfh.look_ahead_m == bug1.look_ahead_m == 0.0
    assert vfh.state_bytes < bug1.state_bytes < planned.state_bytes
    # VFH's binary histogram, last direction and cycle detector: at the table's reactive line (1024 B),
    # within the factor 2 that makes it a borderline case
    assert 512 < vfh.state_bytes < 2048


class Thing:
    pass


def test_the_count_does_not_depend_on_what_the_process_made_before():
    """CPython's instance dicts share their keys with the class's first instance until an instance adds
    them in another order: their getsizeof depends on history, the count must not."""

    def made(order):
        t = Thing()
        for k in order:
            setattr(t, k, float(len(k)) + 0.5)
        h = Holder()
        h.thing = t
        return state_bytes(h)

    first = made("abcdef")
    made("fedcba")  # unshares the class's keys
    assert made("abcdef") == first
    assert state_bytes(Holder()) == 0
