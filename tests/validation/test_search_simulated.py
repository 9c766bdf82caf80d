"""The search's best grasp on the prism, refereed by the MuJoCo simulation (issue 11).

``polypus search paper-prism-location3 --candidates 100`` ranks under the sizing default (``stable``);
its best grasp (11 cups on one face, 20.85 N) is simulated at its reported MVF. With rigid pads and no
preload the onset of slip depends on the contacts' softness and comes down towards the MVF as the pads
stiffen and then stays (onsets to 1 %: 1.066 times the MVF with the default contact time constant of
0.5 ms, 1.031 at 0.2 ms and at 0.1 ms; README, "3D paths, meshes and grasp search"): at 0.2 ms the
grasp slips a little below its MVF and holds 5 % above it, the simulation's resolution on this grasp.
"""

from dataclasses import replace

import pytest

from polypus.pipeline import prepare
from polypus.scenario.build import with_contact_model
from polypus.scenario.files import load_scenario
from polypus.sim import HELD_TOL_M, SimSettings, simulate_prepared
from polypus.studies.search import search_grasps

pytest.importorskip("mujoco")

STIFF = SimSettings(timestep_s=5e-5, timeconst_s=2e-4)


@pytest.fixture(scope="module")
def best():
    spec = with_contact_model(load_scenario("paper-prism-location3"), "stable")
    result = search_grasps(spec, 100)
    return result.feasible[0], replace(prepare(spec), grasp=result.feasible[0].grasp)


def test_the_best_prism_grasp_holds_at_its_mvf_within_the_simulations_resolution(best):
    candidate, prepared = best
    assert candidate.resolution == "full"  # a flat grasp: final under stable at its rigid peak
    held = simulate_prepared(prepared, 1.05 * candidate.peak_mvf_N, STIFF)
    assert held.max_displacement_m < HELD_TOL_M


def test_the_best_prism_grasps_mvf_is_tight(best):
    candidate, prepared = best
    slipped = simulate_prepared(prepared, 0.95 * candidate.peak_mvf_N, STIFF)
    assert slipped.max_displacement_m > HELD_TOL_M
