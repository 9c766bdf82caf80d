"""The fast solver's Python API: batching, scalings, the Clarabel fallback."""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from ..clarabel import solve_mvf_clarabel
from ...defaults import BINDING_RTOL
from ..problem import MVFSolution, classify_contacts
from .constants import FALLBACK, MAX_ITER, MAX_ITERATIONS, NUMERICAL, STATUS_NAMES
from .drivers import CONTINUED, IPM, QR_REDONE, WARM, solve_chunk
from .geometry import ReducedGeometry, reduce_geometry, reduce_geometry_many, shift_into_cone
from .ipm import ipm_solve, ipm_work
from .lane_state import LANES, lane_workspace
from .lockstep import solve_cold, solve_lanes
from .pool import run_all
from .records import Results, Steps
from .scaling import normalise_wrenches, unscale_forces


@dataclass(frozen=True)
class _Batch:
    """Flattened steps of one or more grasps with the same cup count."""

    geoms: list
    A: np.ndarray  # (G, 6, n)
    m: np.ndarray  # (G,)
    P: np.ndarray  # (G, n, 6)
    shat: np.ndarray  # (G, n)
    yhat: np.ndarray  # (G, 6)
    geo: np.ndarray  # (N,) grasp of each step
    b: np.ndarray  # (N, 6) reduced wrench, normalised to ||b|| = 1
    bnorm: np.ndarray  # (N,)
    pre_status: np.ndarray  # (N,) -1 to solve, else a status code
    K: int


def prepare_batch(geoms: list[ReducedGeometry], wrenches: list[np.ndarray], stacked: np.ndarray | None = None
                  ) -> _Batch:
    """Project every wrench on its grasp's row space and normalise it (all grasps at once).

    Grasp g's steps ``w`` have coordinates ``w @ U_g`` in its orthonormal basis; the first ``m_g`` of
    them are the reduced wrench ``b``, the rest (nonzero only for a rank-deficient grasp) must vanish.
    ``stacked``: the wrenches as one (B, S, 6) array already, if the caller has it (not stacked again).
    """
    K = geoms[0].K
    m = np.array([g.m for g in geoms], dtype=np.int64)
    if len(geoms) == 1:  # one trajectory: one product
        W = wrenches[0]
        coords = W @ geoms[0].U
        geo = np.zeros(len(W), dtype=np.int64)
    else:
        counts = np.array([len(w) for w in wrenches], dtype=np.int64)
        geo = np.repeat(np.arange(len(geoms), dtype=np.int64), counts)
        if len(set(counts.tolist())) == 1:  # equal step counts (a search): one stacked product
            W = _stack(wrenches) if stacked is None else stacked
            coords = (W @ _stack([g.U for g in geoms])).reshape(-1, 6)
            W = W.reshape(-1, 6)
        else:
            W = np.concatenate(wrenches)
            coords = np.concatenate([w @ g.U for g, w in zip(geoms, wrenches)])
    # The norms, the presolve and the normalisation: one compiled loop (the same operations as NumPy's).
    b, bnorm, pre = normalise_wrenches(np.ascontiguousarray(coords), _writeable(W), m, geo)
    # C-contiguous stacks whatever the layout of the grasps' arrays: every other layout is one more
    # compilation of the drivers.
    return _Batch(geoms, _stack([g.A for g in geoms]), m, _stack([g.P_min for g in geoms]),
                  _stack([g.s_hat for g in geoms]), _stack([g.y_hat for g in geoms]), geo, b, bnorm, pre, K)


def _writeable(a: np.ndarray) -> np.ndarray:
    """``a`` C-contiguous and writeable (a read-only array would be one more compilation of a kernel)."""
    a = np.ascontiguousarray(a)
    return a if a.flags.writeable else a.copy()


def _stack(arrays: list[np.ndarray]) -> np.ndarray:
    """The arrays (of one shape) stacked, C-contiguous (one grasp's contiguous array: a view, no copy).

    ``np.array`` of the list, not ``np.stack``: the same array, in less than half the time for a
    search's hundred grasps (``np.stack`` reshapes each array in Python first).
    """
    if len(arrays) == 1:
        return np.ascontiguousarray(arrays[0])[None]
    return np.array(arrays, dtype=float)


