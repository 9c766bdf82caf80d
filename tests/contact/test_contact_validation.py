"""The side-by-side of the contact models: the conclusions in words follow the numbers."""

from polypus.contact.validation import VALIDATION_CASES, paper_conclusions


def _rows(peaks: dict[str, float]) -> list[dict]:
    rows = []
    for name, mu in VALIDATION_CASES:
        mu = mu if mu is not None else (1.0 if "mu1.0" in name else 0.6)
        r = {"scenario": name, "mu": mu}
        for m in ("rigid", "compliant", "elastic", "stable"):
            r[f"{m}_peak_N"] = peaks.get(name, 10.0) * (2.0 if m == "stable" and "trapezoid" in name else 1.0)
            r[f"{m}_final_N"] = 1.0
        rows.append(r)
    return rows


def test_conclusions_say_which_beats_which_and_the_cup():
    words = paper_conclusions(_rows({"paper-box-T0.6": 28.0, "paper-trapezoid-T0.6": 26.0,
                                     "paper-sphere-3L": 20.0, "paper-sphere-6L": 40.0}))
    rigid = next(w for w in words if w.startswith("rigid:"))
    stable = next(w for w in words if w.startswith("stable:"))
    assert "T = 0.6 s: the trapezoid (26.00 N) beats the box (28.00 N)" in rigid
    assert "T = 0.6 s: the trapezoid (52.00 N) no longer beats the box (28.00 N)" in stable
    assert "sphere-3L at mu = 0.6 needs festo-vasb-40" in rigid  # 2 x 20 N = 40 N <= 56 N
    assert "sphere-6L at mu = 0.6 needs no catalogued cup" in rigid  # 80 N > 56 N


def test_conclusions_give_the_trapezoid_final_hold_and_the_simulated_answer():
    rows = _rows({"paper-box-T0.6": 28.0, "paper-trapezoid-T0.6": 26.0, "paper-box-mu1.0": 15.8,
                  "paper-trapezoid-mu1.0": 13.3, "paper-sphere-3L": 20.0, "paper-sphere-6L": 40.0})
    assert not any(w.startswith("simulated") for w in paper_conclusions(rows))  # no onsets: no such line
    for r in rows:
        r["simulated_peak_N"] = {"paper-box-T0.6": 28.0, "paper-trapezoid-T0.6": 30.5}.get(r["scenario"], 19.0)
        r["simulated_final_N"] = 7.0 if r["scenario"].startswith("paper-trapezoid") else None
    words = paper_conclusions(rows)
    rigid = next(w for w in words if w.startswith("rigid:"))
    simulated = next(w for w in words if w.startswith("simulated onset"))
    assert "the trapezoid's final hold needs 1.00 N (T = 0.6 s) and 1.00 N (mu = 1.0)" in rigid
    assert "T = 0.6 s: the trapezoid (30.50 N) no longer beats the box (28.00 N)" in simulated
    assert "the trapezoid's final hold needs 7.00 N (T = 0.6 s) and 7.00 N (mu = 1.0)" in simulated
    assert "sphere-3L at mu = 1 needs festo-vasb-40 (19.00 N x S = 2)" in simulated  # 38 N > 34 N
