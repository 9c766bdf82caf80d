"""Rotations and homogeneous transforms (pure functions over arrays).

Frame rule used in every name: ``R_A_B`` is the rotation whose columns are the
axes of frame B expressed in frame A (it maps B coordinates to A coordinates);
``p_A_x`` is the point x in frame A; ``T_A_B`` is the 4x4 transform from B to A.
"""

from __future__ import annotations

import numpy as np


def rotation_about(axis: np.ndarray, angle_rad: float | np.ndarray) -> np.ndarray:
    """Rotation matrices of ``angle_rad`` about the unit vector ``axis`` (Rodrigues).

    Returns a (3, 3) array for a scalar angle, (S, 3, 3) for S angles.
    """
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    angle = np.asarray(angle_rad, dtype=float)[..., None, None]
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * (K @ K)


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross products of 3-vectors along the last axis (broadcast): :func:`numpy.cross`'s arithmetic.

    ``(a1 b2 - a2 b1, a2 b0 - a0 b2, a0 b1 - a1 b0)``, the same products and
    differences as NumPy's, so bit for bit its result, without its axis
    handling (tens of microseconds a call, most of a small product's time).
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def homogeneous(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """4x4 homogeneous transform from a rotation and a translation."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def quaternion_from_matrix(R: np.ndarray) -> np.ndarray:
    """Quaternions ``(w, x, y, z)`` of rotation matrices ``(..., 3, 3)``."""
    from scipy.spatial.transform import Rotation as SciRotation

    xyzw = SciRotation.from_matrix(np.asarray(R).reshape(-1, 3, 3)).as_quat()
    return np.column_stack([xyzw[:, 3], xyzw[:, :3]]).reshape(np.shape(R)[:-2] + (4,))
