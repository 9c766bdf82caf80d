"""Grasp-location search: where on the object should the palm go?

The search samples palm placements over the object's surface, closes the
fingers for each (the scenario's closure settings), solves the MVF along the
scenario's whole trajectory and ranks the placements by their peak MVF.

Placements are of three kinds:

* ``face``: a point drawn uniformly (by area) over a face and a rotation of
  the palm about the normal drawn uniformly over the gripper's symmetry
  (180 deg for two opposite fingers, 90 deg for four);
* ``edge``: a point near a sharp edge, the palm at a random distance from it
  (within the reach of the fingers) and finger 1 across the edge, so that the
  fingers bend onto the next face;
* ``scenario``: the scenario's own grasp (always candidate 0), and
  ``refined``: local moves (shifts along the surface, turns about the normal)
  of the best candidates, kept while they lower the peak.

A *face* is a connected part of the surface without an edge sharper than the
crease angle (30 deg): every flat side of a prism, the whole of a sphere.
Faces are numbered by decreasing area; ``forbid_faces`` keeps the palm and
every active cup off them (delicate surfaces), and ``min_cups`` rejects
placements with fewer active cups.

The required wrench depends only on the body and the motion, so it is computed
once. Placements with the same number of active cups are solved together by the
batched solver of :mod:`polypus.fastmvf` where it is available, otherwise one
by one by :func:`polypus.mvf.solve_mvf`.

Physics note: with point contacts, cups that all lie on one line (a flat grasp
of two straight fingers) cannot produce a moment about that line; along a
3D path such a placement cannot hold, and it is reported with that reason.
A grasp whose cups face each other across the object (fingers wrapping both
sides of a narrow part) can hold by squeezing, with locked hinges and friction,
and may need no vacuum at all: the model allows any compressive cup force.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from .closure import Grasp
from .gripper import Gripper
from .mvf import DEFAULT_SOLVER, equilibrium_matrix, solve_mvf, tangent_basis
from .scenario import Scenario

MM = 1e-3
CREASE_DEG = 30.0
#: Fraction of the sampled placements put near sharp edges (when the surface has any).
EDGE_FRACTION = 0.35
#: Rotational symmetry of the palm for 1..4 fingers [rad].
SYMMETRY_RAD = {1: 2 * np.pi, 2: np.pi, 3: 2 * np.pi, 4: np.pi / 2}
#: Directions that ``forbid_faces`` accepts as names (faces whose normal is within 10 deg).
AXIS_NAMES = {"+x": (1, 0, 0), "-x": (-1, 0, 0), "+y": (0, 1, 0), "-y": (0, -1, 0),
              "+z": (0, 0, 1), "-z": (0, 0, -1)}


# --- the surface: faces and sharp edges -------------------------------------------------


@dataclass(frozen=True)
class Face:
    """A connected part of the surface with no edge sharper than the crease angle.

    Attributes
    ----------
    index : int
        0 = the largest face.
    normal : (3,) array
        Area-weighted mean outward normal (the normal of a flat face).
    area_m2 : float
    centroid_m : (3,) array
        Area-weighted mean of the face's points, object frame [m].
    """

    index: int
    normal: np.ndarray
    area_m2: float
    centroid_m: np.ndarray

    def as_dict(self) -> dict:
        return {"face": self.index, "normal": np.round(self.normal, 4).tolist(),
                "area_m2": round(self.area_m2, 6), "centroid_mm": np.round(self.centroid_m / MM, 1).tolist()}


@dataclass(frozen=True, eq=False)
class Surface:
    """A body's surface mesh, split into faces, with its sharp edges."""

    mesh: object
    face_of_triangle: np.ndarray
    faces: tuple[Face, ...]
    edges: np.ndarray  # (E, 2) vertex ids of the sharp edges
    edge_triangles: np.ndarray  # (E, 2) the two triangles of each sharp edge

    def face_at(self, points_G: np.ndarray) -> np.ndarray:
        """Face of the surface point nearest to each point."""
        import trimesh

        _, _, tri = trimesh.proximity.closest_point(self.mesh, np.atleast_2d(points_G))
        return self.face_of_triangle[np.asarray(tri)]


