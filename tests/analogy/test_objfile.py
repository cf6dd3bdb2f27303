"""The strict OBJ + MTL reader: names kept as written, geometry, and one clear error per bad input.

Every bad-input test checks the exception type, that the message names the
file and the right line (found independently in the test's own text), and a
phrase that says what is wrong.
"""

from __future__ import annotations

import dataclasses
import logging
import os
from unittest import mock

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from analogy import objfile
from analogy.errors import AnalogyError, SceneFileError
from analogy.objfile import read_mtl, read_obj
from analogy.scene import load_scene

# A unit cube: 8 vertices and 12 outward triangles (1-based, relative to the cube's first vertex).
CUBE_VERTICES = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
CUBE_FACES = [
    (1, 3, 2), (1, 4, 3), (5, 6, 7), (5, 7, 8), (1, 2, 6), (1, 6, 5),
    (2, 3, 7), (2, 7, 6), (3, 4, 8), (3, 8, 7), (4, 1, 5), (4, 5, 8),
]


def cube_lines(name=None, first=1, offset=(0.0, 0.0, 0.0), size=1.0, keyword="o", material=None):
    """OBJ lines of one cube object; ``first`` is the 1-based index its first vertex will get."""
    lines = [f"{keyword} {name}"] if name is not None else []
    for v in CUBE_VERTICES:
        x, y, z = (offset[k] + size * v[k] for k in range(3))
        lines.append(f"v {x:g} {y:g} {z:g}")
    if material is not None:
        lines.append(f"usemtl {material}")
    lines += [f"f {a + first - 1} {b + first - 1} {c + first - 1}" for a, b, c in CUBE_FACES]
    return lines


def write(tmp_path, text, name="scene.obj"):
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8", newline="")
    return path


def line_of(text, needle):
    """1-based number of the only line of ``text`` equal to ``needle`` (as an editor counts lines)."""
    lines = text.split("\n")
    hits = [k + 1 for k, line in enumerate(lines) if line.rstrip("\r") == needle]
    assert len(hits) == 1, f"test bug: {needle!r} occurs {len(hits)} times"
    return hits[0]


def assert_file_error(error_type, call, path, line, *phrases):
    """``call()`` raises one ``error_type`` naming ``path`` (and ``line``) and saying ``phrases``."""
    with pytest.raises(error_type) as info:
        call()
    exc = info.value
    message = str(exc)
    assert isinstance(exc, AnalogyError)
    assert str(path) in message
    assert exc.line == line, message
    if line is not None:
        assert message.startswith(f"{path}:{line}: "), message
    for phrase in phrases:
        assert phrase in message, message
    return exc


def assert_scene_error(path, line, *phrases):
    """load_scene(path) raises one SceneFileError naming path:line and saying ``phrases``."""
    exc = assert_file_error(SceneFileError, lambda: load_scene(path), path, line, *phrases)
    assert "None" not in str(exc)
    return exc


# ------------------------------------------------------------------ reading good files


def test_names_kept_exactly_as_written(tmp_path):
    names = ["Object.3", "Object.1", "My shelf (left)", "Cilinder.middle"]
    lines, first = [], 1
    for k, name in enumerate(names):
        lines += cube_lines(name, first, offset=(3.0 * k, 0, 0))
        first += 8
    path = write(tmp_path, "\n".join(lines) + "\n")
    objects = read_obj(path)
    assert [o.name for o in objects] == names
    assert [o.line for o in objects] == [line_of("\n".join(lines), f"o {n}") for n in names]


def test_vertices_are_compacted_per_object_and_geometry_is_as_written(tmp_path):
    lines = cube_lines("A", 1) + cube_lines("B", 9, offset=(10, 20, 30), size=2.0)
    objects = read_obj(write(tmp_path, "\n".join(lines)))
    a, b = objects
    assert a.vertices.shape == (8, 3) and b.vertices.shape == (8, 3)
    assert a.faces.shape == (12, 3) and a.faces.dtype == np.int64 and a.vertices.dtype == np.float64
    assert a.faces.min() == 0 and a.faces.max() == 7 and b.faces.max() == 7
    np.testing.assert_array_equal(b.box.lower, [10, 20, 30])
    np.testing.assert_array_equal(b.box.upper, [12, 22, 32])
    # Each triangle is the one the file wrote, corner by corner.
    expected = np.array([[CUBE_VERTICES[i - 1] for i in face] for face in CUBE_FACES], dtype=float) * 2.0
    np.testing.assert_array_equal(b.triangles, expected + [10, 20, 30])


