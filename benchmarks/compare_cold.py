"""Cold 6-cup steps (or a trajectory's) of two source trees, timed in alternation (for a machine whose speed drifts).

    python benchmarks/compare_cold.py OLD_SRC NEW_SRC [--rounds 40] [--geoms 100] [--steps 50]
    python benchmarks/compare_cold.py OLD_SRC NEW_SRC --trajectory [--rounds 40]

``OLD_SRC`` and ``NEW_SRC`` are ``src`` folders (for instance of ``git worktree add /tmp/old <commit>``).
One process per tree loads ``bench_solver.py``'s random 6-cup set (100 grasps x 50 steps, the full
benchmark's), compiles or loads its kernels and warms up; then the two are asked in turn, round after
round, for one timing each: the lock-step kernel alone (``run_kernels(..., warm=False)``) and end to
end (``solve_mvf_fast_many(..., warm=False)``), one core. Each round's ratio compares two runs a few
tens of milliseconds apart, so a slow minute of the machine slows both; the median ratio over the
rounds is the comparison, the best times are the speeds. Both processes run on one core (``--cpu``):
on two cores of a shared host, one tree could sit on the slower core for the whole comparison (an
earlier comparison's ratio was 0.66-0.85x in one order of the trees and the reverse in the other).

With ``--trajectory`` the two trees solve ``paper-box-mu0.6`` instead (issue 13's trajectory target),
with its warm starts: the drivers alone (``run_kernels(..., warm=True)``) and ``solve_mvf_fast``, per
step, each timing the best of 5 calls (one call is half a millisecond).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import numpy as np


def child(n_geoms: int, steps: int, seed: int) -> None:
    """Serve timings on stdin/stdout: one line in, ``kernel_us end_to_end_us`` per problem out.

    Runs in the tree under test, so it uses only what older trees have too (``random_problems``).
    """
    from polypus.bench import _batched, random_problems
    from polypus.mvf.fast.api import run_kernels, solve_mvf_fast_many

    groups = random_problems(seed=seed, n_geoms=n_geoms, steps=steps, cups=6)
    _, batch = _batched(groups)
    p, n, mu = (np.stack([g[i] for g in groups]) for i in range(3))
    w = np.stack([g[3] for g in groups])
    N = len(batch.geo)
    run_kernels(batch, 1, False)
    solve_mvf_fast_many(p, n, mu, w, threads=1, warm=False)
    print("ready", flush=True)
    for _ in sys.stdin:
        t0 = time.perf_counter()
        run_kernels(batch, 1, False)
        kernel = time.perf_counter() - t0
        t0 = time.perf_counter()
        solve_mvf_fast_many(p, n, mu, w, threads=1, warm=False)
        total = time.perf_counter() - t0
        print(f"{1e6 * kernel / N:.4f} {1e6 * total / N:.4f}", flush=True)


def trajectory_child() -> None:
    """:func:`child` for ``paper-box-mu0.6`` with warm starts (``scenario_problem``: older trees have it too)."""
    from polypus.bench import _batched, scenario_problem
    from polypus.mvf.fast.api import run_kernels, solve_mvf_fast

    problem = scenario_problem("paper-box-mu0.6")
    _, batch = _batched([problem])
    S = len(problem[3])
    run_kernels(batch, 1, True)
    solve_mvf_fast(*problem, threads=1)
    print("ready", flush=True)
    for _ in sys.stdin:
        kernel = total = np.inf
        for _ in range(5):
            t0 = time.perf_counter()
            run_kernels(batch, 1, True)
            kernel = min(kernel, time.perf_counter() - t0)
            t0 = time.perf_counter()
            solve_mvf_fast(*problem, threads=1)
            total = min(total, time.perf_counter() - t0)
        print(f"{1e6 * kernel / S:.4f} {1e6 * total / S:.4f}", flush=True)


def main() -> None:
    if sys.argv[1:2] == ["--child"]:  # python compare_cold.py --child GEOMS STEPS SEED, in the tree under test
        child(*(int(v) for v in sys.argv[2:5]))
        return
    if sys.argv[1:2] == ["--trajectory-child"]:
        trajectory_child()
        return
    from polypus.bench import COLD_GRASPS, COLD_SEED, COLD_STEPS  # the parent's polypus: the set's definition

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old_src")
    ap.add_argument("new_src")
    ap.add_argument("--rounds", type=int, default=40)
    ap.add_argument("--geoms", type=int, default=COLD_GRASPS)
    ap.add_argument("--steps", type=int, default=COLD_STEPS)
    ap.add_argument("--trajectory", action="store_true", help="paper-box-mu0.6 with warm starts instead")
    ap.add_argument("--cpu", type=int, default=None, help="the core both processes run on (default: the first)")
    args = ap.parse_args()
    for src in (args.old_src, args.new_src):
        if not os.path.isdir(os.path.join(src, "polypus")):
            ap.error(f"{src}: no polypus package in this folder (give a tree's src folder)")
    # Both processes on one core (why: the module's docstring).
    cpu = min(os.sched_getaffinity(0)) if args.cpu is None else args.cpu

    def pin() -> None:
        os.sched_setaffinity(0, {cpu})

    procs = []
    for src in (args.old_src, args.new_src):
        print(f"loading {src} (compiles its kernels if they are not cached: about a minute)", file=sys.stderr)
        role = ["--trajectory-child"] if args.trajectory else ["--child", str(args.geoms), str(args.steps), str(COLD_SEED)]
        proc = subprocess.Popen([sys.executable, __file__, *role],
                                stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                text=True, env=dict(os.environ, PYTHONPATH=src), preexec_fn=pin)
        if proc.stdout.readline().strip() != "ready":
            sys.exit(f"{src}: the timing process failed to start")
        procs.append(proc)
    times = np.zeros((2, args.rounds, 2))
    for r in range(args.rounds):
        for i in (0, 1) if r % 2 == 0 else (1, 0):  # alternate who goes first
            procs[i].stdin.write("go\n")
            procs[i].stdin.flush()
            times[i, r] = [float(v) for v in procs[i].stdout.readline().split()]
    for proc in procs:
        proc.stdin.close()
        proc.wait()
    if args.trajectory:
        print(f"paper-box-mu0.6 with warm starts, 1 core, us per step, {args.rounds} rounds")
        inner, digits = "drivers", 3
    else:
        print(f"cold 6-cup steps, {args.geoms * args.steps} problems, 1 core, us per problem, {args.rounds} rounds")
        inner, digits = "kernel", 2
    for name, t in zip(("old", "new"), times):
        print(f"  {name}: {inner} best {t[:, 0].min():.{digits}f} median {np.median(t[:, 0]):.{digits}f} | "
              f"end to end best {t[:, 1].min():.{digits}f} median {np.median(t[:, 1]):.{digits}f}")
    ratio = times[1] / times[0]
    print(f"  new / old, median over rounds: {inner} {np.median(ratio[:, 0]):.3f}x, "
          f"end to end {np.median(ratio[:, 1]):.3f}x")


if __name__ == "__main__":
    main()
