"""A ROS ``map_server`` occupancy map (a YAML file and its PGM or PNG image) as qfree obstacles.

The YAML's fields are read as Nav2's ``map_io`` reads them: ``image`` (relative to the YAML's folder),
``resolution`` [m/cell], ``origin`` [x, y, yaw] (the pose of the lower-left cell's lower-left corner),
``negate``, ``occupied_thresh``, ``free_thresh`` and ``mode`` (``trinary``, the default, ``scale`` or
``raw``). A pixel's shade is the mean of its colour channels on [0, 1] (in trinary mode an alpha channel is
averaged in, as map_io does), its occupancy ``1 - shade`` (``shade`` with ``negate``); a cell is occupied
above ``occupied_thresh``, free below ``free_thresh`` and unknown between them (in scale mode a transparent
pixel is unknown too, and the cells between the thresholds, which map_io scales to 1-99, count as unknown
here: qfree's world is free or not; in raw mode the pixel value 0-100 is the occupancy in percent, anything
else unknown). The image's top row is the map's far edge (largest y).

The cells become polygons exactly, then simplified: the occupied (and, by default, unknown) cells are
unioned into polygons whose edges are the cells' edges, simplified within 0.45 of the tolerance and grown
by half of it (so every such cell stays covered, and no polygon reaches farther than the tolerance over a
free cell: the world keeps every obstacle the map holds), and each polygon with holes is cut across each
hole into pieces without holes (the scene format holds simple polygons; the hole stays free). O(cells) to
read and classify the grid, then shapely's union of one rectangle per run of cells (equal runs of
consecutive rows merged first).
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from shapely.affinity import rotate, translate
from shapely.geometry import LineString, MultiPolygon, Polygon, box
from shapely.ops import split

from planner.errors import SceneError
from planner.scene import printable, read_limited

MAX_MAP_CELLS = 25_000_000
"""The most cells a map image may have (5000 x 5000): checked from the image's header, before decoding."""
MAX_IMAGE_BYTES = 256 * 1024 * 1024
"""The largest map image file read [bytes]."""
MODES = ("trinary", "scale", "raw")
UNKNOWN = ("occupied", "free")
_YAML_FIELDS = {"image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode"}
_REQUIRED = ("image", "resolution", "origin", "occupied_thresh", "free_thresh")


@dataclass(frozen=True)
class OccupancyMap:
    """A decoded map: ``cells[i, j]`` is row i from the bottom (y grows with i), column j (x grows with j):
    1 occupied, 0 free, -1 unknown."""

    cells: np.ndarray
    resolution: float
    origin: tuple[float, float, float]
    source: str

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """The map's extent in the world, axis-aligned (a map turned by its yaw: the box around it)."""
        h, w = self.cells.shape
        ox, oy, yaw = self.origin
        rect = rotate(
            box(0, 0, w * self.resolution, h * self.resolution), yaw, origin=(0, 0), use_radians=True
        )
        x0, y0, x1, y1 = translate(rect, ox, oy).bounds
        return (x0, y0, x1, y1)


def read_ros_map(yaml_path: str | Path) -> OccupancyMap:
    """Read and check a map's YAML and decode its image; every problem is a one-line :class:`SceneError`
    naming the file and the field."""
    import yaml

    path = Path(yaml_path)
    source = printable(str(path), 200)
    meta = _yaml(path, source, yaml)
    image_name = meta["image"]
    if not isinstance(image_name, str) or not image_name.strip():
        raise SceneError(source, "image", "expected the image file's name")
    image = Path(image_name) if Path(image_name).is_absolute() else path.parent / image_name
    resolution = _number(source, "resolution", meta["resolution"])
    if not resolution > 0:
        raise SceneError(source, "resolution", f"must be > 0 m per cell, got {resolution:g}")
    origin = meta["origin"]
    if not isinstance(origin, list) or len(origin) != 3:
        raise SceneError(source, "origin", "expected [x, y, yaw]")
    ox, oy, yaw = (_number(source, f"origin[{k}]", v) for k, v in enumerate(origin))
    occ_th = _number(source, "occupied_thresh", meta["occupied_thresh"])
    free_th = _number(source, "free_thresh", meta["free_thresh"])
    if not (0.0 <= free_th < occ_th <= 1.0):
        raise SceneError(
            source,
            "free_thresh",
            f"need 0 <= free_thresh < occupied_thresh <= 1, got {free_th:g}, {occ_th:g}",
        )
    negate = meta.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise SceneError(source, "negate", f"expected 0 or 1, got {printable(repr(negate), 40)}")
    mode = meta.get("mode", "trinary")
    if mode not in MODES:
        raise SceneError(
            source, "mode", f"expected one of {', '.join(MODES)}, got {printable(repr(mode), 40)}"
        )
    pixels = _image(image, source)
    cells = classify(pixels, mode, bool(negate), occ_th, free_th)
    return OccupancyMap(np.flipud(cells), resolution, (ox, oy, yaw), source)