def test_mtl_colours_and_materials(tmp_path):
    write(tmp_path, "# comment\nnewmtl Green_0\nKd 0.129412 0.733333 0.298039\n\nnewmtl Regular_0\nKd 0 0.627451 0.909804\n",
          "scene.mtl")
    lines = ["mtllib scene.mtl"] + cube_lines("Object.1", 1, material="Green_0") + cube_lines(
        "Object.2", 9, offset=(5, 0, 0), material="Regular_0")
    a, b = read_obj(write(tmp_path, "\n".join(lines)))
    assert a.material == "Green_0" and a.color == pytest.approx((0.129412, 0.733333, 0.298039))
    assert b.material == "Regular_0" and b.color == pytest.approx((0.0, 0.627451, 0.909804))


def test_material_carries_over_to_the_next_object_until_changed(tmp_path):
    write(tmp_path, "newmtl Red\nKd 1 0 0\n", "scene.mtl")
    lines = ["mtllib scene.mtl", "usemtl Red"] + cube_lines("A", 1) + cube_lines("B", 9, offset=(5, 0, 0))
    a, b = read_obj(write(tmp_path, "\n".join(lines)))
    assert a.color == b.color == (1.0, 0.0, 0.0)


def test_missing_mtl_loads_with_colours_none_and_logs_a_warning(tmp_path, caplog):
    lines = ["mtllib nowhere.mtl"] + cube_lines("Object.1", 1, material="Green_0")
    path = write(tmp_path, "\n".join(lines))
    with caplog.at_level(logging.WARNING, logger="analogy.objfile"):
        scene = load_scene(path)
    assert scene.names == ["Object.1"]
    assert scene.objects[0].color is None and scene.objects[0].material == "Green_0"
    warnings = [r for r in caplog.records if r.levelno == logging.WARNING]
    assert any("nowhere.mtl" in r.getMessage() for r in warnings), caplog.text


def test_material_not_in_mtl_loads_with_colour_none_and_warns(tmp_path, caplog):
    write(tmp_path, "newmtl Green_0\nKd 0 1 0\n", "scene.mtl")
    lines = ["mtllib scene.mtl"] + cube_lines("Object.1", 1, material="Purple_9")
    with caplog.at_level(logging.WARNING, logger="analogy.objfile"):
        (obj,) = read_obj(write(tmp_path, "\n".join(lines)))
    assert obj.color is None and obj.material == "Purple_9"
    assert "Purple_9" in caplog.text and "Object.1" in caplog.text


def test_malformed_kd_is_skipped_with_a_warning(tmp_path, caplog):
    path = write(tmp_path, "newmtl A\nKd 1 0\nnewmtl B\nKd 0 0 1\nnewmtl C\nKd x y z\n", "m.mtl")
    with caplog.at_level(logging.WARNING, logger="analogy.objfile"):
        colors = read_mtl(path)
    assert colors == {"B": (0.0, 0.0, 1.0)}
    assert f"{path}:2:" in caplog.text and f"{path}:6:" in caplog.text


