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
  Todd scaling), compiled with numba. The Newton systems are solved through
  a Householder QR of ``W^{-1} A^T`` (n x rank(A), rank <= 6) rather than the
  normal equations, with iterative refinement on the full reduced KKT system;
* the steps are split into contiguous chunks solved in parallel (numba
  ``prange``), one workspace per chunk, no allocation per step;
* infeasibility is detected by a wrench outside the range of a
  rank-deficient ``A`` and, as a safety net, by the embedding (a Farkas
  certificate ``b^T y > 0``, ``-A^T y`` in the cone). For this program the
  first test is in fact exhaustive: a certificate needs a twist with zero
  velocity at every contact point, i.e. collinear cups (or one cup);
* along a trajectory, each step first tries a CERTIFIED warm start: an
  active-set Newton method in the dual (m <= 6 unknowns; the previous step's
  cup states -- detached, sticking, sliding -- fixed), with the forces as its
  multipliers, and, where the active rows alone do not pin the dual, Newton
  on the whole active-set KKT system. The candidate is accepted only if it
  passes the interior-point method's own optimality tests (primal residual,
  both points in the cones, duality gap); otherwise the step is solved by the
  interior-point method, which also re-seeds the active set. On the built-in
  trajectories 98-99.9 % of the steps take the warm path;
* every step's status is checked; the rare step that neither converges nor
  yields a certificate is re-solved with Clarabel (its status says so).

:func:`solve_mvf_clarabel` calls Clarabel directly (matrices built once, only
``b`` updated per step): the second reference and a benchmark baseline.

Standard form used internally (unknowns ``z = [Fv, mu Fn_1, tu_1, tv_1, ...]``)::

    minimise z_0  s.t.  A_r z = b_r,  z_0 >= 0,  (z_{3k+1}, z_{3k+2}, z_{3k+3}) in L3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from polypus.mvf import MVFSolution, classify_contacts, equilibrium_matrix, tangent_basis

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
#: Iterative refinement of each Newton direction: at most this many steps,
#: until the KKT residual is below this fraction of the right-hand side.
MAX_REFINE = 2
REFINE_RTOL = 1e-11
#: Relative singular-value threshold under which a row of A is redundant.
RANK_RTOL = 1e-10
#: Relative residual of the wrench outside range(A) that makes a step infeasible.
CONSISTENCY_RTOL = 1e-9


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


def _equilibrium_matrix(p_G: np.ndarray, n_G: np.ndarray) -> np.ndarray:
    """:func:`polypus.mvf.equilibrium_matrix`, vectorised over the cups (same values)."""
    K = len(p_G)
    uv = tangent_basis(n_G)
    directions = np.stack([-n_G, uv[:, 0], uv[:, 1]], axis=1)  # (K, 3, 3)
    A = np.zeros((6, 1 + 3 * K))
    A[:3, 0] = n_G.sum(axis=0)
    A[3:, 0] = np.cross(p_G, n_G).sum(axis=0)
    A[:3, 1:] = directions.reshape(3 * K, 3).T
    A[3:, 1:] = np.cross(p_G[:, None, :], directions).reshape(3 * K, 3).T
    return A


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
    A_full = _equilibrium_matrix(p_G, n_G)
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
def _apply_Winv(u, out, K, vv, et):
    """``out = W^{-1} u`` with ``W^{-1} = (2 Jv (Jv)^T - J) / et``."""
    out[0] = u[0] / et[0]
    for k in range(K):
        i = 1 + 3 * k
        f = 1.0 / et[k + 1]
        j0, j1, j2 = vv[k, 0], -vv[k, 1], -vv[k, 2]
        ju = j0 * u[i] + j1 * u[i + 1] + j2 * u[i + 2]
        out[i] = f * (2.0 * j0 * ju - u[i])
        out[i + 1] = f * (2.0 * j1 * ju + u[i + 1])
        out[i + 2] = f * (2.0 * j2 * ju + u[i + 2])


@nb.njit(**_JIT)
def _form_qr(A, m, n, K, vv, et, Bq, R, beta, tmp):
    """Householder QR of ``B = W^{-1} A^T`` (n x m), stored column-wise in ``Bq``.

    The normal matrix ``A W^{-2} A^T = B^T B`` is never formed: its condition
    number is the square of ``B``'s, and near the optimum ``W^{-2}`` spans
    many orders of magnitude. Returns False if ``B`` is numerically rank
    deficient.
    """
    for r in range(m):
        _apply_Winv(A[r], Bq[r], K, vv, et)
    for j in range(m):
        col = Bq[j]
        nrm = 0.0
        for i in range(j, n):
            nrm += col[i] * col[i]
        nrm = math.sqrt(nrm)
        if not (nrm > 0.0):
            return False
        alpha = -nrm if col[j] >= 0.0 else nrm
        col[j] -= alpha  # v = x - alpha e_j, stored in place
        vtv = 0.0
        for i in range(j, n):
            vtv += col[i] * col[i]
        beta[j] = 2.0 / vtv
        R[j, j] = alpha
        for k in range(j + 1, m):
            other = Bq[k]
            t = 0.0
            for i in range(j, n):
                t += col[i] * other[i]
            t *= beta[j]
            for i in range(j, n):
                other[i] -= t * col[i]
            R[j, k] = other[j]
    return True


