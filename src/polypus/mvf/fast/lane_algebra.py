"""Linear algebra of the lock-step interior-point method: many problems, lanes innermost (numba).

The same homogeneous self-dual method as the single-problem kernel, but
``L`` problems (lanes) of the same cup count advance in lock-step and every
hot loop runs over the lanes innermost, so that the compiler vectorises
across problems (SIMD). Arrays are flat, entry ``(row, l)`` at
``U(row * L + l)`` (see :data:`.lane_state.U`: a compile-time lane stride and
an unsigned index let LLVM's loop vectoriser prove the accesses independent).

The Newton systems are solved through the normal equations
``M = A W^-2 A^T = B B^T`` with ``B = W^-1 A^T`` (formed from ``B``, never from
``W^-2``) and a Cholesky factorisation of the 6 x 6 ``M`` per lane (no
iterative refinement, unlike the single-problem kernel: see
:func:`.lockstep.direction`). A lane whose Cholesky pivot collapses, whose iterate
leaves the cone or which runs out of iterations is handed back marked
``FALLBACK``; the caller re-solves it with the QR kernel. The step to the
boundary is found in the scaled space, where ``x`` and ``s`` share the
point ``lam`` (:func:`scaled_step`). A finished lane is
refilled with the next problem at once, so lanes never idle while problems
remain.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .constants import CHOL_RTOL, KERNEL
from .lane_state import LANES, U
from .minmax import larger, running_max

L = LANES


# ----------------------------------------------------------------------------
# Cone operations, one cone per loop body, lanes innermost
# ----------------------------------------------------------------------------


@nb.njit(**KERNEL)
def scaled_step(sc, du, dw, K, out):
    """``out[l]``: largest ``a`` with ``lam + a du`` and ``lam + a dw`` both in the cones, every lane.

    In the scaled space ``x + a dx`` is in the cone exactly when ``lam + a W dx``
    is (``W`` maps the cone onto itself), and ``s + a ds`` exactly when
    ``lam + a W^-1 ds`` is, so both steps share the base point ``lam`` (ECOS's
    line search, Domahidi, Chu and Boyd 2013). With ``lb = lam / ln``,
    ``ln = sqrt(det lam)``, the Lorentz boost ``T`` that takes ``lb`` to ``e``
    keeps the cone, ``T d = (lb^T J d, d_1: - (lb^T J d + d_0) / (lb_0 + 1) lb_1:)``,
    and ``e + a T d / ln`` is in the cone while ``a (||rho_1:|| - rho_0) <= 1``,
    ``rho = T d / ln``. The largest inverse step over the cones, then one
    division per lane: one square root per cone and direction, where the
    roots of the quadratic ``det(x + a dx) = 0`` cost two square roots and
    three divisions (``lb``, ``1 / ln`` and ``1 / (lb_0 + 1)`` come from
    :func:`nt_scaling`).
    """
    L = LANES
    lb, lni, lc = sc.lb, sc.lni, sc.lc
    for l in range(L):
        f = lni[U(0 * L + l)]
        out[l] = larger(larger(-du[U(0 * L + l)] * f, -dw[U(0 * L + l)] * f), 0.0)
    for k in range(K):
        i = 1 + 3 * k
        for l in range(L):
            f = lni[U((k + 1) * L + l)]
            c = lc[U(k * L + l)]
            b0, b1, b2 = lb[U(i * L + l)], lb[U((i + 1) * L + l)], lb[U((i + 2) * L + l)]
            d0, d1, d2 = du[U(i * L + l)], du[U((i + 1) * L + l)], du[U((i + 2) * L + l)]
            t = b0 * d0 - b1 * d1 - b2 * d2
            w = (t + d0) * c
            r1, r2 = d1 - w * b1, d2 - w * b2
            su = (math.sqrt(r1 * r1 + r2 * r2) - t) * f
            d0, d1, d2 = dw[U(i * L + l)], dw[U((i + 1) * L + l)], dw[U((i + 2) * L + l)]
            t = b0 * d0 - b1 * d1 - b2 * d2
            w = (t + d0) * c
            r1, r2 = d1 - w * b1, d2 - w * b2
            sw = (math.sqrt(r1 * r1 + r2 * r2) - t) * f
            out[l] = running_max(out[l], larger(su, sw))
    for l in range(L):
        out[l] = 1.0 / out[l] if out[l] > 0.0 else np.inf


@nb.njit(**KERNEL)
def nt_scaling(x, s, K, sc):
    """Nesterov-Todd scaling of every lane (see the single-problem kernel); ``sc.ok`` false on failure."""
    L = LANES
    v, e, ei, lam, ok = sc.v, sc.e, sc.ei, sc.lam, sc.ok
    lb, lni, lc = sc.lb, sc.lni, sc.lc
    for l in range(L):
        x0 = x[U(0 * L + l)]
        s0 = s[U(0 * L + l)]
        ok[l] = x0 > 0.0 and s0 > 0.0
        l0 = math.sqrt(x0 * s0)
        il = 1.0 / l0
        e[U(0 * L + l)] = s0 * il  # sqrt(s0 / x0)
        ei[U(0 * L + l)] = x0 * il
        lam[U(0 * L + l)] = l0
        lni[U(0 * L + l)] = il
    for k in range(K):
        i = 1 + 3 * k
        for l in range(L):
            a0, a1, a2 = x[U(i * L + l)], x[U((i + 1) * L + l)], x[U((i + 2) * L + l)]
            b0, b1, b2 = s[U(i * L + l)], s[U((i + 1) * L + l)], s[U((i + 2) * L + l)]
            # det = u0^2 - |u1:|^2: the same relative error, about eps u0^2 / det, as
            # (u0 - |u1:|)(u0 + |u1:|), without its two square roots (this loop is bound by
            # square roots: 0.84x its time). The QR kernel's scaling (cones.py) keeps the product.
            detx = a0 * a0 - (a1 * a1 + a2 * a2)
            dets = b0 * b0 - (b1 * b1 + b2 * b2)
            ok[l] = ok[l] and detx > 0.0 and dets > 0.0 and a0 > 0.0 and b0 > 0.0
            # One division and one square root give 1 / sqrt(det x), 1 / sqrt(det s),
            # f = 1 / sqrt(det lam) = (det x det s)^(-1/4) and e_k = (det s / det x)^(1/4).
            sx = math.sqrt(detx)
            ss = math.sqrt(dets)
            r = 1.0 / (sx * ss)
            isx = ss * r
            iss = sx * r
            f = math.sqrt(r)
            xb0, xb1, xb2 = a0 * isx, a1 * isx, a2 * isx
            sb0, sb1, sb2 = b0 * iss, b1 * iss, b2 * iss
            ig = 0.5 / math.sqrt(0.5 * (1.0 + xb0 * sb0 + xb1 * sb1 + xb2 * sb2))
            w0 = (sb0 + xb0) * ig
            w1 = (sb1 - xb1) * ig
            w2 = (sb2 - xb2) * ig
            cv = 1.0 / math.sqrt(2.0 * (w0 + 1.0))
            v0, v1, v2 = (w0 + 1.0) * cv, w1 * cv, w2 * cv
            v[U((k * 3 + 0) * L + l)], v[U((k * 3 + 1) * L + l)], v[U((k * 3 + 2) * L + l)] = v0, v1, v2
            ek = ss * f
            e[U((k + 1) * L + l)] = ek
            ei[U((k + 1) * L + l)] = sx * f
            vx = v0 * a0 + v1 * a1 + v2 * a2
            l0, l1, l2 = ek * (2.0 * v0 * vx - a0), ek * (2.0 * v1 * vx + a1), ek * (2.0 * v2 * vx + a2)
            lam[U(i * L + l)], lam[U((i + 1) * L + l)], lam[U((i + 2) * L + l)] = l0, l1, l2
            # The normalised lam of scaled_step (det lam = sqrt(det x det s)).
            lni[U((k + 1) * L + l)] = f
            lb[U(i * L + l)], lb[U((i + 1) * L + l)], lb[U((i + 2) * L + l)] = l0 * f, l1 * f, l2 * f
            lc[U(k * L + l)] = 1.0 / (l0 * f + 1.0)


@nb.njit(**KERNEL)
def apply_W(u, out, K, sc, inverse):
    """``out = W u`` (or ``W^-1 u``) in every lane."""
    L = LANES
    v, e, ei = sc.v, sc.e, sc.ei
    sg = -1.0 if inverse else 1.0
    for l in range(L):
        out[U(0 * L + l)] = u[U(0 * L + l)] * ei[U(0 * L + l)] if inverse else e[U(0 * L + l)] * u[U(0 * L + l)]
    for k in range(K):
        i = 1 + 3 * k
        for l in range(L):
            f = ei[U((k + 1) * L + l)] if inverse else e[U((k + 1) * L + l)]
            v0, v1, v2 = v[U((k * 3 + 0) * L + l)], sg * v[U((k * 3 + 1) * L + l)], sg * v[U((k * 3 + 2) * L + l)]
            u0, u1, u2 = u[U(i * L + l)], u[U((i + 1) * L + l)], u[U((i + 2) * L + l)]
            vu = v0 * u0 + v1 * u1 + v2 * u2
            out[U(i * L + l)] = f * (2.0 * v0 * vu - u0)
            out[U((i + 1) * L + l)] = f * (2.0 * v1 * vu + u1)
            out[U((i + 2) * L + l)] = f * (2.0 * v2 * vu + u2)


# ----------------------------------------------------------------------------
# Normal equations: B = W^-1 A^T, M = B B^T = L L^T
# ----------------------------------------------------------------------------


@nb.njit(**KERNEL)
def factor_normal(lanes, K, sc):
    """Form ``B`` and ``M = B B^T`` cone by cone, then factor ``M`` (6 x 6) in every lane."""
    A, pad = lanes.A, lanes.pad
    B, Lf, ei = sc.B, sc.L, sc.ei
    L = LANES
    for l in range(L):
        f = ei[U(0 * L + l)]
        p0 = A[U((0 * 6 + 0) * L + l)] * f
        B[U((0 * 6 + 0) * L + l)] = p0
        p1 = A[U((0 * 6 + 1) * L + l)] * f
        B[U((0 * 6 + 1) * L + l)] = p1
        p2 = A[U((0 * 6 + 2) * L + l)] * f
        B[U((0 * 6 + 2) * L + l)] = p2
        p3 = A[U((0 * 6 + 3) * L + l)] * f
        B[U((0 * 6 + 3) * L + l)] = p3
        p4 = A[U((0 * 6 + 4) * L + l)] * f
        B[U((0 * 6 + 4) * L + l)] = p4
        p5 = A[U((0 * 6 + 5) * L + l)] * f
        B[U((0 * 6 + 5) * L + l)] = p5
        Lf[U((0 * 6 + 0) * L + l)] = p0 * p0 + pad[U(0 * L + l)]
        Lf[U((1 * 6 + 0) * L + l)] = p1 * p0
        Lf[U((1 * 6 + 1) * L + l)] = p1 * p1 + pad[U(1 * L + l)]
        Lf[U((2 * 6 + 0) * L + l)] = p2 * p0
        Lf[U((2 * 6 + 1) * L + l)] = p2 * p1
        Lf[U((2 * 6 + 2) * L + l)] = p2 * p2 + pad[U(2 * L + l)]
        Lf[U((3 * 6 + 0) * L + l)] = p3 * p0
        Lf[U((3 * 6 + 1) * L + l)] = p3 * p1
        Lf[U((3 * 6 + 2) * L + l)] = p3 * p2
        Lf[U((3 * 6 + 3) * L + l)] = p3 * p3 + pad[U(3 * L + l)]
        Lf[U((4 * 6 + 0) * L + l)] = p4 * p0
        Lf[U((4 * 6 + 1) * L + l)] = p4 * p1
        Lf[U((4 * 6 + 2) * L + l)] = p4 * p2
        Lf[U((4 * 6 + 3) * L + l)] = p4 * p3
        Lf[U((4 * 6 + 4) * L + l)] = p4 * p4 + pad[U(4 * L + l)]
        Lf[U((5 * 6 + 0) * L + l)] = p5 * p0
        Lf[U((5 * 6 + 1) * L + l)] = p5 * p1
        Lf[U((5 * 6 + 2) * L + l)] = p5 * p2
        Lf[U((5 * 6 + 3) * L + l)] = p5 * p3
        Lf[U((5 * 6 + 4) * L + l)] = p5 * p4
        Lf[U((5 * 6 + 5) * L + l)] = p5 * p5 + pad[U(5 * L + l)]
    _accumulate_cones(lanes, K, sc)
    _cholesky(sc)


@nb.njit(**KERNEL)
def _accumulate_cones(lanes, K, sc):
    A = lanes.A
    B, Lf, v, ei = sc.B, sc.L, sc.v, sc.ei
    L = LANES
    for k in range(K):
        i = 1 + 3 * k
        for l in range(L):
            f = ei[U((k + 1) * L + l)]
            v0, v1, v2 = v[U((k * 3 + 0) * L + l)], -v[U((k * 3 + 1) * L + l)], -v[U((k * 3 + 2) * L + l)]
            u0, u1, u2 = A[U((i * 6 + 0) * L + l)], A[U(((i + 1) * 6 + 0) * L + l)], A[U(((i + 2) * 6 + 0) * L + l)]
            vu = v0 * u0 + v1 * u1 + v2 * u2
            p0, q0, w0 = f * (2.0 * v0 * vu - u0), f * (2.0 * v1 * vu + u1), f * (2.0 * v2 * vu + u2)
            B[U((i * 6 + 0) * L + l)], B[U(((i + 1) * 6 + 0) * L + l)], B[U(((i + 2) * 6 + 0) * L + l)] = p0, q0, w0
            u0, u1, u2 = A[U((i * 6 + 1) * L + l)], A[U(((i + 1) * 6 + 1) * L + l)], A[U(((i + 2) * 6 + 1) * L + l)]
            vu = v0 * u0 + v1 * u1 + v2 * u2
            p1, q1, w1 = f * (2.0 * v0 * vu - u0), f * (2.0 * v1 * vu + u1), f * (2.0 * v2 * vu + u2)
            B[U((i * 6 + 1) * L + l)], B[U(((i + 1) * 6 + 1) * L + l)], B[U(((i + 2) * 6 + 1) * L + l)] = p1, q1, w1
            u0, u1, u2 = A[U((i * 6 + 2) * L + l)], A[U(((i + 1) * 6 + 2) * L + l)], A[U(((i + 2) * 6 + 2) * L + l)]
            vu = v0 * u0 + v1 * u1 + v2 * u2
            p2, q2, w2 = f * (2.0 * v0 * vu - u0), f * (2.0 * v1 * vu + u1), f * (2.0 * v2 * vu + u2)
            B[U((i * 6 + 2) * L + l)], B[U(((i + 1) * 6 + 2) * L + l)], B[U(((i + 2) * 6 + 2) * L + l)] = p2, q2, w2
            u0, u1, u2 = A[U((i * 6 + 3) * L + l)], A[U(((i + 1) * 6 + 3) * L + l)], A[U(((i + 2) * 6 + 3) * L + l)]
            vu = v0 * u0 + v1 * u1 + v2 * u2
            p3, q3, w3 = f * (2.0 * v0 * vu - u0), f * (2.0 * v1 * vu + u1), f * (2.0 * v2 * vu + u2)
            B[U((i * 6 + 3) * L + l)], B[U(((i + 1) * 6 + 3) * L + l)], B[U(((i + 2) * 6 + 3) * L + l)] = p3, q3, w3
            u0, u1, u2 = A[U((i * 6 + 4) * L + l)], A[U(((i + 1) * 6 + 4) * L + l)], A[U(((i + 2) * 6 + 4) * L + l)]
            vu = v0 * u0 + v1 * u1 + v2 * u2
            p4, q4, w4 = f * (2.0 * v0 * vu - u0), f * (2.0 * v1 * vu + u1), f * (2.0 * v2 * vu + u2)
            B[U((i * 6 + 4) * L + l)], B[U(((i + 1) * 6 + 4) * L + l)], B[U(((i + 2) * 6 + 4) * L + l)] = p4, q4, w4
            u0, u1, u2 = A[U((i * 6 + 5) * L + l)], A[U(((i + 1) * 6 + 5) * L + l)], A[U(((i + 2) * 6 + 5) * L + l)]
            vu = v0 * u0 + v1 * u1 + v2 * u2
            p5, q5, w5 = f * (2.0 * v0 * vu - u0), f * (2.0 * v1 * vu + u1), f * (2.0 * v2 * vu + u2)
            B[U((i * 6 + 5) * L + l)], B[U(((i + 1) * 6 + 5) * L + l)], B[U(((i + 2) * 6 + 5) * L + l)] = p5, q5, w5
            Lf[U((0 * 6 + 0) * L + l)] += p0 * p0 + q0 * q0 + w0 * w0
            Lf[U((1 * 6 + 0) * L + l)] += p1 * p0 + q1 * q0 + w1 * w0
            Lf[U((1 * 6 + 1) * L + l)] += p1 * p1 + q1 * q1 + w1 * w1
            Lf[U((2 * 6 + 0) * L + l)] += p2 * p0 + q2 * q0 + w2 * w0
            Lf[U((2 * 6 + 1) * L + l)] += p2 * p1 + q2 * q1 + w2 * w1
            Lf[U((2 * 6 + 2) * L + l)] += p2 * p2 + q2 * q2 + w2 * w2
            Lf[U((3 * 6 + 0) * L + l)] += p3 * p0 + q3 * q0 + w3 * w0
            Lf[U((3 * 6 + 1) * L + l)] += p3 * p1 + q3 * q1 + w3 * w1
            Lf[U((3 * 6 + 2) * L + l)] += p3 * p2 + q3 * q2 + w3 * w2
            Lf[U((3 * 6 + 3) * L + l)] += p3 * p3 + q3 * q3 + w3 * w3
            Lf[U((4 * 6 + 0) * L + l)] += p4 * p0 + q4 * q0 + w4 * w0
            Lf[U((4 * 6 + 1) * L + l)] += p4 * p1 + q4 * q1 + w4 * w1
            Lf[U((4 * 6 + 2) * L + l)] += p4 * p2 + q4 * q2 + w4 * w2
            Lf[U((4 * 6 + 3) * L + l)] += p4 * p3 + q4 * q3 + w4 * w3
            Lf[U((4 * 6 + 4) * L + l)] += p4 * p4 + q4 * q4 + w4 * w4
            Lf[U((5 * 6 + 0) * L + l)] += p5 * p0 + q5 * q0 + w5 * w0
            Lf[U((5 * 6 + 1) * L + l)] += p5 * p1 + q5 * q1 + w5 * w1
            Lf[U((5 * 6 + 2) * L + l)] += p5 * p2 + q5 * q2 + w5 * w2
            Lf[U((5 * 6 + 3) * L + l)] += p5 * p3 + q5 * q3 + w5 * w3
            Lf[U((5 * 6 + 4) * L + l)] += p5 * p4 + q5 * q4 + w5 * w4
            Lf[U((5 * 6 + 5) * L + l)] += p5 * p5 + q5 * q5 + w5 * w5


@nb.njit(**KERNEL)
def _cholesky(sc):
    Lf, ok = sc.L, sc.ok
    L = LANES
    # Cholesky, unrolled (6 x 6); the diagonal keeps 1 / L_jj.
    for l in range(L):
        a00 = Lf[U((0 * 6 + 0) * L + l)]
        a10 = Lf[U((1 * 6 + 0) * L + l)]
        a11 = Lf[U((1 * 6 + 1) * L + l)]
        a20 = Lf[U((2 * 6 + 0) * L + l)]
        a21 = Lf[U((2 * 6 + 1) * L + l)]
        a22 = Lf[U((2 * 6 + 2) * L + l)]
        a30 = Lf[U((3 * 6 + 0) * L + l)]
        a31 = Lf[U((3 * 6 + 1) * L + l)]
        a32 = Lf[U((3 * 6 + 2) * L + l)]
        a33 = Lf[U((3 * 6 + 3) * L + l)]
        a40 = Lf[U((4 * 6 + 0) * L + l)]
        a41 = Lf[U((4 * 6 + 1) * L + l)]
        a42 = Lf[U((4 * 6 + 2) * L + l)]
        a43 = Lf[U((4 * 6 + 3) * L + l)]
        a44 = Lf[U((4 * 6 + 4) * L + l)]
        a50 = Lf[U((5 * 6 + 0) * L + l)]
        a51 = Lf[U((5 * 6 + 1) * L + l)]
        a52 = Lf[U((5 * 6 + 2) * L + l)]
        a53 = Lf[U((5 * 6 + 3) * L + l)]
        a54 = Lf[U((5 * 6 + 4) * L + l)]
        a55 = Lf[U((5 * 6 + 5) * L + l)]
        d = a00
        good = d > CHOL_RTOL * Lf[U((0 * 6 + 0) * L + l)]
        ok[l] = ok[l] and good
        a00 = 1.0 / math.sqrt(d) if good else 1.0
        a10 = (a10) * a00
        a20 = (a20) * a00
        a30 = (a30) * a00
        a40 = (a40) * a00
        a50 = (a50) * a00
        d = a11 - a10 * a10
        good = d > CHOL_RTOL * Lf[U((1 * 6 + 1) * L + l)]
        ok[l] = ok[l] and good
        a11 = 1.0 / math.sqrt(d) if good else 1.0
        a21 = (a21 - a20 * a10) * a11
        a31 = (a31 - a30 * a10) * a11
        a41 = (a41 - a40 * a10) * a11
        a51 = (a51 - a50 * a10) * a11
        d = a22 - a20 * a20 - a21 * a21
        good = d > CHOL_RTOL * Lf[U((2 * 6 + 2) * L + l)]
        ok[l] = ok[l] and good
        a22 = 1.0 / math.sqrt(d) if good else 1.0
        a32 = (a32 - a30 * a20 - a31 * a21) * a22
        a42 = (a42 - a40 * a20 - a41 * a21) * a22
        a52 = (a52 - a50 * a20 - a51 * a21) * a22
        d = a33 - a30 * a30 - a31 * a31 - a32 * a32
        good = d > CHOL_RTOL * Lf[U((3 * 6 + 3) * L + l)]
        ok[l] = ok[l] and good
        a33 = 1.0 / math.sqrt(d) if good else 1.0
        a43 = (a43 - a40 * a30 - a41 * a31 - a42 * a32) * a33
        a53 = (a53 - a50 * a30 - a51 * a31 - a52 * a32) * a33
        d = a44 - a40 * a40 - a41 * a41 - a42 * a42 - a43 * a43
        good = d > CHOL_RTOL * Lf[U((4 * 6 + 4) * L + l)]
        ok[l] = ok[l] and good
        a44 = 1.0 / math.sqrt(d) if good else 1.0
        a54 = (a54 - a50 * a40 - a51 * a41 - a52 * a42 - a53 * a43) * a44
        d = a55 - a50 * a50 - a51 * a51 - a52 * a52 - a53 * a53 - a54 * a54
        good = d > CHOL_RTOL * Lf[U((5 * 6 + 5) * L + l)]
        ok[l] = ok[l] and good
        a55 = 1.0 / math.sqrt(d) if good else 1.0
        Lf[U((0 * 6 + 0) * L + l)] = a00
        Lf[U((1 * 6 + 0) * L + l)] = a10
        Lf[U((1 * 6 + 1) * L + l)] = a11
        Lf[U((2 * 6 + 0) * L + l)] = a20
        Lf[U((2 * 6 + 1) * L + l)] = a21
        Lf[U((2 * 6 + 2) * L + l)] = a22
        Lf[U((3 * 6 + 0) * L + l)] = a30
        Lf[U((3 * 6 + 1) * L + l)] = a31
        Lf[U((3 * 6 + 2) * L + l)] = a32
        Lf[U((3 * 6 + 3) * L + l)] = a33
        Lf[U((4 * 6 + 0) * L + l)] = a40
        Lf[U((4 * 6 + 1) * L + l)] = a41
        Lf[U((4 * 6 + 2) * L + l)] = a42
        Lf[U((4 * 6 + 3) * L + l)] = a43
        Lf[U((4 * 6 + 4) * L + l)] = a44
        Lf[U((5 * 6 + 0) * L + l)] = a50
        Lf[U((5 * 6 + 1) * L + l)] = a51
        Lf[U((5 * 6 + 2) * L + l)] = a52
        Lf[U((5 * 6 + 3) * L + l)] = a53
        Lf[U((5 * 6 + 4) * L + l)] = a54
        Lf[U((5 * 6 + 5) * L + l)] = a55


@nb.njit(**KERNEL)
def normal_solve(lanes, K, sc, r1, r2, d, g):
    """``-W^2 dx + A^T dy = r1``, ``A dx = r2`` in every lane; ``g`` receives ``W^-1 r1``.

    ``M dy = r2 + B^T g`` and ``dx = W^-1 (B dy - g)``.
    """
    B, v, ei, dy = sc.B, sc.v, sc.ei, d.dy
    L = LANES
    for l in range(L):
        g0 = r1[U(0 * L + l)] * ei[U(0 * L + l)]
        g[U(0 * L + l)] = g0
        for r in range(6):
            dy[U(r * L + l)] = r2[U(r * L + l)] + B[U((0 * 6 + r) * L + l)] * g0
    for k in range(K):
        i = 1 + 3 * k
        for l in range(L):
            f = ei[U((k + 1) * L + l)]
            v0, v1, v2 = v[U((k * 3 + 0) * L + l)], -v[U((k * 3 + 1) * L + l)], -v[U((k * 3 + 2) * L + l)]
            u0, u1, u2 = r1[U(i * L + l)], r1[U((i + 1) * L + l)], r1[U((i + 2) * L + l)]
            vu = v0 * u0 + v1 * u1 + v2 * u2
            g0 = f * (2.0 * v0 * vu - u0)
            g1 = f * (2.0 * v1 * vu + u1)
            g2 = f * (2.0 * v2 * vu + u2)
            g[U(i * L + l)], g[U((i + 1) * L + l)], g[U((i + 2) * L + l)] = g0, g1, g2
            for r in range(6):
                dy[U(r * L + l)] += B[U((i * 6 + r) * L + l)] * g0 + B[U(((i + 1) * 6 + r) * L + l)] * g1 + B[U(((i + 2) * 6 + r) * L + l)] * g2
    _triangular_solves(sc.L, dy)
    _back_substitute(sc, K, dy, g, d.dx)


@nb.njit(**KERNEL)
def column_solve(lanes, K, sc, col, gc):
    """The ``dtau`` column ``col``: :func:`normal_solve` of ``r1 = c = e_0``, ``r2 = b``.

    Its ``W^-1 r1`` is ``1 / e_0`` on the ``Fv`` entry alone (``gc``, whose cone
    entries stay zero), so only that entry enters ``M dy = b + B^T gc``.
    """
    B, ei, b, cy = sc.B, sc.ei, lanes.b, col.dy
    L = LANES
    for l in range(L):
        f = ei[U(0 * L + l)]
        gc[U(0 * L + l)] = f
        for r in range(6):
            cy[U(r * L + l)] = b[U(r * L + l)] + B[U((0 * 6 + r) * L + l)] * f
    _triangular_solves(sc.L, cy)
    _back_substitute(sc, K, cy, gc, col.dx)


@nb.njit(**KERNEL)
def _back_substitute(sc, K, y, g, dx):
    """``dx = W^-1 (B y - g)`` in every lane."""
    B, v, ei = sc.B, sc.v, sc.ei
    L = LANES
    for l in range(L):
        u0 = -g[U(0 * L + l)]
        for r in range(6):
            u0 += B[U((0 * 6 + r) * L + l)] * y[U(r * L + l)]
        dx[U(0 * L + l)] = u0 * ei[U(0 * L + l)]
    for k in range(K):
        i = 1 + 3 * k
        for l in range(L):
            u0, u1, u2 = -g[U(i * L + l)], -g[U((i + 1) * L + l)], -g[U((i + 2) * L + l)]
            for r in range(6):
                yr = y[U(r * L + l)]
                u0 += B[U((i * 6 + r) * L + l)] * yr
                u1 += B[U(((i + 1) * 6 + r) * L + l)] * yr
                u2 += B[U(((i + 2) * 6 + r) * L + l)] * yr
            f = ei[U((k + 1) * L + l)]
            v0, v1, v2 = v[U((k * 3 + 0) * L + l)], -v[U((k * 3 + 1) * L + l)], -v[U((k * 3 + 2) * L + l)]
            vu = v0 * u0 + v1 * u1 + v2 * u2
            dx[U(i * L + l)] = f * (2.0 * v0 * vu - u0)
            dx[U((i + 1) * L + l)] = f * (2.0 * v1 * vu + u1)
            dx[U((i + 2) * L + l)] = f * (2.0 * v2 * vu + u2)


@nb.njit(**KERNEL)
def _triangular_solves(Lf, dy):
    """``dy = M^-1 dy`` from the factor (``1 / L_ii`` on its diagonal), every lane."""
    L = LANES
    for l in range(L):
        y0 = dy[U(0 * L + l)]
        y1 = dy[U(1 * L + l)]
        y2 = dy[U(2 * L + l)]
        y3 = dy[U(3 * L + l)]
        y4 = dy[U(4 * L + l)]
        y5 = dy[U(5 * L + l)]
        y0 = (y0) * Lf[U((0 * 6 + 0) * L + l)]
        y1 = (y1 - Lf[U((1 * 6 + 0) * L + l)] * y0) * Lf[U((1 * 6 + 1) * L + l)]
        y2 = (y2 - Lf[U((2 * 6 + 0) * L + l)] * y0 - Lf[U((2 * 6 + 1) * L + l)] * y1) * Lf[U((2 * 6 + 2) * L + l)]
        y3 = (y3 - Lf[U((3 * 6 + 0) * L + l)] * y0 - Lf[U((3 * 6 + 1) * L + l)] * y1 - Lf[U((3 * 6 + 2) * L + l)] * y2) * Lf[U((3 * 6 + 3) * L + l)]
        y4 = (y4 - Lf[U((4 * 6 + 0) * L + l)] * y0 - Lf[U((4 * 6 + 1) * L + l)] * y1 - Lf[U((4 * 6 + 2) * L + l)] * y2 - Lf[U((4 * 6 + 3) * L + l)] * y3) * Lf[U((4 * 6 + 4) * L + l)]
        y5 = (y5 - Lf[U((5 * 6 + 0) * L + l)] * y0 - Lf[U((5 * 6 + 1) * L + l)] * y1 - Lf[U((5 * 6 + 2) * L + l)] * y2 - Lf[U((5 * 6 + 3) * L + l)] * y3 - Lf[U((5 * 6 + 4) * L + l)] * y4) * Lf[U((5 * 6 + 5) * L + l)]
        y5 = (y5) * Lf[U((5 * 6 + 5) * L + l)]
        y4 = (y4 - Lf[U((5 * 6 + 4) * L + l)] * y5) * Lf[U((4 * 6 + 4) * L + l)]
        y3 = (y3 - Lf[U((4 * 6 + 3) * L + l)] * y4 - Lf[U((5 * 6 + 3) * L + l)] * y5) * Lf[U((3 * 6 + 3) * L + l)]
        y2 = (y2 - Lf[U((3 * 6 + 2) * L + l)] * y3 - Lf[U((4 * 6 + 2) * L + l)] * y4 - Lf[U((5 * 6 + 2) * L + l)] * y5) * Lf[U((2 * 6 + 2) * L + l)]
        y1 = (y1 - Lf[U((2 * 6 + 1) * L + l)] * y2 - Lf[U((3 * 6 + 1) * L + l)] * y3 - Lf[U((4 * 6 + 1) * L + l)] * y4 - Lf[U((5 * 6 + 1) * L + l)] * y5) * Lf[U((1 * 6 + 1) * L + l)]
        y0 = (y0 - Lf[U((1 * 6 + 0) * L + l)] * y1 - Lf[U((2 * 6 + 0) * L + l)] * y2 - Lf[U((3 * 6 + 0) * L + l)] * y3 - Lf[U((4 * 6 + 0) * L + l)] * y4 - Lf[U((5 * 6 + 0) * L + l)] * y5) * Lf[U((0 * 6 + 0) * L + l)]
        dy[U(0 * L + l)] = y0
        dy[U(1 * L + l)] = y1
        dy[U(2 * L + l)] = y2
        dy[U(3 * L + l)] = y3
        dy[U(4 * L + l)] = y4
        dy[U(5 * L + l)] = y5


@nb.njit(**KERNEL)
def kkt_solve(lanes, K, sc, col, den, r1, r2, r3, d, g, kt, gc, with_column):
    """The reduced KKT system of the embedding (the ``dtau`` column ``col`` eliminated).

    ``with_column`` (the predictor) solves the column first (:func:`column_solve`,
    same factorisation) and forms its Schur complement ``den = c^T dx1 - kappa / tau - b^T dy1``
    (``kt``: ``kappa / tau``); the corrector reuses both. The flag is tested outside
    every lane loop: inside one, LLVM keeps the test and turns each store it guards
    into a masked store (``vmaskmovpd``, several times slower than a store on AMD's cores).
    """
    b, dx, dy, dtau = lanes.b, d.dx, d.dy, d.dtau
    n = 1 + 3 * K
    L = LANES
    if with_column:
        column_solve(lanes, K, sc, col, gc)
        for l in range(L):
            t = col.dx[U(0 * L + l)] - kt[l]
            for r in range(6):
                t -= b[U(r * L + l)] * col.dy[U(r * L + l)]
            den[l] = t
    normal_solve(lanes, K, sc, r1, r2, d, g)
    for l in range(L):
        t = r3[l] - dx[U(0 * L + l)]
        for r in range(6):
            t += b[U(r * L + l)] * dy[U(r * L + l)]
        t /= den[l]
        dtau[l] = t
        for r in range(6):
            dy[U(r * L + l)] += col.dy[U(r * L + l)] * t
    for j in range(n):
        for l in range(L):
            dx[U(j * L + l)] += col.dx[U(j * L + l)] * dtau[l]
