"""Face names, up axes, units, and the canonical frame the analogy works in.

A scene is y-up (3D Builder, the default) or z-up, in mm, cm or m. All
analogy maths (contacts per face, the 24 rotations, scoring, transfer) is done
in one *canonical frame*: y-up with front = +z and right = +x, the frame of the
original tool. ``to_canonical`` / ``from_canonical`` convert directions and
offsets between a scene frame and the canonical frame; both are proper
rotations (det +1), so cross products and handedness survive.

Face names of a box in the scene frame:

====== ======= =======
face   y-up    z-up
====== ======= =======
top    +y      +z
bottom -y      -z
front  +z      -y
back   -z      +y
right  +x      +x
left   -x      -x
====== ======= =======
"""

from __future__ import annotations

from types import MappingProxyType

import numpy as np

from .errors import BadValueError

#: The six faces in the order the original's knowledge base stores them.
FACES: tuple[str, ...] = ("top", "bottom", "front", "back", "right", "left")
FACE_INDEX: dict[str, int] = {name: i for i, name in enumerate(FACES)}

#: (6, 3) int: outward unit normal of each face in the canonical frame.
CANONICAL_NORMALS = np.array(
    [[0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1], [1, 0, 0], [-1, 0, 0]], dtype=np.int64
)
CANONICAL_NORMALS.flags.writeable = False

#: Index of the face opposite each face (top <-> bottom, ...).
OPPOSITE = np.array([1, 0, 3, 2, 5, 4], dtype=np.int64)
OPPOSITE.flags.writeable = False

UP_AXES = ("y", "z")

#: (3, 3) int: the two quarter turns every rotation of a cuboid is made of, by -90 degrees
#: about x (maps +y to -z) and about y (maps +z to -x); :mod:`analogy.rotations` builds the 24 from them.
QUARTER_TURNS = MappingProxyType(
    {
        "x": np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]], dtype=np.int64),
        "y": np.array([[0, 0, -1], [0, 1, 0], [1, 0, 0]], dtype=np.int64),
    }
)
for _m in QUARTER_TURNS.values():
    _m.flags.writeable = False

#: (3, 3) int matrices taking scene-frame vectors to the canonical frame. z-up is one
#: quarter turn about x from y-up: canonical x = x, canonical y (up) = z, canonical z (front) = -y.
_TO_CANONICAL = MappingProxyType({"y": np.eye(3, dtype=np.int64), "z": QUARTER_TURNS["x"]})
_TO_CANONICAL["y"].flags.writeable = False

#: Length of one scene unit in metres.
UNITS: dict[str, float] = {"mm": 0.001, "cm": 0.01, "m": 1.0}


def check_up(up: str) -> str:
    """Return ``up`` if it is ``'y'`` or ``'z'``, else raise BadValueError."""
    if up not in UP_AXES:
        raise BadValueError(f"up axis must be 'y' or 'z', got {up!r}")
    return up


def check_unit(unit: str) -> str:
    """Return ``unit`` if it is ``'mm'``, ``'cm'`` or ``'m'``, else raise BadValueError."""
    if not isinstance(unit, str) or unit not in UNITS:
        raise BadValueError(f"unit must be one of mm, cm, m; got {unit!r}")
    return unit


def canonical_matrix(up: str) -> np.ndarray:
    """(3, 3) int rotation taking scene-frame vectors of a ``up``-up scene to canonical."""
    return _TO_CANONICAL[check_up(up)]


def to_canonical(vectors, up: str) -> np.ndarray:
    """Scene-frame vectors ``(..., 3)`` to the canonical frame (same units)."""
    return np.asarray(vectors, dtype=np.float64) @ canonical_matrix(up).T


def from_canonical(vectors, up: str) -> np.ndarray:
    """Canonical-frame vectors ``(..., 3)`` back to a ``up``-up scene frame."""
    return np.asarray(vectors, dtype=np.float64) @ canonical_matrix(up)


def half_sizes_to_canonical(half_sizes, up: str) -> np.ndarray:
    """Box half sizes ``(..., 3)`` (always positive) reordered into canonical axes."""
    return np.abs(to_canonical(half_sizes, up))


def scene_normals(up: str) -> np.ndarray:
    """(6, 3) float: outward normal of each face of FACES in a ``up``-up scene frame."""
    return from_canonical(CANONICAL_NORMALS, up)


def unit_scale(from_unit: str, to_unit: str) -> float:
    """Factor that converts a length in ``from_unit`` to ``to_unit``."""
    return UNITS[check_unit(from_unit)] / UNITS[check_unit(to_unit)]


def check_face(name: str) -> str:
    """Return ``name`` if it is one of FACES, else raise BadValueError listing them."""
    if not isinstance(name, str) or name not in FACE_INDEX:
        raise BadValueError(f"unknown face {name!r}; faces are {', '.join(FACES)}")
    return name
