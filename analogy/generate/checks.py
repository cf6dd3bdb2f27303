"""Checks every generated scene passes before it is written; a failure is a generator bug.

- the arguments: a known family, counts and seeds that are integers >= 0;
- physical sanity (:func:`analogy.builder.physics_problems` with the near-gap
  threshold ``TOL.gen_near_gap_mm`` in the scene's unit);
- the goal is blocked at the start, by the physics goal check's measure
  (:func:`goal_clear_fractions`, on the layout before it is turned: a layout
  that fails it is drawn again) and by the exact contact analysis
  (:func:`check_goal_blocked`, on the placed scene).
"""

from __future__ import annotations

import numpy as np

from ..builder import physics_problems
from ..constants import TOL
from ..contact import default_tolerance, exact_contacts
from ..errors import AnalogyError, BadValueError
from ..frames import FACE_INDEX, to_canonical
from .exposure import clear_fraction
from .meshes import part_mesh
from .placement import UM_PER_MM, Layout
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


def goal_clear_fractions(layout: Layout) -> dict[str, float]:
    """Clear fraction of each goal face of the layout's target, as the physics goal check measures it.

    Stricter than the physics check by ``TOL.gen_goal_margin_mm`` (shorter rays),
    on the layout (canonical frame, mm): turning, shifting and units do not change it.
    """
    target = layout.parts[layout.target]
    lower, upper = np.array(target.lower) / UM_PER_MM, np.array(target.upper) / UM_PER_MM
    others = [part_mesh(p) for k, p in enumerate(layout.parts) if k != layout.target]
    reach = TOL.gen_goal_clearance_mm - TOL.gen_goal_margin_mm
    return {face: clear_fraction(lower, upper, face, others, TOL.gen_goal_grid, TOL.gen_goal_inside_mm, reach)
            for face in layout.expose}


def goal_blocked(layout: Layout) -> bool:
    """True when the physics goal check would find the layout's goal not yet reached (mode all / any)."""
    exposed = [v >= TOL.gen_goal_fraction for v in goal_clear_fractions(layout).values()]
    return not (all(exposed) if layout.expose_mode == "all" else any(exposed))
