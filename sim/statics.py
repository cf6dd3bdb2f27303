"""Statics before simulation: the least force any push, pull or spatula must apply to move the target at all.

A target resting on its supports (the contacts of the settled scene whose normal points
within 60 degrees of up carry its load; its footprint is the part of its bottom face with
something within 1 mm under it, sampled by rays) can start to move in three ways, and each
has a lower bound on the force it needs, from its weight W, that load and its geometry:

- **lift** it clear: a force with an upward part of at least W;
- **tip** it over an edge of its support polygon: a moment of W d about that edge, with d the
  horizontal distance from its centre of mass to the edge, from a lever no longer than the
  target's box diagonal L: at least W d_min / L. Only when it rests on furniture: on a
  movable support (a block on a tower) the support may tip with it, more easily;
- **slide or turn** it on its supports: every part of its footprint that slips costs mu x the
  load on it (mu: the least friction of any two bodies touching in the scene; the load spread
  evenly over the footprint). Turning about a vertical axis through any point c costs the
  friction moment mu sum N_i |r_i - c| of the footprint's samples at r_i, from a lever no
  longer than the farthest point of the target from c; sliding is the limit of c far away
  (mu sum N_i). A force that also lifts unloads the supports: its best angle needs
  1 / sqrt(1 + mu^2) of that. The least over a grid of pivots c over the footprint and far away.

Anything the target carries (a box on it) and every neighbour's friction only add, so the
least of the three is a lower bound on what moving the target needs, whatever the action
(the objects around it are left out: they resist, they never help). A round target resting on
a line (a can on its side) has d_min = 0: it can roll, and nothing is bounded. The effectors
give at most: the fingertip and the blade the drive's force limit, the cup the hold of the largest
cup that can lie on the target at all (pure pull-off; sideways it holds less; :func:`cup_may_fit`).
An operation whose effector gives less than the bound is **impossible** and is not simulated;
:func:`bounds` says why, with the numbers.

**Which cup a pull can use** (:func:`cup_may_fit`). A pull puts a cup of diameter d = 2R on the
target's surface point nearest its point, with that face's outward normal n, only when (i) the
cup's 16 rim samples at radius R (sim.actions.cup_fits) lie on the surface within 2 mm, and (ii)
the cup's body, a cylinder of radius R from ``gap_mm`` to ``gap_mm + cup_height_mm`` along n, is
in no other object deeper than ``overlap_mm`` (sim.actions._reachable); it then tries the largest
such cup, so the pull gets at most that cup's hold, and it is impossible when the smallest cup
holding the statics need (above) fits nowhere. For a target whose mesh is its box: (i) holds only
where the centre lies at least R cos(pi / 16) (the 16-gon's least half-width) inside a face's edges,
since a rim sample beyond an edge meets no surface; so a smaller cup fits wherever a larger one
does (its disc and its body lie inside the larger's). For (ii) the allowed centres of each face are sampled on a grid no coarser
than CUP_PROBE_STEP_MM: any allowed centre c lies within h = step / sqrt(2) of a grid point g, and
the cylinder of radius R - h about g lies inside the cup's cylinder about c, so it overlaps an object
no deeper than the cup does (a shape that holds another needs at least the same translation to get
clear of a convex body). A cup fits nowhere when that thinner probe overlaps something deeper than
``overlap_mm`` at every grid point of every face: a margin of one grid step in the cup's favour.
Other meshes (a can's round side) are not bounded here: any cup may fit.

Sound means never: ``tests/sim/test_statics.py`` checks it against the dense search of the
search baseline on scenes where that search succeeds, and against the physics on scenes built
at the bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import geometry
from ._bullet import p
from .geometry import distance_to_surface, winding_numbers
from .goal import any_hit, face_rays
from .params import M_PER_MM, MM_PER_M, ActionParams, CupLimits
from .world import GRAVITY_M_S2, SUPPORT_COS, World

#: Pivots of the turning bound: a GRID x GRID grid over the support contacts' bounding box (and
#: its margin of half a side around it), plus the contact points and the centre of mass.
PIVOT_GRID = 21


@dataclass(frozen=True)
class Need:
    """The least force (N) each way of moving the target needs (see the module), and the least of them."""

    weight_n: float
    lift_n: float
    tip_n: float
    slide_n: float
    mu: float

    @property
    def least_n(self) -> float:
        return min(self.lift_n, self.tip_n, self.slide_n)

    def text(self) -> str:
        """'114 N (sliding or turning it 114 N at mu 0.50, tipping it 309 N, lifting it 1071 N)'."""
        tip = f"{self.tip_n:.1f} N" if self.tip_n > 0.0 else "unbounded"
        return (f"{self.least_n:.1f} N (sliding or turning it {self.slide_n:.1f} N at mu {self.mu:.2f}, tipping it {tip}, "
                f"lifting it {self.lift_n:.1f} N)")


@dataclass(frozen=True)
class Bound:
    """One operation: the least the target needs against the most its effector gives (N)."""

    op: str
    need: Need
    gives_n: float
    effector: str

    @property
    def impossible(self) -> bool:
        return self.need.least_n > self.gives_n

    def reason(self, target: str, mass_kg: float) -> str:
        """'moving Object.4 (109.2 kg) at all needs 114.0 N (sliding ...); the fingertip pushes with at most 50.0 N'."""
        return f"moving {target} ({mass_kg:.2f} kg) at all needs {self.need.text()}; {self.effector} at most {self.gives_n:.1f} N"


def need(world: World, feet: "Footprint | None" = None) -> Need:
    """The bounds of the module on the world's target in its settled state (the world reset). ``feet``: its
    :func:`footprint`, if known."""
    target = world.target
    weight = target.mass * GRAVITY_M_S2
    up = np.asarray(world.up, dtype=np.float64)
    supports = [c for c in world.rest_contacts.get(target.uid, ()) if float(np.dot(c.normal, up)) > SUPPORT_COS]
    load = sum(c.normal_n * float(np.dot(c.normal, up)) for c in supports)
    footprint = support_samples(world, feet)
    if not supports or len(footprint) == 0:
        return Need(weight, weight, 0.0, 0.0, 0.0)
    com = np.asarray(p.getBasePositionAndOrientation(target.uid, physicsClientId=world.client)[0], dtype=np.float64)
    rotation, t = world.pose(target)
    vertices = (target.obj.vertices @ rotation.T + t) * world.scale  # m, settled pose
    basis = _plane_basis(up)
    points = (footprint - com) @ basis.T  # horizontal, from the centre of mass
    mu = _least_friction(world)
    on_furniture = all(world.body_of_uid(c.other) is not None and world.body_of_uid(c.other).static for c in supports)
    diagonal = float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0)))
    tip = weight * _inside_distance(points) / diagonal if on_furniture else 0.0
    loads = np.full(len(points), load / len(points))  # the supports' load, spread evenly over the footprint
    slide = mu / math.sqrt(1.0 + mu * mu) * _least_turning(points, loads, (vertices - com) @ basis.T)
    return Need(weight, weight, tip, slide, mu)


#: The footprint is sampled on a FOOTPRINT_GRID x FOOTPRINT_GRID grid of the target's bottom face (its box's);
#: a sample counts when it lies just inside the target's own surface (inside it, within FOOTPRINT_ON_MM of the
#: surface: the samples start 0.5 mm inside the face, sim.goal.RAY_START_INSIDE_M) and something lies within
#: FOOTPRINT_GAP_MM under it.
FOOTPRINT_GRID, FOOTPRINT_GAP_MM, FOOTPRINT_ON_MM = 16, 1.0, 0.6


@dataclass(frozen=True)
class Footprint:
    """The target's footprint samples in the settled scene (m, world): ``start`` / ``end`` (n, 3) of the rays
    FOOTPRINT_GAP_MM down from its bottom face, ``on_surface`` (n,) where the sample lies on its surface (see
    :func:`support_samples`), ``resting`` (n,) where it also has something within the gap under it, ``com``
    (3,) its centre of mass, ``on_area`` whether it rests on an area."""

    start: np.ndarray
    end: np.ndarray
    on_surface: np.ndarray
    resting: np.ndarray
    com: np.ndarray
    on_area: bool


def footprint(world: World) -> Footprint:
    """The :class:`Footprint` of the world's target (the world reset)."""
    on_surface, start, end = _footprint_rays(world)
    com = np.asarray(p.getBasePositionAndOrientation(world.target.uid, physicsClientId=world.client)[0], dtype=np.float64)
    resting = on_surface & any_hit(world, start, end)
    on_area = _inside_distance((start[resting] - com) @ _plane_basis(np.asarray(world.up, dtype=np.float64)).T) > 0.0
    return Footprint(start, end, on_surface, resting, com, bool(on_area))


