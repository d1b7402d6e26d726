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

import json
import math
import threading
import time
from collections import OrderedDict
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

from planner import compiled
from planner.cspace import _ccw_array as _ccw
from planner.cspace import (
    convex_decomposition,
    convex_ring,
    minkowski_sum_convex,
    regular_polygon,
    rotate,
)
from planner.errors import SceneError
from planner.footprint import circumscribed_radius, disc_bounds, footprint_polygon, inscribed_radius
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
FILING_CELLS = 128
"""The compiled search files the free sets' edges in cells of 1/128 of the bounds' longer side."""
MAX_NODES = 2_000_000
"""The lattice search gives up (no path at this resolution, said so) past this many expanded nodes."""
QUEUE_BUCKETS = 1 << 15
"""Buckets of the lattice search's queue (the last an overflow, filed again when the search reaches it)."""
BUCKET_WIDTH = 1 / 32
"""Keys a bucket of the queue spans [lattice spacings]."""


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

            compiled.announce("planner._minkowski_kernel", "the footprint's Minkowski sums")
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
        # the obstacles' edges, and how near to one a point is in every slice's C-obstacle: each slice's
        # C-obstacle holds the obstacles grown by the disc about the axle inside the footprint (r_in) and by
        # the margin (the swept pieces hold the footprint, their disc polygon circumscribes the margin's
        # disc), so nearer than r_in + m to an obstacle is nowhere free; a millionth less for rounding
        rings = [np.asarray(b.exterior.coords) for b in bodies]
        self._obstacle_edges = (
            np.ascontiguousarray(np.vstack([np.hstack([r[:-1], r[1:]]) for r in rings]))
            if rings
            else np.zeros((0, 4))
        )
        r_in = inscribed_radius(vertices)
        self.dead_reach = (r_in + m) * (1 - 1e-6) if r_in > 0 else 0.0
        """Nearer than this to an obstacle's edge a point is free in no slice [m] (0: no such bound, the
        axle outside the footprint)."""
        self.build_s = time.perf_counter() - t0
        self._filed: tuple | None = None
        self._near: tuple | None = None

    def filed(self) -> tuple:
        """The free sets' boundaries as edges filed in a grid of cells over the bounds, for the compiled
        search's exact tests (:mod:`planner._lattice_kernel`): made on first use, then kept."""
        if self._filed is None:
            from planner._lattice_kernel import cell_status, file_edges

            compiled.announce("planner._lattice_kernel", "the lattice search")

            ends = []
            for free in self.free:
                rings = shapely.get_rings(shapely.get_parts(free))
                xy, ring = shapely.get_coordinates(rings, return_index=True)
                same = ring[1:] == ring[:-1]
                ends.append(np.hstack([xy[:-1][same], xy[1:][same]]) if len(xy) else np.zeros((0, 4)))
            edges = np.vstack(ends)
            estart = np.cumsum([0] + [len(e) for e in ends]).astype(np.int64)
            xmin, ymin, xmax, ymax = self.bounds
            cell = max(xmax - xmin, ymax - ymin) / FILING_CELLS
            x0, y0 = xmin - cell, ymin - cell
            cols = math.ceil((xmax - xmin) / cell) + 3
            rows = math.ceil((ymax - ymin) / cell) + 3
            edges = np.ascontiguousarray(edges)
            first, starts, filed = file_edges(edges, estart, x0, y0, cell, cols, rows, 0.0)
            status = np.full(self.k_count * cols * rows, -1, np.int8)
            self._filed = (edges, first, starts, filed, status, (x0, y0, cell, cols, rows))
            cell_status(*self._filed)
        return self._filed

    def near(self) -> tuple:
        """The obstacles' edges filed by the cells of :meth:`filed` within :attr:`dead_reach` of them, for
        the compiled search's test of points free in no slice: (edges, starts, filed, reach)."""
        if self._near is None:
            from planner._lattice_kernel import file_edges

            x0, y0, cell, cols, rows = self.filed()[5]
            edges = self._obstacle_edges
            one = np.array([0, len(edges)], np.int64)  # all in one "slice"
            _, starts, filed = file_edges(edges, one, x0, y0, cell, cols, rows, float(self.dead_reach))
            self._near = (edges, starts, filed, float(self.dead_reach))
        return self._near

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


