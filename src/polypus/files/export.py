"""Result export: CSV time series and JSON, always written atomically (:mod:`.atomic`)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from .atomic import atomic_path


def write_json(data: dict, path: str | Path) -> Path:
    """Write ``data`` as indented JSON, atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    return Path(path)


def write_series_csv(result, path: str | Path) -> Path:
    """Write the per-step MVF of a :class:`~polypus.pipeline.ScenarioResult` as CSV, atomically.

    Columns: time [s], one-sided limit flag, theta [deg], MVF [N] (empty where
    the step cannot be held), feasible, cups at the friction limit and cups at
    zero normal force (1-based cup numbers, separated by spaces).
    """
    k, sol = result.kinematics, result.solution
    cups = [str(c) for c in result.grasp.active_indices + 1]
    theta_deg = np.rad2deg(k.theta_rad).tolist()
    finite = np.isfinite(sol.mvf_N).tolist()
    columns = zip(k.t_s.tolist(), np.asarray(k.side).astype(int).tolist(), theta_deg, sol.mvf_N.tolist(), finite,
                  np.asarray(sol.feasible, dtype=bool).tolist(), sol.at_friction_limit.tolist(),
                  sol.at_zero_normal.tolist())
    with atomic_path(path) as tmp, tmp.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(["t_s", "side", "theta_deg", "mvf_N", "feasible",
                         "cups_at_friction_limit", "cups_at_zero_normal"])
        writer.writerows([  # Python scalars, not numpy's: a tenth of the time per row, the same text
            f"{t:.6f}", side, f"{theta:.6f}", f"{mvf:.6f}" if ok else "", feasible,
            " ".join([c for c, on in zip(cups, limit) if on]), " ".join([c for c, on in zip(cups, zero) if on])]
            for t, side, theta, mvf, ok, feasible, limit, zero in columns)
    return Path(path)
