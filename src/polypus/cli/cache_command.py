"""``polypus cache``: where numba's compiled kernels are kept, how much they take, and ``--clear``."""

from __future__ import annotations

from typing import Annotated

import typer

from .. import numba_cache
from .common import console, guarded


@guarded
def cache(clear: Annotated[bool, typer.Option("--clear", help="remove every compiled kernel")] = False) -> None:
    """Show (or --clear) the compiled kernels' cache: one directory per kernel package and sources digest.

    The next run after --clear compiles the solver again (about 40 processor-seconds). Do not clear
    while another polypus process runs: one that is compiling could fail to save its kernels.
    """
    root = numba_cache.cache_root()
    if clear:
        freed = numba_cache.clear()
        console.print(f"removed {root} ({freed / 1e6:.1f} MB)", highlight=False)
        return
    rows = numba_cache.entries()
    console.print(f"{root}: {len(rows)} digest(s), {sum(r[2] for r in rows) / 1e6:.1f} MB", highlight=False)
    for name, files, size in rows:
        console.print(f"  {name}  {files} files  {size / 1e6:.1f} MB", highlight=False)
