"""Grasp-location search."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from polypus.geometry.bodies import box
from polypus.cli import app
from polypus.scenario import load_scenario, parse_scenario, read_scenario_toml
from polypus.geometry.surface import resolve_faces, surface_of
from polypus.mvf import solve_mvf_many
from polypus.pipeline import prepare
from polypus.studies.search import collinear, distinct, search_benchmark, search_grasps

runner = CliRunner()


@pytest.fixture(scope="module")
def prism():
    return load_scenario("paper-prism-location1")


@pytest.fixture(scope="module")
def result(prism):
    return search_grasps(prism, 40, seed=3)


def test_box_surface_has_six_faces():
    s = surface_of(box((0.6, 0.4, 0.2), 1.0))
    assert len(s.faces) == 6
    assert sum(f.area_m2 for f in s.faces) == pytest.approx(2 * (0.24 + 0.12 + 0.08))
    assert [f.area_m2 for f in s.faces] == sorted((f.area_m2 for f in s.faces), reverse=True)
    assert resolve_faces(["+y"], s) == {f.index for f in s.faces if f.normal[1] > 0.99}
    assert resolve_faces(["0", "-z"], s) == {0} | {f.index for f in s.faces if f.normal[2] < -0.99}
    with pytest.raises(ValueError, match="face number"):
        resolve_faces(["top"], s)
    with pytest.raises(ValueError, match="faces 0..5"):
        resolve_faces(["6"], s)


def test_ranking_is_sorted_and_the_top_is_exact(result):
    c = result.candidates
    feasible = [x for x in c if x.feasible]
    assert feasible and c[:len(feasible)] == feasible  # feasible first
    peaks = [x.peak_mvf_N for x in feasible]
    assert peaks == sorted(peaks)
    assert all(x.resolution == "full" for x in feasible[:10])
    assert all(x.resolution == "full" for x in distinct(feasible, 10))
    assert any(x.placement.kind == "scenario" for x in c)
    assert {x.placement.kind for x in c} >= {"face", "edge", "scenario"}


def test_screened_peaks_are_lower_bounds(prism, result):
    # A screened candidate re-solved on every step never gets a lower peak.
    from polypus.pipeline import solve_scenario

    screened = ([x for x in result.candidates if x.resolution == "screen"][:2]
                + [x for x in result.candidates if x.resolution == "probe"][:2])
    assert len(screened) == 4
    for x in screened:
        g = prism.grasp.model_copy(update={"point_mm": tuple(x.placement.point_G * 1e3),
                                           "finger_axis": tuple(x.placement.finger_axis_G)})
        full = solve_scenario(prism.model_copy(update={"grasp": g}))
        assert full.peak_mvf_N >= x.peak_mvf_N - 1e-6


def test_scenario_grasp_is_reproduced(prism, result):
    from polypus.pipeline import solve_scenario

    own = next(x for x in result.candidates if x.placement.kind == "scenario")
    if own.resolution == "full":
        assert own.peak_mvf_N == pytest.approx(solve_scenario(prism).peak_mvf_N, rel=1e-5)


def test_same_seed_same_ranking(prism):
    a = search_grasps(prism, 12, seed=5, refine=False)
    b = search_grasps(prism, 12, seed=5, refine=False)
    assert [x.placement.as_dict() for x in a.candidates] == [x.placement.as_dict() for x in b.candidates]


def test_forbidden_faces_and_min_cups_are_respected(prism):
    r = search_grasps(prism, 40, forbid_faces=["-x", "+y"], min_cups=11, seed=1)
    forbidden = resolve_faces(["-x", "+y"], r.surface)
    for c in r.feasible:
        assert c.active_cups >= 11
        assert c.placement.face not in forbidden
        assert not set(r.surface.face_at(c.grasp.active_p_G).tolist()) & forbidden
    reasons = " ".join(c.reason for c in r.candidates if not c.feasible)
    assert "forbidden face" in reasons or "active cups" in reasons


def test_two_straight_fingers_cannot_hold_along_the_3d_path():
    data, _ = read_scenario_toml("paper-prism-location1")
    data["gripper"]["fingers"] = 2
    r = search_grasps(parse_scenario(data), 6, seed=0, refine=False)
    own = next(x for x in r.candidates if x.placement.kind == "scenario")
    assert not own.feasible
    # The pull-out (A->B) loads the cup line without a torque about it; the turn does not.
    assert "lie on one line" in own.reason and "t = 0.600 s (B->C)" in own.reason


def test_collinear():
    assert collinear(np.array([[0, 0, 0], [1, 1, 1], [2, 2, 2.0]]))
    assert not collinear(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.0]]))


def test_batched_and_reference_solvers_agree(prism, result):
    pytest.importorskip("numba")
    w = prepare(prism, dt_s=0.05).wrench
    grasps = [c.grasp for c in result.feasible[:4]]
    p, n = [g.active_p_G for g in grasps], [g.active_n_G for g in grasps]
    fast = solve_mvf_many(p, n, prism.mu, w, "fast")
    ref = solve_mvf_many(p, n, prism.mu, w, "reference")
    for a, b in zip(fast, ref):
        np.testing.assert_allclose(a.mvf_N, b.mvf_N, rtol=1e-5, atol=1e-5)


def test_search_benchmark_reports_speed():
    out = search_benchmark(n_candidates=8)
    assert out["candidates"] == 8 and out["candidates_per_s"] > 0
    assert out["seconds_per_1000"] == pytest.approx(1000 * out["seconds"] / 8)
    assert out["steps"] > 600 and out["closure_s"] > 0


def test_cli_search_json_and_files(tmp_path):
    res = runner.invoke(app, ["search", "paper-prism-location1", "--candidates", "15", "--json",
                              "--forbid-face", "+x", "--min-cups", "10", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    cands = data["candidates"]
    assert [c["rank"] for c in cands] == list(range(1, len(cands) + 1))
    first = cands[0]
    assert first["feasible"] is True and isinstance(first["peak_mvf_N"], float)
    assert set(first["placement"]) >= {"face", "point_mm", "finger_axis", "kind"}
    peaks = [c["peak_mvf_N"] for c in cands if c["feasible"]]
    assert peaks == sorted(peaks)
    assert all(c["peak_mvf_N"] is None for c in cands if not c["feasible"])
    for suffix in ("csv", "parquet", "png"):
        assert (tmp_path / f"paper-prism-location1-search.{suffix}").stat().st_size > 0
    import pandas as pd

    table = pd.read_parquet(tmp_path / "paper-prism-location1-search.parquet")
    assert len(table) == len(cands)


def test_cli_search_text_and_errors():
    res = runner.invoke(app, ["search", "paper-prism-location1", "--candidates", "6"])
    assert res.exit_code == 0, res.output
    assert "peak MVF" in res.output and "B->C" in res.output or "A->B" in res.output
    res = runner.invoke(app, ["search", "paper-prism-location1", "--forbid-face", "north"])
    assert res.exit_code == 2 and "face number" in res.output
    res = runner.invoke(app, ["search", "paper-prism-location1", "--min-cups", "13"])
    assert res.exit_code == 2 and "exceeds" in res.output


def test_cli_search_exits_3_when_nothing_holds(tmp_path):
    # One cup cannot resist any torque: no placement holds along the 3D path.
    from importlib import resources

    text = tmp_path / "s.toml"
    t = (resources.files("polypus") / "scenarios" / "paper-prism-location1.toml").read_text()
    text.write_text(t.replace("fingers = 4 ", "fingers = 1 ").replace("phalanxes = 3 ", "phalanxes = 1 "))
    res = runner.invoke(app, ["search", str(text), "--candidates", "5"])
    assert res.exit_code == 3, res.output
    assert "no placement holds" in res.output


def test_close_all_timer_is_not_clobbered_by_forbidden_faces(prism):
    """Issue 9: ``_close_all`` used one variable as its timer and as the index into the cups' faces,
    so ``closure_s`` came out as (now - a cup count) whenever faces were forbidden."""
    r = search_grasps(prism, 30, forbid_faces=["-x"], seed=2, refine=False)
    assert any("forbidden face" in c.reason for c in r.candidates)  # the forbidden-face branch ran
    assert 0.0 < r.timing["closure_s"] <= r.seconds
    assert 0.0 < r.timing["solve_s"] <= r.seconds


def test_the_exact_top_matches_every_candidate_solved_in_full(prism):
    """The screening samples come from a pilot; whatever they are, the top ten must be those of solving
    every candidate on every step."""
    r = search_grasps(prism, 60, seed=7, refine=False, dt_s=0.02)
    base = prepare(prism, dt_s=0.02)
    todo = [c for c in r.candidates if c.grasp is not None and (c.feasible or c.resolution)]
    sols = solve_mvf_many([c.grasp.active_p_G for c in todo], [c.grasp.active_n_G for c in todo], prism.mu,
                          base.wrench, "fast")
    full = sorted((float(s.mvf_N.max()), k) for k, s in enumerate(sols) if s.feasible.all())
    expected = [todo[k].placement.as_dict() for _, k in full[:10]]
    assert [c.placement.as_dict() for c in r.feasible[:10]] == expected
    np.testing.assert_allclose([c.peak_mvf_N for c in r.feasible[:10]], [v for v, _ in full[:10]], rtol=1e-9)
    assert sum(c.resolution == "full" for c in r.candidates) < len(full)  # the screening saved work


def test_fast_and_reference_searches_rank_alike(prism):
    kw = dict(n_candidates=30, seed=11, refine=False, dt_s=0.05, top=5)
    fast = search_grasps(prism, solver="fast", **kw)
    ref = search_grasps(prism, solver="reference", **kw)
    top = [c.placement.as_dict() for c in fast.feasible[:5]]
    assert top == [c.placement.as_dict() for c in ref.feasible[:5]]
    np.testing.assert_allclose([c.peak_mvf_N for c in fast.feasible[:5]], [c.peak_mvf_N for c in ref.feasible[:5]],
                               rtol=1e-5)


def test_a_contact_model_ranks_exactly_from_rigid_lower_bounds(prism):
    """Under a model bounded below by the paper's (here ``compliant``, a cone program), the search
    climbs rigid bounds before the model; its top must be that of solving every candidate under the
    model on every step, and the model must not have been solved for every candidate."""
    from polypus.contact import solve_contact
    from polypus.scenario.build import build_contact, with_contact_model

    spec = with_contact_model(prism, "compliant")
    r = search_grasps(spec, 24, seed=5, refine=False, dt_s=0.05, top=3)
    assert r.contact_model == "compliant"
    base = prepare(spec, dt_s=0.05)
    contact = build_contact(spec)
    todo = [c for c in r.candidates if c.grasp is not None and (c.feasible or c.resolution)]
    peaks = []
    for k, c in enumerate(todo):
        sol = solve_contact(c.grasp.active_p_G, c.grasp.active_n_G, spec.mu, base.wrench, contact)
        if sol.feasible.all():
            peaks.append((float(sol.mvf_N.max()), k))
    peaks.sort()
    assert [c.placement.as_dict() for c in r.feasible[:3]] == [todo[k].placement.as_dict() for _, k in peaks[:3]]
    np.testing.assert_allclose([c.peak_mvf_N for c in r.feasible[:3]], [v for v, _ in peaks[:3]], rtol=1e-6)
    assert all(c.resolution == "model" for c in r.feasible[:3])
    assert sum(c.resolution == "model" for c in r.candidates) < len(peaks)  # the bounds saved model solves
    rigid = search_grasps(prism, 24, seed=5, refine=False, dt_s=0.05, top=3)
    assert r.feasible[0].peak_mvf_N >= rigid.feasible[0].peak_mvf_N * (1 - 1e-9)  # compliant >= rigid


def test_stable_search_pays_no_milp_for_flat_grasps(prism):
    # Under ``stable`` a grasp whose cup normals are parallel is strongly stable at its rigid MVF, so a
    # flat candidate's rigid peak on every step is already final.
    from polypus.contact.settings import is_flat
    from polypus.scenario.build import with_contact_model

    r = search_grasps(with_contact_model(prism, "stable"), 12, seed=3, refine=False, dt_s=0.05, top=3)
    assert r.contact_model == "stable"
    for c in r.feasible[:3]:
        assert c.resolution == ("full" if is_flat(c.grasp.active_n_G) else "model")
    if all(is_flat(c.grasp.active_n_G) for c in r.candidates if c.resolution.startswith("model") or c.feasible):
        assert r.timing["model_s"] == 0.0


def test_cli_search_ranks_under_the_sizing_default_unless_told():
    res = runner.invoke(app, ["search", "paper-prism-location1", "--candidates", "4", "--json", "--dt", "0.05"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["contact_model"] == "stable"
    res = runner.invoke(app, ["search", "paper-prism-location1", "--candidates", "4", "--json", "--dt", "0.05",
                              "--contact", "rigid"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["contact_model"] == "rigid"
    res = runner.invoke(app, ["search", "paper-prism-location1", "--contact", "squishy"])
    assert res.exit_code == 2 and "contact" in res.output
