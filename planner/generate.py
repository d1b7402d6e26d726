"""Seeded random scenes, the same on every machine for the same (family, seed, index).

Randomness comes only from ``numpy.random.Generator(PCG64)`` seeded with ``[seed, index, family id]``,
whose stream numpy keeps stable across platforms and releases; coordinates are rounded to 0.1 mm before
they are written, so a file's bytes do not depend on the last bits of a platform's libm.

Families:

- ``convex-sparse``: a few well-separated convex polygons;
- ``convex-dense``: many small convex polygons, narrow gaps;
- ``concave-traps``: U-shaped traps (some facing the start, where Bug0 loops) and L-shaped walls;
- ``rooms-corridors``: a grid of rooms, walls with door gaps, some doors closed;
- ``mazes``: a perfect maze (randomised depth-first search) with wall slabs;
- ``u-trap``: one U whose mouth faces the start and whose back hides the goal (the lecture's Bug0 trap),
  random size, wall thickness, arm lengths and rotation; the start in front of the mouth or inside it;
- ``enclosed``: a closed wall ring (a random star-shaped polygon, cut into two touching pieces) around the
  goal or around the start: no path exists;
- ``long-wall``: the lost cow's fence: a straight wall 44.4 m long across the way from the start to the
  goal, 2 m in front of the start, with one opening (0.7 to 1.0 m wide) whose near edge is at a random
  offset x from the start's foot point, 1.2 m <= |x| <= 11.6 m either way (:func:`long_wall_scene`,
  :func:`long_wall_gate`);
- ``bench``: disjoint convex and star-shaped polygons in a 1000 m box for a point robot, with a total
  vertex count (the planner benchmark's scenes).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import shapely
import shapely.affinity
import shapely.ops
from shapely.geometry import Point, Polygon, box

from planner.cspace import configuration_space
from planner.scene import DEFAULT_MARGIN, DEFAULT_ROBOT_RADIUS, FORMAT, Scene, parse_scene

FAMILIES = (
    "convex-sparse",
    "convex-dense",
    "concave-traps",
    "rooms-corridors",
    "mazes",
    "u-trap",
    "enclosed",
    "long-wall",
    "cylinder-field",
)
_FAMILY_ID = {name: k for k, name in enumerate((*FAMILIES[:5], "bench", *FAMILIES[5:]))}
"""Seed-stream ids: a new family takes the next id, so older families' scenes never change."""


def _rng(family: str, seed: int, index: int) -> np.random.Generator:
    return np.random.Generator(np.random.PCG64([seed, index, _FAMILY_ID[family]]))


def _r(x: float) -> float:
    return round(float(x), 4)


def _ring(poly: Polygon) -> list[list[float]]:
    pts = np.asarray(shapely.geometry.polygon.orient(poly, 1.0).exterior.coords)[:-1]
    return [[_r(x), _r(y)] for x, y in pts]


def _convex(rng: np.random.Generator, centre, radius: float, kmin: int = 3, kmax: int = 9) -> Polygon:
    k = int(rng.integers(kmin, kmax + 1))
    ang = np.sort(rng.uniform(0, 2 * math.pi, k))
    rad = radius * rng.uniform(0.6, 1.0, k)
    poly = Polygon(
        np.column_stack([centre[0] + rad * np.cos(ang), centre[1] + rad * np.sin(ang)])
    ).convex_hull
    return (
        poly
        if isinstance(poly, Polygon) and poly.area > 0
        else box(*(np.asarray(centre) - 0.3), *(np.asarray(centre) + 0.3))
    )


def _star(rng: np.random.Generator, centre, radius: float, k: int) -> Polygon:
    ang = np.sort(rng.uniform(0, 2 * math.pi, k))
    ang = ang + np.arange(k) * 1e-9  # strictly increasing angles give a simple star-shaped polygon
    rad = radius * rng.uniform(0.3, 1.0, k)
    return Polygon(np.column_stack([centre[0] + rad * np.cos(ang), centre[1] + rad * np.sin(ang)]))


def _rect(x0: float, y0: float, x1: float, y1: float) -> Polygon:
    return box(min(x0, x1), min(y0, y1), max(x0, x1), max(y0, y1))


