"""Planning a scene end to end: C-space, visibility graph, query. Outcomes are values (:class:`Status`).

Examples:
    >>> from planner.scene import load_scene
    >>> result = plan(load_scene("lecture_convex"))
    >>> result.status.value, round(result.length, 3) > 0
    ('solved', True)
"""

from __future__ import annotations

import enum
import hashlib
import json
import math
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import shapely
from shapely.geometry import Point

from planner.arcs import TangentGraph
from planner.cspace import DEFAULT_CSPACE, CSpace, CSpaceConfig, Footprint, configuration_space, footprint_at
from planner.lru import Recent
from planner.scene import Scene
from planner.search import GOAL, START, Search, shortest_route
from planner.visibility import Method, VisibilityGraph, visibility_graph


class Status(enum.Enum):
    """Outcome of a planning query (after OMPL's PlannerStatus)."""

    SOLVED = "solved"
    NO_PATH = "no_path"
    INVALID_START = "invalid_start"
    INVALID_GOAL = "invalid_goal"


@dataclass(frozen=True, slots=True)
class PlanStats:
    vertices: int
    """Graph nodes (boundary vertices used by the method) [-]."""
    edges: int
    """Undirected graph edges, without the query's start and goal edges [-]."""
    query_edges: int
    """Start and goal edges tested for visibility (lazily, by the search) [-]."""
    expanded: int
    """Nodes expanded by the search [-]."""
    cspace_s: float
    graph_s: float
    query_s: float


@dataclass(frozen=True, slots=True)
class PlanResult:
    status: Status
    waypoints: tuple[tuple[float, float], ...]
    """Path from start to goal in world coordinates [m]; empty unless solved."""
    length: float
    """Path length [m]; inf unless solved."""
    method: Method | Literal["slices"]
    """The visibility graph that found the path, or ``slices`` for a footprint planned in (x, y, theta)."""
    search: Search
    stats: PlanStats
    arcs: tuple = ()
    """``cspace="exact"``: per piece of the path between its tangent points (``pieces``), the
    :class:`planner.arcs.Arc` it follows or None for a straight segment (world frame)."""
    pieces: tuple[tuple[float, float], ...] = ()
    """``cspace="exact"``: the ends of the path's pieces (``waypoints`` densify its arcs)."""
    cspace: str = "polygonal"
    detail: str | None = None
    """For an invalid start or goal: what it runs into, with the depth or the distance
    (:func:`invalid_reason`), e.g. "goal (4, 4) is inside obstacle 'u_back' (0.12 m deep)"."""

    @property
    def solved(self) -> bool:
        return self.status is Status.SOLVED

    def to_dict(self) -> dict:
        extra = {}
        if self.cspace == "exact":
            extra = {
                "pieces": [
                    {"from": list(a), "to": list(b), "arc": None if arc is None else arc.to_dict()}
                    for a, b, arc in zip(self.pieces[:-1], self.pieces[1:], self.arcs, strict=True)
                ]
            }
        return {
            "status": self.status.value,
            "detail": self.detail,
            "length": self.length if self.solved else None,
            "path": [list(p) for p in self.waypoints],
            "cspace": self.cspace,
            **extra,
            "method": self.method,
            "search": self.search,
            "graph": {"vertices": self.stats.vertices, "edges": self.stats.edges},
            "nodes_expanded": self.stats.expanded,
            "timing": {
                "cspace_s": self.stats.cspace_s,
                "graph_s": self.stats.graph_s,
                "query_s": self.stats.query_s,
            },
        }


