"""The MuJoCo model of a grasp: shapes, mass properties, settings."""

import importlib.util

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from polypus.exceptions import InputError
from polypus.geometry.meshes import load_mesh_body
from polypus.geometry.bodies import PolygonPrism, Sphere, box, polygon_area_moments, trapezoid_prism
from polypus.sim import SimSettings, convex_polygon_pieces, grasp_mjcf, object_shapes
from polypus.sim.model import compile_model

mujoco = pytest.importorskip("mujoco")

L_PROFILE = np.array([[0, 0], [680, 0], [680, 680], [340, 680], [340, 1360], [0, 1360]]) * 1e-3


def _convex(p: np.ndarray) -> bool:
    d1 = np.roll(p, -1, axis=0) - p
    d2 = np.roll(d1, -1, axis=0)
    return bool(np.all(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0] > -1e-12))


def test_l_profile_splits_into_two_convex_pieces_of_the_same_area():
    pieces = convex_polygon_pieces(L_PROFILE)
    assert len(pieces) == 2
    assert all(_convex(p) for p in pieces)
    total = sum(polygon_area_moments(p)[0] for p in pieces)
    assert total == pytest.approx(polygon_area_moments(L_PROFILE)[0], rel=1e-12)


@settings(max_examples=30, deadline=None)
@given(st.integers(5, 12), st.floats(0.2, 0.9), st.integers(0, 10_000))
def test_star_polygons_split_into_convex_pieces_that_tile_them(n, inner, seed):
    # A star-shaped polygon (alternating radii): non-convex, simple. One vertex in each of 2n equal
    # sectors, so no two neighbours are half a turn apart (sorted uniform angles could leave a gap over
    # pi: the origin outside and the polygon crossing itself, which the function does not take).
    rng = np.random.default_rng(seed)
    angles = (np.arange(2 * n) + rng.uniform(0.05, 0.95, 2 * n)) * np.pi / n
    radii = np.where(np.arange(2 * n) % 2 == 0, 1.0, inner)
    poly = np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])
    pieces = convex_polygon_pieces(poly)
    assert all(_convex(p) for p in pieces)
    assert sum(polygon_area_moments(p)[0] for p in pieces) == pytest.approx(polygon_area_moments(poly)[0], rel=1e-9)
    assert len(pieces) <= 2 * n - 2  # never more than the triangles


def test_shapes_of_the_paper_bodies():
    (b,) = object_shapes(box((0.61, 0.5, 0.1), 5.0))
    assert b["type"] == "box" and np.allclose(b["half_m"], [0.305, 0.25, 0.05]) and np.allclose(b["pos_m"], 0)
    (s,) = object_shapes(Sphere(0.255, 10.0))
    assert s == {"type": "sphere", "radius_m": 0.255}
    (t,) = object_shapes(trapezoid_prism(0.05, 0.81, 0.38, 0.1, 5.0))
    assert t["type"] == "mesh" and len(t["vertices_m"]) == 8
    pieces = object_shapes(PolygonPrism(L_PROFILE, 0.68, 5.0))
    assert len(pieces) == 2 and all(p["type"] == "mesh" for p in pieces)


@pytest.mark.parametrize("body", [box((0.61, 0.5, 0.1), 5.0), trapezoid_prism(0.05, 0.81, 0.38, 0.1, 5.0),
                                  PolygonPrism(L_PROFILE, 0.68, 5.0), Sphere(0.255, 10.0)],
                         ids=["box", "trapezoid", "L-prism", "sphere"])
def test_compiled_object_has_polypus_mass_properties(body):
    p_G = np.array([[0.0, 0.1, 0.0]])
    n_G = np.array([[0.0, 1.0, 0.0]])
    model = compile_model(grasp_mjcf(body, p_G, n_G, 0.6, np.array([0, -9.81, 0]), SimSettings()))
    obj = model.body("object")
    assert model.body_mass[obj.id] == pytest.approx(body.mass_kg)
    assert np.allclose(model.body_ipos[obj.id], 0, atol=1e-12)  # the body frame is Σ_G at G
    # MuJoCo stores the principal moments; they are the eigenvalues of polypus's tensor.
    assert np.sort(model.body_inertia[obj.id]) == pytest.approx(np.sort(np.linalg.eigvalsh(body.inertia_G)), rel=1e-9)


