"""The footprint guard: every agent drives a polygon robot, its commands checked against the footprint."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.checker import FootprintChecker
from planner.generate import generate_scene
from sim.agents import REGISTRY, AgentConfig, Body, Given, make_agent
from sim.agents.guard import FootprintGuard, _blind_bins, body_relative
from sim.episode.config import EpisodeConfig, with_robot
from sim.episode.loop import run_episode
from sim.world.spec import profile

JACKAL = profile("jackal")


class Wants:
    """A stand-in agent that asks for one command, always."""

    name = "wants"

    def __init__(self, v: float, omega: float, cfg: AgentConfig) -> None:
        self.action = np.array([v / cfg.body.max_speed, omega / cfg.body.max_omega], np.float32)
        self.status, self.hits, self.walked = "running", [], []

    def reset(self, obs, given) -> None:
        pass

    def act(self, obs) -> np.ndarray:
        return self.action


def body(spec=JACKAL, rays: int = 360, fov: float = 2 * math.pi) -> Body:
    lidar = spec.lidar
    full = np.arange(rays) * 2 * math.pi / rays
    angles = np.linspace(-fov / 2, fov / 2, rays) if fov < 2 * math.pi else full
    return Body(
        radius=spec.reach,
        footprint=spec.footprint,
        angles=tuple(angles.tolist()),
        range_max=lidar.range_max,
        max_speed=spec.limits.max_speed,
        max_omega=spec.limits.max_omega,
    )


def wall_obs(b: Body, y: float) -> dict:
    """The robot at the origin facing +x beside a wall along y = ``y``: each ray's range to it."""
    a = np.asarray(b.angles)
    with np.errstate(divide="ignore"):
        r = np.where(np.sin(a) * np.sign(y) > 1e-9, abs(y) / np.abs(np.sin(a)), np.inf)
    return {
        "pose": np.zeros(3),
        "lidar": np.minimum(r, b.range_max).astype(np.float32),
        "goal": np.array([5.0, 0.0]),
        "twist": np.zeros(2),
    }


def test_a_turn_that_swings_a_corner_into_a_wall_is_not_taken():
    """Beside a wall nearer than the Jackal's corners reach, a turn toward it is refused; driving along the
    wall is left as it is."""
    cfg = AgentConfig(body=body())
    gap = FootprintChecker(JACKAL.footprint).half_width + 0.06
    obs = wall_obs(cfg.body, gap)
    along = FootprintGuard(Wants(0.5, 0.0, cfg), cfg)
    along.reset(obs, Given())
    assert np.array_equal(along.act(obs), along.inner.action) and along.vetoes == 0
    turn = FootprintGuard(Wants(0.0, 1.0, cfg), cfg)
    turn.reset(obs, Given())
    out = turn.act(obs)
    assert turn.vetoes == 1
    assert not np.array_equal(out, turn.inner.action)
    v, omega = float(out[0]) * cfg.body.max_speed, float(out[1]) * cfg.body.max_omega
    pts = _points(cfg, obs)
    assert turn.checker.motion_clearance(pts, v, omega, cfg.guard.horizon) >= cfg.motion.body_margin


def test_a_robot_wedged_at_the_margin_creeps_out_keeping_a_centimetre():
    """The Jackal a little turned toward a wall on its right, a wall 2.6 cm behind its rear corner: no
    command keeps the 3 cm margin (nor the clearance it has), so the guard takes the first way out that keeps
    WEDGED: creeping forward, which keeps 2.1 cm; its own turn, which swings the corner nearer, is not."""
    import sim.agents.guard as guard

    cfg = AgentConfig(body=body())
    obs = _tilted_beside_a_wall(cfg, gap=0.031, rear=-0.30)
    g = FootprintGuard(Wants(0.0, 1.0, cfg), cfg)
    g.reset(obs, Given())
    pts = _points(cfg, obs)
    keep = min(cfg.motion.body_margin, g.checker.clearance(pts, cap=guard.LOOK))
    escapes = [(0.0, 1.0), (-0.1, 1.0), (0.1, 1.0), (-0.1, 0.0), (0.1, 0.0)]
    assert all(g.checker.motion_clearance(pts, *c, 0.3, guard.LOOK) < keep for c in escapes)
    v, omega = g.act(obs) * [cfg.body.max_speed, cfg.body.max_omega]
    assert (round(float(v), 6), float(omega)) == (0.1, 0.0)
    assert guard.WEDGED <= g.fine.motion_clearance(pts, 0.1, 0.0, 0.3, guard.LOOK) < keep


