"""An independent reference planner for tests: GEOS predicates + networkx Dijkstra.

It shares no visibility code with qfree: free space is built here with shapely from the scene, every pair of
boundary vertices (plus start and goal) is an edge iff GEOS says the closed free space covers the segment,
and networkx finds the shortest path. O(n^2) GEOS calls: small scenes only. Point robots (radius 0, margin 0)
unless a free-space geometry is passed in.
"""

from __future__ import annotations

import itertools
import math

import networkx as nx
import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon, box


def reference_free(scene) -> shapely.Geometry:
    xmin, ymin, xmax, ymax = scene.bounds
    ox, oy = (xmin + xmax) / 2, (ymin + ymax) / 2
    obstacles = [Polygon([(x - ox, y - oy) for x, y in o.vertices]) for o in scene.obstacles]
    arena = box(xmin - ox, ymin - oy, xmax - ox, ymax - oy)
    return arena.difference(shapely.union_all(obstacles)) if obstacles else arena, (ox, oy)


def reference_length(scene, free=None, origin=None) -> float | None:
    """Shortest start-goal length in the closed free space, or None when there is none."""
    if free is None:
        free, origin = reference_free(scene)
    ox, oy = origin
    s = (scene.start[0] - ox, scene.start[1] - oy)
    g = (scene.goal[0] - ox, scene.goal[1] - oy)
    if not (free.covers(Point(s)) and free.covers(Point(g))):
        return None
    pts = {s, g}
    for poly in shapely.get_parts(free):
        for ring in [poly.exterior, *poly.interiors]:
            pts.update(tuple(c) for c in np.asarray(ring.coords)[:-1])
    pts = sorted(pts)
    shapely.prepare(free)
    pairs = list(itertools.combinations(range(len(pts)), 2))
    lines = shapely.linestrings([[pts[i], pts[j]] for i, j in pairs])
    ok = shapely.covers(free, lines)
    graph = nx.Graph()
    graph.add_nodes_from(range(len(pts)))
    for (i, j), good in zip(pairs, ok, strict=True):
        if good:
            graph.add_edge(i, j, weight=math.dist(pts[i], pts[j]))
    try:
        return nx.dijkstra_path_length(graph, pts.index(s), pts.index(g))
    except nx.NetworkXNoPath:
        return None


def path_stays_free(result, free, origin, tol: float) -> bool:
    """Every segment of the path lies in the closed free space grown by ``tol`` (rounding only)."""
    ox, oy = origin
    wp = [(x - ox, y - oy) for x, y in result.waypoints]
    grown = free.buffer(tol)
    return all(
        grown.covers(LineString([a, b])) if a != b else grown.covers(Point(a))
        for a, b in zip(wp[:-1], wp[1:], strict=False)
    )


def ompl_se2_setup(scene, vertices, goal_heading: float):
    """OMPL's SE(2) problem for a footprint robot, the independent anchor of the footprint planner (the test
    extra's OMPL): the scene's bounds, a state valid when the footprint keeps the scene's margin from every
    obstacle (exactly, by shapely), the scene's start and its goal at ``goal_heading``, motions checked every
    0.2 % of the space's extent, and RRT-Connect. Returns (OMPL's SimpleSetup, the validity test on (x, y,
    theta)); the caller solves it."""
    from ompl import base as ob
    from ompl import geometric as og

    from planner.cspace import footprint_at
    from planner.footprint import gap

    space = ob.SE2StateSpace()
    limits = ob.RealVectorBounds(2)
    xmin, ymin, xmax, ymax = scene.bounds
    limits.setLow(0, xmin)
    limits.setHigh(0, xmax)
    limits.setLow(1, ymin)
    limits.setHigh(1, ymax)
    space.setBounds(limits)
    setup = og.SimpleSetup(space)

    def valid(x: float, y: float, theta: float) -> bool:
        return gap(scene, footprint_at(vertices, x, y, theta)) >= scene.margin

    setup.setStateValidityChecker(lambda s: valid(s.getX(), s.getY(), s.getYaw()))
    ends = []
    for x, y, theta in (scene.start, (*scene.goal[:2], goal_heading)):
        s = space.allocState()
        s.setX(x)
        s.setY(y)
        s.setYaw(theta)
        ends.append(s)
    setup.setStartAndGoalStates(*ends)
    setup.getSpaceInformation().setStateValidityCheckingResolution(0.002)
    setup.setPlanner(og.RRTConnect(setup.getSpaceInformation()))
    return setup, valid
