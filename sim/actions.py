"""The three robot actions, each a bounded motion of an impedance-controlled, force-limited drive.

- push:    a spherical fingertip touches the surface at the point (centre one
           radius out along the surface normal), backs off ``gap_mm`` against
           the vector and is driven along it by gap + stroke. It can only push:
           a vector that does not point into the target there is refused.
- pull:    a suction cup: the largest of ``cup_diameters_mm`` that lies flat on
           the target's mesh at the surface point nearest the given point (every
           sample of its disc within ``cup_conformance_mm`` of its plane, ray
           tests on the mesh) and can get there along the surface normal is put
           on it; no cup fits: the plan is refused before anything moves.
- spatula: a thin blade (``blade_thickness_mm``) with a bevelled leading edge
           lies flat (its normal as close to up as the vector allows) with its
           edge ``gap_mm`` before the point and its underside ``blade_sink_mm``
           below it, is driven along the vector by gap + stroke and then lifted
           ``lift_mm`` along up. It does not collide with the objects its
           underside starts in (the surface it slides on).

Every effector is an impedance-controlled drive with an explicit force, so the
force is known exactly and the *length* of its vector is what is limited
(pybullet's constraint ``maxForce`` bounds each row on its own, so a limit on the
force's length must be enforced by the code that drives the effector). Each step, with the set point x_s and its
velocity v_s (a trapezoidal speed profile, ``speed_mm_s`` / ``accel_mm_s2``)::

    F = K (x_s - x) + D (v_s - v),  clipped to |F| <= force_n

- fingertip and blade are dynamic bodies (``effector_mass_kg``, their weight
  compensated: the arm carries it) that get F at their centre of mass, plus an
  attitude-holding torque tau = -K_r theta - D_r omega (world frame);
- the cup is no body and no constraint: it is the compliant link between the arm and the
  *target*. F is applied to the target at the cup point, the bellows' axial spring
  (:class:`~sim.params.CupLimits`) between the wrist, which tracks the stroke, and the
  target; the torque is what the bellows
  transmits: its bending spring while the target tilts within the bellows' range (a fold
  closes at ``CupLimits.tilt_rad``), the wrist's stiffness beyond it (bottomed out), and its
  torsion spring about the cup's axis. So a target that needs no torque (a crate sliding on
  its floor, whose floor pressure shifts to balance the friction's moment) tilts a little and
  is charged next to none, and one that does (a book overhanging a shelf's edge) tilts until
  the bellows bottoms out and the torque goes through the lip. Force and torque are clipped
  to what the lip holds (pull-off and shear combined, peel, twist); when the load exceeds
  that envelope for ``cup_letgo_s`` in a row, the cup lets go; the trial goes on without it
  and the record says when and at what load.

Forces and torques are applied with ``p.WORLD_FRAME``, the force at a world
point: pybullet had LINK_FRAME and WORLD_FRAME swapped for torques on a
multibody's base (bullet3 issue #1949, fixed by PR #3950); our bodies' base
frames are their principal axes, not the world's, so a test pins the
convention (tests/sim/test_effectors.py).

K is the arm's Cartesian stiffness (``arm_stiffness_n_m``; for the cup the bellows' axial
stiffness, the spring between the wrist, which tracks the stroke, and the target) unless the driven mass m (for the cup: the target's
smallest effective mass at the cup point) is too light for a fixed-step explicit
controller, then m (IMPEDANCE_OMEGA_DT / dt)^2; D = 2 sqrt(K m), critically damped.
The same for every rotational spring with the inertia it turns. While |F| is at the limit the set point stalls (does not advance); after
``stall_s`` stalled the drive gives up the rest of the stroke. Every step's
force length is recorded (:class:`Drive`, ``peak_force_n``), with the contact
force the effector puts on the target (pybullet getContactPoints) and, at the step of
the peak force and when a cup lets go, what the force went into: the target's inertia
and weight and the contacts that pushed back (:class:`Resisted`).

:func:`plan` checks a suggestion before anything moves and returns a reason
when it cannot be carried out: the point lies inside another object, the
effector's start pose overlaps an object, the way to it (``approach_mm``
behind the start) goes through a static object, or no suction cup fits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analogy.examples import OPERATIONS
from analogy.errors import BadValueError
from analogy.formatting import vector_text
from analogy.transfer import closest_surface_point

from . import geometry
from ._bullet import p
from .goal import clear_travel_m, goal_travel_m
from .params import M_PER_MM, MM_PER_M, ActionParams, CheckParams, CupLimits
from .world import GRAVITY_M_S2, GROUP_EFFECTOR, MASK_ALL, World

#: Blade width when automatic: this fraction of the target's extent across the vector, clamped (mm).
BLADE_WIDTH_FRACTION, BLADE_WIDTH_MIN_MM, BLADE_WIDTH_MAX_MM = 0.8, 10.0, 120.0
#: Automatic blade length: the stroke plus this (mm), so the blade never ends inside the gap.
BLADE_EXTRA_LENGTH_MM = 40.0
def _vec_text(v) -> str:
    return vector_text(v, ".6g")


#: A push vector must point into the target: its cosine with the outward normal must be below minus
#: this (numerical zero: a vector along the surface does not push).
PUSH_INTO_COS = 1e-6
#: The outward side of a surface point is probed this fraction of the mesh's size off it.
OUTWARD_PROBE = 1e-3
#: Sample points of a cup's disc for the flatness test: rings at these fractions of its
#: radius, with this many points each (and the centre).
CUP_RINGS = ((1.0, 16), (0.5, 8))
#: The stiffest impedance a fixed-step explicit drive holds stable: omega_n dt <= 0.5 (with
#: critical damping the discrete loop's poles stay inside the unit circle, well damped).
IMPEDANCE_OMEGA_DT = 0.5
#: The drive is at its force limit when the demanded force is within this fraction of it.
SATURATED = 0.999


@dataclass(frozen=True)
class Plan:
    """A checked action, ready to run. Positions in metres, world (= scene axes).

    direction   (3,) unit vector of the motion
    stroke_mm   stroke past the point
    start       (3,) effector body position at the start (pull: the attachment point)
    orientation (4,) effector body quaternion (identity for push and pull)
    waypoints   tuple of (3,) pivot positions the drive moves through, in order
    shape       ("sphere", radius_m) | ("blade", (k, 3) local hull vertices) |
                ("cup", (radius_m, height_m))
    slides_on   uids of the objects the blade slides on (no collision with it)
    cup         pull: the CupLimits of the cup used
    normal      pull: (3,) outward surface normal at the cup point (world)
    """

    op: str
    direction: np.ndarray
    stroke_mm: float
    start: np.ndarray
    orientation: np.ndarray
    waypoints: tuple
    shape: tuple
    slides_on: tuple = ()
    cup: CupLimits | None = None
    normal: np.ndarray | None = None


@dataclass(frozen=True)
class Bellows:
    """The rotational springs of a cup's bellows between the held wrist and the target (N m/rad,
    N m s/rad), each capped for a fixed-step explicit drive on the target's inertia (:func:`impedance`).

    bend_k, bend_d     bending spring and damping while the tilt is within ``tilt_rad``
    stop_k, stop_d     beyond it, bottomed out: the wrist's attitude hold
    twist_k, twist_d   torsion about the cup's axis
    tilt_rad           the tilt at which a fold closes (CupLimits.tilt_rad)
    """

    bend_k: float
    bend_d: float
    stop_k: float
    stop_d: float
    twist_k: float
    twist_d: float
    tilt_rad: float


@dataclass
class Effector:
    """A running effector (ids in the world's client).

    body         the fingertip or blade body, None for the cup
    orientation  (4,) quaternion the attitude hold keeps (the effector's; the cup: the target's at
                 the start, which the wrist holding the bellows keeps)
    stiffness, damping            K (N/m) and D (N s/m) of the drive
    rot_stiffness, rot_damping    K_r (N m/rad) and D_r (N m s/rad) of the attitude hold (fingertip, blade)
    cup          CupLimits of the cup (None: not a cup, or it let go)
    bellows      the cup's rotational springs (:class:`Bellows`)
    cup_shape    the cup's shape, ("cup", (radius_m, height_m))
    cup_body     a body standing for the cup in the goal check's rays (only after the drive)
    local_point, local_normal     (3,) the cup point and its outward normal, target body frame
    over_steps   consecutive steps the cup has been asked more than it holds
    tilt_rad     the bellows' tilt in the last step (rad)
    last_velocity  (3,) the target's velocity at the start of the last step (m/s, the cup)
    last_force   (3,) the force the cup transmitted in the last step (N, world)
    """

    body: int | None
    orientation: np.ndarray
    stiffness: float
    damping: float
    rot_stiffness: float
    rot_damping: float
    cup: CupLimits | None = None
    bellows: Bellows | None = None
    cup_shape: tuple | None = None
    cup_body: int | None = None
    local_point: np.ndarray | None = None
    local_normal: np.ndarray | None = None
    over_steps: int = 0
    tilt_rad: float = 0.0
    last_velocity: tuple | None = None
    last_force: tuple | None = None


@dataclass(frozen=True)
class Resisted:
    """What the drive's force went into at one step (N, along the force's direction; positive resists).

    at_s        seconds after the start of the stroke
    force_n     the drive's force (its length)
    inertia_n   the target's mass x its acceleration along the force
    weight_n    the target's weight against the force (its component along -force)
    contacts    ((object, N against the force, N total), ...): the contacts on the target, by
                object, the three that pushed back most (the effector's own left out)
    """

    at_s: float
    force_n: float
    inertia_n: float
    weight_n: float
    contacts: tuple = ()

    def to_dict(self) -> dict:
        """JSON-ready, rounded to 1e-3 N and 1e-6 s."""
        return {"at_s": round(self.at_s, 6), "force_n": round(self.force_n, 3), "inertia_n": round(self.inertia_n, 3) + 0.0,
                "weight_n": round(self.weight_n, 3) + 0.0,
                "contacts": [{"object": n, "against_n": round(a, 3) + 0.0, "force_n": round(f, 3)} for n, a, f in self.contacts]}

    def text(self) -> str:
        """One line: 'the target's inertia 4.1 N, its weight 0.0 N, Floor 14.8 N' (along the force)."""
        def newtons(value: float) -> str:
            return f"{round(value, 1) + 0.0:.1f} N"  # + 0.0: no "-0.0"

        parts = [f"the target's inertia {newtons(self.inertia_n)}", f"its weight {newtons(self.weight_n)}"]
        parts += [f"{name} {newtons(against)}" for name, against, _ in self.contacts]
        return ", ".join(parts)


@dataclass
class Drive:
    """What happened while the effector moved and held.

    steps          physics steps simulated (stroke and hold)
    peak_force_n   largest length of the force the drive applied (N), every step
    peak_contact_n largest length of the contact force of the effector on the target (N;
                   the cup: the force it transmits)
    stalled_s      seconds the drive spent stalled at its force limit
    stopped        True when it gave up the rest of the stroke after ``stall_s`` stalled
    let_go         "" while the cup held to the end, else when, why and at what load it let go
    let_go_s       seconds after the start of the stroke at which the cup let go (None: it held)
    at_peak        what the force went into at the step of peak_force_n (:class:`Resisted`)
    at_let_go      the same at the step the cup let go (None: it held)
    """

    steps: int = 0
    peak_force_n: float = 0.0
    peak_contact_n: float = 0.0
    stalled_s: float = 0.0
    stopped: bool = False
    let_go: str = ""
    let_go_s: float | None = None
    at_peak: Resisted | None = None
    at_let_go: Resisted | None = None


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


def plan(world: World, op: str, point: np.ndarray, vector: np.ndarray, params: ActionParams,
         goal_mm: float | None = None) -> Plan | str:
    """A Plan for the suggestion, or a reason (str) why it cannot be carried out.

    point, vector : (3,) scene units, scene frame (vector of any non-zero length).
    goal_mm       : the stroke the goal asks for (:func:`goal_travel_mm`), None if unknown.
    The world must be reset (untouched) before this is called.
    """
    if not (np.all(np.isfinite(point)) and np.all(np.isfinite(vector))):
        return "the point or vector is not finite"
    norm = float(np.linalg.norm(vector))
    if norm <= 1e-12:
        return "the vector is zero: no direction to act in"
    direction = vector / norm
    target = world.target
    mm = world.scale * MM_PER_M  # mm per scene unit
    inside = _inside_other(world, point, params.overlap_mm / mm)
    if inside:
        return inside
    extent_mm = world.extent_mm(target, direction)
    stroke_mm = params.stroke_for(extent_mm, op, goal_mm)
    if op == "push":
        return _plan_push(world, point, direction, stroke_mm, params)
    if op == "pull":
        return _plan_pull(world, point, direction, stroke_mm, params)
    return _plan_spatula(world, point, direction, stroke_mm, params)


#: Step (mm) of the goal travel search (sim.goal.goal_travel_m).
GOAL_TRAVEL_STEP_MM = 5.0

#: A push whose level part is shorter than this (unit vector) presses rather than slides: no goal travel.
LEVEL_PUSH_MIN = 0.5


#: Clear-travel rays start this far (mm) inside the target's surface, so a neighbour that only
#: touches it beside its path does not count as in the way.
CLEAR_INSET_MM = 2.0


def motion(world: World, op: str, direction: np.ndarray) -> tuple[np.ndarray, float] | None:
    """How the target moves when ``op`` acts along the unit ``direction`` (world): (unit direction of
    its motion, its travel per unit of stroke). A pull carries it along the vector (1); a push slides
    it along the vector's level part (that part's length); None for a spatula (the blade lifts, it
    does not carry) and for a push that presses more than it slides."""
    if op == "pull":
        return direction, 1.0
    if op != "push":
        return None
    level = direction - world.up * float(direction @ world.up)
    scale = float(np.linalg.norm(level))
    return (level / scale, scale) if scale >= LEVEL_PUSH_MIN else None


def goal_travel_mm(world: World, check: CheckParams, op: str, direction: np.ndarray, params: ActionParams) -> float | None:
    """The stroke (mm, along the unit ``direction``, world) after which the target, moved rigidly as
    :func:`motion` says, would have its goal faces exposed before it meets another object
    (sim.goal.goal_travel_m within sim.goal.clear_travel_m, up to stroke_max_mm), the objects it
    carries (:meth:`World.riders`: a box stacked on it) moved along. None when the operation does not
    carry the target (a spatula, a pressing push) or no such travel does it. Geometry only, no
    simulation."""
    moving = motion(world, op, direction)
    if moving is None:
        return None
    along, scale = moving
    riders = world.riders(world.target)
    clear = clear_travel_m(world, along, params.stroke_max_mm * M_PER_MM * scale, CLEAR_INSET_MM * M_PER_MM, riders)
    travel = goal_travel_m(world, check, along, clear, GOAL_TRAVEL_STEP_MM * M_PER_MM, riders)
    return None if travel is None else travel * MM_PER_M / scale


def cup_start_utilisation(plan_: Plan, mass_kg: float, up: np.ndarray, params: ActionParams, resist_n: float = 0.0) -> float:
    """The least the pull's cup must carry as it starts the stroke, as a fraction of what it holds
    (:meth:`CupLimits.load`; over 1 it lets go): the target's weight along the pull (when it lifts)
    plus mass x the stroke's acceleration (``accel_mm_s2``), as a force along the pull's direction
    split into the cup's pull-off and shear. Friction and neighbours only add to it, so a pull
    over 1 fails unless the drive lags behind its set point. Geometry and the target's mass only.

    up : (3,) unit up (world); mass_kg : the target's mass; resist_n : a force (N) against the pull's
    direction to add (the settled contacts' friction, sim.statics.contact_friction_n: an estimate, not
    a bound, since a squeeze may ease once the target moves)
    """
    direction, normal = plan_.direction, plan_.normal
    lift = max(0.0, float(direction @ up)) * GRAVITY_M_S2
    force = (mass_kg * (lift + params.accel_mm_s2 * M_PER_MM) + resist_n) * direction
    tension = float(force @ normal)
    shear = float(np.linalg.norm(force - tension * normal))
    return plan_.cup.load(tension, shear, 0.0, 0.0)[0]


def _inside_other(world: World, point: np.ndarray, tolerance: float) -> str | None:
    """Reason if ``point`` (scene units) lies deeper than ``tolerance`` inside a non-target object."""
    for body in world.bodies:
        if body is world.target:
            continue
        if not np.all((point >= body.lower - tolerance) & (point <= body.upper + tolerance)):
            continue
        depth = geometry.inside_depth(point, body.obj.triangles)
        if depth > tolerance:
            return f"the point {_vec_text(point)} lies {depth * world.scale * MM_PER_M:.1f} mm inside {body.name}"
    return None


def _plan_push(world, point, direction, stroke_mm, params: ActionParams) -> Plan | str:
    """The fingertip touches the surface at the point (its centre one radius out along the
    surface normal there), backs off ``gap_mm`` against the vector, and is driven by gap + stroke.
    """
    radius = params.fingertip_radius_mm * M_PER_MM
    gap = params.gap_mm * M_PER_MM
    target = world.target
    nearest, _distance, normal = _surface_point(point, target.obj.triangles)
    rotation, t = world.pose(target)
    outward = rotation @ normal
    if float(outward @ direction) >= -PUSH_INTO_COS:
        return (
            f"the push vector {_vec_text(direction)} does not point into {target.name} at {_vec_text(point)} "
            f"(outward normal {_vec_text(np.round(outward, 3))}): a fingertip can only push"
        )
    contact = (rotation @ nearest + t) * world.scale
    start = contact + outward * radius - direction * gap
    end = start + direction * (gap + stroke_mm * M_PER_MM)
    shape = ("sphere", radius)
    identity = np.array([0.0, 0.0, 0.0, 1.0])
    reason, _ = _reachable(world, shape, start, identity, direction, params, "fingertip")
    if reason:
        return reason
    return Plan("push", direction, stroke_mm, start, identity, (end,), shape)


def _plan_pull(world, point, direction, stroke_mm, params: ActionParams) -> Plan | str:
    """The largest cup that lies flat on the target at the point and can get there, driven by the stroke."""
    target = world.target
    triangles = target.obj.triangles
    nearest, distance, normal = _surface_point(point, triangles)
    mm = world.scale / M_PER_MM
    if distance * mm > params.attach_mm:
        return f"the pull point {_vec_text(point)} is {distance * mm:.1f} mm from {target.name}'s surface (limit {params.attach_mm:g} mm)"
    rotation, t = world.pose(target)
    attach = (rotation @ nearest + t) * world.scale  # where that surface point is after settling
    outward = rotation @ normal
    frame = geometry.frame_z(outward)
    orientation = geometry.quaternion_from_matrix(frame)
    fits, why_not = [], ""
    for cup in params.cups():
        why = cup_fits(nearest, normal, np.asarray(triangles), cup.diameter_mm / mm, params.cup_conformance_mm / mm, mm)
        if why:
            why_not = why_not or f"the {cup.diameter_mm:g} mm cup: {why}"
            continue
        fits.append(cup)
    if not fits:
        smallest = min(params.cup_diameters_mm)
        return (
            f"the suction cup does not fit at {_vec_text(point)}: no cup ({', '.join(f'{d:g}' for d in sorted(params.cup_diameters_mm))} mm) "
            f"lies flat on {target.name} there within {params.cup_conformance_mm:g} mm (the {smallest:g} mm cup: "
            f"{cup_fits(nearest, normal, np.asarray(triangles), smallest / mm, params.cup_conformance_mm / mm, mm)})"
        )
    height = params.cup_height_mm * M_PER_MM
    reason = ""
    for cup in fits:  # largest first: the first that can get to the point
        radius = cup.diameter_mm * M_PER_MM / 2.0
        centre = attach + outward * (params.gap_mm * M_PER_MM + height / 2.0)
        reason, _ = _reachable(world, ("cup", (radius, height)), centre, orientation, -outward, params, f"{cup.diameter_mm:g} mm suction cup")
        if not reason:
            end = attach + direction * stroke_mm * M_PER_MM
            return Plan("pull", direction, stroke_mm, attach, orientation, (end,), ("cup", (radius, height)), cup=cup, normal=outward)
    return reason + " (a pull needs a suction cup on the point)"


def cup_fits(centre, normal, triangles, diameter, tolerance, mm_per_unit: float = 1.0) -> str:
    """"" when a cup of ``diameter`` lies flat on the mesh at ``centre``, else why not.

    centre (3,) a surface point and normal (3,) the outward unit normal there, triangles
    (m, 3, 3), diameter and tolerance in the same unit (file frame). The disc of the cup
    in the tangent plane is sampled (CUP_RINGS); from each sample a ray is cast from
    2 x tolerance above the plane down along -normal: the first surface it meets must lie
    within ``tolerance`` of the plane (a bump, a step, an edge the disc hangs over, a
    curve bending away all fail).
    """
    frame = geometry.frame_z(np.asarray(normal, dtype=np.float64))
    offsets = [np.zeros(3)]
    for fraction, count in CUP_RINGS:
        angles = 2.0 * np.pi * np.arange(count) / count
        ring = np.column_stack([np.cos(angles), np.sin(angles), np.zeros(count)]) * (fraction * diameter / 2.0)
        offsets.extend(ring @ frame.T)
    offsets = np.array(offsets)
    above = 2.0 * tolerance + 1e-9 * max(diameter, 1e-300)
    origins = np.asarray(centre) + offsets + frame[:, 2] * above
    depth = geometry.ray_hits(origins, -frame[:, 2], triangles)
    off = np.abs(depth - above)
    bad = off > tolerance
    if not bad.any():
        return ""
    missing = int(np.count_nonzero(~np.isfinite(depth)))
    worst = float(np.max(np.where(np.isfinite(off), off, 0.0)))
    parts = [f"{int(bad.sum())} of {len(off)} points of its disc are off the surface by more than the tolerance"]
    if missing:
        parts.append(f"{missing} beyond the target's edge")
    if worst > tolerance:
        parts.append(f"up to {worst * mm_per_unit:.1f} mm off")
    return ", ".join(parts)


def _surface_point(point, triangles) -> tuple[np.ndarray, float, np.ndarray]:
    """Nearest surface point (3,), its distance, and the outward unit normal there (file frame)."""
    tri = np.asarray(triangles, dtype=np.float64)
    nearest, distance, i = closest_surface_point(point, tri)
    normal = np.cross(tri[i, 1] - tri[i, 0], tri[i, 2] - tri[i, 0])
    normal /= np.linalg.norm(normal)
    size = float(np.linalg.norm(tri.reshape(-1, 3).max(axis=0) - tri.reshape(-1, 3).min(axis=0)))
    if geometry.winding_numbers(nearest + normal * OUTWARD_PROBE * size, tri)[0] > 0.5:
        normal = -normal  # faces wound the other way: outward is the other side
    return nearest, distance, normal


def blade_vertices(length_m: float, width_m: float, params: ActionParams) -> np.ndarray:
    """(10, 3) blade corners in its local frame (m): x forward, y up from the flat underside, z across.

    The origin is the middle of the leading edge on the underside; the top
    slopes from ``blade_edge_mm`` at the edge to ``blade_thickness_mm`` over
    ``bevel_mm``.
    """
    t, e = params.blade_thickness_mm * M_PER_MM, params.blade_edge_mm * M_PER_MM
    b = min(params.bevel_mm * M_PER_MM, length_m)
    w = width_m / 2.0
    corners = [(0.0, 0.0), (-length_m, 0.0), (-length_m, t), (-b, t), (0.0, e)]
    return np.array([(x, y, z) for x, y in corners for z in (-w, w)], dtype=np.float64)


def _plan_spatula(world, point, direction, stroke_mm, params: ActionParams) -> Plan | str:
    frame = geometry.frame_from_direction(direction, world.up)  # columns: forward, normal, across
    across_mm = world.extent_mm(world.target, frame[:, 2])
    width_mm = params.blade_width_mm or min(max(BLADE_WIDTH_FRACTION * across_mm, BLADE_WIDTH_MIN_MM), BLADE_WIDTH_MAX_MM)
    length_mm = params.blade_length_mm or stroke_mm + BLADE_EXTRA_LENGTH_MM
    local = blade_vertices(length_mm * M_PER_MM, width_mm * M_PER_MM, params)
    centre = local.mean(axis=0)
    hull_local = local - centre  # body frame: the blade's vertex centroid, axes = frame
    gap = params.gap_mm * M_PER_MM
    tip = point * world.scale - direction * gap - frame[:, 1] * params.blade_sink_mm * M_PER_MM
    start = tip + frame @ centre
    orientation = geometry.quaternion_from_matrix(frame)
    stroke_end = start + direction * (gap + stroke_mm * M_PER_MM)
    lifted = stroke_end + world.up * params.lift_mm * M_PER_MM
    shape = ("blade", hull_local)
    sink = (params.blade_sink_mm * M_PER_MM, frame[:, 1])
    reason, slides_on = _reachable(world, shape, start, orientation, direction, params, "blade", sink)
    if reason:
        return reason
    return Plan("spatula", direction, stroke_mm, start, orientation, (stroke_end, lifted), shape, slides_on)


def _make_body(world: World, shape: tuple, position, orientation, params: ActionParams, mask: int = MASK_ALL, mass=None) -> int:
    """An effector body (sphere, blade or cup) at ``position`` / ``orientation`` (m, world)."""
    c = world.client
    kind, data = shape
    margin = None
    if kind == "sphere":
        col = p.createCollisionShape(p.GEOM_SPHERE, radius=data, physicsClientId=c)
        friction = params.fingertip_friction
    elif kind == "cup":
        radius, height = data
        col = p.createCollisionShape(p.GEOM_CYLINDER, radius=radius, height=height, physicsClientId=c)
        friction = params.fingertip_friction
    else:
        margin = world.physics.margin_mm * M_PER_MM  # grows the blade by 0.1 mm: harmless
        col = p.createCollisionShape(p.GEOM_MESH, vertices=np.asarray(data).tolist(), physicsClientId=c)
        friction = params.blade_friction
    uid = p.createMultiBody(
        baseMass=params.effector_mass_kg if mass is None else mass,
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
    tolerance = params.overlap_mm * M_PER_MM
    uid = _make_body(world, shape, start, orientation, params)
    quaternion = np.asarray(orientation).tolist()
    try:
        slides_on = []
        for body in world.bodies:
            depth = world.penetration(uid, body.uid)
            if body is world.target and depth > tolerance:
                return f"the {what} would start {depth * MM_PER_M:.1f} mm inside the target: the vector does not point into it here", ()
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
                return f"the {what}'s start position overlaps {role} by {depth * MM_PER_M:.1f} mm", ()
        statics = [b for b in world.bodies if b.static and b.uid not in slides_on]
        step = _sweep_step(shape)
        approach = params.approach_mm * M_PER_MM
        n = int(math.ceil(approach / step)) if approach > 0 else 0
        for k in range(1, n + 1):
            back = min(k * step, approach)
            pose = (start - direction * back).tolist()
            p.resetBasePositionAndOrientation(uid, pose, quaternion, physicsClientId=c)
            for body in statics:
                depth = world.penetration(uid, body.uid)
                if depth > tolerance:
                    return (
                        f"the {what} cannot reach the point: {back * MM_PER_M:.0f} mm before its start "
                        f"(approach {params.approach_mm:g} mm against the vector) it goes {depth * MM_PER_M:.1f} mm "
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


def impedance(stiffness: float, mass: float, dt: float) -> tuple[float, float]:
    """(K, D) of a drive on ``mass`` (kg, or an inertia in kg m^2 for an attitude hold).

    K = the arm's ``stiffness`` unless that is beyond what a fixed-step explicit drive
    holds stable on this mass, m (IMPEDANCE_OMEGA_DT / dt)^2; D = 2 sqrt(K m) (critical).
    """
    k = min(float(stiffness), mass * (IMPEDANCE_OMEGA_DT / dt) ** 2)
    return k, 2.0 * math.sqrt(k * mass)


def attach(world: World, plan_: Plan, params: ActionParams) -> Effector:
    """Create the effector of a plan in the world, at its start (the cup: its stand-in for the rays)."""
    c = world.client
    dt = world.physics.time_step_s
    if plan_.op == "pull":
        target = world.target
        position, quaternion = p.getBasePositionAndOrientation(target.uid, physicsClientId=c)
        rotation = geometry.matrix_from_quaternion(quaternion)
        local = rotation.T @ (plan_.start - np.asarray(position))
        inertia = np.asarray(p.getDynamicsInfo(target.uid, -1, physicsClientId=c)[2], dtype=np.float64)
        cup = plan_.cup
        # The wrist tracks the stroke; the bellows is the spring between it and the target.
        k, d = impedance(cup.axial_n_m, effective_mass(target.mass, inertia, local), dt)
        turning = float(inertia.min())
        bend = impedance(cup.bend_nm_rad, turning, dt)
        stop = impedance(params.arm_rot_stiffness_nm_rad, turning, dt)
        twist = impedance(cup.twist_nm_rad, turning, dt)
        return Effector(
            None, tuple(quaternion), k, d, 0.0, 0.0, cup=cup, bellows=Bellows(*bend, *stop, *twist, cup.tilt_rad),
            cup_shape=plan_.shape, local_point=tuple(local), local_normal=tuple(rotation.T @ plan_.normal),
        )  # fmt: skip
    # The blade ignores what it slides on through its collision mask, not through pair
    # filters: pybullet keeps pair filters after a body is removed, and they change later trials.
    mask = MASK_ALL
    for other in plan_.slides_on:
        mask &= ~world.body_of_uid(other).group
    uid = _make_body(world, plan_.shape, plan_.start, plan_.orientation, params, mask)
    inertia = params.wrist_inertia_kg_m2
    p.changeDynamics(uid, -1, localInertiaDiagonal=[inertia] * 3, physicsClientId=c)
    k, d = impedance(params.arm_stiffness_n_m, params.effector_mass_kg, dt)
    kr, dr = impedance(params.arm_rot_stiffness_nm_rad, inertia, dt)
    return Effector(uid, tuple(float(x) for x in plan_.orientation), k, d, kr, dr)


def effective_mass(mass: float, inertia: np.ndarray, point: np.ndarray) -> float:
    """Smallest effective mass (kg) of a rigid body at ``point`` (body frame, m, from the centre of mass).

    inertia (3,) principal moments (kg m^2, body axes). A force at the point accelerates it by
    M^-1 F with M^-1 = I3 / m + [r]x^T I^-1 [r]x; the lightest direction bounds the drive's stiffness.
    """
    r = np.asarray(point, dtype=np.float64)
    cross = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    mobility = np.eye(3) / mass + cross.T @ np.diag(1.0 / np.maximum(inertia, 1e-300)) @ cross
    return float(1.0 / np.linalg.eigvalsh(mobility).max())


def place_cup(world: World, effector: Effector, params: ActionParams) -> None:
    """Put a stand-in body for the cup where the cup is now (on the target), for the goal check's rays.

    Made only once the drive is over (a mass-0 body takes part in contacts whatever its
    collision mask, so it must not be in the world while it steps); :func:`release` removes it.
    """
    if effector.cup is None:
        return
    if effector.cup_body is None:
        effector.cup_body = _make_body(world, effector.cup_shape, np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]), params,
                                       mask=GROUP_EFFECTOR, mass=0.0)  # fmt: skip
    position, quaternion = p.getBasePositionAndOrientation(world.target.uid, physicsClientId=world.client)
    rotation = geometry.matrix_from_quaternion(quaternion)
    normal = rotation @ effector.local_normal
    centre = rotation @ effector.local_point + np.asarray(position) + normal * params.cup_height_mm * M_PER_MM / 2.0
    orientation = geometry.quaternion_from_matrix(geometry.frame_z(normal))
    p.resetBasePositionAndOrientation(effector.cup_body, centre.tolist(), orientation.tolist(), physicsClientId=world.client)


def profile(length_m: float, speed_m_s: float, accel_m_s2: float):
    """(duration s, s(t) -> (distance m, speed m/s)): a trapezoidal speed profile over ``length_m``.

    Speeds up at ``accel_m_s2`` to ``speed_m_s``, cruises, slows down to rest at the end
    (a triangle when the segment is too short to reach full speed).
    """
    t_acc = speed_m_s / accel_m_s2
    d_acc = 0.5 * accel_m_s2 * t_acc**2
    if 2.0 * d_acc > length_m:
        t_acc = math.sqrt(length_m / accel_m_s2)
        d_acc = length_m / 2.0
        speed_m_s = accel_m_s2 * t_acc
    t_cruise = (length_m - 2.0 * d_acc) / speed_m_s if speed_m_s > 0 else 0.0
    total = 2.0 * t_acc + t_cruise

    def at(t: float) -> tuple[float, float]:
        if t <= 0.0:
            return 0.0, 0.0
        if t < t_acc:
            return 0.5 * accel_m_s2 * t * t, accel_m_s2 * t
        if t < t_acc + t_cruise:
            return d_acc + speed_m_s * (t - t_acc), speed_m_s
        if t < total:
            left = total - t
            return length_m - 0.5 * accel_m_s2 * left * left, accel_m_s2 * left
        return length_m, 0.0

    return total, at


def drive(world: World, effector: Effector, plan_: Plan, params: ActionParams, on_step=None) -> Drive:
    """Move the effector's set point through the plan's waypoints, then hold it ``hold_s``.

    Every step the drive's force is computed and limited (see the module); the set
    point stalls while the drive is at its limit and the stroke ends after ``stall_s``
    stalled. A cup that lets go is removed and the steps go on without it.

    on_step : optional callable(), called after every physics step (the viewer records poses); it
              must only read the world
    """
    dt = world.physics.time_step_s
    record = Drive()
    position = np.asarray(plan_.start, dtype=np.float64)
    speed, accel = params.speed_mm_s * M_PER_MM, params.accel_mm_s2 * M_PER_MM
    max_stall = int(round(params.stall_s / dt))
    stalled_steps = 0
    zero = np.zeros(3)
    for waypoint in plan_.waypoints:
        waypoint = np.asarray(waypoint, dtype=np.float64)
        length = float(np.linalg.norm(waypoint - position))
        duration, at = profile(length, speed, accel)
        axis = (waypoint - position) / length if length > 0 else zero
        clock, set_point = 0.0, position
        while clock < duration:
            distance, velocity = at(clock + dt)
            ahead = position + axis * distance
            saturated = _step(world, effector, tuple(ahead), tuple(axis * velocity), params, record)
            if on_step is not None:
                on_step()
            if saturated:  # the set point stays where it was
                stalled_steps += 1
                record.stalled_s += dt
                if stalled_steps > max_stall:
                    record.stopped = True
                    break
            else:
                clock += dt
                set_point = ahead
        if record.stopped:
            position = set_point
            break
        position = waypoint
    held = tuple(position)
    for _ in range(int(round(params.hold_s / dt))):
        _step(world, effector, held, (0.0, 0.0, 0.0), params, record)
        if on_step is not None:
            on_step()
    place_cup(world, effector, params)
    record.peak_force_n = round(record.peak_force_n, 6)
    record.peak_contact_n = round(record.peak_contact_n, 6)
    record.stalled_s = round(record.stalled_s, 6)
    return record


# ---------------------------------------------------------------- the per-step drive
# Plain floats on 3-tuples, not numpy: a trial is a few hundred steps and numpy's per-call
# overhead on 3-vectors costs more than the physics step itself.


def _add(a, b, k: float = 1.0) -> tuple:
    return (a[0] + k * b[0], a[1] + k * b[1], a[2] + k * b[2])


def _dot(a, b) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a, b) -> tuple:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _scale(a, k: float) -> tuple:
    return (a[0] * k, a[1] * k, a[2] * k)


