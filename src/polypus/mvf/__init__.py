"""The minimum-vacuum-force (MVF) cone program and its solvers.

* :mod:`~polypus.mvf.problem` -- the required wrench, the equilibrium matrix, the result record;
* :mod:`~polypus.mvf.registry` -- :func:`solve_mvf` with a solver by name, one meaning of "auto";
* :mod:`~polypus.mvf.reference`, :mod:`~polypus.mvf.clarabel`, :mod:`~polypus.mvf.fast` -- the backends.
"""

from .problem import (MVFSolution, classify_contacts, conditioning, equilibrium_matrix, peak_step,
                      required_wrench, tangent_basis)
from .registry import SOLVER_NAMES, check_mu, resolve_solver, solve_mvf, solve_mvf_many, solver_for_job

__all__ = ["MVFSolution", "SOLVER_NAMES", "check_mu", "classify_contacts", "conditioning", "equilibrium_matrix",
           "peak_step", "required_wrench", "resolve_solver", "solve_mvf", "solve_mvf_many",
           "solver_for_job", "tangent_basis"]
