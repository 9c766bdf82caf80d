"""Time-optimal retiming: the fastest timing of a scenario's path that the cups hold with S.

The geometric path is kept and only its timing changes. It is parameterised by
the original time ``s`` (the scenario's own timing is ``s(t) = t``), which suits
every motion type (the paper's rotation, a path with blends, a sampled
trajectory, a robot's joint trajectory): in the original timing the object
moves with velocity ``v(s)``, angular velocity ``omega(s)``, acceleration
``a(s)`` and angular acceleration ``alpha(s)``. Retimed by ``s(t)``,

    omega = omega(s) s',   alpha = alpha(s) s'^2 + omega(s) s'',
    a_G   = a(s) s'^2 + v(s) s''

(the ``omega x I omega`` term scales with ``s'^2`` too), so the required wrench
(:func:`polypus.mvf.problem.required_wrench`) is affine in ``(u, x) = (s'',
s'^2)``: ``w = A(s) u + B(s) x + C(s)``. ``B`` is the wrench of the original
kinematics less gravity, ``A`` that of a unit path acceleration from rest (the
velocity in the acceleration slots), ``C`` that of gravity alone: three
evaluations of the package's own required wrench give them exactly.

The MVF is convex (and positively homogeneous) in the wrench, so at each
point ``{(u, x): MVF(w) <= capacity / S}`` is convex; it is computed as a
polygon from exact boundary points (:mod:`polypus.studies.reachability`,
rays solved by the MVF solver in batches) and TOPP-RA's reachability passes
give the fastest profile on the grid. Where the original is at rest
(``v = omega = 0``, e.g. at the ends of a rest-to-rest move) the speed ``s'``
is free, so the retimed motion starts and stops at rest like the original.
Static holds keep their durations. Joint velocity and acceleration limits of
a robot (``|q'(s)| s' <= v_max``, ``|q'(s) u + q''(s) x| <= a_max``) are
half-planes that cut the polygons.

Why the result is safe: each polygon lies inside the true set (its vertices
are evaluated inside points, the set is convex), the interpolation scheme
holds the constraint at both ends of every grid interval with the interval's
constant ``s''``, and between grid points the wrench deviates from its
chord by O(Δ²). :func:`check_retimed` re-solves the retimed motion at the
nodes and between them.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..cups import Cup, check_safety_factor, check_vacuum_kPa
from ..defaults import DEFAULT_SAFETY_FACTOR, DEFAULT_SOLVER, DEFAULT_VACUUM_KPA, RETIME_GRID_POINTS
from ..exceptions import CannotHoldError, InputError
from ..geometry.bodies import Body
from ..motion.kinematics import Kinematics
from ..motion.paths import Hold, MotionPath
from ..motion.planar import PivotRotation
from ..motion.sampled import SampledTrajectory
from ..mvf.problem import required_wrench
from ..mvf.registry import resolve_solver, solve_mvf
from ..contact import ContactSettings, solve_contact
from ..pipeline import check_active, prepare
from ..scenario.build import build_contact, build_motion, with_contact_model
from ..scenario.schema import Scenario
from . import admissible as adm
from . import reachability as ra

#: Contact models the retiming takes: each admissible set costs ~250 MVF solves per grid point, which
#: the cone programs (rigid: the fast solver; compliant: Clarabel) and the closed form (elastic) afford;
#: ``stable`` (a mixed-integer program per step) does not.
CONTACT_MODELS = ("rigid", "compliant", "elastic")
#: Most rounds of lowering the speed where the MVF between two nodes exceeds the limit.
MAX_REPAIRS = 30
#: Times the speed cap is widened (x 16) where the profile reaches it.
SPEED_CAP_RETRIES = 3
#: Relative excess at an interval's middle that the repair removes (the O(Δ²) error of the grid below it).
MIDPOINT_RTOL = 1e-4


# --------------------------------------------------------------------- the path's rates

def object_rates(motion, t_s: np.ndarray, side: np.ndarray) -> tuple[Kinematics, np.ndarray, np.ndarray]:
    """Kinematics, world velocity of G [m/s] and world position of G [m] at original times ``t_s``.

    A motion may say its own velocity (``rates_at(t_s, side)``, as a robot
    trajectory does); the package's motions are handled here.
    """
    t_s, side = np.asarray(t_s, dtype=float), np.asarray(side)
    if hasattr(motion, "rates_at"):
        return motion.rates_at(t_s, side)
    if isinstance(motion, MotionPath):
        st = motion.state_at(t_s, side)
        return motion.kinematics_at(t_s, side), st.v_m_s, st.p_m
    k = motion.kinematics_at(t_s, side)
    if isinstance(motion, PivotRotation):
        r_CG = -motion.pivot_G  # G - C, object frame (fixed)
        v_world = np.einsum("sij,sj->si", k.R_world_object, np.cross(k.omega_G, r_CG))
        return k, v_world, motion.pose_at(t_s)[0]
    if isinstance(motion, SampledTrajectory):
        if motion.rates is not None:
            raise InputError("motion.file: a trajectory with rate columns is already timed; retime the motion "
                             "it was made from")
        pos, _ = motion._splines()
        return k, pos(t_s, 1), pos(t_s)
    raise InputError(f"motion: cannot retime a {type(motion).__name__}")


def static_holds(motion) -> list[tuple[float, float]]:
    """Intervals of original time where the object rests by design (they keep their durations) [s]."""
    if isinstance(motion, PivotRotation):
        law = motion.law
        out = [(0.0, law.hold_before_s)] if law.hold_before_s > 0 else []
        if law.hold_after_s > 0:
            out.append((law.hold_before_s + law.duration_s, law.total_s))
        return out
    if isinstance(motion, MotionPath):
        return [(float(a), float(b)) for s, a, b in zip(motion.segments, motion.start_times_s, motion.end_times_s)
                if isinstance(s, Hold)]
    return []


def moving_pieces(total_s: float, holds: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The intervals of original time outside the static holds [s]."""
    pieces, t = [], 0.0
    for a, b in sorted(holds):
        if a > t + 1e-12:
            pieces.append((t, a))
        t = max(t, b)
    if total_s > t + 1e-12:
        pieces.append((t, total_s))
    return pieces


