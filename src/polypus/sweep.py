"""Design sweeps: a base scenario, the inputs to vary, one result row per case.

A sweep file is TOML::

    base = "paper-box-mu0.6"        # built-in scenario name or path to a scenario file
    mode = "product"                # "product" (cartesian) or "cases" (an explicit list)
    solver = "auto"                 # "auto": the fast batched solver if there is one

    [set]                           # optional: fixed overrides for every case
    dt_s = 0.005

    [vary]                          # any scenario field, by dotted path
    mu = { start = 0.2, stop = 1.2, num = 40 }
    "motion.duration_s" = [0.5, 1.0, 2.0]

    # mode = "cases" instead lists the cases:
    # [[cases]]
    # mu = 0.3
    # "grasp.point_mm" = [20, 250, 0]

A path ends in a field name, or in a list index (``grasp.point_mm.0``). Each
case is the base scenario's raw TOML with the overrides applied, validated as
any scenario file, and solved along its trajectory. A case that cannot be
built or solved (an invalid combination, a grasp that cannot hold) is a row
with its reason, never an abort of the sweep.

Execution is on Dask: a local cluster (one single-threaded worker process per
core) by default, or a running cluster given by its scheduler address, through
the same code path. Cases are grouped in batches; every finished batch is
appended to a :class:`polypus.resultstore.ResultStore`, so an interrupted sweep
resumes by running the same command again.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
import sys
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Literal, Union

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from .scenario import ScenarioError, parse_scenario, read_scenario_toml

#: Most points of an MVF curve stored per row (the curve is subsampled).
CURVE_POINTS = 400

#: Columns of a result row that are not inputs (the inputs are named by their dotted path).
OUTPUT_COLUMNS = ("case_id", "case_index", "ok", "feasible", "reason", "peak_mvf_N", "peak_time_s",
                  "peak_theta_deg", "final_mvf_N", "first_infeasible_time_s", "active_cups", "steps",
                  "curve_t_s", "curve_mvf_N", "solver", "solve_s", "selected_cup", "cup_capacity_N")

#: Default number of cases solved by one Dask task.
DEFAULT_BATCH_SIZE = 25

Scalar = Union[bool, int, float, str]
Value = Union[Scalar, list[Scalar]]


class SweepError(ScenarioError):
    """Bad sweep file: unknown field, empty range, unreadable file."""


class RangeSpec(BaseModel):
    """``num`` evenly spaced values from ``start`` to ``stop`` (both included)."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    start: float
    stop: float
    num: int = Field(ge=1, le=1_000_000)

    def values(self) -> list[float | int]:
        out = np.linspace(self.start, self.stop, self.num).tolist()
        if float(self.start).is_integer() and float(self.stop).is_integer() and all(
                float(v).is_integer() for v in out):
            return [int(v) for v in out]
        return out


