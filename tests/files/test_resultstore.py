"""The result store: chunks appended atomically, resumable, never a duplicated row."""

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from polypus.files.resultstore import ResultStore


def rows(ids, value=1.0):
    return [{"case_id": i, "case_index": n, "peak_mvf_N": value + n} for n, i in enumerate(ids)]


def test_append_then_consolidate_keeps_every_row_once_in_order(tmp_path):
    store = ResultStore(tmp_path / "r.parquet")
    assert store.stored_ids() == set()
    store.append(rows(["c", "d"]))
    store.append(rows(["a", "b"]))
    assert len(store.part_files()) == 2 and not store.path.exists()
    store.consolidate(order=["a", "b", "c", "d"])
    df = pd.read_parquet(store.path)
    assert list(df["case_id"]) == ["a", "b", "c", "d"]
    assert not store.parts_dir.exists()


def test_rows_already_stored_are_not_written_again(tmp_path):
    store = ResultStore(tmp_path / "r.parquet")
    store.append(rows(["a", "b"]))
    assert store.append(rows(["a", "b"], value=99.0)) is None
    part = store.append(rows(["b", "c", "c"]))
    assert pd.read_parquet(part)["case_id"].tolist() == ["c"]
    fresh = ResultStore(tmp_path / "r.parquet")  # a resumed run reads the ids back from disk
    assert fresh.stored_ids() == {"a", "b", "c"}
    assert fresh.read()["peak_mvf_N"].tolist()[:2] == [1.0, 2.0]


def test_resume_after_consolidation_merges_old_and_new(tmp_path):
    store = ResultStore(tmp_path / "r.parquet")
    store.append(rows(["a"]))
    store.consolidate()
    again = ResultStore(tmp_path / "r.parquet")
    assert again.stored_ids() == {"a"}
    again.append(rows(["a", "b"]))
    again.consolidate()
    assert sorted(pd.read_parquet(again.path)["case_id"]) == ["a", "b"]


def test_a_crash_between_consolidation_and_cleanup_leaves_no_duplicate(tmp_path):
    store = ResultStore(tmp_path / "r.parquet")
    store.append(rows(["a", "b"]))
    (part,) = store.part_files()
    kept = part.read_bytes()
    store.consolidate()
    part.parent.mkdir()
    part.write_bytes(kept)  # as if the process died before removing the part
    again = ResultStore(tmp_path / "r.parquet")
    assert len(again.read()) == 2
    again.consolidate()
    assert pd.read_parquet(again.path)["case_id"].tolist() == ["a", "b"]


def test_half_written_files_are_never_read_and_are_cleaned(tmp_path):
    store = ResultStore(tmp_path / "r.parquet")
    store.append(rows(["a"]))
    junk = store.parts_dir / ".part-deadbeef.parquet.x.tmp"
    junk.write_bytes(b"PAR1 half a file")  # what a killed writer leaves
    assert ResultStore(store.path).stored_ids() == {"a"}
    store.consolidate()
    assert not junk.exists() and not store.parts_dir.exists()


def test_a_failed_write_leaves_nothing_under_the_final_name(tmp_path, monkeypatch):
    store = ResultStore(tmp_path / "r.parquet")
    store.append(rows(["a"]))

    def boom(table, path, **kw):
        open(path, "wb").write(b"PAR1 partial")
        raise OSError("disk full")

    monkeypatch.setattr(pq, "write_table", boom)
    with pytest.raises(OSError):
        store.consolidate()
    assert not store.path.exists()
    assert [p.name for p in store.parts_dir.iterdir() if p.name.endswith(".tmp")] == []
    assert len(store.part_files()) == 1  # the finished part is still there for the next run


def test_arrow_chunks_and_row_chunks_meet_in_one_table(tmp_path):
    store = ResultStore(tmp_path / "r.parquet")
    store.append(pa.table({"case_id": ["b", "a"], "steps": pa.array([3, 4], type=pa.int64()),
                           "first_infeasible_time_s": pa.nulls(2)}))
    store.append(pa.table({"case_id": ["a", "c"], "steps": pa.array([None, 2.5], type=pa.float64())}))
    store.append([{"case_id": "d", "first_infeasible_time_s": 0.25, "note": "x"}])
    assert len(store.part_files()) == 3
    store.consolidate(order=["a", "b", "c", "d"])
    df = pd.read_parquet(store.path)
    assert list(df.columns) == ["case_id", "steps", "first_infeasible_time_s", "note"]
    assert list(df["case_id"]) == ["a", "b", "c", "d"]
    assert df["steps"].dtype == float and df["steps"].tolist()[:3] == [4.0, 3.0, 2.5]  # "a" from the first part
    assert df["first_infeasible_time_s"].isna().tolist() == [True, True, True, False]
