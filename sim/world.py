"""A headless pybullet world built once from a scene and its task, reset between trials.

The world keeps the scene's axes (no rotation) and converts its unit to metres
(``analogy.frames.UNITS``); gravity is -9.81 m/s^2 along the scene's up axis.

Bodies (one per scene object, in file order):

- ``[scene] static`` objects: mass 0; a closed convex one (a shelf board, a wall)
  collides as its convex hull, because Bullet makes one contact point per triangle
  and step and a book standing on a two-triangle board rocks; any other (concave, or
  not closed, as most CAD and scan meshes are: a shelf with open bins, a table with an
  open underside) as its triangle mesh, split by the way its faces face
  (:func:`sim.geometry.facing_groups`) so that a thin sheet's underside does not take
  the contact points of the faces a book stands on (``PhysicsParams.static_shape``
  = "mesh" uses the triangle mesh for every static object);
- every other object: mass = volume x density (or its [physics.objects] mass),
  collision shape = the convex hull when the mesh is convex, else a convex
  decomposition (pybullet's V-HACD in a temporary directory, pieces snapped back
  onto the surface) as a body with one fixed link per extra piece. A mesh that is
  not closed is first made solid (:func:`solid`: its holes filled, else its convex
  hull), with a warning naming it.

Bullet grows every convex shape by its collision margin (1 mm by default, which
lifts a book 2 mm off its shelf and pushes touching books apart); every hull is
shrunk by its margin (``PhysicsParams.margin_mm``, 0.1 mm; links keep
pybullet's default, which cannot be changed, and are shrunk by that), so
touching objects stay touching. A body's frame is its centre of mass with its
principal axes. :meth:`World.pose` converts back: the rigid motion
(R, t) taking the object's vertices *as written in the scene file* to where they
are now, ``v' = R v + t`` in scene units and the scene frame.

A scene reconstructed from point clouds (objects with a measured ``noise``,
:mod:`analogy.clouds`) is a measurement: before settling it is refined
(:meth:`World._refine`): overlaps of its objects no deeper than
``refine_sigmas`` x their noise are taken apart along the least-penetration
direction and objects that far above their support are set down onto it; its
objects may then drift up to that bound while settling, and the settled
poses are the start of every trial (``refined``: name -> mm moved before
settling).

Contacts are solved by Bullet's Dantzig LCP solver (exact, its cost per step the cube of
an island's contact rows) when the largest contact island at the file pose has at most
``PhysicsParams.dantzig_max_pairs`` touching pairs (``island_pairs``), else by sequential
impulses; a world that these leave moving is built again under Dantzig
(``PhysicsParams.solver`` "auto"; ``physics.solver`` names the one in use).

Building settles the scene (``settle_s``) and checks that it is at rest: the
motion died out (over the last ``settle_window_s`` every object's drift rate
and final speed under ``settle_rate_fraction`` x the scene's diagonal per
second), and no object drifted more than its allowance (``settle_fraction`` x
the diagonal x its support depth, the layers of a pile under it) or turned more
than ``settle_deg``. When that fails only because objects are still moving
(none turned too far; an object that fell or was pushed out of an overlap
lies still and is refused at once), settling goes on in further windows, up
to ``settle_max_s``, while the scene's fastest rate keeps falling by
``settle_decay`` per window, and the scene is accepted once every criterion
holds: Bullet's contact manifold now and then drops a corner of a face
contact and the object rocks for ~0.3 s before it is pushed back, and a
scene caught in such a burst at ``settle_s`` is not moving for good. A scene
at rest after ``settle_s`` is never settled further. Otherwise
UnstableSceneError names the objects and why (``strict=False`` keeps the
world and reports ``drift``, ``rest`` and ``settled_s``).
The settled state is saved; :meth:`World.reset` restores it (pybullet
``restoreState``), which is cheap and gives the same result as a fresh world.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analogy.boxes import extent_along
from analogy.frames import FACE_INDEX, UNITS, scene_normals
from analogy.hull import hull_3d
from analogy.mesh import is_closed_oriented, merged
from analogy.models import load_bodies, place_body
from analogy.oriented import OrientedBox, scene_box
from analogy.errors import SceneFileError, TaskFileError
from analogy.scene import Scene, SceneObject
from analogy.task import Task, check_task
from analogy.transfer import closest_surface_point

from . import geometry
from ._bullet import p, quiet
from .errors import UnstableSceneError
from .params import MAX_BODIES, MAX_DYNAMIC_BODIES, M_PER_MM, MM_PER_M, PhysicsParams

log = logging.getLogger(__name__)

#: Collision filter groups (bits of a 31-bit int): effectors, the target, and one bit
#: per other object (object i of the file gets bit 2 + i % 29, shared beyond 29
#: objects). Everything collides with everything (MASK_ALL) except that a spatula
#: blade leaves out the bits of the objects it slides on; the goal check's rays
#: see only SCENE_MASK (never the target or an effector).
GROUP_EFFECTOR = 1
GROUP_TARGET = 2
_OBJECT_BITS = 29
MASK_ALL = (1 << 31) - 1
SCENE_MASK = MASK_ALL & ~(GROUP_EFFECTOR | GROUP_TARGET)


def object_group(index: int) -> int:
    """Collision group bit of the non-target object at ``index`` in the file."""
    return 1 << (2 + index % _OBJECT_BITS)


#: A contact supports an object when its normal is within 60 degrees of up (cos 60 = 0.5).
SUPPORT_COS = 0.5


@dataclass(frozen=True)
class Contact:
    """One contact point of a body with another in the last step (metres, newtons, world frame).

    other     pybullet id of the other body
    position  (3,) the point on the body
    normal    (3,) unit normal pointing from the other body into this one
    normal_n  the normal force (>= 0)
    force     (3,) the whole contact force on this body: normal and friction (pybullet reports
              friction as the force on the lower id of the pair whichever body is asked for; it is
              turned onto this body here, a test pins it: tests/sim/test_cup.py)
    """

    other: int
    position: tuple
    normal: tuple
    normal_n: float
    force: tuple


@dataclass(frozen=True)
class Rest:
    """How one object ended its settling: support depth, drift rate and speed (mm/s), why it is not at rest ("" = it is)."""

    depth: int
    rate_mm_s: float
    speed_mm_s: float
    why: str = ""


#: Standard gravity (m/s^2), along -up.
GRAVITY_M_S2 = 9.81

#: Mass of each extra link of a decomposed (concave) body, as a fraction of
#: the body's mass: the base carries the real mass and inertia, links only carry
#: collision shapes.
_LINK_MASS_FRACTION = 1e-6

#: V-HACD's voxel budget: its pieces stand out of the mesh by about a voxel, and
#: are snapped back onto the surface anyway, so a coarse grid (0.6 s for an L) will do.
VHACD_RESOLUTION = 100_000


@dataclass(frozen=True, eq=False)
class Body:
    """One scene object in the world.

    uid     pybullet body id
    mass    kg (0 for static objects)
    com     (3,) centre of mass at the file pose, metres, world (= scene axes)
    axes    (3, 3) body axes at the file pose (columns), world
    lower, upper  (3,) the object's AABB in the file, scene units
    """

    name: str
    uid: int
    static: bool
    mass: float
    com: np.ndarray
    axes: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    obj: SceneObject
    parts: int = 1
    group: int = 0

    @property
    def center(self) -> np.ndarray:
        """(3,) centre of the file AABB, scene units."""
        return (self.lower + self.upper) / 2.0

    @property
    def half_size(self) -> np.ndarray:
        """(3,) half sizes of the file AABB, scene units."""
        return (self.upper - self.lower) / 2.0


class World:
    """A pybullet DIRECT client holding one scene, settled and saved.

    scene    analogy.scene.Scene (its unit and up axis are used)
    task     analogy.task.Task (static objects, target, [physics] table)
    physics  PhysicsParams; default ``PhysicsParams.from_task(task)``
    strict   raise UnstableSceneError when the scene does not settle

    Attributes: ``bodies`` (tuple of Body, file order), ``target`` (Body or
    None), ``drift`` (name -> (mm, deg) moved while settling, dynamic objects),
    ``rest`` (name -> Rest: support depth, final drift rate and speed, why not at rest),
    ``refined`` (name -> mm a reconstructed object was moved before settling, see :meth:`_refine`),
    ``island_pairs`` (touching pairs of the largest contact island at the file pose, which chooses the solver),
    ``settled_s`` (simulated seconds of settling: ``settle_s``, or more while the motion was dying out),
    ``rest_contacts`` (uid -> its :class:`Contact` points in the settled scene, dynamic objects),
    ``build_s`` (wall seconds to build and settle), ``scale`` (metres per scene
    unit), ``up`` (3,) scene up axis.
    """

    def __init__(self, scene: Scene, task: Task, physics: PhysicsParams | None = None, *, strict: bool = True):
        start = time.perf_counter()
        check_task(task, scene.names)
        _check_body_count(scene, task)
        self.physics = physics if physics is not None else PhysicsParams.from_task(task)
        _check_object_names(task, self.physics, scene.names)
        self.scene = scene
        self.task = task
        self.scale = UNITS[scene.unit]
        self.up = scene_normals(scene.up)[FACE_INDEX["top"]].astype(np.float64)
        self.client = p.connect(p.DIRECT)
        self._closed = False
        self._state = None
        self._boxes = {}  # name -> OrientedBox at the file pose (see box)
        try:
            auto = self.physics.solver == "auto"
            self._populate()
            if auto and self.physics.solver == "pgs" and any(r.why for r in self.rest.values()):
                log.info("%s: not at rest under sequential impulses (%d touching pairs): built again under Dantzig",
                         scene.path.name, self.island_pairs)
                self._populate("dantzig")
            tol = (self.settle_tolerance_mm, self.physics.settle_deg)
            unstable = {n: self.drift[n] for n, r in self.rest.items() if r.why}
            if unstable and strict:
                why = {n: self.rest[n].why for n in unstable}
                raise UnstableSceneError(scene.path.name, unstable, tol, why, self.settle_rate_mm_s)
            self.rest_contacts = {b.uid: self.contacts(b.uid) for b in self.bodies if not b.static}
            self._state = p.saveState(physicsClientId=self.client)
        except BaseException:
            self.close()
            raise
        self.build_s = time.perf_counter() - start

    @property
    def diagonal_m(self) -> float:
        """Diagonal of the whole scene's bounding box (m): the scene's size."""
        lows = np.min([o.box.lower for o in self.scene.objects], axis=0)
        highs = np.max([o.box.upper for o in self.scene.objects], axis=0)
        return float(np.linalg.norm(highs - lows)) * self.scale

    @property
    def settle_tolerance_mm(self) -> float:
        """How far (mm) an object on furniture may move while settling: settle_fraction x the scene's diagonal
        (an object k layers up a pile: k times this)."""
        return self.physics.settle_fraction * self.diagonal_m * MM_PER_M

    @property
    def settle_rate_mm_s(self) -> float:
        """The drift rate and speed (mm/s) under which motion counts as died out: settle_rate_fraction x diagonal / s."""
        return self.physics.settle_rate_fraction * self.diagonal_m * MM_PER_M

    # ------------------------------------------------------------------ lifecycle
    def close(self) -> None:
        """Disconnect the pybullet client (idempotent)."""
        if not getattr(self, "_closed", True):
            self._closed = True
            try:
                p.disconnect(physicsClientId=self.client)
            except Exception:  # already gone: nothing to release
                pass

    def __enter__(self) -> "World":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):
        self.close()

    def reset(self) -> None:
        """Back to the settled, untouched scene (pybullet restoreState)."""
        p.restoreState(self._state, physicsClientId=self.client)

    # ------------------------------------------------------------------ building
    def _populate(self, solver: str | None = None) -> None:
        """A fresh simulation of the scene (:meth:`_configure`), its bodies made, contacts solved by ``solver``
        (default :meth:`_chosen_solver`), refined and settled."""
        self._configure()
        scene, task = self.scene, self.task
        self.bodies = tuple(
            self._make_body(obj, obj.name in task.static, GROUP_TARGET if obj.name == task.target else object_group(i))
            for i, obj in enumerate(scene.objects)
        )
        self._by_name = {b.name: b for b in self.bodies}
        self._by_uid = {b.uid: b for b in self.bodies}
        self.target = self._by_name.get(task.target) if task.target else None
        self.island_pairs = self._largest_island_pairs()
        self._use_solver(solver or self._chosen_solver())
        self.refined = self._refine()
        self.drift, self.rest = self._settle()

    def _configure(self) -> None:
        """A fresh simulation with the world's engine parameters. File caching is on: pybullet keeps, per
        physics client, each model file (URDF and its meshes) it has read, so a world reads a file once
        however many objects load it (the 10 blocks of a Jenga tower share one URDF: 8x faster to load),
        and a world built again in the same client loads what it loaded the first time."""
        c = self.client
        p.resetSimulation(physicsClientId=c)
        p.setPhysicsEngineParameter(
            fixedTimeStep=self.physics.time_step_s,
            numSolverIterations=self.physics.solver_iterations,
            numSubSteps=0,
            deterministicOverlappingPairs=1,
            solverResidualThreshold=self.physics.solver_residual,
            enableFileCaching=1,
            physicsClientId=c,
        )
        gravity = -GRAVITY_M_S2 * self.up
        p.setGravity(*gravity.tolist(), physicsClientId=c)

    # ------------------------------------------------------------------ the contact solver
    def _largest_island_pairs(self) -> int:
        """Touching pairs of the largest contact island at the file pose (before any step).

        An island is what Bullet solves as one problem: dynamic objects linked by contacts (a
        static object links nothing); its pairs are those touching (within ``settle_tolerance_mm``)
        with one of its objects, static ones included. Read-only: getClosestPoints on pairs whose
        file AABBs come that close.
        """
        reach = self.settle_tolerance_mm / (MM_PER_M * self.scale)  # scene units
        lows = np.array([b.lower for b in self.bodies]) - reach
        highs = np.array([b.upper for b in self.bodies]) + reach
        root = list(range(len(self.bodies)))

        def find(i: int) -> int:
            while root[i] != i:
                root[i] = root[root[i]]
                i = root[i]
            return i

        owners = []  # per touching pair, a dynamic object of it
        near = ((i, j) for i in range(len(self.bodies))  # one row at a time: memory linear in the objects
                for j in i + 1 + np.flatnonzero(np.all((lows[i] <= highs[i + 1:]) & (lows[i + 1:] <= highs[i]), axis=1)))
        for i, j in near:
            a, b = self.bodies[i], self.bodies[j]
            if (a.static and b.static) or not p.getClosestPoints(a.uid, b.uid, reach * self.scale, physicsClientId=self.client):
                continue
            owners.append(j if a.static else i)
            if not (a.static or b.static):
                root[find(i)] = find(j)
        pairs = {}
        for i in owners:
            pairs[find(i)] = pairs.get(find(i), 0) + 1
        return max(pairs.values(), default=0)

    def _chosen_solver(self) -> str:
        """The solver this world starts with: the given one, or for "auto" "dantzig" up to
        ``dantzig_max_pairs`` touching pairs in the largest island, "pgs" beyond (PhysicsParams)."""
        if self.physics.solver != "auto":
            return self.physics.solver
        return "dantzig" if self.island_pairs <= self.physics.dantzig_max_pairs else "pgs"

    def _use_solver(self, solver: str) -> None:
        """Solve contacts with ``solver`` from now on; ``physics.solver`` says which."""
        if solver == "dantzig":
            with quiet():  # pybullet prints the solver switch
                p.setPhysicsEngineParameter(
                    constraintSolverType=p.CONSTRAINT_SOLVER_LCP_DANTZIG, globalCFM=self.physics.solver_cfm,
                    physicsClientId=self.client,
                )
        self.physics = dataclasses.replace(self.physics, solver=solver)

    def _make_body(self, obj: SceneObject, static: bool, group: int) -> Body:
        if obj.model is not None:
            body = self._make_model(obj, static or obj.model.static, group)
        else:
            body = self._make_static(obj, group) if static else self._make_dynamic(obj, group)
        for link in range(-1, body.parts - 1):
            p.setCollisionFilterGroupMask(body.uid, link, group, MASK_ALL, physicsClientId=self.client)
        return body

    def _visual(self, vertices_m: np.ndarray, obj: SceneObject) -> int:
        color = list(obj.color) if obj.color is not None else [0.7, 0.7, 0.7]
        return p.createVisualShape(
            p.GEOM_MESH,
            vertices=vertices_m.tolist(),
            indices=obj.faces.ravel().tolist(),
            rgbaColor=color + [1.0],
            physicsClientId=self.client,
        )

    def _make_static(self, obj: SceneObject, group: int) -> Body:
        c = self.client
        vertices = obj.vertices * self.scale
        margin = 0.0
        if self.physics.static_shape == "auto" and geometry.is_convex(vertices, obj.faces):
            shape, margin = self._hull_shape(vertices, obj.faces, self.physics.margin_mm * M_PER_MM, obj.name)
        else:
            shape = self._mesh_shape(vertices, obj.faces)
        uid = p.createMultiBody(0.0, shape, self._visual(vertices, obj), physicsClientId=c)
        if not p.getCollisionShapeData(uid, -1, physicsClientId=c):
            raise RuntimeError(f"{obj.name}: pybullet made its static body without a collision shape")
        p.changeDynamics(uid, -1, collisionMargin=margin, physicsClientId=c, **self._contact(obj.name))
        box = obj.box
        return Body(obj.name, uid, True, 0.0, np.zeros(3), np.eye(3), box.lower, box.upper, obj, group=group)

    def _mesh_shape(self, vertices_m: np.ndarray, faces: np.ndarray) -> int:
        """A static triangle-mesh collision shape (metres, world): one compound of triangle meshes, its
        faces split by the way they face (:func:`sim.geometry.facing_groups`), so that each group has
        contact points of its own. pybullet takes a compound of triangle meshes only from files: each
        group is written as an OBJ to a temporary directory that is deleted afterwards."""
        groups = geometry.facing_groups(vertices_m, faces)
        with tempfile.TemporaryDirectory(prefix="analogy-mesh-") as tmp:
            names = []
            for k, group in enumerate(groups):
                used, local = np.unique(group, return_inverse=True)
                lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in vertices_m[used]]
                lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in local.reshape(-1, 3)]
                path = Path(tmp) / f"faces-{k}.obj"
                path.write_text("\n".join(lines) + "\n", encoding="ascii")
                names.append(str(path))
            shape = p.createCollisionShapeArray([p.GEOM_MESH] * len(names), fileNames=names,
                                                flags=[p.GEOM_FORCE_CONCAVE_TRIMESH] * len(names),
                                                physicsClientId=self.client)
        if shape < 0:  # never a body that nothing touches
            raise RuntimeError(f"pybullet could not make the triangle-mesh shape of {len(faces)} faces")
        return shape

    def _make_model(self, obj: SceneObject, static: bool, group: int) -> Body:
        """The body of a robotics model (URDF, SDF, MJCF: :mod:`analogy.models`), loaded by pybullet's own
        loader and placed as the reader placed it, so its collision shapes are where the object's triangles
        are. Mass, inertia and friction are the model's (pybullet computes the inertia from the collision
        shapes, as it does unless told to read the file's), the friction taken as the object's
        coefficient (each body gets its square root, so two such objects touch with it); the task's
        [physics.objects."NAME"] mass and friction override them, and rolling and spinning friction and
        restitution are [physics]'s. Its pose at load is the file pose of the object's vertices."""
        c = self.client
        ref = obj.model
        uids = load_bodies(p, c, ref.file, ref.kind, static)
        uid = uids[ref.body]
        for other in uids:  # a file of several bodies is loaded once per object: keep this one
            if other != uid:
                p.removeBody(other, physicsClientId=c)
        place_body(p, c, uid, ref.placement)
        links = p.getNumJoints(uid, physicsClientId=c)
        override = self.physics.object(obj.name)
        contact = self._contact(obj.name)
        if override.friction is None:
            contact["lateralFriction"] = math.sqrt(p.getDynamicsInfo(uid, -1, physicsClientId=c)[1])
        mass = 0.0
        for link in range(-1, links):
            if static:
                p.changeDynamics(uid, link, mass=0.0, physicsClientId=c)
            p.changeDynamics(uid, link, activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=c, **contact)
            mass += p.getDynamicsInfo(uid, link, physicsClientId=c)[0]
        if override.mass is not None and not static:
            scale = override.mass / mass
            for link in range(-1, links):
                info = p.getDynamicsInfo(uid, link, physicsClientId=c)
                p.changeDynamics(uid, link, mass=info[0] * scale, localInertiaDiagonal=[x * scale for x in info[2]],
                                 physicsClientId=c)
            mass = override.mass
        position, quaternion = p.getBasePositionAndOrientation(uid, physicsClientId=c)
        box = obj.box
        return Body(obj.name, uid, static, 0.0 if static else float(mass), np.asarray(position, dtype=np.float64),
                    geometry.matrix_from_quaternion(quaternion), box.lower, box.upper, obj, parts=links + 1, group=group)

    def _object_value(self, name: str, key: str) -> float:
        value = getattr(self.physics.object(name), key)
        return float(getattr(self.physics, key) if value is None else value)

    def _contact(self, name: str) -> dict:
        """changeDynamics contact coefficients of an object: Bullet multiplies those of the two
        bodies in a contact, so each body gets the square root and equal objects touch with the value."""
        keys = {"lateralFriction": "friction", "rollingFriction": "rolling_friction",
                "spinningFriction": "spinning_friction", "restitution": "restitution"}  # fmt: skip
        return {arg: math.sqrt(self._object_value(name, key)) for arg, key in keys.items()}

    def _make_dynamic(self, obj: SceneObject, group: int) -> Body:
        c = self.client
        margin = self.physics.margin_mm * M_PER_MM
        vertices, faces = solid(obj.vertices * self.scale, obj.faces, obj.name)
        volume, com, inertia = geometry.mass_properties(vertices, faces)
        override = self.physics.object(obj.name)
        mass = override.mass if override.mass is not None else volume * self._object_value(obj.name, "density")
        moments, axes = geometry.principal_frame(inertia * (mass / volume))
        local = (obj.vertices * self.scale - com) @ axes  # body frame: centre of mass, principal axes
        if geometry.is_convex(vertices, faces):
            shapes = [self._hull_shape((vertices - com) @ axes, faces, margin, obj.name)]
        else:
            parts = convex_parts(vertices, faces)
            log.info("%s is concave: %d convex parts", obj.name, len(parts))
            # pybullet cannot change the margin of a link's shape: links keep its default,
            # so their pieces are shrunk by that instead
            margins = [margin] + [self._link_margin()] * (len(parts) - 1)
            shapes = [self._hull_shape((part - com) @ axes, f, m, obj.name) for (part, f), m in zip(parts, margins)]
        kwargs = {}
        if len(shapes) > 1:
            n = len(shapes) - 1
            kwargs = dict(
                linkMasses=[mass * _LINK_MASS_FRACTION] * n,
                linkCollisionShapeIndices=[s for s, _ in shapes[1:]],
                linkVisualShapeIndices=[-1] * n,
                linkPositions=[[0.0, 0.0, 0.0]] * n,
                linkOrientations=[[0.0, 0.0, 0.0, 1.0]] * n,
                linkInertialFramePositions=[[0.0, 0.0, 0.0]] * n,
                linkInertialFrameOrientations=[[0.0, 0.0, 0.0, 1.0]] * n,
                linkParentIndices=[0] * n,
                linkJointTypes=[p.JOINT_FIXED] * n,
                linkJointAxis=[[0.0, 0.0, 1.0]] * n,
            )
        uid = p.createMultiBody(
            baseMass=mass,
            baseCollisionShapeIndex=shapes[0][0],
            baseVisualShapeIndex=self._visual(local, obj),
            basePosition=com.tolist(),
            baseOrientation=geometry.quaternion_from_matrix(axes).tolist(),
            physicsClientId=c,
            **kwargs,
        )
        for link in range(-1, len(shapes) - 1):
            p.changeDynamics(
                uid, link, activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=c, **self._contact(obj.name)
            )
        p.changeDynamics(uid, -1, collisionMargin=shapes[0][1], physicsClientId=c)
        p.changeDynamics(uid, -1, localInertiaDiagonal=np.maximum(moments, 1e-12).tolist(), physicsClientId=c)
        box = obj.box
        return Body(obj.name, uid, False, float(mass), com, axes, box.lower, box.upper, obj, parts=len(shapes), group=group)

    def _hull_shape(self, points: np.ndarray, faces: np.ndarray, margin: float, name: str) -> tuple[int, float]:
        """A convex-hull collision shape of a convex mesh (metres, body frame) and its margin."""
        hull = geometry.shrink_hull(points, faces, margin)
        used = margin
        while hull is None and used > 1e-7:
            used /= 4.0  # too thin for the margin: a smaller one
            hull = geometry.shrink_hull(points, faces, used)
        if hull is None:  # thinner than any margin we would shrink by: keep the raw points
            hull = np.asarray(points, dtype=np.float64)
        if used != margin:
            log.info("%s is thin: collision margin %.3g mm instead of %.3g mm", name, used * MM_PER_M, margin * MM_PER_M)
        shape = p.createCollisionShape(p.GEOM_MESH, vertices=hull.tolist(), physicsClientId=self.client)
        return shape, used

    def _link_margin(self) -> float:
        """The collision margin (m) pybullet gives a link's convex shape, measured once on a probe body."""
        if getattr(self, "_link_margin_m", None) is None:
            c = self.client
            cube = np.array([[x, y, z] for x in (-0.01, 0.01) for y in (-0.01, 0.01) for z in (-0.01, 0.01)])
            shape = p.createCollisionShape(p.GEOM_MESH, vertices=cube.tolist(), physicsClientId=c)
            probe = p.createMultiBody(
                1.0, shape, basePosition=[0, -1000, 0], linkMasses=[1.0], linkCollisionShapeIndices=[shape],
                linkVisualShapeIndices=[-1], linkPositions=[[0, 0, 0]], linkOrientations=[[0, 0, 0, 1]],
                linkInertialFramePositions=[[0, 0, 0]], linkInertialFrameOrientations=[[0, 0, 0, 1]],
                linkParentIndices=[0], linkJointTypes=[p.JOINT_FIXED], linkJointAxis=[[0, 0, 1]], physicsClientId=c,
            )  # fmt: skip
            self._link_margin_m = float(p.getDynamicsInfo(probe, 0, physicsClientId=c)[-1])
            p.removeBody(probe, physicsClientId=c)
        return self._link_margin_m

    def noise_m(self, body: Body) -> float | None:
        """The measured noise (m, one standard deviation) of a reconstructed object, None for a modelled one."""
        return None if body.obj.noise is None else float(body.obj.noise) * self.scale

    def _refine(self) -> dict:
        """Physics-based scene refinement of the reconstructed objects (``SceneObject.noise`` set), before
        settling: name -> (mm) how far each was moved. See ``PhysicsParams.refine_sigmas``.

        Overlaps first (a few rounds, every pair with a reconstructed dynamic object): a pair that
        interpenetrates by at most ``refine_sigmas`` x the larger noise of the two is taken apart along
        Bullet's contact normal (the least-penetration direction): a resting contact (normal within 60
        degrees of up) by moving the upper object, a side contact by moving both dynamic objects half
        way. Then, from the lowest up, an object whose support (anything under it, normal within 60
        degrees of up) is at most that far below is set down onto it; then overlaps again. Deeper
        overlaps and higher gaps are left to the at-rest check (a real overlap, a floating object).
        """
        reach = {b.name: self.physics.refine_sigmas * self.noise_m(b) for b in self.bodies
                 if not b.static and self.noise_m(b)}
        if not reach:
            return {}
        start = {b.name: self._position(b) for b in self.bodies if b.name in reach}
        self._separate(reach)
        for b in sorted((b for b in self.bodies if b.name in reach), key=lambda b: (self.lowest(b), b.name)):
            gaps = [pt[8] for o in self.bodies if o is not b
                    for pt in p.getClosestPoints(b.uid, o.uid, reach[b.name], physicsClientId=self.client)
                    if float(np.dot(pt[7], self.up)) > SUPPORT_COS]
            if gaps and min(gaps) > 0.0:
                self._shift(b, -min(gaps) * self.up)
        self._separate(reach)
        return {n: round(float(np.linalg.norm(self._position(self._by_name[n]) - x)) * MM_PER_M, 6)
                for n, x in start.items()}

    def _separate(self, reach: dict, rounds: int = 8) -> None:
        """Take apart the shallow overlaps of reconstructed objects (see :meth:`_refine`)."""
        c = self.client
        pairs = [(a, b) for i, a in enumerate(self.bodies) for b in self.bodies[i + 1:]
                 if (a.name in reach or b.name in reach) and not (a.static and b.static)]
        for _ in range(rounds):
            moves = {}
            for a, b in pairs:
                points = p.getClosestPoints(a.uid, b.uid, 0.0, physicsClientId=c)
                if not points:
                    continue
                deepest = min(points, key=lambda pt: pt[8])
                depth = -float(deepest[8])
                if depth <= 0.0 or depth > max(reach.get(a.name, 0.0), reach.get(b.name, 0.0)):
                    continue
                normal = np.asarray(deepest[7], dtype=np.float64)  # on b, pointing at a
                if abs(float(normal @ self.up)) > SUPPORT_COS and not (a if normal @ self.up > 0 else b).static:
                    movers = [(a, 1.0)] if normal @ self.up > 0 else [(b, -1.0)]  # the upper one
                else:
                    movers = [(x, sign) for x, sign in ((a, 1.0), (b, -1.0)) if not x.static]
                for body, sign in movers:
                    moves.setdefault(body.name, [body, np.zeros(3)])[1] += sign * normal * depth / len(movers)
            if not moves:
                break
            for body, shift in moves.values():
                self._shift(body, shift)

    def _position(self, body: Body) -> np.ndarray:
        return np.asarray(p.getBasePositionAndOrientation(body.uid, physicsClientId=self.client)[0], dtype=np.float64)

    def _shift(self, body: Body, shift_m: np.ndarray) -> None:
        """Move a body by ``shift_m`` (3,) metres, keeping its orientation."""
        position, orientation = p.getBasePositionAndOrientation(body.uid, physicsClientId=self.client)
        p.resetBasePositionAndOrientation(body.uid, (np.asarray(position) + shift_m).tolist(), orientation,
                                          physicsClientId=self.client)

    def _settle(self) -> tuple[dict, dict]:
        """Settle; (drift: name -> (mm, deg) since the file, rest: name -> Rest), dynamic objects.

        ``settle_s`` first, judged over its last ``settle_window_s``; then, only while the check fails
        because objects are still moving (:meth:`_still_settling`), further windows up to
        ``settle_max_s`` while the scene's largest rate keeps falling by ``settle_decay``
        (``PhysicsParams``). ``settled_s`` is the simulated time it took.
        """
        dt = self.physics.time_step_s
        total = int(round(self.physics.settle_s / dt))
        window = max(1, min(total, int(round(self.physics.settle_window_s / dt))))
        longest = int(round(self.physics.settle_max_s / dt))
        self.step(total - window)
        dynamic = [b for b in self.bodies if not b.static]
        drift, rest = self._settle_window(dynamic, window)
        steps = total
        while steps + window <= longest and self._still_settling(drift, rest):
            before = _fastest(rest)
            drift, rest = self._settle_window(dynamic, window)
            steps += window
            if _fastest(rest) > self.physics.settle_decay * before:  # not dying out: judged as it is
                rest = self._noted(rest, f"settled {steps * dt:.2f} s: its motion is not dying out (the scene's "
                                         f"fastest {before:.2f} mm/s, then {_fastest(rest):.2f} mm/s)")
                break
        else:
            if steps > total and self._still_settling(drift, rest):
                rest = self._noted(rest, f"settled {steps * dt:.2f} s, the most (settle_max_s)")
        self.settled_s = steps * dt
        return drift, rest

    def _settle_window(self, dynamic: list, window: int) -> tuple[dict, dict]:
        """Step ``window`` steps; (drift, rest) of the ``dynamic`` bodies at its end (rates over the window)."""
        dt = self.physics.time_step_s
        before = {b.name: np.asarray(p.getBasePositionAndOrientation(b.uid, physicsClientId=self.client)[0]) for b in dynamic}
        self.step(window)
        drift = {b.name: self.moved(b) for b in dynamic}
        depth = self.support_depths()
        rest = {}
        for b in dynamic:
            now = np.asarray(p.getBasePositionAndOrientation(b.uid, physicsClientId=self.client)[0])
            rate = float(np.linalg.norm(now - before[b.name])) / (window * dt) * MM_PER_M
            speed = float(np.linalg.norm(p.getBaseVelocity(b.uid, physicsClientId=self.client)[0])) * MM_PER_M
            rest[b.name] = self._rest(drift[b.name], depth.get(b.name, 1), rate, speed, self.noise_m(b))
        return drift, rest

    def _still_settling(self, drift: dict, rest: dict) -> bool:
        """Whether the at-rest check failed only because objects are still moving: some object is not at
        rest, and every such object is faster than the rate limit and turned no more than ``settle_deg``.
        An object that fell or was pushed out of an overlap lies still (its drift is final: refused); one
        turned too far is tipping (refused); one still moving may be caught mid-way (see ``settle_max_s``)."""
        failing = [n for n, r in rest.items() if r.why]
        limit = self.settle_rate_mm_s
        return bool(failing) and all(
            max(rest[n].rate_mm_s, rest[n].speed_mm_s) > limit and drift[n][1] <= self.physics.settle_deg for n in failing
        )

    @staticmethod
    def _noted(rest: dict, note: str) -> dict:
        """``rest`` with ``note`` (why settling stopped) added to the reason of each object not at rest."""
        return {n: dataclasses.replace(r, why=f"{r.why}; {note}") if r.why else r for n, r in rest.items()}

    def _rest(self, drift: tuple, depth: int, rate: float, speed: float, noise_m: float | None = None) -> "Rest":
        """Whether one object is at rest after settling (see the module), and why not; ``noise_m``: the
        measured noise of a reconstructed object (its drift may reach ``refine_sigmas`` x that)."""
        allowed = self.settle_tolerance_mm * depth
        measured = self.physics.refine_sigmas * noise_m * MM_PER_M if noise_m else 0.0
        limit = self.settle_rate_mm_s
        why = []
        if drift[0] > max(allowed, measured):
            if measured > allowed:
                why.append(f"drifted {drift[0]:.2f} mm (allowed {measured:.2f} mm: {self.physics.refine_sigmas:g} x "
                           f"its scan's noise {noise_m * MM_PER_M:.2f} mm)")
            else:
                why.append(f"drifted {drift[0]:.2f} mm (allowed {allowed:.2f} mm at support depth {depth})")
        if drift[1] > self.physics.settle_deg:
            why.append(f"turned {drift[1]:.2f} deg (allowed {self.physics.settle_deg:g} deg)")
        if max(rate, speed) > limit:
            why.append(f"still moving at {max(rate, speed):.2f} mm/s (at rest below {limit:.2f} mm/s)")
        return Rest(depth, round(rate, 6), round(speed, 6), "; ".join(why))

    def support_depths(self) -> dict:
        """name -> support depth of every dynamic object: 1 + the deepest object it rests on (static: 0).

        An object rests on another where they touch with the contact normal within 60 degrees
        of up (the other one below); an object touching nothing from below counts as 1.
        """
        dynamic = [b for b in self.bodies if not b.static]
        below = {b.name: set() for b in dynamic}
        for b in dynamic:
            for pt in p.getContactPoints(bodyA=b.uid, physicsClientId=self.client):
                other = self._by_uid.get(pt[2])
                if other is None or other is b:
                    continue
                if float(np.dot(pt[7], self.up)) > SUPPORT_COS:  # normal on the other one, pointing at b
                    below[b.name].add(other)
        depth = {b.name: 1 for b in dynamic}
        for _ in range(len(dynamic)):  # relax: a pile of n objects needs at most n passes
            changed = False
            for b in dynamic:
                d = 1 + max((0 if o.static else depth[o.name] for o in below[b.name]), default=0)
                if d != depth[b.name] and d <= len(dynamic):
                    depth[b.name], changed = d, True
            if not changed:
                break
        return depth

    def riders(self, body: Body) -> tuple[Body, ...]:
        """The dynamic objects ``body`` carries in the settled scene, file order: each rests on ``body`` or
        on another of them and on nothing else (every contact that holds it up, its normal within 60
        degrees of up with a normal force, is with one of them), so a rigid move of ``body`` that tips
        nothing takes them along: the boxes stacked on the target of a pile. An estimate for the trial
        order and the automatic stroke (sim.goal.goal_travel_m), never for a bound."""
        below = {}
        for b in self.bodies:
            if b.static or b is body:
                continue
            below[b.uid] = {c.other for c in self.rest_contacts.get(b.uid, ())
                            if c.normal_n > 0.0 and float(np.dot(c.normal, self.up)) > SUPPORT_COS}
        carried = {body.uid}
        grown = True
        while grown:
            grown = False
            for uid, supports in below.items():
                if uid not in carried and supports and supports <= carried:
                    carried.add(uid)
                    grown = True
        return tuple(b for b in self.bodies if b.uid in carried and b is not body)

    # ------------------------------------------------------------------ queries
    def body(self, name: str) -> Body:
        """The Body of object ``name`` (KeyError-free: UnknownObjectError from the scene)."""
        if name not in self._by_name:
            self.scene.index(name)  # raises UnknownObjectError with the valid names
        return self._by_name[name]

    def body_of_uid(self, uid: int) -> Body | None:
        """The Body with pybullet id ``uid``, or None (an effector, nothing)."""
        return self._by_uid.get(uid)

    def box(self, body: Body) -> OrientedBox:
        """The object's box at the file pose as the analysis and the goal check use it (its oriented box,
        :func:`analogy.oriented.scene_box`; the AABB for an axis-aligned object), scene units."""
        if body.name not in self._boxes:
            self._boxes[body.name] = scene_box(self.scene, body.name)
        return self._boxes[body.name]

    def extent_mm(self, body: Body, direction) -> float:
        """Full width (mm) of the object's :meth:`box` along ``direction`` (3,), scene frame, any length.

        The box turns with the object: a box turned 33 degrees about up has the width of the unturned
        one along its own turned axes (its AABB, 1.6 times wider along them, gave a pull three times the
        stroke of the unturned scene).
        """
        box = self.box(body)
        return extent_along(box.half_size, box.to_local(direction)) * self.scale * MM_PER_M

    def step(self, n: int) -> None:
        """Advance the simulation ``n`` fixed steps."""
        for _ in range(int(n)):
            p.stepSimulation(physicsClientId=self.client)

    def contacts(self, uid: int) -> tuple[Contact, ...]:
        """The contact points of body ``uid`` in the last step (:func:`contacts`)."""
        return contacts(self.client, uid)

    def fastest_mm_s(self) -> float:
        """The largest speed (mm/s) of any point of any dynamic object now: its centre of mass's speed plus its
        angular speed times its box's half diagonal (an upper bound on its points' speeds), 0 without any."""
        fastest = 0.0
        for b in self.bodies:
            if b.static:
                continue
            linear, angular = p.getBaseVelocity(b.uid, physicsClientId=self.client)
            reach = float(np.linalg.norm(b.half_size)) * self.scale
            fastest = max(fastest, math.hypot(*linear) + math.hypot(*angular) * reach)
        return fastest * MM_PER_M

    def pose(self, body: Body) -> tuple[np.ndarray, np.ndarray]:
        """(R (3, 3), t (3,) scene units): where the file's vertices are now, v' = R v + t."""
        if body.static:
            return np.eye(3), np.zeros(3)
        position, quaternion = p.getBasePositionAndOrientation(body.uid, physicsClientId=self.client)
        rotation = geometry.matrix_from_quaternion(quaternion) @ body.axes.T
        t = (np.asarray(position) - rotation @ body.com) / self.scale
        return rotation, t

    def moved(self, body: Body) -> tuple[float, float]:
        """(mm, degrees): how far the centre of the object's box moved, and how far it turned."""
        rotation, t = self.pose(body)
        shift = rotation @ body.center + t - body.center
        return float(np.linalg.norm(shift) * self.scale * MM_PER_M), geometry.rotation_angle_deg(rotation)

    def lowest(self, body: Body) -> float:
        """Lowest coordinate along up of the object's vertices now, scene units."""
        rotation, t = self.pose(body)
        return float(((body.obj.vertices @ rotation.T + t) @ self.up).min())

    def fallen_off(self) -> bool:
        """Whether some dynamic object is wholly below every static object (its highest point under their
        lowest, along up): nothing is left under it to stop it, so it falls on for as long as it is
        simulated. False in a scene without static objects."""
        fixed = [self.lowest_in_file(b) for b in self.bodies if b.static]  # static: where the file has them
        if not fixed:
            return False
        floor = min(fixed)
        for body in self.bodies:
            if not body.static:
                rotation, t = self.pose(body)
                if float(((body.obj.vertices @ rotation.T + t) @ self.up).max()) < floor:
                    return True
        return False

    def lowest_in_file(self, body: Body) -> float:
        """Lowest coordinate along up of the object's vertices in the file, scene units."""
        return float((body.obj.vertices @ self.up).min())

    def penetration(self, uid_a: int, uid_b: int, distance: float = 0.0) -> float:
        """Deepest overlap (m, >= 0) between two bodies; 0 when they are apart or touch."""
        points = p.getClosestPoints(uid_a, uid_b, distance, physicsClientId=self.client)
        if not points:
            return 0.0
        return max(0.0, -min(pt[8] for pt in points))


