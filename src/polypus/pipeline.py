"""The thin top layer: a scenario prepared once, solved along its trajectory.

scenario (validated data) -> :func:`prepare` -> :class:`Prepared` (gripper,
body, grasp, kinematics, required wrench) -> :func:`solve_prepared` -> MVF per
step -> :class:`ScenarioResult`. Every study (sizing, search, sweeps, the
worst case, retiming, the simulation) starts from :func:`prepare`, so the
sequence body -> grasp -> kinematics -> wrench is written once.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable, Sequence

import numpy as np

from .contact import ContactSettings, least_squeeze_forces
from .defaults import DEFAULT_SOLVER, ILL_CONDITIONED_RATIO, PROGRESS_CHUNK_STEPS
from .exceptions import CannotHoldError, PolypusError
from .geometry.bodies import Body
from .gripper.closure import Grasp
from .gripper.model import Gripper
from .motion.kinematics import Kinematics
from .mvf.problem import MVFSolution, conditioning, peak_step, required_wrench
from .mvf.registry import check_mu, resolve_solver, solve_mvf
from .scenario.build import build_body, build_contact, build_grasp, build_gripper, build_kinematics
from .scenario.schema import Scenario

#: The warning given for an ill-conditioned grasp (see :func:`polypus.mvf.problem.conditioning`).
ILL_CONDITIONED_WARNING = "cups nearly on one line: the MVF is very sensitive to their placement"


def wrench_along(body: Body, kinematics: Kinematics) -> np.ndarray:
    """Required wrench of the cups at every step [N, N m] (object frame)."""
    k = kinematics
    return required_wrench(body.mass_kg, body.inertia_G, k.a_G, k.g_G, k.omega_G, k.alpha_G)


@dataclass(frozen=True)
class Prepared:
    """A scenario's model objects, built once: everything a solve needs.

    Attributes
    ----------
    scenario : Scenario
    gripper : Gripper
    body : Body
    grasp : Grasp
        The locked grasp (with any lost cups made inactive).
    kinematics : Kinematics
        The motion sampled on its time grid.
    wrench : (S, 6) array
        Required wrench of the cups per step [N, N m], object frame.
    """

    scenario: Scenario
    gripper: Gripper
    body: Body
    grasp: Grasp
    kinematics: Kinematics
    wrench: np.ndarray

    @property
    def mu(self) -> float:
        return self.scenario.mu

    def without_cups(self, lost: tuple[int, ...]) -> "Prepared":
        """The same preparation with the cups ``lost`` (0-based) made inactive."""
        return replace(self, grasp=self.grasp.without_cups(lost))


def prepare(
    scenario: Scenario,
    dt_s: float | None = None,
    time_scale: float = 1.0,
    lost_cups: tuple[int, ...] = (),
    gripper: Gripper | None = None,
    body: Body | None = None,
    grasp: Grasp | None = None,
) -> Prepared:
    """Build the model objects of a scenario and the required wrench along its motion.

    Parameters
    ----------
    scenario : Scenario
    dt_s : float, optional
        Time step [s]; default the scenario's.
    time_scale : float
        Factor on the motion's durations (holds unchanged).
    lost_cups : tuple of int
        0-based indices of cups made inactive (loss of a cup).
    gripper, body, grasp : optional
        Objects already built for this scenario (a study that changes only the
        motion or the friction reuses them instead of closing the fingers again).
    """
    gripper = build_gripper(scenario) if gripper is None else gripper
    body = build_body(scenario) if body is None else body
    grasp = build_grasp(scenario, gripper, body) if grasp is None else grasp
    if lost_cups:
        grasp = grasp.without_cups(lost_cups)
    kinematics = build_kinematics(scenario, dt_s, time_scale)
    return Prepared(scenario, gripper, body, grasp, kinematics, wrench_along(body, kinematics))


def check_active(grasp: Grasp, name: str) -> None:
    """Raise :class:`CannotHoldError` where no cup of the grasp touches the object."""
    if not grasp.active.any():
        raise CannotHoldError(f"{name}: no cup touches the object ({grasp.reason[0]})")


@dataclass(frozen=True)
class ScenarioResult:
    """The MVF along a scenario's trajectory.

    Attributes
    ----------
    name : str
    kinematics : Kinematics
    grasp : Grasp
    solution : MVFSolution
        Per-step MVF and contact forces of the active cups.
    solver : str
        The solver that produced it (``"auto"`` resolved).
    contact : str
        The contact model and its parameters (:meth:`polypus.contact.ContactSettings.describe`).
    conditioning : float
        Of the active cups' wrenches (:func:`polypus.mvf.problem.conditioning`).
    """

    name: str
    kinematics: Kinematics
    grasp: Grasp
    solution: MVFSolution
    solver: str = ""
    conditioning: float = 1.0
    contact: str = "rigid"

    @property
    def feasible(self) -> bool:
        return bool(self.solution.feasible.all())

    @property
    def ill_conditioned(self) -> bool:
        return self.conditioning < ILL_CONDITIONED_RATIO

    @property
    def warnings(self) -> list[str]:
        return [ILL_CONDITIONED_WARNING + f" (conditioning {self.conditioning:.1e})"] if self.ill_conditioned else []

    @property
    def first_infeasible_time_s(self) -> float | None:
        bad = np.flatnonzero(~self.solution.feasible)
        return float(self.kinematics.t_s[bad[0]]) if len(bad) else None

    @property
    def peak_index(self) -> int:
        """The peak's step: the first within :data:`~polypus.defaults.PEAK_TIE_RTOL` of the largest MVF."""
        return peak_step(self.solution.mvf_N)

    @property
    def peak_mvf_N(self) -> float:
        return float(np.max(self.solution.mvf_N))

    @property
    def peak_time_s(self) -> float:
        return float(self.kinematics.t_s[self.peak_index])

    @property
    def peak_theta_deg(self) -> float:
        return float(np.rad2deg(self.kinematics.theta_rad[self.peak_index]))

    @property
    def final_mvf_N(self) -> float:
        """MVF of the static hold at the end (the last sample, at rest)."""
        return float(self.solution.mvf_N[-1])

    def summary(self) -> dict:
        """Scalar results, JSON-ready (``None`` where the grasp cannot hold)."""
        finite = self.feasible
        return {
            "scenario": self.name,
            "feasible": finite,
            "first_infeasible_time_s": self.first_infeasible_time_s,
            "peak_mvf_N": self.peak_mvf_N if finite else None,
            "peak_time_s": self.peak_time_s if finite else None,
            "peak_theta_deg": self.peak_theta_deg if finite else None,
            "final_mvf_N": self.final_mvf_N if np.isfinite(self.final_mvf_N) else None,
            "active_cups": [int(k) + 1 for k in self.grasp.active_indices],
            "inactive_cups": {
                str(k + 1): r for k, r in enumerate(self.grasp.reason) if not self.grasp.active[k]
            },
            "steps": len(self.kinematics),
            "solver": self.solver,
            "contact_model": self.contact,
            "conditioning": self.conditioning,
            "warnings": self.warnings,
        }

    def series(self) -> dict:
        """Per-step time series, JSON-ready (MVF ``None`` where it cannot hold)."""
        sol = self.solution
        numbers = self.grasp.active_indices + 1

        def cups(flags: np.ndarray) -> list[list[int]]:
            return [numbers[row].tolist() for row in flags]

        return {
            "t_s": self.kinematics.t_s.tolist(),
            "theta_deg": np.rad2deg(self.kinematics.theta_rad).tolist(),
            "mvf_N": [float(v) if np.isfinite(v) else None for v in sol.mvf_N],
            "cups_at_friction_limit": cups(sol.at_friction_limit),
            "cups_at_zero_normal": cups(sol.at_zero_normal),
        }


