"""Baselines that use no knowledge, run beside the analogy on the same scenes and the same physics.

Each baseline turns a problem into an ordered list of :class:`Action` per
operation; the scene job simulates them in order until one succeeds, exactly
as the analogy's candidates are walked (``fixed`` and ``random`` in the same
order as the analogy's: an action whose target would meet something before
its goal, moved rigidly along it, goes last; ``search`` keeps its sweep), and
records the same per-operation fields (top-1 = the first action tried, with
fallback = any of them).

``fixed``   one action per operation from a two-line rule, no knowledge:
            find the *open side*, the side face (front, back, left, right) with
            the least blocked area (ties: FACES order). Pull: suction at the
            centre of the top face, drawn up and toward the open side (45 degrees).
            Push: the fingertip at the centre of the face opposite the open side,
            pushing toward it. Spatula: the blade at the bottom edge of the open
            side, slid in under the target.
``random``  ``budget`` actions per operation: a point uniformly on the target's
            mesh surface (area-weighted), a direction uniform in the hemisphere
            away from the surface there (pull) or into it (push, spatula: the
            effector comes from outside), automatic stroke. Seeded by the scene
            file's content and the operation, so reruns are identical.
``search``  a dense, deterministic sweep that tells whether an operation can
            reach the goal at all in a scene: 6 faces x 9 face points (u, v in
            0.2, 0.5, 0.8) x 9 directions (the face normal, outward for pull and
            inward otherwise, and tilts of 45 and of 15 degrees toward the face's
            four edges) x 2 strokes (automatic, and the longest allowed) = 972
            trials per operation at most; it stops at the first success. It sweeps
            the normal and the 45-degree tilts first (540 actions, the sweep as it
            was up to December 2026), then the 15-degree tilts (432): a scene the
            first sweep solves is solved by the same action as before. Why 15
            degrees: on development seed 9001 the first sweep found no action on 14
            of 108 scenes, and in 7 of them a pull tilted 15 degrees from a face's
            normal reaches the goal (the analogy's adaptations found 5 of those).

Points from box faces are moved onto the target's mesh like the analogy's.
All points and vectors are in scene units and the scene frame.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np

from analogy.boxes import edge_point, face_point
from analogy.contact import SIDES, least_blocked
from analogy.errors import BadValueError
from analogy.frames import CANONICAL_NORMALS, FACE_INDEX, FACES, OPPOSITE, from_canonical, scene_normals
from analogy.transfer import closest_surface_points

BASELINES: tuple[str, ...] = ("fixed", "random", "search")


#: Face coordinates of the search's points on each face.
SEARCH_UV: tuple[float, ...] = (0.2, 0.5, 0.8)

#: Tilts of the search's slanted directions away from the face normal, degrees, in sweep order: the
#: whole sweep with the normal and the first tilt, then the whole sweep again with each further tilt.
SEARCH_TILTS_DEG: tuple[float, ...] = (45.0, 15.0)

#: The search's strokes: the automatic one (None) and the longest the actions allow.
SEARCH_STROKES = ("automatic", "longest")

#: Most trials of the search per operation: faces x face points x directions (the normal and four
#: per tilt) x strokes = 6 x 9 x 9 x 2 = 972. The oracle's budget.
SEARCH_TRIALS = len(FACES) * len(SEARCH_UV) ** 2 * (1 + 4 * len(SEARCH_TILTS_DEG)) * len(SEARCH_STROKES)


@dataclass(frozen=True)
class Action:
    """One action to simulate: op, point (3,) on the target's mesh, unit vector (3,), stroke in mm or None."""

    op: str
    point: np.ndarray
    vector: np.ndarray
    stroke_mm: float | None = None


def check_baselines(names) -> tuple[str, ...]:
    """Baseline names (a sequence or ``"fixed,random"``) in BASELINES order; BadValueError for an unknown one."""
    if isinstance(names, str):
        names = names.split(",")
    wanted = [n.strip() for n in names if n.strip()]
    unknown = [n for n in wanted if n not in BASELINES]
    if unknown:
        raise BadValueError(f"unknown baseline {unknown[0]!r}; baselines are {', '.join(BASELINES)}")
    return tuple(n for n in BASELINES if n in wanted)


def open_side(fractions) -> str:
    """The side face with the least blocked fraction (NaN counts as fully blocked); ties in FACES order."""
    return least_blocked(fractions, SIDES)


