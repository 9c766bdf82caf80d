"""Palm placements for the grasp search: random points over faces, placements near sharp edges.

* ``face``: a point drawn uniformly (by area) over a face and a rotation of
  the palm about the normal drawn uniformly over the gripper's symmetry
  (180 deg for two opposite fingers, 90 deg for four);
* ``edge``: a point near a sharp edge, the palm at a random distance from it
  (within the reach of the fingers) and finger 1 across the edge, so that the
  fingers bend onto the next face.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..defaults import MM
from ..exceptions import InputError
from ..geometry.surface import Surface
from ..gripper.model import Gripper
from ..mvf.problem import tangent_basis

#: Fraction of the sampled placements put near sharp edges (when the surface has any).
EDGE_FRACTION = 0.35
#: Rotational symmetry of the palm for 1..4 fingers [rad].
SYMMETRY_RAD = {1: 2 * np.pi, 2: np.pi, 3: 2 * np.pi, 4: np.pi / 2}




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
        raise InputError("every face is forbidden: nowhere to put the palm")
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
        # The random numbers drawn in the order of one placement at a time (the side, the foot, the
        # distance), the geometry then for all of them at once.
        side, r_foot, r_reach = np.zeros(n_edge, dtype=int), np.zeros(n_edge), np.zeros(n_edge)
        for i, k in enumerate(pick):
            sides = [s for s in (0, 1) if edge_ok[usable[k], s]]
            side[i] = sides[rng.integers(len(sides))]
            r_foot[i], r_reach[i] = rng.random(), rng.random()
        t_id = surface.edge_triangles[usable[pick], side]
        a, b, length = a[pick], b[pick], length[pick]
        along = (b - a) / length[:, None]
        inward = np.cross(normals[t_id], along)
        centres = np.asarray(mesh.triangles_center)[t_id]
        inward[((centres - a) * inward).sum(axis=1) < 0] *= -1.0
        foot = a + r_foot[:, None] * (b - a)
        distance = gripper.palm_side_m / 2 + r_reach * (reach - gripper.palm_side_m / 2)
        points = foot + distance[:, None] * inward
        out += [Placement(points[i], -inward[i], int(surface.face_of_triangle[t_id[i]]), "edge")
                for i in range(n_edge)]
    return out
