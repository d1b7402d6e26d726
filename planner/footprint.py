"""A polygon robot's exact disc bounds: the first step of planning it in (x, y, theta).

A footprint F is a simple polygon in the robot frame (x forward, y left, the origin at the midpoint of the
wheel axle). It contains the disc of its *inscribed* radius about the origin, r_in, the origin's distance to
F's boundary (0 when the origin is not inside F), and lies inside the disc of its *circumscribed* radius,
r_out, its farthest vertex from the origin. Grown by the scene's margin m, the same holds for r_in + m and
r_out + m. So at every heading theta

    C-obst(disc r_in + m)  is inside  C-obst(F at theta, grown by m)  is inside  C-obst(disc r_out + m)

and two verdicts are proofs, from the disc C-spaces qfree already builds exactly (:class:`ExactPlanner`):

- no path for the inscribed disc: no motion of F in (x, y, theta) exists, since its reference point's track
  would be one for the inscribed disc (``no_path``, or an invalid start or goal);
- a path for the circumscribed disc: F follows it at any heading, turning anywhere (``any_heading``).

Otherwise (``undecided``) only a planner in (x, y, theta) can tell.

Examples:
    >>> rect = [(-0.15, -0.15), (0.45, -0.15), (0.45, 0.15), (-0.15, 0.15)]
    >>> round(inscribed_radius(rect), 3), round(circumscribed_radius(rect), 3)
    (0.15, 0.474)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Literal

import shapely
from shapely.geometry import Point, Polygon

from planner.plan import (
    BOTTLENECK_TOLERANCE,
    ExactPlanner,
    PlanResult,
    Status,
    bottleneck,
    invalid_reason,
    prepare,
)
from planner.scene import Scene

Verdict = Literal["no_path", "any_heading", "undecided"]


def footprint_polygon(vertices) -> Polygon:
    """The footprint as a shapely polygon; ``ValueError`` unless it is simple with a positive area."""
    poly = Polygon([(float(x), float(y)) for x, y in vertices])
    if len(poly.exterior.coords) < 4 or not poly.is_valid or not poly.area > 0:
        raise ValueError("a footprint must be a simple polygon with a positive area")
    return poly


def inscribed_radius(vertices) -> float:
    """The largest disc about the origin inside the footprint: the origin's distance to its boundary, 0 when
    the origin is not strictly inside."""
    poly = footprint_polygon(vertices)
    origin = Point(0.0, 0.0)
    return float(poly.exterior.distance(origin)) if poly.contains(origin) else 0.0


def circumscribed_radius(vertices) -> float:
    """The smallest disc about the origin holding the footprint: its farthest vertex's distance."""
    poly = footprint_polygon(vertices)
    return max(math.hypot(x, y) for x, y in poly.exterior.coords)


@dataclass(frozen=True, slots=True)
class DiscBounds:
    """What the inscribed and circumscribed discs prove about a footprint's planning problem."""

    inscribed: float
    """r_in [m] (before the margin)."""
    circumscribed: float
    """r_out [m] (before the margin)."""
    verdict: Verdict
    inner: PlanResult
    """The inscribed disc's plan (radius r_in + margin)."""
    outer: PlanResult | None
    """The circumscribed disc's plan (radius r_out + margin); None when the inscribed disc proved no path."""

    @property
    def path(self) -> list[tuple[float, float]] | None:
        """A path valid at any heading (``any_heading``), else None."""
        return (
            list(self.outer.waypoints) if self.verdict == "any_heading" and self.outer is not None else None
        )


def disc_bounds(scene: Scene, vertices, margin: float | None = None) -> DiscBounds:
    """The two disc plans of ``scene`` for the footprint ``vertices`` grown by ``margin`` (default the
    scene's), from the scene's start to its goal, and what they prove."""
    m = scene.margin if margin is None else margin
    r_in, r_out = inscribed_radius(vertices), circumscribed_radius(vertices)
    start, goal = scene.start[:2], scene.goal[:2]
    inner = _disc(scene, r_in, m).query(start, goal)
    if inner.status is not Status.SOLVED:
        return DiscBounds(r_in, r_out, "no_path", inner, None)
    outer = _disc(scene, r_out, m).query(start, goal)
    verdict: Verdict = "any_heading" if outer.status is Status.SOLVED else "undecided"
    return DiscBounds(r_in, r_out, verdict, inner, outer)


