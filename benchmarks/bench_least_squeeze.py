"""Least-squeeze stage: ``python benchmarks/bench_least_squeeze.py [--repeat N] [--json]``.

Times the stage of ``polypus reproduce`` (the rigid model's least-squeeze forces at the fast solver's
MVF, every step of every paper scenario): the certified dual Newton method
(:func:`polypus.contact.least_squeeze_forces`) beside Clarabel step by step (the stage as it was) in
the same run, best of N each, with the largest difference of the forces, the steps Newton left to
Clarabel and the largest equilibrium residual of each; and, for scale, the fast solver's MVF of the
same steps (warm, the stage before it).
"""

import argparse
import json
import time

import numpy as np

from polypus.contact import least_squeeze_forces
from polypus.contact.cone import UNIQUE_ATOL_N, UNIQUE_RTOL, least_squeeze_clarabel, build_layout
from polypus.contact.least_squeeze import least_squeeze_newton
from polypus.mvf import equilibrium_matrix, solve_mvf
from polypus.pipeline import prepare
from polypus.studies.reproduce import paper_scenario_names
from polypus.scenario.files import load_scenario


def _stacked(sol) -> np.ndarray:
    return np.concatenate([sol.normal_N[..., None], sol.tangential_N], axis=-1)


def _residual(p, n, mu, w, fv_N, forces) -> float:
    """Largest equilibrium residual of the forces at the vacuum ``fv_N``, over max(1, |w|)."""
    A = build_layout(p, n, mu, stage2=True).A[:6].toarray()
    r = np.einsum("ij,sj->si", A[:, 1:], forces.reshape(len(w), -1)) + fv_N[:, None] * A[:, 0] - w
    return float((np.abs(r).max(axis=1) / np.maximum(1.0, np.abs(w).max(axis=1))).max())


def _uncertified(p, n, mu, w, fv_N, guess) -> int:
    """Steps that the Newton method does not certify (least_squeeze_forces gives them to Clarabel)."""
    A = equilibrium_matrix(p, n)
    _, certified = least_squeeze_newton(A[:, 1:], mu, w - fv_N[:, None] * A[:, 0], guess.reshape(len(w), -1))
    return int((~certified).sum())


def case(name: str, repeat: int) -> dict:
    prepared = prepare(load_scenario(name))
    g = prepared.grasp
    p, n, mu, w = g.active_p_G, g.active_n_G, prepared.mu, prepared.wrench
    first = solve_mvf(p, n, mu, w, solver="fast")
    best_mvf = float("inf")
    for k in range(repeat):  # the wrench a hair off, so that the solver's cache of recent answers does not answer
        t0 = time.perf_counter()
        solve_mvf(p, n, mu, w * (1 + 1e-12 * (k + 1)), solver="fast")
        best_mvf = min(best_mvf, time.perf_counter() - t0)
    ok = np.flatnonzero(first.feasible & np.isfinite(first.mvf_N))
    fv = first.mvf_N[ok] * (1 + UNIQUE_RTOL) + UNIQUE_ATOL_N
    two = build_layout(p, n, mu, stage2=True)
    best_new = best_old = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        new = least_squeeze_forces(p, n, mu, w, first)
        t1 = time.perf_counter()
        old, _ = least_squeeze_clarabel(two, w[ok], fv, _stacked(first)[ok], first.status[ok].astype(object))
        t2 = time.perf_counter()
        best_new, best_old = min(best_new, t1 - t0), min(best_old, t2 - t1)
    fnew = _stacked(new)[ok]
    return {"scenario": name, "cups": len(p), "steps": len(ok), "newton_s": best_new, "clarabel_s": best_old,
            "mvf_s": best_mvf,
            "max_force_difference_N": float(np.abs(fnew - old).max()),
            "to_clarabel": _uncertified(p, n, mu, w[ok], fv, _stacked(first)[ok]),
            "newton_residual": _residual(p, n, mu, w[ok], fv, fnew),
            "clarabel_residual": _residual(p, n, mu, w[ok], fv, old)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rows = [case(name, args.repeat) for name in paper_scenario_names()]
    if args.json:
        print(json.dumps(rows, indent=1))
        return
    for r in rows:
        print(f"{r['scenario']:26s} K {r['cups']:2d} steps {r['steps']:5d}  newton {r['newton_s'] * 1e3:7.1f} ms  "
              f"clarabel {r['clarabel_s'] * 1e3:7.1f} ms  x{r['clarabel_s'] / r['newton_s']:5.1f}  "
              f"max |df| {r['max_force_difference_N']:.1e} N  residual {r['newton_residual']:.0e} / "
              f"{r['clarabel_residual']:.0e}")
    new, old = sum(r["newton_s"] for r in rows), sum(r["clarabel_s"] for r in rows)
    print(f"all {sum(r['steps'] for r in rows)} steps: newton {new:.2f} s, clarabel {old:.2f} s, x{old / new:.1f}; "
          f"the MVF itself (fast solver) {sum(r['mvf_s'] for r in rows):.2f} s; largest force difference "
          f"{max(r['max_force_difference_N'] for r in rows):.1e} N; steps left to Clarabel "
          f"{sum(r['to_clarabel'] for r in rows)}")


if __name__ == "__main__":
    main()
