"""Generated scenes: draw one (:func:`generate_scene`), write one (:func:`write_scene`), write many (:func:`generate`).

Determinism: scene ``i`` of family ``f`` and seed ``s`` is drawn from
``numpy.random.default_rng(SeedSequence([s, crc32(f), i]))`` alone
(:func:`scene_rng`), so it does not depend on ``count`` or on other scenes.
The options draw from streams of their own (``SeedSequence([s, crc32(f), i,
stream])``: :data:`TURN_STREAM`, :data:`TILT_STREAM`, :data:`MASS_STREAM`,
:data:`analogy.generate.cloud.CLOUD_STREAM`), so scene i with ``turn="any"``
or ``tilt=True`` has the same layout, unit, up axis and shift as without, and
the other defaults write exactly what they always wrote. ``masses="real"``
(the default) writes each loose object's mass, what such a thing weighs
(:mod:`analogy.generate.masses`), into ``[physics.objects."NAME"]``;
``masses="solid600"`` writes the scenes a seed gave before the masses were
modelled, byte for byte (no masses: the world's 600 kg/m^3 applies).
"""

from __future__ import annotations

import logging
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..builder import build_meshes, physics_problems, scene_header
from ..constants import TOL
from ..errors import AnalogyError, BadValueError, Interrupted
from ..fileio import check_output_folder, write_bytes_atomic
from ..objwrite import mtl_text, obj_text
from .checks import check_count, check_family, check_goal_blocked, check_physics, goal_blocked
from .cloud import CLOUD_STREAM, ply_bytes, surface_samples
from .families import ASSET_FAMILIES, FAMILIES, LAYOUTS
from .masses import FAMILY_KINDS, MODEL_MASSES, check_masses, draw_masses
from .meshes import layout_objects, scene_objects
from .placement import UM_PER_MM, draw_grid, to_mm
from .taskfile import model_entries, place, task_text
from .tilting import lean_one
from .turning import nearest_face, turn_matrix, turned_face, up_rotation

log = logging.getLogger(__name__)

#: The family name that cycles through FAMILIES.
ALL = "all"

#: Version of the generator's layouts; recorded in ``[meta]``. A change of any
#: layout rule (scene i of a seed looks different) must bump it.
GENERATOR_VERSION = 2

#: Layouts drawn at most for one scene before giving up (a generator bug): a layout
#: whose goal would already hold is drawn again from the same generator: about 3 in
#: 10 cans-shelf layouts (wide cans touch their neighbours over too little of the
#: side) and 1 in 30 books-shelf layouts (beside much shorter books); the other
#: families' layouts pass at the first draw.
MAX_DRAWS = 50

#: Turn options: ``quarter`` (a random multiple of 90 degrees, the default) or ``any``
#: (a random angle on a 0.01 degree grid).
TURNS = ("quarter", "any")
#: Random streams of the options (stream 0, the scene's own, is the 3-number seed).
TURN_STREAM, TILT_STREAM, MASS_STREAM = 1, 2, 3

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
    unit, up, quarter_turns: how the layout was placed (quarter_turns is None when
                turned by any angle); turn_deg the angle it was turned by
    masses      per object (OBJ order) its Mass (analogy.generate.masses), None for a
                static one; () with masses="solid600"
    model_objects the objects of its [[scene.models]] (analogy.models.read_models), () for none
    specs is () for a scene that [build] cannot describe (turned by any angle, or with a
    leaning part): its meshes are in the OBJ only.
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
    turn_deg: float = 0.0
    masses: tuple = ()
    model_objects: tuple = ()

    def obj_text(self) -> str:
        """The OBJ file text, as :func:`analogy.builder.build_scene` writes it."""
        return obj_text(self.objects, mtl_name=f"{self.name}.mtl", header=scene_header(Path(f"{self.name}.toml")))

    def mtl_text(self) -> str:
        """The MTL file text, as :func:`analogy.builder.build_scene` writes it."""
        return mtl_text(self.objects, header=scene_header(Path(f"{self.name}.toml")))

    def cloud_bytes(self) -> bytes:
        """The labelled point cloud (binary PLY, see :mod:`analogy.generate.cloud`) of the scene's surfaces."""
        rng = scene_rng(self.seed, self.family, self.index, CLOUD_STREAM)
        points, labels = surface_samples(self.objects + self.model_objects, self.unit, TOL.gen_cloud_spacing_mm,
                                         TOL.gen_cloud_min_points, rng)
        comment = (f"Generated by analogy.generate (family {self.family}, seed {self.seed}, scene {self.index}): "
                   f"surface samples of {self.name}.obj")
        return ply_bytes(points, labels, [o.name for o in self.objects + self.model_objects], self.unit, self.up, comment)