@nb.njit(**_JIT)
def _apply_Q(Bq, beta, m, n, u, transpose):
    """``u <- Q^T u`` (``transpose``) or ``u <- Q u`` with the stored reflectors."""
    for jj in range(m):
        j = jj if transpose else m - 1 - jj
        col = Bq[j]
        t = 0.0
        for i in range(j, n):
            t += col[i] * u[i]
        t *= beta[j]
        for i in range(j, n):
            u[i] -= t * col[i]


@nb.njit(**_JIT)
def _qr_kkt(Bq, R, beta, m, n, K, vv, et, f, g2, dx, dy, g, u):
    """Solve ``-W^2 dx + A^T dy = f``, ``A dx = g2`` with the QR of ``W^{-1} A^T``.

    With ``u = W dx`` the system is ``u = B dy - W^{-1} f``, ``B^T u = g2``;
    then ``u = Q [R^{-T} g2; -(Q^T W^{-1} f)_{m:}]`` satisfies the primal rows
    by construction.
    """
    _apply_Winv(f, g, K, vv, et)
    _apply_Q(Bq, beta, m, n, g, True)
    # z = R^{-T} g2 (forward substitution), kept in u[:m]
    for i in range(m):
        t = g2[i]
        for k in range(i):
            t -= R[k, i] * u[k]
        u[i] = t / R[i, i]
    # dy = R^{-1} (z + (Q^T g)_{:m})
    for i in range(m - 1, -1, -1):
        t = u[i] + g[i]
        for k in range(i + 1, m):
            t -= R[i, k] * dy[k]
        dy[i] = t / R[i, i]
    for i in range(m, n):
        u[i] = -g[i]
    _apply_Q(Bq, beta, m, n, u, False)
    _apply_Winv(u, dx, K, vv, et)


@nb.njit(**_JIT)
def _kkt_solve(Bq, R, beta, m, n, K, vv, et, b, dx1, dy1, den, r1, r2, r3, dx, dy, g, u):
    """Solve the reduced KKT system of the embedding.

    ``-W^2 dx + A^T dy - c dtau = r1``, ``A dx - b dtau = r2``,
    ``c^T dx - b^T dy - (kappa/tau) dtau = r3``; ``dx1, dy1, den`` hold the
    precomputed ``dtau`` column. Returns ``dtau``.
    """
    _qr_kkt(Bq, R, beta, m, n, K, vv, et, r1, r2, dx, dy, g, u)
    num = r3 - dx[0]
    for r in range(m):
        num += b[r] * dy[r]
    dtau = num / den
    for r in range(m):
        dy[r] += dy1[r] * dtau
    for j in range(n):
        dx[j] += dx1[j] * dtau
    return dtau


@nb.njit(**_JIT)
def _kkt_refine(A, Bq, R, beta, m, n, K, vv, et, b, dx1, dy1, den, kt, r1, r2, r3, dx, dy, dtau,
                e1, e2, ex, ey, tn, g, u, thr, thr2):
    """One step of iterative refinement of ``(dx, dy, dtau)``.

    Adds the correction to ``dx, dy`` and returns ``(dtau correction, converged)``;
    ``converged`` (no correction made) when the residual is already ``<= thr``
    (``<= thr2`` for the primal rows, whose error adds to the primal residual).
    """
    _apply_W(dx, tn, K, vv, et)
    _apply_W(tn, e1, K, vv, et)  # W^2 dx
    _rmatvec(A, dy, tn, m, n)
    for j in range(n):
        e1[j] = r1[j] + e1[j] - tn[j]
    e1[0] += dtau
    _matvec(A, dx, e2, m, n)
    for r in range(m):
        e2[r] = r2[r] - e2[r] + b[r] * dtau
    e3 = r3 - dx[0] + kt * dtau
    for r in range(m):
        e3 += b[r] * dy[r]
    err = abs(e3)
    for j in range(n):
        err = max(err, abs(e1[j]))
    err2 = 0.0
    for r in range(m):
        err2 = max(err2, abs(e2[r]))
    if err <= thr and err2 <= thr2:
        return 0.0, True
    ct = _kkt_solve(Bq, R, beta, m, n, K, vv, et, b, dx1, dy1, den, e1, e2, e3, ex, ey, g, u)
    for j in range(n):
        dx[j] += ex[j]
    for r in range(m):
        dy[r] += ey[r]
    return ct, False


