"""Meshes of a layout's parts, and whole scenes built from them at any angle.

Axis-aligned scenes go through the task file's ``[build]`` description
(:mod:`analogy.generate.taskfile`, then :func:`analogy.builder.build_meshes`).
A scene turned by any angle, or holding a leaning part, cannot be described
that way (the builder makes axis-aligned objects only): its meshes are made
here, in the layout frame (canonical, mm), then turned, shifted, taken into
the scene frame and unit and rounded to the OBJ's precision.
"""

from __future__ import annotations

import numpy as np

from ..builder import box_mesh, cylinder_mesh
from ..frames import canonical_matrix
from ..objwrite import DECIMALS
from ..scene import SceneObject
from .placement import UM_PER_MM, Layout, Part
from .taskfile import CAN_SEGMENTS, UM_PER_UNIT, color_number


def lean_rotation(part: Part) -> tuple[np.ndarray, np.ndarray]:
    """(3, 3) rotation about z and (3,) pivot (mm) of a leaning part; identity and zeros for an upright one."""
    if part.lean_um == 0:
        return np.eye(3), np.zeros(3)
    height = part.upper[1] - part.lower[1]
    angle = -np.sign(part.lean_um) * np.arcsin(abs(part.lean_um) / height)  # top towards the lean side
    c, s = np.cos(angle), np.sin(angle)
    pivot_x = part.upper[0] if part.lean_um > 0 else part.lower[0]
    pivot = np.array([pivot_x, part.lower[1], 0.0]) / UM_PER_MM
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), pivot


def part_mesh(part: Part) -> tuple[np.ndarray, np.ndarray]:
    """(k, 3) vertices (mm, canonical layout frame) and (m, 3) faces of a part, leaning if it leans."""
    lower, upper = np.array(part.lower) / UM_PER_MM, np.array(part.upper) / UM_PER_MM
    if part.shape == "box":
        vertices, faces = box_mesh(lower, upper)
    else:
        base = (lower + upper) / 2.0
        base[1] = lower[1]
        vertices, faces = cylinder_mesh(base, "y", (upper[0] - lower[0]) / 2.0, upper[1] - lower[1], CAN_SEGMENTS)
    if part.lean_um:
        rotation, pivot = lean_rotation(part)
        vertices = (vertices - pivot) @ rotation.T + pivot
    return vertices, faces


def layout_objects(layout: Layout, names) -> list[SceneObject]:
    """The parts as SceneObjects in the layout frame (canonical, y-up, mm), named ``names``."""
    objects = []
    for part, name in zip(layout.parts, names):
        vertices, faces = part_mesh(part)
        color = tuple(float(color_number(c)) for c in part.color)
        objects.append(SceneObject(name=name, vertices=vertices, faces=faces, color=color, material=name))
    return objects


def scene_objects(layout_objs, rotation, offset_um, up: str, unit: str) -> list[SceneObject]:
    """Layout-frame objects turned (``rotation`` (3, 3) about the origin), shifted (``offset_um`` (3,) int),
    in the ``up``-up scene frame and ``unit``, rounded to the OBJ's decimals."""
    to_unit = UM_PER_MM / UM_PER_UNIT[unit]
    shift = np.asarray(offset_um, dtype=np.float64) / UM_PER_MM
    out = []
    for obj in layout_objs:
        canonical = obj.vertices @ np.asarray(rotation, dtype=np.float64).T + shift
        vertices = np.round(canonical @ canonical_matrix(up) * to_unit, DECIMALS) + 0.0
        out.append(SceneObject(name=obj.name, vertices=vertices, faces=obj.faces, color=obj.color,
                               material=obj.material))
    return out
