"""``polypus size``, ``fastest``, ``robust`` and ``worst-case``.

Exit status 3 here means "cannot hold": no catalogued cup suffices (size), no
safe speed (fastest), the chosen cup fails a loss case or the worst case with
its safety factor (robust, worst-case).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Optional

import typer
from rich.table import Table

from ..cups import check_safety_factor, check_vacuum_kPa, load_catalogue
from ..defaults import DEFAULT_SAFETY_FACTOR, DEFAULT_SOLVER, DEFAULT_VACUUM_KPA, SIZING_CONTACT_MODEL
from ..exceptions import InputError
from ..mvf.registry import resolve_solver
from ..pipeline import solve_scenario
from ..scenario.build import build_contact, with_contact_model
from ..scenario.files import load_scenario
from ..studies.configure import DEFAULT_MAX_PHALANXES
from ..studies.configure import configure as configure_gripper
from ..studies.fastest import fastest as fastest_motion
from ..studies.robust import robust as robust_scenario
from ..studies.sizing import size as size_scenario
from ..studies.uncertainty import load_uncertain, worst_case
from .common import (EXIT_CANNOT_HOLD, CatalogueOpt, ContactOpt, DtOpt, JsonOpt, SafetyOpt, ScenarioArg, SolverOpt,
                     VacuumOpt, console, fail, fmt_N, guarded, note_compile, print_json)


def _sizing_scenario(scenario: str, contact: Optional[str]):
    """The scenario under ``--contact``, else its own model, else the sizing default."""
    return with_contact_model(load_scenario(scenario), contact, SIZING_CONTACT_MODEL)


def _sizing_inputs(catalogue: Optional[Path], vacuum_kpa: float, safety: float, solver: str):
    check_vacuum_kPa(vacuum_kpa, "--vacuum-kpa")
    check_safety_factor(safety)
    solver = resolve_solver(solver)
    note_compile(solver)
    return load_catalogue(catalogue), solver


@guarded
def size(
    scenario: ScenarioArg,
    vacuum_kpa: VacuumOpt = DEFAULT_VACUUM_KPA,
    safety: SafetyOpt = DEFAULT_SAFETY_FACTOR,
    catalogue: CatalogueOpt = None,
    json_out: JsonOpt = False,
    dt: DtOpt = None,
    solver: SolverOpt = DEFAULT_SOLVER,
    contact: ContactOpt = None,
    configure: bool = typer.Option(False, "--configure", help="try every gripper of 1-4 fingers and 1 to "
                                   "--max-phalanxes phalanxes at this grasp; list those that hold with S"),
    max_phalanxes: int = typer.Option(DEFAULT_MAX_PHALANXES, "--max-phalanxes", min=1, max=12,
                                      help="with --configure: most phalanxes per finger tried"),
) -> None:
    """Peak MVF and the smallest catalogued cup that covers it with S (--configure: the grippers that do)."""
    cat, solver = _sizing_inputs(catalogue, vacuum_kpa, safety, solver)
    spec = _sizing_scenario(scenario, contact)
    if configure:
        _configure(spec, cat, vacuum_kpa, safety, solver, dt, max_phalanxes, json_out)
        return
    res = size_scenario(spec, cat, vacuum_kpa, safety, solver, dt)
    s = res.summary()
    model = build_contact(spec)
    s["contact_model"] = model.describe()
    if not model.is_paper_model:  # the paper's rigid number beside it: a lower bound
        rigid = solve_scenario(with_contact_model(spec, "rigid"), solver=solver, dt_s=dt)
        s["rigid_peak_mvf_N"] = rigid.peak_mvf_N if rigid.feasible else None
    if json_out:
        print_json(s)
    elif s["feasible"]:
        console.print(f"[bold]{s['scenario']}[/]: peak MVF {s['peak_mvf_N']:.2f} N at t = {s['peak_time_s']:.3f} s "
                      f"(contact model {s['contact_model']}); S = {safety:g} needs {s['required_capacity_N']:.2f} N "
                      f"at {vacuum_kpa:g} kPa", soft_wrap=True)
        if "rigid_peak_mvf_N" in s:
            console.print(f"  rigid model (the paper's, a lower bound): peak MVF {fmt_N(s['rigid_peak_mvf_N'])}")
        if s["selected_cup"] is not None:
            console.print(f"  cup {s['selected_cup']}: capacity {s['capacity_N']:.2f} N, margin "
                          f"{s['margin_N']:.2f} N after S (actual safety factor {s['achieved_safety_factor']:.2f})")
    if not s["feasible"]:
        fail(f"{s['scenario']}: the grasp cannot hold (no finite vacuum force balances the load)", EXIT_CANNOT_HOLD)
    if s["selected_cup"] is None:
        largest = max(c.capacity_N(vacuum_kpa) for c in cat.cups)
        fail(f"{s['scenario']}: no catalogued cup suffices at {vacuum_kpa:g} kPa with S = {safety:g}: needs "
             f"{s['required_capacity_N']:.2f} N, the largest holds {largest:.2f} N", EXIT_CANNOT_HOLD)


def _configure(spec, cat, vacuum_kpa: float, safety: float, solver: str, dt, max_phalanxes: int,
               json_out: bool) -> None:
    res = configure_gripper(spec, cat, vacuum_kpa, safety, solver, dt, phalanxes=range(1, max_phalanxes + 1))
    if json_out:
        print_json(res.summary())
    else:
        table = Table("fingers", "phalanxes", "active cups", "peak MVF", "cup", "margin after S",
                      title=f"{spec.name}: configurations that hold with S = {safety:g} at {vacuum_kpa:g} kPa, "
                            "fewest cups first", box=None)
        for c in res.holding:
            r = c.row()
            table.add_row(str(c.fingers), str(c.phalanxes), str(c.active_cups), fmt_N(r["peak_mvf_N"]),
                          r["selected_cup"], fmt_N(r["margin_N"]))
        console.print(table)
        console.print(f"{len(res.holding)} of {len(res.configurations)} configurations hold", highlight=False)
    if not res.holding:
        fail(f"{spec.name}: no configuration of up to 4 fingers x {max_phalanxes} phalanxes holds with S = "
             f"{safety:g} with a catalogued cup", EXIT_CANNOT_HOLD)


@guarded
def fastest(
    scenario: ScenarioArg,
    cup: str = typer.Option(..., "--cup", help="catalogue name of the cup"),
    vacuum_kpa: VacuumOpt = DEFAULT_VACUUM_KPA,
    safety: SafetyOpt = DEFAULT_SAFETY_FACTOR,
    catalogue: CatalogueOpt = None,
    json_out: JsonOpt = False,
    dt: DtOpt = None,
    solver: SolverOpt = DEFAULT_SOLVER,
    contact: ContactOpt = None,
) -> None:
    """Shortest motion (durations scaled, holds unchanged) that the cup holds with S."""
    cat, solver = _sizing_inputs(catalogue, vacuum_kpa, safety, solver)
    res = fastest_motion(_sizing_scenario(scenario, contact), cat.get(cup), vacuum_kpa, safety, solver, dt)
    s = res.summary()
    if json_out:
        print_json(s)
    elif res.possible:
        console.print(f"[bold]{scenario}[/] with {cup} (limit {res.limit_N:.2f} N = capacity / S): time scale "
                      f"{res.time_scale:.4f}, total time {res.total_time_s:.4f} s, peak MVF {res.peak_mvf_N:.2f} N")
        console.print(f"  {res.message}; check with `polypus solve {scenario} --time-scale {res.time_scale:.6g}`",
                      soft_wrap=True)
    if not res.possible:
        fail(f"{scenario} with {cup}: {res.message}", EXIT_CANNOT_HOLD)


@guarded
def robust(
    scenario: ScenarioArg,
    lose: int = typer.Option(1, "--lose", help="cups lost at once: 1 (each cup) or 2 (each pair)"),
    cup: Optional[str] = typer.Option(None, "--cup", help="catalogue name of the cup to check with S"),
    vacuum_kpa: VacuumOpt = DEFAULT_VACUUM_KPA,
    safety: SafetyOpt = DEFAULT_SAFETY_FACTOR,
    catalogue: CatalogueOpt = None,
    json_out: JsonOpt = False,
    dt: DtOpt = None,
    solver: SolverOpt = DEFAULT_SOLVER,
    contact: ContactOpt = None,
) -> None:
    """Peak MVF with each cup (or pair of cups) lost; the worst case and whether the cup holds."""
    if lose not in (1, 2):
        raise InputError(f"--lose must be 1 or 2 (cups lost at once), got {lose}")
    cat, solver = _sizing_inputs(catalogue, vacuum_kpa, safety, solver)
    chosen = None if cup is None else cat.get(cup)
    res = robust_scenario(_sizing_scenario(scenario, contact), lose, chosen, vacuum_kpa, safety, solver, dt)
    s = res.summary()
    if json_out:
        print_json(s)
    else:
        table = Table("lost cups", "peak MVF", box=None)
        for case in s["cases"]:
            table.add_row(", ".join(map(str, case["lost_cups"])), fmt_N(case["peak_mvf_N"]))
        console.print(table)
        tied = "; ".join(", ".join(map(str, c)) for c in s["tied_worst_lost_cups"])
        console.print(f"[bold]{scenario}[/]: nominal peak {fmt_N(s['nominal_peak_mvf_N'])}; worst "
                      f"{fmt_N(s['worst_peak_mvf_N'])} losing cup(s) {tied}", soft_wrap=True)
        if chosen is not None:
            console.print(f"  {cup} ({s['capacity_N']:.2f} N, S = {safety:g}): "
                          f"{'holds' if s['holds_with_safety'] else 'does NOT hold'} in the worst case")
    if s["holds_with_safety"] is False:
        fail(f"{scenario}: {cup} does not hold with S = {safety:g} when cup(s) "
             f"{s['worst_lost_cups']} are lost", EXIT_CANNOT_HOLD)


@guarded
def worst_case_cmd(
    scenario: str = typer.Argument(..., help="scenario TOML with ranges (see the README) or a built-in name"),
    cup: Optional[str] = typer.Option(None, "--cup", help="catalogue name of the cup to check with S"),
    vacuum_kpa: VacuumOpt = DEFAULT_VACUUM_KPA,
    safety: SafetyOpt = DEFAULT_SAFETY_FACTOR,
    catalogue: CatalogueOpt = None,
    json_out: JsonOpt = False,
    dt: DtOpt = None,
    solver: SolverOpt = DEFAULT_SOLVER,
    contact: ContactOpt = None,
) -> None:
    """Worst-case peak MVF over ranges of mu, mass and centre-of-mass offset."""
    cat, solver = _sizing_inputs(catalogue, vacuum_kpa, safety, solver)
    chosen = None if cup is None else cat.get(cup)
    inputs = load_uncertain(scenario)
    model = contact or inputs.data.get("contact", {}).get("model") or SIZING_CONTACT_MODEL
    inputs = replace(inputs, data={**inputs.data, "contact": {**inputs.data.get("contact", {}), "model": model}})
    res = worst_case(inputs, solver, dt)
    s = res.summary()
    holds = None
    if chosen is not None:
        s["cup"], s["capacity_N"], s["safety_factor"] = cup, chosen.capacity_N(vacuum_kpa), safety
        holds = s["holds_with_safety"] = bool(res.peak_mvf_N * safety <= s["capacity_N"])
    if json_out:
        print_json(s)
    else:
        w = s["worst_inputs"]
        console.print(f"[bold]{scenario}[/]: worst peak MVF {fmt_N(s['worst_peak_mvf_N'])} at mu = {w['mu']:g}, "
                      f"mass = {w['mass_kg']:g} kg, CoM offset {w['com_offset_mm']} mm "
                      f"({'a corner' if s['worst_com_offset_at_corner'] else 'inside'} of the offset box); "
                      f"nominal {fmt_N(s['nominal_peak_mvf_N'])}; {s['evaluations']} solves", soft_wrap=True)
        if chosen is not None:
            console.print(f"  {cup} ({s['capacity_N']:.2f} N, S = {safety:g}): "
                          f"{'holds' if holds else 'does NOT hold'} in the worst case")
    if not s["feasible"]:
        fail(f"{scenario}: some inputs within the ranges cannot be held", EXIT_CANNOT_HOLD)
    if holds is False:
        fail(f"{scenario}: {cup} does not hold the worst case with S = {safety:g}", EXIT_CANNOT_HOLD)
