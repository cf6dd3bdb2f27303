"""Taught examples: a target's box, its side contacts, and per operation a point and a vector.

An :class:`Example` is what the knowledge base stores and the scorer reads.
Coordinates are in the example's own scene frame and units (``unit``, ``up``);
:meth:`Example.canonical_box` and :func:`example_arrays` convert to the
canonical frame (y-up, front = +z) that scoring and transfer work in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .boxes import Box
from .frames import FACES, half_sizes_to_canonical
from .oriented import scene_box

#: The manipulation operations, in the order they are taught and reported.
OPERATIONS: tuple[str, ...] = ("push", "pull", "spatula")

#: Where an example came from.
ORIGINS: tuple[str, ...] = ("taught", "imported", "simulated")


@dataclass(frozen=True)
class Operation:
    """A manipulation point (3,) and force direction (3,), scene units and scene frame."""

    point: np.ndarray
    vector: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "point", np.asarray(self.point, dtype=np.float64).reshape(3))
        object.__setattr__(self, "vector", np.asarray(self.vector, dtype=np.float64).reshape(3))


@dataclass(frozen=True)
class Example:
    """One taught target.

    center, half_size : (3,) float64, the target's AABB, scene frame and units
    levels            : (6,) int64, 0 none / 1 partial / 2 full per face (FACES order)
    fractions         : (6,) float64, blocked fraction of each face's area
    operations        : op name -> Operation, or None where the operation makes no sense
    """

    scene: str
    target: str
    center: np.ndarray
    half_size: np.ndarray
    levels: np.ndarray
    fractions: np.ndarray
    operations: dict = field(default_factory=dict)
    unit: str = "mm"
    up: str = "y"
    scene_path: str = ""
    scene_sha256: str = ""
    contact_method: str = "exact"
    origin: str = "taught"
    origin_detail: str = ""
    id: int | None = None

    def __post_init__(self):
        for name, shape, dtype in (
            ("center", (3,), np.float64),
            ("half_size", (3,), np.float64),
            ("levels", (6,), np.int64),
            ("fractions", (6,), np.float64),
        ):
            value = np.asarray(getattr(self, name), dtype=dtype).reshape(shape)
            value.flags.writeable = False
            object.__setattr__(self, name, value)
        ops = {op: self.operations.get(op) for op in OPERATIONS}
        object.__setattr__(self, "operations", ops)

    @property
    def box(self) -> Box:
        """The target's AABB in its scene frame."""
        return Box(self.center, self.half_size)

    def canonical_box(self) -> Box:
        """The target's AABB in the canonical frame (same units)."""
        return self.box.to_canonical(self.up)

    def contact_dict(self) -> dict[str, int]:
        """Face name -> contact level."""
        return {face: int(level) for face, level in zip(FACES, self.levels)}


def example_of(scene, target: str, levels, fractions, contact_method: str, operations: dict,
               origin: str = "taught", origin_detail: str = "", in_box_frame: bool = True) -> Example:
    """An Example of object ``target`` of a loaded ``scene`` (its box, file, hash, unit, up).

    ``operations`` are in the scene frame. When the target's box (see
    :func:`analogy.oriented.scene_box`, oriented unless ``contact_method`` is
    legacy) is turned and ``in_box_frame`` is true, the example is stored in
    its box's frame: the target as if turned back to the scene's axes about
    its box centre (points ``c + R.T (p - c)``, vectors ``R.T v``), which is
    what the scorer and the transfer read; with ``in_box_frame`` false (to
    simulate it on its own scene) the box is the AABB and the operations stay
    as given.
    """
    obj = scene.object(target)
    box = obj.box
    oriented = scene_box(scene, target, contact_method)
    if in_box_frame and not oriented.aligned:
        centre, axes = oriented.center, oriented.axes
        box = Box(centre, oriented.half_size)
        operations = {
            op: None if o is None else Operation(point=centre + (o.point - centre) @ axes, vector=o.vector @ axes)
            for op, o in operations.items()
        }
    return Example(
        scene=scene.name,
        target=target,
        center=box.center,
        half_size=box.half_size,
        levels=levels,
        fractions=fractions,
        operations=operations,
        unit=scene.unit,
        up=scene.up,
        scene_path=str(scene.path),
        scene_sha256=scene.sha256,
        contact_method=contact_method,
        origin=origin,
        origin_detail=origin_detail,
    )


class ExampleList:
    """A list of examples seen as what :func:`analogy.solve.solve` reads: arrays and items.

    Anything with ``arrays() -> (levels (N, 6), canonical half sizes (N, 3))``,
    ``example(i) -> Example`` and ``len()`` can stand in for it, so a large
    knowledge base can hand over its numbers in one query and build Example
    objects only for the few candidates kept.
    """

    def __init__(self, examples):
        self._examples = list(examples)

    def __len__(self) -> int:
        return len(self._examples)

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """Levels (N, 6) and canonical half sizes (N, 3), insertion order."""
        return example_arrays(self._examples)

    def example(self, index: int) -> Example:
        """The example at ``index`` (0-based, insertion order)."""
        return self._examples[index]


def example_arrays(examples) -> tuple[np.ndarray, np.ndarray]:
    """Stack examples for the scorer: levels (N, 6) int64 and canonical half sizes (N, 3) float64."""
    if not examples:
        return np.zeros((0, 6), dtype=np.int64), np.zeros((0, 3))
    levels = np.stack([e.levels for e in examples])
    halves = np.stack([half_sizes_to_canonical(e.half_size, e.up) for e in examples])
    return levels, halves


def example_to_dict(example: Example) -> dict:
    """The JSON shape of one example (``kb show --json``): its fields, scene frame and units.

    Unknown blocked fractions (NaN, from the original's knowledge) are null.
    """
    def numbers(values) -> list:
        return [None if math.isnan(v) else float(v) for v in np.asarray(values, dtype=np.float64)]

    return {
        "id": example.id, "scene": example.scene, "target": example.target, "unit": example.unit, "up": example.up,
        "scene_path": example.scene_path, "scene_sha256": example.scene_sha256,
        "contact_method": example.contact_method, "origin": example.origin, "origin_detail": example.origin_detail,
        "center": numbers(example.center), "half_size": numbers(example.half_size),
        "levels": {f: int(v) for f, v in zip(FACES, example.levels)},
        "fractions": dict(zip(FACES, numbers(example.fractions))),
        "operations": {
            op: None if o is None else {"point": numbers(o.point), "vector": numbers(o.vector)}
            for op, o in example.operations.items()
        },
    }
