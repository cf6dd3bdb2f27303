"""Example factories, hypothesis strategies and comparisons shared by the knowledge tests."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from analogy.constants import TOL
from analogy.examples import OPERATIONS, ORIGINS, Example, Operation

CONTACT_METHODS = ("legacy", "exact")


def make_example(i: int = 0, **overrides) -> Example:
    """A valid example whose numbers depend on ``i`` (so examples differ)."""
    fields = dict(
        scene=f"scene-{i % 3}",
        target=f"Object.{i}",
        center=[float(i), 2.5 * i, -1.25],
        half_size=[10.0, 20.0 + i, 30.0],
        levels=[0, 2, 1, 0, 2, i % 3],
        fractions=[0.0, 1.0, 0.5, np.nan, 1.0, 0.25],
        operations={
            "push": Operation([1.0, 2.0, 3.0 + i], [0.0, 0.0, -1.0]),
            "pull": None,
            "spatula": Operation([0.5, -0.5, i], [1.0, 0.0, 0.0]),
        },
        scene_path=f"scenes/scene-{i % 3}.obj",
        scene_sha256="ab" * 32,
        contact_method="exact",
        origin="taught",
        origin_detail=f"test {i}",
    )
    fields.update(overrides)
    return Example(**fields)


def assert_same_example(a: Example, b: Example, check_id: bool = False) -> None:
    """Field-by-field equality (NaN fractions equal; -0.0 equals 0.0)."""
    for name in ("scene", "target", "unit", "up", "scene_path", "scene_sha256", "contact_method", "origin", "origin_detail"):
        assert getattr(a, name) == getattr(b, name), name
    assert np.array_equal(a.center, b.center)
    assert np.array_equal(a.half_size, b.half_size)
    assert np.array_equal(a.levels, b.levels)
    assert np.array_equal(a.fractions, b.fractions, equal_nan=True)
    for op in OPERATIONS:
        x, y = a.operations[op], b.operations[op]
        assert (x is None) == (y is None), op
        if x is not None:
            assert np.array_equal(x.point, y.point) and np.array_equal(x.vector, y.vector), op
    if check_id:
        assert a.id == b.id


def bits(values) -> bytes:
    """The exact bytes of float64 values (distinguishes -0.0 and 0.0)."""
    return np.asarray(values, dtype=np.float64).tobytes()


#: Any Unicode text SQLite and TOML can hold (no lone surrogates), quotes, backslashes and controls included.
texts = st.text(
    alphabet=st.one_of(
        st.sampled_from('"\\\'\n\t\r\x00\x7f\x1b[]={}#é✓𝄞 '),
        st.characters(blacklist_categories=("Cs",)),
    ),
    max_size=20,
)
#: Any float the store keeps as a coordinate: within TOL.max_coordinate, subnormals and -0.0 included.
finite = st.floats(min_value=-TOL.max_coordinate, max_value=TOL.max_coordinate)
vec3 = st.lists(finite, min_size=3, max_size=3)
#: A usable force direction: its largest component at least TOL.min_vector.
direction3 = vec3.filter(lambda v: max(abs(c) for c in v) >= TOL.min_vector)
#: Half sizes of a box with volume (the store refuses boxes flatter than TOL.flat_ratio).
half3 = st.lists(st.floats(min_value=1e-3, max_value=1e3), min_size=3, max_size=3)
fraction = st.one_of(st.just(float("nan")), st.floats(min_value=0.0, max_value=1.0))
operation = st.one_of(st.none(), st.builds(Operation, point=vec3, vector=direction3))


@st.composite
def examples(draw) -> Example:
    """A random valid example."""
    return Example(
        scene=draw(texts.filter(bool)),
        target=draw(texts),
        center=draw(vec3),
        half_size=draw(half3),
        levels=draw(st.lists(st.sampled_from([0, 1, 2]), min_size=6, max_size=6)),
        fractions=draw(st.lists(fraction, min_size=6, max_size=6)),
        operations={op: draw(operation) for op in OPERATIONS},
        unit=draw(st.sampled_from(["mm", "cm", "m"])),
        up=draw(st.sampled_from(["y", "z"])),
        scene_path=draw(texts),
        scene_sha256=draw(st.one_of(st.just(""), st.text("0123456789abcdef", min_size=64, max_size=64))),
        contact_method=draw(st.sampled_from(CONTACT_METHODS)),
        origin=draw(st.sampled_from(ORIGINS)),
        origin_detail=draw(texts),
    )