def _place_ends(rng, scene_dict: dict, tries: int = 400) -> dict | None:
    """Sample a start and a goal in the free C-space, far apart; None if the scene leaves no room."""
    xmin, ymin, xmax, ymax = scene_dict["bounds"]
    probe = parse_scene({**scene_dict, "start": [xmin, ymin, 0.0], "goal": [xmin, ymin]})
    cs = configuration_space(probe)
    free = cs.free
    if free.is_empty:
        return None
    shapely.prepare(free)
    span = math.hypot(xmax - xmin, ymax - ymin)
    for _ in range(tries):
        s = rng.uniform([xmin, ymin], [xmax, ymax])
        g = rng.uniform([xmin, ymin], [xmax, ymax])
        if math.dist(s, g) < 0.5 * span:
            continue
        ls, lg = cs.to_local(s), cs.to_local(g)
        if free.contains(Point(ls)) and free.contains(Point(lg)):
            theta = _r(rng.uniform(-math.pi, math.pi))
            return {**scene_dict, "start": [_r(s[0]), _r(s[1]), theta], "goal": [_r(g[0]), _r(g[1])]}
    return None


def _disjoint(rng, make: Callable[[], Polygon], count: int, arena: Polygon, gap: float, attempts: int = 2000):
    placed: list[Polygon] = []
    for _ in range(attempts):
        if len(placed) >= count:
            break
        p = make()
        if not arena.contains(p) or any(p.distance(q) < gap for q in placed):
            continue
        placed.append(p)
    return placed


def _base(name: str, bounds, obstacles: list[Polygon], names: list[str] | None = None) -> dict:
    return {
        "format": FORMAT,
        "name": name,
        "units": "m",
        "bounds": [float(b) for b in bounds],
        "robot": {"radius": DEFAULT_ROBOT_RADIUS},
        "margin": DEFAULT_MARGIN,
        "start": [0.0, 0.0, 0.0],
        "goal": [0.0, 0.0],
        "obstacles": [
            {"name": (names[i] if names else f"o{i}"), "vertices": _ring(p), "height": 0.5}
            for i, p in enumerate(obstacles)
        ],
    }


def _convex_family(rng, name: str, dense: bool) -> dict:
    w, h = (12.0, 10.0) if dense else (10.0, 8.0)
    arena = box(0.4, 0.4, w - 0.4, h - 0.4)
    count = int(rng.integers(25, 41)) if dense else int(rng.integers(5, 10))
    size = (0.25, 0.6) if dense else (0.5, 1.3)

    def make():
        return _convex(rng, rng.uniform([0, 0], [w, h]), rng.uniform(*size))

    obs = _disjoint(rng, make, count, arena, gap=0.55 if dense else 0.9)
    return _base(name, (0, 0, w, h), obs)


def _trap_family(rng, name: str) -> dict:
    w, h = 14.0, 10.0
    arena = box(0.3, 0.3, w - 0.3, h - 0.3)
    t = 0.2

    def make():
        cx, cy = rng.uniform([1.5, 1.5], [w - 1.5, h - 1.5])
        a, b = rng.uniform(1.2, 2.4), rng.uniform(1.2, 2.4)
        theta = rng.uniform(0, 2 * math.pi) if rng.random() < 0.5 else math.pi * rng.integers(0, 4) / 2
        if rng.random() < 0.7:  # U: back wall plus two arms, opening along +x before rotation
            parts = [
                _rect(-a / 2, -b / 2, -a / 2 + t, b / 2),
                _rect(-a / 2, b / 2 - t, a / 2, b / 2),
                _rect(-a / 2, -b / 2, a / 2, -b / 2 + t),
            ]
        else:  # L
            parts = [_rect(-a / 2, -b / 2, -a / 2 + t, b / 2), _rect(-a / 2, -b / 2, a / 2, -b / 2 + t)]
        shape = shapely.union_all(parts)
        shape = shapely.affinity.rotate(shape, theta, origin=(0, 0), use_radians=True)
        return shapely.affinity.translate(shape, cx, cy)

    obs = _disjoint(rng, make, int(rng.integers(3, 7)), arena, gap=0.8)
    return _base(name, (0, 0, w, h), [shapely.simplify(o, 1e-9) for o in obs])


