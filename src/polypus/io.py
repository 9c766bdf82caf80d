"""Result export: CSV time series and JSON, always written atomically.

A file appears under its final name only once it is complete: it is written
to a temporary file in the same folder and renamed, so an interrupted run
never leaves a half-written output behind.
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import tempfile
from pathlib import Path
from typing import Iterator

import numpy as np

from .pipeline import ScenarioResult


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it to ``path`` on success."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    # mkstemp makes the file private (0600); give it the mode an ordinary open() would.
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_json(data: dict, path: str | Path) -> Path:
    """Write ``data`` as indented JSON, atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    return Path(path)


def write_series_csv(result: ScenarioResult, path: str | Path) -> Path:
    """Write the per-step MVF of a result as CSV, atomically.

    Columns: time [s], one-sided limit flag, theta [deg], MVF [N] (empty where
    the step cannot be held), feasible, cups at the friction limit and cups at
    zero normal force (1-based cup numbers, separated by spaces).
    """
    k, sol = result.kinematics, result.solution
    cup_numbers = result.grasp.active_indices + 1
    with atomic_path(path) as tmp, tmp.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(["t_s", "side", "theta_deg", "mvf_N", "feasible",
                         "cups_at_friction_limit", "cups_at_zero_normal"])
        for s in range(len(k)):
            mvf = sol.mvf_N[s]
            writer.writerow([
                f"{k.t_s[s]:.6f}", int(k.side[s]), f"{np.rad2deg(k.theta_rad[s]):.6f}",
                f"{mvf:.6f}" if np.isfinite(mvf) else "", bool(sol.feasible[s]),
                " ".join(str(c) for c in cup_numbers[sol.at_friction_limit[s]]),
                " ".join(str(c) for c in cup_numbers[sol.at_zero_normal[s]]),
            ])
    return Path(path)
