"""The footprint planner's lattice search compiled by numba (``cache=True``: compiled once per machine, in
``__pycache__``). :mod:`planner.rotation` prepares the arrays and imports this module when a plan needs the
lattice, so a plan the disc bounds decide never loads numba.

Two exact tests against a slice's free set, asked only where the search goes (the collision mask is filled
lazily, a lattice point in a slice the first time the search asks for it):

- *point*: is (x, y) in the closed free set? The even-odd count of the boundary's edges that the ray to +x
  crosses before the next cell no edge touches, whose answer is known;
- *segment*: does the closed free set cover the segment between two of its points? Yes when no edge of the
  boundary meets the segment, no when one crosses it properly.

The boundary's edges are filed in a grid of cells over the scene's bounds (an edge in every cell its
bounding box, widened a hair, touches), so a test reads only the edges near it, and a cell no edge touches
is wholly free or wholly not (:func:`cell_status`, by counting, without a sign). Signs of orientations are
taken only when certain: beyond three times Shewchuk's forward error bound. Where a sign is not certain (a
point on or a hair from an edge, a drive along one) the test asks shapely, the authority, through
``numba.objmode`` (:func:`point_exact`, :func:`segment_exact`): so every answer is the one
``shapely.intersects_xy`` and ``covers`` give, and the search is the former Python search's, node for node:
its floating-point operations are the same, its heap orders entries by the same keys (any heap pops unique
keys in one order), and the values CPython computes differently from LLVM's libm (``math.hypot``,
``math.atan2``) come in as arrays CPython computed. The search keeps its nodes' costs in pages of 8 x 8
points of a slice, made when it first reaches one, so memory follows the nodes reached.

Its queue is a bucket queue in front of a 4-ary heap (the 716 k-node bench search pushes 2.7 M entries, and
a heap of them all grew to 1.38 M entries, 33 MB): the heap holds the entries of the current bucket, a
span of keys ``width`` wide, and any key below it (a heuristic that is not consistent gives those); an
entry beyond waits unsorted in its bucket's chunks until the heap runs dry and its bucket comes up. The
buckets' keys are ordered (the bucket is the floor of a rounded quotient, monotone in the key), so the
pops are the heap's own, in the same order. An entry whose node a cheaper way has reached since it was
filed is dropped when its bucket comes up, not pushed (the search would pop it and pass it by: 45 % of the
bench search's pops were such). The last bucket is an overflow for keys beyond the others: when only it is
left, its entries are filed again from its least key on.

Written for numba's reference counts: a helper inlined into the search that takes arrays and calls a
function compiled apart, or returns an array, costs an atomic increment and decrement of each array's count
at every call (perf found those half of the 716 k-node bench search's time). So the mask's check is written
out where the search and :func:`any_free` read it (:func:`point_free`, compiled apart, is called directly
when the mask does not know), and the search grows its heap and its store itself (:func:`_grown`,
:func:`_grown_store`) instead of taking them back from :func:`_push` and :func:`_keep`. What counts remain
(an inlined helper with a loop, whose increment and decrement the pruning pass cannot pair) the search
avoids by reading every array through a :func:`_borrow`-ed view, which has no count to change: the arrays
it owns are kept alive to its end by :func:`_alive`.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba.core import cgutils, types
from numba.extending import intrinsic


@intrinsic
def _borrow(typingctx, arr):
    """A view of array ``arr`` with no reference count of its own (a NULL meminfo, so numba's increments
    and decrements of it are a test and a return): valid only while the caller keeps ``arr`` alive, and
    never to be returned to Python (it would not own its data)."""
    if not isinstance(arr, types.Array):
        return None

    def codegen(context, builder, sig, args):
        src = context.make_array(arr)(context, builder, value=args[0])
        view = context.make_array(arr)(context, builder)
        view.meminfo = cgutils.get_null_value(view.meminfo.type)
        view.parent = cgutils.get_null_value(view.parent.type)
        view.nitems, view.itemsize, view.data = src.nitems, src.itemsize, src.data
        view.shape, view.strides = src.shape, src.strides
        return view._getvalue()

    return arr(arr), codegen


UNKNOWN = -1
UNSURE = -2
ERR = 1e-15
"""Relative bound on an orientation's rounding error (Shewchuk's ccwerrboundA is 3.3e-16)."""

_ACTIVE: list = []
"""The free sets of the slices being searched, for the exact tests (set by :func:`planner.rotation.asking`,
one block at a time)."""


def point_exact(k: int, x: float, y: float) -> int:
    """shapely's answer: 1 if slice k's free set holds (x, y)."""
    import shapely

    return int(bool(shapely.intersects_xy(_ACTIVE[k], x, y)))


def segment_exact(k: int, ax: float, ay: float, bx: float, by: float) -> int:
    """shapely's answer: 1 if slice k's free set covers the segment from (ax, ay) to (bx, by)."""
    from shapely.geometry import LineString

    return int(bool(_ACTIVE[k].covers(LineString([(ax, ay), (bx, by)]))))


@numba.njit(cache=True, inline="always")
def orient(ax, ay, bx, by, cx, cy):
    """+1 when c is certainly left of a->b, -1 certainly right, 0 when the sign is not certain."""
    dl = (bx - ax) * (cy - ay)
    dr = (by - ay) * (cx - ax)
    det = dl - dr
    bound = ERR * (abs(dl) + abs(dr))
    if det > bound:
        return 1
    if det < -bound:
        return -1
    return 0


@numba.njit(cache=True)
def file_edges(edges, estart, x0, y0, cell, cols, rows, reach):
    """The edges (rows x1, y1, x2, y2; slice k's from ``estart[k]``) filed by cell, each in the cells within
    ``reach`` of its box (widened a hair): (the first column of each edge's cells; per slice and cell, where
    its edges start in ``filed``; ``filed``)."""
    n = estart.size - 1
    m = edges.shape[0]
    ncell = cols * rows
    c0 = np.empty(m, np.int32)
    r0 = np.empty(m, np.int32)
    c1 = np.empty(m, np.int32)
    r1 = np.empty(m, np.int32)
    counts = np.zeros(n * ncell + 1, np.int64)
    for k in range(n):
        for e in range(estart[k], estart[k + 1]):
            lo_x, hi_x = min(edges[e, 0], edges[e, 2]), max(edges[e, 0], edges[e, 2])
            lo_y, hi_y = min(edges[e, 1], edges[e, 3]), max(edges[e, 1], edges[e, 3])
            wx = 1e-9 * (abs(lo_x) + abs(hi_x) + cell) + reach
            wy = 1e-9 * (abs(lo_y) + abs(hi_y) + cell) + reach
            c0[e] = max(0, min(cols - 1, int(math.floor((lo_x - wx - x0) / cell))))
            c1[e] = max(0, min(cols - 1, int(math.floor((hi_x + wx - x0) / cell))))
            r0[e] = max(0, min(rows - 1, int(math.floor((lo_y - wy - y0) / cell))))
            r1[e] = max(0, min(rows - 1, int(math.floor((hi_y + wy - y0) / cell))))
            for r in range(r0[e], r1[e] + 1):
                for c in range(c0[e], c1[e] + 1):
                    counts[k * ncell + r * cols + c + 1] += 1
    starts = np.cumsum(counts)
    filed = np.empty(starts[-1], np.int32)
    fill = starts[:-1].copy()
    for k in range(n):
        for e in range(estart[k], estart[k + 1]):
            for r in range(r0[e], r1[e] + 1):
                for c in range(c0[e], c1[e] + 1):
                    at = k * ncell + r * cols + c
                    filed[fill[at]] = e
                    fill[at] += 1
    return c0, starts, filed


@numba.njit(cache=True, inline="always")
def _crossings(edges, first, starts, filed, grid, k, x, y, row, c_lo, c_hi):
    """The parity of the edges filed in cells c_lo..c_hi of the row that the ray from (x, y) to +x crosses
    (each edge once); UNSURE where a sign is not certain, 2 when (x, y) is on a horizontal or vertical
    edge (exact)."""
    x0, y0, cell, cols, rows = grid
    base = k * cols * rows + row * cols
    inside = 0
    for c in range(c_lo, c_hi + 1):
        for q in range(starts[base + c], starts[base + c + 1]):
            e = filed[q]
            if c != max(c_lo, first[e]):
                continue  # met already, in a cell to the left
            ax, ay, bx, by = edges[e, 0], edges[e, 1], edges[e, 2], edges[e, 3]
            if y < min(ay, by) or y > max(ay, by) or x > max(ax, bx):
                continue
            straddles = (ay > y) != (by > y)
            if x < min(ax, bx):
                inside ^= straddles
                continue
            if ay == by or ax == bx:
                return 2  # on a horizontal or vertical edge (its box holds the point)
            o = orient(ax, ay, bx, by, x, y)
            if o == 0:
                return UNSURE
            if straddles and (o > 0) == (by > ay):
                inside ^= 1
    return inside


@numba.njit(cache=True)
def cell_status(edges, first, starts, filed, status, grid):
    """Per slice, each cell no edge touches: wholly in (1) or out of (0) the free set. Along each row's
    centre line from the left (outside the bounds), the parity of the edges that straddle it, counted up
    to each empty cell: those edges lie in the non-empty cells before it (an edge crossing the line
    there is filed there), each once (in the first such cell it is filed in). Exact: no sign is taken."""
    x0, y0, cell, cols, rows = grid
    n = status.size // (cols * rows)
    for k in range(n):
        for r in range(rows):
            base = k * cols * rows + r * cols
            y = y0 + (r + 0.5) * cell
            parity = 0
            run = 0  # the first cell after the last empty one
            for c in range(cols):
                if starts[base + c] != starts[base + c + 1]:
                    continue
                for c2 in range(run, c):
                    for q in range(starts[base + c2], starts[base + c2 + 1]):
                        e = filed[q]
                        if c2 == max(run, first[e]):
                            parity ^= (edges[e, 1] > y) != (edges[e, 3] > y)
                status[base + c] = parity
                run = c + 1
    return status


@numba.njit(cache=True)
def point_free(edges, first, starts, filed, status, grid, k, x, y):
    """1 / 0: (x, y) in / not in slice k's closed free set (shapely's answer where unsure)."""
    x0, y0, cell, cols, rows = grid
    col = int(math.floor((x - x0) / cell))
    row = int(math.floor((y - y0) / cell))
    if col < 0 or row < 0 or col >= cols or row >= rows:
        return 0  # the free set lies within the scene's bounds, inside the cells
    at = k * cols * rows + row * cols + col
    empty = starts[at] == starts[at + 1]
    if empty and status[at] >= 0:
        return status[at]
    # the edges crossed on the way to the next empty cell of the row, whose answer is known
    end = col + 1
    base = k * cols * rows + row * cols
    while end < cols and (starts[base + end] != starts[base + end + 1] or status[base + end] < 0):
        end += 1
    v = _crossings(edges, first, starts, filed, grid, k, x, y, row, col, end - 1)
    if v == 2:
        v = 1
    elif v >= 0 and end < cols:
        v ^= status[base + end]
    if v == UNSURE:
        v = point_asked(k, x, y)
    if empty:
        status[at] = v
    return v


@numba.njit(cache=True)
def point_asked(k, x, y):
    """shapely's answer for a point :func:`point_free` was unsure of."""
    with numba.objmode(v="int64"):
        v = point_exact(k, x, y)
    return v