@nb.njit(**_JIT)
def _ipm_one(A, m, b, P_min, s_hat, y_hat, K, x, y, s, wk, wm, wv, vv, et, Bq, R, beta, max_iter):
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
    r2, e2, ey = wm[7], wm[8], wm[9]
    r1, e1, ex = wk[10], wk[11], wk[12]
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
        if not _form_qr(A, m, n, K, vv, et, Bq, R, beta, tn):
            status = NUMERICAL
            break
        # The dtau column: -W^2 dx1 + A^T dy1 = c, A dx1 = b.
        for j in range(n):
            r1[j] = 0.0
        r1[0] = 1.0
        _qr_kkt(Bq, R, beta, m, n, K, vv, et, r1, b, dx1, dy1, tn, Wq)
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
                r1[j] = -eta * rd[j] - Wq[j]
            for r in range(m):
                r2[r] = -eta * rp[r]
            r3 = -eta * rg - rk / tau
            dtau = _kkt_solve(Bq, R, beta, m, n, K, vv, et, b, dx1, dy1, den, r1, r2, r3, dx, dy, ds, rc)
            # Iterative refinement on the whole reduced KKT system, not only on
            # the normal equations: near the optimum W^{-2} spans many orders of
            # magnitude and one refinement of M alone left 1e-6 primal residuals.
            rmax = abs(r3)
            for j in range(n):
                rmax = max(rmax, abs(r1[j]))
            for r in range(m):
                rmax = max(rmax, abs(r2[r]))
            for _ in range(MAX_REFINE):
                ct, done = _kkt_refine(A, Bq, R, beta, m, n, K, vv, et, b, dx1, dy1, den, kap / tau,
                                       r1, r2, r3, dx, dy, dtau, e1, e2, ex, ey, tn, ds, rc,
                                       REFINE_RTOL * rmax, min(REFINE_RTOL * rmax, 1e-2 * TOL_FEAS * tau))
                dtau += ct
                if done:
                    break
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
# Certified warm start along a trajectory (active-set Newton in the dual)
# ----------------------------------------------------------------------------
#
# With the active set of the previous step fixed -- the vacuum constraint
# ``s_0 = 0`` when active, and per cup: detached (``x_k = 0``), sticking
# (``s_k = 0``, three linear rows ``A_k^T y = 0``) or sliding (``x_k`` and
# ``s_k`` on the cone boundary, one row ``(A_k^T y)_0 + ||(A_k^T y)_{1:}|| = 0``)
# -- the dual optimum ``y`` solves a small smooth system, solved by Gauss-
# Newton with the m x m matrix ``M M^T`` (``M``: the rows' gradients). The
# primal forces are its Lagrange multipliers, ``M lam = b``, taken nearest to
# the previous step's (non-unique forces stay continuous). The candidate is
# then CERTIFIED -- primal residual, both points in the cones, duality gap,
# with the interior-point method's own tolerances -- and only then accepted;
# otherwise the step is solved by the interior-point method.

#: Cup states of the active set.
DETACHED, STICKING, SLIDING = 0, 1, 2
#: Relative size under which a force (or a dual slack) counts as zero.
CLASSIFY_RTOL = 1e-6
#: Second try of a failed warm start: nearly idle cups (weakly active) counted as detached.
CLASSIFY_RTOL_LOOSE = 1e-4
#: Gauss-Newton iterations of the warm path, and its dual residual target.
WARM_MAX_NEWTON = 5
WARM_RES_TOL = 1e-13
#: Relative pivot under which the semidefinite Cholesky drops a direction.
WARM_PIVOT_RTOL = 1e-13


@nb.njit(**_JIT)
def _classify(A, m, K, x, y, cls, xrtol):
    """Active set of a solution ``(x, y)``: cup states in ``cls``; returns whether ``s_0 = 0``.

    A cup is detached when its force is below ``xrtol`` times the largest.
    """
    n = 1 + 3 * K
    xmax = abs(x[0])
    for k in range(K):
        i = 1 + 3 * k
        xmax = max(xmax, math.sqrt(x[i] * x[i] + x[i + 1] * x[i + 1] + x[i + 2] * x[i + 2]))
    s0 = 1.0
    for r in range(m):
        s0 -= A[r, 0] * y[r]
    smax = max(1.0, abs(s0))
    for k in range(K):
        i = 1 + 3 * k
        u0 = 0.0
        u1 = 0.0
        u2 = 0.0
        for r in range(m):
            yr = y[r]
            u0 += A[r, i] * yr
            u1 += A[r, i + 1] * yr
            u2 += A[r, i + 2] * yr
        xn = math.sqrt(x[i] * x[i] + x[i + 1] * x[i + 1] + x[i + 2] * x[i + 2])
        sn = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
        if xn <= xrtol * xmax:
            cls[k] = DETACHED
        elif sn <= CLASSIFY_RTOL * smax:
            cls[k] = STICKING
        else:
            cls[k] = SLIDING
    return s0 <= CLASSIFY_RTOL * smax


