"""Cases II and III (Figs. 7, 8, 10): grasps from the closure, and the paper's statements.

The paper's numbers for these cases are withheld; what is tested here is the
geometry the closure produces and the qualitative findings the paper states
in words (Sec. 4.2, 4.3, 6).
"""

import numpy as np
import pytest

from polypus.pipeline import solve_scenario
from polypus.scenario import load_scenario


@pytest.fixture(scope="module")
def solved():
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = solve_scenario(load_scenario(name))
        return cache[name]

    return get


def test_trapezoid_grasp_bends_the_first_hinges_to_45_degrees(solved):
    g = solved("paper-trapezoid-T30").grasp
    assert np.rad2deg(g.beta_rad[:, 0]) == pytest.approx([45, 45])
    assert g.active.all()


def test_trapezoid_mvf_near_zero_at_the_end_of_the_fast_rotation(solved):
    """Sec. 4.2: at the end of the rotation tangential inertia and weight oppose."""
    r = solved("paper-trapezoid-T0.6")
    decel = r.kinematics.alpha_G[:, 2] < 0
    assert r.solution.mvf_N[decel].min() < 0.1 * r.peak_mvf_N


def test_adhering_to_two_faces_needs_less_than_one_face(solved):
    """Sec. 6: suction cups in different planes change the vacuum force needed."""
    for case in ("T0.6", "T1.2", "T30", "mu0.2", "mu0.6", "mu1.0"):
        assert solved(f"paper-trapezoid-{case}").peak_mvf_N < solved(f"paper-box-{case}").peak_mvf_N


def test_trapezoid_faster_and_lower_friction_need_more(solved):
    t = [solved(f"paper-trapezoid-T{x}").peak_mvf_N for x in ("0.6", "1.2", "30")]
    mu = [solved(f"paper-trapezoid-mu{x}").peak_mvf_N for x in ("0.2", "0.6", "1.0")]
    assert t[0] > t[1] > t[2] and mu[0] > mu[1] > mu[2]


def test_spheres_are_wrapped_by_twelve_cups(solved):
    for k in ("3L", "4L", "6L"):
        assert solved(f"paper-sphere-{k}").grasp.active.sum() == 12


def test_sphere_mvf_grows_with_radius_most_at_the_end_of_the_acceleration(solved):
    """Sec. 4.3: the MVF increases with the radius, especially at the start."""
    results = [solved(f"paper-sphere-{k}") for k in ("3L", "4L", "6L")]
    peaks = [r.peak_mvf_N for r in results]
    assert peaks[0] < peaks[1] < peaks[2]
    for r in results:  # the critical instant is the end of the acceleration
        assert r.peak_time_s == pytest.approx(0.1 + 1.0 / 3.0)
        assert r.kinematics.side[r.peak_index] == -1


def test_sphere_diameter_matters_little_while_decelerating(solved):
    """Sec. 4.3: in the last section the diameter has almost no influence."""
    results = [solved(f"paper-sphere-{k}") for k in ("3L", "6L")]
    k = results[0].kinematics
    decel = (k.alpha_G[:, 2] < 0)
    spread_decel = np.abs(results[1].solution.mvf_N[decel] - results[0].solution.mvf_N[decel]).mean()
    accel = (k.alpha_G[:, 2] > 0)
    spread_accel = np.abs(results[1].solution.mvf_N[accel] - results[0].solution.mvf_N[accel]).mean()
    assert spread_decel < 0.5 * spread_accel
