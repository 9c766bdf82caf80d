"""Sizing decisions: which cup, how fast, and what if a cup is lost.

* :func:`size` solves a scenario and picks the smallest catalogued cup whose
  capacity / S covers the peak MVF (:func:`polypus.cups.select_cup`).
* :func:`fastest` finds the smallest factor ``s`` on the motion's durations
  (holds unchanged; through :func:`polypus.pipeline.build_kinematics`, so any
  motion type) for which the peak MVF stays within capacity / S.
* :func:`robust` solves the trajectory once per loss case (each cup, or each
  pair of cups, made inactive) and reports the worst.

Why bisection on the time scale is sound: at a given pose of the path the
dynamic part of the required wrench (``m a_G``, ``I alpha``,
``omega x I omega``) scales with ``u = 1 / s**2`` while gravity does not, so
the wrench is affine in ``u``. The MVF is the value of a conic program whose
right-hand side is that wrench, hence convex in it; the peak over the path is
a maximum of convex functions, so it is convex in ``u``. Its sub-level sets
are intervals: when the quasi-static peak (``u = 0``) is within capacity,
the safe time scales are ``[s*, inf)`` and bisection finds ``s*``. The peak
need not be monotone, though (the dynamics can relieve a pose, and on a
fixed time step the sampled peak is slightly jagged); :func:`fastest`
checks it on every time scale it evaluated and says where it is not. Where
the quasi-static peak exceeds capacity / S, slow motions fail; if some
faster motion holds (a speed window), both edges of the window are found,
otherwise the answer is "impossible at any speed".
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from .cups import (DEFAULT_SAFETY_FACTOR, DEFAULT_VACUUM_KPA, Catalogue, Cup, Selection,
                   check_safety_factor, check_vacuum_kPa, select_cup)
from .mvf import DEFAULT_SOLVER, required_wrench, solve_mvf
from .pipeline import (ScenarioResult, build_body, build_grasp, build_gripper, build_kinematics,
                       solve_scenario, wrench_along)
from .scenario import Scenario, ScenarioError


def solver_available(name: str) -> bool:
    """Whether :func:`polypus.mvf.solve_mvf` knows the solver ``name``."""
    p = np.array([[0.0, 0.0, 0.0]])
    n = np.array([[0.0, 1.0, 0.0]])
    wrench = np.array([[0.0, 1.0, 0.0, 0.0, 0.0, 0.0]])
    try:
        solve_mvf(p, n, 0.5, wrench, solver=name)
    except ValueError as exc:
        if str(exc).startswith("solver must be one of"):
            return False
        raise
    return True


def preferred_solver() -> str:
    """``"fast"`` where it is registered in :func:`polypus.mvf.solve_mvf`, else the default solver."""
    return "fast" if solver_available("fast") else DEFAULT_SOLVER


# ----------------------------------------------------------------------------- size

@dataclass(frozen=True)
class SizingResult:
    """Peak MVF of a scenario and the cup chosen for it."""

    result: ScenarioResult
    selection: Selection

    def summary(self) -> dict:
        s, cup = self.selection, self.selection.cup
        return {
            "scenario": self.result.name,
            "feasible": self.result.feasible,
            "peak_mvf_N": self.result.peak_mvf_N if self.result.feasible else None,
            "peak_time_s": self.result.peak_time_s if self.result.feasible else None,
            "vacuum_kPa": s.vacuum_kPa,
            "safety_factor": s.safety_factor,
            "required_capacity_N": s.required_capacity_N if self.result.feasible else None,
            "selected_cup": None if cup is None else cup.name,
            "capacity_N": s.capacity_N,
            "margin_N": s.margin_N,
            "achieved_safety_factor": s.achieved_safety_factor,
        }


def size(
    scenario: Scenario,
    catalogue: Catalogue,
    vacuum_kPa: float = DEFAULT_VACUUM_KPA,
    safety_factor: float = DEFAULT_SAFETY_FACTOR,
    solver: str = DEFAULT_SOLVER,
    dt_s: float | None = None,
) -> SizingResult:
    """Solve ``scenario`` and select the smallest cup with ``capacity / S >= peak MVF``.

    Parameters
    ----------
    scenario : Scenario
    catalogue : Catalogue
    vacuum_kPa : float
        Gauge vacuum [kPa]; capacities scale with its magnitude.
    safety_factor : float
        ``S >= 1``.
    solver : str
    dt_s : float, optional
        Time step [s]; default the scenario's.
    """
    check_vacuum_kPa(vacuum_kPa)
    check_safety_factor(safety_factor)
    result = solve_scenario(scenario, solver=solver, dt_s=dt_s)
    return SizingResult(result, select_cup(catalogue, result.peak_mvf_N, vacuum_kPa, safety_factor))


# -------------------------------------------------------------------------- fastest

def quasi_static_peak_N(scenario: Scenario, solver: str = DEFAULT_SOLVER, dt_s: float | None = None) -> float:
    """Peak MVF along the scenario's poses with all dynamics removed (the slow limit) [N].

    The poses (gravity in the object frame) are those of the motion; velocity
    and accelerations are set to zero, which is the limit of an infinite
    time scale.
    """
    body = build_body(scenario)
    grasp = build_grasp(scenario, build_gripper(scenario), body)
    if not grasp.active.any():
        raise ScenarioError(f"{scenario.name}: no cup touches the object ({grasp.reason[0]})")
    k = build_kinematics(scenario, dt_s)
    zero = np.zeros_like(k.g_G)
    wrench = required_wrench(body.mass_kg, body.inertia_G, zero, k.g_G, zero, zero)
    return float(solve_mvf(grasp.active_p_G, grasp.active_n_G, scenario.mu, wrench, solver=solver).mvf_N.max())


@dataclass(frozen=True)
class FastestResult:
    """Outcome of :func:`fastest`.

    Attributes
    ----------
    possible : bool
    time_scale : float or None
        Smallest safe factor on the motion's durations (the safe end of the
        final bisection bracket).
    total_time_s : float or None
        Total time of the motion at that scale, holds included [s].
    peak_mvf_N : float or None
        Peak MVF at that scale [N].
    limit_N : float
        ``capacity / S`` [N].
    quasi_static_peak_N : float
    max_time_scale : float or None
        Upper edge of a speed window (where slower motions fail too), else None.
    monotone : bool
        Whether the peak was non-increasing in the time scale over every
        evaluated time scale.
    non_monotone_between : list of (float, float)
        Neighbouring evaluated time scales where the peak rose with the scale.
    evaluations : list of (float, float)
        ``(time_scale, peak_mvf_N)`` of every solve, sorted by time scale.
    message : str
    """

    possible: bool
    time_scale: float | None
    total_time_s: float | None
    peak_mvf_N: float | None
    limit_N: float
    quasi_static_peak_N: float
    max_time_scale: float | None
    monotone: bool
    non_monotone_between: list
    evaluations: list
    message: str
    cup: str = ""
    capacity_N: float = math.nan
    safety_factor: float = 1.0

    def summary(self) -> dict:
        return {
            "possible": self.possible,
            "time_scale": self.time_scale,
            "total_time_s": self.total_time_s,
            "peak_mvf_N": self.peak_mvf_N,
            "cup": self.cup,
            "capacity_N": self.capacity_N,
            "safety_factor": self.safety_factor,
            "limit_N": self.limit_N,
            "quasi_static_peak_N": self.quasi_static_peak_N,
            "max_time_scale": self.max_time_scale,
            "monotone": self.monotone,
            "non_monotone_between": [list(p) for p in self.non_monotone_between],
            "evaluations": [list(p) for p in self.evaluations],
            "message": self.message,
        }


@dataclass
class _PeakOracle:
    """Peak MVF as a function of the time scale, memoised."""

    scenario: Scenario
    solver: str
    dt_s: float | None
    cache: dict = field(default_factory=dict)

    def result(self, s: float) -> ScenarioResult:
        if s not in self.cache:
            self.cache[s] = solve_scenario(self.scenario, self.solver, self.dt_s, time_scale=s)
        return self.cache[s]

    def peak(self, s: float) -> float:
        return self.result(s).peak_mvf_N  # inf where the grasp cannot hold


def _bisect(oracle: _PeakOracle, s_fail: float, s_ok: float, limit: float, rtol: float) -> tuple[float, float]:
    """Shrink the bracket (fails at ``s_fail``, holds at ``s_ok``) to a relative width ``rtol``."""
    while abs(s_ok - s_fail) > rtol * s_ok:
        mid = math.sqrt(s_fail * s_ok)
        if oracle.peak(mid) <= limit:
            s_ok = mid
        else:
            s_fail = mid
    return s_fail, s_ok


def _edge(oracle: _PeakOracle, s_ok: float, limit: float, factor: float, bound: float, rtol: float):
    """From a safe scale, step by ``factor`` until the peak exceeds ``limit``; bisect that edge.

    Returns the safe end of the edge, or None if ``bound`` was reached while still safe.
    """
    s = s_ok
    while True:
        nxt = s * factor
        if (factor < 1 and nxt < bound) or (factor > 1 and nxt > bound):
            return None
        if oracle.peak(nxt) > limit:
            return _bisect(oracle, nxt, s, limit, rtol)[1]
        s = nxt


def _monotonicity(evaluations: list[tuple[float, float]], rtol: float = 1e-6) -> list[tuple[float, float]]:
    """Pairs of neighbouring time scales where the peak rose with the scale."""
    bad = []
    for (s0, p0), (s1, p1) in zip(evaluations, evaluations[1:]):
        if np.isfinite(p1) and p1 > p0 + rtol * max(1.0, abs(p0)):
            bad.append((s0, s1))
    return bad


def fastest(
    scenario: Scenario,
    cup: Cup,
    vacuum_kPa: float = DEFAULT_VACUUM_KPA,
    safety_factor: float = DEFAULT_SAFETY_FACTOR,
    solver: str = DEFAULT_SOLVER,
    dt_s: float | None = None,
    rtol: float = 1e-3,
    min_time_scale: float = 1e-3,
    max_time_scale: float = 64.0,
) -> FastestResult:
    """Smallest time scale on the motion's durations for which peak MVF <= capacity / S.

    Parameters
    ----------
    scenario : Scenario
    cup : Cup
    vacuum_kPa : float
        Gauge vacuum [kPa].
    safety_factor : float
        ``S >= 1``.
    solver : str
    dt_s : float, optional
        Time step [s], the same at every time scale (so that
        ``polypus solve --time-scale`` reproduces the answer); default the scenario's.
    rtol : float
        Relative width of the final bisection bracket on the time scale.
    min_time_scale, max_time_scale : float
        Search bounds on the time scale.

    Returns
    -------
    FastestResult
    """
    check_vacuum_kPa(vacuum_kPa)
    check_safety_factor(safety_factor)
    capacity = cup.capacity_N(vacuum_kPa)
    limit = capacity / safety_factor
    oracle = _PeakOracle(scenario, solver, dt_s)
    qs = quasi_static_peak_N(scenario, solver, dt_s)
    seed = _find_safe_seed(oracle, limit, qs <= limit, max_time_scale)
    common = dict(limit_N=limit, quasi_static_peak_N=qs, cup=cup.name, capacity_N=capacity,
                  safety_factor=safety_factor)
    if seed is None:
        why = (f"impossible at any speed: the quasi-static peak {qs:.2f} N exceeds capacity / S = {limit:.2f} N"
               if qs > limit else
               f"no safe time scale up to {max_time_scale:g} although the quasi-static peak {qs:.2f} N "
               f"is within {limit:.2f} N: raise max_time_scale")
        return _finish(oracle, False, None, None, why, **common)
    s_star = _edge(oracle, seed, limit, 0.5, min_time_scale, rtol)
    if s_star is None:
        return _finish(oracle, False, None, None,
                       f"still holds at the smallest time scale searched ({min_time_scale:g})", **common)
    s_max = None
    note = ""
    if qs > limit:  # a speed window: slower motions fail again
        s_max = _edge(oracle, seed, limit, 2.0, max_time_scale, rtol)
        note = (f"; slower motions fail (quasi-static peak {qs:.2f} N > {limit:.2f} N): safe only up to "
                f"time scale {s_max:.4g}" if s_max is not None else "")
    return _finish(oracle, True, s_star, s_max, "holds" + note, **common)


def _find_safe_seed(oracle: _PeakOracle, limit: float, slow_limit_ok: bool, max_time_scale: float):
    """A time scale at which the motion holds, or None."""
    if oracle.peak(1.0) <= limit:
        return 1.0
    if slow_limit_ok:  # convexity in 1/s^2: slowing down must eventually hold
        s = 1.0
        while s * 2 <= max_time_scale:
            s *= 2
            if oracle.peak(s) <= limit:
                return s
        return None
    for s in (2.0, 0.5, 4.0, 0.25):  # look for a speed window
        if s <= max_time_scale and oracle.peak(s) <= limit:
            return s
    return None


def _finish(oracle, possible, s_star, s_max, message, **common) -> FastestResult:
    evaluations = sorted((s, r.peak_mvf_N) for s, r in oracle.cache.items())
    bad = _monotonicity(evaluations)
    if bad:
        message += ("; the peak is not monotone in the time scale between "
                    + ", ".join(f"{a:.4g}-{b:.4g}" for a, b in bad))
    if s_star is None:
        return FastestResult(False, None, None, None, max_time_scale=s_max, monotone=not bad,
                             non_monotone_between=bad, evaluations=evaluations, message=message, **common)
    r = oracle.result(s_star)
    return FastestResult(possible, s_star, float(r.kinematics.t_s[-1]), r.peak_mvf_N, max_time_scale=s_max,
                         monotone=not bad, non_monotone_between=bad, evaluations=evaluations,
                         message=message, **common)


# --------------------------------------------------------------------------- robust

@dataclass(frozen=True)
class LossCase:
    """One loss case: the cups lost (0-based) and the resulting peak MVF [N] (inf: cannot hold)."""

    lost: tuple[int, ...]
    peak_mvf_N: float
    first_infeasible_time_s: float | None

    @property
    def lost_1based(self) -> list[int]:
        return [k + 1 for k in self.lost]


@dataclass(frozen=True)
class RobustResult:
    """Outcome of :func:`robust`: every loss case, and the worst."""

    scenario: str
    lose: int
    nominal_peak_mvf_N: float
    cases: tuple[LossCase, ...]
    cup: Cup | None = None
    capacity_N: float | None = None
    safety_factor: float = DEFAULT_SAFETY_FACTOR

    @property
    def worst(self) -> LossCase:
        return max(self.cases, key=lambda c: c.peak_mvf_N)

    def tied_worst(self, rtol: float = 1e-6) -> list[LossCase]:
        """Loss cases within ``rtol`` of the worst (mirror-symmetric cups tie)."""
        w = self.worst.peak_mvf_N
        if not np.isfinite(w):
            return [c for c in self.cases if not np.isfinite(c.peak_mvf_N)]
        return [c for c in self.cases if c.peak_mvf_N >= w - rtol * max(1.0, w)]

    @property
    def holds_with_safety(self) -> bool | None:
        if self.cup is None:
            return None
        return bool(self.worst.peak_mvf_N * self.safety_factor <= self.capacity_N)

    def summary(self) -> dict:
        w = self.worst
        fin = lambda v: float(v) if np.isfinite(v) else None  # noqa: E731
        return {
            "scenario": self.scenario,
            "lose": self.lose,
            "nominal_peak_mvf_N": fin(self.nominal_peak_mvf_N),
            "worst_peak_mvf_N": fin(w.peak_mvf_N),
            "worst_feasible": bool(np.isfinite(w.peak_mvf_N)),
            "worst_lost_cups": w.lost_1based,
            "tied_worst_lost_cups": [c.lost_1based for c in self.tied_worst()],
            "cup": None if self.cup is None else self.cup.name,
            "capacity_N": self.capacity_N,
            "safety_factor": self.safety_factor,
            "holds_with_safety": self.holds_with_safety,
            "cases": [{"lost_cups": c.lost_1based, "peak_mvf_N": fin(c.peak_mvf_N),
                       "first_infeasible_time_s": c.first_infeasible_time_s} for c in self.cases],
        }


def robust(
    scenario: Scenario,
    lose: int = 1,
    cup: Cup | None = None,
    vacuum_kPa: float = DEFAULT_VACUUM_KPA,
    safety_factor: float = DEFAULT_SAFETY_FACTOR,
    solver: str = DEFAULT_SOLVER,
    dt_s: float | None = None,
) -> RobustResult:
    """Peak MVF with each cup (``lose=1``) or each pair of cups (``lose=2``) inactive.

    The grasp and the required wrench are built once; each loss case is one
    solve with the grasp's :meth:`~polypus.closure.Grasp.without_cups`. Only
    cups that hold in the nominal grasp are taken out.

    Parameters
    ----------
    scenario : Scenario
    lose : {1, 2}
        How many cups are lost at once.
    cup : Cup, optional
        Cup to check with the safety factor against the worst case.
    vacuum_kPa, safety_factor : float
    solver : str
    dt_s : float, optional
    """
    if lose not in (1, 2):
        raise ScenarioError(f"lose must be 1 or 2 (cups lost at once), got {lose}")
    check_vacuum_kPa(vacuum_kPa)
    check_safety_factor(safety_factor)
    body = build_body(scenario)
    grasp = build_grasp(scenario, build_gripper(scenario), body)
    active = [int(k) for k in grasp.active_indices]
    if len(active) == 0:
        raise ScenarioError(f"{scenario.name}: no cup touches the object ({grasp.reason[0]})")
    kin = build_kinematics(scenario, dt_s)
    wrench = wrench_along(body, kin)
    nominal = solve_mvf(grasp.active_p_G, grasp.active_n_G, scenario.mu, wrench, solver=solver)
    cases = []
    for lost in itertools.combinations(active, lose):
        g = grasp.without_cups(lost)
        if not g.active.any():
            cases.append(LossCase(lost, math.inf, float(kin.t_s[0])))
            continue
        sol = solve_mvf(g.active_p_G, g.active_n_G, scenario.mu, wrench, solver=solver)
        bad = np.flatnonzero(~sol.feasible)
        cases.append(LossCase(lost, float(sol.mvf_N.max()), float(kin.t_s[bad[0]]) if len(bad) else None))
    if not cases:
        raise ScenarioError(f"lose must be at most the number of active cups ({len(active)}), got {lose}")
    capacity = None if cup is None else cup.capacity_N(vacuum_kPa)
    return RobustResult(scenario.name, lose, float(nominal.mvf_N.max()), tuple(cases), cup, capacity,
                        safety_factor)


__all__ = ["SizingResult", "size", "quasi_static_peak_N", "FastestResult", "fastest", "LossCase",
           "RobustResult", "robust", "solver_available",
           "preferred_solver"]