def family_of(family: str, index: int) -> str:
    """The family of scene ``index`` when generating ``family`` (``all`` cycles through FAMILIES)."""
    return FAMILIES[index % len(FAMILIES)] if family == ALL else family


def scene_rng(seed: int, family: str, index: int, stream: int = 0) -> np.random.Generator:
    """The random generator of scene ``index`` of ``family`` for ``seed`` (and an option's ``stream``):
    depends on these alone."""
    entropy = [int(seed), zlib.crc32(family.encode("utf-8")), int(index)] + ([int(stream)] if stream else [])
    return np.random.default_rng(np.random.SeedSequence(entropy))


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


def _drawn(family: str, rng, where: str):
    """(layout, draws, placement) of everything a scene draws from its own stream, in order: its layout
    (:func:`_blocked_layout`) and, but for the model families, its :func:`_placement` (None for them)."""
    layout, draws = _blocked_layout(family, rng, where)
    return layout, draws, None if family in ASSET_FAMILIES else _placement(rng)


def _check_turn(turn) -> str:
    if turn not in TURNS:
        raise BadValueError(f"unknown turn {turn!r}; turns are {', '.join(TURNS)}")
    return turn


def layout_masses(layout, family: str, rng) -> list:
    """Per part of ``layout`` its Mass (what a thing of the family's kind of that size weighs, drawn from
    ``rng``), None for a static part."""
    loose = [k for k, part in enumerate(layout.parts) if not part.static]
    sizes = [[(hi - lo) / (UM_PER_MM * 1000.0) for lo, hi in zip(layout.parts[k].lower, layout.parts[k].upper)]
             for k in loose]
    drawn = dict(zip(loose, draw_masses(sizes, FAMILY_KINDS[family], rng)))
    return [drawn.get(k) for k in range(len(layout.parts))]


def _sane(layout) -> bool:
    """A (leaning) layout passes the physics sanity check and keeps its goal blocked."""
    objects = layout_objects(layout, [f"part {k + 1}" for k in range(len(layout.parts))])
    static = [o.name for o, part in zip(objects, layout.parts) if part.static]
    return not physics_problems(objects, static=static, up="y", near_gap=TOL.gen_near_gap_mm) and goal_blocked(layout)


def _turn(turn: str, quarter_turns: int, seed: int, family: str, index: int):
    """(degrees, (3, 3) rotation, quarter turns or None) of the scene's turn about up."""
    if turn == "any":
        degrees = round(0.01 * int(scene_rng(seed, family, index, TURN_STREAM).integers(36000)), 2)
        return degrees, up_rotation(degrees), None
    return 90.0 * quarter_turns, turn_matrix(quarter_turns), quarter_turns


def _objects(layout, names, static, rotation, quarter, offset, up: str, unit: str, where: str):
    """(placed parts or None, ObjectSpecs, SceneObjects) of the scene, checked.

    Axis-aligned scenes are described by [build] and built as ``analogy build``
    builds them, then checked in the scene frame; the others are checked in the
    layout frame (axis-aligned but for a leaning part), then turned.
    """
    if quarter is not None and not any(part.lean_um for part in layout.parts):
        placed = [place(part, n, rotation, offset, up, unit) for part, n in zip(layout.parts, names)]
        specs = tuple(p.spec for p in placed)
        objects = tuple(build_meshes(specs))
        expose = tuple(turned_face(f, quarter) for f in layout.expose)
        check_physics(objects, static, up, unit, where)
        check_goal_blocked(objects, layout.target, expose, layout.expose_mode, up, unit, where)
        return placed, specs, objects
    layout_objs = layout_objects(layout, names)
    check_physics(layout_objs, static, "y", "mm", where)
    check_goal_blocked(layout_objs, layout.target, layout.expose, layout.expose_mode, "y", "mm", where)
    return None, (), tuple(scene_objects(layout_objs, rotation, offset, up, unit))


