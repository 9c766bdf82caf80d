"""``--contact`` on ``sweep`` and ``bench``: the model reaches every case (and its row), bad names exit 2."""

import json

import pandas as pd
import pytest
from typer.testing import CliRunner

from polypus.cli import app

runner = CliRunner()

SWEEP = ('base = "paper-box-mu0.6"\n[set]\ndt_s = 0.02\n"motion.hold_before_s" = 0.0\n'
         '"motion.hold_after_s" = 0.0\n[vary]\nmu = [0.4, 0.8]\n')


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("sweep") / "s.toml"
    path.write_text(SWEEP, encoding="utf-8")
    return path


def _sweep(sweep_file, out, *extra: str):
    return runner.invoke(app, ["sweep", str(sweep_file), "--out", str(out), "--workers", "1", *extra])


def test_sweep_contact_compliant_is_never_below_rigid_and_rows_name_the_model(sweep_file, tmp_path):
    frames = {}
    for model in ("rigid", "compliant"):
        res = _sweep(sweep_file, tmp_path / f"{model}.parquet", "--contact", model)
        assert res.exit_code == 0, res.output
        frames[model] = pd.read_parquet(tmp_path / f"{model}.parquet").sort_values("mu").reset_index(drop=True)
    rigid, compliant = frames["rigid"], frames["compliant"]
    assert rigid["ok"].all() and compliant["ok"].all()
    assert rigid["mu"].tolist() == compliant["mu"].tolist() == [0.4, 0.8]
    assert set(rigid["contact"]) == {"rigid"} and set(compliant["contact"]) == {"compliant"}
    assert (compliant["peak_mvf_N"] >= rigid["peak_mvf_N"] * (1 - 1e-6)).all()
    # at mu = 0.8 the rigid box grasp leans on a free squeeze that the compliant cups cannot give
    assert compliant["peak_mvf_N"].iloc[1] > 1.1 * rigid["peak_mvf_N"].iloc[1]
    # the model is part of each case's data: no case of one model is taken as stored for the other
    assert not set(rigid["case_id"]) & set(compliant["case_id"])


def test_sweep_without_contact_keeps_the_base_scenario_model(sweep_file, tmp_path):
    res = _sweep(sweep_file, tmp_path / "r.parquet")
    assert res.exit_code == 0, res.output
    assert set(pd.read_parquet(tmp_path / "r.parquet")["contact"]) == {"rigid"}


def test_sweep_unknown_contact_model_exits_2_naming_the_field(sweep_file, tmp_path):
    res = _sweep(sweep_file, tmp_path / "r.parquet", "--contact", "soft")
    assert res.exit_code == 2, res.output
    assert "contact.model" in res.output and "--contact" in res.output and "Traceback" not in res.output
    assert not (tmp_path / "r.parquet").exists()


def test_sweep_contact_and_a_varied_contact_model_conflict(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(SWEEP.replace("mu = [0.4, 0.8]", '"contact.model" = ["rigid", "elastic"]'), encoding="utf-8")
    res = _sweep(path, tmp_path / "r.parquet", "--contact", "compliant")
    assert res.exit_code == 2 and "contact.model" in res.output


def test_bench_unknown_contact_model_exits_2_naming_the_field():
    res = runner.invoke(app, ["bench", "--contact", "soft"])
    assert res.exit_code == 2
    assert "contact.model" in res.output and "Traceback" not in res.output


def test_bench_contact_times_that_model_beside_its_reference():
    res = runner.invoke(app, ["bench", "--contact", "elastic", "--quick", "--json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.output)
    assert data["contact"] == "elastic"
    assert [r["grasp"] for r in data["speed"]] == ["paper-box-T0.6", "paper-trapezoid-T0.6"]
    for r in data["speed"]:
        assert r["model"] == "elastic" and r["us_per_step"] > 0 and r["reference_us_per_step"] > 0
