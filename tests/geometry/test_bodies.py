"""Mass properties and surface queries of the analytic bodies."""

import numpy as np
import pytest

from polypus.geometry.bodies import (PolygonPrism, Sphere, box, polygon_area_moments, prism_closest_numpy,
                                     trapezoid_prism)
from polypus.geometry.prism_kernel import prism_closest


def test_box_inertia_matches_the_textbook(paper_box):
    m, (a, b, c) = 5.0, (0.61, 0.50, 0.10)
    expected = m / 12 * np.diag([b**2 + c**2, a**2 + c**2, a**2 + b**2])
    assert np.allclose(paper_box.inertia_G, expected)


def test_polygon_moments_match_a_monte_carlo_estimate():
    v = np.array([[0.0, 0.0], [0.4, 0.0], [0.4, 0.1], [0.1, 0.1], [0.1, 0.3], [0.0, 0.3]])  # an L
    area, c, J = polygon_area_moments(v)
    assert area == pytest.approx(0.4 * 0.1 + 0.1 * 0.2)
    pts = np.random.default_rng(0).uniform([0, 0], [0.4, 0.3], size=(400_000, 2))
    inside = (pts[:, 1] < 0.1) | (pts[:, 0] < 0.1)
    pts = pts[inside]
    assert np.allclose(c, pts.mean(0), atol=1e-3)
    d = pts - c
    mc = area * np.array([(d[:, 1] ** 2).mean(), (d[:, 0] ** 2).mean(), (d[:, 0] * d[:, 1]).mean()])
    assert np.allclose(J, mc, rtol=0.02, atol=1e-6)


def test_trapezoid_centre_of_mass_is_25_cm_below_the_small_base():
    """Sec. 4.2: the trapezoid's CoM sits as far from the gripped side as the box's."""
    t = trapezoid_prism(0.05, 0.81, 0.38, 0.10, 5.0)
    top = t.vertices_xy_m[:, 1].max()
    # centroid of a trapezoid from its small base: h (2 b + a) / (3 (a + b))
    assert top == pytest.approx(0.38 * (2 * 0.81 + 0.05) / (3 * (0.81 + 0.05)), rel=1e-12)
    assert top == pytest.approx(0.246, abs=0.005)


def test_polygon_orientation_does_not_matter():
    v = np.array([[0, 0], [1.0, 0], [1.0, 0.5], [0, 0.5]])
    a, b = PolygonPrism(v, 0.2, 3.0), PolygonPrism(v[::-1], 0.2, 3.0)
    assert np.allclose(a.inertia_G, b.inertia_G)


def test_box_closest_point_and_signed_distance(paper_box):
    pts = np.array([[0.0, 0.30, 0.0], [0.0, 0.20, 0.0], [0.40, 0.30, 0.0], [0.0, 0.0, 0.08]])
    q, n, sd = paper_box.closest_point(pts)
    assert np.allclose(q[0], [0, 0.25, 0]) and np.allclose(n[0], [0, 1, 0]) and sd[0] == pytest.approx(0.05)
    assert sd[1] == pytest.approx(-0.05) and np.allclose(n[1], [0, 1, 0])
    assert np.allclose(q[2], [0.305, 0.25, 0]) and sd[2] == pytest.approx(np.hypot(0.095, 0.05))
    assert np.allclose(n[2], np.array([0.095, 0.05, 0]) / np.hypot(0.095, 0.05))
    assert np.allclose(n[3], [0, 0, 1]) and sd[3] == pytest.approx(0.03)


def test_sphere_queries_and_inertia():
    s = Sphere(0.34, 10.0)
    q, n, sd = s.closest_point(np.array([[0.0, 0.5, 0.0], [0.1, 0.0, 0.0]]))
    assert np.allclose(q[0], [0, 0.34, 0]) and sd[0] == pytest.approx(0.16)
    assert sd[1] == pytest.approx(-0.24) and np.allclose(n[1], [1, 0, 0])
    assert np.allclose(s.inertia_G, 0.4 * 10 * 0.34**2 * np.eye(3))


@pytest.mark.parametrize("bad", [dict(mass_kg=-1.0), dict(mass_kg=0.0)])
def test_bad_mass_is_rejected_with_its_name(bad):
    with pytest.raises(ValueError, match="mass_kg must be > 0"):
        box((0.1, 0.1, 0.1), **bad)
    with pytest.raises(ValueError, match="mass_kg must be > 0"):
        Sphere(0.1, **bad)


@pytest.mark.parametrize("vertices_mm", [
    [[0, 0], [680, 0], [680, 680], [340, 680], [340, 1360], [0, 1360]],  # the warehouse L (non-convex)
    [[-405, 0], [405, 0], [25, 380], [-25, 380]],  # the paper's trapezoid
    [[0, 0], [300, 0], [300, 250]],  # a triangle
])
def test_compiled_prism_query_is_the_numpy_query_bit_for_bit(vertices_mm):
    """The compiled surface query (the closure's hot loop) against its NumPy reference: points near and
    far, inside and outside, beyond the caps and on the rims, exactly on edges, vertices and caps."""
    prism = PolygonPrism(np.asarray(vertices_mm) * 1e-3, 0.68, 5.0)
    v, half = prism.vertices_xy_m, 0.34
    rng = np.random.default_rng(1)
    span = np.abs(v).max() * 1.5
    pts = [rng.uniform([-span, -span, -2 * half], [span, span, 2 * half], size=(20_000, 3))]
    t = rng.uniform(0, 1, size=(2_000, 1))
    e = rng.integers(0, len(v), 2_000)
    on_edges = v[e] + t * (np.roll(v, -1, axis=0)[e] - v[e])
    z = rng.choice([-half, half, 0.0, 0.1, -0.5], size=(2_000, 1))
    pts += [np.column_stack([on_edges, z]), np.column_stack([v, np.full(len(v), half)])]
    pts += [np.column_stack([on_edges + rng.normal(scale=1e-9, size=on_edges.shape), z])]
    pts = np.vstack(pts)
    fast = prism_closest(pts, v, half)  # the compiled query, whatever the number of points
    ref = prism_closest_numpy(pts, v, half)
    for a, b in zip(fast, ref):
        assert np.array_equal(a, b)
