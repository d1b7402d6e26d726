"""Scene files: the world a user describes (``qfree-scene/1``), loaded and validated once.

A scene is JSON, one object with exactly these fields::

    {"format": "qfree-scene/1", "name": "u_trap", "units": "m",
     "bounds": [xmin, ymin, xmax, ymax],
     "robot": {"radius": 0.18},             # optional
     "margin": 0.05,                        # optional
     "start": [x, y, theta], "goal": [x, y],
     "obstacles": [{"name": "wall", "vertices": [[x, y], ...], "height": 0.5}, ...]}

Malformed input raises one :class:`~planner.errors.SceneError` naming the file, the JSON path of the
field and the problem. Vertices may come in either orientation (stored counter-clockwise); a repeated
closing vertex and repeated consecutive vertices are dropped.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import shapely
from shapely.geometry import Polygon

from planner.errors import SceneError
from planner.tolerance import REL_TOL

FORMAT = "qfree-scene/1"
DEFAULT_ROBOT_RADIUS = 0.18
"""Radius of the simulated differential-drive robot [m]; the default footprint of a scene."""
DEFAULT_MARGIN = 0.05
"""Extra clearance added to the inflation [m]."""
DEFAULT_HEIGHT = 0.5
"""Obstacle height when a scene omits it [m]."""

_TOP_FIELDS = {"format", "name", "units", "bounds", "robot", "margin", "start", "goal", "obstacles"}
_REQUIRED = ("format", "name", "bounds", "start", "goal", "obstacles")
_OBSTACLE_FIELDS = {"name", "vertices", "height"}
_ROBOT_FIELDS = {"radius"}

Point = tuple[float, float]


@dataclass(frozen=True, slots=True)
class Obstacle:
    """A polygonal obstacle, extruded to ``height`` in the simulator."""

    name: str
    vertices: tuple[Point, ...]
    """Counter-clockwise, not closed (first vertex not repeated) [m]."""
    height: float
    """Height of the extruded prism [m]."""

    @property
    def polygon(self) -> Polygon:
        return Polygon(self.vertices)


@dataclass(frozen=True, slots=True)
class Scene:
    """A validated world: arena, robot footprint, start, goal and obstacles. SI units."""

    name: str
    bounds: tuple[float, float, float, float]
    """Arena ``(xmin, ymin, xmax, ymax)`` [m]; its walls are obstacles too."""
    robot_radius: float
    """Disc footprint radius [m]."""
    margin: float
    """Extra clearance added to the inflation [m]."""
    start: tuple[float, float, float]
    """``(x, y, theta)`` [m, m, rad]."""
    goal: Point
    """``(x, y)`` [m]."""
    obstacles: tuple[Obstacle, ...]
    source: str = field(default="<scene>", compare=False)
    """Where the scene came from (file path or ``<dict>``), for error messages."""

    @property
    def scale(self) -> float:
        """Largest side of the bounds [m]."""
        xmin, ymin, xmax, ymax = self.bounds
        return max(xmax - xmin, ymax - ymin)

    def to_dict(self) -> dict[str, Any]:
        """The scene as a ``qfree-scene/1`` JSON object."""
        return {
            "format": FORMAT,
            "name": self.name,
            "units": "m",
            "bounds": list(self.bounds),
            "robot": {"radius": self.robot_radius},
            "margin": self.margin,
            "start": list(self.start),
            "goal": list(self.goal),
            "obstacles": [
                {"name": o.name, "vertices": [list(v) for v in o.vertices], "height": o.height}
                for o in self.obstacles
            ],
        }

    def transformed(self, scale: float = 1.0, offset: Point = (0.0, 0.0), name: str | None = None) -> Scene:
        """The same scene scaled about the origin by ``scale`` then shifted by ``offset`` (heights too)."""
        dx, dy = offset

        def tr(p: tuple[float, ...]) -> Point:
            return (p[0] * scale + dx, p[1] * scale + dy)

        xmin, ymin, xmax, ymax = self.bounds
        return Scene(
            name=name or self.name,
            bounds=(*tr((xmin, ymin)), *tr((xmax, ymax))),
            robot_radius=self.robot_radius * scale,
            margin=self.margin * scale,
            start=(*tr(self.start), self.start[2]),
            goal=tr(self.goal),
            obstacles=tuple(
                Obstacle(o.name, tuple(tr(v) for v in o.vertices), o.height * scale) for o in self.obstacles
            ),
            source=self.source,
        )


# --------------------------------------------------------------------------------------------------
# loading


def _reject_constant(token: str) -> float:
    raise ValueError(f"non-finite number {token}")


def _checked_float(token: str) -> float:
    value = float(token)
    if not math.isfinite(value):
        raise ValueError(f"number {token} overflows to infinity")
    return value


def scenes_dir() -> Path:
    """The folder of bundled scenes (works from a checkout and from an installed wheel)."""
    return Path(str(resources.files("scenes")))


def bundled_scene_names() -> list[str]:
    return sorted(p.stem for p in scenes_dir().glob("*.json"))


def resolve_scene(name_or_path: str) -> Path:
    """A scene file from a path, or the bundled scene of that name."""
    path = Path(name_or_path)
    if path.suffix == ".json" or path.exists() or "/" in name_or_path:
        return path
    candidate = scenes_dir() / f"{name_or_path}.json"
    if candidate.exists():
        return candidate
    known = ", ".join(bundled_scene_names())
    raise SceneError(name_or_path, "", f"no such scene file or bundled scene (bundled: {known})")


def load_scene(name_or_path: str | Path) -> Scene:
    """Load and validate a scene by bundled name or file path."""
    path = resolve_scene(str(name_or_path))
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SceneError(source, "", "file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(source, "", f"cannot read file ({exc.__class__.__name__})") from None
    try:
        data = json.loads(text, parse_constant=_reject_constant, parse_float=_checked_float)
    except json.JSONDecodeError as exc:
        raise SceneError(
            source, "", f"not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}"
        ) from None
    except ValueError as exc:
        raise SceneError(source, "", f"not valid JSON: {exc}") from None
    return parse_scene(data, source)


def _number(source: str, where: str, value: Any, *, positive: bool = False, nonneg: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise SceneError(source, where, f"expected a number, got {_kind(value)}")
    value = float(value)
    if not math.isfinite(value):
        raise SceneError(source, where, "must be finite")
    if positive and value <= 0:
        raise SceneError(source, where, f"must be positive, got {value:g}")
    if nonneg and value < 0:
        raise SceneError(source, where, f"must not be negative, got {value:g}")
    return value


def _kind(value: Any) -> str:
    if value is None:
        return "null"
    return {bool: "a boolean", str: "a string", list: "a list", dict: "an object"}.get(
        type(value), type(value).__name__
    )


def _numbers(source: str, where: str, value: Any, count: int, what: str) -> tuple[float, ...]:
    if not isinstance(value, list):
        raise SceneError(source, where, f"expected {what}, got {_kind(value)}")
    if len(value) != count:
        raise SceneError(source, where, f"expected {what} ({count} numbers), got {len(value)} items")
    return tuple(_number(source, f"{where}[{i}]", v) for i, v in enumerate(value))


def _check_fields(source: str, where: str, obj: Mapping[str, Any], allowed: set[str]) -> None:
    unknown = sorted(set(obj) - allowed)
    if unknown:
        prefix = f"{where}." if where else ""
        raise SceneError(
            source, f"{prefix}{unknown[0]}", f"unknown field (allowed: {', '.join(sorted(allowed))})"
        )


def parse_scene(data: Any, source: str = "<dict>") -> Scene:
    """Validate a decoded ``qfree-scene/1`` object."""
    if not isinstance(data, dict):
        raise SceneError(source, "", f"expected a JSON object at top level, got {_kind(data)}")
    _check_fields(source, "", data, _TOP_FIELDS)
    for name in _REQUIRED:
        if name not in data:
            raise SceneError(source, name, "missing required field")
    if data["format"] != FORMAT:
        raise SceneError(source, "format", f"expected {FORMAT!r}, got {data['format']!r}")
    if not isinstance(data["name"], str) or not data["name"]:
        raise SceneError(source, "name", f"expected a non-empty string, got {_kind(data['name'])}")
    if data.get("units", "m") != "m":
        raise SceneError(source, "units", f"only 'm' is supported, got {data['units']!r}")

    bx0, by0, bx1, by1 = _numbers(source, "bounds", data["bounds"], 4, "[xmin, ymin, xmax, ymax]")
    if not (bx1 > bx0 and by1 > by0):
        raise SceneError(source, "bounds", "need xmin < xmax and ymin < ymax")
    bounds = (bx0, by0, bx1, by1)
    eps = REL_TOL * max(bx1 - bx0, by1 - by0)

    radius = DEFAULT_ROBOT_RADIUS
    if "robot" in data:
        robot = data["robot"]
        if not isinstance(robot, dict):
            raise SceneError(source, "robot", f"expected an object, got {_kind(robot)}")
        _check_fields(source, "robot", robot, _ROBOT_FIELDS)
        if "radius" in robot:
            radius = _number(source, "robot.radius", robot["radius"], nonneg=True)
    margin = _number(source, "margin", data["margin"], nonneg=True) if "margin" in data else DEFAULT_MARGIN

    # a start or goal outside the bounds is well-formed input: planning reports invalid_start / invalid_goal
    start = _numbers(source, "start", data["start"], 3, "[x, y, theta]")
    goal = _numbers(source, "goal", data["goal"], 2, "[x, y]")

    raw_obstacles = data["obstacles"]
    if not isinstance(raw_obstacles, list):
        raise SceneError(source, "obstacles", f"expected a list, got {_kind(raw_obstacles)}")
    obstacles = tuple(_parse_obstacle(source, i, o, bounds, eps) for i, o in enumerate(raw_obstacles))
    return Scene(
        name=data["name"],
        bounds=bounds,
        robot_radius=radius,
        margin=margin,
        start=(start[0], start[1], start[2]),
        goal=(goal[0], goal[1]),
        obstacles=obstacles,
        source=source,
    )


def _parse_obstacle(
    source: str, index: int, raw: Any, bounds: tuple[float, float, float, float], eps: float
) -> Obstacle:
    where = f"obstacles[{index}]"
    if not isinstance(raw, dict):
        raise SceneError(source, where, f"expected an object, got {_kind(raw)}")
    _check_fields(source, where, raw, _OBSTACLE_FIELDS)
    if "vertices" not in raw:
        raise SceneError(source, f"{where}.vertices", "missing required field")
    name = raw.get("name", f"obstacle{index}")
    if not isinstance(name, str) or not name:
        raise SceneError(source, f"{where}.name", f"expected a non-empty string, got {_kind(name)}")
    height = (
        _number(source, f"{where}.height", raw["height"], positive=True)
        if "height" in raw
        else DEFAULT_HEIGHT
    )

    vwhere = f"{where}.vertices"
    verts = raw["vertices"]
    if not isinstance(verts, list):
        raise SceneError(source, vwhere, f"expected a list of [x, y], got {_kind(verts)}")
    points = [_numbers(source, f"{vwhere}[{k}]", v, 2, "[x, y]") for k, v in enumerate(verts)]
    cleaned: list[Point] = []
    for x, y in points:
        if not cleaned or math.dist(cleaned[-1], (x, y)) > eps:
            cleaned.append((x, y))
    if len(cleaned) > 1 and math.dist(cleaned[0], cleaned[-1]) <= eps:
        cleaned.pop()
    if len(cleaned) < 3:
        raise SceneError(source, vwhere, f"a polygon needs at least 3 distinct vertices, got {len(cleaned)}")
    poly = Polygon(cleaned)
    scale = max(bounds[2] - bounds[0], bounds[3] - bounds[1])
    x0, y0 = cleaned[0]
    spread = max(
        abs((xa - x0) * (yb - y0) - (ya - y0) * (xb - x0))
        for (xa, ya), (xb, yb) in zip(cleaned[1:], cleaned[2:], strict=False)
    )
    if spread <= REL_TOL * scale * scale:
        raise SceneError(source, vwhere, "polygon has zero area (all vertices on one line)")
    if not poly.is_valid:
        reason = shapely.is_valid_reason(poly)
        where_at = ""
        if "[" in reason:
            coords = reason[reason.index("[") + 1 : reason.index("]")].split()
            where_at = f" at ({float(coords[0]):g}, {float(coords[1]):g})"
        raise SceneError(source, vwhere, f"polygon is self-intersecting{where_at}")
    if poly.area <= REL_TOL * scale * scale:
        raise SceneError(source, vwhere, "polygon has zero area")
    bx0, by0, bx1, by1 = bounds
    for k, (x, y) in enumerate(points):
        if not (bx0 - eps <= x <= bx1 + eps and by0 - eps <= y <= by1 + eps):
            raise SceneError(source, f"{vwhere}[{k}]", f"vertex ({x:g}, {y:g}) is outside bounds")
    if not poly.exterior.is_ccw:
        cleaned.reverse()
    return Obstacle(name=name, vertices=tuple(cleaned), height=height)
