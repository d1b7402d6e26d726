"""numba's compiled kernels: whether this machine has them cached, and a notice before they compile.

The rotational sweep, the footprint robot's Minkowski sums and its lattice search are compiled by numba with
``cache=True``: the first use on a machine compiles them (seconds), later ones load the cache. A program
that talks to a person sets :data:`notice` (the command line does, on a terminal), and :func:`announce` calls
it once per kernel module, before the first call, when that module's cache is missing or older than its
source (numba's own rule for a stale cache). planner/ itself prints nothing.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from types import ModuleType

notice: Callable[[str], None] | None = None
"""Called with a one-line notice before a kernel module compiles (None: say nothing)."""
_asked: set[str] = set()


def cached(module: ModuleType) -> bool:
    """Whether every compiled function of ``module`` has a cache index at least as new as its source."""
    source = getattr(module, "__file__", None)
    stamp = os.path.getmtime(source) if source and os.path.exists(source) else 0.0
    for value in vars(module).values():
        cache = getattr(value, "_cache", None)
        index = getattr(getattr(cache, "_cache_file", None), "_index_path", None)
        if index is None:
            continue
        if not os.path.exists(index) or os.path.getmtime(index) < stamp:
            return False
    return True


def announce(name: str, what: str) -> None:
    """Tell :data:`notice`, once per module and process, that ``what`` (the imported kernel module ``name``)
    compiles now, if it is not cached."""
    if notice is None or name in _asked or name not in sys.modules:
        return
    _asked.add(name)
    if not cached(sys.modules[name]):
        notice(f"compiling {what} for this machine (numba; once: later runs load it from the cache)")