def test_the_convex_pieces_keep_their_place_in_the_object_frame():
    # MuJoCo puts a mesh geom's frame at the centroid of its volume: for a prism
    # piece, the centroid of its polygon at z = 0, in the object frame.
    body = PolygonPrism(L_PROFILE, 0.68, 5.0)
    model = compile_model(grasp_mjcf(body, np.zeros((1, 3)), np.array([[0, 0, 1.0]]), 0.6,
                                     np.array([0, -9.81, 0]), SimSettings()))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    expected = sorted(tuple(np.round(np.append(polygon_area_moments(p)[1], 0.0), 9))
                      for p in convex_polygon_pieces(body.vertices_xy_m))
    got = sorted(tuple(np.round(data.geom_xpos[g], 9)) for g in range(model.ngeom)
                 if model.geom(g).name.startswith("object"))
    assert np.allclose(got, expected, atol=1e-9)


@pytest.mark.parametrize("field,value", [("timestep_s", 0.0), ("impedance", 1.0), ("impratio", -1.0),
                                         ("pads", "soft"), ("axial_damping_Ns_m", -1.0), ("stroke_m", 0.0),
                                         ("timeconst_s", 1e-4)])
def test_bad_settings_name_the_field(field, value):
    with pytest.raises(InputError, match=field.split("_")[0]):
        SimSettings(**{field: value})


def test_a_degenerate_mesh_is_refused_as_input():
    flat = {"type": "mesh", "vertices_m": np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.0]])}
    xml = grasp_mjcf(box((0.1, 0.1, 0.1), 1.0), np.zeros((1, 3)), np.array([[0, 0, 1.0]]), 0.6,
                     np.array([0, -9.81, 0]), SimSettings())
    xml = xml.replace("<asset></asset>", f'<asset><mesh name="flat" vertex="{" ".join(map(str, flat["vertices_m"].ravel()))}"/></asset>')
    xml = xml.replace('<geom name="object0"', '<geom name="flat" type="mesh" mesh="flat"/><geom name="object0"')
    with pytest.raises(InputError, match="MuJoCo cannot take"):
        compile_model(xml)


def test_a_convex_mesh_is_one_piece_and_a_non_convex_one_needs_a_decomposition():
    cylinder = load_mesh_body("cylinder", mass_kg=2.0)
    (piece,) = object_shapes(cylinder)
    assert piece["type"] == "mesh"
    model = compile_model(grasp_mjcf(cylinder, np.zeros((1, 3)), np.array([[0, 0, 1.0]]), 0.6,
                                     np.array([0, -9.81, 0]), SimSettings()))
    assert model.body_mass[model.body("object").id] == pytest.approx(2.0)
    if importlib.util.find_spec("coacd") is None:
        with pytest.raises(InputError, match="not convex"):
            object_shapes(load_mesh_body("bottle", mass_kg=2.0))


def test_an_unstable_state_leaves_no_mujoco_log_in_the_working_directory(tmp_path, monkeypatch):
    """MuJoCo's warnings go to the polypus.sim logger once a model is compiled, not to MUJOCO_LOG.TXT."""
    monkeypatch.chdir(tmp_path)
    model = compile_model(grasp_mjcf(box((0.1, 0.1, 0.1), 1.0), np.zeros((1, 3)), np.array([[0, 0, 1.0]]), 0.6,
                                     np.array([0, -9.81, 0]), SimSettings()))
    data = mujoco.MjData(model)
    data.qpos[0] = np.nan
    mujoco.mj_checkPos(model, data)
    assert data.warning[mujoco.mjtWarning.mjWARN_BADQPOS].number == 1
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