def carried_off(world: World, shift_m, feet: Footprint | None = None) -> bool | None:
    """Whether the target (the world reset), moved rigidly by the level part of ``shift_m`` (3,) (m, world),
    would have its centre of mass outside the convex hull of its footprint samples that still had something
    within FOOTPRINT_GAP_MM under them there, everything else as it is: let go there, it would tip off what
    carries it (a block pulled out of a tower past its middle). None when it rests on no area now (fewer than
    three footprint samples around its centre of mass: balanced on a line or a point). A prediction for
    ordering trials, not a bound: a target may turn as it slides. ``feet``: :func:`footprint`, if known."""
    feet = footprint(world) if feet is None else feet
    if not feet.on_area:
        return None
    up = np.asarray(world.up, dtype=np.float64)
    shift = np.asarray(shift_m, dtype=np.float64)
    shift = shift - up * float(shift @ up)
    moved = feet.on_surface & any_hit(world, feet.start + shift, feet.end + shift)
    return bool(_inside_distance((feet.start[moved] - feet.com) @ _plane_basis(up).T) <= 0.0)


def _footprint_rays(world: World) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The footprint's samples: (n,) bool, the sample lies on the target's surface (see support_samples),
    and the (n, 3) start and end points (m, world) of its ray FOOTPRINT_GAP_MM down from the bottom face."""
    start, end = face_rays(world, "bottom", FOOTPRINT_GRID, FOOTPRINT_GAP_MM * M_PER_MM)
    rotation, t = world.pose(world.target)
    in_file = (start / world.scale - t) @ rotation  # R^T (x - t), row-wise: the file's frame, scene units
    triangles = world.target.obj.triangles
    off = distance_to_surface(in_file, triangles) * world.scale * MM_PER_M
    inside = winding_numbers(in_file, triangles) > 0.5  # under a round side the box's face is in the air
    return (off <= FOOTPRINT_ON_MM) & inside, start, end


def support_samples(world: World, feet: Footprint | None = None) -> np.ndarray:
    """(k, 3) points of the target's bottom face (m, world, settled pose) that lie on its surface with
    something within FOOTPRINT_GAP_MM under them: the part of its footprint that rests on something (a can on
    its side rests on its lowest facet, not on its box's face; Bullet's contact manifold keeps at most four
    points and often fewer, so it is not the footprint). ``feet``: the target's :func:`footprint`, if known."""
    feet = footprint(world) if feet is None else feet
    return feet.start[feet.resting]