def contacts(client: int, uid: int) -> tuple[Contact, ...]:
    """The contact points of body ``uid`` in pybullet client ``client`` in the last step (:class:`Contact`),
    pybullet's order."""
    out = []
    for pt in p.getContactPoints(bodyA=uid, physicsClientId=client):
        sign = 1.0 if uid < pt[2] else -1.0
        normal = tuple(pt[7])
        force = tuple(pt[9] * normal[i] + sign * (pt[10] * pt[11][i] + pt[12] * pt[13][i]) for i in range(3))
        out.append(Contact(pt[2], tuple(pt[5]), normal, float(pt[9]), force))
    return tuple(out)


def _fastest(rest: dict) -> float:
    """The largest drift rate or speed (mm/s) of the objects in ``rest`` (name -> Rest)."""
    return max((max(r.rate_mm_s, r.speed_mm_s) for r in rest.values()), default=0.0)


def _check_body_count(scene: Scene, task: Task) -> None:
    """SceneFileError before anything is built when the scene has more objects, or movable ones, than
    a world may hold (sim.params MAX_BODIES, MAX_DYNAMIC_BODIES: the work would have no useful bound)."""
    movable = len(scene.objects) - len(set(task.static) & set(scene.names))
    for count, most, what, name in ((len(scene.objects), MAX_BODIES, "objects", "MAX_BODIES"),
                                    (movable, MAX_DYNAMIC_BODIES, "movable objects", "MAX_DYNAMIC_BODIES")):
        if count > most:
            raise SceneFileError(scene.path, f"the scene has {count} {what}; the physics simulates at most {most} "
                                             f"(sim.params.{name}): mark furniture [scene] static or split the scene")