def test_polygons_are_fanned_into_triangles(tmp_path):
    # A box whose six faces are quads, plus a pentagon-capped prism: n-gons give n - 2 triangles.
    quad_box = [
        "o Quads",
        *[f"v {x} {y} {z}" for x, y, z in CUBE_VERTICES],
        "f 1 4 3 2", "f 5 6 7 8", "f 1 2 6 5", "f 2 3 7 6", "f 3 4 8 7", "f 4 1 5 8",
    ]
    angles = np.linspace(0, 2 * np.pi, 6)[:-1]
    prism = ["o Prism"] + [f"v {np.cos(t):.6f} {np.sin(t):.6f} {z}" for z in (5, 6) for t in angles]
    prism += ["f 13 12 11 10 9", "f 14 15 16 17 18"] + [f"f {9 + k} {9 + (k + 1) % 5} {14 + (k + 1) % 5} {14 + k}"
                                                        for k in range(5)]
    quads, pentagon = read_obj(write(tmp_path, "\n".join(quad_box + prism)))
    assert quads.faces.shape == (12, 3)
    assert pentagon.faces.shape == (2 * 3 + 5 * 2, 3)
    # Fan triangles of "f 1 4 3 2" are (1, 4, 3) and (1, 3, 2): they cover the quad exactly once.
    np.testing.assert_array_equal(quads.triangles[0], [CUBE_VERTICES[0], CUBE_VERTICES[3], CUBE_VERTICES[2]])
    np.testing.assert_array_equal(quads.triangles[1], [CUBE_VERTICES[0], CUBE_VERTICES[2], CUBE_VERTICES[1]])
    areas = 0.5 * np.linalg.norm(np.cross(quads.triangles[:, 1] - quads.triangles[:, 0],
                                          quads.triangles[:, 2] - quads.triangles[:, 0]), axis=1)
    assert areas.sum() == pytest.approx(6.0)


@pytest.mark.parametrize("form", ["{v}", "{v}/{v}", "{v}//{v}", "{v}/{v}/{v}", "{v}/"])
def test_face_corner_forms_give_the_same_faces(tmp_path, form):
    lines = ["o A", *[f"v {x} {y} {z}" for x, y, z in CUBE_VERTICES], "vt 0 0", "vn 0 0 1"]
    lines += ["f " + " ".join(form.format(v=i) for i in face) for face in CUBE_FACES]
    (obj,) = read_obj(write(tmp_path, "\n".join(lines)))
    (plain,) = read_obj(write(tmp_path, "\n".join(cube_lines("A")), "plain.obj"))
    np.testing.assert_array_equal(obj.triangles, plain.triangles)


def test_negative_indices_count_back_from_the_last_vertex(tmp_path):
    lines = cube_lines("First", 1)
    lines += ["o Second", *[f"v {x + 5} {y} {z}" for x, y, z in CUBE_VERTICES]]
    lines += [f"f {a - 9} {b - 9} {c - 9}" for a, b, c in CUBE_FACES]  # -8 is the 9th vertex
    lines += ["o Mixed", *[f"v {x + 10} {y} {z}" for x, y, z in CUBE_VERTICES]]
    lines += [f"f {a + 16} {b - 9} {c + 16}" for a, b, c in CUBE_FACES]
    first, second, mixed = read_obj(write(tmp_path, "\n".join(lines)))
    np.testing.assert_array_equal(second.triangles, first.triangles + [5, 0, 0])
    np.testing.assert_array_equal(mixed.triangles, first.triangles + [10, 0, 0])


def test_g_lines_start_objects_when_the_file_has_no_o_lines(tmp_path):
    lines = cube_lines("Group.A", 1, keyword="g") + cube_lines("Group.B", 9, offset=(3, 0, 0), keyword="g")
    text = "\n".join(lines)
    objects = read_obj(write(tmp_path, text))
    assert [o.name for o in objects] == ["Group.A", "Group.B"]
    assert objects[1].line == line_of(text, "g Group.B")


def test_g_lines_are_ignored_when_the_file_has_o_lines(tmp_path):
    lines = ["o Whole", "g part1"] + cube_lines(None, 1)[:8] + ["g part2"] + cube_lines(None, 1)[8:]
    objects = read_obj(write(tmp_path, "\n".join(lines)))
    assert [o.name for o in objects] == ["Whole"] and len(objects[0].faces) == 12


def test_faces_before_any_o_form_an_object_named_after_the_file_stem(tmp_path):
    lines = cube_lines(None, 1) + cube_lines("Later", 9, offset=(4, 0, 0))
    objects = read_obj(write(tmp_path, "\n".join(lines), "my-scene.obj"))
    assert [o.name for o in objects] == ["my-scene", "Later"]
    assert objects[0].line is None and len(objects[0].faces) == 12


def test_o_line_separated_by_a_tab_keeps_its_name(tmp_path):
    # Regression: the o-line detection looked for "o " only, so a tab made the file "g-only"
    # and its object was renamed after the file stem.
    text = "\n".join(["o\tObject.7"] + cube_lines(None, 1))
    assert [o.name for o in read_obj(write(tmp_path, text))] == ["Object.7"]


