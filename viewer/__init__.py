"""The browser viewer (``analogy view``): a scene, its ranked candidates and their trials in 3D, on viser.

- :mod:`viewer.state` the session: problem, solution, recorded trials, what is being taught
  (no browser; everything through :mod:`pipeline`)
- :mod:`viewer.web`   the viser server that draws a session and turns clicks into its calls

This package sits above :mod:`pipeline`; viser is imported only by
:mod:`viewer.web` (``pip install -e '.[view]'``).
"""

from __future__ import annotations

from .state import Session

__all__ = ["Session"]
