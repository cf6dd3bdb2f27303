"""Checks every generated scene passes before it is written; a failure is a generator bug.

- the arguments: a known family, counts and seeds that are integers >= 0;
- physical sanity (:func:`analogy.builder.physics_problems` with the near-gap
  threshold ``TOL.gen_near_gap_mm`` in the scene's unit);
- the goal is blocked at the start (:func:`check_goal_blocked`).
"""

from __future__ import annotations

import numpy as np

from ..builder import physics_problems
from ..constants import TOL
from ..contact import default_tolerance, exact_contacts
from ..errors import AnalogyError, BadValueError
from ..frames import FACE_INDEX, to_canonical
from .placement import UM_PER_MM
from .taskfile import UM_PER_UNIT


def check_family(family, valid) -> str:
    """``family`` if it is one of ``valid``, else BadValueError listing them."""
    if family not in valid:
        raise BadValueError(f"unknown scene family {family!r}; families are {', '.join(valid)}")
    return family


def check_count(what: str, value) -> int:
    """``value`` as an int if it is an integer >= 0 (not a bool), else BadValueError naming ``what``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise BadValueError(f"{what} must be an integer >= 0, got {value!r}")
    return int(value)


def check_physics(objects, static, up: str, unit: str, where: str) -> None:
    """physics_problems with the near-gap threshold TOL.gen_near_gap_mm in scene units; a problem is a generator bug."""
    near_gap = TOL.gen_near_gap_mm * UM_PER_MM / UM_PER_UNIT[unit]
    problems = physics_problems(objects, static=static, up=up, near_gap=near_gap)
    if problems:
        raise AnalogyError(f"generator bug: scene {where} is not physically sane: " + "; ".join(problems))


def check_goal_blocked(objects, target: int, expose, mode: str, up: str, unit: str, where: str) -> None:
    """The exact contact analysis of the target (and the objects near it) blocks its goal faces."""
    tol = default_tolerance(unit)
    lower = np.array([o.box.lower for o in objects])
    upper = np.array([o.box.upper for o in objects])
    near = np.all((lower <= upper[target] + tol) & (lower[target] <= upper + tol), axis=1)
    near[target] = False
    chosen = [target] + np.flatnonzero(near).tolist()
    meshes = [(to_canonical(objects[k].vertices, up), objects[k].faces) for k in chosen]
    levels, _ = exact_contacts(meshes, tol)
    blocked = [levels[0, FACE_INDEX[f]] > 0 for f in expose]
    if not (all(blocked) if mode == "all" else any(blocked)):
        raise AnalogyError(f"generator bug: scene {where}: the goal {list(expose)} ({mode}) already holds; "
                           f"levels of the target {levels[0].tolist()}")
