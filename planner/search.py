"""Shortest paths on a prepared visibility graph: Dijkstra (1959) and A* (Hart, Nilsson & Raphael 1968).

Both run on the graph's adjacency lists plus two virtual nodes, the start and the goal, so one prepared
graph serves many queries and is never copied or changed. A* uses the Euclidean distance to the goal,
admissible and consistent on a visibility graph, so both return the same optimal length.

The start's and goal's edges are evaluated lazily (as in lazy A*, Cohen, Phillips & Likhachev 2014): a
candidate edge's weight is its Euclidean length, known without a visibility test, so a candidate waits in
a queue ordered by the f-value it would give, and is tested (in growing batches) only when that f-value
reaches the top of the search queue. The goal is popped only after every candidate with a smaller f has
been tested, so the result is the same as with all query edges tested first; most are never tested.
O((V + E) log V) with binary heaps.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable
from dataclasses import dataclass
from itertools import count
from typing import Literal

import numpy as np

Search = Literal["astar", "dijkstra"]
SEARCHES: tuple[Search, ...] = ("astar", "dijkstra")
START, GOAL = -1, -2

Visible = Callable[[int, np.ndarray], np.ndarray]
"""``visible(end, nodes)``: for ``end`` START or GOAL, which of the graph ``nodes`` it sees."""


@dataclass(frozen=True, slots=True)
class SearchResult:
    """Node sequence (graph indices; -1 is the start, -2 the goal) and its length, or no path."""

    route: tuple[int, ...] | None
    length: float
    expanded: int
    """Nodes expanded [-]."""
    tested: int
    """Start and goal edges whose visibility was tested [-]."""


_START_BATCH, _GOAL_EDGE, _NODE = 0, 1, 2
"""Kinds of entries in the one search queue; at equal f a pending test comes before an expansion, so the
goal is never popped while a candidate edge that could give a shorter route waits untested."""


def shortest_route(
    adjacency: list[list[tuple[int, float]]],
    nodes: np.ndarray,
    start: tuple[float, float],
    goal: tuple[float, float],
    start_candidates: np.ndarray,
    goal_candidates: np.ndarray,
    visible: Visible,
    direct: float | None,
    search: Search = "astar",
    batch: int = 32,
) -> SearchResult:
    """Shortest route from the virtual start to the virtual goal.

    ``start_candidates``/``goal_candidates`` are the graph nodes a start or goal edge may join (visibility
    not yet known); ``direct`` is the length of the start-goal segment when it is free, else None.

    One priority queue holds three kinds of entry, each keyed by an f-value: a node to expand; the next
    batch of start edges (keyed by the least f any of them gives); a goal edge u-goal (keyed by the f it
    gives). Start candidates are sorted by f once and tested in doubling batches; a goal edge is tested when
    it reaches the top, together with the next untested goal candidates in order of a lower bound on their
    f (|start u| + |u goal|), also in doubling batches.
    """
    if search not in SEARCHES:
        raise ValueError(f"unknown search {search!r} (choose from {', '.join(SEARCHES)})")
    if direct is not None:
        return SearchResult((START, GOAL), direct, 0, 0)
    n = len(nodes)
    h = np.hypot(nodes[:, 0] - goal[0], nodes[:, 1] - goal[1]) if search == "astar" and n else np.zeros(n)
    hl = h.tolist()
    to_goal = np.hypot(nodes[:, 0] - goal[0], nodes[:, 1] - goal[1]).tolist() if n else []

    ds = np.hypot(nodes[start_candidates, 0] - start[0], nodes[start_candidates, 1] - start[1])
    order = np.argsort(ds + h[start_candidates], kind="stable")
    s_nodes, s_w, s_f = start_candidates[order], ds[order], (ds + h[start_candidates])[order].tolist()
    s_next, s_batch = 0, batch

    goal_cand = set(goal_candidates.tolist())
    lb = (
        np.hypot(nodes[goal_candidates, 0] - start[0], nodes[goal_candidates, 1] - start[1])
        + h[goal_candidates]
    )
    g_order = goal_candidates[np.argsort(lb, kind="stable")].tolist()
    g_next, g_batch = 0, batch
    g_known: dict[int, bool] = {}

    g: dict[int, float] = {START: 0.0}
    parent: dict[int, int] = {}
    closed: set[int] = set()
    tie = count()  # breaks ties so heapq never compares payloads
    queue: list[tuple[float, int, int, int]] = []  # (f, kind, tie, node)
    expanded = tested = 0

    def relax(u: int, v: int, w: float) -> None:
        nd = g[u] + w
        if v not in closed and nd < g.get(v, math.inf):
            g[v] = nd
            parent[v] = u
            heapq.heappush(queue, (nd + (0.0 if v == GOAL else hl[v]), _NODE, next(tie), v))

    if s_f:
        heapq.heappush(queue, (s_f[0], _START_BATCH, next(tie), START))
    while queue:
        _, kind, _, u = heapq.heappop(queue)
        if kind == _START_BATCH:
            take = slice(s_next, s_next + s_batch)
            cand = s_nodes[take]
            ok = visible(START, cand)
            tested += len(cand)
            for v, w in zip(cand[ok].tolist(), s_w[take][ok].tolist(), strict=True):
                relax(START, v, w)
            s_next, s_batch = s_next + len(cand), 2 * s_batch
            if s_next < len(s_f):
                heapq.heappush(queue, (s_f[s_next], _START_BATCH, next(tie), START))
        elif kind == _GOAL_EDGE:
            if u not in g_known:
                ask = [u]
                while len(ask) < g_batch and g_next < len(g_order):
                    if g_order[g_next] not in g_known and g_order[g_next] != u:
                        ask.append(g_order[g_next])
                    g_next += 1
                ok = visible(GOAL, np.array(ask, np.int64))
                tested += len(ask)
                g_known.update(zip(ask, ok.tolist(), strict=True))
                g_batch *= 2
            if g_known[u]:
                relax(u, GOAL, to_goal[u])
        elif u not in closed:
            closed.add(u)
            expanded += 1
            if u == GOAL:
                route = [GOAL]
                while route[-1] != START:
                    route.append(parent[route[-1]])
                return SearchResult(tuple(reversed(route)), g[GOAL], expanded, tested)
            for v, w in adjacency[u]:
                relax(u, v, w)
            if u in goal_cand:
                heapq.heappush(queue, (g[u] + to_goal[u], _GOAL_EDGE, next(tie), u))
    return SearchResult(None, math.inf, expanded, tested)
