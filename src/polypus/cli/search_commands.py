"""``polypus search``: the palm placement of least peak MVF."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer
from rich.table import Table

from ..defaults import DEFAULT_SOLVER, SIZING_CONTACT_MODEL
from ..files.atomic import atomic_path
from ..mvf.registry import resolve_solver
from ..scenario.files import load_scenario
from ..studies.search import distinct, search_grasps
from ..scenario.build import with_contact_model
from .common import (EXIT_CANNOT_HOLD, ContactOpt, DtOpt, JsonOpt, ScenarioArg, SolverOpt, console, fail, guarded,
                     note_compile, print_json)


@guarded
def search(
    scenario: ScenarioArg,
    candidates: int = typer.Option(300, "--candidates", min=1, help="random palm placements to try"),
    forbid_face: list[str] = typer.Option([], "--forbid-face",
                                          help="face number or direction (+x, -y, ...) to keep off; repeatable"),
    min_cups: int = typer.Option(1, "--min-cups", min=1, help="least number of active cups"),
    seed: int = typer.Option(0, "--seed", help="seed of the sampling"),
    dt: DtOpt = None,
    solver: SolverOpt = DEFAULT_SOLVER,
    json_out: JsonOpt = False,
    out: Optional[Path] = typer.Option(None, "--out", help="folder for the table (CSV, Parquet) and the picture"),
    contact: ContactOpt = None,
) -> None:
    """Search the palm placement of least peak MVF over the object's surface.

    The placements are ranked under the sizing default contact model (stable) unless the scenario
    or --contact names one; --contact rigid ranks by the paper's model.
    """
    spec = with_contact_model(load_scenario(scenario), contact, SIZING_CONTACT_MODEL)
    note_compile(resolve_solver(solver))
    with console.status(f"searching {spec.name}") as status:
        result = search_grasps(spec, candidates, forbid_face, min_cups, seed, solver, dt,
                               on_stage=lambda message: status.update(f"{spec.name}: {message}"))
    best = distinct(result.feasible, 10)
    if out is not None:
        _write_search_outputs(result, best, spec.name, out)
    if json_out:
        print_json(result.to_json())
    else:
        _print_search(result, best)
    if not result.feasible:
        why = result.candidates[0].reason if result.candidates else "no candidate"
        fail(f"{spec.name}: no placement holds along the trajectory (best: {why})", EXIT_CANNOT_HOLD)


def _print_search(result, best) -> None:
    console.print(f"[bold]{result.scenario}[/]: {len(result.candidates)} placements in {result.seconds:.1f} s "
                  f"({len(result.feasible)} hold), {result.steps} steps, solver {result.solver}, "
                  f"contact model {result.contact_model}")
    faces = result.surface.faces
    if len(faces) <= 24:
        console.print("faces: " + "; ".join(
            f"{f.index} n=({f.normal[0]:+.2f},{f.normal[1]:+.2f},{f.normal[2]:+.2f})" for f in faces),
            soft_wrap=True)
    table = Table("rank", "peak MVF [N]", "at t [s]", "where", "cups", "face", "kind", "point [mm]",
                  "finger axis", title="best distinct placements")
    for k, c in enumerate(best, 1):
        p = c.placement
        table.add_row(str(k), f"{c.peak_mvf_N:.2f}", f"{c.peak_time_s:.3f}", c.peak_where, str(c.active_cups),
                      str(p.face), p.kind, " ".join(f"{v / 1e-3:.0f}" for v in p.point_G),
                      " ".join(f"{v:+.2f}" for v in p.finger_axis_G))
    console.print(table)


def _write_search_outputs(result, best, name: str, out: Path) -> None:
    from ..viz.plotting import plot_grasp_candidates  # matplotlib: only when a figure is written

    table = result.table()
    with atomic_path(out / f"{name}-search.csv") as tmp:
        table.to_csv(tmp, index=False)
    with atomic_path(out / f"{name}-search.parquet") as tmp:
        table.to_parquet(tmp, index=False)
    marks = [{"label": f"#{k} {c.peak_mvf_N:.1f} N", "palm_m": c.grasp.p_G_palm, "cups_m": c.grasp.active_p_G}
             for k, c in enumerate(best[:5], 1)]
    mesh = result.surface.mesh
    plot_grasp_candidates(mesh.vertices, mesh.faces, marks, out / f"{name}-search.png",
                          title=f"{name}: best placements (peak MVF per cup)")