def _chunk_bounds(geo: np.ndarray, threads: int, min_chunk: int = 256) -> np.ndarray:
    """Split the steps into ``threads`` contiguous chunks of at least ``min_chunk`` steps.

    A chunk may span several grasps: the driver starts each grasp cold (the
    warm paths need a previous step of the same grasp), so the chunks give the
    same answers as chunks cut at every grasp, without a thread task per grasp.
    """
    N = len(geo)
    length = max(min_chunk, -(-N // max(threads, 1)))
    return np.array([*range(0, N, length), N], dtype=np.int64)  # the starts, distinct and below N, then N


def _steps(batch: _Batch) -> Steps:
    return Steps(batch.A, batch.m, batch.P, batch.shat, batch.yhat, batch.geo, batch.b, batch.bnorm,
                 batch.pre_status >= 0)


def run_kernels(batch: _Batch, threads: int, warm: bool = True, lockstep: bool = True):
    """Solve every step of ``batch``: ``(X, Y, status, iters, path)`` on the normalised problems.

    ``warm``: the trajectory drivers (continuation, warm path, QR kernel);
    otherwise every step cold, with the lock-step kernel (``lockstep``, the
    default) or the QR kernel alone (for comparison).
    """
    cold = not warm and lockstep
    out = _results(batch, every_step_stored=not cold)
    steps = _steps(batch)
    if cold:
        _run_cold(batch, steps, threads, out)
        return tuple(out)
    bounds = _chunk_bounds(batch.geo, threads)

    def run(c):
        solve_chunk(steps, batch.K, warm, bounds[c], bounds[c + 1], out)

    # The kernels release the GIL: Python threads run the chunks in parallel
    # without a second, parallel=True compilation of the drivers.
    run_all(run, range(len(bounds) - 1))
    return tuple(out)


def _results(batch: _Batch, every_step_stored: bool) -> Results:
    """The kernels' output arrays: status the presolve's, X and Y NaN where no kernel stores a solution.

    ``every_step_stored``: the driver (:func:`.drivers.solve_chunk`) stores ``X[t]`` and ``Y[t]`` of every
    step it solves, so only the presolved steps' rows are filled here (not all N of them, a few MB).
    """
    N, n = len(batch.geo), 1 + 3 * batch.K
    if every_step_stored:
        X, Y = np.empty((N, n)), np.empty((N, 6))
        presolved = np.flatnonzero(batch.pre_status >= 0)
        if len(presolved):  # along a trajectory, nearly never
            X[presolved] = np.nan
            Y[presolved] = np.nan
    else:
        X, Y = np.full((N, n), np.nan), np.full((N, 6), np.nan)
    path = np.empty(N, dtype=np.int64)
    path.fill(-1)  # not np.full: its Python wrapper is most of a short trajectory's cost here
    return Results(X, Y, batch.pre_status.copy(), np.zeros(N, dtype=np.int64), path)


def _run_cold(batch: _Batch, steps: Steps, threads: int, out: Results) -> None:
    """Every step cold with the lock-step kernel; ``threads`` contiguous shares run concurrently (no GIL)."""
    todo = np.flatnonzero(batch.pre_status < 0)
    shares = [c for c in np.array_split(todo, max(1, min(threads, len(todo) // (4 * LANES)))) if len(c)]

    def run(share):
        redone = np.zeros(len(out.status), dtype=bool)
        solve_cold(lane_workspace(batch.K), batch.K, steps, share, out, redone)
        return redone

    flags = run_all(run, shares)
    out.path[todo] = IPM
    for f in flags:
        out.path[f] = QR_REDONE


def _to_solutions(batch: _Batch, X: np.ndarray, status: np.ndarray, wrenches: list[np.ndarray]
                  ) -> list[MVFSolution]:
    """Undo the scalings of every step at once, split by grasp; re-solve the rare failed steps with Clarabel."""
    geoms = batch.geoms
    mu = np.array([g.mu for g in geoms])[batch.geo]
    # Unscaling and contact flags: one compiled loop, bit for bit the NumPy expressions of classify_contacts.
    mvf, feasible, normal, tangential, at_limit, at_zero, n_failed = unscale_forces(
        np.ascontiguousarray(X), status, batch.bnorm, mu, BINDING_RTOL)
    names = np.take(STATUS_NAMES, status)  # one gather (fancy indexing of strings is slower)
    any_bad = n_failed > 0  # nearly never: then a search per grasp (5 us each)
    bad = (status == MAX_ITERATIONS) | (status == NUMERICAL) if any_bad else None
    out, start = [], 0
    for rg, w in zip(geoms, wrenches):
        sl = slice(start, start + len(w))
        start += len(w)
        sol = MVFSolution(mvf[sl], feasible[sl], normal[sl], tangential[sl], at_limit[sl], at_zero[sl], names[sl])
        failed = np.flatnonzero(bad[sl]) if any_bad else ()
        out.append(_clarabel_fallback(rg, sol, failed, w) if len(failed) else sol)
    return out


def _clarabel_fallback(rg: ReducedGeometry, sol: MVFSolution, failed: np.ndarray, wrench: np.ndarray
                       ) -> MVFSolution:
    """``sol`` with its steps ``failed`` solved again by Clarabel: a failure is solved again, never guessed."""
    mvf, feasible = sol.mvf_N.copy(), sol.feasible.copy()
    normal, tangential = sol.normal_N.copy(), sol.tangential_N.copy()
    names = sol.status.astype(object)
    ref = solve_mvf_clarabel(rg.p_G, rg.n_G, rg.mu, wrench[failed])
    mvf[failed], feasible[failed] = ref.mvf_N, ref.feasible
    normal[failed], tangential[failed] = ref.normal_N, ref.tangential_N
    names[failed] = [f"{s} (clarabel fallback)" for s in ref.status]
    mvf = np.where(feasible, mvf, np.inf)
    at_limit, at_zero = classify_contacts(mvf, normal, tangential, rg.mu)
    return MVFSolution(mvf, feasible, normal, tangential, at_limit, at_zero, names.astype(str))


def default_threads() -> int:
    """Number of threads a solve uses when none is named: numba's current setting.

    A sweep worker sets it to 1 (its parallelism is one process per core).
    """
    return int(nb.get_num_threads())


def solve_mvf_fast_many(
    p_G: np.ndarray,
    n_G: np.ndarray,
    mu: np.ndarray | float,
    wrench: np.ndarray,
    *,
    threads: int | None = None,
    warm: bool = True,
) -> list[MVFSolution]:
    """Solve the MVF program for many grasps with the same number of cups.

    Parameters
    ----------
    p_G, n_G : (B, K, 3) arrays
        Contact points [m] and outward unit normals of each grasp, object frame.
    mu : float or (B,) array
        Coulomb friction coefficient of each grasp [-], > 0.
    wrench : (B, S, 6) array, or a length-B list of (S_b, 6) arrays
        Required wrench per grasp and step [N, N m].
    threads : int, optional
        Threads to use (default: all numba threads). ``1`` runs serially.
    warm : bool
        Try the certified warm start from the previous step first (default);
        ``False`` solves every step with the interior-point method.

    Returns
    -------
    list of MVFSolution
        One per grasp, with the semantics of
        :func:`polypus.mvf.solve_mvf_reference`.
    """
    p_G = np.asarray(p_G, dtype=float)
    n_G = np.asarray(n_G, dtype=float)
    B = len(p_G)
    mus = np.asarray(mu, dtype=float)
    mus = np.full(B, float(mus)) if mus.ndim == 0 else np.broadcast_to(mus, (B,))
    stacked = None
    if isinstance(wrench, np.ndarray) and wrench.ndim == 3:  # one array: its rows, not a copy of each
        stacked = np.ascontiguousarray(wrench, dtype=float)
        wrenches = list(stacked)
    else:
        wrenches = [np.atleast_2d(np.asarray(w, dtype=float)) for w in wrench]
    geoms = reduce_geometry_many(p_G, n_G, mus)
    batch = prepare_batch(geoms, wrenches, stacked)
    X, _, status, _, _ = run_kernels(batch, threads or default_threads(), warm)
    return _to_solutions(batch, X, status, wrenches)


def solve_mvf_fast(
    p_G: np.ndarray,
    n_G: np.ndarray,
    mu: float,
    wrench: np.ndarray,
    *,
    threads: int | None = None,
    warm: bool = True,
) -> MVFSolution:
    """Solve the MVF program at every step with the compiled interior-point method.

    Same signature and semantics as :func:`polypus.mvf.solve_mvf_reference`.

    Parameters
    ----------
    p_G, n_G : (K, 3) arrays
        Contact points [m] and outward unit normals, object frame.
    mu : float
        Coulomb friction coefficient [-], > 0.
    wrench : (S, 6) array
        Required wrench per step [N, N m].
    threads : int, optional
        Threads to use (default: all numba threads). ``1`` runs serially.
    warm : bool
        Try the certified warm start from the previous step first (default).

    Returns
    -------
    MVFSolution
    """
    p_G = np.atleast_2d(np.asarray(p_G, dtype=float))
    n_G = np.atleast_2d(np.asarray(n_G, dtype=float))
    wrench = np.atleast_2d(np.asarray(wrench, dtype=float))
    return solve_mvf_fast_many(
        p_G[None], n_G[None], mu, wrench[None], threads=threads, warm=warm
    )[0]


def fast_path_stats(
    p_G: np.ndarray, n_G: np.ndarray, mu: float, wrench: np.ndarray, *, threads: int = 1, warm: bool = True
) -> dict:
    """How the fast solver solved each step of one grasp's trajectory.

    Returns
    -------
    dict
        ``warm_hits`` (steps certified from the previous step's solution),
        ``continued`` (those of them solved by the active-set continuation,
        one solve each), ``ipm_steps`` (steps solved by an interior-point
        method), ``qr_fallbacks`` (those the lock-step kernel handed to the
        QR kernel), ``presolved`` (zero or
        inconsistent wrench), ``steps``, ``warm_hit_rate`` (hits over the
        steps that needed a solve) and ``ipm_mean_iterations``.
    """
    p_G = np.atleast_2d(np.asarray(p_G, dtype=float))
    n_G = np.atleast_2d(np.asarray(n_G, dtype=float))
    wrench = np.atleast_2d(np.asarray(wrench, dtype=float))
    batch = prepare_batch([reduce_geometry(p_G, n_G, mu)], [wrench])
    _, _, _, iters, path = run_kernels(batch, threads, warm)
    hits = int(np.sum((path == WARM) | (path == CONTINUED)))
    solved_cold = (path == IPM) | (path == QR_REDONE)
    ipm = int(np.sum(solved_cold))
    return {
        "steps": int(len(wrench)),
        "warm_hits": hits,
        "continued": int(np.sum(path == CONTINUED)),
        "ipm_steps": ipm,
        "qr_fallbacks": int(np.sum(path == QR_REDONE)),
        "presolved": int(np.sum(path < 0)),
        "warm_hit_rate": hits / max(1, hits + ipm),
        "ipm_mean_iterations": float(iters[solved_cold].mean()) if ipm else 0.0,
    }


def solve_standard_form(A: np.ndarray, b: np.ndarray, K: int, *, kernel: str = "qr", max_iter: int = MAX_ITER
                        ) -> tuple[str, np.ndarray, np.ndarray]:
    """Run one interior-point kernel on one raw standard-form problem.

    ``minimise z_0  s.t.  A z = b,  z_0 >= 0,  z_{3k+1:3k+4}`` in the Lorentz
    cone. No presolve: ``A`` (m x (1 + 3K), m <= 6) must have full row rank.
    Meant for testing the kernels' own certificates: ``kernel`` is ``"qr"``
    (the QR kernel), ``"cholesky"`` (the single-problem kernel's Cholesky path
    alone) or ``"lockstep"`` (the lock-step Cholesky kernel alone); the last
    two answer ``"fallback"`` where they would hand the problem to the QR
    kernel. ``max_iter``: the single-problem kernels' iteration limit.

    Returns
    -------
    status : str
    z : (1 + 3K,) array
        Solution (meaningful when optimal).
    y : (m,) array
        Dual solution, or the Farkas certificate (``b^T y = 1``,
        ``-A^T y`` in the cone) when infeasible.
    """
    if kernel not in ("qr", "cholesky", "lockstep"):
        raise ValueError(f"kernel must be 'qr', 'cholesky' or 'lockstep', got {kernel!r}")
    A = np.atleast_2d(np.asarray(A, dtype=float))
    m, n = A.shape
    Ap = np.zeros((6, n))
    Ap[:m] = A
    bp = np.zeros(6)
    bp[:m] = b
    G = A @ A.T
    P = np.zeros((n, 6))
    P[:, :m] = np.linalg.solve(G, A).T
    c = np.zeros(n)
    c[0] = 1.0
    y_hat = np.zeros(6)
    y_hat[:m] = np.linalg.solve(G, A @ c)
    s_hat = shift_into_cone(c - A.T @ y_hat[:m], K)
    if kernel == "lockstep":
        out = Results(np.full((1, n), np.nan), np.full((1, 6), np.nan), np.full(1, -1, dtype=np.int64),
                      np.zeros(1, dtype=np.int64), np.full(1, -1, dtype=np.int64))
        steps = Steps(Ap[None], np.array([m]), P[None], s_hat[None], y_hat[None], np.zeros(1, dtype=np.int64),
                      bp[None], np.ones(1), np.zeros(1, dtype=bool))
        solve_lanes(*lane_workspace(K), K, steps, np.zeros(1, dtype=np.int64), out)
        return _status_name(out.status[0]), out.X[0], out.Y[0, :m].copy()
    x, y, s = np.empty(n), np.zeros(6), np.empty(n)
    st, _ = ipm_solve(Ap, m, bp, P, s_hat, y_hat, K, x, y, s, ipm_work(K), kernel == "cholesky", max_iter)
    return _status_name(st), x, y[:m].copy()


def _status_name(code: int) -> str:
    return "fallback" if code == FALLBACK else str(STATUS_NAMES[code])
