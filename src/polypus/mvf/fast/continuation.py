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
formed once per factorisation. As ``A G = I``, the steps of a run from the
same previous step do not depend on one another (:func:`continue_run`): they
are formed and certified many at a time, in vector loops across steps.

Each result is certified like every other answer: the primal part of the
certificate (``A x = b``, ``x`` in the cones, duality gap ``|x_0 - b^T y|``)
is checked afresh on the new ``x``; the dual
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

from .constants import JIT, KERNEL, OPTIMAL, TOL_FEAS, TOL_GAP
from .lane_state import U
from .minmax import larger, running_max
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
    Mt, G, v6, z6, lam = ww.Mt, ww.G, ww.v6, ww.z6, ww.r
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


#: Most steps :func:`continue_run` solves together (the lanes of its vector loops, and their stride),
#: and the fewest it starts a run with: each block certified in full doubles the next one's lanes. The
#: lanes of a block past its first failed certificate are work lost, so a run starts short. The lane
#: loops' trip count is the block's, known at run time: with a constant trip count of 16 LLVM unrolled
#: them instead of vectorising them (250 ns a 6-cup step, against 100 ns in blocks of 64).
RUN_LANES = 64
FIRST_LANES = 8
R = RUN_LANES


@nb.njit(**JIT)
def run_work(K):
    """Workspace of :func:`continue_run`: ``(z, xr, br, axr, cr, lr)`` (lane index last)."""
    n = 1 + 3 * K
    return np.empty(n), np.empty(n * R), np.empty(6 * R), np.empty(6 * R), np.empty(R), np.empty(4 * R)


@nb.njit(**KERNEL)
def continue_run(A, m, b, bnorm, geo, skip, g, K, t, stop, bn0, xp, ax, y, G, work, way, X, Y, status, iters, path):
    """Steps ``t, t + 1, ...`` of grasp ``g`` by the continuation, many at a time, while they are certified.

    The previous step's forces ``xp`` (wrench norm ``bn0``, ``ax = A xp``)
    split into the part the active rows fix and the rest, ``z = xp - G^T A xp``
    (``G^T A`` projects onto the forces the rows see, as ``A G^T = I``). One
    continuation step, ``x = f xp + G^T (b - f A xp)`` with ``f = bn0 / ||w||``,
    is ``f z + G^T b``; and as ``G^T A z = 0``, a run of steps from the same
    previous step is

        x_t = (bn0 / bnorm_t) z + G^T b_t,

    the forces the steps taken one by one give (to rounding), without the
    rounding they pass on from step to step. So the steps of a run are
    independent: blocks of them (``FIRST_LANES``, then twice as many after
    each block certified in full, up to ``RUN_LANES``) are formed and
    certified side by side, lanes innermost (:data:`.lane_state.U`'s
    indexing), each with the whole primal certificate of
    :func:`certify_forces` (the dual, unchanged, is certified already).
    ``work``: :func:`run_work`.

    The certified steps are stored (``path`` ``way``) and ``xp``, ``ax``
    become the last one's. Returns ``(t, missed)``: the first step not
    solved, and whether its certificate failed (the driver's other tries
    take it from there) rather than the run ending at a presolved step,
    another grasp or ``stop``.
    """
    z, xr, br, axr, cr, lr = work
    n = 1 + 3 * K
    for j in range(n):
        z[j] = xp[j]
    for c in range(m):
        a = ax[c]
        for j in range(n):
            z[j] -= G[c, j] * a
    lanes = FIRST_LANES
    while t < stop:
        cnt = 0
        while cnt < lanes and t + cnt < stop and not skip[t + cnt] and geo[t + cnt] == g:
            cnt += 1
        if cnt == 0:
            break
        for l in range(cnt):
            st = t + l
            cr[U(l)] = bn0 / bnorm[st]
            for c in range(6):
                br[U(c * R + l)] = b[st, c]
        for j in range(n):
            zj = z[j]
            for l in range(cnt):
                xr[U(j * R + l)] = cr[U(l)] * zj
        for c in range(m):
            for j in range(n):
                gcj = G[c, j]
                for l in range(cnt):
                    xr[U(j * R + l)] += gcj * br[U(c * R + l)]
        _certify_lanes(A, m, K, y, xr, br, axr, lr, cnt)
        solved = cnt
        for l in range(cnt):
            if lr[U(2 * R + l)] == 0.0:
                solved = l
                break
        for l in range(solved):
            st = t + l
            for j in range(n):
                X[st, j] = xr[U(j * R + l)]
            for r in range(6):
                Y[st, r] = y[r]
            status[st] = OPTIMAL
            iters[st] = 0
            path[st] = way
        if solved > 0:
            last = solved - 1
            for j in range(n):
                xp[j] = xr[U(j * R + last)]
            for r in range(6):
                ax[r] = axr[U(r * R + last)]
        t += solved
        if solved < cnt:
            return t, True
        lanes = min(2 * lanes, R)
    return t, False


@nb.njit(**KERNEL)
def _certify_lanes(A, m, K, y, xr, br, axr, lr, nl):
    """:func:`certify_forces` of lanes ``0:nl`` of ``xr`` at once: ``lr[2R + l]`` 1.0 where lane ``l`` passes, else 0.0.

    ``axr`` receives each lane's ``A x``. ``lr``'s rows: max |x|, the tolerance, the verdict, ``b^T y``.
    """
    n = 1 + 3 * K
    for l in range(nl):
        lr[U(l)] = larger(0.0, abs(xr[U(l)]))
    for j in range(1, n):
        for l in range(nl):
            lr[U(l)] = running_max(lr[U(l)], abs(xr[U(j * R + l)]))
    for l in range(nl):
        tol = TOL_FEAS * (1.0 + lr[U(l)])
        lr[U(R + l)] = tol
        lr[U(2 * R + l)] = 1.0 if xr[U(l)] >= -tol else 0.0
        lr[U(3 * R + l)] = 0.0
    for k in range(K):
        i = 1 + 3 * k
        for l in range(nl):
            a = xr[U(i * R + l)] + lr[U(R + l)]
            u = xr[U((i + 1) * R + l)]
            v = xr[U((i + 2) * R + l)]
            inside = (a >= 0.0) & (a * a >= u * u + v * v)
            lr[U(2 * R + l)] = lr[U(2 * R + l)] if inside else 0.0
    for r in range(6):
        for l in range(nl):
            axr[U(r * R + l)] = 0.0
        for j in range(n):
            arj = A[r, j]
            for l in range(nl):
                axr[U(r * R + l)] += arj * xr[U(j * R + l)]
    for r in range(m):
        yr = y[r]
        for l in range(nl):
            close = abs(axr[U(r * R + l)] - br[U(r * R + l)]) <= lr[U(R + l)]
            lr[U(2 * R + l)] = lr[U(2 * R + l)] if close else 0.0
            lr[U(3 * R + l)] += br[U(r * R + l)] * yr
    for l in range(nl):
        x0 = xr[U(l)]
        gap = abs(x0 - lr[U(3 * R + l)]) <= TOL_GAP * larger(1.0, abs(x0))
        lr[U(2 * R + l)] = lr[U(2 * R + l)] if gap else 0.0


@nb.njit(**KERNEL)
def refine_step(A, m, b, K, cls, fvact, x, y, rows, ww):
    """Second and third tries of a step :func:`continue_run` missed: the multipliers projected again.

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
