"""The first run's compilation on two cores (mvf/fast/precompile.py, issue 13).

The subtrees compiled ahead must be the very overloads the trajectory driver calls: a signature that
drifted from ``solve_chunk``'s calls would compile a second, unused overload and save nothing.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from polypus.bench import scenario_problem
from polypus.mvf.fast import solve_mvf_fast
from polypus.mvf.fast.constants import JIT
from polypus.mvf.fast.drivers import solve_chunk
from polypus.mvf.fast.precompile import compile_in_parallel, ipm_signatures, warm_signatures


def _solved_once() -> None:
    p, n, mu, wrench = scenario_problem("paper-box-mu0.6")
    sol = solve_mvf_fast(p, n, mu, wrench[:50], threads=1)
    assert np.all(np.isfinite(sol.mvf_N))


def test_the_signatures_compiled_ahead_are_the_drivers_calls():
    _solved_once()
    # solve_chunk loaded from numba's cache has its callees inside and leaves their dispatchers empty: a
    # twin compiled outside the cache types its calls through them, which gives them the overloads it uses.
    twin = nb.njit(**dict(JIT, cache=False))(solve_chunk.py_func)
    twin.compile(solve_chunk.signatures[0])
    for kernel, sig in {**ipm_signatures(), **warm_signatures()}.items():
        before = dict(kernel.overloads)
        kernel.compile(sig)
        assert kernel.overloads.keys() == before.keys(), f"{kernel.py_func.__name__}: a new overload for {sig}"


def test_nothing_to_do_once_the_driver_is_compiled():
    _solved_once()
    assert solve_chunk.signatures
    assert compile_in_parallel() is False
