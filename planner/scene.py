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

import bisect
import difflib
import functools
import hashlib
import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.validation import explain_validity

from planner.errors import SceneError
from planner.tolerance import REL_TOL

FORMAT = "qfree-scene/1"
DEFAULT_ROBOT_RADIUS = 0.18
"""Radius of the simulated differential-drive robot [m]; the default footprint of a scene."""
DEFAULT_MARGIN = 0.05
"""Extra clearance added to the inflation [m]."""
DEFAULT_HEIGHT = 0.5
"""Obstacle height when a scene omits it [m]."""

MAX_FILE_BYTES = 16 * 1024 * 1024
"""Largest scene file read [bytes]."""
MAX_OBSTACLES = 5_000
"""Most obstacles in one scene [-]."""
MAX_VERTICES = 20_000
"""Most obstacle vertices in one scene, all obstacles together [-]."""
MAX_SIDE = 1e7
"""Largest side of the bounds [m]."""
MIN_SIDE = 1e-6
"""Smallest side of the bounds [m]."""
MAX_OFFSET = 1e6
"""Coordinates lie within this many times the bounds' largest side of the origin [-]: float64 rounding of
such a coordinate (2.2e-16 x 1e6 = 2.2e-10 of the side) stays 4.5 times under the length tolerance, so a
scene's numbers as given resolve every decision the tolerance policy makes (a 10 m arena may lie 1e7 m out:
map and UTM coordinates). The geometry itself runs in the bounds' local frame (:mod:`planner.tolerance`)."""
MAX_COORDINATE = 1e7
"""No coordinate lies farther than this from the origin [m] (the observation space's bound)."""
MAX_HEIGHT = 100.0
"""Tallest obstacle [m] (the top-down camera sits 500 m above the ground)."""
NAME_RULE = "1-64 characters of letters, digits, '.', '_' or '-', not starting with a dot"
_NAME = re.compile(r"[A-Za-z0-9_\-][A-Za-z0-9._\-]{0,63}")

_TOP_FIELDS = {"format", "name", "units", "bounds", "robot", "margin", "start", "goal", "obstacles", "expect"}
EXPECTS = ("pass", "no_path")
"""What a scene may expect of a run (its ``expect`` field; ``pass`` when it has none)."""
_REQUIRED = ("format", "name", "bounds", "start", "goal", "obstacles")
_OBSTACLE_FIELDS = {"name", "vertices", "height", "in_map", "in_world", "motion"}
_MOTION_FIELDS = {"waypoints", "speed", "times"}
MAX_MOTION_PERIOD = 3600.0
"""The longest a keyframed motion may take before it starts again [s]."""
MOTION_SLACK = 1e-3
"""How much farther than :data:`MAX_MOTION_SPEED` allows a keyframed stretch may go (rounding) [m]."""
MAX_MOTION_WAYPOINTS = 100
"""Most waypoints of one moving obstacle's motion [-]."""
MAX_MOTION_SPEED = 2.0
"""Fastest a moving obstacle may go [m/s]."""
_ROBOT_FIELDS = {"radius", "footprint", "profile", "urdf"}
ROBOT_NAME = re.compile(r"[a-z][a-z0-9_]{0,39}")
"""What a built-in robot profile's name looks like (the scene's ``robot.profile``)."""
MAX_URDF_PATH = 255
"""The longest ``robot.urdf`` path a scene may give [characters]."""
MAX_FOOTPRINT_VERTICES = 64
"""The most vertices a robot footprint may have."""

Point = tuple[float, float]


