"""Reproduce the paper's figures and numbers from the built-in scenarios."""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from ..contact.validation import paper_conclusions, validation_table
from ..cups import load_catalogue
from ..defaults import DEFAULT_SAFETY_FACTOR, DEFAULT_SOLVER, DEFAULT_VACUUM_KPA, REPRODUCE_THREADS
from ..mvf.registry import solve_mvf, solver_for_job
from ..pipeline import ScenarioResult, prepare, solve_prepared
from ..scenario.build import with_contact_model
from ..scenario.files import builtin_names, load_scenario
from ..scenario.schema import Scenario
from ..files.export import write_json, write_series_csv

#: The paper's figures: (file stem, scenario names, abscissa, title).
PAPER_FIGURES = [
    ("fig05_box_rotation_time", ["paper-box-T0.6", "paper-box-T1.2", "paper-box-T30"], "angle",
     "Fig. 5: box, MVF vs angle for rotation times T"),
    ("fig06_box_friction", ["paper-box-mu0.2", "paper-box-mu0.6", "paper-box-mu1.0"], "time",
     "Fig. 6: box, 1 s rotation with 0.1 s holds, friction mu"),
    ("fig07_trapezoid_rotation_time",
     ["paper-trapezoid-T0.6", "paper-trapezoid-T1.2", "paper-trapezoid-T30"], "angle",
     "Fig. 7: trapezoid, MVF vs angle for rotation times T"),
    ("fig08_trapezoid_friction",
     ["paper-trapezoid-mu0.2", "paper-trapezoid-mu0.6", "paper-trapezoid-mu1.0"], "time",
     "Fig. 8: trapezoid, 1 s rotation with 0.1 s holds, friction mu"),
    ("fig10_spheres", ["paper-sphere-3L", "paper-sphere-4L", "paper-sphere-6L"], "time",
     "Fig. 10: spheres of radius 3L, 4L, 6L, four fingers"),
    ("fig12_prism_locations", [f"paper-prism-location{k}" for k in range(1, 6)], "time",
     "Fig. 12: irregular prism on the warehouse path, five grasp locations"),
]


@dataclass(frozen=True)
class ComparisonRow:
    """One line of the reproduction table."""

    scenario: str
    quantity: str
    paper: float | None
    polypus: float | None
    note: str = ""

    @property
    def difference(self) -> float | None:
        if self.paper is None or self.polypus is None:
            return None
        return self.polypus - self.paper

    @property
    def relative_difference(self) -> float | None:
        d = self.difference
        return None if d is None or self.paper == 0 else d / abs(self.paper)

    def as_dict(self) -> dict:
        return {"scenario": self.scenario, "quantity": self.quantity, "paper": self.paper,
                "polypus": self.polypus, "difference": self.difference,
                "relative_difference": self.relative_difference, "note": self.note}


def paper_scenario_names() -> list[str]:
    """The built-in scenarios that reproduce the paper (named ``paper-*``)."""
    return [n for n in builtin_names() if n.startswith("paper-")]


def reversed_lever_arm_peak(prepared, solver: str) -> float:
    """Peak MVF with the moment equation's lever arm read as G - P (Eq. 10 literally).

    This is not physics: it shows where the paper's mu = 1.0 number comes from.
    """
    wrench = prepared.wrench.copy()
    wrench[:, 3:] *= -1.0  # (G - p) x f = -(p - G) x f: same as flipping the required moment
    g = prepared.grasp
    sol = solve_mvf(g.active_p_G, g.active_n_G, prepared.mu, wrench, solver)
    return float(np.max(sol.mvf_N))


def comparison_rows(prepared, result: ScenarioResult, solver: str) -> list[ComparisonRow]:
    """Rows for one prepared scenario: every paper value, and polypus's main numbers."""
    scenario: Scenario = prepared.scenario
    ours = result.summary()
    rows = [ComparisonRow(scenario.name, ref.quantity, ref.value, ours[ref.quantity], ref.note)
            for ref in scenario.paper]
    given = {ref.quantity for ref in scenario.paper}
    rows += [ComparisonRow(scenario.name, q, None, ours[q]) for q in ("peak_mvf_N", "final_mvf_N")
             if q not in given]
    if scenario.name == "paper-box-mu1.0":
        rows.append(ComparisonRow(
            scenario.name, "peak_mvf_N, Eq. 10 lever arm reversed", 14.8,
            reversed_lever_arm_peak(prepared, solver),
            "not physics: reproduces the paper's number, see the note above"))
    return rows


