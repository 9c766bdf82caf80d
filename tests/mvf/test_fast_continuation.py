"""The continuation's runs (fast/continuation.py): many steps from one previous step, certified side by side."""

import numpy as np
import pytest

from polypus.bench import _batched, scenario_problem
from polypus.mvf.clarabel import solve_mvf_clarabel
from polypus.mvf.fast.active_set import CLASSIFY_RTOL, classify, warm_work
from polypus.mvf.fast.api import fast_path_stats, run_kernels, solve_mvf_fast
from polypus.mvf.fast.continuation import (FIRST_LANES, RUN_LANES, _certify_lanes, certify_primal,
                                           continuation_operator, continue_run, run_work)
from polypus.mvf.fast.drivers import CONTINUED, WARM
from polypus.mvf.fast.geometry import reduce_geometry
from polypus.mvf.fast.warm import warm_step


@pytest.fixture(scope="module")
def box():
    """paper-box-mu0.6 solved by the drivers, and the continuation's state after its first warm step."""
    _, batch = _batched([scenario_problem("paper-box-mu0.6")])
    X, Y, status, iters, path = run_kernels(batch, 1, True)
    assert path[1] == WARM and (path[2:100] == CONTINUED).all()
    g = batch.geoms[0]
    A, m, K = batch.A[0], int(batch.m[0]), batch.K
    # The driver's warm step 1 from step 0, redone here: its forces, dual and continuation operator.
    ww = warm_work(K)
    fvact = classify(A, m, K, X[0], Y[0], ww.cls, CLASSIFY_RTOL)
    x = X[0] * (batch.bnorm[0] / batch.bnorm[1])
    y = Y[0].copy()
    s = np.empty_like(x)
    rows = warm_step(A, m, batch.b[1], K, ww.cls, fvact, x, y, s, ww)
    assert rows > 0
    continuation_operator(A, m, K, ww.cls, fvact, x, y, rows, ww)
    np.testing.assert_array_equal(x, X[1])
    return dict(batch=batch, X=X, path=path, A=A, m=m, K=K, g=g, x1=x.copy(), y=y, G=ww.G.copy(), ax1=ww.ax.copy())


def _run(box, stop, skip=None, geo=None, b=None):
    """continue_run from step 2, on the forces of the warm step 1; its results, state and return."""
    batch = box["batch"]
    N, n = len(batch.geo), 1 + 3 * box["K"]
    X, Y = np.full((N, n), np.nan), np.full((N, 6), np.nan)
    status, iters, path = np.full(N, -9), np.full(N, -9), np.full(N, -1)
    xp, ax = box["x1"].copy(), box["ax1"].copy()
    done, missed = continue_run(box["A"], box["m"], batch.b if b is None else b, batch.bnorm,
                        batch.geo if geo is None else geo, (batch.pre_status >= 0) if skip is None else skip, 0, box["K"],
                        2, stop, batch.bnorm[1], xp, ax, box["y"], box["G"], run_work(box["K"]), CONTINUED,
                        X, Y, status, iters, path)
    return done, missed, X, Y, status, path, xp, ax


def test_a_run_gives_the_forces_of_the_steps_taken_one_by_one(box):
    """x_t = f x_{t-1} + G^T (b_t - f A x_{t-1}) step after step (f the ratio of the wrench norms) and the run's
    closed form from one previous step agree to rounding; every step of the run is certified and stored."""
    batch, A, G = box["batch"], box["A"], box["G"]
    done, missed, X, Y, status, path, xp, ax = _run(box, 400)
    # The run ends where the drivers left the continuation too: step 101 fails its certificate.
    assert done == 101 and missed and box["path"][101] != CONTINUED
    stop = done
    x = box["x1"].copy()
    for t in range(2, stop):
        f = batch.bnorm[t - 1] / batch.bnorm[t]
        x = f * x + G.T @ (batch.b[t] - f * (A @ x))
        np.testing.assert_allclose(X[t], x, rtol=0, atol=1e-12)
        assert certify_primal(A, box["m"], batch.b[t], box["K"], X[t], box["y"])
    assert (path[2:stop] == CONTINUED).all() and (status[2:stop] == 0).all()
    assert (Y[2:stop] == box["y"]).all()
    assert np.isnan(X[stop:]).all() and (path[stop:] == -1).all()
    # The state handed back is the last step's: its forces and their A x.
    np.testing.assert_array_equal(xp, X[stop - 1])
    np.testing.assert_allclose(ax, A @ X[stop - 1], rtol=0, atol=1e-14)
    # And the drivers' own answers (the same runs, in one chunk).
    np.testing.assert_allclose(X[2:stop], box["X"][2:stop], rtol=0, atol=1e-12)


#: Where the blocks of a run from step 2 end (FIRST_LANES lanes, then twice as many each time) and steps near them.
_EDGES = [2 + FIRST_LANES * (2 ** k - 1) for k in range(1, 4)]


