"""``reproduce --compare-contact``'s figures: each validation case's MVF under every contact model, the band
between the lowest and the highest, the simulated onset and the cups' capacity / S."""

import numpy as np
import pytest

from polypus.contact.settings import MODEL_NAMES
from polypus.contact.validation import prepared_case
from polypus.cups import load_catalogue
from polypus.pipeline import solve_prepared
from polypus.scenario.build import build_contact
from polypus.studies.reproduce import (ContactBand, CurveCollector, contact_figure_stem, cup_limits_N,
                                       write_contact_figures)
from polypus.viz.report import reproduce_report

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def box_band() -> ContactBand:
    """paper-box-T0.6 under every model (a flat grasp: the stable model needs no MILP), coarse steps."""
    p = prepared_case("paper-box-T0.6", None, 0.02)
    curves = CurveCollector()
    for model in MODEL_NAMES:
        curves("paper-box-T0.6", p.mu, model, solve_prepared(p, contact=build_contact(p.scenario, model)))
    row = {"scenario": "paper-box-T0.6", "mu": p.mu, "simulated_peak_N": 28.0, "simulated_final_N": None}
    return curves.bands([row], cup_limits_N())[0]


def test_the_band_encloses_every_model_curve(box_band):
    assert set(box_band.mvf_N) == set(MODEL_NAMES)
    low, high = box_band.low_N, box_band.high_N
    assert np.isfinite(low).all() and np.isfinite(high).all()
    for model, mvf in box_band.mvf_N.items():
        assert mvf.shape == box_band.t_s.shape
        assert np.all(low <= mvf) and np.all(mvf <= high), model
    # its edges are models' curves, and the models differ on the box (elastic well above rigid)
    stacked = np.array(list(box_band.mvf_N.values()))
    assert np.array_equal(low, stacked.min(axis=0)) and np.array_equal(high, stacked.max(axis=0))
    assert np.max(high - low) > 10.0


def test_a_step_a_model_cannot_hold_is_left_out_of_the_band_and_flagged():
    t = np.linspace(0.0, 1.0, 4)
    band = ContactBand("x", 0.6, t, {"rigid": np.array([1.0, 2.0, 3.0, 4.0]),
                                      "elastic": np.array([2.0, np.nan, 5.0, 3.0])})
    assert band.low_N.tolist() == [1.0, 2.0, 3.0, 3.0]
    assert band.high_N.tolist() == [2.0, 2.0, 5.0, 4.0]
    assert band.cannot_hold.tolist() == [False, True, False, False]


def test_the_cup_lines_are_the_catalogue_capacities_over_S():
    limits = cup_limits_N(safety_factor=2.0, vacuum_kPa=-70.0)
    expected = sorted(c.capacity_N(-70.0) / 2.0 for c in load_catalogue().cups)
    assert sorted(limits.values()) == pytest.approx(expected)
    assert all(" / S = " in label for label in limits)


def test_the_figure_is_written_and_listed_in_the_report(box_band, tmp_path):
    figures = write_contact_figures([box_band], tmp_path)
    [(caption, png)] = figures
    assert png == tmp_path / f"{contact_figure_stem(box_band)}.png" == tmp_path / "contact_paper-box-T0.6_mu0.6.png"
    assert png.read_bytes()[:8] == PNG_MAGIC and png.stat().st_size > 20_000
    assert [f.name for f in tmp_path.iterdir()] == [png.name]  # written atomically: no temporary file left
    words = ["stable: T = 0.6 s: the trapezoid (31.14 N) no longer beats the box (28.82 N)"]
    html = reproduce_report({}, [], [], tmp_path / "report.html", figures, words).read_text(encoding="utf-8")
    assert caption in html and words[0] in html and html.count("data:image/png;base64,") == 1
