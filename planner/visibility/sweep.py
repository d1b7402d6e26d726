"""Method 2 of the lecture: Lee's rotational plane sweep (Lee 1978; de Berg et al. 2008, ch. 15), per
vertex an angular sort and a sorted array of the edges the sweep ray crosses: O(n^2 log n) for the sorts
and searches, plus a shift of the active edges at each insertion and removal (a memory move of k entries
for k edges on the ray).

The preparation of each vertex (sort, rays, wedge tests, the near-degenerate filter) is vectorised here;
the sequential loop over its targets runs compiled (:mod:`planner.visibility._sweep_kernel`); the targets
the loop cannot decide beyond a margin go, all of a vertex's at once, to the segment predicate naive uses."""

from __future__ import annotations

import math

import numpy as np

from planner import compiled
from planner.tolerance import REL_TOL
from planner.visibility.boundary import Boundary
from planner.visibility.predicates import _blocked_all_edges, _in_obstacle_wedge


def sweep_edges(bd: Boundary) -> tuple[np.ndarray, np.ndarray]:
    """Method 2: Lee's rotational sweep from every node."""
    sweeper = _Sweep(bd)
    edges = []
    for p in range(len(bd.nodes)):
        for w in sweeper.visible_from(p):
            if w > p:
                edges.append((p, w))
    return np.arange(len(bd.nodes)), np.array(edges, np.int64).reshape(-1, 2)


