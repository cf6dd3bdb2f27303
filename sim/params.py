"""Parameters of the simulation: the world, the robot actions, the goal check.

Three frozen dataclasses with documented defaults, all in physical units
(mm, s, N, kg/m^3, degrees) whatever the scene's unit:

- :class:`PhysicsParams`  how the world is built and settled ([physics] table),
  with per-object overrides ([physics.objects."Object.3"]);
- :class:`ActionParams`   stroke, speed, force limit, effector sizes ([actions]);
- :class:`CheckParams`    exposure fraction / clearance and tolerances ([check]).

Each has ``from_task(task, **overrides)`` (task file first, then keyword
overrides, e.g. from the command line; ``None`` overrides are ignored) and
``with_overrides(**overrides)``. Keys of [actions] and [check] may also be
written in [physics]; the specific table wins. Unknown keys or bad values in a
task file raise TaskFileError naming the key; bad keyword overrides raise
BadValueError.

A task file may say::

    [physics]
    density = 600            # kg/m^3, every dynamic object
    friction = 0.5
    [physics.objects."Object.3"]
    density = 300
    [actions]
    stroke_mm = 60
    force_n = 30
    [check]
    clearance_mm = 15
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields

from analogy.constants import TOL
from analogy.errors import TaskFileError, BadValueError

STATIC_SHAPES = ("auto", "mesh")
SOLVERS = ("dantzig", "pgs", "auto")

#: Keys of a [physics.objects."NAME"] table.
OBJECT_KEYS = ("density", "mass", "friction", "rolling_friction", "spinning_friction", "restitution")


@dataclass(frozen=True)
class ObjectPhysics:
    """Per-object overrides of :class:`PhysicsParams`; None keeps the world default.

    density kg/m^3; mass kg (wins over density); friction and restitution are
    dimensionless, rolling and spinning friction are lengths (m), as in PhysicsParams.
    """

    density: float | None = None
    mass: float | None = None
    friction: float | None = None
    rolling_friction: float | None = None
    spinning_friction: float | None = None
    restitution: float | None = None


@dataclass(frozen=True)
class PhysicsParams:
    """How the pybullet world is built and settled.

    density            kg/m^3 of every dynamic object: mass = mesh volume x density
                       (600: wood, books, packed boxes).
    friction           Coulomb coefficient between two scene objects. pybullet
                       multiplies the coefficients of the two bodies in a contact,
                       so each body gets sqrt(friction): two objects of friction
                       a and b touch with sqrt(a * b). The same rule holds for the
                       three below, static objects included.
    rolling_friction   rolling resistance (m: torque per normal force); 0 lets cylinders roll.
    spinning_friction  torsional friction about the contact normal (m: torque per normal
                       force). 1 mm, a small contact patch's worth: with none, a standing
                       can spins freely about its axis and drifts 0.5 degrees while settling.
    restitution        bounciness, 0 = none.
    time_step_s        fixed physics step (1/240 s, pybullet's default and tested).
    solver_iterations  constraint-solver iterations per step (at most): 70. Sequential impulses
                       ("pgs") need them on a pile: a 12-layer Jenga tower is at rest after 1 s with
                       its fastest block at 1.8 mm/s and 0.98 mm drift at 70, 2.5 mm/s and 1.8 mm at
                       50, and 23 of its 36 blocks not at rest at 35; 100 gives 0.5 mm/s at 1.4 times
                       the cost. Dantzig solves each island exactly and uses them only where its LCP
                       fails and Bullet falls back on sequential impulses.
    solver_residual    the solver stops early once the squared impulse change of an
                       iteration falls below this (pybullet's solverResidualThreshold).
    static_shape       "auto": a closed convex static object collides as its convex hull, any
                       other (concave, or not closed: a shelf with open bins, a table with an
                       open underside, as most CAD and scan meshes are) as its triangle mesh;
                       "mesh": always the triangle mesh. Bullet makes one contact point per
                       triangle and step, so a book standing on a two-triangle shelf rocks on
                       one corner and drifts up to 1.9 mm while settling; the hull of the same
                       box gives full face contacts (0.1 mm). A triangle mesh collides split
                       by the way its faces face (sim.geometry.facing_groups): Bullet keeps
                       four contact points per pair of shapes, and the underside of the Kiva
                       pod's 0.9 mm bin floors took some of the floor's, so six books standing
                       in a bin rocked (1.1 mm, 0.56 degrees after 1 s; 0.04 mm split).
    margin_mm          Bullet's collision margin on convex hulls. Bullet grows a
                       convex shape by its margin (1 mm by default in a world in
                       metres, which lifts a book 2 mm off its shelf); we shrink
                       every hull by the same margin so contacts happen at the
                       real surfaces. Must be > 0: rays miss convex shapes with
                       margin 0.
    settle_s           seconds the untouched scene is simulated before any trial.
    settle_fraction    an object whose box centre moves more than this fraction of the
                       scene's diagonal while settling makes the scene unstable
                       (floating, overlapping, tipping objects): 5e-4, 0.5 mm in a scene
                       a metre across, 7 m for 1 km cubes on a 10 km floor (Bullet's
                       contact slop scales with the objects, so an absolute tolerance
                       calls a kilometre scene unstable after 47 mm).
    settle_deg         ... or that turns more than this (degrees, scale-free).
                       The drift allowance grows with the object's place in a pile: an
                       object resting on k layers (its support depth: 1 on furniture, 2 on
                       an object on furniture, ...) may sink k x settle_fraction x diagonal,
                       because every contact of a pile gives by the solver's penetration (a
                       ten-box stack's top sinks ~1 mm); a floating object rests on one
                       layer once it has fallen, so its fall is still measured against 1 x.
    settle_window_s    the motion must have died out: over the last settle_window_s of
                       settling (0.25 s), no object's drift rate (displacement / window) nor
                       its final speed may exceed settle_rate_fraction x the diagonal per
                       second ...
    settle_rate_fraction  ... 5e-3 (5 mm/s in a scene a metre across): an object creeping at
                       that rate moves ~6 mm over a whole trial (~1.3 s), under the goal
                       check's 10 mm clearance; a sliding or tipping object is far faster.
    settle_max_s       settling waits for the motion to die out: when the at-rest check after
                       settle_s fails only because objects are still moving (each failing object
                       faster than the rate limit, none turned more than settle_deg; an object that
                       fell or was pushed out of an overlap lies still and is refused at once), the
                       scene is settled on in further windows of settle_window_s, up to this many
                       seconds in all (3 s: 8 more windows), while its motion keeps dying out, and is
                       accepted as soon as every criterion holds. Why: Bullet's persistent contact
                       manifold (one new point per step, four kept) sometimes loses a corner of a
                       face-face contact, the object rocks into that corner (1 mm deep) and is pushed
                       back within ~0.3 s: a burst of 10-30 mm/s between long rests at 0.1-0.3 mm/s
                       (ten 300 x 20 mm trays; a book of books-shelf 2026-0084 caught mid-burst at
                       1 s, 0.54 mm out, back to 0.01 mm at 1.3 s). A scene at rest after settle_s
                       is never settled further (same state, same results).
    settle_decay       ... "dying out": the scene's largest drift rate or speed in each further window
                       at most this fraction of the window before's (0.5: a contact-damped burst dies
                       within one or two windows, 10-30 mm/s to 0.3 mm/s in 0.15 s; sliding, creeping
                       or tipping at a steady or growing rate does not halve and is refused, the
                       objects named with their rates).
    refine_sigmas      a reconstructed scene (objects from point clouds, each with its measured
                       noise sigma: SceneObject.noise) is a measurement, not a placement: before
                       settling, an overlap of two of its objects no deeper than this many sigma
                       is taken apart along the least-penetration direction, and an object within
                       this many sigma above what it rests on is set down onto it; each of its
                       objects may then drift up to this many sigma while settling (or the pile
                       allowance, if larger), the settled poses being the start (physics-based
                       scene refinement). 3: a Gaussian surface's points lie within 3 sigma. A
                       turn (settle_deg), motion that has not died out, or a deeper overlap or
                       higher gap is still refused.
    solver             "auto" (the default): "dantzig" for a world whose largest contact island
                       (objects that touch, through other objects but not through static ones, at
                       the file pose) has at most ``dantzig_max_pairs`` touching pairs, else "pgs";
                       when "pgs" does not bring such a world to rest, it is settled again from the
                       same start under "dantzig" (a pile that needs Dantzig gets it, slow as it is).
                       World.physics.solver then names the solver the world runs.
                       "dantzig": Bullet's MLCP solver with the Dantzig LCP method, exact per
                       contact island, with ``solver_cfm`` as regularisation: a ten-box stack
                       comes to rest (its top at 0.4 mm/s after 1 s), where "pgs" (sequential
                       impulses, pybullet's default) leaves it swaying at 13 mm/s and 8 mm off.
    solver_cfm         constraint force mixing of the solver (1e-6, pybullet's own Dantzig
                       example's value: enough to keep the LCP well-posed, too small to soften
                       contacts).
    dantzig_max_pairs  "auto": the largest contact island (touching pairs) solved by Dantzig: 32.
                       Dantzig's cost per step grows with the cube of an island's constraint rows,
                       sequential impulses' linearly (a Jenga tower of 3 to 36 blocks, CPU ms per
                       step on the 2-core development machine: 16 touching pairs 0.9 vs 0.2, 27
                       pairs 5.1 vs 1.2, 38 pairs 13.9 vs 2.1, 49 pairs 31 vs 2.8, 60 pairs 55 vs 3.6,
                       93 pairs (27 blocks) 195 vs 6.1; benchmarks/bench_piles.py). The largest
                       island of the shipped scenes has 25 pairs (cans-shelf-2) and of 240 generated
                       development scenes (seed 3000, 40 per family) 26 (bread-bin): 32 keeps every
                       one of them on Dantzig, as before (their results unchanged), at up to ~8 ms a
                       step, and gives larger piles to sequential impulses, which bring Jenga towers
                       of 1 to 12 layers to rest (fastest block 0-1.8 mm/s after 1 s, under the
                       5.7-6 mm/s limit) but not a single column (a ten-box stack sways at 19 mm/s
                       and leans 1.2 degrees, ten thin trays lean 0.76-0.88 degrees; the limit is
                       0.5): such a world is built again under Dantzig. Bullet's other knobs do not
                       make sequential impulses settle a column as Dantzig does: split impulse and
                       warm starting are not applied to multibody contacts (pybullet does not expose
                       articulated warm starting); cone friction, contact slop and breaking threshold
                       left the ten-box stack moving at 2.8-14 mm/s and 6-16 mm off; contact ERP 0.2
                       (pybullet's 0.08) lets it pass the at-rest check but leaning 0.46 degrees
                       (Dantzig 0.01) with its top 3.4 mm off (Dantzig 1.1), and 0.8 leaves thin trays
                       sliding. pybullet already solves each island on its own (minimumSolverIslandSize 0).
    objects            per-object overrides: tuple of (name, ObjectPhysics).
    """

    density: float = 600.0
    friction: float = 0.5
    rolling_friction: float = 0.0
    spinning_friction: float = 0.001
    restitution: float = 0.0
    time_step_s: float = 1.0 / 240.0
    solver_iterations: int = 70
    solver_residual: float = 1e-6
    margin_mm: float = 0.1
    static_shape: str = "auto"
    settle_s: float = 1.0
    settle_fraction: float = 5e-4
    settle_deg: float = 0.5
    settle_window_s: float = 0.25
    settle_rate_fraction: float = 5e-3
    settle_max_s: float = 3.0
    settle_decay: float = 0.5
    refine_sigmas: float = 3.0
    solver: str = "auto"
    solver_cfm: float = 1e-6
    dantzig_max_pairs: int = 32
    objects: tuple = ()

    def object(self, name: str) -> ObjectPhysics:
        """The overrides of object ``name`` (all None when it has none)."""
        for key, value in self.objects:
            if key == name:
                return value
        return ObjectPhysics()

    def validate(self) -> str | None:
        """A message saying what is wrong, or None."""
        for name in ("density", "time_step_s", "margin_mm", "settle_fraction", "settle_deg", "refine_sigmas"):
            if not getattr(self, name) > 0:
                return f"{name} must be > 0, got {getattr(self, name)!r}"
        for name in ("friction", "rolling_friction", "spinning_friction", "restitution", "settle_s"):
            if not getattr(self, name) >= 0:
                return f"{name} must be >= 0, got {getattr(self, name)!r}"
        if self.settle_s > 60.0:
            return f"settle_s must be at most 60 s (14 400 steps), got {self.settle_s!r}"
        if not MIN_TIME_STEP_S <= self.time_step_s <= 0.02:
            return f"time_step_s must be in [{MIN_TIME_STEP_S:g}, 0.02] s, got {self.time_step_s!r}"
        message = _bounds_message(self, PHYSICS_BOUNDS)
        if message:
            return message
        if not 0.0 < self.settle_window_s <= self.settle_s:
            return f"settle_window_s must be in (0, settle_s = {self.settle_s:g}] s, got {self.settle_window_s!r}"
        if not 0.0 <= self.settle_max_s <= 60.0:
            return f"settle_max_s must be in [0, 60] s, got {self.settle_max_s!r}"
        if not 0.0 < self.settle_decay <= 1.0:
            return f"settle_decay must be in (0, 1], got {self.settle_decay!r}"
        if not self.settle_rate_fraction > 0:
            return f"settle_rate_fraction must be > 0, got {self.settle_rate_fraction!r}"
        if self.solver not in SOLVERS:
            return f"solver must be one of {', '.join(SOLVERS)}, got {self.solver!r}"
        if not 0.0 <= self.solver_cfm <= 1.0:
            return f"solver_cfm must be in [0, 1], got {self.solver_cfm!r}"
        if self.static_shape not in STATIC_SHAPES:
            return f"static_shape must be one of {', '.join(STATIC_SHAPES)}, got {self.static_shape!r}"
        if self.dantzig_max_pairs < 0:
            return f"dantzig_max_pairs must be >= 0, got {self.dantzig_max_pairs!r}"
        if not self.solver_residual >= 0:
            return f"solver_residual must be >= 0, got {self.solver_residual!r}"
        if not 1 <= self.solver_iterations <= MAX_SOLVER_ITERATIONS:
            return f"solver_iterations must be 1 to {MAX_SOLVER_ITERATIONS}, got {self.solver_iterations!r}"
        for name, obj in self.objects:
            for key in OBJECT_KEYS:
                value = getattr(obj, key)
                if value is not None and not (value > 0 if key in ("density", "mass") else value >= 0):
                    return f"objects.{name!r}.{key} must be {'> 0' if key in ('density', 'mass') else '>= 0'}, got {value!r}"
            message = _bounds_message(obj, PHYSICS_BOUNDS)
            if message:
                return f"objects.{name!r}.{message}"
        return self._settle_steps_message()  # last: each value is in its own range by now

    def settle_steps(self) -> int:
        """The most physics steps settling may take: max(settle_s, settle_max_s) / time_step_s."""
        return int(round(max(self.settle_s, self.settle_max_s) / self.time_step_s))

    def _settle_steps_message(self) -> str | None:
        if self.settle_steps() <= MAX_SETTLE_STEPS:
            return None
        return (f"settling would take up to {self.settle_steps():,} steps (settle_s {self.settle_s:g} s, settle_max_s "
                f"{self.settle_max_s:g} s at time_step_s {self.time_step_s:g} s), more than the {MAX_SETTLE_STEPS:,} "
                "a world build may take (sim.params.MAX_SETTLE_STEPS): lengthen the step or shorten the settling")

    @classmethod
    def from_task(cls, task, **overrides) -> "PhysicsParams":
        """Defaults, then the task's [physics] table, then ``overrides``."""
        table = dict(_table(task, "physics"))
        objects = table.pop("objects", {})
        if not isinstance(objects, dict):
            raise TaskFileError(_path(task), "[physics] objects must be a table of object tables")
        values = _pick(task, "physics", table, cls, skip=_other_keys("physics"))
        values["objects"] = tuple(sorted((name, _object_physics(task, name, t)) for name, t in objects.items()))
        params = _build(task, "[physics]", cls, values)
        return params.with_overrides(**overrides)

    def with_overrides(self, **overrides) -> "PhysicsParams":
        """A copy with the given fields replaced (None values ignored); BadValueError on bad ones."""
        return _override(self, overrides)


#: Metres per millimetre: every action and check figure is in mm, the world in metres.
M_PER_MM = 1e-3
#: Millimetres per metre, for reporting metres of the world in millimetres.
MM_PER_M = 1000.0

#: The finest physics step accepted (s): 10 kHz, ten times the 1 kHz control loop of a torque-
#: controlled arm. pybullet's own advice is to keep its default 1/240 s ("several parameters are
#: tuned with this value in mind", PyBullet Quickstart Guide, setTimeStep); 1e-9 asked a billion
#: steps per second simulated.
MIN_TIME_STEP_S = 1e-4
#: The most physics steps one world build may simulate (settling): the documented longest settling,
#: 60 s (settle_s, settle_max_s), at the default step of 1/240 s. A finer step must come with a shorter
#: settling (settle_max_s = 60 at 1e-4 s asked 600,000 steps, some five minutes of CPU here at about
#: half a millisecond a step for an 11-body scene), so the work is bounded whatever the values.
MAX_SETTLE_STEPS = 14_400
#: The most physics steps one trial may simulate: the documented longest trial, a MAX_MOTION_S motion
#: plus the longest stall (stall_s), hold (hold_s) and release (release_s), 10 s each, at the default
#: step of 1/240 s: (60 + 30) s x 240 / s. Checked before a trial is simulated (:func:`trial_steps`).
MAX_TRIAL_STEPS = 21_600
#: The most constraint-solver iterations per step: 20 times pybullet's default of 50. The Dantzig
#: solver is exact per contact island (results were the same at 1 and 300 iterations); 1e9 asked
#: for unbounded work in every step.
MAX_SOLVER_ITERATIONS = 1000
#: The most movable (not static) objects a world may hold. Under the Dantzig solver the cost of a step
#: grows with about the cube of the bodies in contact (boxes on a floor, measured here: 10 bodies 0.3 s,
#: 20 2.2 s, 30 6 s, 50 27 s, 100 200 s per simulated second), so 64 bounds a world build (up to 3 s of
#: settling) to a few minutes, and holds every real pile we know: a full Jenga tower is 54 blocks, the
#: largest generated scene 21 objects (cans-shelf), the benchmarks' tower 36.
MAX_DYNAMIC_BODIES = 64
#: The most objects a world may hold, static ones included: each becomes a convex hull or, when
#: concave, a V-HACD decomposition (up to seconds each).
MAX_BODIES = 256
#: Upper bounds of the [physics] values that are physical quantities (unit, why), world and per object.
#: Beyond them the solver's numbers overflow (density 1e300 made every object fly off and was refused
#: only as "the scene is not at rest"), and nothing real is there.
PHYSICS_BOUNDS = {
    "density": (22_600.0, "kg/m^3", "osmium, the densest element, is 22,590 kg/m^3: CRC Handbook"),
    "mass": (1e6, "kg", "a thousand tonnes: far beyond what a 1 kN manipulator force moves"),
    "friction": (10.0, "", "as for the effectors' friction: dry rubber on rubber is about 1-2"),
    "rolling_friction": (1.0, "m", "a contact patch a metre across"),
    "spinning_friction": (1.0, "m", "a contact patch a metre across"),
    "restitution": (1.0, "", "above 1 a bounce gains energy"),
}


def _bounds_message(values, bounds: dict) -> str | None:
    """Why a field of ``values`` is beyond its bound in ``bounds`` (name -> (high, unit, reason)), or None."""
    for name, (high, unit, reason) in bounds.items():
        value = getattr(values, name, None)
        if value is not None and value > high:
            return f"{name} must be at most {high:g}{' ' + unit if unit else ''} ({reason}), got {value!r}"
    return None


def trial_steps(physics: "PhysicsParams", actions: "ActionParams") -> int:
    """The most physics steps one trial of ``actions`` may take in a world of ``physics``: its longest
    motion (gap, stroke and lift at speed, with a speed-up and a slow-down on each of its two
    segments), the stall allowance, the hold and the release, over time_step_s."""
    stroke = actions.stroke_mm if actions.stroke_mm is not None else actions.stroke_max_mm
    ramps = 2.0 * 2.0 * actions.speed_mm_s / actions.accel_mm_s2
    seconds = ((actions.gap_mm + stroke + actions.lift_mm) / actions.speed_mm_s + ramps + actions.stall_s
               + actions.hold_s + actions.release_s)
    return int(math.ceil(seconds / physics.time_step_s))


def require_trial_steps(physics: "PhysicsParams", actions: "ActionParams", task) -> None:
    """TaskFileError naming ``task``'s file when a trial of ``actions`` in a world of ``physics`` could
    take more than MAX_TRIAL_STEPS steps: refused before it is simulated, not hours later."""
    steps = trial_steps(physics, actions)
    if steps > MAX_TRIAL_STEPS:
        raise TaskFileError(_path(task), f"[physics] and [actions]: a trial could take up to {steps:,} physics steps "
                                         f"(its motion, stall_s, hold_s and release_s at time_step_s "
                                         f"{physics.time_step_s:g} s), more than the {MAX_TRIAL_STEPS:,} a trial "
                                         "may take (sim.params.MAX_TRIAL_STEPS): lengthen time_step_s or shorten "
                                         "the action")


#: The longest motion an action may ask for (s): stroke (and lift) at ``speed_mm_s``.
#: A manipulation stroke takes a second or two; a minute of simulated motion
#: (14 400 steps) is the most a trial may cost, so --speed 1e-6 is refused
#: instead of running for hours.
MAX_MOTION_S = 60.0

#: Documented range of every action parameter: name -> (low, high, low inclusive).
#: Checked wherever the value is read (task file [actions], command line, Python).
#: The bounds are generous physical limits of a manipulator, not tuning knobs:
#: strokes and sizes up to a metre or two (an arm's reach), forces up to 1 kN,
#: waits up to 10 s, vacuum up to one atmosphere (101.325 kPa).
ACTION_RANGES = {
    "stroke_mm": (0.0, 2000.0, False),
    "goal_margin_mm": (0.0, 1000.0, True),
    "stroke_fraction": (0.0, 2.0, False),
    "pull_stroke_fraction": (0.0, 2.0, False),
    "stroke_min_mm": (0.0, 2000.0, False),
    "stroke_max_mm": (0.0, 2000.0, False),
    "speed_mm_s": (1.0, 5000.0, True),
    "force_n": (0.0, 1000.0, False),
    "hold_s": (0.0, 10.0, True),
    "release_s": (0.0, 10.0, True),
    "release_max_s": (0.0, 10.0, True),
    "gap_mm": (0.0, 100.0, True),
    "approach_mm": (0.0, 1000.0, True),
    "overlap_mm": (0.0, 10.0, False),
    "attach_mm": (0.0, 100.0, True),
    "fingertip_radius_mm": (0.0, 100.0, False),
    "blade_thickness_mm": (0.0, 50.0, False),
    "blade_edge_mm": (0.0, 50.0, False),
    "bevel_mm": (0.0, 500.0, False),
    "blade_sink_mm": (0.0, 50.0, True),
    "blade_width_mm": (0.0, 2000.0, False),
    "blade_length_mm": (0.0, 3000.0, False),
    "lift_mm": (0.0, 1000.0, True),
    "effector_mass_kg": (0.0, 50.0, False),
    "fingertip_friction": (0.0, 10.0, True),
    "blade_friction": (0.0, 10.0, True),
    "accel_mm_s2": (1.0, 100000.0, True),
    "stall_s": (0.0, 10.0, True),
    "arm_stiffness_n_m": (0.0, 1e6, False),
    "arm_rot_stiffness_nm_rad": (0.0, 1e5, False),
    "wrist_inertia_kg_m2": (0.0, 100.0, False),
    "cup_diameters_mm": (0.0, 500.0, False),
    "vacuum_kpa": (0.0, 101.325, False),
    "cup_safety_factor": (1.0, 100.0, True),
    "cup_shear_mu": (0.0, 2.0, False),
    "cup_conformance_mm": (0.0, 50.0, False),
    "cup_stroke_ratio": (0.0, 2.0, False),
    "cup_height_mm": (0.0, 500.0, False),
    "cup_letgo_s": (0.0, 1.0, True),
}


def _range_message(name: str, value, low: float, high: float, inclusive: bool, unit: str = "") -> str | None:
    ok = (low <= value if inclusive else low < value) and value <= high
    if ok:
        return None
    left = "[" if inclusive else "("
    return f"{name} must be in {left}{low:g}, {high:g}]{unit}, got {value!r}"


@dataclass(frozen=True)
class CupLimits:
    """What a suction cup of one diameter holds, and how its bellows gives (derived from :class:`ActionParams`).

    diameter_mm    cup diameter
    hold_n         pull-off force along the cup's axis: vacuum x area / safety factor
    shear_n        sideways force: cup_shear_mu x hold_n (the makers' friction rule)
    peel_nm        bending torque: the cup peels when one side of its lip lifts. The
                   vacuum's resultant acts at the disc's centre and the lip hinges on the
                   rim, so the seal carries at most hold x radius (the rigid-ring limit of
                   Pham & Pham 2019 and Lee et al. 2024: the centre of pressure stays inside
                   the ring; the safety factor is already in hold).
    twist_nm       torque about the cup's axis: friction mu x hold of a uniformly pressed
                   disc acts at 2/3 of its radius: shear x 2 r / 3.
    stroke_mm      the bellows' stroke: cup_stroke_ratio x diameter.
    tilt_rad       the tilt the bellows follows before a fold closes on one side: one side
                   compressed by the whole stroke, the other not, atan(stroke / diameter)
                   (21.8 degrees for a stroke of 0.4 diameters).
    axial_n_m      axial stiffness of the bellows: hold_n / stroke, an upper bound (under
                   vacuum the bellows closes its whole stroke, the makers' "lifting effect",
                   so its spring gives at most the vacuum force over the stroke; 40 mm:
                   37.7 N / 16 mm = 2.4 N/mm, the Schmalz SPB1 40's 35.9 N / 16 mm = 2.2 N/mm).
    bend_nm_rad    bending stiffness: the bellows as a ring of axial springs at the cup's
                   radius (Dex-Net 3.0's ring model), axial_n_m x r^2 / 2.
    twist_nm_rad   torsional stiffness of the same ring sheared along its circumference,
                   its shear stiffness taken equal to its axial one: axial_n_m x r^2.
    """

    diameter_mm: float
    hold_n: float
    shear_n: float
    peel_nm: float
    twist_nm: float
    stroke_mm: float = 0.0
    tilt_rad: float = 0.0
    axial_n_m: float = 0.0
    bend_nm_rad: float = 0.0
    twist_nm_rad: float = 0.0

    def load(self, tension_n: float, shear_n: float, bending_nm: float, twist_nm: float) -> tuple[float, str]:
        """(utilisation, what dominates): the cup is overloaded when the utilisation exceeds 1.

        The makers' combined case: the sideways load is held by friction, so it costs
        shear / mu of the vacuum force on top of the axial pull: (tension + shear x
        hold / shear_n) / hold; a cup pressed onto the surface (tension < 0) gains no
        sideways hold here. Peel and twist are checked on their own.
        """
        axial = (max(tension_n, 0.0) + shear_n * self.hold_n / self.shear_n) / self.hold_n
        parts = (
            (axial, f"pull-off {max(tension_n, 0.0):.1f} N + shear {shear_n:.1f} N "
                    f"(holds {self.hold_n:.1f} N / {self.shear_n:.1f} N)"),
            (bending_nm / self.peel_nm, f"peel torque {bending_nm:.3f} N m (holds {self.peel_nm:.3f} N m)"),
            (twist_nm / self.twist_nm, f"twist {twist_nm:.3f} N m (holds {self.twist_nm:.3f} N m)"),
        )  # fmt: skip
        return max(parts, key=lambda part: part[0])


@dataclass(frozen=True)
class ActionParams:
    """The robot actions. Lengths in mm, times in s, forces in N. Ranges: ACTION_RANGES.

    stroke_mm          how far the effector travels past the point; None = automatic:
                       stroke_fraction x the target's extent along the vector; where the
                       goal's travel is known, for a pull that travel plus goal_margin_mm (the
                       cup holds the target, which moves with it: pulling on drags it and what
                       it carries into its neighbours), for a push the longer of the two (a
                       fingertip only presses: the target may lag or turn away); clamped to
                       stroke_min_mm .. stroke_max_mm.
    goal_margin_mm     push and pull: the goal's travel is the shortest travel
                       after which the goal faces would be exposed if the target moved
                       rigidly along the vector (a pull) or its level part (a push), before
                       it meets anything, and nothing else moved (sim.actions.goal_travel_mm,
                       5 mm steps); the automatic stroke adds this margin to it: 10 mm, the
                       goal check's clearance, for the drive's lag behind its set point and a
                       target that turns as it slides. None: the stroke ignores the goal (the
                       fraction rule alone).
    stroke_fraction    push and spatula: 0.5, so a push does not shove the target off
                       what carries it.
    pull_stroke_fraction  pull, where the goal's travel is unknown: 0.75. A pull lifts or
                       slides the target clear of its neighbours, and a face needs
                       CheckParams.fraction (0.5) of its area clear: a stroke of half the
                       extent only just reaches that, three quarters leaves a margin.
    speed_mm_s         cruising speed of the effector's set point along the stroke (and
                       the lift): 250 mm/s, Universal Robots' default tool speed of
                       ``movel`` (UR Script manual: v = 0.25 m/s).
    accel_mm_s2        the set point speeds up and slows down at this rate (a trapezoidal
                       profile per waypoint): 1200 mm/s^2, UR's default tool acceleration
                       of ``movel`` (a = 1.2 m/s^2).
    force_n            force limit of the arm, on the *length* of the force vector the
                       effector applies (the impedance drive's force, known exactly: see
                       sim.actions): 50 N, a light cobot's payload-class force (UR5e: 5 kg
                       payload = 49 N; ISO/TS 15066 transient contact limits start at 65 N).
                       The effector stalls where the scene resists more.
    stall_s            a drive at its force limit stops advancing its set point; after this
                       long stalled (0.5 s) it gives up the rest of the stroke, as a robot's
                       force-limited move does instead of pressing on forever.
    arm_stiffness_n_m  Cartesian stiffness of the impedance drive (3000 N/m): within KUKA
                       LBR iiwa's Cartesian impedance range (0..5000 N/m translational,
                       Sunrise.OS CartesianImpedanceControlMode) and Franka Emika's example
                       controllers (up to 3000 N/m). Used as it is unless the body it drives
                       is too light for a fixed-step explicit controller: then the stiffest
                       stable one, m (IMPEDANCE_OMEGA_DT / dt)^2 (see sim.actions).
    arm_rot_stiffness_nm_rad  rotational stiffness of the attitude hold (300 N m/rad, the
                       iiwa's rotational maximum), with the same stability cap.
                       Damping of both: critically damped for the driven mass / inertia
                       (a controller choice, not a hardware figure).
    wrist_inertia_kg_m2  rotational inertia the fingertip and blade carry (0.1 kg m^2): they
                       are the tip of a wrist whose reflected motor inertia (rotor inertia
                       ~1e-5 kg m^2 x gear ratio^2 of 100^2, harmonic-drive wrists) dominates
                       their own.
    hold_s             after the stroke the effector holds still this long, then
                       the goal is checked while it holds (a robot keeps the object where
                       it is while another gripper takes it): ``held``.
    release_s          then the effector lets go and the scene settles this long; the goal
                       is checked again (``released``), and nothing may have fallen ...
    release_max_s      ... and while a point of any dynamic object still moves faster than the at-rest
                       rate (PhysicsParams.settle_rate_fraction x the scene's diagonal per second;
                       World.fastest_mm_s: its centre's speed plus its turning rate x its half
                       diagonal, so a panel turning about its foot counts) it
                       settles on, in windows of PhysicsParams.settle_window_s, up to this many
                       seconds after release in all (2 s): a panel tipped past its balance point
                       is still near it 0.3 s after release and on the floor within a second,
                       and "nothing fell" must see where it ends.
    gap_mm             the fingertip / blade / cup starts this far from the point.
    approach_mm        free path behind the start pose (against the vector) that must
                       not cross a static object: the way the effector came in.
    overlap_mm         tolerance of the reachability tests: a start pose may touch
                       (overlap less than this) but not go into an object; a point
                       deeper than this inside another object is rejected.
    attach_mm          pull: the cup is put on the target's surface point nearest the
                       given point, at most this far from it.
    fingertip_radius_mm  push: radius of the spherical fingertip (5 mm: a finger pad).
    blade_thickness_mm, blade_edge_mm, bevel_mm
                       spatula: blade thickness, thickness at the leading edge, and
                       length of the bevel (the wedge from edge to full thickness).
    blade_sink_mm      spatula: the blade's underside starts this far below the point and
                       does not collide with the objects it then lies in (the surface it
                       slides on: in by at most sink + overlap_mm, and free of it when
                       raised by that), so its edge gets under the target's edge instead
                       of butting against it, as a blade pressed onto a surface does.
    blade_width_mm     None = 0.8 x the target's extent across the vector, 10..120 mm.
    blade_length_mm    None = stroke + 40 mm.
    lift_mm            spatula: lift along up after the stroke.
    effector_mass_kg   mass of the fingertip and of the blade (their weight is carried by
                       the arm: compensated, not part of the drive's force).
    fingertip_friction, blade_friction   friction of the effectors (an effector of
                       friction a touches an object of friction b with sqrt(a * b)).

    The pull is a 1.5-fold bellows suction cup. Sources: Schmalz's glossary entry "Holding
    force" (F = delta p x A, stated at 60 % relative vacuum; schmalz.com/en/glossary) and its
    vacuum knowledge pages on designing suction cups (load cases, safety factors, friction
    coefficients); Schmalz's data sheet "Bellows Suction Cups SPB1 (1.5 Folds)" (suction
    force at -0.6 bar, stroke, minimum workpiece radius per size); Mahler et al., "Dex-Net
    3.0", ICRA 2018 (arXiv:1709.06670: the lip as a ring of springs); Pham & Pham, "Critically
    fast pick-and-place with suction cups", ICRA 2019 (arXiv:1809.03151) and Lee et al. 2024
    (arXiv:2408.03498: the centre of pressure must stay inside the lip ring).

    cup_diameters_mm   the cups the gripper can use, 10 / 20 / 30 / 40 mm (the SPB1 sizes); a
                       trial uses the largest that fits flat on the target at the point.
    vacuum_kpa         pressure difference under the cup: 60 kPa, the makers' rating point
                       (60 % relative vacuum). Holding force F = vacuum x cup area.
    cup_safety_factor  2.0: makers ask at least 1.5 on smooth dense surfaces and 2 or more on
                       porous, rough or uneven ones (cardboard, paper, books, food packs),
                       which is what the scenes hold. Rated hold = F / S (40 mm: 75.4 N / 2 =
                       37.7 N; 10 mm: 2.4 N), close to the SPB1 data sheet's suction forces at
                       -0.6 bar, which use the bellows' inner diameter (35.9 / 20.7 / 9.9 N for
                       40 / 30 / 20 mm; 1.5 N for 10 mm, against our 2.4 N).
    cup_shear_mu       the cup holds mu x rated hold sideways: 0.5, the makers' reference for
                       dry wood, metal, glass, stone (0.2-0.3 wet, 0.1-0.3 oiled).
    cup_conformance_mm how far the surface under the cup may depart from its plane: 2 mm. The
                       SPB1's minimum convex workpiece radii (5 / 15 / 25 / 40 mm for the
                       10 / 20 / 30 / 40 mm cups) mean its lip follows a sag of 4 to 6 mm
                       across its diameter; 2 mm keeps a margin on flat goods.
    cup_stroke_ratio   the bellows' stroke over the cup's diameter: 0.4 (SPB1 strokes 4 / 8 /
                       13 / 16 mm for 10 / 20 / 30 / 40 mm). The bellows is the compliant link
                       between the arm and the target (CupLimits): it tilts with the target up
                       to atan(0.4) = 21.8 degrees (a fold closed on one side) with a spring
                       of stroke-derived stiffness, and beyond that it is bottomed out and as
                       stiff as the wrist (arm_rot_stiffness_nm_rad), so a torque the target
                       needs goes through the lip, whose peel limit decides.
    cup_height_mm      the cup and its fitting, as an obstacle along the surface normal (a
                       1.5-fold bellows cup with its connector is about 25 mm tall).
    cup_letgo_s        the cup lets go when the load it would have to carry exceeds its
                       envelope (CupLimits.load) for longer than this: 5 steps of 1/240 s
                       (~21 ms). A controller choice, not a hardware figure: one step over
                       the limit is a single-step impulse of the contact solver; a seal that
                       is overloaded for longer leaks and fails.
    """

    stroke_mm: float | None = None
    goal_margin_mm: float | None = 10.0
    stroke_fraction: float = 0.5
    pull_stroke_fraction: float = 0.75
    stroke_min_mm: float = 20.0
    stroke_max_mm: float = 150.0
    speed_mm_s: float = 250.0
    force_n: float = 50.0
    hold_s: float = 0.25
    release_s: float = 0.3
    release_max_s: float = 2.0
    gap_mm: float = 2.0
    approach_mm: float = 30.0
    overlap_mm: float = 0.5
    attach_mm: float = 5.0
    fingertip_radius_mm: float = 5.0
    blade_thickness_mm: float = 3.0
    blade_edge_mm: float = 0.3
    bevel_mm: float = 30.0
    blade_sink_mm: float = 1.5
    blade_width_mm: float | None = None
    blade_length_mm: float | None = None
    lift_mm: float = 20.0
    effector_mass_kg: float = 0.2
    fingertip_friction: float = 0.5
    blade_friction: float = 0.1
    accel_mm_s2: float = 1200.0
    stall_s: float = 0.5
    arm_stiffness_n_m: float = 3000.0
    arm_rot_stiffness_nm_rad: float = 300.0
    wrist_inertia_kg_m2: float = 0.1
    cup_diameters_mm: tuple = (10.0, 20.0, 30.0, 40.0)
    vacuum_kpa: float = 60.0
    cup_safety_factor: float = 2.0
    cup_shear_mu: float = 0.5
    cup_conformance_mm: float = 2.0
    cup_stroke_ratio: float = 0.4
    cup_height_mm: float = 25.0
    cup_letgo_s: float = 5.0 / 240.0

    def validate(self) -> str | None:
        """A message saying what is wrong (a value outside its ACTION_RANGES range), or None."""
        units = {"_mm": " mm", "_s": " s", "_n": " N", "_kg": " kg", "_kpa": " kPa", "_s2": " mm/s^2", "_n_m": " N/m",
                 "_rad": " N m/rad", "_m2": " kg m^2"}  # fmt: skip
        for name, (low, high, inclusive) in ACTION_RANGES.items():
            value = getattr(self, name)
            if value is None:
                continue
            unit = " mm/s" if name == "speed_mm_s" else next((u for suffix, u in units.items() if name.endswith(suffix)), "")
            if isinstance(value, tuple) and not value:
                return f"{name} must list at least one value"
            for v in value if isinstance(value, tuple) else (value,):
                message = _range_message(name, v, low, high, inclusive, unit)
                if message:
                    return message + (" (or left out for automatic)" if name in ("stroke_mm", "blade_width_mm", "blade_length_mm") else "")
        if self.stroke_min_mm > self.stroke_max_mm:
            return f"stroke_min_mm ({self.stroke_min_mm}) is larger than stroke_max_mm ({self.stroke_max_mm})"
        if self.blade_edge_mm > self.blade_thickness_mm:
            return f"blade_edge_mm ({self.blade_edge_mm}) is thicker than blade_thickness_mm ({self.blade_thickness_mm})"
        longest = (self.stroke_mm if self.stroke_mm is not None else self.stroke_max_mm) + self.lift_mm + self.gap_mm
        if longest / self.speed_mm_s > MAX_MOTION_S:
            return (
                f"speed_mm_s {self.speed_mm_s:g} is too slow: a stroke of {longest:g} mm would take "
                f"{longest / self.speed_mm_s:.3g} s (at most {MAX_MOTION_S:g} s)"
            )
        return None

    def stroke_for(self, extent_mm: float, op: str = "push", goal_mm: float | None = None) -> float:
        """Stroke in mm of operation ``op`` for a target ``extent_mm`` wide along the vector;
        ``goal_mm``: the travel the goal asks for (sim.actions.goal_travel_mm), None if unknown: a pull
        takes it plus goal_margin_mm, a push the longer of that and its fraction (see the class)."""
        if self.stroke_mm is not None:
            return float(self.stroke_mm)
        fraction = self.pull_stroke_fraction if op == "pull" else self.stroke_fraction
        stroke = fraction * extent_mm
        if goal_mm is not None and self.goal_margin_mm is not None:
            goal_stroke = goal_mm + self.goal_margin_mm
            stroke = goal_stroke if op == "pull" else max(stroke, goal_stroke)
        return float(min(max(stroke, self.stroke_min_mm), self.stroke_max_mm))

    def cups(self) -> tuple["CupLimits", ...]:
        """The cups, largest first, with what each holds and how its bellows gives (see CupLimits)."""
        out = []
        for d in sorted(set(self.cup_diameters_mm), reverse=True):
            radius_m = d * M_PER_MM / 2.0
            hold = self.vacuum_kpa * 1e3 * math.pi * radius_m**2 / self.cup_safety_factor  # kPa -> Pa
            shear = self.cup_shear_mu * hold
            stroke_m = self.cup_stroke_ratio * d * M_PER_MM
            axial = hold / stroke_m
            out.append(CupLimits(d, hold, shear, hold * radius_m, shear * 2.0 * radius_m / 3.0, stroke_m / M_PER_MM,
                                 math.atan(self.cup_stroke_ratio), axial, axial * radius_m**2 / 2.0, axial * radius_m**2))
        return tuple(out)

    @classmethod
    def from_task(cls, task, **overrides) -> "ActionParams":
        """Defaults, then [physics] action keys, then [actions], then ``overrides``."""
        return _from_tables(cls, task, "actions", overrides)

    def with_overrides(self, **overrides) -> "ActionParams":
        """A copy with the given fields replaced (None values ignored); BadValueError on bad ones."""
        return _override(self, overrides)


@dataclass(frozen=True)
class CheckParams:
    """The goal check.

    fraction      a face is exposed when at least this fraction of its area is clear.
    clearance_mm  ... clear of every other object for this distance along its normal.
    grid          rays per face side: grid x grid rays sample each face.
    still_mm, still_deg
                  every object of [task] still must move (its box centre) less
                  than this and turn less than this, while held and after release.
    fall_drop_mm, fall_height_fraction, fall_scene_fraction
                  nothing may fall: after release and settling, the lowest point of
                  the target and of every dynamic object may end at most
                  max(min(fall_drop_mm, fall_scene_fraction x the scene's diagonal),
                  fall_height_fraction x the object's height) below where it started
                  (20 mm, 5 %, 25 %: off a shelf is a fall, settling back onto it is
                  not; the scene fraction keeps 20 mm from being a licence to fall in a
                  micrometre scene, the height fraction scales it up for large objects).
    fall_tilt_deg ... and may not end tipped over: its up direction more than this from
                  where it pointed at the start (45 degrees: a box on its side, a book
                  flat on its face; a spin about up is not a tilt).

    fraction, clearance_mm and grid default to ``TOL.gen_goal_*``, the generator's
    measure of the same goal, so the two cannot drift apart.
    """

    fraction: float = TOL.gen_goal_fraction
    clearance_mm: float = TOL.gen_goal_clearance_mm
    grid: int = TOL.gen_goal_grid
    still_mm: float = 10.0
    still_deg: float = 10.0
    fall_drop_mm: float = 20.0
    fall_height_fraction: float = 0.25
    fall_scene_fraction: float = 0.05
    fall_tilt_deg: float = 45.0

    def validate(self) -> str | None:
        """A message saying what is wrong, or None."""
        if not 0.0 < self.fraction <= 1.0:
            return f"fraction must be in (0, 1], got {self.fraction!r}"
        for name in ("clearance_mm", "still_mm", "still_deg", "fall_drop_mm", "fall_tilt_deg"):
            if not getattr(self, name) > 0:
                return f"{name} must be > 0, got {getattr(self, name)!r}"
        for name in ("fall_height_fraction", "fall_scene_fraction"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                return f"{name} must be in [0, 1], got {getattr(self, name)!r}"
        if not self.fall_tilt_deg <= 180.0:
            return f"fall_tilt_deg must be at most 180, got {self.fall_tilt_deg!r}"
        if not (isinstance(self.grid, int) and 1 <= self.grid <= 64):
            return f"grid must be an integer 1..64, got {self.grid!r}"
        return None

    @classmethod
    def from_task(cls, task, **overrides) -> "CheckParams":
        """Defaults, then [physics] check keys, then [check], then ``overrides``."""
        return _from_tables(cls, task, "check", overrides)

    def with_overrides(self, **overrides) -> "CheckParams":
        """A copy with the given fields replaced (None values ignored); BadValueError on bad ones."""
        return _override(self, overrides)


# --------------------------------------------------------------------------- helpers
_TABLE_CLASSES = {"physics": PhysicsParams, "actions": ActionParams, "check": CheckParams}


def _names(cls) -> list[str]:
    return [f.name for f in fields(cls) if f.name != "objects"]


def _other_keys(table: str) -> set[str]:
    """Keys [physics] may hold for the other tables."""
    return {n for t, c in _TABLE_CLASSES.items() if t != table for n in _names(c)}


def _path(task):
    return getattr(task, "path", None) or "the task"


def _table(task, name: str) -> dict:
    extra = getattr(task, "extra", None) or {}
    table = extra.get(name, {})
    if not isinstance(table, dict):
        raise TaskFileError(_path(task), f"[{name}] must be a table, got {table!r}")
    return table


def _pick(task, where: str, table: dict, cls, skip=()) -> dict:
    """The entries of ``table`` that are fields of ``cls``; TaskFileError on unknown keys."""
    valid = _names(cls)
    values = {}
    for key, value in table.items():
        if key in valid:
            values[key] = value
        elif key not in skip:
            allowed = sorted(set(valid) | set(skip))
            raise TaskFileError(_path(task), f"[{where}] has an unknown key {key!r}; valid keys: {', '.join(allowed)}")
    return values


def _check_type(cls, name: str, value):
    """``value`` converted to the field's type, or a message saying why not."""
    default = next(f.default for f in fields(cls) if f.name == name)
    if isinstance(default, tuple):  # a list of numbers, e.g. cup_diameters_mm
        items = list(value) if isinstance(value, (list, tuple)) else [value]
        if not items or len(items) > 16:
            return None, f"{name} must be a list of 1 to 16 numbers, got {value!r}"
        for item in items:
            if isinstance(item, bool) or not isinstance(item, (int, float)) or not math.isfinite(item):
                return None, f"{name} must be a list of numbers, got {value!r}"
        return tuple(float(item) for item in items), None
    if isinstance(default, str):
        if not isinstance(value, str):
            return None, f"{name} must be a string, got {value!r}"
        return value, None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return None, f"{name} must be a number, got {value!r}"
    if isinstance(default, int) and not isinstance(default, bool) and not isinstance(default, float):
        if float(value) != int(value):
            return None, f"{name} must be a whole number, got {value!r}"
        return int(value), None
    return float(value), None


def _build(task, where: str, cls, values: dict):
    converted = {}
    for name, value in values.items():
        if name == "objects":
            converted[name] = value
            continue
        conv, message = _check_type(cls, name, value)
        if message:
            raise TaskFileError(_path(task), f"{where} {message}")
        converted[name] = conv
    params = cls(**converted)
    message = params.validate()
    if message:
        raise TaskFileError(_path(task), f"{where} {message}")
    return params


def _object_physics(task, name: str, table) -> ObjectPhysics:
    where = f'[physics.objects."{name}"]'
    if not isinstance(table, dict):
        raise TaskFileError(_path(task), f"{where} must be a table, got {table!r}")
    values = {}
    for key, value in table.items():
        if key not in OBJECT_KEYS:
            raise TaskFileError(_path(task), f"{where} has an unknown key {key!r}; valid keys: {', '.join(OBJECT_KEYS)}")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise TaskFileError(_path(task), f"{where} {key} must be a number, got {value!r}")
        values[key] = float(value)
    return ObjectPhysics(**values)


def _from_tables(cls, task, name: str, overrides):
    physics = _table(task, "physics")
    values = {k: v for k, v in physics.items() if k in _names(cls)}
    values.update(_pick(task, name, _table(task, name), cls))
    params = _build(task, f"[{name}]", cls, values)
    return params.with_overrides(**overrides)


def _override(params, overrides: dict):
    cls = type(params)
    changes = {}
    for name, value in overrides.items():
        if value is None:
            continue
        if name not in {f.name for f in fields(cls)}:
            raise BadValueError(f"{cls.__name__} has no parameter {name!r}; parameters: {', '.join(_names(cls))}")
        if name == "objects":
            changes[name] = tuple(value)
            continue
        conv, message = _check_type(cls, name, value)
        if message:
            raise BadValueError(message)
        changes[name] = conv
    result = dataclasses.replace(params, **changes)
    message = result.validate()
    if message:
        raise BadValueError(message)
    return result


__all__ = ["ACTION_RANGES", "MAX_BODIES", "MAX_DYNAMIC_BODIES", "MAX_SETTLE_STEPS", "MAX_SOLVER_ITERATIONS", "MAX_TRIAL_STEPS", "MIN_TIME_STEP_S", "M_PER_MM",
           "PHYSICS_BOUNDS", "ActionParams", "CheckParams", "CupLimits", "ObjectPhysics", "PhysicsParams", "require_trial_steps",
           "trial_steps"]
