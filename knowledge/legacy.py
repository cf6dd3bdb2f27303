"""Import the original Analogy tool's knowledge base (``all_scenes.db`` and kin).

The original schema (2019): one ``TargetAABB`` row per taught target with
``FileName`` (a pickle of the scene, ``./scenes/pkl/books-shelf-2.pkl``),
``PositionID`` (the box centre), ``HalfSizeX/Y/Z``, ``CollidedTop`` ...
``CollidedLeft`` (0/1/2, FACES order) and, per operation, a point id
(``PushPoint.PositionID`` -> ``Position(X, Y, Z)``) and a vector id
(``PushVector(VectorX, VectorY, VectorZ)``); likewise Pull and Spatula.

Facts the import relies on:

- all points and centres are absolute scene coordinates, mm, y-up;
- an operation whose point Position has a NULL X, Y or Z, or whose vector has a
  NULL component (or whose row is missing), makes no sense there: None;
- the original read vectors through Python ``int()``, so a stored
  ``3.67e-16`` is 0 and ``-1.0`` is -1. We apply the same truncation; the
  stored vectors are not unit length (components -2 .. 2);
- contact levels come from the original's centroid-within-3-mm test:
  ``contact_method`` 'legacy'; blocked fractions are unknown (NaN).

The pickles named by ``FileName`` are never opened: the scene name is the
file's stem, and the target's name is found, when the scene's OBJ is at hand,
as the object whose AABB matches the stored one (:data:`MATCH_TOLERANCE_MM`).
"""

from __future__ import annotations

import logging
import sqlite3
from dataclasses import replace
from pathlib import Path, PurePosixPath, PureWindowsPath

import numpy as np

from analogy.boxes import Box
from analogy.errors import AnalogyError, KnowledgeBaseError, shown
from analogy.examples import OPERATIONS, Example, Operation
from analogy.frames import FACES
from analogy.fileio import not_regular_reason
from analogy.scene import load_scene

from .store import KnowledgeBase, check_example

log = logging.getLogger(__name__)

#: A scene object is the taught target when its AABB centre and half size are
#: within this of the stored ones, per coordinate (the stored values are the
#: original's own AABB of the same mesh, so they agree to float precision).
MATCH_TOLERANCE_MM = 1e-3

_LEGACY_NAMES = {"push": "Push", "pull": "Pull", "spatula": "Spatula"}
_REQUIRED = {
    "TargetAABB": {"ID", "FileName", "PositionID", "HalfSizeX", "HalfSizeY", "HalfSizeZ"}
    | {f"Collided{face.capitalize()}" for face in FACES}
    | {f"{name}{kind}ID" for name in _LEGACY_NAMES.values() for kind in ("Point", "Vector")},
    "Position": {"ID", "X", "Y", "Z"},
    **{f"{name}Point": {"ID", "PositionID"} for name in _LEGACY_NAMES.values()},
    **{f"{name}Vector": {"ID", "VectorX", "VectorY", "VectorZ"} for name in _LEGACY_NAMES.values()},
}


def _query() -> str:
    cols = ["t.ID", "t.FileName", "c.X", "c.Y", "c.Z", "t.HalfSizeX", "t.HalfSizeY", "t.HalfSizeZ"]
    cols += [f"t.Collided{face.capitalize()}" for face in FACES]
    joins = ["LEFT JOIN Position c ON c.ID = t.PositionID"]
    for op, name in _LEGACY_NAMES.items():
        cols += [f"{op}_p.X", f"{op}_p.Y", f"{op}_p.Z", f"{op}_v.VectorX", f"{op}_v.VectorY", f"{op}_v.VectorZ"]
        joins += [
            f"LEFT JOIN {name}Point {op}_pp ON {op}_pp.ID = t.{name}PointID",
            f"LEFT JOIN Position {op}_p ON {op}_p.ID = {op}_pp.PositionID",
            f"LEFT JOIN {name}Vector {op}_v ON {op}_v.ID = t.{name}VectorID",
        ]
    return f"SELECT {', '.join(cols)} FROM TargetAABB t {' '.join(joins)} ORDER BY t.ID"


def legacy_vector(values) -> np.ndarray | None:
    """(3,) float64 of ``int(v)`` per component, as the original read them; None if any is NULL."""
    if any(v is None for v in values):
        return None
    return np.array([int(float(v)) for v in values], dtype=np.float64)


def scene_name(file_name: str) -> str:
    """The scene name of a legacy ``FileName``: its stem (``./scenes/pkl/bread.pkl`` -> ``bread``)."""
    path = PureWindowsPath(file_name) if "\\" in file_name else PurePosixPath(file_name)
    return path.stem


def find_scenes_dir(legacy_path: Path) -> Path | None:
    """``<db folder>/../scenes`` or ``<db folder>/scenes``, whichever is a folder first, else None."""
    folder = legacy_path.resolve().parent
    for candidate in (folder.parent / "scenes", folder / "scenes"):
        if candidate.is_dir():
            return candidate
    return None


def _read_rows(legacy_path: Path) -> list[tuple]:
    reason = not_regular_reason(legacy_path)
    if reason == "no such file":
        raise KnowledgeBaseError(f"no legacy knowledge base at {legacy_path}")
    if reason is not None:
        raise KnowledgeBaseError(f"cannot read legacy knowledge base {legacy_path}: it {reason}")
    where = f"{legacy_path} is not a knowledge base of the original Analogy tool"
    try:
        conn = sqlite3.connect(f"{legacy_path.resolve().as_uri()}?mode=ro", uri=True)
    except sqlite3.Error as exc:
        raise KnowledgeBaseError(f"cannot open {legacy_path}: {exc}") from None
    try:
        for table, needed in _REQUIRED.items():
            have = {r[1] for r in conn.execute(f"PRAGMA table_info({table})")}
            if not have:
                raise KnowledgeBaseError(f"{where} (it has no {table} table)")
            if needed - have:
                raise KnowledgeBaseError(f"{where} ({table} lacks columns {', '.join(sorted(needed - have))})")
        return conn.execute(_query()).fetchall()
    except sqlite3.DatabaseError as exc:
        raise KnowledgeBaseError(f"{where} ({exc})") from None
    finally:
        conn.close()


