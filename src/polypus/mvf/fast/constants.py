"""Status codes, tolerances and compile options shared by the fast solver's kernels."""

from __future__ import annotations

import numpy as np

from ...numba_cache import install

# Every kernel module takes its compile options from here, so this runs before
# any kernel is defined: numba's cache then keys the kernels on the content of
# this package's sources, not on their path (:mod:`polypus.numba_cache`).
install()

# Only floating-point contraction (FMA) is allowed: reassociation broke the
# convergence of a prototype on ~2 % of steps. error_model='numpy' turns a
# division by zero into inf/nan instead of an exception.
JIT = dict(cache=True, error_model="numpy", nogil=True, fastmath={"contract"})
#: The kernels that allocate nothing (every one but the drivers, the workspace
#: allocators and the lock-step kernel's outer loops) also compile without the
#: runtime's reference counting. Numba otherwise increments and decrements,
#: atomically, the count of every array a function receives, each NamedTuple
#: workspace member included, on every call: at a dozen calls per interior-point
#: iteration this was a fifth of the QR kernel's time, and in the lock-step
#: kernel (whose calls pass four workspaces of ten arrays or more) a seventh, the
#: two locked instructions the hottest of the whole solve in ``perf``. An
#: allocation in such a kernel is a compile error, never a leak; the arrays live
#: in the caller, which holds its references throughout.
KERNEL = dict(JIT, _nrt=False)

#: Status codes returned by the kernels, and their names in ``MVFSolution.status``
#: (``MAX_ITERATIONS`` is the status; :data:`MAX_ITER` below, the iteration limit).
OPTIMAL, INFEASIBLE, MAX_ITERATIONS, NUMERICAL, OPTIMAL_INACC, INFEAS_INACC, INCONSISTENT, ZERO = range(8)
STATUS_NAMES = np.array(
    [
        "optimal",
        "infeasible",
        "max_iterations",
        "numerical_error",
        "optimal_inaccurate",
        "infeasible_inaccurate",
        "infeasible",  # wrench outside the range of a rank-deficient A
        "optimal",  # zero wrench: Fv = 0 trivially
    ]
)

#: Status of a problem that a Cholesky path hands back to the QR kernel (never in a result).
FALLBACK = -2

#: Interior-point tolerances (on the problem scaled so that ||b|| = 1).
TOL_FEAS = 1e-10
TOL_GAP = 1e-10
TOL_INFEAS = 1e-9
TOL_REDUCED = 1e-6
MAX_ITER = 60
#: Fraction of the step to the cones' boundary that an interior-point iteration takes:
#: ``STEP_MIN + (STEP_MAX - STEP_MIN) a``, ``a`` the predictor's step (at most 1). An adaptive
#: rule like SDPT3's ``0.9 + 0.09 min(alpha_p, alpha_d)`` (Toh, Todd and Tutuncu 1999), with a
#: ceiling nearer 1: a fixed 0.99 caps the fall of the complementarity at 100x an iteration where
#: the step is held by the boundary, and a fixed 0.995 or 0.999 left more problems stuck near it.
STEP_MIN = 0.9
STEP_MAX = 0.999999
#: Mehrotra's centring ``sigma = (1 - a)^CENTRING_POWER``, ``a`` the predictor's step. With the step
#: rule above, the square took 7.33 iterations a problem on the cold 6-cup set, the usual cube 7.53
#: and the power 1.5 7.45 (8.74, 8.82 and 8.82 on the 10^4-problem agreement set).
CENTRING_POWER = 2
#: Iterative refinement of each Newton direction: at most this many steps,
#: until the KKT residual is below this fraction of the right-hand side.
MAX_REFINE = 2
REFINE_RTOL = 1e-11
#: A Cholesky pivot below this fraction of its diagonal entry fails the factorisation: the lock-step
#: kernel's lane, or the single-problem kernel's Cholesky path (the QR kernel then redoes the problem).
CHOL_RTOL = 1e-13
#: Relative singular-value threshold under which a row of A is redundant.
RANK_RTOL = 1e-10
#: Relative residual of the wrench outside range(A) that makes a step infeasible.
CONSISTENCY_RTOL = 1e-9
