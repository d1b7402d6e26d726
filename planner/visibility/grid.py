"""A uniform grid over the boundary edges, marched segment by segment (Amanatides & Woo 1987): each
segment stops at its first blocking edge. Expected O(cells crossed + edges met) per segment."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from planner.visibility.boundary import Boundary
from planner.visibility.predicates import _blocked_pairs, _near_pairs, _pack_segments


@dataclass(frozen=True)
class EdgeGrid:
    """Boundary edges bucketed into square cells by their (slightly padded) bounding boxes."""

    x0: float
    y0: float
    h: float
    nx: int
    ny: int
    start: np.ndarray
    items: np.ndarray
    MAX_STEPS: ClassVar[int] = 16
    """Most cells a segment walks between two batched tests [-]."""
    TAIL_PAIRS: ClassVar[int] = 1 << 14
    """Below this many (segment, edge) pairs the march hands over to one all-edges test [-]."""
    COMPILED_FROM: ClassVar[int] = 1 << 22
    """:meth:`near` runs compiled (:mod:`planner.visibility._near_kernel`) from this many segments times
    edges [-]."""

    @classmethod
    def build(cls, bd: Boundary, cells_per_edge: float = 2.0, reach: float = 0.0) -> EdgeGrid:
        """``reach``: each edge is also listed in every cell within that distance of it [m] (for
        :meth:`near`)."""
        pts = np.vstack([bd.A, bd.B]) if bd.size else np.zeros((1, 2))
        lo = pts.min(axis=0)
        hi = pts.max(axis=0)
        span = max(float(np.max(hi - lo)), bd.eps * 1e3)
        side = max(1, int(math.sqrt(max(bd.size, 1) * cells_per_edge)))
        h = span / side * (1 + 1e-9)
        pad = span * 1e-7 + reach
        x0, y0 = lo[0] - pad, lo[1] - pad
        nx = int((hi[0] - x0 + pad) / h) + 1
        ny = int((hi[1] - y0 + pad) / h) + 1
        if not bd.size:
            return cls(x0, y0, h, nx, ny, np.zeros(nx * ny + 1, np.int64), np.zeros(0, np.int64))
        ex0 = np.floor((np.minimum(bd.A[:, 0], bd.B[:, 0]) - pad - x0) / h).astype(np.int64).clip(0, nx - 1)
        ex1 = np.floor((np.maximum(bd.A[:, 0], bd.B[:, 0]) + pad - x0) / h).astype(np.int64).clip(0, nx - 1)
        ey0 = np.floor((np.minimum(bd.A[:, 1], bd.B[:, 1]) - pad - y0) / h).astype(np.int64).clip(0, ny - 1)
        ey1 = np.floor((np.maximum(bd.A[:, 1], bd.B[:, 1]) + pad - y0) / h).astype(np.int64).clip(0, ny - 1)
        cells, owners = [], []
        for k in range(bd.size):
            xs = np.arange(ex0[k], ex1[k] + 1)
            ys = np.arange(ey0[k], ey1[k] + 1)
            c = (xs[:, None] * ny + ys[None, :]).ravel()
            cells.append(c)
            owners.append(np.full(len(c), k))
        cell = np.concatenate(cells)
        owner = np.concatenate(owners)
        order = np.argsort(cell, kind="stable")
        counts = np.bincount(cell, minlength=nx * ny)
        start = np.concatenate([[0], np.cumsum(counts)])
        return cls(x0, y0, h, nx, ny, start, owner[order])

    def _gather(self, seg: np.ndarray, cell: np.ndarray):
        """(segment, edge) pairs for segments in cells, and the per-(segment, cell) counts."""
        s = self.start[cell]
        cnt = self.start[cell + 1] - s
        total = int(cnt.sum())
        if total == 0:
            return seg[:0], self.items[:0], cnt
        rep = np.repeat(seg, cnt)
        offs = np.repeat(s - np.concatenate([[0], np.cumsum(cnt)[:-1]]), cnt)
        return rep, self.items[offs + np.arange(total)], cnt

    def near(
        self, bd: Boundary, P: np.ndarray, Q: np.ndarray, within: float, skip: np.ndarray | None = None
    ) -> np.ndarray:
        """For each segment P[i] -> Q[i]: does any boundary edge come closer than ``within``? Exact float64
        segment-to-segment distances (after a float32 band filter); the grid must be built with
        ``reach >= within``. ``skip[i]`` (optional, edge ids, -1 for none) names edges known to be far enough
        from segment i."""
        if len(P) and bd.size and len(P) * bd.size >= self.COMPILED_FROM:
            from planner.compiled import announce
            from planner.visibility import _near_kernel

            announce(_near_kernel.__name__, "the edge grid's clearance test")
            none = np.empty((len(P), 0), np.int64)
            return _near_kernel.near(
                np.ascontiguousarray(P, float),
                np.ascontiguousarray(Q, float),
                np.ascontiguousarray(bd.A, float),
                np.ascontiguousarray(bd.B, float),
                self.start,
                self.items,
                self.x0,
                self.y0,
                self.h,
                self.nx,
                self.ny,
                float(within),
                none if skip is None else np.ascontiguousarray(skip, np.int64),
            )
        return self.near_arrays(bd, P, Q, within, skip)

    def near_arrays(
        self, bd: Boundary, P: np.ndarray, Q: np.ndarray, within: float, skip: np.ndarray | None = None
    ) -> np.ndarray:
        """:meth:`near` in vectorised numpy, the march below (the same answers; the compiled kernel runs
        the large queries)."""
        S = _pack_segments(P, Q, bd.eps + within, bd.extent)

        def pairs(seg, edge, side):
            return _near_pairs(S, bd.packed, seg, edge, within, side, skip)

        return self._march(bd, P, Q, S, pairs)

    def blocked(
        self, bd: Boundary, P: np.ndarray, Q: np.ndarray, skip: np.ndarray | None = None
    ) -> np.ndarray:
        """For each segment P[i] -> Q[i]: is it blocked by any boundary edge?

        ``skip[i]`` (optional, two edge ids per segment) names edges that cannot block segment i and need
        no test: for a bitangent candidate, the edges leaving its two end corners.

        All segments advance through the grid together, one cell per round (Amanatides & Woo 1987,
        vectorised); a segment leaves the march at its first blocking edge or at its last cell.
        """
        S = _pack_segments(P, Q, bd.eps, bd.extent)
        Ed = bd.packed

        def pairs(seg, edge, side):
            return _blocked_pairs(S, Ed, seg, edge, bd.eps, side, skip)

        return self._march(bd, P, Q, S, pairs)

    def _march(self, bd: Boundary, P: np.ndarray, Q: np.ndarray, S, pairs) -> np.ndarray:
        """Every segment's cells, in rounds, until ``pairs(seg, edge, side)`` finds a hit or it ends."""
        n = len(P)
        out = np.zeros(n, bool)
        if n == 0 or bd.size == 0:
            return out
        h, x0, y0, nx, ny = self.h, self.x0, self.y0, self.nx, self.ny
        fx = (P[:, 0] - x0) / h
        fy = (P[:, 1] - y0) / h
        gx = (Q[:, 0] - x0) / h
        gy = (Q[:, 1] - y0) / h
        ix = np.floor(fx).astype(np.int64).clip(0, nx - 1)
        iy = np.floor(fy).astype(np.int64).clip(0, ny - 1)
        jx = np.floor(gx).astype(np.int64).clip(0, nx - 1)
        jy = np.floor(gy).astype(np.int64).clip(0, ny - 1)
        dx = gx - fx
        dy = gy - fy
        sx = np.where(dx > 0, 1, -1)
        sy = np.where(dy > 0, 1, -1)
        with np.errstate(divide="ignore", invalid="ignore"):
            tdx = np.where(dx != 0, 1.0 / np.abs(dx), np.inf)
            tdy = np.where(dy != 0, 1.0 / np.abs(dy), np.inf)
            tmx = np.where(dx > 0, (ix + 1 - fx) * tdx, np.where(dx < 0, (fx - ix) * tdx, np.inf))
            tmy = np.where(dy > 0, (iy + 1 - fy) * tdy, np.where(dy < 0, (fy - iy) * tdy, np.inf))

        def test(seg, cell):
            rep, edge, cnt = self._gather(seg, cell)
            if not len(rep):
                return
            side = np.repeat(S[1][seg], cnt, axis=0)  # runs, not a random gather
            out[rep[pairs(rep, edge, side)]] = True

        def finish(segs):
            # a few segments left: one vectorised test against every edge beats many small rounds
            m = bd.size
            rep = np.repeat(segs, m)
            edge = np.tile(np.arange(m), len(segs))
            out[segs] = pairs(rep, edge, None).reshape(len(segs), m).any(axis=1)

        idx = np.arange(n)
        if n * bd.size <= self.TAIL_PAIRS:
            finish(idx)
            return out
        test(idx, jx * ny + jy)  # the last cell first: the far end is where floor() and stepping may disagree
        alive = idx[~out]
        ix, iy, tmx, tmy = ix[alive], iy[alive], tmx[alive], tmy[alive]
        steps = 1
        for _ in range(nx + ny + 2):
            if not len(alive):
                break
            if len(alive) * bd.size <= self.TAIL_PAIRS:
                finish(alive)
                break
            # walk every live segment `steps` cells, then test all the cells walked in one batch
            segs, cells = [], []
            walking = alive
            for _ in range(steps):
                if not len(walking):
                    break
                segs.append(walking)
                cells.append(ix * ny + iy)
                done = ((ix == jx[walking]) & (iy == jy[walking])) | (np.minimum(tmx, tmy) > 1.0)
                keep = ~done
                walking, ix, iy, tmx, tmy = walking[keep], ix[keep], iy[keep], tmx[keep], tmy[keep]
                stepx = tmx < tmy
                # np.minimum/np.maximum: ndarray.clip's Python wrapper costs more than the work here
                ix = np.minimum(np.maximum(np.where(stepx, ix + sx[walking], ix), 0), nx - 1)
                iy = np.minimum(np.maximum(np.where(stepx, iy, iy + sy[walking]), 0), ny - 1)
                tmx = np.where(stepx, tmx + tdx[walking], tmx)
                tmy = np.where(stepx, tmy, tmy + tdy[walking])
            test(np.concatenate(segs), np.concatenate(cells))
            keep = ~out[walking]
            alive, ix, iy, tmx, tmy = walking[keep], ix[keep], iy[keep], tmx[keep], tmy[keep]
            # while many segments live, one cell a round wastes least; the sparse tail is batched
            steps = 1 if len(alive) > 2048 else min(2 * steps, self.MAX_STEPS)
        return out


# --------------------------------------------------------------------------------------------------
# the graph
