"""The HTML report of a sweep's results (``polypus report results.parquet``), from its DataFrame.

The page and its pieces, and the report of ``polypus reproduce`` (re-exported
here), are :mod:`.pages`, which needs no pandas.
"""

from __future__ import annotations

import html
import itertools
from pathlib import Path
from typing import Sequence

import numpy as np
import pandas as pd

from ..exceptions import InputError
from ..studies.sweep import OUTPUT_COLUMNS
from .pages import figure_html, page_html, reproduce_report, write_html  # noqa: F401 - reproduce_report: re-exported
from .plotting import mvf_curves_png, ranking_png, sweep_heatmap_png, sweep_lines_png

#: Most lines drawn in one line plot, and most rows in the full results table.
MAX_LINES = 6
MAX_TABLE_ROWS = 500



# ---------------------------------------------------------------------------
# HTML pieces
# ---------------------------------------------------------------------------


def table_html(df: pd.DataFrame, float_format: str = "{:.4g}") -> str:
    """A DataFrame as an HTML table (values escaped)."""
    def fmt(v):
        if isinstance(v, (float, np.floating)):
            return "-" if not np.isfinite(v) else float_format.format(v)
        return "-" if v is None else str(v)

    return df.to_html(index=False, escape=True, border=0, na_rep="-",
                      formatters={c: fmt for c in df.columns})


# ---------------------------------------------------------------------------
# Sweep report
# ---------------------------------------------------------------------------


def input_columns(df: pd.DataFrame) -> list[str]:
    """The varied inputs of a results table (every column that is not an output)."""
    return [c for c in df.columns if c not in OUTPUT_COLUMNS]


def _numeric_varied(df: pd.DataFrame, inputs: Sequence[str]) -> list[str]:
    return [c for c in inputs if pd.api.types.is_numeric_dtype(df[c]) and df[c].nunique() > 1]


def _peak(df: pd.DataFrame) -> pd.Series:
    """Peak MVF where the case was solved and can hold, else NaN."""
    ok = df["ok"].astype(bool) & df["feasible"].astype(bool)
    return pd.to_numeric(df["peak_mvf_N"], errors="coerce").where(ok)


def _line_figures(df: pd.DataFrame, numeric: list[str]) -> list[str]:
    out = []
    data = df.assign(_peak=_peak(df))
    for x in numeric:
        others = [c for c in numeric if c != x]
        if others:
            hue = others[0]
            levels = np.sort(data[hue].unique())
            pick = levels[np.unique(np.linspace(0, len(levels) - 1, min(MAX_LINES, len(levels))).round().astype(int))]
            lines = []
            for level in pick:
                g = data[data[hue] == level].groupby(x)["_peak"].max(min_count=1)
                lines.append((f"{hue} = {level:.4g}", g.index.to_numpy(), g.to_numpy()))
            rest = " (max over the other inputs)" if len(others) > 1 else ""
            title = f"peak MVF against {x}, by {hue}{rest}"
        else:
            g = data.groupby(x)["_peak"].max(min_count=1)
            lines, title = [("", g.index.to_numpy(), g.to_numpy())], f"peak MVF against {x}"
        out.append(figure_html(sweep_lines_png(lines, x, title=title), title))
    return out


def _heatmaps(df: pd.DataFrame, numeric: list[str]) -> list[str]:
    out = []
    data = df.assign(_peak=_peak(df))
    for x, y in itertools.islice(itertools.combinations(numeric, 2), 3):
        grid = data.pivot_table(index=y, columns=x, values="_peak", aggfunc="max", dropna=False)
        title = f"peak MVF over {x} and {y}" + (" (max over the other inputs)" if len(numeric) > 2 else "")
        png = sweep_heatmap_png(grid.columns.to_numpy(float), grid.index.to_numpy(float),
                                grid.to_numpy(float), x, y, title=title)
        out.append(figure_html(png, title))
    return out


def _curve_cases(df: pd.DataFrame) -> pd.DataFrame:
    """Up to five cases spanning the range of peak MVF (lowest, quartiles, highest)."""
    held = df[_peak(df).notna()].assign(_peak=_peak(df)).sort_values("_peak")
    if held.empty:
        return held
    idx = np.unique(np.linspace(0, len(held) - 1, min(5, len(held))).round().astype(int))
    return held.iloc[idx]


def _curves_figure(df: pd.DataFrame, inputs: Sequence[str]) -> list[str]:
    if "curve_t_s" not in df.columns:
        return []
    curves = []
    for _, row in _curve_cases(df).iterrows():
        label = ", ".join(f"{c} = {_short(row[c])}" for c in inputs) or str(row["case_id"])
        mvf = np.array([np.nan if v is None else v for v in row["curve_mvf_N"]], dtype=float)
        curves.append((label, np.asarray(row["curve_t_s"], dtype=float), mvf))
    if not curves:
        return []
    title = "MVF along the trajectory: lowest, quartile and highest peak cases"
    return [figure_html(mvf_curves_png(curves, title), title)]