@nb.njit(**_JIT)
def _build_rows(A, m, K, y, cls, fvact, Mt, r, nus):
    """Gradients ``Mt`` (rows) and residuals ``r`` of the active dual constraints at ``y``.

    Returns the number of rows, or -1 where a sliding cup's slack lost its
    direction (``s_k = 0``: the active set is wrong).
    """
    p = 0
    if fvact:
        t = -1.0
        for c in range(m):
            Mt[p, c] = A[c, 0]
            t += A[c, 0] * y[c]
        r[p] = t
        p += 1
    for k in range(K):
        st = cls[k]
        if st == DETACHED:
            continue
        i = 1 + 3 * k
        u0 = 0.0
        u1 = 0.0
        u2 = 0.0
        for c in range(m):
            yc = y[c]
            u0 += A[c, i] * yc
            u1 += A[c, i + 1] * yc
            u2 += A[c, i + 2] * yc
        if st == STICKING:
            for c in range(m):
                Mt[p, c] = A[c, i]
                Mt[p + 1, c] = A[c, i + 1]
                Mt[p + 2, c] = A[c, i + 2]
            r[p] = u0
            r[p + 1] = u1
            r[p + 2] = u2
            p += 3
        else:
            nu = math.sqrt(u1 * u1 + u2 * u2)
            if not (nu > 1e-300):
                return -1
            nus[k] = nu
            e1 = u1 / nu
            e2 = u2 / nu
            for c in range(m):
                Mt[p, c] = A[c, i] + e1 * A[c, i + 1] + e2 * A[c, i + 2]
            r[p] = u0 + nu
            p += 1
    return p


@nb.njit(**_JIT)
def _gram_chol(Mt, p, m, L, dinv):
    """Semidefinite Cholesky of ``N = Mt^T Mt`` (m x m); dropped pivots get ``dinv = 0``."""
    for a in range(m):
        for c in range(a + 1):
            t = 0.0
            for j in range(p):
                t += Mt[j, a] * Mt[j, c]
            L[a, c] = t
    _chol_sd(L, m, dinv)


@nb.njit(**_JIT)
def _chol_solve(L, dinv, m, v, z):
    """``z`` with ``L L^T z = v`` (dropped pivots: ``z_j = 0``)."""
    for j in range(m):
        t = v[j]
        for k in range(j):
            t -= L[j, k] * z[k]
        z[j] = t * dinv[j]
    for j in range(m - 1, -1, -1):
        t = z[j]
        for k in range(j + 1, m):
            t -= L[k, j] * z[k]
        z[j] = t * dinv[j]


@nb.njit(**_JIT)
def _certify(A, m, b, K, x, y, s):
    """True if ``(x, y)`` is optimal to the interior-point method's tolerances.

    Primal residual, ``x`` in the cones, ``s = c - A^T y`` in the cones (margins
    ``>= -TOL_FEAS``) and duality gap, on the normalised problem (``||b|| = 1``).
    """
    n = 1 + 3 * K
    xnorm = 0.0
    for j in range(n):
        xnorm = max(xnorm, abs(x[j]))
    xtol = TOL_FEAS * (1.0 + xnorm)
    pres = 0.0
    by = 0.0
    for r in range(m):
        t = -b[r]
        for j in range(n):
            t += A[r, j] * x[j]
        pres = max(pres, abs(t))
        by += b[r] * y[r]
    if not (pres <= xtol):
        return False
    if not (x[0] >= -xtol):
        return False
    for j in range(n):
        t = 1.0 if j == 0 else 0.0
        for r in range(m):
            t -= A[r, j] * y[r]
        s[j] = t
    if not (s[0] >= -TOL_FEAS):
        return False
    for k in range(K):
        i = 1 + 3 * k
        if not (_soc_margin(x[i], x[i + 1], x[i + 2]) >= -xtol):
            return False
        if not (_soc_margin(s[i], s[i + 1], s[i + 2]) >= -TOL_FEAS):
            return False
    return abs(x[0] - by) <= TOL_GAP * max(1.0, abs(x[0]))


