"""qfree/Nav-v0: Gymnasium API conformance, determinism, vector envs, signals, lidar and contact polling."""

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import sim  # noqa: F401  (registers qfree/Nav-v0)
from planner.scene import load_scene
from sim.constants import CONTROL_HZ
from sim.env.nav import NavEnv
from sim.experiments.rows import bug_bounds
from sim.experiments.stats import wilson
from tests.helpers import one_row


def test_check_env_passes_with_rgb_array():
    env = gym.make("sim:qfree/Nav-v0", scene="u_trap", render_mode="rgb_array")
    check_env(env.unwrapped)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    assert env.metadata["render_fps"] == CONTROL_HZ
    env.close()


@pytest.mark.parametrize("backend", ["pybullet", "kinematic"])
def test_same_seed_rollouts_are_identical(backend):
    def rollout(seed):
        env = gym.make("sim:qfree/Nav-v0", family="convex-sparse", backend=backend)
        obs, info = env.reset(seed=seed)
        trace = [obs["pose"].copy(), obs["lidar"].copy()]
        rng = np.random.default_rng(1)
        for _ in range(40):
            obs, reward, term, trunc, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
            trace += [
                obs["pose"].copy(),
                obs["lidar"].copy(),
                np.array([reward]),
                np.array([info["path_length"]]),
            ]
        env.close()
        return trace

    a, b, c = rollout(5), rollout(5), rollout(6)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c, strict=True))


def test_async_vector_env_of_two_runs():
    """Two envs in worker processes give, step by step, what two envs in this process give."""
    kwargs = dict(scene="u_trap", random_start=True)
    envs = gym.make_vec("qfree/Nav-v0", num_envs=2, vectorization_mode="async", **kwargs)
    local = [gym.make("qfree/Nav-v0", **kwargs) for _ in range(2)]
    obs, info = envs.reset(seed=[1, 2])
    mine = [e.reset(seed=s)[0] for e, s in zip(local, (1, 2), strict=True)]
    actions = np.array([[0.5, 0.0], [0.3, -0.6]], np.float32)
    for _ in range(5):
        for k in range(2):
            assert np.array_equal(obs["pose"][k], mine[k]["pose"])
            assert np.array_equal(obs["lidar"][k], mine[k]["lidar"])
        obs, reward, term, trunc, info = envs.step(actions)
        steps = [e.step(a) for e, a in zip(local, actions, strict=True)]
        mine = [s[0] for s in steps]
        assert reward.tolist() == [s[1] for s in steps]
    assert not np.array_equal(obs["pose"][0], obs["pose"][1])  # two seeds, two episodes
    envs.close()
    for e in local:
        e.close()


def test_lidar_sees_the_same_world_in_both_backends():
    scene = load_scene("u_trap")
    a, b = NavEnv(scene=scene), NavEnv(scene=scene, backend="kinematic")
    oa, _ = a.reset(seed=0)
    ob, _ = b.reset(seed=0)
    hit = ob["lidar"] < 3.9
    assert hit.sum() > 10
    assert np.allclose(oa["lidar"][hit], ob["lidar"][hit], atol=0.01)
    a.close()


def test_info_and_reward_signals():
    env = NavEnv(scene="u_trap", backend="kinematic")
    obs, info = env.reset(seed=0)
    assert set(info) == {
        "is_success",
        "contact_onsets",
        "path_length",
        "optimal_path_length",
        "outcome",
        "cost",
        "sim_time",
    }
    # the exact disc optimum (the circumscribed 32-gons give 9.0038)
    assert info["optimal_path_length"] == pytest.approx(9.0026, abs=2e-4)
    # drive straight at the U's back wall: progress is rewarded, then the bump costs
    costs = []
    for _ in range(400):
        obs, reward, term, trunc, info = env.step(np.array([1.0, 0.0], np.float32))
        costs.append(info["cost"])
    assert info["contact_onsets"] >= 1 and sum(costs) >= 1 and obs["bump"][0] == 1


@pytest.mark.parametrize("name", ["lecture_convex", "doorway", "slalom", "rooms_doors"])
def test_planned_agent_succeeds_with_zero_contacts(name):
    row = one_row("planned", load_scene(name), "bundled", 0, "pybullet")
    assert row["outcome"] == "success" and row["contacts"] == 0 and row["spl"] >= 0.9


