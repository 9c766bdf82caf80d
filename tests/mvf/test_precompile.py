"""The first run's compilation on two cores (mvf/fast/precompile.py, issue 13).

The subtrees compiled ahead must be the very overloads the trajectory driver calls: a signature that
drifted from ``solve_chunk``'s calls would compile a second, unused overload and save nothing.
"""

from __future__ import annotations

import numpy as np

from polypus.bench import scenario_problem
from polypus.mvf.fast import solve_mvf_fast
from polypus.mvf.fast.drivers import solve_chunk
from polypus.mvf.fast.precompile import compile_in_parallel, ipm_signatures, warm_signatures


def _solved_once() -> None:
    p, n, mu, wrench = scenario_problem("paper-box-mu0.6")
    sol = solve_mvf_fast(p, n, mu, wrench[:50], threads=1)
    assert np.all(np.isfinite(sol.mvf_N))


def test_the_signatures_compiled_ahead_are_the_drivers_calls():
    _solved_once()  # solve_chunk compiled (or loaded): its callees have the overloads it uses
    for kernel, sig in {**ipm_signatures(), **warm_signatures()}.items():
        before = dict(kernel.overloads)
        kernel.compile(sig)
        assert kernel.overloads.keys() == before.keys(), f"{kernel.py_func.__name__}: a new overload for {sig}"


def test_nothing_to_do_once_the_driver_is_compiled():
    _solved_once()
    assert solve_chunk.signatures
    assert compile_in_parallel() is False
