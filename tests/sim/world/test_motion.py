"""Moving obstacles in the scene format: parsed, validated, moving back and forth at their speed, never in a
map, ignored by the planner; in both backends they move, the lidar sees them where they are, and every proof
reports one that runs into the robot."""

import json

import numpy as np
import pytest

from planner.errors import SceneError
from planner.plan import plan
from planner.scene import Motion, load_scene, parse_scene
from sim.cli import main
from sim.env.nav import NavEnv
from tests.helpers import one_row

SQUARE = [[2, 1], [2.4, 1], [2.4, 1.4], [2, 1.4]]


def _with_mover(motion, **extra) -> dict:
    d = load_scene("u_trap").to_dict()
    d["obstacles"].append({"name": "mover", "vertices": SQUARE, "motion": motion, **extra})
    return d


def test_motion_goes_back_and_forth_at_its_speed():
    m = Motion(((0.0, 0.0), (3.0, 0.0), (3.0, 4.0)), 0.5)  # 7 m one way: 14 s there, 28 s there and back
    t = np.array([0.0, 2.0, 6.0, 10.0, 14.0, 18.0, 22.0, 28.0, 30.0])
    expected = [[0, 0], [1, 0], [3, 0], [3, 2], [3, 4], [3, 2], [3, 0], [0, 0], [1, 0]]
    assert np.allclose(m.offset(t), expected)
    assert m.offset(6.0).shape == (2,)
    speeds = np.hypot(*np.diff(m.offset(np.arange(0, 60, 0.01)), axis=0).T) / 0.01
    assert speeds.max() == pytest.approx(0.5, rel=1e-6)