def test_utf8_bom_is_ignored(tmp_path):
    # Regression: a byte-order mark made the first line's keyword unknown (mtllib lost, colours None).
    write(tmp_path, "newmtl Red\nKd 1 0 0\n", "scene.mtl")
    text = "\n".join(["mtllib scene.mtl"] + cube_lines("Object.1", 1, material="Red"))
    (obj,) = read_obj(write(tmp_path, b"\xef\xbb\xbf" + text.encode()))
    assert obj.name == "Object.1" and obj.color == (1.0, 0.0, 0.0)


def test_ignored_keywords_comments_and_crlf(tmp_path, caplog):
    lines = ["# header", "", "vt 0.5 0.5", "vn 0 0 1", "s off", "l 1 2", "weird keyword"] + cube_lines("A", 1)
    text = "\r\n".join(lines) + "\r\n"
    with caplog.at_level(logging.DEBUG, logger="analogy.objfile"):
        (obj,) = read_obj(write(tmp_path, text))
    assert obj.name == "A" and obj.line == line_of(text, "o A") and len(obj.faces) == 12
    assert "weird" in caplog.text


def test_vertex_with_w_or_colour_components_is_accepted(tmp_path):
    lines = ["o A"] + [f"v {x} {y} {z} 1.0 0.5 0.5" for x, y, z in CUBE_VERTICES] + cube_lines(None)[8:]
    (obj,) = read_obj(write(tmp_path, "\n".join(lines)))
    np.testing.assert_array_equal(obj.vertices, np.array(CUBE_VERTICES, dtype=float))


def test_thin_but_solid_object_is_not_flat(tmp_path):
    # A sheet of paper: 0.1 mm thick, 300 x 200 mm.
    lines = ["o Paper"] + [f"v {300 * x} {0.1 * y} {200 * z}" for x, y, z in CUBE_VERTICES] + cube_lines(None)[8:]
    scene = load_scene(write(tmp_path, "\n".join(lines)))
    assert scene.objects[0].box.size == pytest.approx([300, 0.1, 200])


# ------------------------------------------------------------------ one clear error per bad input


CUBE = "\n".join(cube_lines("Cube", 1))


@pytest.mark.parametrize(
    "bad, phrase",
    [
        ("v 1 2", "vertex needs 3 coordinates, got 2"),
        ("v", "vertex needs 3 coordinates, got 0"),
        ("v a b c", "not numbers"),
        ("v 1 2 three", "not numbers"),
        ("v nan 0 0", "NaN or infinite"),
        ("v 0 NaN 0", "NaN or infinite"),
        ("v inf 0 0", "NaN or infinite"),
        ("v 0 0 -inf", "NaN or infinite"),
        ("v 1e999 0 0", "NaN or infinite"),
    ],
)
def test_bad_vertex_line(tmp_path, bad, phrase):
    text = CUBE + "\no Other\n" + bad + "\n" + "\n".join(cube_lines(None, 9)) + "\n"
    assert_scene_error(write(tmp_path, text), line_of(text, bad), phrase)


@pytest.mark.parametrize(
    "bad, phrases",
    [
        ("f 1 2", ["at least 3 corners", "got 2"]),
        ("f", ["at least 3 corners", "got 0"]),
        ("f 1 2 99", ["vertex 99", "only 8 vertices"]),
        ("f 0 1 2", ["vertex 0", "start at 1"]),
        ("f -9 -1 -2", ["vertex -9", "only 8 vertices"]),
        ("f 1 -20 2", ["vertex -20", "only 8 vertices"]),
        ("f 1 2 9", ["vertex 9", "only 8 vertices are defined so far"]),  # forward reference
        ("f 1.5 2 3", ["'1.5'", "not a vertex index"]),
        ("f a b c", ["'a'", "not a vertex index"]),
        ("f /1 2 3", ["not a vertex index"]),
    ],
)
def test_bad_face_line(tmp_path, bad, phrases):
    text = CUBE + "\n" + bad + "\no Next\n" + "\n".join(cube_lines(None, 9)) + "\n"
    assert_scene_error(write(tmp_path, text), line_of(text, bad), *phrases)


