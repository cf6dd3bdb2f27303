"""Axis-aligned boxes: construction, containment, distance to the surface, face and edge points."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from analogy.boxes import Box, edge_point, face_point
from analogy.frames import CANONICAL_NORMALS, FACE_INDEX, FACES

coord = st.floats(min_value=-1000, max_value=1000, allow_nan=False)
half = st.floats(min_value=0.01, max_value=500, allow_nan=False)
unit = st.floats(min_value=0.0, max_value=1.0)


@st.composite
def boxes(draw):
    center = draw(arrays(np.float64, 3, elements=coord))
    half_size = draw(arrays(np.float64, 3, elements=half))
    return Box(center=center, half_size=half_size)


def brute_distance(box, p):
    """Distance from p to the box surface by clamping (outside) or nearest face plane (inside)."""
    lo, hi = box.lower, box.upper
    if np.all((p >= lo) & (p <= hi)):
        return float(min(np.min(p - lo), np.min(hi - p)))
    return float(np.linalg.norm(p - np.clip(p, lo, hi)))


ADJACENT = [(a, b) for a, b in itertools.permutations(FACES, 2)
            if not np.any(CANONICAL_NORMALS[FACE_INDEX[a]] * CANONICAL_NORMALS[FACE_INDEX[b]])]


def test_from_points_lower_upper_size():
    box = Box.from_points([[1, 5, -2], [3, -1, 0], [2, 2, 4]])
    np.testing.assert_array_equal(box.center, [2, 2, 1])
    np.testing.assert_array_equal(box.half_size, [1, 3, 3])
    np.testing.assert_array_equal(box.lower, [1, -1, -2])
    np.testing.assert_array_equal(box.upper, [3, 5, 4])
    np.testing.assert_array_equal(box.size, [2, 6, 6])
    assert box.center.dtype == np.float64


@settings(max_examples=100, deadline=None)
@given(points=arrays(np.float64, st.tuples(st.integers(1, 30), st.just(3)), elements=coord))
def test_from_points_is_the_tightest_box(points):
    box = Box.from_points(points)
    assert np.all(box.contains(points, tolerance=1e-9))
    np.testing.assert_allclose(box.lower, points.min(axis=0), atol=1e-9)
    np.testing.assert_allclose(box.upper, points.max(axis=0), atol=1e-9)
    assert np.all(box.half_size >= 0)


def test_contains_including_the_boundary_and_tolerance():
    box = Box(center=np.zeros(3), half_size=np.array([1.0, 2.0, 3.0]))
    points = np.array([[0, 0, 0], [1, 2, 3], [-1, 0, 0], [1.1, 0, 0], [0, 0, -3.5]])
    np.testing.assert_array_equal(box.contains(points), [True, True, True, False, False])
    np.testing.assert_array_equal(box.contains(points, tolerance=0.5), [True] * 5)
    np.testing.assert_array_equal(box.contains(points, tolerance=-0.5), [True, False, False, False, False])
    assert box.contains([0.5, 0.5, 0.5]).shape == (1,)


def test_distance_examples():
    box = Box(center=np.zeros(3), half_size=np.array([1.0, 2.0, 3.0]))
    points = [[0, 0, 0], [0.5, 0, 0], [3, 0, 0], [2, 3, 0], [1, 2, 3], [0, -2, 1]]
    np.testing.assert_allclose(box.distance_to_surface(points), [1, 0.5, 2, np.sqrt(2), 0, 0])


@settings(max_examples=200, deadline=None)
@given(box=boxes(), face=st.sampled_from(FACES), u=unit, v=unit)
def test_points_on_faces_have_distance_zero(box, face, u, v):
    p = face_point(box, face, u, v)
    assert box.distance_to_surface(p)[0] == pytest.approx(0.0, abs=1e-9)
    assert box.contains(p, tolerance=1e-9)[0]


@settings(max_examples=200, deadline=None)
@given(box=boxes(), t=arrays(np.float64, 3, elements=st.floats(-0.999, 0.999)))
def test_inside_points_are_at_the_distance_of_the_nearest_face(box, t):
    p = box.center + t * box.half_size
    d = box.distance_to_surface(p)[0]
    gaps = box.half_size - np.abs(p - box.center)
    assume(np.all(gaps > 1e-9))
    assert d > 0
    assert d == pytest.approx(gaps.min(), rel=1e-9, abs=1e-9)
    assert d == pytest.approx(brute_distance(box, p), rel=1e-9, abs=1e-9)


@settings(max_examples=200, deadline=None)
@given(box=boxes(), p=arrays(np.float64, 3, elements=st.floats(-3000, 3000)))
def test_distance_matches_brute_force_everywhere(box, p):
    assert box.distance_to_surface(p)[0] == pytest.approx(brute_distance(box, p), rel=1e-9, abs=1e-6)


def test_distance_is_vectorised():
    box = Box(center=np.ones(3), half_size=np.ones(3))
    points = np.random.default_rng(0).uniform(-3, 5, size=(50, 3))
    d = box.distance_to_surface(points)
    assert d.shape == (50,)
    np.testing.assert_allclose(d, [brute_distance(box, p) for p in points])


def test_face_centres_and_face_coordinates():
    box = Box(center=np.array([10.0, 20.0, 30.0]), half_size=np.array([1.0, 2.0, 3.0]))
    for face in FACES:
        normal = CANONICAL_NORMALS[FACE_INDEX[face]]
        np.testing.assert_array_equal(face_point(box, face), box.center + normal * box.half_size)
    # top: u along x (left -> right), v along z (back -> front)
    np.testing.assert_array_equal(face_point(box, "top", 0, 0), [9, 22, 27])
    np.testing.assert_array_equal(face_point(box, "top", 1, 0.75), [11, 22, 31.5])
    # front: u along x, v along y (bottom -> top)
    np.testing.assert_array_equal(face_point(box, "front", 0.25, 1), [9.5, 22, 33])
    # right: u along y (bottom -> top), v along z (back -> front)
    np.testing.assert_array_equal(face_point(box, "right", 0, 1), [11, 18, 33])
    np.testing.assert_array_equal(face_point(box, "left", 1, 0), [9, 22, 27])
    np.testing.assert_array_equal(face_point(box, "bottom", 0.5, 1), [10, 18, 33])


def test_there_are_twelve_edges_each_named_two_ways():
    assert len(ADJACENT) == 24


@pytest.mark.parametrize("a, b", ADJACENT)
def test_edge_points_are_midpoints_of_shared_edges(a, b):
    box = Box(center=np.array([10.0, 20.0, 30.0]), half_size=np.array([1.0, 2.0, 3.0]))
    p = edge_point(box, a, b)
    np.testing.assert_array_equal(p, edge_point(box, b, a))
    assert box.distance_to_surface(p)[0] == 0
    # On both faces: the midpoint of the two face points at the edge's ends.
    na, nb = CANONICAL_NORMALS[FACE_INDEX[a]], CANONICAL_NORMALS[FACE_INDEX[b]]
    expected = box.center + (na + nb) * box.half_size
    np.testing.assert_array_equal(p, expected)
    for n in (na, nb):
        axis = int(np.flatnonzero(n)[0])
        assert p[axis] == (box.upper if n[axis] > 0 else box.lower)[axis]


@pytest.mark.parametrize("a, b", [("top", "bottom"), ("left", "right"), ("front", "back"), ("top", "top")])
def test_edge_point_rejects_faces_without_a_shared_edge(a, b):
    box = Box(center=np.zeros(3), half_size=np.ones(3))
    with pytest.raises(ValueError, match="do not share an edge"):
        edge_point(box, a, b)


def test_to_canonical():
    box = Box(center=np.array([1.0, 2.0, 3.0]), half_size=np.array([10.0, 20.0, 30.0]))
    same = box.to_canonical("y")
    np.testing.assert_array_equal(same.center, box.center)
    np.testing.assert_array_equal(same.half_size, box.half_size)
    zup = box.to_canonical("z")
    np.testing.assert_array_equal(zup.center, [1, 3, -2])
    np.testing.assert_array_equal(zup.half_size, [10, 30, 20])
    # The scene-frame top (+z) of a z-up box is the canonical top (+y).
    np.testing.assert_array_equal(face_point(zup, "top"), [1, 33, -2])


def test_extent_along():
    from analogy.boxes import extent_along

    assert extent_along([1.0, 2.0, 3.0], [0, 0, -5]) == pytest.approx(6.0)
    assert extent_along([1.0, 1.0, 0.0], [1, 1, 0]) == pytest.approx(2.0 * np.sqrt(2.0))
    assert Box(np.zeros(3), np.array([1.0, 2.0, 3.0])).extent_along([0, 2, 0]) == pytest.approx(4.0)
