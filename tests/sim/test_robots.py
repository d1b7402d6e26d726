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
    burger = NavEnv(scene="rooms_doors", backend="kinematic", robot="turtlebot3_burger")
    assert burger.reset(seed=0)[0]["lidar"].shape == (360,)  # built on its own wheels: no refusal
    burger.close()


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


@pytest.mark.parametrize("name", ["turtlebot3_burger", "turtlebot3_waffle_pi"])
def test_a_turtlebot3_is_built_on_its_own_wheels_and_tracks_its_commands(name):
    """The generated robot of a differential-drive profile has the maker's wheel radius, track and width,
    its casters just inside the footprint's reach along x; in PyBullet it drives the commands it is given."""
    from sim.world.robot import RobotConfig, steady_state_twist
    from sim.world.spec import profile

    spec = profile(name)
    radius, track, width = spec.wheels
    cfg = RobotConfig(
        radius=spec.reach,
        footprint=spec.footprint,
        max_speed=spec.limits.max_speed,
        max_omega=spec.limits.max_omega,
        wheel_radius=radius,
        axle=track,
        wheel_width=width,
    )
    assert cfg.track == track
    v, omega = steady_state_twist(spec.limits.max_speed, 0.0, cfg)
    assert v == pytest.approx(spec.limits.max_speed, rel=0.02) and abs(omega) < 0.01
    v, omega = steady_state_twist(0.15, 1.0, cfg)
    assert v == pytest.approx(0.15, abs=0.01) and omega == pytest.approx(1.0, rel=0.02)


def test_qfree_run_drives_a_turtlebot3_burger_with_three_proofs(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "rooms_doors", "--robot", "turtlebot3_burger", "--no-video", "--out", str(out)]) == 0
    assert capsys.readouterr().out.startswith("PASS rooms_doors planned: goal reached")
    report = json.loads((out / "rooms_doors.json").read_text())
    assert report["robot"]["profile"] == "turtlebot3_burger" and report["contacts"] == 0


def test_a_profile_whose_footprint_does_not_hold_its_wheels_is_one_line():
    from dataclasses import replace

    from planner.scene import load_scene
    from sim.world.robot import robot_problem
    from sim.world.spec import dress, profile

    spec = profile("turtlebot3_burger")
    scene = dress(load_scene("u_trap"), spec)
    assert robot_problem(scene, "qfree run", "robot x", spec) is None
    wide = replace(spec, drive=replace(spec.drive, track=0.3))
    says = robot_problem(scene, "qfree run", "robot x", wide)
    assert says == (
        "robot x: qfree run puts the wheel at y = +0.150 m (radius 0.033, width 0.018) inside the footprint, "
        "and it does not hold them"
    )


def test_qfree_compare_with_a_robot_names_it_in_every_row_and_the_summary(tmp_path):
    import csv

    out = tmp_path / "c"
    argv = [
        "compare",
        "--agents",
        "planned,bug2",
        "--family",
        "convex-sparse",
        "--episodes",
        "1",
        "--seed",
        "5",
    ]
    assert main([*argv, "--backend", "kinematic", "--no-video", "--robot", "jackal", "--out", str(out)]) == 0
    rows = list(csv.DictReader((out / "episodes.csv").open()))
    assert [r["robot"] for r in rows] == ["jackal", "jackal"]
    assert all(r["contacts"] == "0" for r in rows)
    assert "Robot: jackal" in (out / "summary.md").read_text()
    assert json.loads((out / "sweep.json").read_text())["robot"] == "jackal"
    disc = tmp_path / "d"
    assert main([*argv, "--backend", "kinematic", "--no-video", "--out", str(disc)]) == 0
    assert {r["robot"] for r in csv.DictReader((disc / "episodes.csv").open())} == {"disc"}
    assert "Robot:" not in (disc / "summary.md").read_text()  # the default robot's summary as it was


def test_qfree_check_with_a_robot_runs_each_scene_with_it(tmp_path, capsys):
    assert main(["check", "u_trap", "--robot", "jackal", "--out", str(tmp_path)]) == 0
    report = json.loads((tmp_path / "u_trap.json").read_text())
    assert report["robot"]["profile"] == "jackal" and report["contacts"] == 0
    tight = tmp_path / "tight.json"  # the start 0.3 m from a wall: the Husky's 0.5 m half-length does not fit
    tight.write_text(
        json.dumps(
            {
                "format": "qfree-scene/1",
                "name": "tight",
                "bounds": [0, 0, 4, 4],
                "start": [0.3, 2, 0],
                "goal": [3, 2],
                "obstacles": [],
            }
        )
    )
    capsys.readouterr()
    assert main(["check", str(tight), "--robot", "husky", "--out", str(tmp_path / "h")]) == 2
    assert "robot husky: it does not fit at" in one_error_line(capsys.readouterr().err)


def test_qfree_cspace_draws_a_profiles_footprint(tmp_path, capsys):
    png = tmp_path / "c.png"
    assert main(["cspace", "u_trap", "--robot", "jackal", "--slices", "4", "--png", str(png)]) == 0
    assert png.stat().st_size > 0 and "4 C-space slices" in capsys.readouterr().out
    both = ["cspace", "u_trap", "--robot", "jackal", "--footprint", "0,0;1,0;0,1", "--png", str(png)]
    assert main(both) == 2
    assert "--robot and --footprint both give the robot's shape" in one_error_line(capsys.readouterr().err)


def test_compare_draws_the_next_scene_where_a_profile_does_not_fit_the_start():
    from sim.experiments.compare import CompareOptions

    options = CompareOptions.of_family("convex-sparse", 4, 700, agents=("planned",), robot="jackal")
    assert [seed for _, _, seed in options.scenes] == [702, 703, 704, 705]
    from planner.generate import generate_scene
    from planner.plan import Status
    from planner.rotation import plan_footprint

    with pytest.raises(UsageError, match="it does not fit at <convex-sparse seed=700 index=1>'s start"):
        with_robot(generate_scene("convex-sparse", 700, 1), "jackal", "qfree compare")  # 701: it overlaps
    world = with_robot(generate_scene("convex-sparse", 700, 0), "jackal", "qfree compare")["world"]
    plan = plan_footprint(world.as_map(), world.footprint, world.goal_heading)  # 700: at its goal, not
    assert plan.status is Status.INVALID_GOAL  # with its margin


def test_compare_refuses_a_lidar_range_beside_a_robot_whose_lidar_is_its_own(capsys):
    argv = ["compare", "--family", "u-trap", "--episodes", "1", "--robot", "jackal", "--lidar-range", "8"]
    assert main([*argv, "--backend", "kinematic", "--no-video"]) == 2
    assert "--lidar-range and --robot both give the lidar's range" in one_error_line(capsys.readouterr().err)
