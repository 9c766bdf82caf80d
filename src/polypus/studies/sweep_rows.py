"""A batch of sweep cases solved together, its rows built in columns: one Arrow table per batch.

:func:`polypus.studies.sweep.solve_batch` solves one case after the other
and gives one dictionary per case: the plain path, and the reference of this
one. :func:`solve_batch_table` gives the same rows as one Arrow table, which a
Dask worker pickles as a few buffers and the result store writes as it is:

* the cases are validated and prepared one by one (the :class:`CaseCache`
  shares bodies, grasps, kinematics and wrenches between them), then solved
  by :func:`polypus.pipeline.solve_prepared_many`: the fast solver's cases in a
  few calls, each case's numbers bit for bit those of a call of its own;
* each column is built once from the batch's values, with the types that
  ``pandas.DataFrame(rows).to_parquet`` gave those rows (a float column with
  gaps is a float column with nulls, an integer one with gaps a float one, a
  column without any value the null type), so the stored file reads back as
  the plain path's does. The columns come in one order, a row's of the plain
  path (whose own order follows the first row of each batch: inputs that the
  first case of a ``cases`` sweep lacks came last), and a column that the
  plain path leaves out of a batch where every case failed is there, null.

A case's ``solve_s`` is its own preparation and row time plus its share, by
steps, of the batch's solver calls.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ..pipeline import Prepared, ScenarioResult, solve_prepared_many
from ..scenario.files import parse_scenario
from .case_cache import CaseCache
from .sweep import (Case, CupChoice, _failure_row, _input_columns, _retime_columns, _single_thread_numba,
                    failure_reason, result_values, solve_case)

#: Most cases prepared and solved at once in a batch (bounds the solutions held in memory).
SUB_BATCH_CASES = 32

#: Each output column and its kind, in the order of a row of the plain path (inputs come before them).
RESULT_COLUMNS = (("ok", "bool"), ("feasible", "bool"), ("reason", "str"), ("peak_mvf_N", "float"),
                  ("peak_time_s", "float"), ("peak_theta_deg", "float"), ("final_mvf_N", "float"),
                  ("first_infeasible_time_s", "float"), ("active_cups", "int"), ("steps", "int"),
                  ("curve_t_s", "list"), ("curve_mvf_N", "list"), ("contact", "str"))
CUP_COLUMNS = (("selected_cup", "str"), ("cup_capacity_N", "float"))
RETIME_KINDS = (("retime_motion_time_s", "float"), ("retime_total_time_s", "float"), ("retime_reason", "str"))
TAIL_COLUMNS = (("solver", "str"), ("solve_s", "float"))


def solve_batch_table(cases: list[Case], solver: str, cups: CupChoice | None = None):
    """:func:`polypus.studies.sweep.solve_batch` as one ``pyarrow.Table``: the same rows, in columns.

    Runs on a Dask worker (one numba thread: the parallelism is Dask's).
    """
    _single_thread_numba()
    cache = CaseCache()
    values: dict[str, list] = {}
    for start in range(0, len(cases), SUB_BATCH_CASES):
        for row in _solve_rows(cases[start:start + SUB_BATCH_CASES], solver, cups, cache):
            for key, v in row.items():
                values.setdefault(key, []).append(v)
    return _table(cases, values, cups, solver)


def _solve_rows(cases: list[Case], solver: str, cups: CupChoice | None, cache: CaseCache) -> list[dict]:
    """The output values of each case (inputs and ids apart), as :func:`.sweep.solve_batch` gives them."""
    prepared: list[Prepared | str] = []
    prep_s = []
    for case in cases:
        t = time.perf_counter()
        prepared.append(_prepare(case, cache))
        prep_s.append(time.perf_counter() - t)
    ready = [i for i, p in enumerate(prepared) if not isinstance(p, str)]
    t_solve = time.perf_counter()
    try:
        solved = solve_prepared_many([prepared[i] for i in ready], solver)  # type: ignore[misc]
    except Exception:  # noqa: BLE001 - a bug in one case must not take the batch: solve them one by one
        solved = [solve_case(cases[i], solver, cache) for i in ready]
    solve_s = time.perf_counter() - t_solve
    outcomes: list[ScenarioResult | str] = list(prepared)  # type: ignore[arg-type]
    for i, r in zip(ready, solved):
        outcomes[i] = str(r) if isinstance(r, Exception) else r
    steps = np.array([0 if isinstance(o, str) else len(o.kinematics) for o in outcomes], dtype=float)
    share = steps / steps.sum() if steps.sum() > 0 else steps
    rows = []
    for case, outcome, own_s, part in zip(cases, outcomes, prep_s, share):
        t = time.perf_counter()
        row = _failure_values(case, outcome) if isinstance(outcome, str) else result_values(outcome)
        if cups is not None:
            row.update(cups.columns(row["peak_mvf_N"] if row["ok"] else None))
            if cups.retime is not None:
                row.update(_retime_columns(case, cups, solver) if row["feasible"] else
                           {"retime_motion_time_s": None, "retime_total_time_s": None,
                            "retime_reason": "cannot hold"})
        row["solve_s"] = own_s + part * solve_s + (time.perf_counter() - t)
        rows.append(row)
    return rows


def _prepare(case: Case, cache: CaseCache) -> Prepared | str:
    """The case validated and prepared, or the reason it cannot be (as :func:`.sweep.solve_case` words it)."""
    try:
        return cache.prepare(parse_scenario(case.data, f"case {case.index}"))
    except Exception as exc:  # noqa: BLE001 - a case never aborts the sweep: its reason is its row
        return failure_reason(exc)


def _failure_values(case: Case, reason: str) -> dict[str, Any]:
    """A failed case's values: the numbers the plain path's row lacks are NaN (``None`` is a result's "none")."""
    missing = dict.fromkeys(("peak_mvf_N", "peak_time_s", "peak_theta_deg", "final_mvf_N",
                             "first_infeasible_time_s", "active_cups", "steps"), math.nan)
    return {**_failure_row(case, reason), **missing, "curve_t_s": None, "curve_mvf_N": None}


def _table(cases: list[Case], values: dict[str, list], cups: CupChoice | None, solver: str):
    """The batch's Arrow table: ids, inputs, then the output columns in the plain path's order."""
    import pyarrow as pa

    kinds = list(RESULT_COLUMNS) + (list(CUP_COLUMNS) if cups is not None else [])
    kinds += list(RETIME_KINDS) if cups is not None and cups.retime is not None else []
    inputs = [_input_columns(c.inputs) for c in cases]
    names = ["case_id", "case_index"] + list(dict.fromkeys(k for row in inputs for k in row))
    columns = [_column([c.case_id for c in cases], "str"), _column([c.index for c in cases], "int")]
    columns += [_input_column([row.get(k) for row in inputs]) for k in names[2:]]
    values = {**values, "solver": [solver] * len(cases)}
    for name, kind in kinds + list(TAIL_COLUMNS):
        names.append(name)
        columns.append(_column(values.get(name, []), kind))
    return pa.table(columns, names=names)


def _column(values: list, kind: str):
    """One column with the type pandas gave the plain path's rows.

    ``None`` and NaN are nulls; a column of ``None`` only has the null type (pandas: an object column of
    ``None``), one with a NaN (a value a failed case's row lacks) the float type, as do integers with a gap.
    """
    import pyarrow as pa

    if all(v is None for v in values):
        return pa.nulls(len(values))
    if kind == "list":
        return _list_column(values)
    if kind == "int" and any(v is None or v != v for v in values):
        kind = "float"
    types = {"bool": pa.bool_(), "str": pa.large_string(), "float": pa.float64(), "int": pa.int64()}
    return pa.array(values, type=types[kind], from_pandas=True)


def _list_column(values: list):
    """A list<double> column from arrays (``None`` a null list; a value that is not finite a null element)."""
    import pyarrow as pa

    lengths = np.array([0 if v is None else len(v) for v in values], dtype=np.int32)
    offsets = np.r_[np.int32(0), np.cumsum(lengths, dtype=np.int32)]
    parts = [np.asarray(v, dtype=float) for v in values if v is not None]
    flat = np.concatenate(parts) if parts else np.zeros(0)
    items = pa.array(flat, type=pa.float64(), mask=~np.isfinite(flat))
    missing = pa.array([v is None for v in values], type=pa.bool_())
    return pa.ListArray.from_arrays(pa.array(offsets, type=pa.int32()), items, mask=missing)


def _input_column(values: list):
    """An input column typed as pandas infers it: bools, integers, numbers (ints and floats) or strings."""
    import pyarrow as pa

    if all(isinstance(v, bool) for v in values):
        return pa.array(values, type=pa.bool_())
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return pa.array(values, type=pa.int64())
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return pa.array([float(v) for v in values], type=pa.float64(), from_pandas=True)
    if all(isinstance(v, str) for v in values):
        return pa.array(values, type=pa.large_string())
    return pa.array(values, from_pandas=True)
