"""Pure geometry for the simulation: rotations, hulls, mass properties, inside tests.

Everything here works on numpy arrays and knows nothing about pybullet, so it
can be tested on its own. Units are whatever the caller passes (the world
passes metres); frames are said per function.
"""

from __future__ import annotations

import logging

import numpy as np

from analogy.mesh import face_planes, is_closed_oriented, merged
from analogy.transfer import closest_points_on_triangles

log = logging.getLogger(__name__)


# --------------------------------------------------------------------------- rotations
def matrix_from_quaternion(q) -> np.ndarray:
    """(3, 3) rotation matrix of a unit quaternion ``q`` = (x, y, z, w)."""
    x, y, z, w = np.asarray(q, dtype=np.float64) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def quaternion_from_matrix(matrix) -> np.ndarray:
    """(4,) unit quaternion (x, y, z, w) with w >= 0 of a (3, 3) rotation matrix."""
    m = np.asarray(matrix, dtype=np.float64)
    trace = np.trace(m)
    if trace > 0.0:
        s = 2.0 * np.sqrt(trace + 1.0)
        q = np.array([(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s])
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(max(1.0 + m[i, i] - m[j, j] - m[k, k], 1e-300))
        q = np.zeros(4)
        q[i] = 0.25 * s
        q[j] = (m[j, i] + m[i, j]) / s
        q[k] = (m[k, i] + m[i, k]) / s
        q[3] = (m[k, j] - m[j, k]) / s
    q /= np.linalg.norm(q)
    return -q if q[3] < 0.0 else q


def rotation_angle_deg(matrix) -> float:
    """Angle in degrees (0..180) of the rotation ``matrix`` (3, 3)."""
    cos = (np.trace(np.asarray(matrix, dtype=np.float64)) - 1.0) / 2.0
    return float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))


def frame_z(axis: np.ndarray) -> np.ndarray:
    """(3, 3) rotation whose third column is the unit ``axis`` (3,); the others are any orthonormal pair
    (the cup's and fingertip's frame: their axis along ``axis``)."""
    z = axis / np.linalg.norm(axis)
    helper = np.eye(3)[int(np.argmin(np.abs(z)))]
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def frame_from_direction(direction, up) -> np.ndarray:
    """(3, 3) proper rotation whose columns are (forward, normal, lateral).

    forward is ``direction`` (3,) normalised; normal is ``up`` (3,) made
    orthogonal to it (for a direction along up, the first scene axis that is
    not); lateral = forward x normal. Used to orient the spatula blade: its
    flat bottom faces -normal.
    """
    f = np.asarray(direction, dtype=np.float64)
    f = f / np.linalg.norm(f)
    candidates = [np.asarray(up, dtype=np.float64)] + [np.eye(3)[i] for i in range(3)]
    for c in candidates:
        n = c - np.dot(c, f) * f
        if np.linalg.norm(n) > 1e-6:
            break
    n = n / np.linalg.norm(n)
    return np.column_stack([f, n, np.cross(f, n)])


# --------------------------------------------------------------------------- meshes
# numpy only (no scipy, no trimesh import at run time): Bullet builds the hull of
# whatever points it is given, so no hull algorithm is needed here.


def is_convex(vertices, faces) -> bool:
    """True when the mesh is closed and no vertex lies in front of any face plane (tolerance 1e-5 of
    the mesh's size): then its convex hull is the mesh itself.

    A mesh that is not closed (most CAD and scan meshes: a shelf's open bins, a table's open
    underside) is not convex: its hull would be a solid block where it has bins and gaps.
    """
    v, f = merged(vertices, faces)
    if not is_closed_oriented(f):
        return False
    normals, offsets = face_planes(v, f, away_from_centroid=True)
    size = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)))
    distances = v @ normals.T - offsets
    return bool(distances.max() <= 1e-5 * size)


def facing_groups(vertices, faces) -> list[np.ndarray]:
    """``faces`` (m, 3) split by the way they face: (k, 3) arrays, one per non-empty group of the six
    (+x, -x, +y, -y, +z, -z), a face going to the axis its normal is closest to, in that order.

    Bullet keeps at most four contact points per pair of collision shapes; a static triangle mesh
    collides in groups (one shape each) so that the faces under a book keep their four, where
    the underside of a thin sheet (a shelf board 0.9 mm thick) would otherwise take some of them.
    """
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    tri = v[f]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    axis = np.abs(normals).argmax(axis=1)
    negative = normals[np.arange(len(f)), axis] < 0.0
    key = 2 * axis + negative
    return [f[key == k] for k in range(6) if np.any(key == k)]


