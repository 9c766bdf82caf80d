"""Worst-case peak MVF over uncertain friction, mass and centre-of-mass position.

Format
------
A scenario file becomes uncertain by giving ranges ``[low, high]`` in place of
values, plus an optional ``[uncertainty]`` table; the scenario schema itself
is unchanged (the ranges are taken out here and every concrete case is
validated with :func:`polypus.scenario.parse_scenario`)::

    mu = [0.4, 0.6]                 # Coulomb friction, a range
    [body]
    mass_kg = [4.5, 5.5]            # a range
    [uncertainty]
    com_offset_mm = [[-10, 10], [-5, 5], [0, 0]]   # box of the CoM offset, object frame x, y, z
    com_grid = 3                    # points per axis checked between the corners (>= 2)
    refine = true                   # local search from the worst grid point

Model
-----
* Friction: a larger ``mu`` widens every friction cone, so the MVF can only
  fall: the worst case is ``mu = low`` (exact).
* Mass: the body is homogeneous, so its inertia scales with its mass and the
  whole required wrench with it; the MVF is positively homogeneous in the
  wrench, so it is linear in the mass: the worst case is ``mass = high`` (exact).
* CoM offset ``delta`` (object frame, from the geometric centre of mass): the
  true centre of mass G' = G + delta. Relative to G' every cup point becomes
  ``p_G - delta`` and every fixed world point of the motion (the pivot, the
  points of a path's rotation axes) ``point - delta`` (the geometry, gripper
  and robot motion stay where they are); the inertia about G' is taken as the
  homogeneous body's inertia about G (the parallel-axis term ``m |delta|^2``
  is neglected: 0.2 % of the box's I_zz for 10 mm). The peak is not convex
  in ``delta``, so the box's corners and a ``com_grid``-per-axis grid are
  solved and, with ``refine``, a bounded local search starts from the worst
  point found; the result says whether the worst offset is a corner.
"""

from __future__ import annotations

import copy
import itertools
import math
from dataclasses import dataclass

import numpy as np

from ..defaults import DEFAULT_SOLVER, MM
from ..exceptions import InputError
from ..gripper.closure import Grasp
from ..mvf.registry import solve_mvf
from ..pipeline import check_active, prepare
from ..scenario.build import build_body, build_contact, build_grasp, build_gripper
from ..scenario.files import inline_path_source, parse_scenario, read_scenario_toml
from ..scenario.schema import Scenario

_UNCERTAINTY_KEYS = {"com_offset_mm", "com_grid", "refine"}


@dataclass(frozen=True)
class UncertainInputs:
    """Ranges of the uncertain inputs and the scenario data without them.

    Attributes
    ----------
    data : dict
        Raw scenario data, ranges replaced by their midpoints, no ``[uncertainty]``.
    source : str
    mu : (float, float)
    mass_kg : (float, float)
    com_offset_m : (3, 2) array
        Low and high CoM offset per object-frame axis [m].
    com_grid : int
    refine : bool
    """

    data: dict
    source: str
    mu: tuple[float, float]
    mass_kg: tuple[float, float]
    com_offset_m: np.ndarray
    com_grid: int = 3
    refine: bool = True


def _range(value, field: str, source: str) -> tuple[float, float]:
    """A ``[low, high]`` range (a plain number is a range of one point)."""
    if isinstance(value, bool):
        raise InputError(f"{source}: {field}: must be a number or a range [low, high], got {value!r}")
    if isinstance(value, (int, float)):
        return float(value), float(value)
    if not (isinstance(value, list) and len(value) == 2
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)):
        raise InputError(f"{source}: {field}: must be a number or a range [low, high] of two numbers, "
                            f"got {value!r}")
    low, high = float(value[0]), float(value[1])
    if not (math.isfinite(low) and math.isfinite(high)):
        raise InputError(f"{source}: {field}: range bounds must be finite, got {value!r}")
    if low > high:
        raise InputError(f"{source}: {field}: empty range [{low}, {high}] (low must be <= high)")
    return low, high