def test_face_index_error_counts_vertices_so_far_not_in_file(tmp_path):
    text = CUBE + "\no B\nf 1 2 12\n" + "\n".join(cube_lines(None, 9)[:8]) + "\n"
    assert_scene_error(write(tmp_path, text), line_of(text, "f 1 2 12"), "vertex 12", "only 8 vertices")


def test_truncated_in_the_middle_of_a_vertex_line(tmp_path):
    full = CUBE + "\n" + "\n".join(cube_lines("Second", 9, offset=(2.5, 1.25, 0))) + "\n"
    cut = full.index("v 3.5 2.25 0") + len("v 3.5 2.")  # "v 3.5 2." : the third coordinate is lost
    text = full[:cut]
    assert text.endswith("\nv 3.5 2.")
    assert_scene_error(write(tmp_path, text), text.count("\n") + 1, "vertex needs 3 coordinates, got 2")


def test_truncated_in_the_middle_of_a_face_line(tmp_path):
    full = CUBE + "\n" + "\n".join(cube_lines("Second", 9)) + "\n"
    cut = full.index("f 9 12 11") + len("f 9 12")  # "f 9 12": only two corners left
    text = full[:cut]
    assert text.endswith("\nf 9 12")
    assert_scene_error(write(tmp_path, text), text.count("\n") + 1, "at least 3 corners")


def test_object_with_no_faces(tmp_path):
    text = CUBE + "\no Empty\nv 5 5 5\nv 6 5 5\nv 5 6 5\n"
    assert_scene_error(write(tmp_path, text), line_of(text, "o Empty"), "'Empty'", "has no faces")


def test_object_line_followed_directly_by_another(tmp_path):
    text = "o Nothing\n" + CUBE + "\n"
    assert_scene_error(write(tmp_path, text), 1, "'Nothing'", "has no faces")


def test_flat_object(tmp_path):
    text = CUBE + "\no Sheet\nv 0 0 2\nv 1 0 2\nv 1 1 2\nv 0 1 2\nf 9 10 11\nf 9 11 12\n"
    assert_scene_error(write(tmp_path, text), line_of(text, "o Sheet"), "'Sheet'", "flat")


def test_tilted_flat_object(tmp_path):
    # A square in the plane x + y + z = 3: no axis is constant, but it has no volume.
    text = CUBE + "\no Tilted\nv 1 1 1\nv 2 0 1\nv 1 0 2\nv 2 -1 2\nf 9 10 11\nf 10 12 11\n"
    assert_scene_error(write(tmp_path, text), line_of(text, "o Tilted"), "'Tilted'", "flat")


def test_single_triangle_and_single_point_objects_are_flat(tmp_path):
    text = "o Tri\nv 0 0 0\nv 1 0 0\nv 0 1 3\nf 1 2 3\n"
    assert_scene_error(write(tmp_path, text), 1, "flat")
    text = "o Dot\nv 1 1 1\nf 1 1 1\n"
    assert_scene_error(write(tmp_path, text, "dot.obj"), 1, "flat")


def test_flat_object_before_any_o_has_no_line_but_names_the_stem(tmp_path):
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
    exc = assert_scene_error(write(tmp_path, text, "loose.obj"), None, "'loose'", "flat")
    assert exc.path == str(tmp_path / "loose.obj")


def test_duplicate_object_names(tmp_path):
    text = CUBE + "\n" + "\n".join(cube_lines("Cube", 9, offset=(3, 0, 0))) + "\n"
    lines = text.split("\n")
    second = [k + 1 for k, line in enumerate(lines) if line == "o Cube"][1]
    assert_scene_error(write(tmp_path, text), second, "'Cube'", "used twice", "first at line 1")


def test_duplicate_of_the_stem_object(tmp_path):
    text = "\n".join(cube_lines(None, 1) + cube_lines("scene", 9)) + "\n"
    exc = assert_scene_error(write(tmp_path, text), line_of(text, "o scene"), "'scene'", "used twice")
    assert "before the first object line" in str(exc)


