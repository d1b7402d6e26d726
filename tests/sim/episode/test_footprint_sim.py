"""A polygon robot in PyBullet: its body is the footprint, it tracks (v, omega) as the disc robot does, and
the planned agent drives its rotate and drive motions through a corridor its circumscribed disc cannot enter
and along a corridor with two bends, with all three proofs on the footprint (contacts, camera pixels of the
footprint, the polygon's exact clearance at every physics step)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time

import numpy as np
import pytest
import shapely

from planner.cspace import footprint_at
from planner.footprint import disc_bounds
from planner.scene import parse_scene
from sim.episode.config import EpisodeConfig
from sim.episode.loop import run_episode
from sim.proofs.clearance import footprint_clearances
from sim.world.robot import EMPTY_ARENA, Robot, RobotConfig, steady_state_twist
from tests.helpers import ROOT
from tests.helpers import run_cli as _popen
from tests.scenegen import RECT, two_bends, two_rooms

NOTCHED = [
    (-0.15, -0.15),
    (0.45, -0.15),
    (0.45, 0.15),
    (0.3, 0.15),
    (0.3, 0.05),
    (0.1, 0.05),
    (0.1, 0.15),
    (-0.15, 0.15),
]
"""A concave footprint: the rectangle with a notch in its left side."""


LOADED = (
    "import sys\n"
    "from sim.cli import main\n"
    "code = main(sys.argv[1:])\n"
    "names = ('numba', 'planner._lattice_kernel', 'planner._minkowski_kernel')\n"
    "heavy = [m for m in names if m in sys.modules]\n"
    "print('loaded:', ', '.join(heavy) or 'none', file=sys.stderr)\n"
    "sys.exit(code)\n"
)
"""For ``python -c LOADED ARGV``: ``qfree ARGV`` in that interpreter, then which of the compiled kernels
(and numba) it loaded, as its last line on stderr."""


def run_cli(argv) -> tuple[int, str, str]:
    proc = _popen(*argv)
    out, err = proc.communicate(timeout=600)
    return proc.returncode, out, err


def with_footprint(data: dict, footprint, heading: float | None = None) -> dict:
    data = dict(data, robot={"footprint": [list(v) for v in footprint]})
    if heading is not None:
        data["goal"] = [*data["goal"][:2], heading]
    return data


@pytest.mark.parametrize("footprint", [RECT, NOTCHED], ids=["rectangle", "notched"])
def test_the_robot_body_is_the_footprint_with_its_wheels_and_casters_inside(footprint):
    from sim.world.bullet import pb
    from sim.world.physics import World

    scene = parse_scene(with_footprint(EMPTY_ARENA, footprint))
    cfg = RobotConfig(radius=scene.robot_radius, footprint=scene.footprint)
    with World(scene) as world:
        robot = Robot(world, (0.0, 0.0, 0.0), cfg)
        for _ in range(120):
            world.step()
        cid = world.client
        lo, hi = pb.getAABB(robot.id, -1, physicsClientId=cid)  # the base: body prisms and casters
        ox, oy = world.to_world(0.0, 0.0)
        xs, ys = [x for x, _ in footprint], [y for _, y in footprint]
        # Bullet pads an AABB by its collision margin (a few mm)
        assert lo[0] - ox == pytest.approx(min(xs), abs=0.03) and hi[0] - ox == pytest.approx(
            max(xs), abs=0.03
        )
        assert lo[1] - oy == pytest.approx(min(ys), abs=0.03) and hi[1] - oy == pytest.approx(
            max(ys), abs=0.03
        )
        body = shapely.Polygon(footprint)
        for link in (robot.left, robot.right):  # each wheel's outline seen from above is inside the footprint
            wlo, whi = pb.getAABB(robot.id, link, physicsClientId=cid)
            outline = shapely.box(
                wlo[0] - ox + 0.004, wlo[1] - oy + 0.004, whi[0] - ox - 0.004, whi[1] - oy - 0.004
            )
            assert body.contains(outline)
        x, y, th = robot.pose()
        assert math.hypot(x, y) < 2e-3 and abs(th) < 2e-3  # it stands on its three points


@pytest.mark.parametrize("v,omega", [(0.4, 0.0), (0.3, 1.0), (0.0, 1.0)])
def test_a_footprint_robot_tracks_commanded_twist_as_the_disc_robot_does(v, omega):
    cfg = RobotConfig(radius=math.hypot(0.45, 0.15), footprint=tuple(RECT))
    v_m, omega_m = steady_state_twist(v, omega, cfg)
    if v > 0:
        assert v_m == pytest.approx(v, rel=0.05)
    else:
        assert abs(v_m) < 0.05 * abs(omega) * cfg.track / 2 + 0.02
    assert omega_m == pytest.approx(omega, rel=0.05, abs=1e-3)


AHEAD = [(0.1, -0.1), (0.5, -0.1), (0.5, 0.1), (0.1, 0.1)]
"""A footprint whose origin is outside it (no inscribed disc: the bound from above does not hold)."""


@pytest.mark.parametrize("shape", [NOTCHED, AHEAD], ids=["notched", "origin-outside"])
def test_the_footprints_clearance_is_exact_where_it_can_be_the_least(shape):
    """Against shapely at every pose: equal where the bound says it may be the minimum, never above the true
    value, and the minimum and every overlap are the true ones."""
    scene = parse_scene(with_footprint(two_rooms(0.5), shape))
    rng = np.random.default_rng(3)
    poses = np.column_stack(
        [rng.uniform(0, 10, 400), rng.uniform(0, 4, 400), rng.uniform(-math.pi, math.pi, 400)]
    )
    got = footprint_clearances(scene, poses, shape)
    arena = shapely.box(*scene.bounds)
    solid = shapely.union_all([o.polygon for o in scene.obstacles])
    true = []
    for x, y, th in poses:
        body = footprint_at(shape, x, y, th)
        overlap = body.intersects(solid) or not arena.contains(body)
        true.append(-1.0 if overlap else min(body.distance(solid), body.distance(arena.exterior)))
    true = np.array(true)
    assert np.array_equal(got < 0, true < 0) and np.any(true < 0)
    clear = true >= 0
    assert np.all(got[clear] <= true[clear] + 1e-9)
    # the least clearance over a trajectory that stays clear is the true one
    assert footprint_clearances(scene, poses[clear], shape).min() == pytest.approx(
        true[clear].min(), abs=1e-9
    )
    touching = np.flatnonzero(clear & (got <= 0.1 + 1e-9))
    exact = footprint_clearances(scene, poses, shape, exact_below=0.1)
    assert np.allclose(exact[touching], true[touching], atol=1e-9)


def test_a_cluttered_worlds_footprint_clearances_are_the_whole_unions(monkeypatch):
    """Among 60 cylinders (more parts than PARTS_BY_TREE: measured part by part through an R-tree) the
    clearances are, to the bit, those measured against the union at once, overlaps included."""
    from sim.proofs import clearance

    rng = np.random.default_rng(9)
    a = np.arange(8) * math.pi / 4 + math.pi / 8
    cylinders = [
        [[float(cx + 0.08 * math.cos(t)), float(cy + 0.08 * math.sin(t))] for t in a]
        for cx, cy in zip(rng.uniform(0.5, 9.5, 60), rng.uniform(0.5, 3.5, 60), strict=True)
    ]
    data = with_footprint(two_rooms(0.5), RECT)
    data["obstacles"] = [{"name": f"c{k}", "vertices": v} for k, v in enumerate(cylinders)]
    scene = parse_scene(data)
    poses = np.column_stack(
        [rng.uniform(0, 10, 600), rng.uniform(0, 4, 600), rng.uniform(-math.pi, math.pi, 600)]
    )
    got = footprint_clearances(scene, poses, RECT, exact_below=0.3)
    monkeypatch.setattr(clearance, "PARTS_BY_TREE", 10**9)
    assert np.array_equal(got, footprint_clearances(scene, poses, RECT, exact_below=0.3))
    assert np.any(got < 0) and np.any(got > 0)


def test_a_robot_across_a_corridor_narrower_than_its_disc_rotates_drives_through_and_faces_the_goal(tmp_path):
    data = with_footprint(two_rooms(0.5), RECT, heading=math.pi / 2)
    scene = parse_scene(data)
    assert disc_bounds(scene, RECT).verdict == "undecided"  # the circumscribed disc has no path
    path = tmp_path / "rooms.json"
    path.write_text(json.dumps(data))
    out = tmp_path / "out"
    code, stdout, err = run_cli(["run", str(path), "--out", str(out)])
    assert code == 0, err
    report = json.loads((out / "rooms_0.5.json").read_text())
    assert (
        report["passed"]
        and report["outcome"] == "success"
        and report["checks_run"]
        == [
            "contacts",
            "geometry",
            "camera",
        ]
    )
    assert report["contacts"] == 0 and report["overlap_pixels"] == 0 and report["frames_checked"] > 600
    assert 0.09 <= report["min_clearance_m"] <= 0.1 + 1e-6  # the corridor leaves 0.1 m beside the body
    robot = report["robot"]
    assert robot["kind"] == "footprint" and robot["plan"]["how"] == "slices" and robot["plan"]["slices"] == 72
    assert [m["motion"] for m in robot["plan"]["motions"]] == ["rotate", "drive", "rotate"]
    assert robot["agent"]["max_lateral_m"] < scene.margin
    t, x, y, theta = report["trajectory"][-1]
    assert abs(math.remainder(theta - math.pi / 2, 2 * math.pi)) <= 0.05 and math.hypot(x - 8.5, y - 2) <= 0.1
    for ext in ("png", "mp4"):
        assert (out / f"rooms_0.5.{ext}").stat().st_size > 10_000


def test_a_concave_robot_drives_the_corridor_in_pybullet_and_in_the_kinematic_world():
    scene = parse_scene(with_footprint(two_rooms(0.5), NOTCHED))
    for backend in ("pybullet", "kinematic"):
        r = run_episode(EpisodeConfig(world=scene, backend=backend))
        assert r.passed, (backend, r.outcome, r.proofs)
        assert r.proofs["min_clearance_m"] == pytest.approx(0.1, abs=0.01)


def test_a_corridor_with_two_bends_is_driven_with_every_proof_holding():
    scene = parse_scene(with_footprint(two_bends(0.7), RECT))
    assert disc_bounds(scene, RECT).verdict == "undecided"
    r = run_episode(EpisodeConfig(world=scene, camera=True, fps=10))
    p = r.proofs
    assert r.passed and p["contacts"] == 0 and p["overlap_pixels"] == 0 and p["min_clearance_m"] >= 0, p
    assert r.agent_stats["plan_how"] == "slices" and r.agent_stats["max_lateral_m"] < scene.margin


def test_a_corridor_narrower_than_the_inscribed_disc_is_no_path_exit_3_without_the_lattice(tmp_path):
    """The inscribed disc's proof decides: ``plan`` and ``run`` exit 3 and never load the lattice's kernel
    or numba (no slices built, nothing compiled: the answer costs the disc planner's query; its time is
    the bench's to measure, not a test's)."""
    path = tmp_path / "narrow.json"
    path.write_text(json.dumps(with_footprint(two_rooms(0.28), RECT)))
    for argv in (["plan", str(path)], ["run", str(path), "--no-video", "--out", str(tmp_path / "o")]):
        proc = subprocess.run(
            [sys.executable, "-c", LOADED, *argv], capture_output=True, text=True, cwd=ROOT, timeout=600
        )
        assert proc.returncode == 3, (argv, proc.stderr)
        assert proc.stderr.splitlines()[-1] == "loaded: none", (argv, proc.stderr)
    report = json.loads((tmp_path / "o" / "rooms_0.28.json").read_text())
    assert report["status"] == "no_path" and report["outcome"] == "no_path"
    assert report["robot"]["plan"]["how"] == "inscribed_disc"
    assert "a proof" in report["robot"]["plan"]["meaning"]


def test_every_agent_takes_a_footprint_and_a_robot_the_simulator_cannot_build_is_one_line(tmp_path):
    from sim.env.nav import NavEnv

    path = tmp_path / "rooms.json"
    path.write_text(json.dumps(with_footprint(two_rooms(0.7), RECT)))
    thin = tmp_path / "thin.json"
    thin.write_text(
        json.dumps(with_footprint(two_rooms(0.7), [(-0.05, -0.05), (0.4, -0.05), (0.4, 0.05), (-0.05, 0.05)]))
    )
    code, stdout, err = run_cli(["check", str(path), "--agent", "bug2"])
    assert code == 0, err  # the footprint guard drives it (tests/sim/agents/test_guard.py)
    code, stdout, err = run_cli(["run", str(thin), "--no-video"])
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "robot.footprint: " in lines[0], err
    assert "puts the wheels and casters inside the disc of 0.1 m" in lines[0], err
    from gymnasium.utils.env_checker import check_env

    env = NavEnv(scene=str(path), backend="kinematic")  # the env itself takes the footprint robot
    obs, info = env.reset(seed=0)
    assert info["optimal_path_length"] == pytest.approx(7.0, abs=0.2)  # the lattice plan's length
    env.close()
    import gymnasium

    made = gymnasium.make("sim:qfree/Nav-v0", scene=str(path), backend="kinematic", render_mode="rgb_array")
    check_env(made.unwrapped)  # and keeps the contract RL libraries rely on
    made.close()


def test_the_kinematic_world_refuses_a_move_that_only_the_polygon_would_collide_in():
    """Heading into a wall nose first: the inscribed disc would pass, the footprint's nose stops it."""
    from sim.env.nav import NavEnv

    data = with_footprint(two_rooms(0.7), RECT)
    data["start"] = [3.3, 1.0, 0.0]  # 0.7 m from the corridor's wall: the nose (0.45 m) reaches it first
    env = NavEnv(scene=parse_scene(data), backend="kinematic", max_steps=40)
    env.reset(seed=0)
    bumped = False
    for _ in range(30):
        obs, _, terminated, truncated, info = env.step(np.array([0.4, 0.0], np.float32))
        bumped |= bool(obs["bump"])
    x = float(obs["pose"][0])
    assert bumped and 3.5 < x < 4.0 - 0.45 + 1e-9
    env.close()