def classify(pixels: np.ndarray, mode: str, negate: bool, occ_th: float, free_th: float) -> np.ndarray:
    """Cells of an image (rows top to bottom, as stored): 1 occupied, 0 free, -1 unknown, as map_io's
    thresholds give them. ``pixels`` is H x W (grey), H x W x 3 (BGR) or H x W x 4 (BGRA), uint8 or uint16.

    >>> classify(np.array([[0, 254, 205]], np.uint8), "trinary", False, 0.65, 0.196).tolist()
    [[1, 0, -1]]
    """
    scale = 65535.0 if pixels.dtype == np.uint16 else 255.0
    px = pixels.astype(np.float64) / scale
    alpha = None
    if px.ndim == 3:
        colour, alpha = (px[..., :3], px[..., 3]) if px.shape[2] == 4 else (px[..., :3], None)
        if mode == "trinary" and alpha is not None:
            shade = (colour.sum(axis=2) + alpha) / 4.0
        else:
            shade = colour.mean(axis=2)
    else:
        shade = px
    out = np.full(shade.shape, -1, np.int8)
    if mode == "raw":
        value = np.rint(shade * 255.0)
        known = (value >= 0) & (value <= 100)
        out[known & (value / 100.0 > occ_th)] = 1
        out[known & (value / 100.0 < free_th)] = 0
        return out
    occ = shade if negate else 1.0 - shade
    out[occ > occ_th] = 1
    out[occ < free_th] = 0
    if mode == "scale" and alpha is not None:
        out[alpha < 1.0] = -1
    return out


def map_polygons(
    grid: OccupancyMap, tolerance: float | None = None, unknown: str = "occupied"
) -> list[Polygon]:
    """The map's obstacles as simple polygons in the world frame (see the module's docstring)."""
    if unknown not in UNKNOWN:
        raise ValueError(f"unknown must be one of {', '.join(UNKNOWN)}, got {unknown!r}")
    tol = 0.5 * grid.resolution if tolerance is None else tolerance
    if not (tol >= 0 and math.isfinite(tol)):
        raise ValueError(f"tolerance must be a finite number >= 0 [m], got {tol!r}")
    blocked = (grid.cells == 1) | ((grid.cells == -1) if unknown == "occupied" else False)
    shapes = cell_union(blocked)  # in cells
    res = grid.resolution
    ox, oy, yaw = grid.origin
    out: list[Polygon] = []
    for poly in shapes:
        world = shapely.affinity.scale(poly, res, res, origin=(0, 0))
        if tol > 0:
            # the simplified boundary lies within 0.45 tol of the cells' (both ways: Douglas-Peucker), and a
            # round buffer of 0.5 tol in 2 segments a quadrant reaches at least 0.5 cos(pi/8) = 0.46 tol out:
            # every blocked cell stays covered, and nothing reaches over 0.95 tol past the blocked cells
            world = world.simplify(0.45 * tol, preserve_topology=True).buffer(0.5 * tol, quad_segs=2)
        world = translate(rotate(world, yaw, origin=(0, 0), use_radians=True), ox, oy)
        out.extend(_without_holes(world))
    return [p for p in out if p.area > 0]


