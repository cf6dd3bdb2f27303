"""Face names, up axes, the canonical frame and units."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from analogy.errors import BadValueError
from analogy.frames import (
    CANONICAL_NORMALS,
    FACE_INDEX,
    FACES,
    OPPOSITE,
    UNITS,
    UP_AXES,
    canonical_matrix,
    check_face,
    check_unit,
    check_up,
    from_canonical,
    half_sizes_to_canonical,
    scene_normals,
    to_canonical,
    unit_scale,
)

# The table, written out: outward normal of each face in the scene frame.
EXPECTED_NORMALS = {
    "y": {"top": (0, 1, 0), "bottom": (0, -1, 0), "front": (0, 0, 1), "back": (0, 0, -1),
          "right": (1, 0, 0), "left": (-1, 0, 0)},
    "z": {"top": (0, 0, 1), "bottom": (0, 0, -1), "front": (0, -1, 0), "back": (0, 1, 0),
          "right": (1, 0, 0), "left": (-1, 0, 0)},
}

finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)
vectors = arrays(np.float64, st.tuples(st.integers(1, 6), st.just(3)), elements=finite)
ups = st.sampled_from(UP_AXES)


def test_faces_and_tables():
    assert FACES == ("top", "bottom", "front", "back", "right", "left")
    assert [FACE_INDEX[f] for f in FACES] == list(range(6))
    assert CANONICAL_NORMALS.shape == (6, 3)
    for table in (CANONICAL_NORMALS, OPPOSITE):
        with pytest.raises(ValueError):
            table[0] = 0
    np.testing.assert_array_equal(CANONICAL_NORMALS[OPPOSITE], -CANONICAL_NORMALS)
    assert [FACES[i] for i in OPPOSITE] == ["bottom", "top", "back", "front", "left", "right"]


@pytest.mark.parametrize("up", ["y", "z"])
def test_scene_normals_match_the_face_table(up):
    normals = scene_normals(up)
    assert normals.shape == (6, 3)
    for face, expected in EXPECTED_NORMALS[up].items():
        np.testing.assert_array_equal(normals[FACE_INDEX[face]], expected, err_msg=f"{up}-up {face}")


def test_canonical_frame_is_the_y_up_scene_frame():
    np.testing.assert_array_equal(canonical_matrix("y"), np.eye(3))
    np.testing.assert_array_equal(scene_normals("y"), CANONICAL_NORMALS)


@pytest.mark.parametrize("up", ["y", "z"])
def test_scene_normals_go_to_canonical_normals(up):
    np.testing.assert_array_equal(to_canonical(scene_normals(up), up), CANONICAL_NORMALS)


@pytest.mark.parametrize("up", ["y", "z"])
def test_matrices_are_proper_rotations(up):
    m = canonical_matrix(up)
    assert m.shape == (3, 3)
    np.testing.assert_array_equal(m @ m.T, np.eye(3))
    assert round(np.linalg.det(m)) == 1
    with pytest.raises(ValueError):
        m[0, 0] = 7


@pytest.mark.parametrize("up", ["y", "z"])
def test_scene_frame_is_right_handed_with_faces(up):
    n = {face: scene_normals(up)[i] for i, face in enumerate(FACES)}
    # right x top = front in both frames (canonical: x cross y = z).
    np.testing.assert_array_equal(np.cross(n["right"], n["top"]), n["front"])
    np.testing.assert_array_equal(np.cross(n["top"], n["front"]), n["right"])


def test_z_up_conversion_by_example():
    # z-up scene: up is +z, front is -y; canonically up is +y, front is +z.
    np.testing.assert_array_equal(to_canonical([0, 0, 1], "z"), [0, 1, 0])
    np.testing.assert_array_equal(to_canonical([0, -1, 0], "z"), [0, 0, 1])
    np.testing.assert_array_equal(to_canonical([1, 0, 0], "z"), [1, 0, 0])
    np.testing.assert_array_equal(from_canonical([0, 1, 0], "z"), [0, 0, 1])
    np.testing.assert_array_equal(half_sizes_to_canonical([1, 2, 3], "z"), [1, 3, 2])
    np.testing.assert_array_equal(half_sizes_to_canonical([1, 2, 3], "y"), [1, 2, 3])


@settings(max_examples=200, deadline=None)
@given(v=vectors, up=ups)
def test_to_and_from_canonical_are_inverse(v, up):
    c = to_canonical(v, up)
    assert c.shape == v.shape and c.dtype == np.float64
    np.testing.assert_array_equal(from_canonical(c, up), v)
    np.testing.assert_array_equal(to_canonical(from_canonical(v, up), up), v)


@settings(max_examples=200, deadline=None)
@given(a=vectors, up=ups, data=st.data())
def test_conversion_keeps_lengths_and_cross_products(a, up, data):
    b = data.draw(arrays(np.float64, a.shape, elements=finite))
    np.testing.assert_allclose(np.linalg.norm(to_canonical(a, up), axis=-1), np.linalg.norm(a, axis=-1))
    # A proper rotation (det +1) keeps handedness: R(a x b) = Ra x Rb.
    np.testing.assert_allclose(to_canonical(np.cross(a, b), up), np.cross(to_canonical(a, up), to_canonical(b, up)),
                               rtol=1e-9, atol=1e-3)


@settings(max_examples=100, deadline=None)
@given(h=arrays(np.float64, 3, elements=st.floats(0, 1e6)), up=ups)
def test_half_sizes_stay_positive_and_are_permuted(h, up):
    c = half_sizes_to_canonical(h, up)
    assert np.all(c >= 0)
    assert sorted(c) == sorted(h)
    np.testing.assert_array_equal(c, np.abs(to_canonical(h, up)))


def test_stacks_of_vectors_keep_their_shape():
    v = np.arange(24, dtype=float).reshape(2, 4, 3)
    assert to_canonical(v, "z").shape == (2, 4, 3)
    np.testing.assert_array_equal(to_canonical(v, "z")[1, 2], to_canonical(v[1, 2], "z"))


@pytest.mark.parametrize("a, b, factor", [("mm", "m", 0.001), ("m", "mm", 1000.0), ("cm", "mm", 10.0),
                                          ("mm", "cm", 0.1), ("m", "cm", 100.0), ("cm", "cm", 1.0)])
def test_unit_scale(a, b, factor):
    assert unit_scale(a, b) == pytest.approx(factor)
    assert unit_scale(a, b) * unit_scale(b, a) == pytest.approx(1.0)
    assert UNITS[a] * unit_scale(b, a) == pytest.approx(UNITS[b])


@pytest.mark.parametrize("bad", ["inch", "MM", "", None, ["mm"], {"mm": 1}])
def test_bad_unit(bad):
    # Regression: unhashable values raised TypeError instead of BadValueError.
    with pytest.raises(BadValueError, match="unit must be one of mm, cm, m"):
        check_unit(bad)
    with pytest.raises(BadValueError):
        unit_scale(bad, "mm")


@pytest.mark.parametrize("bad", ["x", "Y", "", None, ["y"]])
def test_bad_up(bad):
    with pytest.raises(BadValueError, match="up axis must be 'y' or 'z'"):
        check_up(bad)
    with pytest.raises(BadValueError):
        to_canonical([1, 0, 0], bad)


@pytest.mark.parametrize("bad", ["Top", "side", "", None, ["top"]])
def test_bad_face(bad):
    with pytest.raises(BadValueError, match="faces are top, bottom, front, back, right, left"):
        check_face(bad)


def test_checks_return_their_argument():
    assert check_unit("cm") == "cm" and check_up("z") == "z" and check_face("left") == "left"