@dataclass
class Planner:
    """A scene's C-space and visibility graph, prepared once; :meth:`query` answers many start/goal pairs."""

    cspace: CSpace
    graph: VisibilityGraph
    scale: float
    cspace_s: float = 0.0
    _free_index: object = field(default=None, repr=False)

    @classmethod
    def prepare(
        cls,
        scene: Scene,
        method: Method = "reduced",
        footprint: Footprint | None = None,
        radius: float | None = None,
        margin: float | None = None,
        config: CSpaceConfig = DEFAULT_CSPACE,
    ) -> Planner:
        t0 = time.perf_counter()
        cs = configuration_space(scene, footprint=footprint, config=config, radius=radius, margin=margin)
        t1 = time.perf_counter()
        graph = visibility_graph(cs.free, scene.scale, method)
        BUILDS["polygonal"] += 1
        return cls(cspace=cs, graph=graph, scale=scene.scale, cspace_s=t1 - t0)

    @property
    def eps(self) -> float:
        return self.graph.boundary.eps

    def is_free(self, p_world: tuple[float, float]) -> bool:
        """Whether a world point lies in the closed free space (within the tolerance)."""
        p = self.cspace.to_local(np.asarray(p_world[:2], float))
        if self.cspace.free.is_empty:
            return False
        return bool(self.cspace.free.distance(Point(p)) <= self.eps)

    def segment_free(self, a_world, b_world) -> bool:
        """Whether the closed segment between two world points stays in the closed free space."""
        a = self.cspace.to_local(np.asarray(a_world[:2], float))[None]
        b = self.cspace.to_local(np.asarray(b_world[:2], float))[None]
        return self.is_free(a_world) and self.is_free(b_world) and not bool(self.graph.blocked(a, b)[0])

    def query(self, start, goal, search: Search = "astar") -> PlanResult:
        t0 = time.perf_counter()
        g = self.graph

        def result(status: Status, wps=(), length=math.inf, qe=0, expanded=0) -> PlanResult:
            stats = PlanStats(
                vertices=len(g.nodes),
                edges=len(g.edges),
                query_edges=qe,
                expanded=expanded,
                cspace_s=self.cspace_s,
                graph_s=g.build_s,
                query_s=time.perf_counter() - t0,
            )
            return PlanResult(status, tuple(wps), length, g.method, search, stats)

        if not self.is_free(start):
            return result(Status.INVALID_START)
        if not self.is_free(goal):
            return result(Status.INVALID_GOAL)
        s = self.cspace.to_local(np.asarray(start[:2], float))
        q = self.cspace.to_local(np.asarray(goal[:2], float))
        d_sg = float(np.hypot(*(q - s)))
        direct = d_sg if d_sg <= self.eps or not bool(g.blocked(s[None], q[None])[0]) else None
        ends = {START: s, GOAL: q}
        found = shortest_route(
            g.adjacency,
            g.nodes,
            (s[0], s[1]),
            (q[0], q[1]),
            g.query_candidates(s) if direct is None else np.zeros(0, np.int64),
            g.query_candidates(q) if direct is None else np.zeros(0, np.int64),
            lambda end, nodes: g.visible_from(ends[end], nodes),
            direct,
            search,
        )
        qe = found.tested + 1
        if found.route is None:
            return result(Status.NO_PATH, qe=qe, expanded=found.expanded)
        local = [s if k == -1 else q if k == -2 else g.nodes[k] for k in found.route]
        world = self.cspace.to_world(np.array(local))
        wps: list[tuple[float, float]] = [tuple(world[0])]
        for pt, loc_prev, loc in zip(world[1:], local[:-1], local[1:], strict=True):
            if float(np.hypot(*(np.asarray(loc) - np.asarray(loc_prev)))) > self.eps:
                wps.append(tuple(pt))
        wps[-1] = tuple(world[-1])
        wps = [(float(x), float(y)) for x, y in wps]
        if len(wps) == 1:
            wps.append(wps[0])
        return result(Status.SOLVED, wps, found.length, qe, found.expanded)


def plan(
    scene: Scene,
    method: Method | None = None,
    search: Search | None = None,
    radius: float | None = None,
    margin: float | None = None,
    footprint: Footprint | None = None,
    config: CSpaceConfig = DEFAULT_CSPACE,
    cspace: str | None = None,
) -> PlanResult:
    """The shortest collision-free path of the scene's robot from its start to its goal: :func:`shortest`'s
    result (a disc's exact C-space by default; a visibility graph with ``method``, ``search`` or
    ``cspace="polygonal"``; ``footprint``: a polygon robot at a fixed orientation, on the polygonal C-space).
    ``sim.plan`` is this function on a scene's map: the same answers."""
    return shortest(scene, method, search, cspace, radius, margin, footprint, config)[1]


