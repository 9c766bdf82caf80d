"""Geometry preprocessing, once per grasp (NumPy): the program in reduced standard form.

Friction is folded into the columns so that every cup is a standard Lorentz
cone, redundant equality rows (collinear cups) are projected out with an SVD,
and the initial points of the interior-point method are precomputed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..problem import equilibrium_matrix
from ..recent import Recent, array_key
from .constants import RANK_RTOL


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
    return reduce_with_friction(p_G, n_G, equilibrium_matrix(p_G, n_G), mu)


def reduce_with_friction(p_G: np.ndarray, n_G: np.ndarray, A_grasp: np.ndarray, mu: float) -> ReducedGeometry:
    """The µ-dependent part of :func:`reduce_geometry`, from the grasp's equilibrium matrix ``A_grasp``.

    ``A_grasp`` (6, 1 + 3K) is :func:`polypus.mvf.problem.equilibrium_matrix` of ``p_G, n_G``; it is
    not changed (the friction is folded into a copy), so one grasp's matrix serves every µ.
    """
    A_full = A_grasp.copy()
    K = (A_full.shape[1] - 1) // 3
    # Substituting y_k = mu Fn_k turns every friction cone into the standard
    # Lorentz cone ||t_k|| <= y_k.
    A_full[:, 1::3] /= mu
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
#: retiming solves one grasp under many motions, and the reduction (an SVD, two solves, the cold
#: start) depends on the grasp alone. A hit is the very result a new reduction would give.
RECENT_GRASPS = 64
_RECENT = Recent(RECENT_GRASPS)


def reduce_geometry_many(p_G: np.ndarray, n_G: np.ndarray, mu) -> list[ReducedGeometry]:
    """:func:`reduce_geometry` for B grasps of K cups each: one batched SVD and batched solves.

    The grasps of full rank (m = 6) are reduced together, by the same
    factorisations as :func:`reduce_geometry` (so to rounding the same
    values); any other goes through :func:`reduce_geometry`. The grasps
    reduced in the latest calls are taken from a small cache (``RECENT_GRASPS``).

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
        reduced = dict(zip((keys[b] for b in todo),
                           _reduce_many(p_G[todo].copy(), n_G[todo].copy(), mus[todo], [grasps[b] for b in todo])))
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


def _reduce_many(p_G: np.ndarray, n_G: np.ndarray, mus: np.ndarray, grasps: list[tuple]) -> list[ReducedGeometry]:
    """The reductions of :func:`reduce_geometry_many`, computed (``grasps``: each grasp's key, for
    :func:`_grasp_matrix`)."""
    B, K = p_G.shape[:2]
    # The cup columns of every grasp at once: the matrix of all B K cups as one grasp, split by grasp;
    # column 0 of a grasp (Fv) is minus the sum of its cups' Fn columns.
    cups = equilibrium_matrix(p_G.reshape(-1, 3), n_G.reshape(-1, 3))[:, 1:] if B else np.zeros((6, 0))
    A_full = np.zeros((B, 6, 1 + 3 * K))
    A_full[:, :, 1:] = cups.reshape(6, B, 3 * K).transpose(1, 0, 2)
    A_full[:, :, 0] = -A_full[:, :, 1::3].sum(axis=2)
    A_full[:, :, 1::3] /= mus[:, None, None]
    # U is 6 x 6 either way once there are 6 columns or more; the reduced SVD skips the full V
    # (19 x 19 for 6 cups) and gives the same U and singular values.
    U, sig, _ = np.linalg.svd(A_full, full_matrices=A_full.shape[2] < 6)
    rank = np.where(sig[:, 0] > 0, (sig > RANK_RTOL * sig[:, :1]).sum(axis=1), 0)
    out: list = [None] * B
    full = np.flatnonzero(rank == 6)
    if len(full):
        Uf = U[full]
        A = Uf.transpose(0, 2, 1) @ A_full[full]  # (F, 6, n)
        G = A @ A.transpose(0, 2, 1)
        # (F, n, 6), C-contiguous as the kernels take it (a transposed view would be copied at every solve).
        P_min = np.ascontiguousarray(np.linalg.solve(G, A).transpose(0, 2, 1))
        y_hat = np.linalg.solve(G, A[:, :, 0:1])[:, :, 0]  # G y = A c with c = e_0
        s_hat = -(A.transpose(0, 2, 1) @ y_hat[:, :, None])[:, :, 0]
        s_hat[:, 0] += 1.0
        s_hat = shift_into_cone_many(s_hat, K)
        for i, b in enumerate(full):
            out[b] = ReducedGeometry(A[i], 6, Uf[i], P_min[i], s_hat[i], y_hat[i], K, float(mus[b]), p_G[b], n_G[b])
    for b in np.flatnonzero(rank != 6):
        out[b] = reduce_with_friction(p_G[b], n_G[b], _grasp_matrix(grasps[b], p_G[b], n_G[b]), mus[b])
    return out


#: Equilibrium matrices of the latest rank-deficient grasps, by the bytes of their cups: the part of the
#: reduction that µ leaves alone (the matrix is never changed: each reduction folds µ into a copy).
_GRASP_MATRICES = Recent(RECENT_GRASPS)


def _grasp_matrix(key: tuple, p_G: np.ndarray, n_G: np.ndarray) -> np.ndarray:
    """:func:`polypus.mvf.problem.equilibrium_matrix` of one grasp, computed once per grasp."""
    A = _GRASP_MATRICES.get(key)
    return A if A is not None else _GRASP_MATRICES.put(key, equilibrium_matrix(p_G, n_G))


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
