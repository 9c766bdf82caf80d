"""3D paths: chains of segments, and sampled trajectories read from a CSV.

A :class:`Path` is a chain of segments applied one after the other to the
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

A :class:`SampledTrajectory` is a pose sampled in time — as a robot planner
exports it: time, position of G and the quaternion of ``R_world_object`` —
interpolated with splines (a quintic spline of the position, SciPy's
``RotationSpline`` of the orientation) and differentiated analytically. A
spline is smooth: the acceleration jumps of a piecewise-constant law are
rounded off, so sample such a law finely or prefer a smooth law.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field, replace
from pathlib import Path as FilePath
from typing import Union

import numpy as np

from .gripper import rotation_about
from .motion import GRAVITY_WORLD, Kinematics, PiecewiseConstantAcceleration, time_grid

# --- motion laws ----------------------------------------------------------------------


@dataclass(frozen=True)
class PaperLaw:
    """The paper's piecewise-constant acceleration (Eq. 1-4), a trapezoidal velocity.

    Parameters
    ----------
    t1_fraction, t2_fraction : float
        End of the acceleration and start of the deceleration as fractions of
        the segment's duration, ``0 < t1 <= t2 < 1``.
    """

    t1_fraction: float = 1.0 / 3.0
    t2_fraction: float = 2.0 / 3.0

    def __post_init__(self) -> None:
        if not 0 < self.t1_fraction <= self.t2_fraction < 1:
            raise ValueError("switching times must satisfy 0 < t1_fraction <= t2_fraction < 1, got "
                             f"{self.t1_fraction}, {self.t2_fraction}")

    def _law(self, amount: float, start_s: float, duration_s: float) -> PiecewiseConstantAcceleration:
        # The segment's start is the law's "hold before": the same arithmetic as
        # the planar case, so that a single rotation reproduces it bit for bit.
        return PiecewiseConstantAcceleration(0.0, amount, duration_s, self.t1_fraction,
                                             self.t2_fraction, hold_before_s=start_s)

    def evaluate(self, amount: float, start_s: float, duration_s: float, t_s: np.ndarray,
                 side: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Displacement, its rate and acceleration at global times ``t_s``.

        Zero before the segment starts, ``amount`` after it ends.
        """
        return self._law(amount, start_s, duration_s).evaluate(t_s, side)

    def switching_times_s(self, start_s: float, duration_s: float) -> np.ndarray:
        """Times where the acceleration jumps (start and end included) [s]."""
        return self._law(1.0, start_s, duration_s).switching_times_s


