"""Time-optimal path parameterization by reachability over convex polygons (TOPP-RA).

Along a fixed geometric path with parameter ``s``, write ``x = s'^2`` and
``u = s''`` (derivatives in time). A constraint that is convex in an affine
function of ``(u, x)`` admits, at every point of the path, a convex set
``C(s)`` of ``(u, x)``; here each set is a convex polygon, an inner
approximation built from exact boundary points (:func:`ray_boundaries`).

Discretisation (Pham & Pham, "A new approach to time-optimal path
parameterization based on reachability analysis", 2018, with the first-order
*interpolation* scheme): on a grid ``s_0 < ... < s_N`` the control ``u_i`` is
constant on ``[s_i, s_{i+1}]``, so ``x`` is affine there:
``x_{i+1} = x_i + 2 Δ_i u_i`` (exact for a constant ``s''``). The interval's
control must be admissible at both of its ends,

    (u_i, x_i) in C_i^+   and   (u_i, x_i + 2 Δ_i u_i) in C_{i+1}^-,

where ``C^-`` and ``C^+`` are the sets of the left and right limits of the
path's kinematics (they differ where the path's second derivative jumps).
Between grid points the constraint then holds up to O(Δ^2) (the wrench is a
smooth function of ``s`` on the interval and the constraint convex in it).

Passes. The backward pass computes the controllable sets ``K_i`` (the ``x_i``
from which the end can be reached), intervals obtained as the projection on
``x`` of ``P_i ∩ {x + 2Δu ∈ K_{i+1}}`` (``P_i`` is the interval's polygon in
``(u, x_i)``). The forward pass starts at the largest admissible ``x_0`` and
takes at every step the largest ``u`` that keeps ``x_{i+1}`` in ``K_{i+1}``;
this greedy choice is time-optimal for the discretised problem (Pham & Pham
2018, Theorem 2).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..numba_cache import install

install()  # the kernels below cached by content (polypus.numba_cache)
_JIT = dict(cache=True, nogil=True)


# ------------------------------------------------------------------- polygon kernels

@nb.njit(**_JIT)
def _clip(poly, n, nu, nx, h, out):
    """Clip the convex polygon ``poly[:n]`` by ``nu u + nx x <= h``; vertices into ``out``."""
    m = 0
    if n == 0:
        return 0
    for k in range(n):
        u0, x0 = poly[k, 0], poly[k, 1]
        u1, x1 = poly[(k + 1) % n, 0], poly[(k + 1) % n, 1]
        d0 = nu * u0 + nx * x0 - h
        d1 = nu * u1 + nx * x1 - h
        if d0 <= 0.0:
            out[m, 0], out[m, 1] = u0, x0
            m += 1
        if (d0 <= 0.0) != (d1 <= 0.0):
            w = d0 / (d0 - d1)
            out[m, 0] = u0 + w * (u1 - u0)
            out[m, 1] = x0 + w * (x1 - x0)
            m += 1
    return m


@nb.njit(**_JIT)
def _interval_polygon(cp, n_cp, cm, n_cm, two_delta, poly, tmp):
    """``P = C_i^+ ∩ {(u, x): (u, x + 2Δu) in C_{i+1}^-}``, both given by vertices (CCW)."""
    n = n_cp
    for k in range(n):
        poly[k, 0], poly[k, 1] = cp[k, 0], cp[k, 1]
    for k in range(n_cm):
        # Edge of C_{i+1}^- from v0 to v1 (CCW): inside is left, -(x1-x0) u + (u1-u0) y <= ... form.
        u0, y0 = cm[k, 0], cm[k, 1]
        u1, y1 = cm[(k + 1) % n_cm, 0], cm[(k + 1) % n_cm, 1]
        nu, ny = y1 - y0, -(u1 - u0)  # outward normal of a CCW edge
        h = nu * u0 + ny * y0
        # y = x + 2Δu: nu u + ny (x + 2Δu) <= h.
        n = _clip(poly, n, nu + ny * two_delta, ny, h, tmp)
        for j in range(n):
            poly[j, 0], poly[j, 1] = tmp[j, 0], tmp[j, 1]
        if n == 0:
            break
    return n


@nb.njit(**_JIT)
def _x_range(poly, n, two_delta, lo, hi, tmp, tmp2):
    """Range of ``x`` over ``poly ∩ {lo <= x + 2Δu <= hi}`` (lo > hi: empty)."""
    m = _clip(poly, n, two_delta, 1.0, hi, tmp)
    m = _clip(tmp, m, -two_delta, -1.0, -lo, tmp2)
    if m == 0:
        return 1.0, -1.0
    xmin, xmax = np.inf, -np.inf
    for k in range(m):
        xmin = min(xmin, tmp2[k, 1])
        xmax = max(xmax, tmp2[k, 1])
    return xmin, xmax


@nb.njit(**_JIT)
def _u_range(poly, n, x):
    """Range of ``u`` on the horizontal line ``x`` through ``poly`` (empty: lo > hi).

    ``x`` is first brought into the polygon's range of ``x`` (round-off at its top vertex).
    """
    ulo, uhi = np.inf, -np.inf
    if n == 0:
        return ulo, uhi
    xmin, xmax = np.inf, -np.inf
    for k in range(n):
        xmin = min(xmin, poly[k, 1])
        xmax = max(xmax, poly[k, 1])
    x = min(max(x, xmin), xmax)
    for k in range(n):
        u0, x0 = poly[k, 0], poly[k, 1]
        u1, x1 = poly[(k + 1) % n, 0], poly[(k + 1) % n, 1]
        if (x0 - x) * (x1 - x) <= 0.0:
            if x1 == x0:
                ulo = min(ulo, min(u0, u1))
                uhi = max(uhi, max(u0, u1))
            else:
                w = (x - x0) / (x1 - x0)
                u = u0 + w * (u1 - u0)
                ulo = min(ulo, u)
                uhi = max(uhi, u)
    return ulo, uhi


@nb.njit(**_JIT)
def _passes(verts_minus, nv_minus, verts_plus, nv_plus, delta, x_start, x_end, x_cap, tol, V):
    """Backward (controllable sets) and forward (greedy) passes; see the module docstring.

    ``x_start`` / ``x_end`` < 0: free boundary (any admissible value).
    Returns status (0 ok, 1 empty controllable set at ``index``, 2 start not
    controllable), index, x (N+1,), u (N,), K (N+1, 2).
    """
    N = len(delta)
    polys = np.empty((N, V, 2))
    npoly = np.zeros(N, dtype=np.int64)
    tmp = np.empty((V, 2))
    tmp2 = np.empty((V, 2))
    for i in range(N):
        npoly[i] = _interval_polygon(verts_plus[i], nv_plus[i], verts_minus[i + 1], nv_minus[i + 1],
                                     2.0 * delta[i], polys[i], tmp)
    K = np.empty((N + 1, 2))
    if x_end >= 0.0:
        K[N, 0], K[N, 1] = x_end, x_end
    else:
        K[N, 0], K[N, 1] = 0.0, x_cap
    x = np.zeros(N + 1)
    u = np.zeros(N)
    for i in range(N - 1, -1, -1):
        lo, hi = _x_range(polys[i], npoly[i], 2.0 * delta[i], K[i + 1, 0] - tol, K[i + 1, 1] + tol, tmp, tmp2)
        lo = max(lo, 0.0)
        if lo > hi:
            return 1, i, x, u, K
        K[i, 0], K[i, 1] = lo, hi
    if x_start >= 0.0:
        if x_start < K[0, 0] - tol or x_start > K[0, 1] + tol:
            return 2, 0, x, u, K
        x[0] = x_start
    else:
        x[0] = K[0, 1]
    for i in range(N):
        ulo, uhi = _u_range(polys[i], npoly[i], x[i])
        two_d = 2.0 * delta[i]
        # Keep x_{i+1} within K_{i+1}.
        uhi = min(uhi, (K[i + 1, 1] - x[i]) / two_d)
        ulo = max(ulo, (K[i + 1, 0] - x[i]) / two_d)
        if ulo > uhi:  # round-off at a vertex: take the closest admissible value
            uhi = max(uhi, ulo) if ulo - uhi < tol / two_d + 1e-12 * abs(ulo) else uhi
        u[i] = uhi
        x[i + 1] = max(x[i] + two_d * uhi, 0.0)
    return 0, -1, x, u, K


@nb.njit(**_JIT)
def _clip_all(verts, nv, planes, out, out_nv):
    P, V = verts.shape[0], verts.shape[1]
    tmp = np.empty((V, 2))
    cur = np.empty((V, 2))
    for i in range(P):
        n = nv[i]
        for k in range(n):
            cur[k, 0], cur[k, 1] = verts[i, k, 0], verts[i, k, 1]
        for j in range(planes.shape[1]):
            n = _clip(cur, n, planes[i, j, 0], planes[i, j, 1], planes[i, j, 2], tmp)
            for k in range(n):
                cur[k, 0], cur[k, 1] = tmp[k, 0], tmp[k, 1]
        for k in range(n):
            out[i, k, 0], out[i, k, 1] = cur[k, 0], cur[k, 1]
        out_nv[i] = n


def clip_polygons(verts: np.ndarray, nv: np.ndarray, planes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cut every polygon by its half-planes ``nu u + nx x <= h``.

    Parameters
    ----------
    verts : (P, V, 2) array
    nv : (P,) int array
    planes : (P, H, 3) array
        ``(nu, nx, h)`` of each half-plane (linear limits, e.g. of the joints).

    Returns
    -------
    verts, nv
        The cut polygons (each cut adds at most one vertex).
    """
    P, V = verts.shape[0], verts.shape[1] + planes.shape[1]
    pad = np.zeros((P, V, 2))
    pad[:, : verts.shape[1]] = verts
    out = np.zeros_like(pad)
    out_nv = np.zeros(P, dtype=np.int64)
    _clip_all(pad, np.asarray(nv, dtype=np.int64), np.ascontiguousarray(planes, dtype=float), out, out_nv)
    return out, out_nv


