"""Grasp-search speed along ``paper-warehouse``: ``python benchmarks/bench_search.py [N]``.

In one run: N random palm placements (default 1,000) with the batched fast solver, ranked under the
scenario's (paper's, rigid) contact model and under ``stable`` (the CLI's default); a 30-candidate
subset (``--subset``) searched with the reference solver (CVXPY + Clarabel) and with the fast one, whose
exact top ten must rank alike; and the finger closures batched (all placements at once) against one
placement at a time. Prints candidates per second (wall and per processor-second: on a shared
machine the wall time says more about the neighbours than about polypus), the time for 1,000
candidates and the ratios.
"""

import argparse
import json
import os
import time

import numpy as np

from polypus.geometry.surface import surface_of
from polypus.gripper.closure import close_fingers, close_fingers_many, palm_poses_on_surface
from polypus.scenario.build import build_body, build_gripper, closure_settings
from polypus.scenario.files import load_scenario
from polypus.studies.placements import sample_placements
from polypus.studies.search import search_benchmark

SCENARIO = "paper-prism-location1"


def closure_rates(n_batched: int = 1000, n_single: int = 100) -> dict:
    """Placements closed per second: batched against one at a time (the same placements first)."""
    spec = load_scenario(SCENARIO)
    gripper, body = build_gripper(spec), build_body(spec)
    placements = sample_placements(surface_of(body), gripper, n_batched, np.random.default_rng(0))
    R, p, ok = palm_poses_on_surface(body, np.stack([x.point_G for x in placements]),
                                     np.stack([x.finger_axis_G for x in placements]), gripper.phalanx_height_m)
    R, p = R[ok], p[ok]
    settings = closure_settings(spec)
    t0 = time.perf_counter()
    many = close_fingers_many(gripper, body, R, p, settings)
    batched = time.perf_counter() - t0
    t0 = time.perf_counter()
    single = [close_fingers(gripper, body, R[k], p[k], settings) for k in range(n_single)]
    one = time.perf_counter() - t0
    same = all(a.reason == b.reason and np.allclose(a.p_G, b.p_G, atol=1e-12) for a, b in zip(single, many))
    return {"batched_per_s": len(R) / batched, "single_per_s": n_single / one, "same_grasps": same}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("candidates", nargs="?", type=int, default=1000)
    ap.add_argument("--subset", type=int, default=30, help="candidates of the fast-against-reference ranking")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    fast = search_benchmark(args.candidates, SCENARIO, solver="fast")
    stable = search_benchmark(args.candidates, SCENARIO, solver="fast", contact="stable")
    ref = search_benchmark(args.subset, SCENARIO, seed=1, solver="reference")
    sub = search_benchmark(args.subset, SCENARIO, seed=1, solver="fast")
    top = min(10, len(ref["ranking"]))
    same_rank = sub["ranking"][:top] == ref["ranking"][:top]
    rel = float(np.max(np.abs(np.subtract(sub["peaks_N"][:top], ref["peaks_N"][:top])) /
                       np.asarray(ref["peaks_N"][:top]))) if top else 0.0
    closure = closure_rates()
    if args.json:
        print(json.dumps({"fast": fast, "fast_stable": stable, "reference": ref, "fast_subset": sub, "same_ranking": same_rank,
                          "max_rel_peak_difference": rel, "closure": closure}, indent=1))
        return
    for label, r in (("fast (batched)", fast), ("fast, stable", stable), ("reference", ref), ("fast, subset", sub)):
        print(f"{label:15s} solver={r['solver']:9s} contact={r['contact_model']:7s} "
              f"{r['candidates']:5d} candidates x {r['steps']} steps: "
              f"{r['candidates_per_s']:7.1f} candidates/s, {r['seconds_per_1000']:7.2f} s per 1,000 "
              f"(closure {r['closure_s']:.2f} s, solves {r['solve_s']:.2f} s, contact model {r['model_s']:.2f} s; "
              f"processor time "
              f"{r['cpu_s']:.2f} s, {r['candidates'] / r['cpu_s']:.0f} candidates per processor-second)")
    print(f"load average while it ran: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"ratio: {fast['candidates_per_s'] / ref['candidates_per_s']:.0f}x candidates/s (fast over reference); "
          f"ranking under stable (the CLI's default) {stable['candidates_per_s'] / fast['candidates_per_s']:.2f}x "
          f"the rate under rigid")
    print(f"ranking on the {args.subset}-candidate subset: top {top} {'identical' if same_rank else 'DIFFERENT'}, "
          f"peaks within {rel:.1e} relative")
    print(f"closure: {closure['batched_per_s']:.0f} placements/s batched, {closure['single_per_s']:.0f}/s one at a "
          f"time ({closure['batched_per_s'] / closure['single_per_s']:.1f}x), same grasps: {closure['same_grasps']}")


if __name__ == "__main__":
    main()
