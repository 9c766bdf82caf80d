"""Grasp-search speed along ``paper-warehouse``: ``python benchmarks/bench_search.py [N] [--solver S]``.

Times N random palm placements (default 1,000) with the batched fast solver and, for comparison in
the same run, 50 placements with the reference solver (CVXPY + Clarabel); prints candidates per
second, the time for 1,000 candidates and the ratio.
"""

import argparse
import json

from polypus.search import search_benchmark


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("candidates", nargs="?", type=int, default=1000)
    ap.add_argument("--reference-candidates", type=int, default=50)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    fast = search_benchmark(args.candidates, solver="auto")
    ref = search_benchmark(args.reference_candidates, solver="reference")
    if args.json:
        print(json.dumps({"fast": fast, "reference": ref}, indent=1))
        return
    for label, r in (("fast (batched)", fast), ("reference", ref)):
        print(f"{label:15s} solver={r['solver']:9s} {r['candidates']:5d} candidates x {r['steps']} steps: "
              f"{r['candidates_per_s']:7.1f} candidates/s, {r['seconds_per_1000']:7.1f} s per 1,000 "
              f"(closure {r['closure_s']:.1f} s, solves {r['solve_s']:.1f} s)")
    print(f"ratio: {fast['candidates_per_s'] / ref['candidates_per_s']:.1f}x candidates/s")


if __name__ == "__main__":
    main()
