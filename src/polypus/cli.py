"""The ``polypus`` command.

Exit status: 0 success; 2 bad input (a one-line message, no traceback);
3 a grasp that cannot hold (the message says from when).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.table import Table

from .mvf import DEFAULT_SOLVER
from .scenario import ScenarioError, builtin_names, load_scenario

EXIT_BAD_INPUT = 2
EXIT_CANNOT_HOLD = 3

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Minimum vacuum force of an articulated suction gripper along a trajectory.")
# Off a terminal Rich would wrap tables at 80 columns; logs and pipes read better wider.
console = Console(width=None if sys.stdout.isatty() else 120)


def fail(message: str, code: int = EXIT_BAD_INPUT) -> None:
    """Print a one-line error on stderr and exit with ``code``."""
    Console(stderr=True).print(f"[bold red]error:[/] {message}", highlight=False, soft_wrap=True)
    raise typer.Exit(code)


def print_json(data: dict) -> None:
    sys.stdout.write(json.dumps(data, indent=2) + "\n")


@app.command()
def scenarios() -> None:
    """List the built-in scenarios."""
    table = Table("name", "figure", "description", box=None)
    for name in builtin_names():
        s = load_scenario(name)
        table.add_row(name, s.figure, s.description)
    console.print(table)


@app.command()
def solve(
    scenario: str = typer.Argument(..., help="built-in scenario name or path to a TOML file"),
    json_out: bool = typer.Option(False, "--json", help="print one JSON object"),
    dt: Optional[float] = typer.Option(None, "--dt", help="time step [s] (overrides the scenario's)"),
    time_scale: float = typer.Option(1.0, "--time-scale", help="factor on the motion's durations"),
    solver: str = typer.Option(DEFAULT_SOLVER, "--solver", help="MVF solver: reference (CVXPY+Clarabel)"),
    out: Optional[Path] = typer.Option(None, "--out", help="folder for the CSV time series and the plot"),
) -> None:
    """Minimum vacuum force along one scenario's trajectory."""
    from .pipeline import solve_scenario

    try:
        spec = load_scenario(scenario)
        result = solve_scenario(spec, solver=solver, dt_s=dt, time_scale=time_scale)
    except ScenarioError as exc:
        fail(str(exc))
    except ValueError as exc:  # a value the model rejects (range checks below the schema)
        fail(f"{scenario}: {exc}")
    summary = result.summary()
    if out is not None:
        from .io import write_series_csv
        from .plotting import plot_mvf

        write_series_csv(result, out / f"{spec.name}.csv")
        plot_mvf([result], [spec.name], out / f"{spec.name}.png", x="time", title=spec.description)
    if json_out:
        print_json({**summary, "series": result.series()})
    else:
        _print_solve_summary(spec.name, summary)
    if not result.feasible:
        fail(f"{spec.name}: the grasp cannot hold from t = {summary['first_infeasible_time_s']:.4f} s "
             "(no finite vacuum force balances the load)", EXIT_CANNOT_HOLD)


def _print_solve_summary(name: str, s: dict) -> None:
    console.print(f"[bold]{name}[/]: {len(s['active_cups'])} active cups, {s['steps']} steps")
    for cup, why in s["inactive_cups"].items():
        console.print(f"  cup {cup} inactive: {why}")
    if s["feasible"]:
        console.print(f"  peak MVF   {s['peak_mvf_N']:.2f} N at t = {s['peak_time_s']:.3f} s, "
                      f"theta = {s['peak_theta_deg']:.1f} deg")
        console.print(f"  final hold {s['final_mvf_N']:.2f} N")


@app.command()
def reproduce(
    out: Path = typer.Option(Path("polypus-results"), "--out", help="output folder"),
    solver: str = typer.Option(DEFAULT_SOLVER, "--solver", help="MVF solver"),
) -> None:
    """Run every built-in paper scenario and compare with the paper's numbers."""
    from .reproduce import run_paper_scenarios, write_outputs

    with console.status("solving the paper's scenarios..."):
        try:
            results, rows = run_paper_scenarios(solver)
        except ValueError as exc:
            fail(str(exc))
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
    written = write_outputs(results, rows, out)
    console.print(f"wrote {len(written)} files to {out}/")


# --- commands of issue 3 (paths, meshes, grasp search) ---


