"""Figures. The only module that imports matplotlib.

Figures are drawn on explicit ``Figure`` objects with the Agg canvas, never
through pyplot's global state, so importing this module changes no backend
and nothing here depends on a display.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import TYPE_CHECKING, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib import colormaps
from matplotlib.figure import Figure
from matplotlib.layout_engine import PlaceHolderLayoutEngine

from ..files.atomic import atomic_path
from ..pipeline import ScenarioResult

if TYPE_CHECKING:
    from ..studies.reproduce import ContactBand

CUP_LINES_N = {"VASB-30 (34 N)": 34.0, "VASB-40 (56 N)": 56.0}


def _figure(**kwargs) -> Figure:
    """A figure on its own Agg canvas (no pyplot, no global backend)."""
    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


def _subplots(nrows: int = 1, ncols: int = 1, **kwargs):
    """``(fig, axes)`` as pyplot.subplots gives them, on an Agg canvas."""
    fig_kw = {k: kwargs.pop(k) for k in ("figsize",) if k in kwargs}
    fig = _figure(**fig_kw)
    axes = fig.subplots(nrows, ncols, **kwargs)
    return fig, axes


def save_png(fig: Figure, path: str | Path, dpi: int = 120) -> Path:
    """Write a figure as PNG, atomically.

    ``Figure.tight_layout`` leaves a placeholder layout engine behind, which
    makes ``savefig`` draw the whole figure once more, without rendering,
    before the real draw (for an engine that lays out at draw time; the
    placeholder does nothing then): it is removed first, which leaves the
    image as it was and saves a third of the time of each figure.
    """
    path = Path(path)
    if isinstance(fig.get_layout_engine(), PlaceHolderLayoutEngine):
        fig.set_layout_engine(None)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    return path


def _theta_deg(result: ScenarioResult) -> np.ndarray:
    return np.rad2deg(result.kinematics.theta_rad)


def _mark_cups(ax, cup_lines_N: dict[str, float], boxed: bool = False) -> None:
    """A dotted line per cup, labelled at the right (``boxed``: at the left, on a white ground over the
    curves, clear of the markers at the last step)."""
    ground = {"bbox": {"facecolor": "white", "edgecolor": "none", "alpha": 0.8, "pad": 1.0}} if boxed else {}
    x, ha = (0.005, "left") if boxed else (1.0, "right")
    for label, value in cup_lines_N.items():
        ax.axhline(value, color="0.5", lw=0.8, ls=":")
        ax.annotate(label, (x, value), xycoords=("axes fraction", "data"), ha=ha, va="bottom",
                    fontsize=7, color="0.3" if boxed else "0.4", zorder=5, **ground)


def _finish_mvf_axes(ax, title: str, cup_lines_N: dict[str, float], legend_size: int) -> None:
    """Axis label, zero baseline, grid, legend, title and the catalogue cups' capacities."""
    _mark_cups(ax, cup_lines_N)
    ax.set_ylabel("minimum vacuum force per cup [N]")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=legend_size)
    if title:
        ax.set_title(title, fontsize=10)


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
        fig, (ax, ax_theta) = _subplots(2, 1, sharex=True, figsize=(6.4, 5.2),
                                           gridspec_kw={"height_ratios": [3, 1]})
    else:
        fig, ax = _subplots(figsize=(6.4, 4.2))
    for result, label in zip(results, labels):
        mvf = np.where(result.solution.feasible, result.solution.mvf_N, np.nan)
        abscissa = result.kinematics.t_s if x == "time" else _theta_deg(result)
        ax.plot(abscissa, mvf, lw=1.4, label=label)
        if x == "time":
            ax_theta.plot(result.kinematics.t_s, _theta_deg(result), lw=1.2)
    _finish_mvf_axes(ax, title, CUP_LINES_N if cup_lines_N is None else cup_lines_N, legend_size=8)
    if x == "time":
        ax_theta.set_ylabel("theta [deg]")
        ax_theta.set_xlabel("time [s]")
        ax_theta.grid(alpha=0.3)
    else:
        ax.set_xlabel("theta [deg]")
    fig.tight_layout()
    return save_png(fig, path)


