"""Cone algebra (numba): the R+ block at index 0, Lorentz blocks at 1 + 3k.

Nesterov-Todd scaling, its application and inverse, the Jordan-product
division and the largest step inside the cone.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .constants import KERNEL


@nb.njit(**KERNEL)
def _soc_margin(a0, a1, a2):
    """``a0 - ||(a1, a2)||``: >= 0 inside the Lorentz cone."""
    return a0 - math.sqrt(a1 * a1 + a2 * a2)


@nb.njit(**KERNEL)
def _max_step(x, dx, K):
    """Largest ``alpha`` with ``x + alpha dx`` in the cone (``x`` interior)."""
    amax = np.inf
    if dx[0] < 0.0:
        amax = -x[0] / dx[0]
    for k in range(K):
        i = 1 + 3 * k
        x0, x1, x2 = x[i], x[i + 1], x[i + 2]
        d0, d1, d2 = dx[i], dx[i + 1], dx[i + 2]
        # det(x + a dx) = qa a^2 + qb a + qc, first positive root is the exit.
        nx = math.sqrt(x1 * x1 + x2 * x2)
        qc = (x0 - nx) * (x0 + nx)
        qa = d0 * d0 - d1 * d1 - d2 * d2
        qb = 2.0 * (x0 * d0 - x1 * d1 - x2 * d2)
        a = np.inf
        if qa == 0.0:
            if qb < 0.0:
                a = -qc / qb
        else:
            disc = qb * qb - 4.0 * qa * qc
            if disc >= 0.0:
                sq = math.sqrt(disc)
                qq = -0.5 * (qb + sq) if qb >= 0.0 else -0.5 * (qb - sq)
                r1 = qq / qa
                r2 = qc / qq if qq != 0.0 else np.inf
                if r1 > 0.0:
                    a = r1
                if r2 > 0.0 and r2 < a:
                    a = r2
        # The x0 component must stay positive too (guards the -L branch).
        if d0 < 0.0:
            a0 = -x0 / d0
            if a0 < a:
                a = a0
        if a < amax:
            amax = a
    return amax


@nb.njit(**KERNEL)
def _nt_scaling(x, s, K, wv, vv, et, lam):
    """Nesterov-Todd scaling ``W`` (``W^2 x = s``) and ``lam = W x``.

    For a Lorentz block ``W = et (2 v v^T - J)`` with ``v = w^{1/2}``, ``w`` the
    normalised scaling point (``det w = 1``), ``W^2 = et^2 (2 w w^T - J)``.
    Returns False if an iterate left the cone interior.
    """
    if not (x[0] > 0.0 and s[0] > 0.0):
        return False
    et[0] = math.sqrt(s[0] / x[0])
    lam[0] = math.sqrt(x[0] * s[0])
    for k in range(K):
        i = 1 + 3 * k
        a0, a1, a2 = x[i], x[i + 1], x[i + 2]
        b0, b1, b2 = s[i], s[i + 1], s[i + 2]
        na = math.sqrt(a1 * a1 + a2 * a2)
        nb_ = math.sqrt(b1 * b1 + b2 * b2)
        detx = (a0 - na) * (a0 + na)
        dets = (b0 - nb_) * (b0 + nb_)
        if not (detx > 0.0 and dets > 0.0 and a0 > 0.0 and b0 > 0.0):
            return False
        sx = math.sqrt(detx)
        ss = math.sqrt(dets)
        xb0, xb1, xb2 = a0 / sx, a1 / sx, a2 / sx
        sb0, sb1, sb2 = b0 / ss, b1 / ss, b2 / ss
        gam = math.sqrt(0.5 * (1.0 + xb0 * sb0 + xb1 * sb1 + xb2 * sb2))
        w0 = (sb0 + xb0) / (2.0 * gam)
        w1 = (sb1 - xb1) / (2.0 * gam)
        w2 = (sb2 - xb2) / (2.0 * gam)
        wv[k, 0], wv[k, 1], wv[k, 2] = w0, w1, w2
        cv = 1.0 / math.sqrt(2.0 * (w0 + 1.0))
        v0, v1, v2 = (w0 + 1.0) * cv, w1 * cv, w2 * cv
        vv[k, 0], vv[k, 1], vv[k, 2] = v0, v1, v2
        e = math.sqrt(ss / sx)
        et[k + 1] = e
        vx = v0 * a0 + v1 * a1 + v2 * a2
        lam[i] = e * (2.0 * v0 * vx - a0)
        lam[i + 1] = e * (2.0 * v1 * vx + a1)
        lam[i + 2] = e * (2.0 * v2 * vx + a2)
    return True


@nb.njit(**KERNEL)
def _apply_W(u, out, K, vv, et):
    """``out = W u``."""
    out[0] = et[0] * u[0]
    for k in range(K):
        i = 1 + 3 * k
        e = et[k + 1]
        v0, v1, v2 = vv[k, 0], vv[k, 1], vv[k, 2]
        vu = v0 * u[i] + v1 * u[i + 1] + v2 * u[i + 2]
        out[i] = e * (2.0 * v0 * vu - u[i])
        out[i + 1] = e * (2.0 * v1 * vu + u[i + 1])
        out[i + 2] = e * (2.0 * v2 * vu + u[i + 2])


@nb.njit(**KERNEL)
def _lam_div(lam, r, out, K):
    """``out = lam \\ r``: the ``q`` with ``lam o q = r`` (Jordan product)."""
    out[0] = r[0] / lam[0]
    for k in range(K):
        i = 1 + 3 * k
        l0, l1, l2 = lam[i], lam[i + 1], lam[i + 2]
        nl = math.sqrt(l1 * l1 + l2 * l2)
        det = (l0 - nl) * (l0 + nl)
        q0 = (l0 * r[i] - l1 * r[i + 1] - l2 * r[i + 2]) / det
        out[i] = q0
        out[i + 1] = (r[i + 1] - q0 * l1) / l0
        out[i + 2] = (r[i + 2] - q0 * l2) / l0


@nb.njit(**KERNEL)
def _apply_Winv(u, out, K, vv, et):
    """``out = W^{-1} u`` with ``W^{-1} = (2 Jv (Jv)^T - J) / et``."""
    out[0] = u[0] / et[0]
    for k in range(K):
        i = 1 + 3 * k
        f = 1.0 / et[k + 1]
        j0, j1, j2 = vv[k, 0], -vv[k, 1], -vv[k, 2]
        ju = j0 * u[i] + j1 * u[i + 1] + j2 * u[i + 2]
        out[i] = f * (2.0 * j0 * ju - u[i])
        out[i + 1] = f * (2.0 * j1 * ju + u[i + 1])
        out[i + 2] = f * (2.0 * j2 * ju + u[i + 2])
