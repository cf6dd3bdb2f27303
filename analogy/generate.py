"""Generate random, physically plausible scenes with task files, deterministic for a seed.

:func:`generate` writes ``count`` scenes of one family (or of all of them) into
a folder: per scene a task file ``<family>-<seed>-<i:04d>.toml`` (the schema of
:mod:`analogy.task` plus a ``[build]`` description, see :mod:`analogy.builder`,
and a ``[meta]`` table) and the ``.obj`` / ``.mtl`` it describes, written
exactly as :func:`analogy.builder.build_scene` writes them (byte for byte;
the files are written directly, without parsing the TOML back).

Families (:data:`FAMILIES`), after the dissertation's evaluation scenes
(section 5.2); sizes in mm, drawn on a 0.5 mm grid:

``books-shelf``    3-8 books (20-60 thick, 150-300 tall, 120-240 deep) standing upright
                   on a shelf board, gaps 0 or 0.5-25, back wall in 60 % (books
                   touching it or 0.5-3 mm in front); target: a book with both
                   neighbours touching; expose left and right (all), still = the two
                   neighbours.
``boxes-stack``    1-3 stacks of boxes (100-400 x 50-200 x 100-350 at the bottom, each
                   box above inside the one under it) on a shelf board, the target's
                   stack 2-3 high, the others 1-3, back wall in 50 %; target: the top
                   box of its stack; expose bottom, still = the boxes under it.
``box-corner``     a box (50-800 on each edge, at most 4 times as tall as its footprint
                   is narrow) on a floor against 1 or 2 walls (back, right, left;
                   touching or 0.5-2 mm off); target: the box; expose the sides facing
                   the walls (any).
``freezer-stack``  1-3 stacks of flat pizza boxes (200-450 square-ish, 25-60 thick) in
                   a closed freezer (floor, four walls, lid); stacks 1-2 high, 3 high
                   only in the back left corner touching both walls; target: any box
                   of a stack of 2 or more; expose bottom, still = the boxes under it.
``cans-shelf``     1-2 rows of 3-7 upright cans (32-sided cylinders, radius 25-50,
                   80-200 and at most 2.5 diameters tall) on a shelf board, gaps 0 or
                   0.5-15, back wall in 60 %, on squat cans sometimes a second tier on
                   the back row; target: a can with both neighbours touching (any row
                   or the tier); expose left and right (all), still = the two neighbours.
``bread-bin``      3-12 slices (12-25 thick, 80-140 tall and deep) standing in a row in
                   a bread bin (floor, back wall, side walls, lid; open front); target:
                   a slice with both neighbours touching; expose left and right (all),
                   still = the two neighbours.

Every scene is then turned about the up axis by a random number of quarter
turns (counter-clockwise seen from above; the goal's face names turn with it),
shifted by a random whole-mm offset, written in mm, cm or m, and a share
(:data:`Z_UP_SHARE`) is written z-up instead of y-up.

Physical plausibility holds by construction and is checked before writing:
objects rest exactly on their supports (coplanar faces), nothing overlaps,
every gap between facing sides is 0 or at least :data:`MIN_GAP_MM`, stacked
objects stand inside the footprint of what carries them. Layouts are made in
the canonical frame (y-up, front = +z, right = +x) in integer micrometres, so
touching faces are bit-identical after any turn, shift and unit. Each scene
passes :func:`analogy.builder.physics_problems` (with the near-gap threshold
:data:`MIN_GAP_MM`, expressed in the scene's unit) and its goal is blocked at
the start by the exact contact analysis of :mod:`analogy.contact` (every
exposed face for mode ``all``, one for ``any``), so the goal never holds
already.

Determinism: scene ``i`` of family ``f`` and seed ``s`` is drawn from
``numpy.random.default_rng(SeedSequence([s, crc32(f), i]))`` alone, so it does
not depend on ``count`` or on other scenes; family ``all`` makes scene ``i``
of family ``FAMILIES[i % 6]``, the same file (same name, same bytes) as
generating that family alone would.
"""

from __future__ import annotations

import json
import logging
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .builder import ObjectSpec, build_meshes, physics_problems, scene_header
from .contact import default_tolerance, exact_contacts
from .errors import AnalogyError, BadValueError
from .frames import CANONICAL_NORMALS, FACE_INDEX, FACES, canonical_matrix, to_canonical
from .objwrite import mtl_text, obj_text

log = logging.getLogger(__name__)

#: Scene families, in the order family ``all`` cycles through them.
FAMILIES: tuple[str, ...] = ("books-shelf", "boxes-stack", "box-corner", "freezer-stack", "cans-shelf", "bread-bin")
ALL = "all"

#: Version of the generator's layouts; recorded in ``[meta]``. A change of any
#: layout rule (scene i of a seed looks different) must bump it.
GENERATOR_VERSION = 1

UNIT_CHOICES = ("mm", "cm", "m")
#: Share of scenes written z-up (the rest y-up).
Z_UP_SHARE = 0.25
#: Smallest gap (mm) between two facing sides that do not touch; the issue's
#: "either 0 = touching or >= 0.5 mm". All sizes are on a grid of this step.
MIN_GAP_MM = 0.5
#: Sides of a cylinder (a multiple of 4 keeps its bounding box exact, see analogy.builder).
CAN_SEGMENTS = 32
#: Largest shift (mm) of a layout along each horizontal / the up axis.
MAX_OFFSET_MM = (500, 300)

