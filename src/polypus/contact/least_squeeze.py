"""The least-squeeze forces at a fixed vacuum force: a certified dual Newton method, batched over steps.

Stage 2 of :mod:`.cone` for the rigid model: at a fixed vacuum force ``Fv``
the contact forces ``f = (Fn_k, t_uk, t_vk)_k`` solve

    minimise ½ ||f||²  subject to  E f = c,  f in C,

with ``E`` the equilibrium columns of the cups, ``c = w - Fv a0`` the wrench
less that of the vacuum, and ``C`` the product of the friction cones
``||t_k|| <= mu Fn_k``. The objective is strictly convex: one minimiser.

The dual (Malick, "A dual approach to semidefinite least-squares problems",
SIAM J. Matrix Anal. Appl. 26, 2004; the same derivation with second-order
cones): with a multiplier ``lam`` (6) of the equality and ``z`` in the dual
cone ``mu ||z_t|| <= z_n``, stationarity and complementarity read
``f = E^T lam + z``, ``z . f = 0``, which by Moreau's decomposition is ``f = P_C(E^T lam)`` (the projection onto ``C``).
``lam`` maximises the concave, once differentiable

    phi(lam) = lam . c - ½ ||P_C(E^T lam)||²,   grad phi = c - E P_C(E^T lam),

over all of R^6: an unconstrained problem in six unknowns per step. Its
gradient is only piecewise smooth, and Newton's method with a generalised
Jacobian of the projection (``-E J E^T``) converges quadratically near the
solution (Qi and Sun, "A quadratically convergent Newton method for
computing the nearest correlation matrix", SIAM J. Matrix Anal. Appl. 28,
2006); a backtracking line search on ``phi`` globalises it. Every step of a
trajectory is iterated at once (numpy over the steps), started from the
multiplier that best reproduces the solver's stage 1 forces.

Certificate: ``f = P_C(E^T lam)`` is in ``C`` and, with ``z = f - E^T lam``,
meets dual feasibility and complementarity by construction; they are checked
anyway (:func:`kkt_residuals`), and a step is accepted only where every KKT
residual, the equality's included, is at most :data:`KKT_RTOL` of its scale
(Clarabel's own tolerance is 1e-8). Steps not certified are left to the
caller (Clarabel there).
"""

from __future__ import annotations

import numpy as np

#: Largest accepted KKT residual, relative to its scale (the wrench's largest entry, at least 1).
KKT_RTOL = 1e-11
#: Newton iterations at most (the thin steps of the paper's scenarios take up to about 50).
MAX_NEWTON_ITERATIONS = 100
#: Halvings of the Newton step at most per iteration.
MAX_HALVINGS = 30
#: Armijo's sufficient-increase fraction.
ARMIJO = 1e-4


def project_cones(v: np.ndarray, mu: float) -> np.ndarray:
    """Projection onto ``||t|| <= mu a`` of every block ``v = (a, t)`` (last axis).

    Inside the cone ``P = v``; in its polar (``mu ||t|| <= -a``) ``P = 0``;
    otherwise ``P`` is the nearest point of the boundary ray ``(1, mu e)``,
    ``e = t / ||t||``: ``P = alpha (1, mu e)``, ``alpha = (a + mu ||t||) / (1 + mu²)``.
    """
    a = v[..., 0]
    r = np.hypot(v[..., 1], v[..., 2])
    alpha = np.maximum((a + mu * r) / (1.0 + mu * mu), 0.0)
    scale = mu * alpha / np.where(r > 0.0, r, 1.0)
    P = np.stack([alpha, scale * v[..., 1], scale * v[..., 2]], axis=-1)
    return np.where((r <= mu * a)[..., None], v, P)