#: Colours of the contact models in the band figures (the softer the model, the warmer).
MODEL_COLOURS = {"rigid": "tab:blue", "stable": "tab:green", "compliant": "tab:orange", "elastic": "tab:red"}
#: Their line styles: ``rigid`` wide and solid, so that ``stable`` (dashed) shows where the two coincide.
MODEL_LINES = {"rigid": {"lw": 2.6, "ls": "-"}, "stable": {"lw": 1.5, "ls": (0, (5, 2))},
               "compliant": {"lw": 1.4, "ls": "-"}, "elastic": {"lw": 1.4, "ls": "-"}}


def plot_contact_band(band: "ContactBand", path: str | Path, title: str = "") -> Path:
    """MVF(t) of one case under every contact model, the band between the lowest and the highest shaded.

    The simulated onset of slip over the motion is a dash-dotted line, that of the final hold a
    marker at the last step; each catalogued cup's capacity / S a dotted line; steps that a
    model cannot hold a red tick along the top.

    Parameters
    ----------
    band : ContactBand
        What :func:`polypus.studies.reproduce.contact_comparison` returns, one per case.
    path : path
        PNG file to write (atomically).
    """
    fig, ax = _subplots(figsize=(8.4, 4.4))
    t = band.t_s
    ax.fill_between(t, band.low_N, band.high_N, color="0.55", alpha=0.25, lw=0, label="band between the models")
    for model, mvf in band.mvf_N.items():
        label = f"{model} (peak {np.nanmax(mvf):.2f} N)" if np.isfinite(mvf).any() else f"{model} (cannot hold)"
        ax.plot(t, mvf, color=MODEL_COLOURS.get(model), label=label, **MODEL_LINES.get(model, {"lw": 1.4}))
    if band.simulated_peak_N is not None:
        ax.axhline(band.simulated_peak_N, color="k", ls="-.", lw=1.1,
                   label=f"simulated onset {band.simulated_peak_N:.2f} N\n(MuJoCo, rigid pads)")
    if band.simulated_final_N is not None:
        ax.plot([t[-1]], [band.simulated_final_N], "kD", ms=6, clip_on=False,
                label=f"simulated final-hold onset {band.simulated_final_N:.2f} N")
    if band.cannot_hold.any():
        ax.plot(t[band.cannot_hold], np.full(int(band.cannot_hold.sum()), 1.0), "|", color="tab:red", ms=8,
                transform=ax.get_xaxis_transform(), label="a model cannot hold")
    _mark_cups(ax, band.cup_limits_N, boxed=True)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("minimum vacuum force per cup [N]")
    ax.set_xlim(t[0], t[-1])
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    ax.set_title(title or f"{band.label}: MVF under each contact model", fontsize=10)
    fig.tight_layout()
    return save_png(fig, path)


# --- figures of the sweep and reproduce reports (issue 5): PNG bytes, for embedding ---


def _png_bytes(fig) -> bytes:
    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, dpi=110, format="png")
    return buf.getvalue()


def sweep_lines_png(
    lines: Sequence[tuple[str, np.ndarray, np.ndarray]],
    xlabel: str,
    ylabel: str = "peak MVF per cup [N]",
    title: str = "",
) -> bytes:
    """Line plot of a result against one varied input, one line per label.

    Parameters
    ----------
    lines : sequence of (label, x, y)
        ``y`` may hold NaN where a case failed or cannot hold.
    """
    fig, ax = _subplots(figsize=(6.4, 4.0))
    for label, x, y in lines:
        ax.plot(x, y, marker="o", ms=3, lw=1.3, label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    if len(lines) > 1 or lines[0][0]:
        ax.legend(fontsize=7)
    if title:
        ax.set_title(title, fontsize=10)
    return _png_bytes(fig)


def sweep_heatmap_png(
    x: np.ndarray,
    y: np.ndarray,
    z: np.ndarray,
    xlabel: str,
    ylabel: str,
    zlabel: str = "peak MVF per cup [N]",
    title: str = "",
) -> bytes:
    """Heat map of ``z[j, i]`` over the grid ``x[i]``, ``y[j]`` (NaN shown blank)."""
    fig, ax = _subplots(figsize=(6.4, 4.6))
    mesh = ax.pcolormesh(_edges(x), _edges(y), np.ma.masked_invalid(z), shading="flat", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=zlabel)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=10)
    return _png_bytes(fig)


