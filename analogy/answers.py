"""Parse what a person types for a manipulation point or a force vector.

Points (scene units, scene frame):

- ``x, y, z``            coordinates (commas or spaces)
- ``top``                the centre of a face of the target's box
- ``top 0.5 0.9``        face coordinates u, v in [0, 1]: on top/bottom u runs
                         left -> right and v back -> front; on front/back u
                         left -> right and v bottom -> top; on right/left u
                         bottom -> top and v back -> front
- ``front-top``          the midpoint of the edge two faces share

On a turned target (its oriented box, :mod:`analogy.oriented`) faces,
face coordinates and edges are those of the oriented box, named by the
scene direction their outward normal is closest to; ``x, y, z`` stays
scene coordinates.

Vectors (scene frame): ``x, y, z``; an axis ``+x`` / ``-z``; or a face name,
meaning that face's outward direction (``front`` in a y-up scene is +z).

Every parser raises :class:`~analogy.errors.BadValueError` with what was wrong,
so an interactive prompt can say it and ask again.
"""

from __future__ import annotations

import re

import numpy as np

from .boxes import Box, edge_point, face_point
from .errors import BadValueError
from .frames import FACE_INDEX, FACES, from_canonical, scene_normals
from .oriented import OrientedBox

_AXES = {"x": 0, "y": 1, "z": 2}
_SPLIT = re.compile(r"[,\s]+")


def _numbers(text: str) -> list[float] | None:
    parts = [p for p in _SPLIT.split(text.strip()) if p]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        return None
    return values


def parse_point(text: str, box, up: str) -> np.ndarray:
    """(3,) scene-frame point from an answer; ``box`` is the target's scene-frame AABB (a Box)
    or its :class:`~analogy.oriented.OrientedBox`."""
    if isinstance(box, OrientedBox):
        if box.aligned:
            return parse_point(text, box.local, up)
        values = _numbers(text.strip())
        if values is not None:
            return parse_point(text, box.local, up)
        return box.to_scene(parse_point(text, box.local, up))
    text = text.strip().lower()
    if not text:
        raise BadValueError("empty answer; type x, y, z, a face like 'top' or 'top 0.5 0.9', an edge like 'front-top', or 'none'")
    values = _numbers(text)
    if values is not None:
        if len(values) != 3 or not np.all(np.isfinite(values)):
            raise BadValueError(f"a point needs three finite numbers x, y, z; got {text!r}")
        return np.array(values, dtype=np.float64)
    canonical = box.to_canonical(up)
    words = [p for p in _SPLIT.split(text) if p]
    head = words[0]
    if "-" in head and len(words) == 1:
        a, _, b = head.partition("-")
        _check_faces(a, b)
        try:
            return from_canonical(edge_point(canonical, a, b), up)
        except ValueError as exc:
            raise BadValueError(str(exc)) from None
    _check_faces(head)
    uv = [0.5, 0.5]
    if len(words) > 1:
        coords = _numbers(" ".join(words[1:]))
        if coords is None or len(coords) != 2 or not all(0.0 <= c <= 1.0 for c in coords):
            raise BadValueError(f"face coordinates are two numbers in [0, 1] after the face, like 'top 0.5 0.9'; got {text!r}")
        uv = coords
    return from_canonical(face_point(canonical, head, uv[0], uv[1]), up)


def parse_vector(text: str, up: str) -> np.ndarray:
    """(3,) scene-frame direction from an answer; never zero."""
    text = text.strip().lower()
    values = _numbers(text)
    if values is not None and values:
        if len(values) != 3 or not np.all(np.isfinite(values)):
            raise BadValueError(f"a vector needs three finite numbers x, y, z; got {text!r}")
        vector = np.array(values, dtype=np.float64)
    elif re.fullmatch(r"[+-]?[xyz]", text):
        vector = np.zeros(3)
        vector[_AXES[text[-1]]] = -1.0 if text.startswith("-") else 1.0
    elif text in FACE_INDEX:
        vector = scene_normals(up)[FACE_INDEX[text]]
    else:
        raise BadValueError(f"a vector is x, y, z, an axis like '-z', or a face name ({', '.join(FACES)}); got {text!r}")
    if not np.any(vector):
        raise BadValueError("the vector is zero; it needs a direction")
    return vector


def _check_faces(*names: str) -> None:
    for name in names:
        if name not in FACE_INDEX:
            raise BadValueError(f"{name!r} is not a face; faces are {', '.join(FACES)}")


def is_none(text: str) -> bool:
    """True for the answers that mean 'this operation makes no sense here'."""
    return text.strip().lower() in ("none", "n/a", "-", "skip")
