"""MuJoCo model of a locked grasp: the object, a driven gripper, a pad per cup.

The model is written as MJCF text and compiled by MuJoCo (imported lazily).

* The object is a free body whose frame is polypus's object frame Σ_G (origin
  at the centre of mass G) with polypus's mass and inertia tensor about G. Its
  collision shape is a box, a sphere, convex polygon prisms (a non-convex
  prism is split into convex pieces) or the convex pieces of a mesh.
* The gripper is one free body, also placed at Σ_G, so that its frame is the
  nominal object frame at every instant. It is heavy (``GRIPPER_MASS_KG``) and
  driven by generalised forces that give it exactly the prescribed
  acceleration; the contact forces then change its motion by a relative
  ``mass_kg / GRIPPER_MASS_KG`` only.
* Per active cup, a pad: a sphere of radius ``pad_radius_m`` whose surface
  touches the object at the cup point p_k, its centre at p_k + r n_k (n_k the
  outward surface normal), no preload. A sphere makes a point contact, as the
  model's cup. Rigid pads are geoms of the gripper; compliant pads are small
  bodies on three slide joints (axial along n_k, two lateral) with springs,
  dampers and a compression stop (the stroke), and a ball joint at the cup
  point with a weak spring, so that the lip tilts with the surface.
* The pull of cup k: a site actuator between a site of the object at p_k and
  a site of the pad at p_k, both with z along n_k, so the force acts on the
  object along +n_k (towards the cup) and, equal and opposite, on the pad.
* Contacts: elliptic cones, condim 3, friction mu, soft-constraint settings of
  :class:`SimSettings`.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from ..exceptions import InputError
from ..geometry.meshes import _triangulate_polygon

_LOG = logging.getLogger("polypus.sim")

#: Mass [kg] and inertia [kg m^2] of the driven gripper body: heavy enough that
#: the contact forces do not change its prescribed motion (relative 1e-6).
GRIPPER_MASS_KG = 1.0e6
GRIPPER_INERTIA_KG_M2 = 1.0e6


@dataclass(frozen=True)
class SimSettings:
    """Time step, contact settings and pads of a simulated grasp.

    Parameters
    ----------
    timestep_s : float
        Integration step [s] (semi-implicit Euler).
    timeconst_s, dampratio : float
        MuJoCo ``solref`` of the contacts: time constant [s] and damping ratio
        of the soft constraint.
    impedance : float
        MuJoCo ``solimp`` impedance ``d`` in (0, 1), constant over the
        penetration: the fraction of the constraint that is hard.
    impratio : float, optional
        Ratio of the frictional to the normal impedance (elliptic cones);
        large values make the friction nearly hard. Soft friction creeps at a
        rate that scales with ``1 / (impratio * m)``, m the effective mass at
        the contact: default 100 for rigid pads (the object's mass is there)
        and 1e4 for compliant pads (a pad of ``pad_mass_kg`` is there).
    pad_radius_m : float
        Radius of the spherical pads [m].
    pads : str
        ``"rigid"`` (pads fixed on the gripper) or ``"compliant"``.
    axial_stiffness_N_m, lateral_stiffness_N_m : float
        Springs of a compliant pad along the cup normal and across it [N/m].
    axial_damping_Ns_m, lateral_damping_Ns_m : float
        Dampers of a compliant pad [N s/m].
    stroke_m : float
        Compression a compliant pad takes before it meets its stop [m].
    pad_mass_kg : float
        Mass of a compliant pad [kg].
    tilt_stiffness_Nm_rad : float
        Bending stiffness of a compliant pad [N m/rad]: the lip tilts with the
        surface about the cup point (a ball joint there), so a turning object
        does not drag the pad's sphere across its face.
    settle_s : float
        Settling before a motion that starts at rest [s]: the object's weight
        comes on smoothly over the first half (no step load at t = 0).
    """

    timestep_s: float = 1.25e-4
    timeconst_s: float = 5.0e-4
    dampratio: float = 1.0
    impedance: float = 0.3
    impratio: float | None = None
    pad_radius_m: float = 0.01
    pads: str = "rigid"
    axial_stiffness_N_m: float = 1.0e4
    lateral_stiffness_N_m: float = 1.0e4
    axial_damping_Ns_m: float = 20.0
    lateral_damping_Ns_m: float = 20.0
    stroke_m: float = 0.005
    pad_mass_kg: float = 0.05
    tilt_stiffness_Nm_rad: float = 1.0
    settle_s: float = 0.1

    def __post_init__(self) -> None:
        positive = ("timestep_s", "timeconst_s", "dampratio", "friction_impratio", "pad_radius_m",
                    "axial_stiffness_N_m", "lateral_stiffness_N_m", "stroke_m", "pad_mass_kg",
                    "tilt_stiffness_Nm_rad")
        for name in positive:
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise InputError(f"{name} must be > 0, got {value}")
        for name in ("axial_damping_Ns_m", "lateral_damping_Ns_m", "settle_s"):
            if not getattr(self, name) >= 0:
                raise InputError(f"{name} must be >= 0, got {getattr(self, name)}")
        if not 0 < self.impedance < 1:
            raise InputError(f"impedance must be in (0, 1), got {self.impedance}")
        if self.pads not in ("rigid", "compliant"):
            raise InputError(f"pads must be 'rigid' or 'compliant', got {self.pads!r}")
        if self.timeconst_s < 4 * self.timestep_s - 1e-15:
            # MuJoCo asks for 2 steps; at 2 the pads chatter and the object bounces off (measured).
            raise InputError(f"timeconst_s must be >= 4 timestep_s ({4 * self.timestep_s:g} s), "
                             f"got {self.timeconst_s:g}")


    @property
    def friction_impratio(self) -> float:
        """The impratio used: the given one, or the default of the pad type."""
        if self.impratio is not None:
            return float(self.impratio)
        return 100.0 if self.pads == "rigid" else 1.0e4


def _vec(v) -> str:
    return " ".join(repr(float(x)) for x in np.ravel(v))


def convex_polygon_pieces(vertices_xy: np.ndarray) -> list[np.ndarray]:
    """Split a simple counter-clockwise polygon into convex polygons.

    Ear-clip it into triangles, then merge neighbours across
    a shared edge as long as the union stays convex (Hertel and Mehlhorn): a
    few pieces, none overlapping, their union the polygon.
    """
    v = np.asarray(vertices_xy, dtype=float)
    pieces = [list(map(int, t)) for t in _triangulate_polygon(v)]

    def convex(idx: list[int]) -> bool:
        p = v[idx]
        d1 = np.roll(p, -1, axis=0) - p
        d2 = np.roll(d1, -1, axis=0)
        return bool(np.all(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0] > -1e-12))

    merged = True
    while merged:
        merged = False
        for a in range(len(pieces)):
            for b in range(a + 1, len(pieces)):
                pa, pb = pieces[a], pieces[b]
                shared = [(pa[i], pa[(i + 1) % len(pa)]) for i in range(len(pa))
                          if (pa[(i + 1) % len(pa)], pa[i]) in
                          {(pb[j], pb[(j + 1) % len(pb)]) for j in range(len(pb))}]
                if len(shared) != 1:
                    continue
                i0, i1 = shared[0]
                # Walk pa from i1 to i0, then pb from i0 to i1 (excluding repeats).
                ka = pa.index(i1)
                ring_a = [pa[(ka + s) % len(pa)] for s in range(len(pa))]  # starts i1, ends i0
                kb = pb.index(i0)
                ring_b = [pb[(kb + s) % len(pb)] for s in range(len(pb))]  # starts i0, ends i1
                union = ring_a + ring_b[1:-1]
                if convex(union):
                    pieces[a] = union
                    pieces.pop(b)
                    merged = True
                    break
            if merged:
                break
    return [v[p] for p in pieces]


def _is_axis_box(vertices_xy: np.ndarray) -> bool:
    v = np.asarray(vertices_xy)
    if len(v) != 4:
        return False
    xs, ys = np.unique(np.round(v[:, 0], 12)), np.unique(np.round(v[:, 1], 12))
    return len(xs) == 2 and len(ys) == 2


def object_shapes(body) -> list[dict]:
    """Collision shapes of a polypus body in its object frame.

    Returns
    -------
    list of dict
        Each ``{"type": "box", "half_m": (3,), "pos_m": (3,)}``,
        ``{"type": "sphere", "radius_m": r}`` or
        ``{"type": "mesh", "vertices_m": (V, 3)}`` (a convex piece: MuJoCo
        collides the convex hull of a mesh's vertices).

    Raises
    ------
    InputError
        A body MuJoCo cannot collide faithfully (a non-convex mesh without a
        convex decomposition).
    """
    if hasattr(body, "radius_m"):
        return [{"type": "sphere", "radius_m": float(body.radius_m)}]
    if hasattr(body, "vertices_xy_m"):
        v, h = np.asarray(body.vertices_xy_m), body.thickness_m / 2.0
        if _is_axis_box(v):
            lo, hi = v.min(axis=0), v.max(axis=0)
            return [{"type": "box", "half_m": np.append((hi - lo) / 2, h),
                     "pos_m": np.append((hi + lo) / 2, 0.0)}]
        shapes = []
        for piece in convex_polygon_pieces(v):
            n = len(piece)
            shapes.append({"type": "mesh", "vertices_m": np.vstack(
                [np.column_stack([piece, np.full(n, -h)]), np.column_stack([piece, np.full(n, h)])])})
        return shapes
    if hasattr(body, "mesh"):
        mesh = body.mesh
        hull = mesh.convex_hull
        if abs(hull.volume - mesh.volume) <= 1e-3 * hull.volume:
            return [{"type": "mesh", "vertices_m": np.asarray(hull.vertices)}]
        try:
            import coacd  # optional: convex decomposition of a non-convex mesh
        except ImportError:
            raise InputError(
                f"body.file: the mesh is not convex (volume {mesh.volume:.4g} m^3, convex hull {hull.volume:.4g} m^3) "
                "and MuJoCo collides only convex hulls: install coacd for a convex decomposition") from None
        parts = coacd.run_coacd(coacd.Mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces)))
        return [{"type": "mesh", "vertices_m": np.asarray(p[0])} for p in parts]
    raise InputError(f"body.type: cannot simulate a body of type {type(body).__name__}")


def grasp_mjcf(body, p_G: np.ndarray, n_G: np.ndarray, mu: float, gravity_world: np.ndarray,
               settings: SimSettings) -> str:
    """MJCF text of the object, the driven gripper and a pad per cup.

    Parameters
    ----------
    body : polypus body
        Mass, inertia about G and shape.
    p_G, n_G : (K, 3) arrays
        Cup points on the surface and outward normals of the active cups, object frame [m].
    mu : float
        Friction coefficient of the pads.
    gravity_world : (3,) array
        [m/s^2].
    settings : SimSettings
    """
    s = settings
    inertia = np.asarray(body.inertia_G, dtype=float)
    full = [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]]
    assets, geoms = [], []
    common = f'contype="1" conaffinity="0" friction="{mu!r} 0 0"'
    for i, shape in enumerate(object_shapes(body)):
        if shape["type"] == "sphere":
            geoms.append(f'<geom name="object{i}" type="sphere" size="{shape["radius_m"]!r}" {common}/>')
        elif shape["type"] == "box":
            geoms.append(f'<geom name="object{i}" type="box" size="{_vec(shape["half_m"])}" '
                         f'pos="{_vec(shape["pos_m"])}" {common}/>')
        else:
            assets.append(f'<mesh name="piece{i}" vertex="{_vec(shape["vertices_m"])}"/>')
            geoms.append(f'<geom name="object{i}" type="mesh" mesh="piece{i}" {common}/>')
    cup_sites, pads, actuators = [], [], []
    r = s.pad_radius_m
    pad_geom = f'type="sphere" size="{r!r}" contype="0" conaffinity="1" friction="{mu!r} 0 0"'
    for k, (p, n) in enumerate(zip(np.asarray(p_G), np.asarray(n_G))):
        cup_sites.append(f'<site name="cup{k}" pos="{_vec(p)}" zaxis="{_vec(n)}" size="0.002"/>')
        if s.pads == "rigid":
            pads.append(f'<geom name="pad{k}" pos="{_vec(p + r * n)}" {pad_geom}/>'
                        f'<site name="pad{k}" pos="{_vec(p)}" zaxis="{_vec(n)}" size="0.002"/>')
        else:
            def joint(name: str, axis: str, k_N_m: float, c_Ns_m: float, extra: str = "") -> str:
                return (f'<joint name="{name}{k}" type="slide" axis="{axis}" stiffness="{k_N_m!r}" '
                        f'damping="{c_Ns_m!r}" {extra}/>')

            pads.append(
                f'<body name="pad{k}" pos="{_vec(p)}" zaxis="{_vec(n)}">'
                + joint("axial", "0 0 1", s.axial_stiffness_N_m, s.axial_damping_Ns_m,
                        f'range="-1 {s.stroke_m!r}"')
                + joint("lateral_x", "1 0 0", s.lateral_stiffness_N_m, s.lateral_damping_Ns_m)
                + joint("lateral_y", "0 1 0", s.lateral_stiffness_N_m, s.lateral_damping_Ns_m)
                + f'<joint name="tilt{k}" type="ball" stiffness="{s.tilt_stiffness_Nm_rad!r}" damping="0.01"/>'
                + f'<inertial pos="0 0 0" mass="{s.pad_mass_kg!r}" diaginertia="1e-5 1e-5 1e-5"/>'
                + f'<geom name="pad{k}" pos="0 0 {r!r}" {pad_geom}/>'
                + f'<site name="pad{k}" pos="0 0 0" size="0.002"/></body>')
        actuators.append(f'<general name="pull{k}" site="cup{k}" refsite="pad{k}" gear="0 0 1 0 0 0"/>')
    d = s.impedance
    return f"""<mujoco model="polypus-grasp">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{s.timestep_s!r}" gravity="{_vec(gravity_world)}" cone="elliptic"
          impratio="{s.friction_impratio!r}" integrator="Euler"/>
  <default><geom condim="3" solref="{s.timeconst_s!r} {s.dampratio!r}" solimp="{d!r} {d!r} 0.001 0.5 2"/></default>
  <asset>{''.join(assets)}</asset>
  <worldbody>
    <body name="object">
      <freejoint name="object"/>
      <inertial pos="0 0 0" mass="{float(body.mass_kg)!r}" fullinertia="{_vec(full)}"/>
      {''.join(geoms)}
      {''.join(cup_sites)}
    </body>
    <body name="gripper">
      <freejoint name="gripper"/>
      <inertial pos="0 0 0" mass="{GRIPPER_MASS_KG!r}" diaginertia="{_vec([GRIPPER_INERTIA_KG_M2] * 3)}"/>
      {''.join(pads)}
    </body>
  </worldbody>
  <actuator>{''.join(actuators)}</actuator>
</mujoco>
"""


def compile_model(xml: str):
    """Compile MJCF text with MuJoCo; a model MuJoCo refuses is an :class:`InputError`."""
    import mujoco

    _log_mujoco_warnings(mujoco)
    try:
        return mujoco.MjModel.from_xml_string(xml)
    except ValueError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else "unknown error"
        raise InputError(f"body: MuJoCo cannot take this body: {first}") from None


def _log_mujoco_warnings(mujoco) -> None:
    """MuJoCo's warnings to the ``polypus.sim`` logger (debug level), not to a MUJOCO_LOG.TXT in the working directory.

    MuJoCo writes that file only when no warning callback is installed; this
    installs one unless the caller has its own. An unstable run is reported by
    :func:`.run.simulate` itself (a :class:`SolverError` naming the time).
    """
    if mujoco.get_mju_user_warning() is None:
        mujoco.set_mju_user_warning(_LOG.debug)