@nb.njit(**_JIT)
def _chol_sd(N, q, dinv):
    """In-place semidefinite Cholesky of the symmetric ``N[:q, :q]`` (lower triangle)."""
    dmax = 0.0
    for a in range(q):
        dmax = max(dmax, N[a, a])
    thr = WARM_PIVOT_RTOL * dmax
    for j in range(q):
        d = N[j, j]
        for k in range(j):
            d -= N[j, k] * N[j, k]
        if not (d > thr):
            dinv[j] = 0.0
            for i in range(j, q):
                N[i, j] = 0.0
            continue
        lj = math.sqrt(d)
        N[j, j] = lj
        dinv[j] = 1.0 / lj
        for i in range(j + 1, q):
            t = N[i, j]
            for k in range(j):
                t -= N[i, k] * N[j, k]
            N[i, j] = t * dinv[j]


@nb.njit(**_JIT)
def _warm_kkt(A, m, b, K, cls, fvact, y, lam, p, Mt, r, nus, J, N, F, d, dq, dinvq):
    """Newton on the whole active-set KKT system in ``(y, lam)``.

    ``M(y) lam = b``, ``g(y) = 0``, with the curvature ``H = sum lam_k / |u_k| h_k h_k^T``
    of the sliding rows. Needed where ``M`` has rank < m at the solution (``y``
    not pinned by the active rows alone: its position on their manifold is what
    makes ``b`` reachable). Least-squares steps (semidefinite normal equations
    of the square Jacobian) cope with non-unique multipliers.
    Returns False if the iteration did not converge.
    """
    q = m + p
    for it in range(8):
        p2 = _build_rows(A, m, K, y, cls, fvact, Mt, r, nus)
        if p2 != p:
            return False
        for a in range(q):
            for c in range(q):
                J[a, c] = 0.0
        # F1 = M lam - b, rows 0..m-1; g rows m..q-1
        for c in range(m):
            t = -b[c]
            for j in range(p):
                t += Mt[j, c] * lam[j]
            F[c] = t
        for j in range(p):
            F[m + j] = r[j]
            for c in range(m):
                J[c, m + j] = Mt[j, c]
                J[m + j, c] = Mt[j, c]
        # curvature of the sliding rows
        row = 1 if fvact else 0
        for k in range(K):
            st = cls[k]
            if st == STICKING:
                row += 3
            elif st == SLIDING:
                i = 1 + 3 * k
                u1 = 0.0
                u2 = 0.0
                for c in range(m):
                    u1 += A[c, i + 1] * y[c]
                    u2 += A[c, i + 2] * y[c]
                nu = nus[k]
                e1 = u1 / nu
                e2 = u2 / nu
                f = lam[row] / nu
                for a in range(m):
                    ha = -e2 * A[a, i + 1] + e1 * A[a, i + 2]
                    for c in range(m):
                        hc = -e2 * A[c, i + 1] + e1 * A[c, i + 2]
                        J[a, c] += f * ha * hc
                row += 1
        fmax = 0.0
        for a in range(q):
            fmax = max(fmax, abs(F[a]))
        if fmax <= WARM_RES_TOL:
            return True
        if it == 7:
            break
        # (J^T J) d = -J^T F, J symmetric
        for a in range(q):
            t = 0.0
            for c in range(q):
                t += J[c, a] * F[c]
            dq[a] = -t
            for c in range(a + 1):
                t = 0.0
                for e in range(q):
                    t += J[e, a] * J[e, c]
                N[a, c] = t
        _chol_sd(N, q, dinvq)
        for j in range(q):
            t = dq[j]
            for k in range(j):
                t -= N[j, k] * d[k]
            d[j] = t * dinvq[j]
        for j in range(q - 1, -1, -1):
            t = d[j]
            for k in range(j + 1, q):
                t -= N[k, j] * d[k]
            d[j] = t * dinvq[j]
        for c in range(m):
            y[c] += d[c]
        for j in range(p):
            lam[j] += d[m + j]
    return fmax <= 1e-2 * TOL_FEAS


