"""The grasp's reduction, compiled (numba): the SVD of the equilibrium matrix and the cold start from it.

For each grasp the fast solver needs the left singular vectors ``U`` and the
singular values of its friction-scaled equilibrium matrix ``A_full`` (6 x n,
n = 1 + 3K), the reduced rows ``A = U_m^T A_full``, the minimum-norm right
inverse ``P = A^T (A A^T)^-1`` and the least-squares dual start. NumPy's
batched SVD spent about 14 us per 6 x 19 matrix in LAPACK's per-matrix
set-up, more than the arithmetic; a search or a cold batch reduces a hundred
grasps per call.

The SVD here is the classical pair for a short, wide matrix:

1. a Householder QR of ``A_full^T = Q R`` (``R`` 6 x 6), so that
   ``A_full = R^T Q^T`` has the left singular vectors and the singular values of
   ``R^T``;
2. one-sided (Hestenes) Jacobi on the rows of ``R^T``: plane rotations from the
   left until every pair of rows is orthogonal to rounding. The product ``V`` of
   the rotations is ``U^T`` and the row norms are the singular values, accurate
   to a few units of rounding relative to each one (Demmel and Veselic, "Jacobi's
   method is more accurate than QR", SIAM J. Matrix Anal. Appl. 13, 1992).

A rank-deficient grasp (cups on one line) needs nothing else: the rows of the
null directions shrink to rounding and are cut by the rank test, and ``V`` stays
orthogonal, so ``U``'s last columns still span the wrenches the cups cannot make.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .constants import JIT, KERNEL

#: Rows of ``R^T`` whose cosine is below this count as orthogonal (a few units of rounding for 6 entries).
JACOBI_TOL = 6.0 * 2.0 ** -52
#: Sweeps over the 15 row pairs before giving up (5 on the cold 6-cup set, the last one finding nothing to
#: rotate); a grasp that does not converge, or whose matrix is not finite, is left to LAPACK.
JACOBI_SWEEPS = 40


@nb.njit(inline="always", **KERNEL)
def _triangular_factor(A_full, b, W, R):
    """``R`` (6 x 6, upper) of the Householder QR of ``A_full[b]^T`` (n x 6); zero columns where rank is lost.

    ``W`` (6 x n): scratch, row j the column j of ``A_full[b]^T``, reflected in place.
    """
    n = A_full.shape[2]
    for r in range(6):
        for i in range(n):
            W[r, i] = A_full[b, r, i]
        for k in range(6):
            R[r, k] = 0.0
    for j in range(6):
        nrm = 0.0
        for i in range(j, n):
            nrm += W[j, i] * W[j, i]
        nrm = math.sqrt(nrm)
        if nrm == 0.0:  # no reflector: row j of R is what the earlier ones left
            for k in range(j + 1, 6):
                R[j, k] = W[k, j]
            continue
        alpha = -nrm if W[j, j] >= 0.0 else nrm
        W[j, j] -= alpha
        vtv = 0.0
        for i in range(j, n):
            vtv += W[j, i] * W[j, i]
        beta = 2.0 / vtv
        R[j, j] = alpha
        for k in range(j + 1, 6):
            t = 0.0
            for i in range(j, n):
                t += W[j, i] * W[k, i]
            t *= beta
            for i in range(j, n):
                W[k, i] -= t * W[j, i]
            R[j, k] = W[k, j]


@nb.njit(inline="always", **KERNEL)
def _row_dot(M, p, q):
    """``M[p] . M[q]`` for the rows of a 6 x 6 matrix."""
    s = 0.0
    for i in range(6):
        s += M[p, i] * M[q, i]
    return s


@nb.njit(inline="always", **KERNEL)
def _rotate_rows(M, p, q, c, s):
    """``(M[p], M[q]) <- (c M[p] - s M[q], s M[p] + c M[q])`` for a 6 x 6 matrix."""
    for i in range(6):
        x, y = M[p, i], M[q, i]
        M[p, i] = c * x - s * y
        M[q, i] = s * x + c * y


@nb.njit(inline="always", **KERNEL)
def _jacobi_rows(M, V, norms2):
    """Orthogonalise the rows of ``M`` (6 x 6) by plane rotations, accumulated in ``V`` (from the identity).

    On return ``V M_in = M`` with orthogonal rows. Returns False if a sweep limit was hit. ``norms2``
    (6,): scratch.
    """
    for i in range(6):
        for j in range(6):
            V[i, j] = 1.0 if i == j else 0.0
    for _ in range(JACOBI_SWEEPS):
        # The squared norms, exact at each sweep's start, then updated by each rotation (Hestenes).
        for i in range(6):
            norms2[i] = _row_dot(M, i, i)
        rotated = False
        for p in range(5):
            for q in range(p + 1, 6):
                alpha, beta = norms2[p], norms2[q]
                gamma = _row_dot(M, p, q)
                if not (gamma * gamma > JACOBI_TOL * JACOBI_TOL * (alpha * beta)):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                s = c * t
                _rotate_rows(M, p, q, c, s)
                _rotate_rows(V, p, q, c, s)
                norms2[p] = alpha - t * gamma
                norms2[q] = beta + t * gamma
        if not rotated:
            return True
    return False


@nb.njit(inline="always", **KERNEL)
def _decreasing(values, order):
    """``order``: the indices of ``values`` (6) by decreasing value, ties in index order (insertion sort)."""
    for i in range(6):
        j = i
        while j > 0 and values[order[j - 1]] < values[i]:
            order[j] = order[j - 1]
            j -= 1
        order[j] = i


@nb.njit(inline="always", **KERNEL)
def _cholesky_solve(G, L, m, Z):
    """Solve ``G X = Z`` for the first ``m`` rows of ``Z`` (m x n), in place, through the Cholesky factor
    ``L`` of ``G`` (m x m, SPD); False if ``G`` is not numerically positive definite."""
    for j in range(m):
        d = G[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not (d > 0.0):
            return False
        L[j, j] = math.sqrt(d)
        for i in range(j + 1, m):
            v = G[i, j]
            for k in range(j):
                v -= L[i, k] * L[j, k]
            L[i, j] = v / L[j, j]
    for c in range(Z.shape[1]):
        for i in range(m):  # L w = z
            v = Z[i, c]
            for k in range(i):
                v -= L[i, k] * Z[k, c]
            Z[i, c] = v / L[i, i]
        for i in range(m - 1, -1, -1):  # L^T x = w
            v = Z[i, c]
            for k in range(i + 1, m):
                v -= L[k, i] * Z[k, c]
            Z[i, c] = v / L[i, i]
    return True


@nb.njit(**KERNEL)
def _reduce_one(A_full, b, rank_rtol, work, U, A, P, y_hat, s_hat):
    """Grasp ``b`` of :func:`reduce_grasps`, into row ``b`` of its outputs: its rank, or -1 on failure."""
    W, R, M, V, G, L, Z, sig, norms2, order = work
    n = A_full.shape[2]
    for r in range(6):
        for j in range(n):
            if not math.isfinite(A_full[b, r, j]):  # LAPACK's to judge (it raises on NaN)
                return -1
    _triangular_factor(A_full, b, W, R)
    for i in range(6):  # M = R^T
        for j in range(6):
            M[i, j] = R[j, i]
    if not _jacobi_rows(M, V, norms2):
        return -1
    for i in range(6):
        sig[i] = math.sqrt(_row_dot(M, i, i))
    _decreasing(sig, order)
    top = sig[order[0]]
    m = 0
    if top > 0.0:
        for r in range(6):
            if sig[order[r]] > rank_rtol * top:
                m += 1
    for r in range(6):  # U = V^T, its columns by decreasing singular value
        for i in range(6):
            U[b, i, r] = V[order[r], i]
    for r in range(m):  # A_m = U_m^T A_full
        for j in range(n):
            v = 0.0
            for k in range(6):
                v += U[b, k, r] * A_full[b, k, j]
            A[b, r, j] = v
            Z[r, j] = v
    for i in range(m):
        for j in range(m):
            v = 0.0
            for k in range(n):
                v += A[b, i, k] * A[b, j, k]
            G[i, j] = v
    if not _cholesky_solve(G, L, m, Z):
        return -1
    for j in range(n):  # P = Z^T, y = Z e_0, s = e_0 - A_m^T y
        for r in range(m):
            P[b, j, r] = Z[r, j]
    for r in range(m):
        y_hat[b, r] = Z[r, 0]
    for j in range(n):
        v = 0.0
        for r in range(m):
            v += A[b, r, j] * y_hat[b, r]
        s_hat[b, j] = -v
    s_hat[b, 0] += 1.0
    return m


@nb.njit(**JIT)
def reduce_grasps(A_full, rank_rtol):
    """Reduce every grasp of ``A_full`` (B, 6, n), n >= 6: ``(ok, m, U, A, P_min, y_hat, s_hat)``.

    ``ok[b]`` is False where the matrix is not finite, or the Jacobi sweeps or the Cholesky factor of
    ``A A^T`` failed (the caller reduces that grasp by LAPACK instead). ``m[b]``: the rank, the singular values above ``rank_rtol``
    times the largest. ``A[b]``: the first ``m`` rows ``U_m^T A_full``, in decreasing singular value,
    then zeros. ``P_min[b]`` (n, 6): ``A_m^T (A_m A_m^T)^-1``, zero-padded. ``y_hat[b]``: the
    least-squares dual start ``(A_m A_m^T)^-1 A_m e_0``, and ``s_hat[b] = e_0 - A_m^T y_hat`` (not yet
    shifted into the cones).
    """
    B, n = A_full.shape[0], A_full.shape[2]
    m = np.zeros(B, dtype=np.int64)
    U, A, P = np.zeros((B, 6, 6)), np.zeros((B, 6, n)), np.zeros((B, n, 6))
    y_hat, s_hat = np.zeros((B, 6)), np.zeros((B, n))
    work = (np.empty((6, n)), np.empty((6, 6)), np.empty((6, 6)), np.empty((6, 6)), np.empty((6, 6)),
            np.empty((6, 6)), np.empty((6, n)), np.empty(6), np.empty(6), np.empty(6, dtype=np.int64))
    for b in range(B):
        m[b] = _reduce_one(A_full, b, rank_rtol, work, U, A, P, y_hat, s_hat)
    return m >= 0, np.maximum(m, 0), U, A, P, y_hat, s_hat
