"""The goal check: are the target's goal faces exposed, did the still objects stay, did anything fall.

A face of the target is the face of its box *as written in the scene file*,
carried by the target's current pose (so a tilted book's left face tilts with
it); a target turned or tilted in the file has its oriented box
(:mod:`analogy.oriented`), whose face of a name is the one whose outward
normal is closest to that direction of the scene frame. It counts as exposed when at least ``CheckParams.fraction`` of an
``grid x grid`` sample of its area is clear of every other object for
``clearance_mm`` along its outward normal: one ray per sample, cast with
pybullet's rayTestBatch against the scene's other objects and, while an
effector holds, the effector (a face under the cup or on the blade is not free);
the target is in its own collision group and never blocks. Rays are cast both
ways along each segment, because Bullet does not report a ray that starts
inside a convex shape.

:func:`fallen` says what fell after release: the target or any dynamic object
whose lowest point sank more than the fall tolerance or that tipped over
(``CheckParams.fall_*``), or a ``still`` object that moved (``still_mm`` /
``still_deg``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from analogy.constants import TOL
from analogy.frames import FACE_INDEX, scene_normals
from analogy.mesh import face_grid

from . import geometry
from ._bullet import p
from .params import M_PER_MM, CheckParams
from .world import GROUP_EFFECTOR, SCENE_MASK, World

#: Rays start this far inside the target's face (m), so a neighbour touching the
#: face (or pressed a little into it) is crossed by the ray, not started in
#: (``TOL.gen_goal_inside_mm``, the generator's, in metres).
RAY_START_INSIDE_M = TOL.gen_goal_inside_mm * M_PER_MM

#: Reported numbers are rounded: positions to 1e-6 scene units, quaternions to
#: 1e-9, millimetres and degrees to 1e-4, fractions to 1e-6 (stable text, same bytes).
POSITION_DIGITS, QUATERNION_DIGITS, MEASURE_DIGITS, FRACTION_DIGITS = 6, 9, 4, 6


def _round(value: float, digits: int) -> float:
    return float(round(float(value), digits)) + 0.0  # + 0.0 turns -0.0 into 0.0


@dataclass(frozen=True)
class Measures:
    """What the goal check saw at one moment.

    exposed      face -> clear fraction (0..1) of the task's expose faces, task order
    moved        object -> (mm, degrees) its box centre moved / it turned since the file
    final_poses  object -> (position (3,), quaternion (x, y, z, w)): v' = R(q) v + position,
                 v as written in the scene file, scene units and scene frame
    failures     which conditions failed: subset of ("exposed", "still")
    """

    success: bool
    reason: str
    exposed: dict
    moved: dict
    final_poses: dict
    failures: tuple = ()

    def to_dict(self) -> dict:
        """Plain JSON-ready dict: success, reason, exposed, moved (object -> {"mm", "deg"}), final_poses."""
        return {
            "success": self.success,
            "reason": self.reason,
            "exposed": dict(self.exposed),
            "moved": {k: {"mm": v[0], "deg": v[1]} for k, v in self.moved.items()},
            "final_poses": {
                k: {"position": list(pos), "quaternion": list(q)} for k, (pos, q) in self.final_poses.items()
            },
        }


def face_rays(world: World, face: str, grid: int, clearance_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) start and (n, 3) end points (m, world) of the rays sampling one target face."""
    body = world.target
    normal = scene_normals(world.scene.up)[FACE_INDEX[face]]
    axis = int(np.flatnonzero(normal)[0])
    sign = int(normal[axis])
    box = world.box(body)
    if box.aligned:
        points = face_grid(body.lower, body.upper, axis, sign, grid)  # scene units, file pose
        half = body.half_size
    else:  # the face of the oriented box, its grid turned into the file's frame
        points = box.to_scene(face_grid(box.local.lower, box.local.upper, axis, sign, grid))
        normal = box.axes @ normal.astype(np.float64)
        half = box.half_size
    rotation, t = world.pose(body)
    points_m = (points @ rotation.T + t) * world.scale
    normal_now = rotation @ normal.astype(np.float64)
    thickness_m = 2.0 * half[axis] * world.scale
    inside = min(RAY_START_INSIDE_M, 0.25 * thickness_m)
    return points_m - inside * normal_now, points_m + clearance_m * normal_now