def test_a_footprint_run_is_the_same_report_twice_and_its_clearance_sees_a_moving_obstacle():
    from sim.episode.config import EpisodeConfig
    from sim.episode.report import run_scene

    scene = parse_scene(with_footprint(two_rooms(0.7), NOTCHED))
    import planner.rotation

    a, _ = run_scene(EpisodeConfig(world=scene), None)
    planner.rotation._plans.clear()  # the second run searches again, not from the cache
    b, _ = run_scene(EpisodeConfig(world=scene), None)
    a.pop("timing"), b.pop("timing")
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True) and a["passed"]
    # a moving obstacle: the clearance follows it to where it is at each pose's time
    data = with_footprint(two_rooms(0.7), RECT)
    data["obstacles"].append(
        {
            "name": "box",
            "vertices": [[1.6, 0.5], [2.0, 0.5], [2.0, 0.9], [1.6, 0.9]],
            "motion": {"waypoints": [[0.0, 0.0], [0.0, 1.0]], "speed": 0.5},
        }
    )
    moving = parse_scene(data)
    poses = np.array([[1.5, 2.0, 0.0]] * 3)
    times = np.array([0.0, 1.0, 2.0])  # the box's top edge at y = 0.9, 1.4 and 1.9: the body spans 1.85-2.15
    got = footprint_clearances(moving, poses, RECT, times, exact_below=2.0)
    assert got[:2] == pytest.approx([0.95, 0.45], abs=1e-9) and got[2] < 0