def bound(op: str, needed: Need, actions: ActionParams, world: World | None = None) -> Bound:
    """The :class:`Bound` of operation ``op``: what the target needs against what its effector gives. With
    ``world`` (reset), a pull the largest cup of all could do is bounded again by the cups that can lie on
    the target: of the cups holding at least the need, the smallest must fit somewhere (:func:`cup_may_fit`;
    where it does not, no larger one does)."""
    if op != "pull":
        return Bound(op, needed, actions.force_n, "the fingertip pushes with" if op == "push" else "the blade pushes with")
    cups = actions.cups()
    every = Bound(op, needed, min(actions.force_n, cups[0].hold_n), "the largest suction cup holds")
    if world is None or every.impossible:
        return every
    enough = [c for c in cups if min(actions.force_n, c.hold_n) >= needed.least_n]  # largest first
    if cup_may_fit(world, actions, enough[-1]):
        return every
    weaker = [c for c in cups if c not in enough]
    return Bound(op, needed, max((min(actions.force_n, c.hold_n) for c in weaker), default=0.0),
                 f"no cup of {enough[-1].diameter_mm:g} mm or more fits a free flat patch of the target; "
                 f"the largest that may fit holds")


#: Grid step (mm) of the free-patch probe of :func:`cup_may_fit` (the margin in the cup's favour is step / sqrt(2)).
CUP_PROBE_STEP_MM = 2.0

