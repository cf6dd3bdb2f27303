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
from .constants import TOL
from .frames import FACES, half_sizes_to_canonical
from .oriented import scene_box

#: The manipulation operations, in the order they are taught and reported.
OPERATIONS: tuple[str, ...] = ("push", "pull", "spatula")

#: Where an example came from.
ORIGINS: tuple[str, ...] = ("taught", "imported", "simulated")


def magnitude_problem(values) -> str | None:
    """Why finite ``values`` are too large to be coordinates (beyond ``TOL.max_coordinate``), or None."""
    largest = float(np.max(np.abs(values))) if np.size(values) else 0.0
    if largest > TOL.max_coordinate:
        return (f"{largest:.3g} is beyond {TOL.max_coordinate:g} in magnitude "
                "(the largest accepted, analogy.constants TOL.max_coordinate)")
    return None


def vector_problem(vector) -> str | None:
    """Why (3,) ``vector`` cannot be a force direction, or None.

    Refused: a non-finite or too large component (beyond ``TOL.max_coordinate``,
    which would overflow when normalised), the zero vector, and a vector whose
    largest component is below ``TOL.min_vector`` (which would underflow when
    normalised and print as a zero vector).
    """
    arr = np.asarray(vector, dtype=np.float64)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        return "it is not 3 finite numbers"
    too_large = magnitude_problem(arr)
    if too_large:
        return f"a component of {too_large}"
    largest = float(np.max(np.abs(arr)))
    if largest == 0.0:
        return "it is zero; it needs a direction"
    if largest < TOL.min_vector:
        return (f"it is too short to give a direction: its largest component must be at least {TOL.min_vector:g} "
                "(analogy.constants TOL.min_vector)")
    return None


@dataclass(frozen=True)
class Operation:
    """A manipulation point (3,) and force direction (3,), scene units and scene frame.

    stroke_mm : the stroke that made it work in simulation (mm), or None for the automatic
                stroke (learned examples keep theirs; :func:`analogy.solve.solve` scales it to
                the target's extent along the transferred vector)
    """

    point: np.ndarray
    vector: np.ndarray
    stroke_mm: float | None = None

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
    family, seed      : the generator family and seed of a generated scene it was learned on
                        (``analogy learn``), "" and None otherwise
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
    family: str = ""
    seed: int | None = None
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
            op: None if o is None else Operation(point=centre + (o.point - centre) @ axes, vector=o.vector @ axes,
                                                 stroke_mm=o.stroke_mm)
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
        "family": example.family, "seed": example.seed,
        "operations": {
            op: None if o is None else {"point": numbers(o.point), "vector": numbers(o.vector), "stroke_mm": o.stroke_mm}
            for op, o in example.operations.items()
        },
    }