def test_a_footprint_robot_stops_before_an_obstacle_its_map_lacks_and_declares_blocked():
    data = with_footprint(two_rooms(0.7), RECT)
    data["start"] = [1.5, 2.0, 0.0]
    data["obstacles"].append(
        {"name": "unmapped", "vertices": [[2.6, 1.6], [2.9, 1.6], [2.9, 2.4], [2.6, 2.4]], "in_map": False}
    )
    world = parse_scene(data)
    r = run_episode(EpisodeConfig(world=world))
    assert r.outcome == "blocked" and r.proofs["contacts"] == 0 and r.proofs["min_clearance_m"] > 0
    x, y, _ = r.trajectory[-1][1:]
    assert 2.6 - 0.45 - 0.2 < x < 2.6 - 0.45  # stopped with its nose short of the box


def test_a_start_pose_whose_footprint_overlaps_a_wall_is_an_invalid_start_not_a_missing_path():
    from planner.plan import Status
    from planner.rotation import plan_footprint
    from sim.episode.report import run_scene

    data = with_footprint(two_rooms(0.7), RECT)
    data["start"] = [3.7, 1.0, 0.0]  # the centre is clear of the wall at x = 4, the nose 0.45 m ahead is not
    scene = parse_scene(data)
    plan = plan_footprint(scene, RECT)
    assert plan.status is Status.INVALID_START and plan.meaning.startswith("invalid start: the footprint")
    report, code = run_scene(EpisodeConfig(world=scene), None)
    assert code == 3 and report["status"] == "invalid_start" and report["outcome"] == "no_path"
    assert report["robot"]["agent"]["plan_meaning"].startswith("invalid start")


