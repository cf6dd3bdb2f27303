"""Headless PNG images of a world: pybullet's TinyRenderer, a PNG writer from the standard library.

:func:`render_png` draws the world as it is now (or at given poses, e.g. a
TrialResult's ``final_poses``), outlines the highlighted object in yellow and
draws the suggestion as an arrow from the point along the vector, in the
operation's colour (push cyan, pull purple, spatula orange). The view looks at
the scene's movable objects from the front, right and above (canonical frame),
whatever the scene's up axis.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np

from analogy.frames import from_canonical

from . import geometry
from ._bullet import p
from .world import World

#: Arrow colours (RGB 0..255) of the operations.
ARROW_COLORS = {"push": (0, 220, 255), "pull": (170, 40, 230), "spatula": (255, 150, 0)}
HIGHLIGHT_COLOR = (255, 230, 0)


def png_bytes(rgb: np.ndarray) -> bytes:
    """PNG file bytes of an (h, w, 3) uint8 image (8-bit RGB, no interlace)."""
    image = np.ascontiguousarray(rgb, dtype=np.uint8)
    h, w = image.shape[:2]
    raw = b"".join(b"\x00" + image[row].tobytes() for row in range(h))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")


def _camera(world: World, width: int, height: int):
    """View and projection matrices (pybullet, column-major) looking at the movable objects."""
    dynamic = [b for b in world.bodies if not b.static] or list(world.bodies)
    lows = np.array([b.lower for b in dynamic]).min(axis=0) * world.scale
    highs = np.array([b.upper for b in dynamic]).max(axis=0) * world.scale
    centre = (lows + highs) / 2.0
    radius = max(float(np.linalg.norm(highs - lows)) / 2.0, 1e-3) * 1.5
    direction = from_canonical(np.array([0.55, 0.6, 1.0]), world.scene.up)
    direction /= np.linalg.norm(direction)
    fov = 40.0
    distance = radius / np.sin(np.radians(fov / 2.0))
    eye = centre + direction * distance
    view = p.computeViewMatrix(eye.tolist(), centre.tolist(), world.up.tolist(), physicsClientId=world.client)
    projection = p.computeProjectionMatrixFOV(
        fov, width / height, distance * 0.05, distance * 4.0, physicsClientId=world.client
    )
    return view, projection


def _project(points_m: np.ndarray, view, projection, width: int, height: int) -> np.ndarray:
    """(n, 2) pixel coordinates (x right, y down) of world points (n, 3) in metres."""
    v = np.asarray(view, dtype=np.float64).reshape(4, 4).T
    pr = np.asarray(projection, dtype=np.float64).reshape(4, 4).T
    homogeneous = np.c_[points_m, np.ones(len(points_m))]
    clip = homogeneous @ (pr @ v).T
    ndc = clip[:, :3] / clip[:, 3:4]
    return np.c_[(ndc[:, 0] + 1.0) / 2.0 * width, (1.0 - ndc[:, 1]) / 2.0 * height]


def _draw_segment(image: np.ndarray, a, b, color, thickness: float) -> None:
    h, w = image.shape[:2]
    ys, xs = np.mgrid[0:h, 0:w]
    pix = np.stack([xs, ys], axis=-1).astype(np.float64)
    ab = np.asarray(b, dtype=np.float64) - a
    t = np.clip(((pix - a) @ ab) / max(ab @ ab, 1e-12), 0.0, 1.0)
    d = np.linalg.norm(pix - (np.asarray(a) + t[..., None] * ab), axis=-1)
    image[d <= thickness] = color


def _draw_arrow(image: np.ndarray, start, end, color) -> None:
    start, end = np.asarray(start, dtype=np.float64), np.asarray(end, dtype=np.float64)
    length = float(np.linalg.norm(end - start))
    if length < 1.0:
        return
    u = (end - start) / length
    n = np.array([-u[1], u[0]])
    head = min(0.3 * length, 18.0)
    _draw_segment(image, start, end - u * head * 0.5, color, 2.5)
    for side in (1.0, -1.0):
        _draw_segment(image, end, end - u * head + n * side * head * 0.5, color, 2.5)
    _draw_segment(image, end - u * head + n * head * 0.5, end - u * head - n * head * 0.5, color, 2.5)


def _outline(image: np.ndarray, mask: np.ndarray, color) -> None:
    inner = mask.copy()
    inner[1:, :] &= mask[:-1, :]
    inner[:-1, :] &= mask[1:, :]
    inner[:, 1:] &= mask[:, :-1]
    inner[:, :-1] &= mask[:, 1:]
    edge = mask & ~inner
    grown = edge.copy()
    grown[1:, :] |= edge[:-1, :]
    grown[:, 1:] |= edge[:, :-1]
    image[mask] = (0.75 * image[mask] + 0.25 * np.asarray(color)).astype(np.uint8)
    image[grown] = color


def render_png(
    world: World,
    path,
    highlight: str | None = None,
    arrow: tuple | None = None,
    *,
    poses: dict | None = None,
    size: tuple[int, int] = (640, 480),
) -> Path:
    """Write a PNG of the world to ``path`` and return the path.

    highlight  object name to outline (default: the task's target; "" for none)
    arrow      (point (3,), vector (3,), color): scene units and frame; color is an
               operation name ("push", "pull", "spatula") or an (r, g, b) 0..255 triple
    poses      object -> (position, quaternion) as in TrialResult.final_poses: draw the
               objects there (the world's state is restored afterwards)
    size       (width, height) in pixels
    """
    width, height = int(size[0]), int(size[1])
    c = world.client
    saved = p.saveState(physicsClientId=c) if poses else None
    try:
        if poses:
            _place(world, poses)
        view, projection = _camera(world, width, height)
        _, _, rgba, _, seg = p.getCameraImage(
            width, height, view, projection, renderer=p.ER_TINY_RENDERER, physicsClientId=c
        )
    finally:
        if saved is not None:
            p.restoreState(saved, physicsClientId=c)
            p.removeState(saved, physicsClientId=c)
    image = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3].copy()
    seg = np.asarray(seg, dtype=np.int64).reshape(height, width)
    name = world.task.target if highlight is None else highlight
    if name:
        uid = world.body(name).uid
        _outline(image, (seg & ((1 << 24) - 1)) == uid, HIGHLIGHT_COLOR)
    if arrow is not None:
        point, vector, color = arrow
        color = ARROW_COLORS.get(color, color) if isinstance(color, str) else tuple(int(x) for x in color)
        point_m = np.asarray(point, dtype=np.float64) * world.scale
        direction = np.asarray(vector, dtype=np.float64)
        direction = direction / max(np.linalg.norm(direction), 1e-12)
        target = world.target or world.bodies[0]
        length = max(float(np.linalg.norm(target.half_size)) * world.scale, 0.02)
        ends = _project(np.stack([point_m, point_m + direction * length]), view, projection, width, height)
        _draw_arrow(image, ends[0], ends[1], color)
    path = Path(path)
    path.write_bytes(png_bytes(image))
    return path


def _place(world: World, poses: dict) -> None:
    """Teleport the dynamic bodies to ``poses`` (name -> (position, quaternion), scene units)."""
    for body in world.bodies:
        if body.static or body.name not in poses:
            continue
        position, quaternion = poses[body.name]
        rotation = geometry.matrix_from_quaternion(quaternion)
        com = rotation @ body.com + np.asarray(position, dtype=np.float64) * world.scale
        orientation = geometry.quaternion_from_matrix(rotation @ body.axes)
        p.resetBasePositionAndOrientation(body.uid, com.tolist(), orientation.tolist(), physicsClientId=world.client)
