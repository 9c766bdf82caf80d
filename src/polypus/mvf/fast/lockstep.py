"""Lock-step interior-point method: many independent problems advanced together (numba).

:func:`solve_cold` solves a batch of steps without warm start: ``LANES``
problems of the same cup count are iterated together by the homogeneous
self-dual method of :mod:`.ipm` (same Mehrotra predictor-corrector, same
tolerances and termination tests; a start closer to the cones' boundary,
see :func:`load_lane`), with the Newton systems
solved by a Cholesky factorisation of the normal matrix (see
:mod:`.lane_algebra`) and not refined (see :func:`direction`); the
predictor solves the ``dtau`` column too (same factorisation), the step to
the cones' boundary is taken in the scaled space (ECOS's line search,
:func:`.lane_algebra.scaled_step`), and the termination tests run over
every lane at once (:func:`status_codes`). Every loop over lanes is
vectorised: no builtin ``max`` or ``min`` in one (:mod:`.minmax`), no
run-time flag tested inside one. A finished lane takes the next problem at
once, with the start's residuals in closed form. A lane that the Cholesky path
cannot finish -- a collapsed pivot, an iterate leaving the cone, a vanishing
step, the iteration limit -- is solved again from the start by the QR kernel
of :mod:`.ipm`, so every answer still ends with the same optimality or
infeasibility certificate. (The QR kernel is compiled into
:func:`solve_cold`; :mod:`polypus.numba_cache` compiles it again when
:mod:`.ipm` changes.)
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .constants import (CENTRING_POWER, FALLBACK, INFEASIBLE, JIT, KERNEL, MAX_ITER, OPTIMAL, STEP_MAX, STEP_MIN,
                        TOL_FEAS, TOL_GAP, TOL_INFEAS)
from .ipm import ipm_solve, ipm_work
from .lane_algebra import apply_W, factor_normal, kkt_solve, nt_scaling, scaled_step
from .lane_state import LANES, U
from .minmax import larger, running_max, smaller

L = LANES
#: Distance inside the cones of the shifted least-squares start (:func:`load_lane`).
START_MARGIN = 0.01


@nb.njit(**KERNEL)
def residuals(lanes, K, res):
    """Residuals of the embedding in every lane, and their status codes (:func:`status_codes`)."""
    A, b, x, y, s, tau, kap = lanes.A, lanes.b, lanes.x, lanes.y, lanes.s, lanes.tau, lanes.kap
    rp, rd = res.rp, res.rd
    n = 1 + 3 * K
    pres, dres, cres, by, xs, xn = res.pres, res.dres, res.cert, res.by, res.rg, res.xnorm
    # rp = A x - b tau, rd = A^T y + s - c tau, x^T s, max |x|, max |rd| in one pass over A; column 0
    # (the one with c) on its own, so that no lane loop tests j (see .minmax.running_max).
    for l in range(L):
        bl = 0.0
        x0 = x[U(0 * L + l)]
        t = s[U(0 * L + l)]
        for r in range(6):
            bl += b[U(r * L + l)] * y[U(r * L + l)]
            rp[U(r * L + l)] = -b[U(r * L + l)] * tau[U(l)] + A[U((0 * 6 + r) * L + l)] * x0
            t += A[U((0 * 6 + r) * L + l)] * y[U(r * L + l)]
        t = t - tau[U(l)]
        by[U(l)] = bl
        rd[U(0 * L + l)] = t
        xs[U(l)] = x0 * s[U(0 * L + l)]
        xn[U(l)] = larger(0.0, abs(x0))
        dres[U(l)] = larger(0.0, abs(t))
        cres[U(l)] = 0.0
    for j in range(1, n):
        for l in range(L):
            xj = x[U(j * L + l)]
            t = s[U(j * L + l)]
            for r in range(6):
                rp[U(r * L + l)] += A[U((j * 6 + r) * L + l)] * xj
                t += A[U((j * 6 + r) * L + l)] * y[U(r * L + l)]
            rd[U(j * L + l)] = t
            xs[U(l)] += xj * s[U(j * L + l)]
            xn[U(l)] = running_max(xn[U(l)], abs(xj))
            dres[U(l)] = running_max(dres[U(l)], abs(t))
            cres[U(l)] = running_max(cres[U(l)], abs(t))
    for l in range(L):
        p = 0.0
        for r in range(6):
            p = larger(p, abs(rp[U(r * L + l)]))
        pres[U(l)] = p
        res.mu[U(l)] = (xs[U(l)] + tau[U(l)] * kap[U(l)]) / (K + 2.0)
        res.rg[U(l)] = x[U(0 * L + l)] - by[U(l)] + kap[U(l)]
    status_codes(lanes, res)


@nb.njit(**KERNEL)
def status_codes(lanes, res):
    """``res.code``: the termination test of each lane (that of the single-problem kernel); -1 to go on.

    Every lane at once, lanes innermost (the scalar test lane by lane, with
    its divisions and the pass over ``rd`` for the certificate, cost about a
    tenth of an iteration per problem). The certificate's ``max_j |rd_j + tau e_0,j|``
    is ``max(res.cert, |rd_0 + tau|)``, ``res.cert`` being ``max_{j>0} |rd_j|``
    from :func:`residuals`.
    """
    code, cres, tau = res.code, res.cert, lanes.tau
    for l in range(L):
        tl = tau[U(l)]
        pcost = lanes.x[U(0 * L + l)] / tl
        by = res.by[U(l)]
        gap = abs(pcost - by / tl)
        opt = ((res.pres[U(l)] / tl <= TOL_FEAS * (1.0 + res.xnorm[U(l)] / tl)) & (res.dres[U(l)] / tl <= TOL_FEAS)
               & (gap <= TOL_GAP * larger(1.0, abs(pcost))))
        cert = larger(cres[U(l)], abs(res.rd[U(0 * L + l)] + tl))
        infeasible = (by > 0.0) & (cert <= TOL_INFEAS * by)
        c = FALLBACK if lanes.iters[U(l)] >= MAX_ITER else -1
        c = INFEASIBLE if infeasible else c
        code[U(l)] = OPTIMAL if opt else c


@nb.njit(**KERNEL)
def shift_lane(v, l, K, margin):
    """ECOS-style: add ``(margin + alpha) e`` to lane ``l`` of ``v`` unless it is ``margin``-interior already.

    ``alpha = max(-v_0, max_k ||v_k,1:|| - v_k,0)`` is the distance of the
    farthest block from its cone along ``e``; returns the multiple of ``e`` added (0 if none).
    """
    alpha = -v[U(0 * L + l)]
    for k in range(K):
        i = 1 + 3 * k
        alpha = larger(alpha, math.sqrt(v[U((i + 1) * L + l)] ** 2 + v[U((i + 2) * L + l)] ** 2) - v[U(i * L + l)])
    if alpha < -margin:
        return 0.0
    add_e(v, l, K, margin + alpha)
    return margin + alpha


@nb.njit(**KERNEL)
def add_e(v, l, K, a):
    """``v += a e`` in lane ``l`` (``e``: 1 on ``Fv`` and on each cone's first entry)."""
    v[U(0 * L + l)] += a
    for k in range(K):
        v[U((1 + 3 * k) * L + l)] += a


@nb.njit(**KERNEL)
def e_dot(v, l, K):
    """``e^T v`` in lane ``l``."""
    ev = v[U(0 * L + l)]
    for k in range(K):
        ev += v[U((1 + 3 * k) * L + l)]
    return ev


@nb.njit(**JIT)
def start_points(steps, K):
    """Each grasp's least-squares slack ``s0 = c - A^T y_hat`` and ``A e``, for :func:`load_lane`."""
    G, n = steps.A.shape[0], 1 + 3 * K
    s0, Ae = np.empty((G, n)), np.empty((G, 6))
    for g in range(G):
        for j in range(n):
            t = 1.0 if j == 0 else 0.0
            for r in range(6):
                t -= steps.A[g, r, j] * steps.yhat[g, r]
            s0[g, j] = t
        for r in range(6):
            t = steps.A[g, r, 0]
            for k in range(K):
                t += steps.A[g, r, 1 + 3 * k]
            Ae[g, r] = t
    return s0, Ae


@nb.njit(**KERNEL)
def load_lane(lanes, l, t, K, steps, start, res):
    """Put step ``t`` of ``steps`` (:class:`.records.Steps`) in lane ``l`` at the cold start, with its residuals.

    The least-squares points of :func:`.ipm.cold_start` -- minimum-norm
    ``x = P b``, ``s = c - A^T y`` with ``y`` the least-squares dual (``s``
    from ``start``, :func:`start_points`) -- are
    shifted only just inside their cones (:data:`START_MARGIN`), then both
    along ``e`` by Mehrotra's balancing terms (Mehrotra 1992, sec. 7, for
    linear programs; here ``e`` is the cones' identity): ``x += (x^T s / 2 e^T s) e``,
    ``s += (x^T s / 2 e^T x) e``. The complementarity of the start is then
    set by the problem rather than by the unit shift of ECOS and of
    :func:`.ipm.cold_start`, whose larger start cost about 0.8 iteration on
    the cold 6-cup set.

    The start's residuals are known in closed form: with ``A P = I`` and
    ``x = P b + dx e``, ``s = c - A^T y + ds e``, ``tau = kappa = 1``, they are
    ``rp = A x - b = dx A e`` and ``rd = A^T y + s - c = ds e``, to rounding. They
    are set here, without a pass over the lane (about a third of a microsecond,
    the cost of loading it). They only steer the first iteration: the lane's
    termination test waits for residuals computed from its iterate (``res.code``
    is set to go on), so every answer is still certified by the residual pass.
    """
    g = steps.geo[t]
    A_all, P_all, b_all = steps.A, steps.P, steps.b
    s0, Ae = start
    n = 1 + 3 * K
    A, b, x, s, y = lanes.A, lanes.b, lanes.x, lanes.s, lanes.y
    m = steps.m[g]
    by = 0.0
    for r in range(6):
        b[U(r * L + l)] = b_all[t, r]
        lanes.pad[U(r * L + l)] = 0.0 if r < m else 1.0
        y[U(r * L + l)] = steps.yhat[g, r]
        by += b_all[t, r] * steps.yhat[g, r]
        for j in range(n):
            A[U((j * 6 + r) * L + l)] = A_all[g, r, j]
    for j in range(n):
        t2 = 0.0
        for r in range(6):
            t2 += P_all[g, j, r] * b[U(r * L + l)]
        x[U(j * L + l)] = t2
        s[U(j * L + l)] = s0[g, j]
    shift_x = shift_lane(x, l, K, START_MARGIN)
    shift_s = shift_lane(s, l, K, START_MARGIN)
    xs = 0.0
    for j in range(n):
        xs += x[U(j * L + l)] * s[U(j * L + l)]
    dx = 0.5 * xs / e_dot(s, l, K)
    ds = 0.5 * xs / e_dot(x, l, K)
    add_e(x, l, K, dx)
    add_e(s, l, K, ds)
    lanes.tau[l] = 1.0
    lanes.kap[l] = 1.0
    lanes.iters[l] = 0
    lanes.problem[l] = t
    # The residuals of the start (see above).
    for r in range(6):
        res.rp[U(r * L + l)] = (shift_x + dx) * Ae[g, r]
    for j in range(n):
        res.rd[U(j * L + l)] = 0.0
    add_e(res.rd, l, K, shift_s + ds)
    xs = 0.0
    for j in range(n):
        xs += x[U(j * L + l)] * s[U(j * L + l)]
    res.mu[U(l)] = (xs + 1.0) / (K + 2.0)
    res.rg[U(l)] = x[U(0 * L + l)] - by + 1.0
    res.code[U(l)] = -1


@nb.njit(**KERNEL)
def store_lane(lanes, l, code, out):
    """Write lane ``l``'s result (de-homogenised, or the normalised certificate) and free it."""
    X, Y, status, iters = out.X, out.Y, out.status, out.iters
    t = lanes.problem[l]
    n = X.shape[1]
    status[t] = code
    iters[t] = lanes.iters[l]
    if code == INFEASIBLE:
        by = 0.0
        for r in range(6):
            by += lanes.b[U(r * L + l)] * lanes.y[U(r * L + l)]
        for j in range(n):
            X[t, j] = lanes.x[U(j * L + l)]
        for r in range(6):
            Y[t, r] = lanes.y[U(r * L + l)] / by
    else:
        tl = lanes.tau[l]
        for j in range(n):
            X[t, j] = lanes.x[U(j * L + l)] / tl
        for r in range(6):
            Y[t, r] = lanes.y[U(r * L + l)] / tl
    lanes.problem[l] = -1


@nb.njit(**KERNEL)
def direction(lanes, K, sc, res, wk, col, d, dual_row):
    """Predictor or corrector direction ``d``, unrefined.

    The predictor only sets the centring ``sigma`` and the second-order term
    of the corrector. The corrector is not refined either: from the start of
    :func:`load_lane`, one step of iterative refinement on the reduced KKT
    system kept the iterations (8.6 on the cold 6-cup set, 9.7 on the
    10^4-problem agreement set) and cost a KKT residual and a fifth solve per
    iteration; without it the QR kernel redid 5 of those 10^4 problems instead
    of 1. Every answer is still accepted only by the termination tests of
    :func:`status_codes` (the same 1e-10 tests as :mod:`.ipm`), or redone by
    the QR kernel.

    The step to the boundary is taken in the scaled space (see
    :func:`.lane_algebra.scaled_step`), from ``W dx`` and ``W^-1 ds``. The
    reduced system holds ``-W^2 dx + A^T dy = r1 + c dtau`` with
    ``r1 = -eta rd - W q``, so the slack direction of the dual row,
    ``ds = -eta rd - A^T dy + c dtau``, is ``W (q - W dx)`` up to rounding:
    the linearised complementarity ``W dx + W^-1 ds = q``. The predictor,
    whose slack direction enters only the step and the corrector's
    second-order term, takes ``W^-1 ds = q - W dx`` (no pass over ``A``);
    the corrector (``dual_row``), whose ``ds`` moves the iterate, takes it
    from the dual row, which the update then keeps exact to rounding: from
    the complementarity row instead, the dual residual lagged and the QR
    kernel redid 18 of the 10^4 agreement problems instead of 4. The
    predictor also solves the ``dtau`` column ``col`` and its Schur
    complement (same factorisation: :func:`.lane_algebra.column_solve`).
    """
    n = 1 + 3 * K
    L = LANES
    r1, r2, r3, eta = wk.r1, wk.r2, wk.r3, wk.eta
    # Computed flags, not the literals True and False: numba compiles a kernel once per literal it is
    # given (direction, with the whole solve inlined, twice).
    forward = dual_row != dual_row
    apply_W(wk.q, wk.g, K, sc, forward)
    for j in range(n):
        for l in range(L):
            r1[U(j * L + l)] = -eta[l] * res.rd[U(j * L + l)] - wk.g[U(j * L + l)]
    for l in range(L):
        for r in range(6):
            r2[U(r * L + l)] = -eta[l] * res.rp[U(r * L + l)]
        r3[l] = -eta[l] * res.rg[l] - wk.rk[l] / lanes.tau[l]
    kkt_solve(lanes, K, sc, col, wk.den, r1, r2, r3, d, wk.g, wk.kt, wk.gc, not dual_row)
    # W^-1 ds from the dual row (corrector) or from W dx + W^-1 ds = q (predictor),
    # the step to the boundary in the scaled space.
    Wdx, Wids = wk.Wdx, wk.Wids
    apply_W(d.dx, Wdx, K, sc, forward)
    if dual_row:
        A, ds = lanes.A, wk.ds
        for j in range(n):
            for l in range(L):
                t = -eta[l] * res.rd[U(j * L + l)]
                for r in range(6):
                    t -= A[U((j * 6 + r) * L + l)] * d.dy[U(r * L + l)]
                ds[U(j * L + l)] = t
        for l in range(L):
            ds[U(0 * L + l)] += d.dtau[l]
        apply_W(ds, Wids, K, sc, dual_row)  # True here
    else:
        for j in range(n):
            for l in range(L):
                Wids[U(j * L + l)] = wk.q[U(j * L + l)] - Wdx[U(j * L + l)]
    for l in range(L):
        wk.dkap[l] = (wk.rk[l] - lanes.kap[l] * d.dtau[l]) / lanes.tau[l]
    scaled_step(sc, Wdx, Wids, K, wk.step)
    for l in range(L):
        a, tl, kl = wk.step[l], lanes.tau[l], lanes.kap[l]  # loaded unconditionally: no masked loads
        a = smaller(a, -tl / d.dtau[l]) if d.dtau[l] < 0.0 else a
        a = smaller(a, -kl / wk.dkap[l]) if wk.dkap[l] < 0.0 else a
        wk.step[l] = a + 0.0  # a >= 0: exact, and an unconditional store (see .minmax.running_max)


@nb.njit(**KERNEL)
def iterate(lanes, K, sc, res, dirs, wk):
    """One Mehrotra predictor-corrector iteration of every lane (idle lanes do not move).

    Each lane takes the fraction ``STEP_MIN + (STEP_MAX - STEP_MIN) a`` of its step to the boundary,
    ``a`` its predictor's step (:data:`.constants.STEP_MIN`): close to the whole step where the
    predictor went far, a tenth short of it where the boundary held the predictor back; and it
    centres by ``sigma = (1 - a)^2`` (:data:`.constants.CENTRING_POWER`). Against a fixed 0.99 and
    the cube: 8.63 -> 7.33 iterations on the cold 6-cup set, 9.66 -> 8.74 on the 10^4-problem
    agreement set.
    """
    n = 1 + 3 * K
    L = LANES
    col, d = dirs
    lam, q = sc.lam, wk.q
    for l in range(L):
        lanes.iters[l] += 1
        wk.kt[l] = lanes.kap[l] / lanes.tau[l]
    nt_scaling(lanes.x, lanes.s, K, sc)
    factor_normal(lanes, K, sc)
    # Predictor.
    for j in range(n):
        for l in range(L):
            q[U(j * L + l)] = -lam[U(j * L + l)]
    for l in range(L):
        wk.eta[l] = 1.0
        wk.rk[l] = -lanes.tau[l] * lanes.kap[l]
    # With the dtau column: -W^2 dx1 + A^T dy1 = c, A dx1 = b.
    corrector = K >= 0  # True, computed (see direction)
    direction(lanes, K, sc, res, wk, col, d, not corrector)
    for l in range(L):
        a = smaller(1.0, wk.step[l])
        wk.sigma[l] = (1.0 - a) ** CENTRING_POWER
        wk.fraction[l] = STEP_MIN + (STEP_MAX - STEP_MIN) * a
    # Mehrotra corrector: q = lam \ (-lam o lam + sigma mu e - (W dx_a) o (W^-1 ds_a)).
    mu, sigma, Wd = res.mu, wk.sigma, wk.Wdx
    for l in range(L):
        wk.eta[l] = 1.0 - sigma[l]
        l0 = lam[U(0 * L + l)]
        u0 = Wd[U(0 * L + l)]
        q[U(0 * L + l)] = (-l0 * l0 + sigma[l] * mu[l] - u0 * (-l0 - u0)) / l0
        wk.rk[l] = -lanes.tau[l] * lanes.kap[l] + sigma[l] * mu[l] - d.dtau[l] * wk.dkap[l]
    for k in range(K):
        i = 1 + 3 * k
        for l in range(L):
            l0, l1, l2 = lam[U(i * L + l)], lam[U((i + 1) * L + l)], lam[U((i + 2) * L + l)]
            u0, u1, u2 = Wd[U(i * L + l)], Wd[U((i + 1) * L + l)], Wd[U((i + 2) * L + l)]
            g0, g1, g2 = -l0 - u0, -l1 - u1, -l2 - u2
            c0 = -(l0 * l0 + l1 * l1 + l2 * l2) + sigma[l] * mu[l] - (u0 * g0 + u1 * g1 + u2 * g2)
            c1 = -2.0 * l0 * l1 - (u0 * g1 + g0 * u1)
            c2 = -2.0 * l0 * l2 - (u0 * g2 + g0 * u2)
            f = sc.lni[U((k + 1) * L + l)]  # 1 / sqrt(det lam)
            q0 = (l0 * c0 - l1 * c1 - l2 * c2) * (f * f)
            q[U(i * L + l)] = q0
            il0 = 1.0 / l0
            q[U((i + 1) * L + l)] = (c1 - q0 * l1) * il0
            q[U((i + 2) * L + l)] = (c2 - q0 * l2) * il0
    direction(lanes, K, sc, res, wk, col, d, corrector)
    for l in range(L):
        a = smaller(1.0, wk.fraction[l] * wk.step[l])
        wk.step[l] = a if lanes.problem[l] >= 0 else 0.0
    x, s, y, ds = lanes.x, lanes.s, lanes.y, wk.ds
    for j in range(n):
        for l in range(L):
            x[U(j * L + l)] += wk.step[l] * d.dx[U(j * L + l)]
            s[U(j * L + l)] += wk.step[l] * ds[U(j * L + l)]
    for l in range(L):
        a = wk.step[l]
        for r in range(6):
            y[U(r * L + l)] += a * d.dy[U(r * L + l)]
        lanes.tau[l] += a * d.dtau[l]
        lanes.kap[l] += a * wk.dkap[l]


@nb.njit(**JIT)
def solve_lanes(lanes, sc, res, dirs, wk, K, steps, todo, out):
    """Solve problems ``todo`` in lock-step; ``status`` is ``FALLBACK`` where the QR kernel must redo one."""
    L = LANES
    nxt = 0
    start = start_points(steps, K)
    while True:
        residuals(lanes, K, res)
        busy = 0
        for l in range(L):
            while True:
                if lanes.problem[l] < 0:
                    if nxt >= len(todo):
                        break
                    t = todo[nxt]
                    nxt += 1
                    load_lane(lanes, l, t, K, steps, start, res)
                code = res.code[l]
                if code == -1:
                    busy += 1
                    break
                store_lane(lanes, l, code, out)
        if busy == 0:
            return
        iterate(lanes, K, sc, res, dirs, wk)
        for l in range(L):
            if lanes.problem[l] >= 0 and not (sc.ok[l] and wk.step[l] > 1e-12):
                store_lane(lanes, l, FALLBACK, out)



@nb.njit(**JIT)
def solve_cold(ws, K, steps, todo, out, redone):
    """Solve steps ``todo`` cold: lock-step Cholesky lanes, the QR kernel where a lane gave up.

    ``ws`` is :func:`.lane_state.lane_workspace`'s tuple; ``redone[t]`` is set
    where the QR kernel solved step ``t`` again.
    """
    lanes, sc, res, dirs, wk = ws
    solve_lanes(lanes, sc, res, dirs, wk, K, steps, todo, out)
    X, Y, status, iters = out.X, out.Y, out.status, out.iters
    n = 1 + 3 * K
    w = ipm_work(K)
    x = np.empty(n)
    s = np.empty(n)
    y = np.zeros(6)
    for t in todo:
        if status[t] != FALLBACK:
            continue
        redone[t] = True
        g = steps.geo[t]
        st, it = ipm_solve(steps.A[g], steps.m[g], steps.b[t], steps.P[g], steps.shat[g], steps.yhat[g], K, x, y, s, w,
                           K != K)  # the QR kernel (False, computed: see .lockstep.direction)
        status[t] = st
        iters[t] += it
        for j in range(n):
            X[t, j] = x[j]
        for r in range(6):
            Y[t, r] = y[r]
