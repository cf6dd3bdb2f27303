"""Numbers as text for people: one way to print a point or a vector.

Every table, summary and failure reason prints coordinates through
:func:`vector_text`, so they look alike; the format spec says how wide or how
precise (``"8.2f"`` for aligned table columns, ``".4g"`` for prose).
"""

from __future__ import annotations

import numpy as np


def vector_text(values, spec: str = ".4g") -> str:
    """``(x, y, z)`` with each number formatted by ``spec`` (e.g. ``"8.2f"``, ``".6g"``)."""
    return "(" + ", ".join(format(float(v), spec) for v in np.asarray(values, dtype=np.float64).ravel()) + ")"
