"""The solver registry: names, and what "auto" stands for (issue 13: no compile for a small job)."""

import json
import os
import subprocess
import sys

import pytest
from typer.testing import CliRunner

from polypus.cli import app
from polypus.defaults import AUTO_COMPILE_MIN_STEPS
from polypus.exceptions import InputError
from polypus.mvf import registry, resolve_solver, solver_for_job
from polypus.mvf.fast import readiness

runner = CliRunner()


@pytest.fixture
def not_compiled(monkeypatch):
    """The fast solver's kernels reported absent from this machine's cache."""
    monkeypatch.setattr(readiness, "kernels_compiled", lambda cold=False: False)


def test_names_resolve_and_unknown_names_are_input_errors():
    assert resolve_solver("auto") == "fast"
    assert resolve_solver("clarabel") == "clarabel"
    with pytest.raises(InputError, match="solver must be one of"):
        resolve_solver("magic")
    with pytest.raises(InputError, match="solver must be one of"):
        solver_for_job("magic", 10)


def test_auto_without_numba_is_clarabel(monkeypatch):
    monkeypatch.setattr(registry, "_fast_module", lambda: None)
    assert resolve_solver("auto") == "clarabel"
    with pytest.raises(InputError, match="'fast' is not available"):
        resolve_solver("fast")


def test_a_small_auto_job_takes_clarabel_only_while_the_kernels_are_not_compiled(not_compiled, monkeypatch):
    assert solver_for_job("auto", 1_000) == "clarabel"
    assert solver_for_job("auto", AUTO_COMPILE_MIN_STEPS) == "fast"  # large enough to earn the compile
    for named in ("fast", "clarabel", "reference"):
        assert solver_for_job(named, 1_000) == named  # a named solver is never changed
    monkeypatch.setattr(readiness, "kernels_compiled", lambda cold=False: True)
    assert solver_for_job("auto", 1_000) == "fast"


def test_the_kernels_are_reported_compiled_once_they_are():
    readiness.compile_kernels()  # a load where the session fixture compiled them
    assert readiness.kernels_compiled() and readiness.kernels_compiled(cold=True)


def test_solve_says_when_auto_took_clarabel(not_compiled):
    said = runner.invoke(app, ["solve", "paper-box-T0.6", "--dt", "0.01"])
    assert said.exit_code == 0, said.output
    assert "solver auto: Clarabel for these 65 steps" in said.output
    data = json.loads(runner.invoke(app, ["solve", "paper-box-T0.6", "--dt", "0.01", "--json"]).output)
    assert data["solver"] == "clarabel"
    fast = json.loads(runner.invoke(app, ["solve", "paper-box-T0.6", "--dt", "0.01", "--json", "--solver", "fast"]
                                    ).stdout)  # the note that the kernels compile is on stderr
    assert fast["solver"] == "fast"
    assert fast["peak_mvf_N"] == pytest.approx(data["peak_mvf_N"], rel=1e-7)  # the same program, either solver


def test_a_command_says_when_the_fast_solver_is_about_to_compile(not_compiled):
    said = runner.invoke(app, ["solve", "paper-box-T0.6", "--dt", "0.01", "--solver", "fast"])
    assert said.exit_code == 0, said.output
    assert "compiling the fast solver's kernels, once on this machine" in said.output
    quiet = runner.invoke(app, ["solve", "paper-box-T0.6", "--dt", "0.01", "--solver", "clarabel"])
    assert "compiling" not in quiet.output


def test_reproduce_says_its_solver_before_it_solves(not_compiled, tmp_path):
    seen = []
    from polypus.studies.reproduce import run_paper_scenarios

    results, _ = run_paper_scenarios(on_solver=lambda used, steps: seen.append((used, steps)))
    assert seen == [("clarabel", sum(len(r.kinematics.t_s) for r in results.values()))]
    assert {r.solver for r in results.values()} == {"clarabel"}
    said = runner.invoke(app, ["reproduce", "--out", str(tmp_path)])
    assert said.exit_code == 0, said.output
    assert said.output.index("solver auto: Clarabel for these 23,548 steps") < said.output.index("polypus vs the paper")


def test_a_small_solve_on_a_fresh_machine_never_imports_numba(tmp_path):
    """`polypus solve` of a small job with no kernel cached: Clarabel, the line that says why, and no numba
    import at all (the choice and the line are made without it: about 1.4 s of a fresh `make run`)."""
    code = ("import atexit, sys\n"
            "atexit.register(lambda: print('numba imported:', 'numba' in sys.modules, file=sys.stderr))\n"
            "sys.argv = ['polypus', 'solve', 'paper-box-T0.6', '--dt', '0.01']\n"
            "from polypus.cli import main\n"
            "main()\n")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path), COLUMNS="200")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "solver auto: Clarabel for these 65 steps" in out.stdout
    assert "numba imported: False" in out.stderr
