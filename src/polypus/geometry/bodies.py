"""Rigid bodies: mass properties and surface queries in the object frame.

Every body is described in its object frame Σ_G, whose origin is the centre
of mass G. A body answers two questions: its mass properties (mass, inertia
tensor about G) and, for any point, the closest point of its surface with the
outward normal there and the signed distance (negative inside). The closure of
the fingers uses only the latter, so any body that answers it can be grasped.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..exceptions import InputError
from .prism_kernel import prism_closest


class Body(Protocol):
    """What the rest of polypus needs from a rigid body."""

    mass_kg: float

    @property
    def inertia_G(self) -> np.ndarray:
        """Inertia tensor about the centre of mass, object frame [kg m^2]."""

    def closest_point(self, points_G: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Closest surface points, outward normals there, signed distances [m]."""


def _check_positive(name: str, value: float) -> float:
    if not np.isfinite(value) or value <= 0:
        raise InputError(f"{name} must be > 0, got {value}")
    return float(value)


# --- polygon helpers (2D, vertices counter-clockwise) ---------------------------------


def polygon_area_moments(vertices_xy: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Area, centroid and second moments of area of a simple polygon.

    Parameters
    ----------
    vertices_xy : (V, 2) array
        Vertices in counter-clockwise order [m].

    Returns
    -------
    area : float
        [m^2].
    centroid : (2,) array
        [m].
    J_c : (3,) array
        ``(Jxx, Jyy, Jxy)`` about the centroid, with ``Jxx = ∫ y^2 dA``,
        ``Jyy = ∫ x^2 dA``, ``Jxy = ∫ x y dA`` [m^4].
    """
    x, y = vertices_xy[:, 0], vertices_xy[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cross = x * y1 - x1 * y
    area = cross.sum() / 2.0
    cx = ((x + x1) * cross).sum() / (6.0 * area)
    cy = ((y + y1) * cross).sum() / (6.0 * area)
    jxx = ((y**2 + y * y1 + y1**2) * cross).sum() / 12.0
    jyy = ((x**2 + x * x1 + x1**2) * cross).sum() / 12.0
    jxy = ((x * y1 + 2 * x * y + 2 * x1 * y1 + x1 * y) * cross).sum() / 24.0
    J_c = np.array([jxx - area * cy**2, jyy - area * cx**2, jxy - area * cx * cy])
    return float(area), np.array([cx, cy]), J_c


def _closest_on_polygon(points_xy: np.ndarray, vertices_xy: np.ndarray):
    """Closest boundary point, outward edge normal, distance and inside flag (2D).

    Written per coordinate on (P, E) arrays (no (P, E, 2) temporaries): the
    foot on edge e of point p is a_e + s (b_e - a_e), s the clipped projection.
    """
    a = vertices_xy
    edge = np.roll(vertices_xy, -1, axis=0) - a  # (E, 2)
    edge_len2 = (edge**2).sum(axis=1)
    ex, ey = edge[:, 0], edge[:, 1]
    rx = points_xy[:, 0:1] - a[:, 0]  # (P, E)
    ry = points_xy[:, 1:2] - a[:, 1]
    s = np.clip((rx * ex + ry * ey) / edge_len2, 0.0, 1.0)
    dx = rx - s * ex  # point - foot
    dy = ry - s * ey
    d2 = dx * dx + dy * dy
    nearest = np.argmin(d2, axis=1)
    idx = np.arange(len(points_xy))
    diff = np.column_stack([dx[idx, nearest], dy[idx, nearest]])
    q = points_xy - diff
    d = np.sqrt(d2[idx, nearest])
    edge_normal = np.stack([ey, -ex], axis=1) / np.sqrt(edge_len2)[:, None]
    # Inside or outside from the nearest feature (pseudo-normal test, Baerentzen and Aanaes 2005): the
    # point is inside where its offset from the foot points against the normal of the nearest edge or,
    # where the foot is a vertex, against the sum of the normals of the vertex's two edges. A point on
    # the boundary counts as inside (the cap logic of PolygonPrism gives the same answer either way).
    s_near = s[idx, nearest]
    E = len(vertices_xy)
    start, end = s_near <= 0.0, s_near >= 1.0
    pseudo = edge_normal[nearest].copy()
    pseudo[start] += edge_normal[(nearest[start] - 1) % E]
    pseudo[end] += edge_normal[(nearest[end] + 1) % E]
    inside = (diff * pseudo).sum(axis=1) <= 0.0
    # The edge normal, unless the point is outside and nearest to a vertex: then the
    # direction to the point (taking the edge normal wherever the foot is inside an
    # edge keeps the normal exact for points a few nm off the surface, where the
    # direction of their tiny offset is rounding noise).
    at_vertex = ~inside & (d >= 1e-12) & (start | end)
    with np.errstate(invalid="ignore", divide="ignore"):
        outward = diff / d[:, None]
    normal = np.where(at_vertex[:, None], outward, edge_normal[nearest])
    return q, normal, d, inside


#: Points times polygon edges from which a prism's surface query is the compiled one (a search's
#: closures query ~10^5 points at once, one grasp's ~300).
COMPILED_QUERY_MIN = 20_000


@dataclass(frozen=True)
class PolygonPrism:
    """A homogeneous prism: a simple polygon in the x-y plane extruded along z.

    The polygon is given in any frame; it is shifted so that the object frame
    origin is the centre of mass. Boxes and trapezoids are special cases.

    Parameters
    ----------
    vertices_xy_m : (V, 2) array
        Polygon vertices [m], either orientation (stored counter-clockwise).
    thickness_m : float
        Extrusion length along z [m], centred on z = 0.
    mass_kg : float
        Mass [kg].
    """

    vertices_xy_m: np.ndarray
    thickness_m: float
    mass_kg: float
    offset_m: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        _check_positive("mass_kg", self.mass_kg)
        _check_positive("thickness_m", self.thickness_m)
        v = np.asarray(self.vertices_xy_m, dtype=float)
        if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3:
            raise InputError("vertices must be an array of at least 3 (x, y) points")
        area, centroid, _ = polygon_area_moments(v)
        if abs(area) < 1e-12:
            raise InputError("polygon has zero area")
        if area < 0:
            v = v[::-1]
        object.__setattr__(self, "vertices_xy_m", v - centroid)
        object.__setattr__(self, "offset_m", np.append(centroid, 0.0))

    @property
    def inertia_G(self) -> np.ndarray:
        area, _, (jxx, jyy, jxy) = polygon_area_moments(self.vertices_xy_m)
        rho_t = self.mass_kg / area  # mass per unit area of the polygon
        t2 = self.mass_kg * self.thickness_m**2 / 12.0
        return np.array(
            [
                [rho_t * jxx + t2, -rho_t * jxy, 0.0],
                [-rho_t * jxy, rho_t * jyy + t2, 0.0],
                [0.0, 0.0, rho_t * (jxx + jyy)],
            ]
        )

    def closest_point(self, points_G: np.ndarray):
        """Closest surface points, outward normals, signed distances: the compiled query
        (:mod:`.prism_kernel`, bit for bit :func:`prism_closest_numpy`) for many points, NumPy for
        a few (the closure of one grasp: the first ``polypus solve`` compiles nothing for it)."""
        p = np.atleast_2d(np.asarray(points_G, dtype=float))
        if len(p) * len(self.vertices_xy_m) < COMPILED_QUERY_MIN:  # one grasp: not worth a compilation
            return prism_closest_numpy(p, self.vertices_xy_m, self.thickness_m / 2.0)
        return prism_closest(p, self.vertices_xy_m, self.thickness_m / 2.0)


def prism_closest_numpy(p: np.ndarray, vertices_xy: np.ndarray, half_m: float):
    """The surface query of a prism (polygon ``vertices_xy`` extruded over ``|z| <= half_m``) in NumPy.

    The reference of the compiled query: the closest point of the side wall
    (:func:`_closest_on_polygon`), replaced by the cap's where a cap is nearer.
    """
    half = half_m
    q2, n2, d2, inside = _closest_on_polygon(p[:, :2], vertices_xy)
    z = p[:, 2]
    dz = np.abs(z) - half  # > 0 beyond the caps
    sign_z = np.where(z >= 0, 1.0, -1.0)
    zc = np.clip(z, -half, half)
    q = np.column_stack([q2, zc])
    n = np.column_stack([n2, np.zeros(len(p))])
    sd = d2.copy()

    # Inside the polygon and beyond a cap: the cap is closest.
    cap = inside & (dz > 0)
    q[cap] = np.column_stack([p[cap, :2], sign_z[cap] * half])
    n[cap] = np.column_stack([np.zeros((cap.sum(), 2)), sign_z[cap]])
    sd[cap] = dz[cap]
    # Inside the solid: the nearer of the side wall and the cap.
    solid = inside & (dz <= 0)
    to_cap = solid & (-dz < d2)
    sd[solid] = -np.minimum(d2[solid], -dz[solid])
    q[to_cap] = np.column_stack([p[to_cap, :2], sign_z[to_cap] * half])
    n[to_cap] = np.column_stack([np.zeros((to_cap.sum(), 2)), sign_z[to_cap]])
    # Outside the polygon and beyond a cap: the rim of the cap.
    rim = ~inside & (dz > 0)
    q[rim, 2] = sign_z[rim] * half
    diff = p[rim] - q[rim]
    sd[rim] = np.linalg.norm(diff, axis=1)
    n[rim] = diff / sd[rim, None]
    return q, n, sd


def box(size_m: tuple[float, float, float], mass_kg: float) -> PolygonPrism:
    """A homogeneous box of edges ``(x, y, z)`` [m], centred on its centre of mass."""
    sx, sy, sz = (_check_positive(f"size_m[{i}]", s) for i, s in enumerate(size_m))
    vertices = np.array([[-sx, -sy], [sx, -sy], [sx, sy], [-sx, sy]]) / 2.0
    return PolygonPrism(vertices, sz, mass_kg)


def trapezoid_prism(
    top_m: float, bottom_m: float, height_m: float, thickness_m: float, mass_kg: float
) -> PolygonPrism:
    """An isosceles trapezoid prism: bases along x, the ``top_m`` base at +y.

    Parameters
    ----------
    top_m, bottom_m : float
        Lengths of the upper and lower bases [m].
    height_m : float
        Distance between the bases [m].
    thickness_m : float
        Extrusion along z [m].
    mass_kg : float
        Mass [kg].
    """
    for name, value in (("top_m", top_m), ("bottom_m", bottom_m), ("height_m", height_m)):
        _check_positive(name, value)
    vertices = np.array(
        [[-bottom_m / 2, 0.0], [bottom_m / 2, 0.0], [top_m / 2, height_m], [-top_m / 2, height_m]]
    )
    return PolygonPrism(vertices, thickness_m, mass_kg)


@dataclass(frozen=True)
class Sphere:
    """A homogeneous solid sphere centred on the object frame origin.

    Parameters
    ----------
    radius_m : float
        Radius [m].
    mass_kg : float
        Mass [kg].
    """

    radius_m: float
    mass_kg: float

    def __post_init__(self) -> None:
        _check_positive("radius_m", self.radius_m)
        _check_positive("mass_kg", self.mass_kg)

    @property
    def inertia_G(self) -> np.ndarray:
        return 0.4 * self.mass_kg * self.radius_m**2 * np.eye(3)

    def closest_point(self, points_G: np.ndarray):
        p = np.atleast_2d(np.asarray(points_G, dtype=float))
        r = np.linalg.norm(p, axis=1)
        safe = np.where(r[:, None] > 1e-12, p / np.maximum(r, 1e-12)[:, None], [0.0, 1.0, 0.0])
        return self.radius_m * safe, safe, r - self.radius_m