def _example_from_row(row: tuple, source: str) -> Example:
    """An Example (target name unresolved) from one row of :func:`_query`."""
    where = f"{source} TargetAABB {row[0]}"
    try:
        example = _convert_row(row, where)
    except (TypeError, ValueError) as exc:
        raise KnowledgeBaseError(f"{where}: unreadable value: {shown(str(exc))}") from None
    try:
        return check_example(example)  # the same checks as teach and kb import, naming the row
    except KnowledgeBaseError as exc:
        raise KnowledgeBaseError(f"{where}: {exc}") from None


def _convert_row(row: tuple, where: str) -> Example:
    file_name = row[1]
    if not isinstance(file_name, str) or not scene_name(file_name):
        raise KnowledgeBaseError(f"{where}: FileName {shown(file_name)} names no scene")
    center, half, levels = row[2:5], row[5:8], row[8:14]
    if any(v is None for v in center):
        raise KnowledgeBaseError(f"{where}: the target's Position is missing or NULL")
    if any(v not in (0, 1, 2) for v in levels):
        raise KnowledgeBaseError(f"{where}: Collided* values must be 0, 1 or 2, got {list(levels)}")
    operations = {}
    for k, op in enumerate(OPERATIONS):
        values = row[14 + 6 * k : 20 + 6 * k]
        point, vector = values[:3], legacy_vector(values[3:])
        if any(v is None for v in point) or vector is None:
            operations[op] = None
            continue
        if not np.any(vector):
            # The original could not act along it either; a zero vector is no direction (and the store refuses it).
            log.warning("%s: %s vector %s truncates to (0, 0, 0); the operation is left out", where, op, list(values[3:]))
            operations[op] = None
            continue
        operations[op] = Operation(point=np.array(point, dtype=np.float64), vector=vector)
    return Example(
        scene=scene_name(file_name),
        target="",
        center=np.array(center, dtype=np.float64),
        half_size=np.array(half, dtype=np.float64),
        levels=np.array(levels, dtype=np.int64),
        fractions=np.full(6, np.nan),
        operations=operations,
        unit="mm",
        up="y",
        contact_method="legacy",
        origin="imported",
        origin_detail=where,
    )


def match_target(example: Example, scene) -> str | None:
    """Name of the first object of ``scene`` whose AABB matches the example's box, or None."""
    for obj in scene.objects:
        box = Box.from_points(obj.vertices)
        if np.all(np.abs(box.center - example.center) <= MATCH_TOLERANCE_MM) and np.all(
            np.abs(box.half_size - example.half_size) <= MATCH_TOLERANCE_MM
        ):
            return obj.name
    return None


def resolve_target(example: Example, scenes_dir: Path | None, cache: dict) -> Example:
    """The example with target name, scene path and sha256 filled in from ``scenes_dir/<scene>.obj``.

    Unchanged (target "", sha256 "") when the file is absent, unreadable or holds no matching object.
    """
    if scenes_dir is None:
        return example
    path = scenes_dir / f"{example.scene}.obj"
    if path not in cache:
        cache[path] = None
        if path.is_file():
            try:
                cache[path] = load_scene(path, unit="mm", up="y")
            except AnalogyError as exc:
                log.warning("%s: cannot read the scene, target left unnamed: %s", example.origin_detail, exc)
    scene = cache[path]
    if scene is None:
        return example
    name = match_target(example, scene)
    if name is None:
        log.warning(
            "%s: no object of %s has the stored box (centre %s, half size %s); target left unnamed",
            example.origin_detail, path, example.center.tolist(), example.half_size.tolist(),
        )
        return example
    return replace(example, target=name, scene_path=str(path.resolve()), scene_sha256=scene.sha256)


def read_legacy(legacy_path, scenes_dir=None) -> list[Example]:
    """The examples of a legacy knowledge base, in TargetAABB ID order (nothing is written)."""
    legacy_path = Path(legacy_path)
    rows = _read_rows(legacy_path)
    scenes_dir = Path(scenes_dir) if scenes_dir is not None else find_scenes_dir(legacy_path)
    if scenes_dir is not None and not scenes_dir.is_dir():
        raise KnowledgeBaseError(f"scenes folder {scenes_dir} does not exist")
    cache: dict = {}
    return [resolve_target(_example_from_row(row, legacy_path.name), scenes_dir, cache) for row in rows]


def import_legacy(kb: KnowledgeBase, legacy_path, scenes_dir=None) -> list[int]:
    """Import every TargetAABB of an original Analogy database into ``kb``, in one transaction.

    ``scenes_dir`` holds the scenes as ``<name>.obj`` to name the targets;
    by default ``<db folder>/../scenes`` or ``<db folder>/scenes``. Returns the
    new example ids, in TargetAABB ID order. Raises KnowledgeBaseError naming
    the file if it is not such a database; ``kb`` is then unchanged.
    """
    examples = read_legacy(legacy_path, scenes_dir)
    ids = kb.add_many(examples)
    log.info("imported %d examples from %s", len(ids), legacy_path)
    return ids