@numba.njit(cache=True, inline="always")
def segment_scan(edges, starts, filed, grid, seen, k, ax, ay, bx, by):
    """1 / 0: slice k's closed free set covers / does not cover the segment from a to b, a in the set;
    UNSURE where a sign is not (:func:`segment_asked` then asks shapely). Reads the edges filed in the
    cells the segment spans, column by column (the rows it spans in a column, widened a hair); ``seen``:
    per edge, the last test that read it (its last element counts the tests)."""
    x0, y0, cell, cols, rows = grid
    seen[-1] += 1
    tick = seen[-1]
    lx, hx = min(ax, bx), max(ax, bx)
    ly, hy = min(ay, by), max(ay, by)
    c_lo = max(0, int(math.floor((lx - x0) / cell)))
    c_hi = min(cols - 1, int(math.floor((hx - x0) / cell)))
    slope = (by - ay) / (bx - ax) if bx != ax else 0.0
    unsure = False
    for c in range(c_lo, c_hi + 1):
        if c_lo == c_hi:
            ya, yb = ly, hy
        else:
            # the segment's y where it enters and leaves the column
            xa = max(lx, x0 + c * cell)
            xb = min(hx, x0 + (c + 1) * cell)
            ya = ay + (xa - ax) * slope
            yb = ay + (xb - ax) * slope
            ya, yb = max(ly, min(ya, yb)), min(hy, max(ya, yb))
        w = 1e-9 * (abs(ya) + abs(yb) + cell)
        r_lo = max(0, int(math.floor((ya - w - y0) / cell)))
        r_hi = min(rows - 1, int(math.floor((yb + w - y0) / cell)))
        for r in range(r_lo, r_hi + 1):
            at = k * cols * rows + r * cols + c
            for q in range(starts[at], starts[at + 1]):
                e = filed[q]
                if seen[e] == tick:
                    continue
                seen[e] = tick
                px, py, qx, qy = edges[e, 0], edges[e, 1], edges[e, 2], edges[e, 3]
                if max(px, qx) < lx or min(px, qx) > hx or max(py, qy) < ly or min(py, qy) > hy:
                    continue
                o1 = orient(ax, ay, bx, by, px, py)
                o2 = orient(ax, ay, bx, by, qx, qy)
                if o1 != 0 and o1 == o2:
                    continue
                o3 = orient(px, py, qx, qy, ax, ay)
                o4 = orient(px, py, qx, qy, bx, by)
                if o3 != 0 and o3 == o4:
                    continue
                if o1 != 0 and o2 != 0 and o3 != 0 and o4 != 0:
                    return 0  # a proper crossing: the segment leaves the free set
                unsure = True
    return UNSURE if unsure else 1