def test_bullets_ray_casts_see_a_corridor_wall_nearer_than_the_footprints_reach():
    """In a 0.5 m corridor the walls are 0.25 m from the lidar, the nose 0.45 m: Bullet's rays start where
    each leaves the footprint, not outside its circumscribed disc, and read what the geometric lidar reads."""
    from sim.env.nav import NavEnv
    from sim.world.lidar import LidarConfig

    data = with_footprint(two_rooms(0.5), NOTCHED)
    data["start"] = [5.0, 2.0, 0.1]
    scene = parse_scene(data)
    a, b = (NavEnv(scene=scene, lidar=LidarConfig(caster=c)) for c in ("geometry", "bullet"))
    ra, rb = a.reset(seed=0)[0]["lidar"], b.reset(seed=0)[0]["lidar"]
    side = np.abs(np.sin(np.asarray(a.lidar.angles))) > 0.9  # the rays across the corridor
    assert np.all(ra[side] < 0.3) and np.allclose(ra, rb, atol=0.015)
    a.close(), b.close()


def test_a_lattice_the_bounds_make_too_large_is_refused_in_one_line_before_it_is_built(tmp_path):
    """A 2 km arena whose only way is a corridor the circumscribed disc cannot enter: the lattice over its
    bounds would hold 1e11 states; qfree run says so (exit 2) instead of allocating them."""
    data = with_footprint(two_rooms(0.5), RECT)
    data["bounds"] = [0, 0, 2000, 2000]
    data["obstacles"][1]["vertices"] = [[4, 2.25], [6, 2.25], [6, 2000], [4, 2000]]
    path = tmp_path / "huge.json"
    path.write_text(json.dumps(data))
    t0 = time.perf_counter()
    code, _, err = run_cli(["run", str(path), "--no-video", "--out", str(tmp_path / "o")])
    lines = err.strip().splitlines()
    assert (
        code == 2 and len(lines) == 1 and "huge.json: bounds: a lattice of 72 slices at 0.05 m" in lines[0]
    ), err
    assert "take a coarser lattice" in lines[0] and time.perf_counter() - t0 < 30
    assert not (tmp_path / "o" / "rooms_0.5.json").exists()  # nothing half-written


