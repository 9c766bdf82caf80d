"""What every command shares: exit codes, printing, options, and errors mapped by type.

Exit status: 0 success; 2 bad input (:class:`~polypus.exceptions.InputError`: a
one-line message naming the field, no traceback); 3 a grasp that cannot hold
(:class:`~polypus.exceptions.CannotHoldError`, or a result that cannot hold);
1 a sweep left incomplete, or a bug in polypus (said as such, with
``POLYPUS_DEBUG=1`` for the traceback); 130 interrupted.
"""

from __future__ import annotations

import functools
import json
import os
import sys
from pathlib import Path
from typing import Annotated, Callable, Optional

import click
import typer
from rich.console import Console

from ..defaults import DEFAULT_SAFETY_FACTOR, DEFAULT_SOLVER, DEFAULT_VACUUM_KPA
from ..exceptions import CannotHoldError, InputError

EXIT_INCOMPLETE = 1
EXIT_INTERNAL = 1
EXIT_BAD_INPUT = 2
EXIT_CANNOT_HOLD = 3
EXIT_INTERRUPTED = 130

# Off a terminal Rich would wrap tables at 80 columns; logs and pipes read better wider.
console = Console(width=None if sys.stdout.isatty() else 120)


def fail(message: str, code: int = EXIT_BAD_INPUT) -> None:
    """Print a one-line error on stderr and exit with ``code``."""
    first_line = " ".join(str(message).split())
    Console(stderr=True).print(f"[bold red]error:[/] {first_line}", highlight=False, soft_wrap=True, markup=True)
    raise typer.Exit(code)


def warn(message: str) -> None:
    """Print a one-line warning on stderr."""
    Console(stderr=True).print(f"[bold yellow]warning:[/] {message}", highlight=False, soft_wrap=True)


def note_compile(solver: str) -> None:
    """One line on stderr where the fast solver is about to compile its kernels (once per machine)."""
    if solver != "fast":
        return
    from ..mvf.fast.readiness import kernels_compiled

    if not kernels_compiled():
        Console(stderr=True).print("compiling the fast solver's kernels, once on this machine (a minute or two; "
                                   "`polypus cache --compile` does it ahead of a job)", highlight=False,
                                   soft_wrap=True)


def print_json(data: dict) -> None:
    sys.stdout.write(json.dumps(data, indent=2) + "\n")


def guarded(command: Callable) -> Callable:
    """Run a command with polypus's errors mapped to exit codes by their type (see the module docstring)."""
    @functools.wraps(command)
    def run(*args, **kwargs):
        try:
            return command(*args, **kwargs)
        except (typer.Exit, click.exceptions.Exit, click.ClickException, click.Abort):
            raise
        except InputError as exc:
            fail(str(exc), EXIT_BAD_INPUT)
        except CannotHoldError as exc:
            fail(str(exc), EXIT_CANNOT_HOLD)
        except KeyboardInterrupt:
            fail("interrupted", EXIT_INTERRUPTED)
        except Exception as exc:  # noqa: BLE001 - a SolverError or a bug: never a traceback for the user
            if os.environ.get("POLYPUS_DEBUG"):
                raise
            fail(f"internal error, a bug in polypus (rerun with POLYPUS_DEBUG=1 for the traceback): "
                 f"{type(exc).__name__}: {exc}", EXIT_INTERNAL)
    return run


# --- options shared by the commands ---------------------------------------------------------

ScenarioArg = Annotated[str, typer.Argument(help="built-in scenario name or path to a TOML file")]
JsonOpt = Annotated[bool, typer.Option("--json", help="print one JSON object")]
DtOpt = Annotated[Optional[float], typer.Option("--dt", help="time step [s] (overrides the scenario's)")]
SolverOpt = Annotated[str, typer.Option("--solver", help="MVF solver: auto (fast where available), fast, "
                                                         "clarabel, reference (CVXPY + Clarabel)")]
ContactOpt = Annotated[Optional[str], typer.Option(
    "--contact", help="contact model: rigid (the paper's), compliant, elastic, stable; default: the scenario's "
                      "[contact] model, else rigid (the sizing commands: the sizing default, stable)")]
OutOpt = Annotated[Optional[Path], typer.Option("--out", help="folder for the output files")]
VacuumOpt = Annotated[float, typer.Option("--vacuum-kpa", help="gauge vacuum [kPa], in (-101.325, 0); cup "
                                                               "capacities scale with its magnitude")]
SafetyOpt = Annotated[float, typer.Option("--safety", help="safety factor S >= 1 (capacity / S must cover the "
                                                           "peak MVF)")]
CatalogueOpt = Annotated[Optional[Path], typer.Option("--catalogue", help="cup catalogue (.toml or .csv); "
                                                                          "default: the built-in one")]

DEFAULTS = {"solver": DEFAULT_SOLVER, "vacuum_kpa": DEFAULT_VACUUM_KPA, "safety": DEFAULT_SAFETY_FACTOR}


def fmt_N(v: Optional[float]) -> str:
    return "-" if v is None else f"{v:.2f} N"


def show_warnings(warnings: list[str]) -> None:
    for w in warnings:
        warn(w)