def _check_object_names(task: Task, physics: PhysicsParams, names) -> None:
    """TaskFileError when a [physics.objects."NAME"] table names no object of the scene."""
    known = list(names)
    for name, _ in physics.objects:
        if name not in known:
            shown = name if len(name) <= 80 else name[:77] + "..."
            listed = ", ".join(known[:30]) + (", ..." if len(known) > 30 else "")
            raise TaskFileError(
                task.path or task.scene_file, f'[physics.objects."{shown}"] names no object of the scene; objects: {listed}'
            )


def solid(vertices, faces, name: str) -> tuple[np.ndarray, np.ndarray]:
    """A closed mesh for a dynamic object: (vertices (n, 3), faces (m, 3)), same frame and unit.

    A closed mesh is returned as it is. One that is not closed is made solid, with a warning naming
    the object and what was done: its holes filled (:func:`sim.geometry.filled`: a box without its
    lid gets its lid back), or, where they cannot be (a ragged scan, faces wound inconsistently),
    its convex hull (:func:`analogy.hull.hull_3d`), which fills every hollow it has.
    """
    v, f = merged(vertices, faces)
    if is_closed_oriented(f):
        return np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64)
    holes = geometry.boundary_loops(f) if len(f) else None
    closed = geometry.filled(v, f)
    if closed is not None:
        log.warning("%s is not closed: its %d hole(s) were filled (sim.geometry.filled) to make it a solid for "
                    "the physics", name, len(holes or ()))
        return closed
    log.warning("%s is not closed and its holes cannot be filled: it collides and weighs as its convex hull",
                name)
    return hull_3d(v)