def run_paper_scenarios(solver: str = DEFAULT_SOLVER, contact: str | None = None,
                        on_solver: Callable[[str, int], None] | None = None
                        ) -> tuple[dict[str, ScenarioResult], list[ComparisonRow]]:
    """Solve every paper scenario (under the contact model ``contact``, default rigid); return the results
    and the comparison table.

    The scenarios are solved by one solver, :func:`~polypus.mvf.registry.solver_for_job` of all their
    steps (about 24,000): "auto" is the fast solver where its kernels are compiled on this machine, else
    Clarabel (a compile would cost more than the job). Each result's ``solver`` names the one used;
    ``on_solver(solver, steps)`` is told it before anything is solved.
    """
    prepared_all = [prepare(with_contact_model(load_scenario(name), contact)) for name in paper_scenario_names()]
    # One solver for the whole job (its size decides "auto" where the fast kernels are not compiled yet).
    steps = sum(len(p.wrench) for p in prepared_all)
    solver = solver_for_job(solver, steps)
    if on_solver is not None:
        on_solver(solver, steps)

    def solve_one(prepared) -> tuple[ScenarioResult, list[ComparisonRow]]:
        result = solve_prepared(prepared, solver, unique_forces=True)  # its CSVs carry the binding cups
        return result, comparison_rows(prepared, result, solver)

    # The scenarios are independent, and Clarabel and NumPy release the GIL for much of a solve: on two
    # cores the whole of `reproduce --solver clarabel` took 9 s instead of 12 (the fast solver's, 6-7 s
    # either way). The results come back in order, the same bytes as a loop's.
    with ThreadPoolExecutor(max_workers=min(REPRODUCE_THREADS, os.cpu_count() or 1)) as pool:
        solved = list(pool.map(solve_one, prepared_all))
    results = {p.scenario.name: result for p, (result, _) in zip(prepared_all, solved)}
    return results, [row for _, scenario_rows in solved for row in scenario_rows]


@dataclass(frozen=True)
class ContactBand:
    """MVF(t) of one validation case under every contact model, and the band between the models.

    Attributes
    ----------
    scenario : str
    mu : float
    t_s : (N,) array
        The time grid, shared by every model (one prepared scenario).
    mvf_N : dict of str to (N,) array
        Per model, its MVF [N]; NaN where it cannot hold the step.
    simulated_peak_N, simulated_final_N : float or None
        The simulated onsets of slip over the motion and in the final hold (None: not simulated).
    cup_limits_N : dict of str to float
        Each catalogued cup's capacity / S [N], as ``paper_conclusions`` selects them.
    """

    scenario: str
    mu: float
    t_s: np.ndarray
    mvf_N: dict[str, np.ndarray]
    simulated_peak_N: float | None = None
    simulated_final_N: float | None = None
    cup_limits_N: dict[str, float] = field(default_factory=dict)

    @property
    def low_N(self) -> np.ndarray:
        """The lowest model's MVF at every step (over the models that hold it; NaN where none does)."""
        return _over_models(np.fmin, self.mvf_N)

    @property
    def high_N(self) -> np.ndarray:
        """The highest model's MVF at every step (over the models that hold it; NaN where none does)."""
        return _over_models(np.fmax, self.mvf_N)

    @property
    def cannot_hold(self) -> np.ndarray:
        """Steps that some model cannot hold (the band's top is then that model's infinity)."""
        return np.any([np.isnan(v) for v in self.mvf_N.values()], axis=0)

    @property
    def label(self) -> str:
        return f"{self.scenario}, mu = {float(self.mu)}"


def _over_models(pick, curves: dict[str, np.ndarray]) -> np.ndarray:
    """``np.fmin`` / ``np.fmax`` folded over the models' curves: NaN (cannot hold) is skipped."""
    values = list(curves.values())
    out = values[0].copy()
    for v in values[1:]:
        out = pick(out, v)
    return out


def cup_limits_N(safety_factor: float = DEFAULT_SAFETY_FACTOR,
                 vacuum_kPa: float = DEFAULT_VACUUM_KPA) -> dict[str, float]:
    """The built-in catalogue's cups as ``{"name / S = 17.0 N": capacity / S [N]}`` at ``vacuum_kPa``."""
    limits = {c.name: c.capacity_N(vacuum_kPa) / safety_factor for c in load_catalogue().cups}
    return {f"{name} / S = {limit:.1f} N": limit for name, limit in limits.items()}


