"""Generated scenes: draw one (:func:`generate_scene`), write one (:func:`write_scene`), write many (:func:`generate`).

Determinism: scene ``i`` of family ``f`` and seed ``s`` is drawn from
``numpy.random.default_rng(SeedSequence([s, crc32(f), i]))`` alone
(:func:`scene_rng`), so it does not depend on ``count`` or on other scenes.
"""

from __future__ import annotations

import logging
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..builder import build_meshes, scene_header
from ..errors import AnalogyError, BadValueError
from ..objwrite import mtl_text, obj_text
from .checks import check_count, check_family, check_goal_blocked, check_physics, goal_blocked
from .families import FAMILIES, LAYOUTS
from .placement import draw_grid, to_mm
from .taskfile import place, task_text
from .turning import turn_matrix, turned_face

log = logging.getLogger(__name__)

#: The family name that cycles through FAMILIES.
ALL = "all"

#: Version of the generator's layouts; recorded in ``[meta]``. A change of any
#: layout rule (scene i of a seed looks different) must bump it.
GENERATOR_VERSION = 2

#: Layouts drawn at most for one scene before giving up (a generator bug): a layout
#: whose goal would already hold is drawn again from the same generator. About 1 in
#: 12 cans-shelf layouts is (wide cans touch their neighbours over too little of the
#: side); the other families' layouts pass at the first draw.
MAX_DRAWS = 50

UNIT_CHOICES = ("mm", "cm", "m")
#: Share of scenes written z-up (the rest y-up).
Z_UP_SHARE = 0.25
#: Largest shift (mm) of a layout along each horizontal / the up axis.
MAX_OFFSET_MM = (500, 300)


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
    offset = np.array([draw_grid(rng, -side, side, 1.0), draw_grid(rng, -lift, lift, 1.0),
                       draw_grid(rng, -side, side, 1.0)])
    return unit, up, turns, offset.astype(np.int64)


def _blocked_layout(family: str, rng, where: str):
    """The first layout of ``family`` drawn from ``rng`` whose goal is blocked at the start, and the draws it took."""
    for draws in range(1, MAX_DRAWS + 1):
        layout = LAYOUTS[family](rng)
        if goal_blocked(layout):
            return layout, draws
    raise AnalogyError(f"generator bug: scene {where}: no layout with a blocked goal in {MAX_DRAWS} draws")


def generate_scene(family: str, seed: int, index: int) -> GeneratedScene:
    """Scene ``index`` of ``family`` (one of FAMILIES) for ``seed``, checked, not written.

    Raises BadValueError for an unknown family or a negative / non-integer seed or
    index; AnalogyError ("generator bug") if a layout failed its own checks.
    """
    family = check_family(family, FAMILIES)
    seed, index = check_count("seed", seed), check_count("index", index)
    rng = scene_rng(seed, family, index)
    where = f"{family}-{seed}-{index:04d} (family {family}, seed {seed}, index {index})"
    layout, draws = _blocked_layout(family, rng, where)
    unit, up, turns, offset = _placement(rng)
    name = f"{family}-{seed}-{index:04d}"
    names = [f"Object.{k + 1}" for k in range(len(layout.parts))]
    turn = turn_matrix(turns)
    placed = [place(part, n, turn, offset, up, unit) for part, n in zip(layout.parts, names)]
    specs = tuple(p.spec for p in placed)
    objects = tuple(build_meshes(specs))
    static = tuple(n for part, n in zip(layout.parts, names) if part.static)
    target = names[layout.target]
    expose = tuple(turned_face(f, turns) for f in layout.expose)
    still = tuple(names[k] for k in layout.still)
    check_physics(objects, static, up, unit, where)
    check_goal_blocked(objects, layout.target, expose, layout.expose_mode, up, unit, where)
    meta = {
        "generator": "analogy.generate", "version": GENERATOR_VERSION, "family": family, "seed": seed,
        "index": index, "draws": draws, "unit": unit, "up": up, "quarter_turns": turns,
        "offset_mm": to_mm(offset.tolist()), "layout_expose": list(layout.expose), "summary": layout.summary,
    }
    text = task_text(layout, placed, static, target, expose, still, meta, unit, up)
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
    family = check_family(family, FAMILIES + (ALL,))
    count, seed = check_count("count", count), check_count("seed", seed)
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
