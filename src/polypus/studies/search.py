"""Grasp-location search: where on the object should the palm go?

The search samples palm placements over the object's surface, closes the
fingers for each (the scenario's closure settings), solves the MVF along the
scenario's whole trajectory and ranks the placements by their peak MVF.

Placements are drawn over faces and near sharp edges (:mod:`.placements`);
besides them:

* ``scenario``: the scenario's own grasp (always candidate 0), and
  ``refined``: local moves (shifts along the surface, turns about the normal)
  of the best candidates, kept while they lower the peak.

A *face* is a connected part of the surface without an edge sharper than the
crease angle (30 deg): every flat side of a prism, the whole of a sphere.
Faces are numbered by decreasing area; ``forbid_faces`` keeps the palm and
every active cup off them (delicate surfaces), and ``min_cups`` rejects
placements with fewer active cups.

The required wrench depends only on the body and the motion, so it is computed
once. The fingers of all placements are closed together
(:func:`~polypus.gripper.closure.close_fingers_many`); placements with the same
number of active cups are solved together by the batched fast solver
(:func:`polypus.mvf.registry.solve_mvf_many`), first on one probe sample, then
the best on more (:func:`pilot_steps`, :func:`confirm`).

Contact model: the ranking is by the scenario's contact model (``[contact]
model``; the CLI applies the sizing default, ``stable``). Every model but the
ring option is bounded below by the paper's (rigid) model at every step
(``compliant``, ``elastic``, ``stable`` and a push bound only remove force sets
or add conditions), so the rigid peak, and any model's peak on a subset of the
samples, are lower bounds of the model's full peak. :func:`confirm` climbs a
ladder of such bounds (:data:`LEVELS`) and evaluates the model itself only on
the candidates that can still reach the top: a stable grasp's MILPs are paid
for a handful of candidates, not for every placement, and the places shown are
exact under the model.

Physics note: with point contacts, cups that all lie on one line (a flat grasp
of two straight fingers) cannot produce a moment about that line; along a
3D path such a placement cannot hold, and it is reported with that reason.
A grasp whose cups face each other across the object (fingers wrapping both
sides of a narrow part) can hold by squeezing under the rigid model, with
locked hinges and friction, and may need no vacuum at all (the paper's model
allows any compressive cup force); the realistic models do not credit that
squeeze.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from ..contact import ContactSettings
from ..defaults import DEFAULT_SOLVER, MM
from ..exceptions import InputError
from ..geometry.surface import Surface, resolve_faces, surface_of
from ..gripper.closure import ClosureSettings, Grasp, close_fingers_many, palm_poses_on_surface
from ..gripper.model import Gripper
from ..mvf.problem import equilibrium_matrix, peak_step
from ..mvf.registry import resolve_solver, solve_mvf_many
from ..pipeline import prepare
from ..scenario.build import build_contact, closure_settings, path_from_spec, standoff_m, with_contact_model
from ..scenario.schema import Scenario
from ..scenario.files import load_scenario
from .candidates import Candidate, SearchResult, collinear, distinct
from .placements import Placement, sample_placements


#: Grasps solved on every switching sample to choose the probe and screening samples, and how near
#: its own peak a sample must bring one of them to be a screening sample (see :func:`pilot_steps`).
PILOT = 16
PILOT_NEAR = 1.0

#: The ladder of lower bounds of a candidate's peak, lowest first: the paper's (rigid) model on the
#: probe sample, on the screening samples and on every sample, then the search's contact model on
#: the screening samples and on every sample (the last two only where the model differs from the
#: paper's for that grasp).
LEVELS = ("probe", "screen", "full", "model-screen", "model")

# --- evaluation ---------------------------------------------------------------------


@dataclass(frozen=True)
class _Problem:
    """Everything a candidate's evaluation needs, built once per search."""

    scenario: Scenario
    gripper: Gripper
    body: object
    surface: Surface
    kinematics: object
    wrench: np.ndarray
    where: list[str]  # segment name (or angle) per step
    settings: ClosureSettings
    standoff_m: float
    forbid: frozenset
    min_cups: int
    solver: str
    switching_steps: np.ndarray  # every switching sample, the first and the last
    contact: ContactSettings = field(default_factory=ContactSettings)
    on_stage: Callable[[str], None] = lambda message: None  # what the search is doing (a status line)
    timing: dict = field(default_factory=lambda: {"closure_s": 0.0, "solve_s": 0.0, "model_s": 0.0})
    screen: dict = field(default_factory=dict)  # "probe", "steps": the samples chosen by pilot_steps


