"""``max`` and ``min`` for the kernels: the builtins' values, as selects that LLVM vectorises.

numba's builtin ``max`` and ``min`` compare through an internal call whose
status is checked by a switch. A loop that holds one is never vectorised
(LLVM's remark: "call instruction cannot be vectorized"), and in a scalar
loop the call costs about a third of a 19-entry maximum. The selects below
follow the builtins' own rule, so they give the same values, NaN included:
a NaN second argument is never taken, a NaN first one is kept.
"""

from __future__ import annotations

import numba as nb

from .constants import JIT


@nb.njit(inline="always", **JIT)
def larger(a, b):
    """``max(a, b)`` as numba's builtin computes it: ``b if b > a else a``."""
    return b if b > a else a


@nb.njit(inline="always", **JIT)
def running_max(a, b):
    """``larger(a, b)`` for a maximum kept in an array, ``m[l] = running_max(m[l], v)``.

    Of ``m[l] = larger(m[l], v)`` LLVM makes a store only where ``v`` is larger,
    which leaves the loop scalar or makes a masked store (``vmaskmovpd``, several
    times slower than a store on AMD's cores). Adding ``0.0`` (exact: it changes
    nothing but a ``-0.0`` into ``0.0``) keeps the store unconditional.
    """
    return (b if b > a else a) + 0.0


@nb.njit(inline="always", **JIT)
def smaller(a, b):
    """``min(a, b)`` as numba's builtin computes it: ``b if b < a else a``."""
    return b if b < a else a
