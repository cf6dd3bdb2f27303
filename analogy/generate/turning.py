"""Turning a layout about the up axis, through the rotation table of :mod:`analogy.rotations`.

A quarter turn here is counter-clockwise seen from above (about canonical +y):
right (+x) -> back (-z), front (+z) -> right (+x). That is the inverse of the
table's ``'y'`` step (a -90 degree turn about y), so ``k`` quarter turns are
the table's rotation ``'y' * ((4 - k) % 4)`` (``'i'``, ``'yyy'``, ``'yy'``,
``'y'``); the face a box side gets after the turn is the table's face map.

Any-angle turns (:func:`up_rotation`) are float rotations about the same axis
in the same sense; a face then takes the name of the canonical direction
closest to its turned normal (:func:`nearest_face`), the rule a task file's
face names follow for objects at any angle.
"""

from __future__ import annotations

import numpy as np

from ..frames import CANONICAL_NORMALS, FACE_INDEX, FACES
from ..rotations import FACE_MAPS, ROTATIONS, index_of


def quarter_turn_index(quarter_turns: int) -> int:
    """Index in :data:`analogy.rotations.ROTATIONS` of ``quarter_turns`` counter-clockwise turns about up."""
    steps = (-int(quarter_turns)) % 4
    return index_of("y" * steps if steps else "i")


def turn_matrix(quarter_turns: int) -> np.ndarray:
    """(3, 3) int rotation by ``quarter_turns`` x 90 degrees about the canonical up axis
    (counter-clockwise seen from above)."""
    return ROTATIONS[quarter_turn_index(quarter_turns)]


def turned_face(face: str, quarter_turns: int) -> str:
    """The face name a box side called ``face`` gets after the turn (``left`` -> ``front`` for one turn)."""
    return FACES[int(FACE_MAPS[quarter_turn_index(quarter_turns), FACE_INDEX[face]])]


def up_rotation(degrees: float) -> np.ndarray:
    """(3, 3) float rotation by ``degrees`` about the canonical up axis, counter-clockwise seen from above.

    Multiples of 90 degrees give exactly :func:`turn_matrix` (sines and cosines
    rounded to 12 decimals, so ``cos(90 deg)`` is 0, not 6e-17).
    """
    a = np.deg2rad(float(degrees))
    c, s = np.round(np.cos(a), 12) + 0.0, np.round(np.sin(a), 12) + 0.0
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def nearest_face(face: str, rotation) -> str:
    """Name of the canonical direction closest to the normal of ``face`` after ``rotation`` (3, 3).

    Ties (a normal exactly between two directions, at 45 degrees) go to the
    first of FACES.
    """
    normal = np.asarray(rotation, dtype=np.float64) @ CANONICAL_NORMALS[FACE_INDEX[face]]
    return FACES[int(np.argmax(CANONICAL_NORMALS @ normal))]