@dataclass(frozen=True)
class QuinticLaw:
    """Smooth rest-to-rest law ``s = 10 τ^3 - 15 τ^4 + 6 τ^5`` (τ = t / T).

    Velocity and acceleration are continuous and zero at both ends; the peak
    acceleration is ``5.77 amount / T^2`` (the paper's law with T/3, 2T/3: 4.5).
    """

    def evaluate(self, amount: float, start_s: float, duration_s: float, t_s: np.ndarray,
                 side: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        tau = np.clip((np.asarray(t_s, dtype=float) - start_s) / duration_s, 0.0, 1.0)
        s = tau**3 * (10 - 15 * tau + 6 * tau**2)
        ds = 30 * tau**2 * (1 - tau) ** 2 / duration_s
        dds = 60 * tau * (1 - tau) * (1 - 2 * tau) / duration_s**2
        return amount * s, amount * ds, amount * dds

    def switching_times_s(self, start_s: float, duration_s: float) -> np.ndarray:
        return np.array([start_s, start_s + duration_s])


MotionLaw = Union[PaperLaw, QuinticLaw]


def motion_law(name: str, t1_fraction: float = 1.0 / 3.0, t2_fraction: float = 2.0 / 3.0) -> MotionLaw:
    """A motion law by name: ``"piecewise-constant"`` (the paper's) or ``"quintic"``."""
    if name == "piecewise-constant":
        return PaperLaw(t1_fraction, t2_fraction)
    if name == "quintic":
        return QuinticLaw()
    raise ValueError(f"law must be 'piecewise-constant' or 'quintic', got {name!r}")


# --- segments -------------------------------------------------------------------------


def _check_duration(duration_s: float) -> None:
    if not np.isfinite(duration_s) or duration_s <= 0:
        raise ValueError(f"duration_s must be > 0, got {duration_s}")


def _check_blend(blend_s: float, duration_s: float) -> None:
    if not 0 <= blend_s <= duration_s:
        raise ValueError(f"blend_s must be in [0, {duration_s:g}] s (at most the segment's duration), "
                         f"got {blend_s}")


@dataclass(frozen=True)
class Translation:
    """Move along ``vector_m`` (world frame) [m] in ``duration_s`` [s].

    ``blend_s`` [s] >= 0: start that long before the previous segment ends
    (0: rest to rest; see :class:`Path`).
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
            raise ValueError(f"vector_m must be 3 finite numbers, got {self.vector_m}")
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
            raise ValueError(f"axis must be a non-zero 3-vector, got {self.axis}")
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
            raise ValueError(f"{names[k]}: blend_s must be 0 for {where} (nothing moving to blend with), "
                             f"got {blend}")
        limit = min(s.duration_s, previous.duration_s)
        if not 0 <= blend <= limit:
            raise ValueError(f"{names[k]}: blend_s must be in [0, {limit:g}] s (at most this segment's and "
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
    Rk = np.stack([rotation_about(e, th) for th in q])

    def turn(x: np.ndarray) -> np.ndarray:
        return np.einsum("sij,sj->si", Rk, x)

    p = c + turn(state.p_m - c)
    r = p - c  # G - C, world frame
    w, al = np.outer(dq, e), np.outer(ddq, e)
    omega_before, v_before = turn(state.omega_rad_s), turn(state.v_m_s)
    return PathState(
        R_world_object=Rk @ state.R_world_object,
        p_m=p,
        v_m_s=np.cross(w, r) + v_before,
        a_m_s2=turn(state.a_m_s2) + np.cross(al, r) + np.cross(w, np.cross(w, r)) + 2 * np.cross(w, v_before),
        omega_rad_s=w + omega_before,
        alpha_rad_s2=al + np.cross(w, omega_before) + turn(state.alpha_rad_s2),
        theta_rad=state.theta_rad + q,
    )


@dataclass(frozen=True)
class Path:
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
    gravity_world: np.ndarray = field(default_factory=lambda: GRAVITY_WORLD.copy())
    name: str = ""

    def __post_init__(self) -> None:
        segments = tuple(self.segments)
        if not segments:
            raise ValueError("a path needs at least one segment")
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

    def scaled(self, time_scale: float) -> "Path":
        """The same path with the moving segments' durations and blends multiplied (holds unchanged)."""
        if not time_scale > 0:
            raise ValueError(f"time_scale must be > 0, got {time_scale}")
        segments = tuple(s if isinstance(s, Hold) else
                         replace(s, duration_s=s.duration_s * time_scale, blend_s=s.blend_s * time_scale)
                         for s in self.segments)
        return Path(segments, self.gravity_world, self.name)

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


# --- sampled trajectories (CSV) -------------------------------------------------------

#: Columns of a trajectory CSV: time [s], position of G in the world [m] and the
#: quaternion of ``R_world_object``, scalar first.
CSV_COLUMNS = ("t_s", "x_m", "y_m", "z_m", "qw", "qx", "qy", "qz")


def quaternion_from_matrix(R: np.ndarray) -> np.ndarray:
    """Quaternions ``(w, x, y, z)`` of rotation matrices ``(..., 3, 3)``."""
    from scipy.spatial.transform import Rotation as SciRotation

    xyzw = SciRotation.from_matrix(np.asarray(R).reshape(-1, 3, 3)).as_quat()
    return np.column_stack([xyzw[:, 3], xyzw[:, :3]]).reshape(np.shape(R)[:-2] + (4,))


def write_trajectory_csv(path: str | FilePath, t_s: np.ndarray, p_world_m: np.ndarray,
                         R_world_object: np.ndarray) -> FilePath:
    """Write a sampled pose as a trajectory CSV (columns :data:`CSV_COLUMNS`), atomically."""
    from .io import atomic_path

    q = quaternion_from_matrix(R_world_object)
    with atomic_path(path) as tmp, tmp.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(CSV_COLUMNS)
        for k in range(len(t_s)):
            writer.writerow([repr(float(t_s[k]))] + [repr(float(v)) for v in p_world_m[k]]
                            + [repr(float(v)) for v in q[k]])
    return FilePath(path)


def read_trajectory_csv(path: str | FilePath) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read a trajectory CSV.

    Returns
    -------
    t_s : (S,) array
    p_world_m : (S, 3) array
    q_wxyz : (S, 4) array
        Unit quaternions of ``R_world_object`` (normalised here).

    Raises
    ------
    ValueError
        Missing columns, non-numeric values, fewer than 6 samples, times not
        strictly increasing or a zero quaternion; the message names the file.
    """
    path = FilePath(path)
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot read: {exc}") from None
    if not rows:
        raise ValueError(f"{path}: empty file")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in CSV_COLUMNS if c not in header]
    if missing:
        raise ValueError(f"{path}: missing column(s) {', '.join(missing)} (need {', '.join(CSV_COLUMNS)})")
    cols = [header.index(c) for c in CSV_COLUMNS]
    try:
        data = np.array([[float(r[c]) for c in cols] for r in rows[1:] if any(x.strip() for x in r)])
    except (ValueError, IndexError) as exc:
        raise ValueError(f"{path}: bad number: {exc}") from None
    if len(data) < 6:
        raise ValueError(f"{path}: a trajectory needs at least 6 samples, got {len(data)}")
    if not np.all(np.isfinite(data)):
        raise ValueError(f"{path}: values must be finite")
    t = data[:, 0]
    if np.any(np.diff(t) <= 0):
        raise ValueError(f"{path}: t_s must be strictly increasing")
    q = data[:, 4:8]
    norm = np.linalg.norm(q, axis=1)
    if np.any(norm < 1e-9):
        raise ValueError(f"{path}: zero quaternion at t = {t[np.argmin(norm)]} s")
    return t, data[:, 1:4], q / norm[:, None]


@dataclass(frozen=True)
class SampledTrajectory:
    """A pose sampled in time, interpolated with splines.

    Parameters
    ----------
    t_s : (S,) array
        Sample times [s], strictly increasing; shifted so that the trajectory starts at 0.
    p_world_m : (S, 3) array
        Position of the centre of mass G in the world [m].
    q_wxyz : (S, 4) array
        Quaternions of ``R_world_object``, scalar first.
    gravity_world : (3,) array
        Gravity in the world frame [m/s^2].
    """

    t_s: np.ndarray
    p_world_m: np.ndarray
    q_wxyz: np.ndarray
    gravity_world: np.ndarray = field(default_factory=lambda: GRAVITY_WORLD.copy())

    def __post_init__(self) -> None:
        t = np.asarray(self.t_s, dtype=float)
        object.__setattr__(self, "t_s", t - t[0])
        object.__setattr__(self, "p_world_m", np.asarray(self.p_world_m, dtype=float))
        object.__setattr__(self, "q_wxyz", np.asarray(self.q_wxyz, dtype=float))
        object.__setattr__(self, "gravity_world", np.asarray(self.gravity_world, dtype=float))

    @classmethod
    def from_csv(cls, path: str | FilePath, time_scale: float = 1.0) -> "SampledTrajectory":
        """Read a trajectory CSV; ``time_scale`` multiplies every time (slower for > 1)."""
        if not time_scale > 0:
            raise ValueError(f"time_scale must be > 0, got {time_scale}")
        t, p, q = read_trajectory_csv(path)
        return cls(t * time_scale, p, q)

    @property
    def total_s(self) -> float:
        return float(self.t_s[-1])

    def _splines(self):
        from scipy.interpolate import make_interp_spline
        from scipy.spatial.transform import Rotation as SciRotation
        from scipy.spatial.transform import RotationSpline

        q = self.q_wxyz[:, [1, 2, 3, 0]]
        return (make_interp_spline(self.t_s, self.p_world_m, k=5),
                RotationSpline(self.t_s, SciRotation.from_quat(q)))

    def kinematics_at(self, t_s: np.ndarray, side: np.ndarray | None = None) -> Kinematics:
        t_s = np.asarray(t_s, dtype=float)
        side = np.zeros(len(t_s), int) if side is None else np.asarray(side)
        pos, rot = self._splines()
        R = rot(t_s).as_matrix()
        # RotationSpline's rates are those of the rotating (object) frame.
        omega_G, alpha_G = rot(t_s, 1), rot(t_s, 2)
        a_G = np.einsum("sji,sj->si", R, pos(t_s, 2))
        g_G = np.einsum("sji,j->si", R, self.gravity_world)
        theta = np.linalg.norm((rot(t_s) * rot(np.zeros(1)).inv()).as_rotvec(), axis=1)
        return Kinematics(t_s, side, theta, R, omega_G, alpha_G, a_G, g_G)

    def sample(self, dt_s: float) -> Kinematics:
        t, side = time_grid(self.total_s, dt_s, np.zeros(0))
        return self.kinematics_at(t, side)


# --- path files -----------------------------------------------------------------------


def builtin_path_names() -> list[str]:
    """Names of the built-in paths (``polypus/scenarios/paths/*.toml``), sorted."""
    from importlib import resources

    folder = resources.files("polypus") / "scenarios" / "paths"
    return sorted(p.name.removesuffix(".toml") for p in folder.iterdir() if p.name.endswith(".toml"))


def read_path_toml(name_or_path: str) -> tuple[dict, str]:
    """Raw TOML data of a built-in path (by name) or a path file, and its source label."""
    import tomllib
    from importlib import resources

    file = FilePath(name_or_path)
    if file.suffix == ".toml" or file.exists():
        if not file.is_file():
            raise ValueError(f"{file}: no such path file")
        try:
            text, source = file.read_text(encoding="utf-8"), str(file)
        except (OSError, UnicodeDecodeError) as exc:
            raise ValueError(f"{file}: cannot read: {exc}") from None
    else:
        if name_or_path not in builtin_path_names():
            raise ValueError(f"unknown path {name_or_path!r}: not a file and not a built-in path "
                             f"({', '.join(builtin_path_names())})")
        text = (resources.files("polypus") / "scenarios" / "paths" / f"{name_or_path}.toml").read_text(
            encoding="utf-8")
        source = name_or_path
    try:
        return tomllib.loads(text), source
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{source}: not valid TOML: {exc}") from None


def path_from_spec(spec, time_scale: float = 1.0) -> Path:
    """Build a :class:`Path` from a scenario's ``[motion] type = "path"`` (mm and degrees -> SI)."""
    segments = []
    for s in spec.segments:
        if s.type == "hold":
            segments.append(Hold(s.duration_s, s.name))
            continue
        law = motion_law(s.law, s.t1_fraction, s.t2_fraction)
        if s.type == "translation":
            segments.append(Translation(np.asarray(s.vector_mm) * 1e-3, s.duration_s, law, s.name,
                                        s.blend_s))
        else:
            segments.append(Rotation(np.asarray(s.axis), np.asarray(s.point_mm) * 1e-3,
                                     np.deg2rad(s.angle_deg), s.duration_s, law, s.name, s.blend_s))
    path = Path(tuple(segments), name=spec.source or "")
    return path if time_scale == 1.0 else path.scaled(time_scale)


def motion_from_spec(spec, time_scale: float = 1.0) -> Path | SampledTrajectory:
    """The :class:`Path` or :class:`SampledTrajectory` of a scenario's ``[motion]``.

    ``time_scale`` multiplies the moving segments' durations and blends (not
    the holds) of a path, and every time of a sampled trajectory.
    """
    if spec.type == "path":
        return path_from_spec(spec, time_scale)
    if spec.type == "trajectory":
        return SampledTrajectory.from_csv(spec.file, time_scale)
    raise ValueError(f"motion.type {spec.type!r} is not a path or a sampled trajectory")