def _rooms_family(rng, name: str) -> dict:
    nx, ny = int(rng.integers(2, 4)), int(rng.integers(2, 4))
    cell = 4.0
    w, h = nx * cell, ny * cell
    t = 0.15
    door = 0.9
    walls: list[Polygon] = []
    for i in range(1, nx):  # vertical walls with one door each, sometimes none
        x = i * cell
        for j in range(ny):
            y0, y1 = j * cell, (j + 1) * cell
            if rng.random() < 0.15:
                walls.append(_rect(x - t / 2, y0, x + t / 2, y1))
                continue
            d = rng.uniform(y0 + 0.4, y1 - 0.4 - door)
            walls += [_rect(x - t / 2, y0, x + t / 2, d), _rect(x - t / 2, d + door, x + t / 2, y1)]
    for j in range(1, ny):
        y = j * cell
        for i in range(nx):
            x0, x1 = i * cell, (i + 1) * cell
            if rng.random() < 0.15:
                walls.append(_rect(x0, y - t / 2, x1, y + t / 2))
                continue
            d = rng.uniform(x0 + 0.4, x1 - 0.4 - door)
            walls += [_rect(x0, y - t / 2, d, y + t / 2), _rect(d + door, y - t / 2, x1, y + t / 2)]
    for _ in range(int(rng.integers(1, 2 * nx * ny))):  # furniture
        c = rng.uniform([0.8, 0.8], [w - 0.8, h - 0.8])
        walls.append(_rect(*(c - rng.uniform(0.2, 0.5, 2)), *(c + rng.uniform(0.2, 0.5, 2))))
    walls = [p.intersection(box(0, 0, w, h)) for p in walls]
    return _base(name, (0, 0, w, h), [p for p in walls if isinstance(p, Polygon) and p.area > 1e-6])


def _maze_family(rng, name: str) -> dict:
    n, m = int(rng.integers(3, 6)), int(rng.integers(3, 6))
    cell = 1.6
    t = 0.12
    open_walls: set[tuple[int, int, int, int]] = set()
    seen = {(0, 0)}
    stack = [(0, 0)]
    while stack:  # randomised depth-first search carves a perfect maze
        i, j = stack[-1]
        nbrs = [
            (i + di, j + dj)
            for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))
            if 0 <= i + di < n and 0 <= j + dj < m and (i + di, j + dj) not in seen
        ]
        if not nbrs:
            stack.pop()
            continue
        a, b = nbrs[int(rng.integers(len(nbrs)))]
        open_walls.add((min(i, a), min(j, b), max(i, a), max(j, b)))
        seen.add((a, b))
        stack.append((a, b))
    walls = []
    for i in range(n):
        for j in range(m):
            if i + 1 < n and (i, j, i + 1, j) not in open_walls:
                x = (i + 1) * cell
                walls.append(_rect(x - t / 2, j * cell - t / 2, x + t / 2, (j + 1) * cell + t / 2))
            if j + 1 < m and (i, j, i, j + 1) not in open_walls:
                y = (j + 1) * cell
                walls.append(_rect(i * cell - t / 2, y - t / 2, (i + 1) * cell + t / 2, y + t / 2))
    w, h = n * cell, m * cell
    walls = [p.intersection(box(0, 0, w, h)) for p in walls]
    d = _base(name, (0, 0, w, h), [p for p in walls if isinstance(p, Polygon) and p.area > 1e-6])
    theta = _r(rng.uniform(-math.pi, math.pi))
    return {**d, "start": [_r(cell / 2), _r(cell / 2), theta], "goal": [_r(w - cell / 2), _r(h - cell / 2)]}


def _place(shapes: list[Polygon], start, goal, theta: float, name: str, margin: float = 2.0) -> dict:
    """Rotate a local construction by ``theta``, move it into a box with ``margin`` all round."""
    start_pt, goal_pt = Point(start), Point(goal)
    geoms = [shapely.affinity.rotate(g, theta, origin=(0, 0), use_radians=True) for g in shapes]
    s, g = (shapely.affinity.rotate(p, theta, origin=(0, 0), use_radians=True) for p in (start_pt, goal_pt))
    xmin, ymin, xmax, ymax = shapely.union_all([*geoms, s, g]).bounds
    dx, dy = margin - xmin, margin - ymin
    geoms = [shapely.affinity.translate(p, dx, dy) for p in geoms]
    d = _base(name, (0, 0, _r(xmax - xmin + 2 * margin), _r(ymax - ymin + 2 * margin)), geoms)
    heading = _r(math.atan2(g.y - s.y, g.x - s.x))  # facing the goal: the lecture's set-up
    return {**d, "start": [_r(s.x + dx), _r(s.y + dy), heading], "goal": [_r(g.x + dx), _r(g.y + dy)]}


