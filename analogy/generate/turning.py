"""Turning a layout about the up axis, through the rotation table of :mod:`analogy.rotations`.

A quarter turn here is counter-clockwise seen from above (about canonical +y):
right (+x) -> back (-z), front (+z) -> right (+x). That is the inverse of the
table's ``'y'`` step (a -90 degree turn about y), so ``k`` quarter turns are
the table's rotation ``'y' * ((4 - k) % 4)`` (``'i'``, ``'yyy'``, ``'yy'``,
``'y'``); the face a box side gets after the turn is the table's face map.
"""

from __future__ import annotations

import numpy as np

from ..frames import FACE_INDEX, FACES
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
