"""The sampled motion of the object (:class:`Kinematics`) and its time grid.

A motion is sampled on a time grid into a :class:`Kinematics` record: the
orientation of the object and, in the object frame Σ_G, its angular velocity
and acceleration, the acceleration of its centre of mass and gravity
(Maggi et al., Eq. 5-8).

Accelerations jump where a piecewise-constant-acceleration law switches, and
the MVF jumps with them; the grid therefore carries both one-sided limits at
every switching time (``side = -1`` for the left limit, ``+1`` for the right).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..defaults import MAX_STEPS
from ..exceptions import InputError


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


def step_count(total_s: float, dt_s: float) -> float:
    """Number of regular samples of a grid of step ``dt_s`` over ``total_s`` (as a float: no overflow)."""
    return float(total_s) / float(dt_s) + 1.0


def check_step_count(total_s: float, dt_s: float, max_steps: int = MAX_STEPS) -> None:
    """Refuse, before any work, a grid with more than ``max_steps`` samples.

    Raises
    ------
    InputError
        Naming ``dt_s``, the motion's length and the smallest allowed step.
    """
    if step_count(total_s, dt_s) > max_steps:
        raise InputError(
            f"dt_s: {dt_s:g} s over a {total_s:g} s motion is {step_count(total_s, dt_s):.3g} steps, more than "
            f"the limit of {max_steps:.3g}: use dt_s >= {total_s / (max_steps - 1):.3g} s")


def time_grid(total_s: float, dt_s: float, switching_times_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Regular grid from 0 to ``total_s`` with both limits at every switching time.

    Returns
    -------
    t_s : (S,) array
    side : (S,) int array
        -1 / +1 at the switching times, 0 elsewhere.
    """
    if not (np.isfinite(dt_s) and dt_s > 0):
        raise InputError(f"dt_s must be > 0, got {dt_s}")
    if dt_s > total_s:
        raise InputError(f"dt_s must not exceed the motion's total time {total_s:g} s, got {dt_s:g}")
    check_step_count(total_s, dt_s)
    n = int(np.floor(total_s / dt_s + 1e-9))
    tol = 1e-9 * max(1.0, total_s)
    regular = np.arange(n + 1) * dt_s
    # The last multiple of dt_s may round to just above or below total_s (1200 * 1e-3 = 1.2 + 2.2e-16):
    # that sample is the final time itself, not a second one next to it.
    regular = np.append(regular[regular < total_s - tol], total_s)
    switches = np.unique(np.clip(switching_times_s, 0.0, total_s))
    keep = np.all(np.abs(regular[:, None] - switches[None, :]) > tol, axis=1)
    regular = np.unique(regular[keep])
    t = np.concatenate([regular, switches, switches])
    side = np.concatenate([np.zeros(len(regular), int), -np.ones(len(switches), int),
                           np.ones(len(switches), int)])
    order = np.lexsort((side, t))
    return t[order], side[order]