def wrench_coefficients(body: Body, k: Kinematics, v_world: np.ndarray) -> tuple[np.ndarray, ...]:
    """``A, B, C`` (each (S, 6), object frame) of ``w = A s'' + B s'^2 + C`` (see the module docstring)."""
    m, I = body.mass_kg, body.inertia_G
    z = np.zeros_like(k.g_G)
    v_G = np.einsum("sji,sj->si", k.R_world_object, v_world)  # R^T v
    A = required_wrench(m, I, v_G, z, z, k.omega_G)
    B = required_wrench(m, I, k.a_G, z, k.omega_G, k.alpha_G)
    C = required_wrench(m, I, z, k.g_G, z, z)
    return A, B, C


def _grid(a: float, b: float, n: int, switching_s: np.ndarray) -> np.ndarray:
    """``n`` even points on [a, b] plus the switching times inside (where the kinematics jump)."""
    sw = switching_s[(switching_s > a) & (switching_s < b)]
    g = np.sort(np.concatenate([np.linspace(a, b, max(n, 2)), sw]))
    return g[np.concatenate([[True], np.diff(g) > 1e-9 * max(1.0, b)])]


# ---------------------------------------------------------------------------- result

@dataclass(frozen=True)
class RetimeResult:
    """The time-optimal profile of a scenario's path.

    Attributes
    ----------
    scenario : Scenario
    s_nodes : list of (N_j + 1,) arrays
        Grid of each moving piece, in original time [s].
    x : list of arrays
        ``s'^2`` at the nodes of each piece (the speed-up squared) [-].
    u : list of arrays
        ``s''`` on each interval of each piece [1/s].
    t_start : list of float
        Retimed start of each piece [s] (holds before it included).
    motion_time_s, total_time_s : float
        Retimed time without / with the static holds [s].
    original_motion_time_s, original_total_time_s : float
    limit_N : float
        ``capacity / S`` [N].
    capacity_N, safety_factor : float
    cup : str
    planning_s : float
        Wall time of :func:`retime` [s].
    grid_points : int
        Nodes of the grid (switching times included).
    solver : str
    speed_capped : bool
        Whether the profile reached the speed cap somewhere (then it is not
        the optimum but a lower bound on the speed; it does not happen on a
        path that must stop, see :func:`retime`).
    joint_limits : bool
    """

    scenario: Scenario
    s_nodes: list
    x: list
    u: list
    t_start: list
    motion_time_s: float
    total_time_s: float
    original_motion_time_s: float
    original_total_time_s: float
    limit_N: float
    capacity_N: float
    safety_factor: float
    cup: str
    planning_s: float
    grid_points: int
    solver: str
    speed_capped: bool
    joint_limits: bool = False

    def node_times(self) -> list[np.ndarray]:
        """Retimed time of every node of every piece [s]: ``Δt = 2 Δs / (sqrt(x_i) + sqrt(x_i+1))``."""
        out = []
        for s, x, t0 in zip(self.s_nodes, self.x, self.t_start):
            sq = np.sqrt(x)
            out.append(t0 + np.concatenate([[0.0], np.cumsum(2 * np.diff(s) / (sq[:-1] + sq[1:]))]))
        return out