def _u_trap_family(rng, name: str) -> dict:
    w = rng.uniform(1.2, 3.0)  # inner width between the arms
    depth = rng.uniform(1.0, 3.0)  # mouth to back wall, inside
    t = rng.uniform(0.12, 0.5)
    arm_a, arm_b = depth + rng.uniform(0, 0.4, 2) * (rng.random() < 0.3)
    parts = [
        _rect(0, -w / 2 - t, t, w / 2 + t),  # back wall, inner face at x = 0, mouth toward -x
        _rect(-arm_a, w / 2, t, w / 2 + t),
        _rect(-arm_b, -w / 2 - t, t, -w / 2),
    ]
    u = shapely.simplify(shapely.union_all(parts), 1e-9)
    if rng.random() < 0.25:  # inside the U, clear of its walls
        start = (rng.uniform(-min(arm_a, arm_b) + 0.4, -0.45), rng.uniform(-0.3, 0.3) * (w / 2 - 0.4))
    else:
        start = (-min(arm_a, arm_b) - rng.uniform(0.8, 3.0), rng.uniform(-0.4, 0.4) * w / 2)
    goal = (t + rng.uniform(0.8, 3.0), rng.uniform(-0.5, 0.5) * w / 2)
    return _place([u], start, goal, rng.uniform(0, 2 * math.pi), name)


def _enclosed_family(rng, name: str) -> dict:
    while True:  # a star-shaped room the robot fits in, deep enough to hold the goal or the start
        inner = _star(rng, (0.0, 0.0), rng.uniform(1.2, 2.6), int(rng.integers(3, 9)))
        pole = shapely.ops.polylabel(inner, 0.01)
        if inner.is_valid and inner.exterior.distance(pole) >= 0.5:
            break
    t = rng.uniform(0.12, 0.4)
    ring = inner.buffer(t, join_style="mitre", mitre_limit=3.0).difference(inner)
    half = shapely.affinity.rotate(  # a half-plane through the pole: it cuts the ring in two or more
        box(pole.x, pole.y - 100, pole.x + 100, pole.y + 100),
        rng.uniform(0, math.pi),
        origin=(pole.x, pole.y),
        use_radians=True,
    )
    pieces = [p for g in (ring.intersection(half), ring.difference(half)) for p in shapely.get_parts(g)]
    pieces = [shapely.simplify(p, 1e-9) for p in pieces if isinstance(p, Polygon) and p.area > 1e-6]
    assert all(not p.interiors for p in pieces)
    far = inner.exterior.hausdorff_distance(pole) + t + rng.uniform(1.0, 3.0)
    phi = rng.uniform(0, 2 * math.pi)
    outside = (pole.x + far * math.cos(phi), pole.y + far * math.sin(phi))
    start, goal = (outside, (pole.x, pole.y)) if rng.random() < 0.7 else ((pole.x, pole.y), outside)
    return _place(pieces, start, goal, 0.0, name)


LONG_WALL_HALF = 22.2
"""Half the long wall's length: past the 16u excursion of u = 1.2 m with 3 m to spare [m]."""


def long_wall_scene(offset: float, width: float = 0.8, name: str = "long-wall") -> dict:
    """A straight wall along x, 2 m in front of the start (which faces it), the goal 2 m behind it, straight
    across; one opening ``width`` wide whose near edge lies ``offset`` along the wall from the start's foot
    point (> 0: to the right of a robot facing the wall)."""
    h, t = LONG_WALL_HALF, 0.2
    foot, wall_y = h + 2.0, 4.0
    if offset >= 0:
        g0, g1 = foot + offset, foot + offset + width
    else:
        g0, g1 = foot + offset - width, foot + offset
    pieces = [_rect(foot - h, wall_y, g0, wall_y + t), _rect(g1, wall_y, foot + h, wall_y + t)]
    d = _base(name, (0, 0, _r(2 * h + 4.0), 8.0), pieces, names=["fence_a", "fence_b"])
    return {**d, "start": [_r(foot), 2.0, _r(math.pi / 2)], "goal": [_r(foot), 6.2]}


