"""The stable contact model: the paper's MVF plus strong stability.

The paper's MVF asks that *some* set of cup forces balances the load (weak
stability). A gripper with rigid pads and no preload also needs that *no*
motion of the object relative to the locked gripper can start (strong
stability, Pang and Trinkle, "Complementarity formulations and existence of
solutions of dynamic multi-rigid-body contact problems with Coulomb
friction", Math. Programming 73, 1996; for grasps, Pang, Trinkle and Lo, "A
complementarity approach to a quasistatic multi-rigid-body contact problem",
1996). The MVF of this model is

    MVF_stable = max(MVF_rigid, sup {Fv : an escape motion exists at Fv}).

An *escape motion* at a vacuum force ``Fv`` is a twist ``v = (d, theta)`` of
the object (velocity of G and angular velocity) with forces that satisfy,
quasi-statically, at every cup ``k`` (contact velocity ``c_k = d + theta x p_k``,
separation speed ``s_k = -n_k . c_k``, sliding velocity ``w_k`` its tangent
part):

* unilateral contact: ``s_k >= 0`` (a pad cannot be penetrated),
  ``Fn_k >= 0`` (the rim only pushes) and ``s_k Fn_k = 0`` (a pad pushes only
  where the object stays on it); the vacuum pulls with ``Fv`` either way;
* Coulomb friction with maximum dissipation on a friction pyramid of
  ``N`` sides, edges ``e_kj``, in the complementarity form of Stewart and
  Trinkle (1996): ``t_k = sum_j beta_kj e_kj``, ``beta_kj >= 0``,
  ``e_kj . w_k + lambda_k >= 0`` complementary to ``beta_kj``,
  ``mu Fn_k - sum_j beta_kj >= 0`` complementary to ``lambda_k >= 0``;
* equilibrium: the cup forces balance the required wrench ``w``;
* positive work of the load, ``-w . v > 0`` (the load is ``-w``); without
  it, motions that no load drives would fit at any ``Fv``.

The complementarity conditions are written with binary variables and big-M
bounds, one mixed-integer linear program (MILP) per step solved by HiGHS
through :func:`scipy.optimize.milp`, maximising ``Fv`` subject to
``Fv >= MVF_rigid`` (only an escape above the rigid MVF changes the answer;
an infeasible MILP proves there is none).

Assumptions (stated, and what they cost):

* quasi-static: the inertial load is the required wrench of the planned
  motion; the escape is a first-order (velocity) motion, so a grasp that
  only second-order geometry (curvature) holds is not credited;
* the pyramid's edges are inscribed in the friction circle (Stewart and
  Trinkle's pyramid): friction is under-estimated by up to ``1 - cos(pi/N)``
  (29 % for 4 sides at the diagonals), which can only add escapes, so the
  check errs on the safe side; ``pyramid_sides`` refines it;
* scaling: the twist is normalised (``|d_i|, |L theta_i| <= 1``, ``L`` the
  largest cup distance from G) and the load's work is at least
  ``WORK_FRACTION`` of its largest possible value ``|w|``; forces are bounded
  by ``FORCE_BOUND`` times the load (an escape that needs larger contact
  forces is not found, and one at ``Fv`` at the bound is reported as
  unbounded: the step cannot be held);
* screening: a grasp whose cup normals are all parallel (a flat grasp) is
  taken as strongly stable at the rigid MVF (no escape check; checked
  against the unscreened MILP in tests/contact/test_stable.py). Every
  other grasp is checked at every step (a screen on the rigid optimum's
  pushes misses escapes, see :func:`escape_check_steps`);
* budget: at most ``max_milps`` MILPs per trajectory, spread evenly; the
  other steps try the contact modes of the nearest MILP steps as LPs, and
  a MILP that reaches its node limit (``MILP_NODE_LIMIT``, deterministic: the
  same answer on a loaded machine) returns the best escape found. Both
  can under-estimate the escape (the status says where); the validation
  (tests/validation/test_contact_models.py) is run with these settings.
  ``max_milps=0`` lifts the budget: every step that needs the check gets
  its MILP (proved unless the node limit is reached).

Speed (:mod:`polypus.contact.stable_milp`): a tighter formulation with a
power cut, the pivot modes and the modes of earlier steps as LPs first (a
lower bound), the MILP only above that bound by its relative gap, and steps
whose wrench has the same direction (holds) solved once: the escape of a
direction scales with |w|.
"""

from __future__ import annotations

import numpy as np