def _length(a) -> float:
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


def _rotate(q, v) -> tuple:
    """v (3,) turned by the unit quaternion q (x, y, z, w): v + 2w (u x v) + 2 u x (u x v)."""
    u = (q[0], q[1], q[2])
    t = _scale(_cross(u, v), 2.0)
    return _add(_add(v, t, q[3]), _cross(u, t))


def _attitude_error(quaternion, held) -> tuple:
    """(3,) rotation vector (rad, world) taking the held attitude to ``quaternion`` (both x, y, z, w)."""
    ax, ay, az, aw = quaternion
    bx, by, bz, bw = -held[0], -held[1], -held[2], held[3]  # the held attitude's inverse
    x = aw * bx + ax * bw + ay * bz - az * by
    y = aw * by - ax * bz + ay * bw + az * bx
    z = aw * bz + ax * by - ay * bx + az * bw
    w = aw * bw - ax * bx - ay * by - az * bz
    if w < 0.0:  # the shorter way round
        x, y, z, w = -x, -y, -z, -w
    s = math.sqrt(x * x + y * y + z * z)
    if s <= 1e-15:
        return (2.0 * x, 2.0 * y, 2.0 * z)
    k = 2.0 * math.atan2(s, w) / s
    return (x * k, y * k, z * k)


