"""Active-set continuation along a trajectory: one small product per step, still certified (numba).

Only the wrench ``b`` changes from one step to the next; the dual feasible
set ``{y : c - A^T y in K*}`` does not. When the previous step was certified
by the warm path with an active set whose rows pin the dual (``y`` where
the active rows vanish) and the active set still holds, the dual optimum is
the same ``y`` and only the forces change: they are the multipliers of the
same active rows for the new ``b`` nearest to the previous ones ``lam0``,

    lam = lam0 + Q (b - M lam0),   Q = M^T (M M^T)^+,

with the previous step's factorisation of ``M M^T``. At a fixed ``y`` the
forces are linear in the multipliers, ``x = D lam`` (a sticking cup's force
is its three multipliers, a sliding cup's ``a (1, u/|u|)``, a detached cup's
zero), and ``M lam = A D lam = A x``. So with ``x0 = D lam0`` the previous
forces rescaled to this step,

    x = x0 + G (b - A x0),   G = D Q  (n x m),

and ``A x0`` is the previous step's ``A x`` (computed by its certificate)
times the rescaling: a step costs one n x m product, and the map ``G`` is
formed once per factorisation. The result is certified like every other
answer: the primal part of the certificate (``A x = b``, ``x`` in the cones,
duality gap ``|x_0 - b^T y|``) is checked afresh on the new ``x``; the dual
part (``s = c - A^T y`` in the cones) is the previous step's, which holds
because ``y`` is unchanged. If the certificate fails the multipliers are
projected again with the factorisation itself (iterative refinement, two
more tries); if that fails too -- a cup detaches, starts sliding or sticks
again -- the step goes to the warm path, and from there to the
interior-point method.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .constants import JIT, KERNEL, TOL_FEAS, TOL_GAP
from .minmax import larger
from .active_set import _chol_solve
from .multipliers import forces, nearest_multipliers


@nb.njit(**KERNEL)
def certify_forces(A, m, b, K, x, y, ax):
    """The primal half of :func:`.active_set.certify` and the duality gap, for a dual point already certified.

    ``|A x - b| <= tol``, ``x_0 >= -tol``, every cup's margin
    ``x_{3k+1} - ||(x_{3k+2}, x_{3k+3})|| >= -tol`` (``tol = TOL_FEAS (1 +
    max |x|)``) and ``|x_0 - b^T y| <= TOL_GAP max(1, |x_0|)``. The cone test
    is taken squared, ``a = x_{3k+1} + tol >= 0`` and ``a^2 >= x_{3k+2}^2 +
    x_{3k+3}^2``: the same condition without a square root. ``ax`` receives
    ``A x`` (the next step's starting residual).
    """
    n = 1 + 3 * K
    xnorm = 0.0
    for j in range(n):
        xnorm = larger(xnorm, abs(x[j]))
    xtol = TOL_FEAS * (1.0 + xnorm)
    ok = x[0] >= -xtol
    for k in range(K):
        i = 1 + 3 * k
        a = x[i] + xtol
        ok = ok and a >= 0.0 and a * a >= x[i + 1] * x[i + 1] + x[i + 2] * x[i + 2]
    # A x with the six rows' sums side by side (A has six rows, zero past m): each row is still summed
    # over j in order, but the six chains of dependent additions overlap instead of running one by one.
    t0 = t1 = t2 = t3 = t4 = t5 = 0.0
    for j in range(n):
        xj = x[j]
        t0 += A[0, j] * xj
        t1 += A[1, j] * xj
        t2 += A[2, j] * xj
        t3 += A[3, j] * xj
        t4 += A[4, j] * xj
        t5 += A[5, j] * xj
    ax[0], ax[1], ax[2], ax[3], ax[4], ax[5] = t0, t1, t2, t3, t4, t5
    by = 0.0
    for r in range(m):
        ok = ok and abs(ax[r] - b[r]) <= xtol
        by += b[r] * y[r]
    return ok and abs(x[0] - by) <= TOL_GAP * larger(1.0, abs(x[0]))


@nb.njit(**JIT)
def certify_primal(A, m, b, K, x, y):
    """:func:`certify_forces` alone (for tests and callers without a workspace)."""
    return certify_forces(A, m, b, K, x, y, np.empty(6))


@nb.njit(**KERNEL)
def continuation_operator(A, m, K, cls, fvact, x, y, rows, ww):
    """The map ``ww.G = (D M^T (M M^T)^+)^T`` (m x n) and ``ww.ax = A x`` for the certified forces ``x``.

    ``M`` (``rows`` active rows) and its factorisation are ``ww``'s, at the
    dual point ``y``; ``D`` is :func:`.multipliers.forces` at ``y``.
    """
    Mt, Q, G, v6, z6, lam = ww.Mt, ww.Q, ww.G, ww.v6, ww.z6, ww.r
    n = 1 + 3 * K
    for c in range(m):
        for r in range(m):
            v6[r] = 0.0
        v6[c] = 1.0
        _chol_solve(ww.L, ww.dinv, m, v6, z6)
        for j in range(rows):
            t = 0.0
            for r in range(m):
                t += Mt[j, r] * z6[r]
            lam[j] = t
        forces(A, m, K, cls, fvact, ww.x_try, y, lam, ww.nus)
        for j in range(n):
            G[c, j] = ww.x_try[j]
    for r in range(m):
        t = 0.0
        for j in range(n):
            t += A[r, j] * x[j]
        ww.ax[r] = t


@nb.njit(**KERNEL)
def continue_step(A, m, b, K, f, xp, y, G, ax, xt):
    """Forces ``xt`` for the new wrench ``b`` with the previous active set, dual and factorisation.

    ``xp`` holds the previous step's certified forces and ``f`` the rescaling
    to this step's normalisation; ``y`` the previous (certified) dual; ``G``
    the map of :func:`continuation_operator` and ``ax = A xp``. Returns True
    when ``xt`` is certified (``ax`` is then its ``A x``). Takes the arrays
    it needs rather than the whole workspace (a call passes every member of a
    NamedTuple); called rather than inlined into the driver, where its array
    accesses would be reference counted.
    """
    n = 1 + 3 * K
    for j in range(n):
        xt[j] = f * xp[j]
    for c in range(m):
        rc = b[c] - f * ax[c]
        for j in range(n):
            xt[j] += G[c, j] * rc
    return certify_forces(A, m, b, K, xt, y, ax)


@nb.njit(**KERNEL)
def refine_step(A, m, b, K, cls, fvact, x, y, rows, ww):
    """Second and third tries of a step :func:`continue_step` missed: the multipliers projected again.

    ``x`` holds the previous forces rescaled to this step. Each try takes
    the multipliers nearest to them that balance ``b`` with the factorisation
    itself, one then two rounds (iterative refinement). Returns True when the
    forces in ``ww.x_try`` are certified.
    """
    for attempt in range(1, 3):
        nearest_multipliers(m, b, K, cls, fvact, x, rows, ww, attempt)
        forces(A, m, K, cls, fvact, ww.x_try, y, ww.lam, ww.nus)
        if certify_forces(A, m, b, K, ww.x_try, y, ww.ax):
            return True
    return False