class CurveCollector:
    """Keeps the MVF curve of every (case, model) that :func:`~polypus.contact.validation.validation_table`
    solves (its ``on_result``), and makes the cases' :class:`ContactBand` from them."""

    def __init__(self) -> None:
        self.t_s: dict[tuple[str, float], np.ndarray] = {}
        self.mvf_N: dict[tuple[str, float], dict[str, np.ndarray]] = {}

    def __call__(self, scenario: str, mu: float, model: str, result: ScenarioResult) -> None:
        self.t_s.setdefault((scenario, mu), result.kinematics.t_s)
        self.mvf_N.setdefault((scenario, mu), {})[model] = np.where(result.solution.feasible,
                                                                    result.solution.mvf_N, np.nan)

    def bands(self, rows: Sequence[dict], limits_N: dict[str, float]) -> list[ContactBand]:
        """One band per row of the validation table, with the row's simulated onsets."""
        return [ContactBand(r["scenario"], r["mu"], self.t_s[(r["scenario"], r["mu"])],
                            self.mvf_N[(r["scenario"], r["mu"])], r.get("simulated_peak_N"),
                            r.get("simulated_final_N"), limits_N) for r in rows]


def contact_comparison(out_dir: str | Path | None = None, dt_s: float = 0.01,
                       simulate: bool = True) -> tuple[list[dict], list[str], list[ContactBand]]:
    """The validation cases under every contact model beside the simulated onsets, in words what each
    model changes in the paper's conclusions (:mod:`polypus.contact.validation`), and each case's MVF
    curves with the band between the models; the table and the words written to ``contact_models.json``
    in ``out_dir`` where given (the figures: :func:`write_contact_figures`)."""
    curves = CurveCollector()
    rows = validation_table(dt_s, simulate, on_result=curves)
    words = paper_conclusions(rows)
    bands = curves.bands(rows, cup_limits_N())
    if out_dir is not None:
        write_json({"dt_s": dt_s, "cases": rows, "conclusions": words}, Path(out_dir) / "contact_models.json")
    return rows, words, bands


def contact_figure_stem(band: ContactBand) -> str:
    """``contact_paper-sphere-3L_mu1.0``: the file stem of a case's figure."""
    return f"contact_{band.scenario}_mu{float(band.mu)}"


def write_contact_figures(bands: list[ContactBand], out_dir: str | Path) -> list[tuple[str, Path]]:
    """One PNG per validation case (:func:`polypus.viz.plotting.plot_contact_band`); ``(caption, path)``."""
    from ..viz.plotting import plot_contact_band  # matplotlib: only when figures are written

    out = Path(out_dir)
    return [(f"{b.label}: MVF under each contact model", plot_contact_band(b, out / f"{contact_figure_stem(b)}.png"))
            for b in bands]


def _legend_label(name: str) -> str:
    """'paper-box-T0.6' -> 'T = 0.6 s', 'paper-box-mu0.2' -> 'mu = 0.2', 'paper-sphere-3L' -> 'R = 3L'."""
    tag = name.rsplit("-", 1)[-1]
    if tag.startswith("location"):
        return f"location {tag.removeprefix('location')}"
    if tag.startswith("mu"):
        return f"mu = {tag[2:]}"
    if tag.startswith("T"):
        return f"T = {tag[1:]} s"
    return f"R = {tag}"


def write_outputs(results: dict[str, ScenarioResult], rows: list[ComparisonRow], out_dir: str | Path,
                  contact_figures: Sequence[tuple[str, Path]] = (), contact_words: Sequence[str] = ()) -> list[Path]:
    """Write ``summary.json``, a CSV per scenario, the paper's figures and ``report.html``.

    ``contact_figures`` (already written, :func:`write_contact_figures`) and ``contact_words``
    (:func:`contact_comparison`'s) go into the report's section on the contact models.
    """
    from ..viz.plotting import plot_mvf  # matplotlib: only when figures are written
    from ..viz.pages import reproduce_report

    out = Path(out_dir)
    written = [write_json({"scenarios": {n: r.summary() for n, r in results.items()},
                           "comparison": [row.as_dict() for row in rows]}, out / "summary.json")]
    written += [write_series_csv(r, out / f"{n}.csv") for n, r in results.items()]
    figures: list[tuple[str, Path]] = []
    for stem, names, x, title in PAPER_FIGURES:
        present = [n for n in names if n in results]
        if present:
            labels = [_legend_label(n) for n in present]
            figures.append((title, plot_mvf([results[n] for n in present], labels, out / f"{stem}.png",
                                            x, title)))
    written += [png for _, png in figures]
    written.append(reproduce_report(results, rows, figures, out / "report.html", contact_figures, contact_words))
    return written