def _tilted_beside_a_wall(cfg: AgentConfig, gap: float, rear: float | None, tilt: float = -0.1) -> dict:
    """The robot at the origin turned ``tilt`` toward a wall on its right whose nearest point is ``gap``
    from its front-right corner, and (``rear``) a wall across behind it at x = rear."""
    from sim.world.lidar import cast_rays

    corner = -(0.254 * math.sin(-tilt) + 0.215 * math.cos(tilt))  # the front-right corner's y
    edges = [(-5, corner - gap, 5, corner - gap)] + ([(rear, -5, rear, 5)] if rear is not None else [])
    ranges = cast_rays((0.0, 0.0), tilt + np.asarray(cfg.body.angles), cfg.body.range_max, np.array(edges))
    return {
        "pose": np.array([0.0, 0.0, tilt]),
        "lidar": ranges.astype(np.float32),
        "goal": np.array([5.0, 0.0]),
        "twist": np.zeros(2),
    }


def test_inside_the_margin_a_way_that_comes_no_nearer_is_taken():
    """The Jackal 1.2 cm from a wall along its right side, asked to drive on along it: at the control rate's
    1 cm resolution every motion's bound falls below the clearance it has (half the resolution is lost), so
    a guard asking each way out to come no nearer by that bound stopped the robot for good; checked at FINE,
    driving on keeps its clearance to within that resolution and ends no nearer, and is taken as asked. The
    footprint, placed densely along the drive, keeps its clearance."""
    import sim.agents.guard as guard

    cfg = AgentConfig(body=body())
    obs = _tilted_beside_a_wall(cfg, gap=0.012, rear=None, tilt=0.0)
    g = FootprintGuard(Wants(0.3, 0.0, cfg), cfg)
    g.reset(obs, Given())
    pts = _points(cfg, obs)
    now = g.checker.clearance(pts, cap=guard.LOOK)
    assert now < cfg.motion.body_margin
    moves = [(0.0, 1.0), (0.0, -1.0), (0.1, 0.0), (-0.1, 0.0), (0.3, 0.0)]
    assert all(g.checker.motion_clearance(pts, *c, 0.3, guard.LOOK) < now for c in moves)
    out = g.act(obs)
    assert g.vetoes == 1 and np.array_equal(out, g.inner.action)
    along = [g.checker.clearance(pts, (x, 0.0, 0.0), cap=guard.LOOK) for x in np.linspace(0, 0.09, 91)]
    assert min(along) >= now - 1e-6 > guard.CONTACT


def test_the_guard_speeds_a_fast_robot_up_no_faster_than_its_tyres_hold():
    """A Jackal (20 m/s^2) at rest asked for 2 m/s is given GRIP * dt (0.4 m/s); at 1 m/s, 1.4 m/s; braking
    and turning are left as asked; a robot whose limit is below GRIP is not touched."""
    import dataclasses

    import sim.agents.guard as guard

    fast = AgentConfig(body=dataclasses.replace(body(), max_accel=20.0))
    obs = wall_obs(fast.body, 5.0)
    for now, want, given in ((0.0, 2.0, 0.4), (1.0, 2.0, 1.4), (1.5, 0.2, 0.2), (0.0, -2.0, -0.4)):
        g = FootprintGuard(Wants(want, 0.5, fast), fast)
        g.reset(obs, Given())
        v, omega = g.act(obs | {"twist": np.array([now, 0.0])}) * [fast.body.max_speed, fast.body.max_omega]
        assert (round(float(v), 5), round(float(omega), 5)) == (given, 0.5), (now, want)
    assert guard.GRIP * fast.body.dt == pytest.approx(0.4)
    slow = AgentConfig(body=dataclasses.replace(body(), max_accel=3.0))
    g = FootprintGuard(Wants(2.0, 0.0, slow), slow)
    g.reset(obs, Given())
    assert np.array_equal(g.act(obs), g.inner.action)


def test_a_robot_with_acceleration_limits_is_checked_going_on_as_it_moves_for_a_period():
    """The Jackal 6 cm short of a wall ahead, asked to turn slowly in place: that command alone keeps the
    margin; but driving at 1 m/s toward the wall, it goes on so for a control period first (its wheels ramp
    to the command: 10 cm), and the guard, checking that motion before the command, refuses it."""
    import dataclasses

    from sim.world.lidar import cast_rays

    cfg = AgentConfig(body=dataclasses.replace(body(), max_accel=20.0))
    front = FootprintChecker(JACKAL.footprint).vertices
    ahead = max(x for x, _ in front) + 0.06
    ranges = cast_rays(
        (0.0, 0.0), np.asarray(cfg.body.angles), cfg.body.range_max, np.array([(ahead, -5, ahead, 5)])
    )
    obs = {"pose": np.zeros(3), "lidar": ranges.astype(np.float32), "goal": np.array([5.0, 0.0])}
    for twist, vetoes in ((0.0, 0), (1.0, 1)):
        g = FootprintGuard(Wants(0.0, 0.1, cfg), cfg)
        g.reset(obs, Given())
        out = g.act(obs | {"twist": np.array([twist, 0.0])})
        assert g.vetoes == vetoes, twist
        assert np.array_equal(out, g.inner.action) is (vetoes == 0)


