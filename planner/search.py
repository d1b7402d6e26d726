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
    """
    if search not in SEARCHES:
        raise ValueError(f"unknown search {search!r} (choose from {', '.join(SEARCHES)})")
    if direct is not None:
        return SearchResult((START, GOAL), direct, 0, 0)
    n = len(nodes)
    if search == "astar" and n:
        h = np.hypot(nodes[:, 0] - goal[0], nodes[:, 1] - goal[1])
    else:
        h = np.zeros(n)
    hl = h.tolist()
    ds = np.hypot(nodes[start_candidates, 0] - start[0], nodes[start_candidates, 1] - start[1])
    order = np.argsort(ds + h[start_candidates], kind="stable")
    s_nodes, s_w = start_candidates[order], ds[order]
    s_f = (ds + h[start_candidates])[order].tolist()
    s_next = 0
    s_batch = batch
    goal_cand = set(goal_candidates.tolist())
    goal_pending: list[tuple[float, int, int]] = []  # (f, tie, u): edge u-goal waiting for its test
    # goal edges are tested in batches, in order of a lower bound on their f: |start u| + |u goal|
    lb = (
        np.hypot(nodes[goal_candidates, 0] - start[0], nodes[goal_candidates, 1] - start[1])
        + h[goal_candidates]
    )
    g_order = goal_candidates[np.argsort(lb, kind="stable")].tolist()
    g_next = 0
    g_known: dict[int, bool] = {}
    g_batch = batch

    g: dict[int, float] = {START: 0.0}
    parent: dict[int, int] = {}
    closed: set[int] = set()
    tie = count()  # counter breaks ties so heapq never compares nodes
    heap: list[tuple[float, int, int]] = []
    expanded = tested = 0

    def push(u: int, v: int, w: float) -> None:
        nd = g[u] + w
        if v not in closed and nd < g.get(v, math.inf):
            g[v] = nd
            parent[v] = u
            heapq.heappush(heap, (nd + (0.0 if v == GOAL else hl[v]), next(tie), v))

    while True:
        top = heap[0][0] if heap else math.inf
        s_top = s_f[s_next] if s_next < len(s_f) else math.inf
        g_top = goal_pending[0][0] if goal_pending else math.inf
        if s_top <= top and s_top <= g_top and s_top < math.inf:
            take = slice(s_next, s_next + s_batch)
            cand = s_nodes[take]
            ok = visible(START, cand)
            tested += len(cand)
            for v, w in zip(cand[ok].tolist(), s_w[take][ok].tolist(), strict=True):
                push(START, v, w)
            s_next += len(cand)
            s_batch *= 2
            continue
        if g_top <= top and g_top < math.inf:
            _, _, u = heapq.heappop(goal_pending)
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
                push(u, GOAL, math.hypot(nodes[u, 0] - goal[0], nodes[u, 1] - goal[1]))
            continue
        if not heap:
            return SearchResult(None, math.inf, expanded, tested)
        _, _, u = heapq.heappop(heap)
        if u in closed:
            continue
        closed.add(u)
        expanded += 1
        if u == GOAL:
            route = [GOAL]
            while route[-1] != START:
                route.append(parent[route[-1]])
            return SearchResult(tuple(reversed(route)), g[GOAL], expanded, tested)
        gu = g[u]
        for v, w in adjacency[u]:
            if v not in closed and gu + w < g.get(v, math.inf):
                g[v] = gu + w
                parent[v] = u
                heapq.heappush(heap, (gu + w + hl[v], next(tie), v))
        if u in goal_cand:
            w = math.hypot(nodes[u, 0] - goal[0], nodes[u, 1] - goal[1])
            heapq.heappush(goal_pending, (gu + w, next(tie), u))
