"""An imported world made a ``qfree-scene/1``: its obstacles clipped to the bounds and named, a start, a goal
and a robot, checked by :func:`planner.scene.parse_scene` like any scene file."""

from __future__ import annotations

import re
from pathlib import Path

import shapely
from shapely.geometry import Polygon, box
from shapely.geometry.polygon import orient

from planner.errors import SceneError
from planner.scene import (
    DEFAULT_HEIGHT,
    DEFAULT_MARGIN,
    DEFAULT_ROBOT_RADIUS,
    FORMAT,
    MAX_OBSTACLES,
    MAX_VERTICES,
    Scene,
    parse_scene,
    printable,
)

KINDS = {".yaml": "ros-map", ".yml": "ros-map", ".world": "sdf", ".sdf": "sdf"}
"""What a file's suffix says it is."""
PAD = 1.0
"""An SDF world's default bounds: the box around its obstacles, start and goal, this much wider [m]."""


def safe_name(text: str, fallback: str = "imported") -> str:
    """A name the scene format accepts (letters, digits, ``.``, ``_``, ``-``; 1-64; no leading dot).

    >>> safe_name("my map (v2).yaml"), safe_name("...")
    ('my_map_v2_.yaml', 'imported')
    """
    name = re.sub(r"[^A-Za-z0-9._-]+", "_", text).lstrip(".")[:64]
    return name or fallback


def import_scene(
    path: str | Path,
    *,
    start: tuple[float, ...],
    goal: tuple[float, ...],
    robot: dict | None = None,
    margin: float = DEFAULT_MARGIN,
    name: str | None = None,
    tolerance: float | None = None,
    unknown: str = "occupied",
    sides: int | None = None,
    strict: bool = False,
    bounds: tuple[float, float, float, float] | None = None,
) -> tuple[dict, Scene, list[str]]:
    """Read a ROS map (``.yaml``) or a Gazebo world (``.world``/``.sdf``) and make it a scene: (the scene's
    JSON object, the checked :class:`Scene`, what was skipped, one line each)."""
    path = Path(path)
    kind = KINDS.get(path.suffix.lower())
    source = printable(str(path), 200)
    if kind is None:
        why = (
            "an SVG floor plan is not imported: its curves, transforms, strokes and units need a renderer to "
            "mean geometry; export the plan as a ROS map image (PGM/PNG + YAML) and import that"
            if path.suffix.lower() == ".svg"
            else "expected a ROS map's .yaml or a Gazebo .world/.sdf"
        )
        raise SceneError(source, "", why)
    skipped: list[str] = []
    if kind == "ros-map":
        from planner.importers.rosmap import map_polygons, read_ros_map

        grid = read_ros_map(path)
        area = grid.bounds
        shapes = [
            (f"cells{k}", p, DEFAULT_HEIGHT) for k, p in enumerate(map_polygons(grid, tolerance, unknown))
        ]
    else:
        from planner.importers.sdf import DEFAULT_SIDES, read_sdf

        world = read_sdf(path, sides or DEFAULT_SIDES, strict)
        skipped = world.skipped
        shapes = [(_model_of(p.name), p.polygon, p.height) for p in world.prisms]
        x0, y0, x1, y1 = shapely.union_all([s[1] for s in shapes]).bounds
        xs, ys = [x0, x1, start[0], goal[0]], [y0, y1, start[1], goal[1]]
        area = (min(xs) - PAD, min(ys) - PAD, max(xs) + PAD, max(ys) + PAD)
    if bounds is not None:
        area = bounds
    obstacles = _obstacles(shapes, area, source)
    data = {
        "format": FORMAT,
        "name": safe_name(name or path.stem),
        "units": "m",
        "bounds": [round(v, DECIMALS) + 0.0 for v in area],
        "robot": robot if robot is not None else {"radius": DEFAULT_ROBOT_RADIUS},
        "margin": margin,
        "start": list(start) if len(start) == 3 else [*start, 0.0],
        "goal": list(goal),
        "obstacles": obstacles,
    }
    return data, parse_scene(data, source), skipped


DECIMALS = 6
"""Imported coordinates are written to this many decimals (1 um: far below any import's tolerance, half a map
cell or a Gazebo shape's polygon, and enough to drop float noise such as 1.8875000000000002) [-]."""


def _rounded(ring: list) -> list[list[float]]:
    """A ring's vertices to :data:`DECIMALS` decimals, unless rounding would make the polygon invalid (two
    vertices a rounding apart): then as they are."""
    out = [[round(x, DECIMALS) + 0.0, round(y, DECIMALS) + 0.0] for x, y in ring]  # + 0.0: no -0.0
    return out if shapely.Polygon(out).is_valid else [[x, y] for x, y in ring]


def _model_of(where: str) -> str:
    """The model's name in a collision's path (``world/MODEL/link/collision``)."""
    parts = where.split("/")
    return parts[1] if parts[0] == "world" and len(parts) > 1 else parts[0]


def _obstacles(shapes, area, source: str) -> list[dict]:
    clip = box(*area)
    out: list[dict] = []
    used: dict[str, int] = {}
    vertices = 0
    for name, poly, height in shapes:
        piece = poly.intersection(clip)
        for part in getattr(piece, "geoms", [piece]):
            if not isinstance(part, Polygon) or part.is_empty or part.area <= 0:
                continue
            ring = _rounded(list(orient(shapely.Polygon(part.exterior), 1.0).exterior.coords)[:-1])
            base = safe_name(name, "obstacle")[:58]
            used[base] = used.get(base, 0) + 1
            label = base if used[base] == 1 else f"{base}-{used[base]}"
            out.append({"name": label, "vertices": ring, "height": min(height, 100.0)})
            vertices += len(ring)
    if len(out) > MAX_OBSTACLES or vertices > MAX_VERTICES:
        raise SceneError(
            source,
            "",
            f"the world makes {len(out)} obstacles of {vertices} vertices; a scene holds at most "
            f"{MAX_OBSTACLES} and {MAX_VERTICES}: simplify more (--tolerance) or import a part (--bounds)",
        )
    return out
