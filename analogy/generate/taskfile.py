"""From a turned layout to the scene frame and the task file's text.

A part of a layout (canonical frame, integer micrometres) is turned, shifted,
taken into the scene's frame (y-up or z-up: an exact signed permutation, see
:func:`analogy.frames.canonical_matrix`) and written in the scene's unit as an
exact decimal (:func:`decimal`), so the task file's ``[build]`` section, the
built meshes and the OBJ agree to the micrometre. The TOML text is written
with :mod:`analogy.tomlwrite`, the writer the knowledge text format uses too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..builder import ObjectSpec
from ..frames import canonical_matrix
from ..tomlwrite import toml_key, toml_string, toml_value
from .masses import mass_text
from .placement import Layout, Part

#: Sides of a cylinder (a multiple of 4 keeps its bounding box exact, see analogy.builder).
CAN_SEGMENTS = 32
#: Micrometres per scene unit, and the decimals that write a micrometre exactly.
UM_PER_UNIT = {"mm": 1000, "cm": 10_000, "m": 1_000_000}
_DECIMALS = {"mm": 3, "cm": 4, "m": 6}


def decimal(um: int, unit: str) -> str:
    """µm as an exact decimal in ``unit`` ("20.75", "-0.00075"), the text written to the task file."""
    scale, decimals = UM_PER_UNIT[unit], _DECIMALS[unit]
    whole, rest = divmod(abs(int(um)), scale)
    text = f"{whole}.{rest:0{decimals}d}".rstrip("0").rstrip(".") if rest else str(whole)
    return ("-" + text) if um < 0 and text != "0" else text


def color_number(c: float) -> str:
    """A colour component with at most 6 decimals and no trailing zeros ("0.447059", "1")."""
    text = f"{float(c):.6f}".rstrip("0").rstrip(".")
    return text if text else "0"


@dataclass(frozen=True)
class Placed:
    """A part in the scene frame: its spec (floats as the task file's text parses) and that text."""

    spec: ObjectSpec
    fields: tuple[tuple[str, str], ...]


def place(part: Part, name: str, turn: np.ndarray, offset: np.ndarray, up: str, unit: str) -> Placed:
    """Turn (``turn`` (3, 3) int), shift (``offset`` (3,) int µm) and convert one part to the scene frame and unit."""
    corners = np.array([part.lower, part.upper], dtype=np.int64) @ turn.T + offset
    corners = corners @ canonical_matrix(up)  # canonical -> scene frame: exact signed permutation
    lower, upper = corners.min(axis=0), corners.max(axis=0)

    def vec(values):
        texts = [decimal(v, unit) for v in values]
        return f"[{', '.join(texts)}]", tuple(float(t) for t in texts)

    color_text = "[" + ", ".join(color_number(c) for c in part.color) + "]"
    color = tuple(float(color_number(c)) for c in part.color)
    if part.shape == "box":
        (lo_text, lo), (hi_text, hi) = vec(lower), vec(upper)
        fields = (("shape", '"box"'), ("min", lo_text), ("max", hi_text), ("color", color_text))
        return Placed(ObjectSpec(name=name, shape="box", color=color, lower=lo, upper=hi), fields)
    a, h = {"y": 1, "z": 2}[up], 0  # the up axis; x is horizontal for either up
    base = (lower + upper) // 2
    base[a] = lower[a]
    base_text, base_f = vec(base)
    radius, height = decimal((upper[h] - lower[h]) // 2, unit), decimal(upper[a] - lower[a], unit)
    fields = (("shape", '"cylinder"'), ("base", base_text), ("axis", toml_string(up)), ("radius", radius),
              ("height", height), ("segments", str(CAN_SEGMENTS)), ("color", color_text))
    spec = ObjectSpec(name=name, shape="cylinder", color=color, base=base_f, axis=up, radius=float(radius),
                      height=float(height), segments=CAN_SEGMENTS)
    return Placed(spec, fields)


def physics_lines(layout: Layout, masses) -> list[str]:
    """``[physics.objects."Object.K"]`` tables with each loose part's mass (``masses``: per part a
    Mass or None), the part and how its mass came about in a comment above each."""
    lines = ["", "# Masses (kg): what each loose object is and weighs, by analogy.generate.masses; every other",
             "# physics value is the world's default."]
    for k, (part, mass) in enumerate(zip(layout.parts, masses)):
        if mass is not None:
            lines += [f'[physics.objects."Object.{k + 1}"]', f"# {part.label}: {mass.note}",
                      f"mass = {mass_text(mass.kg)}"]
    return lines


def task_text(layout: Layout, placed, static, target, expose, still, meta: dict, unit: str, up: str,
              masses=None, models=None, obj_file=None) -> str:
    """The task file: [scene], [task], [meta] (with [meta.parameters]), the masses (``masses``: per part
    a Mass or None; none written when ``masses`` is None) and one [[build.object]] per placed part.

    ``placed`` is None for a scene [build] cannot describe (turned by any angle, or with a
    leaning part): its task file says so instead of describing the objects. ``models``
    (:func:`model_entries`) are written as [[scene.models]] after [scene], which then names
    ``obj_file`` (the built objects' OBJ; None: the models are the whole scene) instead of ``static``.
    """
    if models is not None:
        turned = "Not turned: the models stand where their files put them"
        turn_note = ["# draws: layouts drawn until one had its goal blocked at the start (a layout whose goal already",
                     "# held was drawn again); quarter_turns: 0, the scene is not turned;"]
    elif "quarter_turns" in meta:
        turned = f"Turned {meta['quarter_turns']} x 90 degrees about the up axis"
        turn_note = ["# draws: layouts drawn until one had its goal blocked at the start (a layout whose goal already",
                     "# held was drawn again); quarter_turns: turns of 90 degrees about the up axis, counter-clockwise",
                     "# seen from above;"]
    else:
        turned = f"Turned {meta['turn_deg']:g} degrees about the up axis"
        turn_note = ["# draws: layouts drawn until one had its goal blocked at the start (a layout whose goal already",
                     "# held was drawn again); turn_deg: the turn about the up axis, counter-clockwise seen from",
                     "# above; a face of [task] expose is the target's face whose normal is closest to that name;"]
    lines = [
        f"# Generated by analogy.generate (family {meta['family']}, seed {meta['seed']}, scene {meta['index']}); "
        "do not edit, generate again.",
        f"# {layout.summary}. {turned}, {unit}, {up}-up.",
        "[scene]",
        *([f"file = {toml_string(obj_file)}"] if obj_file else []),
        f"unit = {toml_string(unit)}",
        f"up = {toml_string(up)}",
        *([f"static = {toml_value(list(static))}"] if models is None else []),
        *(models_lines(models) if models is not None else []),
        "",
        "[task]",
        f"target = {toml_string(target)}",
        f"expose = {toml_value(list(expose))}",
        f"expose_mode = {toml_string(layout.expose_mode)}",
        f"still = {toml_value(list(still))}",
        "",
        "[meta]",
        *turn_note,
        "# offset_mm: shift of the turned layout (canonical frame: y-up, front = +z); layout_expose: the goal",
        "# faces before the turn; [meta.parameters]: what was drawn, in mm, before the turn.",
    ]
    if "settle_redraws" in meta:
        lines += ["# settle_redraws: layouts drawn before this one and passed over because pybullet could not bring",
                  "# them to rest (analogy generate --settle)."]
    lines += [f"{toml_key(k)} = {toml_value(v)}" for k, v in meta.items()]
    lines += ["", "[meta.parameters]"]
    lines += [f"{toml_key(k)} = {toml_value(v)}" for k, v in layout.parameters.items()]
    if masses is not None:
        lines += physics_lines(layout, masses)
    elif models is not None and any(part.model and not part.static for part in layout.parts):
        lines += ["", "# Masses: the models' own, as their files give them; no physics is set here."]
    if placed is None:
        lines += ["", "# No [build] section: analogy build makes axis-aligned upright objects only, and this scene is",
                  "# turned by any angle or has a leaning part. Its meshes are in the OBJ; generate again to rebuild.",
                  "# Objects, in the OBJ's order:"]
        lines += [f"#   Object.{k + 1}: {part.label}" for k, part in enumerate(layout.parts)]
        return "\n".join(lines) + "\n"
    for part, p in zip(layout.parts, placed):
        lines += ["", f"# {part.label}", "[[build.object]]", f"name = {toml_string(p.spec.name)}"]
        lines += [f"{key} = {text}" for key, text in p.fields]
    return "\n".join(lines) + "\n"


def model_entries(layout: Layout) -> list[dict]:
    """The layout's [[scene.models]] entries in the scene frame (z-up, metres): file, name, static, and for a
    placed model ``position`` (3 exact decimal texts) and ``rpy_deg`` (3 ints); the layout's origin added."""
    entries = []
    for model in layout.models:
        entry = {"file": model["file"], "name": model["name"], "static": bool(model.get("static", False))}
        if "centre_um" in model:
            cx, cy, cz = (int(c) + int(o) for c, o in zip(model["centre_um"], layout.origin_um))
            entry["position"] = tuple(decimal(v, "m") for v in (cx, -cz, cy))  # z-up: y = -canonical z
            entry["rpy_deg"] = (0, 0, int(model["yaw_deg"]))
        entries.append(entry)
    return entries


def models_lines(entries) -> list[str]:
    """[[scene.models]] tables of ``entries`` (:func:`model_entries`)."""
    lines = []
    for entry in entries:
        lines += ["", "[[scene.models]]", f"file = {toml_string(entry['file'])}", f"name = {toml_string(entry['name'])}"]
        lines += ["static = true"] if entry["static"] else []
        if "position" in entry:
            lines.append(f"position = [{', '.join(entry['position'])}]")
            if any(entry["rpy_deg"]):
                lines.append(f"rpy_deg = [{', '.join(str(v) for v in entry['rpy_deg'])}]")
    return lines
