"""Axis-aligned boxes and points on their faces.

A :class:`Box` is an object's axis-aligned bounding box in its scene's frame
and units. Face geometry here works in the *canonical* frame (y-up, front =
+z, see :mod:`analogy.frames`); callers convert scene-frame boxes with
:meth:`Box.to_canonical`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import BadValueError
from .frames import CANONICAL_NORMALS, FACE_INDEX, half_sizes_to_canonical, to_canonical


@dataclass(frozen=True)
class Box:
    """An axis-aligned box: ``center`` (3,) and ``half_size`` (3,), scene units.

    Both are float64 arrays in whatever frame the box was made in (the scene
    frame unless said otherwise).
    """

    center: np.ndarray
    half_size: np.ndarray

    @classmethod
    def from_points(cls, points) -> "Box":
        """The tightest box around ``points`` (n, 3)."""
        pts = np.asarray(points, dtype=np.float64)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        return cls(center=(lo + hi) / 2.0, half_size=(hi - lo) / 2.0)

    @property
    def lower(self) -> np.ndarray:
        """(3,) minimum corner."""
        return self.center - self.half_size

    @property
    def upper(self) -> np.ndarray:
        """(3,) maximum corner."""
        return self.center + self.half_size

    @property
    def size(self) -> np.ndarray:
        """(3,) full edge lengths."""
        return 2.0 * self.half_size

    def to_canonical(self, up: str) -> "Box":
        """The same box expressed in the canonical frame (y-up, front = +z)."""
        return Box(center=to_canonical(self.center, up), half_size=half_sizes_to_canonical(self.half_size, up))

    def extent_along(self, direction) -> float:
        """Full width of the box along ``direction`` (3,), any length; same units as the box."""
        return extent_along(self.half_size, direction)

    def contains(self, points, tolerance: float = 0.0) -> np.ndarray:
        """(n,) bool: which of ``points`` (n, 3) lie within the box grown by ``tolerance``."""
        pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
        return np.all(np.abs(pts - self.center) <= self.half_size + tolerance, axis=1)

    def distance_to_surface(self, points) -> np.ndarray:
        """(n,) unsigned distance from ``points`` (n, 3) to the box's surface."""
        pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
        d = np.abs(pts - self.center) - self.half_size
        outside = np.linalg.norm(np.maximum(d, 0.0), axis=1)
        inside = np.minimum(d.max(axis=1), 0.0)
        return np.where(outside > 0.0, outside, -inside)


def extent_along(half_size, direction) -> float:
    """Full width of a box with ``half_size`` (3,) along ``direction`` (3,), any length; same units."""
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    return float(2.0 * np.abs(d) @ np.asarray(half_size, dtype=np.float64))


def face_point(box: Box, face: str, u: float = 0.5, v: float = 0.5) -> np.ndarray:
    """(3,) point on a face of a canonical-frame ``box``.

    ``u`` and ``v`` in [0, 1] are face coordinates: u runs along the first,
    v along the second of the face's two in-plane canonical axes, taken in
    x, y, z order (top: u along x, v along z; front: u along x, v along y;
    right: u along y, v along z). (0.5, 0.5) is the face centre.
    """
    normal = CANONICAL_NORMALS[FACE_INDEX[face]]
    axis = int(np.flatnonzero(normal)[0])
    in_plane = [a for a in range(3) if a != axis]
    offset = np.zeros(3)
    offset[axis] = normal[axis]
    offset[in_plane[0]] = 2.0 * u - 1.0
    offset[in_plane[1]] = 2.0 * v - 1.0
    return box.center + offset * box.half_size


def edge_point(box: Box, face_a: str, face_b: str) -> np.ndarray:
    """(3,) midpoint of the edge shared by two adjacent faces of a canonical ``box``."""
    na = CANONICAL_NORMALS[FACE_INDEX[face_a]]
    nb = CANONICAL_NORMALS[FACE_INDEX[face_b]]
    if np.any(na * nb != 0) or not np.any(na + nb):
        raise BadValueError(f"faces {face_a!r} and {face_b!r} do not share an edge")
    return box.center + (na + nb) * box.half_size