def convex_parts(vertices, faces) -> list[tuple[np.ndarray, np.ndarray]]:
    """Convex pieces of a concave closed mesh via pybullet's V-HACD: list of (vertices (k, 3), faces (j, 3)).

    vertices (n, 3), faces (m, 3); the pieces are in the same frame and unit.
    Files go to a temporary directory that is deleted afterwards.
    """
    verts = np.asarray(vertices, dtype=np.float64)
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in verts]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in np.asarray(faces)]
    with tempfile.TemporaryDirectory(prefix="analogy-vhacd-") as tmp:
        src, dst, logf = (str(Path(tmp) / n) for n in ("in.obj", "out.obj", "log.txt"))
        Path(src).write_text("\n".join(lines) + "\n", encoding="ascii")
        with quiet():
            p.vhacd(src, dst, logf, resolution=VHACD_RESOLUTION)
        text = Path(dst).read_text(encoding="ascii", errors="replace") if Path(dst).is_file() else ""
    parts = _obj_parts(text)
    if not parts:  # V-HACD failed: the hull is better than nothing
        log.warning("convex decomposition failed; using the convex hull of the whole mesh")
        return [(verts, np.asarray(faces))]
    triangles = verts[np.asarray(faces)]
    return [(_snap_inside(part, triangles), part_faces) for part, part_faces in parts]


