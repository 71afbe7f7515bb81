"""Results kept for later calls in this process: one least-recently-used store.

The designs of a study repeat their axes, so what was computed for an axis (its loop
blocks on a grid, its Nyquist contour, its searches, its binding limits and constraint
checks) is kept and handed to the next design with the same axis. Every such store is a
:class:`Kept`; the values it returns are the ones computed afresh, bit for bit.
"""

from __future__ import annotations

import threading
from collections import OrderedDict

import numpy as np


def hashable(key):
    """``key`` if it can be hashed, else None (a key that cannot be kept)."""
    try:
        hash(key)
    except TypeError:
        return None
    return key


def _arrays(value) -> list:
    """The arrays of ``value``: an array, or a dict, tuple or list of them (nested)."""
    if isinstance(value, np.ndarray):
        return [value]
    if isinstance(value, dict):
        value = tuple(value.values())
    if isinstance(value, tuple | list):
        return [a for v in value for a in _arrays(v)]
    return []


class Kept:
    """A store bounded by ``limit``: bytes of the arrays it holds, or with
    ``entries=True`` a number of entries (a ``put`` may pass its own ``limit``: the
    tuner's follows the memory budget of its call). Least recently used first out; a
    key that is None or cannot be hashed is never kept (``get`` misses). A byte-bounded
    store makes the arrays it keeps read-only. Thread-safe (Dask workers may run tasks
    in threads)."""

    def __init__(self, limit: int = 0, *, entries: bool = False):
        self.limit = limit
        self.entries = entries
        self._d: OrderedDict = OrderedDict()
        self._size = 0
        self._lock = threading.Lock()

    def __len__(self) -> int:
        return len(self._d)

    @property
    def size(self) -> int:
        """What the store holds: bytes, or entries."""
        return self._size

    def _size_of(self, value) -> int:
        return 1 if self.entries else sum(a.nbytes for a in _arrays(value))

    def get(self, key):
        if hashable(key) is None:
            return None
        with self._lock:
            hit = self._d.get(key)
            if hit is not None:
                self._d.move_to_end(key)
            return hit

    def put(self, key, value, limit: int | None = None) -> None:
        limit = self.limit if limit is None else limit
        if hashable(key) is None:
            return
        size = self._size_of(value)
        with self._lock:
            if key in self._d:
                self._d.move_to_end(key)
                return
            if size > limit or limit < 1:
                return
            if not self.entries:
                for a in _arrays(value):
                    a.flags.writeable = False
            self._d[key] = value
            self._size += size
            while self._size > limit:
                _, old = self._d.popitem(last=False)
                self._size -= self._size_of(old)

    def clear(self) -> None:
        with self._lock:
            self._d.clear()
            self._size = 0