def generate_scene(family: str, seed: int, index: int, turn: str = "quarter", tilt: bool = False,
                   masses: str = "real", redraws: int = 0) -> GeneratedScene:
    """Scene ``index`` of ``family`` (one of FAMILIES) for ``seed``, checked, not written.

    turn   : ``quarter`` (a random multiple of 90 degrees about up) or ``any`` (any angle)
    tilt   : lean one tall, thin item (a book, a slice) on its neighbour where one fits
             (:mod:`analogy.generate.tilting`, its statics with these masses)
    masses : ``real`` (each loose object's mass, what such a thing weighs, drawn from the
             scene's mass stream: :mod:`analogy.generate.masses`) or ``solid600`` (no masses
             written: the scenes a seed gave before, byte for byte)
    redraws: layouts to draw and pass over first (those a physics check refused: :func:`generate`
             ``settle``); the scene then records ``settle_redraws`` in [meta]. 0: the scene as ever
    Raises BadValueError for an unknown family, turn or masses or a negative / non-integer
    seed or index; AnalogyError ("generator bug") if a layout failed its own checks.
    """
    family = check_family(family, FAMILIES)
    seed, index = check_count("seed", seed), check_count("index", index)
    turn, masses = _check_turn(turn), check_masses(masses)
    redraws = check_count("redraws", redraws)
    rng = scene_rng(seed, family, index)
    name = f"{family}-{seed}-{index:04d}"
    where = f"{name} (family {family}, seed {seed}, index {index})"
    for _ in range(redraws):  # refused layouts: drawn as they were, so the stream goes on where it went on
        _drawn(family, rng, where)
    layout, draws, placement = _drawn(family, rng, where)
    redrawn = {"settle_redraws": redraws} if redraws else {}
    if family in ASSET_FAMILIES:
        return _asset_scene(layout, draws, family, seed, index, masses, name, where, redrawn)
    unit, up, turns, offset = placement
    weights = layout_masses(layout, family, scene_rng(seed, family, index, MASS_STREAM)) if masses == "real" else None
    if tilt:
        kg = None if weights is None else [None if m is None else m.kg for m in weights]
        layout = lean_one(layout, scene_rng(seed, family, index, TILT_STREAM), _sane, kg)
    degrees, rotation, quarter = _turn(turn, turns, seed, family, index)
    names = [f"Object.{k + 1}" for k in range(len(layout.parts))]
    static = tuple(n for part, n in zip(layout.parts, names) if part.static)
    target, still = names[layout.target], tuple(names[k] for k in layout.still)
    expose = tuple(turned_face(f, quarter) if quarter is not None else nearest_face(f, rotation)
                   for f in layout.expose)
    placed, specs, objects = _objects(layout, names, static, rotation, quarter, offset, up, unit, where)
    meta = {
        "generator": "analogy.generate", "version": GENERATOR_VERSION, "family": family, "seed": seed,
        "index": index, "draws": draws, "unit": unit, "up": up,
        **({"quarter_turns": quarter} if quarter is not None else {"turn": "any", "turn_deg": degrees}),
        **({"tilt": True} if tilt else {}),
        "offset_mm": to_mm(offset.tolist()), "layout_expose": list(layout.expose), "summary": layout.summary,
        **({"masses": masses} if weights is not None else {}), **redrawn,
    }
    text = task_text(layout, placed, static, target, expose, still, meta, unit, up, weights)
    return GeneratedScene(name=name, family=family, seed=seed, index=index, unit=unit, up=up, quarter_turns=quarter,
                          task_text=text, specs=specs, objects=objects, static=static, target=target, expose=expose,
                          expose_mode=layout.expose_mode, still=still, turn_deg=degrees,
                          masses=tuple(weights) if weights is not None else ())