def _solve_in_chunks(prepared: Prepared, solver: str, on_progress: Callable[[int, int], None],
                     contact: ContactSettings) -> MVFSolution:
    """Solve chunk by chunk, reporting ``(steps done, steps)`` after each (for a progress bar)."""
    g, w = prepared.grasp, prepared.wrench
    parts = []
    for start in range(0, len(w), PROGRESS_CHUNK_STEPS):
        parts.append(solve_mvf(g.active_p_G, g.active_n_G, prepared.mu, w[start:start + PROGRESS_CHUNK_STEPS], solver,
                               contact))
        on_progress(min(start + PROGRESS_CHUNK_STEPS, len(w)), len(w))
    return MVFSolution(*(np.concatenate([getattr(p, f) for p in parts]) for f in MVFSolution.__dataclass_fields__))


def solve_prepared(
    prepared: Prepared,
    solver: str = DEFAULT_SOLVER,
    on_progress: Callable[[int, int], None] | None = None,
    contact: ContactSettings | None = None,
    unique_forces: bool = False,
) -> ScenarioResult:
    """Solve the MVF at every step of a prepared scenario.

    Parameters
    ----------
    prepared : Prepared
    solver : str
        A name of :data:`polypus.mvf.registry.SOLVER_NAMES`.
    on_progress : callable, optional
        Called with ``(steps done, steps)`` as the solve advances (long runs).
    contact : ContactSettings, optional
        Contact model; default the scenario's ``[contact]`` (rigid where it names none).
    unique_forces : bool
        Paper's model: replace the solver's contact forces by the least-squeeze
        set at the MVF (:func:`polypus.contact.least_squeeze_forces`); the other
        models report theirs already. It costs a second, smaller program per step
        (every step at once by a certified Newton method: tens of microseconds a
        step, far more than the fast solver's warm MVF), so it is off unless
        forces are written out (``polypus solve --json / --out``, ``reproduce``);
        the MVF never depends on it.

    Raises
    ------
    CannotHoldError
        Where no cup touches the object.
    """
    grasp = prepared.grasp
    check_active(grasp, prepared.scenario.name)
    name = resolve_solver(solver)
    contact = build_contact(prepared.scenario) if contact is None else contact
    if on_progress is None or len(prepared.wrench) <= PROGRESS_CHUNK_STEPS:
        solution = solve_mvf(grasp.active_p_G, grasp.active_n_G, prepared.mu, prepared.wrench, name, contact)
    else:
        solution = _solve_in_chunks(prepared, name, on_progress, contact)
    if unique_forces and contact.same_as_paper_model(grasp.active_n_G):
        solution = least_squeeze_forces(grasp.active_p_G, grasp.active_n_G, prepared.mu, prepared.wrench, solution)
    return ScenarioResult(prepared.scenario.name, prepared.kinematics, grasp, solution, name,
                          conditioning(grasp.active_p_G, grasp.active_n_G), contact.describe())


