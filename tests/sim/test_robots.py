"""A robot profile, end to end: ``--robot`` on ``qfree run`` and ``qfree plan``, the env's ``robot=``, the
episode's ``with_robot``; its footprint, lidar and limits reach the world, the env and the agent, and the
report names it."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from planner.errors import UsageError
from planner.scene import load_scene
from sim.cli import main
from sim.env.nav import NavEnv
from sim.episode.config import EpisodeConfig, with_robot
from sim.episode.report import run_scene
from sim.world.kinematic import KinematicBackend
from sim.world.spec import PROFILES
from tests.helpers import one_error_line


def test_the_env_takes_a_profiles_shape_lidar_and_limits():
    env = NavEnv(scene="rooms_doors", backend="kinematic", robot="jackal")
    obs, _ = env.reset(seed=0)
    jackal = PROFILES["jackal"]
    assert env.scene.footprint == jackal.footprint and env.scene.robot_radius == pytest.approx(jackal.reach)
    assert obs["lidar"].shape == (720,) and env.observation_space["lidar"].shape == (720,)
    a = env.sensed_angles
    assert a[0] == pytest.approx(-math.radians(135)) and a[-1] == pytest.approx(math.radians(135))
    assert float(obs["lidar"].max()) <= 30.0
    assert (env.limits.max_speed, env.limits.max_omega) == (2.0, 4.0)
    x0 = float(env.backend.pose[0])
    env.step(np.array([1.0, 0.0]))
    assert float(env.backend.pose[0]) - x0 == pytest.approx(2.0 * env.dt, abs=1e-9)  # action +1 is 2 m/s
    env.close()
    plain = NavEnv(scene="rooms_doors", backend="kinematic")
    assert plain.robot.name == "disc" and plain.drive is None and plain.lidar.rays == 72
    with pytest.raises(ValueError, match="did you mean 'husky'"):
        NavEnv(scene="rooms_doors", backend="kinematic", robot="husk")
    with pytest.raises(ValueError, match="robot.footprint: qfree/Nav-v0 with the turtlebot3_burger robot"):
        NavEnv(scene="rooms_doors", backend="kinematic", robot="turtlebot3_burger")


def test_the_kinematic_world_clips_commands_at_the_robots_limits():
    scene = load_scene("lecture_convex")
    free, held = KinematicBackend(scene), KinematicBackend(scene, drive=(0.3, 1.0))
    for b in (free, held):
        b.reset()
        b.apply(1.0, 0.0, 0.1)
    start = np.asarray(scene.start[:2])
    assert np.linalg.norm(free.pose[:2] - start) == pytest.approx(0.1)
    assert np.linalg.norm(held.pose[:2] - start) == pytest.approx(0.03)


@pytest.mark.parametrize("name", ["jackal", "husky"])
def test_an_episode_with_a_profile_reaches_the_goal_and_its_report_names_the_robot(name):
    config = EpisodeConfig(**with_robot(load_scene("rooms_doors"), name), backend="kinematic")
    assert config.lidar_rays == PROFILES[name].lidar.beams and config.robot_spec is PROFILES[name]
    report, code = run_scene(config)
    assert code == 0 and report["outcome"] == "success" and report["contacts"] == 0
    assert report["robot"]["profile"] == name and report["robot"]["kind"] == "footprint"


def test_the_default_robot_is_the_scenes_own_and_the_report_says_disc():
    scene = load_scene("long_robot_bends")  # a footprint scene: disc keeps its footprint
    assert with_robot(scene, "disc") == {"world": scene, "robot": "disc"}
    config = EpisodeConfig(world=load_scene("u_trap"), backend="kinematic")
    assert run_scene(config)[0]["robot"]["profile"] == "disc"


def test_a_world_not_in_the_profiles_shape_is_refused():
    with pytest.raises(UsageError, match="robot: the world's or map's robot is not the jackal profile's"):
        EpisodeConfig(world=load_scene("rooms_doors"), robot="jackal")
    with pytest.raises(UsageError, match="robot: unknown robot profile 'jakal'"):
        with_robot(load_scene("rooms_doors"), "jakal")


def test_qfree_run_with_a_robot_writes_its_profile(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "rooms_doors", "--robot", "jackal", "--no-video", "--out", str(out)]) == 0
    assert capsys.readouterr().out.startswith("PASS rooms_doors planned: goal reached")
    report = json.loads((out / "rooms_doors.json").read_text())
    assert report["robot"]["profile"] == "jackal" and report["contacts"] == 0


@pytest.mark.parametrize(
    "argv,problem",
    [
        (["run", "u_trap", "--robot", "jakal"], "unknown robot profile 'jakal' (did you mean 'jackal'?)"),
        (
            ["run", "u_trap", "--robot", "turtlebot3_waffle_pi"],
            "robot turtlebot3_waffle_pi: qfree run puts the wheels",
        ),
        (["plan", "u_trap", "--robot", "husky", "--footprint", "0,0;1,0;0,1"], "--robot and --footprint"),
    ],
)
def test_a_robot_the_command_cannot_run_is_one_line(argv, problem, capsys):
    assert main(argv) == 2
    assert problem in one_error_line(capsys.readouterr().err)


def test_qfree_plan_plans_a_profiles_footprint(capsys):
    assert main(["plan", "rooms_doors", "--robot", "turtlebot3_burger", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["status"] == "solved"


def test_a_robot_that_does_not_fit_at_the_start_is_one_line():
    """A generated scene's start sized for qfree's 0.18 m disc can be too tight for a 1.0 x 0.69 m Husky:
    the footprint at the start pose overlaps a wall, and the run is refused before it begins."""
    from planner.generate import generate_scene

    with pytest.raises(
        UsageError, match=r"robot husky: it does not fit at .*'s start .* reaches 0\.20\d m into"
    ):
        with_robot(generate_scene("rooms-corridors", 501, 0), "husky", "qfree run")
    assert with_robot(generate_scene("rooms-corridors", 500, 0), "husky")["robot"] == "husky"
