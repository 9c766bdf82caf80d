"""The latest results of a pure function of arrays, kept by the exact bytes of its arguments.

A sweep or a retiming solves one grasp under many motions: what depends on the
grasp alone (its conditioning, its reduced geometry) is kept for the latest
grasps. The key holds the arguments' bytes, so a hit is the very value a new
computation would give.
"""

from __future__ import annotations

from typing import Any, Hashable

import numpy as np


def array_key(*parts: Any) -> tuple:
    """A hashable key of arrays (shape, dtype and bytes) and plain values."""
    return tuple((p.shape, p.dtype.str, p.tobytes()) if isinstance(p, np.ndarray) else p for p in parts)


class Recent:
    """The latest ``size`` values by key; the oldest is dropped first."""

    def __init__(self, size: int) -> None:
        self.size = int(size)
        self._items: dict[Hashable, Any] = {}

    def __len__(self) -> int:
        return len(self._items)

    def clear(self) -> None:
        self._items.clear()

    def get(self, key: Hashable) -> Any:
        """The value kept for ``key``, or None."""
        return self._items.get(key)

    def put(self, key: Hashable, value: Any) -> Any:
        """Keep ``value`` for ``key`` (dropping the oldest beyond ``size``); returns ``value``."""
        self._items[key] = value
        while len(self._items) > self.size:
            del self._items[next(iter(self._items))]
        return value
