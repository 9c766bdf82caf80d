"""Geometry preprocessing, once per grasp: the program in reduced standard form.

Friction is folded into the columns so that every cup is a standard Lorentz
cone, redundant equality rows (collinear cups) are projected out with an SVD
(compiled, :mod:`.reduction`), and the initial points of the interior-point
method are precomputed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..problem import equilibrium_matrix
from ..recent import Recent
from .constants import RANK_RTOL
from .reduction import reduce_grasps


@dataclass(frozen=True)
class ReducedGeometry:
    """One grasp's MVF program in reduced standard form.

    Attributes
    ----------
    A : (6, n) array
        Reduced, friction-scaled equilibrium matrix; only the first ``m``
        rows are used (the rest are zero padding).
    m : int
        Rank of the equilibrium matrix (number of independent rows).
    U : (6, 6) array
        Orthonormal basis of the row space of the wrench: ``b = U[:, :m].T @ w``;
        the remaining columns span the wrenches the cups cannot produce.
    P_min : (n, 6) array
        ``A^T (A A^T)^{-1}`` (padded): minimum-norm primal start ``P_min @ b``.
    s_hat, y_hat : arrays
        Least-squares dual start (independent of ``b``).
    K : int
        Number of cups.
    mu : float
        Friction coefficient [-].
    p_G, n_G : (K, 3) arrays
        The original geometry (for the Clarabel fallback).
    """

    A: np.ndarray
    m: int
    U: np.ndarray
    P_min: np.ndarray
    s_hat: np.ndarray
    y_hat: np.ndarray
    K: int
    mu: float
    p_G: np.ndarray
    n_G: np.ndarray


def reduce_geometry(p_G: np.ndarray, n_G: np.ndarray, mu: float) -> ReducedGeometry:
    """Preprocess one grasp: fold friction into ``A`` and drop redundant rows.

    Parameters
    ----------
    p_G, n_G : (K, 3) arrays
        Contact points [m] and outward unit normals, object frame.
    mu : float
        Coulomb friction coefficient [-], > 0.

    Returns
    -------
    ReducedGeometry
    """
    p_G = np.atleast_2d(np.asarray(p_G, dtype=float))
    n_G = np.atleast_2d(np.asarray(n_G, dtype=float))
    A_full = equilibrium_matrix(p_G, n_G)
    # Substituting y_k = mu Fn_k turns every friction cone into the standard
    # Lorentz cone ||t_k|| <= y_k.
    A_full[:, 1::3] /= mu
    return _reduce_scaled(A_full[None], np.array([float(mu)]), p_G[None], n_G[None])[0]


def _reduce_scaled(A_full: np.ndarray, mus: np.ndarray, p_G: np.ndarray, n_G: np.ndarray) -> list[ReducedGeometry]:
    """The reductions of the friction-scaled matrices ``A_full`` (B, 6, n) of grasps ``p_G, n_G`` (B, K, 3).

    The compiled reduction (:func:`.reduction.reduce_grasps`: Householder QR, then Jacobi) for two cups
    or more; LAPACK's SVD for fewer, and for a grasp the compiled one could not finish.
    """
    B, n = A_full.shape[0], A_full.shape[2]
    K = (n - 1) // 3
    out: list = [None] * B
    if n >= 6 and B:
        ok, m, U, A, P_min, y_hat, s_hat = reduce_grasps(A_full, RANK_RTOL)
        s_hat = shift_into_cone_many(s_hat, K)
        for b in np.flatnonzero(ok):
            out[b] = ReducedGeometry(A[b], int(m[b]), U[b], P_min[b], s_hat[b], y_hat[b], K, float(mus[b]),
                                     p_G[b], n_G[b])
    for b in range(B):
        if out[b] is None:
            out[b] = _reduce_lapack(A_full[b], float(mus[b]), p_G[b], n_G[b])
    return out


def _reduce_lapack(A_full: np.ndarray, mu: float, p_G: np.ndarray, n_G: np.ndarray) -> ReducedGeometry:
    """One grasp's reduction through LAPACK's SVD and solves (``A_full`` friction-scaled, 6 x n)."""
    K = (A_full.shape[1] - 1) // 3
    U, sig, Vt = np.linalg.svd(A_full, full_matrices=True)
    m = int(np.sum(sig > RANK_RTOL * sig[0])) if sig[0] > 0 else 0
    n = A_full.shape[1]
    A = np.zeros((6, n))
    # Rows U_r^T A = Sigma_r V_r^T: orthogonal rows, well conditioned.
    A[:m] = U[:, :m].T @ A_full
    P_min = np.zeros((n, 6))
    y_hat = np.zeros(6)
    if m:
        Ar = A[:m]
        G = Ar @ Ar.T
        P_min[:, :m] = np.linalg.solve(G, Ar).T
        c = np.zeros(n)
        c[0] = 1.0
        y_hat[:m] = np.linalg.solve(G, Ar @ c)
        s_hat = c - Ar.T @ y_hat[:m]
    else:
        s_hat = np.zeros(n)
        s_hat[0] = 1.0
    s_hat = shift_into_cone(s_hat, K)
    return ReducedGeometry(A, m, U, P_min, s_hat, y_hat, K, float(mu), p_G, n_G)


#: Reduced geometries of the latest grasps, by the exact bytes of their cups and friction: a sweep or a
#: retiming solves one grasp under many motions, and the reduction (an SVD, a solve, the cold
#: start) depends on the grasp alone. A hit is the very result a new reduction would give.
RECENT_GRASPS = 64
_RECENT = Recent(RECENT_GRASPS)


def reduce_geometry_many(p_G: np.ndarray, n_G: np.ndarray, mu) -> list[ReducedGeometry]:
    """:func:`reduce_geometry` for B grasps of K cups each, in one compiled call.

    Every grasp gets the very values :func:`reduce_geometry` gives it (the
    same operations, grasp by grasp). The grasps reduced in the latest calls
    are taken from a small cache (``RECENT_GRASPS``).

    Parameters
    ----------
    p_G, n_G : (B, K, 3) arrays
        Contact points [m] and outward unit normals of each grasp, object frame.
    mu : float or (B,) array
        Coulomb friction coefficient of each grasp [-], > 0.
    """
    p_G = np.asarray(p_G, dtype=float)
    n_G = np.asarray(n_G, dtype=float)
    B = len(p_G)
    mus = np.asarray(mu, dtype=float)
    if mus.shape != (B,):
        mus = np.broadcast_to(mus, (B,))
    grasps = _grasp_keys(p_G, n_G)
    keys = [(float(mus[b]), grasp) for b, grasp in enumerate(grasps)]
    out: list = [_RECENT.get(k) for k in keys]
    # Each new (grasp, µ) reduced once, however many of the B share it (a sweep's cases of one µ).
    first = {keys[b]: b for b in reversed(range(B)) if out[b] is None}
    todo = sorted(first.values())
    if todo:
        reduced = dict(zip((keys[b] for b in todo), _reduce_many(p_G[todo].copy(), n_G[todo].copy(), mus[todo])))
        for key, rg in reduced.items():
            _RECENT.put(key, rg)
        out = [rg if rg is not None else reduced[k] for rg, k in zip(out, keys)]
    return out


def _grasp_keys(p_G: np.ndarray, n_G: np.ndarray) -> list[tuple]:
    """``array_key(p_G[b], n_G[b])`` of every grasp ``b`` (the same keys), without its per-array lookups."""
    shape, dtype = p_G.shape[1:], p_G.dtype.str
    rows_p = np.ascontiguousarray(p_G).reshape(len(p_G), -1)
    rows_n = np.ascontiguousarray(n_G).reshape(len(n_G), -1)
    return [((shape, dtype, a.tobytes()), (shape, dtype, c.tobytes())) for a, c in zip(rows_p, rows_n)]


def _reduce_many(p_G: np.ndarray, n_G: np.ndarray, mus: np.ndarray) -> list[ReducedGeometry]:
    """The reductions of :func:`reduce_geometry_many`, computed."""
    B, K = p_G.shape[:2]
    # The cup columns of every grasp at once: the matrix of all B K cups as one grasp, split by grasp;
    # column 0 of a grasp (Fv) is minus the sum of its cups' Fn columns.
    cups = equilibrium_matrix(p_G.reshape(-1, 3), n_G.reshape(-1, 3))[:, 1:] if B else np.zeros((6, 0))
    A_full = np.zeros((B, 6, 1 + 3 * K))
    A_full[:, :, 1:] = cups.reshape(6, B, 3 * K).transpose(1, 0, 2)
    A_full[:, :, 0] = -A_full[:, :, 1::3].sum(axis=2)
    A_full[:, :, 1::3] /= mus[:, None, None]
    return _reduce_scaled(A_full, mus, p_G, n_G)


def shift_into_cone(v: np.ndarray, K: int) -> np.ndarray:
    """ECOS-style start: add ``(1 + alpha) e`` so that ``v`` is strictly interior."""
    alpha = -v[0]
    blocks = v[1:].reshape(K, 3)
    if K:
        alpha = max(alpha, float(np.max(np.linalg.norm(blocks[:, 1:], axis=1) - blocks[:, 0])))
    if alpha < 0:
        return v.copy()
    out = v.copy()
    out[0] += 1.0 + alpha
    out[1::3] += 1.0 + alpha
    return out


def shift_into_cone_many(V: np.ndarray, K: int) -> np.ndarray:
    """:func:`shift_into_cone` of every row of ``V`` (B, 1 + 3K), the same operations row by row."""
    alpha = -V[:, 0]
    blocks = V[:, 1:].reshape(len(V), K, 3)
    if K:
        alpha = np.maximum(alpha, np.max(np.linalg.norm(blocks[:, :, 1:], axis=2) - blocks[:, :, 0], axis=1))
    out = V.copy()
    rows = np.flatnonzero(alpha >= 0)  # the others are strictly interior already: left as they are
    shift = (1.0 + alpha[rows])[:, None]
    out[rows, 0:1] += shift
    out[rows, 1::3] += shift
    return out
