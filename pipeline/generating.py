"""Generated scenes checked in physics: a scene pybullet cannot bring to rest is drawn again.

The generator (:mod:`analogy.generate`) checks its layouts by geometry alone: no overlap, every
object supported, the goal blocked. About one scene in a hundred still does not come to rest in
pybullet (freezer-stack-9101-0102: a pizza box rocking on a corner of its contact, faster at
each window of settling), and every trial of it would be refused. ``analogy generate --settle``
builds and settles each written scene as a trial would (:class:`sim.world.World`, strict) and
has the generator draw it again while it is refused.
"""

from __future__ import annotations

from pathlib import Path

from .problem import load_problem


def not_at_rest(task_path) -> str | None:
    """Why the scene of ``task_path`` is refused by the physics (its World does not settle: the
    :class:`sim.errors.UnstableSceneError` message), or None when it comes to rest."""
    from sim import UnstableSceneError, World

    problem = load_problem(Path(task_path))
    try:
        World(problem.scene, problem.task).close()
    except UnstableSceneError as exc:
        return str(exc)
    return None
