"""Speed of the contact models (``benchmarks/bench_contact.py``).

:func:`contact_benchmark` times every model in microseconds per step on two grasps of the paper
(the flat box of Case I, the trapezoid of Case II, whose cups sit on three faces) beside the CVXPY
reference of the same program in the same run.
"""

from __future__ import annotations

import time
from typing import Sequence

import numpy as np

from . import ContactSettings, solve_contact
from .reference import elastic_forces_reference, solve_cone_reference
from .settings import MODEL_NAMES
from .validation import prepared_case


def contact_benchmark(steps: int = 200, reference_steps: int = 20,
                      models: Sequence[str] = MODEL_NAMES) -> list[dict]:
    """Microseconds per step of each model (of ``models``), and of its CVXPY reference, on the box and the
    trapezoid.

    Returns
    -------
    list of dict
        ``grasp``, ``model``, ``us_per_step``, ``reference_us_per_step`` (None for the stable model,
        whose MILP has no other implementation), ``ratio``.
    """
    rows = []
    first = prepared_case("paper-box-T0.6", None, None)
    g0 = first.grasp
    solve_cone_reference(g0.active_p_G, g0.active_n_G, first.mu, first.wrench[:1])  # CVXPY's first-use cost
    for model in ("rigid", "elastic"):
        solve_contact(g0.active_p_G, g0.active_n_G, first.mu, first.wrench[:1], ContactSettings(model=model))
    for name in ("paper-box-T0.6", "paper-trapezoid-T0.6"):
        p = prepared_case(name, None, None)
        g = p.grasp
        idx = np.linspace(0, len(p.wrench) - 1, steps).round().astype(int)
        w = p.wrench[idx]
        for model in models:
            n = min(steps, 40) if model == "stable" else steps
            start = time.perf_counter()
            solve_contact(g.active_p_G, g.active_n_G, p.mu, w[:n], ContactSettings(model=model, max_push_N=1e6)
                          if model == "rigid" else ContactSettings(model=model))
            us = 1e6 * (time.perf_counter() - start) / n
            ref = None
            wr = w[:reference_steps]
            start = time.perf_counter()
            if model in ("rigid", "compliant"):
                solve_cone_reference(g.active_p_G, g.active_n_G, p.mu, wr, compliant=model == "compliant",
                                     max_push_N=1e6 if model == "rigid" else None)
                ref = 1e6 * (time.perf_counter() - start) / len(wr)
            elif model == "elastic":
                elastic_forces_reference(g.active_p_G, g.active_n_G, wr)
                ref = 1e6 * (time.perf_counter() - start) / len(wr)
            rows.append({"grasp": name, "model": model, "us_per_step": us, "reference_us_per_step": ref,
                         "ratio": None if ref is None else ref / us})
    return rows


def format_speed(rows: list[dict]) -> str:
    """:func:`contact_benchmark`'s rows, one line each: us/step, the reference's, and their ratio (and, for
    the stable rows of ``benchmarks/bench_contact.py``, their largest difference and the steps not proved)."""
    lines = []
    for r in rows:
        ref = "-" if r["reference_us_per_step"] is None else f"{r['reference_us_per_step']:9.0f}"
        ratio = "-" if r["ratio"] is None else f"{r['ratio']:6.1f}x"
        extra = ("" if "max_rel_diff" not in r else f"  max rel diff {r['max_rel_diff']:.1e}, not proved "
                 f"{r['not_proved_fast']} (reference {r['not_proved_reference']})")
        lines.append(f"{r['grasp']:22s} {r['model']:10s} {r['us_per_step']:10.0f} us/step   reference {ref} "
                     f"us/step  {ratio}" + extra)
    return "\n".join(lines)
