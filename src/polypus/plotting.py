"""Figures. The only module that imports matplotlib (with the Agg backend)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .io import atomic_path  # noqa: E402
from .pipeline import ScenarioResult  # noqa: E402

CUP_LINES_N = {"VASB-30 (34 N)": 34.0, "VASB-40 (56 N)": 56.0}


def _theta_deg(result: ScenarioResult) -> np.ndarray:
    return np.rad2deg(result.kinematics.theta_rad)


def _mark_cups(ax, cup_lines_N: dict[str, float]) -> None:
    for label, value in cup_lines_N.items():
        ax.axhline(value, color="0.5", lw=0.8, ls=":")
        ax.annotate(label, (1.0, value), xycoords=("axes fraction", "data"), ha="right", va="bottom",
                    fontsize=7, color="0.4")


def plot_mvf(
    results: Sequence[ScenarioResult],
    labels: Sequence[str],
    path: str | Path,
    x: str = "time",
    title: str = "",
    cup_lines_N: dict[str, float] | None = None,
) -> Path:
    """MVF curves against time (with theta below) or against the angle.

    Parameters
    ----------
    results : ScenarioResult sequence
    labels : str sequence
        Legend entries.
    path : path
        PNG file to write (atomically).
    x : {"time", "angle"}
        Abscissa: time [s] with the angle in a lower panel (as the paper's
        Figs. 6, 8, 10), or the angle [deg] (as Figs. 5, 7).
    cup_lines_N : dict, optional
        Horizontal reference lines (capacity of catalogue cups) [N].
    """
    if x not in ("time", "angle"):
        raise ValueError(f"x must be 'time' or 'angle', got {x!r}")
    if x == "time":
        fig, (ax, ax_theta) = plt.subplots(2, 1, sharex=True, figsize=(6.4, 5.2),
                                           gridspec_kw={"height_ratios": [3, 1]})
    else:
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for result, label in zip(results, labels):
        mvf = np.where(result.solution.feasible, result.solution.mvf_N, np.nan)
        abscissa = result.kinematics.t_s if x == "time" else _theta_deg(result)
        ax.plot(abscissa, mvf, lw=1.4, label=label)
        if x == "time":
            ax_theta.plot(result.kinematics.t_s, _theta_deg(result), lw=1.2)
    _mark_cups(ax, CUP_LINES_N if cup_lines_N is None else cup_lines_N)
    ax.set_ylabel("minimum vacuum force per cup [N]")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    if x == "time":
        ax_theta.set_ylabel("theta [deg]")
        ax_theta.set_xlabel("time [s]")
        ax_theta.grid(alpha=0.3)
    else:
        ax.set_xlabel("theta [deg]")
    fig.tight_layout()
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)
    return path
