"""Required wrench and the minimum-vacuum-force (MVF) cone program.

At every instant the object must be in dynamic equilibrium under its weight,
its inertia and the forces of the active suction cups (Maggi et al., Eq. 9-13).
Each cup ``k`` touches the object at ``p_G[k]`` (object frame, origin at the
centre of mass) with outward surface normal ``n_G[k]`` and applies on it

    f_k = (Fv - Fn_k) n_k + t_k,   Fn_k >= 0,   ||t_k|| <= mu Fn_k,

with the same vacuum force ``Fv`` for every cup. The MVF is the smallest
``Fv`` for which such forces exist:

    minimise Fv  subject to  sum_k f_k = F_req,  sum_k p_k x f_k = M_req.

This module holds the pieces that do not depend on which solver is used:
the required wrench, the tangent bases, the equilibrium matrix, its
conditioning, the result record and the classification of the contact
forces. The solvers are :mod:`.reference` (CVXPY with Clarabel),
:mod:`.clarabel` (Clarabel called directly) and :mod:`.fast` (compiled), behind
:mod:`.registry`. Unknowns are stacked as ``x = [Fv, Fn_1, tu_1, tv_1, ..., Fn_K,
tu_K, tv_K]`` in newtons.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..defaults import BINDING_RTOL, PEAK_TIE_RTOL
from ..geometry.rotations import cross3
from .recent import Recent, array_key

#: Relative singular value under which the equilibrium matrix is taken as exactly rank deficient.
RANK_RTOL = 1e-10


def required_wrench(
    mass_kg: float,
    inertia_G: np.ndarray,
    a_G: np.ndarray,
    g_G: np.ndarray,
    omega_G: np.ndarray,
    alpha_G: np.ndarray,
) -> np.ndarray:
    """Wrench that the cups together must apply on the object.

    Newton's and Euler's equations about the centre of mass, in the object
    frame: ``F = m (a_G - g_G)`` and ``M = I alpha + omega x (I omega)``.

    Parameters
    ----------
    mass_kg : float
        Object mass [kg].
    inertia_G : (3, 3) array
        Inertia tensor about the centre of mass, object frame [kg m^2].
    a_G, g_G : (S, 3) arrays
        Acceleration of the centre of mass and gravity, object frame [m/s^2].
    omega_G, alpha_G : (S, 3) arrays
        Angular velocity [rad/s] and acceleration [rad/s^2], object frame.

    Returns
    -------
    (S, 6) array
        ``[F_x, F_y, F_z, M_x, M_y, M_z]`` [N, N m].
    """
    a_G, g_G = np.atleast_2d(a_G), np.atleast_2d(g_G)
    omega_G, alpha_G = np.atleast_2d(omega_G), np.atleast_2d(alpha_G)
    force = mass_kg * (a_G - g_G)
    I_omega = omega_G @ inertia_G.T
    moment = alpha_G @ inertia_G.T + cross3(omega_G, I_omega)
    return np.hstack([force, moment])


def peak_step(mvf_N: np.ndarray, rtol: float = PEAK_TIE_RTOL) -> int:
    """Index of the peak MVF: the first step within ``rtol`` (relative) of the largest.

    ``np.argmax`` alone picks between two equal peaks by the solver's last
    digits. A non-finite largest value (a step that cannot hold) is its own
    first occurrence, as with ``np.argmax``.
    """
    mvf_N = np.asarray(mvf_N)
    top = int(np.argmax(mvf_N))
    peak = mvf_N[top]
    if not np.isfinite(peak):
        return top
    return int(np.argmax(mvf_N >= peak - rtol * abs(peak)))


def row_norms(x: np.ndarray) -> np.ndarray:
    """Euclidean norms along the last axis: ``np.linalg.norm(x, axis=-1)`` bit for bit, faster.

    The squares summed left to right, as NumPy's reduction sums a short axis,
    without its reduction machinery (most of its time on a (S, K, 2) array).
    """
    total = x[..., 0] * x[..., 0]
    for j in range(1, x.shape[-1]):
        total = total + x[..., j] * x[..., j]
    return np.sqrt(total)


def tangent_basis(n_G: np.ndarray) -> np.ndarray:
    """Two unit tangent vectors per normal, a right-handed ``(u, v, n)`` triad.

    Parameters
    ----------
    n_G : (K, 3) array
        Unit normals.

    Returns
    -------
    (K, 2, 3) array
        ``u`` and ``v`` for each normal.
    """
    n_G = np.atleast_2d(n_G)
    # Cross with the world axis least aligned with n: never degenerate.
    helper = np.eye(3)[np.argmin(np.abs(n_G), axis=1)]
    u = cross3(helper, n_G)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = cross3(n_G, u)
    return np.stack([u, v], axis=1)


def equilibrium_matrix(p_G: np.ndarray, n_G: np.ndarray) -> np.ndarray:
    """Matrix ``A`` with ``A @ x`` = the wrench of the cup forces about G.

    Parameters
    ----------
    p_G : (K, 3) array
        Contact points in the object frame [m].
    n_G : (K, 3) array
        Outward unit surface normals at the contacts.

    Returns
    -------
    (6, 1 + 3K) array
        Columns: ``Fv`` then ``(Fn_k, tu_k, tv_k)`` for each cup.
    """
    p_G, n_G = np.atleast_2d(p_G), np.atleast_2d(n_G)
    K = len(p_G)
    uv = tangent_basis(n_G)
    directions = np.stack([-n_G, uv[:, 0], uv[:, 1]], axis=1)  # (K, 3, 3)
    A = np.zeros((6, 1 + 3 * K))
    A[:3, 0] = n_G.sum(axis=0)
    A[3:, 0] = cross3(p_G, n_G).sum(axis=0)
    A[:3, 1:] = directions.reshape(3 * K, 3).T
    A[3:, 1:] = cross3(p_G[:, None, :], directions).reshape(3 * K, 3).T
    return A


def conditioning(p_G: np.ndarray, n_G: np.ndarray, rank_rtol: float = RANK_RTOL) -> float:
    """Conditioning of the wrenches a grasp can produce: the smallest over the largest singular value.

    The equilibrium matrix is taken about the centroid of the contact points
    with its moment rows divided by their spread (the RMS distance from the
    centroid), so the ratio is free of units and of where G is. Singular values
    below ``rank_rtol`` times the largest are an exact rank deficiency (cups
    exactly on one line cannot produce a moment about it: such loads are
    reported as "cannot hold", not as a large MVF) and are left out. A grasp
    whose cups spread in two directions has a ratio of order 0.1-1; cups nearly
    on one line (off it by a small fraction of their spread) make one kept
    singular value tiny: the MVF then grows as the inverse of the ratio and is
    very sensitive to the exact placement of the cups.

    Returns
    -------
    float
        In (0, 1]; 0 for a grasp without cups.
    """
    p_G, n_G = np.atleast_2d(np.asarray(p_G, dtype=float)), np.atleast_2d(np.asarray(n_G, dtype=float))
    if len(p_G) == 0:
        return 0.0
    key = array_key(p_G, n_G, float(rank_rtol))
    known = _CONDITIONING.get(key)
    return known if known is not None else _CONDITIONING.put(key, _conditioning(p_G, n_G, rank_rtol))


#: :func:`conditioning` of the latest grasps, by the exact bytes of their cups (a sweep asks it per case).
_CONDITIONING = Recent(64)


def _conditioning(p_G: np.ndarray, n_G: np.ndarray, rank_rtol: float) -> float:
    centred = p_G - p_G.mean(axis=0)
    spread = float(np.sqrt((centred**2).sum(axis=1).mean()))
    A = equilibrium_matrix(centred, n_G)
    if spread > 0:
        A[3:] /= spread
    sigma = np.linalg.svd(A, compute_uv=False)
    kept = sigma[sigma > rank_rtol * sigma[0]]
    return float(kept[-1] / kept[0])


@dataclass(frozen=True)
class MVFSolution:
    """Per-step result of the MVF program.

    Attributes
    ----------
    mvf_N : (S,) array
        Minimum vacuum force per cup [N]; ``inf`` where the step cannot be
        held by any finite vacuum.
    feasible : (S,) bool array
        False where no finite vacuum force balances the load.
    normal_N : (S, K) array
        Contact normal forces ``Fn_k`` [N] (NaN where infeasible).
    tangential_N : (S, K, 2) array
        Friction components in the tangent basis [N] (NaN where infeasible).
    at_friction_limit, at_zero_normal : (S, K) bool arrays
        Cups whose friction force is at ``mu Fn`` (slip is imminent) and cups
        whose normal force is zero (detachment is imminent).
    status : (S,) array of str
        Solver status per step.
    """

    mvf_N: np.ndarray
    feasible: np.ndarray
    normal_N: np.ndarray
    tangential_N: np.ndarray
    at_friction_limit: np.ndarray
    at_zero_normal: np.ndarray
    status: np.ndarray


def classify_contacts(
    mvf_N: np.ndarray,
    normal_N: np.ndarray,
    tangential_N: np.ndarray,
    mu: float,
    rtol: float = BINDING_RTOL,
) -> tuple[np.ndarray, np.ndarray]:
    """Flag cups at their friction limit and cups at zero normal force.

    The optimal contact forces are not unique in general; the flags describe
    the solution the solver returned.

    Returns
    -------
    at_friction_limit, at_zero_normal : (S, K) bool arrays
    """
    scale = rtol * np.maximum(1.0, np.where(np.isfinite(mvf_N), mvf_N, 1.0))[:, None]
    with np.errstate(invalid="ignore"):
        friction = row_norms(tangential_N)
        at_zero = normal_N <= scale
        at_limit = (~at_zero) & (mu * normal_N - friction <= scale)
    return at_limit, at_zero


def infeasible_fill(S: int, K: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return np.full(S, np.inf), np.full((S, K), np.nan), np.full((S, K, 2), np.nan)
