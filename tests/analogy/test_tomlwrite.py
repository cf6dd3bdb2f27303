"""analogy.tomlwrite: every value reads back exactly with tomllib; fixed formatting."""

from __future__ import annotations

import math
import struct
import tomllib

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from analogy.errors import BadValueError
from analogy.tomlwrite import float_array, inline_table, toml_float, toml_key, toml_string, toml_value

scalars = st.one_of(
    st.text(max_size=20), st.booleans(), st.integers(-(2**63), 2**63 - 1),
    st.floats(allow_nan=False, allow_infinity=False),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4),
        st.dictionaries(st.text(min_size=1, max_size=8), inner, max_size=4),
    ),
    max_leaves=12,
)


def bits(x: float) -> bytes:
    return struct.pack("<d", x)


def same(a, b) -> bool:
    """Equal, floats bit for bit (so -0.0 differs from 0.0)."""
    if isinstance(a, float) and isinstance(b, float):
        return bits(a) == bits(b)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    return type(a) is type(b) and a == b


@given(value=values)
def test_values_read_back_exactly(value):
    assert same(tomllib.loads(f"v = {toml_value(value)}")["v"], value)


@given(key=st.text(min_size=1, max_size=12), value=scalars)
def test_any_key_reads_back(key, value):
    assert same(tomllib.loads(f"{toml_key(key)} = {toml_value(value)}")[key], value)


def test_fixed_formatting():
    assert toml_key("offset_mm") == "offset_mm" and toml_key("a b") == '"a b"'
    assert toml_value({"left": 0.5, "back": 2}) == "{ left = 0.5, back = 2 }"
    assert inline_table([("top", 0), ("bottom", 2)], padded=False) == "{top = 0, bottom = 2}"
    assert inline_table([], padded=False) == "{}"
    assert toml_value([True, "x", 3, 0.1]) == '[true, "x", 3, 0.1]'
    assert float_array([1, -0.0, 1e16]) == "[1.0, -0.0, 1e+16]"
    assert toml_string('a"b\\c\n\x7f') == '"a\\"b\\\\c\\n\\u007f"'


def test_numpy_scalars_are_written_as_plain_numbers():
    assert toml_value([np.float64(0.25), np.int64(3), np.bool_(True)]) == "[0.25, 3, true]"


@pytest.mark.parametrize("bad", [math.inf, -math.inf, math.nan])
def test_non_finite_numbers_are_refused(bad):
    with pytest.raises(BadValueError, match="non-finite"):
        toml_float(bad)
    with pytest.raises(BadValueError):
        toml_value([1.0, bad])


def test_other_types_are_refused():
    with pytest.raises(BadValueError, match="cannot write set"):
        toml_value({1, 2})
