"""Carry a taught point and force vector from a source box onto a target box.

A rotation ``M`` from :mod:`analogy.rotations` takes the target's box into the
source's frame (target face f lies where source face ``FACE_MAPS[r, f]`` is).
Going back, a source point relative to its box centre is divided by the source
half sizes, rotated by ``M.T`` and multiplied by the target half sizes, so a
point at 80 % of the way to the source's top lands 80 % of the way to the
matching target face. Vectors are rotated only: a force direction is
physical, and scaling it per axis would bend it on non-cubic boxes (the
original tool did the same).

All of this happens in the canonical frame (y-up, front = +z); the wrappers
convert from and to each scene's own frame. Units cancel, so source and
target may be in different units.
"""

from __future__ import annotations

import numpy as np

from .boxes import Box
from .frames import from_canonical, to_canonical, unit_scale
from .rotations import ROTATIONS


def transfer_point(point, source: Box, target: Box, rotation: int) -> np.ndarray:
    """(3,) canonical target point for a canonical source ``point`` (3,).

    ``source`` and ``target`` are canonical-frame boxes, each in its own units.
    """
    m = ROTATIONS[rotation]
    relative = (np.asarray(point, dtype=np.float64) - source.center) / source.half_size
    return target.center + (m.T @ relative) * target.half_size


def transfer_vector(vector, rotation: int) -> np.ndarray:
    """(3,) canonical target direction for a canonical source ``vector`` (3,)."""
    return ROTATIONS[rotation].T @ np.asarray(vector, dtype=np.float64)


def transfer_to_scene(point, vector, source: Box, source_up: str, target: Box, target_up: str, rotation: int):
    """Point and vector from a source scene's frame to a target scene's frame.

    ``source`` / ``target`` are scene-frame boxes; returns ((3,), (3,)) in the
    target's scene frame and units.
    """
    p = transfer_point(to_canonical(point, source_up), source.to_canonical(source_up), target.to_canonical(target_up), rotation)
    v = transfer_vector(to_canonical(vector, source_up), rotation)
    return from_canonical(p, target_up), from_canonical(v, target_up)


def transfer_stroke(stroke_mm: float, source: Box, source_vector, source_unit: str, target: Box, target_vector,
                    target_unit: str) -> float:
    """A learned stroke (mm) carried onto the target: the same share of the target's extent along the
    transferred vector as it was of the source's along the taught one (boxes in their scene frames)."""
    source_mm = source.extent_along(source_vector) * unit_scale(source_unit, "mm")
    target_mm = target.extent_along(target_vector) * unit_scale(target_unit, "mm")
    return float(stroke_mm) * target_mm / source_mm


def closest_surface_points(points, vertices, faces) -> np.ndarray:
    """(k, 3) closest points on a triangle mesh to ``points`` (k, 3); same frame and units.

    Moves a point on the target's box onto its real surface: a can is a
    cylinder, not its box (the dissertation's future work 2). Exact, vectorised
    over all k x m point-triangle pairs (Ericson, Real-Time Collision
    Detection, 5.1.5); ties go to the lowest triangle index.
    """
    pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
    tri = np.asarray(vertices, dtype=np.float64)[np.asarray(faces)]
    best = np.empty_like(pts)
    for i, p in enumerate(pts):
        best[i] = closest_surface_point(p, tri)[0]
    return best


def closest_surface_point(point, triangles) -> tuple[np.ndarray, float, int]:
    """The point (3,) of the triangles (m, 3, 3) closest to ``point`` (3,), its distance, and its triangle.

    Ties go to the lowest triangle index.
    """
    p = np.asarray(point, dtype=np.float64).reshape(3)
    candidates = closest_points_on_triangles(p, triangles)
    d2 = np.einsum("ij,ij->i", candidates - p, candidates - p)
    i = int(np.argmin(d2))
    return candidates[i], float(np.linalg.norm(candidates[i] - p)), i


def closest_points_on_triangles(point, triangles) -> np.ndarray:
    """(m, 3) closest point of each triangle of ``triangles`` (m, 3, 3) to ``point`` (3,); for points
    (n, 1, 3), (n, m, 3): each point's closest point on each triangle."""
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    ab, ac, ap = b - a, c - a, point - a
    d1, d2 = _dot(ab, ap), _dot(ac, ap)
    bp, cp = point - b, point - c
    d3, d4 = _dot(ab, bp), _dot(ac, bp)
    d5, d6 = _dot(ab, cp), _dot(ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        v = np.where(denom != 0, vb / denom, 0.0)
        w = np.where(denom != 0, vc / denom, 0.0)
        result = a + ab * v[..., None] + ac * w[..., None]  # inside the face
        t_ab = np.where(d1 - d3 != 0, d1 / (d1 - d3), 0.0)
        t_ac = np.where(d2 - d6 != 0, d2 / (d2 - d6), 0.0)
        t_bc = np.where((d4 - d3) + (d5 - d6) != 0, (d4 - d3) / ((d4 - d3) + (d5 - d6)), 0.0)
    regions = [
        (vc <= 0) & (d1 >= 0) & (d3 <= 0), a + ab * t_ab[..., None],            # edge ab
        (vb <= 0) & (d2 >= 0) & (d6 <= 0), a + ac * t_ac[..., None],            # edge ac
        (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0), b + (c - b) * t_bc[..., None],  # edge bc
        (d6 >= 0) & (d5 <= d6), c,                                          # vertex c
        (d3 >= 0) & (d4 <= d3), b,                                          # vertex b
        (d1 <= 0) & (d2 <= 0), a,                                           # vertex a
    ]
    # Apply from lowest to highest priority so vertex regions win over edges, edges over the face.
    for mask, value in zip(regions[0::2], regions[1::2]):
        result = np.where(mask[..., None], value, result)
    return result


def _dot(u, v) -> np.ndarray:
    return np.einsum("...j,...j->...", u, v)