def _clip(vector, limit: float) -> tuple:
    length = _length(vector)
    return _scale(vector, limit / length) if length > limit else vector


def _step(world: World, effector: Effector, set_point, set_velocity, params: ActionParams, record: Drive) -> bool:
    """One physics step of the drive toward ``set_point`` (m, world); True when it is at its force limit."""
    c = world.client
    record.steps += 1
    if effector.body is None and effector.cup is None:  # the cup let go: the scene goes on without it
        p.stepSimulation(physicsClientId=c)
        return False
    uid = effector.body if effector.body is not None else world.target.uid
    position, quaternion = p.getBasePositionAndOrientation(uid, physicsClientId=c)
    linear, angular = p.getBaseVelocity(uid, physicsClientId=c)
    if effector.cup is not None:
        arm = _rotate(quaternion, effector.local_point)
        point, velocity = _add(position, arm), _add(linear, _cross(angular, arm))
    else:
        point, velocity = position, linear
    k, d = effector.stiffness, effector.damping
    demand = tuple(k * (set_point[i] - point[i]) + d * (set_velocity[i] - velocity[i]) for i in range(3))
    saturated = _length(demand) >= SATURATED * params.force_n
    force = _clip(demand, params.force_n)
    if effector.cup is not None:
        torque = _bellows_torque(effector, quaternion, angular)
        force, torque = _cup_load(world, effector, force, torque, quaternion, params, record, linear)
        effector.last_velocity, effector.last_force = linear, force
        if effector.cup is not None:
            p.applyExternalForce(uid, -1, force, point, p.WORLD_FRAME, physicsClientId=c)
            p.applyExternalTorque(uid, -1, torque, p.WORLD_FRAME, physicsClientId=c)
            record.peak_contact_n = max(record.peak_contact_n, _length(force))
    else:
        error = _attitude_error(quaternion, effector.orientation)
        kr, dr = effector.rot_stiffness, effector.rot_damping
        torque = tuple(-kr * error[i] - dr * angular[i] for i in range(3))
        lift = params.effector_mass_kg * GRAVITY_M_S2  # the arm carries the effector's weight
        up = world.up
        applied = (force[0] + lift * up[0], force[1] + lift * up[1], force[2] + lift * up[2])
        p.applyExternalForce(uid, -1, applied, position, p.WORLD_FRAME, physicsClientId=c)
        p.applyExternalTorque(uid, -1, torque, p.WORLD_FRAME, physicsClientId=c)
    length = _length(force)
    peak = length > record.peak_force_n
    record.peak_force_n = max(record.peak_force_n, length)
    before = p.getBaseVelocity(world.target.uid, physicsClientId=c)[0] if peak else None
    p.stepSimulation(physicsClientId=c)
    if effector.body is not None and world.target is not None:
        record.peak_contact_n = max(record.peak_contact_n, contact_force(world, effector.body, world.target.uid))
    if peak and length > 0.0:
        after = p.getBaseVelocity(world.target.uid, physicsClientId=c)[0]
        accel = _scale(_add(after, before, -1.0), 1.0 / world.physics.time_step_s)
        record.at_peak = resisted(world, force, accel, record.steps * world.physics.time_step_s, effector.body)
    return saturated


