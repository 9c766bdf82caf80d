"""Sequential closure of the fingers onto a body, the palm pressed on, and which cups seal.

The hinge nearest the palm has the softest spring, so it turns first; when its
cup meets the object it stops and the next hinge turns (Maggi et al., Sec. 2
and Fig. 2). Once every hinge has stopped the hinges lock and the cup frames
are fixed in the object frame. The hinge stop rules and the pressing of the
palm are in :mod:`polypus.gripper.chains`, which closes many placements at
once (:func:`close_fingers_many`); :func:`close_fingers` is one placement.

Which cups seal (issue 11): the lip of a cup is a circle of the cup's diameter
on its face (the plane through the cup point normal to its axis), sampled at
``LIP_POINTS`` points. A cup seals, and is active (the paper's Q matrix), if at
its centre and at every lip point the surface lies within ``max_gap`` beyond
(the gap a lip bridges), within ``cup_stroke`` inside (the compression the
bellows take), and its normal within ``max_tilt`` of the cup axis. Otherwise
the cup is inactive and the grasp says why, e.g. "lip overhangs the edge by
7.5 mm": a lip point off the surface whose nearest surface point lies more
sideways (beyond an edge of the face) than along the cup axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import InputError
from ..geometry.bodies import Body
from ..geometry.rotations import cross3
from .chains import LIP_POINTS, Chains, ClosureSettings, Contacts, lip_offsets, press_palms
from .model import Gripper

__all__ = ["LIP_POINTS", "ClosureSettings", "Grasp", "close_fingers", "close_fingers_many", "palm_pose_on_surface",
           "palm_poses_on_surface"]


@dataclass(frozen=True)
class Grasp:
    """The locked grasp: every cup's pose and whether it holds.

    Cups are numbered finger by finger, phalanx by phalanx from the palm:
    cup ``k = i * M + j`` (0-based) for finger ``i`` and phalanx ``j``.

    Attributes
    ----------
    beta_rad : (N, M) array
        Locked hinge angles [rad].
    p_G, n_G : (N*M, 3) arrays
        Contact points on the surface [m] and outward surface normals.
    active : (N*M,) bool array
        Cups that seal (the paper's Q matrix, flattened).
    gap_m, tilt_rad : (N*M,) arrays
        Signed distance from the cup point to the surface (> 0 a gap, < 0 a
        compression) [m] and angle between cup axis and surface normal there
        [rad], when the hinge stopped.
    reason : tuple of str
        ``"ok"`` or why the cup is inactive.
    R_G_palm, p_G_palm : arrays
        Palm pose in the object frame (after pressing it on).
    """

    beta_rad: np.ndarray
    p_G: np.ndarray
    n_G: np.ndarray
    active: np.ndarray
    gap_m: np.ndarray
    tilt_rad: np.ndarray
    reason: tuple[str, ...]
    R_G_palm: np.ndarray
    p_G_palm: np.ndarray

    @property
    def active_p_G(self) -> np.ndarray:
        return self.p_G[self.active]

    @property
    def active_n_G(self) -> np.ndarray:
        return self.n_G[self.active]

    @property
    def active_indices(self) -> np.ndarray:
        """0-based indices of the active cups."""
        return np.flatnonzero(self.active)

    def without_cups(self, lost: list[int] | tuple[int, ...]) -> "Grasp":
        """The same grasp with the cups ``lost`` (0-based) made inactive."""
        active = self.active.copy()
        active[list(lost)] = False
        reason = tuple("lost" if k in set(lost) else r for k, r in enumerate(self.reason))
        return Grasp(self.beta_rad, self.p_G, self.n_G, active, self.gap_m, self.tilt_rad,
                     reason, self.R_G_palm, self.p_G_palm)


def palm_pose_on_surface(
    body: Body,
    point_G: np.ndarray,
    finger_axis_G: np.ndarray,
    standoff_m: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Palm pose for a palm centred over a surface point.

    Parameters
    ----------
    body : Body
    point_G : (3,) array
        A point on (or near: it is projected) the body surface [m].
    finger_axis_G : (3,) array
        Direction of finger 1; projected on the tangent plane.
    standoff_m : float
        Distance of the palm (hinge plane) from the surface [m]; the phalanx
        height puts straight cups on a flat face.

    Returns
    -------
    R_G_palm : (3, 3) array
        Columns: palm axes x, y (= surface normal), z in the object frame.
    p_G_palm : (3,) array
        Palm centre [m].
    """
    R, p, ok = palm_poses_on_surface(body, np.asarray(point_G, dtype=float)[None],
                                     np.asarray(finger_axis_G, dtype=float)[None], standoff_m)
    if not ok[0]:
        raise InputError("grasp.finger_axis must not be parallel to the surface normal")
    return R[0], p[0]


def palm_poses_on_surface(body: Body, points_G: np.ndarray, finger_axes_G: np.ndarray,
                          standoff_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`palm_pose_on_surface` for C placements at once.

    Returns
    -------
    R_G_palm : (C, 3, 3) array
    p_G_palm : (C, 3) array
    ok : (C,) bool array
        False where the finger axis is parallel to the surface normal (the
        pose is then meaningless).
    """
    q, n, _ = body.closest_point(np.atleast_2d(np.asarray(points_G, dtype=float)))
    x = np.atleast_2d(np.asarray(finger_axes_G, dtype=float))
    x = x - (x * n).sum(axis=1, keepdims=True) * n
    norm = np.linalg.norm(x, axis=1)
    ok = norm >= 1e-9
    x = x / np.where(ok, norm, 1.0)[:, None]
    R = np.stack([x, n, cross3(x, n)], axis=2)
    return R, q + standoff_m * n, ok


def _seal(chains: Chains, contacts: Contacts, settings: ClosureSettings):
    """Contact points, normals, gaps, tilts, active flags and reasons of every cup (C*N*M flat).

    A cup seals where, at its centre and every lip point, the signed distance
    lies in [-cup_stroke, max_gap] and the normal within max_tilt of the cup
    axis; the reasons are worded only for the cups that do not.
    """
    L1 = contacts.sd.shape[-1]
    nu = chains.nu.reshape(-1, 1, 3)
    sd = contacts.sd.reshape(-1, L1)
    offset = contacts.offset.reshape(-1, L1, 3)
    n = contacts.n.reshape(-1, L1, 3)
    tilts = np.arccos(np.clip((n * nu).sum(axis=-1), -1.0, 1.0))
    active = ((sd <= settings.max_gap_m) & (sd >= -settings.cup_stroke_m)
              & (tilts <= settings.max_tilt_rad)).all(axis=1)
    reasons = ["ok"] * len(sd)
    bad = np.flatnonzero(~active)
    if len(bad):
        for k, why in zip(bad, _reasons(sd[bad], offset[bad], nu[bad], tilts[bad], settings)):
            reasons[k] = why
    return (contacts.q[..., 0, :].reshape(-1, 3), n[:, 0], sd[:, 0], tilts[:, 0], active, reasons)


def _reasons(sd, offset, nu, tilt, s: ClosureSettings) -> list[str]:
    """Why each of F cups (centre + lip points: (F, 1 + L) arrays) does not seal, the first that applies.

    1. its centre is off the surface along its axis: "does not reach the surface";
    2. a lip point is farther than ``max_gap`` off the surface: "lip overhangs the edge" where the
       farthest one's nearest surface point lies more sideways than along the cup axis (beyond an
       edge), else "lip does not reach the surface";
    3. a point lies deeper than ``cup_stroke`` in the surface: "pressed ... into the surface";
    4. a normal under the cup is tilted more than ``max_tilt`` from its axis.
    """
    mm = 1e3
    along = (offset * nu).sum(axis=-1)
    sideways = np.linalg.norm(offset - along[..., None] * nu, axis=-1)
    lateral = sideways > np.abs(along)
    far = sd > s.max_gap_m
    rows = np.arange(len(sd))
    worst = np.argmax(np.where(far, sd, -np.inf), axis=1)
    overhang = np.where(far, sideways, -np.inf).max(axis=1)
    depth = (-sd).max(axis=1)
    out = []
    for k in rows:
        if far[k, 0] and not lateral[k, 0]:
            out.append(f"does not reach the surface (gap {sd[k, 0] * mm:.1f} mm)")
        elif far[k].any():
            w = worst[k]
            out.append(f"lip overhangs the edge by {overhang[k] * mm:.1f} mm" if lateral[k, w] else
                       f"lip does not reach the surface (gap {sd[k, w] * mm:.1f} mm, max_gap_mm {s.max_gap_m * mm:g})")
        elif depth[k] > s.cup_stroke_m:
            out.append(f"pressed {depth[k] * mm:.1f} mm into the surface, beyond the bellows' stroke "
                       f"(cup_stroke_mm {s.cup_stroke_m * mm:g})")
        else:
            where = "the surface" if tilt[k, 0] > s.max_tilt_rad else "the surface under its lip"
            out.append(f"meets {where} at {np.rad2deg(tilt[k].max()):.0f} deg tilt")
    return out


def close_fingers_many(
    gripper: Gripper,
    body: Body,
    R_G_palm: np.ndarray,
    p_G_palm: np.ndarray,
    settings: ClosureSettings = ClosureSettings(),
    standoff_m: float | None = None,
) -> list[Grasp]:
    """Close the fingers of C palm poses at once, pressing each palm on, and lock the hinges.

    The same grasps as :func:`close_fingers` one pose at a time: the hinge
    iterations, surface queries and the pressing search run for every
    finger of every pose together.

    Parameters
    ----------
    gripper : Gripper
    body : Body
    R_G_palm, p_G_palm : (C, 3, 3) and (C, 3) arrays
        Palm poses in the object frame (see :func:`palm_poses_on_surface`).
    settings : ClosureSettings
    standoff_m : float, optional
        How far the palms are above the surface [m]: the most a palm is
        pressed down. Default the phalanx height.

    Returns
    -------
    list of Grasp
    """
    R = np.asarray(R_G_palm, dtype=float).reshape(-1, 3, 3)
    p = np.asarray(p_G_palm, dtype=float).reshape(-1, 3)
    standoff = gripper.phalanx_height_m if standoff_m is None else float(standoff_m)
    lip = lip_offsets(settings.cup_diameter_m)
    p_pressed, chains, contacts = press_palms(gripper, body, R, p, standoff, settings, lip)
    q, n, sd, tilt, active, reasons = _seal(chains, contacts, settings)
    K = gripper.n_cups
    out = []
    for c in range(len(R)):
        sl = slice(c * K, (c + 1) * K)
        out.append(Grasp(chains.beta[c], q[sl], n[sl], active[sl], sd[sl], tilt[sl], tuple(reasons[sl]),
                         R[c], p_pressed[c]))
    return out


def close_fingers(
    gripper: Gripper,
    body: Body,
    R_G_palm: np.ndarray,
    p_G_palm: np.ndarray,
    settings: ClosureSettings = ClosureSettings(),
    standoff_m: float | None = None,
) -> Grasp:
    """Close every finger in sequence onto ``body``, pressing the palm on, and lock the hinges.

    Parameters
    ----------
    gripper : Gripper
    body : Body
    R_G_palm, p_G_palm : arrays
        Palm pose in the object frame (see :func:`palm_pose_on_surface`).
    settings : ClosureSettings
    standoff_m : float, optional
        Height of the palm above the surface [m], the most it is pressed
        down; default the phalanx height.

    Returns
    -------
    Grasp
    """
    return close_fingers_many(gripper, body, np.asarray(R_G_palm)[None], np.asarray(p_G_palm)[None],
                              settings, standoff_m)[0]
