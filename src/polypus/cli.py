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

# --- commands of issue 4 (size, fastest, robust) ---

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


def main() -> None:
    """Entry point of the console script."""
    app()


if __name__ == "__main__":
    main()
