"""The validation cases of the contact models: every model beside the simulated onsets.

:func:`validation_table` solves the cases of issue 11 (the box, the trapezoid at T = 0.6 s and its
final hold, the spheres 3L and 6L at mu = 0.6 and 1.0) under every contact model;
:func:`paper_conclusions` says what each model changes in the paper's conclusions (does the
trapezoid still beat the box, which cup each sphere needs).
"""

from __future__ import annotations

from typing import Callable

from ..cups import load_catalogue, select_cup
from ..defaults import DEFAULT_SAFETY_FACTOR, DEFAULT_VACUUM_KPA
from ..pipeline import Prepared, ScenarioResult, prepare, solve_prepared
from ..scenario.build import build_contact
from ..scenario.files import load_scenario
from .settings import MODEL_NAMES

#: The simulation's resolution (its sensitivity table, ``python benchmarks/simulation_table.py``: half the
#: step, softer and stiffer contacts, pad size): flat grasps, wraps.
SIMULATION_RESOLUTION = {"flat": 0.01, "wrap": 0.07}

VALIDATION_CASES = (("paper-box-T0.6", None), ("paper-box-T1.2", None), ("paper-box-mu0.6", None),
                    ("paper-box-mu1.0", None), ("paper-trapezoid-T0.6", None), ("paper-trapezoid-mu1.0", None),
                    ("paper-sphere-3L", 0.6), ("paper-sphere-3L", 1.0), ("paper-sphere-6L", 0.6),
                    ("paper-sphere-6L", 1.0))


def prepared_case(name: str, mu: float | None, dt_s: float | None) -> Prepared:
    """A built-in scenario, with its friction coefficient replaced where ``mu`` is given."""
    sc = load_scenario(name)
    if mu is not None:
        sc = sc.model_copy(update={"mu": mu})
    return prepare(sc, dt_s)


def simulated_onset_N(name: str, mu: float | None, final_hold: bool = False) -> float:
    """The MuJoCo referee's onset of slip [N] (rigid pads, no preload; :mod:`polypus.sim`), run now.

    Computed at the scenario's own time step (the simulation's settings are its
    defaults), a few seconds per case.
    """
    from ..sim.grasp import onset_of  # mujoco: only when the referee is asked

    sc = load_scenario(name)
    if mu is not None:
        sc = sc.model_copy(update={"mu": mu})
    return float(onset_of(prepare(sc), final_hold=final_hold, held_tol_m=None).onset.onset_N)


def validation_table(dt_s: float = 0.01, simulate: bool = True,
                     on_result: Callable[[str, float, str, ScenarioResult], None] | None = None) -> list[dict]:
    """Peak and final-hold MVF of every validation case under every model, with the simulated onsets.

    ``simulate``: run the MuJoCo referee for the onsets (peak, and the final hold of the
    trapezoid and the spheres, whose hold the rigid model may carry by squeeze).
    ``on_result(scenario, mu, model, result)``: called with every solved trajectory (the
    MVF curves of ``reproduce``'s figures).
    """
    rows = []
    for name, mu in VALIDATION_CASES:
        p = prepared_case(name, mu, dt_s)
        row = {"scenario": name, "mu": p.mu}
        for model in MODEL_NAMES:
            r = solve_prepared(p, contact=build_contact(p.scenario, model))
            if on_result is not None:
                on_result(name, p.mu, model, r)
            row[f"{model}_peak_N"] = r.peak_mvf_N if r.feasible else None
            row[f"{model}_final_N"] = r.final_mvf_N
        wraps = not name.startswith("paper-box")
        row["simulated_peak_N"] = simulated_onset_N(name, mu) if simulate else None
        row["simulated_final_N"] = simulated_onset_N(name, mu, True) if simulate and wraps else None
        rows.append(row)
    return rows


#: The pairs that answer "does the trapezoid still beat the box": (box, trapezoid, label).
BOX_AGAINST_TRAPEZOID = (("paper-box-T0.6", "paper-trapezoid-T0.6", "T = 0.6 s"),
                         ("paper-box-mu1.0", "paper-trapezoid-mu1.0", "mu = 1.0"))
#: The label of the simulated onsets' line among the models' (the rows' ``simulated_*`` columns).
SIMULATED = "simulated"


def _case_mu(name: str) -> float:
    return 1.0 if "mu1.0" in name else 0.6


def _trapezoid_against_box(by: dict, model: str) -> list[str]:
    parts = []
    for box, trap, label in BOX_AGAINST_TRAPEZOID:
        bp, tp = by[(box, _case_mu(box))][f"{model}_peak_N"], by[(trap, _case_mu(trap))][f"{model}_peak_N"]
        if bp is None or tp is None:
            parts.append(f"{label}: one of the two cannot hold")
            continue
        verdict = "beats" if tp < bp else "no longer beats"
        parts.append(f"{label}: the trapezoid ({tp:.2f} N) {verdict} the box ({bp:.2f} N)")
    holds = [by[(trap, _case_mu(trap))][f"{model}_final_N"] for _, trap, _ in BOX_AGAINST_TRAPEZOID]
    if all(h is not None for h in holds):
        parts.append(f"the trapezoid's final hold needs {holds[0]:.2f} N (T = 0.6 s) and {holds[1]:.2f} N "
                     f"(mu = 1.0)")
    return parts


def _sphere_cups(by: dict, model: str, catalogue, vacuum_kPa: float, safety_factor: float) -> list[str]:
    parts = []
    for sphere in ("paper-sphere-3L", "paper-sphere-6L"):
        for mu in (0.6, 1.0):
            peak = by[(sphere, mu)][f"{model}_peak_N"]
            sel = select_cup(catalogue, float("inf") if peak is None else peak, vacuum_kPa, safety_factor)
            cup = sel.cup.name if sel.cup is not None else "no catalogued cup"
            parts.append(f"{sphere.removeprefix('paper-')} at mu = {mu:g} needs {cup}"
                         + ("" if peak is None else f" ({peak:.2f} N x S = {safety_factor:g})"))
    return parts


def paper_conclusions(rows: list[dict], safety_factor: float = DEFAULT_SAFETY_FACTOR,
                      vacuum_kPa: float = DEFAULT_VACUUM_KPA) -> list[str]:
    """In words, per model: does the trapezoid beat the box (T = 0.6 s, mu = 1.0) and what its final hold
    needs, which cup each sphere needs; and the same from the simulated onsets where every row has them.

    Parameters
    ----------
    rows : list of dict
        :func:`validation_table`'s rows.
    """
    by = {(r["scenario"], round(r["mu"], 3)): r for r in rows}
    catalogue = load_catalogue()
    models = list(MODEL_NAMES)
    if all(r.get("simulated_peak_N") is not None for r in rows):
        models.append(SIMULATED)  # the referee's answer to the same questions
    lines = []
    for model in models:
        parts = (_trapezoid_against_box(by, model)
                 + _sphere_cups(by, model, catalogue, vacuum_kPa, safety_factor))
        label = "simulated onset (MuJoCo, rigid pads, no preload)" if model == SIMULATED else model
        lines.append(f"{label}: " + "; ".join(parts))
    return lines