def shortest(
    scene: Scene,
    method: Method | None = None,
    search: Search | None = None,
    cspace: str | None = None,
    radius: float | None = None,
    margin: float | None = None,
    footprint: Footprint | None = None,
    config: CSpaceConfig = DEFAULT_CSPACE,
    where: str = "plan: ",
    flags: bool = False,
) -> tuple[Planner | ExactPlanner, PlanResult]:
    """The prepared planner and its shortest path from the scene's start to its goal.

    A disc's C-obstacles are exact by default (``cspace="exact"``: arcs, the tangent graph, A*); with
    ``cspace="polygonal"``, a ``method`` (``naive``, ``sweep``, ``reduced``), a ``search`` (``astar``,
    ``dijkstra``) or a ``footprint``, they are polygons (a disc's circumscribed 32-gons) and the path is found
    on that visibility graph. An unknown name, or the tangent graph asked for a method, is a
    :class:`~planner.errors.UsageError` (``where`` prefixes its message; with ``flags`` the options are named
    as the command line spells them, ``--cspace``). For an invalid start or goal the result's ``detail``
    says what it runs into."""
    from planner.errors import UsageError
    from planner.search import SEARCHES
    from planner.visibility import METHODS

    graph_options = method is not None or search is not None or footprint is not None
    chosen = cspace or ("polygonal" if graph_options else DISC_CSPACE)
    dash = "--" if flags else ""
    for name, value, allowed in (
        ("cspace", chosen, CSPACES),
        ("method", method, METHODS),
        ("search", search, SEARCHES),
    ):
        if value is not None and value not in allowed:
            raise UsageError(f"{where}{dash}{name}: must be one of {', '.join(allowed)}, got {value!r}")
    r = scene.robot_radius if radius is None else radius
    m = scene.margin if margin is None else margin
    if chosen == "exact" and graph_options:
        raise UsageError(
            f"{where}{dash}cspace exact: the tangent graph takes no {dash}method or {dash}search"
        )
    if chosen == "exact" and r + m > 0:
        planner: Planner | ExactPlanner = ExactPlanner.prepare(scene, radius=radius, margin=margin)
        result = planner.query(scene.start[:2], scene.goal)
    else:  # a point robot's visibility graph is exact already
        planner = Planner.prepare(
            scene, method or "reduced", footprint=footprint, radius=radius, margin=margin, config=config
        )
        result = planner.query(scene.start[:2], scene.goal, search or "astar")
    return planner, explained(result, scene, radius, margin)


WALLS = ("wall_west", "wall_east", "wall_south", "wall_north")
"""The arena's walls, by the names contacts report them with."""


def invalid_reason(
    scene: Scene,
    status: Status,
    radius: float | None = None,
    margin: float | None = None,
    footprint=None,
    heading: float | None = None,
) -> str | None:
    """Why the scene's start (``invalid_start``) or goal (``invalid_goal``) is not in the robot's free space,
    naming the obstacle or wall it runs into and by how much; None for another status.

    The robot is a disc of ``radius`` + ``margin`` (the scene's by default), or ``footprint`` (robot-frame
    vertices) placed at the start's heading, or at ``heading`` at the goal (without one: its axle's midpoint).

    Examples:
        >>> from planner.scene import load_scene
        >>> s = load_scene("u_trap")
        >>> from dataclasses import replace
        >>> invalid_reason(replace(s, goal=(6.2, 4.0)), Status.INVALID_GOAL)
        "goal (6.2, 4) is inside obstacle 'u_back' (0.2 m deep)"
        >>> invalid_reason(replace(s, goal=(6.5, 4.0)), Status.INVALID_GOAL)
        "goal (6.5, 4) is 0.1 m from obstacle 'u_back': the robot needs 0.23 m (radius 0.18 + margin 0.05)"
    """
    if status not in (Status.INVALID_START, Status.INVALID_GOAL):
        return None
    which = "start" if status is Status.INVALID_START else "goal"
    r = scene.robot_radius if radius is None else radius
    m = scene.margin if margin is None else margin
    x, y = (scene.start if which == "start" else scene.goal)[:2]
    theta = scene.start[2] if which == "start" else heading
    where = f"{which} ({x:g}, {y:g})"
    xmin, ymin, xmax, ymax = scene.bounds
    still = [o for o in scene.obstacles if o.motion is None]
    if footprint is not None and theta is not None:
        body = footprint_at(footprint, x, y, theta)
        where = f"{which} ({x:g}, {y:g}, {theta:g} rad)"
        deep = []
        for o in still:
            cut = o.polygon.intersection(body)
            if cut.area > 0:
                corners = shapely.get_coordinates(cut)
                depth = max(o.polygon.exterior.distance(Point(c)) for c in corners)
                deep.append((depth, o.name))
        if deep:
            depth, name = max(deep)
            return f"{where} puts the footprint {depth:.3g} m deep into obstacle {name!r}"
        bx0, by0, bx1, by1 = body.bounds
        out = [(xmin - bx0, "wall_west"), (bx1 - xmax, "wall_east"), (ymin - by0, "wall_south")]
        out.append((by1 - ymax, "wall_north"))
        depth, wall = max(out)
        if depth > 0:
            return f"{where} puts the footprint {depth:.3g} m into {wall}"
        near = [(o.polygon.distance(body), f"obstacle {o.name!r}") for o in still]
        near += [(-d, w) for d, w in out]
        d, what = min(near)
        return (
            f"{where}: the footprint is {d:.3g} m from {what}, not clear of it by its {m:g} m margin over "
            "the orientation slice it is planned in"
        )
    p = Point(x, y)
    inside = [(o.polygon.exterior.distance(p), o.name) for o in still if o.polygon.covers(p)]
    if inside:
        depth, name = max(inside)
        return f"{where} is inside obstacle {name!r} ({depth:.3g} m deep)"
    reach = r + m if footprint is None else m  # a footprint without a heading: its axle's midpoint
    near = [(o.polygon.distance(p), f"obstacle {o.name!r}") for o in still]
    near += list(zip((x - xmin, xmax - x, y - ymin, ymax - y), WALLS, strict=True))
    d, what = min(near)
    body = "the robot's" if footprint is None else "the footprint's"
    if footprint is None and d < reach:
        return f"{where} is {d:.3g} m from {what}: the robot needs {reach:g} m (radius {r:g} + margin {m:g})"
    return f"{where} is {d:.3g} m from {what}: {body} free space does not hold it"


