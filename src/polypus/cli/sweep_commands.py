"""``polypus sweep`` (design sweeps on Dask, resumable) and ``report`` (their HTML report)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer
from rich.console import Console

from ..files.resultstore import ResultStore
from ..mvf.registry import resolve_solver
from ..studies.sweep import SweepError, load_sweep
from ..studies.sweep_run import close_client, open_client, progress_bar, run_sweep
from .common import EXIT_INCOMPLETE, EXIT_INTERRUPTED, ContactOpt, console, fail, guarded, note_compile


@guarded
def sweep(
    sweep_file: Path = typer.Argument(..., help="sweep TOML file (base scenario and inputs to vary)"),
    out: Path = typer.Option(Path("results.parquet"), "--out", help="results Parquet file"),
    scheduler: Optional[str] = typer.Option(None, "--scheduler",
                                            help="address of a running Dask scheduler, tcp://HOST:PORT"),
    workers: Optional[int] = typer.Option(None, "--workers", help="local worker processes (default: all cores)"),
    batch_size: Optional[int] = typer.Option(None, "--batch-size", help="cases per Dask task"),
    contact: ContactOpt = None,
) -> None:
    """Run every case of a sweep on Dask; rerun the same command to resume."""
    spec = load_sweep(sweep_file, contact)
    if workers is not None and workers < 1:
        raise SweepError(f"--workers must be >= 1, got {workers}")
    if batch_size is not None and batch_size < 1:
        raise SweepError(f"--batch-size must be >= 1, got {batch_size}")
    note_compile(resolve_solver(spec.spec.solver))  # in each worker process, before its first batch
    try:
        client, cluster = open_client(scheduler, workers)
    except (OSError, TimeoutError) as exc:
        fail(f"--scheduler: cannot connect to {scheduler}: {exc}")
    try:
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
        close_client(client, cluster)
    if not run.complete:
        fail(f"{run.failed_batches} batch(es) failed on the cluster; rerun the same command to resume",
             EXIT_INCOMPLETE)
    console.print(f"{run.total} cases ({run.skipped} already stored, {run.solved} solved in "
                  f"{run.elapsed_s:.1f} s) -> {run.path}", highlight=False)


@guarded
def report(
    results: Path = typer.Argument(..., help="results Parquet file of `polypus sweep`"),
    out: Path = typer.Option(Path("report.html"), "--out", help="HTML file to write"),
) -> None:
    """Write a self-contained HTML report (figures embedded) of sweep results."""
    from ..viz.report import sweep_report  # matplotlib and pandas: only for a report

    if not results.is_file():
        fail(f"{results}: no such results file")
    path = sweep_report(results, out)
    console.print(f"wrote {path}", highlight=False)