def _mvf_function(p_G: np.ndarray, n_G: np.ndarray, mu: float, solver: str, contact: ContactSettings):
    """``wrenches -> MVF`` with the named solver; the fast one on one thread for small batches.

    A parallel call costs a fixed ~1 ms or more (far more on a busy machine),
    and the passes make a few dozen calls of a few thousand problems each.
    """
    if not contact.same_as_paper_model(n_G):
        return lambda w: solve_contact(p_G, n_G, mu, w, contact).mvf_N
    if solver == "fast":
        from ..mvf.fast import solve_mvf_fast

        return lambda w: solve_mvf_fast(p_G, n_G, mu, w, threads=1 if len(w) < 20_000 else None).mvf_N
    return lambda w: solve_mvf(p_G, n_G, mu, w, solver).mvf_N


def check_contact(contact: str | None) -> str | None:
    """The contact model's name (None: the scenario's) if the retiming takes it, else an :class:`InputError`."""
    if contact is not None and contact not in CONTACT_MODELS:
        why = ("stable solves a mixed-integer program per step, too slow for the ~10^5 solves of a retiming"
               if contact == "stable" else f"unknown contact model {contact!r}")
        raise InputError(f"--contact: {why}; retime takes {', '.join(CONTACT_MODELS)}")
    return contact


