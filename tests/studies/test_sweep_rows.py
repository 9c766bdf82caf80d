"""A batch solved together, in columns, against the plain path (one case after the other, one dict each)."""

import io

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from polypus import pipeline
from polypus.studies import case_cache, sweep, sweep_rows
from polypus.studies.case_cache import _Motions
from polypus.studies.sweep import load_sweep, parse_sweep, solve_batch
from polypus.studies.sweep_rows import solve_batch_table
from polypus.studies.sweep_run import builtin_sweep_path

FAST_SET = {"dt_s": 0.01, "motion.hold_before_s": 0.0, "motion.hold_after_s": 0.05}


def _stored(rows_or_table):
    """What the result store's file reads back as: the plain path's rows as it wrote them, or the table."""
    buffer = io.BytesIO()
    if isinstance(rows_or_table, list):
        pd.DataFrame(rows_or_table).to_parquet(buffer, index=False)
    else:
        pq.write_table(rows_or_table, buffer)
    buffer.seek(0)
    schema = pq.read_schema(io.BytesIO(buffer.getvalue())).remove_metadata()
    return pd.read_parquet(buffer).drop(columns="solve_s"), schema.remove(schema.get_field_index("solve_s"))


def _fresh(monkeypatch) -> None:
    monkeypatch.setattr(case_cache, "MOTIONS", _Motions())


def test_the_benchmark_sweep_in_columns_is_the_plain_rows_bit_for_bit(monkeypatch):
    """Sixty cases of ``box-mu-T`` (two sub-batches, three solver calls of at most 40,000 steps): same columns,
    types, order and values, the fast solver's to the last bit."""
    sweep = load_sweep(builtin_sweep_path("box-mu-T"))
    cases = sweep.cases[:60]
    monkeypatch.setattr(sweep_rows, "SUB_BATCH_CASES", 40)
    _fresh(monkeypatch)
    plain, plain_schema = _stored(solve_batch(cases, "fast", sweep.cups))
    _fresh(monkeypatch)
    calls = []
    solve_chunk = pipeline._solve_fast_chunk
    monkeypatch.setattr(pipeline, "_solve_fast_chunk", lambda p, *a: calls.append(len(p)) or solve_chunk(p, *a))
    table, table_schema = _stored(solve_batch_table(cases, "fast", sweep.cups))
    assert calls == [27, 13, 20]
    assert table_schema == plain_schema
    pd.testing.assert_frame_equal(table, plain, check_exact=True)
    assert plain["feasible"].all() and len(plain) == 60


def test_failures_other_models_and_cup_counts_are_the_plain_rows():
    """An invalid case, a grasp that cannot hold, other cup counts (their own solver
    call) and other contact models (one case at a time): the plain path's values; the columns in one
    fixed order (the plain path's follows the first row of each batch)."""
    sweep = parse_sweep({"base": "paper-box-mu0.6", "mode": "cases", "set": FAST_SET,
                         "cases": [{"mu": 0.0}, {"mu": 0.6}, {"gripper.fingers": 1, "gripper.phalanxes": 1},
                                   {"gripper.phalanxes": 1}, {"mu": 0.02}, {"contact.model": "compliant"},
                                   {"contact.model": "stable"}, {"body.mass_kg": 2.0, "mu": 0.9}]})
    plain, _ = _stored(solve_batch(sweep.cases, "fast", sweep.cups))
    table, schema = _stored(solve_batch_table(sweep.cases, "fast", sweep.cups))
    assert list(table.columns[:5]) == ["case_id", "case_index", "mu", "gripper.fingers", "gripper.phalanxes"]
    pd.testing.assert_frame_equal(table, plain[table.columns], check_exact=True)
    assert table["ok"].tolist() == [False] + [True] * 7
    assert table["feasible"].tolist() == [False, True, False, True, True, True, True, True]
    assert table["contact"][5].startswith("compliant")
    assert schema.field("active_cups").type == "double"  # an integer column with a gap: floats, as pandas did


