"""The kernels' max and min (fast/minmax.py): the builtins' values, bit for bit, NaN and signed zeros included."""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from polypus.mvf.fast.minmax import larger, running_max, smaller

EDGES = [0.0, -0.0, 1.0, -1.0, math.inf, -math.inf, math.nan, 5e-324, 1e308]
FLOATS = st.one_of(st.sampled_from(EDGES), st.floats(allow_nan=True, allow_infinity=True))


@nb.njit
def _ours(a, b):
    return larger(a, b), smaller(a, b), running_max(a, b)


@nb.njit
def _builtins(a, b):
    return max(a, b), min(a, b)


def _same(x: float, y: float) -> bool:
    """Equal bits, or both NaN."""
    return (math.isnan(x) and math.isnan(y)) or np.float64(x).tobytes() == np.float64(y).tobytes()


@settings(max_examples=300, deadline=None)
@given(FLOATS, FLOATS)
def test_larger_and_smaller_are_numbas_builtins(a, b):
    hi, lo, run = _ours(a, b)
    ref_hi, ref_lo = _builtins(a, b)
    assert _same(hi, ref_hi) and _same(lo, ref_lo)
    # running_max is larger, but for the sign of a zero (its + 0.0)
    assert _same(run, ref_hi) or (ref_hi == 0.0 and run == 0.0 and math.copysign(1.0, run) > 0)


def test_every_pair_of_edge_values():
    for a in EDGES:
        for b in EDGES:
            hi, lo, _ = _ours(a, b)
            ref_hi, ref_lo = _builtins(a, b)
            assert _same(hi, ref_hi) and _same(lo, ref_lo), (a, b)


def test_a_running_maximum_keeps_a_nan_it_met_first():
    """As the builtin: a NaN first argument is kept, a NaN second one is never taken."""
    assert math.isnan(_ours(math.nan, 1.0)[2])
    assert _ours(1.0, math.nan)[2] == 1.0