def test_a_keyframed_motion_goes_through_its_keyframes_in_time_and_starts_again():
    m = Motion(((0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (0.0, 0.0)), 0.0, (0.0, 2.0, 4.0, 4.0))
    t = np.array([0.0, 1.0, 2.0, 3.0, 3.999, 4.0, 5.0, 9.0])  # 4 s a loop: the last keyframe is a jump home
    expected = [[0, 0], [1, 0], [2, 0], [2, 0.5], [2, 0.9995], [0, 0], [1, 0], [1, 0]]
    assert np.allclose(m.offset(t), expected)
    assert [m.at(float(x)) for x in t] == [tuple(p) for p in m.offset(t).tolist()]  # one formula, same bits
    d = {"waypoints": [[2, 1], [2, 3], [2, 2]], "times": [0, 2, 4]}
    scene = parse_scene(_with_mover(d))
    assert scene.obstacles[-1].motion.times == (0.0, 2.0, 4.0)
    assert scene.obstacles[-1].polygon_at(5.0).bounds == pytest.approx((2.0, 2.0, 2.4, 2.4))
    assert parse_scene(scene.to_dict()) == scene


def test_a_moving_obstacle_is_never_in_a_map_and_the_planner_ignores_it():
    scene = parse_scene(_with_mover({"waypoints": [[2, 1], [2, 6]], "speed": 0.3}))
    mover = scene.obstacles[-1]
    assert not mover.in_map and mover.in_world
    assert mover.polygon_at(10.0).bounds == pytest.approx((2.0, 4.0, 2.4, 4.4))
    assert "mover" not in {o.name for o in scene.as_map().obstacles}
    assert "mover" in {o.name for o in scene.as_world().obstacles}
    assert not scene.map_is_world
    assert parse_scene(scene.to_dict()) == scene
    assert plan(scene).length == pytest.approx(plan(load_scene("u_trap")).length)


@pytest.mark.parametrize(
    "motion, extra, message",
    [
        ({"waypoints": [[2, 1]], "speed": 1}, {}, "motion.waypoints: needs 2 to 100 waypoints, got 1"),
        ({"waypoints": [[2, 1], [2, 9]], "speed": 1}, {}, "waypoints[1]: moves the obstacle outside bounds"),
        ({"waypoints": [[2, 1], [2, 3]], "speed": 5}, {}, "speed: at most 2 m/s"),
        ({"waypoints": [[2, 1], [2, 3]], "speed": 0}, {}, "speed"),
        ({"waypoints": [[2, 1], [2, 3]]}, {}, "speed: missing required field"),
        ({"waypoints": [[2, 1], [2, 1]], "speed": 1}, {}, "zero length"),
        ({"waypoints": [[2, 1], [2, "x"]], "speed": 1}, {}, "waypoints[1]"),
        ({"waypoints": [[2, 1], [2, 3]], "speed": 1, "phase": 2}, {}, "phase"),
        ({"waypoints": [[2, 1], [2, 3]], "speed": 1, "times": [0, 2]}, {}, "speed: give speed"),
        ({"waypoints": [[2, 1], [2, 3]], "times": [0]}, {}, "times: needs one time a waypoint"),
        ({"waypoints": [[2, 1], [2, 3]], "times": [1, 2]}, {}, "times[0]: the first keyframe is at 0 s"),
        ({"waypoints": [[2, 1], [2, 3], [2, 2]], "times": [0, 2, 1]}, {}, "times[2]: earlier than"),
        ({"waypoints": [[2, 1], [2, 3]], "times": [0, 0]}, {}, "times[1]: the last keyframe is after 0 s"),
        ({"waypoints": [[2, 1], [2, 3]], "times": [0, 0.5]}, {}, "times[1]: the obstacle would go 4 m/s"),
        ({"waypoints": [[2, 1], [2, 3]], "times": "0 2"}, {}, "times: expected a list"),
        ({"waypoints": [[2, 1], [2, 3]], "speed": 1}, {"in_map": True}, "never in a map"),
        ({"waypoints": [[2, 1], [2, 3]], "speed": 1}, {"in_world": False}, "is in the world"),
    ],
)
def test_bad_motion_is_one_line_naming_the_field(motion, extra, message):
    with pytest.raises(SceneError, match=message.replace("[", r"\[").replace("]", r"\]")) as info:
        parse_scene(_with_mover(motion, **extra))
    assert "obstacles[3]" in str(info.value) and "\n" not in str(info.value)


def _squeeze() -> dict:
    """A robot parked 0.4 m from the east wall, and a block that moves east along the floor into it."""
    return {
        "format": "qfree-scene/1",
        "name": "squeeze",
        "bounds": [0, 0, 4, 3],
        "robot": {"radius": 0.18},
        "margin": 0.05,
        "start": [3.6, 1.5, 1.5708],
        "goal": [0.5, 0.5],
        "obstacles": [
            {
                "name": "ram",
                "vertices": [[0.3, 1.2], [0.7, 1.2], [0.7, 1.8], [0.3, 1.8]],
                "motion": {"waypoints": [[0.3, 1.2], [3.2, 1.2]], "speed": 0.4},
            }
        ],
    }


def _parked(backend: str, proofs, steps: int = 100):
    env = NavEnv(parse_scene(_squeeze()), backend=backend, proofs=proofs, size=(640, 480), max_steps=steps)
    obs, _ = env.reset(seed=0)
    seen = []
    for _ in range(steps):
        obs, *_ = env.step(np.zeros(2))
        seen.append(float(obs["lidar"][18]))  # 90 degrees left of north: west, toward the oncoming block
    report = env.proof_report()
    env.close()
    return report, seen


def test_a_mover_driven_into_a_parked_robot_is_reported_by_every_proof():
    report, _ = _parked("pybullet", ("contacts", "geometry", "camera"))
    assert report["contacts"] >= 1 and report["contact_events"][0]["body"] == "ram"
    assert report["min_clearance_m"] < 0 and report["geometry_first_overlap"]["body"] == "ram"
    assert report["overlap_pixels"] > 0 and report["frames_checked"] > 0
    # the block's east face reaches the robot's west edge (x = 3.42) when 0.7 + 0.4 t = 3.42: t = 6.8 s
    times = [
        report["contact_events"][0]["t"],
        report["geometry_first_overlap"]["t"],
        report["camera_first_overlap"]["t"],
    ]
    assert all(abs(t - 6.8) < 0.1 for t in times), times
    kinematic, _ = _parked("kinematic", ("contacts", "geometry"))
    assert kinematic["contacts"] >= 1 and kinematic["min_clearance_m"] < 0


@pytest.mark.parametrize("backend", ["kinematic", "pybullet"])
def test_the_lidar_sees_a_mover_where_it_is(backend):
    _, seen = _parked(backend, ("contacts",), steps=60)
    for k, r in enumerate(seen[:60]):  # after step k the block's east face is at 0.7 + 0.4 (k + 1) 0.1
        face = 0.7 + 0.4 * (k + 1) * 0.1
        assert r == pytest.approx(min(4.0, 3.6 - face), abs=0.01), k


def test_a_scene_with_movers_runs_through_qfree_run_and_is_deterministic(tmp_path):
    from planner.perturb import parse_ops, perturb

    scene = perturb(load_scene("lecture_convex"), parse_ops("dynamic:2,0.3"), 3)
    path = tmp_path / "movers.json"
    path.write_text(json.dumps(scene.to_dict()))
    texts = []
    for k in range(2):
        code = main(["run", str(path), "--out", str(tmp_path / str(k)), "--size", "320x240"])
        report = json.loads((tmp_path / str(k) / f"{scene.name}.json").read_text())
        assert code in (0, 4)
        assert report["checks_run"] == ["contacts", "geometry", "camera"]
        if report["contacts"] == 0:
            assert report["min_clearance_m"] >= -0.002  # no contact: no overlap beyond Bullet's margin
        report.pop("timing")
        texts.append(json.dumps(report))
    assert texts[0] == texts[1]


def test_dynamic_discs_cross_the_maps_path_clear_of_start_and_goal():
    from shapely.geometry import LineString, Point

    from planner.generate import generate_scene
    from planner.perturb import DYNAMIC_RADIUS, parse_ops, perturb

    for i in range(5):
        base = generate_scene("convex-sparse", 21, i)
        scene = perturb(base, parse_ops("dynamic:3,0.3"), i)
        assert scene == perturb(base, parse_ops("dynamic:3,0.3"), i)
        movers = [o for o in scene.obstacles if o.motion is not None]
        assert 1 <= len(movers) <= 3
        path = LineString(plan(base).waypoints)
        for o in movers:
            assert not o.in_map and o.motion.speed == 0.3
            sweep = LineString(o.motion.waypoints[1:])
            assert sweep.intersects(path.buffer(1e-6)) or sweep.distance(path) < 1e-6
            start, goal = Point(scene.start[:2]), Point(scene.goal)
            reach = scene.robot_radius + DYNAMIC_RADIUS
            assert sweep.distance(start) > reach and sweep.distance(goal) > reach
        assert plan(scene).length == pytest.approx(plan(base).length)  # the planner ignores them


def test_the_bug_bounds_are_not_claimed_for_a_world_that_moves():
    from planner.perturb import parse_ops

    ops = parse_ops("dynamic:1,0.3")
    moving = one_row("bug2", load_scene("u_trap"), "t", 0, "kinematic", perturb=ops)
    still = one_row("bug2", load_scene("u_trap"), "t", 0, "kinematic")
    assert moving["bug2_bound"] is None and moving["bug2_bound_held"] is None
    assert still["bug2_bound"] is not None and still["bug2_bound_held"] is True


def test_one_time_gives_the_numbers_of_many_times():
    """A mover is placed at every physics step through the scalar path, which uses no arrays: it gives the
    array path's numbers bit for bit, a zero-length segment and times past many turns included."""
    rng = np.random.default_rng(5)
    for _ in range(40):
        w = [tuple(float(c) for c in p) for p in rng.uniform(-5, 5, (int(rng.integers(2, 6)), 2))]
        w.insert(1, w[0])  # a zero-length segment
        m = Motion(tuple(w), float(rng.uniform(0.05, 2.0)))
        t = np.concatenate([np.arange(0.0, 300.0, 37 / 240), rng.uniform(0, 1000, 100)])
        many = m.offset(t)
        assert many.shape == (len(t), 2)
        assert all(m.offset(float(ti)).tobytes() == row.tobytes() for ti, row in zip(t, many, strict=True))
