"""The ``polypus`` command: one module per command group (``*_commands``), errors mapped by type
(:mod:`.common`). A new command is a function in such a module, registered here."""

from __future__ import annotations

import typer

from .app_commands import app_command
from .bench_command import bench
from .cache_command import cache
from .retime_commands import retime
from .search_commands import search
from .simulate_command import simulate
from .sizing_commands import fastest, robust, size, worst_case_cmd
from .solve_commands import reproduce, scenarios, solve
from .sweep_commands import report, sweep

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Minimum vacuum force of an articulated suction gripper along a trajectory.")

for command in (scenarios, solve, reproduce, search, size, fastest, robust, retime):
    app.command()(command)
app.command("worst-case")(worst_case_cmd)
app.command()(sweep)
app.command()(report)
app.command()(simulate)
app.command()(cache)
app.command("app")(app_command)
app.command(context_settings={"allow_extra_args": True, "ignore_unknown_options": True})(bench)


def main() -> None:
    """Entry point of the console script."""
    app()


__all__ = ["app", "main"]