CSPACES = ("polygonal", "exact")
"""How a disc robot's C-obstacles are drawn: circumscribed polygons (:class:`Planner`) or exactly, with
circular arcs (:class:`ExactPlanner`)."""

DISC_CSPACE = "exact"
"""The default everywhere (``qfree plan``/``run``/``compare``, the env's L*, the planned agent)."""


def explained(
    result: PlanResult,
    scene: Scene,
    radius: float | None = None,
    margin: float | None = None,
    cspace: str | None = None,
):
    """``result`` with its :attr:`PlanResult.detail` filled in for an invalid start or goal, and for no path:
    where the free space between start and goal is narrowest and what the robot needs there
    (:func:`no_path_reason`, on the C-space ``cspace``: the result's own by default)."""
    from dataclasses import replace

    reason = invalid_reason(scene, result.status, radius, margin)
    if result.status is Status.NO_PATH:
        r = scene.robot_radius if radius is None else radius
        m = scene.margin if margin is None else margin
        reason = no_path_reason(scene, r + m, cspace or result.cspace, f"radius {r:g} + margin {m:g}")
    return result if reason is None else replace(result, detail=reason)


BOTTLENECK_TOLERANCE = 1e-3
"""How close the bisection of :func:`bottleneck` brings the widest disc's radius [m]."""


@dataclass(frozen=True, slots=True)
class Bottleneck:
    """The narrowest place of the widest way from a scene's start to its goal."""

    width: float
    """Twice the radius of the widest disc that still gets from start to goal (within
    :data:`BOTTLENECK_TOLERANCE`) [m]; 0 when not even a point does."""
    at: tuple[float, float] | None
    """That disc's centre where its path comes closest to the obstacles [m]; None when no point passes."""
    between: tuple[str, ...]
    """The two obstacles or walls nearest to ``at`` (empty when ``at`` is None)."""