def test_o_line_without_a_name(tmp_path):
    text = CUBE + "\no\n" + "\n".join(cube_lines(None, 9)) + "\n"
    assert_scene_error(write(tmp_path, text), line_of(text, "o"), "'o' line without a name")


def test_undecodable_bytes(tmp_path):
    data = (CUBE + "\n# caf\xe9 in latin-1\n").encode("latin-1") + b"o B\n"
    path = write(tmp_path, data)
    line = data.split(b"\n").index(b"# caf\xe9 in latin-1") + 1
    assert line == 22
    assert_scene_error(path, line, "not a text OBJ file", "0xe9", "UTF-8")


def test_line_numbers_are_editor_lines_despite_form_feeds_and_crlf(tmp_path):
    # Regression: str.splitlines also breaks at form feed / U+2028, shifting later line numbers.
    text = "# page\x0cbreak and \u2028 separator\r\n" + CUBE.replace("\n", "\r\n") + "\r\nv 1 2\r\n"
    assert_scene_error(write(tmp_path, text), line_of(text, "v 1 2"), "vertex needs 3 coordinates")


@pytest.mark.parametrize("text", ["", "\n\n", "# only a comment\n", "mtllib x.mtl\nv 0 0 0\nv 1 1 1\n"])
def test_file_without_objects(tmp_path, text):
    assert_scene_error(write(tmp_path, text), None, "holds no objects")


def test_missing_file(tmp_path):
    assert_scene_error(tmp_path / "absent.obj", None, "no such file")


def test_read_obj_on_unreadable_path_is_a_scene_file_error(tmp_path):
    with pytest.raises(SceneFileError) as info:
        read_obj(tmp_path)  # a directory
    assert str(tmp_path) in str(info.value) and "cannot read" in str(info.value)


# ------------------------------------------------------------------ issue 10: hostile and careless input


@pytest.mark.parametrize("bad", ["v 1e307 0 0", "v 0 -2e9 0", "v 0 0 1000000000.5"])
def test_coordinates_beyond_the_documented_magnitude_are_refused(tmp_path, bad):
    # Issue 10, 1: coordinates near 1e307 overflowed sizes to infinity and physics failed.
    text = CUBE + "\no Other\n" + bad + "\n" + "\n".join(cube_lines(None, 9)) + "\n"
    assert_scene_error(write(tmp_path, text), line_of(text, bad), "beyond 1e+09 in magnitude", "TOL.max_coordinate")


def test_a_coordinate_at_the_documented_magnitude_is_accepted(tmp_path):
    text = "o Big\n" + "\n".join(f"v {x * 1e9} {y * 1e9} {z * 1e9}" for x, y, z in CUBE_VERTICES)
    text += "\n" + "\n".join(cube_lines("B")[9:]) + "\n"
    (obj,) = read_obj(write(tmp_path, text))
    assert obj.vertices.max() == 1e9


def test_a_long_malformed_line_is_echoed_cut(tmp_path):
    # Issue 10, 16: error lines stay short whatever the input.
    bad = "v 1 2 " + "x" * 1_000_000
    text = CUBE + "\n" + bad + "\n"
    exc = assert_scene_error(write(tmp_path, text), line_of(text, bad), "not numbers", "characters)")
    assert len(str(exc)) < 500


@pytest.fixture
def scene_folder(tmp_path):
    """A scene folder with a sub-folder and a file outside both."""
    (tmp_path / "scenes" / "materials").mkdir(parents=True)
    (tmp_path / "secret.mtl").write_text("newmtl Red\nKd 1 0 0\n")
    return tmp_path / "scenes"


def _mtl_scene(folder, library):
    lines = [f"mtllib {library}"] + cube_lines("Object.1", 1, material="Red")
    return write(folder, "\n".join(lines) + "\n")


@pytest.mark.parametrize("library", ["../secret.mtl", "../../x.mtl", "/etc/shadow", "/dev/zero", "materials/../../secret.mtl"])
def test_material_libraries_outside_the_scene_folder_are_ignored(scene_folder, caplog, library):
    # Issue 10, 2: mtllib /etc/shadow or ../../x was read silently, /dev/zero until memory ran out.
    path = _mtl_scene(scene_folder, library)
    with caplog.at_level(logging.WARNING, logger="analogy.objfile"):
        (obj,) = load_scene(path).objects
    assert obj.color is None and obj.material == "Red"
    assert f"{path}:1: material file {library!r} ignored" in caplog.text
    assert "scene's folder" in caplog.text


