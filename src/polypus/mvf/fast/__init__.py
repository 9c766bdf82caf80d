"""The fast batched solver for the minimum-vacuum-force (MVF) cone program.

The program of :mod:`polypus.mvf` is, per time step, a tiny conic program in
standard form: ``1 + 3K`` unknowns, at most 6 equality rows, one
non-negative variable and ``K`` three-dimensional second-order cones. Only
the right-hand side (the required wrench) changes along a trajectory. This
module exploits that:

* the geometry is preprocessed once (NumPy): friction is folded into the
  columns so that every cup is a standard Lorentz cone, redundant equality
  rows (collinear cups) are projected out with an SVD, and the
  initial points of the interior-point method are precomputed;
* every step is solved by a primal-dual interior-point method on the
  homogeneous self-dual embedding (Mehrotra predictor-corrector, Nesterov-
  Todd scaling), compiled with numba. The Newton systems are solved through
  the Cholesky factor of the normal matrix ``A W^{-2} A^T`` (6 x 6), unrefined
  -- for a step of a trajectory in the single-problem kernel (:mod:`.ipm`),
  for unordered steps in the lock-step kernel (:mod:`.lockstep`), many
  problems at once -- and a problem that path cannot finish is solved again
  through a Householder QR of ``W^{-1} A^T`` (n x rank(A), rank <= 6), with
  iterative refinement on the full reduced KKT system;
* the steps are split into contiguous chunks solved in parallel (threads of
  :mod:`.pool`, the kernels release the GIL), one workspace per chunk, no allocation per step;
* infeasibility is detected by a wrench outside the range of a
  rank-deficient ``A`` and, as a safety net, by the embedding (a Farkas
  certificate ``b^T y > 0``, ``-A^T y`` in the cone). For this program the
  first test is in fact exhaustive: a certificate needs a twist with zero
  velocity at every contact point, i.e. collinear cups (or one cup);
* along a trajectory, each step first tries a CERTIFIED warm start: an
  active-set Newton method in the dual (m <= 6 unknowns; the previous step's
  cup states -- detached, sticking, sliding -- fixed), with the forces as its
  multipliers, and, where the active rows alone do not pin the dual, Newton
  on the whole active-set KKT system. The candidate is accepted only if it
  passes the interior-point method's own optimality tests (primal residual,
  both points in the cones, duality gap); otherwise the step is solved by the
  interior-point method, which also re-seeds the active set. On the built-in
  trajectories 98-99.9 % of the steps take the warm path;
* every step's status is checked; the rare step that neither converges nor
  yields a certificate is re-solved with Clarabel (its status says so).

Standard form used internally (unknowns ``z = [Fv, mu Fn_1, tu_1, tv_1, ...]``)::

    minimise z_0  s.t.  A_r z = b_r,  z_0 >= 0,  (z_{3k+1}, z_{3k+2}, z_{3k+3}) in L3.
"""

from .api import default_threads, fast_path_stats, solve_mvf_fast, solve_mvf_fast_many, solve_standard_form
from .geometry import ReducedGeometry, reduce_geometry

__all__ = ["ReducedGeometry", "default_threads", "fast_path_stats", "reduce_geometry", "solve_mvf_fast",
           "solve_mvf_fast_many", "solve_standard_form"]