#: pybullet's rayTestBatch takes at most this many rays per call.
RAY_BATCH = 16384


#: Shifts tested per ray batch by goal_travel_m: it stops at the first batch that reaches the goal.
TRAVEL_CHUNK = 5


def _ray_hits(world: World, starts: np.ndarray, ends: np.ndarray, mask: int = SCENE_MASK) -> list:
    """pybullet's rayTestBatch results for the segments from each start to its end (m, world),
    cast in batches of at most RAY_BATCH against the objects in ``mask``."""
    hits = []
    for lo in range(0, len(starts), RAY_BATCH):
        hits += p.rayTestBatch(np.asarray(starts[lo:lo + RAY_BATCH]).tolist(), np.asarray(ends[lo:lo + RAY_BATCH]).tolist(),
                               collisionFilterMask=mask, physicsClientId=world.client)
    return hits


def any_hit(world: World, starts: np.ndarray, ends: np.ndarray, mask: int = SCENE_MASK) -> np.ndarray:
    """(n,) bool: the segment from each start to its end (m, world) crosses an object in ``mask``,
    cast both ways (a ray that starts inside a convex shape is not reported by Bullet)."""
    hits = _ray_hits(world, np.concatenate([starts, ends]), np.concatenate([ends, starts]), mask)
    return np.array([h[0] >= 0 for h in hits], dtype=bool).reshape(2, -1).any(axis=0)