@nb.njit(**_JIT)
def _warm_one(A, m, b, K, cls, fvact, x, y, s, Mt, r, nus, lam, L, dinv, v6, z6, y0, J, N, F, d, dq, dinvq):
    """Certified active-set Newton step from the previous solution.

    On entry ``x, y`` hold the previous step's solution (``x`` rescaled to
    this step's normalisation); on success they hold this step's certified
    solution. Returns True on success (``x, y`` are then overwritten; on
    failure ``y`` may be modified).
    """
    n = 1 + 3 * K
    for c in range(m):
        y0[c] = y[c]
    p = 0
    ok = False
    for it in range(WARM_MAX_NEWTON + 1):
        p = _build_rows(A, m, K, y, cls, fvact, Mt, r, nus)
        if p < 0:
            return False
        rmax = 0.0
        for j in range(p):
            rmax = max(rmax, abs(r[j]))
        _gram_chol(Mt, p, m, L, dinv)
        if rmax <= WARM_RES_TOL:
            ok = True
            break
        if it == WARM_MAX_NEWTON:
            break
        for c in range(m):
            t = 0.0
            for j in range(p):
                t += Mt[j, c] * r[j]
            v6[c] = -t
        _chol_solve(L, dinv, m, v6, z6)
        for c in range(m):
            y[c] += z6[c]
    if not ok:
        if rmax > 1e-2 * TOL_FEAS:
            return False
    # Multipliers nearest to the previous forces: lam = lam0 + M^T (M M^T)^+ (b - M lam0).
    q = 0
    if fvact:
        lam[q] = x[0]
        q += 1
    for k in range(K):
        i = 1 + 3 * k
        if cls[k] == STICKING:
            lam[q] = x[i]
            lam[q + 1] = x[i + 1]
            lam[q + 2] = x[i + 2]
            q += 3
        elif cls[k] == SLIDING:
            lam[q] = x[i]
            q += 1
    for _ in range(2):
        for c in range(m):
            t = b[c]
            for j in range(p):
                t -= Mt[j, c] * lam[j]
            v6[c] = t
        _chol_solve(L, dinv, m, v6, z6)
        for j in range(p):
            t = 0.0
            for c in range(m):
                t += Mt[j, c] * z6[c]
            lam[j] += t
    _forces(A, m, K, cls, fvact, x, y, lam, nus)
    if _certify(A, m, b, K, x, y, s):
        return True
    # The active rows alone do not pin y (or the forces do not balance b):
    # Newton on the whole KKT system from here, then certify again.
    if not _warm_kkt(A, m, b, K, cls, fvact, y, lam, p, Mt, r, nus, J, N, F, d, dq, dinvq):
        return False
    _forces(A, m, K, cls, fvact, x, y, lam, nus)
    return _certify(A, m, b, K, x, y, s)


@nb.njit(**_JIT)
def _forces(A, m, K, cls, fvact, x, y, lam, nus):
    """Primal forces ``x`` from the multipliers ``lam`` of the active rows at ``y``."""
    q = 0
    if fvact:
        x[0] = lam[0]
        q = 1
    else:
        x[0] = 0.0
    for k in range(K):
        i = 1 + 3 * k
        st = cls[k]
        if st == STICKING:
            x[i] = lam[q]
            x[i + 1] = lam[q + 1]
            x[i + 2] = lam[q + 2]
            q += 3
        elif st == SLIDING:
            a = lam[q]
            q += 1
            # column A_k (1, u/|u|): the force on the boundary opposite to s_k
            u1 = 0.0
            u2 = 0.0
            for c in range(m):
                u1 += A[c, i + 1] * y[c]
                u2 += A[c, i + 2] * y[c]
            x[i] = a
            x[i + 1] = a * u1 / nus[k]
            x[i + 2] = a * u2 / nus[k]
        else:
            x[i] = 0.0
            x[i + 1] = 0.0
            x[i + 2] = 0.0


# ----------------------------------------------------------------------------
# Batched drivers
# ----------------------------------------------------------------------------


