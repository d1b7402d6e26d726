"""The BARN benchmark's protocol and metric, as the BARN Challenge's ``run.py`` defines them
(github.com/Daffan/the-barn-challenge; Perille et al., "Benchmarking Metric Ground Navigation", SSRR 2020).

- The worlds: ``jackal_helper/worlds/BARN/world_N.world`` (N = 0 to 299), each with its reference path
  ``path_files/path_N.npy``: grid cells (row, column) of a 0.15 m grid, which ``run.py`` converts to metres
  (:func:`cell_to_metres`) and puts between the start and the goal.
- A run: the Jackal starts at (-2.25, 3) facing +y; it succeeds when it comes within 1 m of the goal
  (-2.25, 13); it ends at a collision (any contact but the ground's), or at 100 s of simulated time counted
  from when it has moved 0.1 m from the start.
- Its score: ``1[success] * OT / clip(AT, 2 OT, 8 OT)``, AT the time it took, OT the optimal time, the
  reference path's length over 2 m/s (the Jackal's top speed); a success scores 0.125 to 0.5. From April 2022
  to February 2024 (the history of ``run.py``) the clip's lower bound was 4 OT, so a success scored
  0.125 to 0.25: :func:`score` takes the lower bound.
- The local test: worlds 0, 6, 12, ..., 294 (:data:`LOCAL_TEST`), 10 runs each; a world's score is its runs'
  mean, the benchmark's the worlds' mean.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planner.errors import SceneError
from planner.scene import printable

START = (-2.25, 3.0, 1.57)
"""Where every run starts (x, y [m], heading [rad]): ``run.py``'s INIT_POSITION for worlds 0 to 299."""
GOAL = (-2.25, 13.0)
"""The goal (x, y) [m]: the start plus ``run.py``'s GOAL_POSITION (0, 10)."""
SUCCESS_RADIUS = 1.0
"""A run succeeds once the robot is within this of the goal [m]."""
TIME_LIMIT = 100.0
"""A run ends at this much simulated time [s]..."""
MOVED = 0.1
"""... counted from when the robot is this far from the start [m]."""
TOP_SPEED = 2.0
"""The optimal time is the reference path over this speed [m/s]."""
CELL = 0.15
"""The worlds' grid: cylinders of radius 0.075 m on 0.15 m centres [m]."""
WORLDS = 300
LOCAL_TEST = tuple(range(0, WORLDS, 6))
"""The challenge's local test: every sixth world (50)."""
FLOOR = 2.0
"""The metric's lower clip on the time taken, in optimal times (since February 2024; 4.0 before) [-]."""
OLD_FLOOR = 4.0
"""The lower clip of the metric from April 2022 to February 2024 [-]."""
CEILING = 8.0
"""The metric's upper clip, in optimal times [-]."""
STATUSES = ("succeeded", "collided", "timeout")
"""The challenge's words for how a run ended (``run.py``'s ``status``)."""
MAX_PATH_BYTES = 1 << 20
"""A path file larger than this is refused before it is read [B]."""


def cell_to_metres(row: float, col: float) -> tuple[float, float]:
    """A reference path's grid cell in metres, as ``run.py``'s ``path_coord_to_gazebo_coord``."""
    r = CELL / 2
    return (row * CELL - r - 30 * CELL, col * CELL + r + 5)


def reference_path(cells: np.ndarray) -> np.ndarray:
    """The reference path in metres: the start, the cells converted, the goal (as ``run.py`` builds it)."""
    pts = [cell_to_metres(float(a), float(b)) for a, b in cells]
    return np.array([START[:2], *pts, GOAL], float)


def optimal_time(cells: np.ndarray) -> float:
    """The reference path's length over :data:`TOP_SPEED` [s]."""
    path = reference_path(cells)
    return float(np.sum(np.hypot(*np.diff(path, axis=0).T))) / TOP_SPEED


def score(success: bool, actual: float, optimal: float, floor: float = FLOOR) -> float:
    """One run's score: ``1[success] * OT / clip(AT, floor OT, 8 OT)``."""
    if not success:
        return 0.0
    return optimal / min(max(actual, floor * optimal), CEILING * optimal)


def read_path(path: Path) -> np.ndarray:
    """A ``path_N.npy`` file's cells, (n, 2) whole numbers; a file that is not one is a one-line
    :class:`~planner.errors.SceneError` naming it. Read without pickles (the file is untrusted)."""
    source = printable(str(path), 200)
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise SceneError(source, "path", f"cannot be read ({exc.strerror})") from None
    if size > MAX_PATH_BYTES:
        raise SceneError(source, "path", f"larger than {MAX_PATH_BYTES >> 20} MiB")
    try:
        cells = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise SceneError(source, "path", f"not a NumPy array file ({exc})") from None
    if cells.ndim != 2 or cells.shape[1] != 2 or len(cells) < 1:
        raise SceneError(source, "path", f"expected (n, 2) grid cells, got shape {cells.shape}")
    if not np.issubdtype(cells.dtype, np.integer):
        raise SceneError(source, "path", f"expected whole-number grid cells, got {cells.dtype}")
    if cells.min() < -1 or cells.max() > 60:
        raise SceneError(source, "path", "a cell lies outside the world's grid")
    return cells.astype(int)


