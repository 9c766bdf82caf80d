"""One entry point to every MVF solver, and one meaning of ``"auto"``.

Solvers (all with the same semantics, :class:`~polypus.mvf.problem.MVFSolution` per step):

* ``"reference"`` -- CVXPY with Clarabel (:mod:`.reference`): slow and plain;
* ``"clarabel"`` -- Clarabel called directly (:mod:`.clarabel`);
* ``"fast"`` -- the compiled, batched, certified interior-point method (:mod:`.fast`);
* ``"auto"`` -- ``"fast"`` where it imports (numba present), else ``"clarabel"``;
  for a job whose size is known, :func:`solver_for_job` takes ``"clarabel"``
  also where the fast kernels are not compiled on this machine and the job is
  too small to earn their compile back.

The solvers above are the paper's (rigid) contact model. A ``contact`` other than
that model (:class:`~polypus.contact.ContactSettings`) is solved by
:func:`polypus.contact.solve_contact` whatever the solver name.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from .. import numba_cache
from ..contact import ContactSettings, solve_contact
from ..defaults import AUTO_COMPILE_MIN_STEPS, DEFAULT_SOLVER
from ..exceptions import CannotHoldError, InputError
from .problem import MVFSolution

#: Names a caller may pass (``"auto"`` included).
SOLVER_NAMES = ("auto", "fast", "clarabel", "reference")
#: The fast solver's package (its kernels' cache directory is keyed on these sources).
FAST_PACKAGE = Path(__file__).resolve().parent / "fast"


def fast_installed() -> bool:
    """Whether numba, the fast solver's one extra dependency, is installed (looked up, not imported: its
    import takes over a second)."""
    return importlib.util.find_spec("numba") is not None


def _fast_module():
    """The fast solver's package, or None where it cannot be imported (no numba)."""
    try:
        from . import fast
    except ImportError:
        return None
    return fast


def resolve_solver(name: str = DEFAULT_SOLVER) -> str:
    """The concrete solver a name stands for: ``"auto"`` -> ``"fast"`` where available, else ``"clarabel"``.

    Raises
    ------
    InputError
        For an unknown name, or ``"fast"`` where it cannot be imported.
    """
    if name not in SOLVER_NAMES:
        raise InputError(f"solver must be one of {', '.join(SOLVER_NAMES)}, got {name!r}")
    if name == "auto":
        return "fast" if _fast_module() is not None else "clarabel"
    if name == "fast" and _fast_module() is None:
        raise InputError("solver: 'fast' is not available here (numba does not import); use 'clarabel'")
    return name


def solver_for_job(name: str, steps: int) -> str:
    """The concrete solver for a job of ``steps`` MVF steps: :func:`resolve_solver`, with one more rule for "auto".

    Where the fast solver's trajectory kernels are not compiled on this machine
    (:func:`polypus.mvf.fast.readiness.kernels_compiled`), compiling them
    costs about as much as :data:`~polypus.defaults.AUTO_COMPILE_MIN_STEPS`
    steps of Clarabel; a smaller job takes Clarabel (certified the same way,
    within its 1e-8 tolerances of the fast solver's answers) and leaves the
    kernels uncompiled. A named solver is never changed. Where no kernel of these sources is cached
    at all (:func:`polypus.numba_cache.may_hold_kernels`: a fresh machine), the small job's answer
    is Clarabel without importing numba.
    """
    if name != "auto" or steps >= AUTO_COMPILE_MIN_STEPS:
        return resolve_solver(name)
    # A small "auto" job: the fast solver only where its kernels are compiled here (first, without numba).
    if not numba_cache.may_hold_kernels(FAST_PACKAGE) or resolve_solver(name) != "fast":
        return "clarabel"
    from .fast.readiness import kernels_compiled

    return "fast" if kernels_compiled() else "clarabel"


def _solver(name: str) -> Callable[..., MVFSolution]:
    name = resolve_solver(name)
    if name == "fast":
        return _fast_module().solve_mvf_fast
    if name == "clarabel":
        from .clarabel import solve_mvf_clarabel

        return solve_mvf_clarabel
    from .reference import solve_mvf_reference

    return solve_mvf_reference


def check_mu(mu: float) -> float:
    """The friction coefficient if it is finite and > 0, else an :class:`InputError`."""
    if not (np.isfinite(mu) and mu > 0):
        raise InputError(f"mu must be > 0, got {mu}")
    return float(mu)


def solve_mvf(
    p_G: np.ndarray,
    n_G: np.ndarray,
    mu: float,
    wrench: np.ndarray,
    solver: str = DEFAULT_SOLVER,
    contact: ContactSettings | None = None,
) -> MVFSolution:
    """Solve the MVF program at every step with the named solver.

    Parameters
    ----------
    p_G, n_G : (K, 3) arrays
        Contact points [m] and outward unit normals of the active cups, object frame.
    mu : float
        Coulomb friction coefficient [-], > 0.
    wrench : (S, 6) array
        Required wrench per step [N, N m] (:func:`~polypus.mvf.problem.required_wrench`).
    solver : {"auto", "fast", "clarabel", "reference"}
        Solver of the paper's model.
    contact : ContactSettings, optional
        Contact model; None or the paper's rigid model without options: the named solver.

    Raises
    ------
    CannotHoldError
        Where there is no active cup.
    """
    check_mu(mu)
    if np.size(p_G) == 0:
        raise CannotHoldError("no active cup: the grasp cannot hold anything")
    if contact is not None and not contact.same_as_paper_model(n_G):
        resolve_solver(solver)  # an unknown solver name is still an error
        return solve_contact(p_G, n_G, mu, wrench, contact)
    return _solver(solver)(p_G, n_G, mu, wrench)


def solve_mvf_many(
    p_G: Sequence[np.ndarray],
    n_G: Sequence[np.ndarray],
    mu: float,
    wrench: np.ndarray,
    solver: str = DEFAULT_SOLVER,
    contact: ContactSettings | None = None,
) -> list[MVFSolution]:
    """MVF along one trajectory for many grasps (the fast solver batches those of equal cup count).

    Parameters
    ----------
    p_G, n_G : sequences of (K_i, 3) arrays
        Active contact points [m] and normals of each grasp.
    mu : float
    wrench : (S, 6) array
        The same required wrench for every grasp [N, N m].
    solver : str
    contact : ContactSettings, optional
        Contact model (see :func:`solve_mvf`); other than the paper's, one grasp at a time.
    """
    check_mu(mu)
    name = resolve_solver(solver)
    if name != "fast" or (contact is not None and not all(contact.same_as_paper_model(n) for n in n_G)):
        return [solve_mvf(p, n, mu, wrench, name, contact) for p, n in zip(p_G, n_G)]
    if any(np.size(p) == 0 for p in p_G):
        raise CannotHoldError("no active cup: the grasp cannot hold anything")
    batch = _fast_module().solve_mvf_fast_many
    out: list[MVFSolution | None] = [None] * len(p_G)
    by_cups: dict[int, list[int]] = {}
    for i, p in enumerate(p_G):
        by_cups.setdefault(len(p), []).append(i)
    for idx in by_cups.values():
        sols = batch(np.stack([p_G[i] for i in idx]), np.stack([n_G[i] for i in idx]), mu, [wrench] * len(idx))
        for i, s in zip(idx, sols):
            out[i] = s
    return out
