"""The escape MILP of the stable model (:mod:`polypus.contact.stable`): formulation and solve.

One grasp's program is built once (:class:`EscapeProgram`); per step only the
wrench (equilibrium right-hand side, work and power rows) and the floor on
``Fv`` change. Two formulations:

* ``reference=True``: the straightforward big-M MILP (one bound for every
  contact speed and every force), kept to check the fast one against;
* the default, the same feasible set, written tighter and cut:

  - per-row big-M from the actual bounds: ``s_k <= |sep_k|_1``,
    ``e_kj . w_k + lambda_k <= |slide_kj|_1 + max_j |slide_kj|_1`` for
    ``|nu_i| <= 1``, ``beta_kj <= mu FORCE_BOUND``;
  - symmetry cuts that only fix binaries which the continuous part leaves
    free: a cup off (``z_k = 0``, so ``Fn_k = beta_k = 0``) is "sliding"
    (``x_k = 1``) with no edge (``y_kj = 0``); a cup on and sticking
    (``x_k = 0``, so ``lambda_k = 0`` and ``w_k = 0``) may use every edge
    (``y_kj = 1``). Each fixes a binary whose other value only tightens a
    constraint, so no escape is lost;
  - the power cut. Equilibrium gives ``ws . nu = sum_k f_k . c_k`` with
    ``f_k = (Fv - Fn_k) n_k + t_k`` the cup force and ``c_k = G_k nu``; the
    complementarities give ``Fn_k s_k = 0`` and ``t_k . w_k = -mu Fn_k
    lambda_k``, so ``-ws . nu = Fv sum_k s_k + mu sum_k Fn_k lambda_k``:
    the load's power is what the vacuum (against separation) and friction
    dissipate. With ``Fv >= F0 >= 0`` every escape therefore satisfies the
    linear ``ws . nu + F0 sum_k s_k <= 0``. The LP relaxation of the big-M
    form bounds ``Fv`` only by the force bound, so the search is pure
    enumeration; the cut ties the twist to the floor and proves many
    floors infeasible at the root.

A *mode* is the binary vector; the LP of a fixed mode gives a real escape
(a lower bound on the MILP). The *pivot modes* (one cup on and sticking,
every other cup off: the object tips about one cup) are tried first as LPs;
on the paper's wraps one of them is the MILP's optimum at every step
checked. The MILP then only has to prove that no escape lies above the best
of them by more than its gap.
"""

from __future__ import annotations

import contextlib
import os
import sys
import warnings

import numpy as np

from ..mvf.problem import tangent_basis
from .elastic import point_maps

#: Contact forces and the vacuum force in an escape are bounded by this times |w| (big M).
FORCE_BOUND = 5.0
#: Least work of the load in an escape, as a fraction of |w| times the unit twist.
WORK_FRACTION = 1e-4
#: Work limit of one MILP, in branch-and-bound nodes (about 2 s on the paper's wraps): a node
#: limit, not a time limit, so that an unproved step gives the same answer on a loaded machine as on
#: an idle one. The time limit [s] is only a guard against a hang. Relative gap of the MILP.
MILP_NODE_LIMIT = 400
MILP_TIME_LIMIT_S = 60.0
MILP_REL_GAP = 1e-4
#: HiGHS options of the fast path: its primal heuristics off (the pivot and cached modes give the
#: incumbent; the MILP only has to prove), about 1.5x on the paper's wraps.
FAST_HIGHS_OPTIONS = {"mip_heuristic_effort": 0.0, "mip_heuristic_run_feasibility_jump": False,
                      "mip_heuristic_run_rens": False, "mip_heuristic_run_rins": False,
                      "mip_heuristic_run_root_reduced_cost": False, "mip_heuristic_run_shifting": False,
                      "mip_heuristic_run_zi_round": False}


@contextlib.contextmanager
def _quiet_stdout():
    """Silence C-level writes to file descriptor 1 (HiGHS prints a stray debug line through printf,
    which would corrupt ``--json`` output)."""
    try:
        fd = sys.__stdout__.fileno() if sys.__stdout__ is not None else 1
    except (AttributeError, OSError, ValueError):
        yield
        return
    if sys.stdout is not None:
        sys.stdout.flush()
    saved = os.dup(fd)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), fd)
            yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)