def surface_of(body, crease_deg: float = CREASE_DEG) -> Surface:
    """Split a body's surface into faces and find its sharp edges."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from .meshes import surface_mesh

    mesh = surface_mesh(body)
    F = len(mesh.faces)
    adj = np.asarray(mesh.face_adjacency)
    sharp = np.asarray(mesh.face_adjacency_angles) > np.deg2rad(crease_deg)
    smooth = adj[~sharp]
    graph = coo_matrix((np.ones(len(smooth)), (smooth[:, 0], smooth[:, 1])), shape=(F, F))
    _, labels = connected_components(graph, directed=False)
    areas = np.asarray(mesh.area_faces)
    normals = np.asarray(mesh.face_normals)
    centres = np.asarray(mesh.triangles_center)
    n_labels = labels.max() + 1
    area = np.bincount(labels, areas, n_labels)
    # Number the faces by decreasing area, ties by centroid (deterministic).
    centroid = np.stack([np.bincount(labels, areas * centres[:, k], n_labels) for k in range(3)], 1)
    centroid /= area[:, None]
    order = np.lexsort((centroid[:, 2], centroid[:, 1], centroid[:, 0], -np.round(area, 9)))
    rank = np.empty(n_labels, int)
    rank[order] = np.arange(n_labels)
    labels = rank[labels]
    faces = []
    for k, old in enumerate(order):
        mask = labels == k
        n = (normals[mask] * areas[mask, None]).sum(axis=0)
        faces.append(Face(k, n / max(np.linalg.norm(n), 1e-12), float(area[old]), centroid[old]))
    return Surface(mesh, labels, tuple(faces), np.asarray(mesh.face_adjacency_edges)[sharp], adj[sharp])


def resolve_faces(names: list[str] | tuple[str, ...], surface: Surface) -> set[int]:
    """Face indices from numbers (``"3"``) or axis directions (``"+y"``: every face facing up).

    Raises
    ------
    ValueError
        An unknown name or a face number out of range.
    """
    out: set[int] = set()
    for name in names:
        key = str(name).strip().lower()
        if key in AXIS_NAMES:
            d = np.array(AXIS_NAMES[key], dtype=float)
            out |= {f.index for f in surface.faces if f.normal @ d > np.cos(np.deg2rad(10))}
            continue
        try:
            k = int(key)
        except ValueError:
            raise ValueError(f"forbidden face {name!r}: give a face number (0..{len(surface.faces) - 1}) "
                             f"or a direction ({', '.join(AXIS_NAMES)})") from None
        if not 0 <= k < len(surface.faces):
            raise ValueError(f"forbidden face {k}: the surface has faces 0..{len(surface.faces) - 1}")
        out.add(k)
    return out


# --- placements ---------------------------------------------------------------------


@dataclass(frozen=True)
class Placement:
    """Where the palm goes: the foot of its centre on the surface and finger 1's direction.

    ``point_G`` is projected onto the surface and ``finger_axis_G`` onto its
    tangent plane by the closure (as a scenario's ``[grasp]``).
    """

    point_G: np.ndarray
    finger_axis_G: np.ndarray
    face: int
    kind: str

    def as_dict(self) -> dict:
        """JSON-ready, with the keys of a scenario's ``[grasp]`` (``point_mm``, ``finger_axis``)."""
        return {"face": int(self.face), "kind": self.kind,
                "point_mm": np.round(self.point_G / MM, 3).tolist(),
                "finger_axis": np.round(self.finger_axis_G, 6).tolist()}


def _uniform_in_triangles(mesh, triangles: np.ndarray, rng) -> np.ndarray:
    """One uniform point in each of the given triangles."""
    corners = np.asarray(mesh.triangles)[triangles]
    r1, r2 = rng.random(len(triangles)), rng.random(len(triangles))
    s = np.sqrt(r1)
    return ((1 - s)[:, None] * corners[:, 0] + (s * (1 - r2))[:, None] * corners[:, 1]
            + (s * r2)[:, None] * corners[:, 2])


def sample_placements(surface: Surface, gripper: Gripper, n: int, rng, forbid: set[int] = frozenset(),
                      edge_fraction: float = EDGE_FRACTION) -> list[Placement]:
    """``n`` random palm placements: over the allowed faces and near their sharp edges."""
    mesh = surface.mesh
    allowed_tri = np.flatnonzero(~np.isin(surface.face_of_triangle, list(forbid)))
    if len(allowed_tri) == 0:
        raise ValueError("every face is forbidden: nowhere to put the palm")
    normals = np.asarray(mesh.face_normals)
    # Edges with at least one allowed side.
    edge_sides = surface.face_of_triangle[surface.edge_triangles] if len(surface.edges) else np.zeros((0, 2))
    edge_ok = ~np.isin(edge_sides, list(forbid)) if len(surface.edges) else np.zeros((0, 2), bool)
    usable = np.flatnonzero(edge_ok.any(axis=1)) if len(edge_ok) else np.zeros(0, int)
    n_edge = int(round(edge_fraction * n)) if len(usable) else 0
    sym = SYMMETRY_RAD[gripper.n_fingers]
    out: list[Placement] = []

    area = np.asarray(mesh.area_faces)[allowed_tri]
    tri = rng.choice(allowed_tri, size=n - n_edge, p=area / area.sum())
    points = _uniform_in_triangles(mesh, tri, rng)
    uv = tangent_basis(normals[tri])
    angle = rng.random(len(tri)) * sym
    axes = np.cos(angle)[:, None] * uv[:, 0] + np.sin(angle)[:, None] * uv[:, 1]
    out += [Placement(points[k], axes[k], int(surface.face_of_triangle[tri[k]]), "face")
            for k in range(len(tri))]

    if n_edge:
        verts = np.asarray(mesh.vertices)
        a, b = verts[surface.edges[usable, 0]], verts[surface.edges[usable, 1]]
        length = np.linalg.norm(b - a, axis=1)
        pick = rng.choice(len(usable), size=n_edge, p=length / length.sum())
        reach = gripper.palm_side_m / 2 + gripper.n_phalanxes * gripper.phalanx_length_m
        for k in pick:
            e = usable[k]
            sides = [s for s in (0, 1) if edge_ok[e, s]]
            side = sides[rng.integers(len(sides))]
            t_id = surface.edge_triangles[e, side]
            n_f = normals[t_id]
            along = (b[k] - a[k]) / length[k]
            inward = np.cross(n_f, along)
            if inward @ (np.asarray(mesh.triangles_center)[t_id] - a[k]) < 0:
                inward = -inward
            foot = a[k] + rng.random() * (b[k] - a[k])
            distance = gripper.palm_side_m / 2 + rng.random() * (reach - gripper.palm_side_m / 2)
            out.append(Placement(foot + distance * inward, -inward, int(surface.face_of_triangle[t_id]), "edge"))
    return out


# --- evaluation ---------------------------------------------------------------------


@dataclass(frozen=True)
class Candidate:
    """One evaluated placement.

    Attributes
    ----------
    placement : Placement
    grasp : Grasp or None
        None where the palm could not be placed.
    feasible : bool
        The grasp holds at every step (and meets ``min_cups`` and the forbidden faces).
    peak_mvf_N : float
        ``inf`` where it cannot hold.
    peak_time_s : float or None
        When the peak occurs (or when holding first fails).
    peak_where : str
        The path segment (or ``theta`` for a planar rotation) at that time.
    reason : str
        ``"ok"`` or why the placement is rejected.
    resolution : str
        ``"full"``: solved on every time step; ``"screen"``: on the screening
        steps only, so ``peak_mvf_N`` is a lower bound; ``""``: not solved.
    """

    placement: Placement
    grasp: Grasp | None
    feasible: bool
    peak_mvf_N: float
    peak_time_s: float | None
    peak_where: str
    reason: str
    resolution: str = ""

    @property
    def active_cups(self) -> int:
        return 0 if self.grasp is None else int(self.grasp.active.sum())

    def row(self, rank: int) -> dict:
        p = self.placement
        g = self.grasp
        return {"rank": rank, "feasible": self.feasible,
                "peak_mvf_N": self.peak_mvf_N if self.feasible else None,
                "peak_time_s": self.peak_time_s, "peak_where": self.peak_where,
                "active_cups": self.active_cups, "face": p.face, "kind": p.kind,
                "point_x_mm": p.point_G[0] / MM, "point_y_mm": p.point_G[1] / MM, "point_z_mm": p.point_G[2] / MM,
                "finger_axis_x": p.finger_axis_G[0], "finger_axis_y": p.finger_axis_G[1],
                "finger_axis_z": p.finger_axis_G[2],
                "normal_x": np.nan if g is None else g.R_G_palm[0, 1],
                "normal_y": np.nan if g is None else g.R_G_palm[1, 1],
                "normal_z": np.nan if g is None else g.R_G_palm[2, 1],
                "resolution": self.resolution, "reason": self.reason}


def collinear(points: np.ndarray, rtol: float = 1e-9) -> bool:
    """True if the points lie on one line (or coincide)."""
    p = np.atleast_2d(points)
    if len(p) < 2:
        return True
    s = np.linalg.svd(p - p.mean(axis=0), compute_uv=False)
    return bool(s[1] <= rtol * max(s[0], 1e-12)) if len(s) > 1 else True


def _fast_batch():
    """The batched solver of :mod:`polypus.fastmvf`, or None where it cannot be imported."""
    try:
        from .fastmvf import solve_mvf_fast_many
    except Exception:  # noqa: BLE001 - any import failure means: use the reference path
        return None
    return solve_mvf_fast_many


def solver_name(solver: str = "auto") -> str:
    """The solver ``"auto"`` stands for: ``"fast"`` where it imports, else the default."""
    if solver != "auto":
        return solver
    return "fast" if _fast_batch() is not None else DEFAULT_SOLVER


def solve_many(p_G: list[np.ndarray], n_G: list[np.ndarray], mu: float, wrench: np.ndarray,
               solver: str = "auto") -> list:
    """MVF along one trajectory for many grasps: batched by cup count where the fast solver exists."""
    solver = solver_name(solver)
    out = [None] * len(p_G)
    if solver == "fast":
        batch = _fast_batch()
        if batch is None:
            raise ValueError("the fast solver is not available (polypus.fastmvf does not import)")
        by_k: dict[int, list[int]] = {}
        for i, p in enumerate(p_G):
            by_k.setdefault(len(p), []).append(i)
        for idx in by_k.values():
            sols = batch(np.stack([p_G[i] for i in idx]), np.stack([n_G[i] for i in idx]), mu,
                         [wrench] * len(idx))
            for i, s in zip(idx, sols):
                out[i] = s
        return out
    return [solve_mvf(p, n, mu, wrench, solver=solver) for p, n in zip(p_G, n_G)]


@dataclass(frozen=True)
class _Problem:
    """Everything a candidate's evaluation needs, built once per search."""

    scenario: Scenario
    gripper: Gripper
    body: object
    surface: Surface
    kinematics: object
    wrench: np.ndarray
    where: list[str]  # segment name (or angle) per step
    forbid: frozenset
    min_cups: int
    solver: str
    screen_steps: np.ndarray
    timing: dict = field(default_factory=lambda: {"closure_s": 0.0, "solve_s": 0.0})


def _where_labels(scenario: Scenario, kinematics) -> list[str]:
    m = scenario.motion
    if m.type == "path":
        from .paths import path_from_spec

        path = path_from_spec(m)
        names = path.segment_names()
        idx = path.segment_index(kinematics.t_s, kinematics.side)
        return [names[i] for i in idx]
    return [f"theta {np.rad2deg(th):.1f} deg" for th in kinematics.theta_rad]


def _close(problem: _Problem, placement: Placement) -> tuple[Grasp | None, str]:
    from .pipeline import build_grasp

    g = problem.scenario.grasp
    spec = problem.scenario.model_copy(update={"grasp": g.model_copy(update={
        "point_mm": tuple(placement.point_G / MM), "finger_axis": tuple(placement.finger_axis_G)})})
    try:
        return build_grasp(spec, problem.gripper, problem.body), "ok"
    except ValueError as exc:
        return None, f"palm cannot be placed: {exc}"


def _close_all(problem: _Problem, placements: list[Placement]) -> list[Candidate]:
    """Close the fingers for every placement; reject those that break a rule (not yet solved)."""
    start = time.perf_counter()
    out = []
    for pl in placements:
        grasp, why = _close(problem, pl)
        if grasp is not None:
            k = int(grasp.active.sum())
            if pl.face in problem.forbid:
                why = f"palm on forbidden face {pl.face}"
            elif k == 0:
                why = "no cup touches the object"
            elif k < problem.min_cups:
                why = f"only {k} active cups (at least {problem.min_cups} required)"
        out.append(Candidate(pl, grasp, False, np.inf, None, "", why, ""))
    pending = [i for i, c in enumerate(out) if c.reason == "ok"]
    if problem.forbid and pending:
        # Every active cup must stay off the forbidden faces.
        faces = problem.surface.face_at(np.vstack([out[i].grasp.active_p_G for i in pending]))
        start = 0
        for i in pending:
            k = out[i].active_cups
            bad = sorted(set(faces[start:start + k].tolist()) & problem.forbid)
            start += k
            if bad:
                out[i] = replace(out[i], reason=f"a cup touches forbidden face {bad[0]}")
    problem.timing["closure_s"] += time.perf_counter() - start
    return out


def _solve(problem: _Problem, candidates: list[Candidate], steps: np.ndarray, resolution: str) -> list[Candidate]:
    """Solve the MVF of the unrejected candidates on the trajectory's samples ``steps``."""
    todo = [i for i, c in enumerate(candidates) if c.grasp is not None and
            (c.reason == "ok" or c.resolution)]
    grasps = [candidates[i].grasp for i in todo]
    start = time.perf_counter()
    solutions = solve_many([g.active_p_G for g in grasps], [g.active_n_G for g in grasps],
                           problem.scenario.mu, problem.wrench[steps], problem.solver)
    problem.timing["solve_s"] += time.perf_counter() - start
    t = problem.kinematics.t_s[steps]
    out = list(candidates)
    for i, g, sol in zip(todo, grasps, solutions):
        if sol.feasible.all():
            s = int(np.argmax(sol.mvf_N))
            out[i] = replace(out[i], feasible=True, peak_mvf_N=float(sol.mvf_N[s]), peak_time_s=float(t[s]),
                             peak_where=problem.where[steps[s]], reason="ok", resolution=resolution)
            continue
        s = int(np.flatnonzero(~sol.feasible)[0])
        why = f"cannot hold from t = {t[s]:.3f} s ({problem.where[steps[s]]})"
        if collinear(g.active_p_G):
            why += f": all {g.active.sum()} active cups lie on one line, which resists no torque about it"
        elif np.linalg.matrix_rank(equilibrium_matrix(g.active_p_G, g.active_n_G)) < 6:
            why += ": the cups cannot produce every wrench"
        out[i] = replace(out[i], feasible=False, peak_mvf_N=np.inf, peak_time_s=float(t[s]),
                         peak_where=problem.where[steps[s]], reason=why, resolution=resolution)
    return out


def evaluate(problem: _Problem, placements: list[Placement]) -> list[Candidate]:
    """Close the fingers for every placement and solve it on the screening samples."""
    return _solve(problem, _close_all(problem, placements), problem.screen_steps, "screen")


def confirm(problem: _Problem, candidates: list[Candidate], top: int = 10, chunk: int = 16) -> list[Candidate]:
    """Rank the candidates, re-solving the best screened ones on every step until the top is exact.

    The screening samples are a subset of the full grid (every switching time
    included), so a screened peak is a lower bound of the full one. Candidates
    are ranked by their best-known peak; while one of the first ``top`` (or of
    the first ``top`` :func:`distinct` ones) is only screened, it is solved in
    full (with others, ``chunk`` at a time) and the ranking redone. The places
    shown are then exact: every candidate below them has a lower bound above.
    """
    full = np.arange(len(problem.kinematics))
    feasible = [c for c in candidates if c.feasible]
    rejected = [c for c in candidates if not c.feasible]
    while True:
        feasible.sort(key=_rank_key)
        wanted = {id(c): c for c in feasible[:top] + distinct(feasible, top) if c.resolution != "full"}
        if not wanted:
            break
        extra = [c for c in feasible if c.resolution != "full" and id(c) not in wanted]
        todo = list(wanted.values()) + extra[:max(0, chunk - len(wanted))]
        done = {id(c) for c in todo}
        solved = _solve(problem, todo, full, "full")
        feasible = [c for c in feasible if id(c) not in done] + [c for c in solved if c.feasible]
        rejected += [c for c in solved if not c.feasible]
    rejected.sort(key=lambda c: (c.grasp is None, -c.active_cups))
    return feasible + rejected


def screening_steps(kinematics, regular_steps: int = 60) -> np.ndarray:
    """Indices of the screening samples: about ``regular_steps`` regular ones and every switching time."""
    regular = np.flatnonzero(kinematics.side == 0)
    stride = max(1, int(round(len(regular) / regular_steps)))
    keep = kinematics.side != 0
    keep[regular[::stride]] = True
    keep[[0, -1]] = True
    return np.flatnonzero(keep)


def _rank_key(c: Candidate):
    return (not c.feasible, c.peak_mvf_N, -c.active_cups)


def _neighbours(c: Candidate, step_m: float, turn_rad: float, surface: Surface) -> list[Placement]:
    """Shifts of the palm along the surface and turns about the normal."""
    u, n = c.grasp.R_G_palm[:, 0], c.grasp.R_G_palm[:, 1]  # finger 1 and the normal at the palm
    v = np.cross(n, u)
    base = c.placement.point_G
    out = [Placement(base + step_m * d, u, -1, "refined") for d in (u, -u, v, -v)]
    out += [Placement(base, np.cos(a) * u + np.sin(a) * v, -1, "refined") for a in (turn_rad, -turn_rad)]
    faces = surface.face_at(np.stack([p.point_G for p in out]))
    return [Placement(p.point_G, p.finger_axis_G, int(f), p.kind) for p, f in zip(out, faces)]


# --- the search ---------------------------------------------------------------------


@dataclass(frozen=True)
class SearchResult:
    """The ranked placements of a search.

    Attributes
    ----------
    scenario : str
    candidates : list of Candidate
        Best first: feasible ones by increasing peak MVF, then the rejected ones.
    surface : Surface
    solver : str
    seconds : float
        Wall time of the search [s].
    steps : int
        Time steps of the trajectory.
    body : Body
    timing : dict
        ``closure_s`` and ``solve_s``: time in the finger closures and the MVF solves [s].
    """

    scenario: str
    candidates: list
    surface: Surface
    solver: str
    seconds: float
    steps: int
    body: object = field(repr=False, default=None)
    timing: dict = field(default_factory=dict)

    @property
    def best(self) -> Candidate:
        return self.candidates[0]

    @property
    def feasible(self) -> list[Candidate]:
        return [c for c in self.candidates if c.feasible]

    def table(self):
        """The full ranking as a pandas DataFrame (one row per candidate)."""
        import pandas as pd

        return pd.DataFrame([c.row(k + 1) for k, c in enumerate(self.candidates)])

    def to_json(self) -> dict:
        """``{"candidates": [{"rank", "peak_mvf_N", "feasible", "placement", ...}], ...}``, best first.

        ``peak_mvf_N`` is null where the placement cannot hold.
        """
        rows = []
        for k, c in enumerate(self.candidates):
            rows.append({"rank": k + 1, "peak_mvf_N": c.peak_mvf_N if c.feasible else None,
                         "feasible": c.feasible, "placement": c.placement.as_dict(),
                         "active_cups": c.active_cups, "peak_time_s": c.peak_time_s,
                         "peak_where": c.peak_where, "reason": c.reason})
        return {"scenario": self.scenario, "solver": self.solver, "evaluated": len(self.candidates),
                "seconds": self.seconds, "steps": self.steps,
                "faces": [f.as_dict() for f in self.surface.faces], "candidates": rows}


def search_grasps(
    scenario: Scenario,
    n_candidates: int = 300,
    forbid_faces: tuple[str, ...] | list[str] = (),
    min_cups: int = 1,
    seed: int = 0,
    solver: str = "auto",
    dt_s: float | None = None,
    refine: bool = True,
    include_scenario: bool = True,
    top: int = 10,
) -> SearchResult:
    """Search the palm placement of least peak MVF along the scenario's trajectory.

    Parameters
    ----------
    scenario : Scenario
        Gives the gripper, body, closure settings, friction and motion; its
        own grasp is candidate 0 (``include_scenario``).
    n_candidates : int
        Placements sampled at random (the refinement adds up to ~90 more).
    forbid_faces : sequence of str
        Face numbers or directions (``"+y"``) the palm and the cups must not touch.
    min_cups : int
        Least number of active cups.
    seed : int
        Seed of the sampling: the same seed gives the same ranking.
    solver : str
        ``"auto"`` (batched fast solver where available), ``"fast"``, or a
        solver name of :func:`polypus.mvf.solve_mvf`.
    dt_s : float, optional
        Time step [s] (default the scenario's).
    refine : bool
        Move the five best placements locally while that lowers their peak.
    include_scenario : bool
        Evaluate the scenario's own grasp too.
    top : int
        Places of the ranking made exact: every candidate is first solved on
        screening steps (about 60 regular ones and every switching time, a
        lower bound of its peak); the best are then solved on every step until
        the first ``top`` cannot change.

    Returns
    -------
    SearchResult
    """
    from .pipeline import build_body, build_gripper, build_kinematics, wrench_along

    if n_candidates < 1:
        raise ValueError(f"n_candidates must be >= 1, got {n_candidates}")
    if min_cups < 1:
        raise ValueError(f"min_cups must be >= 1, got {min_cups}")
    start = time.perf_counter()
    gripper = build_gripper(scenario)
    body = build_body(scenario)
    if min_cups > gripper.n_cups:
        raise ValueError(f"min_cups {min_cups} exceeds the gripper's {gripper.n_cups} cups")
    surface = surface_of(body)
    forbid = frozenset(resolve_faces(list(forbid_faces), surface))
    kinematics = build_kinematics(scenario, dt_s)
    problem = _Problem(scenario, gripper, body, surface, kinematics, wrench_along(body, kinematics),
                       _where_labels(scenario, kinematics), forbid, int(min_cups), solver_name(solver),
                       screening_steps(kinematics))
    rng = np.random.default_rng(seed)
    placements = []
    if include_scenario:
        point = np.asarray(scenario.grasp.point_mm) * MM
        placements.append(Placement(point, np.asarray(scenario.grasp.finger_axis, dtype=float),
                                    int(surface.face_at(point)[0]), "scenario"))
    placements += sample_placements(surface, gripper, n_candidates, rng, set(forbid))
    candidates = evaluate(problem, placements)
    if refine:
        candidates += _refine(problem, candidates)
    candidates = confirm(problem, candidates, top)
    return SearchResult(scenario.name, candidates, surface, problem.solver, time.perf_counter() - start,
                        len(kinematics), body, dict(problem.timing))


def _refine(problem: _Problem, candidates: list[Candidate], seeds: int = 5,
            rounds: int = 3) -> list[Candidate]:
    """Pattern search around the best feasible candidates; returns the new evaluations."""
    best = sorted((c for c in candidates if c.feasible), key=_rank_key)[:seeds]
    step, turn = 0.02, np.deg2rad(10.0)
    added: list[Candidate] = []
    for _ in range(rounds):
        if not best:
            break
        trials = [_neighbours(c, step, turn, problem.surface) for c in best]
        flat = [p for group in trials for p in group]
        evaluated = evaluate(problem, flat)
        added += evaluated
        k = 0
        for i, group in enumerate(trials):
            mine = evaluated[k:k + len(group)]
            k += len(group)
            top = min(mine, key=_rank_key)
            if _rank_key(top) < _rank_key(best[i]):
                best[i] = top
        step, turn = step / 2, turn / 2
    return added


def search_benchmark(n_candidates: int = 1000, scenario: str = "paper-prism-location1", seed: int = 0,
                     solver: str = "auto") -> dict:
    """Speed of the search along a scenario's trajectory (default ``paper-warehouse``).

    A short warm-up run compiles (or loads) the solver first. Returns
    ``{"scenario", "solver", "steps", "candidates", "seconds", "candidates_per_s",
    "seconds_per_1000", "closure_s", "solve_s"}``: the time of ``n_candidates``
    random placements (no refinement), with the time spent in the finger
    closures and in the MVF solves (screening and confirmation).
    """
    from .scenario import load_scenario

    spec = load_scenario(scenario)
    search_grasps(spec, 4, seed=seed + 1, solver=solver, refine=False, include_scenario=False)
    t0 = time.perf_counter()
    result = search_grasps(spec, n_candidates, seed=seed, solver=solver, refine=False, include_scenario=False)
    seconds = time.perf_counter() - t0
    n = len(result.candidates)
    return {"scenario": scenario, "solver": result.solver, "steps": result.steps, "candidates": n,
            "seconds": seconds, "candidates_per_s": n / seconds, "seconds_per_1000": 1000 * seconds / n,
            "closure_s": result.timing["closure_s"], "solve_s": result.timing["solve_s"]}



def distinct(candidates: list[Candidate], n: int = 10, min_distance_m: float = 0.05,
             min_angle_deg: float = 20.0) -> list[Candidate]:
    """The first ``n`` candidates (in order) that differ from every earlier one kept.

    Two placements are the same if their points are closer than
    ``min_distance_m`` and their finger axes (modulo the palm's symmetry, taken
    as 90 deg) within ``min_angle_deg``.
    """
    kept: list[Candidate] = []
    for c in candidates:
        p, a = c.placement.point_G, c.placement.finger_axis_G / np.linalg.norm(c.placement.finger_axis_G)
        same = False
        for k in kept:
            q = k.placement.point_G
            b = k.placement.finger_axis_G / np.linalg.norm(k.placement.finger_axis_G)
            cos = abs(a @ b)
            close_angle = max(cos, np.sqrt(max(0.0, 1 - cos**2))) >= np.cos(np.deg2rad(min_angle_deg))
            if np.linalg.norm(p - q) < min_distance_m and close_angle:
                same = True
                break
        if not same:
            kept.append(c)
            if len(kept) == n:
                break
    return kept
