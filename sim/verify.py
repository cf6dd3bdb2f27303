"""Verify a suggestion: perform it in the world and check the goal.

One trial (:meth:`Verifier.trial` or :func:`verify`):

1. the world is reset to the settled, untouched scene;
2. the suggestion is planned and checked (:func:`sim.actions.plan`); a point
   inside another object, an unreachable start or a suction cup that fits
   nowhere gives a failed result with ``stage == "rejected"`` and nothing is
   simulated;
3. the effector is driven through its stroke (force-limited, see
   :mod:`sim.actions`), holds still for ``hold_s``, and the goal is checked
   while it holds, the effector counting as an obstacle (``held``);
4. the effector lets go, the scene settles for ``release_s`` (longer while anything
   still moves, up to ``release_max_s``) and the goal is checked again (``released``),
   and :func:`sim.goal.fallen` looks for anything that fell or tipped over.

Success = nothing fell, and the goal held at step 3 or at step 4;
``decided_by`` says which ("held" first). Every trial reports
``peak_force_n``, the largest force the drive applied (never more than
``force_n``), and, for a pull, the cup and when it let go.

Before the first trial the goal is checked on the untouched scene: a task
without a goal raises NoGoalError, a goal that already holds raises
GoalAlreadyMetError (the task file must be wrong).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from analogy.errors import BadValueError
from analogy.scene import Scene
from analogy.task import require_goal

from . import actions as _actions
from . import statics
from .errors import GoalAlreadyMetError
from .goal import Measures, fallen, measure
from .params import M_PER_MM, MM_PER_M, ActionParams, CheckParams, PhysicsParams, require_trial_steps
from .world import World

#: A world whose every object is within this many mm and degrees of its start, at rest, is the start again
#: (:meth:`Verifier._as_it_was`): far below what the goal check resolves (its clearance is 10 mm).
UNCHANGED_MM = 0.5
UNCHANGED_DEG = 0.5

#: :meth:`Verifier.forecast` of a suggestion, in trial order: no test predicts it fails; a prediction
#: (goal travel, cup load, carried off: estimates) says it fails; the trial would refuse it (certain).
LIKELY, PREDICTED, REFUSED = 0, 1, 2


@dataclass(frozen=True)
class TrialResult:
    """The outcome of one trial.

    success, reason  the verdict: nothing fell and the goal held while held or after release
    exposed          face -> clear fraction, the task's expose faces, at the end of the
                     stroke while the effector holds (it blocks faces too)
    moved            object -> (mm, degrees) since the scene file, every object, then
    final_poses      object -> (position (3,), quaternion (4,) x y z w), every object, then:
                     v' = R(q) v + position for v as written in the scene file,
                     scene units and scene frame
    after_release    the same measures after letting go and settling (Measures)
    held, released   the goal held at the end of the stroke / after release (bool)
    decided_by       "held", "released" or "" (failed)
    fell             what fell or tipped over after release (reasons, file order)
    peak_force_n     largest length of the drive's force over the trial (N)
    peak_contact_n   largest contact force of the effector on the target (N)
    stalled_s        seconds the drive stood at its force limit; stopped: it gave up the stroke
    cup_mm           pull: diameter of the cup used (0 otherwise); let_go: when and why it let go
    at_peak_force    what the drive's force went into at its peak: the target's inertia and weight and the
                     contacts that pushed back most (sim.actions.Resisted.to_dict), None when rejected
    at_let_go        the same when the cup let go (None: it held, or no cup)
    op, point, vector  the suggestion (scene units and frame)
    stage            "simulated", or "rejected" when it failed before simulating
    failures         the failed conditions: subset of ("exposed", "still", "fell"), or ("rejected",)
    stroke_mm        the stroke used (0 when rejected)
    steps            physics steps simulated
    wall_s           wall-clock seconds of the trial (not part of to_dict)
    """

    success: bool
    reason: str
    exposed: dict
    moved: dict
    final_poses: dict
    after_release: Measures
    op: str = ""
    point: tuple = ()
    vector: tuple = ()
    stage: str = "simulated"
    failures: tuple = ()
    stroke_mm: float = 0.0
    steps: int = 0
    held: bool = False
    released: bool = False
    decided_by: str = ""
    fell: tuple = ()
    peak_force_n: float = 0.0
    peak_contact_n: float = 0.0
    stalled_s: float = 0.0
    stopped: bool = False
    cup_mm: float = 0.0
    let_go: str = ""
    at_peak_force: dict | None = None
    at_let_go: dict | None = None
    wall_s: float = field(default=0.0, compare=False)

    def to_dict(self) -> dict:
        """JSON-ready: success, reason, held, released, decided_by, peak_force_n, exposed, moved,
        final_poses, after_release (success, reason, exposed, moved, final_poses), then the
        effector's record (peak_contact_n, stalled_s, stopped, cup_mm, let_go, fell, at_peak_force, at_let_go)."""
        main = {"success": self.success, "reason": self.reason, "held": self.held, "released": self.released,
                "decided_by": self.decided_by, "peak_force_n": self.peak_force_n}  # fmt: skip
        state = Measures(self.success, self.reason, self.exposed, self.moved, self.final_poses).to_dict()
        main.update({k: state[k] for k in ("exposed", "moved", "final_poses")})
        main["after_release"] = self.after_release.to_dict()
        main.update(peak_contact_n=self.peak_contact_n, stalled_s=self.stalled_s, stopped=self.stopped,
                    cup_mm=self.cup_mm, let_go=self.let_go, fell=list(self.fell), at_peak_force=self.at_peak_force,
                    at_let_go=self.at_let_go)  # fmt: skip
        return main


