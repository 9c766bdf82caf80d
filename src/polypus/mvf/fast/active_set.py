"""The warm path's active set (numba): cup states, the active dual rows, their factorisation, the certificate.

A solution's active set is the vacuum constraint ``s_0 = 0`` when active and
each cup's state: detached (``x_k = 0``), sticking (``s_k = 0``: three linear
rows ``A_k^T y = 0``) or sliding (``x_k`` and ``s_k`` on the cone boundary: one
row ``(A_k^T y)_0 + ||(A_k^T y)_{1:}|| = 0``). :mod:`.warm` solves these rows
for the next step's dual, :mod:`.multipliers` the forces they carry.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from .cones import _soc_margin
from .constants import JIT, KERNEL, TOL_FEAS, TOL_GAP
from .minmax import larger

#: Cup states of the active set.
DETACHED, STICKING, SLIDING = 0, 1, 2
#: Relative size under which a force (or a dual slack) counts as zero.
CLASSIFY_RTOL = 1e-6
#: Second try of a failed warm start: nearly idle cups (weakly active) counted as detached.
CLASSIFY_RTOL_LOOSE = 1e-4
#: Relative pivot under which the semidefinite Cholesky drops a direction.
WARM_PIVOT_RTOL = 1e-13


class WarmWork(NamedTuple):
    """Workspace of the warm path and of the continuation (``n = 1 + 3K``, ``q = n + 6``)."""

    cls: np.ndarray  # (K,) int: cup states of the active set
    cls_loose: np.ndarray  # (K,) int: the same with weakly active cups detached
    cls_entry: np.ndarray  # (K,) int: the active set a warm step started with
    Mt: np.ndarray  # (n, 6) gradients of the active dual rows (one row each)
    r: np.ndarray  # (n,) their residuals at y
    nus: np.ndarray  # (K,) |(A_k^T y)_{1:}| of the sliding cups
    lam: np.ndarray  # (n,) multipliers of the active rows (the forces)
    L: np.ndarray  # (6, 6) semidefinite Cholesky of Mt^T Mt
    dinv: np.ndarray  # (6,) its inverse pivots (0: dropped direction)
    v6: np.ndarray  # (6,) scratch
    z6: np.ndarray  # (6,) scratch
    y0: np.ndarray  # (6,) dual at entry
    J: np.ndarray  # (q, q) Jacobian of the whole active-set KKT system
    N: np.ndarray  # (q, q) its normal matrix, factorised
    F: np.ndarray  # (q,) KKT residual
    d: np.ndarray  # (q,) Newton step
    dq: np.ndarray  # (q,) right-hand side
    dinvq: np.ndarray  # (q,) inverse pivots
    x_prev: np.ndarray  # (n,) previous step's solution (primal)
    y_prev: np.ndarray  # (6,) and dual
    x_try: np.ndarray  # (n,) candidate forces of the continuation
    G: np.ndarray  # (6, n) the continuation's map from the wrench residual to the forces (m x n used)
    ax: np.ndarray  # (6,) A x of the latest certified forces


@nb.njit(**JIT)
def warm_work(K):
    """Allocate a :class:`WarmWork` for ``K`` cups."""
    n = 1 + 3 * K
    k = max(K, 1)
    q = n + 6
    return WarmWork(np.zeros(k, dtype=np.int64), np.zeros(k, dtype=np.int64), np.zeros(k, dtype=np.int64),
                    np.zeros((n, 6)), np.empty(n),
                    np.ones(k), np.empty(n), np.zeros((6, 6)), np.empty(6), np.empty(6), np.empty(6), np.empty(6),
                    np.zeros((q, q)), np.zeros((q, q)), np.empty(q), np.empty(q), np.empty(q), np.empty(q),
                    np.empty(n), np.zeros(6), np.empty(n), np.zeros((6, n)), np.zeros(6))


@nb.njit(**KERNEL)
def cup_dual(A, m, i, y):
    """``A_k^T y`` of the cup whose columns start at ``i``: minus its dual slack ``s_k`` (``c_k = 0``)."""
    u0 = 0.0
    u1 = 0.0
    u2 = 0.0
    for r in range(m):
        yr = y[r]
        u0 += A[r, i] * yr
        u1 += A[r, i + 1] * yr
        u2 += A[r, i + 2] * yr
    return u0, u1, u2


@nb.njit(**KERNEL)
def classify(A, m, K, x, y, cls, xrtol):
    """Active set of a solution ``(x, y)``: cup states in ``cls``; returns whether ``s_0 = 0``.

    A cup is detached when its force is below ``xrtol`` times the largest.
    """
    xmax = abs(x[0])
    for k in range(K):
        i = 1 + 3 * k
        xmax = larger(xmax, math.sqrt(x[i] * x[i] + x[i + 1] * x[i + 1] + x[i + 2] * x[i + 2]))
    s0 = 1.0
    for r in range(m):
        s0 -= A[r, 0] * y[r]
    smax = larger(1.0, abs(s0))
    for k in range(K):
        i = 1 + 3 * k
        u0, u1, u2 = cup_dual(A, m, i, y)
        xn = math.sqrt(x[i] * x[i] + x[i + 1] * x[i + 1] + x[i + 2] * x[i + 2])
        sn = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
        if xn <= xrtol * xmax:
            cls[k] = DETACHED
        elif sn <= CLASSIFY_RTOL * smax:
            cls[k] = STICKING
        else:
            cls[k] = SLIDING
    return s0 <= CLASSIFY_RTOL * smax


@nb.njit(**KERNEL)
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
        u0, u1, u2 = cup_dual(A, m, i, y)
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


@nb.njit(**KERNEL)
def _gram_chol(Mt, p, m, L, dinv):
    """Semidefinite Cholesky of ``N = Mt^T Mt`` (m x m); dropped pivots get ``dinv = 0``."""
    for a in range(m):
        for c in range(a + 1):
            t = 0.0
            for j in range(p):
                t += Mt[j, a] * Mt[j, c]
            L[a, c] = t
    _chol_sd(L, m, dinv)


@nb.njit(**KERNEL)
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


@nb.njit(**KERNEL)
def _chol_sd(N, q, dinv):
    """In-place semidefinite Cholesky of the symmetric ``N[:q, :q]`` (lower triangle)."""
    dmax = 0.0
    for a in range(q):
        dmax = larger(dmax, N[a, a])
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


@nb.njit(**KERNEL)
def certify(A, m, b, K, x, y, s):
    """True if ``(x, y)`` is optimal to the interior-point method's tolerances.

    Primal residual, ``x`` in the cones, ``s = c - A^T y`` in the cones (margins
    ``>= -TOL_FEAS``) and duality gap, on the normalised problem (``||b|| = 1``).
    """
    n = 1 + 3 * K
    xnorm = 0.0
    for j in range(n):
        xnorm = larger(xnorm, abs(x[j]))
    xtol = TOL_FEAS * (1.0 + xnorm)
    pres = 0.0
    by = 0.0
    for r in range(m):
        t = -b[r]
        for j in range(n):
            t += A[r, j] * x[j]
        pres = larger(pres, abs(t))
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
    return abs(x[0] - by) <= TOL_GAP * larger(1.0, abs(x[0]))