@numba.njit(cache=True)
def segment_free(edges, starts, filed, grid, seen, k, ax, ay, bx, by):
    """:func:`segment_scan`, shapely asked where it is unsure (for the goal's join: one call a point)."""
    v = segment_scan(edges, starts, filed, grid, seen, k, ax, ay, bx, by)
    return segment_asked(k, ax, ay, bx, by) if v == UNSURE else v


@numba.njit(cache=True)
def segment_asked(k, ax, ay, bx, by):
    """shapely's answer for a segment :func:`segment_scan` was unsure of."""
    with numba.objmode(v="int64"):
        v = segment_exact(k, ax, ay, bx, by)
    return v


@numba.njit(cache=True, inline="always")
def free_at(edges, first, starts, filed, status, grid, mask, k, a, b, x, y):
    """The lattice point (a, b)'s membership of slice k, from the mask or tested now and kept."""
    v = mask[k, a, b]
    if v == UNKNOWN:
        v = point_free(edges, first, starts, filed, status, grid, k, x, y)
        mask[k, a, b] = v
    return v == 1


@numba.njit(cache=True, inline="always")
def _within(obstacles, near_starts, near_filed, reach, at, x, y):
    """Whether an edge of the obstacles filed in cell ``at`` (by :func:`file_edges` within ``reach``) lies
    nearer than ``reach`` to (x, y)."""
    r2 = reach * reach
    for q in range(near_starts[at], near_starts[at + 1]):
        e = near_filed[q]
        ax, ay, bx, by = obstacles[e, 0], obstacles[e, 1], obstacles[e, 2], obstacles[e, 3]
        dx, dy = bx - ax, by - ay
        l2 = dx * dx + dy * dy
        t = 0.0 if l2 == 0.0 else max(0.0, min(1.0, ((x - ax) * dx + (y - ay) * dy) / l2))
        ex, ey = x - (ax + t * dx), y - (ay + t * dy)
        if ex * ex + ey * ey < r2:
            return True
    return False


