"""The pandas-free pages: their tables are the HTML that DataFrame.to_html writes for the sweep's report."""

import subprocess
import sys

import numpy as np
import pandas as pd

from polypus.viz.pages import rows_table_html
from polypus.viz.report import table_html


def test_rows_table_is_the_dataframe_table():
    columns = ["scenario", "paper", "polypus", "ok", "steps", "note"]
    rows = [["box <T0.6> & co", 28.82, 28.8155, True, 605, "Sec. 4.1: fast"],
            ["box", None, 17.1712345, False, 1205, ""],
            ["prism", 15.0, np.float64(np.inf), True, 3005, "a 'quote' \"here\""],
            ["sphere", 1e-7, np.nan, True, 7, "-"]]
    assert rows_table_html(columns, rows) == table_html(pd.DataFrame(rows, columns=columns))


def test_rows_table_with_no_rows_is_the_empty_dataframe_table():
    assert rows_table_html([], []) == table_html(pd.DataFrame([]))


def test_the_reproduce_report_needs_no_pandas():
    """``polypus reproduce`` imports what writes its report, and pandas is not among it (a second at start)."""
    code = ("import sys; import polypus.viz.pages, polypus.studies.reproduce; "
            "print('pandas' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