def bottleneck(scene: Scene, need: float, cspace: str = DISC_CSPACE) -> Bottleneck:
    """The widest way from the scene's start to its goal, for a scene where a disc of radius ``need`` has
    no path (and its start and goal are free): the largest radius r* in [0, need] at which a disc still has
    one, found by bisection (a disc that gets through also gets through when smaller, so having a path is
    monotone in the radius), each probe one C-space build of the kind ``cspace`` names (exact arcs or
    circumscribed polygons: the one that found no path), O(log(need / tolerance)) builds in all.

    Examples:
        >>> from planner.scene import load_scene
        >>> b = bottleneck(load_scene("narrow_passage"), 0.23)
        >>> round(b.width, 2), b.between
        (0.4, ('wall_high', 'wall_low'))
    """
    still = [o for o in scene.obstacles if o.motion is None]
    start, goal = scene.start[:2], scene.goal

    def solved(radius: float) -> PlanResult:
        if radius <= 0:
            return Planner.prepare(scene, radius=0.0, margin=0.0).query(start, goal)
        if cspace == "exact":
            return ExactPlanner.prepare(scene, radius=radius, margin=0.0).query(start, goal)
        return Planner.prepare(scene, radius=radius, margin=0.0).query(start, goal)

    best = solved(0.0)
    if not best.solved:
        return Bottleneck(0.0, None, ())
    lo, hi = 0.0, need
    while hi - lo > BOTTLENECK_TOLERANCE:
        mid = 0.5 * (lo + hi)
        probe = solved(mid)
        if probe.solved:
            lo, best = mid, probe
        else:
            hi = mid
    xmin, ymin, xmax, ymax = scene.bounds
    line = shapely.LineString(best.waypoints) if len(best.waypoints) > 1 else Point(best.waypoints[0])
    samples = [line.interpolate(d) for d in np.linspace(0.0, line.length, 200)] if line.length else [line]
    bodies = [(o.polygon, o.name) for o in still]

    def nearest(p: Point) -> list[tuple[float, str]]:
        walls = zip((p.x - xmin, xmax - p.x, p.y - ymin, ymax - p.y), WALLS, strict=True)
        return sorted([(b.distance(p), name) for b, name in bodies] + list(walls))

    at = min(samples, key=lambda p: nearest(p)[0][0])
    names = tuple(sorted(name for _, name in nearest(at)[:2]))
    return Bottleneck(2.0 * lo, (float(at.x), float(at.y)), names)


def no_path_reason(scene: Scene, need: float, cspace: str = DISC_CSPACE, needs: str = "") -> str:
    """Why a disc of radius ``need`` finds no path in ``scene`` (its start and goal free), in one line: the
    :func:`bottleneck` against the width the robot needs (``needs`` says what makes it up).

    Examples:
        >>> from planner.scene import load_scene
        >>> why = no_path_reason(load_scene("narrow_passage"), 0.23, needs="radius 0.18 + margin 0.05")
        >>> print(why.replace(": ", ":\\n"))
        the way narrows to 0.40 m at (3.8, 3) between 'wall_high' and 'wall_low':
        the robot needs 0.46 m (2 x (radius 0.18 + margin 0.05))
    """
    b = bottleneck(scene, need, cspace)
    if b.at is None:
        return "the start and the goal are in separate parts of the free space: not even a point gets through"
    x, y = (f"{v:.2f}".rstrip("0").rstrip(".") for v in b.at)  # centimetres, as the widths
    a, c = (repr(n) for n in b.between)
    return (
        f"the way narrows to {b.width:.2f} m at ({x}, {y}) between {a} and {c}: the robot needs "
        f"{2 * need:.2f} m" + (f" (2 x ({needs}))" if needs else "")
    )


PREPARED = 4
"""Prepared planners kept per process, least recently used first out [-]: the run's reference plan, the
env's L*, the planned agent's plan and the run's figure of one world share one build."""
BUILDS: Counter[str] = Counter()
"""Planners built in this process, by kind (``exact``, ``polygonal``): what the cache saves is counted."""
_prepared: Recent[Planner | ExactPlanner] = Recent(PREPARED)


