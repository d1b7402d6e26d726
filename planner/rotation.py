"""Planning a polygon robot in (x, y, theta): orientation slices and a lattice of rotate and drive motions.

A differential drive moves along its heading or turns in place, so its motions are *rotate to theta at (x, y)*
and *drive straight to (x, y)* (heading = the segment's direction). The planner:

1. the exact disc bounds (:mod:`planner.footprint`): no path for the inscribed disc is no path at all; a path
   for the circumscribed disc is valid at any heading, the robot turning where the path bends;
2. otherwise K orientation slices: slice k holds the headings I_k = [theta_k - pi/K, theta_k + pi/K] and its
   free set Free_k is where the footprint, grown by the margin and swept over *all* of I_k, touches nothing.
   Each convex piece of the footprint is swept as the convex hull of its copies at ``SWEEP_STEPS`` + 1
   headings, grown by the margin plus 2 rho sin(delta/4) (rho the grown footprint's circumscribed radius:
   no point of the true sweep is farther than that from a sample) as a polygon circumscribing that disc; the
   C-obstacle is the union of the convex sums of the obstacles' convex pieces with these. Every set is a
   superset of the true one, so every check is sound;
3. a lattice anchored at the start, spacing h: a node is (grid point, slice); it rotates to a neighbouring
   slice where the point is free in both (every heading between is then free), and drives along an integer
   grid vector whose direction lies in I_k when the segment lies in Free_k (the footprint at any heading of
   I_k along it touches nothing). The goal joins from any node whose point can turn to the goal's direction
   and drive straight to it. A* on length plus ``TURN_COST`` per radian turned.

The planner is sound by construction (and the tests re-check every motion against the true obstacles). It is
complete only up to its resolution: "no path" from the lattice means none in K slices at spacing h (the
inscribed disc's "no path" is a proof).
"""

from __future__ import annotations

import heapq
import json
import math
import time
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

from planner.cspace import _ccw_array as _ccw
from planner.cspace import (
    convex_decomposition,
    convex_ring,
    minkowski_sum_convex,
    regular_polygon,
    rotate,
)
from planner.errors import SceneError
from planner.footprint import circumscribed_radius, disc_bounds, footprint_polygon
from planner.plan import Status
from planner.scene import Scene

SLICES = 72
"""Orientation slices (5 degrees each)."""
RESOLUTION = 0.05
"""The lattice's spacing [m]."""
SWEEP_STEPS = 8
"""Headings sampled over a slice's interval to build its swept footprint."""
TURN_COST = 0.2
"""Cost of turning one radian in place, in metres of driving."""
MAX_PRIMITIVE = 24
"""The longest grid vector a drive primitive may be [cells]."""
JOIN_RANGE = 2.0
"""Nodes this near the goal [m] try to turn and drive straight to it (the lattice gets that near first)."""
MAX_LATTICE = 50_000_000
"""The most (point, slice) states a lattice may hold (its mask takes a byte each): the scene's bounds, the
resolution and the slices decide it, so a larger one is refused (``SceneError`` on ``bounds``), not built."""
MAX_NODES = 2_000_000
"""The lattice search gives up (no path at this resolution, said so) past this many expanded nodes."""


@dataclass(frozen=True, slots=True)
class Motion:
    """``rotate``: turn in place at (x, y) to heading ``theta``, counterclockwise (``turn`` +1) or clockwise
    (-1); ``drive``: straight to (x, y) at heading ``theta``."""

    kind: Literal["rotate", "drive"]
    x: float
    y: float
    theta: float
    turn: int = 0

    def to_dict(self) -> dict:
        out: dict[str, object] = {"motion": self.kind, "x": self.x, "y": self.y, "theta": self.theta}
        if self.kind == "rotate":
            out["turn"] = "ccw" if self.turn > 0 else "cw"
        return out