def test_retimed_rows_are_the_plain_rows():
    sweep = parse_sweep({"base": "paper-box-mu0.6", "mode": "cases", "set": FAST_SET,
                         "retime": {"cup": "festo-vasb-30", "safety": 1.0, "grid_points": 40},
                         "cases": [{"gripper.fingers": 2, "gripper.phalanxes": 3},
                                   {"gripper.fingers": 1, "gripper.phalanxes": 1}]})
    plain, plain_schema = _stored(solve_batch(sweep.cases, "fast", sweep.cups))
    table, table_schema = _stored(solve_batch_table(sweep.cases, "fast", sweep.cups))
    assert table_schema == plain_schema
    pd.testing.assert_frame_equal(table, plain, check_exact=True)
    assert table["retime_motion_time_s"].notna().tolist() == [True, False]
    assert table["retime_reason"].tolist() == ["", "cannot hold"]


def test_without_a_cup_choice_and_with_the_reference_solver():
    sweep = parse_sweep({"base": "paper-box-mu0.6", "set": FAST_SET, "vary": {"mu": [0.0, 0.5, 1.0]}})
    plain, plain_schema = _stored(solve_batch(sweep.cases, "reference"))
    table, table_schema = _stored(solve_batch_table(sweep.cases, "reference"))
    assert "selected_cup" not in table.columns
    pd.testing.assert_frame_equal(table, plain[table.columns], check_exact=True)
    assert table["solver"].tolist() == ["reference"] * 3


@pytest.mark.parametrize("n", [0, 1])
def test_small_batches(n):
    sweep = load_sweep(builtin_sweep_path("box-mu-T"))
    table = solve_batch_table(sweep.cases[:n], "fast", sweep.cups)
    assert table.num_rows == n and table.column_names[:2] == ["case_id", "case_index"]
    assert table.column_names[-2:] == ["solver", "solve_s"]


def test_curve_steps_are_every_stride_th_the_peak_and_the_last():
    for n in (1, 2, 399, 400, 401, 805, 1508, 4000):
        stride = max(1, -(-n // sweep.CURVE_POINTS))
        for peak in {p for p in (0, 1, n // 3, n - 2, n - 1) if 0 <= p < n}:
            plain = np.unique(np.r_[np.arange(0, n, stride), peak, n - 1])
            np.testing.assert_array_equal(sweep.curve_indices(n, peak), plain)


@pytest.mark.parametrize("case, holds", [({"mu": 0.6}, True), ({"gripper.fingers": 1, "gripper.phalanxes": 1}, False)])
def test_a_row_is_the_results_summary_and_its_curve(case, holds):
    """The one definition of a row (both paths build theirs from it) against the result's own summary and
    series: a grasp that holds and one that cannot (no peak, the first step it cannot hold)."""
    data = parse_sweep({"base": "paper-box-mu0.6", "mode": "cases", "set": FAST_SET, "cases": [case]})
    result = sweep.solve_case(data.cases[0], "fast")
    s, series = result.summary(), result.series()
    row = sweep._result_row(result)
    assert row["feasible"] is s["feasible"] is holds
    for key in ("peak_mvf_N", "peak_time_s", "peak_theta_deg", "final_mvf_N", "first_infeasible_time_s", "steps"):
        assert row[key] == s[key], key
    assert row["active_cups"] == len(s["active_cups"]) and row["contact"] == result.contact
    assert row["reason"] == ("" if s["feasible"] else f"cannot hold from t = {s['first_infeasible_time_s']:.4f} s")
    n = s["steps"]
    picked = np.unique(np.r_[np.arange(0, n, -(-n // sweep.CURVE_POINTS)), result.peak_index, n - 1])
    assert row["curve_t_s"] == [series["t_s"][i] for i in picked]
    assert row["curve_mvf_N"] == [series["mvf_N"][i] for i in picked]
