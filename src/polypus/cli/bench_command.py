"""``polypus bench``: the solver benchmark (the same as ``python benchmarks/bench_solver.py``), or with
``--contact MODEL`` that contact model's speed beside its CVXPY reference (``benchmarks/bench_contact.py``)."""

from __future__ import annotations

import argparse
import json

import typer

from ..contact import ContactSettings
from .common import ContactOpt, guarded


@guarded
def bench(ctx: typer.Context, contact: ContactOpt = None) -> None:
    """Time the MVF solvers side by side (same as `python benchmarks/bench_solver.py`).

    Options are passed on: --quick, --full, --json, --plot PATH. With --contact other than rigid (the
    paper's model, which the solver benchmark times): that model's us/step on the box and the trapezoid
    beside its CVXPY reference in the same run (--quick, --json).
    """
    if contact is not None:
        ContactSettings(model=contact)  # an unknown model is an error naming contact.model (exit 2)
    if contact is None or contact == "rigid":
        from ..bench import main as bench_main  # the benchmark imports every solver

        raise typer.Exit(bench_main(list(ctx.args)) or 0)
    raise typer.Exit(_contact_bench(contact, list(ctx.args)))


def _contact_bench(model: str, argv: list[str]) -> int:
    """``polypus bench --contact MODEL [--quick] [--json]``."""
    from ..contact.benchmark import contact_benchmark, format_speed  # solves with CVXPY beside

    ap = argparse.ArgumentParser(prog=f"polypus bench --contact {model}")
    ap.add_argument("--quick", action="store_true", help="fewer steps")
    ap.add_argument("--json", action="store_true", help="print the rows as one JSON object")
    args = ap.parse_args(argv)
    rows = contact_benchmark(steps=40 if args.quick else 200, reference_steps=5 if args.quick else 20,
                             models=(model,))
    print(json.dumps({"contact": model, "speed": rows}, indent=1) if args.json else format_speed(rows))
    return 0