def retime(
    scenario: Scenario,
    cup: Cup,
    vacuum_kPa: float = DEFAULT_VACUUM_KPA,
    safety_factor: float = DEFAULT_SAFETY_FACTOR,
    solver: str = DEFAULT_SOLVER,
    grid_points: int = RETIME_GRID_POINTS,
    joint_limits: bool = False,
    contact: str | None = None,
    directions: int = 7,
) -> RetimeResult:
    """Fastest timing of the scenario's path with MVF <= capacity / S at every point.

    Parameters
    ----------
    scenario : Scenario
    cup : Cup
    vacuum_kPa : float
        Gauge vacuum [kPa].
    safety_factor : float
        ``S >= 1``.
    solver : str
        MVF solver for the admissible sets.
    grid_points : int
        Grid points along the moving parts (switching times are added).
    joint_limits : bool
        Also respect the joint velocity and acceleration limits (robot motions).
    contact : str
        Contact model (``"rigid"``: the cone program of :mod:`polypus.mvf`).
    directions : int
        Initial rays per admissible set (refined where the boundary bends).

    Raises
    ------
    CannotHoldError
        Where the cups cannot hold the object even at rest somewhere on the path.
    InputError
        Bad parameters, a motion that cannot be retimed, joint limits without a robot.
    """
    t_clock = time.perf_counter()
    check_vacuum_kPa(vacuum_kPa)
    check_safety_factor(safety_factor)
    # The model travels with the scenario, so the uniform scaling and the check of the result use it too.
    scenario = with_contact_model(scenario, check_contact(contact))
    check_contact(scenario.contact.model)  # a scenario's own [contact] table too
    if not 8 <= grid_points <= 100_000:
        raise InputError(f"grid_points must be in [8, 100000], got {grid_points}")
    solver = resolve_solver(solver)
    capacity = cup.capacity_N(vacuum_kPa)
    limit = capacity / safety_factor
    prepared = prepare(scenario)
    check_active(prepared.grasp, scenario.name)
    motion = build_motion(scenario)
    if joint_limits and not hasattr(motion, "joint_limit_planes"):
        raise InputError("--joint-limits: only a robot motion ([motion] type = \"robot\") has joint limits")
    g = prepared.grasp
    mvf_of = _mvf_function(g.active_p_G, g.active_n_G, scenario.mu, solver, build_contact(scenario))

    holds = static_holds(motion)
    pieces = moving_pieces(motion.total_s, holds)
    moving = sum(b - a for a, b in pieces)
    grids = [_grid(a, b, int(round(grid_points * (b - a) / moving)), np.asarray(motion.switching_times_s))
             for a, b in pieces]
    s_all = np.concatenate(grids)
    P = len(s_all)
    k_m, v_m, _ = object_rates(motion, s_all, -np.ones(P, int))
    k_p, v_p, _ = object_rates(motion, s_all, np.ones(P, int))
    Am, Bm, Cm = wrench_coefficients(prepared.body, k_m, v_m)
    Ap, Bp, Cp = wrench_coefficients(prepared.body, k_p, v_p)
    # One set per node; a second (the left limit) where the kinematics jump.
    both_m, both_p = np.hstack([Am, Bm, Cm]), np.hstack([Ap, Bp, Cp])
    jump = np.flatnonzero(np.any(np.abs(both_m - both_p) > 1e-12 * (1 + np.abs(both_p)), axis=1))
    A, B, C = (np.vstack([p, m[jump]]) for p, m in ((Ap, Am), (Bp, Bm), (Cp, Cm)))
    f_c = mvf_of(C)
    if np.any(~(f_c <= limit)):
        bad = int(np.argmax(np.where(np.isfinite(f_c), f_c, np.inf)))
        where = s_all[bad] if bad < P else s_all[jump[bad - P]]
        worst = "no finite vacuum" if not np.isfinite(f_c[bad]) else f"MVF {f_c[bad]:.2f} N"
        raise CannotHoldError(f"{scenario.name}: cup {cup.name} cannot hold the object even at rest at t = "
                              f"{where:.4f} s of the original motion: {worst} > capacity / S = {limit:.2f} N")
    f_mc = mvf_of(-C)

    # Scales: the largest s'^2 at zero path acceleration; |s''| can never exceed x_cap / (2 Δ).
    big = 1e9
    X = adm.ray_boundaries(mvf_of, f_c, f_mc, C, B, limit, big)
    finite = X < big
    x_cap = 1e4 * float(X[finite].max()) if finite.any() else 1e6
    speed_bound = motion.speed_cap(s_all) if joint_limits else np.inf
    d_local = np.concatenate([_local_spacing(gr) for gr in grids])
    d_local = np.concatenate([d_local, d_local[jump]])
    nodes = np.concatenate([s_all, s_all[jump]])
    # Refinement on every 8th node, each piece's ends and the left limits at jumps; the rest interpolate.
    coarse = np.zeros(len(A), dtype=bool)
    coarse[P:] = True
    first = np.concatenate([[0], np.cumsum([len(gr) for gr in grids])[:-1]])
    for st, gr in zip(first, grids):
        coarse[st:st + len(gr):8] = True
        coarse[st + len(gr) - 1] = True
    sets = _Sets(mvf_of, A, B, C, f_c, f_mc, X, d_local, limit, directions,
                 motion.joint_limit_planes(nodes) if joint_limits else None, P, jump, coarse)
    ends = [(None if _at_rest(v_p[st], k_p.omega_G[st]) else 1.0,
             None if _at_rest(v_m[st + len(gr) - 1], k_m.omega_G[st + len(gr) - 1]) else 1.0)
            for gr, st in zip(grids, np.concatenate([[0], np.cumsum([len(gr) for gr in grids])[:-1]]))]
    # A straight stretch has no speed limit of its own: where the profile reaches the box, widen it.
    for _attempt in range(SPEED_CAP_RETRIES + 1):
        x_cap = min(x_cap, speed_bound)
        xs, us = _profile(sets, x_cap, grids, ends, motion, prepared.body, limit, joint_limits, scenario.name)
        if max(float(x.max()) for x in xs) < x_cap * (1 - 1e-9) or x_cap >= speed_bound:
            break
        x_cap *= 16.0
    speed_capped = max(float(x.max()) for x in xs) >= x_cap * (1 - 1e-9)
    t_start, t_run, motion_time, prev_end = [], 0.0, 0.0, 0.0
    for (a, b), grid, x in zip(pieces, grids, xs):
        t_run += sum(hb - ha for ha, hb in holds if ha >= prev_end - 1e-12 and hb <= a + 1e-12)
        t_start.append(t_run)
        sq = np.sqrt(x)
        dur = float(np.sum(2 * np.diff(grid) / (sq[:-1] + sq[1:])))
        motion_time += dur
        t_run += dur
        prev_end = b
    t_run += sum(hb - ha for ha, hb in holds if ha >= prev_end - 1e-12)
    return RetimeResult(scenario, grids, xs, us, t_start, motion_time, t_run, moving, motion.total_s, limit,
                        capacity, safety_factor, cup.name, time.perf_counter() - t_clock, P, solver, speed_capped,
                        joint_limits)


