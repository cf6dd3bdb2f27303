"""Adaptation: the analogy proposes, physics refines.

When a transferred suggestion fails, small deterministic changes near it are
tried before it is given up: the point moved across the face it lies on,
away from the nearest other object (what most likely blocked the effector);
the vector tilted within a cone toward open space (up, or the target's least
blocked side); a longer or shorter stroke. Which changes come first depends on
how the trial failed:

- refused before simulating (the effector could not get there): for a pull,
  the centre of the face the point lies on (on a cylinder, where the surface
  faces the way the box face does) and the centre of the target's least
  blocked face; then move the point, then tilt, then both;
- simulated but the goal faces were not free enough: a longer stroke, then
  tilt, then move the point;
- simulated but something fell or a ``still`` object moved: tilt up, a
  shorter stroke, then move the point.

:func:`variants` lists them for one failed trial; :func:`pipeline.verify`
spends what is left of the per-operation trial budget on them, in rank order,
round robin, those predicted to fail after the rest and those the trial would refuse last
(:meth:`sim.verify.Verifier.forecast`).
Every variant says what changed (:class:`Adaptation`), so a success can be
reported and stored with it. Units: scene units for points, mm for reported
distances and strokes, degrees for angles; scene frame throughout.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from analogy.contact import SIDES, least_blocked
from analogy.frames import FACES, UNITS, scene_normals
from analogy.solve import Candidate
from analogy.transfer import closest_surface_points

#: The rule for giving up on a candidate: its trial was simulated, its effector pressed on the target with
#: at least GIVE_UP_PRESSED of the drive's force limit, and the target moved less than GIVE_UP_MM (mm)
#: and GIVE_UP_DEG (degrees): the full force of the arm did not move it, so small changes of where and
#: which way it presses are not tried. A trial that was refused, or stalled against something other
#: than the target (a blade on the floor of a bin), is adapted as before: a moved point may get past.
GIVE_UP_MM = 5.0
GIVE_UP_DEG = 5.0
GIVE_UP_PRESSED = 0.9

#: Shifts of the point across its face, as fractions of the face's extent in that direction.
SHIFTS: tuple[float, ...] = (0.15, 0.3)
#: Tilts of the vector toward open space, degrees.
TILTS_DEG: tuple[float, ...] = (15.0, 30.0)
#: Stroke factors tried after a trial that moved the target but not far enough, and after one
#: that disturbed the scene (relative to the stroke that trial used).
LONGER, SHORTER = 1.5, 0.6


@dataclass(frozen=True)
class Adaptation:
    """What an adapted trial changed, relative to the candidate it came from.

    from_rank    : the candidate's rank
    point_mm     : how far the point moved across its face (mm); 0 when it did not
    point_toward : the direction it moved, named by the nearest face direction (``left``, ``up``...)
    tilt_deg     : how far the vector was tilted (degrees); 0 when it was not
    tilt_toward  : the direction it was tilted toward
    stroke_mm    : the stroke asked for (mm), None for the automatic one
    """

    from_rank: int
    point_mm: float = 0.0
    point_toward: str | None = None
    tilt_deg: float = 0.0
    tilt_toward: str | None = None
    stroke_mm: float | None = None

    def describe(self) -> str:
        """One line: ``rank 2, adapted: point 14 mm toward left, vector tilted 15 deg up, stroke 110 mm``."""
        return f"rank {self.from_rank}, adapted: {self.changes()}"

    def changes(self) -> str:
        """What changed, without the rank: ``point 14 mm toward left, stroke 110 mm``."""
        parts = []
        if self.point_mm:
            parts.append(f"point {self.point_mm:.0f} mm {_toward(self.point_toward)}")
        if self.tilt_deg:
            parts.append(f"vector tilted {self.tilt_deg:.0f} deg {_toward(self.tilt_toward)}")
        if self.stroke_mm is not None:
            parts.append(f"stroke {self.stroke_mm:.0f} mm")
        return ", ".join(parts)

    def to_dict(self) -> dict:
        return {
            "from_rank": self.from_rank, "point_mm": round(self.point_mm, 3), "point_toward": self.point_toward,
            "tilt_deg": round(self.tilt_deg, 3), "tilt_toward": self.tilt_toward,
            "stroke_mm": None if self.stroke_mm is None else round(self.stroke_mm, 3),
        }


@dataclass(frozen=True)
class Variant:
    """A changed suggestion to simulate: point (3,) on the target's mesh, vector (3,), and what changed."""

    point: np.ndarray
    vector: np.ndarray
    adaptation: Adaptation