@dataclass(frozen=True)
class RotationPlan:
    """The outcome of planning a footprint: the motions and how they were found."""

    status: Status
    motions: tuple[Motion, ...]
    length: float
    """Distance driven [m] (inf without a path)."""
    turned: float
    """Angle turned in place [rad]."""
    how: Literal["inscribed_disc", "circumscribed_disc", "slices"]
    """What decided: the inscribed disc's proof of no path, the circumscribed disc's path, or the lattice."""
    slices: int
    resolution: float
    expanded: int = 0
    timing: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {
            "status": self.status.value,
            "robot": "footprint",
            "how": self.how,
            "meaning": self.meaning,
            "length": self.length if self.status is Status.SOLVED else None,
            "turned": self.turned,
            "motions": [m.to_dict() for m in self.motions],
            "slices": self.slices,
            "resolution": self.resolution,
            "expanded": self.expanded,
            "timing": self.timing,
        }

    @property
    def meaning(self) -> str:
        """What the status means at this resolution."""
        if self.status is Status.SOLVED:
            return "a path, every motion checked against the footprint swept over its headings"
        where = {Status.INVALID_START: "start", Status.INVALID_GOAL: "goal"}.get(self.status)
        if where is not None:
            if self.how == "inscribed_disc":
                return f"invalid {where}: even the inscribed disc about the axle is not clear there (a proof)"
            heading = (
                "the start heading's slice"
                if where == "start"
                else "the goal heading's slice (or every slice)"
            )
            return (
                f"invalid {where}: the footprint grown by the margin and swept over {heading} of "
                f"{self.slices} is not clear there (finer slices may find the exact heading clear)"
            )
        if self.how == "inscribed_disc":
            return "no path at all: the inscribed disc about the axle has none (a proof)"
        if self.expanded > MAX_NODES:
            return (
                f"no path found before the search's limit of {MAX_NODES:,} nodes ({self.slices} slices, "
                f"{self.resolution:g} m lattice): undecided"
            )
        return (
            f"no path in {self.slices} orientation slices on a {self.resolution:g} m lattice "
            "(a finer resolution may find one; the inscribed disc has a path)"
        )


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def slice_of(theta: float, k_count: int) -> int:
    """The slice whose interval holds heading ``theta``."""
    return int(round(theta / (2 * math.pi / k_count))) % k_count


class Slices:
    """The free sets of the K orientation slices of one scene for one footprint, in world coordinates."""

    def __init__(self, scene: Scene, vertices, k_count: int = SLICES, margin: float | None = None) -> None:
        t0 = time.perf_counter()
        m = scene.margin if margin is None else margin
        foot = footprint_polygon(vertices)
        rho = circumscribed_radius(vertices) + m
        pieces = convex_decomposition(foot)
        bodies = [Polygon(o.vertices) for o in scene.obstacles if o.motion is None]
        body_pieces = [p for b in bodies for p in convex_decomposition(b)]
        # every convex piece of every obstacle as one array of rings, for the K slices' sums
        body_rings = [convex_ring(b) for b in body_pieces]
        ring_starts = np.cumsum([0] + [len(r) for r in body_rings]).astype(np.int64)
        ring_points = np.vstack(body_rings) if body_rings else np.zeros((0, 2))
        if body_rings:
            from planner._minkowski_kernel import sums_with
        self.k_count = k_count
        self.bounds = scene.bounds
        self.width = 2 * math.pi / k_count
        delta = self.width / SWEEP_STEPS
        grow = m + 2 * rho * math.sin(delta / 4)
        disc = regular_polygon(grow, 16)  # circumscribes the disc of radius grow
        xmin, ymin, xmax, ymax = scene.bounds
        self.free: list = []
        for k in range(k_count):
            lo = k * self.width - self.width / 2
            angles = [lo + i * delta for i in range(SWEEP_STEPS + 1)]
            # each convex piece of the footprint swept over the slice: the convex hull of its samples, grown
            swept = []
            for p in pieces:
                samples = np.vstack([rotate(p, a) for a in angles])
                hull = np.asarray(shapely.convex_hull(shapely.multipoints(samples)).exterior.coords)[:-1]
                swept.append(minkowski_sum_convex(_ccw(hull), disc))
            # each obstacle piece plus each reflected swept piece (in that order: obstacle, then piece)
            per_piece = [sums_with(ring_points, ring_starts, convex_ring(-t)) for t in swept if body_rings]
            sums = [Polygon(pts[at[q] : at[q + 1]]) for q in range(len(body_rings)) for pts, at in per_piece]
            c_obs = shapely.union_all(sums) if sums else Polygon()
            sweep = np.vstack(swept)
            fx0, fy0 = sweep.min(axis=0)
            fx1, fy1 = sweep.max(axis=0)
            arena = shapely.box(xmin - fx0, ymin - fy0, xmax - fx1, ymax - fy1)
            if arena.is_empty or xmax - fx1 <= xmin - fx0 or ymax - fy1 <= ymin - fy0:
                free = Polygon()
            else:
                free = arena.difference(c_obs) if not c_obs.is_empty else arena
            shapely.prepare(free)
            self.free.append(free)
        self.build_s = time.perf_counter() - t0

    def centre(self, k: int) -> float:
        return _wrap(k * self.width)

    def point_free(self, k: int, x: float, y: float) -> bool:
        return bool(shapely.intersects_xy(self.free[k], x, y))

    def segment_free(self, k: int, a, b) -> bool:
        return bool(self.free[k].covers(LineString([a, b])))