@numba.njit(cache=True)
def any_free(edges, first, starts, filed, status, grid, mask, sx, sy, h, i0, j0, near):
    """Per lattice point, whether some slice's free set holds it: known from its cell where some slice
    holds the whole cell free or every slice holds it wholly not; else, when an obstacle's edge lies nearer
    than ``near``'s reach, in no slice (each slice's C-obstacle holds the obstacles grown by the disc about
    the axle inside the footprint, plus the margin: the reach is that radius less a millionth), and the
    mask records it for every slice; else the slices tried in turn."""
    x0, y0, cell, cols, rows = grid
    n, ni, nj = mask.shape
    obstacles, near_starts, near_filed, reach = near
    ncell = cols * rows
    whole = np.zeros(ncell, np.int8)  # 1: free in some slice; 0: in none; -1: ask the points
    for c in range(ncell):
        v = 0
        for k in range(n):
            at = k * ncell + c
            if starts[at] != starts[at + 1] or status[at] < 0:
                v = -1
            elif status[at] == 1:
                v = 1
                break
        whole[c] = v
    out = np.zeros((ni, nj), np.bool_)
    last = 0
    for a in range(ni):
        x = sx + (a + i0) * h
        col = int(math.floor((x - x0) / cell))
        for b in range(nj):
            y = sy + (b + j0) * h
            row = int(math.floor((y - y0) / cell))
            if 0 <= col < cols and 0 <= row < rows and whole[row * cols + col] >= 0:
                out[a, b] = whole[row * cols + col] == 1
                continue
            at = row * cols + col
            if reach > 0.0 and 0 <= col < cols and 0 <= row < rows:
                if _within(obstacles, near_starts, near_filed, reach, at, x, y):
                    mask[:, a, b] = 0  # in every slice's C-obstacle: not free anywhere, proven
                    continue
            for q in range(n):
                k = (last + q) % n  # from the slice that held the last point asked: near points, near slices
                if starts[k * ncell + at] == starts[k * ncell + at + 1] and status[k * ncell + at] == 0:
                    continue  # the cell is wholly out of this slice's free set
                v = mask[k, a, b]  # free_at written out (the module's note on reference counts)
                if v == UNKNOWN:
                    v = mask[k, a, b] = point_free(edges, first, starts, filed, status, grid, k, x, y)
                if v == 1:
                    out[a, b] = True
                    last = k
                    break
    return out


