"""Work an agent does while it decides, counted: what ``--think model`` charges to simulated time.

The counts are the agent's own operations, by kind (:data:`KINDS`), added where they are done: every scan read
(:meth:`sim.agents.scan.Scan.of`) adds its rays, every free-length test (TangentBug's corridors, the tangent
nodes) its direction-by-point pairs, every plan (the planned agent's, each of the hybrid's) the size of the
map it grew (obstacle vertices), the graph it searched (vertices, candidate vertex pairs, edges) and the
search (nodes expanded, start and goal edges tested). A plan is charged in full even where the run shares a
cached build (:func:`planner.plan.prepare`): the agent would have had to build it.

One counter per process (:data:`WORK`): an episode runs one agent at a time in its process, and the episode
loop reads the counter's change across each decision (:func:`snapshot`, :func:`since`).
"""

from __future__ import annotations

from collections import Counter

KINDS = (
    "rays",
    "free_pairs",
    "map_vertices",
    "graph_vertices",
    "graph_pairs",
    "graph_edges",
    "expanded",
    "query_edges",
    "particles",
    "particle_beams",
)
"""What is counted: lidar rays read, (direction, point) pairs of free-length tests, map obstacle vertices
grown into C-obstacles, visibility-graph vertices, candidate vertex pairs (v (v - 1) / 2), edges kept, nodes
expanded by the search, start and goal edges tested, the localiser's particles moved and its (particle,
beam) likelihoods [-]."""

LOCALISER_KINDS = ("particles", "particle_beams")
"""The localiser's kinds (:mod:`sim.agents.localise`): their rates are fitted apart from the others'."""

WORK: Counter[str] = Counter()
"""This process's counts since it started, by kind."""


def count(kind: str, n: int) -> None:
    """Add ``n`` operations of ``kind`` (one of :data:`KINDS`)."""
    WORK[kind] += int(n)


def count_plan(result, map_vertices: int) -> None:
    """Charge one plan: the map it grew and its :class:`planner.plan.PlanResult`'s graph and search."""
    s = result.stats
    count("map_vertices", map_vertices)
    count("graph_vertices", s.vertices)
    count("graph_pairs", s.vertices * (s.vertices - 1) // 2)
    count("graph_edges", s.edges)
    count("expanded", s.expanded)
    count("query_edges", s.query_edges)


def map_vertices(scene) -> int:
    """Obstacle vertices of a map (what its C-space build grows) [-]."""
    return sum(len(o.vertices) for o in scene.obstacles)


def snapshot() -> dict[str, int]:
    return {k: WORK[k] for k in KINDS}


def since(before: dict[str, int]) -> dict[str, int]:
    """The counts added since ``before`` (a :func:`snapshot`)."""
    return {k: WORK[k] - before[k] for k in KINDS}