@app.command()
def search(
    scenario: str = typer.Argument(..., help="built-in scenario name or path to a TOML file"),
    candidates: int = typer.Option(300, "--candidates", min=1, help="random palm placements to try"),
    forbid_face: list[str] = typer.Option([], "--forbid-face",
                                          help="face number or direction (+x, -y, ...) to keep off; repeatable"),
    min_cups: int = typer.Option(1, "--min-cups", min=1, help="least number of active cups"),
    seed: int = typer.Option(0, "--seed", help="seed of the sampling"),
    dt: Optional[float] = typer.Option(None, "--dt", help="time step [s] (overrides the scenario's)"),
    solver: str = typer.Option("auto", "--solver", help="MVF solver: auto (batched fast where available), "
                                                         "fast, reference"),
    json_out: bool = typer.Option(False, "--json", help="print the ranking as one JSON object"),
    out: Optional[Path] = typer.Option(None, "--out", help="folder for the table (CSV, Parquet) and the picture"),
) -> None:
    """Search the palm placement of least peak MVF over the object's surface."""
    from .search import distinct, search_grasps

    try:
        spec = load_scenario(scenario)
        result = search_grasps(spec, candidates, forbid_face, min_cups, seed, solver, dt)
    except ScenarioError as exc:
        fail(str(exc))
    except ValueError as exc:
        fail(f"{scenario}: {exc}")
    best = distinct(result.feasible, 10)
    if out is not None:
        _write_search_outputs(result, best, spec.name, out)
    if json_out:
        print_json(result.to_json())
    else:
        _print_search(result, best)
    if not result.feasible:
        why = result.candidates[0].reason if result.candidates else "no candidate"
        fail(f"{spec.name}: no placement holds along the trajectory (best: {why})", EXIT_CANNOT_HOLD)


def _print_search(result, best) -> None:
    console.print(f"[bold]{result.scenario}[/]: {len(result.candidates)} placements in {result.seconds:.1f} s "
                  f"({len(result.feasible)} hold), {result.steps} steps, solver {result.solver}")
    faces = result.surface.faces
    if len(faces) <= 24:
        console.print("faces: " + "; ".join(
            f"{f.index} n=({f.normal[0]:+.2f},{f.normal[1]:+.2f},{f.normal[2]:+.2f})" for f in faces),
            soft_wrap=True)
    table = Table("rank", "peak MVF [N]", "at t [s]", "where", "cups", "face", "kind", "point [mm]",
                  "finger axis", title="best distinct placements")
    for k, c in enumerate(best, 1):
        p = c.placement
        table.add_row(str(k), f"{c.peak_mvf_N:.2f}", f"{c.peak_time_s:.3f}", c.peak_where, str(c.active_cups),
                      str(p.face), p.kind, " ".join(f"{v / 1e-3:.0f}" for v in p.point_G),
                      " ".join(f"{v:+.2f}" for v in p.finger_axis_G))
    console.print(table)


def _write_search_outputs(result, best, name: str, out: Path) -> None:
    from .io import atomic_path
    from .plotting import plot_grasp_candidates

    table = result.table()
    with atomic_path(out / f"{name}-search.csv") as tmp:
        table.to_csv(tmp, index=False)
    with atomic_path(out / f"{name}-search.parquet") as tmp:
        table.to_parquet(tmp, index=False)
    marks = [{"label": f"#{k} {c.peak_mvf_N:.1f} N", "palm_m": c.grasp.p_G_palm, "cups_m": c.grasp.active_p_G}
             for k, c in enumerate(best[:5], 1)]
    mesh = result.surface.mesh
    plot_grasp_candidates(mesh.vertices, mesh.faces, marks, out / f"{name}-search.png",
                          title=f"{name}: best placements (peak MVF per cup)")

# --- commands of issue 4 (size, fastest, robust) ---
# Exit status 3 here means "cannot hold": no catalogued cup suffices (size), no safe speed (fastest),
# the chosen cup fails a loss case or the worst case with its safety factor (robust, worst-case).

_VACUUM_HELP = "gauge vacuum [kPa], in (-101.325, 0); cup capacities scale with its magnitude"
_SAFETY_HELP = "safety factor S >= 1 (capacity / S must cover the peak MVF)"
_CATALOGUE_HELP = "cup catalogue (.toml or .csv); default: the built-in one"
_SOLVER4_HELP = "MVF solver (default: fast where registered, else the default solver)"