def boundary_loops(faces) -> list[np.ndarray] | None:
    """The holes of an open mesh: each a closed loop of vertex indices (k,) in the order that closes it
    with the mesh's winding (a fan over it faces the same way as its neighbours). ``faces`` (m, 3),
    vertices merged. None when the boundary is not a set of simple loops (an edge used more than
    twice, a vertex where two holes meet, faces wound inconsistently)."""
    f = np.asarray(faces, dtype=np.int64)
    edges = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    n = int(f.max()) + 1
    forward = edges[:, 0] * n + edges[:, 1]
    if len(np.unique(forward)) != len(forward):
        return None  # an edge wound the same way twice: inconsistent or non-manifold
    backward = edges[:, 1] * n + edges[:, 0]
    open_edges = edges[~np.isin(backward, forward)]  # the boundary, wound as the mesh has it
    following = {}
    for a, b in open_edges:
        if int(b) in following:
            return None  # two holes meet at a vertex
        following[int(b)] = int(a)  # the fan runs against the boundary's own direction
    loops, seen = [], set()
    for start in sorted(following):
        if start in seen:
            continue
        loop, vertex = [], start
        while vertex not in seen:
            seen.add(vertex)
            loop.append(vertex)
            vertex = following.get(vertex, -1)
            if vertex < 0:
                return None
        if vertex != start:
            return None
        loops.append(np.array(loop, dtype=np.int64))
    return loops


def filled(vertices, faces) -> tuple[np.ndarray, np.ndarray] | None:
    """An open mesh made closed: every hole (:func:`boundary_loops`) filled by a fan of triangles from
    the centroid of its boundary. (vertices (n', 3), faces (m', 3)), or None when the boundary is
    not a set of simple loops or the result is not closed. Exact for a planar hole whose boundary
    is star-shaped about its centroid (a box missing a face, a can without its lid); a curved or
    ragged hole is closed too, by a fan that only approximates the surface it lacks."""
    v, f = merged(vertices, faces)
    if len(f) == 0 or is_closed_oriented(f):
        return (v, f) if len(f) else None
    loops = boundary_loops(f)
    if not loops:
        return None
    new_vertices, new_faces = [v], [f]
    count = len(v)
    for loop in loops:
        new_vertices.append(v[loop].mean(axis=0, keepdims=True))
        new_faces.append(np.column_stack([loop, np.roll(loop, -1), np.full(len(loop), count)]))
        count += 1
    v2, f2 = np.concatenate(new_vertices), np.concatenate(new_faces)
    return (v2, f2) if is_closed_oriented(f2) else None


def shrink_hull(vertices, faces, margin: float) -> np.ndarray | None:
    """(n, 3) vertices of a convex mesh moved inwards so that every face plane moves in by ``margin``.

    Bullet grows a convex shape by its collision margin; a hull shrunk by the
    same margin grows back to the original surface (with edges rounded by the
    margin). Each vertex moves by the least-squares solution of n_i . s = margin
    over the distinct planes of its faces: exact where at most three planes meet
    (boxes, faceted cylinders). Returns None when the mesh is thinner than about
    3 x margin.
    """
    v, f = merged(vertices, faces)
    if margin <= 0.0:
        return v
    normals, offsets = face_planes(v, f, away_from_centroid=True)
    depth = -(normals @ v.mean(axis=0) - offsets)
    if depth.min() <= 1.5 * margin:
        return None
    moved = np.empty_like(v)
    for i in range(len(v)):
        near = _distinct(normals[np.any(f == i, axis=1)])
        shift, *_ = np.linalg.lstsq(near, np.full(len(near), margin), rcond=None)
        moved[i] = v[i] - shift
    inside = moved @ normals.T - offsets
    if inside.max() > -0.5 * margin:  # a vertex did not get inside: too thin or too pointed
        return None
    return moved


def _distinct(normals: np.ndarray) -> np.ndarray:
    """Rows of ``normals`` (k, 3) with (nearly) parallel duplicates removed, order kept."""
    kept = []
    for n in normals:
        if all(float(n @ m) < 1.0 - 1e-9 for m in kept):
            kept.append(n)
    return np.array(kept)


def mass_properties(vertices, faces):
    """Volume, centre of mass (3,) and inertia per unit density (3, 3) of a solid mesh.

    vertices (n, 3), faces (m, 3); any unit L: volume in L^3, inertia in L^5
    about the centre of mass along the input axes. Sums of the tetrahedra
    (origin, a, b, c) of the faces; a mesh that is not a closed volume is
    replaced by its bounding box (logged).
    """
    v, f = merged(vertices, faces)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    det = np.einsum("ij,ij->i", a, np.cross(b, c))  # 6 x signed volume of each tetrahedron
    if det.sum() < 0.0:  # wound inside out
        det = -det
    volume = float(det.sum() / 6.0)
    if not is_closed_oriented(f) or volume <= 0.0:
        log.warning("mesh is not a closed volume: mass properties of its bounding box instead")
        lo, hi = v.min(axis=0), v.max(axis=0)
        x, y, z = hi - lo
        box_volume = float(x * y * z)
        return box_volume, (lo + hi) / 2.0, box_volume / 12.0 * np.diag([y * y + z * z, x * x + z * z, x * x + y * y])
    corners = a + b + c
    centre = (det[:, None] * corners).sum(axis=0) / 24.0 / volume
    # second moment of a tetrahedron (origin, a, b, c): det / 120 (a a' + b b' + c c' + s s'), s = a + b + c
    second = sum(np.einsum("i,ij,ik->jk", det, x, x) for x in (a, b, c, corners)) / 120.0
    second -= volume * np.outer(centre, centre)  # about the centre of mass
    return volume, centre, np.trace(second) * np.eye(3) - second