def test_a_link_out_of_the_scene_folder_is_ignored(scene_folder, caplog):
    (scene_folder / "link.mtl").symlink_to(scene_folder.parent / "secret.mtl")
    with caplog.at_level(logging.WARNING, logger="analogy.objfile"):
        (obj,) = read_obj(_mtl_scene(scene_folder, "link.mtl"))
    assert obj.color is None and "ignored" in caplog.text


def test_material_libraries_in_the_scene_folder_or_below_are_read(scene_folder):
    (scene_folder / "materials" / "m.mtl").write_text("newmtl Red\nKd 1 0 0\n")
    (obj,) = read_obj(_mtl_scene(scene_folder, "materials/m.mtl"))
    assert obj.color == (1.0, 0.0, 0.0)
    absolute = (scene_folder / "materials" / "m.mtl").resolve()
    (obj,) = read_obj(_mtl_scene(scene_folder, str(absolute)))
    assert obj.color == (1.0, 0.0, 0.0)


def test_a_fifo_material_library_is_ignored_without_hanging(scene_folder, caplog):
    # Issue 10, 2: an mtllib naming a FIFO hung forever.
    os.mkfifo(scene_folder / "pipe.mtl")
    with caplog.at_level(logging.WARNING, logger="analogy.objfile"):
        (obj,) = read_obj(_mtl_scene(scene_folder, "pipe.mtl"))
    assert obj.color is None and "is a pipe (FIFO), not a regular file" in caplog.text


def test_an_oversized_material_library_is_ignored(scene_folder, caplog, monkeypatch):
    monkeypatch.setattr(objfile, "LIMITS", dataclasses.replace(objfile.LIMITS, mtl_bytes=100))
    (scene_folder / "big.mtl").write_text("newmtl Red\nKd 1 0 0\n" + "# padding\n" * 20)
    with caplog.at_level(logging.WARNING, logger="analogy.objfile"):
        (obj,) = read_obj(_mtl_scene(scene_folder, "big.mtl"))
    assert obj.color is None and "larger than 100 bytes" in caplog.text


def test_read_obj_refuses_a_fifo_without_hanging(tmp_path):
    os.mkfifo(tmp_path / "pipe.obj")
    assert_file_error(SceneFileError, lambda: read_obj(tmp_path / "pipe.obj"), tmp_path / "pipe.obj", None,
                      "is a pipe (FIFO), not a regular file")


# -- the bulk pass reads exactly what the line rules read


def line_by_line(path):
    """read_obj with the bulk pass switched off: every block read by the line rules (the reader before the bulk pass)."""
    with mock.patch.object(objfile._Reader, "_read_bulk", lambda self, block, first_line: False):
        return read_obj(path)


def outcome(read, path):
    """Everything read_obj returns, exactly (bytes of the arrays), or the error it raises."""
    try:
        objects = read(path)
    except SceneFileError as exc:
        return ("error", str(exc), exc.line)
    return [(o.name, o.line, o.material, o.color, o.vertices.tobytes(), o.faces.tobytes(), o.faces.dtype.str)
            for o in objects]


