"""Benchmark of the MVF solvers (issue 6).

In one run and on the same problems (the Case I box trajectory at dt = 1 ms,
the 12-cup sphere grasp, random 6- to 24-cup grasps) this times CVXPY rebuilt
per step, CVXPY with Parameters (the reference), Clarabel called directly and
the fast solver on one core and on all cores, and reports the largest
relative MVF difference from Clarabel. It also measures the scaling with the
number of steps and of cups, the peak memory, the whole-trajectory time and
the cold-start (compilation) cost.

Run ``python benchmarks/bench_solver.py [--quick] [--json] [--plot PATH]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import tracemalloc

import numpy as np

from .mvf.clarabel import solve_mvf_clarabel
from .mvf.fast import default_threads, fast_path_stats, reduce_geometry, solve_mvf_fast, solve_mvf_fast_many
from .mvf.fast.api import prepare_batch, run_kernels
from .mvf.fast.drivers import CONTINUED, IPM, QR_REDONE, WARM
from .mvf.reference import solve_mvf_reference
from .pipeline import prepare
from .scenario.files import load_scenario

METHODS = ("cvxpy_rebuild", "cvxpy_param", "clarabel_direct", "fast_1core", "fast_all_cores")
#: Speed targets (one core, end to end): issue 6's us per step for 6 and 12 cups and ms for the whole
#: trajectory; issue 13's us per cold 6-cup problem (random set) and per 6-cup trajectory step.
TARGETS = {"6 cups us/step": 3.0, "12 cups us/step": 8.0, "paper-box-mu0.6 trajectory ms": 5.0,
           "cold 6 cups us/problem": 6.0, "6 cups us/step (issue 13)": 0.5}


# ----------------------------------------------------------------------------
# Problems
# ----------------------------------------------------------------------------


def scenario_problem(name: str, dt_s: float | None = None):
    """Cup geometry, friction and required wrench of a built-in scenario.

    Returns
    -------
    p_G, n_G : (K, 3) arrays [m], mu : float, wrench : (S, 6) array [N, N m]
    """
    p = prepare(load_scenario(name), dt_s)
    return p.grasp.active_p_G, p.grasp.active_n_G, p.mu, p.wrench


def random_problems(seed: int, n_geoms: int, steps: int, cups: int | None = None):
    """Random plate and sphere-cap grasps with 6 to 24 cups (or ``cups``) and physical loads."""
    rng = np.random.default_rng(seed)
    out = []
    for g in range(n_geoms):
        K = int(rng.integers(6, 25)) if cups is None else cups
        if g % 2:
            th, ph = rng.uniform(0, 1.0, K), rng.uniform(0, 2 * np.pi, K)
            n = np.c_[np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)]
            p = 0.34 * n
        else:
            p = np.c_[rng.uniform(-0.3, 0.3, K), rng.uniform(-0.2, 0.2, K), np.full(K, 0.1)]
            n = np.tile([0.0, 0.0, 1.0], (K, 1)) + 0.15 * rng.normal(size=(K, 3))
            n /= np.linalg.norm(n, axis=1, keepdims=True)
        m = rng.uniform(1, 10)
        w = np.c_[m * (np.array([0, 0, 9.81]) + 4 * rng.normal(size=(steps, 3))), m * 0.05 * rng.normal(size=(steps, 3))]
        out.append((p, n, float(rng.uniform(0.3, 1.0)), w))
    return out


#: The cold 6-cup set of issue 13's target: its seed, and the full run's grasps and steps per grasp.
COLD_SEED, COLD_GRASPS, COLD_STEPS = 2025, 100, 50


def cold_problems(n_geoms: int = COLD_GRASPS, steps: int = COLD_STEPS):
    """The cold 6-cup set: ``n_geoms`` random 6-cup grasps with ``steps`` unordered loads each."""
    return random_problems(seed=COLD_SEED, n_geoms=n_geoms, steps=steps, cups=6)


# ----------------------------------------------------------------------------
# Timers
# ----------------------------------------------------------------------------


def _cvxpy_rebuild(p, n, mu, wrench):
    """CVXPY problem built and solved from scratch at every step."""
    for w in wrench:
        solve_mvf_reference(p, n, mu, w[None])


def _best_time(fn, repeat: int, at_least_s: float = 0.0, most: int = 500) -> float:
    """Best wall time of ``repeat`` calls [s] (the least disturbed run), and of more while they have taken
    less than ``at_least_s`` in all (at most ``most`` calls).

    A half-millisecond trajectory timed seven times is timed over 4 ms of the machine's time, and one slow
    spell decides it; ``at_least_s`` gives a short call as many tries as a long one gets in that time.
    """
    best = np.inf
    calls, spent = 0, 0.0
    while calls < repeat or (spent < at_least_s and calls < most):
        t0 = time.perf_counter()
        fn()
        t = time.perf_counter() - t0
        best, calls, spent = min(best, t), calls + 1, spent + t
    return best


#: Least time over which a solve of a few milliseconds or less is timed (:func:`_best_time`).
SHORT_CALLS_S = 0.25


def _best_times_interleaved(fns: dict, repeat: int) -> dict:
    """Best wall time of each function [s], over ``repeat`` rounds that call every one of them in turn.

    The machine's speed drifts by up to 1.5x within minutes: timed one after the
    other, a kernel and the same kernel with its Python around it could fall in
    different spells, and their difference was anything from 0.2 to 1.4 us a
    problem. Called in turn, each round's calls share the spell they run in.
    """
    for fn in fns.values():
        fn()  # compile or load, and warm up
    best = dict.fromkeys(fns, np.inf)
    for _ in range(repeat):
        for label, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            best[label] = min(best[label], time.perf_counter() - t0)
    return best


def _subset(wrench, count):
    idx = np.linspace(0, len(wrench) - 1, min(count, len(wrench))).astype(int)
    return wrench[idx]


def time_problem(name, groups, sub_rebuild, sub_param, repeat):
    """Time every method on ``groups``: a list of (p, n, mu, wrench) (same problem set).

    Returns the JSON row; ``subset_steps`` tells how many steps the CVXPY
    methods were timed on.
    """
    steps = sum(len(g[3]) for g in groups)
    us = {}
    solve_mvf_reference(*groups[0][:3], groups[0][3][:1])  # CVXPY's first-use cost is not per step
    t = sum(_best_time(lambda g=g: _cvxpy_rebuild(g[0], g[1], g[2], _subset(g[3], sub_rebuild)), 1) for g in groups)
    us["cvxpy_rebuild"] = 1e6 * t / sum(min(sub_rebuild, len(g[3])) for g in groups)
    t = sum(_best_time(lambda g=g: solve_mvf_reference(g[0], g[1], g[2], _subset(g[3], sub_param)), 1) for g in groups)
    us["cvxpy_param"] = 1e6 * t / sum(min(sub_param, len(g[3])) for g in groups)
    clar = []
    t0 = time.perf_counter()
    for g in groups:
        clar.append(solve_mvf_clarabel(*g))
    us["clarabel_direct"] = 1e6 * (time.perf_counter() - t0) / steps
    by_k = {}
    for i, g in enumerate(groups):
        by_k.setdefault(len(g[0]), []).append(i)

    def fast(threads):
        out = [None] * len(groups)
        for idx in by_k.values():
            if len(idx) == 1:
                g = groups[idx[0]]
                out[idx[0]] = solve_mvf_fast(*g, threads=threads)
                continue
            S = max(len(groups[i][3]) for i in idx)
            assert all(len(groups[i][3]) == S for i in idx)
            sols = solve_mvf_fast_many(
                np.stack([groups[i][0] for i in idx]), np.stack([groups[i][1] for i in idx]),
                np.array([groups[i][2] for i in idx]), np.stack([groups[i][3] for i in idx]), threads=threads,
            )
            for i, s in zip(idx, sols):
                out[i] = s
        return out

    fast(1)  # warm-up (compilation, caches)
    us["fast_1core"] = 1e6 * _best_time(lambda: fast(1), repeat, SHORT_CALLS_S) / steps
    fast(default_threads())
    us["fast_all_cores"] = 1e6 * _best_time(lambda: fast(default_threads()), repeat, SHORT_CALLS_S) / steps
    # The interior-point method alone (warm start off), for comparison.
    solve_mvf_fast(*groups[0], threads=1, warm=False)
    t = _best_time(lambda: [solve_mvf_fast(*g, threads=1, warm=False) for g in groups], max(1, repeat // 2))
    us["fast_1core_ipm_only"] = 1e6 * t / steps
    stats = [fast_path_stats(*g) for g in groups]
    hits = sum(s["warm_hits"] for s in stats)
    solved = sum(s["warm_hits"] + s["ipm_steps"] for s in stats)
    sols = fast(1)
    diff, mism = 0.0, 0
    for s, c in zip(sols, clar):
        mism += int((s.feasible != c.feasible).sum())
        both = s.feasible & c.feasible
        if both.any():
            diff = max(diff, float(np.max(np.abs(s.mvf_N[both] - c.mvf_N[both]) / np.maximum(1.0, c.mvf_N[both]))))
    return {
        "name": name,
        "cups": int(max(len(g[0]) for g in groups)) if len({len(g[0]) for g in groups}) == 1 else -1,
        "cups_range": [int(min(len(g[0]) for g in groups)), int(max(len(g[0]) for g in groups))],
        "steps": int(steps),
        "max_rel_diff": diff,
        "feasibility_mismatches": mism,
        "subset_steps": {"cvxpy_rebuild": int(sum(min(sub_rebuild, len(g[3])) for g in groups)),
                         "cvxpy_param": int(sum(min(sub_param, len(g[3])) for g in groups))},
        "us_per_step": us,
        "warm_hit_rate": hits / max(1, solved),
        "ipm_steps": int(solved - hits),
    }


def _batched(groups):
    """One batch of all the groups' steps (same cup count), as the solver prepares it."""
    geoms = [reduce_geometry(*g[:3]) for g in groups]
    return geoms, prepare_batch(geoms, [g[3] for g in groups])