def _toward(name: str | None) -> str:
    return name if name in ("up", "down") else f"toward {name}"


def direction_name(direction, up: str) -> str:
    """The name of the face direction nearest ``direction`` (scene frame): ``up``, ``down`` or a side."""
    normals = scene_normals(up)
    name = FACES[int(np.argmax(normals @ np.asarray(direction, dtype=np.float64)))]
    return {"top": "up", "bottom": "down"}.get(name, name)


def variants(problem, target: str, candidate: Candidate, op: str, result, fractions, stroke_limits_mm) -> list[Variant]:
    """The changes to try after ``candidate``'s ``op`` failed with ``result`` (see the module docstring).

    target           : the target object's name
    fractions        : (6,) blocked fraction of each target face (FACES order), to find open space
    stroke_limits_mm : (shortest, longest) stroke the actions allow
    """
    scene = problem.scene
    obj = scene.object(target)
    s = candidate.suggestions[op]
    point, vector = np.asarray(s.surface_point, dtype=np.float64), np.asarray(s.vector, dtype=np.float64)
    mm = UNITS[scene.unit] / UNITS["mm"]
    nearest = _nearest_other(problem, obj.name, point)  # what most likely blocked the effector
    moves = [_moved(obj, point, share, nearest) for share in SHIFTS]
    normal = _face_normal(obj.box, point)
    tilts = [_tilted(vector, _open_direction(scene.up, fractions, vector, op), deg, normal) for deg in TILTS_DEG]
    up = scene_normals(scene.up)[0]
    tilts_up = [_tilted(vector, up, deg, normal) for deg in TILTS_DEG]
    low, high = stroke_limits_mm
    used = float(getattr(result, "stroke_mm", 0.0) or 0.0)
    rank = candidate.rank

    def v(new_point=None, tilt=None, stroke=None) -> Variant | None:
        p_new, d_mm, p_dir = point, 0.0, None
        if new_point is not None:
            if new_point[0] is None:
                return None
            p_new, shift = new_point
            d_mm, p_dir = float(np.linalg.norm(shift)) * mm, direction_name(shift, scene.up)
        vec, t_deg, t_dir = vector, 0.0, None
        if tilt is not None:
            if tilt[0] is None:
                return None
            vec, t_deg, t_dir = tilt[0], tilt[1], direction_name(tilt[2], scene.up)
        if stroke is not None:
            stroke = float(np.clip(stroke, low, high))
        return Variant(p_new, vec, Adaptation(rank, d_mm, p_dir, t_deg, t_dir, stroke))

    if result.stage == "rejected":
        centres = ([_face_centre(obj, point, face, scene.up) for face in (None, least_blocked(fractions))]
                   if op == "pull" else [])
        plan = [*(v(new_point=c) for c in centres), v(new_point=moves[0]), v(new_point=moves[1]), v(tilt=tilts[0]),
                v(tilt=tilts[1]), v(new_point=moves[0], tilt=tilts[0])]
    elif "exposed" in result.failures and not ({"still", "dropped"} & set(result.failures)):
        longer = used * LONGER if used else None
        plan = [v(stroke=longer) if longer else None, v(stroke=high), v(tilt=tilts[0], stroke=longer),
                v(tilt=tilts[1]), v(new_point=moves[0])]
    else:
        shorter = used * SHORTER if used else None
        plan = [v(tilt=tilts_up[0]), v(stroke=shorter) if shorter else None, v(new_point=moves[0]),
                v(tilt=tilts_up[1])]
    seen, out = [], []
    for item in plan:
        if item is None:
            continue
        key = (tuple(np.round(item.point, 9)), tuple(np.round(item.vector, 9)), item.adaptation.stroke_mm)
        if key not in seen:
            seen.append(key)
            out.append(item)
    return out


def _face_normal(box, point: np.ndarray) -> np.ndarray:
    """(3,) outward normal of the box face nearest ``point`` (scene frame)."""
    lower, upper = box.center - box.half_size, box.center + box.half_size
    gaps = np.concatenate([point - lower, upper - point])  # distance to each face plane
    nearest = int(np.argmin(gaps))
    normal = np.zeros(3)
    normal[nearest % 3] = -1.0 if nearest < 3 else 1.0
    return normal