def test_wilson_interval_and_bounds():
    lo, hi = wilson(9, 10)
    assert 0.59 < lo < 0.6 and 0.98 < hi < 0.99
    assert wilson(0, 0) == (0.0, 1.0)
    scene = load_scene("u_trap")
    b1, b2 = bug_bounds(scene, [(3.0, 4.0)], 0.42, 0.26)
    assert b1 > b2 > 7.0  # D = 7 plus the met ring's perimeter terms


def test_compare_cli_writes_csv_summary_charts_and_videos(tmp_path):
    from sim.cli import main

    code = main(
        [
            "compare",
            "--agents",
            "planned,bug0,bug2",
            "--scenes",
            "u_trap",
            "--out",
            str(tmp_path),
            "--backend",
            "kinematic",
            "--max-steps",
            "800",
        ]
    )
    assert code == 0
    lines = (tmp_path / "episodes.csv").read_text().splitlines()
    assert len(lines) == 4 and lines[0].startswith("family,scene,seed,map_error,agent,robot,outcome")
    assert "success %" in (tmp_path / "summary.md").read_text()
    assert (tmp_path / "compare.png").stat().st_size > 10_000
    assert len(list((tmp_path / "videos").glob("*.mp4"))) == 3


@pytest.mark.parametrize("footprint", [False, True], ids=["disc", "footprint"])
def test_contact_poll_gate_misses_nothing(footprint):
    """Skipping the poll on substeps that cannot hold a contact gives the same contacts, step by step,
    as polling after every substep (a long rectangle's nose swings far outside its wheels' track)."""
    from dataclasses import replace

    from planner.generate import generate_scene

    scene = generate_scene("convex-dense", 3, 0)
    if footprint:
        rect = ((-0.15, -0.15), (0.45, -0.15), (0.45, 0.15), (-0.15, 0.15))
        scene = replace(scene, footprint=rect, robot_radius=math.hypot(0.45, 0.15))

    def run(gate):
        env = NavEnv(scene=scene)
        env.reset(seed=3)
        env.backend.gate = gate
        rng = np.random.default_rng(0)
        trace = []
        for k in range(400):
            backend = env.backend
            skipped.append(gate and (backend.clearance() - backend.CONTACT_MARGIN) / backend.reach >= 1)
            action = rng.uniform([-0.2, -1], [1, 1]) if k % 40 < 30 else np.array([-0.8, 0.0])  # back off
            obs, _, term, _, info = env.step(action.astype(np.float32))
            trace.append((info["contact_onsets"], int(obs["bump"][0]), env.backend.monitor.contact_steps))
            if term:
                break
        env.close()
        return trace

    skipped: list[bool] = []
    gated = run(True)
    assert sum(skipped) > 100  # substeps went unpolled on many control steps of the gated run
    every = run(False)  # poll after every substep
    assert gated == every
    assert every[-1][0] >= 5  # the run really touched things, again and again


def test_lidar_sees_obstacles_lower_than_its_usual_mount():
    """The scan plane sits above the robot's body, unless an obstacle is lower: then it drops to see it."""
    from planner.scene import parse_scene
    from sim.env.pybullet import PyBulletBackend
    from sim.world.lidar import LidarConfig
    from tests.scenegen import make

    slab = [[(2.0, 0.5), (2.4, 0.5), (2.4, 3.5), (2.0, 3.5)]]
    tall = make(slab, (1.0, 2.0), (3.5, 2.0), (0, 0, 4, 4), 0.18, 0.05)
    low = tall.to_dict()
    low["obstacles"][0]["height"] = 0.08
    for scene, above in ((tall, True), (parse_scene(low), False)):
        backend = PyBulletBackend(scene, LidarConfig())
        assert (backend.lidar_z > 0.13) == above
        assert backend.ranges()[0] == pytest.approx(1.0, abs=0.01)  # ray 0, ahead, hits the slab at x = 2
        backend.close()


# ---------------------------------------------------------------------------------------------------------
# the contract RL libraries rely on


def _spawned_make(queue):
    import gymnasium as gym

    env = gym.make("sim:qfree/Nav-v0", scene="u_trap", backend="kinematic")
    obs, _ = env.reset(seed=1)
    queue.put((sorted(obs), env.spec.max_episode_steps))
    env.close()


def test_the_module_qualified_id_works_in_a_fresh_spawned_process():
    import multiprocessing as mp

    ctx = mp.get_context("spawn")  # a process that never imported sim, as SB3's forkserver workers
    queue = ctx.Queue()
    p = ctx.Process(target=_spawned_make, args=(queue,))
    p.start()
    keys, limit = queue.get(timeout=120)
    p.join(timeout=60)
    assert p.exitcode == 0
    assert keys == ["bump", "goal", "lidar", "pose", "twist"] and limit == 3000


