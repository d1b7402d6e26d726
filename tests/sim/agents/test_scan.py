"""The scan primitives on lidar scans cast exactly (sim.world.lidar.cast_rays) against hand-placed walls."""

import math

import numpy as np
import pytest

from sim.agents import AgentConfig, Body
from sim.agents._boundary_kernel import components, fits
from sim.agents.follower import BoundaryFollower, BoundaryWalk
from sim.agents.scan import Scan, free_length, in_corridor, least_in_component
from sim.control.pursuit import PursuitConfig
from sim.world.lidar import cast_rays

CFG = AgentConfig()


def scan_of(walls, pose=(0.0, 0.0, 0.0), goal=(5.0, 0.0)):
    """The scan a robot at ``pose`` takes of ``walls`` (segments ((x0, y0), (x1, y1)))."""
    edges = np.array([[*a, *b] for a, b in walls], float)
    x, y, th = pose
    r = cast_rays((x, y), th + np.asarray(CFG.body.angles), CFG.body.range_max, edges)
    d = math.dist((x, y), goal)
    b = math.atan2(goal[1] - y, goal[0] - x) - th
    obs = {"lidar": r, "pose": np.array(pose), "goal": np.array([d, math.remainder(b, 2 * math.pi)])}
    return Scan.of(obs | {"twist": np.zeros(2)}, CFG)


WALL_AHEAD = [((1.0, -3.0), (1.0, 3.0))]


def test_corridor_tests_see_a_wall_ahead_and_not_beside():
    s = scan_of(WALL_AHEAD)
    assert s.corridor_free(0.0, 0.95) and not s.corridor_free(0.0, 1.05)
    assert s.corridor_free(math.pi / 2, 3.0) and s.corridor_free(math.pi, 3.0)
    assert not s.goal_in_reach()
    hit = s.blocking_point()
    assert hit[0] == pytest.approx(1.0, abs=1e-9) and abs(hit[1]) < CFG.side_clearance
    # "blocked ahead" looks only as far as the boundary is followed from
    assert not s.blocked_ahead() and scan_of([((0.45, -3.0), (0.45, 3.0))]).blocked_ahead()


def test_the_scan_polygon_joins_neighbouring_returns_densely():
    s = scan_of(WALL_AHEAD)
    pts = s.points
    on_wall = np.abs(pts[:, 0] - 1.0) < 1e-9
    assert on_wall.sum() > 60
    ys = np.sort(pts[on_wall, 1])
    assert np.max(np.diff(ys)) <= CFG.scan.spacing + 1e-9  # no gap a corridor test could slip through


def test_free_length_is_where_the_body_first_touches():
    s = scan_of(WALL_AHEAD)
    half = CFG.side_clearance
    got = s.free_length(np.array([0.0, 0.3, math.pi / 2]), half)
    assert got[0] == pytest.approx(1.0 - half, abs=2e-3)  # the wall point dead ahead
    # a disc of radius ``half`` moving along 0.3 rad meets the wall when t cos 0.3 + half = 1
    assert got[1] == pytest.approx((1.0 - half) / math.cos(0.3), abs=0.01)
    assert got[2] == pytest.approx(CFG.body.range_max - half)  # nothing that way
    assert free_length(np.zeros((0, 2)), np.array([1.0]), half, 4.0)[0] == pytest.approx(4.0 - half)


def test_in_corridor_is_half_open_along_and_strict_across():
    pts = np.array([[0.5, 0.0], [0.5, 0.26], [0.5, 0.25], [-0.1, 0.0], [1.1, 0.0]])
    assert in_corridor(pts, 0.0, 1.0, 0.26).tolist() == [True, False, True, False, False]


@pytest.mark.parametrize("gap, same", [(0.30, True), (0.70, False)])  # seen from 1 m, 5 degree rays
def test_a_gap_narrower_than_the_robot_passes_is_one_boundary(gap, same):
    half = gap / 2
    s = scan_of([((1.0, -1.2), (1.0, -half)), ((1.0, half), (1.0, 1.2))])  # returns 5 degrees apart
    labels = s.boundaries
    below = labels[(s.hit) & (s.xy[:, 1] < -0.3)]
    above = labels[(s.hit) & (s.xy[:, 1] > 0.3)]
    assert len(set(below)) == 1 and len(set(above)) == 1
    assert bool(below[0] == above[0]) == same
    assert np.all(labels[~s.hit] == -1)


def test_the_follower_keeps_to_the_boundary_it_followed():
    """A wall on the right and a post ahead-left: following the wall, the followed mask is the wall's."""
    s = scan_of([((-2.0, -0.42), (3.0, -0.42)), ((1.5, 1.0), (1.5, 1.4))])
    f = BoundaryFollower()
    f.start(np.array([0.0, -0.42]))
    ours = f.followed(s)
    assert ours.any() and np.all(np.abs(s.xy[ours, 1] + 0.42) < 1e-6)
    v, omega = f.step(s, "right")
    assert v > 0 and abs(omega) < 0.5  # at the following distance, parallel to the wall: straight on
    assert len(f.walked) == 1 and f.walked[0][1] == pytest.approx(-0.42, abs=1e-6)
    assert not f.blocks(s, 0.0, 1.0) and not f.blocks(s, math.pi / 2.5, 1.5)