def verdict(held: Measures, released: Measures, fell: tuple, let_go: str) -> tuple[bool, str, str, tuple]:
    """(success, reason, decided_by, failures) of a trial from its two goal checks and what fell."""
    failures = []
    if fell:
        failures.append("fell")
    if not (held.success or released.success):
        failures.extend(f for f in held.failures if f not in failures)
    success = not failures
    decided_by = ("held" if held.success else "released") if success else ""
    if success:
        reason = (f"goal reached while held: {held.reason.removeprefix('goal reached: ')}" if decided_by == "held"
                  else f"goal reached after release: {released.reason.removeprefix('goal reached: ')}")  # fmt: skip
    else:
        parts = []
        if fell:
            parts.append("fell: " + "; ".join(fell))
        if not (held.success or released.success):
            parts.append(f"while held: {held.reason}")
            parts.append(f"after release: {released.reason}")
        reason = "; ".join(parts)
    if let_go:
        reason += f" ({let_go})"
    return success, reason, decided_by, tuple(failures)


class Verifier:
    """Builds the world of a scene once and runs many trials on it.

    scene, task    analogy Scene and Task (the task must have a goal)
    physics, actions, check   parameters; default: each ``from_task(task)``
    world          an existing World of this scene to use instead of building one

    Raises NoGoalError, GoalAlreadyMetError, UnstableSceneError, TaskFileError.
    """

    def __init__(
        self,
        scene: Scene,
        task,
        *,
        physics: PhysicsParams | None = None,
        actions: ActionParams | None = None,
        check: CheckParams | None = None,
        world: World | None = None,
    ):
        require_goal(task)
        self._own_world = world is None
        self._travel = {}  # (op, direction, longest stroke) -> goal_travel_mm in the untouched world
        self._statics = None  # sim.statics.need of the settled target, computed on first use
        self._footprint = None  # sim.statics.footprint of the settled target, computed on first use
        self._plans: dict = {}  # (op, point, vector, actions) -> the trial's plan or why not (Verifier._plan)
        if world is not None and (task.target, tuple(task.static)) != (world.task.target, tuple(world.task.static)):
            raise BadValueError("the world was built for another task (target or static objects differ): build a World for this task")
        self.world = world if world is not None else World(scene, task, physics)
        try:
            self.actions = actions if actions is not None else ActionParams.from_task(task)
            self._check_steps(self.actions)
            self.check = check if check is not None else CheckParams.from_task(task)
            self.baseline = self._baseline()
        except BaseException:
            self.close()
            raise

    def _check_steps(self, actions: ActionParams) -> None:
        """TaskFileError (naming the task) when a trial of ``actions`` could take more physics steps than
        MAX_TRIAL_STEPS in this world (:func:`sim.params.require_trial_steps`)."""
        require_trial_steps(self.world.physics, actions, self.world.task)

    def _baseline(self) -> Measures:
        self.world.reset()
        before = measure(self.world, self.check)
        exposure_ok = "exposed" not in before.failures
        if exposure_ok:
            task = self.world.task
            raise GoalAlreadyMetError(
                task.path or task.scene_file,
                f"the goal already holds in the untouched scene ({before.reason}): "
                "check [task] target, expose and expose_mode",
            )
        return before

    def close(self) -> None:
        """Close the world if this Verifier built it."""
        if self._own_world and getattr(self, "world", None) is not None:
            self.world.close()

    def __enter__(self) -> "Verifier":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def trial(self, op: str, point, vector, actions: ActionParams | None = None, recorder=None) -> TrialResult:
        """Perform one suggestion (op in push/pull/spatula; point, vector (3,) scene units and frame).

        recorder : optional :class:`sim.recording.Recorder` (the viewer and the pictures): it reads
                   poses while the trial runs and never changes it; the result is the same without it
        """
        params = actions if actions is not None else self.actions
        if actions is not None:
            self._check_steps(params)
        op, point, vector = _actions.check_suggestion(op, point, vector)
        start = time.perf_counter()
        world = self.world
        suggestion = dict(op=op, point=_tuple(point), vector=_tuple(vector))
        planned = self._plan(op, point, vector, params)
        if isinstance(planned, str):
            untouched = self.baseline
            return TrialResult(
                False, planned, untouched.exposed, untouched.moved, untouched.final_poses, untouched,
                stage="rejected", failures=("rejected",), wall_s=time.perf_counter() - start, **suggestion,
            )  # fmt: skip
        effector = _actions.attach(world, planned, params)
        on_step = None if recorder is None else recorder.begin(world, planned, effector)
        try:
            record = _actions.drive(world, effector, planned, params, on_step=on_step)
            goal = measure(world, self.check, effectors=True)
            if recorder is not None:
                recorder.at_check(world, self.check)
        finally:  # never leave an effector in the world: the next reset expects none
            _actions.release(world, effector)
        if not goal.success and self._as_it_was(goal):
            settle, after, fell = 0, self.baseline, ()  # the release would only show the start again
            if recorder is not None:
                recorder.released_at_rest(world)
        else:
            settle = _steps(params.release_s, world)
            on_release = None if recorder is None else recorder.released_step(world)
            _step(world, settle, on_release)
            settle += _settle_after_release(world, params, on_release)
            after = measure(world, self.check)
            fell = fallen(world, self.check)
        success, reason, decided_by, failures = verdict(goal, after, fell, record.let_go)
        return TrialResult(
            success, reason, goal.exposed, goal.moved, goal.final_poses, after,
            failures=failures, stroke_mm=round(planned.stroke_mm, 6), steps=record.steps + settle,
            held=goal.success, released=after.success, decided_by=decided_by, fell=fell,
            peak_force_n=record.peak_force_n, peak_contact_n=record.peak_contact_n, stalled_s=record.stalled_s,
            stopped=record.stopped, cup_mm=planned.cup.diameter_mm if planned.cup is not None else 0.0,
            let_go=record.let_go, at_peak_force=None if record.at_peak is None else record.at_peak.to_dict(),
            at_let_go=None if record.at_let_go is None else record.at_let_go.to_dict(),
            wall_s=time.perf_counter() - start, **suggestion,
        )  # fmt: skip

    def _as_it_was(self, goal: Measures) -> bool:
        """Whether the world, with the effector about to let go, is the one the trial started from: every
        object within UNCHANGED_MM and UNCHANGED_DEG of its pose at the start (the baseline's) and at rest.
        Then the release would settle back to the start, where the goal is blocked (a Verifier refuses a
        scene whose goal already holds), so it is not simulated and the after-release measures are the start's."""
        if self.world.fastest_mm_s() > self.world.settle_rate_mm_s:
            return False
        start, mm_per_unit = self.baseline.final_poses, self.world.scale * MM_PER_M
        for name, (position, quaternion) in goal.final_poses.items():
            if name not in start:
                return False
            shift_mm = float(np.linalg.norm(np.subtract(position, start[name][0]))) * mm_per_unit
            turn_deg = math.degrees(2.0 * math.acos(min(1.0, abs(float(np.dot(quaternion, start[name][1]))))))
            if shift_mm >= UNCHANGED_MM or turn_deg >= UNCHANGED_DEG:
                return False
        return True

    def goal_before_contact(self, op: str, vector, actions: ActionParams | None = None) -> bool | None:
        """True when the target, moved rigidly along the suggestion's motion in the untouched scene,
        would have its goal exposed before it meets another object (:func:`sim.actions.goal_travel_mm`
        finds a travel), False when not, None when ``op`` does not carry the target (a spatula, a
        push that presses more than it slides) or the vector is no direction."""
        params = actions if actions is not None else self.actions
        direction = _unit(vector)
        if direction is None or _actions.motion(self.world, op, direction) is None:
            return None
        self.world.reset()
        return self._goal_travel(op, direction, params) is not None

    def cup_overloaded(self, op: str, point, vector, actions: ActionParams | None = None) -> bool | None:
        """For a pull: True when the cup its plan picks could not carry even the weight of the target and
        what it carries (:meth:`World.riders`, lifted and accelerated along) and the stroke's acceleration
        (:func:`sim.actions.cup_start_utilisation` over 1; a bread slice lifted by a 10 mm cup), False when
        it could; None for a push or spatula or a pull that cannot be planned."""
        if op != "pull":
            return None
        params = actions if actions is not None else self.actions
        op, point, vector = _actions.check_suggestion(op, point, vector)
        planned = self._plan(op, point, vector, params)  # its stroke does not choose the cup
        if isinstance(planned, str):
            return None
        world = self.world
        riders = world.riders(world.target)
        resist = statics.contact_friction_n(world, planned.direction, riders)
        mass = world.target.mass + sum(b.mass for b in riders)
        return _actions.cup_start_utilisation(planned, mass, world.up, params, resist) > 1.0

    def carried_off(self, op: str, point, vector, actions: ActionParams | None = None) -> bool | None:
        """For a push or pull that carries the target: True when the target, moved rigidly along the motion
        (:func:`sim.actions.motion`) by the trial's stroke less the goal margin (``goal_margin_mm``: the lag
        behind the drive that the automatic stroke allows for, so the travel the stroke is meant to give),
        would have its centre of mass beyond what carries it, so that it tips off when let go and the trial
        fails on "fell" (a Jenga block pulled out past its middle; :func:`sim.statics.carried_off`); False
        when it stays carried; None when ``op`` does not carry the target, the suggestion cannot be planned
        or the target rests on no area."""
        params = actions if actions is not None else self.actions
        op, point, vector = _actions.check_suggestion(op, point, vector)
        direction = _unit(vector)
        moving = None if direction is None else _actions.motion(self.world, op, direction)
        if moving is None:
            return None
        planned = self._plan(op, point, vector, params)
        if isinstance(planned, str):
            return None
        along, scale = moving
        travel_mm = max(0.0, planned.stroke_mm - (params.goal_margin_mm or 0.0))
        return statics.carried_off(self.world, along * travel_mm * M_PER_MM * scale, self._feet())

    def rejected(self, op: str, point, vector, actions: ActionParams | None = None) -> str | None:
        """Why :meth:`trial` would refuse the suggestion before simulating anything (its plan,
        :func:`sim.actions.plan`, gives a reason: the effector cannot get to the point, no cup lies flat
        there), or None when it can be planned. The same plan as the trial's, with the same ``actions``
        (a learned stroke sets a blade's length), so this is certain, not a prediction."""
        params = actions if actions is not None else self.actions
        op, point, vector = _actions.check_suggestion(op, point, vector)
        planned = self._plan(op, point, vector, params)
        return planned if isinstance(planned, str) else None

    def _plan(self, op: str, point: np.ndarray, vector: np.ndarray, params: ActionParams):
        """The trial's plan of the suggestion in the untouched world (reset here): :func:`sim.actions.plan`
        with the goal's travel as the stroke when ``params`` leave it automatic, or the reason (str) why
        it cannot be carried out. Planned once per suggestion and settings: every trial starts from the
        same settled scene, so the trial order's tests and the trial itself share it."""
        self.world.reset()
        key = (op, np.asarray(point, dtype=np.float64).tobytes(), np.asarray(vector, dtype=np.float64).tobytes(), params)
        if key not in self._plans:
            automatic = params.stroke_mm is None and params.goal_margin_mm is not None
            self._plans[key] = _actions.plan(self.world, op, point, vector, params,
                                             self._goal_travel(op, vector, params) if automatic else None)
        return self._plans[key]

    def _feet(self):
        """:func:`sim.statics.footprint` of the settled target (the world must be reset), computed once: the
        statics' bounds and the carried-off prediction read the same samples."""
        if self._footprint is None:
            self._footprint = statics.footprint(self.world)
        return self._footprint

    def forecast(self, op: str, point, vector, actions: ActionParams | None = None) -> int:
        """What the tests without simulation say of the suggestion: REFUSED (2) when the trial would refuse
        it (:meth:`rejected`, with the trial's ``actions``: certain), PREDICTED (1) when a prediction says it
        will fail (its target would not reach its goal before meeting another object, :meth:`goal_before_contact`
        False; a pull's cup could not carry it, :meth:`cup_overloaded` True; the stroke would carry it off what
        carries it, :meth:`carried_off` True), else LIKELY (0). Every test reads the trial's own ``actions``
        (a learned or adapted stroke is the one the trial will drive)."""
        if self.rejected(op, point, vector, actions) is not None:
            return REFUSED
        predicted = (self.goal_before_contact(op, vector, actions) is False
                     or self.cup_overloaded(op, point, vector, actions) is True
                     or self.carried_off(op, point, vector, actions) is True)
        return PREDICTED if predicted else LIKELY

    def predicted_to_fail(self, op: str, point, vector, actions: ActionParams | None = None) -> bool:
        """True when a test without simulation says the suggestion will fail (:meth:`forecast` is not LIKELY)."""
        return self.forecast(op, point, vector, actions) != LIKELY

    def impossible(self, ops, actions: ActionParams | None = None) -> dict:
        """op -> why, for each of ``ops`` that no action can do: the least force moving the target needs
        (:mod:`sim.statics`) is more than its effector gives (for a pull, the largest cup that can lie on a
        free flat patch of the target). Operations not ruled out are left out."""
        params = actions if actions is not None else self.actions
        self.world.reset()
        if self._statics is None:
            self._statics = statics.need(self.world, self._feet())
        target = self.world.target
        out = {}
        for op in ops:
            bound = statics.bound(op, self._statics, params, self.world)
            if bound.impossible:
                out[op] = bound.reason(target.name, target.mass)
        return out

    def trial_order(self, suggestions, forecasts=None) -> list[int]:
        """Indices of ``suggestions`` ((op, point, vector) triples) in the order to try them: as given,
        except that those predicted to fail go after the rest and those the trial would refuse after
        them (:meth:`forecast`: a certain failure never goes before one that is only predicted), each
        group in its order. ``forecasts``: the suggestions' forecasts when the caller has them (each
        costs a plan)."""
        if forecasts is None:
            forecasts = [self.forecast(*s) for s in suggestions]
        return sorted(range(len(suggestions)), key=forecasts.__getitem__)

    def _goal_travel(self, op: str, vector, params: ActionParams) -> float | None:
        """:func:`sim.actions.goal_travel_mm` in the untouched world (it must be reset), once per
        operation, direction and longest stroke (all it reads of ``params``): every trial starts
        from the same settled scene."""
        direction = _unit(vector)
        if direction is None:
            return None  # no direction: the trial is refused before planning
        key = (op, tuple(np.round(direction, 12)), params.stroke_max_mm)
        if key not in self._travel:
            self._travel[key] = _actions.goal_travel_mm(self.world, self.check, op, direction, params)
        return self._travel[key]

    def run(self, suggestions, actions: ActionParams | None = None) -> list[TrialResult]:
        """Trials of many suggestions, each an (op, point, vector) triple, in order."""
        return [self.trial(op, point, vector, actions) for op, point, vector in suggestions]


