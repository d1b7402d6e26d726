"""A robot from its own URDF: the footprint against its collision geometry, the wheels, the bad files."""

from __future__ import annotations

import math
from pathlib import Path

import pybullet_data
import pytest
import shapely
from shapely.geometry import Polygon, box

from planner.errors import SceneError
from sim.world.urdf import MAX_URDF_BYTES, read_urdf

HUSKY = Path(pybullet_data.getDataPath()) / "husky" / "husky.urdf"


def test_the_huskys_footprint_is_its_collision_geometry_on_the_ground():
    """pybullet_data's Husky: its chassis box and four wheel cylinders, projected. The cylinders' round faces
    are drawn outside the circle, so the area is at most 0.5 % above the exact union and never below it."""
    robot = read_urdf(HUSKY)
    body = box(-1.0074 / 2, -0.5709 / 2, 1.0074 / 2, 0.5709 / 2)
    wheels = [
        box(x - 0.17775, y - 0.1143 / 2, x + 0.17775, y + 0.1143 / 2)
        for x in (0.256, -0.256)
        for y in (0.2854, -0.2854)
    ]
    exact = shapely.union_all([body, *wheels])
    got = Polygon(robot.footprint)
    assert got.is_valid and got.exterior.is_ccw
    assert exact.area <= got.area <= 1.005 * exact.area
    assert got.contains(exact.buffer(-1e-6))
    assert got.bounds == pytest.approx(exact.bounds, abs=0.001)
    assert robot.left == ("front_left_wheel", "rear_left_wheel")
    assert robot.right == ("front_right_wheel", "rear_right_wheel")
    assert robot.kind == "skid_steer"
    assert robot.wheel_radius == pytest.approx(0.17775)
    assert robot.track == pytest.approx(2 * 0.2854)
    assert robot.floor == pytest.approx(0.0, abs=0.001)  # the wheels stand on the base frame's floor


def robot_urdf(
    tmp_path: Path, wheel_joint: str = "continuous", extra: str = "", mesh: str | None = None
) -> Path:
    """A robot of another shape than any profile: a triangle-nosed plate on two wheels and a caster
    sphere, or its base a mesh."""
    base = (
        f'<collision><geometry><mesh filename="{mesh}"/></geometry></collision>'
        if mesh
        else '<collision><origin xyz="0.1 0 0.1"/><geometry><box size="0.5 0.3 0.08"/></geometry></collision>'
    )
    wheel = """<link name="{n}"><collision><origin rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.06" length="0.04"/></geometry></collision></link>
      <joint name="{n}_joint" type="{t}"><parent link="base"/><child link="{n}"/>
      <origin xyz="0 {y} 0.06"/><axis xyz="0 1 0"/></joint>"""
    text = f"""<?xml version="1.0"?>
<robot name="trike">
  <link name="base">{base}
    <collision><origin xyz="0.3 0 0.03"/><geometry><sphere radius="0.03"/></geometry></collision>
  </link>
  {wheel.format(n="left_wheel", t=wheel_joint, y=0.19)}
  {wheel.format(n="right_wheel", t="continuous", y=-0.19)}
  {extra}
</robot>"""
    path = tmp_path / "trike.urdf"
    path.write_text(text)
    return path


def test_a_robot_of_another_shape(tmp_path):
    robot = read_urdf(robot_urdf(tmp_path))
    got = Polygon(robot.footprint)
    plate = box(-0.15, -0.15, 0.35, 0.15)
    wheels = [box(-0.06, y - 0.02, 0.06, y + 0.02) for y in (0.19, -0.19)]
    caster = box(0.27, -0.03, 0.33, 0.03)  # a sphere by its bounding cube
    exact = shapely.union_all([plate, *wheels, caster]).convex_hull  # the wheels stand apart: the hull
    assert exact.area <= got.area <= 1.01 * exact.area
    assert got.bounds == pytest.approx(exact.bounds, abs=0.002)
    assert robot.kind == "differential" and robot.track == pytest.approx(0.38)


@pytest.mark.parametrize(
    ("make", "says"),
    [
        (lambda p: robot_urdf(p, wheel_joint="fixed"), "no wheels found"),
        (lambda p: robot_urdf(p, mesh="meshes/none.stl"), "mesh meshes/none.stl: not found beside the URDF"),
        (
            lambda p: _write(p, "x.urdf", "<robot name='a'><xacro:macro name='m'/></robot>"),
            "is xacro, not URDF",
        ),
        (lambda p: _write(p, "x.urdf", "<robot name='a'><link name='b'/>"), "not a URDF qfree can read"),
        (lambda p: _write(p, "x.urdf", "<robot name='a'><link name='b'/></robot>"), "no collision geometry"),
        (lambda p: _write(p, "x.urdf", " " * (MAX_URDF_BYTES + 1)), "larger than 2 MiB"),
        (lambda p: p / "absent.urdf", "no such URDF file"),
    ],
    ids=["not-continuous", "mesh-missing", "xacro", "malformed", "no-collision", "too-large", "absent"],
)
def test_bad_files_are_one_line_errors(tmp_path, make, says):
    path = make(tmp_path)
    with pytest.raises(SceneError) as err:
        read_urdf(path)
    line = str(err.value)
    assert says in line and "\n" not in line and line.startswith(str(path)), line


def test_named_wheels_must_be_continuous_joints(tmp_path):
    path = robot_urdf(tmp_path, wheel_joint="revolute", extra="")
    with pytest.raises(
        SceneError, match="joint left_wheel_joint: a wheel joint must be continuous, it is revolute"
    ):
        read_urdf(path, wheels=(("left_wheel_joint",), ("right_wheel_joint",)))