def _sizing_inputs(catalogue: Optional[Path], vacuum_kpa: float, safety: float, solver: Optional[str]):
    from .cups import check_safety_factor, check_vacuum_kPa, load_catalogue
    from .sizing import preferred_solver

    check_vacuum_kPa(vacuum_kpa, "--vacuum-kpa")
    check_safety_factor(safety)
    return load_catalogue(catalogue), solver or preferred_solver()


def _fmt_N(v: Optional[float]) -> str:
    return "-" if v is None else f"{v:.2f} N"


@app.command()
def size(
    scenario: str = typer.Argument(..., help="built-in scenario name or path to a TOML file"),
    vacuum_kpa: float = typer.Option(-70.0, "--vacuum-kpa", help=_VACUUM_HELP),
    safety: float = typer.Option(2.0, "--safety", help=_SAFETY_HELP),
    catalogue: Optional[Path] = typer.Option(None, "--catalogue", help=_CATALOGUE_HELP),
    json_out: bool = typer.Option(False, "--json", help="print one JSON object"),
    dt: Optional[float] = typer.Option(None, "--dt", help="time step [s] (overrides the scenario's)"),
    solver: Optional[str] = typer.Option(None, "--solver", help=_SOLVER4_HELP),
) -> None:
    """Peak MVF and the smallest catalogued cup whose capacity / S covers it."""
    from .sizing import size as size_scenario

    try:
        cat, solver = _sizing_inputs(catalogue, vacuum_kpa, safety, solver)
        res = size_scenario(load_scenario(scenario), cat, vacuum_kpa, safety, solver, dt)
    except ValueError as exc:  # ScenarioError / CatalogueError are ValueErrors
        fail(str(exc))
    s = res.summary()
    if json_out:
        print_json(s)
    elif s["feasible"]:
        console.print(f"[bold]{s['scenario']}[/]: peak MVF {s['peak_mvf_N']:.2f} N at t = {s['peak_time_s']:.3f} s; "
                      f"S = {safety:g} needs {s['required_capacity_N']:.2f} N at {vacuum_kpa:g} kPa")
        if s["selected_cup"] is not None:
            console.print(f"  cup {s['selected_cup']}: capacity {s['capacity_N']:.2f} N, margin "
                          f"{s['margin_N']:.2f} N after S (actual safety factor {s['achieved_safety_factor']:.2f})")
    if not s["feasible"]:
        fail(f"{s['scenario']}: the grasp cannot hold (no finite vacuum force balances the load)", EXIT_CANNOT_HOLD)
    if s["selected_cup"] is None:
        largest = max(c.capacity_N(vacuum_kpa) for c in cat.cups)
        fail(f"{s['scenario']}: no catalogued cup suffices at {vacuum_kpa:g} kPa with S = {safety:g}: needs "
             f"{s['required_capacity_N']:.2f} N, the largest holds {largest:.2f} N", EXIT_CANNOT_HOLD)


@app.command()
def fastest(
    scenario: str = typer.Argument(..., help="built-in scenario name or path to a TOML file"),
    cup: str = typer.Option(..., "--cup", help="catalogue name of the cup"),
    vacuum_kpa: float = typer.Option(-70.0, "--vacuum-kpa", help=_VACUUM_HELP),
    safety: float = typer.Option(2.0, "--safety", help=_SAFETY_HELP),
    catalogue: Optional[Path] = typer.Option(None, "--catalogue", help=_CATALOGUE_HELP),
    json_out: bool = typer.Option(False, "--json", help="print one JSON object"),
    dt: Optional[float] = typer.Option(None, "--dt", help="time step [s] (overrides the scenario's)"),
    solver: Optional[str] = typer.Option(None, "--solver", help=_SOLVER4_HELP),
) -> None:
    """Shortest motion (durations scaled, holds unchanged) that the cup holds with S."""
    from .sizing import fastest as fastest_motion

    try:
        cat, solver = _sizing_inputs(catalogue, vacuum_kpa, safety, solver)
        res = fastest_motion(load_scenario(scenario), cat.get(cup), vacuum_kpa, safety, solver, dt)
    except ValueError as exc:
        fail(str(exc))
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


