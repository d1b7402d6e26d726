"""Method 2 of the lecture: Lee's rotational plane sweep (Lee 1978; de Berg et al. 2008, ch. 15), per
vertex an angular sort and a sorted list of the edges the sweep ray crosses: O(n^2 log n)."""

from __future__ import annotations

import math

import numpy as np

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
        k = np.flatnonzero(target >= 0)
        i = target[k]
        back = _in_obstacle_wedge(bd.A[k], bd.C[k], bd.B[k], -vx[i], -vy[i], REL_TOL)
        out[i[back]] = True
        return out

    def visible_from(self, p: int) -> list[int]:
        bd, eps = self.bd, self.eps
        px, py = self.nodes[p]
        n = len(self.nodes)
        if n < 2:
            return []
        others = np.array([i for i in range(n) if i != p])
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
        ray_l = ray.tolist()
        roles = self._roles(p, rank.tolist(), ray_l, angle.tolist())
        near = self._near_degenerate(others, ang, dist)
        walled = self._wedges(p, others, vx, vy).tolist()
        active = sorted(
            (e for e, role in enumerate(roles) if role is not None and role[2]),
            key=lambda e: self._ray_distance(e, px, py, 1.0, 0.0),
        )  # the edges across the initial ray (+x), nearest first
        visible = []
        prev_w = -1
        margin = self.NEAR * eps
        for w, wx, wy, dw, wall in zip(
            others.tolist(), vx.tolist(), vy.tolist(), dist.tolist(), walled, strict=True
        ):
            ux, uy = wx / dw, wy / dw
            if wall:
                vis = False
            elif (
                (prev_w >= 0 and ray_l[prev_w] == ray_l[w])
                or w in near
                or (active and abs(self._ray_distance(active[0], px, py, ux, uy) - dw) <= margin)
            ):
                # behind another vertex on its ray, or a comparison within the margin of a degenerate
                # case: the shared segment predicate decides, exactly as for naive
                vis = not bool(_blocked_all_edges(bd, bd.nodes[p][None], bd.nodes[w][None])[0])
            else:
                vis = not (active and self._ray_distance(active[0], px, py, ux, uy) < dw - eps)
            if vis:
                visible.append(w)
            self._update(active, w, px, py, ux, uy, dw, roles)
            prev_w = w
        return visible

    def _near_degenerate(self, others: np.ndarray, ang: np.ndarray, dist: np.ndarray) -> set[int]:
        """Targets w with another vertex within ``NEAR * eps`` of the segment from p to w.

        For them the sweep's angular order and the segment predicate's length tolerance may disagree
        (a vertex can be on the segment within eps and still on a ray of its own), so the sweep hands
        them to the shared predicate (a floating-point filter, as in adaptive geometric predicates).
        A vertex u is within m of the segment only if its angle from w is at most about m / |pu|, so
        each w looks at the vertices in an angular window of m / (closest vertex distance).
        """
        m = self.NEAR * self.eps
        if len(others) < 2:
            return set()
        order = np.argsort(ang, kind="stable")
        sa, so, sd = ang[order], others[order], dist[order]
        width = min(math.pi, 1.01 * m / max(float(sd.min()), m))
        ext = np.concatenate([sa - 2 * math.pi, sa, sa + 2 * math.pi])
        lo = np.searchsorted(ext, sa - width, "left")
        hi = np.searchsorted(ext, sa + width, "right")
        flagged = set()
        n = len(sa)
        for i in np.flatnonzero(hi - lo > 1).tolist():
            ks = np.arange(lo[i], hi[i]) % n
            ks = ks[ks != i]
            # perpendicular distance of each u from the line p-w, and whether it lies before w's end
            off = sd[ks] * np.abs(np.sin(sa[ks] - sa[i]))
            along = sd[ks] * np.cos(sa[ks] - sa[i])
            if np.any((off <= m) & (along <= sd[i] + m) & (along >= -m)):
                flagged.add(int(so[i]))
        return flagged

    def _roles(self, p: int, rank, ray, angle) -> list[tuple[int, int, bool] | None]:
        """Each edge as the sweep from p meets it: (first end, second end, across the initial ray), or None
        for an edge the sweep never crosses (incident to p, or along one ray)."""
        roles: list[tuple[int, int, bool] | None] = []
        for a, b in zip(self.ea, self.eb, strict=True):
            if a == p or b == p or rank[a] < 0 or rank[b] < 0 or ray[a] == ray[b]:
                roles.append(None)
                continue
            lo, hi = (a, b) if rank[a] < rank[b] else (b, a)
            # an edge subtends less than half a turn from p: a wider angle between the ends in sweep order
            # means it spans the initial ray
            roles.append((lo, hi, angle[hi] - angle[lo] > math.pi))
        return roles

    def _update(self, active, w, px, py, ux, uy, dw, roles) -> None:
        """At vertex w: drop the edges that end at w in sweep order, insert those that start there."""
        inserts = []
        for e in self.incident[w]:
            if roles[e] is None:
                continue
            first, second, across = roles[e]
            if (w == first) != across:  # the edge starts at w
                if e not in active:
                    inserts.append((e, second if w == first else first))
            elif e in active:
                active.remove(e)
        for e, o in inserts:
            self._insert(active, e, o, w, px, py, ux, uy, dw)

    def _insert(self, active, e, o, w, px, py, ux, uy, dw) -> None:
        lo, hi = 0, len(active)
        ox, oy = self.nodes[o]
        wx, wy = self.nodes[w]
        while lo < hi:
            mid = (lo + hi) // 2
            f = active[mid]
            t = self._ray_distance(f, px, py, ux, uy)
            if t < dw - self.eps:
                lo = mid + 1
            elif t > dw + self.eps:
                hi = mid
            else:
                # both meet the ray at w: the one turning towards p is closer just after the ray
                fa, fb = self.ea[f], self.eb[f]
                fo = fb if fa == w else fa
                fx, fy = self.nodes[fo]
                s_new = (ox - wx) * (fy - wy) - (oy - wy) * (fx - wx)
                s_p = (ox - wx) * (py - wy) - (oy - wy) * (px - wx)
                # f is farther than the new edge iff f's other end lies on the far side of the new edge
                if (s_new > 0) != (s_p > 0):
                    hi = mid
                else:
                    lo = mid + 1
        active.insert(lo, e)
