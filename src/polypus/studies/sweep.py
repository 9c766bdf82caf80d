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

Running the cases (on Dask, resumable) is :mod:`.sweep_run`; a batch solved together, its rows
built in columns, :mod:`.sweep_rows`.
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
from typing import Any, Iterable, Literal, Union

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from ..cups import load_catalogue, select_cup
from ..defaults import DEFAULT_SAFETY_FACTOR, DEFAULT_SOLVER, DEFAULT_VACUUM_KPA
from ..exceptions import InputError, PolypusError
from ..pipeline import solve_prepared
from ..scenario.build import with_contact_model
from .case_cache import CaseCache
from ..scenario.files import parse_scenario, read_scenario_toml

#: Most points of an MVF curve stored per row (the curve is subsampled).
CURVE_POINTS = 400

#: Columns of a result row that are not inputs (the inputs are named by their dotted path).
OUTPUT_COLUMNS = ("case_id", "case_index", "ok", "feasible", "reason", "peak_mvf_N", "peak_time_s",
                  "peak_theta_deg", "final_mvf_N", "first_infeasible_time_s", "active_cups", "steps",
                  "curve_t_s", "curve_mvf_N", "solver", "contact", "solve_s", "selected_cup", "cup_capacity_N",
                  "retime_motion_time_s", "retime_total_time_s", "retime_reason")
#: Columns a sweep with ``retime = { cup = ..., safety = ... }`` adds (issue 12).
RETIME_COLUMNS = OUTPUT_COLUMNS[-3:]

#: Default number of cases solved by one Dask task.
DEFAULT_BATCH_SIZE = 100

#: Most cases one sweep may expand to (each holds a copy of the scenario's data): split a larger one.
MAX_SWEEP_CASES = 100_000
#: Largest magnitude of a range's ends (no scenario field gets near it; near 1e308 ``linspace`` overflows).
MAX_RANGE_VALUE = 1e9

Scalar = Union[bool, int, float, str]
Value = Union[Scalar, list[Scalar]]


class SweepError(InputError):
    """Bad sweep file: unknown field, empty range, unreadable file."""


class RangeSpec(BaseModel):
    """``num`` evenly spaced values from ``start`` to ``stop`` (both included)."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    start: float = Field(ge=-MAX_RANGE_VALUE, le=MAX_RANGE_VALUE, allow_inf_nan=False)
    stop: float = Field(ge=-MAX_RANGE_VALUE, le=MAX_RANGE_VALUE, allow_inf_nan=False)
    num: int = Field(ge=1, le=MAX_SWEEP_CASES)

    def values(self) -> list[float | int]:
        out = np.linspace(self.start, self.stop, self.num).tolist()
        if float(self.start).is_integer() and float(self.stop).is_integer() and all(
                float(v).is_integer() for v in out):
            return [int(v) for v in out]
        return out


class RetimeSpec(BaseModel):
    """``retime = { cup = "...", safety = S }``: each row gets the time-optimal cycle time for that cup."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    cup: str = Field(min_length=1)
    safety: float = Field(DEFAULT_SAFETY_FACTOR, ge=1, le=100, allow_inf_nan=False)
    grid_points: int = Field(200, ge=8, le=100_000)


class SweepSpec(BaseModel):
    """The sweep file, validated (unknown keys are errors)."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    base: str = Field(description="built-in scenario name or path to a scenario TOML file")
    mode: Literal["product", "cases"] = "product"
    solver: str = DEFAULT_SOLVER
    batch_size: int = Field(DEFAULT_BATCH_SIZE, ge=1, le=100_000)
    catalogue: str | None = Field(None, description="cup catalogue file; default the built-in one")
    vacuum_kPa: float = Field(DEFAULT_VACUUM_KPA, gt=-101.325, lt=0, allow_inf_nan=False,
                              description="gauge vacuum for the cup choice")
    safety_factor: float = Field(DEFAULT_SAFETY_FACTOR, ge=1, le=100, allow_inf_nan=False,
                                 description="on the peak MVF for the cup choice")
    retime: RetimeSpec | None = None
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
        count = len(self.cases) if self.mode == "cases" else math.prod(
            v.num if isinstance(v, RangeSpec) else len(v) for v in self.vary.values())
        if count > MAX_SWEEP_CASES:
            raise ValueError(f"vary: {count:.3g} cases, more than the limit of {MAX_SWEEP_CASES:,}: "
                             f"split the sweep into smaller ones")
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


def parse_sweep(data: dict, source: str = "sweep", base_dir: Path | None = None,
                contact: str | None = None) -> Sweep:
    """Validate a sweep given as a dictionary and expand its cases.

    Parameters
    ----------
    data : dict
        Parsed TOML.
    source : str
        Label used in error messages.
    base_dir : Path, optional
        Folder against which a relative ``base`` path is resolved.
    contact : str, optional
        Contact model of every case (``--contact``): set as ``contact.model`` after the file's
        ``[set]``, so it is part of each case's data and id (a resumed sweep under another model
        solves its cases anew).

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
    if contact is not None:
        fixed = apply_overrides(fixed, _contact_override(spec, base_model, contact))
    cases = [
        _make_case(i, fixed, inputs)
        for i, inputs in enumerate(_case_inputs(spec))
    ]
    return Sweep(spec, source, base_source, cases, cup_choice(spec, base_dir))