def face_samples(world: World, face: str, check: CheckParams, effectors: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """The exposure check's samples of one target face: (n, 3) points on the face (m, world)
    and (n,) bool, True where the sample is clear for ``check.clearance_mm``.

    effectors: an effector in the world (fingertip, blade, the cup's stand-in) blocks too.
    """
    start, end = face_rays(world, face, check.grid, check.clearance_mm * M_PER_MM)
    mask = SCENE_MASK | GROUP_EFFECTOR if effectors else SCENE_MASK
    return start, ~any_hit(world, start, end, mask)


def exposed_fraction(world: World, face: str, check: CheckParams, effectors: bool = False) -> float:
    """Fraction (0..1) of a target face that is clear for ``check.clearance_mm``.

    effectors: an effector in the world (fingertip, blade, the cup's stand-in) blocks too.
    """
    _, free = face_samples(world, face, check, effectors)
    return float(1.0 - (~free).mean())


def goal_travel_m(world: World, check: CheckParams, direction, longest_m: float, step_m: float,
                  riders: tuple = ()) -> float | None:
    """The shortest travel (m, a multiple of ``step_m`` up to ``longest_m``) along ``direction``
    (unit, world) after which the target's goal faces would be exposed if the target moved rigidly
    that far from where it is now and nothing else moved but ``riders`` (Bodies moved along with it,
    :meth:`World.riders`: the box on top of a lifted one keeps covering its top); None when no such
    travel does it.

    A geometric estimate (the automatic stroke, sim.actions.goal_travel_mm; the order candidates
    are tried in): the goal check's rays, shifted, against the other objects (effectors absent), and
    unshifted against the riders, which keep their place on the target.
    """
    masks = carried_masks(world, riders)
    others, carried = masks if masks is not None else (SCENE_MASK, 0)
    shifts = np.arange(1, int(np.floor(longest_m / step_m + 1e-9)) + 1) * step_m
    direction = np.asarray(direction, dtype=np.float64)
    rays = [face_rays(world, face, check.grid, check.clearance_mm * M_PER_MM) for face in world.task.expose]
    on_riders = [any_hit(world, start, end, carried) if carried else np.zeros(len(start), dtype=bool)
                 for start, end in rays]
    for lo in range(0, len(shifts), TRAVEL_CHUNK):
        chunk = shifts[lo:lo + TRAVEL_CHUNK]
        offsets = chunk[:, None, None] * direction[None, None, :]
        ok = None
        for (start, end), covered in zip(rays, on_riders):
            blocked = any_hit(world, (start[None] + offsets).reshape(-1, 3), (end[None] + offsets).reshape(-1, 3), others)
            blocked = blocked.reshape(len(chunk), -1) | covered[None, :]
            face_ok = 1.0 - blocked.mean(axis=1) >= check.fraction
            ok = face_ok if ok is None else (ok & face_ok) if world.task.expose_mode == "all" else (ok | face_ok)
        found = np.flatnonzero(ok)
        if len(found):
            return float(chunk[found[0]])
    return None


def carried_masks(world: World, riders) -> tuple[int, int] | None:
    """(collision mask of what the goal check's rays see but ``riders``, mask of the riders alone), or None
    when ``riders`` is empty or a rider shares its collision group with another object (beyond 29 objects
    the groups repeat, :func:`sim.world.object_group`), so no mask tells them apart."""
    bits = 0
    for body in riders:
        bits |= body.group
    if not bits or any(b.group & bits for b in world.bodies if b is not world.target and b not in riders):
        return None
    return SCENE_MASK & ~bits, bits


def clear_travel_m(world: World, direction, longest_m: float, inset_m: float, riders: tuple = ()) -> float:
    """How far (m, up to ``longest_m``) the target can move rigidly along ``direction`` (unit, world)
    before it meets another object: rays from its mesh vertices and a 4 x 4 grid on each face of
    its box, all moved ``inset_m`` inside each face plane of the box (to its middle where it is
    thinner), so a neighbour it only touches beside the path does not count. A ray that starts
    behind its surface along ``direction`` is measured from where the surface is. ``riders``
    (:meth:`World.riders`) move along with it: they block nothing, and the rays of each of them
    count as the target's (a box stacked on a lifted one meets the shelf above first)."""
    masks = carried_masks(world, riders)
    if masks is None:
        riders, mask = (), SCENE_MASK
    else:
        mask = masks[0]
    return min(_clear_travel_of(world, body, direction, longest_m, inset_m, mask) for body in (world.target, *riders))


def _clear_travel_of(world: World, body, direction, longest_m: float, inset_m: float, mask: int) -> float:
    """:func:`clear_travel_m` of one moving body against the objects in ``mask``."""
    rotation, t = world.pose(body)
    box = world.box(body)
    lower, upper = box.local.lower, box.local.upper
    grid = np.concatenate([face_grid(lower, upper, axis, sign, 4) for axis in range(3) for sign in (-1, 1)])
    inset = np.minimum(inset_m / world.scale, 0.5 * (upper - lower))  # scene units
    surface = np.concatenate([box.to_local(body.obj.vertices), grid])
    to_world = box.axes.T @ rotation.T * world.scale  # local (scene units) -> world (m), rows
    inside_m = np.clip(surface, lower + inset, upper - inset) @ to_world + t * world.scale
    direction = np.asarray(direction, dtype=np.float64)
    behind_m = np.maximum(0.0, (surface @ to_world + t * world.scale - inside_m) @ direction)
    lead_m = RAY_START_INSIDE_M + behind_m
    starts = inside_m - RAY_START_INSIDE_M * direction[None]
    length_m = longest_m + lead_m
    ends = starts + length_m[:, None] * direction[None]
    hits = _ray_hits(world, starts, ends, mask)
    clear = [h[2] * length - lead for h, length, lead in zip(hits, length_m, lead_m) if h[0] >= 0]
    return float(min(max(0.0, min(clear, default=longest_m)), longest_m))


def final_poses(world: World) -> dict:
    """object -> (position, quaternion) rounded, scene units and frame (see Measures)."""
    poses = {}
    for body in world.bodies:
        rotation, t = world.pose(body)
        q = geometry.quaternion_from_matrix(rotation)
        poses[body.name] = (
            tuple(_round(x, POSITION_DIGITS) for x in t),
            tuple(_round(x, QUATERNION_DIGITS) for x in q),
        )
    return poses


def measure(world: World, check: CheckParams, effectors: bool = False) -> Measures:
    """Run the goal check on the world as it is now (effectors: they block the faces too)."""
    task = world.task
    exposed = {face: _round(exposed_fraction(world, face, check, effectors), FRACTION_DIGITS) for face in task.expose}
    moved = {}
    for body in world.bodies:
        mm, deg = world.moved(body)
        moved[body.name] = (_round(mm, MEASURE_DIGITS), _round(deg, MEASURE_DIGITS))
    failures, parts = [], []
    ok_faces = {f: v >= check.fraction for f, v in exposed.items()}
    fraction = f"{check.fraction:.2f}"
    if task.expose_mode == "all":
        exposure_ok = all(ok_faces.values())
        bad = [f"{f} exposed {v:.2f} < {fraction}" for f, v in exposed.items() if not ok_faces[f]]
        if not exposure_ok:
            parts.append(", ".join(bad))
    else:
        exposure_ok = any(ok_faces.values())
        if not exposure_ok:
            listed = ", ".join(f"{f} {v:.2f}" for f, v in exposed.items())
            parts.append(f"no face exposed: {listed} < {fraction}")
    if not exposure_ok:
        failures.append("exposed")
    for name in task.still:
        mm, deg = moved[name]
        if mm >= check.still_mm or deg >= check.still_deg:
            parts.append(f"{name} moved {mm:.1f} mm / {deg:.1f} deg (limit {check.still_mm:g} mm / {check.still_deg:g} deg)")
            if "still" not in failures:
                failures.append("still")
    success = not failures
    if success:
        shown = ", ".join(f"{f} exposed {v:.2f} >= {fraction}" for f, v in exposed.items() if ok_faces[f])
        reason = f"goal reached: {shown}"
    else:
        reason = "; ".join(parts)
    return Measures(success, reason, exposed, moved, final_poses(world), tuple(failures))


def fall_tolerance_mm(world: World, body, check: CheckParams) -> float:
    """How far (mm) the lowest point of ``body`` may sink: see CheckParams.fall_*."""
    heights = body.obj.vertices @ world.up
    height_mm = float(heights.max() - heights.min()) * world.scale / M_PER_MM
    floor_mm = min(check.fall_drop_mm, check.fall_scene_fraction * world.diagonal_m / M_PER_MM)
    return max(floor_mm, check.fall_height_fraction * height_mm)


def fallen(world: World, check: CheckParams) -> tuple[str, ...]:
    """What fell, one reason per object, file order: empty when nothing did.

    Every dynamic object: its lowest point may not be more than
    :func:`fall_tolerance_mm` below where the file has it, and it may not have
    tilted more than ``fall_tilt_deg`` (the angle between its up direction now and
    in the file); a [task] still object may not have moved ``still_mm`` or turned
    ``still_deg``.
    """
    reasons = []
    still = set(world.task.still)
    for body in world.bodies:
        if body.static:
            continue
        role = "the target " + body.name if body is world.target else body.name
        if body.name in still:
            mm, deg = world.moved(body)
            if mm >= check.still_mm or deg >= check.still_deg:
                reasons.append(f"{role} moved {mm:.1f} mm / {deg:.1f} deg (still: limit {check.still_mm:g} mm / {check.still_deg:g} deg)")
            continue
        drop_mm = (world.lowest_in_file(body) - world.lowest(body)) * world.scale / M_PER_MM
        rotation, _ = world.pose(body)
        tilt = float(np.degrees(np.arccos(np.clip(float(world.up @ rotation @ world.up), -1.0, 1.0))))
        limit = fall_tolerance_mm(world, body, check)
        if drop_mm > limit:
            reasons.append(f"{role} fell: its lowest point dropped {drop_mm:.1f} mm (limit {limit:.1f} mm)")
        elif tilt > check.fall_tilt_deg:
            reasons.append(f"{role} tipped over: tilted {tilt:.0f} deg (limit {check.fall_tilt_deg:g} deg)")
    return tuple(reasons)
