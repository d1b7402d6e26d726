"""Visibility graphs of a closed polygonal free space: naive, rotational sweep, reduced (bitangent).

Modules: :mod:`.boundary` (the free space's boundary as arrays), :mod:`.predicates` (the shared exact
tests), :mod:`.grid` (the edge grid and its march), :mod:`.naive`, :mod:`.sweep`, :mod:`.reduced` (one
construction each, naming its paper and complexity) and :mod:`.graph` (the prepared graph and the registry
:data:`CONSTRUCTIONS`).

Nodes are vertices of the free-space boundary. Two nodes see each other when the closed segment between
them lies in the closed free space: it may run along or touch the boundary, never cross the interior of a
C-obstacle (Lozano-Perez & Wesley 1979). All three constructions decide with the same predicates:

- *proper crossing* of the segment with a boundary edge (both strictly on opposite sides);
- at a boundary vertex on the segment, whether the segment enters the obstacle's wedge there;
- at a segment end lying inside a boundary edge, whether it leaves to the obstacle side.

Constructions (n boundary vertices, E = n boundary edges):

- ``naive``: every vertex pair against every edge, O(n^3) (the lecture's Method 1), vectorised.
- ``sweep``: Lee's rotational sweep (Lee 1978; de Berg et al. ch. 15), per vertex an angular sort and a
  sorted list of the edges the sweep ray crosses, O(n^2 log n) (Method 2).
- ``reduced``: only edges that can lie on a shortest path (Latombe 1991, ch. 4): between convex corners of
  C-obstacles, tangent at both ends (the line does not poke into the obstacle), found visible by a
  vectorised grid march that stops each segment at its first blocking edge.

Start and goal are joined per query (:meth:`VisibilityGraph.query_candidates`, tested lazily by the search);
the prepared graph is never copied or changed.
"""

from planner.visibility.boundary import F32_SLACK, Boundary
from planner.visibility.graph import (
    CONSTRUCTIONS,
    METHODS,
    Construction,
    Method,
    VisibilityGraph,
    visibility_graph,
)
from planner.visibility.grid import EdgeGrid
from planner.visibility.predicates import segments_blocked

__all__ = [
    "CONSTRUCTIONS",
    "F32_SLACK",
    "METHODS",
    "Boundary",
    "Construction",
    "EdgeGrid",
    "Method",
    "VisibilityGraph",
    "segments_blocked",
    "visibility_graph",
]
