"""L* (planner/optimum.py): the one shortest path runs, rows and the env measure against: the planner's own
answer on the world, for a disc (exact or polygonal) and for a footprint, remembered by the scene's digest."""

import pytest

import planner.optimum as optimum_module
from planner.lru import Recent
from planner.optimum import optimum
from planner.plan import plan
from planner.rotation import plan_footprint
from planner.scene import load_scene, scene_digest


@pytest.mark.parametrize("cspace", ["exact", "polygonal"])
def test_l_star_is_the_planner_s_shortest_path_on_the_world(cspace):
    for name in ("u_trap", "maze", "enclosed_goal"):
        world = load_scene(name).as_world()
        want = plan(world, cspace=cspace)
        got = optimum(world, cspace)
        assert (got.status, got.cspace) == (want.status, want.cspace)
        assert got.length == want.length and got.waypoints == want.waypoints


def test_a_footprint_s_l_star_is_its_lattice_plan_s_length():
    world = load_scene("long_robot_corridor").as_world()
    got = optimum(world)
    assert got.cspace == "footprint" and got.solved
    assert got.length == plan_footprint(world, world.footprint, world.goal_heading).length


def test_l_star_is_remembered_by_the_scene_s_digest_and_the_cache_is_bounded(monkeypatch):
    monkeypatch.setattr(optimum_module, "_results", Recent(3))
    scene = load_scene("u_trap")
    first = optimum(scene)
    assert optimum(load_scene("u_trap")) is first  # another load of the same scene: the same result
    for k in range(1, 6):
        optimum(scene.transformed(offset=(k * 1e-3, 0.0)))
    assert len(optimum_module._results) == 3
    assert (scene_digest(scene), "exact") not in optimum_module._results  # the oldest went first
