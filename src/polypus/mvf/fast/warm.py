"""Certified warm start along a trajectory: active-set Newton in the dual (numba).

With the active set of the previous step fixed -- the vacuum constraint
``s_0 = 0`` when active, and per cup: detached (``x_k = 0``), sticking
(``s_k = 0``, three linear rows ``A_k^T y = 0``) or sliding (``x_k`` and
``s_k`` on the cone boundary, one row ``(A_k^T y)_0 + ||(A_k^T y)_{1:}|| = 0``)
-- the dual optimum ``y`` solves a small smooth system, solved by Gauss-
Newton with the m x m matrix ``M M^T`` (``M``: the rows' gradients). The
primal forces are its Lagrange multipliers, ``M lam = b``, taken nearest to
the previous step's (non-unique forces stay continuous). The candidate is
then CERTIFIED -- primal residual, both points in the cones, duality gap,
with the interior-point method's own tolerances -- and only then accepted;
otherwise the step is solved by the interior-point method.
"""

from __future__ import annotations

import numba as nb

from .active_set import DETACHED, SLIDING, STICKING, _build_rows, _chol_solve, _gram_chol, certify, cup_dual
from .constants import KERNEL, TOL_FEAS
from .minmax import larger
from .multipliers import _signed_row, _signs_restored, forces, nearest_multipliers

#: Gauss-Newton iterations of the warm path, and its dual residual target.
WARM_MAX_NEWTON = 5
WARM_RES_TOL = 1e-13


@nb.njit(**KERNEL)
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
                _, u1, u2 = cup_dual(A, m, i, y)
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
            fmax = larger(fmax, abs(F[a]))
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
        _gram_chol(J, q, q, N, dinvq)
        _chol_solve(N, dinvq, q, dq, d)
        for c in range(m):
            y[c] += d[c]
        for j in range(p):
            lam[j] += d[m + j]
    return fmax <= 1e-2 * TOL_FEAS


@nb.njit(**KERNEL)
def _release_pulling_cups(A, m, b, K, cls, fvact, x, y, s, p, ww):
    """Certified forces with no sliding cup pulled, for an active set of ``p > m`` rows at a solved ``y``.

    The wrench is balanced by many multipliers; the nearest to the previous forces (``ww.x_prev``)
    may be negative on a sliding cup. Each round either moves them along one null direction of the
    rows until none is (:func:`_signs_restored`; the cup brought to zero is then detached), or, where
    no move along that line suffices, detaches the cup pulled hardest and takes the nearest multipliers
    of the remaining rows. ``y`` is not changed: every remaining row still vanishes at it, and a
    detached cup's slack stays in its cone. Returns the rows of the certified active set (in ``cls``
    and ``ww``), or -1 with the entry's active set, rows and multipliers restored.
    """
    Mt, r, nus, L, dinv = ww.Mt, ww.r, ww.nus, ww.L, ww.dinv
    for k in range(K):
        ww.cls_entry[k] = cls[k]
    done = -1
    for _ in range(K):
        bound = _signs_restored(m, K, cls, fvact, p, ww)
        if bound >= 0:
            forces(A, m, K, cls, fvact, x, y, ww.lam, nus)
            if certify(A, m, b, K, x, y, s):
                cup = _signed_row(K, cls, fvact, bound)
                if cup < K:  # at zero force: detached from now on (the next steps' forces are unique)
                    cls[cup] = DETACHED
                done = 0
            break
        worst = -1
        low = 0.0
        for j in range(p):
            cup = _signed_row(K, cls, fvact, j)
            if 0 <= cup < K and ww.lam[j] < low:
                worst, low = cup, ww.lam[j]
        if worst < 0:
            break
        cls[worst] = DETACHED
        p = _build_rows(A, m, K, y, cls, fvact, Mt, r, nus)
        if p < 0:
            break
        _gram_chol(Mt, p, m, L, dinv)
        nearest_multipliers(m, b, K, cls, fvact, ww.x_prev, p, ww, p - p + 2)
        forces(A, m, K, cls, fvact, x, y, ww.lam, nus)
        if certify(A, m, b, K, x, y, s):
            done = 0
            break
        if p <= m:
            break
    if done == 0:
        p = _build_rows(A, m, K, y, cls, fvact, Mt, r, nus)
        if p < 0:
            return 0
        _gram_chol(Mt, p, m, L, dinv)
        return p
    # Back to the entry's active set, rows and multipliers (the same values: the same computations).
    for k in range(K):
        cls[k] = ww.cls_entry[k]
    p = _build_rows(A, m, K, y, cls, fvact, Mt, r, nus)
    _gram_chol(Mt, p, m, L, dinv)
    nearest_multipliers(m, b, K, cls, fvact, ww.x_prev, p, ww, p - p + 2)
    forces(A, m, K, cls, fvact, x, y, ww.lam, nus)
    return -1


@nb.njit(**KERNEL)
def warm_step(A, m, b, K, cls, fvact, x, y, s, ww):
    """Certified active-set Newton step from the previous solution.

    On entry ``x, y`` hold the previous step's solution (``x`` rescaled to
    this step's normalisation); on success they hold this step's certified
    solution (on failure ``y`` may be modified).

    Returns
    -------
    rows : int
        The number of active rows whose factorisation ``ww.L`` (at the final
        ``y``) the next steps may reuse (:func:`.continuation.continue_run`);
        0 on success without a reusable factorisation, -1 on failure.
    """
    Mt, r, nus, L, dinv, v6, z6 = ww.Mt, ww.r, ww.nus, ww.L, ww.dinv, ww.v6, ww.z6
    for c in range(m):
        ww.y0[c] = y[c]
    p = 0
    ok = False
    rmax = 0.0
    for it in range(WARM_MAX_NEWTON + 1):
        p = _build_rows(A, m, K, y, cls, fvact, Mt, r, nus)
        if p < 0:
            return -1
        rmax = 0.0
        for j in range(p):
            rmax = larger(rmax, abs(r[j]))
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
            return -1
    # A computed attempt number, not the literal 2: numba compiled nearest_multipliers a second time for it.
    nearest_multipliers(m, b, K, cls, fvact, x, p, ww, p - p + 2)
    forces(A, m, K, cls, fvact, x, y, ww.lam, nus)
    if certify(A, m, b, K, x, y, s):
        return p
    # More active rows than m (forces not unique): the nearest multipliers may pull on a sliding cup.
    if p > m:
        rows = _release_pulling_cups(A, m, b, K, cls, fvact, x, y, s, p, ww)
        if rows >= 0:
            return rows
    # The active rows alone do not pin y (or the forces do not balance b):
    # Newton on the whole KKT system from here, then certify again.
    if not _warm_kkt(A, m, b, K, cls, fvact, y, ww.lam, p, Mt, r, nus, ww.J, ww.N, ww.F, ww.d, ww.dq, ww.dinvq):
        return -1
    forces(A, m, K, cls, fvact, x, y, ww.lam, nus)
    return 0 if certify(A, m, b, K, x, y, s) else -1
