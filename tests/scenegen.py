"""Scene builders for tests (not the shipped generator, so tests do not grade the generator by itself)."""

import math

import numpy as np
import shapely
from shapely.geometry import Point, Polygon, box

from planner.cspace import convex_decomposition
from planner.scene import parse_scene


def make(obstacles, start, goal, bounds=(0, 0, 100, 100), radius=0.0, margin=0.0, name="t"):
    return parse_scene(
        {
            "format": "qfree-scene/1",
            "name": name,
            "bounds": list(bounds),
            "robot": {"radius": radius},
            "margin": margin,
            "start": [start[0], start[1], 0.0],
            "goal": list(goal),
            "obstacles": [{"vertices": [list(map(float, v)) for v in o]} for o in obstacles],
        }
    )


def _free_point(rng, polys, bounds):
    while True:
        p = rng.uniform(bounds[:2], bounds[2:])
        if not any(q.covers(Point(p)) for q in polys):
            return p


def random_polygons(seed, count=10, star=False, size=100.0):
    rng = np.random.default_rng(seed)
    polys = []
    while len(polys) < count:
        k = int(rng.integers(3, 10))
        c = rng.uniform(8, size - 8, 2)
        r = rng.uniform(2, 8)
        ang = np.sort(rng.uniform(0, 2 * math.pi, k)) + np.arange(k) * 1e-9
        rad = r * (rng.uniform(0.35, 1.0, k) if star else np.ones(k))
        p = Polygon(np.column_stack([c[0] + rad * np.cos(ang), c[1] + rad * np.sin(ang)]))
        if not star:
            p = p.convex_hull
        if p.is_valid and p.area > 1 and not any(p.distance(q) < 0.5 for q in polys):
            polys.append(p)
    bounds = (0.0, 0.0, size, size)
    s, g = _free_point(rng, polys, bounds), _free_point(rng, polys, bounds)
    return make([np.asarray(p.exterior.coords)[:-1] for p in polys], s, g, bounds)


def touching_rectangles(seed, n=6, cell=10.0):
    """Axis-aligned rectangles on a lattice that share whole edges and corners (many collinear vertices)."""
    rng = np.random.default_rng(seed)
    rects = []
    for i in range(n):
        for j in range(n):
            if rng.random() < 0.45:
                x0, y0 = 5 + i * cell, 5 + j * cell
                w = cell * rng.choice([0.5, 1.0])
                h = cell * rng.choice([0.5, 1.0])
                rects.append(box(x0, y0, x0 + w, y0 + h))
    bounds = (0.0, 0.0, 10 + n * cell, 10 + n * cell)
    s, g = _free_point(rng, rects, bounds), _free_point(rng, rects, bounds)
    return make([np.asarray(p.exterior.coords)[:-1] for p in rects], s, g, bounds)


def rotated_u_trap(width, depth, wall, angle, start_off, goal_off, lateral=0.0):
    """A U whose mouth faces the start and whose back hides the goal, turned by ``angle`` [rad].

    Built here with plain rectangles (not by the shipped generator): inner ``width`` between the arms,
    ``depth`` from the mouth to the back, walls ``wall`` thick; the start ``start_off`` in front of the
    mouth and the goal ``goal_off`` behind the back, both ``lateral`` off the U's axis.
    """
    c, s = math.cos(angle), math.sin(angle)

    def rot(x, y):
        return (10.0 + c * x - s * y, 10.0 + s * x + c * y)

    rects = [
        (0.0, -width / 2 - wall, wall, width / 2 + wall),
        (-depth, width / 2, wall, width / 2 + wall),
        (-depth, -width / 2 - wall, wall, -width / 2),
    ]
    obstacles = [[rot(x0, y0), rot(x1, y0), rot(x1, y1), rot(x0, y1)] for x0, y0, x1, y1 in rects]
    start = rot(-depth - start_off, lateral)
    goal = rot(wall + goal_off, lateral)
    return make(obstacles, start, goal, bounds=(0, 0, 20, 20), radius=0.18, margin=0.05, name="u")


def closed_room(sides, radius, wall, goal_inside=True):
    """A regular ``sides``-gon room of wall slabs (touching at the corners) with the goal (or the start)
    shut inside: no path exists."""
    corners = [
        (10 + radius * math.cos(2 * math.pi * k / sides), 10 + radius * math.sin(2 * math.pi * k / sides))
        for k in range(sides)
    ]
    slabs = []
    for k in range(sides):
        (ax, ay), (bx, by) = corners[k], corners[(k + 1) % sides]
        nx, ny = (by - ay), -(bx - ax)
        n = math.hypot(nx, ny)
        nx, ny = nx / n * wall, ny / n * wall  # outward for counter-clockwise corners
        ex, ey = (
            (bx - ax) / math.hypot(bx - ax, by - ay) * wall,
            (by - ay) / math.hypot(bx - ax, by - ay) * wall,
        )
        slabs.append(
            [
                (ax - ex, ay - ey),
                (bx + ex, by + ey),
                (bx + ex + nx, by + ey + ny),
                (ax - ex + nx, ay - ey + ny),
            ]
        )
    inside, outside = (10.0, 10.0), (10.0 + radius + 2.5, 10.3)
    start, goal = (outside, inside) if goal_inside else (inside, outside)
    return make(slabs, start, goal, bounds=(0, 0, 20, 20), radius=0.18, margin=0.05, name="room")


