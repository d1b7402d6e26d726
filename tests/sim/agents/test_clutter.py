"""Cluttered worlds (the cylinder-field family, BARN-like): the planned agent with an exact map never stops
falsely. Its forward check and its path agree on what is free: a sensed point that its map explains is the
map check's (which the path's margin keeps clear), only what the map lacks is kept clear of."""

from __future__ import annotations

from planner.generate import generate_scene
from sim.constants import Outcome
from sim.episode.config import EpisodeConfig
from sim.episode.loop import run_episode


def test_the_planned_agent_threads_a_cylinder_field_it_once_declared_blocked():
    """cylinder-field seed 7 scene 3, episode seed 10 (a sweep's fourth episode): the forward check kept
    0.21 m from the lidar's points on mapped cylinders while the path keeps 0.23 m from them less the
    tracking error; at 0.209 m it stopped, and declared `blocked` 2.6 m into a 15.4 m path."""
    scene = generate_scene("cylinder-field", 7, 3)
    result = run_episode(EpisodeConfig(scene, video=False, seed=10))
    assert result.outcome is Outcome.SUCCESS and result.proofs["contacts"] == 0


def test_every_agent_setting_is_one_field_of_one_group():
    """A sweep names a setting without its group, so a name in two groups would set one of them silently:
    the planned agent's tolerance for what its map explains, were it a second ``explained``, would shadow the
    hybrid's 0.15 m. Every setting's name (a group's prefix and its field's) is one field of one group, and
    the groups hold every field the composed configuration has (ruff's PIE794 checks a class body)."""
    from dataclasses import fields

    from sim.agents.config import AgentConfig

    named = AgentConfig.settings()  # raises on a name in two groups
    groups = [f.default for f in fields(AgentConfig)]
    assert len(named) == sum(len(fields(g)) for g in groups) == 63
    assert {g for g, _ in named.values()} == {f.name for f in fields(AgentConfig)}
    cfg = AgentConfig()
    assert cfg.setting("explained") == 0.15 and cfg.setting("map_explains") == 0.03
    assert cfg.setting("stall_s") == 4.0 and cfg.setting("vfh_stall_s") == 5.0  # TangentBug's and VFH's


def test_the_map_checks_are_exact_distances_to_the_mapped_obstacles():
    """The planned agent's two map checks, through an R-tree of the map's parts: a sensed point is explained
    when it lies within ``map_explains`` of a mapped obstacle or wall, and the bare disc is free when it keeps
    its radius from every obstacle inside the bounds; on a cylinder field, both against GEOS distances to the
    whole map, at random points and at points just inside and outside the tolerances."""
    import numpy as np
    import shapely
    from shapely.geometry import box

    from sim.agents.planned import disc_free_test, explained, mapped_outline

    scene = generate_scene("cylinder-field", 3, 0)
    tree = mapped_outline(scene)
    union = shapely.union_all([o.polygon for o in scene.obstacles])
    walls = box(*scene.bounds).exterior
    rng = np.random.default_rng(2)
    xmin, ymin, xmax, ymax = scene.bounds
    pts = rng.uniform((xmin - 0.2, ymin - 0.2), (xmax + 0.2, ymax + 0.2), (3000, 2))
    # points at chosen distances from a cylinder: the tolerances' edges
    o = scene.obstacles[0].polygon
    centre = np.array(o.centroid.coords[0])
    reach = float(o.exterior.distance(shapely.Point(centre)))  # the 8-gon's inradius
    for d in (0.0299, 0.0301, scene.robot_radius - 1e-4, scene.robot_radius + 1e-4):
        ang = rng.uniform(0, 2 * np.pi, 40)
        pts = np.vstack([pts, centre + (reach + d) * np.column_stack([np.cos(ang), np.sin(ang)])])
    p = shapely.points(pts)
    d_map = np.minimum(shapely.distance(union, p), shapely.distance(walls, p))
    within = 0.03
    assert np.array_equal(explained(tree, pts, within), d_map <= within)
    free = disc_free_test(tree, scene.bounds, scene.robot_radius)
    r = scene.robot_radius
    inside = (
        (pts[:, 0] >= xmin + r) & (pts[:, 0] <= xmax - r) & (pts[:, 1] >= ymin + r) & (pts[:, 1] <= ymax - r)
    )
    truth = inside & (shapely.distance(union, p) >= r)
    got = np.array([free(x, y) for x, y in pts])
    assert truth.any() and (~truth).any()
    assert np.array_equal(got, truth)