def _points(cfg: AgentConfig, obs: dict) -> np.ndarray:
    from sim.agents.scan import Scan

    return Scan.of(obs, cfg).sensed


def test_a_270_degree_lidar_leaves_a_blind_sector_that_the_guard_remembers():
    angles = np.linspace(-0.75 * math.pi, 0.75 * math.pi, 270)
    blind = _blind_bins(angles)
    assert blind.sum() == pytest.approx(720 * 90 / 360, abs=6)  # the quarter turn behind
    assert blind[0] and blind[-1] and not blind[360]  # behind (-pi) is blind, ahead (0) is not
    assert not _blind_bins(np.arange(72) * 2 * math.pi / 72).any()


def test_a_wall_seen_before_the_robot_turned_its_back_on_it_still_blocks_a_turn():
    """The Jackal's lidar sees a wall on its left, then (the pose turned so the wall is behind) does not:
    the remembered wall still stops a turn that would swing the rear into it."""
    cfg = AgentConfig(body=body(fov=1.5 * math.pi, rays=270))
    gap = FootprintChecker(JACKAL.footprint).half_width + 0.06
    guard = FootprintGuard(Wants(0.0, 1.0, cfg), cfg)
    seen = wall_obs(cfg.body, gap)
    guard.reset(seen, Given())
    guard.act(seen)  # the wall is on the left, seen
    nothing = np.full_like(seen["lidar"], cfg.body.range_max)
    behind = dict(seen, lidar=nothing, pose=np.array([0.0, 0.0, -math.pi / 2]))
    guard.vetoes = 0
    guard.act(behind)  # the robot faces -y: the wall lies behind it, where the lidar does not look
    assert guard.vetoes == 1


def test_a_disc_robot_is_not_guarded_and_a_polygon_one_is_for_every_agent_but_planned():
    for name, spec in REGISTRY.items():
        assert not isinstance(make_agent(name, AgentConfig()), FootprintGuard)
        on_polygon = make_agent(name, AgentConfig(body=body()))
        assert isinstance(on_polygon, FootprintGuard) is (not spec.own_footprint), name
    assert [n for n, s in REGISTRY.items() if s.own_footprint] == ["planned"]


def test_the_following_distance_is_measured_beyond_the_footprints_reach():
    cfg = AgentConfig(body=body())
    moved = body_relative(cfg, {})["follow_distance"]
    assert moved == pytest.approx(cfg.follow.follow_distance - 0.18 + JACKAL.reach)
    assert body_relative(cfg, {"follow_distance": 0.9}) == {}  # a sweep's own value stays
    assert body_relative(AgentConfig(), {}) == {}  # the disc's is its own


def drives_without_contact(robot: str, family: str, seed: int, agents, max_steps: int) -> None:
    """Each of ``agents`` on the first scene of a family drawn from ``seed`` that the robot fits (as
    ``qfree compare --robot`` draws them), in the kinematic world: no contact, reached or not; the planned
    agent and the hybrid reach the goal."""
    from sim.experiments.rows import fits

    scene = next(s for s in (generate_scene(family, seed, i) for i in range(10)) if fits(s, robot))
    fields = with_robot(scene, robot, "test")
    for name in agents:
        config = EpisodeConfig(**fields, agent=name, backend="kinematic", max_steps=max_steps)
        result = run_episode(config)
        assert result.proofs["contacts"] == 0, (robot, name, result.outcome)
        assert result.proofs["min_clearance_m"] >= 0, (robot, name)
        if name in ("planned", "hybrid"):
            assert result.outcome.value == "success", (robot, name, result.outcome)


def test_the_reactive_agents_drive_a_jackal_without_contact():
    drives_without_contact("jackal", "convex-sparse", 9001, ["planned", "hybrid", "bug2", "vfh"], 600)


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["jackal", "husky"])
@pytest.mark.parametrize("family", ["convex-sparse", "u-trap"])
def test_every_agent_drives_a_profile_without_contact(robot, family):
    drives_without_contact(robot, family, 9100, list(REGISTRY), 1500)


