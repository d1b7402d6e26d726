"""The env's layers (sim/env/senses.py), its frame recorder and its proof report, each alone: a stand-in env
with only what the layer reads, no backend, no physics."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from planner.scene import load_scene
from sim.env.recorder import FrameRecorder
from sim.env.senses import BUMPER_CAST, BumpRing, Localisation, NoisySenses, Ramp, Reading, layers
from sim.proofs.report import proof_report
from sim.world.bumper import Bumper
from sim.world.lidar import LidarConfig, cast_rays, scene_edges
from sim.world.noise import Noise, NoiseState
from sim.world.robot import RobotConfig


def stand_in(scene, seed=0, pose=(0.0, 0.0, 0.0)):
    """What a layer's reset reads of an env: its scene, generator, control period and backend's pose."""
    return SimpleNamespace(
        scene=scene, np_random=np.random.default_rng(seed), dt=0.1, backend=SimpleNamespace(pose=pose)
    )


def reading(n=72, r=2.0, pose=(1.0, 2.0, 0.5)):
    return Reading(*pose, np.full(n, r))


def test_the_noise_layer_is_the_episodes_noise_state_drawn_from_the_envs_generator():
    scene = load_scene("u_trap")
    noise = Noise(lidar_sigma=0.05, odom_sigma=0.1, wheel_gain=0.1, delay_s=0.2)
    layer = NoisySenses(noise, 4.0)
    layer.reset(stand_in(scene, seed=3))
    # the same draws as a NoiseState seeded by the generator's first integer
    track = RobotConfig(radius=scene.robot_radius, footprint=scene.footprint).track
    twin = NoiseState(noise, np.random.default_rng(np.random.default_rng(3).integers(2**63)), track, 0.1)
    assert layer.state.gains == twin.gains and layer.state.gains != (0.0, 0.0)
    assert layer.command(0.5, 0.1) == twin.command(0.5, 0.1) == (0.0, 0.0)  # 0.2 s late: still standing
    layer.moved(1.0), twin.moved(1.0)
    seen = layer.observe(reading(), first=False)
    ranges = twin.ranges(np.full(72, 2.0), 4.0)
    assert np.array_equal(seen.ranges, ranges) and not np.allclose(seen.ranges, 2.0)
    assert (seen.x, seen.y) == (1.0 + twin.drift[0], 2.0 + twin.drift[1]) and seen.th == 0.5
    assert layer.record() == twin.record()


def test_the_bump_ring_reads_its_skirts_rays_as_switches_and_leaves_the_command():
    scene = load_scene("u_trap")
    bumper = Bumper()
    layer = BumpRing(bumper)
    assert layer.lidar() == LidarConfig(rays=bumper.rays, range_max=BUMPER_CAST)
    layer.reset(stand_in(scene))
    rays = np.full(bumper.rays, BUMPER_CAST)
    rays[:3] = scene.robot_radius + 0.02  # something within the skirt, dead ahead
    seen = layer.observe(Reading(0.0, 0.0, 0.0, rays), first=False)
    assert np.array_equal(seen.ranges, bumper.read(rays, scene.robot_radius)) and len(seen.ranges) == 8
    assert seen.ranges[0] == bumper.skirt(scene.robot_radius)
    assert seen.ranges[4] == bumper.open_reading(scene.robot_radius)
    assert layer.command(0.3, -0.2) == (0.3, -0.2)


def test_the_localisation_layer_tells_the_filters_pose_and_the_filter_follows_the_robot():
    scene = load_scene("u_trap")
    lidar = LidarConfig()
    x, y, th = scene.start
    layer = Localisation(lidar)
    layer.reset(stand_in(scene, seed=5, pose=(x, y, th)))
    first = layer.observe(Reading(x, y, th, np.zeros(0)), first=True)
    assert math.dist((first.x, first.y), (x, y)) < 0.1  # started about the true pose
    edges = scene_edges(scene)
    for k in range(1, 11):  # driving ahead 5 cm a step, exact odometry
        px = x + 0.05 * k * math.cos(th)
        py = y + 0.05 * k * math.sin(th)
        ranges = cast_rays((px, py), th + np.asarray(lidar.angles), lidar.range_max, edges)
        est = layer.observe(Reading(px, py, th, ranges), first=False)
    assert math.dist((est.x, est.y), (px, py)) < 0.1 and abs(math.remainder(est.th - th, 2 * math.pi)) < 0.1


def test_the_ramp_moves_the_command_by_at_most_the_acceleration_limits_a_step():
    ramp = Ramp(3.0, None)  # linear only: the turn rate passes at once
    ramp.reset(stand_in(load_scene("u_trap")))
    speeds = [ramp.command(1.0, -2.0) for _ in range(5)]
    assert [round(v, 12) for v, _ in speeds] == [0.3, 0.6, 0.9, 1.0, 1.0]
    assert {w for _, w in speeds} == {-2.0}
    assert [round(ramp.command(-1.0, 0.0)[0], 12) for _ in range(3)] == [0.7, 0.4, 0.1]
    ramp.reset(stand_in(load_scene("u_trap")))  # from rest again
    assert ramp.command(1.0, 0.0)[0] == pytest.approx(0.3)
    turn = Ramp(None, 6.0)
    turn.reset(stand_in(load_scene("u_trap")))
    assert [round(turn.command(0.5, 2.0)[1], 12) for _ in range(5)] == [0.6, 1.2, 1.8, 2.0, 2.0]


def test_a_profiles_acceleration_limits_reach_both_worlds_wheels():
    from sim.env.nav import NavEnv

    for backend in ("kinematic", "pybullet"):
        env = NavEnv(scene="rooms_doors", backend=backend, proofs=("contacts",), robot="husky")
        assert isinstance(env.senses[0], Ramp)
        env.reset(seed=0)
        before = np.array(env.backend.pose[:2])
        env.step(np.array([1.0, 0.0]))  # 1.0 m/s asked; 3 m/s^2 lets 0.3 m/s through in 0.1 s
        moved = float(np.hypot(*(np.array(env.backend.pose[:2]) - before)))
        assert 0.0 < moved < 0.3 * 0.1 * 1.2, (backend, moved)
        env.close()
    assert not any(isinstance(s, Ramp) for s in NavEnv(scene="rooms_doors", backend="kinematic").senses)


def test_the_layers_are_in_their_order_and_only_those_asked_for():
    lidar = LidarConfig()
    assert layers(Noise(), None, False, lidar) == []
    kinds = [type(s) for s in layers(Noise(odom_sigma=0.1), Bumper(), True, lidar)]
    assert kinds == [NoisySenses, BumpRing, Localisation]  # the noise first, the filter last


def test_the_recorder_holds_the_reset_frame_until_the_path_is_known(monkeypatch):
    scene = load_scene("u_trap")
    drawn = []
    backend = SimpleNamespace(
        world=SimpleNamespace(time=0.0),
        twist=(0.0, 0.0),
        robot=SimpleNamespace(pose=lambda: scene.start),
        camera=None,
        monitor=SimpleNamespace(count=0),
    )
    env = SimpleNamespace(backend=backend, scene=scene, trail=[[0.0, *scene.start]])
    made = []

    class Overlay:  # records what it was made with and draws nothing
        def __init__(self, camera, scene, path, draw_path, label):
            made.append((np.asarray(path).tolist(), draw_path, label))

        def draw(self, rgb, trail, t, v, overlap, contacts, pose):
            return rgb + 1

    monkeypatch.setattr("sim.env.recorder.Overlay", Overlay)
    rec = FrameRecorder(env, drawn.append, "u_trap [planned]")
    rec.holding = True
    rec.frame(np.zeros((2, 2, 3)), 0)
    rec.holding = False
    assert drawn == []  # held back
    rec.show_path([(1.0, 1.0), (2.0, 2.0)])
    rec.flush()
    assert len(drawn) == 1 and made == [([[1.0, 1.0], [2.0, 2.0]], True, "u_trap [planned]")]
    rec.flush()  # nothing left to draw
    rec.frame(np.zeros((2, 2, 3)), 0)
    assert len(drawn) == 2 and len(made) == 1  # the same overlay
    FrameRecorder(env, None, None).frame(np.zeros((2, 2, 3)), 0)  # no sink: nothing drawn
    assert len(drawn) == 2


def test_the_proof_report_reads_the_backends_records():
    scene = load_scene("u_trap")
    x, y, th = scene.start
    monitor = SimpleNamespace(contact_steps=0, events=[], min_clearance=math.inf)
    backend = SimpleNamespace(
        poses=[(x, y, th), (x + 0.1, y, th)],
        pose_dt=0.1,
        camera=SimpleNamespace(max_overlap=0, frames_checked=7),
        monitor=monitor,
        first_overlap=(1.5, 2.0, 3.0, 12),
        contacts=0,
    )
    got = proof_report(backend, scene, ("contacts", "geometry", "camera"))
    assert got["checks_run"] == ["contacts", "geometry", "camera"] and got["contacts"] == 0
    assert got["min_clearance_m"] > 0 and got["geometry_first_overlap"] is None
    assert got["min_clearance_physics_m"] is None and got["frames_checked"] == 7
    assert got["camera_first_overlap"] == {"t": 1.5, "position": [2.0, 3.0], "pixels": 12}
    inside = scene.obstacles[0].polygon.representative_point()
    backend.poses = [(inside.x, inside.y, 0.0)]
    got = proof_report(backend, scene, ("contacts", "geometry"))
    assert got["min_clearance_m"] < 0 and got["geometry_first_overlap"]["t"] == pytest.approx(0.0)


def test_the_scene_source_picks_the_fixed_scene_a_familys_or_the_one_a_reset_names():
    from sim.env.scenes import SceneSource

    fixed = SceneSource("u_trap", None, False, False)
    rng = np.random.default_rng(0)
    assert fixed.pick(rng, 3, None) == load_scene("u_trap").as_world()
    assert fixed.pick(rng, 3, {"scene": "doorway"}).name == load_scene("doorway").name
    with pytest.raises(ValueError, match=r"unknown reset option\(s\) \['seed'\]"):
        fixed.pick(rng, 3, {"seed": 1})
    family = SceneSource(None, "convex-sparse", False, False)
    assert family.pick(rng, 5, None) == family.pick(np.random.default_rng(9), 5, None)  # the seed decides
    drawn = SceneSource("rooms_doors", None, True, True)
    a, b = drawn.pick(np.random.default_rng(1), 1, None), drawn.pick(np.random.default_rng(1), 1, None)
    assert a == b and a.start != load_scene("rooms_doors").start and a.goal != load_scene("rooms_doors").goal
    with pytest.raises(TypeError, match="a scene is a bundled name"):
        SceneSource(3.5, None, False, False)