@nb.njit(**_JIT)
def _solve_chunk(A_all, m_all, P_all, shat_all, yhat_all, K, geo, b, bnorm, skip, warm, start, stop,
                 X, Y, status, iters, path):
    """Solve steps ``start:stop`` in sequence with one workspace.

    With ``warm``, each step first tries the certified warm start from the
    previous step's solution (same grasp); ``path[t]`` is 1 where that
    succeeded, 0 where the interior-point method solved the step.
    """
    n = 1 + 3 * K
    wk = np.empty((13, n))
    wm = np.empty((10, 6))
    wv = np.empty((max(K, 1), 3))
    vv = np.empty((max(K, 1), 3))
    et = np.empty(K + 1)
    Bq = np.empty((6, n))
    R = np.zeros((6, 6))
    beta = np.empty(6)
    x = np.empty(n)
    s = np.empty(n)
    y = np.zeros(6)
    # Warm-start workspace.
    cls = np.zeros(max(K, 1), dtype=np.int64)
    Mt = np.zeros((n, 6))
    rr = np.empty(n)
    nus = np.ones(max(K, 1))
    lam = np.empty(n)
    Lw = np.zeros((6, 6))
    dinv = np.empty(6)
    v6 = np.empty(6)
    z6 = np.empty(6)
    y0 = np.empty(6)
    q = n + 6
    Jw = np.zeros((q, q))
    Nw = np.zeros((q, q))
    Fw = np.empty(q)
    dw = np.empty(q)
    dqw = np.empty(q)
    dinvq = np.empty(q)
    cls2 = np.zeros(max(K, 1), dtype=np.int64)
    xp = np.empty(n)
    yp = np.zeros(6)
    have = False
    fvact = False
    fvact2 = False
    loose = False
    prev_g = -1
    prev_bn = 1.0
    for t in range(start, stop):
        if skip[t]:
            have = False
            continue
        g = geo[t]
        m = m_all[g]
        if have and g == prev_g:
            f = prev_bn / bnorm[t]
            for j in range(n):
                xp[j] *= f
                x[j] = xp[j]
            for r in range(6):
                y[r] = yp[r]
            hit = _warm_one(A_all[g], m, b[t], K, cls, fvact, x, y, s, Mt, rr, nus, lam, Lw, dinv, v6, z6, y0,
                            Jw, Nw, Fw, dw, dqw, dinvq)
            if not hit and loose:
                # Second try: weakly active cups (tiny force, tiny slack margin) detached.
                for j in range(n):
                    x[j] = xp[j]
                for r in range(6):
                    y[r] = yp[r]
                for k in range(K):
                    cls[k] = cls2[k]
                hit = _warm_one(A_all[g], m, b[t], K, cls, fvact2, x, y, s, Mt, rr, nus, lam, Lw, dinv, v6, z6,
                                y0, Jw, Nw, Fw, dw, dqw, dinvq)
                fvact = fvact2
                loose = False
            if hit:
                for j in range(n):
                    xp[j] = x[j]
                for r in range(6):
                    yp[r] = y[r]
                status[t] = OPTIMAL
                iters[t] = 0
                path[t] = 1
                for j in range(n):
                    X[t, j] = x[j]
                for r in range(6):
                    Y[t, r] = y[r]
                prev_bn = bnorm[t]
                continue
        st, it = _ipm_one(
            A_all[g], m, b[t], P_all[g], shat_all[g], yhat_all[g], K,
            x, y, s, wk, wm, wv, vv, et, Bq, R, beta, MAX_ITER,
        )
        status[t] = st
        iters[t] = it
        path[t] = 0
        for j in range(n):
            X[t, j] = x[j]
        for r in range(6):
            Y[t, r] = y[r]
        have = warm and (st == OPTIMAL or st == OPTIMAL_INACC)
        if have:
            fvact = _classify(A_all[g], m, K, x, y, cls, CLASSIFY_RTOL)
            fvact2 = _classify(A_all[g], m, K, x, y, cls2, CLASSIFY_RTOL_LOOSE)
            loose = fvact2 != fvact
            for k in range(K):
                loose = loose or cls2[k] != cls[k]
            for j in range(n):
                xp[j] = x[j]
            for r in range(6):
                yp[r] = y[r]
            prev_g = g
            prev_bn = bnorm[t]


