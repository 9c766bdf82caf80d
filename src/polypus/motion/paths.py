"""3D paths: chains of segments, and sampled trajectories read from a CSV.

A :class:`MotionPath` is a chain of segments applied one after the other to the
object (and the locked gripper):

* :class:`Translation` — the object moves along a world vector;
* :class:`Rotation` — the object turns about a world axis through a fixed
  world point;
* :class:`Hold` — the object rests.

Each moving segment has its own duration and motion law: the paper's
piecewise-constant acceleration (:class:`PaperLaw`, Eq. 1-4: a trapezoidal
velocity) or a smooth quintic (:class:`QuinticLaw`: velocity and acceleration
continuous, both zero at the ends). A segment goes rest to rest, or is
*blended*: with ``blend_s > 0`` it starts that long before the previous moving
segment ends, so that the object does not stop between them.

Conventions (the same as the planar cases of :mod:`polypus.motion`): at the
start of a path the object frame Σ_G *is* the world frame — same axes, origin
at the centre of mass G — and gravity points along world ``-y`` (``y`` is the
vertical). World points and vectors of the segments are therefore given in the
object frame of the start pose. A path yields, at every sample, the
orientation ``R_world_object`` and, in Σ_G, ω, α, a_G and g_G (Eq. 7-8):
``a_G = R^T [a_C + α × (G - C) + ω × (ω × (G - C))]``, ``g_G = R^T g``.
``theta_rad`` is the rotation accumulated along the rotation segments so far
(signed, about each segment's axis); for a single rotation it is the paper's θ.

Blends. Segment k is a world-frame rigid motion ``M_k(t)`` (a translation, or a
rotation about its fixed world axis through its fixed world point) at its own
progress: the identity before it starts, complete after it ends. The pose is
the composition in path order, ``x(t) = M_n(t) ... M_1(t) x_0``, also while
segments overlap. The rates follow analytically from the factors: applying a
rotation factor ``R_k`` (rate ``w_k = φ̇_k e_k``) to the motion of the first
k - 1 factors gives, in the world frame,

* ``ω_k = w_k + R_k ω_{k-1}`` (so ``ω = Σ_k P_{>k} e_k φ̇_k``),
* ``α_k = φ̈_k e_k + w_k × R_k ω_{k-1} + R_k α_{k-1}``,
* ``v_k = w_k × r + R_k v_{k-1}`` and
  ``a_k = R_k a_{k-1} + φ̈_k e_k × r + w_k × (w_k × r) + 2 w_k × R_k v_{k-1}``,
  with ``r = p_k - c_k`` the position of G from the segment's axis point;

a translation adds its rate and acceleration to ``v`` and ``a``. Velocity and
acceleration are therefore continuous wherever the laws are, and the grid
carries both one-sided limits at every segment's switching times. Without
overlaps only one factor moves at a time and this is the rest-to-rest chain.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Union

import numpy as np

from ..defaults import GRAVITY_WORLD_M_S2
from ..exceptions import InputError
from ..geometry.rotations import cross3, rotation_about
from .kinematics import Kinematics, time_grid
from .laws import MotionLaw, PaperLaw



def _check_duration(duration_s: float) -> None:
    if not np.isfinite(duration_s) or duration_s <= 0:
        raise InputError(f"duration_s must be > 0, got {duration_s}")


def _check_blend(blend_s: float, duration_s: float) -> None:
    if not 0 <= blend_s <= duration_s:
        raise InputError(f"blend_s must be in [0, {duration_s:g}] s (at most the segment's duration), "
                         f"got {blend_s}")


@dataclass(frozen=True)
class Translation:
    """Move along ``vector_m`` (world frame) [m] in ``duration_s`` [s].

    ``blend_s`` [s] >= 0: start that long before the previous segment ends
    (0: rest to rest; see :class:`MotionPath`).
    """

    vector_m: np.ndarray
    duration_s: float
    law: MotionLaw = PaperLaw()
    name: str = ""
    blend_s: float = 0.0

    def __post_init__(self) -> None:
        _check_duration(self.duration_s)
        _check_blend(self.blend_s, self.duration_s)
        v = np.asarray(self.vector_m, dtype=float)
        if v.shape != (3,) or not np.all(np.isfinite(v)):
            raise InputError(f"vector_m must be 3 finite numbers, got {self.vector_m}")
        object.__setattr__(self, "vector_m", v)


@dataclass(frozen=True)
class Rotation:
    """Turn by ``angle_rad`` about the world ``axis`` through the world ``point_m``.

    The angle is positive about the axis (right-hand rule). ``blend_s`` [s] >= 0:
    start that long before the previous segment ends (0: rest to rest).
    """

    axis: np.ndarray
    point_m: np.ndarray
    angle_rad: float
    duration_s: float
    law: MotionLaw = PaperLaw()
    name: str = ""
    blend_s: float = 0.0

    def __post_init__(self) -> None:
        _check_duration(self.duration_s)
        _check_blend(self.blend_s, self.duration_s)
        e = np.asarray(self.axis, dtype=float)
        if e.shape != (3,) or not np.linalg.norm(e) > 0:
            raise InputError(f"axis must be a non-zero 3-vector, got {self.axis}")
        object.__setattr__(self, "axis", e / np.linalg.norm(e))
        object.__setattr__(self, "point_m", np.asarray(self.point_m, dtype=float))


@dataclass(frozen=True)
class Hold:
    """Rest for ``duration_s`` [s]."""

    duration_s: float
    name: str = ""

    def __post_init__(self) -> None:
        _check_duration(self.duration_s)


Segment = Union[Translation, Rotation, Hold]


def _amount(segment: Segment) -> float:
    if isinstance(segment, Translation):
        return float(np.linalg.norm(segment.vector_m))
    return float(segment.angle_rad)


def _check_blends(segments: tuple, names: list[str]) -> None:
    """Each blend needs a moving previous segment and fits in both durations."""
    for k, s in enumerate(segments):
        blend = getattr(s, "blend_s", 0.0)
        if blend == 0:
            continue
        previous = segments[k - 1] if k > 0 else None
        if previous is None or isinstance(previous, Hold):
            where = "the first segment" if previous is None else "a segment that follows a hold"
            raise InputError(f"{names[k]}: blend_s must be 0 for {where} (nothing moving to blend with), "
                             f"got {blend}")
        limit = min(s.duration_s, previous.duration_s)
        if not 0 <= blend <= limit:
            raise InputError(f"{names[k]}: blend_s must be in [0, {limit:g}] s (at most this segment's and "
                             f"the previous segment's duration), got {blend}")


@dataclass(frozen=True)
class PathState:
    """Pose and rates of the object along a path, world frame.

    Attributes
    ----------
    R_world_object : (S, 3, 3) array
    p_m, v_m_s, a_m_s2 : (S, 3) arrays
        Position [m], velocity [m/s] and acceleration [m/s^2] of G.
    omega_rad_s, alpha_rad_s2 : (S, 3) arrays
        Angular velocity [rad/s] and acceleration [rad/s^2].
    theta_rad : (S,) array
        Rotation accumulated along the rotation segments [rad].
    """

    R_world_object: np.ndarray
    p_m: np.ndarray
    v_m_s: np.ndarray
    a_m_s2: np.ndarray
    omega_rad_s: np.ndarray
    alpha_rad_s2: np.ndarray
    theta_rad: np.ndarray

    @classmethod
    def at_rest(cls, n: int) -> "PathState":
        """``n`` samples of the start pose: the world frame, G at the origin, at rest."""
        zeros = [np.zeros((n, 3)) for _ in range(5)]
        return cls(np.broadcast_to(np.eye(3), (n, 3, 3)).copy(), *zeros, np.zeros(n))


def _translate(state: PathState, seg: Translation, q: np.ndarray, dq: np.ndarray,
               ddq: np.ndarray) -> PathState:
    """Apply a translation factor (displacement ``q`` [m] along the segment's vector) to ``state``."""
    u = seg.vector_m / np.linalg.norm(seg.vector_m) if _amount(seg) > 0 else np.zeros(3)
    return replace(state, p_m=state.p_m + np.outer(q, u), v_m_s=state.v_m_s + np.outer(dq, u),
                   a_m_s2=state.a_m_s2 + np.outer(ddq, u))


def _rotate(state: PathState, seg: Rotation, q: np.ndarray, dq: np.ndarray,
            ddq: np.ndarray) -> PathState:
    """Apply a rotation factor (angle ``q`` [rad] about the segment's world axis) to ``state``.

    The factor turns the motion so far and adds its own rates (see the module
    docstring); a factor at rest at the identity leaves the rates of ``state``
    unchanged bit for bit, and a moving one applied to a state at rest gives
    the single rotation's rates exactly (the rest-to-rest chain).
    """
    e, c = seg.axis, seg.point_m
    Rk = rotation_about(e, q)  # (S, 3, 3), the same arithmetic as one angle at a time

    def turn(x: np.ndarray) -> np.ndarray:
        return np.einsum("sij,sj->si", Rk, x)

    p = c + turn(state.p_m - c)
    r = p - c  # G - C, world frame
    w, al = np.outer(dq, e), np.outer(ddq, e)
    omega_before, v_before = turn(state.omega_rad_s), turn(state.v_m_s)
    return PathState(
        R_world_object=Rk @ state.R_world_object,
        p_m=p,
        v_m_s=cross3(w, r) + v_before,
        a_m_s2=turn(state.a_m_s2) + cross3(al, r) + cross3(w, cross3(w, r)) + 2 * cross3(w, v_before),
        omega_rad_s=w + omega_before,
        alpha_rad_s2=al + cross3(w, omega_before) + turn(state.alpha_rad_s2),
        theta_rad=state.theta_rad + q,
    )


@dataclass(frozen=True)
class MotionPath:
    """A chain of segments, each starting where the previous one ended or blended into it.

    A moving segment with ``blend_s > 0`` starts ``blend_s`` before the
    previous segment ends (which must be a moving one); ``blend_s`` is at most
    the shorter of the two durations, so segments start and end in path order.
    While segments overlap the pose is the composition of their rigid motions
    in path order, each at its own progress (see the module docstring). A hold
    starts when the previous segment ends; the path ends when the last one does.

    Parameters
    ----------
    segments : sequence of Translation, Rotation, Hold
    gravity_world : (3,) array
        Gravity in the world frame [m/s^2] (default ``[0, -9.81, 0]``).
    name : str
    """

    segments: tuple
    gravity_world: np.ndarray = field(default_factory=lambda: GRAVITY_WORLD_M_S2.copy())
    name: str = ""

    def __post_init__(self) -> None:
        segments = tuple(self.segments)
        if not segments:
            raise InputError("a path needs at least one segment")
        for k, s in enumerate(segments):
            if not isinstance(s, (Translation, Rotation, Hold)):
                raise TypeError(f"segment {k} is a {type(s).__name__}, not a Translation, Rotation or Hold")
        object.__setattr__(self, "segments", segments)
        object.__setattr__(self, "gravity_world", np.asarray(self.gravity_world, dtype=float))
        _check_blends(segments, self.segment_names())

    def _start_end_s(self) -> tuple[list[float], list[float]]:
        # Accumulated in order, as the planar holds are: without blends
        # ``start - 0.0`` is the previous end exactly.
        starts, ends, t = [], [], 0.0
        for s in self.segments:
            start = t - getattr(s, "blend_s", 0.0)
            t = start + s.duration_s
            starts.append(start)
            ends.append(t)
        return starts, ends

    @property
    def start_times_s(self) -> np.ndarray:
        """Start time of every segment [s], non-decreasing."""
        return np.array(self._start_end_s()[0])

    @property
    def end_times_s(self) -> np.ndarray:
        """End time of every segment [s], non-decreasing."""
        return np.array(self._start_end_s()[1])

    @property
    def total_s(self) -> float:
        """Duration of the path: the end of its last segment [s]."""
        return self._start_end_s()[1][-1]

    @property
    def switching_times_s(self) -> np.ndarray:
        """Start, end and switching times of the moving segments [s] (as the planar law's)."""
        times = [s.law.switching_times_s(t0, s.duration_s)
                 for s, t0 in zip(self.segments, self.start_times_s) if not isinstance(s, Hold)]
        return np.unique(np.concatenate(times)) if times else np.zeros(0)

    def segment_index(self, t_s: np.ndarray, side: np.ndarray | None = None) -> np.ndarray:
        """Index of the segment running at ``t_s`` (a left limit belongs to the earlier one).

        Where segments overlap, the later one (it has started) is named.
        """
        t_s = np.atleast_1d(np.asarray(t_s, dtype=float))
        side = np.zeros(len(t_s), int) if side is None else np.asarray(side)
        starts = self.start_times_s
        right = np.searchsorted(starts, t_s, side="right") - 1
        left = np.searchsorted(starts, t_s, side="left") - 1
        return np.clip(np.where(side < 0, left, right), 0, len(self.segments) - 1)

    def segment_names(self) -> list[str]:
        """Names of the segments (``"segment k"``, 1-based, where unnamed)."""
        return [s.name or f"segment {k + 1}" for k, s in enumerate(self.segments)]

    def scaled(self, time_scale: float) -> "MotionPath":
        """The same path with the moving segments' durations and blends multiplied (holds unchanged)."""
        if not time_scale > 0:
            raise InputError(f"time_scale must be > 0, got {time_scale}")
        segments = tuple(s if isinstance(s, Hold) else
                         replace(s, duration_s=s.duration_s * time_scale, blend_s=s.blend_s * time_scale)
                         for s in self.segments)
        return MotionPath(segments, self.gravity_world, self.name)

    def state_at(self, t_s: np.ndarray, side: np.ndarray | None = None) -> PathState:
        """Pose and world-frame rates at ``t_s`` [s] (``side`` picks one-sided limits).

        The segments are applied in path order; before its start a segment is
        the identity at rest, after its end it is complete and at rest.
        """
        t_s = np.atleast_1d(np.asarray(t_s, dtype=float))
        side = np.zeros(len(t_s), int) if side is None else np.asarray(side)
        state = PathState.at_rest(len(t_s))
        for seg, t0 in zip(self.segments, self.start_times_s):
            if isinstance(seg, Hold):
                continue
            q, dq, ddq = seg.law.evaluate(_amount(seg), t0, seg.duration_s, t_s, side)
            state = (_translate if isinstance(seg, Translation) else _rotate)(state, seg, q, dq, ddq)
        return state

    def kinematics_at(self, t_s: np.ndarray, side: np.ndarray) -> Kinematics:
        """Kinematics of the object at the times ``t_s`` (``side`` picks one-sided limits)."""
        t_s, side = np.asarray(t_s, dtype=float), np.asarray(side)
        st = self.state_at(t_s, side)
        R = st.R_world_object
        to_G = np.transpose(R, (0, 2, 1))
        omega_G = np.einsum("sij,sj->si", to_G, st.omega_rad_s)
        alpha_G = np.einsum("sij,sj->si", to_G, st.alpha_rad_s2)
        a_G = np.einsum("sij,sj->si", to_G, st.a_m_s2)
        g_G = np.einsum("sji,j->si", R, self.gravity_world)  # R^T g
        return Kinematics(t_s, side, st.theta_rad, R, omega_G, alpha_G, a_G, g_G)

    def pose_at(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World position of G [m] and ``R_world_object`` at ``t_s`` (for export and plots)."""
        st = self.state_at(t_s)
        return st.p_m, st.R_world_object

    def sample(self, dt_s: float) -> Kinematics:
        """Kinematics on a regular grid of step ``dt_s`` with both limits at every switch."""
        t, side = time_grid(self.total_s, dt_s, self.switching_times_s)
        return self.kinematics_at(t, side)
