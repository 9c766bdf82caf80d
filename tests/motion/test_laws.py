"""The paper's motion law (Eq. 1-4) and the kinematics it imposes (Eq. 5-8)."""

import numpy as np
import pytest

from polypus.motion import PiecewiseConstantAcceleration, rotation_about_pivot, time_grid


@pytest.fixture(scope="module")
def law():
    return PiecewiseConstantAcceleration(0.0, np.pi / 2, 0.6, hold_before_s=0.1, hold_after_s=0.1)


def test_grid_has_both_limits_at_every_switching_time(law):
    t, side = time_grid(law.total_s, 0.001, law.switching_times_s)
    for ts in law.switching_times_s:
        at = np.isclose(t, ts)
        assert sorted(side[at]) == [-1, 1]
    assert t[0] == 0.0 and t[-1] == pytest.approx(law.total_s)
    assert (np.diff(t) >= 0).all()


@pytest.mark.parametrize("total_s, dt_s", [(1.2, 0.001), (0.3, 0.1), (0.7, 0.1), (1.0, 0.25), (1.25, 0.1)])
def test_grid_ends_once_at_the_final_time(total_s, dt_s):
    """The last multiple of dt_s, when it rounds next to total_s (1200 * 1e-3 = 1.2 + 2.2e-16), is not kept beside it."""
    t, side = time_grid(total_s, dt_s, np.array([]))
    assert t[-1] == total_s and (side == 0).all()
    assert np.diff(t).min() > 1e-6 * dt_s
    assert len(t) == int(np.ceil(total_s / dt_s - 1e-9)) + 1


def test_law_is_rest_to_rest_and_continuous(law):
    t, side = time_grid(law.total_s, 0.0005, law.switching_times_s)
    theta, omega, alpha = law.evaluate(t, side)
    assert theta[0] == 0.0 and theta[-1] == pytest.approx(np.pi / 2)
    assert omega[0] == 0.0 and omega[-1] == pytest.approx(0.0, abs=1e-12)
    # theta and omega are continuous at the switching times; alpha jumps
    for ts in law.switching_times_s:
        left, right = np.flatnonzero(np.isclose(t, ts))
        assert theta[left] == pytest.approx(theta[right])
        assert omega[left] == pytest.approx(omega[right], abs=1e-12)
    # omega is the integral of alpha, theta of omega (trapezoidal rule)
    assert np.allclose(np.cumsum(np.diff(t) * (omega[1:] + omega[:-1]) / 2), theta[1:], atol=1e-6)


def test_acceleration_of_eq1(law):
    T, T1, T2 = 0.6, 0.2, 0.4
    expected = 2 * (np.pi / 2) / (T1 * (T + T2 - T1))
    _, _, alpha = law.evaluate(np.array([0.2, 0.6]), np.array([0, 0]))
    assert alpha[0] == pytest.approx(expected)
    assert alpha[1] == pytest.approx(-expected * T1 / (T - T2))


def test_planar_rotation_reduces_to_eq5_and_eq6(law):
    t, side = time_grid(law.total_s, 0.01, law.switching_times_s)
    k = rotation_about_pivot(law, t, side, np.array([0, 0, 1.0]), np.array([0, 0.4, 0]))
    theta, omega, alpha = law.evaluate(t, side)
    assert np.allclose(k.a_G, np.column_stack([alpha * 0.4, omega**2 * 0.4, 0 * t]))
    assert np.allclose(k.g_G, 9.81 * np.column_stack([-np.sin(theta), -np.cos(theta), 0 * t]))
    assert np.allclose(k.omega_G[:, 2], omega) and np.allclose(k.alpha_G[:, 2], alpha)


def test_general_axis_matches_finite_differences():
    """a_G from Eq. 7 equals the second derivative of the CoM path, rotated into the object frame."""
    law = PiecewiseConstantAcceleration(0.0, 1.0, 1.0)
    axis, pivot = np.array([1.0, 2.0, 0.5]) / np.linalg.norm([1.0, 2.0, 0.5]), np.array([0.1, 0.4, -0.2])
    t = np.linspace(0.45, 0.55, 201)  # inside the cruise phase: smooth
    k = rotation_about_pivot(law, t, np.zeros(len(t), int), axis, pivot)
    G_world = pivot + np.einsum("sij,j->si", k.R_world_object, -pivot)
    acc_world = np.gradient(np.gradient(G_world, t, axis=0), t, axis=0)
    acc_G = np.einsum("sji,sj->si", k.R_world_object, acc_world)
    assert np.allclose(acc_G[5:-5], k.a_G[5:-5], atol=1e-4)


@pytest.mark.parametrize("kwargs, field", [
    (dict(duration_s=0.0), "duration_s"), (dict(duration_s=-1.0), "duration_s"),
    (dict(t1_fraction=0.7, t2_fraction=0.5), "switching"), (dict(hold_before_s=-0.1), "hold_before_s"),
])
def test_bad_law_names_the_field(kwargs, field):
    args = dict(theta_start_rad=0.0, theta_end_rad=1.0, duration_s=1.0) | kwargs
    with pytest.raises(ValueError, match=field):
        PiecewiseConstantAcceleration(**args)


def test_bad_time_step():
    with pytest.raises(ValueError, match="dt_s must be > 0"):
        time_grid(1.0, 0.0, np.array([]))
    with pytest.raises(ValueError, match="dt_s must not exceed"):
        time_grid(1.0, 2.0, np.array([]))