def test_stable_baselines3_subproc_vec_env():
    pytest.importorskip("stable_baselines3", reason="SB3 is not a test extra (torch pulls about 3 GB)")
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = make_vec_env(
        "sim:qfree/Nav-v0", n_envs=2, vec_env_cls=SubprocVecEnv, env_kwargs={"backend": "kinematic"}
    )
    obs = venv.reset()
    assert obs["lidar"].shape[0] == 2
    _, _, _, infos = venv.step(np.zeros((2, 2), np.float32))
    venv.close()
    assert [i["outcome"] for i in infos] == ["running", "running"]


def test_a_reset_pybullet_env_refuses_to_be_copied_and_a_kinematic_one_copies():
    import copy
    import pickle

    env = NavEnv(scene="u_trap")
    env.reset(seed=0)
    with pytest.raises(TypeError, match="cannot be copied or pickled"):
        copy.deepcopy(env)
    with pytest.raises(TypeError, match="cannot be copied or pickled"):
        pickle.dumps(env)
    env.step(np.zeros(2))  # the original is unharmed
    env.close()
    kin = NavEnv(scene="u_trap", backend="kinematic")
    kin.reset(seed=0)
    twin = copy.deepcopy(kin)
    a = kin.step(np.array([1.0, 0.0]))[0]["pose"]
    b = twin.step(np.array([1.0, 0.0]))[0]["pose"]
    assert np.array_equal(a, b) and kin.backend is not twin.backend


def test_truncation_reports_timeout_and_stuck_contact_reports_collision():
    env = NavEnv(scene="u_trap", backend="kinematic", max_steps=5)
    env.reset(seed=0)
    for _ in range(5):
        _, _, terminated, truncated, info = env.step(np.zeros(2))
    assert truncated and not terminated and info["outcome"] == "timeout"
    env = NavEnv(scene="u_trap")  # drive into the U's back and keep pushing
    env.reset(seed=0)
    outcomes = []
    for _ in range(400):
        obs, _, terminated, truncated, info = env.step(np.array([1.0, 0.0]))
        outcomes.append(info["outcome"])
        if terminated or truncated:
            break
    env.close()
    assert info["outcome"] == "collision" and terminated and info["contact_onsets"] >= 1
    assert set(outcomes[:-1]) == {"running"}


def test_bad_actions_and_step_before_reset_are_clear_errors():
    import gymnasium as gym

    env = NavEnv(scene="u_trap", backend="kinematic")
    with pytest.raises(gym.error.ResetNeeded):
        env.step(np.zeros(2))
    env.reset(seed=0)
    for bad, match in [
        (np.array([np.nan, 0.0]), "finite"),
        (np.zeros(3), r"shape \(2,\)"),
        (0.5, r"shape \(2,\)"),
        ([[0.1, 0.2]], r"shape \(2,\)"),
    ]:
        with pytest.raises(ValueError, match=match):
            env.step(bad)


def test_the_constructor_validates_and_options_are_checked():
    from planner.errors import SceneError

    with pytest.raises(SceneError):
        NavEnv(scene="no_such_scene")
    with pytest.raises(ValueError, match="unknown family"):
        NavEnv(family="nope")
    with pytest.raises(ValueError, match="not both"):
        NavEnv(scene="u_trap", family="mazes")
    env = NavEnv(scene="u_trap", backend="kinematic")
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"sceen": "maze"})
    with pytest.raises(TypeError, match="a scene is a bundled name"):
        env.reset(options={"scene": 42})
    d = load_scene("doorway").to_dict()
    _, info = env.reset(options={"scene": d})
    assert env.scene.name == "doorway" and info["optimal_path_length"] > 0
    _, info = env.reset(options={"scene": load_scene("maze")})
    assert env.scene.name == "maze"


def test_random_start_draws_a_free_start_per_seed_on_a_fixed_scene():
    from planner.cspace import configuration_space, free_point_test

    fixed = NavEnv(scene="rooms_doors", backend="kinematic")
    assert np.array_equal(fixed.reset(seed=1)[0]["pose"], fixed.reset(seed=2)[0]["pose"])
    env = NavEnv(scene="rooms_doors", backend="kinematic", random_start=True, random_goal=True)
    is_free = free_point_test(configuration_space(load_scene("rooms_doors")))
    poses = []
    for seed in range(6):
        obs, info = env.reset(seed=seed)
        x, y, _ = env.scene.start
        assert is_free(x, y) and is_free(*env.scene.goal)
        assert env.observation_space.contains(obs)
        poses.append(tuple(obs["pose"]))
    assert len(set(poses)) == 6
    again, _ = env.reset(seed=3)
    assert tuple(again["pose"]) == poses[3]