@dataclass(frozen=True, slots=True)
class Motion:
    """How an obstacle moves: at time t it is its polygon translated by p(t) - waypoints[0].

    Without ``times``, p(t) runs along ``waypoints`` from the first to the last and back, at ``speed``. With
    ``times`` (a keyframe's time for each waypoint, as a looped Gazebo pose animation has them), p(t) is the
    waypoints interpolated linearly in time, and after the last keyframe the motion starts again from the
    first; two equal times are a jump (the obstacle is moved, as a looped animation moves it back)."""

    waypoints: tuple[Point, ...]
    """At least two; the first is where the polygon is as given [m]."""
    speed: float
    """[m/s] (0 for a motion with ``times``)"""
    times: tuple[float, ...] | None = None
    """Each waypoint's keyframe time, from 0, never decreasing [s]; None: back and forth at ``speed``."""

    @property
    def length(self) -> float:
        """The polyline's length, one way [m]."""
        w = np.asarray(self.waypoints, float)
        return float(np.sum(np.hypot(*np.diff(w, axis=0).T)))

    def offset(self, t) -> np.ndarray:
        """The translation at time(s) ``t`` [s]: shape (2,) for a scalar, (n, 2) for n times [m].

        Examples:
            >>> Motion(((0.0, 0.0), (2.0, 0.0)), 1.0).offset([0.5, 2.0, 3.5]).tolist()
            [[0.5, 0.0], [2.0, 0.0], [0.5, 0.0]]
            >>> Motion(((0.0, 0.0), (2.0, 0.0)), 0.0, (0.0, 4.0)).offset([1.0, 5.0]).tolist()
            [[0.5, 0.0], [0.5, 0.0]]
        """
        if np.ndim(t) == 0:
            return np.array(self.at(float(t)))
        w = np.asarray(self.waypoints, float)
        ts = np.asarray(t, float)
        if self.times is not None:
            keys = np.asarray(self.times, float)
            s = np.mod(ts, keys[-1])
            k = np.clip(np.searchsorted(keys, s, side="right") - 1, 0, len(keys) - 2)
            span = keys[k + 1] - keys[k]
            frac = (s - keys[k]) / np.where(span > 0, span, 1.0)
            return w[k] + frac[:, None] * (w[k + 1] - w[k]) - w[0]
        _, seg, cum, total = _track(self.waypoints)
        seg, cum = np.asarray(seg), np.asarray(cum)
        s = np.mod(ts * self.speed, 2 * total)
        s = np.where(s > total, 2 * total - s, s)
        k = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1)
        frac = (s - cum[k]) / np.where(seg[k] > 0, seg[k], 1.0)
        pos = w[k] + frac[:, None] * (w[k + 1] - w[k])
        return pos - w[0]

    def at(self, t: float) -> tuple[float, float]:
        """:meth:`offset` at one time, as floats: the same operations, so the same numbers, without the
        arrays (a moving obstacle is placed at every physics step).

            >>> Motion(((0.0, 0.0), (2.0, 0.0)), 1.0).at(3.5)
            (0.5, 0.0)
        """
        w = self.waypoints
        if self.times is not None:
            keys = self.times
            s = t % keys[-1]
            k = min(max(bisect.bisect_right(keys, s) - 1, 0), len(keys) - 2)
            span = keys[k + 1] - keys[k]
            frac = (s - keys[k]) / (span if span > 0 else 1.0)
        else:
            w, seg, cum, total = _track(self.waypoints)
            s = (t * self.speed) % (2 * total)
            if s > total:
                s = 2 * total - s
            k = min(max(bisect.bisect_right(cum, s) - 1, 0), len(seg) - 1)
            frac = (s - cum[k]) / (seg[k] if seg[k] > 0 else 1.0)
        (x0, y0), (xa, ya), (xb, yb) = w[0], w[k], w[k + 1]
        return xa + frac * (xb - xa) - x0, ya + frac * (yb - ya) - y0

    def to_dict(self) -> dict[str, Any]:
        if self.times is not None:
            return {"waypoints": [list(p) for p in self.waypoints], "times": list(self.times)}
        return {"waypoints": [list(p) for p in self.waypoints], "speed": self.speed}


