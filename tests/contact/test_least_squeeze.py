"""The certified dual Newton method of the least-squeeze stage, against its pieces' definitions, CVXPY and Clarabel."""

import dataclasses
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from polypus.contact import least_squeeze_forces, solve_rigid
from polypus.contact.cone import UNIQUE_ATOL_N, UNIQUE_RTOL, least_squeeze_clarabel, build_layout
from polypus.contact.least_squeeze import (KKT_RTOL, kkt_residuals, least_squeeze_newton, project_cones,
                                          projection_jacobian, solve_spd)
from polypus.mvf import equilibrium_matrix, solve_mvf
from polypus.pipeline import prepare
from polypus.scenario.files import load_scenario


def _random_grasp(seed: int, K: int):
    """Cups on a random ellipsoid (semi-axes 0.08-0.3 m), each along the surface's outward normal."""
    rng = np.random.default_rng(seed)
    axes_m = rng.uniform(0.08, 0.3, size=3)
    on_sphere = rng.normal(size=(K, 3))
    p = on_sphere / np.linalg.norm(on_sphere, axis=1, keepdims=True) * axes_m
    gradient = p / axes_m ** 2
    return p, gradient / np.linalg.norm(gradient, axis=1, keepdims=True)


def _pulling_wrenches(seed: int, S: int, n) -> np.ndarray:
    """Random wrenches with a pull of 30 N along the cups' mean normal, so that most need a vacuum."""
    w = np.random.default_rng(seed + 7).normal(size=(S, 6)) * np.array([20, 20, 20, 2, 2, 2])
    mean = n.sum(axis=0)
    w[:, :3] += 30.0 * mean / max(np.linalg.norm(mean), 1e-9)
    return w


def _equality(p, n, mu):
    two = build_layout(p, n, mu, stage2=True)
    A = two.A[:6].toarray()
    return A[:, two.force_cols()], A[:, 0]


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), mu=st.floats(0.1, 2.0))
def test_projection_is_moreau_decomposition(seed, mu):
    """P in the cone, v - P in its polar, the two orthogonal: the nearest point of the cone."""
    v = np.random.default_rng(seed).normal(size=(200, 3)) * 10.0
    P = project_cones(v, mu)
    z = P - v  # in the dual cone mu ||z_t|| <= z_n
    assert (np.hypot(P[:, 1], P[:, 2]) <= mu * P[:, 0] * (1 + 1e-12) + 1e-12).all()
    assert (mu * np.hypot(z[:, 1], z[:, 2]) <= z[:, 0] * (1 + 1e-12) + 1e-12).all()
    np.testing.assert_allclose(np.einsum("si,si->s", P, z), 0.0, atol=1e-10)


@pytest.mark.parametrize("mu", [0.3, 1.0, 1.7])
def test_projection_jacobian_is_the_derivative(mu):
    v = np.random.default_rng(1).normal(size=(300, 3)) * 5.0
    inside, W, Q = projection_jacobian(v, mu)
    J = inside[:, None, None] * np.eye(3) + W[:, :, None] * W[:, None, :] + Q[:, :, None] * Q[:, None, :]
    h = 1e-6
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        fd = (project_cones(v + e, mu) - project_cones(v - e, mu)) / (2 * h)
        np.testing.assert_allclose(J[:, :, j], fd, atol=1e-6)


def test_solve_spd_is_a_solve():
    rng = np.random.default_rng(2)
    M = rng.normal(size=(50, 6, 6))
    H = M @ M.transpose(0, 2, 1) + 1e-3 * np.eye(6)
    g = rng.normal(size=(50, 6))
    np.testing.assert_allclose(solve_spd(H, g), np.linalg.solve(H, g[..., None])[..., 0], rtol=1e-8, atol=1e-10)


def _cvxpy_least_squeeze(E, mu, c):
    """min ||f||^2 s.t. E f = c, ||t_k|| <= mu Fn_k, written independently in CVXPY."""
    import cvxpy as cp

    K = E.shape[1] // 3
    f = cp.Variable(3 * K)
    cons = [E @ f == c] + [cp.norm(f[3 * k + 1:3 * k + 3]) <= mu * f[3 * k] for k in range(K)]
    problem = cp.Problem(cp.Minimize(cp.sum_squares(f)), cons)
    with warnings.catch_warnings():  # "optimal_inaccurate" is a status the caller handles, not a warning
        warnings.simplefilter("ignore", UserWarning)
        problem.solve(solver=cp.CLARABEL, tol_gap_abs=1e-11, tol_gap_rel=1e-11, tol_feas=1e-11)
    return f.value, problem.status


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), K=st.integers(2, 8), mu=st.floats(0.2, 1.5),
       slack=st.sampled_from([0.0, 0.05, 1.0]))
def test_newton_is_the_minimiser_on_random_grasps(seed, K, mu, slack):
    """Certified steps meet the KKT conditions, and no CVXPY point has a smaller squared norm.

    ``slack`` sets the vacuum above the MVF: 0 is the production case (a hair above, a thin set).
    """
    p, n = _random_grasp(seed, K)
    w = _pulling_wrenches(seed, 4, n)
    first = solve_mvf(p, n, mu, w, solver="fast")
    E, a0 = _equality(p, n, mu)
    for s in np.flatnonzero(first.feasible):
        fv = first.mvf_N[s] * (1 + UNIQUE_RTOL + slack) + UNIQUE_ATOL_N
        c = w[s] - fv * a0
        guess = np.concatenate([first.normal_N[s, :, None], first.tangential_N[s]], axis=-1).reshape(1, -1)
        f, certified = least_squeeze_newton(E, mu, c[None], guess)
        if not certified[0]:
            continue  # the caller's Clarabel takes it (checked in the tests below)
        g, status = _cvxpy_least_squeeze(E, mu, c)
        assert status in ("optimal", "optimal_inaccurate")
        scale = max(1.0, float(np.abs(c).max()))
        # f is feasible to KKT_RTOL; CVXPY's g to its tolerance: neither is smaller than the other beyond that.
        assert np.abs(E @ f[0] - c).max() <= KKT_RTOL * scale
        assert (f[0] @ f[0]) <= (g @ g) * (1 + 1e-6) + 1e-6
        if slack > 0 and status == "optimal":  # a set with room: well conditioned, the two agree closely
            np.testing.assert_allclose(f[0], g, atol=1e-5 * max(scale, float(np.abs(g).max())))


