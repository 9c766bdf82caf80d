"""The `polypus` command: output, files and exit status."""

import json
import subprocess
import sys

import pytest
from typer.testing import CliRunner

from polypus.app.tomlwrite import dumps as toml_text
from polypus.cli import app
from polypus.scenario import read_scenario_toml

runner = CliRunner()


def write_variant(tmp_path, **changes):
    data, _ = read_scenario_toml("paper-box-T0.6")
    data.pop("paper", None)
    for dotted, v in changes.items():
        *parents, key = dotted.split("__")
        node = data
        for p in parents:
            node = node[p]
        node[key] = v
    path = tmp_path / "variant.toml"
    path.write_text(toml_text(data))
    return path


def test_scenarios_lists_the_builtins():
    result = runner.invoke(app, ["scenarios"])
    assert result.exit_code == 0
    assert "paper-box-mu0.6" in result.output and "paper-sphere-6L" in result.output


def test_solve_json_has_the_documented_fields():
    result = runner.invoke(app, ["solve", "paper-box-T0.6", "--json", "--dt", "0.01"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    for key in ("peak_mvf_N", "peak_time_s", "peak_theta_deg", "final_mvf_N", "feasible", "series"):
        assert key in data
    assert data["feasible"] is True
    assert set(data["series"]) >= {"t_s", "theta_deg", "mvf_N"}
    assert len(data["series"]["t_s"]) == len(data["series"]["mvf_N"]) == data["steps"]
    assert data["peak_mvf_N"] == pytest.approx(28.82, rel=5e-3)


def test_solve_writes_csv_and_png(tmp_path):
    result = runner.invoke(app, ["solve", "paper-box-T0.6", "--dt", "0.01", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "paper-box-T0.6.csv").stat().st_size > 0
    assert (tmp_path / "paper-box-T0.6.png").read_bytes()[:4] == b"\x89PNG"
    assert not list(tmp_path.glob(".*.tmp"))  # nothing half-written left behind


def test_time_scale_changes_the_peak():
    fast = json.loads(runner.invoke(app, ["solve", "paper-box-T0.6", "--json", "--dt", "0.01"]).output)
    slow = json.loads(runner.invoke(app, ["solve", "paper-box-T0.6", "--json", "--dt", "0.01",
                                          "--time-scale", "2"]).output)
    assert slow["peak_mvf_N"] < fast["peak_mvf_N"]
    assert slow["series"]["t_s"][-1] == pytest.approx(1.2)


@pytest.mark.parametrize("args, message", [
    (["solve", "no-such-scenario"], "unknown scenario"),
    (["solve", "paper-box-T0.6", "--dt", "0"], "dt_s must be in"),
    (["solve", "paper-box-T0.6", "--dt", "5"], "dt_s must be in"),
    (["solve", "paper-box-T0.6", "--time-scale", "-1"], "time_scale must be > 0"),
    (["solve", "paper-box-T0.6", "--solver", "magic"], "solver must be one of"),
])
def test_bad_input_exits_2_with_one_line(args, message):
    result = runner.invoke(app, args)
    assert result.exit_code == 2
    assert message in result.output
    assert "Traceback" not in result.output


@pytest.mark.parametrize("change, field", [
    ({"body__mass_kg": -1.0}, "body.mass_kg"),
    ({"mu": 0.0}, "mu"),
    ({"motion__duration_s": 0.0}, "motion.duration_s"),
    ({"gripper__fingers": 0}, "gripper.fingers"),
    ({"grasp__poin_mm": [0, 250, 0]}, "grasp.poin_mm"),
])
def test_bad_scenario_file_exits_2_naming_the_field(tmp_path, change, field):
    path = write_variant(tmp_path, **change)
    result = runner.invoke(app, ["solve", str(path)])
    assert result.exit_code == 2
    assert field in result.output


def test_a_file_that_is_not_toml_exits_2(tmp_path):
    path = tmp_path / "x.toml"
    path.write_text("[[[")
    result = runner.invoke(app, ["solve", str(path)])
    assert result.exit_code == 2 and "not valid TOML" in result.output


def test_grasp_that_cannot_hold_exits_3(tmp_path):
    """Two straight fingers put every cup on one line: no torque about it can be resisted."""
    path = write_variant(tmp_path, motion__axis=[1, 0, 0], dt_s=0.05)
    result = runner.invoke(app, ["solve", str(path)])
    assert result.exit_code == 3
    assert "cannot hold from t = " in result.output


def test_no_cup_touching_is_a_grasp_that_cannot_hold_exit_3(tmp_path):
    """A palm held 300 mm off the face: every cup misses it, which is not bad input but a grasp that cannot hold."""
    path = write_variant(tmp_path, grasp__standoff_mm=300.0, dt_s=0.05)
    result = runner.invoke(app, ["solve", str(path)])
    assert result.exit_code == 3, result.output
    assert "no cup touches the object" in result.output and "does not reach the surface" in result.output


def test_a_bug_is_reported_as_one_not_as_bad_input(monkeypatch):
    """An exception polypus did not mean to raise is exit 1 and says it is a bug, in one line."""
    import polypus.cli.solve_commands as solve_command

    def broken(*args, **kwargs):
        raise ValueError("operands could not be broadcast together with shapes (6,) (5,)")

    monkeypatch.setattr(solve_command, "solve_prepared", broken)
    result = runner.invoke(app, ["solve", "paper-box-T0.6", "--dt", "0.05"])
    assert result.exit_code == 1
    assert "internal error, a bug in polypus" in result.output and "Traceback" not in result.output


def test_console_script_runs_without_traceback():
    proc = subprocess.run([sys.executable, "-m", "polypus.cli", "solve", "nope"], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "unknown scenario" in proc.stderr



def test_python_dash_m_polypus_runs_the_command_line():
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "polypus", "scenarios"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "paper-box-mu0.6" in out.stdout