def _contact_override(spec: SweepSpec, base_model, contact: str) -> dict[str, str]:
    """``{"contact.model": contact}``, checked against the base scenario's contact parameters."""
    varied = list(spec.vary) + [k for c in spec.cases for k in c]
    if "contact.model" in varied:
        raise SweepError("--contact: the sweep varies contact.model itself; drop one of the two")
    try:
        with_contact_model(base_model, contact)
    except InputError as exc:
        raise SweepError(f"--contact: {exc}") from None
    return {"contact.model": contact}


def load_sweep(path: str | Path, contact: str | None = None) -> Sweep:
    """Read and validate a sweep TOML file (a relative ``base`` path is taken from its folder); ``contact``:
    the contact model of every case (:func:`parse_sweep`)."""
    path = Path(path)
    if not path.is_file():
        raise SweepError(f"{path}: no such sweep file")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise SweepError(f"{path}: cannot read: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise SweepError(f"{path}: not valid TOML: {exc}") from None
    return parse_sweep(data, str(path), base_dir=path.parent, contact=contact)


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


def _failure_row(case: Case, reason: str) -> dict:
    return {"ok": False, "feasible": False, "reason": reason,
            "contact": (case.data.get("contact") or {}).get("model") or "rigid"}


def _result_row(result) -> dict:
    """A solved case's row of the plain path: :func:`result_values`, the curve as lists (``None`` where not finite)."""
    row = result_values(result)
    row["curve_t_s"] = row["curve_t_s"].tolist()
    row["curve_mvf_N"] = _finite_or_none(row["curve_mvf_N"])
    return row


def result_values(result) -> dict[str, Any]:
    """A solved case's output values (the :meth:`ScenarioResult.summary` numbers), its curve as arrays.

    The one definition of a row, for the plain path (:func:`solve_batch`) and the batched one
    (:mod:`.sweep_rows`): the peak found once; ``None`` where the grasp cannot hold.
    """
    mvf, k = result.solution.mvf_N, result.kinematics
    feasible, first, final = result.feasible, result.first_infeasible_time_s, result.final_mvf_N
    peak = result.peak_index  # the first step within PEAK_TIE_RTOL of the largest MVF
    idx = curve_indices(len(mvf), peak)
    return {
        "ok": True,
        "feasible": feasible,
        "reason": "" if feasible else f"cannot hold from t = {first:.4f} s",
        "peak_mvf_N": result.peak_mvf_N if feasible else None,
        "peak_time_s": float(k.t_s[peak]) if feasible else None,
        "peak_theta_deg": float(np.rad2deg(k.theta_rad[peak])) if feasible else None,
        "final_mvf_N": final if np.isfinite(final) else None,
        "first_infeasible_time_s": first,
        "active_cups": len(result.grasp.active_indices),
        "steps": len(k),
        "curve_t_s": k.t_s[idx],
        "curve_mvf_N": mvf[idx],
        "contact": result.contact,
    }


def curve_indices(n: int, peak: int) -> np.ndarray:
    """The steps of the stored curve: every ``stride``-th, the peak and the last (sorted, once each)."""
    stride = max(1, math.ceil(n / CURVE_POINTS))
    extra = sorted({i for i in (peak, n - 1) if i % stride})
    grid = np.arange(0, n, stride)
    return np.sort(np.concatenate([grid, extra])) if extra else grid


def _finite_or_none(values: np.ndarray) -> list:
    """``values`` as Python floats, ``None`` where not finite (one conversion, not one per value)."""
    out = values.tolist()
    finite = np.isfinite(values)
    return out if finite.all() else [v if f else None for v, f in zip(out, finite.tolist())]


def failure_reason(exc: Exception) -> str:
    """A failed case's ``reason``: the message of an invalid case or of one that cannot hold; a bug named as one."""
    if isinstance(exc, PolypusError):
        return str(exc)
    return f"internal error (a bug in polypus): {type(exc).__name__}: {exc}"


def solve_case(case: Case, solver: str, cache: CaseCache | None = None):
    """Validate and solve one case; the :class:`ScenarioResult` or the reason it failed."""
    try:
        scenario = parse_scenario(case.data, f"case {case.index}")
        return solve_prepared((cache or CaseCache()).prepare(scenario), solver)
    except Exception as exc:  # noqa: BLE001 - a case never aborts the sweep: its reason is its row
        return failure_reason(exc)


def solve_batch(cases: list[Case], solver: str, cups: "CupChoice | None" = None) -> list[dict]:
    """Solve a batch of cases one after the other; one row (a dict) per case, failures included.

    The plain path: a sweep's workers run :func:`.sweep_rows.solve_batch_table`, the same rows
    solved together and built in columns (tested against this). With the ``"fast"`` solver the compiled kernels use
    one thread: the parallelism is Dask's, one worker process per core.
    With ``cups``, each row also names the smallest catalogued cup that holds
    its peak MVF with the safety factor (empty where none does).
    """
    _single_thread_numba()
    rows = []
    cache = CaseCache()
    for case in cases:
        t0 = time.perf_counter()
        outcome = solve_case(case, solver, cache)
        row = _failure_row(case, outcome) if isinstance(outcome, str) else _result_row(outcome)
        if cups is not None:
            row.update(cups.columns(row.get("peak_mvf_N")))
        if cups is not None and cups.retime is not None:
            row.update(_retime_columns(case, cups, solver) if row.get("feasible") else
                       {"retime_motion_time_s": None, "retime_total_time_s": None, "retime_reason": "cannot hold"})
        rows.append({"case_id": case.case_id, "case_index": case.index, **_input_columns(case.inputs),
                     **row, "solver": solver, "solve_s": time.perf_counter() - t0})
    return rows


@dataclass(frozen=True)
class CupChoice:
    """Catalogue, vacuum [kPa] and safety factor for the ``selected_cup`` column."""

    catalogue: Any
    vacuum_kPa: float
    safety_factor: float
    retime: RetimeSpec | None = None

    def columns(self, peak_mvf_N: float | None) -> dict:
        if peak_mvf_N is None:
            return {"selected_cup": "", "cup_capacity_N": None}
        sel = select_cup(self.catalogue, peak_mvf_N, self.vacuum_kPa, self.safety_factor)
        return {"selected_cup": "" if sel.cup is None else sel.cup.name, "cup_capacity_N": sel.capacity_N}


def cup_choice(spec: SweepSpec, base_dir: Path | None = None) -> CupChoice:
    """The sweep's catalogue, vacuum and safety factor for the ``selected_cup`` column."""
    path = spec.catalogue
    if path is not None and base_dir is not None and not Path(path).is_absolute():
        path = str(base_dir / path)
    catalogue = load_catalogue(path)
    if spec.retime is not None:
        catalogue.get(spec.retime.cup)  # an unknown cup is an error at load time
    return CupChoice(catalogue, spec.vacuum_kPa, spec.safety_factor, spec.retime)


def _retime_columns(case: Case, cups: CupChoice, solver: str) -> dict:
    """The time-optimal motion and total times of one case (:func:`polypus.studies.retime.retime`)."""
    from .retime import retime  # its planner's kernels import numba: only a sweep with a retime column needs it

    spec = cups.retime
    try:
        r = retime(parse_scenario(case.data, f"case {case.index}"), cups.catalogue.get(spec.cup), cups.vacuum_kPa,
                   spec.safety, solver, spec.grid_points)
    except PolypusError as exc:
        return {"retime_motion_time_s": None, "retime_total_time_s": None, "retime_reason": str(exc)}
    return {"retime_motion_time_s": r.motion_time_s, "retime_total_time_s": r.total_time_s, "retime_reason": ""}


def _single_thread_numba() -> None:
    try:
        import numba  # optional: only the fast solver needs it
    except ImportError:
        return
    numba.set_num_threads(1)


def _input_columns(inputs: dict[str, Any]) -> dict[str, Any]:
    return {path: (json.dumps(v) if isinstance(v, (list, dict)) else v) for path, v in inputs.items()}