def _disc(scene: Scene, radius: float, margin: float) -> ExactPlanner:
    """The exact planner of the disc of ``radius`` grown by ``margin`` in ``scene``'s world, from the
    process's store of prepared planners (:func:`planner.plan.prepare`: many queries of one world, one
    build)."""
    disc = replace(scene, robot_radius=radius, margin=margin, footprint=None)  # its key holds the radius
    if radius + margin <= 0:
        return ExactPlanner.prepare(disc)  # says why it cannot
    return prepare(disc)


def gap(scene: Scene, polygon: Polygon) -> float:
    """The exact distance from a placed footprint to the nearest standing obstacle or wall [m]; 0 when it
    touches or overlaps one, or leaves the arena."""
    xmin, ymin, xmax, ymax = scene.bounds
    if not shapely.box(xmin, ymin, xmax, ymax).contains(polygon):
        return 0.0
    walls = shapely.box(xmin, ymin, xmax, ymax).exterior
    bodies = [Polygon(o.vertices) for o in scene.obstacles if o.motion is None]
    return float(min([walls.distance(polygon)] + [b.distance(polygon) for b in bodies]))


def narrowest_width(vertices) -> float:
    """The footprint's narrowest width: the least distance between two parallel lines holding it, attained
    with one line along an edge of its convex hull (the rotating calipers' fact) [m]."""
    hull = footprint_polygon(vertices).convex_hull
    pts = shapely.get_coordinates(hull.exterior)[:-1]
    best = math.inf
    for (ax, ay), (bx, by) in zip(pts, list(pts[1:]) + [pts[0]], strict=True):
        nx, ny = by - ay, ax - bx
        norm = math.hypot(nx, ny)
        if norm > 0:
            best = min(best, max(abs((px - ax) * nx + (py - ay) * ny) for px, py in pts) / norm)
    return best


def reason(scene: Scene, status: Status, vertices, heading: float | None = None) -> str | None:
    """Why a footprint robot's plan ended with ``status``: an invalid start or goal
    (:func:`planner.plan.invalid_reason`), or for no path the free space's bottleneck against the footprint's
    narrowest width grown by the margin on both sides (:func:`planner.plan.bottleneck`); None when solved."""
    if status is not Status.NO_PATH:
        return invalid_reason(scene, status, footprint=vertices, heading=heading)
    m = scene.margin
    width = narrowest_width(vertices) + 2 * m
    outer = circumscribed_radius(vertices) + m
    b = bottleneck(scene, outer)
    if b.at is None:
        return "the start and the goal are in separate parts of the free space: not even a point gets through"
    x, y = b.at
    where = f"at ({x:.3g}, {y:.3g}) between {b.between[0]!r} and {b.between[1]!r}"
    if abs(b.width - width) <= 2 * BOTTLENECK_TOLERANCE:
        return (
            f"the way narrows to {b.width:.3f} m {where}, the footprint's own {width:.3f} m at its narrowest "
            f"(its width + 2 x margin {m:g}): no room to spare on the lattice"
        )
    if b.width < width:
        return (
            f"the way narrows to {b.width:.2f} m {where}: the footprint needs {width:.2f} m at its narrowest "
            f"(its {width - 2 * m:.2f} m width + 2 x margin {m:g})"
        )
    if b.width < 2 * outer - 2 * BOTTLENECK_TOLERANCE:
        return (
            f"the way is {b.width:.2f} m wide at its narrowest, {where}, more than the footprint's "
            f"{width:.2f} m (its narrowest width + 2 x margin {m:g}), but no sequence of turns and drives "
            "on the lattice fits it through"
        )
    return (
        f"a disc holding the footprint at every heading (radius {outer:.2f} m with the margin) gets through, "
        "but the lattice finds no path at its resolution"
    )