@dataclass
class _Sets:
    """Everything needed to build the admissible polygons for a given speed cap."""

    mvf_of: object
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    f_c: np.ndarray
    f_mc: np.ndarray
    X: np.ndarray
    d_local: np.ndarray
    limit: float
    directions: int
    planes: np.ndarray | None
    P: int
    jump: np.ndarray
    coarse: np.ndarray

    def polygons(self, x_cap: float):
        """Right-limit and left-limit polygons of every node (vertices, counts) cut by the box of ``x_cap``."""
        Xs = np.clip(self.X, 1e-6 * x_cap, x_cap)
        u_box = Xs / (2 * self.d_local)
        u_cap = x_cap / (2 * self.d_local.min())
        n = len(self.A)
        sign = np.concatenate([np.ones(n), -np.ones(n)])
        Ue = adm.ray_boundaries(self.mvf_of, np.tile(self.f_c, 2), np.tile(self.f_mc, 2), np.tile(self.C, (2, 1)),
                               sign[:, None] * np.tile(self.A, (2, 1)), self.limit, np.tile(u_box, 2)).reshape(2, -1)
        u_scale = np.clip(Ue.max(axis=0), 1e-6 * u_box, u_box)
        verts, nv = adm.admissible_polygons(self.mvf_of, self.A, self.B, self.C, self.f_c, self.f_mc, self.limit,
                                           u_scale, Xs, u_cap, x_cap, self.directions,
                                           coarse=self.coarse)
        if self.planes is not None:
            verts, nv = ra.clip_polygons(verts, nv, self.planes)
        P = self.P
        poly_p, nv_p = verts[:P], nv[:P]
        poly_m, nv_m = poly_p.copy(), nv_p.copy()
        poly_m[self.jump], nv_m[self.jump] = verts[P:], nv[P:]
        return poly_m, nv_m, poly_p, nv_p


