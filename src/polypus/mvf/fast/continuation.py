"""Active-set continuation along a trajectory: one linear solve per step, still certified (numba).

Only the wrench ``b`` changes from one step to the next; the dual feasible
set ``{y : c - A^T y in K*}`` does not. When the previous step was certified
by the warm path with an active set whose rows pin the dual (``y`` where
the active rows vanish) and the active set still holds, the dual optimum is
the same ``y`` and only the forces change: they are the multipliers of the
same active rows for the new ``b``,

    lam = lam0 + M^T (M M^T)^+ (b - M lam0),

one solve with the previous step's factorisation of ``M M^T``; in practice
the map is formed once per factorisation, ``lam = P lam0 + Q b`` with
``Q = M^T (M M^T)^+`` and ``P = I - Q M`` (the projector on the multipliers
that do not change the wrench), so that a step costs two small products. The result
is certified like every other answer: the primal part of the certificate
(``A x = b``, ``x`` in the cones, duality gap ``|x_0 - b^T y|``) is checked
afresh; the dual part (``s = c - A^T y`` in the cones) is the previous
step's, which holds because ``y`` is unchanged. If the certificate fails --
a cup detaches, starts sliding or sticks again -- the step goes to the
warm path, and from there to the interior-point method.
"""

from __future__ import annotations

import numba as nb

from .cones import _soc_margin
from .constants import KERNEL, TOL_FEAS, TOL_GAP
from .warm import _chol_solve, forces, initial_multipliers, nearest_multipliers


@nb.njit(**KERNEL)
def certify_primal(A, m, b, K, x, y):
    """The primal half of :func:`.warm.certify` and the duality gap, for a dual point already certified."""
    n = 1 + 3 * K
    xnorm = 0.0
    for j in range(n):
        xnorm = max(xnorm, abs(x[j]))
    xtol = TOL_FEAS * (1.0 + xnorm)
    by = 0.0
    for r in range(m):
        t = -b[r]
        for j in range(n):
            t += A[r, j] * x[j]
        if not (abs(t) <= xtol):
            return False
        by += b[r] * y[r]
    if not (x[0] >= -xtol):
        return False
    for k in range(K):
        i = 1 + 3 * k
        if not (_soc_margin(x[i], x[i + 1], x[i + 2]) >= -xtol):
            return False
    return abs(x[0] - by) <= TOL_GAP * max(1.0, abs(x[0]))


@nb.njit(**KERNEL)
def continuation_operator(m, rows, ww):
    """``ww.Q = M^T (M M^T)^+`` and ``ww.Pn = I - Q M`` from the factorisation of ``rows`` active rows."""
    Mt, Q, Pn, v6, z6 = ww.Mt, ww.Q, ww.Pn, ww.v6, ww.z6
    for c in range(m):
        for r in range(m):
            v6[r] = 0.0
        v6[c] = 1.0
        _chol_solve(ww.L, ww.dinv, m, v6, z6)
        for j in range(rows):
            t = 0.0
            for r in range(m):
                t += Mt[j, r] * z6[r]
            Q[j, c] = t
    for j in range(rows):
        for i in range(rows):
            t = 1.0 if i == j else 0.0
            for c in range(m):
                t -= Q[j, c] * Mt[i, c]
            Pn[j, i] = t


@nb.njit(**KERNEL)
def continue_step(A, m, b, K, cls, fvact, x, y, rows, ww):
    """Forces for the new wrench ``b`` with the previous active set, dual and factorisation.

    On entry ``x`` holds the previous forces rescaled to this step and ``y``
    the previous (certified) dual; ``ww`` the factorisation of ``rows``
    active rows at that ``y``. Returns True when the new forces are
    certified (one solve; a second, refining one only if the first misses
    the certificate).
    """
    lam, lam0 = ww.lam, ww.r
    initial_multipliers(K, cls, fvact, x, lam0)
    for j in range(rows):
        t = 0.0
        for c in range(m):
            t += ww.Q[j, c] * b[c]
        for i in range(rows):
            t += ww.Pn[j, i] * lam0[i]
        lam[j] = t
    for attempt in range(3):
        if attempt:  # refine: projection rounds with the factorisation itself
            nearest_multipliers(m, b, K, cls, fvact, x, rows, ww, attempt)
        forces(A, m, K, cls, fvact, ww.x_try, y, lam, ww.nus)
        if certify_primal(A, m, b, K, ww.x_try, y):
            for j in range(1 + 3 * K):
                x[j] = ww.x_try[j]
            return True
    return False
