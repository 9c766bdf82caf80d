"""Trajectory driver (numba): a contiguous chunk of steps with one workspace (chunks run in parallel threads).

Each step of a chunk tries, in order: the active-set continuation (one
product with the previous factorisation, :mod:`.continuation`; a run of
such steps is solved in blocks, many steps at a time), the warm
path (active-set Newton from the previous solution, :mod:`.warm`), the
interior-point method (:mod:`.ipm`). Every accepted answer is certified.
``path[t]`` records which one solved step ``t``: ``CONTINUED``, ``WARM``,
``IPM``, or ``QR_REDONE`` where the interior-point method's Cholesky path
handed the step to its QR kernel (-1: presolved).

A driver has the kernels it calls compiled into it, and numba would check
a kernel's own file only: :mod:`polypus.numba_cache` files every kernel of
this package under a digest of all its sources, so that after a change to
:mod:`.ipm`, :mod:`.warm`, :mod:`.continuation` or their helpers the drivers
are compiled again rather than loaded with the old code.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .constants import FALLBACK, JIT, KERNEL, OPTIMAL, OPTIMAL_INACC
from .continuation import continuation_operator, continue_run, refine_step, run_work
from .ipm import ipm_solve, ipm_work
from .active_set import CLASSIFY_RTOL, CLASSIFY_RTOL_LOOSE, classify, warm_work
from .warm import warm_step

#: How a step was solved (``path``).
IPM, WARM, QR_REDONE, CONTINUED = 0, 1, 2, 3


@nb.njit(**KERNEL)
def _store(t, n, x, y, X, Y):
    for j in range(n):
        X[t, j] = x[j]
    for r in range(6):
        Y[t, r] = y[r]


@nb.njit(**KERNEL)
def _accept(t, n, x, y, xp, yp, way, X, Y, status, iters, path):
    """Step ``t`` solved by ``way`` (certified): its answer stored, and kept as the next step's start.

    Called, not inlined, and without reference counting: inlined into the driver, its accesses
    to the result arrays were counted atomically at every step (perf: a tenth of the trajectory's time).
    """
    for j in range(n):
        xp[j] = x[j]
    for r in range(6):
        yp[r] = y[r]
    status[t] = OPTIMAL
    iters[t] = 0
    path[t] = way
    _store(t, n, x, y, X, Y)


@nb.njit(**JIT)
def solve_chunk(steps, K, warm, start, stop, out):
    """Solve steps ``start:stop`` in sequence with one workspace.

    With ``warm``, each step first tries the continuation and the certified
    warm start from the previous step's solution (same grasp), then the
    interior-point method's Cholesky path, then its QR kernel; without, every
    step goes to the QR kernel alone (the benchmark's baseline). ``steps``:
    :class:`.records.Steps`; ``out``: :class:`.records.Results`.
    """
    A_all, m_all, geo, b, bnorm, skip = steps.A, steps.m, steps.geo, steps.b, steps.bnorm, steps.skip
    X, Y, status, iters, path = out
    n = 1 + 3 * K
    w = ipm_work(K)
    ww = warm_work(K)
    cls, xp, yp = ww.cls, ww.x_prev, ww.y_prev
    G, ax, xt = ww.G, ww.ax, ww.x_try
    x = np.empty(n)
    s = np.empty(n)
    y = np.zeros(6)
    rw = run_work(K)
    # Initial values computed, not literal: a literal False or 0 passed on to
    # a kernel makes numba compile that kernel a second time for the literal.
    unset = warm != warm
    # Along a trajectory the Cholesky path first; without warm starts (the benchmark's QR baseline) the QR alone.
    cholesky = warm
    have = unset  # a previous solution of this grasp to start from
    fvact = unset
    fvact2 = unset
    loose = unset
    rows = start - start  # active rows of the reusable factorisation (0: none)
    prev_g = -1
    prev_bn = 1.0
    cur_g = geo[start] if stop > start else 0
    m = m_all[cur_g]
    A = A_all[cur_g]
    t = start
    while t < stop:
        if skip[t]:
            have = False
            t += 1
            continue
        g = geo[t]
        if g != cur_g:  # a view per grasp, not per step (each costs two atomic reference counts)
            cur_g = g
            m = m_all[g]
            A = A_all[g]
        if have and g == prev_g:
            # y is the previous step's: only the forces change
            if rows > 0:  # the continuation, as far as its steps are certified
                done, missed = continue_run(A, m, b, bnorm, geo, skip, g, K, t, stop, prev_bn, xp, ax, y, G, rw,
                                            CONTINUED, X, Y, status, iters, path)
                if done > t:
                    prev_bn = bnorm[done - 1]
                t = done
                # The step that ended the run: one whose certificate failed goes on to the other tries; a
                # presolved step, another grasp or the end is looked at afresh.
                if not missed:
                    continue
            f = prev_bn / bnorm[t]
            for j in range(n):
                xp[j] *= f
                x[j] = xp[j]
            if rows > 0 and refine_step(A, m, b[t], K, cls, fvact, x, y, rows, ww):
                _accept(t, n, xt, y, xp, yp, CONTINUED, X, Y, status, iters, path)
                prev_bn = bnorm[t]
                t += 1
                continue
            for r in range(6):
                y[r] = yp[r]
            rows = warm_step(A, m, b[t], K, cls, fvact, x, y, s, ww)
            if rows < 0 and loose:
                # Second try: weakly active cups (tiny force, tiny slack margin) detached.
                for j in range(n):
                    x[j] = xp[j]
                for r in range(6):
                    y[r] = yp[r]
                for k in range(K):
                    cls[k] = ww.cls_loose[k]
                rows = warm_step(A, m, b[t], K, cls, fvact2, x, y, s, ww)
                fvact = fvact2
                loose = False
            hit = rows >= 0
            rows = max(rows, 0)
            if hit:
                if rows > 0:
                    continuation_operator(A, m, K, cls, fvact, x, y, rows, ww)
                _accept(t, n, x, y, xp, yp, WARM, X, Y, status, iters, path)
                prev_bn = bnorm[t]
                t += 1
                continue
        # The Cholesky path first, the QR kernel where it cannot finish (see .ipm).
        st, it = ipm_solve(A, m, b[t], steps.P[g], steps.shat[g], steps.yhat[g], K, x, y, s, w, cholesky)
        path[t] = IPM
        if st == FALLBACK:
            st, it2 = ipm_solve(A, m, b[t], steps.P[g], steps.shat[g], steps.yhat[g], K, x, y, s, w, not cholesky)
            it += it2
            path[t] = QR_REDONE
        status[t] = st
        iters[t] = it
        rows = 0
        _store(t, n, x, y, X, Y)
        have = warm and (st == OPTIMAL or st == OPTIMAL_INACC)
        if have:
            fvact = classify(A, m, K, x, y, cls, CLASSIFY_RTOL)
            fvact2 = classify(A, m, K, x, y, ww.cls_loose, CLASSIFY_RTOL_LOOSE)
            loose = fvact2 != fvact
            for k in range(K):
                loose = loose or ww.cls_loose[k] != cls[k]
            for j in range(n):
                xp[j] = x[j]
            for r in range(6):
                yp[r] = y[r]
            prev_g = g
            prev_bn = bnorm[t]
        t += 1