from ..exceptions import InputError
from ..mvf.problem import MVFSolution
from .cone import solve_cone
from .settings import is_flat
from .stable_milp import (FORCE_BOUND, MILP_NODE_LIMIT, MILP_REL_GAP, MILP_TIME_LIMIT_S, WORK_FRACTION,  # noqa: F401 (re-exported)
                          EscapeProgram)

#: Most MILPs per trajectory (the other steps that need the check solve LPs).
DEFAULT_MAX_MILPS = 40
#: Contact modes of earlier steps kept and tried first, as LPs.
MODE_CACHE = 8


def _milp_steps(flagged: np.ndarray, rigid_mvf_N: np.ndarray, max_milps: int | None) -> np.ndarray:
    """Steps that get the full MILP: evenly spread, plus the rigid peak and the last flagged step.

    ``max_milps = 0``: every flagged step.
    """
    limit = DEFAULT_MAX_MILPS if max_milps is None else int(max_milps)
    if limit <= 0 or len(flagged) <= limit:
        return flagged
    pick = flagged[np.unique(np.linspace(0, len(flagged) - 1, limit).round().astype(int))]
    peak = flagged[np.argmax(rigid_mvf_N[flagged])]
    return np.union1d(pick, [peak, flagged[-1]])


def _direction_groups(program: EscapeProgram, wrench: np.ndarray, steps: np.ndarray) -> dict[int, int]:
    """For each step, the first step of ``steps`` whose unit wrench is the same (to 1e-9): holds share it."""
    heads: list[int] = []
    units: list[np.ndarray] = []
    out = {}
    for s in steps:
        ws, scale = program.unit_wrench(wrench[s])
        u = ws if scale > 0 else np.full(6, np.nan)  # no load: its own group
        near = np.flatnonzero(np.max(np.abs(np.array(units) - u), axis=1) <= 1e-9) if units else []
        if len(near):
            out[int(s)] = heads[int(near[0])]
        else:
            heads.append(int(s))
            units.append(u)
            out[int(s)] = int(s)
    return out


def _same_direction(program: EscapeProgram, wrench: np.ndarray, floor_N: np.ndarray, escape: np.ndarray,
                    notes: np.ndarray, s: int, head: int, modes: list, run_milp: bool) -> tuple[float, str]:
    """Step ``s`` from step ``head`` of the same wrench direction: its escape scaled by |w| where proved.

    The largest escape of a direction is homogeneous of degree 1 in |w|: a proved largest
    escape carries over scaled (below this step's floor: none above it); a proved "none
    above the floor" carries over where the floor, relative to |w|, is not lower (to 1e-6,
    the rigid solver's accuracy, well inside the MILP's gap). Otherwise ``s`` is solved as
    ``head`` was.
    """
    _, scale_s = program.unit_wrench(wrench[s])
    _, scale_h = program.unit_wrench(wrench[head])
    note = str(notes[head])
    if scale_s > 0 and scale_h > 0 and note in ("escape", "no escape", "escape up to the force bound"):
        v = escape[head] / scale_h
        if np.isfinite(v) and v * scale_s >= floor_N[s]:
            return v * scale_s, note + " (same direction as a solved step)"
        if np.isfinite(v) or v == -np.inf and floor_N[s] / scale_s >= floor_N[head] / scale_h * (1 - 1e-6):
            return -np.inf, "no escape (same direction as a solved step)"
        if v == np.inf:
            return np.inf, note + " (same direction as a solved step)"
    return program.escape_fv_N(wrench[s], floor_N[s], modes, run_milp=run_milp, mode_cache=MODE_CACHE)


def escape_check_steps(n_G: np.ndarray, mvf_N: np.ndarray) -> np.ndarray:
    """Steps that need the escape check: every held step, unless all cup normals are parallel.

    (A screen on the rigid optimum's pushes, the issue's suggestion, misses escapes: on
    ``paper-trapezoid-mu1.0`` the first step of the motion has an escape above the rigid MVF while
    the least-squeeze rigid optimum pushes nowhere; tests/contact/test_stable.py.)

    Parameters
    ----------
    n_G : (K, 3) array
    mvf_N : (S,) array
        Rigid MVF per step (``inf`` where it cannot hold: nothing to check).

    Returns
    -------
    (S,) bool array
    """
    if is_flat(n_G):
        return np.zeros(len(mvf_N), dtype=bool)
    return np.isfinite(mvf_N)