#: A target's mesh counts as its box when its vertices lie within this fraction of the box's diagonal of
#: the box's corners and its volume is the box's to this fraction.
BOX_MESH_TOLERANCE = 1e-6


def largest_cup(world: World, actions: ActionParams) -> CupLimits | None:
    """The largest cup of ``actions`` that may lie on a free flat patch of the world's target (reset), or None."""
    return next((cup for cup in actions.cups() if cup_may_fit(world, actions, cup)), None)


def cup_may_fit(world: World, actions: ActionParams, cup: CupLimits) -> bool:
    """False only when ``cup`` can lie flat on the world's target (reset, settled pose) nowhere with its body
    clear of every other object (see the module docstring); True for a target whose mesh is not its box."""
    faces = _box_faces(world)
    if faces is None:
        return True
    step = CUP_PROBE_STEP_MM * M_PER_MM
    radius = cup.diameter_mm * M_PER_MM / 2.0
    probe = radius - step / math.sqrt(2.0)
    if probe <= 0.0:
        return True  # too small to probe on this grid
    height = actions.cup_height_mm * M_PER_MM
    lift = actions.gap_mm * M_PER_MM + height / 2.0
    tolerance = actions.overlap_mm * M_PER_MM
    reach = probe + height / 2.0 + tolerance  # the probe lies within this of its centre along every axis
    others = [(b.uid, *(np.asarray(corner) for corner in p.getAABB(b.uid, physicsClientId=world.client)))
              for b in world.bodies if b is not world.target]
    column = p.createCollisionShape(p.GEOM_CYLINDER, radius=probe, height=height, physicsClientId=world.client)
    uid = p.createMultiBody(0.0, column, physicsClientId=world.client)
    try:
        for at, quaternion in _probe_poses(faces, radius, lift, step, reach, others):
            near = [o for o, low, high in others if np.all(low <= at + reach) and np.all(at - reach <= high)]
            p.resetBasePositionAndOrientation(uid, at.tolist(), quaternion, physicsClientId=world.client)
            if all(world.penetration(uid, o) <= tolerance for o in near):
                return True
    finally:
        p.removeBody(uid, physicsClientId=world.client)
    return False


#: The probe centres are tried every COARSE_STRIDE-th grid point first, all faces, then the rest: one free
#: centre ends the search, and a free face is found in a sixteenth of its grid.
COARSE_STRIDE = 4


def _probe_poses(faces, radius: float, lift: float, step: float, reach: float, others):
    """(centre (3,), quaternion) of the probe at every allowed cup centre of every face (m, world): the
    centre ``lift`` out along the face's normal, the cylinder's axis along it; the faces with the fewest
    ``others`` (uid, AABB low, high) near them first, coarse grid points first. Order only: every pose comes."""
    def crowd(face) -> int:
        centre, u, v, normal, half_u, half_v = face
        middle, half = centre + lift * normal, np.abs(u) * half_u + np.abs(v) * half_v + reach
        return sum(bool(np.all(low <= middle + half) and np.all(middle - half <= high)) for _, low, high in others)

    fine = []
    for centre, u, v, normal, half_u, half_v in sorted(faces, key=crowd):
        room_u, room_v = half_u - radius * math.cos(math.pi / 16.0), half_v - radius * math.cos(math.pi / 16.0)
        if room_u < 0.0 or room_v < 0.0:
            continue
        quaternion = geometry.quaternion_from_matrix(geometry.frame_z(normal)).tolist()
        for i, a in enumerate(_grid(room_u, step)):
            for j, b in enumerate(_grid(room_v, step)):
                at = centre + a * u + b * v + lift * normal
                if i % COARSE_STRIDE == 0 and j % COARSE_STRIDE == 0:
                    yield at, quaternion
                else:
                    fine.append((at, quaternion))
    yield from fine


