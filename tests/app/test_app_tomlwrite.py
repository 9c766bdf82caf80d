"""The TOML writer of the design page's download: tomllib reads back what it wrote."""

from __future__ import annotations

import math
import tomllib

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from polypus.app import model, tomlwrite
from polypus.scenario.files import builtin_names

keys = st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), min_size=1, max_size=8)
scalars = (st.booleans() | st.integers(-2**63, 2**63 - 1) | st.floats(allow_nan=False)
           | st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=10)
           | st.datetimes() | st.dates() | st.times())
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=4), max_leaves=8)
tables = st.recursive(st.dictionaries(keys, values, max_size=4),
                      lambda inner: st.dictionaries(keys, inner | st.lists(inner, min_size=1, max_size=3), max_size=3),
                      max_leaves=6)


@given(tables)
@settings(max_examples=300, deadline=None)
def test_round_trip(data):
    assert tomllib.loads(tomlwrite.dumps(data)) == data


@pytest.mark.parametrize("name", builtin_names())
def test_every_builtin_scenario_round_trips(name):
    data = model.read_base(name)
    assert tomllib.loads(tomlwrite.dumps(data)) == data


def test_special_floats_and_none():
    back = tomllib.loads(tomlwrite.dumps({"a": math.inf, "b": -math.inf, "c": math.nan}))
    assert back["a"] == math.inf and back["b"] == -math.inf and math.isnan(back["c"])
    with pytest.raises(TypeError, match="x.y is None"):
        tomlwrite.dumps({"x": {"y": None}})


def test_scenario_arrays_are_inline():
    text = tomlwrite.dumps(model.read_base("paper-box-mu0.6"))
    assert "size_mm = [610, 500, 100]" in text and "\n[[paper]]\n" in text