def fixed_actions(scene, target: str, fractions, op: str) -> list[Action]:
    """The fixed rule's one action for ``op`` (see the module docstring)."""
    obj = scene.object(target)
    box = obj.box.to_canonical(scene.up)
    normals = scene_normals(scene.up)
    side = open_side(fractions)
    n_side, n_top = normals[FACE_INDEX[side]], normals[FACE_INDEX["top"]]
    if op == "pull":
        point, vector = face_point(box, "top"), n_top + n_side
    elif op == "push":
        point, vector = face_point(box, FACES[OPPOSITE[FACE_INDEX[side]]]), n_side
    else:
        point, vector = edge_point(box, side, "bottom"), -n_side
    on_mesh = closest_surface_points(from_canonical(point, scene.up)[None], obj.vertices, obj.faces)[0]
    return [Action(op, on_mesh, vector / np.linalg.norm(vector))]


def action_seed(scene, op: str) -> int:
    """A seed from the scene file's content (its SHA-256, else its name) and the operation."""
    key = f"{scene.sha256 or scene.name}:{op}".encode()
    return int.from_bytes(hashlib.sha256(key).digest()[:8], "little")


def random_actions(scene, target: str, op: str, count: int) -> list[Action]:
    """``count`` random actions for ``op`` (see the module docstring), seeded by :func:`action_seed`."""
    rng = np.random.default_rng(action_seed(scene, op))
    obj = scene.object(target)
    tri = obj.vertices[obj.faces]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = np.linalg.norm(cross, axis=1)
    keep = area > 0
    tri, cross, area = tri[keep], cross[keep], area[keep]
    normals = cross / area[:, None]
    chosen = rng.choice(len(tri), size=count, p=area / area.sum())
    a, b = rng.random(count), rng.random(count)
    flip = a + b > 1.0
    a, b = np.where(flip, 1.0 - a, a), np.where(flip, 1.0 - b, b)
    t = tri[chosen]
    points = t[:, 0] + a[:, None] * (t[:, 1] - t[:, 0]) + b[:, None] * (t[:, 2] - t[:, 0])
    directions = rng.normal(size=(count, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    side = np.einsum("ij,ij->i", directions, normals[chosen])
    sign = 1.0 if op == "pull" else -1.0
    directions = np.where((side * sign < 0)[:, None], -directions, directions)
    return [Action(op, p, d) for p, d in zip(points, directions)]


def search_actions(scene, target: str, op: str, longest_mm: float) -> list[Action]:
    """The dense sweep for ``op`` (see the module docstring); ``longest_mm`` is the second stroke."""
    obj = scene.object(target)
    box = obj.box.to_canonical(scene.up)
    sign = 1.0 if op == "pull" else -1.0
    points, vectors = [], []
    for sweep, tilt_deg in enumerate(SEARCH_TILTS_DEG):
        tilt = np.radians(tilt_deg)
        for face in FACES:
            normal = CANONICAL_NORMALS[FACE_INDEX[face]].astype(np.float64)
            axis = int(np.flatnonzero(normal)[0])
            in_plane = [np.eye(3)[i] for i in range(3) if i != axis]
            directions = [sign * normal] if sweep == 0 else []  # the normal once, in the first sweep
            directions += [np.cos(tilt) * sign * normal + np.sin(tilt) * s * e for e in in_plane for s in (1.0, -1.0)]
            for u in SEARCH_UV:
                for v in SEARCH_UV:
                    point = face_point(box, face, u, v)
                    for d in directions:
                        points.append(point)
                        vectors.append(d)
    on_mesh = closest_surface_points(from_canonical(np.array(points), scene.up), obj.vertices, obj.faces)
    scene_vectors = from_canonical(np.array(vectors), scene.up)
    actions = []
    for p, d in zip(on_mesh, scene_vectors):
        for stroke in (None, longest_mm):
            actions.append(Action(op, p, d, stroke))
    return actions


def baseline_actions(name: str, scene, target: str, fractions, op: str, budget: int, longest_mm: float) -> list[Action]:
    """The actions of baseline ``name`` for one operation, in the order they are tried."""
    if name == "fixed":
        return fixed_actions(scene, target, fractions, op)
    if name == "random":
        return random_actions(scene, target, op, budget)
    return search_actions(scene, target, op, longest_mm)
