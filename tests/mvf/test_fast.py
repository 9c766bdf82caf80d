"""Agreement of the fast MVF solver with Clarabel (issue 6).

Seeded random problems on plausible grasps (plates, sphere caps, straight
fingers, collinear cups); the fast solver must match Clarabel called directly
to ``1e-6 max(1, MVF)`` and agree on infeasibility every time.
"""

from __future__ import annotations

import numpy as np
import pytest

from polypus.mvf.clarabel import solve_mvf_clarabel
from polypus.mvf.fast.api import prepare_batch, run_kernels
from polypus.mvf.fast.constants import OPTIMAL
from polypus.mvf.fast.continuation import certify_primal
from polypus.mvf.fast.drivers import CONTINUED, WARM
from polypus.mvf.fast.active_set import certify
from polypus.mvf.fast import (
    fast_path_stats,
    reduce_geometry,
    solve_mvf_fast,
    solve_mvf_fast_many,
    solve_standard_form,
)
from polypus.mvf import equilibrium_matrix, solve_mvf

AGREE_RTOL = 1e-6
KINDS = ("plate", "sphere", "fingers", "collinear", "halfspace")


def random_grasp(rng: np.random.Generator, K: int, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """Contact points [m] and outward unit normals of a plausible grasp."""
    if kind == "plate":  # cups on a flat face, normals tilted a little
        p = np.c_[rng.uniform(-0.3, 0.3, K), rng.uniform(-0.2, 0.2, K), np.full(K, 0.1)]
        n = np.tile([0.0, 0.0, 1.0], (K, 1)) + 0.15 * rng.normal(size=(K, 3))
    elif kind == "sphere":  # cups wrapping a sphere near its top
        th, ph = rng.uniform(0, 1.2, K), rng.uniform(0, 2 * np.pi, K)
        n = np.c_[np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)]
        p = 0.34 * n
    elif kind == "fingers":  # two straight fingers on a curved body
        side = np.where(np.arange(K) % 2 == 0, -1.0, 1.0)
        x = rng.uniform(0.0, 0.25, K)
        p = np.c_[x, 0.06 * side, 0.1 - 0.3 * x**2]
        n = np.c_[-0.6 * x, 0.3 * side, np.ones(K)] + 0.05 * rng.normal(size=(K, 3))
    elif kind == "collinear":  # one straight finger: rank-deficient A
        p = np.c_[rng.uniform(-0.3, 0.3, K), np.full(K, 0.05), np.full(K, 0.1)]
        n = np.tile([0.0, 0.0, 1.0], (K, 1)) + 0.3 * rng.normal(size=(K, 3))
    else:  # halfspace: all normals within 30 deg of +z
        p = rng.uniform(-0.2, 0.2, (K, 3))
        n = np.tile([0.0, 0.0, 1.0], (K, 1)) + 0.4 * rng.normal(size=(K, 3))
        n[:, 2] = np.abs(n[:, 2]) + 0.5
    return p, n / np.linalg.norm(n, axis=1, keepdims=True)