@st.composite
def obj_texts(draw):
    """OBJ text that is mostly valid: vertices, faces in every corner form, polygons, objects, materials, noise."""
    lines, n_vertices, names = [], 0, iter(range(10_000))
    for _ in range(draw(st.integers(1, 60))):
        kind = draw(st.sampled_from(["v", "v", "v", "f", "f", "f", "f", "o", "g", "usemtl", "other", "bad"]))
        if kind == "v" or n_vertices < 3:
            count = draw(st.sampled_from([3, 3, 3, 4, 6]))
            numbers = draw(st.lists(st.floats(-1e3, 1e3, allow_subnormal=True), min_size=count, max_size=count))
            lines.append(draw(st.sampled_from(["v ", "v\t", "v  "])) + " ".join(repr(x) for x in numbers))
            n_vertices += 1
        elif kind == "f":
            corners = draw(st.lists(st.integers(1, n_vertices), min_size=3, max_size=6))
            form = draw(st.sampled_from(["{}", "{}/1", "{}//2", "{}/3/4", "-"]))
            tokens = [str(c - n_vertices - 1) if form == "-" else form.format(c) for c in corners]
            lines.append("f " + draw(st.sampled_from([" ", "\t"])).join(tokens))
        elif kind in ("o", "g"):
            lines.append(f"{kind} N{next(names)}")
        elif kind == "usemtl":
            lines.append(draw(st.sampled_from(["usemtl Red", "usemtl Blue", "usemtl"])))
        elif kind == "other":
            lines.append(draw(st.sampled_from(["# c", "", "  ", "vt 1 2", "vn 0 0 1", "s off", "l 1 2", "xyz 1", "  # x"])))
        else:
            lines.append(draw(st.sampled_from(["v 1 2", "f 1 2", "f 0 1 2", "v 1_0 2 3", "  v 1 2 3", "v 1 2 x",
                                               "f 1/ 2/ 3/", "f +1 2 3", "v 1e999 0 0", "v 1e300 0 0", "o", "f 99 1 2"])))
    separator = draw(st.sampled_from(["\n", "\r\n", "\r"]))
    return separator.join(lines) + draw(st.sampled_from(["", separator]))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=obj_texts(), block=st.sampled_from([objfile.BLOCK_BYTES, 1, 40, 300]))
def test_bulk_and_line_by_line_reading_agree(tmp_path, text, block):
    # Issue 10, 15: the bulk pass must give the same objects, or the same error with its line.
    path = write(tmp_path, text)
    with mock.patch.object(objfile, "BLOCK_BYTES", block):
        bulk = outcome(read_obj, path)
    assert bulk == outcome(line_by_line, path)


def test_the_bulk_pass_handles_large_regular_files(tmp_path):
    lines, first = [], 1
    for k in range(300):
        lines += cube_lines(f"Box.{k}", first, offset=(2.0 * k, 0.5 * k, 0), material="Red" if k % 2 else None)
        first += 8
    text = "\n".join(lines) + "\n"
    path = write(tmp_path, text)
    calls = []
    real = objfile._Reader._read_bulk

    def counting(self, block, first_line):
        calls.append(real(self, block, first_line))
        return calls[-1]

    with mock.patch.object(objfile, "BLOCK_BYTES", 4096), mock.patch.object(objfile._Reader, "_read_bulk", counting):
        bulk = outcome(read_obj, path)
    assert len(calls) > 10 and all(calls)  # many blocks, none needed the line rules
    assert bulk == outcome(line_by_line, path)
    assert len(bulk) == 300


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.one_of(
    st.binary(max_size=300),
    st.text(alphabet=st.sampled_from(list("vfog /-+.0123456789e#\n\r\t\x0cn\u00e9x")), max_size=300),
))
def test_fuzz_any_input_loads_or_raises_a_scene_file_error(tmp_path, data):
    # Issue 10: any input either loads or raises the package's own error, never anything else.
    path = write(tmp_path, data)
    try:
        load_scene(path)
    except SceneFileError as exc:
        assert str(path) in str(exc) and len(str(exc)) < 1000


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 60), st.integers(0, 60), st.integers(0, 60)), max_size=30),
       st.sampled_from([0, 5000]))
def test_compacting_an_object_equals_np_unique(faces, shift):
    # The linear-time compaction of each object's vertices gives what np.unique(return_inverse) gave.
    faces = np.array(faces, dtype=np.int64).reshape(-1, 3) + shift
    vertices = np.arange(3 * (61 + shift), dtype=np.float64).reshape(-1, 3)
    if shift:
        faces[:1] = 0  # one far vertex: the sparse path
    own, renumbered = objfile._compacted(vertices, faces)
    used, inverse = np.unique(faces.ravel(), return_inverse=True)
    expected_vertices = vertices[used] if len(faces) else np.zeros((0, 3))
    np.testing.assert_array_equal(own, expected_vertices)
    np.testing.assert_array_equal(renumbered, inverse.reshape(-1, 3))
    assert renumbered.dtype == np.int64