def _where_labels(scenario: Scenario, kinematics) -> list[str]:
    m = scenario.motion
    if m.type == "path":
        path = path_from_spec(m)
        names = path.segment_names()
        idx = path.segment_index(kinematics.t_s, kinematics.side)
        return [names[i] for i in idx]
    return [f"theta {np.rad2deg(th):.1f} deg" for th in kinematics.theta_rad]


def _close_all(problem: _Problem, placements: list[Placement]) -> list[Candidate]:
    """Close the fingers of every placement at once; reject those that break a rule (not yet solved).

    One batched closure (:func:`~polypus.gripper.closure.close_fingers_many`):
    every finger of every placement advances hinge by hinge together.
    """
    start = time.perf_counter()
    out: list[Candidate] = []
    if placements:
        R, p, ok = palm_poses_on_surface(problem.body, np.stack([pl.point_G for pl in placements]),
                                         np.stack([pl.finger_axis_G for pl in placements]), problem.standoff_m)
        rows = np.flatnonzero(ok)
        grasps: list[Grasp | None] = [None] * len(placements)
        for i, g in zip(rows, close_fingers_many(problem.gripper, problem.body, R[rows], p[rows],
                                                 problem.settings, problem.standoff_m)):
            grasps[i] = g
        for pl, grasp in zip(placements, grasps):
            why = "palm cannot be placed: grasp.finger_axis must not be parallel to the surface normal"
            if grasp is not None:
                k = int(grasp.active.sum())
                why = "ok"
                if pl.face in problem.forbid:
                    why = f"palm on forbidden face {pl.face}"
                elif k == 0:
                    why = "no cup touches the object"
                elif k < problem.min_cups:
                    why = f"only {k} active cups (at least {problem.min_cups} required)"
            out.append(Candidate(pl, grasp, False, np.inf, None, "", why, ""))
    pending = [i for i, c in enumerate(out) if c.reason == "ok"]
    if problem.forbid and pending:
        # Every active cup must stay off the forbidden faces.
        faces = problem.surface.face_at(np.vstack([out[i].grasp.active_p_G for i in pending]))
        first = 0
        for i in pending:
            k = out[i].active_cups
            bad = sorted(set(faces[first:first + k].tolist()) & problem.forbid)
            first += k
            if bad:
                out[i] = replace(out[i], reason=f"a cup touches forbidden face {bad[0]}")
    problem.timing["closure_s"] += time.perf_counter() - start
    return out


def _rigid_is_lower_bound(contact: ContactSettings) -> bool:
    """True where the paper's model bounds the model's MVF from below at every step (all but the ring)."""
    return not contact.ring


def _solve(problem: _Problem, candidates: list[Candidate], steps: np.ndarray, resolution: str) -> list[Candidate]:
    """Solve the MVF of the unrejected candidates on the trajectory's samples ``steps``.

    The levels ``"model-screen"`` and ``"model"`` use the search's contact model, the others the
    paper's (or the search's model where the paper's is no lower bound of it).
    """
    todo = [i for i, c in enumerate(candidates) if c.grasp is not None and
            (c.reason == "ok" or c.resolution)]
    grasps = [candidates[i].grasp for i in todo]
    model_level = resolution.startswith("model")
    contact = problem.contact if model_level or not _rigid_is_lower_bound(problem.contact) else None
    start = time.perf_counter()
    solutions = solve_mvf_many([g.active_p_G for g in grasps], [g.active_n_G for g in grasps],
                               problem.scenario.mu, problem.wrench[steps], problem.solver, contact=contact)
    problem.timing["model_s" if model_level else "solve_s"] += time.perf_counter() - start
    t = problem.kinematics.t_s[steps]
    out = list(candidates)
    for i, g, sol in zip(todo, grasps, solutions):
        if sol.feasible.all():
            s, peak_N = peak_step(sol.mvf_N), float(np.max(sol.mvf_N))
            prev = out[i]
            if resolution in ("screen", "model-screen") and prev.feasible and prev.peak_mvf_N > peak_N:
                out[i] = replace(prev, resolution=resolution)  # a subset of samples: keep the higher bound
            else:
                out[i] = replace(prev, feasible=True, peak_mvf_N=peak_N, peak_time_s=float(t[s]),
                                 peak_where=problem.where[steps[s]], reason="ok", resolution=resolution)
            continue
        s = int(np.flatnonzero(~sol.feasible)[0])
        why = f"cannot hold from t = {t[s]:.3f} s ({problem.where[steps[s]]})"
        if resolution.startswith("model"):
            why += f" under the {problem.contact.model} contact model"
        if collinear(g.active_p_G):
            why += f": all {g.active.sum()} active cups lie on one line, which resists no torque about it"
        elif np.linalg.matrix_rank(equilibrium_matrix(g.active_p_G, g.active_n_G)) < 6:
            why += ": the cups cannot produce every wrench"
        out[i] = replace(out[i], feasible=False, peak_mvf_N=np.inf, peak_time_s=float(t[s]),
                         peak_where=problem.where[steps[s]], reason=why, resolution=resolution)
    return out