def feasible_wrenches(rng, p, n, mu, S) -> np.ndarray:
    """Wrenches ``A x`` of random forces inside the cones: feasible by construction.

    Half are physical loads (weight and inertia of a 1-10 kg object) when the
    geometry has full rank; all are ``A x`` for collinear cups.
    """
    K = len(p)
    A = equilibrium_matrix(p, n)
    fn = rng.exponential(10.0, (S, K)) * (rng.random((S, K)) < 0.7)
    ang = rng.uniform(0, 2 * np.pi, (S, K))
    rad = mu * fn * np.sqrt(rng.random((S, K)))
    x = np.zeros((S, 1 + 3 * K))
    x[:, 0] = rng.uniform(0, 40, S)
    x[:, 1::3], x[:, 2::3], x[:, 3::3] = fn, rad * np.cos(ang), rad * np.sin(ang)
    w = x @ A.T
    if np.linalg.matrix_rank(A) == 6:
        m = rng.uniform(1, 10)
        loads = np.c_[m * (np.array([0, 0, 9.81]) + 4 * rng.normal(size=(S, 3))), m * 0.05 * rng.normal(size=(S, 3))]
        w[: S // 2] = loads[: S // 2]
    return w


def _problems(seed: int, n_geoms: int, S: int):
    rng = np.random.default_rng(seed)
    out = []
    for g in range(n_geoms):
        K = int(rng.integers(6, 25))
        kind = KINDS[g % len(KINDS)]
        p, n = random_grasp(rng, K, kind)
        mu = float(rng.uniform(0.2, 1.2))
        out.append((kind, p, n, mu, feasible_wrenches(rng, p, n, mu, S)))
    return out


@pytest.fixture(scope="module")
def feasible_set():
    """10,000 feasible problems (500 grasps x 20 wrenches), both solvers."""
    problems = _problems(seed=6, n_geoms=500, S=20)
    fast = [solve_mvf_fast(p, n, mu, w) for _, p, n, mu, w in problems]
    ref = [solve_mvf_clarabel(p, n, mu, w) for _, p, n, mu, w in problems]
    return problems, fast, ref


def test_feasible_agreement(feasible_set):
    problems, fast, ref = feasible_set
    total = 0
    for (kind, *_), f, c in zip(problems, fast, ref):
        assert c.feasible.all(), (kind, c.status)
        assert f.feasible.all(), (kind, f.status)
        err = np.abs(f.mvf_N - c.mvf_N) / np.maximum(1.0, c.mvf_N)
        assert err.max() <= AGREE_RTOL, (kind, err.max())
        total += len(err)
    assert total == 10_000


def _clear_cut(sol, mu, scale):
    """Cups whose normal force and friction slack are far from the flag threshold.

    The flags threshold at ``1e-5 max(1, MVF)``; Clarabel's contact forces are
    accurate to ~1e-5 of that scale, so values within a factor 10 of the
    threshold may be flagged either way by two correct solvers.
    """
    fn = sol.normal_N / scale
    slack = (mu * sol.normal_N - np.linalg.norm(sol.tangential_N, axis=-1)) / scale
    far = lambda v: (v <= 1e-6) | (v >= 1e-4)  # noqa: E731
    return far(fn) & far(slack)


def test_binding_flags_agree_where_unique(feasible_set):
    """Where both solvers return the same contact forces, the flags must agree."""
    problems, fast, ref = feasible_set
    compared = 0
    for (_, _, _, mu, _), f, c in zip(problems, fast, ref):
        scale = np.maximum(1.0, c.mvf_N)[:, None]
        same = (np.abs(f.normal_N - c.normal_N) <= 1e-4 * scale).all(axis=1) & (
            np.abs(f.tangential_N - c.tangential_N) <= 1e-4 * scale[..., None]
        ).all(axis=(1, 2))
        cups = same[:, None] & _clear_cut(f, mu, scale) & _clear_cut(c, mu, scale)
        compared += cups.sum()
        assert (f.at_zero_normal[cups] == c.at_zero_normal[cups]).all()
        assert (f.at_friction_limit[cups] == c.at_friction_limit[cups]).all()
    assert compared > 20_000  # the comparison is not vacuous


def test_infeasible_collinear_torque():
    """Collinear cups cannot resist a torque about their line: both say infeasible."""
    rng = np.random.default_rng(66)
    for trial in range(200):
        K = int(rng.integers(2, 25))
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        p0 = rng.uniform(-0.2, 0.2, 3)
        p = p0 + np.outer(rng.uniform(-0.3, 0.3, K), d)
        n = rng.normal(size=(K, 3))
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        mu = float(rng.uniform(0.2, 1.2))
        w = feasible_wrenches(rng, p, n, mu, 5)
        w[:, 3:] += rng.uniform(0.05, 3.0, (5, 1)) * rng.choice([-1, 1], (5, 1)) * d
        f, c = solve_mvf_fast(p, n, mu, w), solve_mvf_clarabel(p, n, mu, w)
        assert not c.feasible.any(), (trial, c.status)
        assert not f.feasible.any(), (trial, f.status)
        assert np.isinf(f.mvf_N).all()
        assert (f.status == "infeasible").all()


@pytest.mark.parametrize("kernel", ["qr", "cholesky", "lockstep"])
def test_kernels_farkas_certificate(kernel):
    """Each kernel's own embedding detects infeasibility (no presolve, no fallback), and solves a feasible twin."""
    status, _, y = solve_standard_form(np.array([[0.0, 1.0, 0.0, 0.0]]), np.array([-1.0]), 1, kernel=kernel)
    assert status == "infeasible" and y @ [-1.0] == pytest.approx(1.0)
    A = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]])
    status, _, _ = solve_standard_form(A, np.array([1.0, 2.0]), 1, kernel=kernel)
    assert status == "infeasible"
    status, z, _ = solve_standard_form(A, np.array([2.0, 1.0]), 1, kernel=kernel)
    assert status == "optimal" and z[0] == pytest.approx(0.0, abs=1e-8)


