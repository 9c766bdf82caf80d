"""Sweep throughput: ``python benchmarks/bench_sweep.py [--max-cases N] [--reference-cases M]``.

Runs the built-in 1,000-case sweep ``box-mu-T`` (paper-box-mu0.6 with varied mu and T) on a local
Dask cluster with one worker and with one worker per core, and, in the same run, its first M cases
(default 20) with the reference solver on one worker; prints cases and steps per second and ratios.
Then, in this process without Dask, the same cases solved one after the other into dicts (the plain
path, ``solve_batch``) and solved together into one Arrow table per batch (``solve_batch_table``, what
the workers run), in cases per processor-second, each twice, interleaved (the first of each warms the
caches of the worker).
"""

import argparse
import json
import time

from polypus.mvf.registry import resolve_solver
from polypus.studies.sweep import load_sweep, solve_batch
from polypus.studies.sweep_rows import solve_batch_table
from polypus.studies.sweep_run import builtin_sweep_path, sweep_benchmark


def in_process(max_cases: int | None, rounds: int = 2) -> list[dict]:
    """Cases per processor-second of the plain and the batched path, without Dask (best of ``rounds``)."""
    sweep = load_sweep(builtin_sweep_path("box-mu-T"))
    cases = sweep.cases if max_cases is None else sweep.cases[:max_cases]
    solver, size = resolve_solver(sweep.spec.solver), sweep.spec.batch_size
    paths = {"plain (dicts)": solve_batch, "batched (columns)": solve_batch_table}
    best = dict.fromkeys(paths, float("inf"))
    for _ in range(rounds):
        for name, solve in paths.items():
            t0 = time.process_time()
            for i in range(0, len(cases), size):
                solve(cases[i:i + size], solver, sweep.cups)
            best[name] = min(best[name], time.process_time() - t0)
    return [{"path": name, "cases": len(cases), "cpu_s": s, "cases_per_cpu_s": len(cases) / s}
            for name, s in best.items()]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-cases", type=int, default=None, help="only the first N cases")
    ap.add_argument("--reference-cases", type=int, default=20, help="cases solved with the reference")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rows = sweep_benchmark(max_cases=args.max_cases)
    rows += sweep_benchmark(max_cases=args.reference_cases, workers=[1], solver="reference")
    local = in_process(args.max_cases)
    if args.json:
        print(json.dumps({"dask": rows, "in_process": local}, indent=1))
        return
    reference = rows[-1]["steps_per_s"]
    for r in rows:
        print(f"{r['workers']} worker(s), solver {r['solver']:9s}: {r['cases']:4d} cases, {r['steps']:8d} steps "
              f"in {r['elapsed_s']:6.1f} s -> {r['cases_per_s']:6.2f} cases/s, {r['steps_per_s']:8.0f} steps/s "
              f"({r['steps_per_s'] / reference:5.1f}x the reference; warm-up {r['warmup_s']:.1f} s, not timed)")
    plain = local[0]["cases_per_cpu_s"]
    for r in local:
        print(f"in one process, {r['path']:17s}: {r['cases']:4d} cases in {r['cpu_s']:5.2f} processor-s -> "
              f"{r['cases_per_cpu_s']:6.1f} cases per processor-second ({r['cases_per_cpu_s'] / plain:4.2f}x the plain)")


if __name__ == "__main__":
    main()