class _Rows:
    """Sparse-row builder: ``lo <= a . x <= hi``."""

    def __init__(self, n: int):
        self.n, self.rows, self.lo, self.hi = n, [], [], []

    def add(self, entries: list, lo: float = -np.inf, hi: float = np.inf) -> int:
        r = np.zeros(self.n)
        for i, v in entries:  # i: a column or a slice of columns
            r[i] += v
        self.rows.append(r)
        self.lo.append(lo)
        self.hi.append(hi)
        return len(self.rows) - 1


class EscapeProgram:
    """The escape MILP of one grasp (geometry fixed; the wrench changes per step).

    Unknowns (forces in units of |w|): ``Fv``, the scaled twist ``nu`` (6),
    ``Fn`` (K), ``beta`` (N K), ``lambda`` (K), binaries ``z`` (K: cup on),
    ``y`` (N K: edge used), ``x`` (K: sliding).

    Parameters
    ----------
    p_G, n_G : (K, 3) arrays
        Contact points [m] and outward unit normals, object frame.
    mu : float
    pyramid_sides : int
    reference : bool
        The straightforward formulation (no cuts, one big-M), for tests.
    """

    def __init__(self, p_G: np.ndarray, n_G: np.ndarray, mu: float, pyramid_sides: int = 4,
                 reference: bool = False):
        p_G, n_G = np.atleast_2d(p_G).astype(float), np.atleast_2d(n_G).astype(float)
        K, N = len(p_G), int(pyramid_sides)
        self.K, self.N, self.mu, self.reference = K, N, float(mu), bool(reference)
        self.L = max(float(np.max(np.linalg.norm(p_G, axis=1))), 1e-9)
        uv = tangent_basis(n_G)
        ang = 2 * np.pi * np.arange(N) / N
        self.edges = np.cos(ang)[None, :, None] * uv[:, None, 0] + np.sin(ang)[None, :, None] * uv[:, None, 1]
        self.G = point_maps(p_G / self.L)  # c_k = G_k nu, nu = (d, L theta)
        self.n_G = n_G
        self.last_mode: np.ndarray | None = None  # the mode of the last escape found by escape_fv_N
        self.i_fv, self.i_nu, self.i_fn = 0, 1, 7
        self.i_beta = self.i_fn + K
        self.i_lam = self.i_beta + N * K
        self.i_z = self.i_lam + K
        self.i_y = self.i_z + K
        self.i_x = self.i_y + N * K
        self.n = self.i_x + K
        self.sep = -np.einsum("ka,kai->ki", n_G, self.G)  # s_k = sep_k . nu
        self.slide = np.einsum("kja,kai->kji", self.edges, self.G)  # e_kj . w_k = slide_kj . nu
        rows = _Rows(self.n)
        self.eq_rows = self._equilibrium(rows)
        lam_ub = self._complementarity(rows)
        self.work_row = rows.add([], hi=-WORK_FRACTION)  # w . nu <= -WORK_FRACTION (set per step)
        self.power_row = None if self.reference else rows.add([], hi=0.0)  # w . nu + F0 sum s <= 0
        self.A = np.array(rows.rows)
        self.lo, self.hi = np.array(rows.lo), np.array(rows.hi)
        self._bounds(lam_ub)

    def _equilibrium(self, rows: _Rows) -> list[int]:
        """Six rows (rhs set per step): ``Fv sum_k G_k^T n_k - sum_k Fn_k G_k^T n_k + sum beta G^T e = ws``."""
        G, n_G = self.G, self.n_G
        vac = np.einsum("kai,ka->i", G, n_G)  # wrench of a unit pull at every cup
        out = []
        for i in range(6):
            e = {self.i_fv: vac[i]}
            for k in range(self.K):
                e[self.i_fn + k] = -(G[k].T @ n_G[k])[i]
                for j in range(self.N):
                    e[self.i_beta + self.N * k + j] = (G[k].T @ self.edges[k, j])[i]
            out.append(rows.add(list(e.items()), 0.0, 0.0))
        return out

    def _complementarity(self, rows: _Rows) -> np.ndarray:
        """Unilateral contact and maximum dissipation, big-M; returns the bound of each ``lambda_k``."""
        K, N, mu, MF = self.K, self.N, self.mu, FORCE_BOUND
        nu = slice(self.i_nu, self.i_nu + 6)
        Mv = 2.0 * np.sqrt(3.0)  # reference: bound of a contact speed component for |nu_i| <= 1
        lam_ub = np.full(K, Mv)
        for k in range(K):
            z, x, lam = self.i_z + k, self.i_x + k, self.i_lam + k
            fn, betas = self.i_fn + k, slice(self.i_beta + N * k, self.i_beta + N * (k + 1))
            Ms = Mv if self.reference else float(np.abs(self.sep[k]).sum())
            lam_ub[k] = Mv if self.reference else float(np.abs(self.slide[k]).sum(axis=1).max())
            rows.add([(nu, self.sep[k])], lo=0.0)  # s_k >= 0
            rows.add([(nu, self.sep[k]), (z, Ms)], hi=Ms)  # z_k = 1 -> s_k = 0
            rows.add([(fn, 1.0), (z, -MF)], hi=0.0)  # z_k = 0 -> Fn_k = 0
            for j in range(N):
                b, y = self.i_beta + N * k + j, self.i_y + N * k + j
                My = 2 * Mv if self.reference else float(np.abs(self.slide[k, j]).sum()) + lam_ub[k]
                Mb = MF if self.reference else mu * MF
                rows.add([(nu, self.slide[k, j]), (lam, 1.0)], lo=0.0)  # e . w + lambda >= 0
                rows.add([(nu, self.slide[k, j]), (lam, 1.0), (y, My)], hi=My)  # y = 1 -> e . w + lambda = 0
                rows.add([(b, 1.0), (y, -Mb)], hi=0.0)  # y = 0 -> beta = 0
                if not self.reference:
                    rows.add([(y, 1.0), (z, -1.0)], hi=0.0)  # off: no edge
                    rows.add([(y, 1.0), (z, -1.0), (x, 1.0)], lo=0.0)  # on and sticking: every edge
            rows.add([(fn, mu), (betas, -1.0)], lo=0.0)  # inside the pyramid
            rows.add([(fn, mu), (betas, -1.0), (x, mu * MF)], hi=mu * MF)  # x = 1 -> on its edge
            rows.add([(lam, 1.0), (x, -lam_ub[k])], hi=0.0)  # x = 0 -> lambda = 0
            if not self.reference:
                rows.add([(x, 1.0), (z, 1.0)], lo=1.0)  # off: sliding
        return lam_ub

    def _bounds(self, lam_ub: np.ndarray) -> None:
        K, MF = self.K, FORCE_BOUND
        lb, ub = np.zeros(self.n), np.full(self.n, MF)
        lb[self.i_nu:self.i_nu + 6], ub[self.i_nu:self.i_nu + 6] = -1.0, 1.0
        if not self.reference:
            ub[self.i_beta:self.i_lam] = self.mu * MF
        ub[self.i_lam:self.i_lam + K] = lam_ub
        ub[self.i_z:] = 1.0
        self.lb, self.ub = lb, ub
        self.integrality = np.zeros(self.n)
        self.integrality[self.i_z:] = 1
        self.c = np.zeros(self.n)
        self.c[self.i_fv] = -1.0

    def pivot_modes(self) -> list[np.ndarray]:
        """One mode per cup: that cup on and sticking (every edge), every other cup off."""
        K, N = self.K, self.N
        out = []
        for k in range(K):
            z, y, x = np.zeros(K), np.zeros((K, N)), np.ones(K)
            z[k], y[k], x[k] = 1.0, 1.0, 0.0
            out.append(np.concatenate([z, y.ravel(), x]))
        return out

    def solve(self, ws: np.ndarray, floor: float, mode: np.ndarray | None = None):
        """One HiGHS call on the unit wrench ``ws``: the MILP, or the LP of a fixed mode (binaries given).

        ``floor`` is the least ``Fv`` in units of |w| (the power cut uses it).
        """
        A = self.A.copy()
        lo, hi = self.lo.copy(), self.hi.copy()
        lo[self.eq_rows] = hi[self.eq_rows] = ws
        A[self.work_row, self.i_nu:self.i_nu + 6] = ws
        if self.power_row is not None:
            A[self.power_row, self.i_nu:self.i_nu + 6] = ws + max(floor, 0.0) * self.sep.sum(axis=0)
        lb, ub = self.lb.copy(), self.ub.copy()
        lb[self.i_fv] = floor
        integrality = self.integrality
        if mode is not None:
            lb[self.i_z:] = ub[self.i_z:] = mode
            integrality = np.zeros(self.n)
        import scipy.sparse as sp
        from scipy.optimize import Bounds, LinearConstraint, milp  # scipy.optimize: 0.25 s to import, only here

        options = {"node_limit": MILP_NODE_LIMIT, "time_limit": MILP_TIME_LIMIT_S, "mip_rel_gap": MILP_REL_GAP}
        if not self.reference and mode is None:
            options.update(FAST_HIGHS_OPTIONS)
        with _quiet_stdout(), warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Unrecognized options", category=RuntimeWarning)
            return milp(self.c, constraints=LinearConstraint(sp.csr_matrix(A), lo, hi),
                        integrality=integrality, bounds=Bounds(lb, ub), options=options)

    def unit_wrench(self, wrench: np.ndarray) -> tuple[np.ndarray, float]:
        """``(ws / |ws|, |ws|)`` with ``ws = (F, M / L)``; ``|ws| = 0`` for no load."""
        w = np.asarray(wrench, dtype=float)
        ws = np.concatenate([w[:3], w[3:] / self.L])
        scale = float(np.linalg.norm(ws))
        return (ws / scale if scale > 0 else ws), scale

    def escape_fv_N(self, wrench: np.ndarray, fv_floor_N: float, modes: list | None = None,
                    run_milp: bool = True, mode_cache: int = 8) -> tuple[float, str]:
        """Largest ``Fv`` >= ``fv_floor_N`` with an escape motion [N], or -inf if none.

        The contact modes (the binaries) of earlier escapes (``modes``, updated
        in place, the newest ``mode_cache`` kept) and, in the fast formulation,
        the pivot modes are tried first as linear programs; the MILP then looks
        for an escape above the best of them (fast: by more than its relative
        gap, so an infeasible MILP proves the best LP escape the largest
        within the gap). Where HiGHS reaches its node limit, the best escape
        found is returned and the status says it is not proved to be the
        largest.

        Returns
        -------
        fv_N : float
            ``-inf`` where no escape exists above the floor; ``inf`` where one
            exists up to the force bound (the step cannot be held).
        status : str
        """
        self.last_mode = None
        ws, scale = self.unit_wrench(wrench)
        if scale == 0.0:
            return -np.inf, "no load"
        floor = fv_floor_N / scale
        if floor >= FORCE_BOUND:
            return -np.inf, "rigid MVF beyond the force bound"
        modes = [] if modes is None else modes
        tried = list(modes)
        if run_milp and not self.reference:
            tried += [m for m in self.pivot_modes() if not any(np.array_equal(m, c) for c in modes)]
        best, best_mode = self._best_mode(ws, floor, tried)
        self.last_mode = best_mode
        if not run_milp:
            if not np.isfinite(best):
                return -np.inf, "no escape in the modes of the nearest MILP steps (LP only)"
            return best * scale, "escape (modes of the nearest MILP steps, LP only)"
        if best >= FORCE_BOUND * (1 - 1e-9):
            return np.inf, "escape up to the force bound"
        above = 1e-6 if self.reference else MILP_REL_GAP
        milp_floor = max(floor, best * (1 + above)) if np.isfinite(best) else floor
        res = self.solve(ws, milp_floor)
        proved = res.status in (0, 2)
        if res.x is not None and float(res.x[self.i_fv]) > best:
            best, best_mode = float(res.x[self.i_fv]), np.round(res.x[self.i_z:])
            self.last_mode = best_mode
        if best_mode is not None and not any(np.array_equal(best_mode, m) for m in modes):
            modes.append(best_mode)
            del modes[:-mode_cache]
        if not np.isfinite(best):
            return -np.inf, "no escape" if proved else "no escape found (node limit: not proved)"
        if best >= FORCE_BOUND * (1 - 1e-9):
            return np.inf, "escape up to the force bound"
        return best * scale, "escape" if proved else "escape (largest found in the node limit, not proved)"

    def _best_mode(self, ws: np.ndarray, floor: float, modes: list) -> tuple[float, np.ndarray | None]:
        """The largest escape ``Fv`` (units of |w|) over the LPs of the given modes, and its mode."""
        best, best_mode = -np.inf, None
        for mode in modes:
            res = self.solve(ws, floor, mode)
            if res.status == 0 and res.x is not None and float(res.x[self.i_fv]) > best:
                best, best_mode = float(res.x[self.i_fv]), mode
        return best, best_mode