def test_the_cholesky_path_hands_back_what_it_cannot_finish(flat_cups):
    """Stopped short, the Cholesky path answers "fallback" (never a guess); the QR kernel its own verdict."""
    p, n = flat_cups
    rg = reduce_geometry(p, n, 0.5)
    A, b = rg.A[: rg.m], rg.U[:, : rg.m].T @ np.array([1.0, 2.0, 30.0, 0.1, -0.2, 0.05])
    full = {k: solve_standard_form(A, b, len(p), kernel=k) for k in ("qr", "cholesky")}
    assert full["qr"][0] == full["cholesky"][0] == "optimal"
    assert full["cholesky"][1][0] == pytest.approx(full["qr"][1][0], rel=1e-8)
    assert solve_standard_form(A, b, len(p), kernel="cholesky", max_iter=2)[0] == "fallback"
    # Two iterations from the start: not even the reduced accuracy the QR kernel would accept.
    assert solve_standard_form(A, b, len(p), kernel="qr", max_iter=2)[0] == "numerical_error"
    with pytest.raises(ValueError, match="kernel must be"):
        solve_standard_form(A, b, len(p), kernel="lu")


def test_trajectory_ipm_steps_take_the_cholesky_path(feasible_set):
    """The warm drivers' interior-point steps: the Cholesky path, the QR kernel redoing very few."""
    problems, _, _ = feasible_set
    stats = [fast_path_stats(p, n, mu, w) for _, p, n, mu, w in problems]
    ipm = sum(st["ipm_steps"] for st in stats)
    redone = sum(st["qr_fallbacks"] for st in stats)
    assert ipm > 5_000  # random order: most steps start cold
    assert redone <= 0.02 * ipm, redone


def test_closed_form_quasi_static_tilt():
    """6 coplanar cups, static tilt: 6 Fv = W cos(th) + W sin(th) / mu."""
    x, z = np.meshgrid([-0.2, 0.0, 0.2], [-0.05, 0.05])
    p = np.c_[x.ravel(), np.full(6, 0.02), z.ravel()]  # G 2 cm below the face
    n = np.tile([0.0, 1.0, 0.0], (6, 1))
    mass, mu = 5.0, 0.6
    th = np.deg2rad(np.linspace(0, 80, 41))
    W = mass * 9.81
    # F = -m g_G with g_G = 9.81 [-sin th, -cos th, 0]; no moment.
    wrench = np.c_[W * np.sin(th), W * np.cos(th), np.zeros((len(th), 4))]
    expected = (W * np.cos(th) + W * np.sin(th) / mu) / 6
    for sol in (solve_mvf_fast(p, n, mu, wrench), solve_mvf_clarabel(p, n, mu, wrench)):
        np.testing.assert_allclose(sol.mvf_N, expected, rtol=1e-7)