def route_states(start, motions) -> list[tuple[float, float, float]]:
    """The (x, y, theta) states the motions pass, every 2 degrees of a turn (theta unwrapped, so a drawing
    of the route in (x, y, theta) is continuous)."""
    x, y, theta = start
    out = [(x, y, theta)]
    for m in motions:
        if m.kind == "rotate":
            sweep = (m.theta - theta) % (2 * math.pi) if m.turn > 0 else -((theta - m.theta) % (2 * math.pi))
            steps = max(1, int(abs(sweep) / math.radians(2)))
            out += [(x, y, theta + sweep * i / steps) for i in range(1, steps + 1)]
            theta += sweep
        else:
            x, y = m.x, m.y
            out.append((x, y, theta))
    return out


def _turn(slices: Slices, x: float, y: float, k0: int, k1: int) -> list[int] | None:
    """The slices a turn at (x, y) from slice k0 to k1 passes, the shorter way that is free, or None."""
    n = slices.k_count
    for steps, sign in sorted([((k1 - k0) % n, 1), ((k0 - k1) % n, -1)]):
        way = [(k0 + sign * i) % n for i in range(steps + 1)]
        if all(slices.point_free(k, x, y) for k in way):
            return way
    return None


def _primitives(k_count: int, width: float) -> list[list[tuple[int, int]]]:
    """Per slice, the grid vectors (a, b) with gcd 1 and |(a, b)| <= MAX_PRIMITIVE whose direction lies in
    the slice's interval."""
    out: list[list[tuple[int, int]]] = [[] for _ in range(k_count)]
    r = MAX_PRIMITIVE
    for a in range(-r, r + 1):
        for b in range(-r, r + 1):
            if (a, b) == (0, 0) or math.gcd(a, b) != 1 or a * a + b * b > r * r:
                continue
            phi = math.atan2(b, a)
            k = slice_of(phi, k_count)
            if abs(_wrap(phi - k * width)) <= width / 2:
                out[k].append((a, b))
    return out


PLAN_CACHE = 8
"""Plans kept (a run plans its scene for the report, the env's L* and the agent: one search each)."""
_plans: OrderedDict[str, RotationPlan] = OrderedDict()


def plan_footprint(
    scene: Scene,
    vertices,
    goal_heading: float | None = None,
    k_count: int = SLICES,
    resolution: float = RESOLUTION,
    slices: Slices | None = None,
) -> RotationPlan:
    """Rotate and drive motions taking the footprint from the scene's start (heading ``start[2]``) to its
    goal (heading ``goal_heading``, or any). ``slices``: the scene's slices built already (for many queries
    of one scene; their count wins over ``k_count``).

    Deterministic, so the last ``PLAN_CACHE`` plans (without ``slices``) are kept and returned again for
    the same scene, footprint, goal heading and resolution (timings those of the search that ran)."""
    if slices is not None:
        return _plan_footprint(scene, vertices, goal_heading, k_count, resolution, slices)
    key = json.dumps(
        [
            scene.to_dict(),
            [list(map(float, v)) for v in vertices],
            goal_heading,
            k_count,
            resolution,
            MAX_NODES,
        ],
        sort_keys=True,
    )
    if key in _plans:
        _plans.move_to_end(key)
        return _plans[key]
    plan = _plan_footprint(scene, vertices, goal_heading, k_count, resolution, None)
    _plans[key] = plan
    while len(_plans) > PLAN_CACHE:
        _plans.popitem(last=False)
    return plan