#: Most steps the fast solver takes in one call of :func:`solve_prepared_many` (its arrays stay in the caches).
MANY_CHUNK_STEPS = 40_000


def solve_prepared_many(prepared: Sequence[Prepared], solver: str = DEFAULT_SOLVER
                        ) -> list[ScenarioResult | PolypusError]:
    """:func:`solve_prepared` of each scenario, the fast solver's in a few calls; a case that fails is its error.

    The scenarios that the fast solver takes on the paper's contact model are
    solved together, grouped by cup count, in calls of at most
    :data:`MANY_CHUNK_STEPS` steps: one reduction, one projection and one
    unscaling per call instead of one per scenario. The driver starts every
    grasp cold (its warm paths follow one grasp's steps), and every other
    operation is per step or per grasp, so each result is the one
    :func:`solve_prepared` gives, bit for bit. The others are solved one by one.
    """
    name = resolve_solver(solver)
    out: list[ScenarioResult | PolypusError | None] = [None] * len(prepared)
    batched: dict[int, list[tuple[int, ContactSettings]]] = {}
    for i, p in enumerate(prepared):
        try:
            check_active(p.grasp, p.scenario.name)
            contact = build_contact(p.scenario)
            if name == "fast" and contact.same_as_paper_model(p.grasp.active_n_G):
                check_mu(p.mu)
                batched.setdefault(len(p.grasp.active_p_G), []).append((i, contact))
            else:
                out[i] = solve_prepared(p, name, contact=contact)
        except PolypusError as exc:
            out[i] = exc
    for group in batched.values():
        for chunk in _step_chunks(group, [len(prepared[i].wrench) for i, _ in group]):
            _solve_fast_chunk([prepared[i] for i, _ in chunk], [c for _, c in chunk], out, [i for i, _ in chunk])
    return out  # type: ignore[return-value]


def _step_chunks(items: list, steps: list[int]) -> list[list]:
    """Consecutive runs of ``items`` of at most :data:`MANY_CHUNK_STEPS` steps (at least one item each)."""
    chunks, current, total = [], [], 0
    for item, n in zip(items, steps):
        if current and total + n > MANY_CHUNK_STEPS:
            chunks.append(current)
            current, total = [], 0
        current.append(item)
        total += n
    return chunks + ([current] if current else [])


def _solve_fast_chunk(prepared: list[Prepared], contacts: list[ContactSettings], out: list, where: list[int]) -> None:
    """One call of the fast solver for scenarios of equal cup count on the paper's model; results into ``out``."""
    from .mvf.fast import solve_mvf_fast_many

    grasps = [p.grasp for p in prepared]
    sols = solve_mvf_fast_many(np.stack([np.asarray(g.active_p_G, dtype=float) for g in grasps]),
                               np.stack([np.asarray(g.active_n_G, dtype=float) for g in grasps]),
                               np.array([p.mu for p in prepared], dtype=float),
                               [np.atleast_2d(np.asarray(p.wrench, dtype=float)) for p in prepared])
    for i, p, g, sol, contact in zip(where, prepared, grasps, sols, contacts):
        out[i] = ScenarioResult(p.scenario.name, p.kinematics, g, sol, "fast",
                                conditioning(g.active_p_G, g.active_n_G), contact.describe())


def solve_scenario(
    scenario: Scenario,
    solver: str = DEFAULT_SOLVER,
    dt_s: float | None = None,
    time_scale: float = 1.0,
    lost_cups: tuple[int, ...] = (),
    contact: ContactSettings | None = None,
) -> ScenarioResult:
    """Solve the MVF along the scenario's trajectory (:func:`prepare` then :func:`solve_prepared`)."""
    return solve_prepared(prepare(scenario, dt_s, time_scale, lost_cups), solver, contact=contact)
