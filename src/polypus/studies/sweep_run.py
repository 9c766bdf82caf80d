"""Running a sweep on Dask: batches of cases, a resumable result store, a progress bar, a benchmark.

A local cluster (one single-threaded worker process per core) by default, or
a running cluster given by its scheduler address, through the same code path.
Cases are grouped in batches (one Dask task each, 100 cases by default); a
batch comes back as one Arrow table (:func:`.sweep_rows.solve_batch_table`),
and every finished batch is appended to a
:class:`polypus.files.resultstore.ResultStore` as it arrives, so an
interrupted sweep resumes by running the same command again.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Callable, Iterable

from ..files.resultstore import ResultStore
from ..mvf.registry import resolve_solver
from .sweep import Case, Sweep, SweepError, load_sweep
from .sweep_rows import solve_batch_table




@dataclass(frozen=True)
class SweepRun:
    """What a run of :func:`run_sweep` did."""

    total: int
    skipped: int
    solved: int
    failed_batches: int
    elapsed_s: float
    path: Path

    @property
    def complete(self) -> bool:
        return self.failed_batches == 0


def batches(cases: list[Case], batch_size: int) -> list[list[Case]]:
    """Consecutive groups of at most ``batch_size`` cases."""
    if batch_size < 1:
        raise SweepError(f"batch_size must be >= 1, got {batch_size}")
    return [cases[i:i + batch_size] for i in range(0, len(cases), batch_size)]


def open_client(scheduler: str | None = None, workers: int | None = None):
    """A Dask client: to ``scheduler`` if given, else to a new local cluster.

    The local cluster has ``workers`` single-threaded worker processes
    (default: one per core). Returns ``(client, cluster)``; ``cluster`` is
    ``None`` for a remote scheduler.
    """
    import dask
    from distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler, timeout="20s"), None
    n = workers or os.cpu_count() or 1
    if n < 1:
        raise SweepError(f"--workers must be >= 1, got {n}")
    with dask.config.set(LOCAL_WORKER_CONFIG | {"distributed.nanny.pre-spawn-environ": _worker_environ()}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=40)
    return Client(cluster), cluster


def close_client(client, cluster) -> None:
    """Close a client of :func:`open_client` and its local cluster, if it made one.

    A local cluster's workers stop their heartbeats first. Otherwise one could
    reach the scheduler while it removes that worker, and Dask would log the
    refused heartbeat, with a traceback, on the user's terminal.
    """
    try:
        if cluster is not None:
            # A quieter shutdown is a nicety: a cluster that can no longer run it is closed all the same.
            with contextlib.suppress(Exception):
                client.run(_stop_heartbeat)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _stop_heartbeat(dask_worker) -> None:
    """Run on a worker: no more heartbeats to the scheduler (the cluster is about to close)."""
    dask_worker.periodic_callbacks["heartbeat"].stop()


#: Dask settings of the local cluster's workers: no statistical profiler sampling the solving thread every 10 ms.
LOCAL_WORKER_CONFIG = {"distributed.worker.profile.enabled": False}


def _worker_environ() -> dict:
    """Dask's environment for a worker process, with glibc's allocator keeping a batch's memory.

    Dask sets ``MALLOC_TRIM_THRESHOLD_`` (64 KiB) so that a worker hands freed
    memory back to the system at once; setting it also fixes glibc's mmap
    threshold at 128 KiB, so every array of a batch above that (a few MB each)
    is mapped and unmapped again, page by page: the cases then take 1.5 times
    as long. Left unset, glibc's own thresholds still let a batch's arrays of
    a few MB go back to the system between the fast solver's calls (the heap's
    free top beyond twice the largest array freed so far is trimmed), and the
    next call faults the pages in again: about 90 of every 1,000 cases'
    minor page faults (87,500 in all) and a tenth of a worker's time. So the
    heap keeps what it frees below :data:`WORKER_TRIM_THRESHOLD_B`, and
    arrays below :data:`WORKER_MMAP_THRESHOLD_B` come from it (7,100 faults).
    A sweep's worker holds one batch at a time (its peak memory is the same
    either way), so it keeps at most that much more than it uses.
    """
    import dask

    environ = dict(dask.config.get("distributed.nanny.pre-spawn-environ", default={}) or {})
    return environ | {"MALLOC_MMAP_THRESHOLD_": str(WORKER_MMAP_THRESHOLD_B),
                      "MALLOC_TRIM_THRESHOLD_": str(WORKER_TRIM_THRESHOLD_B)}


#: glibc's mmap threshold in a sweep's worker: its largest (32 MiB); arrays below it come from the heap.
WORKER_MMAP_THRESHOLD_B = 32 * 2**20
#: Free memory at the top of a worker's heap that glibc keeps rather than hands back (64 MiB).
WORKER_TRIM_THRESHOLD_B = 64 * 2**20


def run_sweep(
    sweep: Sweep,
    out: str | Path,
    client,
    batch_size: int | None = None,
    on_progress: Callable[[int], None] | None = None,
) -> SweepRun:
    """Solve every case not yet stored in ``out``; append each finished batch.

    Parameters
    ----------
    sweep : Sweep
    out : path
        Final Parquet file; finished batches go to ``<out>.parts/`` first.
    client : distributed.Client
        Any Dask client: a local cluster's or a remote scheduler's.
    batch_size : int, optional
        Cases per task (default the sweep file's).
    on_progress : callable, optional
        Called with the number of cases of each finished batch.
    """
    from distributed import as_completed

    t0 = time.perf_counter()
    store = ResultStore(out)
    done = store.stored_ids()
    todo = [c for c in sweep.cases if c.case_id not in done]
    solver = resolve_solver(sweep.spec.solver)
    groups = batches(todo, batch_size or sweep.spec.batch_size)
    keys = [f"polypus-sweep-{g[0].case_id}-{len(g)}" for g in groups]
    futures = [client.submit(solve_batch_table, g, solver, sweep.cups, key=k, pure=False)
               for g, k in zip(groups, keys)]
    failed = 0
    try:
        for fut in as_completed(futures):
            try:
                rows = fut.result()  # one Arrow table per batch
            except Exception:  # noqa: BLE001 - e.g. KilledWorker: cases stay unstored, resumable
                failed += 1
                continue
            store.append(rows)
            if on_progress is not None:
                on_progress(len(rows))
            fut.release()
    finally:
        for fut in futures:
            fut.cancel()
    if failed == 0:
        store.consolidate(order=[c.case_id for c in sweep.cases])
    return SweepRun(len(sweep.cases), len(sweep.cases) - len(todo), len(todo), failed,
                    time.perf_counter() - t0, Path(out))


def progress_bar(total: int, done: int, enabled: bool | None = None):
    """A Rich progress bar (rate and ETA) on a terminal; ``None`` when not a terminal."""
    if enabled is None:
        enabled = sys.stdout.isatty()
    if not enabled:
        return None
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, ProgressColumn,
                               TextColumn, TimeElapsedColumn, TimeRemainingColumn)
    from rich.text import Text

    class RateColumn(ProgressColumn):
        def render(self, task):
            speed = task.finished_speed or task.speed
            return Text("-- cases/s" if speed is None else f"{speed:.1f} cases/s")

    bar = Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(), RateColumn(),
                   TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn())
    bar.add_task("sweep", total=total, completed=done)
    return bar


# ---------------------------------------------------------------------------
# Benchmark
# ---------------------------------------------------------------------------


def builtin_sweep_path(name: str) -> Path:
    """Path of a built-in sweep file (``polypus/scenarios/sweeps/<name>.toml``)."""
    path = Path(str(resources.files("polypus") / "scenarios" / "sweeps" / f"{name}.toml"))
    if not path.is_file():
        raise SweepError(f"unknown built-in sweep {name!r}")
    return path


def sweep_benchmark(
    sweep: str | Path = "box-mu-T",
    workers: Iterable[int] | None = None,
    max_cases: int | None = None,
    batch_size: int | None = None,
    work_dir: str | Path | None = None,
    solver: str | None = None,
) -> list[dict]:
    """Throughput of a sweep on one core and on all cores.

    Each worker count runs the whole sweep from scratch on a fresh local
    cluster; the first batch of every worker is a warm-up (compiling and
    importing) that is not timed: its duration is reported separately.

    Parameters
    ----------
    sweep : str or path
        Built-in sweep name or sweep file (default the 1,000 cases of
        ``box-mu-T``).
    workers : iterable of int, optional
        Worker process counts (default ``(1, os.cpu_count())``).
    max_cases : int, optional
        Run only the first cases (for a quick check).
    solver : str, optional
        Solver for every case instead of the sweep file's (e.g. ``"reference"`` for a comparison).

    Returns
    -------
    list of dict
        Per worker count: ``workers``, ``cases``, ``steps``, ``elapsed_s``,
        ``cases_per_s``, ``steps_per_s``, ``warmup_s``, ``solver``.
    """
    import tempfile

    import pyarrow.compute as pc

    path = Path(sweep) if str(sweep).endswith(".toml") else builtin_sweep_path(str(sweep))
    loaded = load_sweep(path)
    spec = loaded.spec if solver is None else loaded.spec.model_copy(update={"solver": solver})
    cases = loaded.cases if max_cases is None else loaded.cases[:max_cases]
    loaded = Sweep(spec, loaded.source, loaded.base_source, cases, loaded.cups)
    counts = list(workers) if workers is not None else sorted({1, os.cpu_count() or 1})
    solver = resolve_solver(loaded.spec.solver)
    out = []
    with tempfile.TemporaryDirectory(dir=work_dir) as tmp:
        for n in counts:
            client, cluster = open_client(workers=n)
            try:
                t_warm = time.perf_counter()
                client.run(solve_batch_table, loaded.cases[:1], solver)  # every worker compiles once
                warmup = time.perf_counter() - t_warm
                result_path = Path(tmp) / f"bench-{n}.parquet"
                run = run_sweep(loaded, result_path, client, batch_size=batch_size)
            finally:
                close_client(client, cluster)
            steps = int(pc.sum(ResultStore(result_path).read_table().column("steps")).as_py() or 0)
            out.append({"workers": n, "cases": run.solved, "steps": steps, "elapsed_s": run.elapsed_s,
                        "cases_per_s": run.solved / run.elapsed_s, "steps_per_s": steps / run.elapsed_s,
                        "warmup_s": warmup, "solver": solver})
    return out