def nearly_collinear(seed, count=5, size=100.0, offset=(0.0, 0.0)):
    """Star polygons with extra vertices placed on or within a few tolerances of their edges.

    The tolerance is ``1e-9 x size`` (planner.tolerance): each extra vertex sits at a random fraction of an
    edge, moved across it by 0, +-0.3, +-0.6, +-3 or +-30 tolerances, so that sweeps from nearby vertices
    see rays that are collinear within the tolerance from one end and not from the other.
    """
    rng = np.random.default_rng(seed)
    eps = 1e-9 * size
    base = random_polygons(seed, count=count, star=True).transformed(scale=size / 100.0)
    obstacles = []
    for o in base.obstacles:
        verts = list(o.vertices)
        out = []
        for k, a in enumerate(verts):
            b = verts[(k + 1) % len(verts)]
            out.append(a)
            for _ in range(int(rng.integers(0, 3))):
                t = rng.uniform(0.05, 0.95)
                ex, ey = b[0] - a[0], b[1] - a[1]
                n = math.hypot(ex, ey)
                d = eps * rng.choice([0.0, 0.3, -0.3, 0.6, -0.6, 3.0, -3.0, 30.0, -30.0])
                out.append((a[0] + t * ex - d * ey / n, a[1] + t * ey + d * ex / n))
            if len(out) >= 2 and out[-1] != a:
                out[out.index(a) + 1 :] = sorted(
                    out[out.index(a) + 1 :], key=lambda p, a=a: math.hypot(p[0] - a[0], p[1] - a[1])
                )
        obstacles.append([(x + offset[0], y + offset[1]) for x, y in out])
    x0, y0, x1, y1 = base.bounds
    return make(
        obstacles,
        (base.start[0] + offset[0], base.start[1] + offset[1]),
        (base.goal[0] + offset[0], base.goal[1] + offset[1]),
        (x0 + offset[0], y0 + offset[1], x1 + offset[0], y1 + offset[1]),
    )


def pillars():
    """Held-out: two convex pillars between start and goal in a 9 x 6 arena (never bundled)."""
    return make(
        [[(3.0, 1.2), (4.1, 1.6), (3.7, 3.4), (2.8, 2.9)], [(5.6, 3.2), (6.5, 3.0), (6.9, 4.8), (5.8, 5.1)]],
        (1.0, 3.0),
        (8.0, 3.4),
        bounds=(0, 0, 9, 6),
        radius=0.18,
        margin=0.05,
        name="pillars",
    )


# ---- polygon robots' scenes

RECT = [(-0.15, -0.15), (0.45, -0.15), (0.45, 0.15), (-0.15, 0.15)]
"""The issue's rectangle: r_in 0.15 m, r_out 0.474 m; with the 5 cm margin discs of 0.2 and 0.524 m."""
L_SHAPE = [(-0.2, -0.2), (0.5, -0.2), (0.5, 0.0), (0.1, 0.0), (0.1, 0.4), (-0.2, 0.4)]


def two_rooms(width: float, room: float = 4.0) -> dict:
    """Two square rooms of side ``room`` joined by a straight 2 m corridor of ``width``; the robot starts in
    the first, 1.5 m from its far wall (or in its middle), heading across the corridor."""
    c = room / 2
    lo, hi = c - width / 2, c + width / 2
    x0 = min(1.5, c)
    return {
        "format": "qfree-scene/1",
        "name": f"rooms_{width:g}",
        "bounds": [0, 0, 2 * room + 2, room],
        "robot": {"radius": 0.18},
        "margin": 0.05,
        "start": [x0, c, math.pi / 2],
        "goal": [2 * room + 2 - x0, c],
        "obstacles": [
            {"name": "wall_low", "vertices": [[room, 0], [room + 2, 0], [room + 2, lo], [room, lo]]},
            {"name": "wall_high", "vertices": [[room, hi], [room + 2, hi], [room + 2, room], [room, room]]},
        ],
    }


def two_bends(width: float) -> dict:
    """Room A, a corridor east, a junction, a corridor north, a junction, a corridor east, room B; the
    junctions are 1.4 m squares (the turning robot needs 1.05 m); the walls are the rest of the arena."""
    free = shapely.union_all(
        [
            box(0.2, 0.2, 3.0, 3.8),
            box(3.0, 2.0 - width / 2, 6.0, 2.0 + width / 2),
            box(6.0, 1.3, 7.4, 2.7),
            box(6.7 - width / 2, 2.7, 6.7 + width / 2, 5.5),
            box(6.0, 5.5, 7.4, 6.9),
            box(7.4, 6.2 - width / 2, 10.0, 6.2 + width / 2),
            box(10.0, 4.2, 13.8, 7.8),
        ]
    )
    walls = box(0, 0, 14, 8).difference(free)
    pieces = [p for part in shapely.get_parts(walls) for p in convex_decomposition(part)]
    return {
        "format": "qfree-scene/1",
        "name": "two_bends",
        "bounds": [0, 0, 14, 8],
        "robot": {"radius": 0.18},
        "margin": 0.05,
        "start": [1.5, 2.0, math.pi / 2],
        "goal": [12.0, 6.0],
        "obstacles": [
            {"name": f"w{k}", "vertices": [[float(x), float(y)] for x, y in p]} for k, p in enumerate(pieces)
        ],
    }