def projection_jacobian(v: np.ndarray, mu: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Factors of the Jacobian of :func:`project_cones`: ``J = inside I + W W^T + Q Q^T`` per block.

    Inside the cone ``J = I``, in the polar ``J = 0``; on the rest,
    differentiating ``alpha`` and ``e`` gives ``J = w w^T + gamma q q^T`` with
    ``w = (1, mu e) / sqrt(1 + mu²)``, ``q = (0, e_perp)`` and
    ``gamma = mu alpha / ||t||`` (the cone's curvature).

    Returns
    -------
    inside : (...) float array (1 or 0)
    W, Q : (..., 3) arrays, zero outside the third case
    """
    a = v[..., 0]
    r = np.hypot(v[..., 1], v[..., 2])
    inside = r <= mu * a
    boundary = ~inside & (mu * r > -a)
    r_safe = np.where(r > 0.0, r, 1.0)
    eu, ev = v[..., 1] / r_safe, v[..., 2] / r_safe
    m2 = 1.0 + mu * mu
    on = boundary / np.sqrt(m2)
    W = np.stack([on, on * mu * eu, on * mu * ev], axis=-1)
    root_gamma = np.sqrt(np.where(boundary, mu * (a + mu * r) / (m2 * r_safe), 0.0))
    Q = np.stack([np.zeros_like(eu), -root_gamma * ev, root_gamma * eu], axis=-1)
    return inside.astype(float), W, Q


def solve_spd(H: np.ndarray, g: np.ndarray) -> np.ndarray:
    """``H^-1 g`` for a stack of symmetric positive definite matrices, by Cholesky over the stack.

    numpy's batched solve calls LAPACK once per matrix; for a thousand 6 x 6
    systems the elimination written over the stack is about ten times faster.
    """
    n = H.shape[-1]
    L = np.zeros_like(H)
    for j in range(n):
        d = H[:, j, j] - np.einsum("sk,sk->s", L[:, j, :j], L[:, j, :j])
        L[:, j, j] = np.sqrt(np.maximum(d, np.finfo(float).tiny))
        L[:, j + 1:, j] = (H[:, j + 1:, j] - np.einsum("sik,sk->si", L[:, j + 1:, :j], L[:, j, :j])) / L[:, j, j, None]
    y = np.zeros_like(g)
    for j in range(n):
        y[:, j] = (g[:, j] - np.einsum("sk,sk->s", L[:, j, :j], y[:, :j])) / L[:, j, j]
    x = np.zeros_like(g)
    for j in reversed(range(n)):
        x[:, j] = (y[:, j] - np.einsum("sk,sk->s", L[:, j + 1:, j], x[:, j + 1:])) / L[:, j, j]
    return x


class _Dual:
    """phi, its gradient and the Newton matrix for one grasp (``E`` fixed, a stack of ``c``)."""

    def __init__(self, E: np.ndarray, mu: float):
        self.E, self.mu = E, float(mu)
        self.K = E.shape[1] // 3
        Ek = E.reshape(6, self.K, 3)
        # (3, 6, 2K, 1): component a of cup k's columns, twice (for W and for Q), broadcast over the steps
        self.E_twice = np.concatenate([Ek, Ek], axis=1).transpose(2, 0, 1)[..., None].copy()
        self.G = np.einsum("ika,jka->kij", Ek, Ek)  # E_k E_k^T: a cup inside its cone

    def evaluate(self, lam: np.ndarray, c: np.ndarray):
        """``E^T lam``, the forces ``P_C(E^T lam)``, the gradient and ``phi`` at each row of ``lam``.

        The products are einsum's loops, not BLAS: its threads cost more than
        they earn on these thin matrices.
        """
        v = np.einsum("si,ij->sj", lam, self.E)
        f = project_cones(v.reshape(len(lam), self.K, 3), self.mu).reshape(len(lam), 3 * self.K)
        phi = np.einsum("si,si->s", lam, c) - 0.5 * np.einsum("si,si->s", f, f)
        return v, f, c - np.einsum("sj,ij->si", f, self.E), phi

    def newton_direction(self, v: np.ndarray, g: np.ndarray) -> np.ndarray:
        """``(E J E^T + eps I)^-1 g``, ``eps`` a hair of the trace (``E J E^T`` may be singular)."""
        n = len(g)
        inside, W, Q = projection_jacobian(v.reshape(n, self.K, 3), self.mu)
        # E_k W_k and E_k Q_k, (6, 2K, n): the steps on the last axis keep numpy's inner loops long.
        R = np.concatenate([W, Q], axis=1).transpose(2, 1, 0)
        UV = self.E_twice[0] * R[0] + self.E_twice[1] * R[1] + self.E_twice[2] * R[2]
        UV = UV.transpose(2, 1, 0)  # (n, 2K, 6)
        H = np.einsum("sk,kij->sij", inside, self.G) + np.matmul(UV.transpose(0, 2, 1), UV)
        trace = np.einsum("sii->s", H)
        eps = (1e-8 * np.minimum(np.abs(g).max(axis=1), 1.0) + 1e-14) * (1.0 + trace)
        return solve_spd(H + eps[:, None, None] * np.eye(6), g)


def kkt_residuals(E: np.ndarray, mu: float, c: np.ndarray, f: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Largest KKT residual of ``(f, lam)`` per step, each relative to its scale.

    Primal: ``E f = c`` and ``f`` in ``C`` (relative to ``max(1, |c|)``);
    dual: ``z = f - E^T lam`` in the dual cone, ``mu ||z_t|| <= z_n``
    (relative to ``max(1, |z|)``); complementarity ``f . z = 0`` (relative to
    ``max(1, |f|) max(1, |z|)``). Together these make ``f`` the minimiser.
    """
    S, K = len(c), E.shape[1] // 3
    scale = np.maximum(1.0, np.abs(c).max(axis=1))
    fb = f.reshape(S, K, 3)
    zb = (f - lam @ E).reshape(S, K, 3)
    f_norm = np.maximum(1.0, np.sqrt(np.einsum("ski,ski->s", fb, fb)))
    z_norm = np.maximum(1.0, np.sqrt(np.einsum("ski,ski->s", zb, zb)))
    primal = np.abs(f @ E.T - c).max(axis=1) / scale
    cone = np.maximum(np.hypot(fb[..., 1], fb[..., 2]) - mu * fb[..., 0], 0.0).max(axis=1) / scale
    dual = np.maximum(mu * np.hypot(zb[..., 1], zb[..., 2]) - zb[..., 0], 0.0).max(axis=1) / z_norm
    gap = np.abs(np.einsum("ski,ski->s", fb, zb)) / (f_norm * z_norm)
    return np.max([primal, cone, dual, gap], axis=0)


def least_squeeze_newton(E: np.ndarray, mu: float, c: np.ndarray, f0: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Least-squeeze forces of a stack of steps of one grasp, and which are certified.

    Parameters
    ----------
    E : (6, 3K) array
        Equilibrium columns of the cups' ``(Fn_k, t_uk, t_vk)``.
    mu : float
        Friction coefficient [-].
    c : (S, 6) array
        Wrench to balance at each step, that of the vacuum taken off [N, N m].
    f0 : (S, 3K) array
        A guess of the forces (the solver's stage 1 forces) [N].

    Returns
    -------
    f : (S, 3K) array
        The forces [N] (meaningful where certified).
    certified : (S,) bool array
        Where :func:`kkt_residuals` is at most :data:`KKT_RTOL`.
    """
    dual = _Dual(E, mu)
    lam = np.einsum("sj,ij->si", f0, np.linalg.pinv(E.T))
    v, f, g, phi = dual.evaluate(lam, c)
    tol = KKT_RTOL * np.maximum(1.0, np.abs(c).max(axis=1))
    active = np.flatnonzero(np.abs(g).max(axis=1) > tol)
    for _ in range(MAX_NEWTON_ITERATIONS):
        if len(active) == 0:
            break
        d = dual.newton_direction(v[active], g[active])
        lam[active], v[active], f[active], g[active], phi[active] = _line_search(
            dual, lam[active], c[active], g[active], phi[active], d)
        active = active[np.abs(g[active]).max(axis=1) > tol[active]]
    certified = kkt_residuals(E, mu, c, f, lam) <= KKT_RTOL
    return f, certified


def _line_search(dual: _Dual, lam, c, g, phi, d):
    """Backtracking along ``d`` until ``phi`` rises by Armijo's fraction (within its round-off) or ``|g|`` halves."""
    step = np.ones(len(lam))
    slope = np.einsum("si,si->s", g, d)
    g_max = np.abs(g).max(axis=1)
    new_lam = lam + d
    v, f, g_new, phi_new = dual.evaluate(new_lam, c)
    pending = np.arange(len(lam))
    for _ in range(MAX_HALVINGS):
        p = pending
        noise = 1e-13 * (np.abs(np.einsum("si,si->s", new_lam[p], c[p])) + np.einsum("si,si->s", f[p], f[p]))
        rises = phi_new[p] >= phi[p] + ARMIJO * step[p] * slope[p] - noise
        pending = p[~(rises | (np.abs(g_new[p]).max(axis=1) < 0.5 * g_max[p]))]
        if len(pending) == 0:
            break
        step[pending] *= 0.5
        new_lam[pending] = lam[pending] + step[pending, None] * d[pending]
        v[pending], f[pending], g_new[pending], phi_new[pending] = dual.evaluate(new_lam[pending], c[pending])
    return new_lam, v, f, g_new, phi_new