_LOCK = threading.Lock()
"""One lattice search at a time: the compiled search asks shapely about unsure cases through one module
global (:data:`planner._lattice_kernel._ACTIVE`)."""


@contextmanager
def asking(slices: Slices):
    """The compiled tests of :mod:`planner._lattice_kernel` may ask shapely about ``slices``' free sets
    within this block (one block at a time in a process)."""
    from planner import _lattice_kernel as kernel

    with _LOCK:
        kernel._ACTIVE[:] = slices.free
        try:
            yield kernel
        finally:
            kernel._ACTIVE.clear()


def _search(slices: Slices, start, goal, goal_heading, h: float):
    """A* on the lattice, compiled (:mod:`planner._lattice_kernel`): (motions or None, (length, turned),
    nodes expanded or -1 for a blocked start, -2 for a blocked goal, seconds).

    A node is (i, j, k), the grid point start + h (i, j) in slice k, ordered in the heap by (f, g, node).
    It expands to its neighbouring slices where its point is free in them, to the points of its slice's
    drive primitives whose segment the slice's free set covers, and, within ``JOIN_RANGE`` of the goal, to
    the goal, when the point can turn to the goal's direction and drive straight to it. The heuristic is the
    driving still to do (the grid's geodesic through points free in some slice, at least the straight
    line) plus the turn to the goal's heading that remains whatever the way. The collision mask is filled
    as the search asks."""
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
    xmin, ymin, xmax, ymax = slices.bounds
    i0, i1 = math.floor((xmin - sx) / h), math.ceil((xmax - sx) / h)
    j0, j1 = math.floor((ymin - sy) / h), math.ceil((ymax - sy) / h)
    states = n * (i1 - i0 + 1) * (j1 - j0 + 1)
    if states > MAX_LATTICE:
        raise LatticeTooLarge(states, n, h)
    from planner import _lattice_kernel as kernel

    ni, nj = i1 - i0 + 1, j1 - j0 + 1
    geo = slices.filed()
    mask = np.full((n, ni, nj), kernel.UNKNOWN, np.int8)
    xs = (sx + h * np.arange(i0, i1 + 1)).tolist()
    ys = (sy + h * np.arange(j0, j1 + 1)).tolist()
    # CPython's hypot and atan2, not LLVM's: the distances the heuristic and the goal's join add
    euclid = np.array([[math.hypot(gx - x, gy - y) for y in ys] for x in xs])
    jphi = np.zeros((ni, nj))
    jkg = np.zeros((ni, nj), np.int64)
    for a, b in zip(*np.nonzero(euclid <= JOIN_RANGE), strict=True):
        phi = math.atan2(gy - ys[b], gx - xs[a])
        jphi[a, b], jkg[a, b] = phi, slice_of(phi, n)
    centre = np.array([slices.centre(k) for k in range(n)])
    kg_centre = np.array([slice_of(c, n) for c in centre.tolist()], np.int64)
    at_goal = [slices.point_free(k, gx, gy) for k in range(n)]
    k_end = slice_of(goal_heading, n) if goal_heading is not None else 0
    end_ok = np.array([_way(at_goal, kg, k_end) is not None for kg in range(n)])
    turnh = np.zeros(n)
    if goal_heading is not None:
        w = slices.width
        turnh = np.array([TURN_COST * max(0.0, abs(_wrap(goal_heading - k * w)) - w / 2) for k in range(n)])
    prims = _primitives(n, slices.width)
    p_start = np.cumsum([0] + [len(p) for p in prims]).astype(np.int64)
    flat = [v for p in prims for v in p]
    p_a = np.array([a for a, _ in flat], np.int64)
    p_b = np.array([b for _, b in flat], np.int64)
    p_cost = np.array([h * math.hypot(a, b) for a, b in flat])
    jseg = np.full((ni, nj), kernel.UNKNOWN, np.int8)  # the join's segment from each point, once tested
    with asking(slices):
        togo = _grid_distances(
            kernel.any_free(*geo, mask, sx, sy, h, i0, j0, slices.near()),
            ((gx - sx) / h - i0, (gy - sy) / h - j0),
            h,
        )
        expanded, cost, chain = kernel.search(
            geo,
            mask,
            (float(sx), float(sy), float(h), i0, j0, k_start, TURN_COST * slices.width),
            (p_start, p_a, p_b, p_cost),
            (euclid, togo, turnh, jphi, jkg, jseg, centre, kg_centre, end_ok),
            (float(gx), float(gy), goal_heading is not None, float(goal_heading or 0.0)),
            (JOIN_RANGE, TURN_COST, MAX_NODES, QUEUE_BUCKETS, BUCKET_WIDTH * h),
        )
        if cost == math.inf:
            return None, (math.inf, 0.0), expanded, time.perf_counter() - t0
        i, j, k = (int(v) for v in chain[-1])
        x, y = sx + i * h, sy + j * h
        a, b = i - i0, j - j0
        d = float(euclid[a, b])
        kg = int(jkg[a, b]) if d > 1e-12 else int(kg_centre[k])
        here = [bool(kernel.free_at(*geo, mask, q, a, b, x, y)) for q in range(n)]
        turn = _way(here, k, kg)
    end_turn = _way(at_goal, kg, k_end) if goal_heading is not None else None
    search_s = time.perf_counter() - t0
    # (point, slice) steps: the lattice's, then the turn to the goal's direction, the goal, its heading
    steps = [((sx + i * h, sy + j * h), k) for i, j, k in chain.tolist()]
    steps += [(steps[-1][0], k) for k in turn[1:]]
    steps.append(((gx, gy), turn[-1]))
    if end_turn is not None:
        steps += [((gx, gy), k) for k in end_turn[1:]]
    motions, length, turned = _motions(steps, s_theta, goal_heading, slices.k_count)
    return motions, (length, turned), expanded, search_s


