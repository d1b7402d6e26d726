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

from planner.plan import ExactPlanner, PlanResult, Status, prepare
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
