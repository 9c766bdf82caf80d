"""The warm path's multipliers when the active rows outnumber the wrench's (the forces are not unique)."""

import numpy as np
import pytest

from polypus.bench import scenario_problem
from polypus.mvf.fast.api import fast_path_stats
from polypus.mvf.fast.active_set import SLIDING, STICKING, _gram_chol, warm_work
from polypus.mvf.fast.multipliers import _signs_restored


def _rows(seed: int, K: int, sticking: tuple = ()):
    """A workspace with K cups sliding (some ``sticking``), the vacuum row active, random rows of rank 6."""
    rng = np.random.default_rng(seed)
    ww = warm_work(K)
    ww.cls[:] = SLIDING
    for k in sticking:
        ww.cls[k] = STICKING
    p = 1 + K + 2 * len(sticking)
    ww.Mt[:p] = rng.normal(size=(p, 6))
    _gram_chol(ww.Mt, p, 6, ww.L, ww.dinv)
    return ww, p, rng


def _signed(ww, K: int, p: int) -> np.ndarray:
    """Rows whose multiplier must be >= 0: the vacuum's (row 0) and each sliding cup's."""
    signed, q = [0], 1
    for k in range(K):
        if ww.cls[k] == STICKING:
            q += 3
        else:
            signed.append(q)
            q += 1
    return np.array(signed)


@pytest.mark.parametrize("seed", range(20))
def test_a_negative_force_is_moved_to_zero_along_the_null_space(seed):
    """One more row than m: forces ``lam0 > 0`` moved past the point where one of them reaches zero are
    brought back to that very point (the least move along the null direction that leaves none below
    zero), with ``M lam`` unchanged and the row at exactly zero reported."""
    K = 6
    ww, p, rng = _rows(seed, K)
    null = np.linalg.svd(ww.Mt[:p].T)[2][-1]  # the one direction with M v = 0
    null = null if (null < 0).any() else -null  # moving along it, some force reaches zero
    lam0 = rng.uniform(0.1, 1.0, p)
    crossing = np.where(null < 0, -lam0 / np.where(null < 0, null, -1.0), np.inf)  # where each reaches 0
    first, second = np.sort(crossing)[:2]
    j = int(np.argmin(crossing))
    lam = lam0 + (first + 0.5 * min(second - first, 1.0)) * null  # only row j below zero
    assert (lam < 0).sum() == 1 and lam[j] < 0
    ww.lam[:p] = lam
    assert _signs_restored(6, K, ww.cls, True, p, ww) == j
    after = ww.lam[:p].copy()
    assert after[j] == 0.0 and after.min() >= 0.0
    np.testing.assert_allclose(after, lam0 + first * null, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ww.Mt[:p].T @ after, ww.Mt[:p].T @ lam, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(ww.dq[:p], lam)


def test_sticking_components_carry_no_sign():
    """A sticking cup's three multipliers are a force vector's components: a negative one is no fault."""
    K = 5
    ww, p, rng = _rows(3, K, sticking=(1,))
    assert p == 8  # the vacuum, 4 sliding cups, 3 rows of the sticking cup
    lam = rng.uniform(0.1, 1.0, p)
    lam[3] = -0.4  # the sticking cup's rows are 2, 3, 4
    ww.lam[:p] = lam
    assert _signs_restored(6, K, ww.cls, True, p, ww) == -1
    np.testing.assert_array_equal(ww.lam[:p], lam)


def test_a_force_the_rows_pin_is_left_as_it_is():
    """Two equal rows: the null space only trades their two forces. A negative force on another row
    cannot be moved without changing the wrench: nothing is moved, and the warm path says it failed."""
    K = 6
    ww, p, _ = _rows(4, K)
    ww.Mt[6] = ww.Mt[5]
    _gram_chol(ww.Mt, p, 6, ww.L, ww.dinv)
    lam = np.full(p, 0.5)
    lam[2] = -0.2
    ww.lam[:p] = lam
    assert _signs_restored(6, K, ww.cls, True, p, ww) == -1
    np.testing.assert_array_equal(ww.lam[:p], lam)
    lam[2], lam[5] = 0.5, -0.2  # on a traded row it is moved: to zero, its twin taking its share
    ww.lam[:p] = lam
    assert _signs_restored(6, K, ww.cls, True, p, ww) == 5
    np.testing.assert_allclose(ww.lam[5:p], [0.0, 0.3], rtol=0, atol=1e-12)


def test_six_sliding_cups_change_their_forces_without_the_interior_point_method():
    """paper-box-mu0.6: while all six cups slide (seven active rows, six wrench components) the forces
    that balance the load are many; where the nearest of them would pull a cup, the warm path takes the
    nearest that does not (the cup at zero, detached from then on). The interior-point method is left
    with the first step and the step where the cups start to slide."""
    st = fast_path_stats(*scenario_problem("paper-box-mu0.6"))
    assert st["ipm_steps"] <= 2, st


def test_twelve_sliding_cups_shed_the_pulled_ones_without_the_interior_point_method():
    """paper-prism-location2, twelve cups sliding (13 active rows): at steps 1 and 42 the nearest forces
    pull on several cups and no single move along the null space frees them all; detaching the cup
    pulled hardest, round after round, finds certified forces (every warm answer is certified again in
    tests/mvf/test_fast.py), where the interior-point method used to be called."""
    from polypus.bench import _batched
    from polypus.mvf.fast.api import run_kernels
    from polypus.mvf.fast.drivers import IPM, WARM

    _, batch = _batched([scenario_problem("paper-prism-location2")])
    path = run_kernels(batch, 1, True)[4]
    assert path[0] == IPM and path[1] == WARM and path[42] == WARM
