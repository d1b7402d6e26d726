"""The prepared visibility graph, and its construction by a registered method (:data:`CONSTRUCTIONS`)."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from shapely.geometry import MultiPolygon

from planner.tolerance import REL_TOL
from planner.visibility.boundary import Boundary, _cross
from planner.visibility.grid import EdgeGrid
from planner.visibility.naive import naive_edges
from planner.visibility.predicates import _blocked_all_edges, _node_occurrences
from planner.visibility.reduced import _tangent, reduced_edges
from planner.visibility.sweep import sweep_edges

Method = Literal["naive", "sweep", "reduced"]


@dataclass
class VisibilityGraph:
    """A prepared visibility graph over the free-space boundary (local frame)."""

    method: Method
    boundary: Boundary
    nodes: np.ndarray
    """Graph node coordinates [m] (local frame); a subset of the boundary's nodes for ``reduced``."""
    node_ids: np.ndarray
    """Boundary-node index of each graph node."""
    edges: np.ndarray
    """Undirected edges as pairs of graph-node indices, ``i < j``."""
    weights: np.ndarray
    """Euclidean edge lengths [m]."""
    build_s: float
    grid: EdgeGrid
    adjacency: list[list[tuple[int, float]]] = field(repr=False, default_factory=list)

    def __post_init__(self) -> None:
        adj: list[list[tuple[int, float]]] = [[] for _ in range(len(self.nodes))]
        for (i, j), w in zip(self.edges.tolist(), self.weights.tolist(), strict=True):
            adj[i].append((j, w))
            adj[j].append((i, w))
        self.adjacency = adj

    def edge_set(self) -> set[tuple[tuple[float, float], tuple[float, float]]]:
        """Edges as unordered pairs of coordinates, for comparing constructions."""
        out = set()
        for i, j in self.edges.tolist():
            a, b = tuple(self.nodes[i]), tuple(self.nodes[j])
            out.add((a, b) if a <= b else (b, a))
        return out

    def blocked(self, P: np.ndarray, Q: np.ndarray) -> np.ndarray:
        """Whether each segment P[i] -> Q[i] (local frame) leaves the closed free space."""
        return self.grid.blocked(self.boundary, np.atleast_2d(P), np.atleast_2d(Q))

    def query_candidates(self, p: np.ndarray) -> np.ndarray:
        """Graph nodes an edge from point ``p`` (local frame) may join on a shortest path.

        For ``reduced``, the nodes where the line from ``p`` is tangent to the obstacle; for the full
        graphs every node. Visibility is not tested here (see :meth:`visible_from`).
        """
        cand = np.arange(len(self.nodes))
        if CONSTRUCTIONS[self.method].tangent_queries and len(cand):
            cand = cand[self._tangent_at_nodes(p, cand)]
        return cand

    def visible_from(self, p: np.ndarray, nodes: np.ndarray) -> np.ndarray:
        """Which of the graph ``nodes`` the point ``p`` (local frame) sees."""
        Q = self.nodes[nodes]
        P = np.broadcast_to(p, Q.shape)
        if CONSTRUCTIONS[self.method].tangent_queries:
            vis = ~self.grid.blocked(self.boundary, P, Q)
        else:
            vis = ~_blocked_all_edges(self.boundary, P, Q)
        return vis | (np.hypot(Q[:, 0] - p[0], Q[:, 1] - p[1]) <= self.boundary.eps)

    def _tangent_at_nodes(self, p: np.ndarray, cand: np.ndarray) -> np.ndarray:
        """Whether the line from ``p`` through each candidate node is tangent to the obstacle there."""
        bd = self.boundary
        occ = _node_occurrences(bd, self.node_ids[cand])
        W = bd.A[occ.occ]
        dx = W[:, 0] - p[0]
        dy = W[:, 1] - p[1]
        e1 = bd.C[occ.occ] - W
        e2 = bd.B[occ.occ] - W
        tl = REL_TOL * np.hypot(dx, dy)
        c1 = _cross(dx, dy, e1[:, 0], e1[:, 1]) / np.hypot(e1[:, 0], e1[:, 1])
        c2 = _cross(dx, dy, e2[:, 0], e2[:, 1]) / np.hypot(e2[:, 0], e2[:, 1])
        ok = _tangent(c1, c2, tl) & bd.convex[occ.occ]
        res = np.zeros(len(cand), bool)
        np.logical_or.at(res, occ.owner, ok)
        return res


@dataclass(frozen=True, slots=True)
class Construction:
    """One way to build the graph: its edge finder, and how a query joins start and goal to it."""

    name: str
    edges: Callable[[Boundary, EdgeGrid], tuple[np.ndarray, np.ndarray]]
    """(boundary-node ids of the graph's nodes, edges as pairs of indices into them)."""
    tangent_queries: bool
    """A query joins only the nodes where its line is tangent to the obstacle, tested by the grid march
    (the reduced graph); otherwise every node, tested against every edge."""
    complexity: str
    reference: str


CONSTRUCTIONS: dict[str, Construction] = {
    c.name: c
    for c in (
        Construction("reduced", reduced_edges, True, "O(n^2) pairs, grid-marched", "Latombe 1991, ch. 4"),
        Construction("sweep", lambda bd, grid: sweep_edges(bd), False, "O(n^2 log n)", "Lee 1978"),
        Construction(
            "naive", lambda bd, grid: naive_edges(bd), False, "O(n^3)", "Lozano-Perez & Wesley 1979"
        ),
    )
}
"""The graph constructions by name; ``qfree plan --method`` and the planner choose from these."""
METHODS: tuple[str, ...] = tuple(CONSTRUCTIONS)


def visibility_graph(free: MultiPolygon, scale: float, method: Method = "reduced") -> VisibilityGraph:
    """Build the visibility graph of the closed free space ``free`` (local frame) by ``method``."""
    if method not in CONSTRUCTIONS:
        raise ValueError(f"unknown visibility-graph method {method!r} (choose from {', '.join(METHODS)})")
    t0 = time.perf_counter()
    bd = Boundary.from_free(free, scale)
    grid = EdgeGrid.build(bd)
    ids, edges = CONSTRUCTIONS[method].edges(bd, grid)
    nodes = bd.nodes[ids]
    if len(edges):
        w = np.hypot(*(nodes[edges[:, 0]] - nodes[edges[:, 1]]).T)
    else:
        w = np.zeros(0)
        edges = np.zeros((0, 2), np.int64)
    return VisibilityGraph(method, bd, nodes, ids, edges, w, time.perf_counter() - t0, grid)