def _unit(vector) -> np.ndarray | None:
    """``vector`` (3,) scaled to length 1, or None when it is not a finite, non-zero direction."""
    direction = np.asarray(vector, dtype=np.float64).reshape(-1)
    length = float(np.linalg.norm(direction)) if direction.size == 3 and np.all(np.isfinite(direction)) else 0.0
    return direction / length if length > 1e-12 else None


def _step(world: World, n: int, on_step) -> None:
    """world.step(n), calling on_step() after each step when given (the same steps either way)."""
    if on_step is None:
        world.step(n)
        return
    for _ in range(n):
        world.step(1)
        on_step()


def _settle_after_release(world: World, params: ActionParams, on_step) -> int:
    """Steps simulated after ``release_s`` while a dynamic object still moves faster than the at-rest rate
    (:attr:`World.settle_rate_mm_s`), in windows of ``settle_window_s``, up to ``release_max_s`` in all;
    none once an object has fallen below all the furniture (:meth:`World.fallen_off`: it fell, and would
    only fall further)."""
    window = max(1, _steps(world.physics.settle_window_s, world))
    left = _steps(params.release_max_s, world) - _steps(params.release_s, world)
    done = 0
    while done + window <= left and world.fastest_mm_s() > world.settle_rate_mm_s and not world.fallen_off():
        _step(world, window, on_step)
        done += window
    return done


def _steps(seconds: float, world: World) -> int:
    return int(round(seconds / world.physics.time_step_s))


def _tuple(v) -> tuple:
    return tuple(float(x) for x in np.asarray(v, dtype=np.float64))


def verify(
    world_or_scene,
    task,
    op: str,
    point,
    vector,
    params: ActionParams | None = None,
    *,
    check: CheckParams | None = None,
    physics: PhysicsParams | None = None,
) -> TrialResult:
    """One trial of a suggestion on a World (reused, reset first) or a Scene (built and closed).

    world_or_scene  World, or analogy Scene (then ``task`` and ``physics`` build the world)
    task            the Task; None with a World means the world's task
    op, point, vector  the suggestion: push / pull / spatula, (3,) and (3,) scene units and frame
    params          ActionParams (default from the task); check: CheckParams (default from the task)
    """
    if isinstance(world_or_scene, World):
        world = world_or_scene
        task = task if task is not None else world.task
        with Verifier(world.scene, task, actions=params, check=check, world=world) as verifier:
            return verifier.trial(op, point, vector)
    with Verifier(world_or_scene, task, physics=physics, actions=params, check=check) as verifier:
        return verifier.trial(op, point, vector)
