"""Physics verification of suggestions: the analogy proposes, pybullet decides.

Build a :class:`Verifier` (it builds and settles a :class:`World`) from a scene
and its task, then run trials of suggestions: push / pull / spatula at a point
along a vector, scene units and scene frame::

    from analogy.scene import load_scene
    from analogy.task import load_task
    from sim import ActionParams, Verifier, render_png

    task = load_task("scenes/books-shelf-2.toml")
    scene = load_scene(task.scene_file, task.unit, task.up)
    with Verifier(scene, task, actions=ActionParams.from_task(task, force_n=40)) as verifier:
        result = verifier.trial("pull", [20, 50, 170.75], [0, 1, 0])
        result.success, result.reason          # True, 'goal reached: bottom exposed 1.00 >= 0.50'
        result.to_dict()                       # success, reason, exposed, moved, final_poses, released
        render_png(verifier.world, "after.png", poses=result.final_poses, arrow=(result.point, result.vector, "pull"))

:mod:`sim.verify` describes a trial, :mod:`sim.goal` the goal check,
:mod:`sim.actions` the actions, :mod:`sim.world` the world, :mod:`sim.params`
every parameter and its default. ``analogy`` never imports this package;
importing it imports pybullet (quietly).
"""

from . import geometry
from .errors import GoalAlreadyMetError, NoGoalError, SimulationError, UnstableSceneError
from .goal import Measures, measure
from .params import ActionParams, CheckParams, ObjectPhysics, PhysicsParams
from .render import render_png
from .verify import TrialResult, Verifier, verify
from .world import World

__all__ = [
    "ActionParams",
    "CheckParams",
    "GoalAlreadyMetError",
    "Measures",
    "NoGoalError",
    "ObjectPhysics",
    "PhysicsParams",
    "SimulationError",
    "TrialResult",
    "UnstableSceneError",
    "Verifier",
    "World",
    "geometry",
    "measure",
    "render_png",
    "verify",
]
