"""Compiled surface query of a polygon prism: one pass over the edges per point, no (P, E) temporaries.

The same arithmetic, in the same order, as the NumPy query
(:func:`polypus.geometry.bodies.prism_closest_numpy`), so the two agree to the
last bit (tests/geometry): for point p and edge e from a_e with vector
e = b_e - a_e, the foot is a_e + s e with s the projection clipped to [0, 1];
the nearest foot (the first, in a tie) gives the closest boundary point; the
inside test is the pseudo-normal test of Baerentzen and Aanaes (2005); the caps
are then compared with the side wall as in ``PolygonPrism.closest_point``.
numba is imported on the first query (the kernel is compiled once and cached
on disk), so that importing polypus does not import it.
"""

from __future__ import annotations

from functools import cache

import numpy as np

from ..numba_cache import install


def _prism_query(points, vertices, half, q, normal, sd):  # pragma: no cover - compiled
    """Closest surface point ``q``, outward normal and signed distance of every point (P, 3)."""
    E = vertices.shape[0]
    ex = np.empty(E)
    ey = np.empty(E)
    len2 = np.empty(E)
    nx = np.empty(E)
    ny = np.empty(E)
    for e in range(E):
        f = (e + 1) % E
        ex[e] = vertices[f, 0] - vertices[e, 0]
        ey[e] = vertices[f, 1] - vertices[e, 1]
        len2[e] = ex[e] * ex[e] + ey[e] * ey[e]
        root = np.sqrt(len2[e])
        nx[e] = ey[e] / root
        ny[e] = -ex[e] / root
    for i in range(points.shape[0]):
        px, py, pz = points[i, 0], points[i, 1], points[i, 2]
        best, k, s_k, dx_k, dy_k = np.inf, 0, 0.0, 0.0, 0.0
        for e in range(E):
            rx = px - vertices[e, 0]
            ry = py - vertices[e, 1]
            s = min(max((rx * ex[e] + ry * ey[e]) / len2[e], 0.0), 1.0)
            dx = rx - s * ex[e]
            dy = ry - s * ey[e]
            d2 = dx * dx + dy * dy
            if d2 < best:
                best, k, s_k, dx_k, dy_k = d2, e, s, dx, dy
        d = np.sqrt(best)
        start, end = s_k <= 0.0, s_k >= 1.0
        pnx, pny = nx[k], ny[k]
        if start:
            pnx += nx[(k - 1) % E]
            pny += ny[(k - 1) % E]
        if end:
            pnx += nx[(k + 1) % E]
            pny += ny[(k + 1) % E]
        inside = dx_k * pnx + dy_k * pny <= 0.0
        n2x, n2y = nx[k], ny[k]
        if not inside and d >= 1e-12 and (start or end):
            n2x, n2y = dx_k / d, dy_k / d
        sign = 1.0 if pz >= 0 else -1.0
        dz = abs(pz) - half
        q[i, 0], q[i, 1], q[i, 2] = px - dx_k, py - dy_k, min(max(pz, -half), half)
        normal[i, 0], normal[i, 1], normal[i, 2] = n2x, n2y, 0.0
        sd[i] = d
        if inside and (dz > 0 or -dz < d):  # beyond a cap, or inside and nearer to a cap than to the wall
            q[i, 0], q[i, 1], q[i, 2] = px, py, sign * half
            normal[i, 0], normal[i, 1], normal[i, 2] = 0.0, 0.0, sign
        if inside and dz > 0:
            sd[i] = dz
        elif inside:
            sd[i] = -min(d, -dz)
        elif dz > 0:  # outside the polygon and beyond a cap: the rim of the cap
            q[i, 2] = sign * half
            rx, ry, rz = px - q[i, 0], py - q[i, 1], pz - q[i, 2]
            sd[i] = np.sqrt(rx * rx + ry * ry + rz * rz)
            normal[i, 0], normal[i, 1], normal[i, 2] = rx / sd[i], ry / sd[i], rz / sd[i]


@cache
def _compiled():
    import numba as nb

    install()  # cached by content (polypus.numba_cache)
    return nb.njit(cache=True, nogil=True, error_model="numpy")(_prism_query)


def prism_closest(points: np.ndarray, vertices: np.ndarray, half_m: float):
    """Closest surface points, outward normals and signed distances [m] of ``points`` (P, 3).

    ``vertices`` (V, 2): the polygon, counter-clockwise [m]; ``half_m``: half the thickness [m].
    """
    points = np.ascontiguousarray(points, dtype=float)
    q, normal, sd = np.empty_like(points), np.empty_like(points), np.empty(len(points))
    _compiled()(points, np.ascontiguousarray(vertices, dtype=float), float(half_m), q, normal, sd)
    return q, normal, sd