def _short(v) -> str:
    return f"{v:.4g}" if isinstance(v, (float, np.floating)) else str(v)


def _grasp_ranking(df: pd.DataFrame, inputs: Sequence[str]) -> tuple[list[str], str]:
    grasp_inputs = [c for c in inputs if c.startswith("grasp.") and df[c].nunique() > 1]
    if not grasp_inputs:
        return [], ""
    data = df.assign(_peak=_peak(df))
    ranked = (data.groupby(grasp_inputs, dropna=False)["_peak"].max(min_count=1)
                  .reset_index().sort_values("_peak", na_position="last").reset_index(drop=True))
    ranked.insert(0, "rank", np.arange(1, len(ranked) + 1))
    ranked = ranked.rename(columns={"_peak": "worst-case peak MVF [N]"})
    top = ranked.head(20)
    labels = [", ".join(_short(r[c]) for c in grasp_inputs) for _, r in top.iterrows()]
    values = top["worst-case peak MVF [N]"].to_numpy(float)
    title = f"grasps ranked by worst-case peak MVF ({', '.join(grasp_inputs)}), lowest first"
    return [figure_html(ranking_png(labels, np.nan_to_num(values, nan=0.0), title=title), title)], \
        table_html(top)


def _summary_table(df: pd.DataFrame) -> str:
    peak = _peak(df)
    rows = [("cases", len(df)), ("solved", int(df["ok"].sum())),
            ("can hold (finite MVF all along)", int(peak.notna().sum())),
            ("cannot hold", int((df["ok"].astype(bool) & ~df["feasible"].astype(bool)).sum())),
            ("invalid or failed", int((~df["ok"].astype(bool)).sum()))]
    if peak.notna().any():
        rows += [("lowest peak MVF [N]", f"{peak.min():.4g}"), ("highest peak MVF [N]", f"{peak.max():.4g}")]
    if "solver" in df.columns:
        rows.append(("solver", ", ".join(sorted(df["solver"].dropna().astype(str).unique()))))
    return table_html(pd.DataFrame(rows, columns=["", "value"]))


def sweep_sections(df: pd.DataFrame) -> list[tuple[str, str]]:
    """The sections of a sweep report: summary, figures, rankings and tables."""
    inputs = input_columns(df)
    numeric = _numeric_varied(df, inputs)
    sections = [("Summary", _summary_table(df)
                 + f"<p>varied inputs: {html.escape(', '.join(inputs) or 'none')}</p>")]
    figs = _line_figures(df, numeric) + _heatmaps(df, numeric)
    if figs:
        sections.append(("Peak MVF against the varied inputs", "\n".join(figs)))
    curves = _curves_figure(df, inputs)
    if curves:
        sections.append(("MVF curves", "\n".join(curves)))
    rank_figs, rank_table = _grasp_ranking(df, inputs)
    if rank_figs:
        sections.append(("Grasp ranking", "\n".join(rank_figs) + rank_table))
    bad = df[~(df["ok"].astype(bool) & df["feasible"].astype(bool))]
    if len(bad):
        reasons = bad.groupby("reason").size().reset_index(name="cases").sort_values("cases", ascending=False)
        sections.append(("Cases that failed or cannot hold", table_html(reasons)))
    held = df.assign(peak=_peak(df)).dropna(subset=["peak"]).sort_values("peak")
    cols = inputs + ["peak_mvf_N", "peak_time_s", "peak_theta_deg", "final_mvf_N"]
    cols += [c for c in ("selected_cup",) if c in df.columns]
    if len(held):
        sections.append(("Lowest peak MVF (20 best cases)", table_html(held[cols].head(20))))
    shown = df[["case_id"] + cols + ["feasible", "reason"]].head(MAX_TABLE_ROWS)
    note = f"<p class='muted'>first {MAX_TABLE_ROWS} of {len(df)} cases</p>" if len(df) > MAX_TABLE_ROWS else ""
    sections.append(("All cases", f"<details><summary>{len(shown)} rows</summary>{note}"
                                   f"{table_html(shown)}</details>"))
    return sections


def sweep_report(results: str | Path, path: str | Path, title: str | None = None) -> Path:
    """Write the HTML report of a sweep's results Parquet file.

    Raises
    ------
    InputError
        If the file is not a results table of ``polypus sweep``.
    """
    try:
        df = pd.read_parquet(results)
    except Exception as exc:  # noqa: BLE001 - pyarrow raises several types for a bad file
        raise InputError(f"{results}: cannot read as Parquet: {exc}") from None
    missing = {"case_id", "ok", "feasible", "reason", "peak_mvf_N"} - set(df.columns)
    if missing:
        raise InputError(f"{results}: not a sweep results table (missing columns: {', '.join(sorted(missing))})")
    title = title or f"polypus sweep: {Path(results).name}"
    return write_html(page_html(title, sweep_sections(df), subtitle=str(results)), path)
