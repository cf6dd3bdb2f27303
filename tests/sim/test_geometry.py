"""sim.geometry: rotations, convexity, hull shrinking, mass properties, inside tests."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from analogy.mesh import face_planes, is_closed_oriented, merged
from sim import geometry

from .conftest import l_prism


def _random_rotation(rng) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q @ np.diag(np.sign(np.diag(r)))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def test_quaternion_round_trip_seeded():
    rng = np.random.default_rng(7)
    for _ in range(200):
        rotation = _random_rotation(rng)
        q = geometry.quaternion_from_matrix(rotation)
        assert q[3] >= 0.0
        assert np.isclose(np.linalg.norm(q), 1.0)
        np.testing.assert_allclose(geometry.matrix_from_quaternion(q), rotation, atol=1e-12)


def test_quaternion_of_half_turns_is_stable():
    for axis in np.eye(3):
        rotation = 2.0 * np.outer(axis, axis) - np.eye(3)  # 180 degrees about axis
        q = geometry.quaternion_from_matrix(rotation)
        np.testing.assert_allclose(geometry.matrix_from_quaternion(q), rotation, atol=1e-12)
        assert geometry.rotation_angle_deg(rotation) == pytest.approx(180.0)


def test_rotation_angle():
    rotation = trimesh.transformations.rotation_matrix(np.radians(30.0), [1, 1, 0])[:3, :3]
    assert geometry.rotation_angle_deg(rotation) == pytest.approx(30.0)
    assert geometry.rotation_angle_deg(np.eye(3)) == 0.0


@pytest.mark.parametrize("direction", [[0, 0, -1], [1, 0, 0], [0, 1, 0], [0, -1, 0], [1, 2, -3]])
def test_frame_from_direction_is_proper_and_keeps_normal_up(direction):
    frame = geometry.frame_from_direction(direction, np.array([0.0, 1.0, 0.0]))
    np.testing.assert_allclose(frame.T @ frame, np.eye(3), atol=1e-12)
    assert np.linalg.det(frame) == pytest.approx(1.0)
    np.testing.assert_allclose(frame[:, 0], np.asarray(direction) / np.linalg.norm(direction))
    if abs(direction[1]) < np.linalg.norm(direction):  # not vertical: the blade normal points up
        assert frame[1, 1] > 0.0


def test_box_and_cylinder_are_convex_l_shape_is_not():
    box = trimesh.creation.box((0.1, 0.2, 0.3))
    cylinder = trimesh.creation.cylinder(0.03, 0.1, sections=32)
    ell = l_prism("L", 0.0)
    assert geometry.is_convex(box.vertices, box.faces)
    assert geometry.is_convex(cylinder.vertices, cylinder.faces)
    assert not geometry.is_convex(ell.vertices, ell.faces)


def test_shrink_hull_moves_every_box_face_in_by_the_margin():
    box = trimesh.creation.box((0.1, 0.2, 0.3))
    shrunk = geometry.shrink_hull(box.vertices, box.faces, 0.001)
    np.testing.assert_allclose(np.abs(shrunk).max(axis=0), [0.049, 0.099, 0.149], atol=1e-12)
    assert len(shrunk) == 8


def test_shrink_hull_of_a_cylinder_keeps_radius_minus_margin_on_every_face():
    cylinder = trimesh.creation.cylinder(0.03, 0.1, sections=16)
    margin = 0.0005
    shrunk = geometry.shrink_hull(cylinder.vertices, cylinder.faces, margin)
    normals, offsets = face_planes(*merged(cylinder.vertices, cylinder.faces), away_from_centroid=True)
    distances = shrunk @ normals.T - offsets
    # every shrunk vertex is at least the margin inside every face plane, and on its own planes exactly
    assert distances.max() == pytest.approx(-margin, abs=1e-12)


def test_shrink_hull_refuses_a_sheet_thinner_than_three_margins():
    sheet = trimesh.creation.box((0.1, 0.0016, 0.1))
    assert geometry.shrink_hull(sheet.vertices, sheet.faces, 0.001) is None
    assert geometry.shrink_hull(sheet.vertices, sheet.faces, 0.0005) is not None


def test_mass_properties_of_a_box():
    box = trimesh.creation.box((0.1, 0.2, 0.3))
    box.apply_translation((1.0, 2.0, 3.0))
    volume, com, inertia = geometry.mass_properties(box.vertices, box.faces)
    assert volume == pytest.approx(0.006)
    np.testing.assert_allclose(com, [1.0, 2.0, 3.0], atol=1e-12)
    expected = volume / 12.0 * np.diag([0.2**2 + 0.3**2, 0.1**2 + 0.3**2, 0.1**2 + 0.2**2])
    np.testing.assert_allclose(inertia, expected, atol=1e-15)


def test_mass_properties_agree_with_trimesh_on_a_tilted_cylinder_and_an_l():
    cylinder = trimesh.creation.cylinder(0.03, 0.1, sections=24)
    cylinder.apply_transform(trimesh.transformations.rotation_matrix(0.7, [1, 2, 3]))
    cylinder.apply_translation([0.1, -0.2, 0.3])
    ell = l_prism("L", 5.0)
    for vertices, faces in ((cylinder.vertices, cylinder.faces), (ell.vertices, ell.faces)):
        reference = trimesh.Trimesh(vertices, faces)
        volume, com, inertia = geometry.mass_properties(vertices, faces)
        assert volume == pytest.approx(reference.volume, rel=1e-9)
        np.testing.assert_allclose(com, reference.center_mass, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(inertia, reference.moment_inertia, rtol=1e-7, atol=1e-12 * np.abs(inertia).max())
        # inside-out winding gives the same solid
        assert geometry.mass_properties(vertices, np.asarray(faces)[:, ::-1])[0] == pytest.approx(volume)


def test_an_open_mesh_is_not_closed_and_gets_its_box():
    box = trimesh.creation.box((0.1, 0.2, 0.3))
    faces = box.faces[:-2]  # one face of the box missing
    assert is_closed_oriented(box.faces) and not is_closed_oriented(faces)
    volume, com, _ = geometry.mass_properties(box.vertices, faces)
    assert volume == pytest.approx(0.006)
    np.testing.assert_allclose(com, 0.0, atol=1e-12)


def test_principal_frame_keeps_axis_aligned_boxes_aligned_and_rotates_tilted_ones():
    moments, axes = geometry.principal_frame(np.diag([3.0, 1.0, 2.0]))
    np.testing.assert_array_equal(axes, np.eye(3))
    np.testing.assert_array_equal(moments, [3.0, 1.0, 2.0])
    rotation = trimesh.transformations.rotation_matrix(0.3, [0, 0, 1])[:3, :3]
    tensor = rotation @ np.diag([3.0, 1.0, 2.0]) @ rotation.T
    moments, axes = geometry.principal_frame(tensor)
    assert np.linalg.det(axes) == pytest.approx(1.0)
    np.testing.assert_allclose(axes @ np.diag(moments) @ axes.T, tensor, atol=1e-12)


def test_winding_numbers_and_inside_depth():
    box = trimesh.creation.box((2.0, 2.0, 2.0))
    triangles = box.triangles
    w = geometry.winding_numbers([[0, 0, 0], [5, 0, 0], [0.9, 0.9, 0.9]], triangles)
    np.testing.assert_allclose(w, [1.0, 0.0, 1.0], atol=1e-9)
    assert geometry.inside_depth(np.array([0.0, 0.5, 0.0]), triangles) == pytest.approx(0.5)
    assert geometry.inside_depth(np.array([3.0, 0.0, 0.0]), triangles) == 0.0
    assert geometry.inside_depth(np.array([1.0, 0.0, 0.0]), triangles) == 0.0  # on the surface


def test_a_mesh_that_is_not_closed_is_not_convex():
    """Its hull would be a solid block where it has bins and gaps (a shelf's open bins)."""
    box = trimesh.creation.box(extents=[100, 20, 80])
    lidless = box.faces[box.face_normals[:, 1] < 0.9]
    assert geometry.is_convex(box.vertices, box.faces)
    assert not geometry.is_convex(box.vertices, lidless)


def test_facing_groups_split_the_faces_by_the_axis_their_normal_is_closest_to():
    box = trimesh.creation.box(extents=[100, 20, 80])
    groups = geometry.facing_groups(box.vertices, box.faces)
    assert len(groups) == 6 and sum(len(g) for g in groups) == len(box.faces)
    for group in groups:  # each group faces one way: one axis, one sign
        normals = np.cross(*(box.vertices[group[:, k]] - box.vertices[group[:, 0]] for k in (1, 2)))
        axis = np.abs(normals).argmax(axis=1)
        assert len(set(axis)) == 1 and len(set(np.sign(normals[np.arange(len(group)), axis]))) == 1
    assert sorted(map(tuple, np.concatenate(groups))) == sorted(map(tuple, box.faces))


@pytest.mark.parametrize("missing", ["top", "two sides", "one triangle"])
def test_filled_closes_the_holes_of_a_box_and_keeps_its_volume(missing):
    box = trimesh.creation.box(extents=[100, 20, 80])
    keep = {"top": box.face_normals[:, 1] < 0.9, "two sides": np.abs(box.face_normals[:, 0]) < 0.9,
            "one triangle": np.arange(len(box.faces)) > 0}[missing]
    vertices, faces = geometry.filled(box.vertices, box.faces[keep])
    assert is_closed_oriented(faces)
    assert geometry.mass_properties(vertices, faces)[0] == pytest.approx(100 * 20 * 80)


def test_filled_refuses_a_boundary_it_cannot_close():
    box = trimesh.creation.box(extents=[100, 20, 80])
    faces = box.faces[1:].copy()
    faces[0] = faces[0, ::-1]  # wound against its neighbours
    assert geometry.boundary_loops(faces) is None and geometry.filled(box.vertices, faces) is None


@pytest.mark.parametrize("mesh", [trimesh.creation.box((1.0, 2.0, 3.0)), trimesh.creation.cylinder(0.5, 2.0, sections=48),
                                  trimesh.creation.icosphere(3)], ids=["box", "cylinder", "sphere"])
def test_distance_to_surface_of_many_points_is_trimesh_s_and_each_point_s_alone(mesh, monkeypatch):
    """All points at once, in chunks smaller than the mesh (one point per chunk) or not, agree with the
    one-point routine the transfer uses, and for the box with its distance in closed form."""
    from analogy.transfer import closest_surface_point

    points = np.random.default_rng(7).normal(size=(300, 3)) * 2.0
    got = geometry.distance_to_surface(points, mesh.triangles)
    if len(mesh.faces) == 12:  # the box: outside, the length of the overshoot; inside, the nearest face
        over = np.abs(points) - np.array([0.5, 1.0, 1.5])
        exact = np.where(over.max(axis=1) > 0, np.linalg.norm(np.maximum(over, 0.0), axis=1), -over.max(axis=1))
        np.testing.assert_allclose(got, exact, rtol=0, atol=1e-12)
    alone = [closest_surface_point(p, mesh.triangles)[1] for p in points]
    np.testing.assert_allclose(got, alone, rtol=0, atol=1e-12)
    monkeypatch.setattr(geometry, "DISTANCE_CHUNK_PAIRS", 1)
    np.testing.assert_array_equal(geometry.distance_to_surface(points, mesh.triangles), got)
