"""``polypus scenarios``, ``solve`` and ``reproduce``."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from ..defaults import DEFAULT_SOLVER, PROGRESS_CHUNK_STEPS
from ..files.export import write_series_csv
from ..mvf.registry import fast_installed, solver_for_job
from ..pipeline import prepare, solve_prepared
from ..scenario.build import with_contact_model
from ..scenario.files import builtin_names, load_scenario
from .common import (EXIT_CANNOT_HOLD, ContactOpt, DtOpt, JsonOpt, OutOpt, ScenarioArg, SolverOpt, console, fail, guarded,
                     note_compile, print_json, show_warnings)


@guarded
def scenarios() -> None:
    """List the built-in scenarios."""
    table = Table("name", "figure", "description", box=None)
    for name in builtin_names():
        s = load_scenario(name)
        table.add_row(name, s.figure, s.description)
    console.print(table)


def _solve_with_progress(prepared, solver: str, unique_forces: bool):
    """Solve, with a progress bar on a terminal when the trajectory is long."""
    steps = len(prepared.wrench)
    if not (console.is_terminal and steps > PROGRESS_CHUNK_STEPS):
        return solve_prepared(prepared, solver, unique_forces=unique_forces)
    with Progress(TextColumn("solving"), BarColumn(), MofNCompleteColumn(), TextColumn("steps, ETA"),
                  TimeRemainingColumn(), console=console, transient=True) as bar:
        task = bar.add_task("solve", total=steps)
        return solve_prepared(prepared, solver, on_progress=lambda done, _: bar.update(task, completed=done),
                              unique_forces=unique_forces)


@guarded
def solve(
    scenario: ScenarioArg,
    json_out: JsonOpt = False,
    dt: DtOpt = None,
    time_scale: float = typer.Option(1.0, "--time-scale", help="factor on the motion's durations (holds "
                                                               "unchanged), > 0"),
    solver: SolverOpt = DEFAULT_SOLVER,
    out: OutOpt = None,
    contact: ContactOpt = None,
) -> None:
    """Minimum vacuum force along one scenario's trajectory."""
    spec = with_contact_model(load_scenario(scenario), contact)
    prepared = prepare(spec, dt, time_scale)
    used = solver_for_job(solver, len(prepared.wrench))
    if json_out:
        note_compile(used)  # on stderr: the standard output is the JSON
    else:
        _say_solver(solver, used, len(prepared.wrench))
    # The per-cup forces and binding flags are written only with --json / --out: only then the unique ones.
    result = _solve_with_progress(prepared, used, unique_forces=json_out or out is not None)
    summary = result.summary()
    if out is not None:
        from ..viz.plotting import plot_mvf  # matplotlib: only when a figure is written

        write_series_csv(result, out / f"{spec.name}.csv")
        plot_mvf([result], [spec.name], out / f"{spec.name}.png", x="time", title=spec.description)
    if json_out:
        print_json({**summary, "series": result.series()})
    else:
        _print_solve_summary(spec.name, summary)
    show_warnings(result.warnings)
    if not result.feasible:
        fail(f"{spec.name}: the grasp cannot hold from t = {summary['first_infeasible_time_s']:.4f} s "
             "(no finite vacuum force balances the load)", EXIT_CANNOT_HOLD)


def _say_solver(requested: str, used: str, steps: int) -> None:
    """One line where "auto" took Clarabel because the fast kernels are not compiled on this machine,
    or where the fast solver is about to compile."""
    note_compile(used)
    if requested == "auto" and used == "clarabel" and fast_installed():
        console.print(f"solver auto: Clarabel for these {steps:,} steps (the fast solver is not compiled on this "
                      "machine and would take longer to compile; `polypus cache --compile` compiles it)",
                      highlight=False, soft_wrap=True)


def _print_solve_summary(name: str, s: dict) -> None:
    console.print(f"[bold]{name}[/]: {len(s['active_cups'])} active cups, {s['steps']} steps, "
                  f"contact model {s['contact_model']}")
    for cup, why in s["inactive_cups"].items():
        console.print(f"  cup {cup} inactive: {why}")
    if s["feasible"]:
        console.print(f"  peak MVF   {s['peak_mvf_N']:.2f} N at t = {s['peak_time_s']:.3f} s, "
                      f"theta = {s['peak_theta_deg']:.1f} deg")
        console.print(f"  final hold {s['final_mvf_N']:.2f} N")


@guarded
def reproduce(
    out: Path = typer.Option(Path("polypus-results"), "--out", help="output folder"),
    solver: SolverOpt = DEFAULT_SOLVER,
    simulate: bool = typer.Option(False, "--simulate", help="also find the onset of slip of the validation "
                                                            "cases in MuJoCo (rigid pads; minutes)"),
    contact: ContactOpt = None,
    compare_contact: bool = typer.Option(False, "--compare-contact", help="also every contact model side by "
                                         "side on the validation cases, with the simulated onsets (minutes)"),
) -> None:
    """Run every built-in paper scenario and compare with the paper's numbers."""
    from ..studies.reproduce import (contact_comparison, run_paper_scenarios, write_contact_figures,
                                     write_outputs)

    with console.status("solving the paper's scenarios..."):
        results, rows = run_paper_scenarios(solver, contact, on_solver=lambda used, steps: _say_solver(solver, used,
                                                                                                       steps))
    table = Table("scenario", "quantity", "paper", "polypus", "difference", title="polypus vs the paper")
    for row in rows:
        fmt = lambda v: "-" if v is None else f"{v:.2f}"  # noqa: E731
        rel = row.relative_difference
        diff = "-" if rel is None else f"{row.difference:+.2f} ({100 * rel:+.2f} %)"
        table.add_row(row.scenario, row.quantity, fmt(row.paper), fmt(row.polypus), diff)
    console.print(table)
    for row in rows:
        if row.note and "polypus gives" in row.note:
            console.print(f"[bold]{row.scenario}[/]: {row.note}", soft_wrap=True)
    contact_figures: list[tuple[str, Path]] = []
    words: list[str] = []
    if compare_contact:
        with console.status("solving the validation cases under every contact model..."):
            cases, words, bands = contact_comparison(out)
        contact_figures = write_contact_figures(bands, out)
        _print_contact_comparison(cases, words)
    written = write_outputs(results, rows, out, contact_figures, words)
    if compare_contact:
        written += [out / "contact_models.json"] + [png for _, png in contact_figures]
    if simulate:
        from ..sim.validation import VALIDATION_COLUMNS, markdown_table, validation_table, write_validation

        with console.status("simulating the validation cases in MuJoCo..."):
            sim_rows = validation_table(pads=("rigid",))
        console.print(markdown_table(sim_rows, VALIDATION_COLUMNS))
        written += write_validation(sim_rows, out)
    console.print(f"wrote {len(written)} files to {out}/")


def _print_contact_comparison(cases: list[dict], words: list[str]) -> None:
    fmt = lambda v: "-" if v is None else f"{v:.2f}"  # noqa: E731
    table = Table("case", "rigid", "compliant", "elastic", "stable", "simulated",
                  title="peak / final hold MVF [N] under each contact model", box=None)
    for r in cases:
        table.add_row(f"{r['scenario']} mu {r['mu']:g}",
                      *(f"{fmt(r[m + '_peak_N'])} / {fmt(r[m + '_final_N'])}" for m in
                        ("rigid", "compliant", "elastic", "stable")),
                      f"{fmt(r['simulated_peak_N'])} / {fmt(r['simulated_final_N'])}")
    console.print(table)
    for line in words:
        console.print(line, soft_wrap=True, highlight=False)