def test_a_urdf_and_its_meshes_stay_in_their_folder(tmp_path):
    inside = tmp_path / "scene"
    inside.mkdir()
    outside = robot_urdf(tmp_path)
    with pytest.raises(SceneError, match="is outside"):
        read_urdf(outside, folder=inside)
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "base.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    urdf = robot_urdf(inside, mesh="package://trike/meshes/base.obj")  # the package's root is the parent
    with pytest.raises(SceneError, match="is outside"):
        read_urdf(urdf, folder=inside)
    assert read_urdf(urdf).meshes["package://trike/meshes/base.obj"] == (tmp_path / "meshes" / "base.obj")


def _write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text)
    return path


def test_the_loaded_husky_turns_in_place_as_a_skid_steer():
    """Loaded into PyBullet as itself, commanded 1 rad/s in place: its wheels slide along their axles
    (sim.world.robot.LoadedRobot.SKID), so it turns at most of the rate; its axle's midpoint drifts, for it
    turns about a point behind it (the measured drift is in SKID's docstring)."""
    import numpy as np

    from sim.world.robot import LoadedRobot, RobotConfig, steady_poses
    from sim.world.spec import profile

    spec = profile("husky")
    cfg = RobotConfig(radius=spec.reach, footprint=spec.footprint, max_speed=1.0, max_omega=2.0)
    made = []

    def husky(world):
        made.append(LoadedRobot(world, (0.0, 0.0, 0.3), cfg, spec.loaded()))
        return made[-1]

    p = steady_poses(0.0, 1.0, husky)
    assert {"front_left_wheel", "rear_right_wheel"} <= set(made[0].joints)
    rate = float(np.unwrap(p[:, 2])[-1] - np.unwrap(p[:, 2])[0]) / 2.0
    assert 0.7 < rate <= 1.0
    assert math.dist(p[0, :2], p[-1, :2]) == pytest.approx(0.23, abs=0.02)
    # it turns about a point 0.15 m behind its axle (its weight is on its rear wheels): that point stays put
    behind = p[:, :2] - 0.15 * np.column_stack([np.cos(p[:, 2]), np.sin(p[:, 2])])
    assert np.max(np.hypot(*(behind - behind.mean(axis=0)).T)) < 0.02


def _scene_naming(folder: Path, robot: dict, name: str = "named") -> Path:
    import json

    data = json.loads((Path(__file__).parents[3] / "scenes" / "u_trap.json").read_text())
    path = folder / f"{name}.json"
    path.write_text(json.dumps(data | {"name": name, "robot": robot}))
    return path


def test_a_robot_of_its_own_urdf_runs_a_scene_with_three_proofs(tmp_path, capsys, monkeypatch):
    """``--robot FILE.urdf`` and a scene's ``robot.urdf``: the trike loaded into PyBullet as itself (its
    links, its wheel joints, its caster), bug2 driving it with the three proofs; the report names the file
    and the body."""
    import json

    from sim.cli import main

    urdf = robot_urdf(tmp_path)
    monkeypatch.chdir(tmp_path)
    assert main(["run", "u_trap", "--robot", str(urdf), "--agent", "bug2", "--no-video"]) == 0
    assert capsys.readouterr().out.startswith("PASS u_trap bug2: goal reached")
    (folder,) = (tmp_path / "runs" / "u_trap").iterdir()
    assert folder.name.startswith("bug2-urdf-trike-")
    report = json.loads((folder / "u_trap.json").read_text())
    assert report["robot"]["profile"] == str(urdf.resolve()) and report["contacts"] == 0
    assert report["robot"]["body"] == "urdf"  # a differential drive's URDF is loaded as itself
    assert report["robot"]["footprint"] == [list(v) for v in read_urdf(urdf).footprint]
    scene = _scene_naming(tmp_path, {"urdf": "trike.urdf"})
    assert main(["plan", str(scene)]) == 0
    assert "solved" in capsys.readouterr().out


def test_a_scene_names_its_robot_in_one_field_and_bad_names_are_one_line(tmp_path, capsys):
    from planner.scene import load_scene
    from sim.cli import main
    from sim.episode.config import with_robot

    named = load_scene(_scene_naming(tmp_path, {"profile": "jackal"}))
    assert named.robot_profile == "jackal" and named.to_dict()["robot"] == {"profile": "jackal"}
    fields = with_robot(named, "disc", "test")
    assert fields["robot"] == "jackal" and fields["lidar_rays"] == 720
    assert with_robot(named, "husky", "test")["robot"] == "husky"  # --robot names another: it wins
    for robot, says in (
        ({"profile": "jackel"}, "robot.profile: unknown robot profile 'jackel' (did you mean 'jackal'?)"),
        ({"urdf": "../trike.urdf"}, "robot.urdf: must stay inside the scene's folder"),
        ({"urdf": "absent.urdf"}, "robot.urdf: no such file 'absent.urdf'"),
        ({"profile": "jackal", "radius": 0.2}, "robot: profile names the whole robot: give it alone"),
    ):
        path = _scene_naming(tmp_path, robot, "bad")
        assert main(["run", str(path), "--no-video", "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and says in err[0] and str(path) in err[0], err


def test_the_env_takes_the_robot_a_scene_names(tmp_path):
    from sim.env.nav import NavEnv

    env = NavEnv(scene=str(_scene_naming(tmp_path, {"profile": "jackal"})), backend="kinematic")
    obs, _ = env.reset(seed=0)
    assert env.robot.name == "jackal" and obs["lidar"].shape == (720,)
    env.close()
    urdf = robot_urdf(tmp_path)
    env = NavEnv(scene=str(_scene_naming(tmp_path, {"urdf": "trike.urdf"})), backend="kinematic")
    env.reset(seed=0)
    assert env.robot.name == str(urdf.resolve()) and env.scene.footprint == read_urdf(urdf).footprint
    env.close()
