"""Write a ~100k-triangle OBJ scene of touching shapes, for benchmarks.

A subdivided floor slab; on it a row of three subdivided boxes touching each
other side by side; a subdivided cylinder on the floor touching the last box;
two icospheres resting on the first two boxes; a small box on top of the
third. y-up, millimetres. Every mesh is closed.

    /tmp/venv/bin/python benchmarks/make_big_scene.py OUT.obj
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import trimesh


def _subdivided(mesh: trimesh.Trimesh, times: int) -> trimesh.Trimesh:
    for _ in range(times):
        mesh = mesh.subdivide()
    return mesh


def _box(lower, upper, times: int) -> trimesh.Trimesh:
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    box = trimesh.creation.box(extents=upper - lower)
    box.apply_translation((lower + upper) / 2.0)
    return _subdivided(box, times)


def big_scene_meshes() -> list[tuple[str, trimesh.Trimesh]]:
    """(name, mesh) pairs of the benchmark scene, about 109k triangles in all."""
    meshes = [("floor", _box([-600, -20, -400], [600, 0, 400], 5))]
    for i, x in enumerate((-300.0, -100.0, 100.0)):  # three 200 mm boxes touching side by side
        meshes.append((f"box.{i}", _box([x, 0, -100], [x + 200, 150, 100], 5)))
    cylinder = trimesh.creation.cylinder(radius=80.0, height=200.0, sections=64)
    cylinder.apply_transform(trimesh.transformations.rotation_matrix(-np.pi / 2, [1, 0, 0]))
    cylinder.apply_translation([380.0, 100.0, 0.0])  # on the floor, touching box.2's right side
    meshes.append(("cylinder", _subdivided(cylinder, 3)))
    for i, x in enumerate((-200.0, 0.0)):
        sphere = trimesh.creation.icosphere(subdivisions=5, radius=60.0)
        sphere.apply_translation([x, 150.0 + 60.0, 0.0])  # resting on box.0 and box.1
        meshes.append((f"sphere.{i}", sphere))
    meshes.append(("lid", _box([150, 150, -50], [250, 200, 50], 4)))
    return meshes


def write_obj(path, meshes) -> int:
    """Write ``meshes`` [(name, trimesh)] as one OBJ with an ``o`` block each; triangle count."""
    lines = []
    offset = 1
    for name, mesh in meshes:
        lines.append(f"o {name}")
        lines.extend(f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in np.asarray(mesh.vertices))
        lines.extend(f"f {a} {b} {c}" for a, b, c in np.asarray(mesh.faces) + offset)
        offset += len(mesh.vertices)
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")
    return sum(len(m.faces) for _, m in meshes)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: make_big_scene.py OUT.obj")
    count = write_obj(sys.argv[1], big_scene_meshes())
    print(f"wrote {sys.argv[1]}: {count} triangles")
