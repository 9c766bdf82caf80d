"""Sweep files, case expansion, failing cases, and execution on a real Dask cluster."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from polypus.cli import app
from polypus.files.resultstore import ResultStore
from polypus.studies.sweep import SweepError, apply_overrides, load_sweep, parse_sweep, solve_batch
from polypus.studies.sweep_run import (WORKER_MMAP_THRESHOLD_B, WORKER_TRIM_THRESHOLD_B, builtin_sweep_path,
                                       _stop_heartbeat, close_client, open_client, run_sweep)

#: Coarse, short cases: about 0.05-0.1 s each with the reference solver.
FAST_SET = {"dt_s": 0.02, "motion.hold_before_s": 0.0, "motion.hold_after_s": 0.0}


def small_sweep(n_mu: int = 4, n_T: int = 3, **extra) -> dict:
    return {"base": "paper-box-mu0.6", "solver": "reference", "set": dict(FAST_SET),
            "vary": {"mu": {"start": 0.3, "stop": 1.0, "num": n_mu},
                     "motion.duration_s": {"start": 0.5, "stop": 1.0, "num": n_T}}, **extra}


def write_sweep_toml(path: Path, n_mu: int, n_T: int, dt_s: float = 0.02) -> Path:
    path.write_text(
        'base = "paper-box-mu0.6"\nsolver = "reference"\n'
        f'[set]\ndt_s = {dt_s}\n"motion.hold_before_s" = 0.0\n"motion.hold_after_s" = 0.0\n'
        f'[vary]\nmu = {{ start = 0.3, stop = 1.0, num = {n_mu} }}\n'
        f'"motion.duration_s" = {{ start = 0.5, stop = 1.0, num = {n_T} }}\n', encoding="utf-8")
    return path


# --- sweep files --------------------------------------------------------------------------


def test_product_expands_every_combination_with_overrides_applied():
    sweep = parse_sweep(small_sweep(4, 3))
    assert len(sweep.cases) == 12
    assert sweep.varied == ["mu", "motion.duration_s"]
    mus = sorted({c.inputs["mu"] for c in sweep.cases})
    np.testing.assert_allclose(mus, np.linspace(0.3, 1.0, 4))
    case = sweep.cases[5]
    assert case.data["mu"] == case.inputs["mu"]
    assert case.data["motion"]["duration_s"] == case.inputs["motion.duration_s"]
    assert case.data["dt_s"] == 0.02 and case.data["motion"]["hold_before_s"] == 0.0
    assert case.data["body"]["mass_kg"] == 5.0  # untouched base value


def test_case_ids_are_stable_and_distinct():
    a, b = parse_sweep(small_sweep()), parse_sweep(small_sweep())
    assert [c.case_id for c in a.cases] == [c.case_id for c in b.cases]
    assert len({c.case_id for c in a.cases}) == len(a.cases)
    changed = parse_sweep({**small_sweep(), "set": {**FAST_SET, "body.mass_kg": 6.0}})
    assert not {c.case_id for c in a.cases} & {c.case_id for c in changed.cases}


def test_list_of_cases_and_list_index_paths():
    sweep = parse_sweep({"base": "paper-box-mu0.6", "mode": "cases",
                         "cases": [{"mu": 0.4}, {"grasp.point_mm.0": 30.0, "body.mass_kg": 2.0}]})
    assert len(sweep.cases) == 2
    assert sweep.cases[1].data["grasp"]["point_mm"] == [30.0, 250, 0]
    assert sweep.varied == ["mu", "grasp.point_mm.0", "body.mass_kg"]


@pytest.mark.parametrize("data, field", [
    ({"vary": {"motion.duraton_s": [1.0]}}, "vary.motion.duraton_s"),
    ({"vary": {"body.colour": [1.0]}}, "vary.body.colour"),
    ({"vary": {"mu.x": [1.0]}}, "vary.mu.x"),
    ({"vary": {"grasp": [1.0]}}, "vary.grasp"),
    ({"vary": {"mu": {"start": 0.1, "stop": 1.0, "num": 0}}}, "vary.mu.num"),
    ({"vary": {"mu": []}}, "vary.mu"),
    ({"varry": {"mu": [1.0]}}, "varry"),
    ({"mode": "cases"}, "cases"),
])
def test_bad_sweep_files_name_the_field(data, field):
    with pytest.raises(SweepError, match=field.replace(".", r"\.")):
        parse_sweep({"base": "paper-box-mu0.6", **data}, "s.toml")


def test_overrides_do_not_touch_the_base_data():
    base = {"mu": 0.6, "motion": {"duration_s": 1.0}}
    out = apply_overrides(base, {"motion.duration_s": 2.0})
    assert base["motion"]["duration_s"] == 1.0 and out["motion"]["duration_s"] == 2.0


def test_builtin_benchmark_sweep_has_1000_cases_of_the_paper_box():
    sweep = load_sweep(builtin_sweep_path("box-mu-T"))
    assert len(sweep.cases) == 1000
    assert sweep.base_source == "paper-box-mu0.6"
    assert set(sweep.varied) == {"mu", "motion.duration_s"}


# --- solving ---------------------------------------------------------------------------------


def test_a_failing_case_is_a_row_with_its_reason():
    sweep = parse_sweep({"base": "paper-box-mu0.6", "solver": "reference", "set": FAST_SET,
                         "vary": {"mu": [0.0, 0.6]}})
    bad, good = solve_batch(sweep.cases, "reference")
    assert bad["ok"] is False and bad["feasible"] is False
    assert "mu" in bad["reason"] and "greater than or equal to 0.001" in bad["reason"]
    assert "peak_mvf_N" not in bad
    assert good["ok"] and good["feasible"] and good["reason"] == ""
    # the closed form of a flat grasp at rest at 90 deg: 6 Fv = W / mu
    assert good["final_mvf_N"] == pytest.approx(5.0 * 9.81 / 0.6 / 6, rel=1e-4)


def test_a_grasp_that_cannot_hold_is_a_row_not_an_abort():
    # a single cup off the centre of mass: no finite vacuum force balances the weight's moment
    sweep = parse_sweep({"base": "paper-box-mu0.6", "solver": "reference", "set": FAST_SET,
                         "mode": "cases", "cases": [{"gripper.fingers": 1, "gripper.phalanxes": 1},
                                                    {"gripper.phalanxes": 1}]})
    single, two = solve_batch(sweep.cases, "reference")
    assert single["ok"] and not single["feasible"] and single["active_cups"] == 1
    assert single["reason"] == "cannot hold from t = 0.0000 s" and single["peak_mvf_N"] is None
    assert two["ok"] and two["feasible"] and two["active_cups"] == 2


# --- Dask ----------------------------------------------------------------------------------------


def test_close_client_stops_the_heartbeats_then_closes_everything(capfd):
    client, cluster = open_client(workers=1)
    beating = lambda dask_worker: dask_worker.periodic_callbacks["heartbeat"].is_running()  # noqa: E731
    assert list(client.run(beating).values()) == [True]
    client.run(_stop_heartbeat)  # what close_client runs on every worker first
    assert list(client.run(beating).values()) == [False]
    close_client(client, cluster)
    assert client.status == "closed" and cluster.status.name == "closed"
    assert "Traceback" not in capfd.readouterr().err


def test_killed_worker_mid_sweep_loses_and_duplicates_nothing(tmp_path):
    sweep = parse_sweep(small_sweep(6, 3))  # 18 cases
    serial = pd.DataFrame(solve_batch(sweep.cases, "reference", sweep.cups))
    serial.to_parquet(tmp_path / "serial.parquet", index=False)  # as the result store wrote plain rows
    serial = pd.read_parquet(tmp_path / "serial.parquet").drop(columns="solve_s")
    client, cluster = open_client(workers=2)
    killed = []
    try:
        pids = client.run(os.getpid)
        victim = sorted(pids.values())[0]
        # The workers' allocator keeps a batch's freed memory (sweep_run._worker_environ), not Dask's 64 KiB trim.
        names = ("MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_")
        allocator = client.run(lambda: [os.environ.get(k) for k in names])
        assert list(allocator.values()) == [[str(WORKER_MMAP_THRESHOLD_B), str(WORKER_TRIM_THRESHOLD_B)]] * 2
        assert WORKER_TRIM_THRESHOLD_B > 65536

        def kill_once(_n):
            if not killed:
                os.kill(victim, signal.SIGKILL)
                killed.append(victim)

        run = run_sweep(sweep, tmp_path / "r.parquet", client, batch_size=1, on_progress=kill_once)
        client.wait_for_workers(2, timeout=60)
        assert victim not in client.run(os.getpid).values()
    finally:
        close_client(client, cluster)
    assert killed and run.complete
    df = pd.read_parquet(tmp_path / "r.parquet")
    assert len(df) == len(sweep.cases) and df["case_id"].is_unique
    assert list(df["case_id"]) == [c.case_id for c in sweep.cases]
    pd.testing.assert_frame_equal(df.drop(columns="solve_s"), serial, check_exact=True)  # every column, its type
    assert not (tmp_path / "r.parquet.parts").exists()


def _wait_for_parts(store: ResultStore, more_than: int, proc, timeout_s: float = 90.0) -> int:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        n = len(store.part_files())
        if n > more_than:
            return n
        assert proc.poll() is None, "the sweep ended before it could be interrupted"
        time.sleep(0.05)
    raise AssertionError("no batch finished in time")


def _start(sweep_file: Path, out: Path) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "polypus.cli", "sweep", str(sweep_file), "--out", str(out),
           "--workers", "1", "--batch-size", "1"]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)


def _reap(proc: subprocess.Popen) -> None:
    """Kill what is left of the process group this test started (the local cluster's workers)."""
    proc.wait(timeout=60)
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def test_interrupted_sweep_process_resumes_without_loss_or_duplicates(tmp_path):
    sweep_file = write_sweep_toml(tmp_path / "s.toml", 10, 4, dt_s=0.01)  # 40 cases
    out = tmp_path / "r.parquet"
    store = ResultStore(out)
    ids = [c.case_id for c in load_sweep(sweep_file).cases]

    proc = _start(sweep_file, out)  # Ctrl-C
    n_parts = _wait_for_parts(store, 0, proc)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    _reap(proc)
    assert proc.returncode == 130, err.decode()
    after_int = ResultStore(out).stored_ids()
    assert n_parts <= len(after_int) < len(ids) and not out.exists()

    proc = _start(sweep_file, out)  # kill -9
    _wait_for_parts(ResultStore(out), len(after_int), proc)
    proc.send_signal(signal.SIGKILL)
    _reap(proc)
    after_kill = ResultStore(out).stored_ids()
    assert after_int < after_kill < set(ids)

    done = subprocess.run([sys.executable, "-m", "polypus.cli", "sweep", str(sweep_file), "--out", str(out),
                           "--workers", "1"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert f"{len(after_kill)} already stored" in done.stdout
    df = pd.read_parquet(out)
    assert sorted(df["case_id"]) == sorted(ids) and df["case_id"].is_unique
    assert df["ok"].all()
    assert not store.parts_dir.exists()


# --- CLI ----------------------------------------------------------------------------------------


def test_cli_bad_sweep_file_is_a_one_line_error(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('base = "paper-box-mu0.6"\n[vary]\n"body.mas_kg" = [1, 2]\n', encoding="utf-8")
    res = CliRunner().invoke(app, ["sweep", str(path), "--out", str(tmp_path / "r.parquet")])
    assert res.exit_code == 2
    assert "vary.body.mas_kg" in res.output and "Traceback" not in res.output


def test_cli_sweep_is_quiet_when_not_a_terminal_and_resumes(tmp_path):
    sweep_file = write_sweep_toml(tmp_path / "s.toml", 2, 2)
    out = tmp_path / "r.parquet"
    args = ["sweep", str(sweep_file), "--out", str(out), "--workers", "1"]
    first = CliRunner().invoke(app, args)
    assert first.exit_code == 0, first.output
    assert "4 solved" in first.output and "ETA" not in first.output
    second = CliRunner().invoke(app, args)
    assert second.exit_code == 0 and "4 already stored, 0 solved" in second.output
    assert len(pd.read_parquet(out)) == 4


def test_selected_cup_is_the_smallest_that_holds_with_the_safety_factor():
    sweep = parse_sweep({"base": "paper-box-mu0.6", "solver": "reference", "set": FAST_SET,
                         "safety_factor": 2.0, "vary": {"mu": [0.0, 0.3, 0.6, 1.0]}})
    assert sweep.cups is not None
    rows = solve_batch(sweep.cases, "reference", sweep.cups)
    caps = {c.name: c.capacity_N(-70.0) for c in sweep.cups.catalogue.cups}
    assert rows[0]["selected_cup"] == "" and rows[0]["cup_capacity_N"] is None  # invalid case
    for row in rows[1:]:
        need = 2.0 * row["peak_mvf_N"]
        fitting = [n for n, c in caps.items() if c >= need]
        expected = min(fitting, key=caps.get) if fitting else ""
        assert row["selected_cup"] == expected
    assert {r["selected_cup"] for r in rows[1:]} == {"", "festo-vasb-30", "festo-vasb-40"}
