"""qfree planner: scenes, configuration space, visibility graphs and shortest paths.

Pure geometry and search (numpy, shapely): this package never imports pybullet, gymnasium or ``sim``.
"""

from planner.cspace import CSpace, CSpaceConfig, Footprint, configuration_space, minkowski_sum_convex
from planner.errors import QfreeError, SceneError
from planner.plan import Planner, PlanResult, Status, plan
from planner.scene import Obstacle, Scene, load_scene, parse_scene
from planner.visibility import METHODS, VisibilityGraph, visibility_graph

__all__ = [
    "METHODS",
    "CSpace",
    "CSpaceConfig",
    "Footprint",
    "Obstacle",
    "PlanResult",
    "Planner",
    "QfreeError",
    "Scene",
    "SceneError",
    "Status",
    "VisibilityGraph",
    "configuration_space",
    "load_scene",
    "minkowski_sum_convex",
    "parse_scene",
    "plan",
    "visibility_graph",
]