def test_kinematic_observations_stay_in_the_observation_space():
    from dataclasses import replace

    env = NavEnv(scene=replace(load_scene("u_trap"), start=(1.5, 4.0, 4.0)), backend="kinematic")
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    for _ in range(20):
        obs, *_ = env.step(np.array([0.3, 1.0]))
        assert env.observation_space.contains(obs)


def test_record_video_wrapper_records_an_episode(tmp_path):
    pytest.importorskip("moviepy", reason="moviepy comes with the rl and test extras")
    import gymnasium as gym
    from gymnasium.wrappers import RecordVideo

    env = RecordVideo(
        gym.make("sim:qfree/Nav-v0", scene="doorway", render_mode="rgb_array", max_episode_steps=15),
        str(tmp_path),
        episode_trigger=lambda k: True,
    )
    env.reset(seed=0)
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(np.array([0.5, 0.0]))
        done = terminated or truncated
    env.close()
    videos = list(tmp_path.glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000


@pytest.mark.parametrize("backend", ["pybullet", "kinematic"])
@pytest.mark.parametrize("size", [(320, 240), (640, 480)])
def test_frames_show_the_whole_overlay_the_walls_and_the_start(backend, size):
    from sim.constants import HEADER_PX

    env = NavEnv(scene="u_trap", backend=backend, render_mode="rgb_array", size=size)
    env.reset(seed=0)
    for _ in range(10):
        env.step(np.array([0.5, 0.0]))
    img = env.render().astype(int)
    env.close()
    w, h = size
    text = np.flatnonzero((img[:HEADER_PX] < 128).all(axis=2).any(axis=0))
    assert len(text) and text.max() < w - 3  # the header's text ends inside the frame
    below = img[HEADER_PX : HEADER_PX + 12, w // 2]
    assert (below.max(axis=1) < 80).any()  # the north wall is drawn below the header, not under it
    left = img[h // 2, : w // 8]
    assert (left.max(axis=1) < 80).any()  # and the west wall
    teal = (np.abs(img - np.array([42, 157, 143])).sum(axis=2) < 40).sum()
    assert teal > 5  # the start marker


@pytest.mark.parametrize("name", ["rooms_doors", "concave_star", "touching_overlapping"])
def test_the_geometric_lidar_equals_bullets_ray_casts(name):
    """The default lidar, cast exactly in the scan plane against the world's prism cross-sections, reads
    Bullet's rayTestBatch distances at random free poses, but for Bullet's collision margin: its rays stop
    about 1 mm short of a convex piece (margin / sin(incidence): up to about 1 cm at grazing rays) and
    exactly at the walls (boxes); never beyond the true surface."""
    from dataclasses import replace

    from sim.world.lidar import LidarConfig

    scene = load_scene(name)
    envs = [
        NavEnv(scene=scene, lidar=LidarConfig(caster=c), random_start=True) for c in ("geometry", "bullet")
    ]
    hits, diffs = 0, []
    for seed in range(6):
        a, b = (e.reset(seed=seed)[0]["lidar"] for e in envs)
        assert np.array_equal(envs[0].backend.pose, envs[1].backend.pose)
        seen = (a < 3.99) & (b < 3.99)
        hits += int(seen.sum())
        assert np.all(((a < 3.99) == (b < 3.99)) | (np.abs(a - b) < 0.01))  # a miss only at the range's edge
        diffs += (a[seen].astype(float) - b[seen]).tolist()
    assert hits > 100
    assert min(diffs) > -1e-4 and max(diffs) < 0.015 and np.median(np.abs(diffs)) < 0.0015
    for e in envs:
        e.close()
    with pytest.raises(ValueError, match="caster"):
        NavEnv(scene=scene, lidar=replace(LidarConfig(), caster="sonar")).reset(seed=0)


@pytest.mark.parametrize("backend", ["pybullet", "kinematic"])
def test_a_short_lidar_far_from_everything_reads_its_range(backend):
    """No edge within the sensor's reach (the geometric lidar culls them all): every ray reads the range."""
    from sim.world.lidar import LidarConfig

    env = NavEnv(scene="rooms_doors", backend=backend, lidar=LidarConfig(range_max=0.3))
    obs, _ = env.reset(seed=0)
    assert np.all(obs["lidar"] == np.float32(0.3))
    env.close()


@pytest.mark.parametrize("backend", ["kinematic", "pybullet"])
def test_a_time_limit_from_make_ends_the_episode_as_timeout(backend):
    """``gymnasium.make(..., max_episode_steps=5)`` truncates through Gymnasium's TimeLimit, outside the env:
    the last step's outcome is "timeout", as with the env's own limit; without a limit to hit, "running"."""
    env = gym.make("sim:qfree/Nav-v0", scene="u_trap", backend=backend, max_episode_steps=5)
    try:
        env.reset(seed=0)
        outcomes = []
        for _ in range(5):
            _, _, terminated, truncated, info = env.step(np.zeros(2, np.float32))
            outcomes.append((terminated, truncated, info["outcome"], info["is_success"]))
        assert outcomes[:4] == [(False, False, "running", False)] * 4
        assert outcomes[4] == (False, True, "timeout", False)
        assert env.spec.max_episode_steps == 5
    finally:
        env.close()
    own = gym.make("sim:qfree/Nav-v0", scene="u_trap", backend=backend, max_steps=3, max_episode_steps=-1)
    try:
        own.reset(seed=0)
        infos = [own.step(np.zeros(2, np.float32))[4]["outcome"] for _ in range(3)]
        assert infos == ["running", "running", "timeout"]
    finally:
        own.close()


@pytest.mark.parametrize("kind", ["pybullet", "kinematic"])
def test_both_worlds_implement_the_backend_protocol(kind):
    """The env reads a world only through :class:`sim.env.backend.Backend` (no probing with getattr)."""
    from sim.env.backend import Backend
    from sim.env.nav import BACKENDS
    from sim.world.lidar import LidarConfig

    backend = BACKENDS[kind](load_scene("doorway"), LidarConfig())
    try:
        backend.reset()
        backend.record(True, None, 8)
        assert isinstance(backend, Backend)
        assert backend.HAS_CAMERA == (kind == "pybullet") and backend.COPYABLE == (kind == "kinematic")
        assert (backend.monitor is None) == (kind == "kinematic") and backend.camera is None
        backend.apply(0.2, 0.0, 0.1)
        assert backend.time == pytest.approx(0.1) and len(backend.ranges()) == 72
    finally:
        backend.close()


@pytest.mark.parametrize("backend", ["pybullet", "kinematic"])
def test_a_benchmarks_rules_end_on_the_first_contact_and_time_from_the_first_motion(backend):
    """Rules (the BARN Challenge's): the first step in contact is a collision (qfree's own rule waits 5 s
    in contact); the clock starts where the robot has moved ``clock_from`` and times out ``time_limit``
    later, however long it stood first; success is within ``goal_tolerance``."""
    from sim.env.nav import Rules

    scene = load_scene("u_trap")
    first_contact = None
    env = NavEnv(scene=scene, backend=backend, rules=Rules(contact_ends=True))
    env.reset(seed=0)
    for k in range(400):  # straight into the U's back
        _, _, terminated, truncated, info = env.step(np.array([1.0, 0.0]))
        if info["cost"] and first_contact is None:
            first_contact = k
        if terminated or truncated:
            break
    env.close()
    assert info["outcome"] == "collision" and terminated and k == first_contact

    env = NavEnv(scene=scene, backend="kinematic", rules=Rules(clock_from=0.1, time_limit=2.0))
    env.reset(seed=0)
    for _ in range(30):  # 3 s standing still: no clock yet
        _, _, terminated, truncated, info = env.step(np.zeros(2))
    assert info["outcome"] == "running" and env.clock_start is None
    steps = 0
    while not (terminated or truncated):
        _, _, terminated, truncated, info = env.step(np.array([0.2, 0.0]))  # 0.1 m/s: 0.1 m in 1 s
        steps += 1
    started = env.clock_start
    assert truncated and info["outcome"] == "timeout" and started > 3.0
    assert math.hypot(*np.subtract(env.trail[round(started * CONTROL_HZ)][1:3], scene.start[:2])) >= 0.1
    assert math.hypot(*np.subtract(env.trail[round(started * CONTROL_HZ) - 1][1:3], scene.start[:2])) < 0.1
    assert info["sim_time"] - started == pytest.approx(2.0)

    far = math.dist(scene.start[:2], scene.goal)
    env = NavEnv(scene=scene, backend="kinematic", rules=Rules(goal_tolerance=far + 0.01))
    env.reset(seed=0)
    _, _, terminated, _, info = env.step(np.zeros(2))
    assert terminated and info["outcome"] == "success"
    with pytest.raises(ValueError, match="Rules.time_limit"):
        Rules(time_limit=-1.0)