def time_cold_batched(groups, sub_param, repeat) -> dict:
    """Cold steps (no warm start) on unordered problems: lock-step kernel vs QR kernel vs the references.

    ``groups`` all have the same cup count. Times are per problem on one core;
    ``kernel`` times leave out the Python setup (geometry reduction, result
    objects), ``end_to_end`` times include it.
    """
    steps = sum(len(g[3]) for g in groups)
    us = {}
    solve_mvf_reference(*groups[0][:3], groups[0][3][:1])
    t = sum(_best_time(lambda g=g: solve_mvf_reference(g[0], g[1], g[2], _subset(g[3], sub_param)), 1) for g in groups)
    us["cvxpy_param"] = 1e6 * t / sum(min(sub_param, len(g[3])) for g in groups)
    t0 = time.perf_counter()
    clar = [solve_mvf_clarabel(*g) for g in groups]
    us["clarabel_direct"] = 1e6 * (time.perf_counter() - t0) / steps
    geoms, batch = _batched(groups)
    p, n, mu = (np.stack([g[i] for g in groups]) for i in range(3))
    w = np.stack([g[3] for g in groups])
    timed = {"qr_kernel": lambda: run_kernels(batch, 1, False, False),
             "lockstep_kernel": lambda: run_kernels(batch, 1, False, True),
             "lockstep_end_to_end": lambda: solve_mvf_fast_many(p, n, mu, w, threads=1, warm=False)}
    for label, t in _best_times_interleaved(timed, repeat).items():
        us[label] = 1e6 * t / steps
    sols = solve_mvf_fast_many(p, n, mu, w, threads=1, warm=False)
    diff, mism = 0.0, 0
    for s, c in zip(sols, clar):
        mism += int((s.feasible != c.feasible).sum())
        both = s.feasible & c.feasible
        diff = max(diff, float(np.max(np.abs(s.mvf_N[both] - c.mvf_N[both]) / np.maximum(1.0, c.mvf_N[both]))))
    _, _, _, _, path = run_kernels(batch, 1, False)
    return {"cups": int(len(groups[0][0])), "problems": int(steps), "us_per_problem": us, "max_rel_diff": diff,
            "feasibility_mismatches": mism, "qr_fallbacks": int(np.sum(path == QR_REDONE)),
            "subset_cvxpy_param": int(sum(min(sub_param, len(g[3])) for g in groups))}