def test_the_hybrid_plans_a_polygon_through_a_corridor_its_circumscribed_disc_cannot_enter():
    """A 0.5 m corridor between two rooms: the rectangle (0.3 m wide) fits, its circumscribed disc (1.05 m
    across with the margin) does not; the hybrid's disc plan finds no way, its lattice plan does, and it
    drives it without contact."""
    from planner.scene import parse_scene
    from tests.scenegen import RECT, two_rooms

    data = two_rooms(0.5) | {"robot": {"footprint": [list(v) for v in RECT]}}
    scene = parse_scene(data)
    result = run_episode(EpisodeConfig(world=scene, agent="hybrid", backend="kinematic", max_steps=1500))
    assert result.outcome.value == "success", result.outcome
    assert result.proofs["contacts"] == 0 and result.proofs["min_clearance_m"] >= 0
    assert result.agent_stats["lattice_plans"] >= 1


def test_a_narrower_lidars_two_edges_are_not_joined_across_its_blind_sector():
    """A 270-degree lidar seeing a ring of walls 0.5 m round: the points the guard and the footprint plan's
    check read are its returns joined ray to ray, but not from its last ray to its first (the field's two
    edges, 90 degrees apart behind it): none lies in the sector it does not see."""
    from sim.agents.scan import Scan

    cfg = AgentConfig(body=body(fov=1.5 * math.pi, rays=270))
    obs = {"pose": np.zeros(3), "lidar": np.full(270, 0.5, np.float32), "goal": np.array([5.0, 0.0])}
    scan = Scan.of(obs | {"twist": np.zeros(2)}, cfg)
    assert not scan.all_round
    bearings = np.degrees(np.arctan2(scan.sensed[:, 1], scan.sensed[:, 0]))
    assert np.all(np.abs(bearings) <= 135.0 + 1e-6)
    round_cfg = AgentConfig(body=body(rays=72))
    full = Scan.of(obs | {"lidar": np.full(72, 0.5, np.float32), "twist": np.zeros(2)}, round_cfg)
    assert full.all_round and np.any(np.abs(np.degrees(np.arctan2(*full.sensed[:, ::-1].T))) > 177.0)


def test_the_guard_keeps_more_room_where_its_rays_are_sparse():
    """A corner between two rays can reach past the line that joins their returns by up to half their
    spacing there: the guard adds that to its margin, 1.5 cm for 72 rays at the Jackal's reach, 1 mm for
    720 over 270 degrees; a turn that would come 4 cm from a wall is refused with the sparse lidar and
    taken with the dense one."""
    from sim.agents.guard import ray_gap

    assert ray_gap(np.arange(72) * 2 * math.pi / 72) == pytest.approx(math.tan(math.radians(2.5)))
    assert ray_gap(np.linspace(-0.75 * math.pi, 0.75 * math.pi, 720)) == pytest.approx(
        math.tan(0.75 * math.pi / 719)
    )
    half = FootprintChecker(JACKAL.footprint).half_width
    taken = []
    for rays, fov in ((72, 2 * math.pi), (720, 1.5 * math.pi)):
        cfg = AgentConfig(body=body(rays=rays, fov=fov))
        obs = wall_obs(cfg.body, half + 0.07)  # the wall 7 cm off the left side, the robot turning to it
        guard = FootprintGuard(Wants(0.3, 0.3, cfg), cfg)
        guard.reset(obs, Given())
        gap = guard.checker.motion_clearance(_points(cfg, obs), 0.3, 0.3, cfg.guard.horizon)
        guard.act(obs)
        taken.append((guard.vetoes, gap, guard.pad))
    (sparse_vetoes, sparse_gap, sparse_pad), (dense_vetoes, dense_gap, dense_pad) = taken
    assert sparse_pad == pytest.approx(0.0145, abs=0.0005) and dense_pad < 0.0015
    assert 0.03 + dense_pad <= min(sparse_gap, dense_gap) and max(sparse_gap, dense_gap) < 0.03 + sparse_pad
    assert (sparse_vetoes, dense_vetoes) == (1, 0)


def test_a_footprint_robot_on_its_circumscribed_discs_path_is_tracked_by_the_pursuit():
    """Where the circumscribed disc finds the way (it holds the footprint at any heading), the planned agent
    tracks that path with the regulated pursuit, not as the many short rotations and drives its arcs would
    be: the Husky on a mazes scene (the held-out draw 4242) reaches its goal in under 30 s (its 30 m lidar's
    neighbouring rays meet walls metres apart: the line joining two mapped walls' returns is no obstacle the
    map lacks, and it stopped the pursuit as ``blocked``)."""
    scene = generate_scene("mazes", 4242, 1)
    fields = with_robot(scene, "husky", "test")
    result = run_episode(EpisodeConfig(**fields, agent="planned", backend="kinematic", max_steps=1500))
    assert result.agent_stats["plan_how"] == "circumscribed_disc"
    assert result.outcome.value == "success" and result.sim_time < 30.0, result.sim_time
    assert result.proofs["contacts"] == 0
