"""Numbers as text for people: one way to print a point or a vector.

Every table, summary and failure reason prints coordinates through
:func:`vector_text`, so they look alike; the format spec says how wide or how
precise (``"8.2f"`` for aligned table columns, ``".4g"`` for prose).
"""

from __future__ import annotations

import re

import numpy as np

_MM = re.compile(r"(?<![\w.])(-?\d+(?:\.\d+)?) mm\b")


def vector_text(values, spec: str = ".4g") -> str:
    """``(x, y, z)`` with each number formatted by ``spec`` (e.g. ``"8.2f"``, ``".6g"``)."""
    return "(" + ", ".join(format(float(v), spec) for v in np.asarray(values, dtype=np.float64).ravel()) + ")"


def lengths_in_unit(text: str, unit: str) -> str:
    """``text`` with every length written ``<number> mm`` rewritten in ``unit`` (mm | cm | m), so a
    failure reason reads in the scene's units: ``moved 12.5 mm`` -> ``moved 1.25 cm``."""
    if unit == "mm":
        return text
    from .frames import unit_scale

    factor = unit_scale("mm", unit)
    return _MM.sub(lambda m: f"{float(m.group(1)) * factor:.4g} {unit}", text)