def split_uncertain(data: dict, source: str = "scenario") -> UncertainInputs:
    """Take the ranges out of raw scenario data (see the module docstring).

    Raises
    ------
    InputError
        On a malformed or empty range, an unknown ``[uncertainty]`` key, or a
        scenario that is invalid at the ranges' bounds.
    """
    data = copy.deepcopy(data)
    unc = data.pop("uncertainty", {})
    if not isinstance(unc, dict):
        raise InputError(f"{source}: uncertainty: must be a table")
    bad = set(unc) - _UNCERTAINTY_KEYS
    if bad:
        raise InputError(f"{source}: uncertainty: unknown key(s) {sorted(bad)} (misspelled?); "
                            f"allowed: {', '.join(sorted(_UNCERTAINTY_KEYS))}")
    mu = _range(data.get("mu"), "mu", source) if "mu" in data else None
    body = data.get("body", {})
    mass = _range(body.get("mass_kg"), "body.mass_kg", source) if isinstance(body, dict) and "mass_kg" in body else None
    box = unc.get("com_offset_mm", [[0, 0], [0, 0], [0, 0]])
    if not (isinstance(box, list) and len(box) == 3):
        raise InputError(f"{source}: uncertainty.com_offset_mm: must be three ranges [[xlo, xhi], [ylo, yhi], "
                            f"[zlo, zhi]] [mm], got {box!r}")
    com = np.array([_range(r, f"uncertainty.com_offset_mm[{i}]", source) for i, r in enumerate(box)]) * MM
    grid = unc.get("com_grid", 3)
    if isinstance(grid, bool) or not isinstance(grid, int) or not 2 <= grid <= 9:
        raise InputError(f"{source}: uncertainty.com_grid: must be an integer in [2, 9], got {grid!r}")
    refine = unc.get("refine", True)
    if not isinstance(refine, bool):
        raise InputError(f"{source}: uncertainty.refine: must be true or false, got {refine!r}")
    if mu is not None:
        data["mu"] = 0.5 * (mu[0] + mu[1])
    if mass is not None:
        data["body"]["mass_kg"] = 0.5 * (mass[0] + mass[1])
    base = parse_scenario(data, source)  # validates everything else, and the midpoints
    mu = mu or (base.mu, base.mu)
    mass = mass or (base.body.mass_kg, base.body.mass_kg)
    inputs = UncertainInputs(data, source, mu, mass, com, grid, refine)
    for m_u, m_m in ((mu[0], mass[0]), (mu[1], mass[1])):  # the bounds must be valid scenarios too
        concrete_scenario(inputs, m_u, m_m, np.zeros(3))
    return inputs


def _shift_fixed_points(motion, offset_mm: np.ndarray):
    """Subtract ``offset_mm`` from every fixed point of a motion table (recursively).

    The world frame is the object frame at the start, with its origin at G: when G
    moves by ``offset`` in the object, every world point (the pivot C, the points of
    path rotation axes) moves by ``-offset`` relative to it. Vectors do not change.
    """
    if isinstance(motion, dict):
        return {k: (list(np.asarray(v, float) - offset_mm) if k.endswith(("pivot_mm", "point_mm"))
                    else _shift_fixed_points(v, offset_mm))
                for k, v in motion.items()}
    if isinstance(motion, list):
        return [_shift_fixed_points(v, offset_mm) for v in motion]
    return motion


