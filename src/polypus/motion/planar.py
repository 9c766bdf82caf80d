"""The paper's planar case: the object turning about a fixed axis through a pivot C."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..defaults import GRAVITY_WORLD_M_S2
from ..geometry.rotations import cross3, rotation_about
from .kinematics import Kinematics, time_grid
from .laws import PiecewiseConstantAcceleration


def rotation_about_pivot(
    law: PiecewiseConstantAcceleration,
    t_s: np.ndarray,
    side: np.ndarray,
    axis_world: np.ndarray,
    pivot_G: np.ndarray,
    gravity_world: np.ndarray = GRAVITY_WORLD_M_S2,
) -> Kinematics:
    """Kinematics of the object turning about a fixed axis through a pivot C.

    The object (and the locked gripper) turns by ``theta(t)`` about
    ``axis_world`` through the pivot; at ``theta = 0`` the object frame is the
    world frame. Eq. 7 gives ``a_G = alpha x (G - C) + omega x (omega x (G - C))``
    and Eq. 8 ``g_G = R^T g``.

    Parameters
    ----------
    law : PiecewiseConstantAcceleration
    t_s, side : (S,) arrays
        Time grid (see :func:`time_grid`).
    axis_world : (3,) array
        Rotation axis (normalised here).
    pivot_G : (3,) array
        Centre of rotation C in the object frame [m] (fixed, the hinges are locked).
    gravity_world : (3,) array
        Gravity in the world frame [m/s^2].

    Returns
    -------
    Kinematics
    """
    e = np.asarray(axis_world, dtype=float)
    e = e / np.linalg.norm(e)
    theta, omega, alpha = law.evaluate(t_s, side)
    R = rotation_about(e, theta)
    # A rotation about e leaves e unchanged, so the object-frame axis is e too.
    omega_G = np.outer(omega, e)
    alpha_G = np.outer(alpha, e)
    r_CG = -np.asarray(pivot_G, dtype=float)  # G - C in the object frame
    a_G = cross3(alpha_G, r_CG) + cross3(omega_G, cross3(omega_G, r_CG))
    g_G = np.einsum("sji,j->si", R, gravity_world)  # R^T g
    return Kinematics(t_s, side, theta, R, omega_G, alpha_G, a_G, g_G)


@dataclass(frozen=True)
class PivotRotation:
    """The paper's motion as an object: a law turning the object about a fixed axis through C.

    Parameters
    ----------
    law : PiecewiseConstantAcceleration
    axis_world : (3,) array
        Rotation axis, world frame (normalised here).
    pivot_G : (3,) array
        The pivot C in the object frame at ``theta = 0`` (= world frame) [m].
    gravity_world : (3,) array
        Gravity in the world frame [m/s^2].
    """

    law: PiecewiseConstantAcceleration
    axis_world: np.ndarray
    pivot_G: np.ndarray
    gravity_world: np.ndarray = field(default_factory=lambda: GRAVITY_WORLD_M_S2.copy())

    def __post_init__(self) -> None:
        e = np.asarray(self.axis_world, dtype=float)
        object.__setattr__(self, "axis_world", e / np.linalg.norm(e))
        object.__setattr__(self, "pivot_G", np.asarray(self.pivot_G, dtype=float))

    @property
    def total_s(self) -> float:
        return self.law.total_s

    @property
    def switching_times_s(self) -> np.ndarray:
        return self.law.switching_times_s

    def kinematics_at(self, t_s: np.ndarray, side: np.ndarray) -> Kinematics:
        return rotation_about_pivot(self.law, np.asarray(t_s, float), np.asarray(side), self.axis_world,
                                    self.pivot_G, self.gravity_world)

    def sample(self, dt_s: float) -> Kinematics:
        """Kinematics on a regular grid of step ``dt_s`` with both limits at every switching time."""
        t, side = time_grid(self.total_s, dt_s, self.switching_times_s)
        return self.kinematics_at(t, side)

    def pose_at(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World position of G [m] and ``R_world_object`` at ``t_s``: ``p = C + R (G0 - C)``, G0 = 0."""
        t_s = np.atleast_1d(np.asarray(t_s, dtype=float))
        theta, _, _ = self.law.evaluate(t_s, np.zeros(len(t_s), int))
        R = rotation_about(self.axis_world, theta)
        return self.pivot_G - R @ self.pivot_G, R
