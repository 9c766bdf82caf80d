"""The compiled grasp reduction (QR, then one-sided Jacobi) against LAPACK's SVD and the identities it must meet."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from polypus.mvf.fast import geometry
from polypus.mvf.fast.constants import RANK_RTOL
from polypus.mvf.fast.reduction import reduce_grasps
from polypus.mvf.problem import equilibrium_matrix


def _scaled(p: np.ndarray, n: np.ndarray, mu: float) -> np.ndarray:
    A = equilibrium_matrix(p, n)
    A[:, 1::3] /= mu
    return A


def _grasp(seed: int, K: int, collinear: bool) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    p = rng.normal(scale=0.1, size=(K, 3))
    n = rng.normal(size=(K, 3))
    if collinear:  # cups on one line, normals along one axis: no moment about the line
        p = np.outer(rng.uniform(-0.2, 0.2, K), [1.0, 0.0, 0.0])
        n = np.tile([0.0, 0.0, 1.0], (K, 1))
    return p, n / np.linalg.norm(n, axis=1, keepdims=True)


def _check(A_full: np.ndarray) -> None:
    ok, m, U, A, P, y, s = (x[0] for x in reduce_grasps(A_full[None], RANK_RTOL))
    assert ok
    sig_ref = np.linalg.svd(A_full, compute_uv=False)
    m_ref = int(np.sum(sig_ref > RANK_RTOL * sig_ref[0]))
    assert m == m_ref
    np.testing.assert_allclose(U.T @ U, np.eye(6), rtol=0, atol=1e-14)
    # The kept rows are U_m^T A_full, orthogonal, with the singular values as norms, in decreasing order.
    np.testing.assert_allclose(A[:m], U[:, :m].T @ A_full, rtol=0, atol=1e-13 * sig_ref[0])
    np.testing.assert_allclose(np.linalg.norm(A[:m], axis=1), sig_ref[:m], rtol=1e-12, atol=1e-14 * sig_ref[0])
    assert not A[m:].any()
    # The dropped directions are the wrenches the cups cannot make: A_full^T u = 0 to rounding.
    assert np.abs(A_full.T @ U[:, m:]).max(initial=0.0) < 1e-12 * sig_ref[0]
    # P is the right inverse of the kept rows, y the least-squares dual start, s its slack.
    np.testing.assert_allclose(A[:m] @ P[:, :m], np.eye(m), rtol=0, atol=1e-10)
    assert not P[:, m:].any() and not y[m:].any()
    e0 = np.eye(A_full.shape[1])[0]
    np.testing.assert_allclose(y[:m], np.linalg.lstsq(A[:m].T, e0, rcond=None)[0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(s, e0 - A[:m].T @ y[:m], rtol=0, atol=1e-15)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31), K=st.integers(2, 9), mu=st.floats(0.1, 2.0), collinear=st.booleans())
def test_the_compiled_reduction_is_an_svd_of_the_grasp(seed, K, mu, collinear):
    """Rank, singular values, orthogonal basis and cold start agree with LAPACK and with their definitions,
    at full rank and for cups on one line."""
    _check(_scaled(*_grasp(seed, K, collinear), mu))


def test_two_cups_and_a_scaled_grasp():
    """The smallest grasp the compiled path takes (n = 7 columns) and a grasp a thousand times larger."""
    p, n = _grasp(4, 2, False)
    _check(_scaled(p, n, 0.5))
    _check(1e3 * _scaled(p, n, 0.5))


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_a_matrix_that_is_not_finite_is_left_to_lapack(bad):
    """A NaN or an infinity comes back not ok, the other grasps of the call reduced (LAPACK then raises)."""
    A = _scaled(*_grasp(2, 4, False), 0.6)
    A[2, 3] = bad
    ok = reduce_grasps(np.stack([_scaled(*_grasp(1, 4, False), 0.6), A]), RANK_RTOL)[0]
    assert ok.tolist() == [True, False]


def test_one_cup_goes_through_lapack():
    """Fewer columns than rows (one cup): the LAPACK reduction, with the same rank rule."""
    p, n = _grasp(3, 1, False)
    rg = geometry.reduce_geometry(p, n, 0.5)
    sig = np.linalg.svd(_scaled(p, n, 0.5), compute_uv=False)
    assert rg.m == int(np.sum(sig > RANK_RTOL * sig[0])) == 3  # Fv and Fn share a column direction