def structure_key(scene: Scene) -> str:
    """What a prepared planner depends on: the bounds, the robot's shape, the margin and the obstacles (not
    the scene's name, start or goal), as a SHA-256 of their canonical JSON. The shape is the one planned
    (``robot_radius``, ``footprint``), not the robot the scene names: a scene naming a profile is written as
    the profile's name, and its inscribed and circumscribed discs are two planners."""
    data = {k: v for k, v in scene.to_dict().items() if k not in ("name", "start", "goal")}
    data["robot"] = shape_of(scene)
    return hashlib.sha256(json.dumps(data, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def shape_of(scene: Scene) -> dict:
    """The robot's shape as planned: its radius and footprint (JSON-ready)."""
    footprint = None if scene.footprint is None else [list(v) for v in scene.footprint]
    return {"radius": scene.robot_radius, "footprint": footprint}


def prepare(scene: Scene, cspace: str = DISC_CSPACE) -> Planner | ExactPlanner:
    """The scene's planner for its disc robot: :class:`Planner` (``polygonal``) or :class:`ExactPlanner`
    (``exact``; a point robot, radius + margin 0, has no arcs and gets the polygonal one). Built once per
    world, robot and margin in a process (the last :data:`PREPARED` are kept): queries do not change it."""
    if cspace not in CSPACES:
        raise ValueError(f"cspace must be one of {', '.join(CSPACES)}, got {cspace!r}")
    kind = "exact" if cspace == "exact" and scene.robot_radius + scene.margin > 0 else "polygonal"
    _prepared.size = PREPARED
    return _prepared.get(
        (structure_key(scene), kind),
        lambda: ExactPlanner.prepare(scene) if kind == "exact" else Planner.prepare(scene),
    )


@dataclass
class ExactPlanner:
    """The disc robot's exact C-space and tangent graph (:mod:`planner.arcs`), prepared once."""

    graph: TangentGraph
    origin: tuple[float, float]
    scale: float
    radius: float
    cspace_s: float = 0.0
    build_s: float = 0.0

    @classmethod
    def prepare(cls, scene: Scene, radius: float | None = None, margin: float | None = None) -> ExactPlanner:
        from shapely.geometry import Polygon

        from planner.tolerance import Tolerance

        r = scene.robot_radius if radius is None else radius
        m = scene.margin if margin is None else margin
        R = r + m
        if R <= 0:
            raise ValueError("the exact C-space is for a disc of positive radius + margin")
        xmin, ymin, xmax, ymax = scene.bounds
        ox, oy = 0.5 * (xmin + xmax), 0.5 * (ymin + ymax)
        t0 = time.perf_counter()
        obstacles = [
            Polygon([(x - ox, y - oy) for x, y in o.vertices]) for o in scene.obstacles if o.motion is None
        ]
        arena = (xmin - ox + R, ymin - oy + R, xmax - ox - R, ymax - oy - R)
        eps = Tolerance.for_bounds(scene.bounds).eps
        t1 = time.perf_counter()
        if arena[2] < arena[0] or arena[3] < arena[1]:
            graph = TangentGraph.build([], (0.0, 0.0, -1.0, -1.0), R, eps)
        else:
            graph = TangentGraph.build(obstacles, arena, R, eps)
        BUILDS["exact"] += 1
        return cls(graph, (ox, oy), scene.scale, R, t1 - t0, time.perf_counter() - t1)

    def _local(self, p) -> np.ndarray:
        return np.asarray(p[:2], float) - np.asarray(self.origin)

    def is_free(self, p_world) -> bool:
        """Whether a world point keeps the disc off every obstacle and inside the bounds (exactly)."""
        return self.graph.point_free(self._local(p_world))

    def query(self, start, goal, search: Search = "astar", chord: float = 1e-3) -> PlanResult:
        """The shortest path; its ``waypoints`` circumscribe each arc within ``chord`` [m]."""
        t0 = time.perf_counter()
        g = self.graph

        def result(status: Status, path=None) -> PlanResult:
            stats = PlanStats(
                vertices=len(g.node_circle),
                edges=int(len(g._nbr) // 2) if g._nbr is not None else 0,
                query_edges=0,
                expanded=0,
                cspace_s=self.cspace_s,
                graph_s=self.build_s,
                query_s=time.perf_counter() - t0,
            )
            if path is None:
                return PlanResult(status, (), math.inf, "reduced", search, stats, cspace="exact")
            world = path.shifted(*self.origin)
            wps = world.waypoints(chord)
            if len(wps) == 1:
                wps.append(wps[0])
            return PlanResult(
                status, tuple(wps), world.length, "reduced", search, stats, world.arcs, world.points, "exact"
            )

        if not self.is_free(start):
            return result(Status.INVALID_START)
        if not self.is_free(goal):
            return result(Status.INVALID_GOAL)
        path = g.shortest(tuple(self._local(start)), tuple(self._local(goal)))
        if path is None:
            return result(Status.NO_PATH)
        return result(Status.SOLVED, path)
