"""The sizing default against the rigid-pad simulation, and the 'no free squeeze' cases.

Simulated onsets: the MuJoCo referee of issue 10 (rigid pads, unilateral contacts, Coulomb friction,
no preload; :func:`polypus.contact.validation.simulated_onset_N`), run here, a few seconds a case. Criterion (issue 11): the sizing
default is not below the onset by more than the simulation's resolution (about 1 % on flat grasps,
7 % on wraps) and within about 10 % of it. The peaks are taken on the steps around the end of the
acceleration phase, where every one of these peaks lies (dt = 10 ms); the README's table has every
model over the whole motion.
"""

import numpy as np
import pytest

from polypus.contact import ContactSettings, solve_contact
from polypus.contact.validation import SIMULATION_RESOLUTION, prepared_case, simulated_onset_N
from polypus.defaults import SIZING_CONTACT_MODEL


def _mvf(p, model: str, steps) -> np.ndarray:
    g = p.grasp
    return solve_contact(g.active_p_G, g.active_n_G, p.mu, p.wrench[steps], ContactSettings(model=model)).mvf_N


def _around_first_switch(p, half_width_s: float = 0.02) -> np.ndarray:
    m = p.scenario.motion
    t1 = m.hold_before_s + m.t1_fraction * m.duration_s
    return np.flatnonzero(np.abs(p.kinematics.t_s - t1) <= half_width_s)


def test_the_sizing_default_is_the_stable_model():
    assert SIZING_CONTACT_MODEL == "stable"


@pytest.mark.parametrize("name, mu, step", [("paper-sphere-3L", 1.0, 0), ("paper-trapezoid-mu1.0", None, -1)])
def test_no_free_squeeze_under_the_sizing_default(name, mu, step):
    """Rigid: 0 N (a free squeeze holds it). The sizing default needs a positive vacuum."""
    p = prepared_case(name, mu, 0.01)
    assert _mvf(p, "rigid", [step])[0] == pytest.approx(0.0, abs=1e-6)
    assert _mvf(p, SIZING_CONTACT_MODEL, [step])[0] > 3.0


def test_trapezoid_final_hold_at_the_simulated_onset():
    p = prepared_case("paper-trapezoid-mu1.0", None, 0.01)
    final = _mvf(p, SIZING_CONTACT_MODEL, [-1])[0]
    onset = simulated_onset_N("paper-trapezoid-mu1.0", None, final_hold=True)
    assert 1 - SIMULATION_RESOLUTION["wrap"] <= final / onset <= 1.10


@pytest.mark.parametrize("name, mu, kind", [
    ("paper-trapezoid-T0.6", None, "wrap"),
    ("paper-trapezoid-mu1.0", None, "wrap"),
    ("paper-sphere-3L", 1.0, "wrap"),
    ("paper-sphere-3L", 0.6, "wrap"),
    ("paper-sphere-6L", 0.6, "wrap"),
    ("paper-box-T0.6", None, "flat"),
    ("paper-box-mu0.6", None, "flat"),
    ("paper-box-mu1.0", None, "flat"),
])
def test_peak_of_the_sizing_default_against_the_simulated_onset(name, mu, kind):
    p = prepared_case(name, mu, 0.01)
    steps = _around_first_switch(p, 0.011 if kind == "flat" or "sphere" in name else 0.02)
    peak = _mvf(p, SIZING_CONTACT_MODEL, steps).max()
    ratio = peak / simulated_onset_N(name, mu)
    assert 1 - SIMULATION_RESOLUTION[kind] <= ratio <= 1.10


@pytest.mark.parametrize("name, mu", [("paper-box-mu0.6", None), ("paper-sphere-3L", 0.6)])
def test_where_no_squeeze_is_needed_the_sizing_default_is_the_rigid_mvf(name, mu):
    """Box and sphere at mu = 0.6: the simulation lets go 1-3 % below the rigid MVF."""
    p = prepared_case(name, mu, 0.01)
    steps = _around_first_switch(p, 0.011)
    np.testing.assert_allclose(_mvf(p, SIZING_CONTACT_MODEL, steps), _mvf(p, "rigid", steps), rtol=1e-6, atol=1e-6)


def test_the_6l_spheres_final_hold_meets_the_onset_once_the_contacts_are_stiff():
    """At the default contact softness (0.5 ms) the 6L sphere's final hold lets go 9.5 % above the
    sizing default (README); with stiffer contacts the onset comes down to it: the gap is the
    simulation's softness, not the model."""
    from polypus.sim import SimSettings, onset_of
    from polypus.sim.validation import ValidationCase

    pytest.importorskip("mujoco")
    p = prepared_case("paper-sphere-6L", None, 0.01)
    final = _mvf(p, SIZING_CONTACT_MODEL, [-1])[0]
    stiff = SimSettings(timestep_s=5e-5, timeconst_s=2e-4)
    onset = onset_of(ValidationCase("paper-sphere-6L").prepared(), stiff, final_hold=True, rtol=0.002,
                     held_tol_m=None).onset.onset_N
    assert final / onset == pytest.approx(1.0, abs=0.01)  # measured: 16.99 / 17.03 N
