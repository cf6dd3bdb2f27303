"""Write scenes as Wavefront OBJ + MTL that :mod:`analogy.objfile` reads back unchanged.

The output is deterministic: the same objects give byte-identical files on
every run and platform.

OBJ layout::

    # <header lines>
    mtllib <stem>.mtl
    o Object.1
    usemtl Object.1
    v -500.000000 -10.000000 20.000000
    ...
    f 1 2 3
    ...

- one ``o NAME`` block per object, in the given order; its vertices follow the
  ``o`` line and its faces refer to them with global 1-based indices;
- coordinates in scene units, written with ``%.6f`` (six decimals: a
  micrometre for mm scenes), ``-0.000000`` written as ``0.000000``;
- every coloured object gets its own material, named like the object, holding
  its colour as ``Kd`` (also ``%.6f``); an object without a colour gets no
  material and reads back with ``color = None`` (after a coloured object it
  gets a bare ``usemtl`` line, which ends the previous material);
- faces keep the winding they are given (counter-clockwise seen from outside,
  see :class:`analogy.scene.SceneObject`); LF line endings, UTF-8.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import SceneFileError
from .fileio import write_bytes_atomic
from .scene import SceneObject

#: Decimal places of every coordinate and colour component written.
DECIMALS = 6


def format_number(value: float) -> str:
    """``value`` with DECIMALS decimals; negative zero becomes ``0.000000``."""
    text = f"{float(value):.{DECIMALS}f}"
    return text[1:] if text.startswith("-") and not text.strip("-0.") else text


def material_name(obj: SceneObject) -> str:
    """The material written for ``obj``: its own name (one material per object)."""
    return obj.name


def _check_objects(path: Path, objects) -> None:
    """Raise SceneFileError for anything that would make an OBJ unreadable or wrong."""
    seen: set[str] = set()
    for k, obj in enumerate(objects):
        where = f"object #{k + 1} ({obj.name!r})"
        if not obj.name or obj.name != obj.name.strip() or any(c in obj.name for c in "\r\n\t"):
            raise SceneFileError(path, f"{where}: a name must be non-empty, one line, without outer spaces")
        if obj.name in seen:
            raise SceneFileError(path, f"{where}: the name is used twice; OBJ object names must be unique")
        seen.add(obj.name)
        vertices = np.asarray(obj.vertices, dtype=np.float64)
        faces = np.asarray(obj.faces)
        if vertices.ndim != 2 or vertices.shape[1] != 3 or not np.all(np.isfinite(vertices)):
            raise SceneFileError(path, f"{where}: vertices must be a finite (n, 3) array, got shape {vertices.shape}")
        if faces.ndim != 2 or faces.shape[1] != 3 or len(faces) == 0:
            raise SceneFileError(path, f"{where}: faces must be a non-empty (m, 3) array, got shape {faces.shape}")
        if faces.min() < 0 or faces.max() >= len(vertices):
            raise SceneFileError(path, f"{where}: a face refers to a vertex outside 0..{len(vertices) - 1}")
        if obj.color is not None and (len(obj.color) != 3 or not all(np.isfinite(obj.color))):
            raise SceneFileError(path, f"{where}: colour must be three finite numbers, got {obj.color!r}")


def obj_text(objects, mtl_name: str | None, header: str = "") -> str:
    """The OBJ file text for ``objects`` (see the module docstring for the layout)."""
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    if mtl_name:
        lines.append(f"mtllib {mtl_name}")
    offset = 1
    in_material = False
    for obj in objects:
        lines.append(f"o {obj.name}")
        if obj.color is not None:
            lines.append(f"usemtl {material_name(obj)}")
        elif in_material:
            lines.append("usemtl")
        in_material = obj.color is not None
        lines.extend("v " + " ".join(format_number(c) for c in vertex) for vertex in np.asarray(obj.vertices))
        faces = np.asarray(obj.faces, dtype=np.int64) + offset
        lines.extend(f"f {a} {b} {c}" for a, b, c in faces)
        offset += len(obj.vertices)
    return "\n".join(lines) + "\n"


def mtl_text(objects, header: str = "") -> str:
    """The MTL file text: one ``newmtl`` with ``Kd`` per coloured object."""
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    for obj in objects:
        if obj.color is None:
            continue
        if lines:
            lines.append("")
        lines.append(f"newmtl {material_name(obj)}")
        lines.append("Kd " + " ".join(format_number(c) for c in obj.color))
    return "\n".join(lines) + "\n"


def write_obj(path, objects, mtl_name: str | None = None, header: str = "") -> Path:
    """Write ``objects`` (SceneObjects, scene units and frame) to an OBJ file.

    ``mtl_name`` is the file named on the ``mtllib`` line; None means the
    OBJ's own stem + ``.mtl`` (what :func:`write_mtl` beside it writes), ``""``
    means no ``mtllib`` line. ``header`` lines are written as ``#`` comments.
    Raises SceneFileError for duplicate or empty names and malformed arrays.
    """
    path = Path(path)
    objects = list(objects)
    _check_objects(path, objects)
    if mtl_name is None:
        mtl_name = path.with_suffix(".mtl").name
    return write_bytes_atomic(path, obj_text(objects, mtl_name, header).encode("utf-8"))


def write_mtl(path, objects, header: str = "") -> Path:
    """Write the material file of ``objects``: material = object name, ``Kd`` = its colour."""
    path = Path(path)
    objects = list(objects)
    _check_objects(path, objects)
    return write_bytes_atomic(path, mtl_text(objects, header).encode("utf-8"))
