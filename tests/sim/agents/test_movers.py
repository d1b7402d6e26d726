"""The mover watch: moving returns found, tracked at their true velocity, and never invented in a still world
(exact or noisy senses); the hybrid agent that uses it keeps clear of moving discs that run into the
planned agent."""

import numpy as np
import pytest
from shapely.geometry import Point

from planner.generate import generate_scene
from planner.perturb import parse_ops
from planner.scene import load_scene, parse_scene
from sim.agents import AgentConfig, Body
from sim.agents.movers import MoverWatch, unicycle
from sim.agents.scan import Scan
from sim.env.nav import NavEnv
from sim.episode.loop import run_episode
from sim.experiments.rows import job


def _drive(scene, steps: int, action=(0.4, 0.0)):
    """Drive straight in the kinematic world, feeding a watch; the per-step moving masks and the watch."""
    env = NavEnv(scene, backend="kinematic", control_hz=10)
    obs, _ = env.reset(seed=1)
    cfg = AgentConfig(body=Body(angles=tuple(env.lidar.angles), range_max=env.lidar.range_max, dt=0.1))
    watch = MoverWatch(cfg)
    masks = []
    for _ in range(steps):
        masks.append((watch.observe(Scan.of(obs, cfg)), obs))
        obs, *_ = env.step(np.array(action, np.float32))
    env.close()
    return masks, watch


def _crossing(vx: float, vy: float, y0: float = 1.0) -> dict:
    """An open arena, the robot at (1, 3) heading +x; a 0.5 m square at (4, y0) moving at (vx, vy)."""
    d = load_scene("u_trap").to_dict()
    d["bounds"] = [0, 0, 8, 6]
    d["start"], d["goal"] = [1, 3, 0], [7, 3]
    square = [[4 + dx, y0 + dy] for dx, dy in [(-0.25, -0.25), (0.25, -0.25), (0.25, 0.25), (-0.25, 0.25)]]
    end = [4 + 10 * vx, y0 + 10 * vy]
    motion = {"waypoints": [[4, y0], end], "speed": float(np.hypot(vx, vy))}
    d["obstacles"] = [{"name": "mover", "vertices": square, "motion": motion}]
    return d


@pytest.mark.parametrize(
    "velocity, y0, within",
    [
        ((0.0, 0.3), 1.0, 0.03),  # across the view
        ((0.0, -0.3), 5.0, 0.03),
        ((-0.3, 0.0), 3.0, 0.03),  # head-on
        ((-0.3, 0.1), 1.0, 0.1),  # obliquely: the centroid of the face it shows lags (measured 0.09 m/s)
        ((-0.2, -0.2), 5.0, 0.1),
    ],
)
def test_a_mover_in_view_is_flagged_and_tracked_at_its_velocity(velocity, y0, within):
    masks, watch = _drive(parse_scene(_crossing(*velocity, y0)), 40)
    assert any(m.any() for m, _ in masks[10:])
    tracks = [t for t in watch.tracks if t.confirmed]
    assert len(tracks) == 1 and watch.movers_seen == 1
    assert tracks[0].velocity() == pytest.approx(velocity, abs=within)
    mover = parse_scene(_crossing(*velocity, y0)).obstacles[0]
    for k, (m, obs) in enumerate(masks):  # every return it calls moving lies on the mover
        body = mover.polygon_at(0.1 * k)
        assert all(body.distance(Point(p)) < 0.02 for p in Scan.of(obs, watch.cfg).world[m])


@pytest.mark.parametrize("family", ["convex-dense", "concave-traps", "rooms-corridors", "mazes"])
@pytest.mark.parametrize("noise", ["", "lidar_noise:0.02,0.05"])
def test_the_hybrid_sees_no_mover_in_a_still_world(family, noise):
    for i in range(2):
        scene = generate_scene(family, 6161, i)
        spec = job("hybrid", scene, family, 6161 + i, "kinematic", perturb=parse_ops(noise)).config
        result = run_episode(spec)
        assert result.agent_stats["evasions"] == 0, (family, i)
        if not noise:
            assert result.agent_stats["movers"] == 0, (family, i)


def test_unicycle_rolls_out_arcs_and_lines():
    t = np.array([0.0, np.pi / 2])
    assert unicycle((0, 0, 0), 1.0, 1.0, t) == pytest.approx(np.array([[0, 0], [1, 1]]), abs=1e-12)
    assert unicycle((1, 2, np.pi / 2), 0.5, 0.0, np.array([2.0])) == pytest.approx(np.array([[1, 3]]))


def test_the_hybrid_keeps_clear_of_discs_that_hit_the_planned_agent():
    clean = {"planned": 0, "hybrid": 0}
    evasions = 0
    for i in range(8):
        scene = generate_scene("convex-sparse", 7171, i)
        for agent in clean:
            ops = parse_ops("dynamic:3,0.3")
            result = run_episode(
                job(agent, scene, "convex-sparse", 7171 + i, "kinematic", perturb=ops).config
            )
            clean[agent] += result.success and result.proofs["contacts"] == 0
            evasions += result.agent_stats.get("evasions", 0)
    assert clean["hybrid"] >= 6 and clean["hybrid"] > clean["planned"], clean
    assert evasions > 0


def test_a_mounted_lidars_free_space_is_judged_from_the_lidar():
    """A lidar mounted 1 m behind the axle sees a small box and, past it, its shadow: a place in that
    shadow was not seen free, though from the axle's midpoint it lies along a ray that saw the far wall.
    Points the lidar did see free (between it and the box, and in the open) are."""
    import math
    from dataclasses import replace

    from sim.world.lidar import cast_rays

    mount = (-1.0, 0.0)
    body = Body(angles=tuple(np.linspace(-math.pi, math.pi, 720, endpoint=False)), range_max=10.0, dt=0.1)
    cfg = AgentConfig(body=replace(body, lidar_mount=mount, radius=0.2))
    ring = [(-4, -4), (4, -4), (4, 4), (-4, 4)]
    box_ = [(0.0, 0.4), (0.2, 0.4), (0.2, 0.6), (0.0, 0.6)]
    edges = np.array([[*r[i], *r[(i + 1) % len(r)]] for r in (ring, box_) for i in range(len(r))], float)
    pose = np.array([0.0, 0.0, 0.0])
    r = cast_rays(mount, np.asarray(body.angles), body.range_max, edges)
    obs = {"lidar": r, "pose": pose, "goal": np.array([3.0, 0.0]), "twist": np.zeros(2)}
    watch = MoverWatch(cfg)
    watch.observe(Scan.of(obs, cfg))
    (past,) = watch.history
    lidar = np.array(mount)
    toward_box = np.array([0.1, 0.5]) - lidar
    shadow = lidar + 1.6 * toward_box / np.linalg.norm(toward_box)  # behind the box, as the lidar sees it
    seen = [lidar + 0.6 * toward_box / np.linalg.norm(toward_box), np.array([1.5, -1.5])]
    free = watch.seen_free(np.array([shadow, *seen]), past)
    assert free.tolist() == [False, True, True]