@numba.njit(cache=True)
def grid_distances(free, seeds_a, seeds_b, seeds_d, moves_a, moves_b, moves_w):
    """Dijkstra from the grid points about the goal (``seeds_*``) through the free grid points (see
    :func:`planner.rotation._grid_distances`, which seeds and scales it)."""
    ni, nj = free.shape
    dist = np.full((ni, nj), np.inf)
    heap = np.empty((64, 3))  # entries (d, a, b), as heapq orders the tuples
    size = 0
    for s in range(seeds_a.size):
        a, b, d0 = seeds_a[s], seeds_b[s], seeds_d[s]
        if 0 <= a < ni and 0 <= b < nj and free[a, b]:
            if d0 < dist[a, b]:
                dist[a, b] = d0
                if size + 2 > heap.shape[0]:
                    heap = _grown(heap)
                size = _push(heap, size, d0, a, b)
    while size:
        d, a, b = heap[0, 0], int(heap[0, 1]), int(heap[0, 2])
        size = _pop(heap, size)
        if d > dist[a, b]:
            continue
        for m in range(moves_a.size):
            da, db, w = moves_a[m], moves_b[m], moves_w[m]
            a2, b2 = a + da, b + db
            if not (0 <= a2 < ni and 0 <= b2 < nj and free[a2, b2]) or d + w >= dist[a2, b2]:
                continue
            sa = (da > 0) - (da < 0)
            sb = (db > 0) - (db < 0)
            if abs(da) == 2 or abs(db) == 2:  # a knight's move: the two points it passes too
                if not (free[a + sa * (abs(da) == 2), b + sb * (abs(db) == 2)] and free[a + sa, b + sb]):
                    continue
            dist[a2, b2] = d + w
            if size + 2 > heap.shape[0]:
                heap = _grown(heap)
            size = _push(heap, size, d + w, a2, b2)
    return dist


@numba.njit(cache=True, inline="always")
def _before(heap, u, v):
    """Whether heap row u comes before row v: its three numbers compared in turn, as heapq compares
    tuples."""
    for c in range(3):
        if heap[u, c] != heap[v, c]:
            return heap[u, c] < heap[v, c]
    return False


@numba.njit(cache=True, inline="always")
def _move(heap, dst, src):
    for c in range(3):
        heap[dst, c] = heap[src, c]


@numba.njit(cache=True)
def _grown(heap):
    """The heap's rows in an array twice as long."""
    out = np.empty((2 * heap.shape[0], heap.shape[1]))
    out[: heap.shape[0]] = heap
    return out


@numba.njit(cache=True, inline="always")
def _push(heap, size, f, g, node):
    """Adds the entry (f, g, node) to the 4-ary heap of ``size`` rows (the search's: ``node`` a number in
    the order of the nodes' (i, j, k), exact in float64; the grid's: (d, a, b)); returns the new size. The
    heap must have a row to spare beyond it (``size + 2 <= len(heap)``: grow it with :func:`_grown`)."""
    row = heap.shape[0] - 1  # the spare last row holds the new entry while it sifts up
    heap[row, 0], heap[row, 1], heap[row, 2] = f, g, node
    at = size
    while at > 0:
        p = (at - 1) // 4
        if not _before(heap, row, p):
            break
        _move(heap, at, p)
        at = p
    _move(heap, at, row)
    return size + 1


@numba.njit(cache=True, inline="always")
def _pop(heap, size):
    """Removes the heap's first entry (read it from row 0 first); returns the new size."""
    size -= 1
    row = heap.shape[0] - 1
    _move(heap, row, size)
    at = 0
    while True:
        c = 4 * at + 1
        if c >= size:
            break
        best = c
        for d in range(c + 1, min(c + 4, size)):
            if _before(heap, d, best):
                best = d
        if not _before(heap, best, row):
            break
        _move(heap, at, best)
        at = best
    if size > 0:
        _move(heap, at, row)
    return size


CHUNK = 32
"""Entries in a chunk of the search's bucket queue."""


@numba.njit(cache=True)
def _grown_pool(pool):
    """The queue's chunks in an array twice as long."""
    out = np.empty((2 * pool.shape[0], pool.shape[1], 3))
    out[: pool.shape[0]] = pool
    return out


@numba.njit(cache=True, inline="always")
def _slot(f, base, width, cur, buckets):
    """The bucket of key f: ``cur``, the heap's, when f is not beyond the current bucket (a key below it
    comes from a heuristic that is not consistent), the last, the overflow's, when f is beyond the others.
    The floor of a rounded quotient is monotone in f, so a bucket's keys are all below the next one's."""
    t = (f - base) / width
    if t < cur + 1:
        return cur
    if t >= buckets - 1:
        return buckets - 1
    return int(t)


@numba.njit(cache=True, inline="always")
def _file(pool, heads, top, free_c, b, f, g, node):
    """Files the entry (f, g, node) in bucket b, unsorted, in the chunk at the head of its list (a new
    one when that is full: a freed chunk, else the pool's next); returns (top, free_c). A chunk's row
    ``CHUNK`` holds its fill and the chunk after it (-1: none); the pool must have a chunk to spare
    beyond ``top``."""
    c = heads[b]
    if c < 0 or pool[c, CHUNK, 0] == CHUNK:
        if free_c >= 0:
            fresh = free_c
            free_c = int(pool[fresh, CHUNK, 1])
        else:
            fresh = top
            top += 1
        pool[fresh, CHUNK, 0] = 0.0
        pool[fresh, CHUNK, 1] = c
        heads[b] = fresh
        c = fresh
    at = int(pool[c, CHUNK, 0])
    pool[c, at, 0], pool[c, at, 1], pool[c, at, 2] = f, g, node
    pool[c, CHUNK, 0] = at + 1
    return top, free_c


