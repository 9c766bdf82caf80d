"""A small design sweep on a local Dask cluster: peak MVF against friction and rotation time.

    python examples/local_sweep.py [OUTPUT_FOLDER]

Six cases (3 friction coefficients x 2 durations) of the paper's box on two worker processes.
Writes ``sweep.parquet`` (one row per case) and ``report.html`` (figures and tables) into
OUTPUT_FOLDER (default ``example-output/``). `polypus sweep FILE` is the same on the command line.
"""

import sys
from pathlib import Path

import pandas as pd

from polypus.studies.sweep import parse_sweep
from polypus.studies.sweep_run import close_client, open_client, run_sweep
from polypus.viz.report import sweep_report


def main(out: Path) -> None:
    # The same content as a sweep TOML file: a base scenario, fixed overrides and the inputs to vary
    # (any scenario field, by dotted path).
    sweep = parse_sweep({
        "base": "paper-box-mu0.6",
        "set": {"dt_s": 0.005},
        "vary": {"mu": [0.4, 0.6, 0.8], "motion.duration_s": [0.6, 1.2]},
    })
    print(f"{len(sweep.cases)} cases varying {', '.join(sweep.varied)}")

    client, cluster = open_client(workers=2)
    try:
        run = run_sweep(sweep, out / "sweep.parquet", client)   # rerun: stored cases are skipped
    finally:
        close_client(client, cluster)   # the workers stop before the scheduler, quietly
    print(f"solved {run.solved} cases in {run.elapsed_s:.1f} s")

    rows = pd.read_parquet(out / "sweep.parquet")
    # selected_cup: the smallest catalogued cup whose capacity / 2 (the safety factor) covers the peak; empty: none
    print(rows[["mu", "motion.duration_s", "peak_mvf_N", "selected_cup"]].to_string(index=False))
    sweep_report(out / "sweep.parquet", out / "report.html")
    print(f"wrote {out / 'sweep.parquet'} and {out / 'report.html'}")


if __name__ == "__main__":    # Dask starts worker processes that import this file: work only under this guard
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "example-output"))
