"""Small dense linear algebra (numba, m <= 6): products, the QR of W^-1 A^T or the Cholesky factor of
its normal matrix, the KKT solves.

The solves take two small records, :class:`KktFactor` (the scaling, the
factorisation and the ``dtau`` column) and :class:`RefineWork` (the
refinement's residual and correction), not the whole interior-point
workspace: a call passes every array of a record it receives, and these run
a dozen times per iteration.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from .cones import _apply_W, _apply_Winv
from .constants import CHOL_RTOL, JIT, KERNEL
from .minmax import larger


class KktFactor(NamedTuple):
    """The reduced KKT system of one iteration, factorised (``n = 1 + 3K`` unknowns, at most 6 rows)."""

    vv: np.ndarray  # (K, 3) square roots of the scaling points, W_k = et_k (2 v v^T - J)
    et: np.ndarray  # (K + 1,) scale factors (index 0: the Fv >= 0 block)
    Bq: np.ndarray  # (6, n) Householder vectors of the QR of W^-1 A^T (Cholesky: the rows of W^-1 A^T)
    R: np.ndarray  # (6, 6) its triangular factor (Cholesky: the lower factor of A W^-2 A^T)
    beta: np.ndarray  # (6,) reflector coefficients
    dx1: np.ndarray  # (n,) primal part of the dtau column
    dy1: np.ndarray  # (6,) dual part of the dtau column
    g: np.ndarray  # (n,) scratch of the solves
    u: np.ndarray  # (n,) scratch of the solves


class RefineWork(NamedTuple):
    """Scratch of one step of iterative refinement."""

    e1: np.ndarray  # (n,) residual, first block
    e2: np.ndarray  # (6,) residual, second block
    ex: np.ndarray  # (n,) correction of dx
    ey: np.ndarray  # (6,) correction of dy
    tn: np.ndarray  # (n,) scratch


@nb.njit(**JIT)
def kkt_factor(K):
    """Allocate a :class:`KktFactor` for ``K`` cups."""
    n = 1 + 3 * K
    return KktFactor(np.empty((max(K, 1), 3)), np.empty(K + 1), np.empty((6, n)), np.zeros((6, 6)), np.empty(6),
                     np.empty(n), np.zeros(6), np.empty(n), np.empty(n))


@nb.njit(**JIT)
def refine_work(K):
    """Allocate a :class:`RefineWork` for ``K`` cups."""
    n = 1 + 3 * K
    return RefineWork(np.empty(n), np.zeros(6), np.empty(n), np.zeros(6), np.empty(n))


@nb.njit(**KERNEL)
def _matvec(A, u, out, m, n):
    for i in range(m):
        t = 0.0
        for j in range(n):
            t += A[i, j] * u[j]
        out[i] = t


@nb.njit(**KERNEL)
def _rmatvec(A, u, out, m, n):
    for j in range(n):
        out[j] = 0.0
    for i in range(m):
        ui = u[i]
        for j in range(n):
            out[j] += A[i, j] * ui


@nb.njit(**KERNEL)
def form_qr(A, m, n, K, fac):
    """Householder QR of ``B = W^{-1} A^T`` (n x m), stored column-wise in ``Bq``.

    The normal matrix ``A W^{-2} A^T = B^T B`` is never formed: its condition
    number is the square of ``B``'s, and near the optimum ``W^{-2}`` spans
    many orders of magnitude. Returns False if ``B`` is numerically rank
    deficient. Uses the scaling ``fac.vv, fac.et`` of the :class:`KktFactor`
    ``fac`` and fills its ``Bq, R, beta``.
    """
    Bq, R, beta, vv, et = fac.Bq, fac.R, fac.beta, fac.vv, fac.et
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


@nb.njit(**KERNEL)
def form_cholesky(A, m, n, K, fac):
    """Cholesky factor ``L`` of the normal matrix ``A W^-2 A^T = B^T B``, ``B = W^{-1} A^T`` (n x m).

    ``fac.Bq`` receives ``B``'s columns (row ``r``: ``W^-1 A_r``), ``fac.R``'s
    lower triangle ``L`` with ``1 / L_jj`` on its diagonal (the solves multiply).
    Forming ``B^T B`` squares ``B``'s condition number, which the QR of
    :func:`form_qr` avoids; this cheaper factorisation is only ever the first
    try, and False (a pivot below ``CHOL_RTOL`` of its diagonal entry)
    sends the problem to the QR kernel.
    """
    Bq, R, vv, et = fac.Bq, fac.R, fac.vv, fac.et
    for r in range(m):
        _apply_Winv(A[r], Bq[r], K, vv, et)
    for i in range(m):
        for j in range(i + 1):
            t = 0.0
            for c in range(n):
                t += Bq[i, c] * Bq[j, c]
            R[i, j] = t
    for j in range(m):
        d = R[j, j]
        for c in range(j):
            d -= R[j, c] * R[j, c]
        if not (d > CHOL_RTOL * R[j, j]):
            return False
        inv = 1.0 / math.sqrt(d)
        R[j, j] = inv
        for i in range(j + 1, m):
            t = R[i, j]
            for c in range(j):
                t -= R[i, c] * R[j, c]
            R[i, j] = t * inv
    return True


@nb.njit(**KERNEL)
def cholesky_kkt(fac, m, n, K, f, g2, dx, dy):
    """Solve ``-W^2 dx + A^T dy = f``, ``A dx = g2`` with the factor of :func:`form_cholesky`.

    With ``u = W dx`` and ``g = W^{-1} f``: ``u = B dy - g`` and ``B^T u = g2``,
    so ``B^T B dy = g2 + B^T g``.
    """
    Bq, R, vv, et, g, u = fac.Bq, fac.R, fac.vv, fac.et, fac.g, fac.u
    _apply_Winv(f, g, K, vv, et)
    for r in range(m):  # L z = g2 + B^T g, z kept in dy
        t = g2[r]
        for c in range(n):
            t += Bq[r, c] * g[c]
        for c in range(r):
            t -= R[r, c] * dy[c]
        dy[r] = t * R[r, r]
    for r in range(m - 1, -1, -1):  # L^T dy = z
        t = dy[r]
        for c in range(r + 1, m):
            t -= R[c, r] * dy[c]
        dy[r] = t * R[r, r]
    for c in range(n):
        u[c] = -g[c]
    for r in range(m):
        yr = dy[r]
        for c in range(n):
            u[c] += Bq[r, c] * yr
    _apply_Winv(u, dx, K, vv, et)


@nb.njit(**KERNEL)
def apply_Q(Bq, beta, m, n, u, transpose):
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


@nb.njit(**KERNEL)
def qr_kkt(fac, m, n, K, f, g2, dx, dy):
    """Solve ``-W^2 dx + A^T dy = f``, ``A dx = g2`` with the QR of ``W^-1 A^T`` (:class:`KktFactor` ``fac``).

    With ``u = W dx`` the system is ``u = B dy - W^{-1} f``, ``B^T u = g2``;
    then ``u = Q [R^{-T} g2; -(Q^T W^{-1} f)_{m:}]`` satisfies the primal rows
    by construction.
    """
    Bq, R, beta, vv, et, g, u = fac.Bq, fac.R, fac.beta, fac.vv, fac.et, fac.g, fac.u
    _apply_Winv(f, g, K, vv, et)
    # True, computed rather than literal: a literal True and a literal False
    # would have numba compile apply_Q twice (LLVM still folds m == m).
    transpose = m == m
    apply_Q(Bq, beta, m, n, g, transpose)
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
    apply_Q(Bq, beta, m, n, u, not transpose)
    _apply_Winv(u, dx, K, vv, et)


@nb.njit(**KERNEL)
def reduced_kkt(fac, m, n, K, f, g2, dx, dy, cholesky):
    """:func:`cholesky_kkt` (``cholesky``) or :func:`qr_kkt`, with the factorisation ``fac`` holds."""
    if cholesky:
        cholesky_kkt(fac, m, n, K, f, g2, dx, dy)
    else:
        qr_kkt(fac, m, n, K, f, g2, dx, dy)


@nb.njit(**KERNEL)
def kkt_solve(fac, m, n, K, b, den, r1, r2, r3, dx, dy, cholesky):
    """Solve the reduced KKT system of the embedding.

    ``-W^2 dx + A^T dy - c dtau = r1``, ``A dx - b dtau = r2``,
    ``c^T dx - b^T dy - (kappa/tau) dtau = r3``; ``fac.dx1, fac.dy1`` and ``den``
    hold the precomputed ``dtau`` column. Returns ``dtau``.
    """
    dx1, dy1 = fac.dx1, fac.dy1
    reduced_kkt(fac, m, n, K, r1, r2, dx, dy, cholesky)
    num = r3 - dx[0]
    for r in range(m):
        num += b[r] * dy[r]
    dtau = num / den
    for r in range(m):
        dy[r] += dy1[r] * dtau
    for j in range(n):
        dx[j] += dx1[j] * dtau
    return dtau


@nb.njit(**KERNEL)
def kkt_refine(A, fac, ref, m, n, K, b, den, kt, r1, r2, r3, dx, dy, dtau, thr, thr2):
    """One step of iterative refinement of ``(dx, dy, dtau)``.

    Adds the correction to ``dx, dy`` and returns ``(dtau correction, converged)``;
    ``converged`` (no correction made) when the residual is already ``<= thr``
    (``<= thr2`` for the primal rows, whose error adds to the primal residual).
    ``fac``: :class:`KktFactor`; ``ref``: :class:`RefineWork`.
    """
    vv, et, e1, e2, ex, ey, tn = fac.vv, fac.et, ref.e1, ref.e2, ref.ex, ref.ey, ref.tn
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
        err = larger(err, abs(e1[j]))
    err2 = 0.0
    for r in range(m):
        err2 = larger(err2, abs(e2[r]))
    if err <= thr and err2 <= thr2:
        return 0.0, True
    ct = kkt_solve(fac, m, n, K, b, den, e1, e2, e3, ex, ey, m != m)  # False, computed: the QR kernel refines
    for j in range(n):
        dx[j] += ex[j]
    for r in range(m):
        dy[r] += ey[r]
    return ct, False
