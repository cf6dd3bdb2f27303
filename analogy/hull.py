"""Convex hulls in numpy: the 2D hull, its minimal-area rectangle, and the 3D hull.

No scipy: the core stays numpy only. Units and frames are the caller's; the
functions work on plain coordinate arrays.

- :func:`hull_2d`: Andrew's monotone chain, counter-clockwise, collinear points dropped.
- :func:`min_area_rectangle`: rotating calipers over the 2D hull's edges (a
  minimal-area enclosing rectangle has one side flush with a hull edge,
  Freeman & Shapira 1975), every edge direction tried at once with numpy.
- :func:`hull_3d`: an incremental hull (points added farthest first), outward
  counter-clockwise triangles; points within ``eps`` of the current hull are
  skipped, so the result lies within ``eps`` of the true hull.
"""

from __future__ import annotations

import numpy as np

from .errors import BadValueError


def hull_2d(points) -> np.ndarray:
    """(h, 2) the convex hull of ``points`` (n, 2), counter-clockwise, no repeated or collinear points."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(pts) > 4 * _FILTER_DIRECTIONS:
        pts = _outside_support_polygon(pts)
    pts = np.unique(pts, axis=0)  # sorted by x, then y
    if len(pts) < 3:
        return pts

    def chain(seq):
        out: list[np.ndarray] = []
        for p in seq:
            while len(out) >= 2 and _cross2(out[-2], out[-1], p) <= 0.0:
                out.pop()
            out.append(p)
        return out

    lower, upper = chain(pts), chain(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


#: Directions of the support polygon that filters points out before the chain (Akl-Toussaint).
_FILTER_DIRECTIONS = 32


def _outside_support_polygon(pts: np.ndarray) -> np.ndarray:
    """The corners of the polygon of the extreme points of ``pts`` (n, 2) along
    :data:`_FILTER_DIRECTIONS` directions and the points strictly outside it: a point inside that
    polygon or on its edges cannot be a corner of the hull, and what is left is small."""
    t = 2.0 * np.pi * np.arange(_FILTER_DIRECTIONS) / _FILTER_DIRECTIONS
    extreme = np.unique(np.argmax(pts @ np.c_[np.cos(t), np.sin(t)].T, axis=0))
    ring = pts[extreme]
    centre = ring.mean(axis=0)
    ring = ring[np.argsort(np.arctan2(ring[:, 1] - centre[1], ring[:, 0] - centre[0]))]
    if len(ring) < 3:
        return pts
    a, b = ring, np.roll(ring, -1, axis=0)
    inside = np.ones(len(pts), dtype=bool)
    for (ax, ay), (bx, by) in zip(a, b):
        inside &= (bx - ax) * (pts[:, 1] - ay) - (by - ay) * (pts[:, 0] - ax) >= 0.0
    return np.concatenate([ring, pts[~inside]])


def _cross2(o, a, b) -> float:
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))


def min_area_rectangle(points) -> tuple[float, float, np.ndarray, np.ndarray]:
    """The minimal-area rectangle around ``points`` (n, 2).

    Returns (area, angle, lo, hi): the rectangle's first side points along
    (cos angle, sin angle), angle in [0, pi/2) radians; lo, hi (2,) are its
    corners in the coordinates turned by -angle (u along the first side, v
    along the second). Ties keep the smallest angle.
    """
    hull = hull_2d(points)
    if len(hull) < 3:
        raise BadValueError("a footprint needs three points not on one line")
    edges = np.roll(hull, -1, axis=0) - hull
    angles = np.mod(np.arctan2(edges[:, 1], edges[:, 0]), np.pi / 2.0)
    angles = np.unique(angles)
    c, s = np.cos(angles), np.sin(angles)
    u = hull[:, 0][None, :] * c[:, None] + hull[:, 1][None, :] * s[:, None]  # (a, h)
    v = -hull[:, 0][None, :] * s[:, None] + hull[:, 1][None, :] * c[:, None]
    areas = (u.max(axis=1) - u.min(axis=1)) * (v.max(axis=1) - v.min(axis=1))
    best = int(np.argmin(areas))
    lo = np.array([u[best].min(), v[best].min()])
    hi = np.array([u[best].max(), v[best].max()])
    return float(areas[best]), float(angles[best]), lo, hi


def rectangle_area(points, angle: float) -> float:
    """Area of the rectangle around ``points`` (n, 2) whose first side points along (cos angle, sin angle)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    c, s = np.cos(angle), np.sin(angle)
    u = pts[:, 0] * c + pts[:, 1] * s
    v = -pts[:, 0] * s + pts[:, 1] * c
    return float(np.ptp(u) * np.ptp(v))