@nb.njit(parallel=True, **_JIT)
def _solve_chunks(A_all, m_all, P_all, shat_all, yhat_all, K, geo, b, bnorm, skip, warm, bounds,
                  X, Y, status, iters, path):
    """All chunks ``bounds[c]:bounds[c+1]`` in parallel (one thread each)."""
    for c in nb.prange(len(bounds) - 1):
        _solve_chunk(
            A_all, m_all, P_all, shat_all, yhat_all, K, geo, b, bnorm, skip, warm,
            bounds[c], bounds[c + 1], X, Y, status, iters, path,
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


def _run_kernels(batch: _Batch, threads: int, warm: bool = True):
    N, n = len(batch.geo), 1 + 3 * batch.K
    X = np.full((N, n), np.nan)
    Y = np.full((N, 6), np.nan)
    status = batch.pre_status.copy()
    iters = np.zeros(N, dtype=np.int64)
    path = np.full(N, -1, dtype=np.int64)
    skip = batch.pre_status >= 0
    bounds = _chunk_bounds(batch.geo, threads)
    args = (batch.A, batch.m, batch.P, batch.shat, batch.yhat, batch.K, batch.geo, batch.b, batch.bnorm, skip, warm)
    if threads == 1:
        for c in range(len(bounds) - 1):
            _solve_chunk(*args, bounds[c], bounds[c + 1], X, Y, status, iters, path)
    else:
        previous = nb.get_num_threads()
        nb.set_num_threads(threads)
        try:
            _solve_chunks(*args, bounds, X, Y, status, iters, path)
        finally:
            nb.set_num_threads(previous)
    return X, Y, status, iters, path


def _to_solution(rg: ReducedGeometry, X, bnorm, status, wrench) -> MVFSolution:
    """Undo the scalings; re-solve the rare failed steps with Clarabel."""
    K, mu = rg.K, rg.mu
    names = STATUS_NAMES[status]
    feasible = (status == OPTIMAL) | (status == OPTIMAL_INACC) | (status == ZERO)
    X = X * bnorm[:, None]
    X[~feasible] = np.nan
    X[status == ZERO] = 0.0
    mvf = np.where(feasible, np.maximum(X[:, 0], 0.0), np.inf)
    normal = X[:, 1::3] / mu
    tangential = np.stack([X[:, 2::3], X[:, 3::3]], axis=-1)
    failed = np.flatnonzero((status == MAX_ITER) | (status == NUMERICAL))
    if failed.size:
        # Always check every step: a failure is solved again, never guessed.
        names = names.astype(object)
        ref = _clarabel_solve_arrays(rg, wrench[failed])
        mvf[failed], feasible[failed] = ref.mvf_N, ref.feasible
        normal[failed], tangential[failed] = ref.normal_N, ref.tangential_N
        names[failed] = [f"{s} (clarabel fallback)" for s in ref.status]
        names = names.astype(str)
        mvf = np.where(feasible, mvf, np.inf)
    at_limit, at_zero = classify_contacts(mvf, normal, tangential, mu)
    return MVFSolution(mvf, feasible, normal, tangential, at_limit, at_zero, names)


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
    mus = np.broadcast_to(np.asarray(mu, dtype=float), (B,))
    wrenches = [np.atleast_2d(np.asarray(w, dtype=float)) for w in wrench]
    geoms = [reduce_geometry(p_G[i], n_G[i], mus[i]) for i in range(B)]
    batch = _prepare(geoms, wrenches)
    X, _, status, _, _ = _run_kernels(batch, threads or default_threads(), warm)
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
        ``warm_hits`` (steps certified from the warm start), ``ipm_steps``
        (steps solved by the interior-point method), ``presolved`` (zero or
        inconsistent wrench), ``steps``, ``warm_hit_rate`` (hits over the
        steps that needed a solve) and ``ipm_mean_iterations``.
    """
    p_G = np.atleast_2d(np.asarray(p_G, dtype=float))
    n_G = np.atleast_2d(np.asarray(n_G, dtype=float))
    wrench = np.atleast_2d(np.asarray(wrench, dtype=float))
    batch = _prepare([reduce_geometry(p_G, n_G, mu)], [wrench])
    _, _, _, iters, path = _run_kernels(batch, threads, warm)
    hits, ipm = int(np.sum(path == 1)), int(np.sum(path == 0))
    return {
        "steps": int(len(wrench)),
        "warm_hits": hits,
        "ipm_steps": ipm,
        "presolved": int(np.sum(path < 0)),
        "warm_hit_rate": hits / max(1, hits + ipm),
        "ipm_mean_iterations": float(iters[path == 0].mean()) if ipm else 0.0,
    }


def solve_standard_form(A: np.ndarray, b: np.ndarray, K: int) -> tuple[str, np.ndarray, np.ndarray]:
    """Run the interior-point kernel on one raw standard-form problem.

    ``minimise z_0  s.t.  A z = b,  z_0 >= 0,  z_{3k+1:3k+4}`` in the Lorentz
    cone. No presolve: ``A`` (m x (1 + 3K), m <= 6) must have full row rank.
    Meant for testing the kernel's own infeasibility certificate.

    Returns
    -------
    status : str
    z : (1 + 3K,) array
        Solution (meaningful when optimal).
    y : (m,) array
        Dual solution, or the Farkas certificate (``b^T y = 1``,
        ``-A^T y`` in the cone) when infeasible.
    """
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
    s_hat = _shift_into_cone(c - A.T @ y_hat[:m], K)
    x, y, s = np.empty(n), np.zeros(6), np.empty(n)
    st, _ = _ipm_one(
        Ap, m, bp, P, s_hat, y_hat, K, x, y, s, np.empty((13, n)), np.empty((10, 6)),
        np.empty((max(K, 1), 3)), np.empty((max(K, 1), 3)), np.empty(K + 1),
        np.empty((6, n)), np.zeros((6, 6)), np.empty(6), MAX_ITER,
    )
    return str(STATUS_NAMES[st]), x, y[:m].copy()


# ----------------------------------------------------------------------------
# Clarabel called directly
# ----------------------------------------------------------------------------


def _clarabel_solver(A_full: np.ndarray, K: int, mu: float, tol: float | None = None):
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
    if tol is not None:
        settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = tol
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
    tol: float | None = None,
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
    tol : float, optional
        Gap and feasibility tolerance (Clarabel's default, 1e-8, if None).

    Returns
    -------
    MVFSolution
    """
    import clarabel

    p_G = np.atleast_2d(np.asarray(p_G, dtype=float))
    wrench = np.atleast_2d(np.asarray(wrench, dtype=float))
    S, K = len(wrench), len(p_G)
    solver, b = _clarabel_solver(equilibrium_matrix(p_G, n_G), K, float(mu), tol)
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
