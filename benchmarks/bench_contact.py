"""Contact models: ``python benchmarks/bench_contact.py [--table] [--json] [--stable-steps N]``.

Prints microseconds per step of each contact model (rigid with a push bound, compliant, elastic,
stable) on the box and the trapezoid, beside the CVXPY reference of the same program in the same run;
then the stable model's escape MILP at every one of N evenly spaced steps (no budget: every step
proved) on the trapezoid (T = 0.6 s) and the sphere 3L (mu = 1.0), the fast path beside the
straightforward MILP (``reference=True``) in the same run, with their largest difference;
with ``--table``, the validation table of the README (every model against the simulated onsets).
"""

import argparse
import json
import time

import numpy as np

from polypus.contact import solve_stable
from polypus.contact.benchmark import contact_benchmark, format_speed
from polypus.contact.validation import prepared_case, validation_table

STABLE_CASES = (("paper-trapezoid-T0.6", None), ("paper-sphere-3L", 1.0))


def stable_benchmark(steps: int) -> list[dict]:
    """Seconds per step of the stable model, fast and reference MILP, every step proved (``max_milps=0``)."""
    rows = []
    for name, mu in STABLE_CASES:
        p = prepared_case(name, mu, 0.01)
        g = p.grasp
        w = p.wrench[np.linspace(0, len(p.wrench) - 1, steps).round().astype(int)]
        out = {}
        for label, ref in (("fast", False), ("reference", True)):
            start = time.perf_counter()
            sol = solve_stable(g.active_p_G, g.active_n_G, p.mu, w, max_milps=0, reference=ref)
            out[label] = (1e6 * (time.perf_counter() - start) / steps, sol)
        fast, ref = out["fast"][1], out["reference"][1]
        proved = np.array(["not proved" not in a and "not proved" not in b for a, b in zip(fast.status, ref.status)])
        both = np.isfinite(fast.mvf_N) & np.isfinite(ref.mvf_N) & proved  # the difference where both are proved
        rel = np.abs(fast.mvf_N - ref.mvf_N)[both] / np.maximum(ref.mvf_N[both], 1e-9)
        rows.append({"grasp": name if mu is None else f"{name} mu {mu:g}", "model": "stable",
                     "us_per_step": out["fast"][0], "reference_us_per_step": out["reference"][0],
                     "ratio": out["reference"][0] / out["fast"][0],
                     "max_rel_diff": float(rel.max()) if rel.size else 0.0,
                     "not_proved_fast": int(sum("not proved" in s for s in fast.status)),
                     "not_proved_reference": int(sum("not proved" in s for s in ref.status))})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", action="store_true", help="also the validation table (minutes)")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--stable-steps", type=int, default=12, help="steps of the stable rows (0: none)")
    args = ap.parse_args()
    speed = contact_benchmark()
    stable = stable_benchmark(args.stable_steps) if args.stable_steps > 0 else []
    table = validation_table() if args.table else None
    if args.json:
        print(json.dumps({"speed": speed, "stable": stable, "validation": table}, indent=1))
        return
    print(format_speed(speed + stable))
    if table:
        fmt = lambda v: "-" if v is None else f"{v:.2f}"  # noqa: E731
        for r in table:
            print(f"{r['scenario']:22s} mu {r['mu']:.1f}  " + "  ".join(
                f"{m} {fmt(r[m + '_peak_N'])}/{fmt(r[m + '_final_N'])}" for m in ("rigid", "compliant", "elastic",
                                                                                   "stable"))
                  + f"  simulated {fmt(r['simulated_peak_N'])}/{fmt(r['simulated_final_N'])}")


if __name__ == "__main__":
    main()