def _snap_inside(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """``points`` (k, 3) with those outside the closed mesh moved to its nearest surface point.

    V-HACD works on voxels, so its pieces stand out of the mesh by up to a voxel
    (0.3 mm on a 100 mm object); snapping takes that back.
    """
    outside = geometry.winding_numbers(points, triangles) < 0.5
    snapped = points.copy()
    for i in np.flatnonzero(outside):
        snapped[i], _, _ = closest_surface_point(points[i], triangles)
    return snapped


def _obj_parts(text: str) -> list[tuple[np.ndarray, np.ndarray]]:
    """The ``o`` groups of V-HACD's OBJ output as (vertices, faces with local indices)."""
    groups, vertices = [], []
    for line in text.splitlines():
        words = line.split()
        if not words:
            continue
        if words[0] == "o":
            groups.append((len(vertices), []))
        elif words[0] == "v":
            vertices.append([float(x) for x in words[1:4]])
        elif words[0] == "f":
            if not groups:
                groups.append((0, []))
            groups[-1][1].append([int(w.split("/")[0]) - 1 for w in words[1:4]])
    all_vertices = np.array(vertices, dtype=np.float64).reshape(-1, 3)
    parts = []
    for first, faces in groups:
        if len(faces) < 4:
            continue
        f = np.array(faces, dtype=np.int64)
        used = np.unique(f)
        remap = np.full(len(all_vertices), -1, dtype=np.int64)
        remap[used] = np.arange(len(used))
        parts.append((all_vertices[used], remap[f]))
    return parts
