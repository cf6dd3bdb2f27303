"""analogy.palette and lengths_in_unit: distinct colours for objects without a material; reasons in scene units."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from analogy.formatting import lengths_in_unit
from analogy.palette import PALETTE, object_colors
from analogy.scene import Scene, SceneObject


def _scene(colors):
    cube = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    faces = np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]])
    objects = tuple(SceneObject(f"O{i}", cube + i, faces, c) for i, c in enumerate(colors))
    return Scene(path=Path("s.obj"), objects=objects, unit="mm", up="y")


def test_objects_without_material_get_distinct_colours_and_materials_are_kept():
    colors = object_colors(_scene([None, (1.0, 0.0, 0.0), None, None]))
    assert colors[1] == (1.0, 0.0, 0.0)
    spare = [colors[0], colors[2], colors[3]]
    assert len(set(spare)) == 3 and all(c in PALETTE for c in spare)
    assert object_colors(_scene([None] * 3)) == object_colors(_scene([None] * 3))  # same scene, same colours


def test_lengths_in_mm_are_rewritten_in_the_scene_unit():
    reason = "Object.4 moved 12.5 mm / 3.0 deg (limit 10 mm / 10 deg)"
    assert lengths_in_unit(reason, "mm") == reason
    assert lengths_in_unit(reason, "cm") == "Object.4 moved 1.25 cm / 3.0 deg (limit 1 cm / 10 deg)"
    assert lengths_in_unit("dropped 60 mm", "m") == "dropped 0.06 m"
    assert lengths_in_unit("Object.10 mmm", "cm") == "Object.10 mmm"