class _Sweep:
    """Lee's rotational plane sweep over the boundary (de Berg et al. 2008, algorithm VISIBLEVERTICES).

    The sweep ray turns counter-clockwise around p; ``active`` holds the boundary edges that cross the
    current ray, sorted by the distance of the crossing from p. Edges never cross each other (they are
    edges of a valid polygonal region), so the order holds as the ray turns and a binary search keeps it.
    """

    NEAR = 1e3
    """Decisions within this many length tolerances of a degenerate case go to the shared predicate [-]."""

    def __init__(self, bd: Boundary) -> None:
        self.bd = bd
        self.eps = bd.eps
        self.nodes = bd.nodes.tolist()
        n = len(bd.nodes)
        # edges as (node_a, node_b); incident edges per node; occurrences (wedges) per node
        self.ea = bd.node_of.tolist()
        if bd.size:
            b_node = {tuple(pt): i for i, pt in enumerate(self.nodes)}
            self.eb = [b_node[tuple(pt)] for pt in bd.B.tolist()]
        else:
            self.eb = []
        self.incident: list[list[int]] = [[] for _ in range(n)]
        for e, (a, b) in enumerate(zip(self.ea, self.eb, strict=True)):
            self.incident[a].append(e)
            self.incident[b].append(e)
        self.occ: list[list[int]] = [[] for _ in range(n)]
        for k, a in enumerate(self.ea):
            self.occ[a].append(k)
        # the same as arrays for the compiled loop: coordinates, edge ends, incident edges (CSR, in order)
        self.nx = np.ascontiguousarray(bd.nodes[:, 0], np.float64)
        self.ny = np.ascontiguousarray(bd.nodes[:, 1], np.float64)
        self.ea_a = np.array(self.ea, np.int64)
        self.eb_a = np.array(self.eb, np.int64)
        self.inc_ptr = np.cumsum([0] + [len(es) for es in self.incident]).astype(np.int64)
        self.inc_idx = np.array([e for es in self.incident for e in es], np.int64)

    # ---- geometry helpers on Python floats (the sweep is sequential by nature)

    def _ray_distance(self, e: int, px: float, py: float, dx: float, dy: float) -> float:
        """Distance from p along unit direction d to edge e's supporting line (inf if parallel)."""
        ax, ay = self.nodes[self.ea[e]]
        bx, by = self.nodes[self.eb[e]]
        ex, ey = bx - ax, by - ay
        den = dx * ey - dy * ex
        if den == 0.0:
            return min(math.hypot(ax - px, ay - py), math.hypot(bx - px, by - py))
        return ((ax - px) * ey - (ay - py) * ex) / den

    def _wedges(self, p: int, others: np.ndarray, vx: np.ndarray, vy: np.ndarray) -> np.ndarray:
        """For each target ``others[i]`` (at ``(vx, vy)[i]`` from p): whether the segment p-w leaves p into
        an obstacle wedge of p, or arrives at w from inside one of w's (the shared wedge test, element-wise
        over all targets at once: the same floating-point operations as one target at a time)."""
        bd = self.bd
        out = np.zeros(len(others), bool)
        for k in self.occ[p]:
            out |= _in_obstacle_wedge(bd.A[k], bd.C[k], bd.B[k], vx, vy, REL_TOL)
        at = np.full(len(self.nodes), -1)
        at[others] = np.arange(len(others))
        target = at[bd.node_of]  # each corner occurrence's target index, -1 for p's own
        ks = np.flatnonzero(target >= 0)
        i = target[ks]
        back = _in_obstacle_wedge(bd.A[ks], bd.C[ks], bd.B[ks], -vx[i], -vy[i], REL_TOL)
        out[i[back]] = True
        return out

    def visible_from(self, p: int) -> list[int]:
        bd, eps = self.bd, self.eps
        px, py = self.nodes[p]
        n = len(self.nodes)
        if n < 2:
            return []
        others = np.delete(np.arange(n), p)
        vx = bd.nodes[others, 0] - px
        vy = bd.nodes[others, 1] - py
        dist = np.hypot(vx, vy)
        keep = dist > eps
        others, vx, vy, dist = others[keep], vx[keep], vy[keep], dist[keep]
        ang = np.arctan2(vy, vx)
        ang = np.where(ang < 0, ang + 2 * math.pi, ang)
        # the initial ray uses the tolerance (see _initial_active): points on it must come first
        ang[(np.abs(vy) <= eps) & (vx > 0)] = 0.0
        order = np.argsort(ang, kind="stable")
        others, vx, vy, dist, ang = others[order], vx[order], vy[order], dist[order], ang[order]
        # directions collinear within the tolerance form one ray, visited nearest first
        ux, uy = vx / dist, vy / dist
        new_ray = np.ones(len(ux), bool)
        new_ray[1:] = (np.abs(ux[1:] * uy[:-1] - uy[1:] * ux[:-1]) > REL_TOL) | (
            ux[1:] * ux[:-1] + uy[1:] * uy[:-1] <= 0
        )
        group = np.cumsum(new_ray)
        order = np.lexsort((dist, group))
        others, vx, vy, dist, ang, group = (
            others[order],
            vx[order],
            vy[order],
            dist[order],
            ang[order],
            group[order],
        )
        # Insertion and removal follow the visit order, never a second tolerance test: an edge whose ends
        # lie on different rays enters the active list at the end visited first and leaves it at the
        # other (the other way round for an edge across the initial ray). Deciding each end by its own
        # side test can insert an edge at one end and keep it at the other when one end is within the
        # tolerance of the ray through the other but not vice versa (a stale edge then hides everything).
        rank = np.full(n, -1)
        rank[others] = np.arange(len(others))
        ray = np.full(n, -1)
        ray[others] = group
        angle = np.zeros(n)
        angle[others] = ang
        first, second, across = self._roles(p, rank, ray, angle)
        near = self._near_degenerate(others, ang, dist)
        walled = self._wedges(p, others, vx, vy)
        active = sorted(
            np.flatnonzero(across).tolist(), key=lambda e: self._ray_distance(e, px, py, 1.0, 0.0)
        )  # the edges across the initial ray (+x), nearest first
        same_ray = np.zeros(len(others), bool)
        same_ray[1:] = group[1:] == group[:-1]
        status = _kernel()(
            px,
            py,
            others,
            vx,
            vy,
            dist,
            walled,
            same_ray | near,
            self.nx,
            self.ny,
            self.ea_a,
            self.eb_a,
            self.inc_ptr,
            self.inc_idx,
            first,
            second,
            across,
            np.array(active, np.int64),
            eps,
            self.NEAR * eps,
        )
        ask = np.flatnonzero(status == _EXACT)
        if len(ask):
            # behind another vertex on its ray, or a comparison within the margin of a degenerate case:
            # the shared segment predicate decides, exactly as for naive (all such targets of p at once)
            Q = bd.nodes[others[ask]]
            blocked = _blocked_all_edges(bd, np.broadcast_to(bd.nodes[p], Q.shape), Q)
            status[ask] = np.where(blocked, _HIDDEN, _SEEN)
        return others[status == _SEEN].tolist()

    def _near_degenerate(self, others: np.ndarray, ang: np.ndarray, dist: np.ndarray) -> np.ndarray:
        """Whether each target w has another vertex within ``NEAR * eps`` of the segment from p to w.

        For them the sweep's angular order and the segment predicate's length tolerance may disagree
        (a vertex can be on the segment within eps and still on a ray of its own), so the sweep hands
        them to the shared predicate (a floating-point filter, as in adaptive geometric predicates).
        A vertex u is within m of the segment only if its angle from w is at most about m / |pu|, so
        each w looks at the vertices in an angular window of m / (closest vertex distance).
        """
        m = self.NEAR * self.eps
        flagged = np.zeros(len(others), bool)
        if len(others) < 2:
            return flagged
        order = np.argsort(ang, kind="stable")
        sa, sd = ang[order], dist[order]
        width = min(math.pi, 1.01 * m / max(float(sd.min()), m))
        ext = np.concatenate([sa - 2 * math.pi, sa, sa + 2 * math.pi])
        n = len(sa)
        lo = np.searchsorted(ext, sa - width, "left")
        hi = np.searchsorted(ext, sa + width, "right")
        crowded = np.flatnonzero(hi - lo > 1)
        if not len(crowded):
            return flagged
        # every (w, u) pair of a crowded window at once: i the position of w, ks that of u (mod n)
        count = hi[crowded] - lo[crowded]
        i = np.repeat(crowded, count)
        start = np.repeat(lo[crowded] - np.cumsum(count) + count, count)
        ks = (start + np.arange(len(i))) % n
        own = ks != i
        i, ks = i[own], ks[own]
        # perpendicular distance of each u from the line p-w, and whether it lies before w's end
        off = sd[ks] * np.abs(np.sin(sa[ks] - sa[i]))
        along = sd[ks] * np.cos(sa[ks] - sa[i])
        hit = i[(off <= m) & (along <= sd[i] + m) & (along >= -m)]
        flagged[order[hit]] = True
        return flagged

    def _roles(self, p: int, rank: np.ndarray, ray: np.ndarray, angle: np.ndarray):
        """Each edge as the sweep from p meets it: its first and second end in sweep order (-1 for an edge
        the sweep never crosses: incident to p, or along one ray) and whether it lies across the initial
        ray."""
        a, b = self.ea_a, self.eb_a
        valid = (a != p) & (b != p) & (rank[a] >= 0) & (rank[b] >= 0) & (ray[a] != ray[b])
        a_first = rank[a] < rank[b]
        first = np.where(valid, np.where(a_first, a, b), -1)
        second = np.where(valid, np.where(a_first, b, a), -1)
        # an edge subtends less than half a turn from p: a wider angle between the ends in sweep order
        # means it spans the initial ray
        across = valid & (angle[np.maximum(second, 0)] - angle[np.maximum(first, 0)] > math.pi)
        return first, second, across


_HIDDEN, _SEEN, _EXACT = 0, 1, 2
"""A target's status after the sweep from one vertex: hidden, seen, or left to the exact predicate."""


def _kernel():
    """The sweep's loop over the targets of one vertex (compiled by numba on first use, and cached)."""
    from planner.visibility._sweep_kernel import sweep_one

    compiled.announce("planner.visibility._sweep_kernel", "the rotational sweep")
    return sweep_one