def time_trajectory_kernel(problem, repeat) -> dict:
    """Per-step time of the trajectory drivers alone (no Python setup), and how the steps were solved."""
    _, batch = _batched([problem])
    run_kernels(batch, 1, True)
    t = _best_time(lambda: run_kernels(batch, 1, True), repeat, SHORT_CALLS_S)
    _, _, _, _, path = run_kernels(batch, 1, True)
    steps = len(problem[3])
    return {"steps": int(steps), "kernel_us_per_step": 1e6 * t / steps,
            "continued": int(np.sum(path == CONTINUED)), "warm": int(np.sum(path == WARM)),
            "ipm": int(np.sum(path == IPM) + np.sum(path == QR_REDONE))}


# ----------------------------------------------------------------------------
# Scaling, memory, cold start
# ----------------------------------------------------------------------------


def scaling_steps(p, n, mu, wrench, sizes, repeat):
    """Fast solver, one core: us per step vs number of steps (trajectory tiled)."""
    out = []
    for S in sizes:
        w = np.resize(wrench, (S, 6))
        solve_mvf_fast(p, n, mu, w[:10], threads=1)
        # At least 3 runs even for the largest sizes: the first run pays the page faults of its arrays.
        t = _best_time(lambda: solve_mvf_fast(p, n, mu, w, threads=1), repeat if S <= 100_000 else 3)
        tracemalloc.start()
        solve_mvf_fast(p, n, mu, w, threads=1)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        out.append({"steps": int(S), "us_per_step": 1e6 * t / S, "peak_MiB": peak / 2**20})
    return out


