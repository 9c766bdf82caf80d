"""The fast escape MILP (cuts, power cut, pivot modes, shared directions) against the straightforward one."""

import numpy as np
import pytest

from polypus.contact import solve_cone, solve_stable
from polypus.contact.stable_milp import MILP_REL_GAP, EscapeProgram
from polypus.pipeline import prepare
from polypus.scenario.files import load_scenario

PROVED = ("escape", "no escape", "escape up to the force bound", "no load")


def _random_grasp(rng: np.random.Generator, K: int) -> tuple[np.ndarray, np.ndarray]:
    """K cups on a rough sphere of radius ~0.1 m, normals spread over a half-sphere (never all parallel)."""
    n = rng.normal(size=(K, 3))
    n[:, 1] = np.abs(n[:, 1]) + 0.3
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    p = 0.1 * n + 0.02 * rng.normal(size=(K, 3))
    return p, n


def _random_wrench(rng: np.random.Generator) -> np.ndarray:
    return np.concatenate([rng.normal(scale=10.0, size=3), rng.normal(scale=0.5, size=3)])


@pytest.mark.parametrize("seed", range(12))
def test_fast_escape_agrees_with_the_reference_milp(seed):
    """Same largest escape (within the MILP gap), or none above the rigid MVF in both."""
    rng = np.random.default_rng(seed)
    p, n = _random_grasp(rng, int(rng.integers(2, 5)))
    mu = float(rng.uniform(0.3, 1.0))
    fast, ref = EscapeProgram(p, n, mu), EscapeProgram(p, n, mu, reference=True)
    for _ in range(3):
        w = _random_wrench(rng)
        rigid = solve_cone(p, n, mu, w[None], least_squeeze=False).mvf_N[0]
        if not np.isfinite(rigid):
            continue
        a, sa = fast.escape_fv_N(w, rigid * (1 + 1e-9))
        b, sb = ref.escape_fv_N(w, rigid * (1 + 1e-9))
        if sa not in PROVED or sb not in PROVED:
            continue
        if np.isfinite(a) and np.isfinite(b):
            assert a == pytest.approx(b, rel=3 * MILP_REL_GAP, abs=1e-6)
        else:
            # one side finite and the other not: only an escape within the gap of the floor may differ
            fin = a if np.isfinite(a) else b
            assert (a == b) or (np.isfinite(fin) and fin <= rigid * (1 + 3 * MILP_REL_GAP) + 1e-6)


def test_power_identity_holds_at_the_reference_escape():
    """-w . nu = Fv sum s + mu sum Fn lambda at an escape of the straightforward MILP (the power cut's basis)."""
    prep = prepare(load_scenario("paper-trapezoid-mu1.0"), dt_s=0.1)  # the final hold tips about a cup
    g = prep.grasp
    ref = EscapeProgram(g.active_p_G, g.active_n_G, prep.mu, reference=True)
    ws, _ = ref.unit_wrench(prep.wrench[-1])
    res = ref.solve(ws, 0.0)
    assert res.status == 0
    x = res.x
    K = ref.K
    nu = x[ref.i_nu:ref.i_nu + 6]
    s = ref.sep @ nu
    power = x[ref.i_fv] * s.sum() + ref.mu * x[ref.i_fn:ref.i_fn + K] @ x[ref.i_lam:ref.i_lam + K]
    assert -ws @ nu == pytest.approx(power, abs=1e-6)
    assert -ws @ nu > 0


def test_pivot_mode_is_a_real_escape():
    """The LP of a pivot mode is feasible in the reference MILP too (its binaries pass every big-M row)."""
    p = np.array([[0.1, 0.05, 0.0], [-0.1, 0.05, 0.0]])
    n = np.array([[0.7071, 0.7071, 0.0], [-0.7071, 0.7071, 0.0]])
    fast, ref = EscapeProgram(p, n, 1.0), EscapeProgram(p, n, 1.0, reference=True)
    ws, _ = fast.unit_wrench(np.array([0.0, -10.0, 0.0, 0.0, 0.0, 0.5]))
    for mode in fast.pivot_modes():
        a, b = fast.solve(ws, 0.0, mode), ref.solve(ws, 0.0, mode)
        assert a.status == b.status
        if a.status == 0:
            assert a.x[0] == pytest.approx(b.x[0], abs=1e-7)


@pytest.mark.parametrize("seed", range(3))
def test_solve_stable_fast_path_against_the_reference_on_a_trajectory(seed):
    """Every step's MILP (no budget) and a hold (repeated, scaled wrench, shared direction)."""
    rng = np.random.default_rng(100 + seed)
    p, n = _random_grasp(rng, 3)
    mu = float(rng.uniform(0.4, 1.0))
    w0, w1 = _random_wrench(rng), _random_wrench(rng)
    moving = np.array([w0 + (w1 - w0) * t for t in np.linspace(0.0, 1.0, 4)])
    wrench = np.vstack([moving, w1 * 1.5, w1 * 1.5, w1 * 0.5])
    fast = solve_stable(p, n, mu, wrench, max_milps=0)
    ref = solve_stable(p, n, mu, wrench, max_milps=0, reference=True)
    assert np.array_equal(fast.feasible, ref.feasible)
    proved = np.array(["not proved" not in a and "not proved" not in b for a, b in zip(fast.status, ref.status)])
    ok = fast.feasible & proved
    np.testing.assert_allclose(fast.mvf_N[ok], ref.mvf_N[ok], rtol=3 * MILP_REL_GAP, atol=1e-6)
    head = fast.status[3].split("stable: ")[-1]
    if head in PROVED[:3]:  # the hold reuses step 3 (same direction as w1), scaled by |w|
        assert all("same direction as a solved step" in s for s in fast.status[-3:])
