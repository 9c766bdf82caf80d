"""``polypus cache``: where numba's compiled kernels are kept, how much they take; ``--clear``, ``--compile``."""

from __future__ import annotations

from typing import Annotated

import typer

from .. import numba_cache
from ..exceptions import InputError
from ..mvf.registry import resolve_solver
from .common import console, guarded


@guarded
def cache(clear: Annotated[bool, typer.Option("--clear", help="remove every compiled kernel")] = False,
          compile_now: Annotated[bool, typer.Option("--compile", help="compile the fast solver's kernels now "
                                                    "(a minute or two; a no-op where they are compiled)")] = False,
          ) -> None:
    """Show (or --clear, or --compile) the compiled kernels' cache: one directory per kernel package and digest.

    The next run after --clear compiles the solver again where a job is large enough to earn it back
    (about 30 processor-seconds for a trajectory, 90 for every path); smaller jobs with the
    solver "auto" take Clarabel until the kernels are compiled. Do not clear while another polypus
    process runs: one that is compiling could fail to save its kernels.
    """
    root = numba_cache.cache_root()
    if clear:
        freed = numba_cache.clear()
        console.print(f"removed {root} ({freed / 1e6:.1f} MB)", highlight=False)
        return
    if compile_now:
        if resolve_solver("auto") != "fast":
            raise InputError("--compile: the fast solver is not available here (numba does not import)")
        from ..mvf.fast.readiness import compile_kernels

        with console.status("compiling the fast solver's kernels (a minute or two)..."):
            seconds = compile_kernels()
        console.print(f"the fast solver's kernels are ready ({seconds:.1f} s)", highlight=False)
    rows = numba_cache.entries()
    console.print(f"{root}: {len(rows)} digest(s), {sum(r[2] for r in rows) / 1e6:.1f} MB", highlight=False)
    for name, files, size in rows:
        console.print(f"  {name}  {files} files  {size / 1e6:.1f} MB", highlight=False)
