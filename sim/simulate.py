"""One action a user gives, performed in physics: the library side of ``analogy simulate``.

:func:`simulate` builds the scene's world (the same physics as ``solve
--verify``), performs one push / pull / spatula at a point along a vector
(scene units and frame) and returns the trial's record as a JSON-ready dict:
``scene``, ``op``, ``point``, ``vector`` and :meth:`sim.verify.TrialResult.to_dict`
(``success``, ``reason``, ``exposed``, ``moved``, ``final_poses``, ``released``).
The honest-physics fields of issue 8 (``held``, ``peak_force_n``, ...) come with
that physics (branch physics-wip). Bad input raises the package's errors (BadValueError,
TaskFileError, UnknownObjectError, ...).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from analogy.errors import BadValueError

from .params import ActionParams, CheckParams, PhysicsParams
from .verify import Verifier


def parse_triple(text: str, what: str) -> np.ndarray:
    """(3,) floats from "x,y,z"; BadValueError naming ``what`` otherwise (finite numbers only)."""
    parts = [t.strip() for t in str(text).split(",")]
    if len(parts) != 3:
        raise BadValueError(f"{what} must be three numbers x,y,z, got {str(text)[:80]!r}")
    try:
        values = np.array([float(t) for t in parts], dtype=np.float64)
    except ValueError:
        raise BadValueError(f"{what} must be three numbers x,y,z, got {str(text)[:80]!r}") from None
    if not np.all(np.isfinite(values)):
        raise BadValueError(f"{what} must be finite, got {str(text)[:80]!r}")
    return values


def simulate(scene, task, op: str, point, vector, *, physics: PhysicsParams | None = None,
             actions: ActionParams | None = None, check: CheckParams | None = None, render_dir=None) -> dict:
    """Perform one action on the scene and return its record (see the module)."""
    if np.linalg.norm(np.asarray(vector, dtype=np.float64)) == 0.0 or not math.isfinite(float(np.linalg.norm(vector))):
        raise BadValueError(f"the vector must be a non-zero, finite direction, got {tuple(vector)!r}")
    with Verifier(scene, task, physics=physics, actions=actions, check=check) as verifier:
        result = verifier.trial(op, point, vector)
        record = {"scene": scene.name, "op": op, "point": list(result.point), "vector": list(result.vector)}
        record.update(result.to_dict())
        if render_dir is not None:
            from .render import render_png

            folder = Path(render_dir)
            folder.mkdir(parents=True, exist_ok=True)
            world = verifier.world
            world.reset()
            arrow = (np.asarray(point, dtype=np.float64), np.asarray(vector, dtype=np.float64), op)
            stem = f"{scene.name}-{op}"
            render_png(world, folder / f"{stem}-before.png", highlight=task.target, arrow=arrow)
            render_png(world, folder / f"{stem}-after.png", highlight=task.target, arrow=arrow, poses=result.final_poses)
    return record
