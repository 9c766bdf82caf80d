"""Motion laws and the kinematics they impose on the object.

A motion is sampled on a time grid into a :class:`Kinematics` record: the
orientation of the object and, in the object frame Σ_G, its angular velocity
and acceleration, the acceleration of its centre of mass and gravity
(Maggi et al., Eq. 5-8). The world frame coincides with the object frame at
``theta = 0``; gravity points along world ``-y`` unless told otherwise.

Accelerations jump where a piecewise-constant-acceleration law switches, and
the MVF jumps with them; the grid therefore carries both one-sided limits at
every switching time (``side = -1`` for the left limit, ``+1`` for the right).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .gripper import rotation_about

GRAVITY_WORLD = np.array([0.0, -9.81, 0.0])


@dataclass(frozen=True)
class Kinematics:
    """Sampled motion of the object.

    Attributes
    ----------
    t_s : (S,) array
        Time [s]; switching times appear twice (left, then right limit).
    side : (S,) int array
        -1 left limit, +1 right limit, 0 an ordinary sample.
    theta_rad : (S,) array
        Motion angle [rad] (the rotation angle of the paper's planar case).
    R_world_object : (S, 3, 3) array
        Orientation of the object.
    omega_G, alpha_G : (S, 3) arrays
        Angular velocity [rad/s] and acceleration [rad/s^2], object frame.
    a_G : (S, 3) array
        Acceleration of the centre of mass, object frame [m/s^2].
    g_G : (S, 3) array
        Gravity, object frame [m/s^2].
    """

    t_s: np.ndarray
    side: np.ndarray
    theta_rad: np.ndarray
    R_world_object: np.ndarray
    omega_G: np.ndarray
    alpha_G: np.ndarray
    a_G: np.ndarray
    g_G: np.ndarray

    def __len__(self) -> int:
        return len(self.t_s)


@dataclass(frozen=True)
class PiecewiseConstantAcceleration:
    """The paper's rest-to-rest law (Eq. 1-4) with optional static holds.

    Parameters
    ----------
    theta_start_rad, theta_end_rad : float
        Initial and final angle, theta_I and theta_F [rad].
    duration_s : float
        Duration of the move T [s], > 0.
    t1_fraction, t2_fraction : float
        Switching times T1 / T and T2 / T, with 0 < T1 < T2 < T (T2 = T1 is a
        triangular profile with no cruise).
    hold_before_s, hold_after_s : float
        Static holds before and after the move [s].
    """

    theta_start_rad: float
    theta_end_rad: float
    duration_s: float
    t1_fraction: float = 1.0 / 3.0
    t2_fraction: float = 2.0 / 3.0
    hold_before_s: float = 0.0
    hold_after_s: float = 0.0

    def __post_init__(self) -> None:
        if not self.duration_s > 0:
            raise ValueError(f"duration_s must be > 0, got {self.duration_s}")
        if not 0 < self.t1_fraction <= self.t2_fraction < 1:
            raise ValueError(
                "switching times must satisfy 0 < t1_fraction <= t2_fraction < 1, got "
                f"{self.t1_fraction}, {self.t2_fraction}"
            )
        for name in ("hold_before_s", "hold_after_s"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")

    @property
    def total_s(self) -> float:
        return self.hold_before_s + self.duration_s + self.hold_after_s

    @property
    def switching_times_s(self) -> np.ndarray:
        """Times where the acceleration may jump [s]."""
        t0, T = self.hold_before_s, self.duration_s
        return t0 + np.array([0.0, self.t1_fraction * T, self.t2_fraction * T, T])

    def evaluate(self, t_s: np.ndarray, side: np.ndarray) -> tuple[np.ndarray, ...]:
        """Angle [rad], angular rate [rad/s] and acceleration [rad/s^2] at ``t_s``.

        ``side`` picks the left (-1) or right (+1, 0) limit at switching times.
        """
        T = self.duration_s
        T1, T2 = self.t1_fraction * T, self.t2_fraction * T
        dth = self.theta_end_rad - self.theta_start_rad
        acc = 2.0 * dth / (T1 * (T + T2 - T1))  # Eq. 1 with T0 = 0
        dec = acc * T1 / (T - T2)
        breaks = self.switching_times_s
        piece = np.where(
            side < 0,
            np.searchsorted(breaks, t_s, side="left"),
            np.searchsorted(breaks, t_s, side="right"),
        )  # 0 hold, 1 accelerate, 2 cruise, 3 decelerate, 4 hold
        tau = np.clip(t_s - self.hold_before_s, 0.0, T)
        th_accel = acc * tau**2 / 2
        th_cruise = acc * T1 * (tau - T1 / 2)
        th_decel = acc * T1 * (tau - T1 / 2 - (tau - T2) ** 2 / (2 * (T - T2)))
        theta = self.theta_start_rad + np.select(
            [piece <= 0, piece == 1, piece == 2, piece == 3],
            [np.zeros_like(tau), th_accel, th_cruise, th_decel],
            default=dth,
        )
        omega = np.select(
            [piece == 1, piece == 2, piece == 3],
            [acc * tau, np.full_like(tau, acc * T1), acc * T1 * (T - tau) / (T - T2)],
            default=0.0,
        )
        alpha = np.select([piece == 1, piece == 3], [np.full_like(tau, acc), np.full_like(tau, -dec)],
                          default=0.0)
        return theta, omega, alpha


def time_grid(total_s: float, dt_s: float, switching_times_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Regular grid from 0 to ``total_s`` with both limits at every switching time.

    Returns
    -------
    t_s : (S,) array
    side : (S,) int array
        -1 / +1 at the switching times, 0 elsewhere.
    """
    if not dt_s > 0:
        raise ValueError(f"dt_s must be > 0, got {dt_s}")
    if dt_s > total_s:
        raise ValueError(f"dt_s must not exceed the motion's total time {total_s:g} s, got {dt_s:g}")
    n = int(np.floor(total_s / dt_s + 1e-9))
    regular = np.append(np.arange(n + 1) * dt_s, total_s)
    switches = np.unique(np.clip(switching_times_s, 0.0, total_s))
    tol = 1e-9 * max(1.0, total_s)
    keep = np.all(np.abs(regular[:, None] - switches[None, :]) > tol, axis=1)
    regular = np.unique(regular[keep])
    t = np.concatenate([regular, switches, switches])
    side = np.concatenate([np.zeros(len(regular), int), -np.ones(len(switches), int),
                           np.ones(len(switches), int)])
    order = np.lexsort((side, t))
    return t[order], side[order]


def rotation_about_pivot(
    law: PiecewiseConstantAcceleration,
    t_s: np.ndarray,
    side: np.ndarray,
    axis_world: np.ndarray,
    pivot_G: np.ndarray,
    gravity_world: np.ndarray = GRAVITY_WORLD,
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
    a_G = np.cross(alpha_G, r_CG) + np.cross(omega_G, np.cross(omega_G, r_CG))
    g_G = np.einsum("sji,j->si", R, gravity_world)  # R^T g
    return Kinematics(t_s, side, theta, R, omega_G, alpha_G, a_G, g_G)