def scaling_cups(wrench, cups, repeat):
    """Fast solver, one core: us per step vs K (plate grasps, the box trajectory)."""
    rng = np.random.default_rng(12)
    out = []
    for K in cups:
        p = np.c_[rng.uniform(-0.3, 0.3, K), np.full(K, 0.25), rng.uniform(-0.05, 0.05, K)]
        n = np.tile([0.0, 1.0, 0.0], (K, 1))
        solve_mvf_fast(p, n, 0.6, wrench[:10], threads=1)
        t = _best_time(lambda: solve_mvf_fast(p, n, 0.6, wrench, threads=1), repeat)
        out.append({"cups": int(K), "us_per_step": 1e6 * t / len(wrench)})
    return out


_COLD = (
    "import time; t=time.perf_counter(); "
    "from polypus.bench import scenario_problem; from polypus.mvf.fast import solve_mvf_fast; "
    "p,n,mu,w=scenario_problem('paper-box-mu0.6'); t1=time.perf_counter(); "
    "solve_mvf_fast(p,n,mu,w); t2=time.perf_counter(); print(t1-t, t2-t1)"
)


def cold_start() -> dict:
    """Wall time of a fresh process solving paper-box-mu0.6 [s], with and without numba's cache."""
    def run(env):
        t0 = time.perf_counter()
        out = subprocess.run([sys.executable, "-c", _COLD], env=env, capture_output=True, text=True, check=True)
        total = time.perf_counter() - t0
        setup, solve = map(float, out.stdout.split())
        return {"process_s": total, "import_and_problem_s": setup, "first_solve_s": solve}

    def run_cli(env):
        cmd = [sys.executable, "-m", "polypus.cli", "solve", "paper-box-mu0.6", "--solver", "fast", "--json"]
        t0 = time.perf_counter()
        subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
        return time.perf_counter() - t0

    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=tmp)
        no_cache = run(env)  # empty cache directory: compiles everything
        cached = run(env)  # the cache written by the previous run
        cli_cached = run_cli(env)
    with tempfile.TemporaryDirectory() as tmp:
        cli_no_cache = run_cli(dict(os.environ, NUMBA_CACHE_DIR=tmp))
    return {"no_cache": no_cache, "cached": cached,
            "cli_solve_s": {"no_cache": cli_no_cache, "cached": cli_cached}}


