"""The agents against the theory on scenes they were not tuned on, mostly in the fast kinematic world.

Bug0 fails a U-trap that Bug1, Bug2 and TangentBug solve; Bug1, Bug2 (and TangentBug) declare an enclosed
goal unreachable; no agent declares unreachable a goal the planner reaches; the boundary follower passes a
doorway wider than the robot plus its margins and treats a narrower gap as a wall.
"""

import pytest

from planner.generate import generate_scene
from planner.scene import load_scene
from sim.agents import AGENTS
from tests.helpers import one_row
from tests.scenegen import closed_room, make, rotated_u_trap


def outcomes(scene, backend="kinematic", agents=AGENTS):
    return {a: one_row(a, scene, "test", 0, backend) for a in agents}


def assert_u_trap_theory(rows):
    assert rows["bug0"]["outcome"] == "loop"  # the lecture's trap: Bug0 comes back to its hit point
    for a in ("bug1", "bug2", "tangentbug"):
        assert rows[a]["outcome"] == "success", a
    assert rows["planned"]["outcome"] == "success" and rows["planned"]["spl"] >= 0.9
    assert all(r["contacts"] == 0 for r in rows.values())
    assert rows["bug1"]["bug1_bound_held"] is True and rows["bug2"]["bug2_bound_held"] is True


def test_bundled_u_trap():  # in PyBullet: test_theory_in_pybullet_on_an_unseen_u_trap_and_room
    assert_u_trap_theory(outcomes(load_scene("u_trap")))


def test_bundled_enclosed_goal():
    rows = outcomes(load_scene("enclosed_goal"), agents=("planned", "bug1", "bug2"))
    assert rows["planned"]["outcome"] == "no_path"
    assert rows["bug1"]["outcome"] == rows["bug2"]["outcome"] == "declared_unreachable"


U_TRAPS = [  # width, depth, wall, angle, start in front, goal behind, lateral offset
    (2.0, 2.4, 0.35, -0.8, 1.5, 1.5, 0.0),  # the U that pinned the first TangentBug against a wall
    (1.3, 1.2, 0.12, 2.5, 0.9, 0.9, 0.2),
    (2.8, 3.0, 0.5, 4.0, 2.5, 2.8, -0.4),
    (1.6, 2.0, 0.2, 1.2, -1.0, 1.2, 0.1),  # the start inside the U
]


@pytest.mark.parametrize("params", U_TRAPS)
def test_u_traps_built_by_hand(params):
    assert_u_trap_theory(outcomes(rotated_u_trap(*params)))


@pytest.mark.parametrize("index", range(6))
def test_generated_u_traps(index):
    assert_u_trap_theory(outcomes(generate_scene("u-trap", 4242, index)))


@pytest.mark.parametrize(
    "scene",
    [closed_room(5, 1.6, 0.2), closed_room(4, 1.4, 0.25, goal_inside=False)]
    + [generate_scene("enclosed", 4242, i) for i in range(4)],
)
def test_enclosed_goals_are_declared_unreachable(scene):
    rows = outcomes(scene, agents=("planned", "bug1", "bug2", "tangentbug"))
    assert rows["planned"]["outcome"] == "no_path"
    for a in ("bug1", "bug2", "tangentbug"):
        assert rows[a]["outcome"] == "declared_unreachable", a
    assert all(r["contacts"] == 0 for r in rows.values())


@pytest.mark.parametrize("family", ["convex-sparse", "concave-traps", "convex-dense", "mazes"])
def test_no_false_unreachable_no_contacts_and_the_bug_bounds_hold(family):
    for i in range(3):
        rows = outcomes(generate_scene(family, 77, i))
        assert rows["planned"]["outcome"] == "success"
        for a, r in rows.items():
            assert r["outcome"] != "declared_unreachable", (family, i, a)
            assert r["contacts"] == 0, (family, i, a)
        for a in ("bug1", "bug2"):
            if rows[a]["outcome"] == "success":
                assert rows[a][f"{a}_bound_held"] is True, (family, i, a)


def wall_with_gap(gap):
    """A wall across an 8 x 6 arena with one gap of ``gap`` metres; start left, goal right."""
    lo = 3.0 - gap / 2
    return make(
        [[(3.9, 0), (4.1, 0), (4.1, lo), (3.9, lo)], [(3.9, lo + gap), (4.1, lo + gap), (4.1, 6), (3.9, 6)]],
        (1.0, 1.0),
        (7.0, 5.0),
        bounds=(0, 0, 8, 6),
        radius=0.18,
        margin=0.05,
    )


def test_boundary_following_passes_a_doorway_and_not_a_narrower_gap():
    door = outcomes(wall_with_gap(0.6), agents=("planned", "bug1", "bug2"))
    assert all(r["outcome"] == "success" and r["contacts"] == 0 for r in door.values())
    slit = outcomes(wall_with_gap(0.4), agents=("planned", "bug1", "bug2"))
    assert slit["planned"]["outcome"] == "no_path"
    assert slit["bug1"]["outcome"] == slit["bug2"]["outcome"] == "declared_unreachable"


def test_theory_in_pybullet_on_an_unseen_u_trap_and_room():
    assert_u_trap_theory(outcomes(rotated_u_trap(*U_TRAPS[0]), backend="pybullet"))
    rows = outcomes(closed_room(5, 1.6, 0.2), "pybullet", ("planned", "bug1", "bug2"))
    assert rows["planned"]["outcome"] == "no_path"
    assert rows["bug1"]["outcome"] == rows["bug2"]["outcome"] == "declared_unreachable"
    assert all(r["contacts"] == 0 for r in rows.values())
