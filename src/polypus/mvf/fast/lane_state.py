"""Named workspaces of the lock-step interior-point method (lane index last)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

#: Problems advanced together. The lane loops have this constant trip count,
#: large enough that the compiler vectorises them instead of unrolling them
#: and that each loop's set-up (the overlap tests between its arrays) is paid
#: for many lanes. Once every lane loop was vectorised, 64 lanes took 0.92x
#: the time of 32 on the cold 6-cup set and 128 lanes no less than 32 (paired
#: rounds on ``benchmarks/bench_solver.py``'s set, as ``benchmarks/compare_cold.py``
#: times them); 16 were slower.
LANES = 64
#: Index type of the flat lane arrays. Entry ``(row, l)`` of a block of
#: ``LANES`` problems is ``x[U(row * LANES + l)]``: with the lane stride a
#: compile-time constant and an unsigned index (numba adds no negative-index
#: wrap-around select), every address in a lane loop is an affine function of
#: ``l`` a constant distance from the loop's other accesses to the same array,
#: so LLVM's loop vectoriser can prove the accesses independent (a few runtime
#: checks between arrays) and runs the loop 4 lanes per AVX2 instruction.
U = np.uint64


class Lanes(NamedTuple):
    """The problems in the lanes and the interior-point iterate."""

    A: np.ndarray  # (n, 6, L) reduced equilibrium matrix, flat (column-major rows)
    b: np.ndarray  # (6, L) normalised reduced wrench
    pad: np.ndarray  # (6, L) 1 on the rows beyond the lane's rank (identity there)
    x: np.ndarray  # (n, L) primal
    s: np.ndarray  # (n, L) dual slack
    y: np.ndarray  # (6, L) dual
    tau: np.ndarray  # (L,) homogenising variables
    kap: np.ndarray  # (L,)
    problem: np.ndarray  # (L,) index of the problem in each lane, -1 when idle
    iters: np.ndarray  # (L,) iterations so far


class Scaling(NamedTuple):
    """Nesterov-Todd scaling and the factorised normal matrix of every lane."""

    v: np.ndarray  # (K, 3, L) square root of the scaling point, W_k = e_k (2 v v^T - J)
    e: np.ndarray  # (K + 1, L) scale factors (index 0: the Fv >= 0 block)
    ei: np.ndarray  # (K + 1, L) their reciprocals (the kernels multiply, never divide, by e)
    lam: np.ndarray  # (n, L) scaled point W x = W^-1 s
    lb: np.ndarray  # (n, L) lam / sqrt(det lam) per cone (the Fv block unused)
    lni: np.ndarray  # (K + 1, L) 1 / sqrt(det lam) per cone (index 0: 1 / lam_0)
    lc: np.ndarray  # (K, L) 1 / (lb_0 + 1) per cone
    B: np.ndarray  # (n, 6, L) W^-1 A^T, flat like A
    L: np.ndarray  # (6, 6, L) Cholesky factor of B B^T (+ pad), 1 / L_ii on the diagonal
    ok: np.ndarray  # (L,) bool: scaling and factorisation succeeded


class Residuals(NamedTuple):
    """Residuals of the embedding and the scalars of the termination tests."""

    rp: np.ndarray  # (6, L) A x - b tau
    rd: np.ndarray  # (n, L) A^T y + s - c tau
    rg: np.ndarray  # (L,) c^T x - b^T y + kappa
    mu: np.ndarray  # (L,) complementarity
    pres: np.ndarray  # (L,) max |rp|
    dres: np.ndarray  # (L,) max |rd|
    cert: np.ndarray  # (L,) max |rd_j| over j > 0 (the infeasibility certificate's residual, with rd_0 + tau)
    by: np.ndarray  # (L,) b^T y
    xnorm: np.ndarray  # (L,) max |x|
    code: np.ndarray  # (L,) termination test: a status code, -1 to go on


class Direction(NamedTuple):
    """A Newton direction of the embedding."""

    dx: np.ndarray  # (n, L)
    dy: np.ndarray  # (6, L)
    dtau: np.ndarray  # (L,)


class Work(NamedTuple):
    """Scratch vectors of one iteration."""

    r1: np.ndarray  # (n, L) right-hand sides of the reduced KKT system
    r2: np.ndarray  # (6, L)
    r3: np.ndarray  # (L,)
    g: np.ndarray  # (n, L) W^-1 r1
    gc: np.ndarray  # (n, L) W^-1 c of the dtau column (1 / e_0 on the Fv entry, zero on the cones)
    q: np.ndarray  # (n, L) complementarity right-hand side, lam \ rc
    Wdx: np.ndarray  # (n, L) W dx of the last direction (the affine one in the corrector's right-hand side)
    Wids: np.ndarray  # (n, L) W^-1 ds = q - W dx
    ds: np.ndarray  # (n, L) slack direction
    dkap: np.ndarray  # (L,)
    rk: np.ndarray  # (L,) kappa-tau complementarity right-hand side
    eta: np.ndarray  # (L,) 1 (predictor) or 1 - sigma (corrector)
    sigma: np.ndarray  # (L,) centring
    fraction: np.ndarray  # (L,) fraction of the step to the cones' boundary taken (from the predictor's step)
    den: np.ndarray  # (L,) Schur complement of the dtau column
    kt: np.ndarray  # (L,) kappa / tau
    step: np.ndarray  # (L,) step length


def lane_workspace(K: int) -> tuple:
    """Allocate the lanes, scaling, residuals, two directions and scratch vectors for ``K`` cups.

    Every array is flat: entry ``(row, l)`` of a ``(rows, L)`` block is at
    ``row * LANES + l`` (see :data:`U`); ``A`` and ``B`` hold their columns as
    rows, ``(j * 6 + r) * LANES + l`` for entry ``(r, j)``.
    """
    n = 1 + 3 * K
    L = LANES
    f = lambda *shape: np.zeros(math.prod(shape))  # noqa: E731  (math.prod: np.prod costs 4 us a call)
    o = lambda *shape: _ones(math.prod(shape))  # noqa: E731
    lanes = Lanes(f(n, 6, L), f(6, L), o(6, L), o(n, L), o(n, L), f(6, L),
                  o(L), o(L), np.full(L, -1, dtype=np.int64), np.zeros(L, dtype=np.int64))
    sc = Scaling(o(max(K, 1), 3, L), o(K + 1, L), o(K + 1, L), o(n, L), o(n, L), o(K + 1, L), o(max(K, 1), L),
                 f(n, 6, L), f(6, 6, L), np.ones(L, dtype=np.bool_))
    res = Residuals(f(6, L), f(n, L), f(L), f(L), f(L), f(L), f(L), f(L), f(L), np.full(L, -1, dtype=np.int64))
    dirs = tuple(Direction(f(n, L), f(6, L), f(L)) for _ in range(2))  # the dtau column, the step
    wk = Work(f(n, L), f(6, L), f(L), f(n, L), f(n, L), f(n, L), f(n, L), f(n, L), f(n, L), f(L), f(L), o(L), f(L),
              f(L), o(L), f(L), f(L))
    return lanes, sc, res, dirs, wk


def _ones(size: int) -> np.ndarray:
    """``np.ones(size)`` in a third of its time (``np.ones`` fills through ``np.copyto``, 2.8 us a call)."""
    a = np.empty(size)
    a.fill(1.0)
    return a
