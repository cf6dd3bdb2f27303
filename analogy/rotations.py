"""The 24 rotations of a cuboid, with the original tool's names and face maps.

Everything here is in the *canonical frame* (y-up, front = +z, right = +x;
see :mod:`analogy.frames`).

The original tool named each rotation by a sequence of quarter turns about x
and y, e.g. ``('x', 'x', 'x', 'y')``, written here as ``'xxxy'``; the identity
is ``'i'``. Let ``R(a)`` be the rotation by -90 degrees about axis ``a``. The
matrix of a sequence ``(s0, s1, ..., sk)`` is::

    M = R(s0) @ R(s1) @ ... @ R(sk)

so the *last* letter is applied first ("sequences are read backwards",
dissertation section 4.3.5). ``M`` takes the target's box into the source's
frame: target face ``f`` maps to the source face ``g`` whose normal is
``M @ normal(f)``. One ``'x'`` step moves top -> back -> bottom -> front ->
top, one ``'y'`` step moves front -> left -> back -> right -> front.

The order of :data:`NAMES` is the original's and breaks ties when ranking.
"""

from __future__ import annotations

import numpy as np

from .errors import BadValueError
from .frames import CANONICAL_NORMALS, FACES, QUARTER_TURNS

#: The 24 rotation names in the original tool's order (used for tie-breaking).
NAMES: tuple[str, ...] = (
    "i", "x", "y", "xx", "xy", "yx", "yy", "xxx", "xxy", "xyx", "xyy", "yxx",
    "yyx", "yyy", "xxxy", "xxyx", "xxyy", "xyxx", "xyyy", "yxxx", "yyyx",
    "xxxyx", "xyxxx", "xyyyx",
)  # fmt: skip

#: The same rotations as letter sequences, e.g. ``('x', 'x', 'x', 'y')``; ``('i',)`` is the identity.
SEQUENCES: tuple[tuple[str, ...], ...] = tuple(tuple(name) for name in NAMES)

_NAME_INDEX: dict[str, int] = {name: i for i, name in enumerate(NAMES)}

def matrix_from_sequence(sequence) -> np.ndarray:
    """(3, 3) int matrix ``R(s0) @ R(s1) @ ... @ R(sk)`` of a letter sequence.

    ``sequence`` is an iterable of ``'x'`` / ``'y'`` (``'i'`` letters are the
    identity). The last letter is applied first, as in the original tool.
    """
    matrix = np.eye(3, dtype=np.int64)
    for letter in sequence:
        if letter == "i":
            continue
        if letter not in QUARTER_TURNS:
            raise BadValueError(f"rotation letters are 'x', 'y' or 'i', got {letter!r} in {tuple(sequence)!r}")
        matrix = matrix @ QUARTER_TURNS[letter]
    return matrix


#: (24, 3, 3) int: rotation matrices in NAMES order, canonical frame, target -> source.
ROTATIONS = np.stack([matrix_from_sequence(seq) for seq in SEQUENCES])
ROTATIONS.flags.writeable = False


def _face_maps(rotations: np.ndarray) -> np.ndarray:
    """(R, 6) int: for each rotation, the source face each target face maps to."""
    rotated = np.einsum("rij,fj->rfi", rotations, CANONICAL_NORMALS)  # (R, 6, 3)
    same = np.all(rotated[:, :, None, :] == CANONICAL_NORMALS[None, None, :, :], axis=-1)  # (R, 6, 6)
    return np.argmax(same, axis=-1).astype(np.int64)


#: (24, 6) int: FACE_MAPS[r, f] = index (in FACES) of the source face target face f maps to.
FACE_MAPS = _face_maps(ROTATIONS)
FACE_MAPS.flags.writeable = False


def _index_of_matrix(matrix: np.ndarray) -> int:
    """Index in ROTATIONS of a (3, 3) int matrix that is one of them."""
    return int(np.flatnonzero(np.all(ROTATIONS == matrix, axis=(1, 2)))[0])


#: (24,) int: index of the inverse (transpose) of each rotation.
_INVERSE = np.array([_index_of_matrix(m.T) for m in ROTATIONS], dtype=np.int64)
_INVERSE.flags.writeable = False

#: (24, 24) int: _COMPOSE[a, b] = index of ROTATIONS[a] @ ROTATIONS[b].
_COMPOSE = np.array([[_index_of_matrix(a @ b) for b in ROTATIONS] for a in ROTATIONS], dtype=np.int64)
_COMPOSE.flags.writeable = False


def _usage(value) -> BadValueError:
    return BadValueError(f"unknown rotation {value!r}; valid rotations are {', '.join(NAMES)}")


def _name_from_text(text: str) -> str:
    """``'xxxy'``, ``"('x', 'x', 'x', 'y')"``, ``"('i')"`` -> ``'xxxy'`` / ``'i'`` (not validated)."""
    text = text.strip()
    if text[:1] in "([" and text[-1:] in ")]":
        parts = [p.strip().strip("'\"") for p in text[1:-1].split(",")]
        return "".join(p for p in parts if p)
    return text


def index_of(name_or_sequence) -> int:
    """Index in ROTATIONS of a rotation given by name, sequence or index.

    Accepts ``'xxxy'``, ``('x', 'x', 'x', 'y')``, the text
    ``"('x', 'x', 'x', 'y')"`` (as the original printed it), ``'i'``,
    ``('i',)`` and an int 0..23. Raises BadValueError listing the valid names
    otherwise.
    """
    value = name_or_sequence
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        if 0 <= value < len(NAMES):
            return int(value)
        raise BadValueError(f"rotation index must be 0..{len(NAMES) - 1}, got {value}")
    if isinstance(value, str):
        name = _name_from_text(value)
    elif isinstance(value, (tuple, list)) and all(isinstance(v, str) for v in value):
        name = "".join(value)
    else:
        raise _usage(value)
    if name not in _NAME_INDEX:
        raise _usage(value)
    return _NAME_INDEX[name]


def face_map_dict(r) -> dict[str, str]:
    """``{target face: source face}`` for rotation ``r`` (index, name or sequence)."""
    row = FACE_MAPS[index_of(r)]
    return {face: FACES[g] for face, g in zip(FACES, row)}


def inverse_index(r) -> int:
    """Index of the inverse rotation (source -> target) of rotation ``r``."""
    return int(_INVERSE[index_of(r)])


def compose_index(a, b) -> int:
    """Index of ``ROTATIONS[a] @ ROTATIONS[b]`` (``b`` applied first, then ``a``)."""
    return int(_COMPOSE[index_of(a), index_of(b)])


def glossary() -> list[str]:
    """One line per rotation name: where the target's top and front faces go.

    A name is a sequence of quarter turns about x and y (``i`` is none), applied
    last letter first. ``xxxy   top -> front, front -> left`` says that under
    rotation ``xxxy`` the target's top face plays the taught example's front
    face and its front plays the example's left (canonical frame, y-up).
    """
    lines = []
    for name in NAMES:
        faces = face_map_dict(name)
        lines.append(f"{name:<6} top -> {faces['top']:<6} front -> {faces['front']}")
    return lines
