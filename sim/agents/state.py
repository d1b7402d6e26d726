"""What an agent keeps between decisions and how far ahead it commits: measured, to place it by numbers.

The lecture's columns differ in two things an agent's code can be measured for:

- **state** (:func:`state_bytes`): the bytes of memory the agent holds from one decision to the next, its
  own attributes followed through lists, dicts, tuples, numpy arrays, shapely geometries and R-trees, and the
  objects (and closures) they hold, each object counted once, a number or a string
  each time it is held (``sys.getsizeof`` for Python objects,
  ``nbytes`` for arrays, 16 bytes a coordinate for geometries). Its configuration (``cfg``: constants, not
  memory) and what it records only to be reported (:data:`RECORDS`: the boundary points followed, kept for
  the Bug bounds, the steps each behaviour won, the plans' wall-clock times) are left out. A reactive agent
  keeps a few numbers; a behaviour-based one keeps modes, hit points
  and the boundary it follows; a map user keeps its map's model and its plan;
- **look-ahead** (:func:`look_ahead_m`): the farthest point of the path the agent has committed to (its
  ``waypoints``), from where it stands [m]. Beyond its lidar's range, it plans past what it senses.

The episode loop samples both every :data:`EVERY` decisions and at the end
(:func:`sim.episode.loop.run_episode` reports the largest of each).
"""

from __future__ import annotations

import math
import sys
import types

import numpy as np

EVERY = 50
"""Decisions between two samples of the state and the look-ahead [-]."""

RECORDS = ("walked", "sources", "plan_ms")
"""Attributes an agent keeps for its report, never for a decision [-]."""

_SCALARS = (str, bytes, int, float, bool, complex, np.generic)
_SKIP = (types.ModuleType, type, types.BuiltinFunctionType)


def _size(obj, seen: set[int]) -> int:
    if isinstance(obj, _SCALARS) or obj is None:
        # never shared by identity: whether two equal numbers or strings are one object depends on the
        # process's history (small-int cache, interning), and the count must not
        return sys.getsizeof(obj)
    if id(obj) in seen or isinstance(obj, _SKIP):
        return 0
    seen.add(id(obj))
    if isinstance(obj, np.ndarray):
        return int(obj.nbytes) + 112
    try:
        import shapely

        if isinstance(obj, shapely.Geometry):
            return 16 * int(shapely.get_num_coordinates(obj)) + 64
        if isinstance(obj, shapely.STRtree):
            return sum(_size(g, seen) for g in obj.geometries) + 64 * len(obj.geometries)
    except ImportError:  # pragma: no cover - shapely is a core dependency
        pass
    n = sys.getsizeof(obj, 64)
    if isinstance(obj, dict):
        return n + sum(_size(k, seen) + _size(v, seen) for k, v in obj.items())
    if isinstance(obj, list | tuple | set | frozenset):
        return n + sum(_size(x, seen) for x in obj)
    if isinstance(obj, types.FunctionType | types.MethodType):
        f = obj.__func__ if isinstance(obj, types.MethodType) else obj
        held = [c.cell_contents for c in (f.__closure__ or ()) if _filled(c)]
        if isinstance(obj, types.MethodType):
            held.append(obj.__self__)
        return n + sum(_size(x, seen) for x in held)
    if hasattr(obj, "__dict__"):
        # an attribute is an 8-byte slot and its value: not the instance dict's own size, which depends on
        # what other instances of the class the process made before (CPython's shared-key dicts)
        n += sum(8 + _size(v, seen) for v in vars(obj).values())
    for name in getattr(type(obj), "__slots__", ()):
        if hasattr(obj, name):
            n += _size(getattr(obj, name), seen)
    return n


def _filled(cell) -> bool:
    try:
        cell.cell_contents  # noqa: B018
    except ValueError:
        return False
    return True


def state_bytes(agent) -> int:
    """Bytes the agent holds between decisions (its attributes but ``cfg``, each object once) [B]."""
    seen = {id(getattr(agent, k)) for k in ("cfg", *RECORDS) if hasattr(agent, k)}
    return sum(8 + _size(v, seen) for k, v in vars(agent).items() if k not in ("cfg", *RECORDS))


def look_ahead_m(agent, pose) -> float:
    """The farthest committed path point from ``pose`` (x, y, ...) [m]; 0 for an agent without a path."""
    pts = getattr(agent, "waypoints", None) or ()
    x, y = float(pose[0]), float(pose[1])
    return max((math.hypot(float(p[0]) - x, float(p[1]) - y) for p in pts), default=0.0)