def _profile(sets: _Sets, x_cap: float, grids, ends, motion, body: Body, limit: float, joint_limits: bool,
             name: str) -> tuple[list, list]:
    """The reachability passes on every moving piece, then the midpoint repair (see :func:`retime`)."""
    poly_m, nv_m, poly_p, nv_p = sets.polygons(x_cap)
    starts = np.concatenate([[0], np.cumsum([len(gr) for gr in grids])[:-1]]).astype(int)

    def passes(j: int) -> tuple[np.ndarray, np.ndarray]:
        sl = slice(starts[j], starts[j] + len(grids[j]))
        status, idx, x, u, _ = ra.solve_passes(poly_m[sl], nv_m[sl], poly_p[sl], nv_p[sl], np.diff(grids[j]),
                                                ends[j][0], ends[j][1], x_cap)
        if status != 0:
            raise CannotHoldError(f"{name}: no timing of the path keeps the MVF within capacity / S = "
                                  f"{limit:.2f} N (stuck at t = {grids[j][max(idx, 0)]:.4f} s of the original motion)")
        return x, u

    xs, us = map(list, zip(*(passes(j) for j in range(len(grids)))))
    # Repair: where the MVF between two nodes exceeds the limit (fast variation of the path within an
    # interval, e.g. near a rest point of a smooth law), lower the speed allowed at both nodes and redo.
    for _round in range(MAX_REPAIRS):
        ratios = _midpoint_violations(motion, body, sets.mvf_of, grids, xs, us, limit, joint_limits)
        if all(np.all(r <= 1 + MIDPOINT_RTOL) for r in ratios):
            break
        cap = np.zeros((sets.P, 1, 3))
        cap[:, 0] = (0.0, 1.0, 1e300)
        for j, r in enumerate(ratios):
            for i in np.flatnonzero(r > 1 + MIDPOINT_RTOL):
                factor = max(0.5, 1.0 - 4.0 * (r[i] - 1.0))
                for node in (i, i + 1):
                    cap[starts[j] + node, 0, 2] = min(cap[starts[j] + node, 0, 2], factor * xs[j][node])
        cap_m = cap.copy()
        poly_p, nv_p = ra.clip_polygons(poly_p, nv_p, cap)
        poly_m, nv_m = ra.clip_polygons(poly_m, nv_m, cap_m)
        for j, r in enumerate(ratios):
            if np.any(r > 1 + MIDPOINT_RTOL):
                xs[j], us[j] = passes(j)
    return xs, us


def _midpoint_violations(motion, body: Body, mvf_of, grids, xs, us, limit: float,
                         joint_limits: bool) -> list[np.ndarray]:
    """Per piece and interval: the MVF at the interval's middle over the limit (or a joint rate over its limit)."""
    s_mid, x_mid, u_mid, owner = [], [], [], []
    for j, (grid, x, u) in enumerate(zip(grids, xs, us)):
        sq = np.sqrt(x)
        h = 2 * np.diff(grid) / (sq[:-1] + sq[1:])
        tau = 0.5 * h
        s_mid.append(grid[:-1] + sq[:-1] * tau + 0.5 * u * tau**2)
        x_mid.append((sq[:-1] + u * tau) ** 2)
        u_mid.append(u)
        owner.append(np.full(len(u), j))
    s_mid, x_mid, u_mid, owner = map(np.concatenate, (s_mid, x_mid, u_mid, owner))
    k, v, _ = object_rates(motion, s_mid, np.zeros(len(s_mid), int))
    A, B, C = wrench_coefficients(body, k, v)
    f = mvf_of(A * u_mid[:, None] + B * x_mid[:, None] + C)
    ratio = np.where(np.isfinite(f), f / limit, 10.0)
    if joint_limits:
        planes = motion.joint_limit_planes(s_mid)
        lhs = planes[..., 0] * u_mid[:, None] + planes[..., 1] * x_mid[:, None]
        ratio = np.maximum(ratio, np.max(lhs / planes[..., 2], axis=1))
    offsets = np.concatenate([[0], np.cumsum([len(u) for u in us])])
    return [ratio[offsets[j]:offsets[j + 1]] for j in range(len(us))]


def _local_spacing(grid: np.ndarray) -> np.ndarray:
    """The shorter of the two grid intervals around each node [s]."""
    d = np.diff(grid)
    return np.minimum(np.append(d, d[-1]), np.insert(d, 0, d[0]))


def _at_rest(v_world: np.ndarray, omega: np.ndarray, tol: float = 1e-9) -> bool:
    """Whether the original motion rests at this point (then the path speed there is free)."""
    return bool(np.linalg.norm(v_world) <= tol and np.linalg.norm(omega) <= tol)
