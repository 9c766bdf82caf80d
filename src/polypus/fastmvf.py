"""Fast batched solvers for the minimum-vacuum-force (MVF) cone program.

The program of :mod:`polypus.mvf` is, per time step, a tiny conic program in
standard form: ``1 + 3K`` unknowns, at most 6 equality rows, one
non-negative variable and ``K`` three-dimensional second-order cones. Only
the right-hand side (the required wrench) changes along a trajectory. This
module exploits that:

* the geometry is preprocessed once (NumPy): friction is folded into the
  columns so that every cup is a standard Lorentz cone, redundant equality
  rows (collinear cups) are projected out with an SVD, and the
  initial points of the interior-point method are precomputed;
* every step is solved by a primal-dual interior-point method on the
  homogeneous self-dual embedding (Mehrotra predictor-corrector, Nesterov-
  Todd scaling), compiled with numba. Its normal equations are only
  ``rank(A) x rank(A)`` (at most 6 x 6) and are refined once;
* along a trajectory, each step is first tried with a warm-started Newton
  method on the optimality conditions of the previous step's active set
  (which cups are at the friction limit, inside it, or detached). The
  result is accepted only if it passes a primal-dual optimality
  certificate (cone membership of ``x`` and ``s``, residuals, duality gap);
  otherwise the interior-point method solves the step from scratch;
* infeasibility is detected by the embedding (a Farkas certificate
  ``b^T y > 0``, ``-A^T y`` in the cone) or, for rank-deficient ``A``, by a
  wrench that is not in the range of ``A``.

:func:`solve_mvf_clarabel` calls Clarabel directly (matrices built once, only
``b`` updated per step): the second reference and a benchmark baseline.

Standard form used internally (unknowns ``z = [Fv, mu Fn_1, tu_1, tv_1, ...]``)::

    minimise z_0  s.t.  A_r z = b_r,  z_0 >= 0,  (z_{3k+1}, z_{3k+2}, z_{3k+3}) in L3.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numba as nb
import numpy as np

from polypus.mvf import MVFSolution, classify_contacts, equilibrium_matrix

# Only floating-point contraction (FMA) is allowed: reassociation broke the
# convergence of a prototype on ~2 % of steps. error_model='numpy' turns a
# division by zero into inf/nan instead of an exception.
_JIT = dict(cache=True, error_model="numpy", nogil=True, fastmath={"contract"})

#: Status codes returned by the kernels, and their names in ``MVFSolution.status``.
OPTIMAL, INFEASIBLE, MAX_ITER, NUMERICAL, OPTIMAL_INACC, INFEAS_INACC, INCONSISTENT, ZERO = range(8)
STATUS_NAMES = np.array(
    [
        "optimal",
        "infeasible",
        "max_iterations",
        "numerical_error",
        "optimal_inaccurate",
        "infeasible_inaccurate",
        "infeasible",  # wrench outside the range of a rank-deficient A
        "optimal",  # zero wrench: Fv = 0 trivially
    ]
)

#: Interior-point tolerances (on the problem scaled so that ||b|| = 1).
TOL_FEAS = 1e-10
TOL_GAP = 1e-10
TOL_INFEAS = 1e-9
TOL_REDUCED = 1e-6
MAX_ITER = 60
#: Relative singular-value threshold under which a row of A is redundant.
RANK_RTOL = 1e-10
#: Relative residual of the wrench outside range(A) that makes a step infeasible.
CONSISTENCY_RTOL = 1e-9
#: Tolerance of the optimality certificate that accepts a warm-started step.
CERT_TOL = 1e-10


# ----------------------------------------------------------------------------
# Geometry preprocessing (NumPy, once per grasp)
# ----------------------------------------------------------------------------


@dataclass(frozen=True)
class ReducedGeometry:
    """One grasp's MVF program in reduced standard form.

    Attributes
    ----------
    A : (6, n) array
        Reduced, friction-scaled equilibrium matrix; only the first ``m``
        rows are used (the rest are zero padding).
    m : int
        Rank of the equilibrium matrix (number of independent rows).
    U : (6, 6) array
        Orthonormal basis of the row space of the wrench: ``b = U[:, :m].T @ w``;
        the remaining columns span the wrenches the cups cannot produce.
    P_min : (n, 6) array
        ``A^T (A A^T)^{-1}`` (padded): minimum-norm primal start ``P_min @ b``.
    s_hat, y_hat : arrays
        Least-squares dual start (independent of ``b``).
    K : int
        Number of cups.
    mu : float
        Friction coefficient [-].
    p_G, n_G : (K, 3) arrays
        The original geometry (for the Clarabel fallback).
    """

    A: np.ndarray
    m: int
    U: np.ndarray
    P_min: np.ndarray
    s_hat: np.ndarray
    y_hat: np.ndarray
    K: int
    mu: float
    p_G: np.ndarray
    n_G: np.ndarray


def reduce_geometry(p_G: np.ndarray, n_G: np.ndarray, mu: float) -> ReducedGeometry:
    """Preprocess one grasp: fold friction into ``A`` and drop redundant rows.

    Parameters
    ----------
    p_G, n_G : (K, 3) arrays
        Contact points [m] and outward unit normals, object frame.
    mu : float
        Coulomb friction coefficient [-], > 0.

    Returns
    -------
    ReducedGeometry
    """
    p_G = np.atleast_2d(np.asarray(p_G, dtype=float))
    n_G = np.atleast_2d(np.asarray(n_G, dtype=float))
    A_full = equilibrium_matrix(p_G, n_G).copy()
    K = (A_full.shape[1] - 1) // 3
    # Substituting y_k = mu Fn_k turns every friction cone into the standard
    # Lorentz cone ||t_k|| <= y_k.
    A_full[:, 1::3] /= mu
    U, sig, Vt = np.linalg.svd(A_full, full_matrices=True)
    m = int(np.sum(sig > RANK_RTOL * sig[0])) if sig[0] > 0 else 0
    n = A_full.shape[1]
    A = np.zeros((6, n))
    # Rows U_r^T A = Sigma_r V_r^T: orthogonal rows, well conditioned.
    A[:m] = U[:, :m].T @ A_full
    P_min = np.zeros((n, 6))
    y_hat = np.zeros(6)
    if m:
        Ar = A[:m]
        G = Ar @ Ar.T
        P_min[:, :m] = np.linalg.solve(G, Ar).T
        c = np.zeros(n)
        c[0] = 1.0
        y_hat[:m] = np.linalg.solve(G, Ar @ c)
        s_hat = c - Ar.T @ y_hat[:m]
    else:
        s_hat = np.zeros(n)
        s_hat[0] = 1.0
    s_hat = _shift_into_cone(s_hat, K)
    return ReducedGeometry(A, m, U, P_min, s_hat, y_hat, K, float(mu), p_G, n_G)


def _shift_into_cone(v: np.ndarray, K: int) -> np.ndarray:
    """ECOS-style start: add ``(1 + alpha) e`` so that ``v`` is strictly interior."""
    alpha = -v[0]
    blocks = v[1:].reshape(K, 3)
    if K:
        alpha = max(alpha, float(np.max(np.linalg.norm(blocks[:, 1:], axis=1) - blocks[:, 0])))
    if alpha < 0:
        return v.copy()
    out = v.copy()
    out[0] += 1.0 + alpha
    out[1::3] += 1.0 + alpha
    return out


# ----------------------------------------------------------------------------
# Cone algebra (numba): R+ block at index 0, Lorentz blocks at 1 + 3k
# ----------------------------------------------------------------------------


@nb.njit(**_JIT)
def _soc_margin(a0, a1, a2):
    """``a0 - ||(a1, a2)||``: >= 0 inside the Lorentz cone."""
    return a0 - math.sqrt(a1 * a1 + a2 * a2)


@nb.njit(**_JIT)
def _max_step(x, dx, K):
    """Largest ``alpha`` with ``x + alpha dx`` in the cone (``x`` interior)."""
    amax = np.inf
    if dx[0] < 0.0:
        amax = -x[0] / dx[0]
    for k in range(K):
        i = 1 + 3 * k
        x0, x1, x2 = x[i], x[i + 1], x[i + 2]
        d0, d1, d2 = dx[i], dx[i + 1], dx[i + 2]
        # det(x + a dx) = qa a^2 + qb a + qc, first positive root is the exit.
        nx = math.sqrt(x1 * x1 + x2 * x2)
        qc = (x0 - nx) * (x0 + nx)
        qa = d0 * d0 - d1 * d1 - d2 * d2
        qb = 2.0 * (x0 * d0 - x1 * d1 - x2 * d2)
        a = np.inf
        if qa == 0.0:
            if qb < 0.0:
                a = -qc / qb
        else:
            disc = qb * qb - 4.0 * qa * qc
            if disc >= 0.0:
                sq = math.sqrt(disc)
                qq = -0.5 * (qb + sq) if qb >= 0.0 else -0.5 * (qb - sq)
                r1 = qq / qa
                r2 = qc / qq if qq != 0.0 else np.inf
                if r1 > 0.0:
                    a = r1
                if r2 > 0.0 and r2 < a:
                    a = r2
        # The x0 component must stay positive too (guards the -L branch).
        if d0 < 0.0:
            a0 = -x0 / d0
            if a0 < a:
                a = a0
        if a < amax:
            amax = a
    return amax


@nb.njit(**_JIT)
def _nt_scaling(x, s, K, wv, vv, et, lam):
    """Nesterov-Todd scaling ``W`` (``W^2 x = s``) and ``lam = W x``.

    For a Lorentz block ``W = et (2 v v^T - J)`` with ``v = w^{1/2}``, ``w`` the
    normalised scaling point (``det w = 1``), ``W^2 = et^2 (2 w w^T - J)``.
    Returns False if an iterate left the cone interior.
    """
    if not (x[0] > 0.0 and s[0] > 0.0):
        return False
    et[0] = math.sqrt(s[0] / x[0])
    lam[0] = math.sqrt(x[0] * s[0])
    for k in range(K):
        i = 1 + 3 * k
        a0, a1, a2 = x[i], x[i + 1], x[i + 2]
        b0, b1, b2 = s[i], s[i + 1], s[i + 2]
        na = math.sqrt(a1 * a1 + a2 * a2)
        nb_ = math.sqrt(b1 * b1 + b2 * b2)
        detx = (a0 - na) * (a0 + na)
        dets = (b0 - nb_) * (b0 + nb_)
        if not (detx > 0.0 and dets > 0.0 and a0 > 0.0 and b0 > 0.0):
            return False
        sx = math.sqrt(detx)
        ss = math.sqrt(dets)
        xb0, xb1, xb2 = a0 / sx, a1 / sx, a2 / sx
        sb0, sb1, sb2 = b0 / ss, b1 / ss, b2 / ss
        gam = math.sqrt(0.5 * (1.0 + xb0 * sb0 + xb1 * sb1 + xb2 * sb2))
        w0 = (sb0 + xb0) / (2.0 * gam)
        w1 = (sb1 - xb1) / (2.0 * gam)
        w2 = (sb2 - xb2) / (2.0 * gam)
        wv[k, 0], wv[k, 1], wv[k, 2] = w0, w1, w2
        cv = 1.0 / math.sqrt(2.0 * (w0 + 1.0))
        v0, v1, v2 = (w0 + 1.0) * cv, w1 * cv, w2 * cv
        vv[k, 0], vv[k, 1], vv[k, 2] = v0, v1, v2
        e = math.sqrt(ss / sx)
        et[k + 1] = e
        vx = v0 * a0 + v1 * a1 + v2 * a2
        lam[i] = e * (2.0 * v0 * vx - a0)
        lam[i + 1] = e * (2.0 * v1 * vx + a1)
        lam[i + 2] = e * (2.0 * v2 * vx + a2)
    return True


@nb.njit(**_JIT)
def _apply_W(u, out, K, vv, et):
    """``out = W u``."""
    out[0] = et[0] * u[0]
    for k in range(K):
        i = 1 + 3 * k
        e = et[k + 1]
        v0, v1, v2 = vv[k, 0], vv[k, 1], vv[k, 2]
        vu = v0 * u[i] + v1 * u[i + 1] + v2 * u[i + 2]
        out[i] = e * (2.0 * v0 * vu - u[i])
        out[i + 1] = e * (2.0 * v1 * vu + u[i + 1])
        out[i + 2] = e * (2.0 * v2 * vu + u[i + 2])


@nb.njit(**_JIT)
def _apply_W2inv(u, out, K, wv, et):
    """``out = W^{-2} u`` with ``W^{-2} = (2 Jw (Jw)^T - J) / et^2``."""
    out[0] = u[0] / (et[0] * et[0])
    for k in range(K):
        i = 1 + 3 * k
        f = 1.0 / (et[k + 1] * et[k + 1])
        j0, j1, j2 = wv[k, 0], -wv[k, 1], -wv[k, 2]
        ju = j0 * u[i] + j1 * u[i + 1] + j2 * u[i + 2]
        out[i] = f * (2.0 * j0 * ju - u[i])
        out[i + 1] = f * (2.0 * j1 * ju + u[i + 1])
        out[i + 2] = f * (2.0 * j2 * ju + u[i + 2])


@nb.njit(**_JIT)
def _lam_div(lam, r, out, K):
    """``out = lam \\ r``: the ``q`` with ``lam o q = r`` (Jordan product)."""
    out[0] = r[0] / lam[0]
    for k in range(K):
        i = 1 + 3 * k
        l0, l1, l2 = lam[i], lam[i + 1], lam[i + 2]
        nl = math.sqrt(l1 * l1 + l2 * l2)
        det = (l0 - nl) * (l0 + nl)
        q0 = (l0 * r[i] - l1 * r[i + 1] - l2 * r[i + 2]) / det
        out[i] = q0
        out[i + 1] = (r[i + 1] - q0 * l1) / l0
        out[i + 2] = (r[i + 2] - q0 * l2) / l0


# ----------------------------------------------------------------------------
# Small dense linear algebra (m <= 6)
# ----------------------------------------------------------------------------


@nb.njit(**_JIT)
def _cholesky(M, L, m):
    """Cholesky ``M = L L^T`` with a tiny diagonal shift; False if not PD."""
    tr = 0.0
    for i in range(m):
        tr = max(tr, M[i, i])
    shift = 1e-14 * tr
    for j in range(m):
        d = M[j, j] + shift
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not (d > 0.0):
            return False
        d = math.sqrt(d)
        L[j, j] = d
        for i in range(j + 1, m):
            t = M[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / d
    return True


@nb.njit(**_JIT)
def _chol_solve(L, rhs, out, m):
    for i in range(m):
        t = rhs[i]
        for k in range(i):
            t -= L[i, k] * out[k]
        out[i] = t / L[i, i]
    for i in range(m - 1, -1, -1):
        t = out[i]
        for k in range(i + 1, m):
            t -= L[k, i] * out[k]
        out[i] = t / L[i, i]


@nb.njit(**_JIT)
def _solve_refined(M, L, rhs, out, res, corr, m):
    """Solve ``M out = rhs`` with one step of iterative refinement."""
    _chol_solve(L, rhs, out, m)
    for i in range(m):
        t = rhs[i]
        for j in range(m):
            t -= M[i, j] * out[j]
        res[i] = t
    _chol_solve(L, res, corr, m)
    for i in range(m):
        out[i] += corr[i]


@nb.njit(**_JIT)
def _matvec(A, u, out, m, n):
    for i in range(m):
        t = 0.0
        for j in range(n):
            t += A[i, j] * u[j]
        out[i] = t


@nb.njit(**_JIT)
def _rmatvec(A, u, out, m, n):
    for j in range(n):
        out[j] = 0.0
    for i in range(m):
        ui = u[i]
        for j in range(n):
            out[j] += A[i, j] * ui


# ----------------------------------------------------------------------------
# Homogeneous self-dual interior-point method (one problem)
# ----------------------------------------------------------------------------


@nb.njit(**_JIT)
def _form_normal(A, m, n, K, wv, et, AD, M):
    """``AD = A W^{-2}`` and ``M = A W^{-2} A^T`` (block-diagonal ``W^{-2}``)."""
    d0 = 1.0 / (et[0] * et[0])
    for r in range(m):
        AD[r, 0] = A[r, 0] * d0
    for k in range(K):
        i = 1 + 3 * k
        f = 1.0 / (et[k + 1] * et[k + 1])
        j0, j1, j2 = wv[k, 0], -wv[k, 1], -wv[k, 2]
        for r in range(m):
            a0, a1, a2 = A[r, i], A[r, i + 1], A[r, i + 2]
            ja = j0 * a0 + j1 * a1 + j2 * a2
            AD[r, i] = f * (2.0 * j0 * ja - a0)
            AD[r, i + 1] = f * (2.0 * j1 * ja + a1)
            AD[r, i + 2] = f * (2.0 * j2 * ja + a2)
    for r in range(m):
        for c in range(r + 1):
            t = 0.0
            for j in range(n):
                t += AD[r, j] * A[c, j]
            M[r, c] = t
            M[c, r] = t


@nb.njit(**_JIT)
def _ipm_one(A, m, b, P_min, s_hat, y_hat, K, x, y, s, wk, wm, wv, vv, et, AD, M, L, max_iter):
    """Solve one standard-form problem from the precomputed cold start.

    On return ``x, y, s`` hold the solution divided by ``tau`` (or, for an
    infeasible problem, the Farkas certificate normalised by ``b^T y``).

    Returns
    -------
    (status, iterations)
    """
    n = 1 + 3 * K
    # Workspace views (no allocation in the loop).
    dx, ds, dx1, lam, q, Wq, tn, rd, Wdxa, rc = (
        wk[0], wk[1], wk[2], wk[3], wk[4], wk[5], wk[6], wk[7], wk[8], wk[9]
    )
    dy, dy1, rp, h, tm, rm, cm = wm[0], wm[1], wm[2], wm[3], wm[4], wm[5], wm[6]
    nu = K + 1.0  # barrier degree

    # Cold start: minimum-norm primal, least-squares dual, shifted into the cone.
    for j in range(n):
        t = 0.0
        for r in range(m):
            t += P_min[j, r] * b[r]
        x[j] = t
    alpha = -x[0]
    for k in range(K):
        i = 1 + 3 * k
        alpha = max(alpha, -_soc_margin(x[i], x[i + 1], x[i + 2]))
    if alpha >= 0.0:
        x[0] += 1.0 + alpha
        for k in range(K):
            x[1 + 3 * k] += 1.0 + alpha
    for j in range(n):
        s[j] = s_hat[j]
    for r in range(m):
        y[r] = y_hat[r]
    tau = 1.0
    kap = 1.0

    status = MAX_ITER
    it = 0
    step = 0.0
    while it <= max_iter:
        # Residuals of the embedding.
        _matvec(A, x, rp, m, n)
        pres = 0.0
        for r in range(m):
            rp[r] -= b[r] * tau
            pres = max(pres, abs(rp[r]))
        _rmatvec(A, y, rd, m, n)
        dres = 0.0
        by = 0.0
        for r in range(m):
            by += b[r] * y[r]
        for j in range(n):
            rd[j] += s[j]
        rd[0] -= tau
        for j in range(n):
            dres = max(dres, abs(rd[j]))
        rg = x[0] - by + kap
        xs = 0.0
        for j in range(n):
            xs += x[j] * s[j]
        mu = (xs + tau * kap) / (nu + 1.0)

        # Termination, on the de-homogenised iterate.
        pcost = x[0] / tau
        dcost = by / tau
        gap = abs(pcost - dcost)
        xnorm = 0.0
        for j in range(n):
            xnorm = max(xnorm, abs(x[j]))
        scale = max(1.0, abs(pcost))
        if pres / tau <= TOL_FEAS * (1.0 + xnorm / tau) and dres / tau <= TOL_FEAS and gap <= TOL_GAP * scale:
            status = OPTIMAL
            break
        # Farkas: -A^T y = s - (rd + c tau) in the cone, b^T y > 0.
        if by > 0.0:
            cert = 0.0
            for j in range(n):
                cert = max(cert, abs(rd[j] + (tau if j == 0 else 0.0)))
            if cert <= TOL_INFEAS * by:
                status = INFEASIBLE
                break
        if it == max_iter:
            break
        it += 1

        if not _nt_scaling(x, s, K, wv, vv, et, lam):
            status = NUMERICAL
            break
        _form_normal(A, m, n, K, wv, et, AD, M)
        if not _cholesky(M, L, m):
            status = NUMERICAL
            break
        # Direction for the tau column: M dy1 = b + A W^{-2} c.
        for r in range(m):
            tm[r] = b[r] + AD[r, 0]
        _solve_refined(M, L, tm, dy1, rm, cm, m)
        _rmatvec(A, dy1, tn, m, n)
        tn[0] -= 1.0
        _apply_W2inv(tn, dx1, K, wv, et)
        den = dx1[0]
        for r in range(m):
            den -= b[r] * dy1[r]
        den -= kap / tau

        # Predictor (affine) then Mehrotra corrector.
        sigma = 0.0
        dtau = 0.0
        dkap = 0.0
        for phase in range(2):
            if phase == 0:
                eta = 1.0
                for j in range(n):
                    q[j] = -lam[j]  # lam \ (-lam o lam)
                rk = -tau * kap
            else:
                eta = 1.0 - sigma
                # rc = -lam o lam + sigma mu e - (W dx_a) o (W^-1 ds_a), W^-1 ds_a = -lam - W dx_a
                rc[0] = -lam[0] * lam[0] + sigma * mu - Wdxa[0] * (-lam[0] - Wdxa[0])
                for k in range(K):
                    i = 1 + 3 * k
                    l0, l1, l2 = lam[i], lam[i + 1], lam[i + 2]
                    u0, u1, u2 = Wdxa[i], Wdxa[i + 1], Wdxa[i + 2]
                    g0, g1, g2 = -l0 - u0, -l1 - u1, -l2 - u2
                    rc[i] = -(l0 * l0 + l1 * l1 + l2 * l2) + sigma * mu - (u0 * g0 + u1 * g1 + u2 * g2)
                    rc[i + 1] = -2.0 * l0 * l1 - (u0 * g1 + g0 * u1)
                    rc[i + 2] = -2.0 * l0 * l2 - (u0 * g2 + g0 * u2)
                _lam_div(lam, rc, q, K)
                rk = -tau * kap + sigma * mu - dtau * dkap
            _apply_W(q, Wq, K, vv, et)
            for j in range(n):
                tn[j] = eta * rd[j] + Wq[j]
            # h = -eta rp - A W^{-2} (eta rd + W q)
            for r in range(m):
                t = -eta * rp[r]
                for j in range(n):
                    t -= AD[r, j] * tn[j]
                h[r] = t
            _solve_refined(M, L, h, dy, rm, cm, m)
            _rmatvec(A, dy, ds, m, n)  # ds used as scratch: A^T dy2
            for j in range(n):
                ds[j] += tn[j]
            _apply_W2inv(ds, dx, K, wv, et)  # dx2
            num = -eta * rg - dx[0] - rk / tau
            for r in range(m):
                num += b[r] * dy[r]
            dtau = num / den
            for r in range(m):
                dy[r] += dy1[r] * dtau
            for j in range(n):
                dx[j] += dx1[j] * dtau
            _rmatvec(A, dy, ds, m, n)
            for j in range(n):
                ds[j] = -eta * rd[j] - ds[j]
            ds[0] += dtau
            dkap = (rk - kap * dtau) / tau
            # Step length.
            amax = min(_max_step(x, dx, K), _max_step(s, ds, K))
            if dtau < 0.0:
                amax = min(amax, -tau / dtau)
            if dkap < 0.0:
                amax = min(amax, -kap / dkap)
            if phase == 0:
                a_aff = min(1.0, amax)
                sigma = (1.0 - a_aff) ** 3
                _apply_W(dx, Wdxa, K, vv, et)
            else:
                step = min(1.0, 0.99 * amax)
        if not (step > 1e-12):
            status = NUMERICAL
            break
        for j in range(n):
            x[j] += step * dx[j]
            s[j] += step * ds[j]
        for r in range(m):
            y[r] += step * dy[r]
        tau += step * dtau
        kap += step * dkap

    if status == INFEASIBLE:
        by = 0.0
        for r in range(m):
            by += b[r] * y[r]
        for r in range(m):
            y[r] /= by
        return status, it
    if status != OPTIMAL:
        # Accept a reduced accuracy, as Clarabel's "almost" statuses do.
        status = _reduced_status(A, m, b, x, y, s, tau, kap, n, rp, rd)
    for j in range(n):
        x[j] /= tau
        s[j] /= tau
    for r in range(m):
        y[r] /= tau
    return status, it


@nb.njit(**_JIT)
def _reduced_status(A, m, b, x, y, s, tau, kap, n, rp, rd):
    """Classify a stalled iterate with the reduced tolerance."""
    if not (tau > 0.0):
        return NUMERICAL
    _matvec(A, x, rp, m, n)
    pres = 0.0
    by = 0.0
    for r in range(m):
        pres = max(pres, abs(rp[r] - b[r] * tau))
        by += b[r] * y[r]
    _rmatvec(A, y, rd, m, n)
    dres = 0.0
    for j in range(n):
        dres = max(dres, abs(rd[j] + s[j] - (tau if j == 0 else 0.0)))
    pcost = x[0] / tau
    gap = abs(pcost - by / tau)
    if pres <= TOL_REDUCED * tau and dres <= TOL_REDUCED * tau and gap <= TOL_REDUCED * max(1.0, abs(pcost)):
        return OPTIMAL_INACC
    if by > 0.0:
        cert = 0.0
        for j in range(n):
            cert = max(cert, abs(rd[j] + s[j]))
        if cert <= TOL_REDUCED * by:
            return INFEAS_INACC
    return NUMERICAL


# ----------------------------------------------------------------------------
# Batched drivers
# ----------------------------------------------------------------------------


@nb.njit(**_JIT)
def _solve_chunk(A_all, m_all, P_all, shat_all, yhat_all, K, geo, b, skip, start, stop, X, Y, status, iters, warm):
    """Solve steps ``start:stop`` (same grasp when ``warm``) in sequence."""
    n = 1 + 3 * K
    wk = np.empty((10, n))
    wm = np.empty((7, 6))
    wv = np.empty((max(K, 1), 3))
    vv = np.empty((max(K, 1), 3))
    et = np.empty(K + 1)
    AD = np.empty((6, n))
    M = np.empty((6, 6))
    L = np.zeros((6, 6))
    x = np.empty(n)
    s = np.empty(n)
    y = np.zeros(6)
    for t in range(start, stop):
        if skip[t]:
            continue
        g = geo[t]
        st, it = _ipm_one(
            A_all[g], m_all[g], b[t], P_all[g], shat_all[g], yhat_all[g], K,
            x, y, s, wk, wm, wv, vv, et, AD, M, L, MAX_ITER,
        )
        status[t] = st
        iters[t] = it
        for j in range(n):
            X[t, j] = x[j]
        for r in range(6):
            Y[t, r] = y[r]


@nb.njit(parallel=True, **_JIT)
def _solve_chunks(A_all, m_all, P_all, shat_all, yhat_all, K, geo, b, skip, bounds, X, Y, status, iters, warm):
    """All chunks ``bounds[c]:bounds[c+1]`` in parallel (one thread each)."""
    for c in nb.prange(len(bounds) - 1):
        _solve_chunk(
            A_all, m_all, P_all, shat_all, yhat_all, K, geo, b, skip,
            bounds[c], bounds[c + 1], X, Y, status, iters, warm,
        )


# ----------------------------------------------------------------------------
# Python API
# ----------------------------------------------------------------------------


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


def _prepare(geoms: list[ReducedGeometry], wrenches: list[np.ndarray]) -> _Batch:
    """Project every wrench on its grasp's row space and normalise it."""
    K = geoms[0].K
    geo, b_all, bn_all, pre_all = [], [], [], []
    for g, (rg, w) in enumerate(zip(geoms, wrenches)):
        coords = w @ rg.U  # coordinates in the orthonormal basis U
        b = np.zeros_like(coords)
        b[:, : rg.m] = coords[:, : rg.m]
        bnorm = np.linalg.norm(b, axis=1)
        outside = np.linalg.norm(coords[:, rg.m :], axis=1)
        wnorm = np.linalg.norm(w, axis=1)
        pre = np.full(len(w), -1, dtype=np.int64)
        pre[wnorm == 0.0] = ZERO
        # Rows dropped from a rank-deficient A must be matched by the wrench.
        pre[outside > CONSISTENCY_RTOL * np.maximum(wnorm, 1e-300)] = INCONSISTENT
        safe = np.where(bnorm > 0, bnorm, 1.0)
        b_all.append(b / safe[:, None])
        bn_all.append(bnorm)
        pre_all.append(pre)
        geo.append(np.full(len(w), g, dtype=np.int64))
    return _Batch(
        geoms,
        np.stack([g.A for g in geoms]),
        np.array([g.m for g in geoms], dtype=np.int64),
        np.stack([g.P_min for g in geoms]),
        np.stack([g.s_hat for g in geoms]),
        np.stack([g.y_hat for g in geoms]),
        np.concatenate(geo),
        np.ascontiguousarray(np.concatenate(b_all)),
        np.concatenate(bn_all),
        np.concatenate(pre_all),
        K,
    )


