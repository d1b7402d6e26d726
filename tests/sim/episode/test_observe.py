"""Observers of the one episode loop: what they are told matches what the episode reports, they do not
change it, and an episode that raises tells every observer so (its files are removed)."""

import math

import numpy as np
import pytest

from planner.scene import load_scene
from sim.episode.config import EpisodeConfig
from sim.episode.loop import run_episode
from sim.episode.observe import Observer
from sim.output.files import OutputSet
from sim.world.noise import Noise
from tests.scenegen import pillars


class Tape(Observer):
    """Writes down every call it gets."""

    def __init__(self):
        self.calls, self.steps, self.decisions = [], [], []
        self.start = self.end = None

    def reset(self, start):
        self.calls.append("reset")
        self.start = start

    def calling(self):
        self.calls.append("calling")

    def returned(self):
        self.calls.append("returned")

    def decided(self, decision):
        self.calls.append("decided")
        self.decisions.append(decision)

    def stepped(self, step):
        self.calls.append("stepped")
        self.steps.append(step)

    def ended(self, end):
        self.calls.append("ended")
        self.end = end

    def aborted(self):
        self.calls.append("aborted")


def _config(**kw) -> EpisodeConfig:
    return EpisodeConfig(world=pillars(), agent=kw.pop("agent", "bug2"), backend="kinematic", **kw)


def test_an_observer_is_told_each_step_as_the_episode_reports_it():
    tape = Tape()
    r = run_episode(_config(), observers=[tape])
    assert r.success and r.steps > 20
    assert tape.calls[:3] == ["calling", "returned", "reset"] and tape.calls[-1] == "ended"
    assert tape.calls.count("reset") == 1 and tape.calls.count("ended") == 1 and "aborted" not in tape.calls
    assert len(tape.steps) == r.steps and len(tape.decisions) == len(r.timing["act_ms"])
    assert tape.calls.count("calling") == tape.calls.count("returned") == 1 + len(tape.decisions)
    assert [s.index for s in tape.steps] == list(range(1, r.steps + 1))
    dt = 1 / r.control_hz
    assert all(math.isclose(s.t, s.index * dt) for s in tape.steps)
    for step, row in zip(tape.steps, r.trajectory[1:], strict=True):
        assert np.allclose(step.pose, row[1:], atol=1e-6) and step.t == pytest.approx(row[0])
        assert step.estimate == tuple(step.obs["pose"])  # odometry without a localiser
    assert tape.end.outcome == r.outcome and tape.end.proofs == r.proofs and tape.end.steps == r.steps
    assert tape.start.world.name == "pillars" and tape.start.agent_map is None  # Bug2 is given no map
    assert len(tape.start.obs["lidar"]) == len(tape.start.agent_config.body.angles)
    # the command a step executes is the decision the agent made on the step before (no thinking charged)
    for d in tape.decisions:
        assert np.array_equal(tape.steps[d.step].command, np.asarray(d.action))


def test_observers_do_not_change_the_episode():
    a = run_episode(_config(agent="planned"))
    b = run_episode(_config(agent="planned"), observers=[Tape(), Tape()])
    assert a.trajectory == b.trajectory and a.outcome == b.outcome and a.proofs == b.proofs
    assert a.state_bytes == b.state_bytes and a.look_ahead_m == b.look_ahead_m
    assert tuple(b.waypoints) != () and tuple(b.waypoints) == tuple(a.waypoints)


def test_the_planned_agent_is_given_its_map_and_its_plan_is_told():
    tape = Tape()
    r = run_episode(_config(agent="planned"), observers=[tape])
    assert tape.start.agent_map is not None and tape.start.plan == tuple(r.waypoints)


def test_the_localisers_error_is_the_estimate_against_the_truth():
    tape = Tape()
    config = _config(agent="planned", localize=True, noise=Noise(odom_sigma=0.02), seed=2)
    r = run_episode(config, observers=[tape])
    errors = [math.hypot(s.estimate[0] - s.pose[0], s.estimate[1] - s.pose[1]) for s in tape.steps]
    assert r.localisation["error_m"] == [round(e, 4) for e in errors]
    assert any(s.estimate != tuple(s.obs["pose"]) for s in tape.steps)  # the filter's pose, not odometry


class Breaks(Observer):
    def stepped(self, step):
        if step.index == 5:
            raise RuntimeError("an observer's own failure")


def test_an_episode_that_raises_tells_every_observer_and_leaves_no_video(tmp_path):
    tape, video = Tape(), tmp_path / "v.mp4"
    config = _config(video=True, size=(160, 120))
    with pytest.raises(RuntimeError, match="own failure"), OutputSet(tmp_path) as files:
        run_episode(config, files.temp(video), observers=[Breaks(), tape])
        files.commit()
    assert tape.calls[-1] == "aborted" and "ended" not in tape.calls
    assert list(tmp_path.iterdir()) == []  # the MP4's writer stopped, its temporary file removed


def test_a_bundled_scene_runs_with_an_observer_in_pybullet():
    tape = Tape()
    r = run_episode(EpisodeConfig(world=load_scene("u_trap"), max_steps=30), observers=[tape])
    assert len(tape.steps) == r.steps == 30 and tape.end.outcome == r.outcome
    assert tape.steps[-1].contacts == r.proofs["contacts"] == 0