def _grid(half: float, step: float) -> np.ndarray:
    """Points over [-half, half] no farther than ``step`` apart, both ends included."""
    return np.linspace(-half, half, int(math.ceil(2.0 * half / step)) + 1) if half > 0.0 else np.zeros(1)


def _box_faces(world: World) -> list | None:
    """The six faces of the target's box in its settled pose: (centre (3,), in-plane unit axes u, v (3,),
    outward unit normal (3,), half sizes along u and v), metres, world; None when the target's mesh is not
    its box (a vertex off the box's corners, or less volume than the box: a wedge, a cylinder)."""
    target = world.target
    box = world.box(target)
    local = box.to_local(np.asarray(target.obj.vertices, dtype=np.float64))
    lower, upper = box.local.lower, box.local.upper
    size = float(np.linalg.norm(upper - lower))
    if size <= 0.0:
        return None
    on_corner = np.minimum(np.abs(local - lower), np.abs(local - upper)).max() <= BOX_MESH_TOLERANCE * size
    triangles = np.asarray(target.obj.triangles, dtype=np.float64)
    volume = abs(float(np.einsum("ij,ij->i", triangles[:, 0], np.cross(triangles[:, 1], triangles[:, 2])).sum())) / 6.0
    box_volume = float(np.prod(upper - lower))
    if not on_corner or abs(volume - box_volume) > BOX_MESH_TOLERANCE * box_volume:
        return None
    rotation, t = world.pose(target)
    half = (upper - lower) / 2.0 * world.scale
    middle = (lower + upper) / 2.0
    faces = []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            normal_local = np.eye(3)[axis] * sign
            centre_local = middle + normal_local * (upper - lower)[axis] / 2.0
            centre = (rotation @ box.to_scene(centre_local) + t) * world.scale
            rest = [i for i in range(3) if i != axis]
            u, v = (rotation @ box.to_scene(np.eye(3)[i]) for i in rest)
            faces.append((centre, u, v, rotation @ box.to_scene(normal_local), float(half[rest[0]]), float(half[rest[1]])))
    return faces


def bounds(world: World, actions: ActionParams, ops) -> dict:
    """op -> :class:`Bound` for each of ``ops`` on the world's target (the world reset)."""
    needed = need(world)
    return {op: bound(op, needed, actions, world) for op in ops}


#: A settled contact opens (and holds nothing back) when the motion leaves it this steeply: the cosine of
#: the angle between the motion and the contact's normal into the target, 60 degrees (SUPPORT_COS).
OPENING_COS = SUPPORT_COS


def contact_friction_n(world: World, direction, riders: tuple = ()) -> float:
    """The friction (N) the target's contacts in the settled scene (the world reset) put against its starting
    to move along ``direction`` (unit, world): mu N times the sliding part of the motion at each contact the
    motion does not leave (see OPENING_COS), mu the two bodies' coefficients multiplied as pybullet does.
    Its supports under its weight, and the squeeze of neighbours pressed against it (a book in a packed row,
    a block under a tower). ``riders`` (:meth:`World.riders`) move along with it: their contacts with it
    resist nothing, their contacts with anything else resist as the target's do. An estimate for ordering
    trials, not a bound: a squeeze may ease once it moves."""
    direction = np.asarray(direction, dtype=np.float64)
    moving = (world.target, *riders)
    carried = {b.uid for b in moving}
    total = 0.0
    for body in moving:
        for contact in world.rest_contacts.get(body.uid, ()):
            if contact.other in carried:
                continue
            normal = np.asarray(contact.normal, dtype=np.float64)
            along = float(direction @ normal)
            if along > OPENING_COS:
                continue
            mu = _friction(world, body.uid) * _friction(world, contact.other)
            total += mu * contact.normal_n * float(np.linalg.norm(direction - along * normal))
    return total


