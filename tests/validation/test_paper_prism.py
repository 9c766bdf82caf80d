"""Sec. 5 (Table 1, Figs. 11-12): the irregular prism along the warehouse path.

The paper withholds its ranking and shows the five locations only as
pictures; the built-in locations are polypus's choice (see the scenario
files). What is checked: every location holds along the whole path, flat
grasps need more vacuum the farther they sit from the centre of mass, the
edge grasps really bend their fingers onto a second face (losing the two
cups whose lips overhang the edge), two straight
fingers cannot hold on this 3D path, and the search finds a placement at
least as good as the best of the five.
"""

import numpy as np
import pytest
from typer.testing import CliRunner

from polypus.cli import app
from polypus.defaults import PEAK_TIE_RTOL
from polypus.pipeline import solve_scenario
from polypus.scenario import load_scenario, parse_scenario, read_scenario_toml
from polypus.studies.search import search_grasps

LOCATIONS = [f"paper-prism-location{k}" for k in range(1, 6)]


@pytest.fixture(scope="module")
def solved():
    return {name: solve_scenario(load_scenario(name)) for name in LOCATIONS}


def test_all_five_locations_hold_along_the_warehouse_path(solved):
    for name, r in solved.items():
        spec = load_scenario(name)
        assert spec.motion.type == "path" and spec.motion.source == "paper-warehouse"
        assert r.kinematics.t_s[-1] == pytest.approx(3.0)
        assert r.feasible, name
        assert 5.0 < r.peak_mvf_N < 100.0, name
        assert r.final_mvf_N < r.peak_mvf_N
    for name in LOCATIONS[:3]:
        assert solved[name].grasp.active.all(), (name, solved[name].grasp.reason)


def test_edge_wraps_lose_the_cups_whose_lips_overhang_the_edge(solved):
    """Issue 11: a cup seals only where its whole lip lies on the surface."""
    for name in LOCATIONS[3:]:
        g = solved[name].grasp
        assert g.active.sum() == 10, name
        assert [r.startswith("lip overhangs the edge by") for r in g.reason[:2]] == [True, True], name
        assert g.active[2] and g.gap_m[2] <= 1e-3  # the last cup of finger 1 seals beyond the edge


def test_flat_grasps_need_more_vacuum_farther_from_the_centre_of_mass(solved):
    flat = LOCATIONS[:3]
    distance = []
    for name in flat:
        g = solved[name].grasp
        assert np.allclose(g.beta_rad, 0.0), name  # flat: no hinge turns
        palm = g.p_G_palm
        distance.append(np.hypot(palm[1], palm[2]))  # offset of the palm from G's projection on the face
    peaks = [solved[n].peak_mvf_N for n in flat]
    assert distance == sorted(distance) and distance[0] < 1e-9
    assert peaks[0] < peaks[1] < peaks[2]


def test_edge_grasps_bend_onto_a_second_face(solved):
    for name in LOCATIONS[3:]:
        g = solved[name].grasp
        assert np.degrees(g.beta_rad.max()) > 60.0, name
        normals = {tuple(np.round(n, 6)) for n in g.n_G[g.active]}
        assert len(normals) == 2, name  # cups on two perpendicular faces
        n1, n2 = (np.array(n) for n in normals)
        assert abs(n1 @ n2) < 1e-9


def test_the_peaks_happen_in_the_turn(solved):
    from polypus.scenario import path_from_spec

    path = path_from_spec(load_scenario(LOCATIONS[0]).motion)
    for r in solved.values():
        seg = path.segment_index([r.peak_time_s])[0]
        assert path.segment_names()[seg] == "B->C"


def test_a_symmetric_grasp_reports_one_peak_time_whichever_solver(solved):
    # Locations 1 and 3 have two equal peaks in the turn (the path is symmetric about its middle);
    # the reported time must not depend on which solver's last digits make one a hair higher.
    for name in LOCATIONS[0], LOCATIONS[2]:
        mvf = solved[name].solution.mvf_N
        second = mvf[solved[name].kinematics.t_s > 1.4].max()
        assert second == pytest.approx(mvf.max(), rel=PEAK_TIE_RTOL), name  # the tie this test is about
        times = {solve_scenario(load_scenario(name), solver=s).peak_time_s for s in ("fast", "clarabel")}
        assert times == {solved[name].peak_time_s}, name


def test_two_straight_fingers_are_reported_unable_to_hold():
    data, _ = read_scenario_toml(LOCATIONS[0])
    data["gripper"]["fingers"] = 2
    r = solve_scenario(parse_scenario(data))
    assert not r.feasible
    assert r.first_infeasible_time_s == pytest.approx(0.6)  # from the start of the turn
    assert r.solution.feasible[r.kinematics.t_s < 0.6].all()  # the pull-out alone is fine


def test_cli_solve_exits_3_for_two_straight_fingers(tmp_path):
    from importlib import resources

    text = (resources.files("polypus") / "scenarios" / f"{LOCATIONS[0]}.toml").read_text()
    f = tmp_path / "two-fingers.toml"
    f.write_text(text.replace("fingers = 4 ", "fingers = 2 "))
    res = CliRunner().invoke(app, ["solve", str(f)])
    assert res.exit_code == 3
    assert "cannot hold from t = 0.6000 s" in res.output


def test_search_finds_a_placement_at_least_as_good_as_the_best_location(solved):
    best_of_five = min(r.peak_mvf_N for r in solved.values())
    result = search_grasps(load_scenario(LOCATIONS[2]), 200, seed=0)
    assert result.best.feasible and result.best.resolution == "full"
    assert result.best.peak_mvf_N <= best_of_five
    # The winner re-solved as a scenario gives the same peak.
    spec = load_scenario(LOCATIONS[2])
    g = spec.grasp.model_copy(update={"point_mm": tuple(result.best.placement.point_G * 1e3),
                                      "finger_axis": tuple(result.best.placement.finger_axis_G)})
    again = solve_scenario(spec.model_copy(update={"grasp": g}))
    assert again.peak_mvf_N == pytest.approx(result.best.peak_mvf_N, rel=1e-5, abs=1e-6)