def _edges(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    if len(v) == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.r_[v[0] - (mid[0] - v[0]), mid, v[-1] + (v[-1] - mid[-1])]


def mvf_curves_png(curves: Sequence[tuple[str, np.ndarray, np.ndarray]], title: str = "") -> bytes:
    """MVF against time for a few cases: ``(label, t [s], MVF [N])`` each."""
    fig, ax = _subplots(figsize=(6.4, 4.0))
    for label, t, mvf in curves:
        ax.plot(t, mvf, lw=1.3, label=label)
    ax.set_xlabel("time [s]")
    _finish_mvf_axes(ax, title, CUP_LINES_N, legend_size=7)
    return _png_bytes(fig)


def ranking_png(labels: Sequence[str], values: np.ndarray, xlabel: str = "peak MVF per cup [N]",
                title: str = "") -> bytes:
    """Horizontal bars, best (first) at the top."""
    fig, ax = _subplots(figsize=(6.4, 0.8 + 0.28 * len(labels)))
    pos = np.arange(len(labels))[::-1]
    ax.barh(pos, values, color="tab:blue")
    ax.set_yticks(pos, labels, fontsize=7)
    ax.set_xlabel(xlabel)
    ax.grid(alpha=0.3, axis="x")
    if title:
        ax.set_title(title, fontsize=10)
    return _png_bytes(fig)


def plot_grasp_candidates(
    vertices_m: np.ndarray,
    triangles: np.ndarray,
    marks: Sequence[dict],
    path: str | Path,
    title: str = "",
    up_axis: int = 1,
) -> Path:
    """The object in 3D with the best palm placements marked (a grasp search's picture).

    Parameters
    ----------
    vertices_m, triangles : arrays
        The surface mesh in the object frame [m] and its ``(F, 3)`` vertex indices.
    marks : sequence of dict
        One per placement, best first: ``label`` (str), ``palm_m`` (3,) the palm
        centre and ``cups_m`` (K, 3) the active cups' contact points [m].
    path : path
        PNG file to write (atomically).
    up_axis : int
        Object axis drawn vertically (1: y, the world's vertical at the start of a path).
    """
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    order = [a for a in (0, 1, 2) if a != up_axis] + [up_axis]
    names = [["x", "y", "z"][a] for a in order]
    v_mm = np.asarray(vertices_m)[:, order] * 1e3
    fig = _figure(figsize=(7.0, 6.0))
    ax = fig.add_subplot(projection="3d")
    ax.add_collection3d(Poly3DCollection(v_mm[np.asarray(triangles)], facecolor="0.85", edgecolor="0.6",
                                         linewidth=0.2, alpha=0.35))
    colours = colormaps["viridis"](np.linspace(0.0, 0.85, max(len(marks), 1)))
    for mark, colour in zip(marks, colours):
        cups = np.atleast_2d(mark["cups_m"])[:, order] * 1e3
        palm = np.asarray(mark["palm_m"])[order] * 1e3
        ax.scatter(*cups.T, s=14, color=colour, depthshade=False)
        ax.scatter(*palm, s=60, marker="*", color=colour, edgecolor="k", linewidth=0.4, depthshade=False)
        ax.text(*palm, f" {mark['label']}", fontsize=7, color="k")
    lo, hi = v_mm.min(axis=0), v_mm.max(axis=0)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(np.maximum(hi - lo, 1e-9))
    ax.set_xlabel(f"{names[0]} [mm]")
    ax.set_ylabel(f"{names[1]} [mm]")
    ax.set_zlabel(f"{names[2]} [mm]")
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return save_png(fig, path)


def plot_solver_scaling(result: dict, path: str | Path) -> Path:
    """Scaling of the fast solver: time per step vs steps and vs K, memory vs steps.

    Parameters
    ----------
    result : dict
        What :func:`polypus.bench.run_benchmark` returns.
    path : path
        PNG file to write (atomically).
    """
    fig, (a1, a2, a3) = _subplots(1, 3, figsize=(12, 3.6))
    st = result["scaling_steps"]
    a1.semilogx([r["steps"] for r in st], [r["us_per_step"] for r in st], "o-")
    a1.set(xlabel="steps", ylabel="us per step (1 core)", title="time per step vs steps", ylim=(0, None))
    a2.loglog([r["steps"] for r in st], [r["peak_MiB"] for r in st], "o-")
    a2.set(xlabel="steps", ylabel="peak memory [MiB]", title="memory vs steps")
    ck = result["scaling_cups"]
    a3.plot([r["cups"] for r in ck], [r["us_per_step"] for r in ck], "o-")
    a3.set(xlabel="cups K", ylabel="us per step (1 core)", title="time per step vs K", ylim=(0, None))
    for a in (a1, a2, a3):
        a.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return save_png(fig, path)


def plot_retime(
    curves: Sequence[tuple[str, np.ndarray, np.ndarray, np.ndarray]],
    limit_N: float,
    path: str | Path,
    title: str = "",
) -> Path:
    """Speed of G and MVF against time for several timings of one path (issue 12).

    Parameters
    ----------
    curves : sequence of (label, t_s, speed_m_s, mvf_N)
        One timing each (e.g. the time-optimal one and the uniform scaling).
    limit_N : float
        ``capacity / S`` [N], drawn as a line.
    path : path
        PNG file to write (atomically).
    """
    fig, (ax_v, ax_f) = _subplots(2, 1, sharex=True, figsize=(6.4, 5.6))
    for label, t, speed, mvf in curves:
        ax_v.plot(t, speed, lw=1.3, label=label)
        ax_f.plot(t, mvf, lw=1.3, label=label)
    ax_f.axhline(limit_N, color="k", ls="--", lw=1.0, label=f"capacity / S = {limit_N:.2f} N")
    ax_v.set_ylabel("speed of G [m/s]")
    ax_f.set_ylabel("minimum vacuum force per cup [N]")
    ax_f.set_xlabel("time [s]")
    ax_f.set_ylim(bottom=0)
    for ax in (ax_v, ax_f):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    if title:
        ax_v.set_title(title, fontsize=10)
    fig.tight_layout()
    return save_png(fig, path)


def plot_simulation(series: dict, pull_N: float, path: str | Path, title: str = "") -> Path:
    """Displacement of the cup points and the rigid MVF against time, from a simulated run.

    ``series`` as :func:`polypus.sim.series.simulation_series` gives it (mm,
    degrees, N); ``pull_N`` is the simulated pull per cup.
    """
    fig, (top, bottom) = _subplots(2, 1, figsize=(7, 6), sharex=True)
    t = np.asarray(series["t_s"])
    top.plot(t, series["slip_mm"], label="largest tangential slip")
    top.plot(t, series["separation_mm"], label="largest separation")
    top.set_ylabel("displacement from the pad [mm]")
    top.set_yscale("symlog", linthresh=1e-3)
    top.grid(alpha=0.3)
    top.legend(fontsize=8)
    if "rigid_mvf_N" in series:
        mvf = np.array([np.nan if v is None else v for v in series["rigid_mvf_N"]], dtype=float)
        bottom.plot(t, mvf, label="MVF, rigid model")
    bottom.axhline(pull_N, color="C3", ls="--", lw=1, label=f"simulated pull {pull_N:.2f} N")
    bottom.set_ylabel("force per cup [N]")
    bottom.set_xlabel("time [s]")
    bottom.set_ylim(bottom=0)
    bottom.grid(alpha=0.3)
    bottom.legend(fontsize=8)
    if title:
        top.set_title(title, fontsize=10)
    fig.tight_layout()
    return save_png(fig, path)