def long_wall_gate(scene: Scene) -> float:
    """The signed offset along the wall of a long-wall scene's opening's near edge from the start's foot
    point (> 0: to the right of a robot facing the wall) [m]."""
    parts = {o.name: o for o in scene.obstacles}
    g0 = max(x for x, _ in parts["fence_a"].vertices)
    g1 = min(x for x, _ in parts["fence_b"].vertices)
    foot = scene.start[0]
    return g0 - foot if g0 > foot else g1 - foot


def _long_wall_family(rng, name: str) -> dict:
    side = 1.0 if rng.random() < 0.5 else -1.0
    return long_wall_scene(_r(side * rng.uniform(1.2, 11.6)), _r(rng.uniform(0.7, 1.0)), name)


FIELD = (4.5, 9.5)
"""A cylinder field's size [m] (as the BARN benchmark's worlds: Perille et al., 2020)."""
FIELD_GRID = 0.15
"""Its grid spacing: one cylinder a cell, touching its neighbours [m]."""
FIELD_RADIUS = 0.075
"""Its cylinders' radius [m]; each is the regular 8-gon that contains the circle."""
FIELD_COUNT = (200, 420)
"""How many cylinders a field holds, at least and at most [-]."""


def cylinder_field_scene(cells: np.ndarray, name: str) -> dict:
    """A field of cylinders on the grid cells that are True (rows along y, columns along x), between the
    arena's side walls (the way through is through the field), with the start 2 m before it and the goal
    3.5 m past it, on its centre line."""
    width, length = FIELD
    x0, y0 = 0.0, 2.5  # the field's lower-left corner
    reach = FIELD_RADIUS / math.cos(math.pi / 8)
    shapes = []
    for i, j in zip(*np.nonzero(cells), strict=True):
        cx, cy = x0 + (j + 0.5) * FIELD_GRID, y0 + (i + 0.5) * FIELD_GRID
        shapes.append(
            Polygon(
                [
                    (
                        cx + reach * math.cos(math.pi * (2 * k + 1) / 8),
                        cy + reach * math.sin(math.pi * (2 * k + 1) / 8),
                    )
                    for k in range(8)
                ]
            )
        )
    d = _base(name, (0.0, 0.0, width, y0 + length + 4.0), shapes, [f"c{k}" for k in range(len(shapes))])
    d["start"] = [_r(x0 + width / 2), _r(y0 - 2.0), _r(math.pi / 2)]
    d["goal"] = [_r(x0 + width / 2), _r(y0 + length + 3.5)]
    return d


def _cylinder_field_family(rng, name: str) -> dict:
    """Random cells smoothed by a cellular automaton into clusters (as BARN makes its worlds), a lane four
    cells (0.6 m) wide wandering through from the start's side to the goal's kept free (so a way through
    exists: most fields have others), then cylinders outside the lane removed or added at random to
    200-420."""
    rows, cols = round(FIELD[1] / FIELD_GRID), round(FIELD[0] / FIELD_GRID)
    cells = rng.random((rows, cols)) < rng.uniform(0.15, 0.3)
    for _ in range(int(rng.integers(1, 4))):
        padded = np.pad(cells, 1)
        around = sum(
            padded[1 + di : 1 + di + rows, 1 + dj : 1 + dj + cols]
            for di in (-1, 0, 1)
            for dj in (-1, 0, 1)
            if di or dj
        )
        cells = (around >= 4) | (cells & (around >= 2))
    lane = np.zeros_like(cells)
    c = int(rng.integers(2, cols - 5))
    for i in range(rows):
        c = int(np.clip(c + rng.choice((-1, 0, 0, 1)), 1, cols - 5))
        lane[max(0, i - 1) : i + 2, c : c + 4] = True  # rows overlap, so a diagonal step stays 4 wide
    cells &= ~lane
    target = int(rng.integers(FIELD_COUNT[0], FIELD_COUNT[1] + 1))
    on, off = np.flatnonzero(cells), np.flatnonzero(~cells & ~lane)
    flat = cells.ravel().copy()
    if len(on) > target:
        flat[rng.choice(on, len(on) - target, replace=False)] = False
    elif len(on) < target:
        flat[rng.choice(off, target - len(on), replace=False)] = True
    return cylinder_field_scene(flat.reshape(rows, cols), name)