def _plan_footprint(scene, vertices, goal_heading, k_count, resolution, slices) -> RotationPlan:
    t0 = time.perf_counter()
    sx, sy, s_theta = scene.start
    gx, gy = scene.goal[:2]
    bounds = disc_bounds(scene, vertices)
    t_bounds = time.perf_counter() - t0
    if bounds.verdict == "no_path":
        status = bounds.inner.status
        return RotationPlan(
            status, (), math.inf, 0.0, "inscribed_disc", k_count, resolution, 0, {"bounds_s": t_bounds}
        )
    if bounds.verdict == "any_heading" and bounds.path is not None:
        # any heading is free along it: turn the shorter way where it bends
        motions, length, turned = _motions([(p, 0) for p in bounds.path], s_theta, goal_heading, 1)
        return RotationPlan(
            Status.SOLVED,
            motions,
            length,
            turned,
            "circumscribed_disc",
            k_count,
            resolution,
            0,
            {"bounds_s": t_bounds},
        )
    if slices is None:
        slices = Slices(scene, vertices, k_count)
    k_count = slices.k_count
    try:
        found = _search(slices, (sx, sy, s_theta), (gx, gy), goal_heading, resolution)
    except LatticeTooLarge as exc:
        raise SceneError(scene.source, "bounds", str(exc)) from None
    timing = {"bounds_s": t_bounds, "slices_s": slices.build_s, "search_s": found[3]}
    if found[0] is None:
        status = {-1: Status.INVALID_START, -2: Status.INVALID_GOAL}.get(found[2], Status.NO_PATH)
        return RotationPlan(
            status, (), math.inf, 0.0, "slices", k_count, resolution, max(found[2], 0), timing
        )
    motions, length, turned = found[0], found[1][0], found[1][1]
    return RotationPlan(
        Status.SOLVED, motions, length, turned, "slices", k_count, resolution, found[2], timing
    )


class LatticeTooLarge(ValueError):
    """The lattice over the scene's bounds would hold more than :data:`MAX_LATTICE` states."""

    def __init__(self, states: int, slices: int, resolution: float) -> None:
        self.states = states
        super().__init__(
            f"a lattice of {slices} slices at {resolution:g} m over these bounds holds {states:.3g} states, "
            f"more than {MAX_LATTICE:.0e}: take a coarser lattice (qfree plan --resolution) or fewer slices"
        )


def _search(slices: Slices, start, goal, goal_heading, h: float):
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

    togo = _grid_distances(np.asarray(mask.any(axis=0)), ((gx - sx) / h - i0, (gy - sy) / h - j0), h)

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
        if expanded > MAX_NODES:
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


KNIGHT_RATIO = 1.0 / math.cos(math.atan(0.5) / 2)
"""The most a path of 16-neighbour grid moves is longer than the straight line it follows (1.0275...)."""


def _grid_distances(free: np.ndarray, goal: tuple[float, float], h: float) -> np.ndarray:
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


def _motions(steps, theta0: float, goal_heading, n: int):
    """Motions from the search's (point, slice) steps: at a point, the turn goes the way the steps' slices
    go (the way the search found free), to the next drive's exact direction; a drive goes straight on to the
    next point; drives straight on in one direction are merged. ``n``: the number of slices."""
    motions: list[Motion] = []
    heading, length, turned = theta0, 0.0, 0.0
    sign = 0  # the way the slices went at this point
    for (p, k), (q, k2) in zip(steps[:-1], steps[1:], strict=True):
        if p == q:
            if k2 != k:
                sign = 1 if (k2 - k) % n == 1 else -1
            continue
        phi = math.atan2(q[1] - p[1], q[0] - p[0])
        delta = _wrap(phi - heading)
        if abs(delta) > 1e-12:
            way = sign if sign else (1 if delta > 0 else -1)
            amount = delta if way * delta > 0 else delta + way * 2 * math.pi
            motions.append(Motion("rotate", float(p[0]), float(p[1]), phi, way))
            turned += abs(amount)
            heading = phi
        same = motions and motions[-1].kind == "drive" and abs(_wrap(motions[-1].theta - phi)) <= 1e-12
        if same:
            motions[-1] = Motion("drive", float(q[0]), float(q[1]), phi)
        else:
            motions.append(Motion("drive", float(q[0]), float(q[1]), phi))
        length += math.hypot(q[0] - p[0], q[1] - p[1])
        sign = 0
    if goal_heading is not None and abs(_wrap(goal_heading - heading)) > 1e-12:
        delta = _wrap(goal_heading - heading)
        way = sign if sign else (1 if delta > 0 else -1)
        amount = delta if way * delta > 0 else delta + way * 2 * math.pi
        end = steps[-1][0]
        motions.append(Motion("rotate", float(end[0]), float(end[1]), _wrap(goal_heading), way))
        turned += abs(amount)
    return tuple(motions), length, turned