def _bellows_torque(effector: Effector, quaternion, angular) -> tuple:
    """The torque (N m, world) the cup's bellows puts on the target, whose attitude is ``quaternion``
    and angular velocity ``angular``: its bending spring against the target's tilt away from the
    attitude the wrist holds (the bottomed-out wrist's beyond ``tilt_rad``), its torsion spring
    about the cup's axis, each damped; ``effector.tilt_rad`` is set to the tilt."""
    b = effector.bellows
    normal = _rotate(quaternion, effector.local_normal)
    error = _attitude_error(quaternion, effector.orientation)
    twist = _dot(error, normal)
    bend = _add(error, normal, -twist)
    tilt = _length(bend)
    effector.tilt_rad = tilt
    spin = _dot(angular, normal)
    swing = _add(angular, normal, -spin)
    if tilt <= b.tilt_rad:
        bending = _add(_scale(bend, -b.bend_k), swing, -b.bend_d)
    else:  # a fold has closed: the bellows is as stiff as the wrist beyond its range
        spring = b.bend_k * b.tilt_rad + b.stop_k * (tilt - b.tilt_rad)
        bending = _add(_scale(bend, -spring / tilt), swing, -b.stop_d)
    return _add(bending, normal, -b.twist_k * twist - b.twist_d * spin)