@app.command()
def robust(
    scenario: str = typer.Argument(..., help="built-in scenario name or path to a TOML file"),
    lose: int = typer.Option(1, "--lose", help="cups lost at once: 1 (each cup) or 2 (each pair)"),
    cup: Optional[str] = typer.Option(None, "--cup", help="catalogue name of the cup to check with S"),
    vacuum_kpa: float = typer.Option(-70.0, "--vacuum-kpa", help=_VACUUM_HELP),
    safety: float = typer.Option(2.0, "--safety", help=_SAFETY_HELP),
    catalogue: Optional[Path] = typer.Option(None, "--catalogue", help=_CATALOGUE_HELP),
    json_out: bool = typer.Option(False, "--json", help="print one JSON object"),
    dt: Optional[float] = typer.Option(None, "--dt", help="time step [s] (overrides the scenario's)"),
    solver: Optional[str] = typer.Option(None, "--solver", help=_SOLVER4_HELP),
) -> None:
    """Peak MVF with each cup (or pair of cups) lost; the worst case and whether the cup holds."""
    from .sizing import robust as robust_scenario

    try:
        if lose not in (1, 2):
            raise ScenarioError(f"--lose must be 1 or 2 (cups lost at once), got {lose}")
        cat, solver = _sizing_inputs(catalogue, vacuum_kpa, safety, solver)
        chosen = None if cup is None else cat.get(cup)
        res = robust_scenario(load_scenario(scenario), lose, chosen, vacuum_kpa, safety, solver, dt)
    except ValueError as exc:
        fail(str(exc))
    s = res.summary()
    if json_out:
        print_json(s)
    else:
        table = Table("lost cups", "peak MVF", box=None)
        for case in s["cases"]:
            table.add_row(", ".join(map(str, case["lost_cups"])), _fmt_N(case["peak_mvf_N"]))
        console.print(table)
        tied = "; ".join(", ".join(map(str, c)) for c in s["tied_worst_lost_cups"])
        console.print(f"[bold]{scenario}[/]: nominal peak {_fmt_N(s['nominal_peak_mvf_N'])}; worst "
                      f"{_fmt_N(s['worst_peak_mvf_N'])} losing cup(s) {tied}", soft_wrap=True)
        if chosen is not None:
            console.print(f"  {cup} ({s['capacity_N']:.2f} N, S = {safety:g}): "
                          f"{'holds' if s['holds_with_safety'] else 'does NOT hold'} in the worst case")
    if s["holds_with_safety"] is False:
        fail(f"{scenario}: {cup} does not hold with S = {safety:g} when cup(s) "
             f"{s['worst_lost_cups']} are lost", EXIT_CANNOT_HOLD)


@app.command("worst-case")
def worst_case_cmd(
    scenario: str = typer.Argument(..., help="scenario TOML with ranges (see the README) or a built-in name"),
    cup: Optional[str] = typer.Option(None, "--cup", help="catalogue name of the cup to check with S"),
    vacuum_kpa: float = typer.Option(-70.0, "--vacuum-kpa", help=_VACUUM_HELP),
    safety: float = typer.Option(2.0, "--safety", help=_SAFETY_HELP),
    catalogue: Optional[Path] = typer.Option(None, "--catalogue", help=_CATALOGUE_HELP),
    json_out: bool = typer.Option(False, "--json", help="print one JSON object"),
    dt: Optional[float] = typer.Option(None, "--dt", help="time step [s] (overrides the scenario's)"),
    solver: Optional[str] = typer.Option(None, "--solver", help=_SOLVER4_HELP),
) -> None:
    """Worst-case peak MVF over ranges of mu, mass and centre-of-mass offset."""
    from .uncertainty import load_uncertain, worst_case

    try:
        cat, solver = _sizing_inputs(catalogue, vacuum_kpa, safety, solver)
        chosen = None if cup is None else cat.get(cup)
        res = worst_case(load_uncertain(scenario), solver, dt)
    except ValueError as exc:
        fail(str(exc))
    s = res.summary()
    holds = None
    if chosen is not None:
        s["cup"], s["capacity_N"], s["safety_factor"] = cup, chosen.capacity_N(vacuum_kpa), safety
        holds = s["holds_with_safety"] = bool(res.peak_mvf_N * safety <= s["capacity_N"])
    if json_out:
        print_json(s)
    else:
        w = s["worst_inputs"]
        console.print(f"[bold]{scenario}[/]: worst peak MVF {_fmt_N(s['worst_peak_mvf_N'])} at mu = {w['mu']:g}, "
                      f"mass = {w['mass_kg']:g} kg, CoM offset {w['com_offset_mm']} mm "
                      f"({'a corner' if s['worst_com_offset_at_corner'] else 'inside'} of the offset box); "
                      f"nominal {_fmt_N(s['nominal_peak_mvf_N'])}; {s['evaluations']} solves", soft_wrap=True)
        if chosen is not None:
            console.print(f"  {cup} ({s['capacity_N']:.2f} N, S = {safety:g}): "
                          f"{'holds' if holds else 'does NOT hold'} in the worst case")
    if not s["feasible"]:
        fail(f"{scenario}: some inputs within the ranges cannot be held", EXIT_CANNOT_HOLD)
    if holds is False:
        fail(f"{scenario}: {cup} does not hold the worst case with S = {safety:g}", EXIT_CANNOT_HOLD)