@numba.njit(cache=True, inline="always")
def _unload(heap, size, pool, free_c, c, pages, store, m, nj):
    """Pushes chunk c's entries onto the heap (which must have ``CHUNK`` rows to spare) but those a
    cheaper way to their node has made stale since, and frees the chunk; returns (size, free_c, the chunk
    after c)."""
    for r in range(int(pool[c, CHUNK, 0])):
        g, key = pool[c, r, 1], int(pool[c, r, 2])
        k = key % m - 1
        if k >= 0 and g > _best(pages, store, k, (key // m) // nj, (key // m) % nj):
            continue  # the search would pop it and pass it by
        size = _push(heap, size, pool[c, r, 0], g, pool[c, r, 2])
    after = int(pool[c, CHUNK, 1])
    pool[c, CHUNK, 1] = free_c
    return size, c, after


@numba.njit(cache=True, inline="always")
def _refile(heap, size, pool, heads, top, free_c, c, base, width, cur, buckets):
    """Files chunk c's entries again, by ``base`` (onto the heap, which must have ``CHUNK`` rows to
    spare, or into their buckets: the pool must have ``CHUNK`` chunks to spare), then frees it; returns
    (size, top, free_c, the chunk after c)."""
    for r in range(int(pool[c, CHUNK, 0])):
        f, g, node = pool[c, r, 0], pool[c, r, 1], pool[c, r, 2]
        b = _slot(f, base, width, cur, buckets)
        if b == cur:
            size = _push(heap, size, f, g, node)
        else:
            top, free_c = _file(pool, heads, top, free_c, b, f, g, node)
    after = int(pool[c, CHUNK, 1])
    pool[c, CHUNK, 1] = free_c
    return size, top, c, after


@numba.njit(cache=True, inline="always")
def _least(pool, c):
    """The least key in the chunks from c on."""
    least = np.inf
    while c >= 0:
        for r in range(int(pool[c, CHUNK, 0])):
            least = min(least, pool[c, r, 0])
        c = int(pool[c, CHUNK, 1])
    return least


@numba.njit(cache=True)
def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


@numba.njit(cache=True)
def _turn_free(edges, first, starts, filed, status, grid, mask, a, b, x, y, k0, k1, n):
    """Whether a turn at the lattice point from slice k0 to k1 is free, the shorter way first (ties: the
    clockwise way first, as ``sorted`` orders them)."""
    up, down = (k1 - k0) % n, (k0 - k1) % n
    for w in range(2):
        if (w == 0) == (down <= up):
            steps, sign = down, -1
        else:
            steps, sign = up, 1
        ok = True
        for s in range(steps + 1):
            if not free_at(edges, first, starts, filed, status, grid, mask, (k0 + sign * s) % n, a, b, x, y):
                ok = False
                break
        if ok:
            return True
    return False


@numba.njit(cache=True, inline="always")
def _best(pages, store, k, a, b):
    """The best cost found to node (k, a, b), inf if none."""
    page = pages[k, a >> 3, b >> 3]
    if page < 0:
        return np.inf
    return store[page, ((a & 7) << 3) | (b & 7), 0]


@numba.njit(cache=True)
def _grown_store(store):
    """The store's pages in an array twice as long."""
    out = np.empty((2 * store.shape[0], 64, 2))
    out[: store.shape[0]] = store
    return out


@numba.njit(cache=True, inline="always")
def _keep(pages, store, used, k, a, b, g, parent):
    """Records cost g and parent for node (k, a, b): the nodes' costs live in pages of 8 x 8 points of a
    slice, made when the search first reaches one (near nodes near in memory); returns the pages the store
    uses. The store must have a page to spare (``used < len(store)``: grow it with :func:`_grown_store`)."""
    page = pages[k, a >> 3, b >> 3]
    if page < 0:
        page = used
        store[page, :, 0] = np.inf
        pages[k, a >> 3, b >> 3] = page
        used += 1
    at = ((a & 7) << 3) | (b & 7)
    store[page, at, 0] = g
    store[page, at, 1] = parent
    return used


@numba.njit(cache=True, inline="always")
def _heuristic(euclid, togo, turnh, has_heading, a, b, k):
    """The driving still to do from point (a, b) (the grid's geodesic, at least the straight line), plus
    the turn to the goal's heading that slice k leaves whatever the way: the Python search's sum."""
    e, t = euclid[a, b], togo[a, b]
    drive = e if t == np.inf else (t if t > e else e)
    return drive + turnh[k] if has_heading else drive


@numba.njit(cache=True, inline="never")
def _alive(a, b, c, d, e, f, g):
    """Nothing: a use of the arrays behind :func:`search`'s borrowed views, so they live to its end."""
    return a.size + b.size + c.size + d.size + e.size + f.size + g.size


@numba.njit(cache=True)
def search(geo, mask, lattice, prims, join, goal, limits):
    """A* on the lattice, as :func:`planner.rotation._search` describes it: (nodes expanded, the goal's cost
    (inf: none), the (i, j, k) chain from the start to the node the goal was joined from)."""
    sx, sy, h, i0, j0, k_start, step_turn = lattice
    p_start, p_a, p_b, p_cost = prims
    euclid, togo, turnh, jphi, jkg, jseg, centre, kg_centre, end_ok = join
    gx, gy, has_heading, heading = goal
    join_range, turn_cost, max_nodes, buckets, width = limits
    n, ni, nj = mask.shape
    inf = np.inf
    edges, first, starts, filed, status, grid = geo
    # every array read through a view without a count (the module's note on reference counts): the
    # caller's live in the caller's tuples, the search's own in *_own to the end (_alive)
    edges, first, starts = _borrow(edges), _borrow(first), _borrow(starts)
    filed, status = _borrow(filed), _borrow(status)
    mask, euclid, togo, turnh = _borrow(mask), _borrow(euclid), _borrow(togo), _borrow(turnh)
    jphi, jkg, jseg, centre = _borrow(jphi), _borrow(jkg), _borrow(jseg), _borrow(centre)
    kg_centre, end_ok = _borrow(kg_centre), _borrow(end_ok)
    p_start, p_a, p_b, p_cost = _borrow(p_start), _borrow(p_a), _borrow(p_b), _borrow(p_cost)
    seen_own = np.zeros(edges.shape[0] + 1, np.int64)
    seen = _borrow(seen_own)

    # the best cost found to each node, and its parent there
    pages_own = np.full((n, (ni + 7) >> 3, (nj + 7) >> 3), -1, np.int64)
    store_own = np.empty((256, 64, 2))
    pages, store = _borrow(pages_own), _borrow(store_own)
    used = 0
    # the queue: the heap holds the current bucket's entries, the buckets beyond wait in the pool's chunks
    heap_own = np.empty((1024, 3))
    heap = _borrow(heap_own)
    pool_own = np.empty((256, CHUNK + 1, 3))
    pool = _borrow(pool_own)
    heads_own = np.full(buckets, -1, np.int64)
    heads = _borrow(heads_own)
    top, free_c, cur = 0, -1, 0

    p_most = 0
    for q in range(n):
        p_most = max(p_most, p_start[q + 1] - p_start[q])
    succ_own = np.empty((p_most + 3, 3))
    succ = _borrow(succ_own)
    a0, b0 = -i0, -j0
    used = _keep(pages, store, used, k_start, a0, b0, 0.0, -1.0)
    f0 = _heuristic(euclid, togo, turnh, has_heading, a0, b0, k_start)
    m = n + 1  # a heap entry's node: (a nj + b) m + k + 1, in the order of (i, j, k); the goal's k is -1
    size = _push(heap, 0, f0, 0.0, (a0 * nj + b0) * m + k_start + 1)
    goal_key = (a0 * nj + b0) * m  # the goal's entries: at the start's point, k -1
    base = f0  # the keys' origin of the buckets
    best_done = inf
    last = -1
    expanded = 0
    while True:
        while size == 0 and cur < buckets - 1:
            cur += 1
            if cur == buckets - 1:
                # only the overflow is left: its entries filed again, from its least key on
                c = heads[cur]
                if c < 0:
                    break
                heads[cur] = -1
                base, cur = _least(pool, c), 0
                while c >= 0:
                    if size + CHUNK + 2 > heap.shape[0]:
                        heap_own = _grown(heap)
                        heap = _borrow(heap_own)
                    if top + CHUNK + 1 > pool.shape[0]:
                        pool_own = _grown_pool(pool)
                        pool = _borrow(pool_own)
                    size, top, free_c, c = _refile(
                        heap, size, pool, heads, top, free_c, c, base, width, cur, buckets
                    )
                continue
            c = heads[cur]
            heads[cur] = -1
            while c >= 0:
                if size + CHUNK + 2 > heap.shape[0]:
                    heap_own = _grown(heap)
                    heap = _borrow(heap_own)
                size, free_c, c = _unload(heap, size, pool, free_c, c, pages, store, m, nj)
        if size == 0:
            break
        # room for what this node can add: its pushes (two turns, its primitives, the goal), its chunks and
        # its pages
        if top + p_most + 4 > pool.shape[0]:
            pool_own = _grown_pool(pool)
            pool = _borrow(pool_own)
        if size + p_most + 4 > heap.shape[0]:
            heap_own = _grown(heap)
            heap = _borrow(heap_own)
        if used + p_most + 2 > store.shape[0]:
            store_own = _grown_store(store)
            store = _borrow(store_own)
        g, key = heap[0, 1], int(heap[0, 2])
        size = _pop(heap, size)
        k = key % m - 1
        if k == -1:
            break  # the goal's node
        a, b = (key // m) // nj, (key // m) % nj
        i, j = a + i0, b + j0
        node = (k * ni + a) * nj + b
        if g > _best(pages, store, k, a, b):
            continue
        expanded += 1
        if expanded > max_nodes:
            break
        x, y = sx + i * h, sy + j * h
        ns = 0  # the entries this node adds, in succ
        # the goal, straight from here after a turn to its direction
        d = euclid[a, b]
        if d <= join_range:
            if d > 1e-12:
                phi, kg = jphi[a, b], jkg[a, b]
            else:
                phi, kg = centre[k], kg_centre[k]
            v = mask[kg, a, b]
            if v == UNKNOWN:
                v = mask[kg, a, b] = point_free(edges, first, starts, filed, status, grid, kg, x, y)
            if v == 1 and _turn_free(edges, first, starts, filed, status, grid, mask, a, b, x, y, k, kg, n):
                clear = d <= 1e-12
                if not clear:
                    if jseg[a, b] == UNKNOWN:
                        jseg[a, b] = segment_free(edges, starts, filed, grid, seen, kg, x, y, gx, gy)
                    clear = jseg[a, b] == 1
                if clear and (not has_heading or end_ok[kg]):
                    extra = abs(_wrap(phi - centre[k]))
                    extra = turn_cost * (extra + (abs(_wrap(heading - phi)) if has_heading else 0.0))
                    cost = g + d + extra
                    if cost < best_done:
                        best_done = cost
                        last = node
                        succ[ns, 0], succ[ns, 1], succ[ns, 2] = cost, cost, goal_key
                        ns += 1
        for dk in (1, -1):
            k2 = (k + dk) % n
            v = mask[k2, a, b]
            if v == UNKNOWN:
                v = mask[k2, a, b] = point_free(edges, first, starts, filed, status, grid, k2, x, y)
            if v == 1:
                g2 = g + step_turn
                if g2 < _best(pages, store, k2, a, b):
                    used = _keep(pages, store, used, k2, a, b, g2, node)
                    f2 = g2 + _heuristic(euclid, togo, turnh, has_heading, a, b, k2)
                    succ[ns, 0], succ[ns, 1], succ[ns, 2] = f2, g2, (a * nj + b) * m + k2 + 1
                    ns += 1
        for p in range(p_start[k], p_start[k + 1]):
            i2, j2 = i + p_a[p], j + p_b[p]
            a2, b2 = i2 - i0, j2 - j0
            if not (0 <= a2 < ni and 0 <= b2 < nj):
                continue
            x2, y2 = sx + i2 * h, sy + j2 * h
            v = mask[k, a2, b2]
            if v == UNKNOWN:
                v = mask[k, a2, b2] = point_free(edges, first, starts, filed, status, grid, k, x2, y2)
            if v != 1:
                continue
            g2 = g + p_cost[p]
            if g2 >= _best(pages, store, k, a2, b2):
                continue
            v = segment_scan(edges, starts, filed, grid, seen, k, x, y, x2, y2)
            if v == UNSURE:
                v = segment_asked(k, x, y, x2, y2)
            if v == 1:
                used = _keep(pages, store, used, k, a2, b2, g2, node)
                f2 = g2 + _heuristic(euclid, togo, turnh, has_heading, a2, b2, k)
                succ[ns, 0], succ[ns, 1], succ[ns, 2] = f2, g2, (a2 * nj + b2) * m + k + 1
                ns += 1
        # into the queue: this node's bucket's onto the heap, the rest into their buckets
        for q in range(ns):
            f2, g2, entry = succ[q, 0], succ[q, 1], succ[q, 2]
            slot = _slot(f2, base, width, cur, buckets)
            if slot == cur:
                size = _push(heap, size, f2, g2, entry)
            else:
                top, free_c = _file(pool, heads, top, free_c, slot, f2, g2, entry)
    # the chain of parents from the goal's node back to the start, then turned round
    length = 0
    at = last
    while at != -1:
        length += 1
        ka, a, b = at // (ni * nj), (at // nj) % ni, at % nj
        at = int(store[pages[ka, a >> 3, b >> 3], ((a & 7) << 3) | (b & 7), 1])
    out = np.empty((length, 3), np.int64)
    at = last
    for q in range(length - 1, -1, -1):
        ka, a, b = at // (ni * nj), (at // nj) % ni, at % nj
        out[q, 0], out[q, 1], out[q, 2] = a + i0, b + j0, ka
        at = int(store[pages[ka, a >> 3, b >> 3], ((a & 7) << 3) | (b & 7), 1])
    _alive(seen_own, pages_own, store_own, heap_own, pool_own, heads_own, succ_own)
    return expanded, best_done, out