def contact_forces(world: World, uid: int) -> dict:
    """other uid -> (3,) tuple: the contact force (N, world) each body put on body ``uid`` in the last step,
    normal and friction (:meth:`World.contacts`)."""
    out = {}
    for contact in world.contacts(uid):
        out[contact.other] = _add(out.get(contact.other, (0.0, 0.0, 0.0)), contact.force)
    return out


def contact_force(world: World, body_a: int, body_b: int) -> float:
    """Length (N) of the total contact force between two bodies in the last step (normal + friction)."""
    return _length(contact_forces(world, body_a).get(body_b, (0.0, 0.0, 0.0)))


#: Resisted lists this many contacts, those that pushed back most.
RESISTED_CONTACTS = 3


def resisted(world: World, force, accel, at_s: float, effector_uid: int | None = None) -> Resisted:
    """What the drive's ``force`` (3,) N, world went into over the last step: the target's inertia (mass x
    its acceleration ``accel`` (3,) m/s^2 over that step), its weight and the contacts on it in that step,
    each along the force's direction (:class:`Resisted`)."""
    target = world.target
    length = _length(force)
    along = _scale(force, 1.0 / length)
    inertia = target.mass * _dot(accel, along)
    weight = target.mass * GRAVITY_M_S2 * _dot(tuple(float(x) for x in world.up), along)
    pushes = []
    for uid, contact in contact_forces(world, target.uid).items():
        if uid == effector_uid:
            continue
        body = world.body_of_uid(uid)
        name = body.name if body is not None else f"body {uid}"
        pushes.append((name, -float(_dot(contact, along)), float(_length(contact))))
    pushes.sort(key=lambda x: (-x[1], x[0]))
    return Resisted(float(at_s), float(length), float(inertia), float(weight), tuple(x for x in pushes[:RESISTED_CONTACTS] if x[2] > 0.0))