def solve_passes(verts_minus: np.ndarray, nv_minus: np.ndarray, verts_plus: np.ndarray, nv_plus: np.ndarray,
                 delta: np.ndarray,
                 x_start: float | None, x_end: float | None, x_cap: float, tol: float = 1e-9):
    """Run the reachability passes on polygons given as vertex arrays (P, V, 2), CCW.

    Returns
    -------
    status : int
        0 success; 1 a controllable set is empty; 2 the start is not controllable.
    index : int
        Grid interval where it failed (-1 on success).
    x : (N+1,) array
        ``s'^2`` at the grid points.
    u : (N,) array
        ``s''`` on each interval.
    K : (N+1, 2) array
        Controllable sets.
    """
    nv_m = np.asarray(nv_minus, dtype=np.int64)
    nv_p = np.asarray(nv_plus, dtype=np.int64)
    V = int(nv_m.max() + nv_p.max() + 8)  # an intersection has at most the vertices of both, plus the strip
    st, idx, x, u, K = _passes(np.ascontiguousarray(verts_minus, dtype=float), nv_m,
                               np.ascontiguousarray(verts_plus, dtype=float), nv_p,
                               np.asarray(delta, dtype=float), -1.0 if x_start is None else float(x_start),
                               -1.0 if x_end is None else float(x_end), float(x_cap), float(tol), V)
    return int(st), int(idx), x, u, K