def concrete_scenario(inputs: UncertainInputs, mu: float, mass_kg: float, com_offset_m: np.ndarray) -> Scenario:
    """The validated scenario at one point of the ranges (fixed points shifted by the CoM offset)."""
    data = copy.deepcopy(inputs.data)
    data["mu"] = float(mu)
    data["body"]["mass_kg"] = float(mass_kg)
    offset_mm = np.asarray(com_offset_m, float) / MM
    if isinstance(data.get("motion"), dict) and np.any(offset_mm != 0):
        if data["motion"].get("type") == "trajectory":
            raise InputError("uncertainty.com_offset_mm: not supported with motion.type = 'trajectory' "
                                "(the sampled poses are those of the nominal centre of mass)")
        data["motion"] = _shift_fixed_points(inline_path_source(data["motion"]), offset_mm)
    label = f"{inputs.source} (mu = {mu:g}, mass_kg = {mass_kg:g}, com_offset_mm = {np.round(np.asarray(com_offset_m) / MM, 6).tolist()})"
    return parse_scenario(data, label)


def peak_mvf_at(
    inputs: UncertainInputs,
    mu: float,
    mass_kg: float,
    com_offset_m: np.ndarray,
    solver: str = DEFAULT_SOLVER,
    dt_s: float | None = None,
    grasp: Grasp | None = None,
) -> float:
    """Peak MVF [N] at one concrete point of the uncertain inputs (inf where it cannot hold).

    Parameters
    ----------
    inputs : UncertainInputs
    mu : float
    mass_kg : float
        [kg]
    com_offset_m : (3,) array
        Offset of the true centre of mass from the geometric one, object frame [m].
    solver : str
    dt_s : float, optional
        Time step [s]; default the scenario's.
    grasp : Grasp, optional
        The nominal grasp (:func:`nominal_grasp`), built once by the caller.
    """
    delta = np.asarray(com_offset_m, float)
    scenario = concrete_scenario(inputs, mu, mass_kg, delta)
    # The cups stay where they are on the object: the grasp does not depend on the uncertain inputs.
    grasp = nominal_grasp(inputs) if grasp is None else grasp
    p = prepare(scenario, dt_s, grasp=grasp)
    check_active(p.grasp, scenario.name)
    sol = solve_mvf(p.grasp.active_p_G - delta, p.grasp.active_n_G, scenario.mu, p.wrench, solver=solver,
                    contact=build_contact(scenario))
    return float(sol.mvf_N.max())


def nominal_grasp(inputs: UncertainInputs) -> Grasp:
    """The grasp of the scenario at the midpoints of the ranges (the same for every point of them)."""
    scenario = concrete_scenario(inputs, np.mean(inputs.mu), np.mean(inputs.mass_kg), np.zeros(3))
    body = build_body(scenario)
    return build_grasp(scenario, build_gripper(scenario), body)


@dataclass(frozen=True)
class WorstCase:
    """Worst-case peak MVF over the uncertain inputs and where it occurs.

    Attributes
    ----------
    peak_mvf_N : float
        Worst peak MVF [N] (inf: some input in the ranges cannot be held).
    mu, mass_kg : float
    com_offset_m : (3,) array
    nominal_peak_mvf_N : float
        At the midpoints of the ranges [N].
    at_corner : bool
        Whether the worst CoM offset is a corner of the offset box.
    evaluations : int
        Number of trajectory solves.
    """

    peak_mvf_N: float
    mu: float
    mass_kg: float
    com_offset_m: np.ndarray
    nominal_peak_mvf_N: float
    at_corner: bool
    evaluations: int
    inputs: UncertainInputs

    def summary(self) -> dict:
        fin = lambda v: float(v) if np.isfinite(v) else None  # noqa: E731
        return {
            "scenario": self.inputs.data.get("name", self.inputs.source),
            "worst_peak_mvf_N": fin(self.peak_mvf_N),
            "feasible": bool(np.isfinite(self.peak_mvf_N)),
            "worst_inputs": {"mu": self.mu, "mass_kg": self.mass_kg,
                             "com_offset_mm": (self.com_offset_m / MM).round(9).tolist()},
            "nominal_peak_mvf_N": fin(self.nominal_peak_mvf_N),
            "ranges": {"mu": list(self.inputs.mu), "mass_kg": list(self.inputs.mass_kg),
                       "com_offset_mm": (self.inputs.com_offset_m / MM).round(9).tolist()},
            "worst_com_offset_at_corner": self.at_corner,
            "evaluations": self.evaluations,
        }