def _face_centre(obj, point: np.ndarray, face: str | None, up: str):
    """(point on the mesh, shift) for the centre of ``face`` of the target's box (None: the face
    ``point`` lies on), moved onto the mesh; (None, None) when that is where the point already is."""
    box = obj.box
    normal = _face_normal(box, point) if face is None else scene_normals(up)[FACES.index(face)]
    centre = box.center + normal * box.half_size
    on_mesh = closest_surface_points(centre[None], obj.vertices, obj.faces)[0]
    if np.allclose(on_mesh, point):
        return None, None
    return on_mesh, on_mesh - point


def _moved(obj, point: np.ndarray, share: float, nearest: np.ndarray | None):
    """(point on the mesh, shift) after moving ``point`` across its face away from ``nearest`` (the
    nearest point of another object, or None) by ``share`` of the face's extent; (None, None) when it
    cannot move."""
    box = obj.box
    lower, upper = box.center - box.half_size, box.center + box.half_size
    axis = int(np.flatnonzero(_face_normal(box, point))[0])
    plane = np.ones(3, dtype=bool)
    plane[axis] = False
    away = np.where(plane, point - nearest, 0.0) if nearest is not None else np.zeros(3)
    if np.linalg.norm(away) < 1e-9 * max(float(np.abs(point).max()), 1.0):
        away = np.where(plane, box.center - point, 0.0)  # nothing to flee: toward the face's middle
    if np.linalg.norm(away) == 0.0:
        return None, None
    away = away / np.linalg.norm(away)
    extent = 2.0 * float(np.abs(away) @ box.half_size)
    target = np.clip(point + away * share * extent, lower, upper)
    on_mesh = closest_surface_points(target[None], obj.vertices, obj.faces)[0]
    return on_mesh, on_mesh - point


def _nearest_other(problem, target: str, point: np.ndarray) -> np.ndarray | None:
    """The point of another object's mesh nearest ``point``, or None in a scene of one object."""
    best, best_d = None, np.inf
    for other in problem.scene.objects:
        if other.name == target:
            continue
        q = closest_surface_points(point[None], other.vertices, other.faces)[0]
        d = float(np.linalg.norm(q - point))
        if d < best_d:
            best, best_d = q, d
    return best


def _open_direction(up: str, fractions, vector: np.ndarray, op: str) -> np.ndarray:
    """Where open space is for tilting: the least blocked side (pull: up first, the way things come free)."""
    normals = scene_normals(up)
    if op == "pull":
        return normals[0]
    return normals[FACES.index(least_blocked(fractions, SIDES))]


def _tilted(vector: np.ndarray, toward: np.ndarray, degrees: float, normal: np.ndarray):
    """(vector turned by ``degrees`` toward ``toward``, degrees, the tilt direction), or (None, ...) when
    ``toward`` is parallel to the vector (no plane to tilt in) or the turn would cross the face the
    point lies on (``normal``: a push into the target must stay into it, a pull away stay away)."""
    length = float(np.linalg.norm(vector))
    unit = vector / length
    side = toward - (toward @ unit) * unit
    if np.linalg.norm(side) < 1e-9:
        return None, degrees, toward
    side = side / np.linalg.norm(side)
    angle = np.radians(degrees)
    turned = np.cos(angle) * unit + np.sin(angle) * side
    before, after = float(unit @ normal), float(turned @ normal)
    if abs(before) > 1e-9 and (after * before <= 0 or abs(after) < 1e-3):
        return None, degrees, side
    return length * turned, degrees, side


def pressed_in_vain(target: str, result, force_n: float) -> bool:
    """Whether a trial's ``result`` (sim.verify.TrialResult) pressed on ``target`` with the arm's force
    (at least GIVE_UP_PRESSED x ``force_n``, N) and did not move it, by the rule above."""
    if result.stage != "simulated" or result.peak_contact_n < GIVE_UP_PRESSED * force_n:
        return False
    mm, deg = result.moved.get(target, (0.0, 0.0))
    return mm < GIVE_UP_MM and deg < GIVE_UP_DEG


def give_up(target: str, failed: list, force_n: float) -> str | None:
    """Why adapting ``failed`` (an operation's trials, each with ``.result``) is hopeless: every one pressed
    on the target in vain (:func:`pressed_in_vain`); None when some candidate is worth adapting."""
    if not failed or not all(pressed_in_vain(target, t.result, force_n) for t in failed):
        return None
    n = len(failed)
    return (f"gave up adapting: {'each of the' if n > 1 else 'the'} {n} candidate{'s' if n > 1 else ''} pressed "
            f"{target} with the arm's {force_n:g} N and moved it less than {GIVE_UP_MM:g} mm and {GIVE_UP_DEG:g} deg")
