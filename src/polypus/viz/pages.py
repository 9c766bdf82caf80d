"""Self-contained HTML pages: the page, its figures and tables, and the report of ``polypus reproduce``.

The page needs no other file and no network, so it can be mailed. Nothing
here needs pandas (a second of the first run's import time): the sweep's
report (:mod:`.report`) builds its tables from DataFrames, the
reproduction's from rows, in the same HTML.
"""

from __future__ import annotations

import base64
import html
from datetime import datetime, timezone
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from ..files.atomic import atomic_path

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:2em auto;max-width:1100px;
color:#222;padding:0 1em}
h1{font-size:1.6em}h2{font-size:1.25em;border-bottom:1px solid #ddd;padding-bottom:.2em;margin-top:1.6em}
table{border-collapse:collapse;font-size:.85em;margin:.6em 0}
th,td{border:1px solid #ccc;padding:.2em .5em;text-align:right}th{background:#f3f3f3}
td:first-child,th:first-child{text-align:left}
figure{display:inline-block;width:47%;margin:.5em;vertical-align:top}figcaption{font-size:.85em;color:#555}
img{max-width:100%;border:1px solid #eee}.muted{color:#666;font-size:.9em}
"""


def figure_html(png: bytes, caption: str) -> str:
    """An ``<img>`` with the PNG embedded as a data URI, and its caption."""
    data = base64.b64encode(png).decode("ascii")
    cap = html.escape(caption)
    return (f'<figure><img src="data:image/png;base64,{data}" alt="{cap}">'
            f"<figcaption>{cap}</figcaption></figure>")


def rows_table_html(columns: Sequence[str], rows: Iterable[Sequence], float_format: str = "{:.4g}") -> str:
    """Rows as an HTML table (values escaped), in the HTML of ``DataFrame.to_html`` that :mod:`.report` writes.

    A float is written with ``float_format`` (``-`` where not finite), None as ``-``, anything else as ``str``.
    """
    def cell(v) -> str:
        if isinstance(v, (float, np.floating)):
            return "-" if not np.isfinite(v) else float_format.format(v)
        return "-" if v is None else str(v)

    head = "".join(f"      <th>{html.escape(str(c), quote=False)}</th>\n" for c in columns)
    body = "".join("    <tr>\n" + "".join(f"      <td>{html.escape(cell(v), quote=False)}</td>\n" for v in row)
                   + "    </tr>\n" for row in rows)
    return (f'<table class="dataframe">\n  <thead>\n    <tr style="text-align: right;">\n{head}    </tr>\n'
            f"  </thead>\n  <tbody>\n{body}  </tbody>\n</table>")


def page_html(title: str, sections: Iterable[tuple[str, str]], subtitle: str = "") -> str:
    """A whole page from ``(heading, body html)`` sections."""
    stamp = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    body = "\n".join(f"<h2>{html.escape(h)}</h2>\n{b}" for h, b in sections)
    sub = f"<p class='muted'>{html.escape(subtitle)}</p>" if subtitle else ""
    return (f"<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
            f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>"
            f"<h1>{html.escape(title)}</h1>{sub}<p class='muted'>written by polypus, {stamp}</p>\n"
            f"{body}\n</body></html>\n")


def write_html(text: str, path: str | Path) -> Path:
    """Write the page atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def reproduce_report(results: dict, rows: Sequence, figures: Sequence[tuple[str, Path]],
                     path: str | Path, contact_figures: Sequence[tuple[str, Path]] = (),
                     contact_words: Sequence[str] = ()) -> Path:
    """Write the HTML report of ``polypus reproduce``.

    Parameters
    ----------
    results : dict of str to ScenarioResult
    rows : sequence of ComparisonRow
        What :func:`polypus.reproduce.run_paper_scenarios` returns.
    figures : sequence of (caption, PNG path)
        The figures already written by :func:`polypus.reproduce.write_outputs`.
    path : path
        HTML file to write (atomically).
    contact_figures, contact_words : sequences
        ``reproduce --compare-contact``: each validation case's MVF under every contact model
        (PNG paths with captions) and what each model changes in the paper's conclusions.
    """
    table = [r.as_dict() for r in rows]
    for r in table:
        v = r["relative_difference"]
        r["relative_difference"] = "-" if v is None or not np.isfinite(v) else f"{100 * v:+.2f} %"
    columns = list(table[0]) if table else []
    summary_columns = ["scenario", "feasible", "peak_mvf_N", "peak_time_s", "peak_theta_deg", "final_mvf_N", "steps", "solver"]
    summary = [[s[c] for c in summary_columns] for s in (r.summary() for r in results.values())]
    figs = [figure_html(Path(png).read_bytes(), caption) for caption, png in figures]
    sections = [("polypus against the paper", rows_table_html(columns, [[r[c] for c in columns] for r in table])),
                ("Figures", "\n".join(figs) or "<p>no paper figure among these scenarios</p>"),
                ("Scenarios", rows_table_html(summary_columns if summary else [], summary))]
    if contact_figures or contact_words:
        words = "".join(f"<li>{html.escape(w)}</li>" for w in contact_words)
        sections.append(("Contact models: the band between them, and the simulated onset",
                         (f"<ul>{words}</ul>" if words else "")
                         + "\n".join(figure_html(Path(png).read_bytes(), c) for c, png in contact_figures)))
    return write_html(page_html("polypus: reproduction of the paper", sections), path)