def _way(free: list[bool], k0: int, k1: int) -> list[int] | None:
    """The slices a turn from slice k0 to k1 passes, the shorter way among those free (``free[k]``: the
    point is free in slice k), or None."""
    n = len(free)
    for steps, sign in sorted([((k1 - k0) % n, 1), ((k0 - k1) % n, -1)]):
        way = [(k0 + sign * i) % n for i in range(steps + 1)]
        if all(free[k] for k in way):
            return way
    return None


KNIGHT_RATIO = 1.0 / math.cos(math.atan(0.5) / 2)
"""The most a path of 16-neighbour grid moves is longer than the straight line it follows (1.0275...)."""


def _grid_distances(free: np.ndarray, goal: tuple[float, float], h: float) -> np.ndarray:
    """Distances [m] from each grid point to the goal through the grid points free in some slice (8
    neighbours, Dijkstra), scaled to stay under the straight-line geodesic (8-neighbour paths are at most
    1.0824 times longer) and less one diagonal for the off-grid goal; inf where the grid does not reach.
    The search's heuristic: where the grid cannot follow a way the lattice can (a gap between grid points)
    it may overestimate and cost optimality, never a path (the search re-opens nodes)."""
    from planner._lattice_kernel import grid_distances

    ga, gb = goal
    seeds = [
        (a, b, h * math.hypot(a - ga, b - gb))
        for a in (math.floor(ga), math.ceil(ga))
        for b in (math.floor(gb), math.ceil(gb))
    ]
    moves = [
        (da, db, h * math.hypot(da, db))
        for da in (-2, -1, 0, 1, 2)
        for db in (-2, -1, 0, 1, 2)
        if (da or db) and math.gcd(da, db) == 1
    ]
    dist = grid_distances(
        free,
        np.array([a for a, _, _ in seeds], np.int64),
        np.array([b for _, b, _ in seeds], np.int64),
        np.array([d for _, _, d in seeds]),
        np.array([a for a, _, _ in moves], np.int64),
        np.array([b for _, b, _ in moves], np.int64),
        np.array([w for _, _, w in moves]),
    )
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