class SweepSpec(BaseModel):
    """The sweep file, validated (unknown keys are errors)."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    base: str = Field(description="built-in scenario name or path to a scenario TOML file")
    mode: Literal["product", "cases"] = "product"
    solver: str = "auto"
    batch_size: int = Field(DEFAULT_BATCH_SIZE, ge=1, le=100_000)
    catalogue: str | None = Field(None, description="cup catalogue file; default the built-in one")
    vacuum_kPa: float = Field(-70.0, gt=-101.325, lt=0, description="gauge vacuum for the cup choice")
    safety_factor: float = Field(2.0, ge=1, description="on the peak MVF for the cup choice")
    set: dict[str, Value] = {}
    vary: dict[str, Union[RangeSpec, list[Value]]] = {}
    cases: list[dict[str, Value]] = []

    @model_validator(mode="after")
    def _mode_matches(self) -> "SweepSpec":
        if self.mode == "product" and self.cases:
            raise ValueError("cases is only allowed with mode = 'cases'")
        if self.mode == "cases" and self.vary:
            raise ValueError("vary is only allowed with mode = 'product'")
        if self.mode == "cases" and not self.cases:
            raise ValueError("mode = 'cases' needs at least one [[cases]] table")
        for path, values in self.vary.items():
            if isinstance(values, list) and not values:
                raise ValueError(f"vary.{path}: needs at least one value")
        return self


@dataclass(frozen=True)
class Case:
    """One case of a sweep.

    Attributes
    ----------
    index : int
        Position in the sweep (0-based).
    case_id : str
        Stable hash of the case's full scenario data (base plus overrides).
    inputs : dict
        The varied inputs, by dotted path.
    data : dict
        The scenario's raw data with every override applied.
    """

    index: int
    case_id: str
    inputs: dict[str, Any]
    data: dict = field(repr=False)


@dataclass(frozen=True)
class Sweep:
    """A loaded sweep: its specification, base scenario and expanded cases."""

    spec: SweepSpec
    source: str
    base_source: str
    cases: list[Case]
    cups: CupChoice | None = None

    @property
    def varied(self) -> list[str]:
        """Dotted paths of the varied inputs, in file order."""
        if self.spec.mode == "product":
            return list(self.spec.vary)
        return list(dict.fromkeys(k for c in self.spec.cases for k in c))


# ---------------------------------------------------------------------------
# Loading and expansion
# ---------------------------------------------------------------------------


def _format_error(source: str, exc: ValidationError) -> str:
    err = exc.errors()[0]
    loc = ".".join(str(p) for p in err["loc"] if not str(p).startswith(("function", "RangeSpec", "list[")))
    msg = err["msg"].removeprefix("Value error, ")
    if err["type"] == "extra_forbidden":
        msg = "unknown key (misspelled?)"
    elif err["type"] == "missing":
        msg = "missing required field"
    return f"{source}: {loc or 'sweep'}: {msg}"


def parse_sweep(data: dict, source: str = "sweep", base_dir: Path | None = None) -> Sweep:
    """Validate a sweep given as a dictionary and expand its cases.

    Parameters
    ----------
    data : dict
        Parsed TOML.
    source : str
        Label used in error messages.
    base_dir : Path, optional
        Folder against which a relative ``base`` path is resolved.

    Raises
    ------
    SweepError
        Naming the field, for an unknown key, an unknown scenario field, an
        empty range or an unreadable base scenario.
    """
    try:
        spec = SweepSpec.model_validate(data)
    except ValidationError as exc:
        raise SweepError(_format_error(source, exc)) from None
    base = spec.base
    if base_dir is not None and base.endswith(".toml") and not Path(base).is_absolute():
        base = str(base_dir / base)
    base_data, base_source = read_scenario_toml(base)
    base_model = parse_scenario(base_data, base_source)
    for table, paths in (("set", spec.set), ("vary", spec.vary)):
        for path in paths:
            check_field_path(base_model, path, f"{source}: {table}.{path}")
    for i, case in enumerate(spec.cases):
        for path in case:
            check_field_path(base_model, path, f"{source}: cases[{i}].{path}")
    fixed = apply_overrides(base_data, spec.set)
    cases = [
        _make_case(i, fixed, inputs)
        for i, inputs in enumerate(_case_inputs(spec))
    ]
    return Sweep(spec, source, base_source, cases, cup_choice(spec, base_dir))


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep TOML file (a relative ``base`` path is taken from its folder)."""
    path = Path(path)
    if not path.is_file():
        raise SweepError(f"{path}: no such sweep file")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise SweepError(f"{path}: cannot read: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise SweepError(f"{path}: not valid TOML: {exc}") from None
    return parse_sweep(data, str(path), base_dir=path.parent)


def _case_inputs(spec: SweepSpec) -> Iterable[dict[str, Any]]:
    if spec.mode == "cases":
        yield from (dict(c) for c in spec.cases)
        return
    paths = list(spec.vary)
    axes = [v.values() if isinstance(v, RangeSpec) else list(v) for v in spec.vary.values()]
    for combo in itertools.product(*axes):
        yield dict(zip(paths, combo))


def _make_case(index: int, fixed: dict, inputs: dict[str, Any]) -> Case:
    data = apply_overrides(fixed, inputs)
    return Case(index, case_id(data), inputs, data)


def case_id(data: dict) -> str:
    """Stable id of a case: a hash of its full scenario data (16 hex digits)."""
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def check_field_path(model: BaseModel, path: str, label: str) -> None:
    """Check that a dotted path names a field of the scenario (or a list index in one).

    Raises
    ------
    SweepError
        Naming the path and the fields allowed where it went wrong.
    """
    obj: Any = model
    for part in path.split("."):
        if isinstance(obj, BaseModel):
            fields = type(obj).model_fields
            if part not in fields:
                raise SweepError(f"{label}: unknown scenario field {part!r} "
                                 f"(allowed here: {', '.join(sorted(fields))})")
            obj = getattr(obj, part)
        elif isinstance(obj, (list, tuple)) and part.isdigit():
            if int(part) >= len(obj):
                raise SweepError(f"{label}: index {part} out of range (length {len(obj)})")
            obj = obj[int(part)]
        else:
            raise SweepError(f"{label}: {part!r} goes below a plain value")
    if isinstance(obj, BaseModel):
        raise SweepError(f"{label}: names a table, not a field")


def apply_overrides(data: dict, overrides: dict[str, Any]) -> dict:
    """A deep copy of scenario data with dotted-path overrides applied."""
    out = copy.deepcopy(data)
    for path, value in overrides.items():
        *parents, last = path.split(".")
        node: Any = out
        for part in parents:
            if isinstance(node, list):
                node = node[int(part)]
            else:
                node = node.setdefault(part, {})
        if isinstance(node, list):
            node[int(last)] = value
        else:
            node[last] = copy.deepcopy(value)
    return out


# ---------------------------------------------------------------------------
# Solving a batch of cases (runs on a Dask worker)
# ---------------------------------------------------------------------------


def fast_solver_available() -> bool:
    """Whether ``solve_mvf`` knows the ``"fast"`` solver."""
    from .mvf import solve_mvf

    p = np.array([[0.0, 0.0, 0.0]])
    n = np.array([[0.0, 1.0, 0.0]])
    try:
        solve_mvf(p, n, 0.5, np.zeros((1, 6)), solver="fast")
    except ValueError as exc:
        if "solver must be one of" in str(exc):
            return False
        raise
    return True


def resolve_solver(name: str) -> str:
    """``"auto"``: ``"fast"`` where registered, else ``"reference"``; other names unchanged."""
    if name != "auto":
        return name
    return "fast" if fast_solver_available() else "reference"


def _failure_row(case: Case, reason: str) -> dict:
    return {"ok": False, "feasible": False, "reason": reason}


def _result_row(result) -> dict:
    s = result.summary()
    mvf = result.solution.mvf_N
    stride = max(1, math.ceil(len(mvf) / CURVE_POINTS))
    idx = np.unique(np.r_[np.arange(0, len(mvf), stride), result.peak_index, len(mvf) - 1])
    return {
        "ok": True,
        "feasible": bool(s["feasible"]),
        "reason": "" if s["feasible"] else
                  f"cannot hold from t = {s['first_infeasible_time_s']:.4f} s",
        "peak_mvf_N": s["peak_mvf_N"],
        "peak_time_s": s["peak_time_s"],
        "peak_theta_deg": s["peak_theta_deg"],
        "final_mvf_N": s["final_mvf_N"],
        "first_infeasible_time_s": s["first_infeasible_time_s"],
        "active_cups": len(s["active_cups"]),
        "steps": s["steps"],
        "curve_t_s": result.kinematics.t_s[idx].tolist(),
        "curve_mvf_N": [float(v) if np.isfinite(v) else None for v in mvf[idx]],
    }


def solve_case(case: Case, solver: str):
    """Validate and solve one case; the :class:`ScenarioResult` or the reason it failed."""
    from .pipeline import solve_scenario

    try:
        scenario = parse_scenario(case.data, f"case {case.index}")
        return solve_scenario(scenario, solver=solver)
    except Exception as exc:  # a case never aborts the sweep: its reason is its row
        return f"{type(exc).__name__}: {exc}" if not isinstance(exc, ScenarioError) else str(exc)


def solve_batch(cases: list[Case], solver: str, cups: "CupChoice | None" = None) -> list[dict]:
    """Solve a batch of cases; one row per case, failures included.

    Runs on a Dask worker. With the ``"fast"`` solver the compiled kernels use
    one thread: the parallelism is Dask's, one worker process per core.
    With ``cups``, each row also names the smallest catalogued cup that holds
    its peak MVF with the safety factor (empty where none does).
    """
    _single_thread_numba()
    rows = []
    for case in cases:
        t0 = time.perf_counter()
        outcome = solve_case(case, solver)
        row = _failure_row(case, outcome) if isinstance(outcome, str) else _result_row(outcome)
        if cups is not None:
            row.update(cups.columns(row.get("peak_mvf_N")))
        rows.append({"case_id": case.case_id, "case_index": case.index, **_input_columns(case.inputs),
                     **row, "solver": solver, "solve_s": time.perf_counter() - t0})
    return rows


@dataclass(frozen=True)
class CupChoice:
    """Catalogue, vacuum [kPa] and safety factor for the ``selected_cup`` column."""

    catalogue: Any
    vacuum_kPa: float
    safety_factor: float

    def columns(self, peak_mvf_N: float | None) -> dict:
        from .cups import select_cup

        if peak_mvf_N is None:
            return {"selected_cup": "", "cup_capacity_N": None}
        sel = select_cup(self.catalogue, peak_mvf_N, self.vacuum_kPa, self.safety_factor)
        return {"selected_cup": "" if sel.cup is None else sel.cup.name, "cup_capacity_N": sel.capacity_N}


def cup_choice(spec: SweepSpec, base_dir: Path | None = None) -> CupChoice | None:
    """The sweep's cup choice, or ``None`` where :mod:`polypus.cups` is not there."""
    try:
        from .cups import load_catalogue
    except ImportError:
        return None
    path = spec.catalogue
    if path is not None and base_dir is not None and not Path(path).is_absolute():
        path = str(base_dir / path)
    return CupChoice(load_catalogue(path), spec.vacuum_kPa, spec.safety_factor)


def _single_thread_numba() -> None:
    try:
        import numba

        numba.set_num_threads(1)
    except (ImportError, ValueError):
        pass


def _input_columns(inputs: dict[str, Any]) -> dict[str, Any]:
    return {path: (json.dumps(v) if isinstance(v, (list, dict)) else v) for path, v in inputs.items()}


# ---------------------------------------------------------------------------
# Execution on Dask
# ---------------------------------------------------------------------------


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
    from distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler, timeout="20s"), None
    n = workers or os.cpu_count() or 1
    if n < 1:
        raise SweepError(f"--workers must be >= 1, got {n}")
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=40)
    return Client(cluster), cluster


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

    from .resultstore import ResultStore

    t0 = time.perf_counter()
    store = ResultStore(out)
    done = store.stored_ids()
    todo = [c for c in sweep.cases if c.case_id not in done]
    solver = resolve_solver(sweep.spec.solver)
    groups = batches(todo, batch_size or sweep.spec.batch_size)
    keys = [f"polypus-sweep-{g[0].case_id}-{len(g)}" for g in groups]
    futures = [client.submit(solve_batch, g, solver, sweep.cups, key=k, pure=False)
               for g, k in zip(groups, keys)]
    failed = 0
    try:
        for fut in as_completed(futures):
            try:
                rows = fut.result()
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
    from importlib import resources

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

    import pandas as pd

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
                client.run(solve_batch, loaded.cases[:1], solver)  # every worker compiles once
                warmup = time.perf_counter() - t_warm
                result_path = Path(tmp) / f"bench-{n}.parquet"
                run = run_sweep(loaded, result_path, client, batch_size=batch_size)
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()
            steps = int(pd.read_parquet(result_path, columns=["steps"])["steps"].fillna(0).sum())
            out.append({"workers": n, "cases": run.solved, "steps": steps, "elapsed_s": run.elapsed_s,
                        "cases_per_s": run.solved / run.elapsed_s, "steps_per_s": steps / run.elapsed_s,
                        "warmup_s": warmup, "solver": solver})
    return out
