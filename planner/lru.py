"""A small least-recently-used store of computed values, safe to share between threads: what qfree keeps
per process (prepared planners, L* results) so one world is built and searched once."""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

V = TypeVar("V")


class Recent(Generic[V]):
    """The last ``size`` values by key. :meth:`get` computes a missing one outside the lock (two threads
    may both compute it; the first stored wins and both get it), so a long computation blocks no one.

    >>> r = Recent(2)
    >>> [r.get(k, lambda k=k: k * 10) for k in (1, 2, 1, 3)], sorted(r.keys())
    ([10, 20, 10, 30], [1, 3])
    """

    def __init__(self, size: int) -> None:
        self.size = size
        self._items: OrderedDict[Hashable, V] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: Hashable, compute: Callable[[], V]) -> V:
        with self._lock:
            if key in self._items:
                self._items.move_to_end(key)
                return self._items[key]
        value = compute()
        with self._lock:
            value = self._items.setdefault(key, value)
            self._items.move_to_end(key)
            while len(self._items) > max(self.size, 0):
                self._items.popitem(last=False)
        return value

    def keys(self) -> list[Hashable]:
        with self._lock:
            return list(self._items)

    def __len__(self) -> int:
        return len(self.keys())

    def __contains__(self, key: Hashable) -> bool:
        return key in self.keys()
