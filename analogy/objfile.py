"""A strict Wavefront OBJ + MTL reader that keeps object names as written.

trimesh's OBJ loader renames and regroups objects by material (``Object.1``
becomes ``Object.1_1`` ...), so names would not match task files or the
original's knowledge. This reader:

- starts a new object at every ``o NAME`` line, or at every ``g NAME`` line
  when the file has no ``o`` lines; faces before any of them form an object
  named after the file's stem;
- reads ``v``, ``f`` (``i``, ``i/t``, ``i//n``, ``i/t/n``, negative indices),
  ``mtllib`` and ``usemtl``; polygons are fanned into triangles;
- ignores ``vt``, ``vn``, ``s``, ``l``, ``p`` and unknown keywords (logged),
  because they do not change geometry;
- raises :class:`SceneFileError` with the file and line for anything that would
  change geometry if guessed: a short or non-numeric ``v``, a non-finite
  coordinate, a face index out of range, a face with fewer than 3 corners,
  two objects with one name, undecodable bytes.

Coordinates are returned as written: scene units, scene frame.
"""

from __future__ import annotations

import codecs
import logging
import math
import re
from pathlib import Path

import numpy as np

from .errors import SceneFileError
from .objects import SceneObject

log = logging.getLogger(__name__)

#: Line breaks as editors count them (str.splitlines also splits at form feeds,
#: U+2028, ..., which would shift every reported line number after one).
_LINE_BREAK = re.compile(r"\r\n|\r|\n")

_IGNORED = {"vt", "vn", "vp", "s", "l", "p", "cstype", "deg", "curv", "surf", "parm", "end", "mg", "lod"}


def read_mtl(path: Path) -> dict[str, tuple[float, float, float]]:
    """Material name -> diffuse colour ``Kd`` (r, g, b) from an MTL file.

    Lenient: a missing file or a bad ``Kd`` line is logged and skipped,
    because colours never change geometry.
    """
    colors: dict[str, tuple[float, float, float]] = {}
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        log.warning("%s: cannot read material file: %s", path, exc)
        return colors
    current = None
    for number, raw in enumerate(text.splitlines(), start=1):
        parts = raw.split()
        if not parts or parts[0].startswith("#"):
            continue
        if parts[0] == "newmtl":
            current = raw.strip()[len("newmtl"):].strip()
        elif parts[0] == "Kd" and current is not None:
            try:
                rgb = tuple(float(x) for x in parts[1:4])
            except ValueError:
                rgb = ()
            if len(rgb) == 3 and all(math.isfinite(c) for c in rgb):
                colors[current] = rgb  # type: ignore[assignment]
            else:
                log.warning("%s:%d: ignoring malformed Kd line", path, number)
    return colors


class _Block:
    """Faces gathered for one object while reading."""

    def __init__(self, name: str, line: int | None):
        self.name = name
        self.line = line
        self.faces: list[tuple[int, int, int]] = []
        self.material: str | None = None


def _vertex_index(token: str, n_vertices: int, path: Path, number: int) -> int:
    """0-based vertex index of one face corner token (``7``, ``7/2``, ``-1//3``)."""
    head = token.split("/", 1)[0]
    try:
        index = int(head)
    except ValueError:
        raise SceneFileError(path, f"face corner {token!r} is not a vertex index", number) from None
    if index > 0 and index <= n_vertices:
        return index - 1
    if index < 0 and -index <= n_vertices:
        return n_vertices + index
    if index == 0:
        raise SceneFileError(path, "face refers to vertex 0, but OBJ vertex indices start at 1", number)
    raise SceneFileError(
        path, f"face refers to vertex {index}, but only {n_vertices} vertices are defined so far", number
    )