@dataclass(frozen=True)
class BarnWorld:
    """One world of the benchmark: its index, its ``.world`` file and its reference path file."""

    index: int
    world: Path
    path: Path


_WORLD = re.compile(r"world_(\d+)\.world")


def find_worlds(root: Path) -> dict[int, BarnWorld]:
    """The BARN worlds under ``root``: a clone of the challenge's repository (its
    ``jackal_helper/worlds/BARN``), or a folder holding ``world_N.world`` and ``path_files/path_N.npy`` (or
    ``path_N.npy`` beside them). A folder with no world, or a world without its path file, is a one-line
    :class:`~planner.errors.SceneError`."""
    root = Path(root)
    source = printable(str(root), 200)
    if not root.is_dir():
        raise SceneError(source, "PATH", "not a folder")
    folder = next((f for f in (root / "jackal_helper" / "worlds" / "BARN", root) if f.is_dir()), root)
    if not any(folder.glob("world_*.world")):
        folder = root
    found: dict[int, BarnWorld] = {}
    for world in sorted(folder.glob("world_*.world")):
        m = _WORLD.fullmatch(world.name)
        if m is None or not 0 <= int(m.group(1)) < WORLDS:
            continue
        n = int(m.group(1))
        candidates = (folder / "path_files" / f"path_{n}.npy", folder / f"path_{n}.npy")
        path = next((p for p in candidates if p.is_file()), None)
        if path is None:
            raise SceneError(printable(str(world), 200), "path", f"no path_files/path_{n}.npy beside it")
        found[n] = BarnWorld(n, world, path)
    if not found:
        raise SceneError(source, "PATH", "holds no BARN world (world_N.world, N 0 to 299)")
    return found


def indices(text: str, words: str) -> tuple[int, ...]:
    """``--worlds`` given as indices and ranges (``0,6,10-20``), each once, in the order given; anything else
    is a ValueError that names the other choices (``words``)."""
    wanted: list[int] = []
    for part in text.split(","):
        lo, sep, hi = part.strip().partition("-")
        if not lo.isdigit() or (sep and not hi.isdigit()):
            raise ValueError(f"--worlds: {words}, or indices like 0,6,10-20, got {text!r}")
        wanted += range(int(lo), int(hi) + 1) if sep else [int(lo)]
    return tuple(dict.fromkeys(wanted))


def world_list(text: str, found: dict[int, BarnWorld]) -> tuple[int, ...]:
    """``--worlds``: ``local`` (the local test), ``all``, or indices (``0,6,10-20``), each one found."""
    if text == "local":
        wanted = LOCAL_TEST
    elif text == "all":
        wanted = tuple(range(WORLDS))
    else:
        wanted = indices(text, "local, all")
    missing = [n for n in wanted if n not in found]
    if missing:
        shown = ", ".join(map(str, missing[:5])) + (" ..." if len(missing) > 5 else "")
        raise ValueError(f"--worlds: {len(missing)} not found ({shown})")
    return tuple(wanted)


SIDES = 8
"""A BARN cylinder is imported as the regular 8-gon that contains it (:mod:`planner.importers.sdf`)."""


def barn_scene(world: BarnWorld, sides: int = SIDES):
    """The world as a qfree scene: its cylinders (each the ``sides``-gon that contains it), the protocol's
    start and goal, and the ``jackal`` profile as its robot; a world that does not parse is a one-line
    :class:`~planner.errors.SceneError` naming the file."""
    from planner.importers.scene import import_scene

    _, scene, _ = import_scene(
        world.world,
        start=START,
        goal=GOAL,
        robot={"profile": "jackal"},
        name=f"barn_{world.index}",
        sides=sides,
    )
    return scene


def check_path(world: BarnWorld, scene, cells: np.ndarray) -> None:
    """A reference path that does not match its world (it runs through one of the world's cylinders: a path
    file of another world, or a world edited after its path was made) is a one-line
    :class:`~planner.errors.SceneError` naming the path file."""
    import shapely

    line = shapely.LineString(reference_path(cells))
    for o in scene.obstacles:
        if o.polygon.intersects(line):
            x, y = o.polygon.centroid.coords[0]
            raise SceneError(
                printable(str(world.path), 200),
                "path",
                f"the reference path runs through {printable(o.name, 60)} at ({x:.3f}, {y:.3f}) of "
                f"{world.world.name}: not this world's path",
            )
