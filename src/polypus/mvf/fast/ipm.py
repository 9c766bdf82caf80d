"""Homogeneous self-dual interior-point method for one problem (numba).

Mehrotra predictor-corrector with Nesterov-Todd scaling; the Newton systems
are solved through the Householder QR of ``W^-1 A^T`` with iterative
refinement on the whole reduced KKT system. An infeasible problem ends with a
Farkas certificate ``b^T y > 0``, ``-A^T y`` in the cone. This is the
reference kernel of the package: the lock-step kernel of :mod:`.lockstep`
hands it the problems it cannot finish, and so does its own first try below.

With ``cholesky`` the same iterations solve the Newton systems through the
Cholesky factor of the normal matrix ``A W^-2 A^T`` instead, unrefined, as
the lock-step kernel does: about 0.7x the time of an iteration. The trajectory
drivers try it first; a problem it cannot finish -- a collapsed pivot, a
vanishing step, the iteration limit, only a reduced accuracy -- ends with
``FALLBACK`` and is solved again from the start with the QR. Every answer is
accepted by the same termination tests either way.

One iteration is :func:`embedding_residuals` (and the termination test of
:func:`termination`), then :func:`newton_step`: scaling, factorisation, the
``dtau`` column, the affine predictor, the corrector, the step. The steps are
inlined into :func:`ipm_solve` (numba ``inline="always"``): called, each would
pass the whole workspace, member by member, twice per iteration.
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np

from .cones import _apply_W, _lam_div, _max_step, _nt_scaling, _soc_margin
from .constants import (CENTRING_POWER, FALLBACK, INFEAS_INACC, INFEASIBLE, JIT, KERNEL, MAX_ITER, MAX_ITERATIONS,
                        MAX_REFINE, NUMERICAL, OPTIMAL, OPTIMAL_INACC, REFINE_RTOL, STEP_MAX, STEP_MIN, TOL_FEAS,
                        TOL_GAP, TOL_INFEAS, TOL_REDUCED)
from .linalg import (KktFactor, RefineWork, _matvec, _rmatvec, form_cholesky, form_qr, kkt_factor, kkt_refine, kkt_solve,
                     reduced_kkt, refine_work)
from .minmax import larger, smaller


class IpmWork(NamedTuple):
    """Workspace of :func:`ipm_solve` (``n = 1 + 3K`` unknowns, at most 6 rows)."""

    kkt: KktFactor  # scaling, factorisation and dtau column of the reduced KKT system
    ref: RefineWork  # scratch of the iterative refinement
    dx: np.ndarray  # (n,) primal direction
    ds: np.ndarray  # (n,) slack direction
    dy: np.ndarray  # (6,) dual direction
    lam: np.ndarray  # (n,) scaled point W x = W^-1 s
    q: np.ndarray  # (n,) complementarity right-hand side, lam \ rc
    Wq: np.ndarray  # (n,) W q
    rd: np.ndarray  # (n,) dual residual A^T y + s - c tau
    rp: np.ndarray  # (6,) primal residual A x - b tau
    Wdxa: np.ndarray  # (n,) W dx of the affine direction
    rc: np.ndarray  # (n,) complementarity residual
    r1: np.ndarray  # (n,) first block of the KKT right-hand side
    r2: np.ndarray  # (6,) second block of the KKT right-hand side
    wv: np.ndarray  # (K, 3) normalised scaling points


@nb.njit(**JIT)
def ipm_work(K):
    """Allocate an :class:`IpmWork` for ``K`` cups."""
    n = 1 + 3 * K
    return IpmWork(kkt_factor(K), refine_work(K), np.empty(n), np.empty(n), np.zeros(6), np.empty(n), np.empty(n),
                   np.empty(n), np.empty(n), np.zeros(6), np.empty(n), np.empty(n), np.empty(n), np.zeros(6),
                   np.empty((max(K, 1), 3)))


@nb.njit(**KERNEL)
def cold_start(m, b, P_min, s_hat, y_hat, K, x, y, s):
    """Minimum-norm primal ``P_min b``, least-squares dual, shifted into the cone (``tau = kappa = 1``)."""
    n = 1 + 3 * K
    for j in range(n):
        t = 0.0
        for r in range(m):
            t += P_min[j, r] * b[r]
        x[j] = t
    alpha = -x[0]
    for k in range(K):
        i = 1 + 3 * k
        alpha = larger(alpha, -_soc_margin(x[i], x[i + 1], x[i + 2]))
    if alpha >= 0.0:
        x[0] += 1.0 + alpha
        for k in range(K):
            x[1 + 3 * k] += 1.0 + alpha
    for j in range(n):
        s[j] = s_hat[j]
    for r in range(m):
        y[r] = y_hat[r]


@nb.njit(inline="always", **KERNEL)
def embedding_residuals(A, m, b, K, x, y, s, tau, kap, rp, rd):
    """Residuals ``rp``, ``rd`` of the embedding; returns ``(pres, dres, by, rg, mu, xnorm)``."""
    n = 1 + 3 * K
    _matvec(A, x, rp, m, n)
    pres = 0.0
    by = 0.0
    for r in range(m):
        rp[r] -= b[r] * tau
        pres = larger(pres, abs(rp[r]))
        by += b[r] * y[r]
    _rmatvec(A, y, rd, m, n)
    for j in range(n):
        rd[j] += s[j]
    rd[0] -= tau
    dres = 0.0
    xs = 0.0
    xnorm = 0.0
    for j in range(n):
        dres = larger(dres, abs(rd[j]))
        xs += x[j] * s[j]
        xnorm = larger(xnorm, abs(x[j]))
    rg = x[0] - by + kap
    mu = (xs + tau * kap) / (K + 2.0)  # barrier degree K + 1, plus the tau-kappa pair
    return pres, dres, by, rg, mu, xnorm


@nb.njit(inline="always", **KERNEL)
def termination(n, x0, tau, pres, dres, by, xnorm, rd):
    """OPTIMAL or INFEASIBLE (Farkas: ``-A^T y = s - (rd + c tau)`` in the cone, ``b^T y > 0``), else -1."""
    pcost = x0 / tau
    gap = abs(pcost - by / tau)
    if pres / tau <= TOL_FEAS * (1.0 + xnorm / tau) and dres / tau <= TOL_FEAS and gap <= TOL_GAP * larger(1.0, abs(pcost)):
        return OPTIMAL
    if by > 0.0:
        cert = 0.0
        for j in range(n):
            cert = larger(cert, abs(rd[j] + (tau if j == 0 else 0.0)))
        if cert <= TOL_INFEAS * by:
            return INFEASIBLE
    return -1


@nb.njit(inline="always", **KERNEL)
def _direction(A, m, b, K, x, s, tau, kap, eta, rk, rg, w, den, cholesky):
    """One Newton direction (``w.dx, w.dy, w.ds``) for the complementarity target ``w.q``, ``rk``.

    Returns ``(dtau, dkap, largest step)``. Refined with the QR only (see the module's docstring).
    """
    n = 1 + 3 * K
    dx, dy, ds, r1, r2, kkt = w.dx, w.dy, w.ds, w.r1, w.r2, w.kkt
    _apply_W(w.q, w.Wq, K, kkt.vv, kkt.et)
    for j in range(n):
        r1[j] = -eta * w.rd[j] - w.Wq[j]
    for r in range(m):
        r2[r] = -eta * w.rp[r]
    r3 = -eta * rg - rk / tau
    dtau = kkt_solve(kkt, m, n, K, b, den, r1, r2, r3, dx, dy, cholesky)
    if not cholesky:
        # Iterative refinement on the whole reduced KKT system, not only on the
        # normal equations: near the optimum W^{-2} spans many orders of magnitude
        # and one refinement of M alone left 1e-6 primal residuals.
        rmax = abs(r3)
        for j in range(n):
            rmax = larger(rmax, abs(r1[j]))
        for r in range(m):
            rmax = larger(rmax, abs(r2[r]))
        for _ in range(MAX_REFINE):
            ct, done = kkt_refine(A, kkt, w.ref, m, n, K, b, den, kap / tau, r1, r2, r3, dx, dy, dtau,
                                  REFINE_RTOL * rmax, smaller(REFINE_RTOL * rmax, 1e-2 * TOL_FEAS * tau))
            dtau += ct
            if done:
                break
    _rmatvec(A, dy, ds, m, n)
    for j in range(n):
        ds[j] = -eta * w.rd[j] - ds[j]
    ds[0] += dtau
    dkap = (rk - kap * dtau) / tau
    amax = smaller(_max_step(x, dx, K), _max_step(s, ds, K))
    if dtau < 0.0:
        amax = smaller(amax, -tau / dtau)
    if dkap < 0.0:
        amax = smaller(amax, -kap / dkap)
    return dtau, dkap, amax


@nb.njit(inline="always", **KERNEL)
def _corrector_target(K, sigma, mu, w):
    """``w.q = lam \\ (-lam o lam + sigma mu e - (W dx_a) o (W^-1 ds_a))``, ``W^-1 ds_a = -lam - W dx_a``."""
    lam, Wdxa, rc = w.lam, w.Wdxa, w.rc
    rc[0] = -lam[0] * lam[0] + sigma * mu - Wdxa[0] * (-lam[0] - Wdxa[0])
    for k in range(K):
        i = 1 + 3 * k
        l0, l1, l2 = lam[i], lam[i + 1], lam[i + 2]
        u0, u1, u2 = Wdxa[i], Wdxa[i + 1], Wdxa[i + 2]
        g0, g1, g2 = -l0 - u0, -l1 - u1, -l2 - u2
        rc[i] = -(l0 * l0 + l1 * l1 + l2 * l2) + sigma * mu - (u0 * g0 + u1 * g1 + u2 * g2)
        rc[i + 1] = -2.0 * l0 * l1 - (u0 * g1 + g0 * u1)
        rc[i + 2] = -2.0 * l0 * l2 - (u0 * g2 + g0 * u2)
    _lam_div(lam, rc, w.q, K)


@nb.njit(inline="always", **KERNEL)
def newton_step(A, m, b, K, x, y, s, tau, kap, rg, mu, w, cholesky):
    """Scale, factor, predict, correct and step; returns ``(tau, kappa, ok)`` (``ok`` False: numerical failure).

    The step is the fraction ``STEP_MIN + (STEP_MAX - STEP_MIN) a`` of the corrector's step to the
    boundary, ``a`` the predictor's (:data:`.constants.STEP_MIN`), and the centring ``(1 - a)^2``
    (:data:`.constants.CENTRING_POWER`), as in the lock-step kernel.
    """
    n = 1 + 3 * K
    kkt = w.kkt
    if not _nt_scaling(x, s, K, w.wv, kkt.vv, kkt.et, w.lam):
        return tau, kap, False
    if not (form_cholesky(A, m, n, K, kkt) if cholesky else form_qr(A, m, n, K, kkt)):
        return tau, kap, False
    # The dtau column: -W^2 dx1 + A^T dy1 = c, A dx1 = b.
    for j in range(n):
        w.r1[j] = 0.0
    w.r1[0] = 1.0
    reduced_kkt(kkt, m, n, K, w.r1, b, kkt.dx1, kkt.dy1, cholesky)
    den = kkt.dx1[0]
    for r in range(m):
        den -= b[r] * kkt.dy1[r]
    den -= kap / tau
    # Affine predictor: q = lam \ (-lam o lam) = -lam.
    for j in range(n):
        w.q[j] = -w.lam[j]
    dtau, dkap, amax = _direction(A, m, b, K, x, s, tau, kap, 1.0, -tau * kap, rg, w, den, cholesky)
    a_aff = smaller(1.0, amax)
    sigma = (1.0 - a_aff) ** CENTRING_POWER
    _apply_W(w.dx, w.Wdxa, K, kkt.vv, kkt.et)
    # Mehrotra corrector.
    _corrector_target(K, sigma, mu, w)
    rk = -tau * kap + sigma * mu - dtau * dkap
    dtau, dkap, amax = _direction(A, m, b, K, x, s, tau, kap, 1.0 - sigma, rk, rg, w, den, cholesky)
    step = smaller(1.0, (STEP_MIN + (STEP_MAX - STEP_MIN) * a_aff) * amax)
    if not (step > 1e-12):
        return tau, kap, False
    for j in range(n):
        x[j] += step * w.dx[j]
        s[j] += step * w.ds[j]
    for r in range(m):
        y[r] += step * w.dy[r]
    return tau + step * dtau, kap + step * dkap, True


@nb.njit(**KERNEL)
def ipm_solve(A, m, b, P_min, s_hat, y_hat, K, x, y, s, w, cholesky, max_iter=MAX_ITER):
    """Solve one standard-form problem from the precomputed cold start.

    On return ``x, y, s`` hold the solution divided by ``tau`` (or, for an
    infeasible problem, the Farkas certificate normalised by ``b^T y``).
    ``cholesky``: the Cholesky path's first try, ``FALLBACK`` where only the
    QR can finish (see the module's docstring); otherwise the QR kernel.

    Returns
    -------
    (status, iterations)
    """
    n = 1 + 3 * K
    cold_start(m, b, P_min, s_hat, y_hat, K, x, y, s)
    tau = 1.0
    kap = 1.0
    status = MAX_ITERATIONS
    it = 0
    while True:
        pres, dres, by, rg, mu, xnorm = embedding_residuals(A, m, b, K, x, y, s, tau, kap, w.rp, w.rd)
        code = termination(n, x[0], tau, pres, dres, by, xnorm, w.rd)
        if code >= 0:
            status = code
            break
        if it == max_iter:
            break
        it += 1
        tau, kap, ok = newton_step(A, m, b, K, x, y, s, tau, kap, rg, mu, w, cholesky)
        if not ok:
            status = NUMERICAL
            break
    if cholesky and status != OPTIMAL and status != INFEASIBLE:
        return FALLBACK, it
    if status == INFEASIBLE:
        by = 0.0
        for r in range(m):
            by += b[r] * y[r]
        for r in range(m):
            y[r] /= by
        return status, it
    if status != OPTIMAL:
        # Accept a reduced accuracy, as Clarabel's "almost" statuses do.
        status = reduced_status(A, m, b, x, y, s, tau, kap, n, w.rp, w.rd)
    for j in range(n):
        x[j] /= tau
        s[j] /= tau
    for r in range(m):
        y[r] /= tau
    return status, it


@nb.njit(**KERNEL)
def reduced_status(A, m, b, x, y, s, tau, kap, n, rp, rd):
    """Classify a stalled iterate with the reduced tolerance."""
    if not (tau > 0.0):
        return NUMERICAL
    _matvec(A, x, rp, m, n)
    pres = 0.0
    by = 0.0
    for r in range(m):
        pres = larger(pres, abs(rp[r] - b[r] * tau))
        by += b[r] * y[r]
    _rmatvec(A, y, rd, m, n)
    dres = 0.0
    for j in range(n):
        dres = larger(dres, abs(rd[j] + s[j] - (tau if j == 0 else 0.0)))
    pcost = x[0] / tau
    gap = abs(pcost - by / tau)
    if pres <= TOL_REDUCED * tau and dres <= TOL_REDUCED * tau and gap <= TOL_REDUCED * larger(1.0, abs(pcost)):
        return OPTIMAL_INACC
    if by > 0.0:
        cert = 0.0
        for j in range(n):
            cert = larger(cert, abs(rd[j] + s[j]))
        if cert <= TOL_REDUCED * by:
            return INFEAS_INACC
    return NUMERICAL
