"""The per-step scalings around the kernels, compiled (numba): wrench normalisation in, forces and flags out.

A trajectory's steps are each a few dozen floating-point operations on either
side of the solve: the reduced wrench is normalised (``||b|| = 1``) and
presolved (zero wrench, wrench outside the range of a rank-deficient ``A``)
before it, and the forces are unscaled and classified (friction limit, zero
normal force) after it. Written as NumPy expressions these were about twenty
array passes and temporaries per call, as long as the solve itself for a
thousand steps; here they are one loop each.

The operations are NumPy's own, in the same order, and compiled without
floating-point contraction (no fused multiply-add): the values are the very
bits the NumPy expressions gave (``row_norms``' sum of squares left to right,
``np.maximum``'s treatment of signed zeros, ``classify_contacts``' comparisons).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .constants import CONSISTENCY_RTOL, INCONSISTENT, MAX_ITERATIONS, NUMERICAL, OPTIMAL, OPTIMAL_INACC, ZERO

#: As :data:`.constants.JIT` but without ``fastmath``: bit for bit NumPy's arithmetic.
EXACT = dict(cache=True, error_model="numpy", nogil=True)


@nb.njit(**EXACT)
def _np_maximum(a, b):
    """``np.maximum(a, b)`` for scalars: ``a`` where ``a > b`` or ``a`` is NaN, else ``b`` (so ``max(-0, 0) = 0``)."""
    return a if (a > b or a != a) else b


@nb.njit(**EXACT)
def normalise_wrenches(coords, W, m, geo):
    """Reduced wrench ``b`` (unit norm), its norm and the presolve status of every step.

    ``coords[t] = W[t] @ U_g`` are step ``t``'s coordinates in its grasp's
    orthonormal basis (grasp ``geo[t]`` of rank ``m[g]``): the first ``m[g]``
    are the reduced wrench, the others must vanish (a wrench the cups cannot
    produce, ``INCONSISTENT``); a zero wrench is ``ZERO``; -1: to solve.

    Returns
    -------
    b : (N, 6) array, bnorm : (N,) array, pre : (N,) int array
    """
    N = coords.shape[0]
    b = np.zeros((N, 6))
    bnorm = np.empty(N)
    pre = np.full(N, -1, dtype=np.int64)
    for t in range(N):
        mg = m[geo[t]]
        kept = 0.0
        out = 0.0
        wn = 0.0
        for c in range(6):
            v = coords[t, c]
            # Squares summed from c = 0, a zero for every coordinate outside the set (as NumPy's where).
            if c < mg:
                kept = kept + v * v
                out = out + 0.0 * 0.0
            else:
                kept = kept + 0.0 * 0.0
                out = out + v * v
            wn = wn + W[t, c] * W[t, c]
        bn = math.sqrt(kept)
        bnorm[t] = bn
        wnorm = math.sqrt(wn)
        if wnorm == 0.0:
            pre[t] = ZERO
        if math.sqrt(out) > CONSISTENCY_RTOL * _np_maximum(wnorm, 1e-300):
            pre[t] = INCONSISTENT
        safe = bn if bn > 0 else 1.0
        for c in range(mg):
            b[t, c] = coords[t, c] / safe
    return b, bnorm, pre


@nb.njit(**EXACT)
def unscale_forces(X, status, bnorm, mu_step, rtol):
    """Forces in newtons and the contact flags of every step, from the kernels' normalised solutions.

    ``X[t]`` solves step ``t`` scaled to ``||b|| = 1`` with the friction folded
    into the normal force (``z_{3k+1} = mu Fn_k``): the forces are
    ``bnorm[t] X[t]``, ``Fn_k = z_{3k+1} / mu``. NaN where the step is not
    feasible, zero for a zero wrench; the MVF is ``max(z_0, 0)``, ``inf``
    where infeasible. The flags are those of
    :func:`polypus.mvf.problem.classify_contacts` with ``rtol``.

    Returns
    -------
    mvf : (N,), feasible : (N,) bool, normal : (N, K), tangential : (N, K, 2),
    at_limit, at_zero : (N, K) bool,
    failed : int
        The steps no kernel certified (``MAX_ITERATIONS``, ``NUMERICAL``), for Clarabel to solve again.
    """
    N = X.shape[0]
    K = (X.shape[1] - 1) // 3
    mvf = np.empty(N)
    feasible = np.empty(N, dtype=np.bool_)
    normal = np.empty((N, K))
    tangential = np.empty((N, K, 2))
    at_limit = np.empty((N, K), dtype=np.bool_)
    at_zero = np.empty((N, K), dtype=np.bool_)
    failed = 0
    for t in range(N):
        st = status[t]
        ok = st == OPTIMAL or st == OPTIMAL_INACC or st == ZERO
        failed += st == MAX_ITERATIONS or st == NUMERICAL
        feasible[t] = ok
        bn = bnorm[t]
        mu = mu_step[t]
        fill = 0.0 if st == ZERO else np.nan
        mvf[t] = (_np_maximum(X[t, 0] * bn, 0.0) if st != ZERO else 0.0) if ok else np.inf
        v = mvf[t]
        scale = rtol * _np_maximum(1.0, v if np.isfinite(v) else 1.0)
        for k in range(K):
            i = 1 + 3 * k
            if ok and st != ZERO:
                fn = (X[t, i] * bn) / mu
                tu = X[t, i + 1] * bn
                tv = X[t, i + 2] * bn
            else:
                fn = fill
                tu = fill
                tv = fill
            normal[t, k] = fn
            tangential[t, k, 0] = tu
            tangential[t, k, 1] = tv
            zero = fn <= scale
            at_zero[t, k] = zero
            at_limit[t, k] = (not zero) and (mu * fn - math.sqrt(tu * tu + tv * tv) <= scale)
    return mvf, feasible, normal, tangential, at_limit, at_zero, failed
