"""Assemble a scenario into model objects and solve it along its trajectory.

This is the thin orchestration layer: scenario (data) -> body, gripper,
grasp, kinematics -> required wrench -> MVF per step -> :class:`ScenarioResult`.
It converts the file's millimetres and degrees to SI once, here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import bodies
from .closure import ClosureSettings, Grasp, close_fingers, palm_pose_on_surface
from .gripper import Gripper
from .motion import Kinematics, PiecewiseConstantAcceleration, rotation_about_pivot, time_grid
from .mvf import DEFAULT_SOLVER, MVFSolution, required_wrench, solve_mvf
from .scenario import Scenario, ScenarioError

MM = 1e-3


def build_gripper(scenario: Scenario) -> Gripper:
    g = scenario.gripper
    return Gripper(
        n_fingers=g.fingers,
        n_phalanxes=g.phalanxes,
        phalanx_length_m=g.phalanx_length_mm * MM,
        phalanx_height_m=g.phalanx_height_mm * MM,
        phalanx_width_m=g.phalanx_width_mm * MM,
        palm_side_m=g.palm_side_mm * MM,
    )


def build_body(scenario: Scenario) -> bodies.Body:
    b = scenario.body
    if b.type == "box":
        return bodies.box(tuple(s * MM for s in b.size_mm), b.mass_kg)
    if b.type == "trapezoid":
        return bodies.trapezoid_prism(b.top_mm * MM, b.bottom_mm * MM, b.height_mm * MM,
                                      b.thickness_mm * MM, b.mass_kg)
    if b.type == "sphere":
        return bodies.Sphere(b.radius_mm * MM, b.mass_kg)
    if b.type == "prism":
        return bodies.PolygonPrism(np.asarray(b.vertices_mm) * MM, b.thickness_mm * MM, b.mass_kg)
    if b.type == "mesh":
        from .meshes import load_mesh_body

        try:
            return load_mesh_body(b.file, mass_kg=b.mass_kg, density_kg_m3=b.density_kg_m3, scale=b.mesh_unit_mm * MM)
        except ValueError as exc:
            raise ScenarioError(f"{scenario.name}: body.file: {exc}") from None
    raise ScenarioError(f"body.type: unknown body type {b.type!r}")


def build_grasp(scenario: Scenario, gripper: Gripper, body: bodies.Body) -> Grasp:
    g = scenario.grasp
    standoff = gripper.phalanx_height_m if g.standoff_mm is None else g.standoff_mm * MM
    R_G_palm, p_G_palm = palm_pose_on_surface(body, np.asarray(g.point_mm) * MM, g.finger_axis, standoff)
    settings = ClosureSettings(
        cup_stroke_m=g.cup_stroke_mm * MM,
        max_tilt_rad=np.deg2rad(g.max_tilt_deg),
        max_hinge_rad=np.deg2rad(g.max_hinge_deg),
    )
    return close_fingers(gripper, body, R_G_palm, p_G_palm, settings)


def build_kinematics(scenario: Scenario, dt_s: float | None = None, time_scale: float = 1.0) -> Kinematics:
    """Sample the scenario's motion.

    ``time_scale`` multiplies the durations of the motion and a path's blends
    (not the static holds).
    """
    if not time_scale > 0:
        raise ScenarioError(f"time_scale must be > 0, got {time_scale}")
    m = scenario.motion
    dt = scenario.dt_s if dt_s is None else dt_s
    if m.type in ("path", "trajectory"):
        from .paths import motion_from_spec

        try:
            motion = motion_from_spec(m, time_scale)
        except ValueError as exc:
            raise ScenarioError(f"{scenario.name}: motion: {exc}") from None
        if not dt > 0 or dt > motion.total_s:
            raise ScenarioError(f"dt_s must be in (0, {motion.total_s:g}] s (the motion's total time), got {dt:g}")
        return motion.sample(dt)
    law = PiecewiseConstantAcceleration(
        np.deg2rad(m.theta_start_deg), np.deg2rad(m.theta_end_deg), m.duration_s * time_scale,
        m.t1_fraction, m.t2_fraction, m.hold_before_s, m.hold_after_s,
    )
    if not dt > 0 or dt > law.total_s:
        raise ScenarioError(f"dt_s must be in (0, {law.total_s:g}] s (the motion's total time), got {dt:g}")
    t, side = time_grid(law.total_s, dt, law.switching_times_s)
    return rotation_about_pivot(law, t, side, np.asarray(m.axis), np.asarray(m.pivot_mm) * MM)


@dataclass(frozen=True)
class ScenarioResult:
    """The MVF along a scenario's trajectory.

    Attributes
    ----------
    name : str
    kinematics : Kinematics
    grasp : Grasp
    solution : MVFSolution
        Per-step MVF and contact forces of the active cups.
    """

    name: str
    kinematics: Kinematics
    grasp: Grasp
    solution: MVFSolution

    @property
    def feasible(self) -> bool:
        return bool(self.solution.feasible.all())

    @property
    def first_infeasible_time_s(self) -> float | None:
        bad = np.flatnonzero(~self.solution.feasible)
        return float(self.kinematics.t_s[bad[0]]) if len(bad) else None

    @property
    def peak_index(self) -> int:
        return int(np.argmax(self.solution.mvf_N))

    @property
    def peak_mvf_N(self) -> float:
        return float(self.solution.mvf_N[self.peak_index])

    @property
    def peak_time_s(self) -> float:
        return float(self.kinematics.t_s[self.peak_index])

    @property
    def peak_theta_deg(self) -> float:
        return float(np.rad2deg(self.kinematics.theta_rad[self.peak_index]))

    @property
    def final_mvf_N(self) -> float:
        """MVF of the static hold at the end (the last sample, at rest)."""
        return float(self.solution.mvf_N[-1])

    def summary(self) -> dict:
        """Scalar results, JSON-ready (``None`` where the grasp cannot hold)."""
        finite = self.feasible
        return {
            "scenario": self.name,
            "feasible": finite,
            "first_infeasible_time_s": self.first_infeasible_time_s,
            "peak_mvf_N": self.peak_mvf_N if finite else None,
            "peak_time_s": self.peak_time_s if finite else None,
            "peak_theta_deg": self.peak_theta_deg if finite else None,
            "final_mvf_N": self.final_mvf_N if np.isfinite(self.final_mvf_N) else None,
            "active_cups": [int(k) + 1 for k in self.grasp.active_indices],
            "inactive_cups": {
                str(k + 1): r for k, r in enumerate(self.grasp.reason) if not self.grasp.active[k]
            },
            "steps": len(self.kinematics),
        }

    def series(self) -> dict:
        """Per-step time series, JSON-ready (MVF ``None`` where it cannot hold)."""
        sol = self.solution
        numbers = self.grasp.active_indices + 1

        def cups(flags: np.ndarray) -> list[list[int]]:
            return [numbers[row].tolist() for row in flags]

        return {
            "t_s": self.kinematics.t_s.tolist(),
            "theta_deg": np.rad2deg(self.kinematics.theta_rad).tolist(),
            "mvf_N": [float(v) if np.isfinite(v) else None for v in sol.mvf_N],
            "cups_at_friction_limit": cups(sol.at_friction_limit),
            "cups_at_zero_normal": cups(sol.at_zero_normal),
        }


def wrench_along(body: bodies.Body, kinematics: Kinematics) -> np.ndarray:
    """Required wrench of the cups at every step [N, N m]."""
    k = kinematics
    return required_wrench(body.mass_kg, body.inertia_G, k.a_G, k.g_G, k.omega_G, k.alpha_G)


def solve_scenario(
    scenario: Scenario,
    solver: str = DEFAULT_SOLVER,
    dt_s: float | None = None,
    time_scale: float = 1.0,
    lost_cups: tuple[int, ...] = (),
) -> ScenarioResult:
    """Solve the MVF along the scenario's trajectory.

    Parameters
    ----------
    scenario : Scenario
    solver : str
        Name of the MVF solver (see :func:`polypus.mvf.solve_mvf`).
    dt_s : float, optional
        Time step [s]; default the scenario's.
    time_scale : float
        Factor on the motion's durations (holds unchanged).
    lost_cups : tuple of int
        0-based indices of cups made inactive (loss of a cup).
    """
    gripper = build_gripper(scenario)
    body = build_body(scenario)
    grasp = build_grasp(scenario, gripper, body)
    if lost_cups:
        grasp = grasp.without_cups(lost_cups)
    kinematics = build_kinematics(scenario, dt_s, time_scale)
    wrench = wrench_along(body, kinematics)
    if not grasp.active.any():
        raise ScenarioError(f"{scenario.name}: no cup touches the object ({grasp.reason[0]})")
    solution = solve_mvf(grasp.active_p_G, grasp.active_n_G, scenario.mu, wrench, solver=solver)
    return ScenarioResult(scenario.name, kinematics, grasp, solution)