_UM_PER_MM = 1000
#: Micrometres per scene unit, and the decimals that write a micrometre exactly.
_UM_PER_UNIT = {"mm": 1000, "cm": 10_000, "m": 1_000_000}
_DECIMALS = {"mm": 3, "cm": 4, "m": 6}
#: Near-gap threshold handed to physics_problems, mm: just under MIN_GAP_MM (float noise).
_NEAR_GAP_MM = MIN_GAP_MM - 0.001

#: (3, 3) int: a quarter turn about the canonical up axis (+y), counter-clockwise
#: seen from above: right (+x) -> back (-z), front (+z) -> right (+x).
_QUARTER_TURN = np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]], dtype=np.int64)
_QUARTER_TURN.flags.writeable = False

# Colours of the dissertation's scenes (their MTL files).
SHELF_COLOR = (0.447059, 0.094118, 0.294118)
WALL_COLOR = (1.0, 1.0, 1.0)
ROOM_COLOR = (0.639216, 0.286275, 0.643137)
TARGET_COLOR = (0.129412, 0.733333, 0.298039)
ITEM_COLORS = (
    (0.0, 0.627451, 0.909804),
    (0.243137, 0.278431, 0.796078),
    (0.92549, 0.105882, 0.137255),
    (0.533333, 0.0, 0.082353),
    (1.0, 0.498039, 0.145098),
    (0.996078, 0.945098, 0.0),
    (0.501961, 0.501961, 0.501961),
    (0.639216, 0.286275, 0.643137),
)


# --------------------------------------------------------------------------- layouts


@dataclass(frozen=True)
class Part:
    """One object of a layout: canonical frame (y-up), integer micrometres.

    lower, upper : (3,) int corners of its axis-aligned box; a ``cylinder``
                   stands upright (axis +y) with equal x and z extents (its diameter)
    label        : what it is, for the comment above its table ("book 2 of 5")
    """

    label: str
    shape: str
    lower: tuple[int, int, int]
    upper: tuple[int, int, int]
    color: tuple[float, float, float]
    static: bool = False


@dataclass
class _Layout:
    """A family's scene before turning, shifting and unit: parts in file order plus the goal."""

    parts: list[Part] = field(default_factory=list)
    target: int = -1
    expose: tuple[str, ...] = ()
    expose_mode: str = "any"
    still: tuple[int, ...] = ()
    parameters: dict = field(default_factory=dict)
    summary: str = ""

    def add(self, label, lower, upper, color, static=False, shape="box") -> int:
        """Append a part (corners in µm, canonical frame); returns its index."""
        lo, hi = tuple(int(v) for v in lower), tuple(int(v) for v in upper)
        if any(h <= l for l, h in zip(lo, hi)):
            raise AnalogyError(f"generator bug: part {label!r} has no volume ({lo} .. {hi})")
        self.parts.append(Part(label, shape, lo, hi, tuple(color), static))
        return len(self.parts) - 1


