"""The forces of an active set (numba): the multipliers of its rows, nearest to the previous step's.

At a dual point ``y`` where the active rows vanish, the forces are linear in
the rows' multipliers ``lam`` (:func:`forces`) and balance the wrench when
``M lam = b`` (``M``: the rows' gradients). With more rows than wrench
components the balancing multipliers are many; the warm path and the
continuation take those nearest to the previous step's forces, so that
non-unique forces stay continuous, and where the nearest would pull on a cup
(a vacuum or sliding force below zero) move them along the rows' null space
until none does (:func:`_signs_restored`).
"""

from __future__ import annotations

import math

import numba as nb

from .active_set import SLIDING, STICKING, _chol_solve, cup_dual
from .constants import KERNEL
from .minmax import larger


@nb.njit(**KERNEL)
def initial_multipliers(K, cls, fvact, x, lam):
    """The previous forces ``x`` as multipliers of the active rows."""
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


@nb.njit(**KERNEL)
def nearest_multipliers(m, b, K, cls, fvact, x, p, ww, rounds):
    """Multipliers of the active rows nearest to the previous forces ``x``.

    ``lam = lam0 + M^T (M M^T)^+ (b - M lam0)`` with the factorisation in
    ``ww.L``; ``rounds > 1`` repeats the correction (iterative refinement).
    """
    Mt, lam, L, dinv, v6, z6 = ww.Mt, ww.lam, ww.L, ww.dinv, ww.v6, ww.z6
    initial_multipliers(K, cls, fvact, x, lam)
    for _ in range(rounds):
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


@nb.njit(**KERNEL)
def forces(A, m, K, cls, fvact, x, y, lam, nus):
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
            _, u1, u2 = cup_dual(A, m, i, y)
            x[i] = a
            x[i + 1] = a * u1 / nus[k]
            x[i + 2] = a * u2 / nus[k]
        else:
            x[i] = 0.0
            x[i + 1] = 0.0
            x[i + 2] = 0.0


@nb.njit(**KERNEL)
def _signed_row(K, cls, fvact, j):
    """What active row ``j`` carries: a sliding cup's force (the cup, >= 0), the vacuum's (``K``, >= 0) or
    one of a sticking cup's components (-1, any sign)."""
    q = 0
    if fvact:
        if j == 0:
            return K
        q = 1
    for k in range(K):
        st = cls[k]
        if st == STICKING:
            if j < q + 3:
                return -1
            q += 3
        elif st == SLIDING:
            if j == q:
                return k
            q += 1
    return -1


@nb.njit(**KERNEL)
def _signs_restored(m, K, cls, fvact, p, ww):
    """Move the multipliers ``ww.lam`` along the null space of the ``p`` active rows until every signed
    one (:func:`_signed_row`) is >= 0, the least move along one direction; the wrench they balance is
    unchanged. The direction is the null-space part of the most negative one's unit vector.

    Returns the row brought to zero, its multipliers before the move in ``ww.dq``; -1 (``ww.lam``
    unchanged) where no move on that line makes them all >= 0.
    """
    Mt, lam, L, dinv, v6, z6, v = ww.Mt, ww.lam, ww.L, ww.dinv, ww.v6, ww.z6, ww.d
    worst = -1
    low = 0.0
    for j in range(p):
        if lam[j] < low and _signed_row(K, cls, fvact, j) >= 0:
            worst = j
            low = lam[j]
    if worst < 0:
        return -1
    # v = (I - M^T (M M^T)^+ M) e_worst, M = Mt^T (m x p)
    for c in range(m):
        v6[c] = Mt[worst, c]
    _chol_solve(L, dinv, m, v6, z6)
    vmax = 0.0
    for j in range(p):
        t = 1.0 if j == worst else 0.0
        for c in range(m):
            t -= Mt[j, c] * z6[c]
        v[j] = t
        vmax = larger(vmax, abs(t))
    if not (vmax > 1e-9):  # the worst multiplier is pinned by the rows: no move changes it
        return -1
    lo, hi, jlo, jhi = -math.inf, math.inf, -1, -1
    for j in range(p):
        if _signed_row(K, cls, fvact, j) < 0:
            continue
        if abs(v[j]) <= 1e-12 * vmax:
            if lam[j] < 0.0:
                return -1
        elif v[j] > 0.0:
            if -lam[j] / v[j] > lo:
                lo, jlo = -lam[j] / v[j], j
        elif -lam[j] / v[j] < hi:
            hi, jhi = -lam[j] / v[j], j
    if not (lo <= hi):
        return -1
    alpha, bound = (lo, jlo) if lo > 0.0 else (hi, jhi)
    for j in range(p):
        ww.dq[j] = lam[j]
        lam[j] += alpha * v[j]
    lam[bound] = 0.0
    return bound
