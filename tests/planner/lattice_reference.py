"""The footprint planner's lattice search as it was in pure Python (qfree 7d5f80f, ``planner/rotation.py``),
kept as the oracle of the compiled one (:mod:`planner._lattice_kernel`): its mask of every lattice point in
every slice by ``shapely.intersects_xy``, its drives by ``shapely.covers``, heapq and dicts. The compiled
search must return the same motions, lengths and node counts (tests/planner/test_lattice_kernel.py)."""

from __future__ import annotations

import heapq
import math
import time

import numpy as np
import shapely

from planner import rotation
from planner.rotation import (
    JOIN_RANGE,
    KNIGHT_RATIO,
    MAX_LATTICE,
    TURN_COST,
    LatticeTooLarge,
    Slices,
    _motions,
    _primitives,
    _wrap,
    slice_of,
)


def _turn(slices: Slices, x: float, y: float, k0: int, k1: int) -> list[int] | None:
    """The slices a turn at (x, y) from slice k0 to k1 passes, the shorter way that is free, or None."""
    n = slices.k_count
    for steps, sign in sorted([((k1 - k0) % n, 1), ((k0 - k1) % n, -1)]):
        way = [(k0 + sign * i) % n for i in range(steps + 1)]
        if all(slices.point_free(k, x, y) for k in way):
            return way
    return None


def search(slices: Slices, start, goal, goal_heading, h: float):
    """A* on the lattice: (motions or None, (length, turned), nodes expanded or -1 for a blocked start, -2
    for a blocked goal, seconds)."""
    t0 = time.perf_counter()
    sx, sy, s_theta = start
    gx, gy = goal
    n = slices.k_count
    k_start = slice_of(s_theta, n)
    if not slices.point_free(k_start, sx, sy):
        return None, (math.inf, 0.0), -1, time.perf_counter() - t0
    ends = [slice_of(goal_heading, n)] if goal_heading is not None else range(n)
    if not any(slices.point_free(k, gx, gy) for k in ends):
        return None, (math.inf, 0.0), -2, time.perf_counter() - t0
    prims = _primitives(n, slices.width)
    step_turn = TURN_COST * slices.width
    xmin, ymin, xmax, ymax = slices.bounds
    i0, i1 = math.floor((xmin - sx) / h), math.ceil((xmax - sx) / h)
    j0, j1 = math.floor((ymin - sy) / h), math.ceil((ymax - sy) / h)
    states = n * (i1 - i0 + 1) * (j1 - j0 + 1)
    if states > MAX_LATTICE:
        raise LatticeTooLarge(states, n, h)
    gx_, gy_ = np.meshgrid(sx + h * np.arange(i0, i1 + 1), sy + h * np.arange(j0, j1 + 1), indexing="ij")
    # every lattice point's membership of every slice's free set, at once
    mask = np.stack([shapely.intersects_xy(f, gx_, gy_) for f in slices.free])
    ni, nj = mask.shape[1:]

    def xy(i: int, j: int) -> tuple[float, float]:
        return sx + i * h, sy + j * h

    def free(i: int, j: int, k: int) -> bool:
        a, b = i - i0, j - j0
        return 0 <= a < ni and 0 <= b < nj and bool(mask[k, a, b])

    def turn_at(i: int, j: int, k0: int, k1: int) -> list[int] | None:
        a, b = i - i0, j - j0
        for steps, sign in sorted([((k1 - k0) % n, 1), ((k0 - k1) % n, -1)]):
            way = [(k0 + sign * s) % n for s in range(steps + 1)]
            if mask[way, a, b].all():
                return way
        return None

    togo = grid_distances(np.asarray(mask.any(axis=0)), ((gx - sx) / h - i0, (gy - sy) / h - j0), h)

    def heuristic(i: int, j: int, k: int) -> float:
        """Driving still to do (the grid's geodesic, at least the straight line), plus the turn to the goal's
        heading that remains whatever the way (the slice's heading is within half a slice of the robot's)."""
        x, y = xy(i, j)
        euclid = math.hypot(gx - x, gy - y)
        a, b = i - i0, j - j0
        grid = togo[a, b] if 0 <= a < ni and 0 <= b < nj else math.inf
        drive = euclid if grid == math.inf else max(euclid, grid)
        if goal_heading is None:
            return drive
        return drive + TURN_COST * max(0.0, abs(_wrap(goal_heading - k * slices.width)) - slices.width / 2)

    start_node = (0, 0, k_start)
    done = (0, 0, -1)  # the goal's node: no slice is -1
    best: dict[tuple[int, int, int], float] = {start_node: 0.0}
    parent: dict = {start_node: None}
    heap: list[tuple[float, float, tuple[int, int, int]]] = [(heuristic(0, 0, k_start), 0.0, start_node)]
    goal_done: tuple | None = None
    expanded = 0

    while heap:
        f, g, node = heapq.heappop(heap)
        if node == done:
            break
        if g > best.get(node, math.inf):
            continue
        expanded += 1
        if expanded > rotation.MAX_NODES:
            break
        i, j, k = node
        x, y = xy(i, j)
        # the goal, straight from here after a turn to its direction
        d = math.hypot(gx - x, gy - y)
        phi = math.atan2(gy - y, gx - x) if d > 1e-12 else slices.centre(k)
        kg = slice_of(phi, n)
        turn = turn_at(i, j, k, kg) if d <= JOIN_RANGE and free(i, j, kg) else None
        if turn is not None and (d <= 1e-12 or slices.segment_free(kg, (x, y), (gx, gy))):
            extra = 0.0
            end_turn = None
            if goal_heading is not None:
                end_turn = _turn(slices, gx, gy, kg, slice_of(goal_heading, n))
            if goal_heading is None or end_turn is not None:
                extra = TURN_COST * (
                    abs(_wrap(phi - slices.centre(k)))
                    + (abs(_wrap(goal_heading - phi)) if goal_heading is not None else 0.0)
                )
                cost = g + d + extra
                if cost < best.get(done, math.inf):
                    best[done] = cost
                    goal_done = (node, turn, end_turn)
                    heapq.heappush(heap, (cost, cost, done))
        for dk in (1, -1):
            k2 = (k + dk) % n
            nxt = (i, j, k2)
            if free(i, j, k2):
                g2 = g + step_turn
                if g2 < best.get(nxt, math.inf):
                    best[nxt] = g2
                    parent[nxt] = node
                    heapq.heappush(heap, (g2 + heuristic(i, j, k2), g2, nxt))
        moves = []
        for a, b in prims[k]:
            nxt = (i + a, j + b, k)
            g2 = g + h * math.hypot(a, b)
            if free(i + a, j + b, k) and g2 < best.get(nxt, math.inf):
                moves.append((nxt, g2))
        if not moves:
            continue
        segs = np.array([[(x, y), xy(n2[0], n2[1])] for n2, _ in moves])
        clear = shapely.covers(slices.free[k], shapely.linestrings(segs))  # one call for every drive
        for (nxt, g2), ok in zip(moves, clear, strict=True):
            if ok and g2 < best.get(nxt, math.inf):
                best[nxt] = g2
                parent[nxt] = node
                heapq.heappush(heap, (g2 + heuristic(nxt[0], nxt[1], k), g2, nxt))
    search_s = time.perf_counter() - t0
    if goal_done is None:
        return None, (math.inf, 0.0), expanded, search_s
    last, turn, end_turn = goal_done
    chain = []
    node = last
    while node is not None:
        chain.append(node)
        node = parent[node]
    chain.reverse()
    # (point, slice) steps: the lattice's, then the turn to the goal's direction, the goal, its heading
    steps = [(xy(i, j), k) for i, j, k in chain]
    steps += [(steps[-1][0], k) for k in turn[1:]]
    steps.append(((gx, gy), turn[-1]))
    if end_turn is not None:
        steps += [((gx, gy), k) for k in end_turn[1:]]
    motions, length, turned = _motions(steps, s_theta, goal_heading, slices.k_count)
    return motions, (length, turned), expanded, search_s