def test_newton_certifies_most_random_steps():
    """The fast path is the rule, not the exception (at the production hair above the MVF)."""
    certified = 0
    total = 0
    for seed in range(6):
        p, n = _random_grasp(seed, 6)
        w = _pulling_wrenches(seed, 50, n)
        first = solve_mvf(p, n, 0.6, w, solver="fast")
        E, a0 = _equality(p, n, 0.6)
        ok = np.flatnonzero(first.feasible)
        c = w[ok] - (first.mvf_N[ok] * (1 + UNIQUE_RTOL) + UNIQUE_ATOL_N)[:, None] * a0
        guess = np.concatenate([first.normal_N[ok, :, None], first.tangential_N[ok]], axis=-1).reshape(len(ok), -1)
        f, cert = least_squeeze_newton(E, 0.6, c, guess)
        certified += cert.sum()
        total += len(ok)
    assert certified >= 0.95 * total


def _stacked(sol):
    return np.concatenate([sol.normal_N[..., None], sol.tangential_N], axis=-1)


def test_agrees_with_the_clarabel_stage_on_a_paper_trajectory():
    """Every written force, Newton's against Clarabel's (the stage as it was), within Clarabel's accuracy.

    Clarabel stops at about 1e-8 of the equality's scale; where the set at the
    MVF is thin, that moves the minimiser by up to about 1e-4 N on this
    trajectory. Newton's forces meet the equality to 1e-11.
    """
    prepared = prepare(load_scenario("paper-box-mu0.6"))
    g = prepared.grasp
    p, n, mu, w = g.active_p_G, g.active_n_G, prepared.mu, prepared.wrench[::4]
    first = solve_mvf(p, n, mu, w, solver="fast")
    new = least_squeeze_forces(p, n, mu, w, first)
    two = build_layout(p, n, mu, stage2=True)
    ok = np.flatnonzero(first.feasible)
    fv = first.mvf_N[ok] * (1 + UNIQUE_RTOL) + UNIQUE_ATOL_N
    old, old_status = least_squeeze_clarabel(two, w[ok], fv, _stacked(first)[ok], first.status[ok].astype(object))
    np.testing.assert_array_equal(new.status[ok], old_status.astype(str))
    np.testing.assert_allclose(_stacked(new)[ok], old, atol=2e-4)
    np.testing.assert_array_equal(new.mvf_N, first.mvf_N)
    E, a0 = _equality(p, n, mu)
    residual = np.abs(np.einsum("ij,sj->si", E, _stacked(new)[ok].reshape(len(ok), -1)) - (w[ok] - fv[:, None] * a0))
    assert residual.max() <= KKT_RTOL * max(1.0, np.abs(w).max())


def test_steps_it_cannot_certify_go_to_clarabel_with_its_status():
    """A vacuum below the MVF leaves no feasible force: Newton certifies nothing, Clarabel says why."""
    p = np.array([[0.1, 0.1, 0.0], [-0.1, 0.1, 0.0], [-0.1, -0.1, 0.0], [0.1, -0.1, 0.0]])
    n = np.tile([0.0, 0.0, 1.0], (4, 1))  # a flat square of cups pulled off the face, tilted a little
    w = np.array([[0.0, 0.0, 20.0, 0.0, 0.0, 0.0], [1.0, -2.0, 30.0, 0.3, -0.2, 0.05]])
    first = solve_rigid(p, n, 0.6, w, least_squeeze=False)
    assert (first.mvf_N > 4.0).all()
    low = dataclasses.replace(first, mvf_N=first.mvf_N * 0.5)
    out = least_squeeze_forces(p, n, 0.6, w, low)
    for s in range(len(w)):
        assert "least-squeeze stage" in out.status[s]
        np.testing.assert_array_equal(out.normal_N[s], first.normal_N[s])  # the solver's forces kept


def test_kkt_residuals_flag_a_wrong_point():
    p, n = _random_grasp(4, 4)
    E, a0 = _equality(p, n, 0.8)
    w = np.array([[5.0, -3.0, 20.0, 0.3, 0.1, -0.2]])
    first = solve_mvf(p, n, 0.8, w, solver="fast")
    c = w - (first.mvf_N * 1.2)[:, None] * a0
    guess = np.concatenate([first.normal_N[..., None], first.tangential_N], axis=-1).reshape(1, -1)
    f, cert = least_squeeze_newton(E, 0.8, c, guess)
    assert cert[0]
    lam = np.linalg.lstsq(E.T, f[0], rcond=None)[0][None]  # a multiplier that is not the one: z = 0
    assert kkt_residuals(E, 0.8, c, f * 1.01, lam)[0] > 1e-6


def test_the_newton_rows_are_the_stage_two_rows():
    """least_squeeze_forces takes the equilibrium rows from equilibrium_matrix, not from the cone layout."""
    p, n = _random_grasp(5, 7)
    E, a0 = _equality(p, n, 0.7)
    A = equilibrium_matrix(p, n)
    np.testing.assert_array_equal(A[:, 1:], E)
    np.testing.assert_array_equal(A[:, 0], a0)
