"""Iteration counts of the interior-point kernels on the benchmark's cold 6-cup problems.

Counts, not times: a problem's iterations are set by the arithmetic (rounding moves a few
problems by an iteration), so these bounds, with room to spare, hold on any machine. They
guard the step rule and the centring (:data:`polypus.mvf.fast.constants.STEP_MIN`,
:data:`~polypus.mvf.fast.constants.CENTRING_POWER`): with the fixed fraction 0.99 to the
boundary and the cube that they replaced, the lock-step kernel took 8.63 iterations a problem
on this set and the QR kernel 9.41 (now 7.33 and 8.15).
"""

from __future__ import annotations

import numpy as np
import pytest

from polypus.bench import cold_problems
from polypus.mvf.fast.api import prepare_batch, run_kernels
from polypus.mvf.fast.constants import CENTRING_POWER, OPTIMAL, STEP_MAX, STEP_MIN
from polypus.mvf.fast.drivers import QR_REDONE
from polypus.mvf.fast.geometry import reduce_geometry_many


@pytest.fixture(scope="module")
def cold_batch():
    """The benchmark's cold set: 100 grasps, 50 unordered loads each (5,000 problems)."""
    groups = cold_problems()
    p, n, mu = (np.stack([g[i] for g in groups]) for i in range(3))
    w = np.ascontiguousarray(np.stack([g[3] for g in groups]))
    return prepare_batch(reduce_geometry_many(p, n, mu), list(w), w)


def test_step_rule_bounds():
    """A fraction of the step to the boundary, never the whole step (the iterate stays interior)."""
    assert 0.0 < STEP_MIN < STEP_MAX < 1.0
    assert CENTRING_POWER >= 1


def test_lockstep_iterations(cold_batch):
    _, _, status, iters, path = run_kernels(cold_batch, 1, False)
    assert (status == OPTIMAL).all()
    assert iters.mean() < 7.8, iters.mean()
    assert np.sum(path == QR_REDONE) <= 10


def test_qr_kernel_iterations(cold_batch):
    _, _, status, iters, _ = run_kernels(cold_batch, 1, False, lockstep=False)
    assert (status == OPTIMAL).all()
    assert iters.mean() < 8.7, iters.mean()