def read_obj(path) -> list[SceneObject]:
    """Read an OBJ file into SceneObjects in file order, colours from its MTL files."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise SceneFileError(path, f"cannot read: {exc.strerror or exc}") from None
    if data.startswith(codecs.BOM_UTF8):  # written by some Windows editors
        data = data[len(codecs.BOM_UTF8):]
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = len(_LINE_BREAK.split(data[: exc.start].decode("utf-8")))
        raise SceneFileError(
            path, f"not a text OBJ file: undecodable byte 0x{data[exc.start]:02x} (UTF-8 expected)", line
        ) from None
    lines = _LINE_BREAK.split(text)
    has_o = any(line.split()[:1] == ["o"] for line in lines)
    starter = "o" if has_o else "g"

    vertices: list[tuple[float, float, float]] = []
    colors: dict[str, tuple[float, float, float]] = {}
    blocks: list[_Block] = []
    current: _Block | None = None
    material: str | None = None

    for number, raw in enumerate(lines, start=1):
        parts = raw.split()
        if not parts or parts[0].startswith("#"):
            continue
        key = parts[0]
        if key == "v":
            if len(parts) < 4:
                raise SceneFileError(path, f"vertex needs 3 coordinates, got {len(parts) - 1}", number)
            try:
                xyz = (float(parts[1]), float(parts[2]), float(parts[3]))
            except ValueError:
                raise SceneFileError(path, f"vertex coordinates are not numbers: {raw.strip()!r}", number) from None
            if not all(math.isfinite(c) for c in xyz):
                raise SceneFileError(path, f"vertex has a NaN or infinite coordinate: {raw.strip()!r}", number)
            vertices.append(xyz)
        elif key == "f":
            if len(parts) < 4:
                raise SceneFileError(path, f"face needs at least 3 corners, got {len(parts) - 1}", number)
            corners = [_vertex_index(tok, len(vertices), path, number) for tok in parts[1:]]
            if current is None:
                current = _Block(path.stem, None)
                blocks.append(current)
            if current.material is None:
                current.material = material
            for k in range(1, len(corners) - 1):
                current.faces.append((corners[0], corners[k], corners[k + 1]))
        elif key == starter:
            name = raw.strip()[len(key):].strip()
            if not name:
                raise SceneFileError(path, f"'{key}' line without a name", number)
            current = _Block(name, number)
            blocks.append(current)
        elif key == "usemtl":
            material = raw.strip()[len("usemtl"):].strip() or None
            if current is not None and not current.faces:
                current.material = material
        elif key == "mtllib":
            for name in raw.strip()[len("mtllib"):].split():
                colors.update(read_mtl(path.parent / name))
        elif key in ("o", "g") or key in _IGNORED:
            continue
        else:
            log.debug("%s:%d: ignoring unknown OBJ keyword %r", path, number, key)

    return _objects_from_blocks(path, blocks, np.array(vertices, dtype=np.float64).reshape(-1, 3), colors)


def _objects_from_blocks(path: Path, blocks: list[_Block], vertices: np.ndarray, colors) -> list[SceneObject]:
    """Compact each block's faces onto its own vertex array; reject duplicate names."""
    seen: dict[str, int | None] = {}
    objects = []
    for block in blocks:
        if block.name in seen:
            first = seen[block.name]
            where = f"at line {first}" if first is not None else "by the faces before the first object line"
            raise SceneFileError(path, f"object name {block.name!r} is used twice (first {where})", block.line)
        seen[block.name] = block.line
        faces = np.array(block.faces, dtype=np.int64).reshape(-1, 3)
        used, inverse = np.unique(faces.ravel(), return_inverse=True)
        if block.material and colors and block.material not in colors:
            log.warning("%s: material %r of object %r is not in its MTL file", path, block.material, block.name)
        objects.append(
            SceneObject(
                name=block.name,
                vertices=vertices[used] if len(used) else np.zeros((0, 3)),
                faces=inverse.reshape(-1, 3).astype(np.int64),
                color=colors.get(block.material) if block.material else None,
                material=block.material,
                line=block.line,
            )
        )
    return objects
