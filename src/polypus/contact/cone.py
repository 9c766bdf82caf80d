"""The cone programs of the rigid and compliant models, Clarabel called directly.

One layout serves both models and their options. Unknowns, in newtons::

    x = [Fv, (Fn_k, t_uk, t_vk [, tau_k / r, b_uk / r, b_vk / r])_k [, q]]

with the ring variables only under the ring option (:mod:`polypus.contact.ring`)
and the six displacement unknowns ``q = (d, L theta)`` only in the compliant
model (``L`` the largest cup distance from G, so that ``q`` is in one unit).

Constraints (Clarabel's form ``A x + s = b``, ``s`` in a cone):

* equilibrium, ``sum_k wrench_k(x) = w`` (zero cone, 6 rows);
* compliant: ``Fv - Fn_k = n_k . d + (p_k x n_k) . theta`` (zero cone, K rows);
* ``Fv >= 0``; rigid with a push bound: ``Fn_k <= Fv + max_push_N``;
* friction ``||(t_uk, t_vk [, tau_k / r])|| <= mu Fn_k`` and, with the ring,
  ``||b_k / r|| <= Fn_k / 2`` (second-order cones).

Stage 1 minimises ``Fv``. Stage 2 (the unique contact forces) fixes
``Fv = MVF (1 + UNIQUE_RTOL) + UNIQUE_ATOL_N`` (a hair above the optimum, so that
the set is not empty by round-off) and minimises the sum of the
squares of every contact force variable: a strictly convex objective over a
convex set has one minimiser, so the forces reported at the MVF are
reproducible, and it is the least-squeeze set (no internal squeeze is kept
that the load does not need). The data are built once per grasp; per step
only ``b`` changes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..mvf.problem import MVFSolution, classify_contacts, equilibrium_matrix, tangent_basis

from .least_squeeze import least_squeeze_newton
from .ring import ring_moment_directions

#: Stage 2 value of the vacuum force: the MVF times (1 + UNIQUE_RTOL) plus UNIQUE_ATOL_N.
UNIQUE_RTOL = 1e-7
UNIQUE_ATOL_N = 1e-9


@dataclass(frozen=True)
class ConeLayout:
    """Column indices and conic data of one grasp's program (no wrench yet).

    Attributes
    ----------
    K : int
        Cups.
    block : int
        Variables per cup (3, or 6 with the ring).
    n : int
        Unknowns.
    A : scipy.sparse.csc_matrix
        Constraint matrix, rows in cone order.
    b0 : (m,) array
        Right-hand side with a zero wrench.
    cones : tuple
        Cone sizes as (kind, size) pairs, kind in {"zero", "nonneg", "soc"}.
    fv_bound_row : int
        Row of ``Fv = bound`` (stage 2 only; -1 in stage 1).
    """

    K: int
    block: int
    n: int
    A: "scipy.sparse.csc_matrix"
    b0: np.ndarray
    cones: tuple
    fv_bound_row: int

    def fn_cols(self) -> np.ndarray:
        return 1 + self.block * np.arange(self.K)

    def force_cols(self) -> np.ndarray:
        """Every contact force variable (for the stage 2 objective)."""
        return (1 + np.arange(self.block * self.K)).astype(int)


def build_layout(
    p_G: np.ndarray,
    n_G: np.ndarray,
    mu: float,
    compliant: bool = False,
    max_push_N: float | None = None,
    ring_radius_m: float | None = None,
    stage2: bool = False,
) -> ConeLayout:
    """Conic data of the rigid or compliant program (see the module notes)."""
    import scipy.sparse as sp  # scipy.sparse: for Clarabel only (the least-squeeze stage's Newton needs none)

    p_G, n_G = np.atleast_2d(p_G).astype(float), np.atleast_2d(n_G).astype(float)
    K = len(p_G)
    ring = ring_radius_m is not None
    block = 6 if ring else 3
    n = 1 + block * K + (6 if compliant else 0)
    fn = 1 + block * np.arange(K)

    A_point = equilibrium_matrix(p_G, n_G)  # (6, 1 + 3K)
    eq = np.zeros((6, n))
    eq[:, 0] = A_point[:, 0]
    for k in range(K):
        eq[:, fn[k]:fn[k] + 3] = A_point[:, 1 + 3 * k:4 + 3 * k]
    if ring:
        moments = ring_moment_directions(n_G, tangent_basis(n_G), ring_radius_m)
        for k in range(K):
            eq[3:, fn[k] + 3:fn[k] + 6] = moments[k].T
    rows = [eq]
    b = [np.zeros(6)]
    cones = []
    n_zero = 6
    if compliant:
        L = max(float(np.max(np.linalg.norm(p_G, axis=1))), 1e-9)
        J = np.hstack([n_G, np.cross(p_G, n_G) / L])  # (K, 6)
        comp = np.zeros((K, n))
        comp[:, 0] = 1.0
        comp[np.arange(K), fn] = -1.0
        comp[:, n - 6:] = -J
        rows.append(comp)
        b.append(np.zeros(K))
        n_zero += K
    fv_bound_row = -1
    if stage2:  # Fv fixed at the MVF (a zero-cone row): the forces are those at that vacuum
        fv_bound_row = n_zero
        rows.append(np.eye(1, n, 0))
        b.append(np.zeros(1))
        n_zero += 1
    cones.append(("zero", n_zero))

    nonneg = [np.eye(1, n, 0) * -1.0]  # Fv >= 0
    nb = [np.zeros(1)]
    if max_push_N is not None:
        push = np.zeros((K, n))
        push[np.arange(K), fn] = 1.0
        push[:, 0] = -1.0
        nonneg.append(push)
        nb.append(np.full(K, float(max_push_N)))
    rows += nonneg
    b += nb
    cones.append(("nonneg", sum(len(r) for r in nonneg)))

    for k in range(K):
        size = 4 if ring else 3
        soc = np.zeros((size, n))
        soc[0, fn[k]] = -mu
        for j in range(1, size):
            soc[j, fn[k] + j] = -1.0
        rows.append(soc)
        b.append(np.zeros(size))
        cones.append(("soc", size))
        if ring:
            bend = np.zeros((3, n))
            bend[0, fn[k]] = -0.5
            bend[1, fn[k] + 4] = -1.0
            bend[2, fn[k] + 5] = -1.0
            rows.append(bend)
            b.append(np.zeros(3))
            cones.append(("soc", 3))
    return ConeLayout(K, block, n, sp.csc_matrix(np.vstack(rows)), np.concatenate(b), tuple(cones), fv_bound_row)


def _clarabel_cones(layout: ConeLayout) -> list:
    import clarabel

    kinds = {"zero": clarabel.ZeroConeT, "nonneg": clarabel.NonnegativeConeT, "soc": clarabel.SecondOrderConeT}
    return [kinds[kind](size) for kind, size in layout.cones]


def _solver(layout: ConeLayout, P, q: np.ndarray):
    import clarabel

    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.presolve_enable = False  # keep the rows fixed so that b may be updated
    return clarabel.DefaultSolver(P, q, layout.A, layout.b0.copy(), _clarabel_cones(layout), settings)


def solve_cone(
    p_G: np.ndarray,
    n_G: np.ndarray,
    mu: float,
    wrench: np.ndarray,
    compliant: bool = False,
    max_push_N: float | None = None,
    ring_radius_m: float | None = None,
    least_squeeze: bool = True,
    fv_floor_N: np.ndarray | None = None,
) -> MVFSolution:
    """MVF per step of the rigid or compliant model, with Clarabel.

    Parameters
    ----------
    p_G, n_G : (K, 3) arrays
        Contact points [m] and outward unit normals, object frame.
    mu : float
        Friction coefficient [-].
    wrench : (S, 6) array
        Required wrench per step [N, N m].
    compliant : bool
        Add the compliance rows (the compliant model).
    max_push_N : float, optional
        Bound on the net push of every cup [N].
    ring_radius_m : float, optional
        Ring radius [m] (the ring option).
    least_squeeze : bool
        Report the stage 2 forces (see the module notes).
    fv_floor_N : (S,) array, optional
        Report the forces at ``max(MVF, fv_floor_N)`` and that value as the
        MVF (the stable model: the rigid forces at the strong-stability MVF).

    Returns
    -------
    MVFSolution
        ``mvf_N`` the stage 1 optimum (``inf`` where infeasible); forces of
        stage 2, or of stage 1 where stage 2 is off or fails (its status then
        says so).
    """
    import clarabel
    import scipy.sparse as sp

    wrench = np.atleast_2d(np.asarray(wrench, dtype=float))
    S = len(wrench)
    opts = dict(compliant=compliant, max_push_N=max_push_N, ring_radius_m=ring_radius_m)
    one = build_layout(p_G, n_G, mu, **opts)
    K, block = one.K, one.block
    q1 = np.zeros(one.n)
    q1[0] = 1.0
    first = _solver(one, sp.csc_matrix((one.n, one.n)), q1)
    second = None
    if least_squeeze or fv_floor_N is not None:
        two = build_layout(p_G, n_G, mu, stage2=True, **opts)
        diag = np.zeros(two.n)
        diag[two.force_cols()] = 1.0
        second = _solver(two, sp.diags(diag).tocsc(), np.zeros(two.n))
        b2 = two.b0.copy()
    b1 = one.b0.copy()
    ok = (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved)
    mvf = np.full(S, np.inf)
    forces = np.full((S, K, block), np.nan)
    feasible = np.zeros(S, dtype=bool)
    status = np.empty(S, dtype=object)
    for s in range(S):
        b1[:6] = wrench[s]
        first.update(b=b1)
        sol = first.solve()
        status[s] = str(sol.status)
        if sol.status not in ok:
            continue
        x = np.asarray(sol.x)
        if not _balanced(one, x, b1):
            status[s] = f"{sol.status} but the wrench is not balanced (infeasible)"
            continue
        feasible[s] = True
        mvf[s] = max(x[0], 0.0)
        if fv_floor_N is not None:
            mvf[s] = max(mvf[s], float(fv_floor_N[s]))
        forces[s] = x[1:1 + block * K].reshape(K, block)
        if second is not None:
            b2[:6] = wrench[s]
            b2[two.fv_bound_row] = mvf[s] * (1 + UNIQUE_RTOL) + UNIQUE_ATOL_N
            second.update(b=b2)
            sol2 = second.solve()
            if sol2.status in ok:
                forces[s] = np.asarray(sol2.x)[1:1 + block * K].reshape(K, block)
            else:
                status[s] += f"; least-squeeze stage: {sol2.status} (stage 1 forces kept)"
    return _solution(mvf, feasible, forces, mu, status, ring_radius_m is not None)


#: Relative residual of the equality rows above which a returned point is not a solution.
BALANCE_RTOL = 1e-6


def _balanced(layout: ConeLayout, x: np.ndarray, b: np.ndarray) -> bool:
    """Whether ``x`` meets the zero-cone rows (equilibrium, compliance) to ``BALANCE_RTOL``.

    Clarabel may report "AlmostSolved" on a nearly infeasible step (a wrench just outside the range
    of the cups' wrenches); such a point is not accepted.
    """
    zero = layout.cones[0][1]
    r = (layout.A[:zero] @ x) - b[:zero]
    scale = max(1.0, float(np.abs(b[:6]).max()))
    return float(np.abs(r).max()) <= BALANCE_RTOL * scale


def _solution(mvf, feasible, forces, mu, status, ring: bool) -> MVFSolution:
    """MVFSolution from per-cup force blocks ``(Fn, t_u, t_v [, tau/r, b_u/r, b_v/r])``."""
    normal = forces[..., 0]
    tangential = forces[..., 1:3]
    # With the ring, the friction limit is on (t_u, t_v, tau / r) together.
    shear = forces[..., 1:4] if ring else tangential
    at_limit, at_zero = classify_contacts(mvf, normal, shear, float(mu))
    return MVFSolution(mvf, feasible, normal, tangential, at_limit, at_zero, np.asarray(status, dtype=str))


def least_squeeze_forces(
    p_G: np.ndarray,
    n_G: np.ndarray,
    mu: float,
    wrench: np.ndarray,
    solution: MVFSolution,
) -> MVFSolution:
    """The rigid model's least-squeeze forces at the MVF of an existing solution.

    For the paper's model solved by any solver of the registry: the MVF is
    kept, the forces (and the binding-cup flags) are replaced by those of
    stage 2 (see the module notes), so that what is written to CSV and JSON
    does not depend on the solver's path to the optimum. Every step is
    solved at once by the certified dual Newton method of
    :mod:`.least_squeeze` (about ten times faster than a cone program per
    step); the steps it does not certify go to Clarabel, one by one.

    Parameters
    ----------
    p_G, n_G, mu, wrench
        As :func:`solve_cone`.
    solution : MVFSolution
        The rigid model's solution (any solver).

    Returns
    -------
    MVFSolution
        Same ``mvf_N``, ``feasible`` and ``status`` (stage 2 failures noted).
    """
    wrench = np.atleast_2d(np.asarray(wrench, dtype=float))
    forces = np.concatenate([solution.normal_N[..., None], solution.tangential_N], axis=-1).copy()
    status = np.asarray(solution.status, dtype=object).copy()
    steps = np.flatnonzero(solution.feasible & np.isfinite(solution.mvf_N))
    fv_N = solution.mvf_N[steps] * (1 + UNIQUE_RTOL) + UNIQUE_ATOL_N
    A_eq = equilibrium_matrix(p_G, n_G)  # the equilibrium rows of build_layout(..., stage2=True)
    K = A_eq.shape[1] // 3
    guess = np.nan_to_num(forces[steps].reshape(len(steps), 3 * K))
    f, certified = least_squeeze_newton(A_eq[:, 1:], mu, wrench[steps] - fv_N[:, None] * A_eq[:, 0], guess)
    forces[steps[certified]] = f[certified].reshape(-1, K, 3)
    rest = steps[~certified]
    if len(rest):
        two = build_layout(p_G, n_G, mu, stage2=True)
        forces[rest], status[rest] = least_squeeze_clarabel(two, wrench[rest], fv_N[~certified], forces[rest],
                                                            status[rest])
    return _solution(solution.mvf_N, solution.feasible, forces, mu, status, ring=False)


def least_squeeze_clarabel(two: ConeLayout, wrench: np.ndarray, fv_N: np.ndarray, forces: np.ndarray,
                            status: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Stage 2 by Clarabel, step by step, at the vacuum forces ``fv_N``; where it fails the given forces are kept."""
    import clarabel
    import scipy.sparse as sp

    diag = np.zeros(two.n)
    diag[two.force_cols()] = 1.0
    second = _solver(two, sp.diags(diag).tocsc(), np.zeros(two.n))
    b2 = two.b0.copy()
    ok = (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved)
    forces, status = forces.copy(), status.copy()
    for s in range(len(wrench)):
        b2[:6] = wrench[s]
        b2[two.fv_bound_row] = fv_N[s]
        second.update(b=b2)
        sol = second.solve()
        if sol.status in ok:
            forces[s] = np.asarray(sol.x)[1:1 + 3 * two.K].reshape(two.K, 3)
        else:
            status[s] = f"{status[s]}; least-squeeze stage: {sol.status} (solver's forces kept)"
    return forces, status