# --- commands of issue 5 (sweep, report) ---


EXIT_INCOMPLETE = 1
EXIT_INTERRUPTED = 130


@app.command()
def sweep(
    sweep_file: Path = typer.Argument(..., help="sweep TOML file (base scenario and inputs to vary)"),
    out: Path = typer.Option(Path("results.parquet"), "--out", help="results Parquet file"),
    scheduler: Optional[str] = typer.Option(None, "--scheduler",
                                            help="address of a running Dask scheduler, tcp://HOST:PORT"),
    workers: Optional[int] = typer.Option(None, "--workers", help="local worker processes (default: all cores)"),
    batch_size: Optional[int] = typer.Option(None, "--batch-size", help="cases per Dask task"),
) -> None:
    """Run every case of a sweep on Dask; rerun the same command to resume."""
    from .sweep import SweepError, load_sweep, open_client, progress_bar, run_sweep

    try:
        spec = load_sweep(sweep_file)
        if workers is not None and workers < 1:
            raise SweepError(f"--workers must be >= 1, got {workers}")
        if batch_size is not None and batch_size < 1:
            raise SweepError(f"--batch-size must be >= 1, got {batch_size}")
    except ScenarioError as exc:
        fail(str(exc))
    try:
        client, cluster = open_client(scheduler, workers)
    except (OSError, TimeoutError) as exc:
        fail(f"--scheduler: cannot connect to {scheduler}: {exc}")
    try:
        from .resultstore import ResultStore

        done = len(ResultStore(out).stored_ids() & {c.case_id for c in spec.cases})
        bar = progress_bar(len(spec.cases), done)
        if bar is None:
            run = run_sweep(spec, out, client, batch_size)
        else:
            with bar:
                run = run_sweep(spec, out, client, batch_size,
                                on_progress=lambda n: bar.advance(bar.task_ids[0], n))
    except KeyboardInterrupt:
        Console(stderr=True).print(f"interrupted: finished batches are kept; rerun the same command "
                                   f"to resume", highlight=False)
        raise typer.Exit(EXIT_INTERRUPTED)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    if not run.complete:
        fail(f"{run.failed_batches} batch(es) failed on the cluster; rerun the same command to resume",
             EXIT_INCOMPLETE)
    console.print(f"{run.total} cases ({run.skipped} already stored, {run.solved} solved in "
                  f"{run.elapsed_s:.1f} s) -> {run.path}", highlight=False)


@app.command()
def report(
    results: Path = typer.Argument(..., help="results Parquet file of `polypus sweep`"),
    out: Path = typer.Option(Path("report.html"), "--out", help="HTML file to write"),
) -> None:
    """Write a self-contained HTML report (figures embedded) of sweep results."""
    from .report import sweep_report

    if not results.is_file():
        fail(f"{results}: no such results file")
    try:
        path = sweep_report(results, out)
    except ValueError as exc:
        fail(f"{results}: {exc}")
    console.print(f"wrote {path}", highlight=False)

# --- commands of issue 6 (bench) ---


@app.command(context_settings={"allow_extra_args": True, "ignore_unknown_options": True})
def bench(ctx: typer.Context) -> None:
    """Time the MVF solvers side by side (same as `python benchmarks/bench_solver.py`).

    Options are passed on: --quick, --full, --json, --plot PATH.
    """
    from .bench import main as bench_main

    raise typer.Exit(bench_main(list(ctx.args)) or 0)


def main() -> None:
    """Entry point of the console script."""
    app()


if __name__ == "__main__":
    main()