def _offset_candidates(box_m: np.ndarray, grid: int) -> tuple[np.ndarray, np.ndarray]:
    """Distinct corner offsets and grid offsets (corners first) of the box [m]."""
    corners = np.unique(np.array(list(itertools.product(*box_m))), axis=0)
    axes = [np.unique(np.linspace(lo, hi, grid)) for lo, hi in box_m]
    points = np.array(list(itertools.product(*axes)))
    is_corner = (np.isclose(points, box_m[:, 0]) | np.isclose(points, box_m[:, 1])).all(axis=1)
    return corners, np.vstack([corners, points[~is_corner]])


def worst_case(
    inputs: UncertainInputs,
    solver: str = DEFAULT_SOLVER,
    dt_s: float | None = None,
    max_refine_solves: int = 40,
) -> WorstCase:
    """Worst-case peak MVF over the ranges (see the module docstring for the method).

    Parameters
    ----------
    inputs : UncertainInputs
        From :func:`split_uncertain` or :func:`load_uncertain`.
    solver : str
    dt_s : float, optional
        Time step [s]; default the scenario's.
    max_refine_solves : int
        Budget of the local search on the CoM offset.
    """
    mu, mass = inputs.mu[0], inputs.mass_kg[1]
    box = inputs.com_offset_m
    corners, candidates = _offset_candidates(box, inputs.com_grid)
    grasp = nominal_grasp(inputs)
    peaks = np.array([peak_mvf_at(inputs, mu, mass, d, solver, dt_s, grasp) for d in candidates])
    evaluations = len(candidates)
    best = int(np.argmax(peaks))
    delta, peak = candidates[best], float(peaks[best])
    free = box[:, 1] > box[:, 0]
    if inputs.refine and np.isfinite(peak) and free.any():
        delta, peak, n = _refine(inputs, mu, mass, delta, peak, box, free, solver, dt_s, max_refine_solves, grasp)
        evaluations += n
    at_corner = bool((np.isclose(delta, box[:, 0]) | np.isclose(delta, box[:, 1])).all())
    mid = box.mean(axis=1)
    nominal = peak_mvf_at(inputs, np.mean(inputs.mu), np.mean(inputs.mass_kg), mid, solver, dt_s, grasp)
    return WorstCase(peak, mu, mass, delta, nominal, at_corner, evaluations + 1, inputs)


def _refine(inputs, mu, mass, delta, peak, box, free, solver, dt_s, budget, grasp):
    """Bounded Nelder-Mead on the free offset axes, maximising the peak from ``delta``."""
    from scipy.optimize import minimize  # scipy.optimize: a third of a second that only this search needs

    count = [0]
    best = [delta.copy(), peak]

    def negative_peak(x):
        d = delta.copy()
        d[free] = np.clip(x, box[free, 0], box[free, 1])
        count[0] += 1
        p = peak_mvf_at(inputs, mu, mass, d, solver, dt_s, grasp)
        if p > best[1]:
            best[0], best[1] = d, p
        return -p if np.isfinite(p) else -1e300

    span = box[free, 1] - box[free, 0]
    simplex = [delta[free]] + [delta[free] - np.sign(delta[free] - box[free].mean(axis=1) + 1e-30)
                               * 0.25 * span * np.eye(int(free.sum()))[i] for i in range(int(free.sum()))]
    minimize(negative_peak, delta[free], method="Nelder-Mead", bounds=list(map(tuple, box[free])),
             options={"maxfev": budget, "initial_simplex": np.array(simplex), "xatol": 1e-5, "fatol": 1e-6})
    return best[0], best[1], count[0]


def load_uncertain(name_or_path: str) -> UncertainInputs:
    """Read a scenario with ranges (built-in name or TOML path) and take the ranges out."""
    data, source = read_scenario_toml(name_or_path)
    return split_uncertain(data, source)