def _chunk_bounds(geo: np.ndarray, threads: int, min_chunk: int = 256) -> np.ndarray:
    """Split the steps into contiguous chunks, never across two grasps."""
    N = len(geo)
    length = max(min_chunk, -(-N // max(threads, 1)))
    cuts = set(range(0, N, length))
    cuts.update(np.flatnonzero(np.diff(geo)) + 1)
    cuts.add(N)
    return np.array(sorted(cuts), dtype=np.int64)


def _run_kernels(batch: _Batch, threads: int, warm_start: bool):
    N, n = len(batch.geo), 1 + 3 * batch.K
    X = np.full((N, n), np.nan)
    Y = np.full((N, 6), np.nan)
    status = batch.pre_status.copy()
    iters = np.zeros(N, dtype=np.int64)
    skip = batch.pre_status >= 0
    bounds = _chunk_bounds(batch.geo, threads)
    args = (batch.A, batch.m, batch.P, batch.shat, batch.yhat, batch.K, batch.geo, batch.b, skip)
    if threads == 1:
        for c in range(len(bounds) - 1):
            _solve_chunk(*args, bounds[c], bounds[c + 1], X, Y, status, iters, warm_start)
    else:
        previous = nb.get_num_threads()
        nb.set_num_threads(threads)
        try:
            _solve_chunks(*args, bounds, X, Y, status, iters, warm_start)
        finally:
            nb.set_num_threads(previous)
    return X, Y, status, iters


def _to_solution(rg: ReducedGeometry, X, bnorm, status, wrench) -> MVFSolution:
    """Undo the scalings; re-solve the rare failed steps with Clarabel."""
    K, mu = rg.K, rg.mu
    names = STATUS_NAMES[np.clip(status, 0, len(STATUS_NAMES) - 1)].astype(object)
    feasible = np.isin(status, (OPTIMAL, OPTIMAL_INACC, ZERO))
    X = np.where(feasible[:, None], X * bnorm[:, None], np.nan)
    X[status == ZERO] = 0.0
    mvf = np.where(feasible, np.maximum(X[:, 0], 0.0), np.inf)
    normal = X[:, 1::3] / mu
    tangential = np.stack([X[:, 2::3], X[:, 3::3]], axis=-1)
    failed = np.flatnonzero(np.isin(status, (MAX_ITER, NUMERICAL)))
    if failed.size:
        # Always check every step: a failure is solved again, never guessed.
        ref = _clarabel_solve_arrays(rg, wrench[failed])
        mvf[failed], feasible[failed] = ref.mvf_N, ref.feasible
        normal[failed], tangential[failed] = ref.normal_N, ref.tangential_N
        names[failed] = [f"{s} (clarabel fallback)" for s in ref.status]
    mvf = np.where(feasible, mvf, np.inf)
    at_limit, at_zero = classify_contacts(mvf, normal, tangential, mu)
    return MVFSolution(mvf, feasible, normal, tangential, at_limit, at_zero, names.astype(str))


def default_threads() -> int:
    """Number of threads the all-cores variant uses (numba's configured count)."""
    return int(nb.config.NUMBA_NUM_THREADS)


def solve_mvf_fast_many(
    p_G: np.ndarray,
    n_G: np.ndarray,
    mu: np.ndarray | float,
    wrench: np.ndarray,
    *,
    threads: int | None = None,
    warm_start: bool = True,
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
    warm_start : bool
        Try a certified Newton step from the previous step's solution first.

    Returns
    -------
    list of MVFSolution
        One per grasp, with the semantics of
        :func:`polypus.mvf.solve_mvf_reference`.
    """
    p_G = np.asarray(p_G, dtype=float)
    n_G = np.asarray(n_G, dtype=float)
    B = len(p_G)
    mus = np.broadcast_to(np.asarray(mu, dtype=float), (B,))
    wrenches = [np.atleast_2d(np.asarray(w, dtype=float)) for w in wrench]
    geoms = [reduce_geometry(p_G[i], n_G[i], mus[i]) for i in range(B)]
    batch = _prepare(geoms, wrenches)
    X, _, status, _ = _run_kernels(batch, threads or default_threads(), warm_start)
    out, start = [], 0
    for rg, w in zip(geoms, wrenches):
        sl = slice(start, start + len(w))
        out.append(_to_solution(rg, X[sl], batch.bnorm[sl], status[sl], w))
        start += len(w)
    return out


def solve_mvf_fast(
    p_G: np.ndarray,
    n_G: np.ndarray,
    mu: float,
    wrench: np.ndarray,
    *,
    threads: int | None = None,
    warm_start: bool = True,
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
    warm_start : bool
        Try a certified Newton step from the previous step's solution first.

    Returns
    -------
    MVFSolution
    """
    p_G = np.atleast_2d(np.asarray(p_G, dtype=float))
    n_G = np.atleast_2d(np.asarray(n_G, dtype=float))
    wrench = np.atleast_2d(np.asarray(wrench, dtype=float))
    return solve_mvf_fast_many(
        p_G[None], n_G[None], mu, wrench[None], threads=threads, warm_start=warm_start
    )[0]


# ----------------------------------------------------------------------------
# Clarabel called directly
# ----------------------------------------------------------------------------


def _clarabel_solver(A_full: np.ndarray, K: int, mu: float):
    """Build Clarabel's data once: ``A_eq x = w`` (zero cone), ``Fv >= 0``, K SOCs."""
    import clarabel
    import scipy.sparse as sp

    n = A_full.shape[1]
    G = np.zeros((1 + 3 * K, n))
    G[0, 0] = -1.0
    for k in range(K):
        G[1 + 3 * k, 1 + 3 * k] = -mu
        G[2 + 3 * k, 2 + 3 * k] = -1.0
        G[3 + 3 * k, 3 + 3 * k] = -1.0
    Acl = sp.csc_matrix(np.vstack([A_full, G]))
    q = np.zeros(n)
    q[0] = 1.0
    cones = [clarabel.ZeroConeT(6), clarabel.NonnegativeConeT(1)]
    cones += [clarabel.SecondOrderConeT(3) for _ in range(K)]
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    b0 = np.zeros(6 + 1 + 3 * K)
    solver = clarabel.DefaultSolver(sp.csc_matrix((n, n)), q, Acl, b0, cones, settings)
    return solver, b0


def _clarabel_solve_arrays(rg: ReducedGeometry, wrench: np.ndarray) -> MVFSolution:
    """Clarabel on some steps of an already reduced grasp (the fallback)."""
    return solve_mvf_clarabel(rg.p_G, rg.n_G, rg.mu, wrench)


def solve_mvf_clarabel(
    p_G: np.ndarray,
    n_G: np.ndarray,
    mu: float,
    wrench: np.ndarray,
) -> MVFSolution:
    """Solve the MVF program at every step with Clarabel called directly.

    The conic data are built once; only ``b`` (the wrench) is updated per
    step, so this measures Clarabel itself without the CVXPY layer.
    Same signature and semantics as :func:`polypus.mvf.solve_mvf_reference`.

    Parameters
    ----------
    p_G, n_G : (K, 3) arrays
        Contact points [m] and outward unit normals, object frame.
    mu : float
        Coulomb friction coefficient [-], > 0.
    wrench : (S, 6) array
        Required wrench per step [N, N m].

    Returns
    -------
    MVFSolution
    """
    import clarabel

    p_G = np.atleast_2d(np.asarray(p_G, dtype=float))
    wrench = np.atleast_2d(np.asarray(wrench, dtype=float))
    S, K = len(wrench), len(p_G)
    solver, b = _clarabel_solver(equilibrium_matrix(p_G, n_G), K, float(mu))
    mvf = np.full(S, np.inf)
    normal = np.full((S, K), np.nan)
    tangential = np.full((S, K, 2), np.nan)
    feasible = np.zeros(S, dtype=bool)
    status = np.empty(S, dtype=object)
    ok = (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved)
    for s in range(S):
        b[:6] = wrench[s]
        solver.update(b=b)
        sol = solver.solve()
        status[s] = str(sol.status)
        if sol.status in ok:
            xs = np.asarray(sol.x)
            feasible[s] = True
            mvf[s] = max(xs[0], 0.0)
            normal[s] = xs[1::3]
            tangential[s] = np.stack([xs[2::3], xs[3::3]], axis=-1)
    at_limit, at_zero = classify_contacts(mvf, normal, tangential, float(mu))
    return MVFSolution(mvf, feasible, normal, tangential, at_limit, at_zero, status.astype(str))
