"""The seeded scene generator: deterministic, valid, families behave as named."""

import json

import pytest
from shapely.geometry import Point

from planner.generate import FAMILIES, benchmark_scene, generate_scene, generate_scene_dict
from planner.plan import Status, plan


@pytest.mark.parametrize("family", FAMILIES)
def test_same_seed_same_bytes_and_valid(family):
    a = json.dumps(generate_scene_dict(family, 11, 2))
    b = json.dumps(generate_scene_dict(family, 11, 2))
    assert a == b
    assert json.dumps(generate_scene_dict(family, 12, 2)) != a
    scene = generate_scene(family, 11, 2)
    assert len(scene.obstacles) >= 1
    # an independent oracle: a path exists exactly when start and goal lie in one component of the free
    # space, read from GEOS's union of the obstacles grown by radius + margin (round, not polygonal)
    status = plan(scene).status
    assert status is (Status.SOLVED if _same_free_component(scene) else Status.NO_PATH)
    if family == "enclosed":
        assert status is Status.NO_PATH
    elif family == "u-trap":
        assert status is Status.SOLVED


def _same_free_component(scene) -> bool:
    import shapely
    from shapely.geometry import box

    r = scene.robot_radius + scene.margin
    xmin, ymin, xmax, ymax = scene.bounds
    arena = box(xmin + r, ymin + r, xmax - r, ymax - r)
    grown = shapely.union_all([o.polygon.buffer(r, quad_segs=64) for o in scene.obstacles])
    free = arena.difference(grown)
    start, goal = Point(scene.start[:2]), Point(scene.goal)
    # 1 um of slack each way: the planner's polygonal disc is circumscribed (slightly larger)
    parts = [p for p in shapely.get_parts(free) if p.distance(start) < 1e-6]
    return any(p.distance(goal) < 1e-6 for p in parts)


def test_most_generated_scenes_are_solvable():
    open_families = [f for f in FAMILIES if f != "enclosed"]
    solved = sum(plan(generate_scene(f, 3, i)).solved for f in open_families for i in range(4))
    assert solved >= 0.75 * len(open_families) * 4


def test_u_traps_are_solvable_and_enclosures_are_not():
    for i in range(8):
        u = generate_scene("u-trap", 5, i)
        assert plan(u).status == Status.SOLVED
        assert len(u.obstacles) == 1 and len(u.obstacles[0].vertices) == 8  # one U, eight corners
        room = generate_scene("enclosed", 5, i)
        assert plan(room).status == Status.NO_PATH
        assert all(not o.polygon.contains(Point(room.goal)) for o in room.obstacles)


def test_benchmark_scene_vertex_count():
    scene = benchmark_scene(400, 1)
    total = sum(len(o.vertices) for o in scene.obstacles)
    assert 390 <= total <= 400
    assert scene.robot_radius == 0 and scene.margin == 0


def test_cylinder_fields_are_barn_like_and_always_have_a_way_through():
    import math

    from planner.generate import FIELD, FIELD_COUNT, FIELD_GRID, FIELD_RADIUS

    for i in range(5):
        scene = generate_scene("cylinder-field", 21, i)
        assert FIELD_COUNT[0] <= len(scene.obstacles) <= FIELD_COUNT[1]
        for o in scene.obstacles:
            assert len(o.vertices) == 8
            poly = o.polygon
            c = poly.centroid
            # on the grid, and the 8-gon contains its circle (within the bounds' clipping at the walls)
            assert math.isclose((c.y - 2.5) / FIELD_GRID % 1, 0.5, abs_tol=1e-3) or c.x < 0.1 or c.x > 4.4
            if 0.1 < c.x < FIELD[0] - 0.1:
                assert poly.buffer(1e-9).contains(c.buffer(FIELD_RADIUS, quad_segs=32))
        assert scene.start[1] == 0.5 and scene.goal[1] == 2.5 + FIELD[1] + 3.5
        assert plan(scene).status is Status.SOLVED  # the kept lane