@pytest.mark.parametrize("stop", sorted({3, 100} | {e + d for e in _EDGES for d in (-1, 0, 1)}))
def test_a_run_ends_at_stop_whatever_its_blocks(box, stop):
    """The blocks double from FIRST_LANES to RUN_LANES lanes: a run ends at ``stop`` wherever it falls in them."""
    assert _EDGES[-1] + 1 < 101  # all within the box's first run
    done, missed, X, _, _, path, xp, _ = _run(box, stop)
    full = _run(box, 400)[2]
    assert done == stop and not missed
    assert (path[2:stop] == CONTINUED).all() and (path[stop:] == -1).all()
    np.testing.assert_array_equal(X[2:stop], full[2:stop])  # the same anchor: the very same forces
    np.testing.assert_array_equal(xp, X[stop - 1])


def test_a_run_stops_at_a_presolved_step_and_at_another_grasp(box):
    batch = box["batch"]
    skip = batch.pre_status >= 0
    skip[57] = True
    done, missed, X, _, _, path, _, _ = _run(box, 400, skip=skip)
    assert done == 57 and not missed and (path[2:57] == CONTINUED).all() and path[57] == -1 and np.isnan(X[57]).all()
    geo = batch.geo.copy()
    geo[73:] = 1
    done, missed, _, _, _, path, _, _ = _run(box, 400, geo=geo)
    assert done == 73 and not missed and (path[73:] == -1).all()


def test_a_step_whose_certificate_fails_ends_the_run_with_the_state_of_the_step_before(box):
    """A wrench the active set cannot carry (reversed): the steps before it are kept, the state is theirs."""
    batch, A = box["batch"], box["A"]
    b = batch.b.copy()
    b[41] = -b[41]
    done, missed, X, _, _, path, xp, ax = _run(box, 400, b=b)
    assert done == 41 and missed
    assert (path[2:41] == CONTINUED).all() and path[41] == -1 and np.isnan(X[41:]).all()
    np.testing.assert_array_equal(xp, X[40])
    np.testing.assert_allclose(ax, A @ X[40], rtol=0, atol=1e-14)
    # Failing at the run's first step: nothing stored, the state as it was.
    b[2] = -b[2]
    done, missed, X, _, _, path, xp, ax = _run(box, 400, b=b)
    assert done == 2 and missed and (path == -1).all()
    np.testing.assert_array_equal(xp, box["x1"])
    np.testing.assert_array_equal(ax, box["ax1"])


def test_the_lanes_certificate_is_each_steps_certificate(box):
    """_certify_lanes on RUN_LANES drawn force vectors (certified, pulled out of a cone, off the wrench, off the
    gap, negative vacuum) gives each lane certify_forces's verdict, and its A x."""
    batch, A, m, K, y = box["batch"], box["A"], box["m"], box["K"], box["y"]
    R = RUN_LANES
    rng = np.random.default_rng(7)
    steps = rng.integers(2, 101, R)  # the steps of the first run: certified with its dual y
    xs = box["X"][steps].copy()
    bs = batch.b[steps].copy()
    kind = np.arange(R) % 5
    for l in range(R):
        k = rng.integers(K)
        if kind[l] == 1:  # a cup's friction outside its cone
            xs[l, 2 + 3 * k] += 2.0 * (xs[l, 1 + 3 * k] + 1e-3)
        elif kind[l] == 2:  # forces that do not balance the wrench
            xs[l, 1 + 3 * k] += 1e-6
        elif kind[l] == 3:  # a duality gap
            bs[l] *= 1.0 + 1e-6
        elif kind[l] == 4:  # negative vacuum
            xs[l, 0] = -1e-6
    xr = np.ascontiguousarray(xs.T).reshape(-1).copy()  # lane l's entry j at j * R + l
    br = np.ascontiguousarray(bs.T).reshape(-1).copy()
    axr, lr = np.empty(6 * R), np.empty(4 * R)
    _certify_lanes(A, m, K, y, xr, br, axr, lr, R)
    verdict = lr[2 * R:3 * R]
    for l in range(R):
        assert verdict[l] == float(certify_primal(A, m, bs[l], K, xs[l], y)), (l, kind[l])
        np.testing.assert_allclose(axr.reshape(6, R)[:, l], A @ xs[l], rtol=0, atol=1e-14)
    assert verdict[kind == 0].all() and not verdict[kind != 0].any()


def test_runs_on_a_rank_deficient_grasp_agree_with_clarabel():
    """Four cups on a line (rank 5: no moment about the line): the runs carry the trajectory, with the rows
    past the rank out of every sum, and every step agrees with Clarabel."""
    K = 4
    p = np.column_stack([np.linspace(-0.1, 0.1, K), np.zeros(K), np.zeros(K)])
    n = np.tile([0.0, 0.0, 1.0], (K, 1))
    assert reduce_geometry(p, n, 0.5).m == 5
    t = np.linspace(0.0, 1.0, 3000)
    w = np.zeros((len(t), 6))
    w[:, 0] = 0.5 * np.cos(2 * t)
    w[:, 2] = -9.81 * (1 + 0.3 * np.sin(3 * t))
    w[:, 4] = 0.05 * np.sin(5 * t)
    fast, ref = solve_mvf_fast(p, n, 0.5, w, threads=1), solve_mvf_clarabel(p, n, 0.5, w)
    assert fast.feasible.all() and ref.feasible.all()
    np.testing.assert_allclose(fast.mvf_N, ref.mvf_N, rtol=1e-8, atol=1e-8)
    assert fast_path_stats(p, n, 0.5, w)["continued"] >= 0.99 * len(t)