@functools.lru_cache(maxsize=256)
def _track(waypoints: tuple[Point, ...]):
    """A motion's polyline as (points, segment lengths, cumulative lengths, total), as plain floats."""
    w = np.asarray(waypoints, float)
    seg = np.hypot(*np.diff(w, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    return w.tolist(), seg.tolist(), cum.tolist(), float(cum[-1])


@dataclass(frozen=True, slots=True)
class Obstacle:
    """A polygonal obstacle, extruded to ``height`` in the simulator."""

    name: str
    vertices: tuple[Point, ...]
    """Counter-clockwise, not closed (first vertex not repeated) [m]."""
    height: float
    """Height of the extruded prism [m]."""
    in_map: bool = True
    """In the map a map-using agent is given (False: in the world only, an obstacle the map lacks)."""
    in_world: bool = True
    """In the world that is simulated and checked (False: a phantom, in the map only)."""
    motion: Motion | None = None
    """How it moves (None: it does not); a moving obstacle is never in a map, and the planner ignores it."""

    @property
    def polygon(self) -> Polygon:
        return Polygon(self.vertices)

    def polygon_at(self, t: float) -> Polygon:
        """The polygon at time ``t`` [s] (itself if it does not move)."""
        if self.motion is None:
            return self.polygon
        dx, dy = self.motion.offset(float(t))
        return Polygon([(x + dx, y + dy) for x, y in self.vertices])

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "name": self.name,
            "vertices": [list(v) for v in self.vertices],
            "height": self.height,
        }
        if not self.in_map:
            out["in_map"] = False
        if not self.in_world:
            out["in_world"] = False
        if self.motion is not None:
            out["motion"] = self.motion.to_dict()
        return out


@dataclass(frozen=True, slots=True)
class Scene:
    """A validated world: arena, robot footprint, start, goal and obstacles. SI units."""

    name: str
    bounds: tuple[float, float, float, float]
    """Arena ``(xmin, ymin, xmax, ymax)`` [m]; its walls are obstacles too."""
    robot_radius: float
    """Disc footprint radius [m]; for a ``footprint`` robot its circumscribed radius (the disc about the
    axle's midpoint that holds the footprint), so that code planning discs stays on the safe side."""
    margin: float
    """Extra clearance added to the inflation [m]."""
    start: tuple[float, float, float]
    """``(x, y, theta)`` [m, m, rad]."""
    goal: Point
    """``(x, y)`` [m]."""
    obstacles: tuple[Obstacle, ...]
    source: str = field(default="<scene>", compare=False)
    """Where the scene came from (file path or ``<dict>``), for error messages."""
    footprint: tuple[Point, ...] | None = None
    """A polygon robot: its vertices in the robot frame (x forward, y left, the origin at the midpoint of the
    wheel axle) [m]; None for a disc of ``robot_radius``."""
    goal_heading: float | None = None
    """The heading the robot must have at the goal [rad]; None: any."""
    expect: str = "pass"
    """What a run of the scene is expected to end as (:data:`EXPECTS`): ``pass`` (the goal reached in Q_free)
    or ``no_path`` (no collision-free path exists: a scene that tests that qfree says so); ``qfree check``
    passes a scene that ends as it expects."""
    robot_profile: str | None = None
    """A built-in robot the scene names (``robot: {"profile": "jackal"}``); the simulator dresses the scene
    in its shape (``sim.world.spec``), the planner alone plans the disc of ``robot_radius`` until it does."""
    robot_urdf: str | None = None
    """A robot's own URDF the scene names (``robot: {"urdf": "robot.urdf"}``), as written: relative to the
    scene's folder, read by the simulator (``sim.world.urdf``) and never from outside that folder."""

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
            "robot": (
                {"profile": self.robot_profile}
                if self.robot_profile is not None
                else {"urdf": self.robot_urdf}
                if self.robot_urdf is not None
                else {"footprint": [list(v) for v in self.footprint]}
                if self.footprint is not None
                else {"radius": self.robot_radius}
            ),
            "margin": self.margin,
            "start": list(self.start),
            "goal": list(self.goal) + ([self.goal_heading] if self.goal_heading is not None else []),
            "obstacles": [o.to_dict() for o in self.obstacles],
        } | ({"expect": self.expect} if self.expect != "pass" else {})

    @property
    def map_is_world(self) -> bool:
        """Every obstacle is in both the map and the world (a moving one never is)."""
        return all(o.in_map and o.in_world for o in self.obstacles)

    def as_world(self) -> Scene:
        """The world: the obstacles that exist (``in_world``), as a scene whose map is that world (but for the
        moving obstacles, which no map holds)."""
        kept = tuple(replace(o, in_map=o.motion is None) for o in self.obstacles if o.in_world)
        return replace(self, obstacles=kept)

    def as_map(self) -> Scene:
        """The map a map-using agent is given: the obstacles it believes in (``in_map``)."""
        kept = tuple(replace(o, in_world=True) for o in self.obstacles if o.in_map)
        return replace(self, obstacles=kept)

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
                replace(o, vertices=tuple(tr(v) for v in o.vertices), height=o.height * scale)
                for o in self.obstacles
            ),
            source=self.source,
            footprint=None
            if self.footprint is None
            else tuple((x * scale, y * scale) for x, y in self.footprint),
            goal_heading=self.goal_heading,
        )


# --------------------------------------------------------------------------------------------------
# loading


class _DuplicateField(ValueError):
    pass


