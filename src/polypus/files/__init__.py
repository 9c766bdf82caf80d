"""Files polypus writes and reads besides scenarios: atomic outputs, exports, the
sweep result store (:mod:`.resultstore`, imported on its own: it needs pyarrow), trajectory CSVs. Nothing here knows how the MVF is solved."""

from .atomic import atomic_path
from .export import write_json, write_series_csv
from .trajectory_csv import CSV_COLUMNS, read_trajectory_csv, write_trajectory_csv

__all__ = ["CSV_COLUMNS", "atomic_path", "read_trajectory_csv", "write_json",
           "write_series_csv", "write_trajectory_csv"]
