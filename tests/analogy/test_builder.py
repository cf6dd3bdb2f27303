"""Scene builder: meshes, the [build] description format, errors, physics sanity, build_scene."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest
import trimesh

from analogy.builder import (
    DEFAULT_COLOR,
    box_mesh,
    build_meshes,
    build_scene,
    check_scene_physics_sanity,
    cylinder_mesh,
    load_description,
    main,
    physics_problems,
)
from analogy.errors import TaskFileError
from analogy.objfile import read_obj
from analogy.scene import load_scene
from analogy.task import load_task

TASK = """\
[scene]
static = ["Floor"]
[task]
target = "Crate"
expose = ["top"]
"""

FLOOR = """\
[[build.object]]
name = "Floor"
shape = "box"
min = [-100, -10, -100]
max = [100, 0, 100]
"""


def write(tmp_path, body, task=TASK, name="scene.toml"):
    path = tmp_path / name
    path.write_text(task + textwrap.dedent(body), encoding="utf-8")
    return path


def trimesh_of(vertices, faces):
    return trimesh.Trimesh(vertices, faces, process=False)


# --------------------------------------------------------------------------- meshes


def test_box_mesh_is_a_closed_outward_box():
    rng = np.random.default_rng(0)
    for _ in range(50):
        lower = rng.uniform(-500, 500, 3)
        size = rng.uniform(0.01, 300, 3)
        mesh = trimesh_of(*box_mesh(lower, lower + size))
        assert mesh.is_watertight and mesh.is_winding_consistent
        assert mesh.volume == pytest.approx(np.prod(size), rel=1e-9)
        np.testing.assert_allclose(mesh.bounds, [lower, lower + size])


def test_cylinder_is_a_real_cylinder():
    rng = np.random.default_rng(1)
    for _ in range(60):
        segments = int(rng.integers(32, 129))
        radius, height = rng.uniform(0.5, 100), rng.uniform(0.5, 400)
        base = rng.uniform(-500, 500, 3)
        axis = "xyz"[rng.integers(3)]
        vertices, faces = cylinder_mesh(base, axis, radius, height, segments)
        mesh = trimesh_of(vertices, faces)
        assert mesh.is_watertight and mesh.is_winding_consistent
        assert mesh.volume > 0  # outward winding
        assert mesh.volume == pytest.approx(np.pi * radius**2 * height, rel=0.01)
        a = "xyz".index(axis)
        radial = np.delete(vertices - base, a, axis=1)
        rim = np.linalg.norm(radial, axis=1) > 0  # all but the two cap centres
        np.testing.assert_allclose(np.linalg.norm(radial[rim], axis=1), radius)
        assert len(vertices) == 2 * segments + 2 and len(faces) == 4 * segments


@pytest.mark.parametrize("axis", ["x", "y", "z"])
def test_cylinder_box_is_exactly_its_footprint_when_segments_divide_by_four(axis):
    base = np.array([20.0, 10.0, 120.0])
    vertices, _ = cylinder_mesh(base, axis, 30.0, 150.0, 32)
    a = "xyz".index(axis)
    expected_lower, expected_upper = base - 30.0, base + 30.0
    expected_lower[a], expected_upper[a] = base[a], base[a] + 150.0
    np.testing.assert_array_equal(vertices.min(axis=0), expected_lower)
    np.testing.assert_array_equal(vertices.max(axis=0), expected_upper)


# --------------------------------------------------------------------------- description


def test_description_objects_in_file_order_with_defaults(tmp_path):
    path = write(tmp_path, FLOOR + """\
        [[build.object]]
        name = "Crate"
        shape = "box"
        center = [0, 10, 0]
        size = [20, 20, 40]
        color = [1, 0, 0.5]
        [[build.object]]
        name = "Can"
        shape = "cylinder"
        base = [50, 0, 0]
        radius = 5
        height = 12
    """)
    floor, crate, can = load_description(path)
    assert (floor.name, floor.color) == ("Floor", DEFAULT_COLOR)
    assert crate.lower == (-10, 0, -20) and crate.upper == (10, 20, 20) and crate.color == (1.0, 0.0, 0.5)
    assert (can.shape, can.axis, can.segments, can.base) == ("cylinder", "y", 32, (50, 0, 0))


def test_names_step_slots_and_colors_make_a_row(tmp_path):
    path = write(tmp_path, FLOOR + """\
        [[build.object]]
        names = ["Crate", "Left", "Right"]
        slots = [0, -1, 1]
        step = [40, 0, 0]
        shape = "box"
        min = [0, 0, 0]
        max = [40, 20, 20]
        colors = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
        [[build.object]]
        names = ["A", "B"]
        step = [0, 0, 30]
        shape = "cylinder"
        base = [0, 0, 40]
        radius = 10
        height = 5
        color = [0.5, 0.5, 0.5]
    """)
    specs = {s.name: s for s in load_description(path)}
    assert [s for s in specs] == ["Floor", "Crate", "Left", "Right", "A", "B"]
    assert specs["Left"].lower == (-40, 0, 0) and specs["Right"].upper == (80, 20, 20)
    assert specs["Left"].color == (0.0, 1.0, 0.0)
    assert specs["B"].base == (0, 0, 70) and specs["B"].color == (0.5, 0.5, 0.5)


def test_built_meshes_match_their_specs(tmp_path):
    path = write(tmp_path, FLOOR)
    (floor,) = build_meshes(load_description(path))
    np.testing.assert_array_equal(floor.box.lower, [-100, -10, -100])
    np.testing.assert_array_equal(floor.box.upper, [100, 0, 100])
    assert floor.color == DEFAULT_COLOR and floor.material == "Floor"


CRATE = """\
[[build.object]]
name = "Crate"
shape = "box"
min = [0, 0, 0]
max = [10, 10, 10]
"""

# (replace CRATE's lines or add lines, key the message must name)
BAD = {
    "missing key": ('min = [0, 0, 0]\n', "", "'min'"),
    "unknown shape": ('shape = "box"', 'shape = "sphere"', "'shape'"),
    "no shape": ('shape = "box"\n', "", "'shape'"),
    "short vector": ("max = [10, 10, 10]", "max = [10, 10]", "'max'"),
    "text number": ("max = [10, 10, 10]", 'max = [10, "10", 10]', "'max'"),
    "nan": ("max = [10, 10, 10]", "max = [10, nan, 10]", "'max'"),
    "infinite": ("max = [10, 10, 10]", "max = [10, inf, 10]", "'max'"),
    # Issue 10, 1: coordinates beyond the documented magnitude, in task files too.
    "huge coordinate": ("max = [10, 10, 10]", "max = [10, 1e307, 10]", "'max': a coordinate of 1e+307 is beyond 1e+09"),
    "huge size": ('min = [0, 0, 0]\nmax = [10, 10, 10]', "center = [0, 0, 0]\nsize = [1, 2e9, 1]", "'size'"),
    "boolean": ("max = [10, 10, 10]", "max = [10, true, 10]", "'max'"),
    "empty box": ("max = [10, 10, 10]", "max = [10, 0, 10]", "'max'"),
    "both forms": ("max = [10, 10, 10]", "max = [10, 10, 10]\ncenter = [1, 1, 1]", "not both"),
    "bad size": ('min = [0, 0, 0]\nmax = [10, 10, 10]', "center = [0, 0, 0]\nsize = [1, -1, 1]", "'size'"),
    "unknown key": ("max = [10, 10, 10]", "max = [10, 10, 10]\ncolour = [1, 0, 0]", "'colour'"),
    "colour range": ("max = [10, 10, 10]", "max = [10, 10, 10]\ncolor = [1, 2, 0]", "'color'"),
    "cylinder key on a box": ("max = [10, 10, 10]", "max = [10, 10, 10]\nradius = 3", "'radius'"),
    "name and names": ('name = "Crate"', 'name = "Crate"\nnames = ["X"]', "exactly one"),
    "no name": ('name = "Crate"\n', "", "exactly one"),
    "blank name": ('name = "Crate"', 'name = " Crate"', "'name'"),
    "step without names": ("max = [10, 10, 10]", "max = [10, 10, 10]\nstep = [1, 0, 0]", "'step'"),
    "names without step": ('name = "Crate"', 'names = ["Crate", "Other"]', "'step'"),
    "slots length": ('name = "Crate"', 'names = ["Crate", "Other"]\nstep = [20, 0, 0]\nslots = [0]', "'slots'"),
    "colors length": ('name = "Crate"', 'names = ["Crate", "Other"]\nstep = [20, 0, 0]\ncolors = [[1, 1, 1]]',
                      "'colors'"),
    "duplicate within names": ('name = "Crate"', 'names = ["Crate", "Crate"]\nstep = [20, 0, 0]', "already used"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_malformed_object_raises_naming_file_object_and_key(tmp_path, case):
    old, new, needle = BAD[case]
    assert old in CRATE
    path = write(tmp_path, FLOOR + CRATE.replace(old, new))
    with pytest.raises(TaskFileError) as info:
        load_description(path)
    message = str(info.value)
    assert str(path) in message and "[[build.object]] #2" in message and needle in message


CAN = """\
[[build.object]]
name = "Crate"
shape = "cylinder"
base = [0, 0, 0]
radius = 5
height = 10
"""

BAD_CYLINDER = {
    "missing radius": ("radius = 5\n", "", "'radius'"),
    "zero radius": ("radius = 5", "radius = 0", "'radius'"),
    "negative height": ("height = 10", "height = -1", "'height'"),
    "nan height": ("height = 10", "height = nan", "'height'"),
    "text radius": ("radius = 5", 'radius = "5"', "'radius'"),
    "bad axis": ("height = 10", 'height = 10\naxis = "w"', "'axis'"),
    "few segments": ("height = 10", "height = 10\nsegments = 2", "'segments'"),
    "float segments": ("height = 10", "height = 10\nsegments = 32.0", "'segments'"),
    "box key on a cylinder": ("height = 10", "height = 10\nmin = [0, 0, 0]", "'min'"),
}


@pytest.mark.parametrize("case", sorted(BAD_CYLINDER))
def test_malformed_cylinder_raises_naming_object_and_key(tmp_path, case):
    old, new, needle = BAD_CYLINDER[case]
    assert old in CAN
    path = write(tmp_path, FLOOR + CAN.replace(old, new))
    with pytest.raises(TaskFileError, match="#2") as info:
        load_description(path)
    assert "'Crate'" in str(info.value) and needle in str(info.value)


def test_duplicate_names_across_tables_name_the_first_use(tmp_path):
    path = write(tmp_path, FLOOR + FLOOR)
    with pytest.raises(TaskFileError, match=r"#2 \('Floor'\), key 'name'.*already used by \[\[build.object\]\] #1"):
        load_description(path)


@pytest.mark.parametrize(
    "body, match",
    [
        ("", "no \\[build\\] section"),
        ("[build]\n", "at least one"),
        ("[build]\nobjects = 3\n", "unknown key 'objects'"),
        ("[[build.object]\n", "not valid TOML"),
    ],
)
def test_missing_or_malformed_build_section(tmp_path, body, match):
    with pytest.raises(TaskFileError, match=match):
        load_description(write(tmp_path, body))


def test_missing_file(tmp_path):
    with pytest.raises(TaskFileError, match="no such task file"):
        load_description(tmp_path / "nope.toml")


# --------------------------------------------------------------------------- physics sanity


def objects_of(tmp_path, body):
    return build_meshes(load_description(write(tmp_path, FLOOR + body)))


def crate(min_, max_, name="Crate"):
    return f'[[build.object]]\nname = "{name}"\nshape = "box"\nmin = {min_}\nmax = {max_}\n'


def test_resting_touching_objects_are_sane(tmp_path):
    objects = objects_of(tmp_path, crate([0, 0, 0], [10, 10, 10]) + crate([10, 0, 0], [20, 10, 10], "B")
                         + crate([0, 10, 0], [20, 20, 10], "Top"))
    assert physics_problems(objects, static=["Floor"]) == []


def test_overlap_near_gap_and_floating_are_reported(tmp_path):
    objects = objects_of(tmp_path, crate([0, 0, 0], [10, 10, 10]) + crate([9, 0, 0], [20, 10, 10], "Overlaps")
                         + crate([30.001, 0, 0], [40, 10, 10], "Near") + crate([20, 0, 0], [30, 10, 10], "Mid")
                         + crate([0, 50, 0], [10, 60, 10], "Floats"))
    problems = physics_problems(objects, static=["Floor"])
    assert any(p.startswith("overlap: 'Crate' and 'Overlaps'") for p in problems)
    assert any(p.startswith("near gap: 'Mid' and 'Near'") or p.startswith("near gap: 'Near' and 'Mid'")
               for p in problems)
    assert any(p.startswith("unsupported: 'Floats'") for p in problems)
    assert len(problems) == 3
    with pytest.raises(TaskFileError, match="not physically sane"):
        check_scene_physics_sanity(objects, static=["Floor"])


def test_static_objects_need_no_support_and_up_axis_counts(tmp_path):
    objects = objects_of(tmp_path, crate([0, 50, 0], [10, 60, 10]))
    assert physics_problems(objects, static=["Floor", "Crate"]) == []
    # z-up: the floor's top is z = 100, not y = 0.
    z_objects = objects_of(tmp_path, crate([0, -10, 100], [10, -5, 110]))
    assert physics_problems(z_objects, static=["Floor"], up="z") == []
    assert any(p.startswith("unsupported") for p in physics_problems(z_objects, static=["Floor"], up="y"))


def test_edge_touching_cylinders_do_not_overlap(tmp_path):
    row = """\
        [[build.object]]
        names = ["Crate", "B", "C"]
        step = [20, 0, 0]
        shape = "cylinder"
        base = [0, 0, 0]
        radius = 10
        height = 30
    """
    assert physics_problems(objects_of(tmp_path, textwrap.dedent(row)), static=["Floor"]) == []


# --------------------------------------------------------------------------- build_scene


def test_build_scene_writes_deterministic_obj_and_mtl(tmp_path):
    path = write(tmp_path, FLOOR + crate([0, 0, 0], [10, 10, 10]))
    out = build_scene(path)
    assert out == tmp_path / "scene.obj" and out.with_suffix(".mtl").is_file()
    first = (out.read_bytes(), out.with_suffix(".mtl").read_bytes())
    (tmp_path / "copy").mkdir()
    again = build_scene(path, out_obj=tmp_path / "copy" / "scene.obj")
    assert (again.read_bytes(), again.with_suffix(".mtl").read_bytes()) == first
    assert build_scene(path).read_bytes() == first[0]
    scene = load_scene(out)
    assert scene.names == ["Floor", "Crate"]
    assert scene.object("Crate").color == DEFAULT_COLOR
    assert tuple(o.name for o in read_obj(out)) == load_task(path).static + ("Crate",)


def test_build_scene_follows_scene_file_and_out_obj(tmp_path):
    task = TASK.replace("[scene]\n", '[scene]\nfile = "room.obj"\n')
    path = write(tmp_path, FLOOR + crate([0, 0, 0], [10, 10, 10]), task=task)
    assert build_scene(path) == tmp_path / "room.obj"
    other = build_scene(path, out_obj=tmp_path / "other.obj")
    assert "mtllib other.mtl" in other.read_text() and (tmp_path / "other.mtl").is_file()


def test_build_scene_rejects_unknown_task_names_and_insane_layouts(tmp_path):
    with pytest.raises(TaskFileError, match="'Crate', which is not in"):
        build_scene(write(tmp_path, FLOOR, name="a.toml"))
    with pytest.raises(TaskFileError, match="unsupported: 'Crate'"):
        build_scene(write(tmp_path, FLOOR + crate([0, 1, 0], [10, 10, 10]), name="b.toml"))
    assert not (tmp_path / "a.obj").exists() and not (tmp_path / "b.obj").exists()


def test_main_builds_and_reports_errors_with_exit_code(tmp_path):
    good = write(tmp_path, FLOOR + crate([0, 0, 0], [10, 10, 10]), name="good.toml")
    bad = write(tmp_path, FLOOR, name="bad.toml")
    assert main([str(good)]) == 0 and (tmp_path / "good.obj").is_file()
    assert main([str(bad)]) == 2
    assert main([]) == 2