def test_a_footprint_ahead_of_its_origin_gets_its_least_clearance_exactly():
    """The origin 2 cm from a wall, the body 12 cm from it; elsewhere the body 10 cm from a wall, the origin
    60 cm: the origin's distance is no bound from above, so both are measured and the least is 0.10 m."""
    scene = parse_scene(with_footprint(two_rooms(0.5), AHEAD))
    poses = np.array([[0.02, 2.0, 0.0], [0.6, 2.0, math.pi]])
    got = footprint_clearances(scene, poses, AHEAD)
    assert got == pytest.approx([0.12, 0.1], abs=1e-9)


def test_the_frames_header_names_the_run_and_shows_the_clearance_from_the_first_frame():
    """The header of every frame says what runs (scene and agent) and the robot's exact clearance, from the
    frame at reset on (it read "n/a" until Bullet's distance query first found a body within 0.5 m)."""
    from planner.scene import load_scene
    from sim.env.nav import NavEnv
    from sim.proofs.clearance import clearances

    for name in ("long_robot_corridor", "lecture_convex"):
        scene = load_scene(name)
        frames = []
        env = NavEnv(
            scene=scene, proofs=("contacts", "camera"), frame_sink=frames.append, label=f"{name} [planned]"
        )
        try:
            env.reset(seed=0)
            env.flush_frames()
            overlay = env.recorder.overlay
            assert len(frames) == 1 and overlay.label == f"{name} [planned]"
            start = np.array([scene.start])
            exact = clearances(scene, start, scene.robot_radius, np.zeros(1), scene.footprint)[0]
            assert np.isfinite(overlay.least) and overlay.least == pytest.approx(exact, abs=1e-9)
            assert exact > 0.5  # farther than Bullet's distance query reaches: the old header said n/a
        finally:
            env.close()


def test_run_figures_label_their_axes_and_keep_the_legend_off_the_arena(tmp_path, monkeypatch):
    import matplotlib.pyplot as plt

    import sim.output.figures
    from planner.plan import Planner
    from planner.scene import load_scene

    kept = []
    close = plt.close
    monkeypatch.setattr(sim.output.figures.plt, "close", kept.append)
    scene = load_scene("lecture_convex")
    planner = Planner.prepare(scene)
    result = planner.query(scene.start[:2], scene.goal)
    report = {"agent": "planned", "outcome": "success", "contacts": 0, "overlap_pixels": None}
    traj = np.array([[0.0, *scene.start], [1.0, *scene.goal, 0.0]])
    sim.output.figures.run_figure(scene, planner, result, traj, report, tmp_path / "r.png")
    sim.output.figures.plan_figure(scene, planner, result, tmp_path / "p.png")
    for fig in kept:
        (ax,) = fig.axes
        assert (ax.get_xlabel(), ax.get_ylabel()) == ("x [m]", "y [m]")
        fig.canvas.draw()
        box, legend = ax.get_window_extent(), ax.get_legend().get_window_extent()
        assert legend.x0 >= box.x1  # beside the axes, over no obstacle
    assert len(kept) == 2 and "camera off" in kept[0].axes[0].get_title()
    for fig in kept:
        close(fig)
