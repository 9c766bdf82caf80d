"""The records of a grasp search: one evaluated placement, the ranked result, and distinct placements.

:class:`Candidate` is a placement with its closed grasp and its peak MVF (screened
or full); :class:`SearchResult` is the ranking :func:`~polypus.studies.search.search_grasps`
returns; :func:`distinct` picks placements that differ from each other.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..defaults import MM
from ..geometry.surface import Surface
from ..gripper.closure import Grasp
from .placements import Placement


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
        The level of :data:`~polypus.studies.search.LEVELS` it was solved at:
        ``"probe"`` (the paper's model on the probe step,
        :func:`~polypus.studies.search.pilot_steps`), ``"screen"`` (on the
        screening steps), ``"full"`` (on every step), ``"model-screen"`` and
        ``"model"`` (the search's contact model on the screening steps and on
        every step); below the final level ``peak_mvf_N`` is a lower bound;
        ``""``: not solved.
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
        ``closure_s``, ``solve_s`` and ``model_s``: time in the finger closures, the paper
        model's MVF solves and the contact model's solves (where it differs) [s].
    contact_model : str
        The contact model that ranks the placements (its description).
    """

    scenario: str
    candidates: list
    surface: Surface
    solver: str
    seconds: float
    steps: int
    body: object = field(repr=False, default=None)
    timing: dict = field(default_factory=dict)
    contact_model: str = "rigid"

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
        return {"scenario": self.scenario, "solver": self.solver, "contact_model": self.contact_model,
                "evaluated": len(self.candidates),
                "seconds": self.seconds, "steps": self.steps,
                "faces": [f.as_dict() for f in self.surface.faces], "candidates": rows}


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
