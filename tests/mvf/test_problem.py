"""The MVF cone program against closed forms, invariants and infeasible cases."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.spatial.transform import Rotation

from polypus.exceptions import CannotHoldError
from polypus.defaults import PEAK_TIE_RTOL
from polypus.mvf import (
    equilibrium_matrix,
    peak_step,
    required_wrench,
    solve_mvf,
    tangent_basis,
)

G = 9.81


def static_wrench(mass_kg, inertia, theta_rad):
    """Required wrench of a tilted object at rest (gravity in the x-y plane)."""
    th = np.atleast_1d(theta_rad)
    g_G = G * np.column_stack([-np.sin(th), -np.cos(th), np.zeros_like(th)])
    zeros = np.zeros_like(g_G)
    return required_wrench(mass_kg, inertia, zeros, g_G, zeros, zeros)


def test_tangent_basis_is_orthonormal_and_right_handed():
    n = np.random.default_rng(0).normal(size=(50, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    uv = tangent_basis(n)
    frames = np.stack([uv[:, 0], uv[:, 1], n], axis=1)
    assert np.allclose(frames @ frames.transpose(0, 2, 1), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(frames), 1.0)


def test_equilibrium_matrix_maps_forces_to_wrench(flat_cups):
    p_G, n_G = flat_cups
    A = equilibrium_matrix(p_G, n_G)
    x = np.random.default_rng(1).normal(size=A.shape[1])
    uv = tangent_basis(n_G)
    f = (x[0] - x[1::3])[:, None] * n_G + x[2::3, None] * uv[:, 0] + x[3::3, None] * uv[:, 1]
    expected = np.concatenate([f.sum(0), np.cross(p_G, f).sum(0)])
    assert np.allclose(A @ x, expected)


@pytest.mark.parametrize("mu", [0.4, 0.6, 1.0])
def test_flat_quasi_static_closed_form(flat_cups, paper_box, mu):
    """n Fv = W cos(th) + W sin(th) / mu where the torque limit is not active."""
    p_G, n_G = flat_cups
    theta = np.deg2rad(np.array([0.0, 20.0, 45.0, 59.0, 75.0, 90.0]))
    sol = solve_mvf(p_G, n_G, mu, static_wrench(5.0, paper_box.inertia_G, theta))
    W = 5.0 * G
    expected = (W * np.cos(theta) + W * np.sin(theta) / mu) / 6
    assert sol.feasible.all()
    assert np.allclose(sol.mvf_N, expected, rtol=1e-6)


def test_single_cup_vendor_load_cases():
    """Pull along the normal, shear on a horizontal cup, load along a vertical cup."""
    m, a, mu = 2.0, 3.0, 0.5
    p_G, n_G = np.zeros((1, 3)), np.array([[0.0, 1.0, 0.0]])
    zeros = np.zeros((1, 3))
    I = np.eye(3) * 0.01
    cases = {
        # object below the cup, accelerated upwards: F_req = m (g + a) along n
        "pull": (np.array([[0, a, 0]]), np.array([[0, -G, 0]]), m * (G + a)),
        # horizontal cup, lateral acceleration: shear a, pull g
        "shear": (np.array([[a, 0, 0]]), np.array([[0, -G, 0]]), m * (G + a / mu)),
        # vertical cup (gravity along the face), accelerated along gravity's line
        "vertical": (np.array([[a, 0, 0]]), np.array([[-G, 0, 0]]), m * (G + a) / mu),
    }
    for name, (a_G, g_G, expected) in cases.items():
        wrench = required_wrench(m, I, a_G, g_G, zeros, zeros)
        sol = solve_mvf(p_G, n_G, mu, wrench)
        assert sol.mvf_N[0] == pytest.approx(expected, rel=1e-6), name


def test_collinear_cups_cannot_resist_torque_about_their_line(flat_cups):
    p_G, n_G = flat_cups
    wrench = np.array([[0.0, 10.0, 0.0, 1.0, 0.0, 0.0]])  # moment about x, the cup line
    sol = solve_mvf(p_G, n_G, 0.6, wrench)
    assert not sol.feasible[0]
    assert np.isinf(sol.mvf_N[0])
    assert np.isnan(sol.normal_N[0]).all()


def test_pushing_load_needs_no_vacuum(flat_cups):
    p_G, n_G = flat_cups
    sol = solve_mvf(p_G, n_G, 0.6, np.array([[0.0, -30.0, 0, 0, 0, 0]]))  # object pushed onto the cups
    assert sol.mvf_N[0] == pytest.approx(0.0, abs=1e-6)


def test_binding_flags_for_a_pure_shear(flat_cups, paper_box):
    p_G, n_G = flat_cups
    sol = solve_mvf(p_G, n_G, 0.6, static_wrench(5.0, paper_box.inertia_G, np.deg2rad(90.0)))
    assert sol.at_friction_limit[0].all()  # every cup at mu Fn: about to slip
    assert not sol.at_zero_normal[0].any()


def test_bad_arguments_are_named():
    p, n = np.zeros((1, 3)), np.array([[0, 1.0, 0]])
    with pytest.raises(ValueError, match="mu must be > 0"):
        solve_mvf(p, n, 0.0, np.zeros((1, 6)))
    with pytest.raises(ValueError, match="solver must be one of"):
        solve_mvf(p, n, 0.5, np.zeros((1, 6)), solver="nope")
    with pytest.raises(CannotHoldError):
        solve_mvf(np.zeros((0, 3)), np.zeros((0, 3)), 0.5, np.zeros((1, 6)))


# --- properties -------------------------------------------------------------------------

theta_st = st.floats(min_value=0.0, max_value=np.pi / 2)


@settings(max_examples=20, deadline=None)
@given(theta=theta_st, mu_low=st.floats(0.1, 1.0), extra=st.floats(0.0, 1.0))
def test_mvf_does_not_decrease_when_mu_decreases(flat_cups, paper_box, theta, mu_low, extra):
    p_G, n_G = flat_cups
    w = static_wrench(5.0, paper_box.inertia_G, theta)
    w[:, 5] += 2.0  # a moment too, so that the torque limit may bind
    low = solve_mvf(p_G, n_G, mu_low, w).mvf_N[0]
    high = solve_mvf(p_G, n_G, mu_low + extra, w).mvf_N[0]
    assert low >= high - 1e-6 * max(1.0, high)


@settings(max_examples=20, deadline=None)
@given(theta=theta_st, scale=st.floats(0.1, 20.0))
def test_static_mvf_scales_linearly_with_mass(flat_cups, paper_box, theta, scale):
    p_G, n_G = flat_cups
    base = solve_mvf(p_G, n_G, 0.6, static_wrench(5.0, paper_box.inertia_G, theta)).mvf_N[0]
    scaled = solve_mvf(p_G, n_G, 0.6, static_wrench(5.0 * scale, scale * paper_box.inertia_G, theta))
    assert scaled.mvf_N[0] == pytest.approx(scale * base, rel=1e-6, abs=1e-7)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_mvf_invariant_under_rotation_of_the_scene_and_renumbering(seed):
    rng = np.random.default_rng(seed)
    K = int(rng.integers(3, 9))
    n_G = rng.normal(size=(K, 3)) + [0, 3, 0]  # normals roughly facing the gripper
    n_G /= np.linalg.norm(n_G, axis=1, keepdims=True)
    p_G = rng.uniform(-0.3, 0.3, size=(K, 3)) + [0, 0.2, 0]
    wrench = np.concatenate([rng.normal(scale=20, size=3), rng.normal(scale=2, size=3)])[None]
    base = solve_mvf(p_G, n_G, 0.7, wrench)
    R = Rotation.random(random_state=seed).as_matrix()
    turned = solve_mvf(p_G @ R.T, n_G @ R.T, 0.7, np.hstack([wrench[:, :3] @ R.T, wrench[:, 3:] @ R.T]))
    order = rng.permutation(K)
    renumbered = solve_mvf(p_G[order], n_G[order], 0.7, wrench)
    for other in (turned, renumbered):
        assert other.feasible[0] == base.feasible[0]
        if base.feasible[0]:
            assert other.mvf_N[0] == pytest.approx(base.mvf_N[0], rel=1e-5, abs=1e-6)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(0.0, 100.0), min_size=1, max_size=40), st.integers(0, 39), st.floats(0.0, 0.9))
def test_peak_step_is_the_first_step_within_the_tie_tolerance(values, copy_at, nudge):
    mvf = np.array(values)
    top = int(np.argmax(mvf))
    # a second peak, lower or higher by a fraction of the tolerance (a solver's last digits)
    mvf = np.insert(mvf, min(copy_at, len(mvf)), mvf[top] * (1 + (nudge - 0.45) * PEAK_TIE_RTOL))
    k = peak_step(mvf)
    assert mvf[k] >= mvf.max() * (1 - PEAK_TIE_RTOL)
    assert np.all(mvf[:k] < mvf.max() * (1 - PEAK_TIE_RTOL))


def test_peak_step_of_a_step_that_cannot_hold_is_its_first_occurrence():
    assert peak_step(np.array([1.0, np.inf, 2.0, np.inf])) == 1
    assert peak_step(np.array([3.0, 3.0 * (1 + 1e-9), 1.0])) == 0
    assert peak_step(np.array([3.0, 3.0 * (1 + 1e-5), 1.0])) == 1