def _asset_scene(layout, draws, family: str, seed: int, index: int, masses: str, name: str, where: str,
                 redrawn: dict) -> GeneratedScene:
    """A scene of a family with pybullet_data models (:mod:`analogy.generate.assets`), checked: metres, z-up,
    never turned (``turn`` and ``tilt`` do not apply), the layout at its origin in the models' frame.

    Checked as every scene is: physically sane (the parts, the models' pieces among them, in the layout
    frame) and the goal blocked by the exact contact analysis on the built objects and the models as
    :func:`analogy.models.read_models` reads them, the geometry the solver sees.
    """
    from ..models import ModelSpec, read_models, resolve_model_file

    unit, up = "m", "z"
    built = [k for k, part in enumerate(layout.parts) if not part.model]
    if built != list(range(len(built))):
        raise AnalogyError(f"generator bug: scene {where}: the built objects must come first in the layout")
    names = [part.model or f"Object.{k + 1}" for k, part in enumerate(layout.parts)]
    check_physics(layout_objects(layout, names), [n for n, p in zip(names, layout.parts) if p.static], "y", "mm", where)
    offset = np.array(layout.origin_um, dtype=np.int64)
    placed = [place(layout.parts[k], names[k], turn_matrix(0), offset, up, unit) for k in built]
    specs = tuple(p.spec for p in placed)
    objects = tuple(build_meshes(specs))
    entries = model_entries(layout)
    model_specs = [ModelSpec(resolve_model_file(e["file"], Path(".")), e["name"], e["static"],
                             tuple(float(v) for v in e.get("position", (0, 0, 0))), tuple(e.get("rpy_deg", (0, 0, 0))))
                   for e in entries]
    model_objects = tuple(read_models(model_specs, unit, up))
    everything = objects + model_objects
    target, still = names[layout.target], tuple(names[k] for k in layout.still)
    order = [o.name for o in everything]
    check_goal_blocked(everything, order.index(target), layout.expose, layout.expose_mode, up, unit, where)
    own = family in MODEL_MASSES
    weights = (layout_masses(layout, family, scene_rng(seed, family, index, MASS_STREAM))
               if masses == "real" and not own else None)
    static = tuple(e["name"] for e in entries if e["static"])
    meta = {
        "generator": "analogy.generate", "version": GENERATOR_VERSION, "family": family, "seed": seed,
        "index": index, "draws": draws, "unit": unit, "up": up, "quarter_turns": 0,
        "offset_mm": to_mm(list(layout.origin_um)), "layout_expose": list(layout.expose), "summary": layout.summary,
        **({"masses": masses} if weights is not None else {}), **redrawn,
    }
    text = task_text(layout, placed, static, target, layout.expose, still, meta, unit, up, weights,
                     models=entries, obj_file=f"{name}.obj" if objects else None)
    return GeneratedScene(name=name, family=family, seed=seed, index=index, unit=unit, up=up, quarter_turns=0,
                          task_text=text, specs=specs, objects=objects, static=static, target=target,
                          expose=tuple(layout.expose), expose_mode=layout.expose_mode, still=still,
                          masses=tuple(weights) if weights is not None else (), model_objects=model_objects)


#: Layouts drawn again at most for one scene that the physics check of :func:`generate` refuses (its
#: ``settle``): about 1 generated scene in 100 does not come to rest in pybullet (a pizza box of a
#: freezer stack rocking on a corner of its contact, freezer-stack-9101-0102), and a second draw did.
MAX_SETTLE_REDRAWS = 10


def _written(family: str, seed: int, index: int, out_dir, turn, tilt, cloud, masses, settle) -> Path:
    """Scene ``index`` written into ``out_dir``; drawn again, over the files it wrote, while ``settle``
    refuses it (see :func:`generate`). AnalogyError naming the scene when every draw was refused (its
    last draw's files are left for a look)."""
    for redraws in range(MAX_SETTLE_REDRAWS + 1):
        scene = generate_scene(family, seed, index, turn=turn, tilt=tilt, masses=masses, redraws=redraws)
        path = write_scene(scene, out_dir, cloud=cloud)
        why = None if settle is None else settle(path)
        if why is None:
            return path
        log.info("%s: drawn again (%d), the physics refused it: %s", scene.name, redraws + 1, why)
    raise AnalogyError(f"scene {scene.name}: not one of {MAX_SETTLE_REDRAWS + 1} layouts passed the physics check; "
                       f"the last: {why}")