def solve_stable(
    p_G: np.ndarray,
    n_G: np.ndarray,
    mu: float,
    wrench: np.ndarray,
    max_push_N: float | None = None,
    pyramid_sides: int = 4,
    screen: bool = True,
    least_squeeze: bool = True,
    max_milps: int | None = None,
    reference: bool = False,
) -> MVFSolution:
    """MVF per step of the stable model (see the module notes).

    Parameters
    ----------
    p_G, n_G : (K, 3) arrays
        Contact points [m] and outward unit normals, object frame.
    mu : float
        Friction coefficient [-], > 0.
    wrench : (S, 6) array
        Required wrench per step [N, N m].
    max_push_N : float, optional
        Push bound of the rigid part [N] (the escape check ignores it).
    pyramid_sides : int
        Sides of the friction pyramid of the escape check (>= 3).
    screen : bool
        Skip the check on grasps whose normals are all parallel (False: check
        every step, for testing the screen).
    least_squeeze : bool
        Report the rigid least-squeeze forces at the stable MVF.
    max_milps : int, optional
        At most this many MILPs (default ``DEFAULT_MAX_MILPS``): evenly spread
        over the steps that need the check, plus the steps of the rigid peak
        and the last one; the other steps try the contact modes of the
        nearest MILP steps as linear programs (an escape found so is real, but
        one of a mode never seen is missed, and the status says so); 0: no
        budget, a MILP at every step that needs the check.
    reference : bool
        The straightforward MILP (:class:`EscapeProgram` with ``reference``:
        no cuts, no pivot modes, no shared directions), to check the fast
        path against.

    Returns
    -------
    MVFSolution
        The rigid model's forces (least squeeze) at the stable MVF; the
        status says where an escape raised the MVF.
    """
    if pyramid_sides < 3:
        raise InputError(f"pyramid_sides must be >= 3, got {pyramid_sides}")
    wrench = np.atleast_2d(np.asarray(wrench, dtype=float))
    rigid = solve_cone(p_G, n_G, mu, wrench, max_push_N=max_push_N, least_squeeze=True)
    S = len(wrench)
    check = escape_check_steps(n_G, rigid.mvf_N) if screen else np.isfinite(rigid.mvf_N)
    escape = np.full(S, -np.inf)
    notes = np.array(["rigid optimum holds (screened)"] * S, dtype=object)
    program = EscapeProgram(p_G, n_G, mu, pyramid_sides, reference) if check.any() else None
    flagged = np.flatnonzero(check)
    floor = rigid.mvf_N * (1 + 1e-9)
    rep = {} if reference or program is None else _direction_groups(program, wrench, flagged)
    heads = np.array(sorted(set(rep.values())), dtype=int) if rep else flagged
    milp_steps = _milp_steps(heads, rigid.mvf_N, max_milps)
    modes: list = []
    found: dict[int, np.ndarray] = {}
    for s in milp_steps:
        escape[s], notes[s] = program.escape_fv_N(wrench[s], floor[s], modes, mode_cache=MODE_CACHE)
        if program.last_mode is not None:
            found[s] = program.last_mode
    keys = np.array(sorted(found))
    for s in np.setdiff1d(heads, milp_steps):
        # Between MILP steps: the modes of the nearest MILP steps on either side, as LPs.
        near = [found[int(k)] for k in keys[np.argsort(np.abs(keys - s))[:2]]] if len(keys) else []
        escape[s], notes[s] = program.escape_fv_N(wrench[s], floor[s], near, run_milp=False)
    for s in np.setdiff1d(flagged, heads):
        escape[s], notes[s] = _same_direction(program, wrench, floor, escape, notes, int(s), rep[int(s)], modes,
                                              run_milp=rep[int(s)] in milp_steps)
    mvf = np.maximum(rigid.mvf_N, escape)
    finite = np.isfinite(mvf)
    sol = solve_cone(p_G, n_G, mu, wrench, max_push_N=max_push_N, least_squeeze=least_squeeze,
                     fv_floor_N=np.where(finite, mvf, 0.0))
    feasible = sol.feasible & finite
    status = np.array([f"{a}; stable: {b}" for a, b in zip(sol.status, notes)])
    out_mvf = np.where(feasible, sol.mvf_N, np.inf)
    return MVFSolution(out_mvf, feasible, np.where(feasible[:, None], sol.normal_N, np.nan),
                       np.where(feasible[:, None, None], sol.tangential_N, np.nan),
                       sol.at_friction_limit & feasible[:, None], sol.at_zero_normal & feasible[:, None], status)
