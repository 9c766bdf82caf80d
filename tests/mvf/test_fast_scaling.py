"""The compiled scalings around the fast solver's kernels (fast/scaling.py) and its thread pool (fast/pool.py).

The compiled loops replace NumPy expressions; they must give the very same
bits, on ordinary steps and on the edge cases (zero wrench, a wrench outside
the range of a rank-deficient grasp, infeasible and failed steps, signed
zeros, NaN).
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from polypus.defaults import BINDING_RTOL
from polypus.mvf.fast.constants import (CONSISTENCY_RTOL, INCONSISTENT, INFEASIBLE, MAX_ITERATIONS, NUMERICAL, OPTIMAL,
                                        OPTIMAL_INACC, ZERO)
from polypus.mvf.fast.pool import run_all
from polypus.mvf.fast.scaling import normalise_wrenches, unscale_forces
from polypus.mvf.problem import classify_contacts, row_norms


def _numpy_normalise(coords, W, m, geo):
    """The NumPy expressions prepare_batch used before the compiled loop."""
    kept = np.arange(6) < m[geo][:, None]
    b = np.where(kept, coords, 0.0)
    bnorm = row_norms(b)
    outside = row_norms(np.where(kept, 0.0, coords))
    wnorm = row_norms(W)
    pre = np.full(len(W), -1, dtype=np.int64)
    pre[wnorm == 0.0] = ZERO
    pre[outside > CONSISTENCY_RTOL * np.maximum(wnorm, 1e-300)] = INCONSISTENT
    safe = np.where(bnorm > 0, bnorm, 1.0)
    return b / safe[:, None], bnorm, pre


def _numpy_unscale(X, status, bnorm, mu):
    """The NumPy expressions _to_solutions used before the compiled loop."""
    feasible = (status == OPTIMAL) | (status == OPTIMAL_INACC) | (status == ZERO)
    X = X * bnorm[:, None]
    X[~feasible] = np.nan
    X[status == ZERO] = 0.0
    mvf = np.where(feasible, np.maximum(X[:, 0], 0.0), np.inf)
    normal = X[:, 1::3] / mu[:, None]
    tangential = np.stack([X[:, 2::3], X[:, 3::3]], axis=-1)
    at_limit, at_zero = classify_contacts(mvf, normal, tangential, mu[:, None])
    return mvf, feasible, normal, tangential, at_limit, at_zero


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def test_normalise_wrenches_is_numpy_bit_for_bit():
    rng = np.random.default_rng(3)
    N = 400
    W = rng.normal(size=(N, 6)) * rng.uniform(1e-3, 1e3, size=(N, 1))
    U = np.stack([np.linalg.qr(rng.normal(size=(6, 6)))[0] for _ in range(3)])
    m = np.array([6, 5, 3], dtype=np.int64)  # two rank-deficient grasps
    geo = rng.integers(0, 3, N).astype(np.int64)
    W[::37] = 0.0  # zero wrenches
    coords = np.einsum("tc,tcd->td", W, U[geo])
    # Wrenches inside the range of their grasp (the dropped coordinates tiny) and outside it.
    coords[::3, 5] *= 1e-14
    coords[1::7, 3:] = 0.0
    b, bnorm, pre = normalise_wrenches(coords, W, m, geo)
    ref = _numpy_normalise(coords, W, m, geo)
    for got, want in zip((b, bnorm, pre), ref):
        assert _same_bits(got, want)
    assert {ZERO, INCONSISTENT, -1} <= set(pre.tolist())


def test_unscale_forces_is_numpy_bit_for_bit():
    rng = np.random.default_rng(4)
    N, K = 500, 7
    X = rng.normal(size=(N, 1 + 3 * K))
    X[:, 1::3] = np.abs(X[:, 1::3])
    X[::5, 1 + 3 * 2] = 0.0  # a detached cup
    X[::9, 2 + 3 * 3] = X[::9, 1 + 3 * 3]  # a cup at its friction limit
    X[::11, 0] = -0.0  # signed zero MVF
    X[::13, 0] = -1e-17
    status = np.full(N, OPTIMAL, dtype=np.int64)
    status[::17] = ZERO
    status[::19] = INFEASIBLE
    status[::23] = OPTIMAL_INACC
    status[::29] = MAX_ITERATIONS
    status[::31] = NUMERICAL
    X[status == INFEASIBLE] = np.nan  # what the kernels leave there may be anything
    bnorm = rng.uniform(0.1, 1e3, N)
    mu = rng.uniform(0.2, 1.0, N)
    *got, failed = unscale_forces(X, status, bnorm, mu, BINDING_RTOL)
    want = _numpy_unscale(X, status, bnorm, mu)
    for g, w in zip(got, want):
        assert _same_bits(g, w)
    assert got[4].any() and got[5].any() and not got[1].all()
    assert failed == np.isin(status, (MAX_ITERATIONS, NUMERICAL)).sum() > 0


def test_run_all_keeps_order_and_raises():
    assert run_all(lambda i: i * i, range(5)) == [0, 1, 4, 9, 16]
    assert run_all(lambda i: i, []) == []

    def boom(i):
        if i == 2:
            raise ValueError("chunk 2")
        return i

    with pytest.raises(ValueError, match="chunk 2"):
        run_all(boom, range(4))


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_run_all_in_a_forked_child():
    """A child forked after the pool was made gets a pool of its own (the parent's threads are not there)."""
    run_all(lambda i: i, range(3))
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child reports by its exit status
        os._exit(0 if run_all(lambda i: i + 1, range(3)) == [1, 2, 3] else 1)
    _, status = os.waitpid(pid, 0)
    assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0
