"""Compile the trajectory drivers' kernels on two cores when numba's cache is empty (a first run).

numba compiles a kernel and every kernel it calls in one process, one after the other: on a first
run the tree of :func:`~.drivers.solve_chunk` takes about 30 processor-seconds. Its two large
subtrees are independent: the interior-point method (:func:`~.ipm.ipm_solve`, its QR and KKT
solves) and the warm path (:func:`~.warm.warm_step`, :func:`~.continuation.continue_step`). Each
is compiled here on its own, for the argument types ``solve_chunk`` calls it with, and written to
numba's cache: the first in a child process, the second in this one. Once the child has finished
(the lock: this process waits for it), compiling ``solve_chunk`` loads both subtrees from the
cache and compiles only itself.

Nothing here changes what is computed: the cache holds the same compiled code either way, keyed
by numba as always (the function, its argument types, its source file's time stamp). If a
signature here no longer matches the drivers' calls (``tests/mvf/test_precompile.py`` checks
that it does), or the child fails, the drivers compile what is missing themselves, as without
this module.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numba as nb
from numba import types

from .continuation import continuation_operator, continue_step
from .drivers import _store, solve_chunk
from .ipm import ipm_solve, ipm_work
from .warm import classify, warm_step, warm_work

#: The child: the interior-point subtree.
_CHILD = "from polypus.mvf.fast.precompile import compile_ipm; compile_ipm()"
#: How long this process waits for the child [s] before compiling what is left itself.
WAIT_S = 600.0

_A = types.Array(types.float64, 2, "C")  # a grasp's reduced equilibrium matrix, A_all[g]
_V = types.Array(types.float64, 1, "C")  # a vector: b[t], x, y, s, ...
_M = types.Array(types.float64, 2, "C")  # P[g]
_I = types.int64
_K_TYPES = 3  # any cup count: the types do not depend on it


def ipm_signatures() -> dict:
    """``{kernel: argument types}`` of the interior-point subtree, as :func:`solve_chunk` calls it."""
    w = nb.typeof(ipm_work(_K_TYPES))
    return {ipm_solve: (_A, _I, _V, _M, _V, _V, _I, _V, _V, _V, w, types.Omitted(ipm_solve.py_func.__defaults__[0]))}


def warm_signatures() -> dict:
    """``{kernel: argument types}`` of the warm path's subtree, as :func:`solve_chunk` calls it."""
    ww = warm_work(_K_TYPES)
    tw, cls = nb.typeof(ww), nb.typeof(ww.cls)
    return {warm_step: (_A, _I, _V, _I, cls, types.boolean, _V, _V, _V, tw),
            continue_step: (_A, _I, _V, _I, cls, types.boolean, _V, _V, _I, tw),
            continuation_operator: (_I, _I, tw),
            classify: (_A, _I, _I, _V, _V, cls, types.float64),
            _store: (_I, _I, _V, _V, _M, _M)}


def _compile(signatures: dict) -> None:
    for kernel, sig in signatures.items():
        kernel.compile(sig)


def compile_ipm() -> None:
    """The child's part: compile (or load) the interior-point subtree."""
    _compile(ipm_signatures())


def _cached(kernel) -> bool | None:
    """Whether numba's cache has an index for ``kernel`` (None: cannot tell, numba's internals moved)."""
    try:
        return os.path.exists(kernel._cache._cache_file._index_path)
    except AttributeError:
        return None


def compile_in_parallel() -> bool:
    """Compile the drivers' two subtrees on two cores if the cache lacks them; return whether it did.

    With the cache already there (or with one core, or where the cache cannot be inspected) this
    does nothing and the first solve loads or compiles as usual.
    """
    if solve_chunk.signatures or _cached(solve_chunk) is not False or (os.cpu_count() or 1) < 2:
        return False
    # The child imports this very copy of polypus (its cache entries are keyed on these source files).
    src = str(Path(__file__).resolve().parents[3])
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [src, os.environ.get("PYTHONPATH")])))
    child = subprocess.Popen([sys.executable, "-c", _CHILD], env=env, stdin=subprocess.DEVNULL,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _compile(warm_signatures())
    finally:
        try:
            child.wait(WAIT_S)
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()
    return True
