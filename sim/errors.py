"""Exceptions of the simulation. All are AnalogyError subclasses (the CLI prints one line).

Bad task input raises; a bad *suggestion* (a point inside another object, an
approach through a shelf) is not an error but a failed TrialResult with a reason.
"""

from __future__ import annotations

from analogy.errors import AnalogyError, GoalAlreadyMetError, NoGoalError

__all__ = ["GoalAlreadyMetError", "NoGoalError", "SimulationError", "UnstableSceneError"]


class SimulationError(AnalogyError):
    """The simulation cannot be run on this input (base class of sim errors)."""


class UnstableSceneError(SimulationError):
    """The untouched scene is not at rest: objects moved while settling, or still move.

    ``moved`` maps each offending object to (mm, degrees) it moved; ``why`` to what failed.
    """

    def __init__(self, scene: str, moved: dict, tolerance: tuple[float, float], why: dict | None = None, rate: float | None = None):
        self.scene = scene
        self.moved = dict(moved)
        self.tolerance = tolerance
        self.why = dict(why or {})
        listed = ", ".join(
            f"{name} moved {mm:.2f} mm / {deg:.2f} deg" + (f" ({self.why[name]})" if name in self.why else "")
            for name, (mm, deg) in self.moved.items()
        )
        rest = f", at rest below {rate:.2f} mm/s" if rate is not None else ""
        super().__init__(
            f"{scene}: the scene is not at rest: {listed} while settling "
            f"(tolerance {tolerance[0]:.3g} mm per layer of a pile / {tolerance[1]:g} deg{rest}); "
            "look for floating, overlapping or tipping objects, or list furniture under [scene] static"
        )
