"""``polypus retime``: the time-optimal timing of a scenario's path for a cup and a safety factor.

Exit status 3: the cup cannot hold the object even at rest somewhere on the path.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from ..defaults import DEFAULT_SAFETY_FACTOR, DEFAULT_SOLVER, DEFAULT_VACUUM_KPA, RETIME_GRID_POINTS
from ..scenario.files import load_scenario
from .common import CatalogueOpt, JsonOpt, SafetyOpt, ScenarioArg, SolverOpt, VacuumOpt, console, guarded, print_json
from .sizing_commands import _sizing_inputs


@guarded
def retime(
    scenario: ScenarioArg,
    cup: Annotated[str, typer.Option("--cup", help="catalogue name of the cup")],
    safety: SafetyOpt = DEFAULT_SAFETY_FACTOR,
    contact: Annotated[Optional[str], typer.Option("--contact", help="contact model: rigid (the paper's), compliant or elastic; "
                                                    "default the scenario's, else rigid")] = None,
    joint_limits: Annotated[bool, typer.Option("--joint-limits", help="respect the robot's joint velocity and "
                                                                    "acceleration limits (URDF)")] = False,
    json_out: JsonOpt = False,
    out: Annotated[Path, typer.Option("--out", help="folder for the retimed CSV, scenario, figure and JSON")]
    = Path("polypus-results"),
    grid: Annotated[int, typer.Option("--grid", help="grid points along the path")] = RETIME_GRID_POINTS,
    vacuum_kpa: VacuumOpt = DEFAULT_VACUUM_KPA,
    catalogue: CatalogueOpt = None,
    solver: SolverOpt = DEFAULT_SOLVER,
) -> None:
    """Fastest timing of the scenario's path whose MVF stays within capacity / S (TOPP-RA)."""
    # Imported here: the planner's compiled kernels import numba, which no other command but the fast
    # solver's needs (`polypus --help` and a small `solve` or `reproduce` start without it).
    from ..studies.retime import retime as retime_path
    from ..studies.retime_report import compare, write_outputs

    cat, solver = _sizing_inputs(catalogue, vacuum_kpa, safety, solver)
    chosen = cat.get(cup)
    spec = load_scenario(scenario)
    result = retime_path(spec, chosen, vacuum_kpa, safety, solver, grid, joint_limits, contact)
    report = compare(result, chosen, vacuum_kpa)
    paths = write_outputs(report, out)
    s = report.summary(str(paths["csv"]))
    if json_out:
        print_json(s)
        return
    console.print(f"[bold]{spec.name}[/] with {cup}, S = {safety:g} (limit {s['limit_N']:.2f} N, {result.scenario.contact.model} contacts): "
                  f"motion {s['motion_time_s']:.4f} s, total {s['total_time_s']:.4f} s "
                  f"(original {s['original_total_time_s']:.4f} s)")
    if s["uniform_motion_time_s"] is not None:
        console.print(f"  uniform scaling: motion {s['uniform_motion_time_s']:.4f} s, total "
                      f"{s['uniform_total_time_s']:.4f} s; time-optimal / uniform = "
                      f"{s['motion_time_ratio_to_uniform']:.3f}")
    console.print(f"  peak MVF {s['peak_mvf_N']:.3f} N; {s['grid_points']} grid points, planned in "
                  f"{s['planning_s']:.2f} s")
    console.print(f"  wrote {', '.join(str(p) for p in paths.values())}; check with "
                  f"`polypus solve {paths['toml']}`", soft_wrap=True)