def _cup_load(world, effector: Effector, force, torque, quaternion, params: ActionParams, record: Drive, velocity):
    """The force and torque (world) the cup transmits: clipped to its envelope; lets go when overloaded.

    The load through the lip is split in its frame (axis = the outward normal at the cup):
    tension (pulling the cup off), shear, bending (peel) and twist. Over the envelope for
    ``cup_letgo_s`` in a row, the cup lets go: (0, 0), ``effector.cup`` None, and the record says
    when, at what load and at what tilt, and what the force went into (``at_let_go``).
    """
    cup = effector.cup
    normal = _rotate(quaternion, effector.local_normal)
    tension = _dot(force, normal)
    shear_v = _add(force, normal, -tension)
    twist = _dot(torque, normal)
    bend_v = _add(torque, normal, -twist)
    shear, bending = _length(shear_v), _length(bend_v)
    utilisation, what = cup.load(tension, shear, bending, abs(twist))
    dt = world.physics.time_step_s
    if utilisation > 1.0:
        effector.over_steps += 1
        if effector.over_steps * dt > params.cup_letgo_s + 1e-12:
            time_s = record.steps * dt
            tilt = math.degrees(effector.tilt_rad)
            record.let_go = (f"the {cup.diameter_mm:g} mm suction cup let go after {time_s:.3f} s: {what}, tilted "
                             f"{tilt:.1f} deg (its bellows follows {math.degrees(cup.tilt_rad):.1f} deg)")
            record.let_go_s = round(time_s, 6)
            last = effector.last_force
            if last is not None and _length(last) > 0.0:  # the last step's force, contacts and acceleration
                accel = _scale(_add(velocity, effector.last_velocity or velocity, -1.0), 1.0 / dt)
                record.at_let_go = resisted(world, last, accel, time_s)
                record.let_go += f"; the {_length(last):.1f} N it still carried went into {record.at_let_go.text()}"
            effector.cup = None
            return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    else:
        effector.over_steps = 0
    axial = (max(tension, 0.0) + shear * cup.hold_n / cup.shear_n) / cup.hold_n
    if axial > 1.0:
        force = _scale(force, 1.0 / axial) if tension > 0.0 else _add(_scale(normal, tension), shear_v, 1.0 / axial)
    peel = bending / cup.peel_nm
    spin = abs(twist) / cup.twist_nm
    torque = _add(_scale(bend_v, 1.0 / max(peel, 1.0)), normal, twist / max(spin, 1.0))
    return force, torque


def release(world: World, effector: Effector) -> None:
    """Let go: remove the effector's bodies (the cup: its stand-in); nothing is attached any more."""
    c = world.client
    for uid in (effector.body, effector.cup_body):
        if uid is not None:
            p.removeBody(uid, physicsClientId=c)
    effector.body = effector.cup_body = None
    effector.cup = None
