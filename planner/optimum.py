"""L*: the one shortest path a run, a row and the env's ``optimal_path_length`` are measured against.

For a disc robot, the shortest path among the scene's still obstacles grown by its radius plus margin:
exactly (``cspace="exact"``, circular arcs and their tangents, :class:`planner.plan.ExactPlanner`) or on the
circumscribed 32-gons (``polygonal``). For a polygon robot (``robot.footprint``), the length driven by its
(x, y, theta) lattice plan (:func:`planner.rotation.plan_footprint`; at the lattice's resolution, not a proven
optimum), its drive ends as waypoints. An invalid start or goal, and no path, are explained
(:func:`planner.plan.explained`, :func:`planner.footprint.reason`).

Deterministic, so the last :data:`CACHE` results are kept by (scene digest, C-space): the report, the env's
L* and the planned agent's first plan of one episode are one search.

Examples:
    >>> from planner.scene import load_scene
    >>> round(optimum(load_scene("u_trap").as_world()).length, 3)
    9.003
"""

from __future__ import annotations

from planner.footprint import reason
from planner.lru import Recent
from planner.plan import DISC_CSPACE, PlanResult, PlanStats, explained, prepare
from planner.rotation import RotationPlan, plan_footprint
from planner.scene import Scene, scene_digest

CACHE = 256
"""L* results kept, least recently used first out [-]."""
_results: Recent[PlanResult] = Recent(CACHE)


def optimum(scene: Scene, cspace: str = DISC_CSPACE) -> PlanResult:
    """The scene's L* from its start to its goal among its obstacles (pass it the world)."""
    shape = (scene.robot_radius, scene.footprint)  # as planned: a scene naming a profile digests as its name
    key = (scene_digest(scene), shape, cspace if scene.footprint is None else "footprint")
    return _results.get(key, lambda: _optimum(scene, cspace))


def _optimum(scene: Scene, cspace: str) -> PlanResult:
    if scene.footprint is not None:
        return footprint_result(scene, plan_footprint(scene, scene.footprint, scene.goal_heading))
    return explained(prepare(scene, cspace).query(scene.start[:2], scene.goal), scene)


def footprint_result(scene: Scene, plan: RotationPlan) -> PlanResult:
    """A footprint robot's plan in (x, y, theta) as the :class:`PlanResult` reports and figures read: its
    drive ends as waypoints from the start, ``cspace`` "footprint", the invalid start or goal explained."""
    drives = [(m.x, m.y) for m in plan.motions if m.kind == "drive"]
    start = (float(scene.start[0]), float(scene.start[1]))
    waypoints: tuple[tuple[float, float], ...] = (start, *drives) if drives else ()
    t = plan.timing
    stats = PlanStats(0, 0, 0, plan.expanded, t.get("slices_s", 0.0), 0.0, t.get("search_s", 0.0))
    detail = reason(scene, plan.status, scene.footprint, scene.goal_heading)
    return PlanResult(
        plan.status, waypoints, plan.length, "slices", "astar", stats, cspace="footprint", detail=detail
    )
