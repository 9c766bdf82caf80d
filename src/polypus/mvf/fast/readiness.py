"""Whether the fast solver's kernels are compiled on this machine, and compiling them ahead of a job.

The first call of each kernel in a process either loads its machine code from
numba's cache (:mod:`polypus.numba_cache`; well under a second) or compiles it
(on this project's 2-core machine, by how busy its host is: 58-80 processor-seconds
for the trajectory path, 100-120 for every path). :func:`kernels_compiled` tells which one the next
trajectory solve will do, so that a small job can choose Clarabel instead of
paying the compile (:func:`polypus.mvf.registry.solver_for_job`), and
:func:`compile_kernels` compiles every path at a time of the user's choosing
(``polypus cache --compile``).
"""

from __future__ import annotations

import time

import numpy as np

from ... import numba_cache
from .api import solve_mvf_fast, solve_mvf_fast_many
from .drivers import solve_chunk
from .lockstep import solve_cold
from .reduction import reduce_grasps
from .scaling import normalise_wrenches, unscale_forces

#: The kernels a trajectory solve (:func:`.api.solve_mvf_fast`) calls from Python.
TRAJECTORY_KERNELS = (reduce_grasps, normalise_wrenches, solve_chunk, unscale_forces)
#: Those of a batch solved cold (no warm start: a grasp search's screening).
COLD_KERNELS = (reduce_grasps, normalise_wrenches, solve_cold, unscale_forces)


def kernels_compiled(cold: bool = False) -> bool:
    """Whether the trajectory kernels (``cold``: the cold batch's) would load from the cache, not compile."""
    return all(numba_cache.compiled_here(k) for k in (COLD_KERNELS if cold else TRAJECTORY_KERNELS))


def _small_problem() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Six coplanar cups holding a 1 kg part at rest and accelerated upwards (a few steps)."""
    x = np.linspace(-0.25, 0.25, 6)
    p_G = np.column_stack([x, np.full(6, 0.25), np.zeros(6)])
    n_G = np.tile([0.0, 1.0, 0.0], (6, 1))
    wrench = np.zeros((8, 6))
    wrench[:, 1] = 9.81 * (1.0 + np.linspace(0.0, 1.0, 8))
    return p_G, n_G, wrench


def compile_kernels() -> float:
    """Compile (or load) the kernels of every fast path: along a trajectory, and cold in lock-step.

    Returns the seconds it took. Both solves are checked: a kernel that
    compiles but does not solve the small problem is an error, not a warm cache.
    """
    t0 = time.perf_counter()
    p_G, n_G, wrench = _small_problem()
    along = solve_mvf_fast(p_G, n_G, 0.5, wrench, threads=1)
    cold = solve_mvf_fast_many(p_G[None], n_G[None], 0.5, [wrench], threads=1, warm=False)[0]
    for name, sol in (("trajectory", along), ("cold", cold)):
        if not np.all(sol.feasible):
            raise RuntimeError(f"the fast solver's {name} kernels compiled but did not solve the check problem")
    return time.perf_counter() - t0