def evaluate(problem: _Problem, placements: list[Placement]) -> list[Candidate]:
    """Close the fingers for every placement and solve it on the probe sample.

    The probe and screening samples are chosen once per search, by
    :func:`pilot_steps` on the first placements evaluated.
    """
    candidates = _close_all(problem, placements)
    if "steps" not in problem.screen:
        probe, steps = pilot_steps(problem, [c.grasp for c in candidates if c.reason == "ok"])
        problem.screen.update(probe=probe, steps=steps)
    return _solve(problem, candidates, problem.screen["probe"], "probe")


def pilot_steps(problem: _Problem, grasps: list[Grasp], pilot: int | None = None,
                near: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The probe sample and the screening samples: where the first ``pilot`` grasps peak.

    The first grasps are solved on every switching sample (both one-sided
    limits of every switching time, where the peaks of piecewise-constant
    laws lie, and the first and last samples). The screening samples are
    those at which one of them reaches ``near`` times its own peak (default
    1: its peak) or first cannot hold (6 of the 20 switching samples of
    ``paper-warehouse``); the probe sample is the one where most of them
    peak. Any subset of the samples gives a lower bound of a candidate's
    peak, which is all :func:`confirm` needs to make the top of the ranking
    exact; the subsets only decide how much work that takes: every candidate
    is solved on the probe (one cold interior-point solve), those that come
    near the top on the screening samples, the best on every sample.
    """
    pilot = PILOT if pilot is None else pilot
    near = PILOT_NEAR if near is None else near
    steps = problem.switching_steps
    grasps = grasps[:pilot]
    if not grasps:
        return steps, steps
    start = time.perf_counter()
    sols = solve_mvf_many([g.active_p_G for g in grasps], [g.active_n_G for g in grasps], problem.scenario.mu,
                          problem.wrench[steps], problem.solver)
    problem.timing["solve_s"] += time.perf_counter() - start
    keep = np.zeros(len(steps), dtype=bool)
    peaks = np.zeros(len(steps), dtype=int)
    for sol in sols:
        if sol.feasible.all():
            keep |= sol.mvf_N >= near * sol.mvf_N.max()
            peaks[np.argmax(sol.mvf_N)] += 1
        else:
            keep[np.flatnonzero(~sol.feasible)[0]] = True
    if not peaks.any():
        return steps[keep], steps[keep]
    return steps[[int(np.argmax(peaks))]], steps[keep]


def is_final(problem: _Problem, c: Candidate) -> bool:
    """True where a candidate's peak is its exact peak under the search's contact model."""
    if c.resolution == "model":
        return True
    paper = c.grasp is not None and (problem.contact.same_as_paper_model(c.grasp.active_n_G)
                                     or not _rigid_is_lower_bound(problem.contact))
    return c.resolution == "full" and paper


def confirm(problem: _Problem, candidates: list[Candidate], top: int = 10, chunk: int = 16,
            screen_chunk: int = 64) -> list[Candidate]:
    """Rank the candidates, re-solving the best on the next level of :data:`LEVELS` until the top is exact.

    A candidate's peak is known at one level of the ladder (``resolution``):
    the paper's model on the probe sample, on the screening samples, on
    every sample, then the search's contact model on the screening samples
    and on every sample. Each level's peak is a lower bound of the next
    (a subset of the samples; a model that only removes force sets), so of
    the final one. Candidates are ranked by their best-known peak; while one
    of the first ``top`` (or of the first ``top`` :func:`distinct` ones) is
    not final (:func:`is_final`), those at the lowest level among them are
    solved on the next (with further candidates of that level up to
    ``screen_chunk`` on the probe level and ``chunk`` on the screening level;
    the model's levels, a MILP per sample under ``stable``, take only the
    wanted ones), and the ranking is redone. A candidate in the top can leave
    it only when its own bound rises, so none of that work is wasted, and
    the places shown are exact: every candidate below them has a lower bound
    above.
    """
    full = np.arange(len(problem.kinematics))
    screen = problem.screen.get("steps", full)
    steps_of = {"probe": screen, "screen": full, "full": screen, "model-screen": full}
    feasible = [c for c in candidates if c.feasible]
    rejected = [c for c in candidates if not c.feasible]
    while True:
        feasible.sort(key=_rank_key)
        wanted = {id(c): c for c in feasible[:top] + distinct(feasible, top) if not is_final(problem, c)}
        if not wanted:
            break
        level = min((c.resolution for c in wanted.values()), key=LEVELS.index)
        mine = [c for c in wanted.values() if c.resolution == level]
        size = {"probe": screen_chunk, "screen": chunk}.get(level, 0)
        extra = [c for c in feasible if c.resolution == level and id(c) not in wanted]
        todo = mine + extra[:max(0, size - len(mine))]
        done = {id(c) for c in todo}
        model = problem.contact.model if level in ("full", "model-screen") else "rigid"
        problem.on_stage(f"ranking: {len(todo)} candidates under {model}, "
                         f"{'every step' if level in ('screen', 'model-screen') else 'the screening steps'}")
        solved = _solve(problem, todo, steps_of[level], LEVELS[LEVELS.index(level) + 1])
        feasible = [c for c in feasible if id(c) not in done] + [c for c in solved if c.feasible]
        rejected += [c for c in solved if not c.feasible]
    rejected.sort(key=lambda c: (c.grasp is None, -c.active_cups))
    return feasible + rejected


def screening_steps(kinematics, regular_steps: int = 0) -> np.ndarray:
    """Indices of every switching sample (both one-sided limits), the first and the last, and about
    ``regular_steps`` regular ones."""
    regular = np.flatnonzero(kinematics.side == 0)
    keep = kinematics.side != 0
    if regular_steps > 0:
        keep[regular[::max(1, int(round(len(regular) / regular_steps)))]] = True
    keep[[0, -1]] = True
    return np.flatnonzero(keep)


def _rank_key(c: Candidate):
    return (not c.feasible, c.peak_mvf_N, -c.active_cups)


def _neighbours(c: Candidate, step_m: float, turn_rad: float, surface: Surface) -> list[Placement]:
    """Shifts of the palm along the surface and turns about the normal."""
    u, n = c.grasp.R_G_palm[:, 0], c.grasp.R_G_palm[:, 1]  # finger 1 and the normal at the palm
    v = np.cross(n, u)
    base = c.placement.point_G
    out = [Placement(base + step_m * d, u, -1, "refined") for d in (u, -u, v, -v)]
    out += [Placement(base, np.cos(a) * u + np.sin(a) * v, -1, "refined") for a in (turn_rad, -turn_rad)]
    faces = surface.face_at(np.stack([p.point_G for p in out]))
    return [Placement(p.point_G, p.finger_axis_G, int(f), p.kind) for p, f in zip(out, faces)]


# --- the search ---------------------------------------------------------------------


def search_grasps(
    scenario: Scenario,
    n_candidates: int = 300,
    forbid_faces: tuple[str, ...] | list[str] = (),
    min_cups: int = 1,
    seed: int = 0,
    solver: str = DEFAULT_SOLVER,
    dt_s: float | None = None,
    refine: bool = True,
    include_scenario: bool = True,
    top: int = 10,
    on_stage: Callable[[str], None] | None = None,
) -> SearchResult:
    """Search the palm placement of least peak MVF along the scenario's trajectory.

    Parameters
    ----------
    scenario : Scenario
        Gives the gripper, body, closure settings, friction and motion; its
        own grasp is candidate 0 (``include_scenario``).
    n_candidates : int
        Placements sampled at random (the refinement adds up to ~90 more).
    forbid_faces : sequence of str
        Face numbers or directions (``"+y"``) the palm and the cups must not touch.
    min_cups : int
        Least number of active cups.
    seed : int
        Seed of the sampling: the same seed gives the same ranking.
    solver : str
        A solver name (:data:`polypus.mvf.registry.SOLVER_NAMES`); the fast
        solver batches the placements of equal cup count.
    dt_s : float, optional
        Time step [s] (default the scenario's).
    refine : bool
        Move the five best placements locally while that lowers their peak.
    include_scenario : bool
        Evaluate the scenario's own grasp too.
    top : int
        Places of the ranking made exact: every candidate is first solved on
        the probe step (where most of the first candidates peak,
        :func:`pilot_steps`: a lower bound of its peak); the best are then
        solved on the screening steps and on every step until the first
        ``top`` cannot change (:func:`confirm`).
    on_stage : callable, optional
        Called with a short message at each stage (a status line for a terminal).

    Returns
    -------
    SearchResult
    """
    if n_candidates < 1:
        raise InputError(f"n_candidates must be >= 1, got {n_candidates}")
    if min_cups < 1:
        raise InputError(f"min_cups must be >= 1, got {min_cups}")
    start = time.perf_counter()
    base = prepare(scenario, dt_s)
    gripper, body, kinematics = base.gripper, base.body, base.kinematics
    if min_cups > gripper.n_cups:
        raise InputError(f"min_cups {min_cups} exceeds the gripper's {gripper.n_cups} cups")
    surface = surface_of(body)
    forbid = frozenset(resolve_faces(list(forbid_faces), surface))
    problem = _Problem(scenario, gripper, body, surface, kinematics, base.wrench,
                       _where_labels(scenario, kinematics), closure_settings(scenario), standoff_m(scenario, gripper),
                       forbid, int(min_cups), resolve_solver(solver), screening_steps(kinematics),
                       build_contact(scenario), on_stage or (lambda message: None))
    rng = np.random.default_rng(seed)
    placements = []
    if include_scenario:
        point = np.asarray(scenario.grasp.point_mm) * MM
        placements.append(Placement(point, np.asarray(scenario.grasp.finger_axis, dtype=float),
                                    int(surface.face_at(point)[0]), "scenario"))
    placements += sample_placements(surface, gripper, n_candidates, rng, set(forbid))
    problem.on_stage(f"closing the fingers of {len(placements)} placements and probing them")
    candidates = evaluate(problem, placements)
    if refine:
        problem.on_stage("refining the best placements")
        candidates += _refine(problem, candidates)
    candidates = confirm(problem, candidates, top)
    return SearchResult(scenario.name, candidates, surface, problem.solver, time.perf_counter() - start,
                        len(kinematics), body, dict(problem.timing), problem.contact.describe())


def _refine(problem: _Problem, candidates: list[Candidate], seeds: int = 5,
            rounds: int = 3) -> list[Candidate]:
    """Pattern search around the best feasible candidates; returns the new evaluations."""
    best = sorted((c for c in candidates if c.feasible), key=_rank_key)[:seeds]
    step, turn = 0.02, np.deg2rad(10.0)
    added: list[Candidate] = []
    for _ in range(rounds):
        if not best:
            break
        trials = [_neighbours(c, step, turn, problem.surface) for c in best]
        flat = [p for group in trials for p in group]
        evaluated = evaluate(problem, flat)
        added += evaluated
        k = 0
        for i, group in enumerate(trials):
            mine = evaluated[k:k + len(group)]
            k += len(group)
            top = min(mine, key=_rank_key)
            if _rank_key(top) < _rank_key(best[i]):
                best[i] = top
        step, turn = step / 2, turn / 2
    return added


def search_benchmark(n_candidates: int = 1000, scenario: str = "paper-prism-location1", seed: int = 0,
                     solver: str = DEFAULT_SOLVER, contact: str | None = None) -> dict:
    """Speed of the search along a scenario's trajectory (default ``paper-warehouse``).

    A short warm-up run compiles (or loads) the solver first. Returns
    ``{"scenario", "solver", "steps", "candidates", "seconds", "candidates_per_s",
    "seconds_per_1000", "cpu_s", "closure_s", "solve_s", "ranking", "peaks_N"}``:
    the wall time of ``n_candidates`` random placements (no refinement), the
    processor time of this process in it (every thread), the time
    spent in the finger closures and in the MVF solves (pilot, screening and
    confirmation), and the feasible placements best first with their peaks
    (the first ten exact), to compare the ranking of two solvers; ``contact``
    names the ranking's contact model (default the scenario's; ``model_s`` is
    the time in its own solves where it differs from the paper's).
    """
    spec = with_contact_model(load_scenario(scenario), contact)
    search_grasps(spec, 4, seed=seed + 1, solver=solver, refine=False, include_scenario=False)
    t0, c0 = time.perf_counter(), time.process_time()
    result = search_grasps(spec, n_candidates, seed=seed, solver=solver, refine=False, include_scenario=False)
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    n = len(result.candidates)
    return {"scenario": scenario, "solver": result.solver, "steps": result.steps, "candidates": n,
            "seconds": seconds, "candidates_per_s": n / seconds, "seconds_per_1000": 1000 * seconds / n,
            "cpu_s": cpu, "closure_s": result.timing["closure_s"], "solve_s": result.timing["solve_s"],
            "model_s": result.timing["model_s"], "contact_model": result.contact_model,
            "ranking": [c.placement.as_dict() for c in result.feasible],
            "peaks_N": [c.peak_mvf_N for c in result.feasible]}
