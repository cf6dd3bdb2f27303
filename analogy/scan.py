"""A scene as a segmented depth camera would see it: noisy labelled surface points, as a PLY.

For tests, benchmarks and evaluations of :mod:`analogy.clouds` on scenes
whose meshes are known. :func:`scan` samples every object's surface
uniformly (triangles by area, then a uniform point in the triangle), about
one point per ``spacing`` squared (scene units), drops a share of the points
on the *hidden side* (triangles facing away from the camera, which looks
along ``view``), and adds isotropic Gaussian noise of standard deviation
``noise`` (scene units). Everything is drawn from the given generator, so a
seed gives the same cloud on every run.

:func:`labelled_ply_bytes` writes the labelled PLY :mod:`analogy.clouds`
reads (binary little-endian, ``x y z`` float32, ``label`` int32, one
``obj_info label K NAME`` line per object), the format of ``analogy
generate --as-cloud``.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import BadValueError

_RECORD = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("label", "<i4")])

#: Where the camera looks by default (scene frame, y-up): down and to the back, a little to the right.
DEFAULT_VIEW = (0.3, -0.5, -1.0)


def scan(objects, rng, spacing: float, noise: float = 0.0, hidden_drop: float = 0.0, view=DEFAULT_VIEW,
         min_points: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) float64 points and (n,) int64 labels (index into ``objects``) of a simulated scan.

    spacing     : about one sample per spacing**2 of surface (scene units), at least ``min_points``
    noise       : standard deviation of the Gaussian noise on each coordinate (scene units)
    hidden_drop : fraction of the points on triangles facing away from ``view`` left out
    """
    if not (spacing > 0 and noise >= 0 and 0 <= hidden_drop <= 1):
        raise BadValueError(f"scan needs spacing > 0, noise >= 0, 0 <= hidden_drop <= 1; got {spacing}, {noise}, {hidden_drop}")
    view = np.asarray(view, dtype=np.float64)
    view = view / np.linalg.norm(view)
    points, labels = [], []
    for k, obj in enumerate(objects):
        tri = np.asarray(obj.vertices, dtype=np.float64)[np.asarray(obj.faces)]
        normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        area = 0.5 * np.linalg.norm(normal, axis=1)
        count = max(int(min_points), math.ceil(float(area.sum()) / spacing**2))
        chosen = rng.choice(len(tri), size=count, p=area / area.sum())
        r1, r2 = rng.random(count), rng.random(count)
        s = np.sqrt(r1)
        p = (1.0 - s)[:, None] * tri[chosen, 0] + (s * (1.0 - r2))[:, None] * tri[chosen, 1] + (s * r2)[:, None] * tri[chosen, 2]
        hidden = normal[chosen] @ view > 0.0
        keep = ~(hidden & (rng.random(count) < hidden_drop))
        p = p[keep] + rng.normal(0.0, noise, size=(int(keep.sum()), 3)) if noise > 0 else p[keep]
        points.append(p)
        labels.append(np.full(len(p), k, dtype=np.int64))
    return np.concatenate(points), np.concatenate(labels)


def labelled_ply_bytes(points, labels, names, comments=()) -> bytes:
    """The labelled binary PLY of (n, 3) ``points``, (n,) ``labels`` and the object ``names``."""
    for name in names:
        if "\n" in name or "\r" in name:
            raise BadValueError(f"object name {name!r} spans lines")
    header = ["ply", "format binary_little_endian 1.0", *[f"comment {c}" for c in comments]]
    header += [f"obj_info label {k} {name}" for k, name in enumerate(names)]
    header += [f"element vertex {len(points)}", "property float x", "property float y", "property float z",
               "property int label", "end_header"]
    records = np.empty(len(points), dtype=_RECORD)
    points = np.asarray(points, dtype=np.float64)
    records["x"], records["y"], records["z"] = points[:, 0], points[:, 1], points[:, 2]
    records["label"] = labels
    return ("\n".join(header) + "\n").encode("utf-8") + records.tobytes()


def point_ply_bytes(points) -> bytes:
    """A binary PLY holding only ``points`` (n, 3) (one object's cloud for a folder scene)."""
    header = ["ply", "format binary_little_endian 1.0", f"element vertex {len(points)}", "property float x",
              "property float y", "property float z", "end_header"]
    return ("\n".join(header) + "\n").encode("utf-8") + np.asarray(points, dtype="<f4").tobytes()
