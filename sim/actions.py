"""The three robot actions, each a bounded motion with a force limit.

- push:    a rigid spherical fingertip touches the surface at the point
           (centre one radius out along the surface normal), backs off
           ``gap_mm`` against the vector and is driven along it by gap +
           stroke. It can only push: a vector that does not point into the
           target there is refused.
- pull:    a point-to-point attachment (suction or pinch) is made at the
           target's surface point nearest the given point and its anchor is
           driven along the vector by the stroke.
- spatula: a thin blade (``blade_thickness_mm``) with a bevelled leading
           edge lies flat (its normal as close to up as the vector allows)
           with its edge ``gap_mm`` before the point and its underside
           ``blade_sink_mm`` below it, is driven along the vector by gap +
           stroke (under or behind the target) and then lifted ``lift_mm``
           along up. It does not collide with the objects its underside
           starts in (the surface it slides on), as a blade pressed onto a
           surface slides along it; so its edge gets under the target's edge
           instead of butting against it.

Fingertip and blade are dynamic bodies held by a fixed constraint to a moving
world pivot; the pull anchor is a point-to-point constraint. Every drive has
``force_n`` as its force limit, so an effector stops where the scene resists
more, instead of pushing through it. Speeds, times and sizes are
:class:`~sim.params.ActionParams`.

:func:`plan` checks a suggestion before anything moves and returns a reason
when it cannot be carried out: the point lies inside another object, the
effector's start pose overlaps an object, or the way to it (``approach_mm``
behind the start, against the vector) goes through a static object.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analogy.examples import OPERATIONS
from analogy.errors import BadValueError

from . import geometry
from ._bullet import p
from .params import ActionParams
from .world import GROUP_EFFECTOR, MASK_ALL, World

#: Blade width when automatic: this fraction of the target's extent across the vector, clamped (mm).
BLADE_WIDTH_FRACTION, BLADE_WIDTH_MIN_MM, BLADE_WIDTH_MAX_MM = 0.8, 10.0, 120.0
#: Automatic blade length: the stroke plus this (mm), so the blade never ends inside the gap.
BLADE_EXTRA_LENGTH_MM = 40.0


@dataclass(frozen=True)
class Plan:
    """A checked action, ready to run. Positions in metres, world (= scene axes).

    direction   (3,) unit vector of the motion
    stroke_mm   stroke past the point
    start       (3,) effector body position at the start (pull: the attachment point)
    orientation (4,) effector body quaternion (identity for push and pull)
    waypoints   tuple of (3,) pivot positions the drive moves through, in order
    shape       ("sphere", radius_m) | ("blade", (k, 3) local hull vertices) | ("attach", None)
    slides_on   uids of the objects the blade slides on (no collision with it)
    """

    op: str
    direction: np.ndarray
    stroke_mm: float
    start: np.ndarray
    orientation: np.ndarray
    waypoints: tuple
    shape: tuple
    slides_on: tuple = ()


@dataclass
class Effector:
    """The bodies and constraint of a running action (ids in the world's client)."""

    body: int | None
    constraint: int
    orientation: np.ndarray


def check_suggestion(op, point, vector) -> tuple[str, np.ndarray, np.ndarray]:
    """Validate the types of a suggestion: BadValueError for an unknown op or malformed arrays."""
    if op not in OPERATIONS:
        raise BadValueError(f"unknown operation {op!r}; operations are {', '.join(OPERATIONS)}")
    arrays = []
    for name, value in (("point", point), ("vector", vector)):
        try:
            array = np.asarray(value, dtype=np.float64).reshape(3)
        except (TypeError, ValueError):
            raise BadValueError(f"the {name} must be 3 numbers (x, y, z), got {value!r}") from None
        arrays.append(array)
    return op, arrays[0], arrays[1]


def plan(world: World, op: str, point: np.ndarray, vector: np.ndarray, params: ActionParams) -> Plan | str:
    """A Plan for the suggestion, or a reason (str) why it cannot be carried out.

    point, vector : (3,) scene units, scene frame (vector of any non-zero length).
    The world must be reset (untouched) before this is called.
    """
    if not (np.all(np.isfinite(point)) and np.all(np.isfinite(vector))):
        return "the point or vector is not finite"
    norm = float(np.linalg.norm(vector))
    if norm <= 1e-12:
        return "the vector is zero: no direction to act in"
    direction = vector / norm
    target = world.target
    mm = world.scale * 1e3  # mm per scene unit
    inside = _inside_other(world, point, params.overlap_mm / mm)
    if inside:
        return inside
    extent_mm = geometry.support_extent(target.half_size, direction) * mm
    stroke_mm = params.stroke_for(extent_mm, op)
    if op == "push":
        return _plan_push(world, point, direction, stroke_mm, params)
    if op == "pull":
        return _plan_pull(world, point, direction, stroke_mm, params)
    return _plan_spatula(world, point, direction, stroke_mm, params)


def _inside_other(world: World, point: np.ndarray, tolerance: float) -> str | None:
    """Reason if ``point`` (scene units) lies deeper than ``tolerance`` inside a non-target object."""
    for body in world.bodies:
        if body is world.target:
            continue
        if not np.all((point >= body.lower - tolerance) & (point <= body.upper + tolerance)):
            continue
        depth = geometry.inside_depth(point, body.obj.triangles)
        if depth > tolerance:
            return f"the point {_fmt(point)} lies {depth * world.scale * 1e3:.1f} mm inside {body.name}"
    return None


def _fmt(v) -> str:
    return "(" + ", ".join(f"{x:.6g}" for x in v) + ")"


def _plan_push(world, point, direction, stroke_mm, params: ActionParams) -> Plan | str:
    """The fingertip touches the surface at the point (its centre one radius out along the
    surface normal there), backs off ``gap_mm`` against the vector, and is driven by gap + stroke.
    """
    radius = params.fingertip_radius_mm * 1e-3
    gap = params.gap_mm * 1e-3
    target = world.target
    nearest, _distance, normal = _surface_point(point, target.obj.triangles)
    rotation, t = world.pose(target)
    outward = rotation @ normal
    if float(outward @ direction) >= -1e-6:
        return (
            f"the push vector {_fmt(direction)} does not point into {target.name} at {_fmt(point)} "
            f"(outward normal {_fmt(np.round(outward, 3))}): a fingertip can only push"
        )
    contact = (rotation @ nearest + t) * world.scale
    start = contact + outward * radius - direction * gap
    end = start + direction * (gap + stroke_mm * 1e-3)
    shape = ("sphere", radius)
    identity = np.array([0.0, 0.0, 0.0, 1.0])
    reason, _ = _reachable(world, shape, start, identity, direction, params, "fingertip")
    if reason:
        return reason
    return Plan("push", direction, stroke_mm, start, identity, (end,), shape)


def _plan_pull(world, point, direction, stroke_mm, params: ActionParams) -> Plan | str:
    target = world.target
    triangles = target.obj.triangles
    nearest, distance, normal = _surface_point(point, triangles)
    distance_mm = distance * world.scale * 1e3
    if distance_mm > params.attach_mm:
        return f"the pull point {_fmt(point)} is {distance_mm:.1f} mm from {target.name}'s surface (limit {params.attach_mm:g} mm)"
    rotation, t = world.pose(target)
    attach = (rotation @ nearest + t) * world.scale  # where that surface point is after settling
    outward = rotation @ normal
    # The gripper (a fingertip-sized suction cup or finger) must get to the surface point:
    # it comes in along the surface normal, like the fingertip of a push.
    radius = params.fingertip_radius_mm * 1e-3
    probe = attach + outward * (radius + params.gap_mm * 1e-3)
    identity = np.array([0.0, 0.0, 0.0, 1.0])
    reason, _ = _reachable(world, ("sphere", radius), probe, identity, -outward, params, "gripper")
    if reason:
        return reason + " (a pull needs a gripper on the point)"
    end = attach + direction * stroke_mm * 1e-3
    return Plan("pull", direction, stroke_mm, attach, identity, (end,), ("attach", None))


def _surface_point(point, triangles) -> tuple[np.ndarray, float, np.ndarray]:
    """Nearest surface point (3,), its distance, and the outward unit normal there (file frame)."""
    tri = np.asarray(triangles, dtype=np.float64)
    nearest, distance, i = geometry.closest_surface_point(point, tri)
    normal = np.cross(tri[i, 1] - tri[i, 0], tri[i, 2] - tri[i, 0])
    normal /= np.linalg.norm(normal)
    size = float(np.linalg.norm(tri.reshape(-1, 3).max(axis=0) - tri.reshape(-1, 3).min(axis=0)))
    if geometry.winding_numbers(nearest + normal * 1e-3 * size, tri)[0] > 0.5:
        normal = -normal  # faces wound the other way: outward is the other side
    return nearest, distance, normal


def blade_vertices(length_m: float, width_m: float, params: ActionParams) -> np.ndarray:
    """(10, 3) blade corners in its local frame (m): x forward, y up from the flat underside, z across.

    The origin is the middle of the leading edge on the underside; the top
    slopes from ``blade_edge_mm`` at the edge to ``blade_thickness_mm`` over
    ``bevel_mm``.
    """
    t, e = params.blade_thickness_mm * 1e-3, params.blade_edge_mm * 1e-3
    b = min(params.bevel_mm * 1e-3, length_m)
    w = width_m / 2.0
    corners = [(0.0, 0.0), (-length_m, 0.0), (-length_m, t), (-b, t), (0.0, e)]
    return np.array([(x, y, z) for x, y in corners for z in (-w, w)], dtype=np.float64)


def _plan_spatula(world, point, direction, stroke_mm, params: ActionParams) -> Plan | str:
    frame = geometry.frame_from_direction(direction, world.up)  # columns: forward, normal, across
    across_mm = geometry.support_extent(world.target.half_size, frame[:, 2]) * world.scale * 1e3
    width_mm = params.blade_width_mm or min(max(BLADE_WIDTH_FRACTION * across_mm, BLADE_WIDTH_MIN_MM), BLADE_WIDTH_MAX_MM)
    length_mm = params.blade_length_mm or stroke_mm + BLADE_EXTRA_LENGTH_MM
    local = blade_vertices(length_mm * 1e-3, width_mm * 1e-3, params)
    centre = local.mean(axis=0)
    hull_local = local - centre  # body frame: the blade's vertex centroid, axes = frame
    gap = params.gap_mm * 1e-3
    tip = point * world.scale - direction * gap - frame[:, 1] * params.blade_sink_mm * 1e-3
    start = tip + frame @ centre
    orientation = geometry.quaternion_from_matrix(frame)
    stroke_end = start + direction * (gap + stroke_mm * 1e-3)
    lifted = stroke_end + world.up * params.lift_mm * 1e-3
    shape = ("blade", hull_local)
    sink = (params.blade_sink_mm * 1e-3, frame[:, 1])
    reason, slides_on = _reachable(world, shape, start, orientation, direction, params, "blade", sink)
    if reason:
        return reason
    return Plan("spatula", direction, stroke_mm, start, orientation, (stroke_end, lifted), shape, slides_on)


def _make_body(world: World, shape: tuple, position, orientation, params: ActionParams, mask: int = MASK_ALL) -> int:
    c = world.client
    kind, data = shape
    if kind == "sphere":
        col = p.createCollisionShape(p.GEOM_SPHERE, radius=data, physicsClientId=c)
        friction = params.fingertip_friction
        margin = None
    else:
        margin = world.physics.margin_mm * 1e-3  # grows the blade by 0.1 mm: harmless
        col = p.createCollisionShape(p.GEOM_MESH, vertices=np.asarray(data).tolist(), physicsClientId=c)
        friction = params.blade_friction
    uid = p.createMultiBody(
        baseMass=params.effector_mass_kg,
        baseCollisionShapeIndex=col,
        basePosition=np.asarray(position).tolist(),
        baseOrientation=np.asarray(orientation).tolist(),
        physicsClientId=c,
    )
    kwargs = {} if margin is None else {"collisionMargin": margin}
    p.changeDynamics(
        uid,
        -1,
        lateralFriction=math.sqrt(friction),
        activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING,
        physicsClientId=c,
        **kwargs,
    )
    p.setCollisionFilterGroupMask(uid, -1, GROUP_EFFECTOR, mask, physicsClientId=c)
    return uid


def _reachable(world, shape, start, orientation, direction, params: ActionParams, what: str, sink=None):
    """(reason or None, slides_on): can the effector start at ``start`` and did it get there?

    The effector at its start may not overlap any object by more than
    ``overlap_mm``, except objects it slides on, which are returned: with
    ``sink`` = (depth m, normal (3,)), an object (not the target) that the
    effector is in by at most depth + overlap_mm and leaves when raised by that
    along normal. On the way in (``approach_mm`` back against the vector) it
    may not go into a static object other than those.
    """
    c = world.client
    tolerance = params.overlap_mm * 1e-3
    uid = _make_body(world, shape, start, orientation, params)
    quaternion = np.asarray(orientation).tolist()
    try:
        slides_on = []
        for body in world.bodies:
            depth = world.penetration(uid, body.uid)
            if body is world.target and depth > tolerance:
                return f"the {what} would start {depth * 1e3:.1f} mm inside the target: the vector does not point into it here", ()
            if body is not world.target and sink is not None and 0.0 < depth <= sink[0] + tolerance:
                raised = start + sink[1] * (sink[0] + tolerance)
                p.resetBasePositionAndOrientation(uid, raised.tolist(), quaternion, physicsClientId=c)
                above = world.penetration(uid, body.uid)
                p.resetBasePositionAndOrientation(uid, np.asarray(start).tolist(), quaternion, physicsClientId=c)
                if above <= tolerance:  # it is under the blade: a surface to slide on
                    slides_on.append(body.uid)
                    continue
            if depth > tolerance:
                role = ("static " if body.static else "") + body.name
                return f"the {what}'s start position overlaps {role} by {depth * 1e3:.1f} mm", ()
        statics = [b for b in world.bodies if b.static and b.uid not in slides_on]
        step = _sweep_step(shape)
        approach = params.approach_mm * 1e-3
        n = int(math.ceil(approach / step)) if approach > 0 else 0
        for k in range(1, n + 1):
            back = min(k * step, approach)
            pose = (start - direction * back).tolist()
            p.resetBasePositionAndOrientation(uid, pose, quaternion, physicsClientId=c)
            for body in statics:
                depth = world.penetration(uid, body.uid)
                if depth > tolerance:
                    return (
                        f"the {what} cannot reach the point: {back * 1e3:.0f} mm before its start "
                        f"(approach {params.approach_mm:g} mm against the vector) it goes {depth * 1e3:.1f} mm "
                        f"into static {body.name}"
                    ), ()
        return None, tuple(slides_on)
    finally:
        p.removeBody(uid, physicsClientId=c)


def _sweep_step(shape) -> float:
    kind, data = shape
    if kind == "sphere":
        return max(data, 1e-4)
    return 2e-3


def attach(world: World, plan_: Plan, params: ActionParams) -> Effector:
    """Create the effector of a plan (body + constraint) in the world, at its start."""
    c = world.client
    if plan_.op == "pull":
        target = world.target
        position, quaternion = p.getBasePositionAndOrientation(target.uid, physicsClientId=c)
        rotation = geometry.matrix_from_quaternion(quaternion)
        local = rotation.T @ (plan_.start - np.asarray(position))
        cid = p.createConstraint(
            target.uid, -1, -1, -1, p.JOINT_POINT2POINT, [0, 0, 0], local.tolist(), plan_.start.tolist(), physicsClientId=c
        )
        p.changeConstraint(cid, plan_.start.tolist(), maxForce=params.force_n, physicsClientId=c)
        return Effector(None, cid, plan_.orientation)
    # The blade ignores what it slides on through its collision mask, not through pair
    # filters: pybullet keeps pair filters after a body is removed, and they change later trials.
    mask = MASK_ALL
    for other in plan_.slides_on:
        mask &= ~world.body_of_uid(other).group
    uid = _make_body(world, plan_.shape, plan_.start, plan_.orientation, params, mask)
    cid = p.createConstraint(
        uid,
        -1,
        -1,
        -1,
        p.JOINT_FIXED,
        [0, 0, 0],
        [0, 0, 0],
        plan_.start.tolist(),
        childFrameOrientation=plan_.orientation.tolist(),
        physicsClientId=c,
    )
    p.changeConstraint(cid, plan_.start.tolist(), plan_.orientation.tolist(), maxForce=params.force_n, physicsClientId=c)
    return Effector(uid, cid, plan_.orientation)


def drive(world: World, effector: Effector, plan_: Plan, params: ActionParams, on_step=None) -> int:
    """Move the effector's pivot through the plan's waypoints at ``speed_mm_s``; returns steps taken.

    on_step : optional callable(), called after every physics step (the viewer records poses); it
              must only read the world
    """
    c = world.client
    dt = world.physics.time_step_s
    per_step = params.speed_mm_s * 1e-3 * dt
    position = np.asarray(plan_.start, dtype=np.float64)
    steps = 0
    for waypoint in plan_.waypoints:
        n = max(1, int(math.ceil(np.linalg.norm(waypoint - position) / per_step)))
        for k in range(1, n + 1):
            pivot = position + (waypoint - position) * (k / n)
            _move(effector, pivot, params, c)
            p.stepSimulation(physicsClientId=c)
            if on_step is not None:
                on_step()
        position = np.asarray(waypoint, dtype=np.float64)
        steps += n
    return steps


def _move(effector: Effector, pivot: np.ndarray, params: ActionParams, client: int) -> None:
    if effector.body is None:
        p.changeConstraint(effector.constraint, pivot.tolist(), maxForce=params.force_n, physicsClientId=client)
    else:
        p.changeConstraint(
            effector.constraint, pivot.tolist(), effector.orientation.tolist(), maxForce=params.force_n, physicsClientId=client
        )


def release(world: World, effector: Effector) -> None:
    """Let go: remove the constraint and the effector body."""
    c = world.client
    p.removeConstraint(effector.constraint, physicsClientId=c)
    if effector.body is not None:
        p.removeBody(effector.body, physicsClientId=c)