def principal_frame(inertia) -> tuple[np.ndarray, np.ndarray]:
    """Principal moments (3,) and axes (3, 3) proper rotation (columns) of an inertia tensor.

    When the tensor is already diagonal (to 1e-9 relative), the axes are the
    identity, so axis-aligned objects keep axis-aligned body frames.
    """
    tensor = np.asarray(inertia, dtype=np.float64)
    scale = max(float(np.trace(tensor)), 1e-300)
    off = tensor - np.diag(np.diag(tensor))
    if np.abs(off).max() <= 1e-9 * scale:
        return np.diag(tensor).copy(), np.eye(3)
    moments, axes = np.linalg.eigh(tensor)
    if np.linalg.det(axes) < 0:
        axes[:, 2] = -axes[:, 2]
    return moments, axes


# --------------------------------------------------------------------------- inside tests
def winding_numbers(points, triangles) -> np.ndarray:
    """(n,) generalised winding number of ``points`` (n, 3) w.r.t. a closed mesh.

    ``triangles`` (m, 3, 3) counter-clockwise seen from outside. About 1 inside,
    0 outside, 0.5 on the surface (Van Oosterom and Strackee's solid angle).
    """
    pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
    tri = np.asarray(triangles, dtype=np.float64)
    a = tri[None, :, 0, :] - pts[:, None, :]
    b = tri[None, :, 1, :] - pts[:, None, :]
    c = tri[None, :, 2, :] - pts[:, None, :]
    la, lb, lc = (np.linalg.norm(v, axis=-1) for v in (a, b, c))
    det = np.einsum("ijk,ijk->ij", a, np.cross(b, c))
    den = (
        la * lb * lc
        + np.einsum("ijk,ijk->ij", a, b) * lc
        + np.einsum("ijk,ijk->ij", b, c) * la
        + np.einsum("ijk,ijk->ij", c, a) * lb
    )
    return (2.0 * np.arctan2(det, den)).sum(axis=1) / (4.0 * np.pi)


#: distance_to_surface takes the points in chunks of at most this many point-triangle pairs (memory).
DISTANCE_CHUNK_PAIRS = 200_000


def distance_to_surface(points, triangles) -> np.ndarray:
    """(n,) unsigned distance of ``points`` (n, 3) to the triangles (m, 3, 3), all points at once (in
    chunks of DISTANCE_CHUNK_PAIRS point-triangle pairs)."""
    pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
    tri = np.asarray(triangles, dtype=np.float64)
    out = np.empty(len(pts))
    step = max(1, DISTANCE_CHUNK_PAIRS // max(1, len(tri)))
    for i in range(0, len(pts), step):
        chunk = pts[i:i + step, None, :]
        gap = closest_points_on_triangles(chunk, tri) - chunk  # (k, m, 3)
        out[i:i + step] = np.sqrt(np.einsum("kmj,kmj->km", gap, gap).min(axis=1))
    return out


def inside_depth(point, triangles) -> float:
    """How deep ``point`` (3,) lies inside the closed mesh (m, 3, 3); 0 when outside."""
    if winding_numbers(point, triangles)[0] <= 0.5:
        return 0.0
    return float(distance_to_surface(point, triangles)[0])


#: A ray whose direction lies within this (sine of the angle) of a triangle's plane misses it.
PARALLEL_RAY = 1e-9


def ray_hits(origins: np.ndarray, direction: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Distance along ``direction`` to the first triangle each ray hits (inf where none).

    origins (k, 3), direction (3,) unit, triangles (m, 3, 3), one frame and unit;
    both sides of a triangle count (Moller-Trumbore, vectorised over rays x triangles).
    """
    o = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
    d = np.asarray(direction, dtype=np.float64).reshape(3)
    tri = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 3)
    e1 = tri[:, 1] - tri[:, 0]
    e2 = tri[:, 2] - tri[:, 0]
    pvec = np.cross(d, e2)  # (m, 3)
    det = np.einsum("mj,mj->m", e1, pvec)
    # a ray parallel to a triangle (det ~ 0 relative to the triangle's size) misses it
    size = np.sqrt(np.einsum("mj,mj->m", e1, e1) * np.einsum("mj,mj->m", e2, e2))
    ok = np.abs(det) > PARALLEL_RAY * size
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    tvec = o[:, None, :] - tri[None, :, 0]  # (k, m, 3)
    u = np.einsum("kmj,mj->km", tvec, pvec) * inv
    qvec = np.cross(tvec, e1[None])
    v = np.einsum("kmj,j->km", qvec, d) * inv
    t = np.einsum("kmj,mj->km", qvec, e2) * inv
    eps = 1e-9
    hit = ok[None] & (u >= -eps) & (v >= -eps) & (u + v <= 1 + eps) & (t >= 0)
    return np.where(hit, t, np.inf).min(axis=1) if tri.shape[0] else np.full(len(o), np.inf)
