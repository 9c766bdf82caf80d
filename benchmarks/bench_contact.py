"""Contact models: ``python benchmarks/bench_contact.py [--table] [--json]``.

Prints microseconds per step of each contact model (rigid with a push bound, compliant, elastic,
stable) on the box and the trapezoid, beside the CVXPY reference of the same program in the same run;
with ``--table``, the validation table of the README (every model against the simulated onsets).
"""

import argparse
import json

from polypus.contact.benchmark import contact_benchmark, format_speed
from polypus.contact.validation import validation_table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", action="store_true", help="also the validation table (minutes)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    speed = contact_benchmark()
    table = validation_table() if args.table else None
    if args.json:
        print(json.dumps({"speed": speed, "validation": table}, indent=1))
        return
    print(format_speed(speed))
    if table:
        fmt = lambda v: "-" if v is None else f"{v:.2f}"  # noqa: E731
        for r in table:
            print(f"{r['scenario']:22s} mu {r['mu']:.1f}  " + "  ".join(
                f"{m} {fmt(r[m + '_peak_N'])}/{fmt(r[m + '_final_N'])}" for m in ("rigid", "compliant", "elastic",
                                                                                   "stable"))
                  + f"  simulated {fmt(r['simulated_peak_N'])}/{fmt(r['simulated_final_N'])}")


if __name__ == "__main__":
    main()