def _grid(rng, lo_mm: float, hi_mm: float, step_mm: float = MIN_GAP_MM) -> int:
    """A length in µm drawn uniformly from the multiples of ``step_mm`` in [lo_mm, hi_mm]."""
    step = int(round(step_mm * _UM_PER_MM))
    first = -((-int(round(lo_mm * _UM_PER_MM))) // step)  # ceil
    last = int(round(hi_mm * _UM_PER_MM)) // step
    if last < first:
        raise AnalogyError(f"generator bug: no multiple of {step_mm} mm in [{lo_mm}, {hi_mm}]")
    return step * (first + int(rng.integers(0, last - first + 1)))


def _gap(rng, p_touch: float, hi_mm: float) -> int:
    """A gap in µm: 0 (touching) with probability p_touch, else MIN_GAP_MM .. hi_mm."""
    if rng.random() < p_touch:
        return 0
    return _grid(rng, MIN_GAP_MM, hi_mm)


def _wall_gap(rng, p_touch: float = 0.4) -> int:
    """Gap (µm) of items to a back wall: touching, or a few tenths of a mm to 3 mm (as the 0.75 mm of books-shelf)."""
    if rng.random() < p_touch:
        return 0
    return int(rng.choice([500, 750, 1000, 1500, 2000, 3000]))


def _item_color(rng) -> tuple[float, float, float]:
    return ITEM_COLORS[int(rng.integers(len(ITEM_COLORS)))]


def _mm(um) -> float | int:
    """µm (int or list) to mm numbers for [meta] (ints where whole)."""
    if isinstance(um, (list, tuple)):
        return [_mm(v) for v in um]
    um = int(um)
    return um // _UM_PER_MM if um % _UM_PER_MM == 0 else um / _UM_PER_MM


def _shelf(layout: _Layout, rng, width: int, depth: int, wall: bool, wall_top: int) -> dict:
    """A shelf board (top at y = 0, x 0..width, z 0..depth) and optionally the wall behind it (front face z = 0)."""
    board = _grid(rng, 15, 30)
    layout.add("shelf board", (0, -board, 0), (width, 0, depth), SHELF_COLOR, static=True)
    params = {"board_mm": _mm([width, board, depth]), "back_wall": wall}
    if wall:
        thick = _grid(rng, 10, 25)
        layout.add("back wall", (0, -board, -thick), (width, wall_top, 0), WALL_COLOR, static=True)
        params["wall_mm"] = _mm([thick, wall_top + board])
    return params


def _row_gaps(rng, n: int, target: int | None, p_touch: float, hi_mm: float) -> list[int]:
    """n - 1 gaps (µm) between neighbours of a row; the two around ``target`` are 0."""
    gaps = [_gap(rng, p_touch, hi_mm) for _ in range(n - 1)]
    if target is not None:
        gaps[target - 1] = gaps[target] = 0
    return gaps


def _books_shelf(rng) -> _Layout:
    """Books standing side by side on a shelf board; the target's neighbours touch it."""
    n = int(rng.integers(3, 9))
    thick = [_grid(rng, 20, 60) for _ in range(n)]
    height = [_grid(rng, 150, 300) for _ in range(n)]
    depth = [_grid(rng, 120, 240) for _ in range(n)]
    target = int(rng.integers(1, n - 1))
    gaps = _row_gaps(rng, n, target, 0.5, 25)
    wall = bool(rng.random() < 0.6)
    back = _wall_gap(rng) if wall else _grid(rng, 0, 40)
    left, right = _grid(rng, 20, 300), _grid(rng, 20, 300)
    width = left + sum(thick) + sum(gaps) + right
    board_depth = back + max(depth) + _grid(rng, 0, 60)
    layout = _Layout(expose=("left", "right"), expose_mode="all")
    params = {"books": n, "target_position": target}
    params.update(_shelf(layout, rng, width, board_depth, wall, max(height) + _grid(rng, 20, 300)))
    params.update({"thickness_mm": _mm(thick), "height_mm": _mm(height), "depth_mm": _mm(depth),
                   "gaps_mm": _mm(gaps), ("back_gap_mm" if wall else "back_offset_mm"): _mm(back)})
    x, books = left, []
    for k in range(n):
        label = f"book {k + 1} of {n}" + (", the target" if k == target else "")
        color = TARGET_COLOR if k == target else _item_color(rng)
        books.append(layout.add(label, (x, 0, back), (x + thick[k], height[k], back + depth[k]), color))
        x += thick[k] + (gaps[k] if k < n - 1 else 0)
    layout.target, layout.still = books[target], (books[target - 1], books[target + 1])
    layout.parameters = params
    layout.summary = f"{n} books standing on a shelf{' against a back wall' if wall else ''}; take book {target + 1}"
    return layout


def _stack_sizes(rng, levels: int, bottom, smallest, height, keep_same: float, shrink: float):
    """Sizes (w, h, d) and offsets (dx, dz) in µm of the boxes of a stack, bottom first.

    bottom   : (w, d) µm of the bottom box
    smallest : (w, d) mm, the least footprint of any box
    height   : (lo, hi) mm of every box's height
    An upper box keeps the footprint of the one under it with probability
    ``keep_same``, else shrinks to between ``shrink`` of it and all of it and
    sits inside it (offsets from its left-back corner), so every box stands
    inside the footprint of the one carrying it.
    """
    w, d = bottom
    boxes = [(w, _grid(rng, *height), d, 0, 0)]
    for _ in range(levels - 1):
        pw, _, pd, _, _ = boxes[-1]
        if rng.random() < keep_same:
            w, d, dx, dz = pw, pd, 0, 0
        else:
            w = _grid(rng, min(pw / _UM_PER_MM, max(smallest[0], shrink * pw / _UM_PER_MM)), pw / _UM_PER_MM)
            d = _grid(rng, min(pd / _UM_PER_MM, max(smallest[1], shrink * pd / _UM_PER_MM)), pd / _UM_PER_MM)
            dx, dz = _grid(rng, 0, (pw - w) / _UM_PER_MM), _grid(rng, 0, (pd - d) / _UM_PER_MM)
        boxes.append((w, _grid(rng, *height), d, dx, dz))
    return boxes


def _place_stack(layout: _Layout, rng, boxes, x: int, z: int, name: str, target_level: int | None) -> list[int]:
    """Add a stack (from _stack_sizes) with its bottom box's left-back-bottom corner at (x, 0, z)."""
    indices, y = [], 0
    for level, (w, h, d, dx, dz) in enumerate(boxes):
        x, z = x + dx, z + dz
        label = f"{name}, box {level + 1} of {len(boxes)} from the bottom"
        if level == target_level:
            label += ", the target"
        color = TARGET_COLOR if level == target_level else _item_color(rng)
        indices.append(layout.add(label, (x, y, z), (x + w, y + h, z + d), color))
        y += h
    return indices


def _boxes_stack(rng) -> _Layout:
    """Stacks of boxes side by side on a shelf board; the target is the top box of a stack of 2-3."""
    n_stacks = int(rng.integers(1, 4))
    chosen = int(rng.integers(n_stacks))
    stacks = []
    for s in range(n_stacks):
        levels = int(rng.integers(2, 4)) if s == chosen else int(rng.integers(1, 4))
        bottom = (_grid(rng, 100, 400), _grid(rng, 100, 350))
        stacks.append(_stack_sizes(rng, levels, bottom, (60, 60), (50, 200), 0.3, 0.5))
    gaps = [_gap(rng, 0.4, 100) for _ in range(n_stacks - 1)]
    wall = bool(rng.random() < 0.5)
    back = _wall_gap(rng) if wall else _grid(rng, 0, 40)
    left, right = _grid(rng, 20, 300), _grid(rng, 20, 300)
    width = left + sum(st[0][0] for st in stacks) + sum(gaps) + right
    tallest = max(sum(b[1] for b in st) for st in stacks)
    layout = _Layout(expose=("bottom",), expose_mode="any")
    params = {"stacks": n_stacks, "levels": [len(st) for st in stacks], "target_stack": chosen}
    params.update(_shelf(layout, rng, width, back + max(st[0][2] for st in stacks) + _grid(rng, 0, 80), wall,
                         tallest + _grid(rng, 20, 300)))
    params.update({"boxes_mm": [[_mm([w, h, d]) for w, h, d, _, _ in st] for st in stacks],
                   "offsets_mm": [[_mm([dx, dz]) for _, _, _, dx, dz in st] for st in stacks],
                   "gaps_mm": _mm(gaps), ("back_gap_mm" if wall else "back_offset_mm"): _mm(back)})
    x = left
    for s, st in enumerate(stacks):
        top = len(st) - 1 if s == chosen else None
        indices = _place_stack(layout, rng, st, x, back, f"stack {s + 1} of {n_stacks}", top)
        if s == chosen:
            layout.target, layout.still = indices[-1], tuple(indices[:-1])
        x += st[0][0] + (gaps[s] if s < n_stacks - 1 else 0)
    layout.parameters = params
    layout.summary = f"{n_stacks} stack(s) of boxes on a shelf; take the top box of stack {chosen + 1}"
    return layout


_CORNER_WALLS = (("back", "right"), ("back", "left"), ("back",), ("right",), ("left",))
_CORNER_P = (0.35, 0.35, 0.1, 0.1, 0.1)


def _box_corner(rng) -> _Layout:
    """A box on a floor against one or two walls; expose a side that faces a wall (any)."""
    walls = _CORNER_WALLS[int(rng.choice(len(_CORNER_WALLS), p=_CORNER_P))]
    while True:  # no box taller than 4 times its smaller footprint edge
        w, h, d = _grid(rng, 50, 800), _grid(rng, 50, 800), _grid(rng, 50, 800)
        if h <= 4 * min(w, d):
            break
    floor, thick = _grid(rng, 20, 60), _grid(rng, 10, 40)
    top = h + _grid(rng, 100, 800)
    # gap of the box to each wall: touching or within 2 mm, so the faces are blocked (3 mm tolerance)
    gap = {side: (_gap(rng, 0.8, 2) if side in walls else _grid(rng, 100, 600)) for side in ("back", "right", "left")}
    x0, x1 = -gap["left"], w + gap["right"]  # the floor, the box at x 0..w, z 0..d
    z0, z1 = -gap["back"], d + _grid(rng, 100, 600)
    layout = _Layout(expose=tuple(walls), expose_mode="any")
    if "right" in walls:
        layout.add("right wall", (x1, -floor, z0), (x1 + thick, top, z1), ROOM_COLOR, static=True)
    if "back" in walls:
        left_end = x0 - (thick if "left" in walls else 0)
        right_end = x1 + (thick if "right" in walls else 0)
        layout.add("back wall", (left_end, -floor, z0 - thick), (right_end, top, z0), ROOM_COLOR, static=True)
    if "left" in walls:
        layout.add("left wall", (x0 - thick, -floor, z0), (x0, top, z1), ROOM_COLOR, static=True)
    layout.add("floor", (x0, -floor, z0), (x1, 0, z1), ROOM_COLOR, static=True)
    layout.target = layout.add("the box, the target", (0, 0, 0), (w, h, d), TARGET_COLOR)
    layout.parameters = {"walls": list(walls), "box_mm": _mm([w, h, d]),
                         "wall_gaps_mm": {side: _mm(gap[side]) for side in walls},
                         "floor_mm": _mm([x1 - x0, floor, z1 - z0]), "wall_mm": _mm([thick, top + floor])}
    layout.summary = f"a box on a floor against the {' and '.join(walls)} wall{'s' if len(walls) > 1 else ''}"
    return layout


def _freezer_stack(rng) -> _Layout:
    """Stacks of flat pizza boxes in a closed freezer; expose the bottom of one box."""
    n_stacks = int(rng.integers(1, 4))
    chosen = int(rng.integers(n_stacks))
    left = _gap(rng, 0.5, 100)
    gaps = [_gap(rng, 0.4, 100) for _ in range(n_stacks - 1)]
    backs = [_gap(rng, 0.5, 100) for _ in range(n_stacks)]
    stacks = []
    for s in range(n_stacks):
        # Three high only in the back left corner, every box touching both walls: pybullet's
        # solver lets free stacks of three light boxes creep up to 0.6 mm while settling.
        cornered = s == 0 and left == 0 and backs[0] == 0
        most = 3 if cornered else 2
        levels = int(rng.integers(2, most + 1)) if s == chosen else int(rng.integers(1, most + 1))
        side = _grid(rng, 200, 450)
        bottom = (side, side) if rng.random() < 0.7 else (side, _grid(rng, 200, 450))  # mostly square
        stacks.append(_stack_sizes(rng, levels, bottom, (200, 200), (25, 60), 1.0 if cornered else 0.7, 0.8))
    level = int(rng.integers(len(stacks[chosen])))
    width = left + sum(st[0][0] for st in stacks) + sum(gaps) + _gap(rng, 0.2, 400)
    depth = max(b + st[0][2] for b, st in zip(backs, stacks)) + _gap(rng, 0.2, 400)
    height = max(sum(b[1] for b in st) for st in stacks) + _grid(rng, 30, 400)
    floor, thick, lid = _grid(rng, 20, 40), _grid(rng, 20, 60), _grid(rng, 20, 60)
    layout = _Layout(expose=("bottom",), expose_mode="any")
    color = SHELF_COLOR
    layout.add("freezer floor", (0, -floor, 0), (width, 0, depth), color, static=True)
    layout.add("left wall", (-thick, -floor, 0), (0, height, depth), color, static=True)
    layout.add("right wall", (width, -floor, 0), (width + thick, height, depth), color, static=True)
    layout.add("front wall", (-thick, -floor, depth), (width + thick, height, depth + thick), color, static=True)
    layout.add("back wall", (-thick, -floor, -thick), (width + thick, height, 0), color, static=True)
    layout.add("lid", (-thick, height, -thick), (width + thick, height + lid, depth + thick), color, static=True)
    x = left
    for s, st in enumerate(stacks):
        indices = _place_stack(layout, rng, st, x, backs[s], f"stack {s + 1} of {n_stacks}",
                               level if s == chosen else None)
        if s == chosen:
            layout.target, layout.still = indices[level], tuple(indices[:level])
        x += st[0][0] + (gaps[s] if s < n_stacks - 1 else 0)
    layout.parameters = {
        "stacks": n_stacks, "levels": [len(st) for st in stacks], "target_stack": chosen, "target_level": level,
        "boxes_mm": [[_mm([w, h, d]) for w, h, d, _, _ in st] for st in stacks],
        "offsets_mm": [[_mm([dx, dz]) for _, _, _, dx, dz in st] for st in stacks],
        "left_gap_mm": _mm(left), "gaps_mm": _mm(gaps), "back_gaps_mm": _mm(backs),
        "inside_mm": _mm([width, height, depth]), "walls_mm": _mm([floor, thick, lid]),
    }
    layout.summary = (f"{n_stacks} stack(s) of pizza boxes in a freezer; "
                      f"take box {level + 1} from the bottom of stack {chosen + 1}")
    return layout


def _cans_shelf(rng) -> _Layout:
    """Rows of upright cans on a shelf board; the target can's neighbours touch it."""
    n_rows = int(rng.integers(1, 3))
    rows = []  # back row first: (radius, height, count, gaps, x start)
    for _ in range(n_rows):
        count = int(rng.integers(3, 8))
        radius = _grid(rng, 25, 50)
        height = _grid(rng, 80, min(200, 2.5 * 2 * radius / _UM_PER_MM))  # at most 2.5 diameters tall
        rows.append([radius, height, count, _row_gaps(rng, count, None, 0.5, 15)])
    # a tier only on squat cans: a column of two at most 3 diameters tall (taller ones rock in pybullet)
    tier = bool(rng.random() < 0.5) and rows[0][1] <= 3 * rows[0][0]
    # the target's row: 0..n_rows-1, or n_rows for the tier on the back row
    chosen = int(rng.integers(n_rows + (1 if tier else 0)))
    row = rows[0 if chosen == n_rows else chosen]
    position = int(rng.integers(1, row[2] - 1))
    row[3][position - 1] = row[3][position] = 0
    starts = [_grid(rng, 20, 200) for _ in rows]
    ends = [s + 2 * r * c + sum(g) for s, (r, _, c, g) in zip(starts, rows)]
    wall = bool(rng.random() < 0.6)
    if not wall:
        back = _grid(rng, 0, 40)  # from the board's back edge
    elif rng.random() < 0.3:
        back = _grid(rng, 5, 80)  # clear of the wall, as in the dissertation's cans-shelf
    else:
        back = _wall_gap(rng)
    between = _gap(rng, 0.5, 20) if n_rows == 2 else 0
    depth = back + sum(2 * r for r, *_ in rows) + between + _grid(rng, 0, 60)
    width = max(ends) + _grid(rng, 20, 200)
    heights = [h for _, h, _, _ in rows]
    tallest = max(heights + ([2 * heights[0]] if tier else []))
    layout = _Layout(expose=("left", "right"), expose_mode="all")
    params = {"rows": n_rows, "tier": tier, "target_row": chosen, "target_position": position}
    params.update(_shelf(layout, rng, width, depth, wall, tallest + _grid(rng, 20, 300)))
    params.update({"cans": [c for _, _, c, _ in rows], "radius_mm": _mm([r for r, *_ in rows]),
                   "height_mm": _mm(heights), "gaps_mm": [_mm(g) for *_, g in rows], "starts_mm": _mm(starts),
                   "row_gap_mm": _mm(between), ("back_gap_mm" if wall else "back_offset_mm"): _mm(back)})
    names = ["the back row", "the front row"] if n_rows == 2 else ["the row"]
    placed = []
    levels = [(0, 0)] + ([(0, 1)] if tier else []) + ([(1, 0)] if n_rows == 2 else [])
    for r_index, tier_level in levels:
        radius, height, count, gaps = rows[r_index]
        z0 = back if r_index == 0 else back + 2 * rows[0][0] + between
        row_id = n_rows if tier_level else r_index
        x, cans = starts[r_index], []
        for k in range(count):
            is_target = row_id == chosen and k == position
            name = "the tier" if tier_level else names[r_index]
            label = f"can {k + 1} of {count} of {name}" + (", the target" if is_target else "")
            y = tier_level * height
            cans.append(layout.add(label, (x, y, z0), (x + 2 * radius, y + height, z0 + 2 * radius),
                                   TARGET_COLOR if is_target else _item_color(rng), shape="cylinder"))
            x += 2 * radius + (gaps[k] if k < count - 1 else 0)
        placed.append((row_id, cans))
    for row_id, cans in placed:
        if row_id == chosen:
            layout.target, layout.still = cans[position], (cans[position - 1], cans[position + 1])
    layout.parameters = params
    layout.summary = (f"{n_rows} row(s) of cans on a shelf{', a tier on the back row' if tier else ''}; "
                      f"take can {position + 1} of {'the tier' if chosen == n_rows else names[chosen]}")
    return layout


def _bread_bin(rng) -> _Layout:
    """Slices standing in a row in a bread bin open at the front; the target's neighbours touch it."""
    n = int(rng.integers(3, 13))
    base_t, base_h, base_d = _grid(rng, 12, 22), _grid(rng, 80, 130), _grid(rng, 80, 130)
    thick = [base_t + _grid(rng, 0, 3) for _ in range(n)]
    height = [base_h + _grid(rng, 0, 10) for _ in range(n)]
    depth = [base_d + _grid(rng, 0, 10) for _ in range(n)]
    target = int(rng.integers(1, n - 1))
    gaps = _row_gaps(rng, n, target, 0.7, 10)
    left = _gap(rng, 0.3, 60)
    back_kind = float(rng.random())
    back = 0 if back_kind < 0.4 else _wall_gap(rng, 0.0) if back_kind < 0.7 else _grid(rng, 5, 40)
    width = left + sum(thick) + sum(gaps) + _grid(rng, 0, 150)
    floor, wall, side, lid = (_grid(rng, 10, 25) for _ in range(4))
    inside_depth = back + max(depth) + _grid(rng, 0, 80)
    height_in = max(height) + _grid(rng, 10, 100)
    z1 = wall + inside_depth
    layout = _Layout(expose=("left", "right"), expose_mode="all")
    color = SHELF_COLOR
    layout.add("bin floor", (0, -floor, 0), (width, 0, z1), color, static=True)
    layout.add("back wall", (0, 0, 0), (width, height_in, wall), WALL_COLOR, static=True)
    layout.add("lid", (0, height_in, 0), (width, height_in + lid, z1), color, static=True)
    layout.add("left wall", (-side, -floor, 0), (0, height_in + lid, z1), color, static=True)
    layout.add("right wall", (width, -floor, 0), (width + side, height_in + lid, z1), color, static=True)
    x, slices = left, []
    for k in range(n):
        label = f"slice {k + 1} of {n}" + (", the target" if k == target else "")
        color = TARGET_COLOR if k == target else _item_color(rng)
        slices.append(layout.add(label, (x, 0, wall + back), (x + thick[k], height[k], wall + back + depth[k]), color))
        x += thick[k] + (gaps[k] if k < n - 1 else 0)
    layout.target, layout.still = slices[target], (slices[target - 1], slices[target + 1])
    layout.parameters = {
        "slices": n, "target_position": target, "thickness_mm": _mm(thick), "height_mm": _mm(height),
        "depth_mm": _mm(depth), "gaps_mm": _mm(gaps), "left_gap_mm": _mm(left), "back_gap_mm": _mm(back),
        "inside_mm": _mm([width, height_in, inside_depth]), "walls_mm": _mm([floor, wall, side, lid]),
    }
    layout.summary = f"{n} slices standing in a bread bin; take slice {target + 1}"
    return layout


_LAYOUTS = {
    "books-shelf": _books_shelf,
    "boxes-stack": _boxes_stack,
    "box-corner": _box_corner,
    "freezer-stack": _freezer_stack,
    "cans-shelf": _cans_shelf,
    "bread-bin": _bread_bin,
}


# --------------------------------------------------------------------------- placing


def turn_matrix(quarter_turns: int) -> np.ndarray:
    """(3, 3) int rotation by ``quarter_turns`` x 90 degrees about the canonical up axis
    (counter-clockwise seen from above)."""
    return np.linalg.matrix_power(_QUARTER_TURN, int(quarter_turns) % 4)


def turned_face(face: str, quarter_turns: int) -> str:
    """The face name a box side called ``face`` gets after the turn (``left`` -> ``front`` for one turn)."""
    normal = turn_matrix(quarter_turns) @ CANONICAL_NORMALS[FACE_INDEX[face]]
    return FACES[int(np.flatnonzero(np.all(CANONICAL_NORMALS == normal, axis=1))[0])]


def _decimal(um: int, unit: str) -> str:
    """µm as an exact decimal in ``unit`` ("20.75", "-0.00075"), the text written to the task file."""
    scale, decimals = _UM_PER_UNIT[unit], _DECIMALS[unit]
    whole, rest = divmod(abs(int(um)), scale)
    text = f"{whole}.{rest:0{decimals}d}".rstrip("0").rstrip(".") if rest else str(whole)
    return ("-" + text) if um < 0 and text != "0" else text


@dataclass(frozen=True)
class _Placed:
    """A part in the scene frame: its spec (floats as the task file's text parses) and that text."""

    spec: ObjectSpec
    fields: tuple[tuple[str, str], ...]


def _place(part: Part, name: str, turn: np.ndarray, offset: np.ndarray, up: str, unit: str) -> _Placed:
    """Turn, shift and convert one part to the scene frame (``up``) and ``unit``."""
    corners = np.array([part.lower, part.upper], dtype=np.int64) @ turn.T + offset
    corners = corners @ canonical_matrix(up)  # canonical -> scene frame: exact signed permutation
    lower, upper = corners.min(axis=0), corners.max(axis=0)

    def vec(values):
        texts = [_decimal(v, unit) for v in values]
        return f"[{', '.join(texts)}]", tuple(float(t) for t in texts)

    color_text = "[" + ", ".join(_color_number(c) for c in part.color) + "]"
    color = tuple(float(_color_number(c)) for c in part.color)
    if part.shape == "box":
        (lo_text, lo), (hi_text, hi) = vec(lower), vec(upper)
        fields = (("shape", '"box"'), ("min", lo_text), ("max", hi_text), ("color", color_text))
        return _Placed(ObjectSpec(name=name, shape="box", color=color, lower=lo, upper=hi), fields)
    a, h = {"y": 1, "z": 2}[up], 0  # the up axis; x is horizontal for either up
    base = (lower + upper) // 2
    base[a] = lower[a]
    base_text, base_f = vec(base)
    radius, height = _decimal((upper[h] - lower[h]) // 2, unit), _decimal(upper[a] - lower[a], unit)
    fields = (("shape", '"cylinder"'), ("base", base_text), ("axis", f'"{up}"'), ("radius", radius),
              ("height", height), ("segments", str(CAN_SEGMENTS)), ("color", color_text))
    spec = ObjectSpec(name=name, shape="cylinder", color=color, base=base_f, axis=up, radius=float(radius),
                      height=float(height), segments=CAN_SEGMENTS)
    return _Placed(spec, fields)


def _color_number(c: float) -> str:
    text = f"{float(c):.6f}".rstrip("0").rstrip(".")
    return text if text else "0"


# --------------------------------------------------------------------------- scenes


@dataclass(frozen=True, eq=False)
class GeneratedScene:
    """One generated scene, not yet written.

    name        file stem ``<family>-<seed>-<index:04d>``
    task_text   the task file (TOML) text
    specs       ObjectSpecs of its [build] section, scene units and frame
    objects     the built SceneObjects (what the OBJ holds)
    static, target, expose, expose_mode, still: the task, as written
    unit, up, quarter_turns: how the layout was placed
    """

    name: str
    family: str
    seed: int
    index: int
    unit: str
    up: str
    quarter_turns: int
    task_text: str
    specs: tuple
    objects: tuple
    static: tuple[str, ...]
    target: str
    expose: tuple[str, ...]
    expose_mode: str
    still: tuple[str, ...]

    def obj_text(self) -> str:
        """The OBJ file text, as :func:`analogy.builder.build_scene` writes it."""
        return obj_text(self.objects, mtl_name=f"{self.name}.mtl", header=scene_header(Path(f"{self.name}.toml")))

    def mtl_text(self) -> str:
        """The MTL file text, as :func:`analogy.builder.build_scene` writes it."""
        return mtl_text(self.objects, header=scene_header(Path(f"{self.name}.toml")))


def family_of(family: str, index: int) -> str:
    """The family of scene ``index`` when generating ``family`` (``all`` cycles through FAMILIES)."""
    return FAMILIES[index % len(FAMILIES)] if family == ALL else family


def scene_rng(seed: int, family: str, index: int) -> np.random.Generator:
    """The random generator of scene ``index`` of ``family`` for ``seed``: depends on these three only."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), zlib.crc32(family.encode("utf-8")), int(index)]))


def _placement(rng) -> tuple[str, str, int, np.ndarray]:
    """Unit, up axis, quarter turns and (3,) int µm shift (canonical frame) of a scene."""
    unit = UNIT_CHOICES[int(rng.integers(len(UNIT_CHOICES)))]
    up = "z" if rng.random() < Z_UP_SHARE else "y"
    turns = int(rng.integers(4))
    side, lift = MAX_OFFSET_MM
    offset = np.array([_grid(rng, -side, side, 1.0), _grid(rng, -lift, lift, 1.0), _grid(rng, -side, side, 1.0)])
    return unit, up, turns, offset.astype(np.int64)


def generate_scene(family: str, seed: int, index: int) -> GeneratedScene:
    """Scene ``index`` of ``family`` (one of FAMILIES) for ``seed``, checked, not written.

    Raises BadValueError for an unknown family or a negative / non-integer seed or
    index; AnalogyError ("generator bug") if a layout failed its own checks.
    """
    family = _check_family(family, allow_all=False)
    seed, index = _check_count("seed", seed), _check_count("index", index)
    rng = scene_rng(seed, family, index)
    layout = _LAYOUTS[family](rng)
    unit, up, turns, offset = _placement(rng)
    name = f"{family}-{seed}-{index:04d}"
    names = [f"Object.{k + 1}" for k in range(len(layout.parts))]
    turn = turn_matrix(turns)
    placed = [_place(part, n, turn, offset, up, unit) for part, n in zip(layout.parts, names)]
    specs = tuple(p.spec for p in placed)
    objects = tuple(build_meshes(specs))
    static = tuple(n for part, n in zip(layout.parts, names) if part.static)
    target = names[layout.target]
    expose = tuple(turned_face(f, turns) for f in layout.expose)
    still = tuple(names[k] for k in layout.still)
    where = f"{name} (family {family}, seed {seed}, index {index})"
    _check_physics(objects, static, up, unit, where)
    _check_goal_blocked(objects, layout.target, expose, layout.expose_mode, up, unit, where)
    meta = {
        "generator": "analogy.generate", "version": GENERATOR_VERSION, "family": family, "seed": seed,
        "index": index, "unit": unit, "up": up, "quarter_turns": turns,
        "offset_mm": _mm(offset.tolist()), "layout_expose": list(layout.expose), "summary": layout.summary,
    }
    text = _task_text(name, layout, placed, static, target, expose, still, meta, unit, up)
    return GeneratedScene(name=name, family=family, seed=seed, index=index, unit=unit, up=up, quarter_turns=turns,
                          task_text=text, specs=specs, objects=objects, static=static, target=target, expose=expose,
                          expose_mode=layout.expose_mode, still=still)


def write_scene(scene: GeneratedScene, out_dir) -> Path:
    """Write ``<name>.toml``, ``.obj`` and ``.mtl`` of ``scene`` into ``out_dir``; returns the task path."""
    out_dir = Path(out_dir)
    task = out_dir / f"{scene.name}.toml"
    try:
        task.write_bytes(scene.task_text.encode("utf-8"))
        (out_dir / f"{scene.name}.obj").write_bytes(scene.obj_text().encode("utf-8"))
        (out_dir / f"{scene.name}.mtl").write_bytes(scene.mtl_text().encode("utf-8"))
    except OSError as exc:
        raise BadValueError(f"cannot write scene {scene.name} into {out_dir}: {exc.strerror or exc}") from None
    return task


def generate(family: str, count: int, seed: int, out_dir, progress=None) -> list[Path]:
    """Write ``count`` scenes of ``family`` (one of FAMILIES, or ``all``) for ``seed`` into ``out_dir``.

    Scene i is ``<family>-<seed>-<i:04d>.toml`` with its ``.obj`` and ``.mtl``
    (``all``: family FAMILIES[i % 6]); existing files of those names are
    replaced, ``out_dir`` is created if missing. Returns the task file paths in
    order. ``progress(done, total)``, if given, is called after each scene.
    Raises BadValueError for an unknown family, a negative or non-integer count or
    seed, or a folder that cannot be written.
    """
    family = _check_family(family, allow_all=True)
    count, seed = _check_count("count", count), _check_count("seed", seed)
    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BadValueError(f"cannot create the output folder {out_dir}: {exc.strerror or exc}") from None
    paths = []
    for i in range(count):
        paths.append(write_scene(generate_scene(family_of(family, i), seed, i), out_dir))
        if progress is not None:
            progress(i + 1, count)
    log.info("wrote %d scenes (%s, seed %d) into %s", len(paths), family, seed, out_dir)
    return paths


# --------------------------------------------------------------------------- checks


def _check_family(family, allow_all: bool) -> str:
    valid = FAMILIES + ((ALL,) if allow_all else ())
    if family not in valid:
        raise BadValueError(f"unknown scene family {family!r}; families are {', '.join(valid)}")
    return family


def _check_count(what: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise BadValueError(f"{what} must be an integer >= 0, got {value!r}")
    return int(value)


def _check_physics(objects, static, up: str, unit: str, where: str) -> None:
    """physics_problems with the near-gap threshold MIN_GAP_MM in scene units; a problem is a generator bug."""
    near_gap = _NEAR_GAP_MM * _UM_PER_MM / _UM_PER_UNIT[unit]
    problems = physics_problems(objects, static=static, up=up, near_gap=near_gap)
    if problems:
        raise AnalogyError(f"generator bug: scene {where} is not physically sane: " + "; ".join(problems))


def _check_goal_blocked(objects, target: int, expose, mode: str, up: str, unit: str, where: str) -> None:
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


# --------------------------------------------------------------------------- task file text


def _toml_value(value) -> str:
    """A [meta] value as TOML: str, bool, int, float, lists and tables of these."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(v)}" for k, v in value.items()) + " }"
    return "[" + ", ".join(_toml_value(v) for v in value) + "]"


def _toml_key(key: str) -> str:
    return key if key.replace("_", "").replace("-", "").isalnum() else json.dumps(key)


def _task_text(name, layout: _Layout, placed, static, target, expose, still, meta, unit, up) -> str:
    lines = [
        f"# Generated by analogy.generate (family {meta['family']}, seed {meta['seed']}, scene {meta['index']}); "
        "do not edit, generate again.",
        f"# {layout.summary}. Turned {meta['quarter_turns']} x 90 degrees about the up axis, {unit}, {up}-up.",
        "[scene]",
        f'unit = "{unit}"',
        f'up = "{up}"',
        f"static = {_toml_value(list(static))}",
        "",
        "[task]",
        f'target = "{target}"',
        f"expose = {_toml_value(list(expose))}",
        f'expose_mode = "{layout.expose_mode}"',
        f"still = {_toml_value(list(still))}",
        "",
        "[meta]",
        "# quarter_turns: turns of 90 degrees about the up axis, counter-clockwise seen from above;",
        "# offset_mm: shift of the turned layout (canonical frame: y-up, front = +z); layout_expose: the goal",
        "# faces before the turn; [meta.parameters]: what was drawn, in mm, before the turn.",
    ]
    lines += [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in meta.items()]
    lines += ["", "[meta.parameters]"]
    lines += [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in layout.parameters.items()]
    for part, p in zip(layout.parts, placed):
        lines += ["", f"# {part.label}", "[[build.object]]", f'name = "{p.spec.name}"']
        lines += [f"{key} = {text}" for key, text in p.fields]
    return "\n".join(lines) + "\n"