def hull_3d(points, eps: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The convex hull of ``points`` (n, 3): (vertices (k, 3), faces (m, 3)), outward, counter-clockwise.

    ``eps`` (same units; default 1e-9 of the points' extent) is how far outside
    the current hull a point must be to be added. Raises BadValueError when
    the points are (within eps) all on one plane.
    """
    pts = np.unique(np.asarray(points, dtype=np.float64).reshape(-1, 3), axis=0)
    if len(pts) < 4:
        raise BadValueError(f"a solid needs at least 4 points, got {len(pts)}")
    extent = float(np.ptp(pts, axis=0).max())
    eps = 1e-9 * max(extent, 1e-300) if eps is None else float(eps)
    simplex = _initial_simplex(pts, eps)
    centre = pts[simplex].mean(axis=0)
    faces = [tuple(int(i) for i in f) for f in ((simplex[0], simplex[1], simplex[2]), (simplex[0], simplex[3], simplex[1]),
                                              (simplex[1], simplex[3], simplex[2]), (simplex[2], simplex[3], simplex[0]))]
    faces = [_outward(f, pts, centre) for f in faces]
    normals, offsets = _planes(np.array(faces), pts)
    alive = np.ones(len(faces), dtype=bool)
    # quickhull conflict lists: each point outside the hull belongs to one face it is outside of
    owner = np.full(len(pts), -1, dtype=np.int64)
    far = np.full(len(pts), -np.inf)
    rest = np.setdiff1d(np.arange(len(pts)), simplex)
    _assign(rest, np.arange(len(faces)), pts, normals, offsets, owner, far, eps)
    while True:
        candidates = np.flatnonzero(owner >= 0)
        if not len(candidates):
            break
        p = int(candidates[np.argmax(far[candidates])])
        owner[p], far[p] = -1, -np.inf
        live = np.flatnonzero(alive)
        visible = live[(pts[p] @ normals[live].T - offsets[live]) > eps]
        edges = {}
        for fi in visible:
            a, b, c = faces[fi]
            for e in ((a, b), (b, c), (c, a)):
                edges[e] = True
        horizon = [e for e in edges if (e[1], e[0]) not in edges]
        alive[visible] = False
        new = np.array([(a, b, p) for a, b in horizon], dtype=np.int64)
        n_new, o_new = _planes(new, pts)
        first = len(faces)
        faces.extend(tuple(int(i) for i in f) for f in new)
        normals = np.vstack([normals, n_new])
        offsets = np.concatenate([offsets, o_new])
        alive = np.concatenate([alive, np.ones(len(new), dtype=bool)])
        gone = np.zeros(len(faces) + 1, dtype=bool)
        gone[visible] = True  # owner -1 reads the last (False) entry
        orphans = np.flatnonzero(gone[owner])
        owner[orphans], far[orphans] = -1, -np.inf
        _assign(orphans, np.arange(first, len(faces)), pts, normals, offsets, owner, far, eps)
    tri = np.array(faces, dtype=np.int64)[alive]
    used, inverse = np.unique(tri, return_inverse=True)
    return pts[used], inverse.reshape(-1, 3).astype(np.int64)


def _assign(points, faces, pts, normals, offsets, owner, far, eps) -> None:
    """Give each of ``points`` to the face of ``faces`` it is farthest outside of (by more than ``eps``)."""
    if not len(points) or not len(faces):
        return
    dist = pts[points] @ normals[faces].T - offsets[faces]
    best = np.argmax(dist, axis=1)
    d = dist[np.arange(len(points)), best]
    out = d > eps
    owner[points[out]] = faces[best[out]]
    far[points[out]] = d[out]


def _initial_simplex(pts: np.ndarray, eps: float) -> np.ndarray:
    """Four indices of ``pts`` spanning a tetrahedron thicker than ``eps``."""
    i0 = int(np.argmin(pts[:, 0]))
    i1 = int(np.argmax(np.linalg.norm(pts - pts[i0], axis=1)))
    line = pts[i1] - pts[i0]
    off_line = np.linalg.norm(np.cross(pts - pts[i0], line), axis=1) / max(np.linalg.norm(line), 1e-300)
    i2 = int(np.argmax(off_line))
    normal = np.cross(pts[i1] - pts[i0], pts[i2] - pts[i0])
    norm = np.linalg.norm(normal)
    if off_line[i2] <= eps or norm == 0.0:
        raise BadValueError("the points lie on one line: they have no volume")
    height = (pts - pts[i0]) @ (normal / norm)
    i3 = int(np.argmax(np.abs(height)))
    if abs(height[i3]) <= eps:
        raise BadValueError("the points lie on one plane: they have no volume")
    return np.array([i0, i1, i2, i3], dtype=np.int64)


def _outward(face, pts, centre) -> tuple[int, int, int]:
    a, b, c = face
    n = np.cross(pts[b] - pts[a], pts[c] - pts[a])
    return (a, b, c) if n @ (pts[a] - centre) > 0 else (a, c, b)


def _planes(faces: np.ndarray, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit outward normals (m, 3) and offsets (m,) of triangles ``faces`` (m, 3)."""
    a, b, c = pts[faces[:, 0]], pts[faces[:, 1]], pts[faces[:, 2]]
    u, v = b - a, c - a
    n = np.empty_like(u)
    n[:, 0] = u[:, 1] * v[:, 2] - u[:, 2] * v[:, 1]
    n[:, 1] = u[:, 2] * v[:, 0] - u[:, 0] * v[:, 2]
    n[:, 2] = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
    n /= np.maximum(np.sqrt((n * n).sum(axis=1)), 1e-300)[:, None]
    return n, (n * a).sum(axis=1)
