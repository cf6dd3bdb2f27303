"""Verify a suggestion: perform it in the world and check the goal.

One trial (:meth:`Verifier.trial` or :func:`verify`):

1. the world is reset to the settled, untouched scene;
2. the suggestion is planned and checked (:func:`sim.actions.plan`); a point
   inside another object or an unreachable start gives a failed result
   with ``stage == "rejected"`` and nothing is simulated;
3. the effector is driven through its stroke, holds still for ``hold_s``, and
   the goal is checked (:func:`sim.goal.measure`): this decides ``success``;
4. the effector lets go, the scene settles for ``release_s`` and is measured
   again (``released``; reported, not decisive).

Before the first trial the goal is checked on the untouched scene: a task
without a goal raises NoGoalError, a goal that already holds raises
GoalAlreadyMetError (the task file must be wrong).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from analogy.errors import BadValueError
from analogy.scene import Scene
from analogy.task import require_goal

from . import actions as _actions
from .errors import GoalAlreadyMetError
from .goal import Measures, measure
from .params import ActionParams, CheckParams, PhysicsParams
from .world import World


@dataclass(frozen=True)
class TrialResult:
    """The outcome of one trial.

    success, reason  the goal check at the end of the stroke (while holding)
    exposed          face -> clear fraction, the task's expose faces
    moved            object -> (mm, degrees) since the scene file, every object
    final_poses      object -> (position (3,), quaternion (4,) x y z w), every object:
                     v' = R(q) v + position for v as written in the scene file,
                     scene units and scene frame
    released         the same measures after letting go and settling (Measures)
    op, point, vector  the suggestion (scene units and frame)
    stage            "simulated", or "rejected" when it failed before simulating
    failures         the failed conditions: subset of ("exposed", "still", "dropped"),
                     or ("rejected",)
    stroke_mm        the stroke used (0 when rejected)
    steps            physics steps simulated
    wall_s           wall-clock seconds of the trial (not part of to_dict)
    """

    success: bool
    reason: str
    exposed: dict
    moved: dict
    final_poses: dict
    released: Measures
    op: str = ""
    point: tuple = ()
    vector: tuple = ()
    stage: str = "simulated"
    failures: tuple = ()
    stroke_mm: float = 0.0
    steps: int = 0
    wall_s: float = field(default=0.0, compare=False)

    def to_dict(self) -> dict:
        """{"success", "reason", "exposed", "moved", "final_poses", "released"}; released
        holds success, reason, exposed, moved and final_poses after letting go."""
        main = Measures(self.success, self.reason, self.exposed, self.moved, self.final_poses).to_dict()
        main["released"] = self.released.to_dict()
        return main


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
        if world is not None and (task.target, tuple(task.static)) != (world.task.target, tuple(world.task.static)):
            raise BadValueError("the world was built for another task (target or static objects differ): build a World for this task")
        self.world = world if world is not None else World(scene, task, physics)
        try:
            self.actions = actions if actions is not None else ActionParams.from_task(task)
            self.check = check if check is not None else CheckParams.from_task(task)
            self.baseline = self._baseline()
        except BaseException:
            self.close()
            raise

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
        op, point, vector = _actions.check_suggestion(op, point, vector)
        start = time.perf_counter()
        world = self.world
        world.reset()
        suggestion = dict(op=op, point=_tuple(point), vector=_tuple(vector))
        planned = _actions.plan(world, op, point, vector, params)
        if isinstance(planned, str):
            untouched = self.baseline
            return TrialResult(
                False, planned, untouched.exposed, untouched.moved, untouched.final_poses, untouched,
                stage="rejected", failures=("rejected",), wall_s=time.perf_counter() - start, **suggestion,
            )  # fmt: skip
        effector = _actions.attach(world, planned, params)
        on_step = None if recorder is None else recorder.begin(world, planned, effector)
        try:
            steps = _actions.drive(world, effector, planned, params, on_step=on_step)
            hold = _steps(params.hold_s, world)
            _step(world, hold, on_step)
            goal = measure(world, self.check)
            if recorder is not None:
                recorder.at_check(world, self.check)
        finally:  # never leave an effector in the world: the next reset expects none
            _actions.release(world, effector)
        settle = _steps(params.release_s, world)
        _step(world, settle, None if recorder is None else recorder.released_step(world))
        released = measure(world, self.check)
        return TrialResult(
            goal.success, goal.reason, goal.exposed, goal.moved, goal.final_poses, released,
            failures=goal.failures, stroke_mm=round(planned.stroke_mm, 6), steps=steps + hold + settle,
            wall_s=time.perf_counter() - start, **suggestion,
        )  # fmt: skip


    def run(self, suggestions, actions: ActionParams | None = None) -> list[TrialResult]:
        """Trials of many suggestions, each an (op, point, vector) triple, in order."""
        return [self.trial(op, point, vector, actions) for op, point, vector in suggestions]


def _step(world: World, n: int, on_step) -> None:
    """world.step(n), calling on_step() after each step when given (the same steps either way)."""
    if on_step is None:
        world.step(n)
        return
    for _ in range(n):
        world.step(1)
        on_step()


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