def cell_union(mask: np.ndarray) -> list[Polygon]:
    """The union of the true cells of a grid as polygons in cell units (cell (i, j) is the unit square at
    x = j, y = i), their edges on the cells' edges.

    >>> [p.area for p in cell_union(np.array([[1, 1, 0], [0, 1, 0]], bool))]
    [3.0]
    """
    rects = []
    h, w = mask.shape
    prev: dict[tuple[int, int], int] = {}  # run (j0, j1) -> the row where its rectangle began
    for i in range(h + 1):
        row = mask[i] if i < h else np.zeros(w, bool)
        padded = np.concatenate(([False], row, [False]))
        edges = np.flatnonzero(padded[1:] != padded[:-1])
        runs = set(zip(edges[0::2].tolist(), edges[1::2].tolist(), strict=True))
        for run, start in list(prev.items()):
            if run not in runs:
                rects.append(box(run[0], start, run[1], i))
                del prev[run]
        for run in runs:
            prev.setdefault(run, i)
    if not rects:
        return []
    merged = shapely.union_all(rects)
    parts = merged.geoms if isinstance(merged, MultiPolygon) else [merged]
    return [
        shapely.Polygon(p.exterior, p.interiors) for p in parts if isinstance(p, Polygon) and not p.is_empty
    ]


def _without_holes(poly) -> list[Polygon]:
    """A polygon with holes cut into pieces without holes, across each hole (a vertical line through a point
    inside it): the pieces cover the polygon and leave every hole free."""
    parts = list(poly.geoms) if hasattr(poly, "geoms") else [poly]
    out: list[Polygon] = []
    while parts:
        p = parts.pop()
        if not isinstance(p, Polygon) or p.is_empty:
            continue
        if not p.interiors:
            out.append(shapely.Polygon(p.exterior))
            continue
        x = Polygon(p.interiors[0]).representative_point().x
        _, y0, _, y1 = p.bounds
        pieces = split(p, LineString([(x, y0 - 1.0), (x, y1 + 1.0)]))
        parts.extend(g for g in pieces.geoms if isinstance(g, Polygon))
    return out


def _yaml(path: Path, source: str, yaml) -> dict:
    raw = read_limited(path, source)
    try:
        meta = yaml.safe_load(raw.decode("utf-8-sig"))
    except UnicodeDecodeError:
        raise SceneError(source, "", "not UTF-8 text") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1} column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or exc.__class__.__name__
        raise SceneError(source, "", f"not valid YAML: {printable(str(problem), 80)}{where}") from None
    if not isinstance(meta, dict):
        raise SceneError(source, "", "expected a YAML mapping (image: ..., resolution: ..., origin: ...)")
    for field in _REQUIRED:
        if field not in meta:
            raise SceneError(source, field, "missing required field of a ROS map")
    unknown = sorted(str(k) for k in meta if k not in _YAML_FIELDS)
    if unknown:
        raise SceneError(
            source, printable(unknown[0], 40), f"unknown field (allowed: {', '.join(sorted(_YAML_FIELDS))})"
        )
    return meta


def _number(source: str, field: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise SceneError(source, field, f"expected a finite number, got {printable(repr(value), 40)}")
    return float(value)


def image_size(data: bytes) -> tuple[int, int] | None:
    """(width, height) from a PNG's or a binary/ASCII PGM's header, without decoding it; None for another
    format.

    >>> image_size(b"P5\\n# made by hand\\n640 480\\n255\\n")
    (640, 480)
    """
    if data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR" and len(data) >= 24:
        return struct.unpack(">II", data[16:24])
    if data[:2] in (b"P2", b"P5"):
        tokens: list[bytes] = []
        for line in data[2:4096].split(b"\n"):
            line = line.split(b"#", 1)[0]
            tokens.extend(line.split())
            if len(tokens) >= 2:
                try:
                    return int(tokens[0]), int(tokens[1])
                except ValueError:
                    return None
    return None


def _image(image: Path, yaml_source: str) -> np.ndarray:
    import cv2

    source = printable(str(image), 200)
    raw = read_limited(image, source, MAX_IMAGE_BYTES)
    size = image_size(raw)
    if size is None:
        raise SceneError(source, "", "not a PGM or PNG image (the formats a ROS map is saved in)")
    w, h = size
    if w < 1 or h < 1 or w * h > MAX_MAP_CELLS:
        raise SceneError(source, "", f"a map of {w} x {h} cells: qfree reads 1 to {MAX_MAP_CELLS:,} cells")
    level = cv2.utils.logging.getLogLevel()
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)  # its warnings are our one line
    try:
        pixels = cv2.imdecode(np.frombuffer(raw, np.uint8), cv2.IMREAD_UNCHANGED)
    finally:
        cv2.utils.logging.setLogLevel(level)
    if pixels is None or pixels.shape[:2] != (h, w):
        raise SceneError(source, "", "the image does not decode")
    return pixels
