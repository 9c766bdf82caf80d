"""One persistent thread pool for the kernels' chunks (they release the GIL).

A pool made and joined at every solve cost about as much as solving a
thousand trajectory steps (thread start-up, hand-offs, joins). This one is
made once per process, grown when more threads are asked for, and made again
in a forked child (whose copy has no threads behind it). The calling thread
runs the first chunk itself.
"""

from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor
from typing import Callable, Sequence, TypeVar

T = TypeVar("T")
R = TypeVar("R")

_POOL: ThreadPoolExecutor | None = None
_POOL_SIZE = 0
_POOL_PID = -1
_POOL_LOCK = threading.Lock()  # solves from several threads (the design page's server) share the pool


def _after_fork_in_child() -> None:
    """A forked child's copy of the lock may be held by a thread it does not have: a new one."""
    global _POOL_LOCK
    _POOL_LOCK = threading.Lock()


os.register_at_fork(after_in_child=_after_fork_in_child)


def _pool(workers: int) -> ThreadPoolExecutor:
    """The process's pool with at least ``workers`` threads (call with ``_POOL_LOCK`` held)."""
    global _POOL, _POOL_SIZE, _POOL_PID
    if _POOL is None or _POOL_PID != os.getpid() or _POOL_SIZE < workers:
        if _POOL is not None and _POOL_PID == os.getpid():
            _POOL.shutdown(wait=False)  # its queued chunks still run; new ones go to the new pool
        _POOL = ThreadPoolExecutor(workers, thread_name_prefix="polypus-mvf")
        _POOL_SIZE, _POOL_PID = workers, os.getpid()
    return _POOL


def run_all(fn: Callable[[T], R], items: Sequence[T]) -> list[R]:
    """``[fn(i) for i in items]``, the items after the first on the pool's threads, concurrently."""
    if len(items) <= 1:
        return [fn(i) for i in items]
    with _POOL_LOCK:  # submitted before another thread may replace (shut down) the pool
        pool = _pool(len(items) - 1)
        futures = [pool.submit(fn, i) for i in items[1:]]
    first = fn(items[0])
    return [first] + [f.result() for f in futures]