def _friction(world: World, uid: int) -> float:
    """The friction coefficient pybullet holds for body ``uid`` (the square root of the world's, each)."""
    return float(p.getDynamicsInfo(uid, -1, physicsClientId=world.client)[1])


def _plane_basis(up: np.ndarray) -> np.ndarray:
    """(2, 3) two unit vectors spanning the plane normal to ``up``."""
    helper = np.eye(3)[int(np.argmin(np.abs(up)))]
    first = np.cross(up, helper)
    first /= np.linalg.norm(first)
    return np.array([first, np.cross(up, first)])


def _least_friction(world: World) -> float:
    """The least friction coefficient of any two bodies touching in the settled scene (pybullet holds the square
    root of each body's coefficient and multiplies them: World._contact). The least, not the target's own: a
    target on a movable support may slide with it on a slipperier contact below."""
    pairs = {(uid, c.other) for uid, points in world.rest_contacts.items() for c in points}
    return min((_friction(world, a) * _friction(world, b) for a, b in pairs), default=0.0)


def _inside_distance(points: np.ndarray) -> float:
    """The distance from the origin (the centre of mass, projected) to the edge of the convex hull of the
    (k, 2) support points, 0 when it is outside the hull or the hull has no area (a line, a point)."""
    if len(points) < 3:
        return 0.0
    hull = _hull_2d(points)
    if len(hull) < 3:
        return 0.0
    least = math.inf
    for a, b in zip(hull, np.roll(hull, -1, axis=0)):
        edge = b - a
        length = float(np.linalg.norm(edge))
        if length <= 1e-12:
            continue
        cross = float(edge[0] * -a[1] - edge[1] * -a[0]) / length  # > 0: the origin on the hull's inner side
        if cross <= 0.0:
            return 0.0
        least = min(least, cross)
    return least if math.isfinite(least) else 0.0


def _hull_2d(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull of (k, 2) points (monotone chain), without collinear points."""
    pts = sorted({(round(float(x), 12), round(float(y), 12)) for x, y in points})
    if len(pts) < 3:
        return np.array(pts, dtype=np.float64).reshape(-1, 2)

    def turn(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for q in pts:
        while len(lower) >= 2 and turn(lower[-2], lower[-1], q) <= 1e-18:
            lower.pop()
        lower.append(q)
    for q in reversed(pts):
        while len(upper) >= 2 and turn(upper[-2], upper[-1], q) <= 1e-18:
            upper.pop()
        upper.append(q)
    return np.array(lower[:-1] + upper[:-1], dtype=np.float64)


def _least_turning(points: np.ndarray, loads: np.ndarray, vertices: np.ndarray) -> float:
    """min over pivots c of sum N_i |r_i - c| / max_v |v - c| (friction moment over the longest lever), with
    pure sliding (c far away: sum N_i) among them. points (k, 2), loads (k,), vertices (n, 2), metres."""
    low, high = points.min(axis=0), points.max(axis=0)
    margin = np.maximum(high - low, 1e-6) / 2.0
    axes = [np.linspace(low[i] - margin[i], high[i] + margin[i], PIVOT_GRID) for i in range(2)]
    grid = np.stack(np.meshgrid(*axes), axis=-1).reshape(-1, 2)
    pivots = np.concatenate([grid, points, np.zeros((1, 2))])
    moment = (np.linalg.norm(points[None, :, :] - pivots[:, None, :], axis=2) * loads[None, :]).sum(axis=1)
    lever = np.linalg.norm(vertices[None, :, :] - pivots[:, None, :], axis=2).max(axis=1)
    return float(min(np.min(moment / np.maximum(lever, 1e-12)), loads.sum()))


__all__ = ["Bound", "Need", "bound", "bounds", "Footprint", "carried_off", "contact_friction_n", "cup_may_fit", "footprint", "largest_cup", "need"]