def _unique(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateField(key)
        out[key] = value
    return out


class _BadNumber(str):
    """A JSON number that is not a finite float (NaN, +-Infinity, overflow, too many digits), kept as its
    text so that validation can name the field it stands in."""


def _constant(token: str) -> _BadNumber:
    return _BadNumber(token)


def _float(token: str) -> float | _BadNumber:
    value = float(token)
    return value if math.isfinite(value) else _BadNumber(token)


def _int(token: str) -> int | _BadNumber:
    # Python refuses to parse integers of more than 4300 digits; any beyond float range is not finite
    if len(token.lstrip("-")) > 309:
        return _BadNumber(token)
    value = int(token)
    return value if abs(value) <= 1.8e308 else _BadNumber(token)


def scene_digest(scene: Scene) -> str:
    """SHA-256 of the scene's canonical JSON (sorted keys, no spaces), in hex: the same scene gives the same
    digest whatever file it came from (its ``expect`` left out: the same task). The one digest of a scene
    (reports, sweeps, caches)."""
    data = {k: v for k, v in scene.to_dict().items() if k != "expect"}  # a test's expectation, not the task
    text = json.dumps(data, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def printable(text: str, limit: int = 80) -> str:
    """``text`` safe for one terminal line: control characters, escapes and lone surrogates escaped,
    cut to ``limit`` characters."""
    out = "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)
    return out if len(out) <= limit else out[: limit - 3] + "..."


def scenes_dir() -> Path:
    """The folder of bundled scenes (works from a checkout and from an installed wheel)."""
    return Path(str(resources.files("scenes")))


def bundled_scene_names() -> list[str]:
    return sorted(p.stem for p in scenes_dir().glob("*.json"))


def resolve_scene(name_or_path: str) -> Path:
    """A scene file from a path, or the bundled scene of that name (also when a folder of that name is in
    the working directory: ``qfree run u_trap --out u_trap`` twice)."""
    if not name_or_path:
        raise SceneError("<scene>", "", "the scene argument is empty (give a bundled name or a file path)")
    path = Path(name_or_path)
    candidate = scenes_dir() / f"{name_or_path}.json"
    bundled = "/" not in name_or_path and _NAME.fullmatch(name_or_path) and candidate.exists()
    if bundled and path.is_dir():  # a folder of the same name (a run's --out) is no scene file
        return candidate
    if path.suffix == ".json" or path.exists() or "/" in name_or_path:
        return path
    if bundled:
        return candidate
    names = bundled_scene_names()
    close = difflib.get_close_matches(name_or_path.replace("-", "_").lower(), names, n=1, cutoff=0.6)
    hint = f"did you mean {close[0]!r}? " if close else ""
    raise SceneError(
        printable(name_or_path),
        "",
        f"no such scene file or bundled scene ({hint}bundled: {', '.join(names)})",
    )


def _shown(path: Path) -> str:
    """How errors and reports name a scene file: ``bundled:NAME`` for a bundled scene (the same on every
    machine, wherever the package is installed), else the path as given."""
    try:
        if path.suffix == ".json" and path.resolve().parent == scenes_dir().resolve():
            return f"bundled:{path.stem}"
    except (OSError, RuntimeError):  # RuntimeError: a symbolic link loop (Python 3.11's resolve)
        pass
    return printable(str(path), 200)


def read_limited(path: Path, source: str, limit: int = MAX_FILE_BYTES) -> bytes:
    """A regular file's bytes, at most ``limit`` of them: a missing file, a folder or device, one that cannot
    be read or one that is larger is a one-line :class:`SceneError` naming ``source`` (untrusted input
    decides nothing about how much is read)."""
    try:
        if path.is_symlink() and not path.exists():
            raise SceneError(source, "", "a symbolic link that loops or points to nothing")
        if not path.exists():
            raise SceneError(source, "", "file not found")
        if not path.is_file():
            raise SceneError(source, "", "not a regular file")
        with path.open("rb") as f:
            raw = f.read(limit + 1)
    except OSError as exc:
        raise SceneError(source, "", f"cannot read file ({exc.strerror or exc.__class__.__name__})") from None
    if len(raw) > limit:
        raise SceneError(source, "", f"file is larger than the {limit // 2**20} MiB limit")
    return raw


def load_scene(name_or_path: str | Path) -> Scene:
    """Load and validate a scene by bundled name or file path.

    Only a regular file of at most :data:`MAX_FILE_BYTES` is read; UTF-8 with or without a byte-order mark.
    """
    path = resolve_scene(str(name_or_path))
    source = _shown(path)
    raw = read_limited(path, source)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise SceneError(
            source, "", f"not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start})"
        ) from None
    try:
        data = json.loads(
            text, parse_constant=_constant, parse_float=_float, parse_int=_int, object_pairs_hook=_unique
        )
    except json.JSONDecodeError as exc:
        raise SceneError(
            source, "", f"not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}"
        ) from None
    except _DuplicateField as exc:
        raise SceneError(
            source, printable(str(exc), 60), "duplicate field (a field may appear once)"
        ) from None
    except RecursionError:
        raise SceneError(source, "", "not valid JSON for a scene: nested too deep") from None
    return parse_scene(data, source)


def _number(source: str, where: str, value: Any, *, positive: bool = False, nonneg: bool = False) -> float:
    if isinstance(value, _BadNumber):
        raise SceneError(source, where, f"expected a finite number, got {printable(value, 40)}")
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise SceneError(source, where, f"expected a number, got {_kind(value)}")
    value = float(value)
    if not math.isfinite(value):
        raise SceneError(source, where, f"expected a finite number, got {value}")
    if positive and value <= 0:
        raise SceneError(source, where, f"must be positive, got {value:g}")
    if nonneg and value < 0:
        raise SceneError(source, where, f"must not be negative, got {value:g}")
    return value


def _kind(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, _BadNumber):
        return f"the number {printable(value, 40)}"
    return {bool: "a boolean", str: "a string", list: "a list", dict: "an object"}.get(
        type(value), type(value).__name__
    )


def _name(source: str, where: str, value: Any) -> str:
    """A name: a safe file stem (it names output files) that prints as itself on a terminal."""
    if not isinstance(value, str):
        raise SceneError(source, where, f"expected a string, got {_kind(value)}")
    if not value:
        raise SceneError(source, where, f"must not be empty ({NAME_RULE})")
    if not _NAME.fullmatch(value):
        raise SceneError(source, where, f"must be {NAME_RULE}, got {printable(repr(value), 60)}")
    return value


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
    """Validate a decoded ``qfree-scene/1`` object.

    >>> s = parse_scene({"format": "qfree-scene/1", "name": "box", "bounds": [0, 0, 4, 3],
    ...                  "start": [0.5, 0.5, 0], "goal": [3.5, 2.5],
    ...                  "obstacles": [{"vertices": [[2, 1], [1.5, 1], [1.5, 2], [2, 2]]}]})
    >>> s.robot_radius, s.obstacles[0].name, s.obstacles[0].polygon.area
    (0.18, 'obstacle0', 0.5)
    >>> parse_scene({"format": "qfree-scene/1", "name": "x", "bounds": [0, 0, 1, 1],
    ...              "start": [0, 0, 0], "goal": [1, 1], "obstacles": [], "colour": "red"})
    Traceback (most recent call last):
    planner.errors.SceneError: <dict>: colour: unknown field (allowed: ...)
    """
    name = _top(source, data)
    bounds, side, eps = _bounds(source, data["bounds"])
    radius, footprint = (
        _robot(source, data["robot"], side) if "robot" in data else (DEFAULT_ROBOT_RADIUS, None)
    )
    named = _named_robot(source, data["robot"]) if "robot" in data else (None, None)
    margin = _number(source, "margin", data["margin"], nonneg=True) if "margin" in data else DEFAULT_MARGIN
    if margin > side:
        raise SceneError(source, "margin", f"{margin:g} m is larger than the bounds ({side:g} m)")
    start, goal, with_heading = _ends(source, data["start"], data["goal"], bounds, eps)
    obstacles = _obstacles(source, data["obstacles"], bounds, eps)
    expect = data.get("expect", "pass")
    if expect not in EXPECTS:
        shown = printable(repr(expect), 40)
        raise SceneError(source, "expect", f"must be one of {', '.join(EXPECTS)}, got {shown}")
    return Scene(
        name=name,
        bounds=bounds,
        robot_radius=radius,
        margin=margin,
        start=(start[0], start[1], start[2]),
        goal=(goal[0], goal[1]),
        obstacles=obstacles,
        source=source,
        footprint=footprint,
        goal_heading=goal[2] if with_heading else None,
        robot_profile=named[0],
        robot_urdf=named[1],
        expect=expect,
    )


def _top(source: str, data: Any) -> str:
    """The top level: an object of known fields with the required ones, the format, the units; its name."""
    if not isinstance(data, dict):
        raise SceneError(source, "", f"expected a JSON object at top level, got {_kind(data)}")
    _check_fields(source, "", data, _TOP_FIELDS)
    for name in _REQUIRED:
        if name not in data:
            raise SceneError(source, name, "missing required field")
    if data["format"] != FORMAT:
        raise SceneError(source, "format", f"expected {FORMAT!r}, got {data['format']!r}")
    name = _name(source, "name", data["name"])
    if data.get("units", "m") != "m":
        raise SceneError(source, "units", f"only 'm' is supported, got {data['units']!r}")
    return name


def _bounds(source: str, raw: Any) -> tuple[tuple[float, float, float, float], float, float]:
    """``bounds``: the arena, its largest side within the limits and its coordinates within the tolerance
    policy's range; (bounds, largest side, the length tolerance)."""
    bx0, by0, bx1, by1 = _numbers(source, "bounds", raw, 4, "[xmin, ymin, xmax, ymax]")
    if not (bx1 > bx0 and by1 > by0):
        raise SceneError(source, "bounds", "need xmin < xmax and ymin < ymax")
    side = max(bx1 - bx0, by1 - by0)
    if not (MIN_SIDE <= side <= MAX_SIDE):  # an infinite side (1e308 - -1e308) fails this too
        raise SceneError(
            source,
            "bounds",
            f"the largest side must be between {MIN_SIDE:g} and {MAX_SIDE:g} m, got {side:g}",
        )
    reach = MAX_OFFSET * side
    for k, v in enumerate((bx0, by0, bx1, by1)):
        if abs(v) > MAX_COORDINATE:
            problem = f"{v:g} is more than {MAX_COORDINATE:g} m from the origin"
            raise SceneError(source, f"bounds[{k}]", problem)
        if abs(v) > reach:
            raise SceneError(
                source,
                f"bounds[{k}]",
                f"{v:g} is more than {MAX_OFFSET:g} times the bounds' largest side from the origin "
                "(the tolerance policy's coordinate range)",
            )
    return (bx0, by0, bx1, by1), side, REL_TOL * side


def _robot(source: str, robot: Any, side: float) -> tuple[float, tuple[Point, ...] | None]:
    """``robot``: a disc's radius or a polygon's footprint, no larger than the arena; (radius, footprint or
    None)."""
    radius = DEFAULT_ROBOT_RADIUS
    footprint = None
    if not isinstance(robot, dict):
        raise SceneError(source, "robot", f"expected an object, got {_kind(robot)}")
    _check_fields(source, "robot", robot, _ROBOT_FIELDS)
    if "radius" in robot and "footprint" in robot:
        raise SceneError(source, "robot", "give radius (a disc) or footprint (a polygon), not both")
    if "radius" in robot:
        radius = _number(source, "robot.radius", robot["radius"], nonneg=True)
        if radius > side:
            raise SceneError(source, "robot.radius", f"{radius:g} m is larger than the bounds ({side:g} m)")
    if "footprint" in robot:
        footprint = _footprint(source, robot["footprint"])
        radius = max(math.hypot(x, y) for x, y in footprint)
        if radius > side:
            raise SceneError(
                source,
                "robot.footprint",
                f"reaches {radius:g} m from the axle, more than the bounds ({side:g} m)",
            )
    return radius, footprint


def _named_robot(source: str, robot: dict) -> tuple[str | None, str | None]:
    """``robot.profile`` (a built-in robot's name) or ``robot.urdf`` (a relative path to a URDF file), alone:
    (profile, urdf), each None where not given."""
    given = [k for k in ("profile", "urdf") if k in robot]
    if not given:
        return None, None
    if len(robot) > 1:
        others = ", ".join(sorted(set(robot) - {given[0]}))
        raise SceneError(
            source, "robot", f"{given[0]} names the whole robot: give it alone, not with {others}"
        )
    value = robot[given[0]]
    if not isinstance(value, str):
        raise SceneError(source, f"robot.{given[0]}", f"expected a string, got {_kind(value)}")
    if given[0] == "profile":
        if not ROBOT_NAME.fullmatch(value):
            shown = printable(repr(value), 40)
            raise SceneError(source, "robot.profile", f"not a robot profile's name: {shown}")
        return value, None
    if not value or len(value) > MAX_URDF_PATH or "\0" in value or not value.endswith(".urdf"):
        shown = printable(repr(value), 40)
        raise SceneError(
            source,
            "robot.urdf",
            f"a relative path to a .urdf file of at most {MAX_URDF_PATH} characters: {shown}",
        )
    if value.startswith("/") or ".." in value.replace("\\", "/").split("/"):
        raise SceneError(
            source, "robot.urdf", "must stay inside the scene's folder (no absolute path, no ..)"
        )
    return None, value


def _ends(source: str, raw_start: Any, raw_goal: Any, bounds, eps: float):
    """``start`` [x, y, theta] and ``goal`` [x, y] or [x, y, heading], both inside the bounds (inside them
    but in an obstacle, or too near one for the robot, is an outcome: invalid_start / invalid_goal);
    (start, goal, whether the goal has a heading)."""
    bx0, by0, bx1, by1 = bounds
    start = _numbers(source, "start", raw_start, 3, "[x, y, theta]")
    with_heading = isinstance(raw_goal, list) and len(raw_goal) == 3
    goal = _numbers(source, "goal", raw_goal, 3 if with_heading else 2, "[x, y] or [x, y, heading]")
    for where, pt in (("start", start), ("goal", goal)):
        x, y = pt[0], pt[1]
        if not (bx0 - eps <= x <= bx1 + eps and by0 - eps <= y <= by1 + eps):
            raise SceneError(
                source,
                where,
                f"({x:g}, {y:g}) is outside the bounds [{bx0:g}, {by0:g}, {bx1:g}, {by1:g}]",
            )
    return start, goal, with_heading


def _obstacles(source: str, raw_obstacles: Any, bounds, eps: float) -> tuple[Obstacle, ...]:
    """``obstacles``: a list within the limits of obstacles and of vertices in all, each one checked
    (:func:`_parse_obstacle`)."""
    if not isinstance(raw_obstacles, list):
        raise SceneError(source, "obstacles", f"expected a list, got {_kind(raw_obstacles)}")
    if len(raw_obstacles) > MAX_OBSTACLES:
        raise SceneError(
            source, "obstacles", f"{len(raw_obstacles)} obstacles, more than the limit {MAX_OBSTACLES}"
        )
    total = sum(
        len(o["vertices"])
        for o in raw_obstacles
        if isinstance(o, dict) and isinstance(o.get("vertices"), list)
    )
    if total > MAX_VERTICES:
        raise SceneError(source, "obstacles", f"{total} vertices in all, more than the limit {MAX_VERTICES}")
    return tuple(_parse_obstacle(source, i, o, bounds, eps) for i, o in enumerate(raw_obstacles))


def _footprint(source: str, raw: Any) -> tuple[Point, ...]:
    """``robot.footprint``: 3 to 64 [x, y] vertices of a simple polygon with a positive area."""
    where = "robot.footprint"
    if not isinstance(raw, list):
        raise SceneError(source, where, f"expected a list of [x, y] vertices, got {_kind(raw)}")
    if not 3 <= len(raw) <= MAX_FOOTPRINT_VERTICES:
        raise SceneError(source, where, f"needs 3 to {MAX_FOOTPRINT_VERTICES} vertices, got {len(raw)}")
    vertices = tuple(_numbers(source, f"{where}[{k}]", v, 2, "[x, y]") for k, v in enumerate(raw))
    poly = Polygon(vertices)
    if not poly.is_valid:
        raise SceneError(source, where, f"polygon is not simple ({printable(explain_validity(poly), 80)})")
    if not poly.area > 0:
        raise SceneError(source, where, "polygon has no area")
    return tuple((float(x), float(y)) for x, y in vertices)


def _parse_obstacle(  # noqa: C901 (a validator: each branch one check and its one-line error)
    source: str, index: int, raw: Any, bounds: tuple[float, float, float, float], eps: float
) -> Obstacle:
    where = f"obstacles[{index}]"
    if not isinstance(raw, dict):
        raise SceneError(source, where, f"expected an object, got {_kind(raw)}")
    _check_fields(source, where, raw, _OBSTACLE_FIELDS)
    if "vertices" not in raw:
        raise SceneError(source, f"{where}.vertices", "missing required field")
    name = _name(source, f"{where}.name", raw["name"]) if "name" in raw else f"obstacle{index}"
    height = (
        _number(source, f"{where}.height", raw["height"], positive=True)
        if "height" in raw
        else DEFAULT_HEIGHT
    )
    if height > MAX_HEIGHT:
        raise SceneError(source, f"{where}.height", f"at most {MAX_HEIGHT:g} m, got {height:g}")

    vwhere = f"{where}.vertices"
    verts = raw["vertices"]
    if not isinstance(verts, list):
        raise SceneError(source, vwhere, f"expected a list of [x, y], got {_kind(verts)}")
    points = [_numbers(source, f"{vwhere}[{k}]", v, 2, "[x, y]") for k, v in enumerate(verts)]
    bx0, by0, bx1, by1 = bounds
    for k, (x, y) in enumerate(points):  # first: a far-away vertex makes every later test meaningless
        if not (bx0 - eps <= x <= bx1 + eps and by0 - eps <= y <= by1 + eps):
            raise SceneError(source, f"{vwhere}[{k}]", f"vertex ({x:g}, {y:g}) is outside bounds")
    cleaned: list[Point] = []
    index_of: list[int] = []
    for k, (x, y) in enumerate(points):
        if not cleaned or math.dist(cleaned[-1], (x, y)) > eps:
            cleaned.append((x, y))
            index_of.append(k)
    if len(cleaned) > 1 and math.dist(cleaned[0], cleaned[-1]) <= eps:
        cleaned.pop()
        index_of.pop()
    if len(cleaned) < 3:
        raise SceneError(source, vwhere, f"a polygon needs at least 3 distinct vertices, got {len(cleaned)}")
    seen: dict[Point, int] = {}
    for (x, y), k in zip(cleaned, index_of, strict=True):
        key = (x, y)
        if key in seen:
            raise SceneError(
                source,
                f"{vwhere}[{k}]",
                f"repeats vertex [{seen[key]}] ({x:g}, {y:g}): the polygon touches itself there",
            )
        seen[key] = k
    poly = Polygon(cleaned)
    scale = max(bounds[2] - bounds[0], bounds[3] - bounds[1])
    x0, y0 = cleaned[0]
    far = max(cleaned, key=lambda p: (p[0] - x0) ** 2 + (p[1] - y0) ** 2)
    spread = max(abs((xa - x0) * (far[1] - y0) - (ya - y0) * (far[0] - x0)) for xa, ya in cleaned)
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
    if not poly.exterior.is_ccw:
        cleaned.reverse()
    flags = {}
    for flag in ("in_map", "in_world"):
        if flag in raw:
            if not isinstance(raw[flag], bool):
                raise SceneError(source, f"{where}.{flag}", f"expected true or false, got {_kind(raw[flag])}")
            flags[flag] = raw[flag]
    if flags.get("in_map") is False and flags.get("in_world") is False:
        raise SceneError(
            source,
            where,
            f"obstacle {name!r} is in neither the map nor the world (in_map and in_world false)",
        )
    motion = None
    if "motion" in raw:
        motion = _parse_motion(source, f"{where}.motion", raw["motion"], poly, bounds, eps)
        if flags.get("in_map") is True:
            raise SceneError(source, f"{where}.in_map", "a moving obstacle is never in a map (must be false)")
        if flags.get("in_world") is False:
            raise SceneError(source, f"{where}.in_world", "a moving obstacle is in the world (must be true)")
        flags["in_map"] = False
    return Obstacle(name=name, vertices=tuple(cleaned), height=height, motion=motion, **flags)


def _parse_motion(source: str, where: str, raw: Any, poly: Polygon, bounds, eps: float) -> Motion:
    if not isinstance(raw, dict):
        raise SceneError(source, where, f"expected an object, got {_kind(raw)}")
    _check_fields(source, where, raw, _MOTION_FIELDS)
    timed = "times" in raw
    if timed and "speed" in raw:
        raise SceneError(
            source, f"{where}.speed", "give speed (back and forth) or times (keyframes), not both"
        )
    for key in ("waypoints", "times" if timed else "speed"):
        if key not in raw:
            raise SceneError(source, f"{where}.{key}", "missing required field")
    speed = 0.0
    if not timed:
        speed = _number(source, f"{where}.speed", raw["speed"], positive=True)
        if speed > MAX_MOTION_SPEED:
            raise SceneError(source, f"{where}.speed", f"at most {MAX_MOTION_SPEED:g} m/s, got {speed:g}")
    pts = raw["waypoints"]
    if not isinstance(pts, list):
        raise SceneError(source, f"{where}.waypoints", f"expected a list of [x, y], got {_kind(pts)}")
    if not (2 <= len(pts) <= MAX_MOTION_WAYPOINTS):
        raise SceneError(
            source, f"{where}.waypoints", f"needs 2 to {MAX_MOTION_WAYPOINTS} waypoints, got {len(pts)}"
        )
    waypoints = [_numbers(source, f"{where}.waypoints[{k}]", v, 2, "[x, y]") for k, v in enumerate(pts)]
    x0, y0 = waypoints[0]
    bx0, by0, bx1, by1 = bounds
    px0, py0, px1, py1 = poly.bounds
    for k, (x, y) in enumerate(waypoints):
        dx, dy = x - x0, y - y0
        inside_x = bx0 - eps <= px0 + dx and px1 + dx <= bx1 + eps
        if not (inside_x and by0 - eps <= py0 + dy and py1 + dy <= by1 + eps):
            raise SceneError(
                source, f"{where}.waypoints[{k}]", f"moves the obstacle outside bounds at ({x:g}, {y:g})"
            )
    times = _motion_times(source, f"{where}.times", raw["times"], waypoints) if timed else None
    motion = Motion(tuple((float(x), float(y)) for x, y in waypoints), speed, times)
    if motion.length <= eps:
        raise SceneError(source, f"{where}.waypoints", "the waypoints do not go anywhere (zero length)")
    return motion


def _motion_times(source: str, where: str, raw: Any, waypoints) -> tuple[float, ...]:
    """A keyframed motion's times: one a waypoint, the first 0, never decreasing, the last positive and at
    most :data:`MAX_MOTION_PERIOD`; no stretch between two keyframes faster than :data:`MAX_MOTION_SPEED`
    by more than :data:`MOTION_SLACK` (two equal times, a jump, excepted)."""
    if not isinstance(raw, list):
        raise SceneError(source, where, f"expected a list of times [s], got {_kind(raw)}")
    if len(raw) != len(waypoints):
        raise SceneError(source, where, f"needs one time a waypoint ({len(waypoints)}), got {len(raw)}")
    times = tuple(_number(source, f"{where}[{k}]", v) for k, v in enumerate(raw))
    if times[0] != 0:
        raise SceneError(source, f"{where}[0]", f"the first keyframe is at 0 s, got {times[0]:g}")
    if not 0 < times[-1] <= MAX_MOTION_PERIOD:
        raise SceneError(
            source,
            f"{where}[{len(times) - 1}]",
            f"the last keyframe is after 0 s and at most {MAX_MOTION_PERIOD:g} s, got {times[-1]:g}",
        )
    for k in range(1, len(times)):
        span = times[k] - times[k - 1]
        if span < 0:
            raise SceneError(source, f"{where}[{k}]", f"earlier than the keyframe before ({times[k]:g} s)")
        step = math.dist(waypoints[k], waypoints[k - 1])
        if span > 0 and step > MAX_MOTION_SPEED * span + MOTION_SLACK:
            raise SceneError(
                source,
                f"{where}[{k}]",
                f"the obstacle would go {step / span:.3g} m/s to this keyframe "
                f"(at most {MAX_MOTION_SPEED:g})",
            )
    return tuple(float(t) for t in times)