def grid_distances(free: np.ndarray, goal: tuple[float, float], h: float) -> np.ndarray:
    """Distances [m] from each grid point to the goal through the grid points free in some slice (8
    neighbours, Dijkstra), scaled to stay under the straight-line geodesic (8-neighbour paths are at most
    1.0824 times longer) and less one diagonal for the off-grid goal; inf where the grid does not reach.
    The search's heuristic: where the grid cannot follow a way the lattice can (a gap between grid points)
    it may overestimate and cost optimality, never a path (the search re-opens nodes)."""
    ni, nj = free.shape
    dist = np.full(free.shape, math.inf)
    heap = []
    ga, gb = goal
    for a in (math.floor(ga), math.ceil(ga)):
        for b in (math.floor(gb), math.ceil(gb)):
            if 0 <= a < ni and 0 <= b < nj and free[a, b]:
                d0 = h * math.hypot(a - ga, b - gb)
                if d0 < dist[a, b]:
                    dist[a, b] = d0
                    heap.append((d0, a, b))
    heapq.heapify(heap)
    moves = [
        (da, db, h * math.hypot(da, db))
        for da in (-2, -1, 0, 1, 2)
        for db in (-2, -1, 0, 1, 2)
        if (da or db) and math.gcd(da, db) == 1
    ]
    while heap:
        d, a, b = heapq.heappop(heap)
        if d > dist[a, b]:
            continue
        for da, db, w in moves:
            a2, b2 = a + da, b + db
            if not (0 <= a2 < ni and 0 <= b2 < nj and free[a2, b2]) or d + w >= dist[a2, b2]:
                continue
            sa, sb = (da > 0) - (da < 0), (db > 0) - (db < 0)
            if (abs(da) == 2 or abs(db) == 2) and not (  # a knight's move: the two points it passes too
                free[a + sa * (abs(da) == 2), b + sb * (abs(db) == 2)] and free[a + sa, b + sb]
            ):
                continue
            dist[a2, b2] = d + w
            heapq.heappush(heap, (d + w, a2, b2))
    return np.maximum(dist / KNIGHT_RATIO - h * math.sqrt(2), 0.0)