def test_many_matches_single_and_threads():
    problems = _problems(seed=7, n_geoms=6, S=50)
    K = 9
    rng = np.random.default_rng(8)
    geoms = [random_grasp(rng, K, kind) for kind in ("plate", "sphere", "collinear")]
    p = np.stack([g[0] for g in geoms])
    n = np.stack([g[1] for g in geoms])
    mu = np.array([0.4, 0.7, 1.0])
    w = np.stack([feasible_wrenches(rng, p[i], n[i], mu[i], 300) for i in range(3)])
    many = solve_mvf_fast_many(p, n, mu, w)
    for i in range(3):
        one = solve_mvf_fast(p[i], n[i], mu[i], w[i], threads=1)
        np.testing.assert_allclose(many[i].mvf_N, one.mvf_N, rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(many[i].feasible, one.feasible)
    for kind, pp, nn, mm, ww in problems:
        a = solve_mvf_fast(pp, nn, mm, ww, threads=1)
        b = solve_mvf_fast(pp, nn, mm, ww, threads=2)
        np.testing.assert_allclose(a.mvf_N, b.mvf_N, rtol=1e-7, atol=1e-7)


def test_zero_wrench_and_registry():
    rng = np.random.default_rng(9)
    p, n = random_grasp(rng, 6, "plate")
    w = np.zeros((3, 6))
    sol = solve_mvf(p, n, 0.5, w, solver="fast")
    assert sol.feasible.all() and (sol.mvf_N == 0).all()
    w = feasible_wrenches(rng, p, n, 0.5, 4)
    a, b = solve_mvf(p, n, 0.5, w, solver="fast"), solve_mvf(p, n, 0.5, w, solver="clarabel")
    np.testing.assert_allclose(a.mvf_N, b.mvf_N, rtol=AGREE_RTOL, atol=AGREE_RTOL)


def test_reduce_geometry_rank():
    rng = np.random.default_rng(10)
    p, n = random_grasp(rng, 8, "collinear")
    assert reduce_geometry(p, n, 0.5).m == 5
    p, n = random_grasp(rng, 8, "plate")
    assert reduce_geometry(p, n, 0.5).m == 6


# ----------------------------------------------------------------------------
# Certified warm start along trajectories
# ----------------------------------------------------------------------------


def _builtin_trajectories():
    from polypus.bench import scenario_problem
    from polypus.scenario import builtin_names

    return [(name, *scenario_problem(name)) for name in builtin_names()]


@pytest.fixture(scope="module")
def trajectories():
    return _builtin_trajectories()


def test_warm_path_agrees_on_builtin_trajectories(trajectories):
    """Every built-in scenario: the warm path matches Clarabel and the cold IPM."""
    hits = total = 0
    for name, p, n, mu, w in trajectories:
        warm = solve_mvf_fast(p, n, mu, w, threads=1)
        cold = solve_mvf_fast(p, n, mu, w, threads=1, warm=False)
        ref = solve_mvf_clarabel(p, n, mu, w)
        np.testing.assert_array_equal(warm.feasible, ref.feasible, err_msg=name)
        np.testing.assert_array_equal(warm.feasible, cold.feasible, err_msg=name)
        ok = ref.feasible
        scale = np.maximum(1.0, ref.mvf_N[ok])
        assert np.max(np.abs(warm.mvf_N[ok] - ref.mvf_N[ok]) / scale) <= AGREE_RTOL, name
        assert np.max(np.abs(warm.mvf_N[ok] - cold.mvf_N[ok]) / scale) <= AGREE_RTOL, name
        assert np.isinf(warm.mvf_N[~ok]).all()
        st = fast_path_stats(p, n, mu, w)
        hits += st["warm_hits"]
        total += st["warm_hits"] + st["ipm_steps"]
        if name.startswith(("paper-box", "paper-sphere", "paper-trapezoid")):
            assert st["warm_hit_rate"] >= 0.95, (name, st)
    assert hits / total >= 0.8  # the warm path is what solves these trajectories


def test_warm_path_threads_and_chunks(trajectories):
    """Chunking across threads restarts the warm path cold; results agree."""
    name, p, n, mu, w = next(t for t in trajectories if t[0] == "paper-box-mu0.6")
    a = solve_mvf_fast(p, n, mu, w, threads=1)
    b = solve_mvf_fast(p, n, mu, w, threads=2)
    np.testing.assert_allclose(a.mvf_N, b.mvf_N, rtol=1e-8, atol=1e-8)
    np.testing.assert_array_equal(a.feasible, b.feasible)


def _two_finger_line(K=6):
    """Two straight fingers whose cups lie on one line (the y axis), pinching."""
    y = np.r_[np.linspace(-0.15, -0.05, K // 2), np.linspace(0.05, 0.15, K - K // 2)]
    p = np.c_[np.zeros(K), y, np.full(K, 0.02)]
    side = np.where(np.arange(K) < K // 2, -1.0, 1.0)
    n = np.c_[0.8 * side, np.zeros(K), np.ones(K)]
    return p, n / np.linalg.norm(n, axis=1, keepdims=True)


def test_warm_path_flags_infeasible_steps_mid_trajectory():
    """A torque about the cup line appears mid-trajectory: flagged step by step."""
    p, n = _two_finger_line()
    mu = 0.6
    S = 600
    t = np.linspace(0.0, 1.0, S)
    mass = 3.0
    acc = np.c_[2.0 * np.sin(2 * np.pi * t), 1.5 * np.cos(3 * t), 9.81 + 3.0 * np.sin(5 * t)]
    w = np.c_[mass * acc, np.zeros((S, 3))]
    # Moments the line can carry (about axes perpendicular to it) change smoothly.
    w[:, 3] = 0.2 * np.sin(4 * t)
    w[:, 5] = 0.1 * np.cos(2 * t)
    w[:, 4] = 0.02 * w[:, 0]  # zero torque about the cup line (through z = 0.02)
    bad = (t > 0.3) & (t < 0.55) | (t > 0.8) & (t < 0.82)
    w[bad, 4] += 0.5 + np.sin(7 * t[bad])  # torque about the cup line (y): cannot be held
    fast = solve_mvf_fast(p, n, mu, w, threads=1)
    ref = solve_mvf_clarabel(p, n, mu, w)
    np.testing.assert_array_equal(ref.feasible, ~bad)
    np.testing.assert_array_equal(fast.feasible, ~bad)
    assert np.isinf(fast.mvf_N[bad]).all() and (fast.status[bad] == "infeasible").all()
    ok = ~bad
    assert np.max(np.abs(fast.mvf_N[ok] - ref.mvf_N[ok]) / np.maximum(1.0, ref.mvf_N[ok])) <= AGREE_RTOL
    st = fast_path_stats(p, n, mu, w)
    assert st["presolved"] == bad.sum()
    assert st["warm_hit_rate"] >= 0.9, st  # the warm path resumes after each infeasible stretch


def test_warm_certificate_rejects_wrong_candidates():
    """The certificate accepts only optimal points, whatever produced them."""

    rng = np.random.default_rng(11)
    p, n = random_grasp(rng, 8, "plate")
    mu = 0.5
    w = feasible_wrenches(rng, p, n, mu, 40)
    rg = reduce_geometry(p, n, mu)
    batch = prepare_batch([rg], [w])
    X, Y, status, _, _ = run_kernels(batch, 1, False)
    A, m, K = rg.A, rg.m, rg.K
    s = np.empty(1 + 3 * K)
    for t in range(len(w)):
        assert status[t] == OPTIMAL
        x, y = X[t].copy(), Y[t].copy()
        assert certify(A, m, batch.b[t], K, x, y, s)
        # Another step's solution, a perturbed dual, a suboptimal primal: all rejected.
        assert not certify(A, m, batch.b[(t + 1) % len(w)], K, x, y, s)
        y2 = y.copy()
        y2[:m] += 1e-6 * rng.normal(size=m)
        assert not certify(A, m, batch.b[t], K, x, y2, s)
        x2 = x.copy()
        x2[0] += 1e-6 * max(1.0, x[0])
        assert not certify(A, m, batch.b[t], K, x2, y, s)


def test_warm_path_random_order_steps_agree(feasible_set):
    """Unordered steps (the 10,000-problem set) exercise warm-start failures: cold and warm agree."""
    problems, fast, _ = feasible_set
    for (_, p, n, mu, w), f in list(zip(problems, fast))[:100]:
        cold = solve_mvf_fast(p, n, mu, w, warm=False)
        np.testing.assert_array_equal(cold.feasible, f.feasible)
        np.testing.assert_allclose(cold.mvf_N, f.mvf_N, rtol=AGREE_RTOL, atol=AGREE_RTOL)


# ----------------------------------------------------------------------------
# Cold steps: the lock-step Cholesky kernel (QR only where it gives up)
# ----------------------------------------------------------------------------


def test_cold_lockstep_agrees_on_the_feasible_set(feasible_set):
    """All 10,000 problems cold (no warm start): Clarabel's MVF to 1e-6, QR redoing very few."""
    problems, _, ref = feasible_set
    redone = solved = 0
    for (kind, p, n, mu, w), c in zip(problems, ref):
        cold = solve_mvf_fast(p, n, mu, w, threads=1, warm=False)
        assert cold.feasible.all(), (kind, cold.status)
        err = np.abs(cold.mvf_N - c.mvf_N) / np.maximum(1.0, c.mvf_N)
        assert err.max() <= AGREE_RTOL, (kind, err.max())
        st = fast_path_stats(p, n, mu, w, warm=False)
        redone += st["qr_fallbacks"]
        solved += st["ipm_steps"]
    assert solved == 10_000
    assert redone <= 0.02 * solved, redone  # the QR kernel is the fallback, not the workhorse


def test_cold_lockstep_independent_of_lane_order_and_threads():
    """Each lane is its own problem: order of the steps and thread count change nothing."""
    rng = np.random.default_rng(21)
    p, n = random_grasp(rng, 9, "sphere")
    w = feasible_wrenches(rng, p, n, 0.5, 150)
    a = solve_mvf_fast(p, n, 0.5, w, threads=1, warm=False)
    b = solve_mvf_fast(p, n, 0.5, w[::-1], threads=1, warm=False)
    c = solve_mvf_fast(p, n, 0.5, w, threads=2, warm=False)
    np.testing.assert_array_equal(a.mvf_N, b.mvf_N[::-1])
    np.testing.assert_array_equal(a.mvf_N, c.mvf_N)


def test_lockstep_start_residuals_are_those_of_the_residual_pass():
    """load_lane sets the start's residuals in closed form: they are the residual pass's, to rounding.

    Grasps of full and of reduced rank (collinear cups), on every lane.
    """
    from polypus.mvf.fast.api import _steps
    from polypus.mvf.fast.lane_state import LANES, lane_workspace
    from polypus.mvf.fast.lockstep import load_lane, residuals, start_points

    rng = np.random.default_rng(23)
    for kind in ("plate", "collinear"):
        p, n = random_grasp(rng, 6, kind)
        w = feasible_wrenches(rng, p, n, 0.5, LANES)
        batch = prepare_batch([reduce_geometry(p, n, 0.5)], [w])
        steps = _steps(batch)
        lanes, sc, res, dirs, wk = lane_workspace(6)
        start = start_points(steps, 6)
        for l in range(LANES):
            load_lane(lanes, l, l, 6, steps, start, res)
        closed = [a.copy() for a in (res.rp, res.rd, res.rg, res.mu)]
        assert (res.code == -1).all()
        residuals(lanes, 6, res)
        for got, want in zip(closed, (res.rp, res.rd, res.rg, res.mu)):
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_cold_lockstep_infeasible_and_mixed():
    """Collinear cups under a torque about their line, mixed with feasible steps, cold."""
    p, n = _two_finger_line()
    rng = np.random.default_rng(22)
    w = feasible_wrenches(rng, p, n, 0.6, 80)
    bad = np.arange(80) % 3 == 0
    w[bad, 4] += 1.0 + w[bad, 2] * 0.02  # moment about the cup line
    cold = solve_mvf_fast(p, n, 0.6, w, threads=1, warm=False)
    ref = solve_mvf_clarabel(p, n, 0.6, w)
    np.testing.assert_array_equal(cold.feasible, ref.feasible)
    ok = ref.feasible
    assert np.max(np.abs(cold.mvf_N[ok] - ref.mvf_N[ok]) / np.maximum(1.0, ref.mvf_N[ok])) <= AGREE_RTOL


# ----------------------------------------------------------------------------
# Active-set continuation along a trajectory
# ----------------------------------------------------------------------------


def test_continuation_carries_the_box_trajectory(trajectories):
    """paper-box-mu0.6: most steps are one solve with the previous factorisation."""
    _, p, n, mu, w = next(t for t in trajectories if t[0] == "paper-box-mu0.6")
    st = fast_path_stats(p, n, mu, w)
    assert st["continued"] >= 0.8 * st["steps"], st


def test_every_warm_and_continued_step_is_certified(trajectories):
    """Each answer of the warm path or of the continuation passes the whole certificate again."""
    checked = 0
    for name, p, n, mu, w in trajectories:
        rg = reduce_geometry(p, n, mu)
        batch = prepare_batch([rg], [w])
        X, Y, status, _, path = run_kernels(batch, 1, True)
        s = np.empty(1 + 3 * rg.K)
        for t in np.flatnonzero((path == WARM) | (path == CONTINUED)):
            assert status[t] == OPTIMAL
            assert certify(rg.A, rg.m, batch.b[t], rg.K, X[t].copy(), Y[t].copy(), s), (name, t)
            checked += 1
    assert checked > 5_000


def test_primal_certificate_rejects_wrong_candidates():
    """The continuation's check: the forces must balance this wrench, stay in the cones, close the gap."""
    rng = np.random.default_rng(12)
    p, n = random_grasp(rng, 8, "plate")
    w = feasible_wrenches(rng, p, n, 0.5, 30)
    rg = reduce_geometry(p, n, 0.5)
    batch = prepare_batch([rg], [w])
    X, Y, status, _, _ = run_kernels(batch, 1, False)
    for t in range(len(w)):
        x, y = X[t].copy(), Y[t].copy()
        assert certify_primal(rg.A, rg.m, batch.b[t], rg.K, x, y)
        assert not certify_primal(rg.A, rg.m, batch.b[(t + 1) % len(w)], rg.K, x, y)
        x2 = x.copy()
        x2[0] += 1e-6 * max(1.0, x[0])
        assert not certify_primal(rg.A, rg.m, batch.b[t], rg.K, x2, y)
        x3 = x.copy()
        k = 1 + 3 * int(np.argmax(x[1::3]))
        x3[k + 1] += 2.0 * x3[k]  # friction beyond the cone
        assert not certify_primal(rg.A, rg.m, batch.b[t], rg.K, x3, y)


def test_reduce_geometry_many_matches_one_grasp_at_a_time():
    """The batched reduction used by the grasp search (issue 13) gives each grasp's own reduction."""
    from polypus.mvf.fast.geometry import reduce_geometry, reduce_geometry_many

    rng = np.random.default_rng(1)
    p = rng.normal(size=(40, 6, 3)) * 0.1
    n = rng.normal(size=(40, 6, 3))
    n /= np.linalg.norm(n, axis=2, keepdims=True)
    p[3] = np.outer(np.linspace(-0.2, 0.2, 6), [1.0, 0, 0])  # cups on one line: rank 5, the fallback
    n[3] = [0.0, 1.0, 0.0]
    many = reduce_geometry_many(p, n, 0.6)
    assert [g.m for g in many].count(6) == 39 and many[3].m < 6
    for g, pp, nn in zip(many, p, n):
        one = reduce_geometry(pp, nn, 0.6)
        assert g.m == one.m and g.K == one.K
        for name in ("A", "U", "P_min", "s_hat", "y_hat"):
            np.testing.assert_allclose(getattr(g, name), getattr(one, name), rtol=0, atol=1e-12, err_msg=name)


def test_reduced_geometries_of_recent_grasps_are_reused_and_unchanged():
    """The cache of reduced grasps gives the reduction afresh to the last bit, keeps its own copy of the
    cups (a caller changing its arrays later changes nothing) and stays bounded."""
    from polypus.mvf.fast import geometry

    rng = np.random.default_rng(3)
    p = rng.normal(scale=0.1, size=(5, 6, 3))
    n = rng.normal(size=(5, 6, 3))
    n /= np.linalg.norm(n, axis=2, keepdims=True)
    first = geometry.reduce_geometry_many(p, n, 0.5)
    geometry._RECENT.clear()
    fresh = geometry.reduce_geometry_many(p, n, 0.5)
    again = geometry.reduce_geometry_many(p, n, 0.5)
    assert all(a is b for a, b in zip(fresh, again))
    for a, b in zip(first, fresh):
        for f in ("A", "U", "P_min", "s_hat", "y_hat", "p_G", "n_G"):
            assert np.array_equal(getattr(a, f), getattr(b, f))
    p[:] = 0.0
    assert not np.array_equal(again[0].p_G, p[0])
    many = rng.normal(size=(geometry.RECENT_GRASPS + 10, 2, 3))
    geometry.reduce_geometry_many(many, many / np.linalg.norm(many, axis=2, keepdims=True), 0.5)
    assert len(geometry._RECENT) <= geometry.RECENT_GRASPS


def test_a_step_no_kernel_certifies_is_solved_again_by_clarabel(monkeypatch, flat_cups):
    """The kernels' MAX_ITER / NUMERICAL steps are re-solved by Clarabel, never guessed, and say so."""
    from polypus.mvf.fast import api
    from polypus.mvf.fast.constants import MAX_ITERATIONS, NUMERICAL

    p_G, n_G = flat_cups
    th = np.linspace(0.0, 1.2, 12)  # the box at rest, tilted (test_problem's closed form)
    wrenches = [W * np.c_[np.sin(th), np.cos(th), np.zeros((12, 4))] for W in (49.0, 30.0, 10.0)]
    plain = solve_mvf_fast_many(np.stack([p_G] * 3), np.stack([n_G] * 3), 0.5, wrenches, threads=1)
    kernels = api.run_kernels

    def failing(batch, *args, **kwargs):
        X, Y, status, iters, path = kernels(batch, *args, **kwargs)
        status[[5, 17]] = MAX_ITERATIONS, NUMERICAL  # grasp 0 step 5, grasp 1 step 5
        X[[5, 17]] = np.nan
        return X, Y, status, iters, path

    monkeypatch.setattr(api, "run_kernels", failing)
    sols = solve_mvf_fast_many(np.stack([p_G] * 3), np.stack([n_G] * 3), 0.5, wrenches, threads=1)
    for g, step in ((0, 5), (1, 5)):
        ref = solve_mvf_clarabel(p_G, n_G, 0.5, wrenches[g][step:step + 1])
        assert sols[g].status[step] == f"{ref.status[0]} (clarabel fallback)"
        assert sols[g].mvf_N[step] == pytest.approx(ref.mvf_N[0], rel=1e-12)
        assert ref.feasible[0] and sols[g].feasible[step]
    assert not any("fallback" in s for s in sols[2].status)
    others = np.arange(12) != 5
    assert np.array_equal(sols[0].mvf_N[others], plain[0].mvf_N[others])  # the certified steps untouched
    assert np.array_equal(sols[2].mvf_N, plain[2].mvf_N)
