"""What the cases of a sweep share (bodies, grasps, kinematics, wrenches): reused, never different."""

import numpy as np
import pytest

from polypus.mvf.recent import Recent
from polypus.scenario.files import load_scenario, parse_scenario, read_scenario_toml
from polypus.studies import case_cache
from polypus.studies.case_cache import CaseCache, _Motions
from polypus.studies.sweep import parse_sweep, solve_batch

FAST_SET = {"dt_s": 0.01, "motion.hold_before_s": 0.0, "motion.hold_after_s": 0.05}


def _sweep(solver: str):
    return parse_sweep({"base": "paper-box-mu0.6", "solver": solver, "set": dict(FAST_SET),
                        "vary": {"mu": {"start": 0.3, "stop": 1.0, "num": 3},
                                 "motion.duration_s": {"start": 0.5, "stop": 1.0, "num": 3}}})


def _rows(cases, solver):
    return [{k: v for k, v in r.items() if k != "solve_s"} for r in solve_batch(cases, solver)]


def test_cases_from_the_cache_are_the_cases_solved_afresh(monkeypatch):
    """A batch solved with the worker's motions and grasps cached, again with them cached by the first run,
    and every case alone with nothing cached: the same rows to the last bit."""
    cases = _sweep("fast").cases
    _forget(monkeypatch)
    first, second = _rows(cases, "fast"), _rows(cases, "fast")
    assert len(case_cache.MOTIONS._entries) == 3  # one per duration: the friction does not change the motion
    assert len(case_cache.GRASPS) == 1 and len(case_cache.BODIES) == 1  # one box, one grasp of it
    alone = []
    for case in cases:
        _forget(monkeypatch)
        alone += _rows([case], "fast")
    assert first == second == alone


def _forget(monkeypatch) -> None:
    """A worker with nothing cached yet."""
    monkeypatch.setattr(case_cache, "MOTIONS", _Motions())
    monkeypatch.setattr(case_cache, "BODIES", Recent(case_cache.CACHED_GRASPS))
    monkeypatch.setattr(case_cache, "GRASPS", Recent(case_cache.CACHED_GRASPS))


def test_the_cached_fast_sweep_agrees_with_the_reference():
    cases = _sweep("fast").cases[:4]
    fast, ref = _rows(cases, "fast"), _rows(cases, "reference")
    for f, r in zip(fast, ref):
        assert f["feasible"] == r["feasible"] and f["steps"] == r["steps"]
        assert f["peak_mvf_N"] == pytest.approx(r["peak_mvf_N"], rel=1e-6)


def test_motions_are_bounded_and_read_from_files_never_cached():
    motions = _Motions(max_steps=100)
    for k in range(5):
        motions.put(("m", k), None, np.zeros((40, 6)))
    assert list(motions._entries) == [("m", 3), ("m", 4)]  # the latest that fit in 100 steps
    motions.put(("big",), None, np.zeros((101, 6)))
    assert motions.get(("big",)) is None
    path_motion = load_scenario("paper-prism-location1")  # a path read from a file
    cache = CaseCache(_Motions())
    cache.prepare(path_motion)
    assert not cache._motions._entries


def test_bodies_read_from_a_mesh_file_are_kept_by_the_batch_only(monkeypatch):
    _forget(monkeypatch)
    data, _ = read_scenario_toml("paper-prism-location1")
    mesh = parse_scenario({**data, "body": {"type": "mesh", "file": "l-prism", "mass_kg": 5.0}})
    cache = CaseCache(_Motions())
    first = cache.prepare(mesh)
    assert cache.prepare(mesh).grasp is first.grasp  # the batch's own
    assert len(case_cache.GRASPS) == len(case_cache.BODIES) == 0  # the file may change before the next sweep
    assert CaseCache(_Motions()).prepare(mesh).grasp is not first.grasp