def generate_scene(family: str, seed: int, index: int = 0) -> Scene:
    """The ``index``-th scene of ``family`` for ``seed`` (deterministic).

    >>> a, b = generate_scene("mazes", 7, 1), generate_scene("mazes", 7, 1)
    >>> a == b, a.name == generate_scene("mazes", 7, 2).name
    (True, False)
    """
    return parse_scene(generate_scene_dict(family, seed, index), f"<{family} seed={seed} index={index}>")


def generate_scene_dict(family: str, seed: int, index: int = 0) -> dict:
    if family not in FAMILIES:
        raise ValueError(f"unknown scene family {family!r} (choose from {', '.join(FAMILIES)})")
    rng = _rng(family, seed, index)
    name = f"{family}-s{seed}-{index:03d}"
    for _ in range(50):
        if family == "convex-sparse":
            d = _convex_family(rng, name, dense=False)
        elif family == "convex-dense":
            d = _convex_family(rng, name, dense=True)
        elif family == "concave-traps":
            d = _trap_family(rng, name)
        elif family == "rooms-corridors":
            d = _rooms_family(rng, name)
        elif family == "u-trap":
            return _u_trap_family(rng, name)
        elif family == "enclosed":
            return _enclosed_family(rng, name)
        elif family == "long-wall":
            return _long_wall_family(rng, name)
        elif family == "cylinder-field":
            return _cylinder_field_family(rng, name)
        else:
            return _maze_family(rng, name)
        placed = _place_ends(rng, d)
        if placed is not None:
            return placed
    raise RuntimeError(f"could not place start and goal in {name}")


def benchmark_scene(total_vertices: int, seed: int, size: float = 1000.0) -> Scene:
    """Disjoint convex and star-shaped polygons with ``total_vertices`` vertices in all, point robot.

    Obstacle radius shrinks with the count so the box stays about 12 % covered at any size.
    """
    rng = _rng("bench", seed, total_vertices)
    polys: list[Polygon] = []
    total = 0
    count_guess = max(1, total_vertices // 8)
    radius = size * math.sqrt(0.12 / (math.pi * count_guess))
    tree_items: list[Polygon] = []
    while total < total_vertices:
        c = rng.uniform(radius, size - radius, 2)
        if rng.random() < 0.5:
            p = _convex(rng, c, radius * rng.uniform(0.5, 1.0), 4, 12)
        else:
            k = int(rng.integers(5, 13))
            p = _star(rng, c, radius * rng.uniform(0.5, 1.0), k)
        k = len(p.exterior.coords) - 1
        if total + k > total_vertices:
            k_left = total_vertices - total
            if k_left < 3:
                break
            p = _convex(rng, c, radius * 0.5, k_left, k_left)
            if len(p.exterior.coords) - 1 != k_left:
                continue
            k = k_left
        if not p.is_valid or any(p.distance(q) < radius * 0.1 for q in tree_items):
            continue
        tree_items.append(p)
        polys.append(p)
        total += k
    name = f"bench-n{total_vertices}-s{seed}"
    d = {
        "format": FORMAT,
        "name": name,
        "units": "m",
        "bounds": [0.0, 0.0, size, size],
        "robot": {"radius": 0.0},
        "margin": 0.0,
        "start": [0.0, 0.0, 0.0],
        "goal": [size, size],
        "obstacles": [
            {
                "name": f"p{i}",
                "vertices": [[float(x), float(y)] for x, y in np.asarray(p.exterior.coords)[:-1]],
            }
            for i, p in enumerate(polys)
        ],
    }
    return parse_scene(d, name)


def random_free_points(scene: Scene, count: int, seed: int) -> np.ndarray:
    """``count`` points in the scene's free C-space (for query benchmarks), deterministic."""
    rng = np.random.Generator(np.random.PCG64([seed, count, 99]))
    cs = configuration_space(scene)
    shapely.prepare(cs.free)
    xmin, ymin, xmax, ymax = scene.bounds
    out: list[np.ndarray] = []
    while len(out) < count:
        p = rng.uniform([xmin, ymin], [xmax, ymax])
        if cs.free.contains(Point(cs.to_local(p))):
            out.append(p)
    return np.array(out)