def test_a_walk_closes_only_back_at_its_anchor_heading_the_same_way():
    walk = BoundaryWalk(CFG, np.zeros(2))
    ring = [(math.cos(t), math.sin(t), t + math.pi / 2) for t in np.linspace(0, 2 * math.pi + 0.5, 90)]
    closed = []
    for (x, y, heading), (px, py, _) in zip(ring[1:], ring[:-1], strict=True):
        closed.append(walk.advance(np.array([x, y]), math.dist((x, y), (px, py)), heading))
    assert not any(closed[:75]) and any(closed[-8:])  # once past the anchor (0.3 m in) a second time
    back = BoundaryWalk(CFG, np.zeros(2))  # the same points walked out and back: never a loop
    line = [np.array([0.05 * k, 0.0]) for k in range(40)]
    done = [back.advance(p, 0.05, 0.0) for p in line] + [back.advance(p, 0.05, math.pi) for p in line[::-1]]
    assert not any(done)


def test_config_overrides_are_checked():
    tuned = AgentConfig().with_overrides(
        {"cruise": 0.2, "directions": 90, "vfh_window": 3, "search_unit": 0.6}
    )
    assert tuned.motion.cruise == 0.2 and tuned.tangent.directions == 90
    assert tuned.vfh.window == 3.0 and isinstance(tuned.vfh.window, float) and tuned.doubling.unit == 0.6
    assert tuned.setting("vfh_window") == 3.0 and AgentConfig().setting("vfh_window") == 2.0
    with pytest.raises(ValueError, match="unknown agent setting 'window'"):
        AgentConfig().with_overrides({"window": 3.0})  # VFH's window is named with its prefix
    with pytest.raises(ValueError, match="unknown agent setting"):
        AgentConfig().with_overrides({"crusie": 0.2})
    with pytest.raises(ValueError, match="expected int"):
        AgentConfig().with_overrides({"directions": 1.5})
    with pytest.raises(ValueError, match="finite"):
        AgentConfig().with_overrides({"cruise": float("nan")})
    assert AgentConfig(body=Body(radius=0.3)).side_clearance == pytest.approx(0.38)
    with pytest.raises(ValueError, match="expected PursuitConfig"):
        AgentConfig().with_overrides({"pursuit": 0.5})
    assert (
        AgentConfig()
        .with_overrides({"pursuit": PursuitConfig(lookahead_time=0.7)})
        .planned.pursuit.lookahead_time
        == 0.7
    )


def test_each_return_is_labelled_with_the_least_return_of_its_component():
    """least_in_component against networkx's components, on random relations and on chains (the longest
    a label must travel), including one node alone and everything joined."""
    import networkx as nx

    rng = np.random.default_rng(3)
    cases = [np.eye(1, dtype=bool), np.ones((6, 6), bool)]
    for n in (2, 7, 40, 72):
        chain = np.eye(n, dtype=bool) | np.eye(n, k=1, dtype=bool) | np.eye(n, k=-1, dtype=bool)
        order = rng.permutation(n)
        cases += [chain, chain[np.ix_(order, order)]]
        for p in (0.02, 0.08, 0.3):
            a = rng.random((n, n)) < p
            cases.append(a | a.T | np.eye(n, dtype=bool))
    for near in cases:
        g = nx.from_numpy_array(near.astype(int))
        want = np.empty(len(near), int)
        for comp in nx.connected_components(g):
            want[list(comp)] = min(comp)
        assert least_in_component(near).tolist() == want.tolist()


def test_a_long_scans_labels_are_the_dense_tests_labels():
    """The compiled cell hash labels scan-like chains of returns (with jumps, coincident returns, and
    distances that sit on the threshold) exactly as the dense distance matrix does."""
    rng = np.random.default_rng(8)
    for _ in range(80):
        n = int(rng.integers(1, 700))
        jumps = (rng.uniform(0, 1, (n, 1)) < 0.05) * rng.normal(0, 2, (n, 2))
        xy = np.cumsum(rng.normal(0, 0.05, (n, 2)) + jumps, axis=0)
        if rng.random() < 0.3:
            xy = np.round(xy, 1)  # coincident returns, and pairs exactly a cell apart
        within = float(rng.choice([rng.uniform(0.01, 0.3), np.hypot(*(xy[-1] - xy[0])) + 0.0, 0.1]))
        near = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1)) < within
        assert components(xy, within).tolist() == least_in_component(near).tolist()


def test_the_cell_hash_takes_only_spreads_its_keys_can_number():
    """Cells a metre apart over a few kilometres fit the 64-bit keys; a hair's width over them does not
    (the scan labels those densely)."""
    xy = np.array([[0.0, 0.0], [3000.0, 2000.0]])
    assert fits(xy, 1.0) and fits(np.zeros((0, 2)), 1e-300)
    assert not fits(xy, 1e-12)
