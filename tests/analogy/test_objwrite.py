"""OBJ/MTL writer: round trips through our strict reader, determinism, format, errors."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from analogy.builder import box_mesh, cylinder_mesh
from analogy.errors import SceneFileError
from analogy.objfile import read_obj
from analogy.objwrite import DECIMALS, format_number, mtl_text, obj_text, write_mtl, write_obj
from analogy.scene import SceneObject, load_scene

PRECISION = 0.5 * 10.0**-DECIMALS + 1e-9


def random_objects(rng, count):
    """``count`` random SceneObjects: boxes, cylinders and icospheres, some without colour."""
    objects = []
    for k in range(count):
        kind = rng.integers(3)
        if kind == 0:
            lower = rng.uniform(-1000, 1000, 3)
            vertices, faces = box_mesh(lower, lower + rng.uniform(0.1, 500, 3))
        elif kind == 1:
            vertices, faces = cylinder_mesh(rng.uniform(-1000, 1000, 3), "xyz"[rng.integers(3)],
                                            rng.uniform(1, 100), rng.uniform(1, 300), int(rng.integers(3, 70)))
        else:
            sphere = trimesh.creation.icosphere(subdivisions=1, radius=rng.uniform(1, 50))
            vertices, faces = np.asarray(sphere.vertices) + rng.uniform(-500, 500, 3), np.asarray(sphere.faces)
        color = None if rng.random() < 0.25 else tuple(float(c) for c in rng.random(3))
        objects.append(SceneObject(name=f"Object.{k + 1}", vertices=vertices, faces=faces, color=color))
    return objects


def write_pair(tmp_path, objects, stem="scene"):
    obj_path = write_obj(tmp_path / f"{stem}.obj", objects)
    write_mtl(tmp_path / f"{stem}.mtl", objects)
    return obj_path


def test_round_trip_keeps_names_vertices_faces_and_colours(tmp_path):
    rng = np.random.default_rng(7)
    for trial in range(20):
        objects = random_objects(rng, int(rng.integers(1, 8)))
        back = read_obj(write_pair(tmp_path, objects, f"t{trial}"))
        assert [o.name for o in back] == [o.name for o in objects]
        for written, read in zip(objects, back):
            np.testing.assert_allclose(read.vertices, written.vertices, rtol=0, atol=PRECISION)
            np.testing.assert_array_equal(read.faces, written.faces)
            if written.color is None:
                assert read.color is None and read.material is None
            else:
                np.testing.assert_allclose(read.color, written.color, rtol=0, atol=PRECISION)
                assert read.material == written.name


def test_written_meshes_are_closed_with_outward_faces(tmp_path):
    rng = np.random.default_rng(11)
    for read in load_scene(write_pair(tmp_path, random_objects(rng, 12))).objects:
        mesh = trimesh.Trimesh(read.vertices, read.faces, process=False)
        assert mesh.is_watertight and mesh.is_winding_consistent
        assert mesh.volume > 0


def test_writing_twice_gives_identical_bytes(tmp_path):
    objects = random_objects(np.random.default_rng(3), 6)
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    first, second = write_pair(tmp_path / "a", objects), write_pair(tmp_path / "b", objects)
    assert first.read_bytes() == second.read_bytes()
    assert first.with_suffix(".mtl").read_bytes() == second.with_suffix(".mtl").read_bytes()


def test_layout_is_one_block_per_object_with_global_one_based_faces():
    (v1, f1), (v2, f2) = box_mesh([0, 0, 0], [1, 2, 3]), box_mesh([5, 0, 0], [6, 1, 1])
    objects = [SceneObject("A", v1, f1, color=(1.0, 0.5, 0.0)), SceneObject("B", v2, f2, color=None)]
    lines = obj_text(objects, "s.mtl", header="hello").splitlines()
    assert lines[:4] == ["# hello", "mtllib s.mtl", "o A", "usemtl A"]
    assert lines[4] == "v 0.000000 0.000000 0.000000"
    assert lines.index("o B") == 4 + 8 + 12
    assert lines[lines.index("o B") + 1] == "usemtl"  # ends material A: B has no colour
    b_faces = [line for line in lines[lines.index("o B"):] if line.startswith("f ")]
    assert min(int(i) for line in b_faces for i in line.split()[1:]) == 9
    assert mtl_text(objects).splitlines() == ["newmtl A", "Kd 1.000000 0.500000 0.000000"]


def test_mtllib_defaults_to_the_obj_stem_and_can_be_left_out(tmp_path):
    objects = random_objects(np.random.default_rng(1), 1)
    assert "mtllib room.mtl" in write_obj(tmp_path / "room.obj", objects).read_text()
    assert "mtllib" not in write_obj(tmp_path / "bare.obj", objects, mtl_name="").read_text()


@pytest.mark.parametrize(
    "value, text",
    [(0.0, "0.000000"), (-0.0, "0.000000"), (-1e-9, "0.000000"), (-0.5, "-0.500000"),
     (-10.0, "-10.000000"), (1278.5, "1278.500000"), (1 / 3, "0.333333")],
)
def test_number_format_is_fixed_six_decimals_without_negative_zero(value, text):
    assert format_number(value) == text


def _box(name="A", color=(0.5, 0.5, 0.5)):
    vertices, faces = box_mesh([0, 0, 0], [1, 1, 1])
    return SceneObject(name, vertices, faces, color=color)


@pytest.mark.parametrize(
    "objects, match",
    [
        ([_box("A"), _box("A")], "used twice"),
        ([_box("")], "non-empty"),
        ([_box(" A")], "outer spaces"),
        ([_box("A\nB")], "one line"),
        ([SceneObject("A", np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float), np.array([[0, 1, 3]]))], "outside"),
        ([SceneObject("A", np.array([[0, 0, np.nan], [1, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]]))], "finite"),
        ([SceneObject("A", np.zeros((3, 3)), np.zeros((0, 3), dtype=int))], "non-empty"),
        ([_box("A", color=(0.1, 0.2))], "colour"),
    ],
)
def test_malformed_objects_raise_scene_file_error_naming_file_and_object(tmp_path, objects, match):
    with pytest.raises(SceneFileError, match=match) as info:
        write_obj(tmp_path / "bad.obj", objects)
    assert "bad.obj" in str(info.value) and "object #" in str(info.value)