# ----------------------------------------------------------------------------
# Entry points
# ----------------------------------------------------------------------------


def run_benchmark(quick: bool = False, full: bool = False) -> dict:
    """Run the whole benchmark.

    Parameters
    ----------
    quick : bool
        Fewer steps and repetitions (a smoke run, about a minute).
    full : bool
        Also the 1e6-step point of the scaling series.

    Returns
    -------
    dict
        ``{"problems": [...], "scaling_steps": [...], "scaling_cups": [...],
        "trajectory_ms": {...}, "cold_start": {...}, "threads": int}``.
    """
    repeat = 3 if quick else 7
    sub_rebuild, sub_param = (5, 30) if quick else (20, 200)
    box = scenario_problem("paper-box-mu0.6", 0.001)
    sphere = scenario_problem("paper-sphere-4L", 0.001)
    rand = random_problems(seed=2024, n_geoms=12 if quick else 40, steps=20 if quick else 50)
    problems = [
        time_problem("paper-box-mu0.6 (Case I, dt 1 ms)", [box], sub_rebuild, sub_param, repeat),
        time_problem("paper-sphere-4L (12 cups, dt 1 ms)", [sphere], sub_rebuild, sub_param, repeat),
        time_problem("random 6-24 cups", rand, max(1, sub_rebuild // 5), max(2, sub_param // 10), repeat),
    ]
    cold6 = cold_problems(20, 20) if quick else cold_problems()
    cold = time_cold_batched(cold6, max(2, sub_param // 10), repeat)
    kernel = time_trajectory_kernel(box, repeat)
    sizes = [100, 1_000, 10_000, 100_000] + ([1_000_000] if full else [])
    traj = {}
    for label, threads in (("1core", 1), ("all_cores", default_threads())):
        solve_mvf_fast(*box, threads=threads)
        traj[label] = 1e3 * _best_time(lambda t=threads: solve_mvf_fast(*box, threads=t), repeat, SHORT_CALLS_S)
    return {
        "threads": default_threads(),
        "problems": problems,
        "scaling_steps": scaling_steps(*box, sizes[:3] if quick else sizes, repeat),
        "scaling_cups": scaling_cups(box[3], [6, 9, 12, 18, 24], repeat),
        "trajectory_ms": {"steps": int(len(box[3])), **traj},
        "cold_batched": cold,
        "trajectory_kernel": kernel,
        "cold_start": cold_start(),
    }


def target_values(result: dict) -> dict:
    """The measured values that issue 6's targets apply to (keys of :data:`TARGETS`)."""
    by_name = {p["name"].split()[0]: p for p in result["problems"]}
    return {
        "6 cups us/step": by_name["paper-box-mu0.6"]["us_per_step"]["fast_1core"],
        "12 cups us/step": by_name["paper-sphere-4L"]["us_per_step"]["fast_1core"],
        "paper-box-mu0.6 trajectory ms": result["trajectory_ms"]["1core"],
        "cold 6 cups us/problem": result["cold_batched"]["us_per_problem"]["lockstep_end_to_end"],
        "6 cups us/step (issue 13)": by_name["paper-box-mu0.6"]["us_per_step"]["fast_1core"],
    }


def format_table(result: dict) -> str:
    """Human-readable tables of :func:`run_benchmark`'s result."""
    lines = []
    head = f"{'problem':36s} {'K':>5s} {'steps':>6s} " + " ".join(f"{m:>15s}" for m in METHODS) + f" {'max rel diff':>12s}"
    lines += ["us per step (ratio to fast_1core); CVXPY timed on a subset of steps (see 'subset')", head]
    for p in result["problems"]:
        us = p["us_per_step"]
        K = str(p["cups"]) if p["cups"] > 0 else f"{p['cups_range'][0]}-{p['cups_range'][1]}"
        cells = " ".join(f"{us[m]:8.1f} ({us[m] / us['fast_1core']:4.0f}x)" if us[m] / us["fast_1core"] >= 9.5
                         else f"{us[m]:8.2f} ({us[m] / us['fast_1core']:4.2f}x)" for m in METHODS)
        lines.append(f"{p['name']:36s} {K:>5s} {p['steps']:6d} {cells} {p['max_rel_diff']:12.2e}")
        lines.append(f"{'':36s} subset: cvxpy_rebuild {p['subset_steps']['cvxpy_rebuild']} steps, "
                     f"cvxpy_param {p['subset_steps']['cvxpy_param']} steps; feasibility mismatches: "
                     f"{p['feasibility_mismatches']}")
        lines.append(f"{'':36s} warm-path hit rate {100 * p['warm_hit_rate']:.2f} % ({p['ipm_steps']} steps by the "
                     f"IPM); IPM only (warm start off), 1 core: {us['fast_1core_ipm_only']:.2f} us/step")
    lines.append(f"\nthreads for fast_all_cores: {result['threads']}")
    tr = result["trajectory_ms"]
    lines.append(f"whole paper-box-mu0.6 trajectory ({tr['steps']} steps, after warm-up): "
                 f"{tr['1core']:.2f} ms on 1 core, {tr['all_cores']:.2f} ms on all cores")
    cb = result["cold_batched"]
    u = cb["us_per_problem"]
    lines.append(f"\ncold {cb['cups']}-cup steps, {cb['problems']} random unordered problems, 1 core, us per problem "
                 f"(ratio to the lock-step kernel): " + ", ".join(
                     f"{k} {v:.2f} ({v / u['lockstep_kernel']:.2f}x)" for k, v in u.items()))
    lines.append(f"  max rel diff to Clarabel {cb['max_rel_diff']:.1e}, feasibility mismatches "
                 f"{cb['feasibility_mismatches']}, QR fallbacks {cb['qr_fallbacks']}; CVXPY on "
                 f"{cb['subset_cvxpy_param']} problems")
    tk = result["trajectory_kernel"]
    lines.append(f"paper-box-mu0.6 trajectory drivers alone (no Python setup), 1 core: {tk['kernel_us_per_step']:.2f} "
                 f"us/step; steps by continuation {tk['continued']}, warm path {tk['warm']}, IPM {tk['ipm']}")
    lines.append("targets (1 core, end to end incl. Python setup): " + "; ".join(
        f"{k} {v:.2f} <= {TARGETS[k]:g}: {'met' if v <= TARGETS[k] else 'MISSED'}"
        for k, v in target_values(result).items()))
    lines.append("\nscaling with steps (fast, 1 core):   steps   us/step   peak MiB")
    for r in result["scaling_steps"]:
        lines.append(f"{'':38s}{r['steps']:8d} {r['us_per_step']:9.2f} {r['peak_MiB']:10.2f}")
    lines.append("scaling with cups (fast, 1 core):     K   us/step")
    for r in result["scaling_cups"]:
        lines.append(f"{'':38s}{r['cups']:4d} {r['us_per_step']:9.2f}")
    cs = result["cold_start"]
    lines.append("\ncold start, fresh process solving paper-box-mu0.6 (fast):")
    for k in ("no_cache", "cached"):
        c = cs[k]
        lines.append(f"  {k:9s}: process {c['process_s']:.2f} s (import + problem {c['import_and_problem_s']:.2f} s, "
                     f"first solve incl. compile/load {c['first_solve_s']:.2f} s)")
    cli = cs["cli_solve_s"]
    lines.append(f"  `polypus solve paper-box-mu0.6 --solver fast --json`, whole process: "
                 f"{cli['cached']:.2f} s with numba's cache, {cli['no_cache']:.2f} s without")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Command-line entry: ``--quick``, ``--full``, ``--json``, ``--plot PATH``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer steps and repetitions")
    ap.add_argument("--full", action="store_true", help="include the 1e6-step scaling point")
    ap.add_argument("--json", action="store_true", help="print the result as one JSON object")
    ap.add_argument("--plot", metavar="PATH", help="write the scaling plot (PNG) to PATH")
    args = ap.parse_args(argv)
    result = run_benchmark(quick=args.quick, full=args.full)
    if args.plot:
        from .viz.plotting import plot_solver_scaling

        plot_solver_scaling(result, args.plot)
    print(json.dumps(result, indent=1) if args.json else format_table(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
