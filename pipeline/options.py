"""The options of solving, shared by every command, the evaluation and the Python API.

Defaults come from :data:`analogy.constants.DEFAULTS`; a bad value raises
BadValueError when the options are made, not halfway through a batch.
"""

from __future__ import annotations

from dataclasses import dataclass

from analogy.constants import DEFAULTS
from analogy.contact import METHODS, check_tolerance
from analogy.errors import BadValueError
from analogy.scoring import Weights, get_scorer


@dataclass(frozen=True)
class SolveOptions:
    """How a target is matched against the knowledge.

    contact       : ``exact`` (the meshes) or ``legacy`` (the original's centroid rule)
    tolerance     : contact distance in scene units; None = 3 mm in the scene's unit
    scorer        : ``legacy`` (Listing A.1), the path of a TOML weights file, or Weights
    top_scenes    : source examples kept
    top_rotations : rotations kept per source example
    """

    contact: str = DEFAULTS.contact
    tolerance: float | None = None
    scorer: str | Weights = DEFAULTS.scorer
    top_scenes: int = DEFAULTS.top_scenes
    top_rotations: int = DEFAULTS.top_rotations

    def __post_init__(self) -> None:
        for name in ("top_scenes", "top_rotations"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise BadValueError(f"{name} must be a whole number >= 1, got {value!r}")
        if self.contact not in METHODS:
            raise BadValueError(f"contact must be one of {', '.join(METHODS)}, got {self.contact!r}")
        if self.tolerance is not None:
            check_tolerance(self.tolerance)
        get_scorer(self.scorer)  # fail now, not in every scene of a batch

    @property
    def weights(self) -> Weights:
        """The scorer's weights."""
        return get_scorer(self.scorer)