def _warn_not_applying(family: str, count: int, turn: str, tilt: bool, masses: str) -> None:
    """Warn (once per batch) of the options that do not apply to the batch's model families."""
    families = {family_of(family, i) for i in range(min(count, len(FAMILIES)))}
    assets = [f for f in ASSET_FAMILIES if f in families]
    asked = [text for text, on in (("--turn any", turn != "quarter"), ("--tilt", tilt)) if on]
    if assets and asked:
        log.warning("%s: not applied to %s (their scenes stand in the models' frame, untilted)", " and ".join(asked),
                    ", ".join(assets))
    own = [f for f in MODEL_MASSES if f in families]
    if own and masses != "real":
        log.warning("--masses %s: not applied to %s (its blocks weigh what jenga.urdf says, 0.05 kg)",
                    masses, ", ".join(own))


def write_scene(scene: GeneratedScene, out_dir, cloud: bool = False) -> Path:
    """Write ``<name>.toml``, ``.obj`` and ``.mtl`` of ``scene`` into ``out_dir`` (and the labelled point
    cloud ``<name>.ply`` with ``cloud``); returns the task path."""
    out_dir = Path(out_dir)
    files = [(".obj", scene.obj_text().encode("utf-8")), (".mtl", scene.mtl_text().encode("utf-8"))] if scene.objects else []
    files += [(".ply", scene.cloud_bytes())] if cloud else []
    # the task file last: a scene whose task file is there is whole (a suite reads task files)
    for suffix, data in files + [(".toml", scene.task_text.encode("utf-8"))]:
        written = write_bytes_atomic(out_dir / f"{scene.name}{suffix}", data, streams=False)
    return written


def generate(family: str, count: int, seed: int, out_dir, progress=None, turn: str = "quarter", tilt: bool = False,
             cloud: bool = False, masses: str = "real", settle=None) -> list[Path]:
    """Write ``count`` scenes of ``family`` (one of FAMILIES, or ``all``) for ``seed`` into ``out_dir``.

    Scene i is ``<family>-<seed>-<i:04d>.toml`` with its ``.obj`` and ``.mtl``
    (``all``: family FAMILIES[i % 9]), and with ``cloud`` its labelled point
    cloud ``.ply``; ``turn``, ``tilt`` and ``masses`` as in :func:`generate_scene`. Existing files of those names
    are replaced (a link of such a name too: never written through), each file whole, the task file last;
    ``out_dir`` is created if missing. Returns the task file paths in
    order. ``progress(done, total)``, if given, is called after each scene. ``settle(task_path)``, if
    given, checks each written scene in physics and says why it is refused (None: kept); a refused
    scene is drawn again (``generate_scene(..., redraws=k)``), at most MAX_SETTLE_REDRAWS times
    (:func:`pipeline.generating.not_at_rest` is the one ``analogy generate --settle`` gives).
    Raises BadValueError for an unknown family, turn or masses, a negative or non-integer count or
    seed, OutputFileError for a folder that cannot be written (before any scene is made), and
    :class:`~analogy.errors.Interrupted` on Ctrl-C, saying how many scenes were written.
    """
    family = check_family(family, FAMILIES + (ALL,))
    count, seed = check_count("count", count), check_count("seed", seed)
    turn, masses = _check_turn(turn), check_masses(masses)
    out_dir = check_output_folder(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BadValueError(f"cannot create the output folder {out_dir}: {exc.strerror or exc}") from None
    _warn_not_applying(family, count, turn, tilt, masses)
    paths = []
    try:
        for i in range(count):
            paths.append(_written(family_of(family, i), seed, i, out_dir, turn, tilt, cloud, masses, settle))
            if progress is not None:
                progress(i + 1, count)
    except KeyboardInterrupt:
        raise Interrupted(f"{len(paths)} of {count} scene(s) were written to {out_dir}, each whole") from None
    log.info("wrote %d scenes (%s, seed %d) into %s", len(paths), family, seed, out_dir)
    return paths
