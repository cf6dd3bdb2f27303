"""The teach dialogue: pick a target, give a point and a vector per operation, confirm.

:func:`teach_dialogue` asks through two callables, ``ask(prompt) -> str`` and
``say(text)``, so the CLI can wire it to the terminal or replay an answers
file, and tests can drive it directly. It returns the taught
:class:`~analogy.examples.Example`, or None when the person declines to save.
EOF or Ctrl-C at any prompt propagate (EOFError / KeyboardInterrupt) and the
caller saves nothing.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from .answers import is_none, parse_point, parse_vector
from .constants import TOL
from .contact import Contacts
from .errors import AnalogyError, BadValueError
from .examples import OPERATIONS, Example, Operation, example_of
from .formatting import vector_text
from .frames import FACES, unit_scale
from .oriented import OrientedBox, aligned_box, scene_box
from .scene import Scene

LEVEL_WORDS = {0: "free", 1: "partial", 2: "full"}



def blocked_summary(levels) -> str:
    """'bottom=full back=partial' for the blocked faces of one object, or 'none'."""
    words = [f"{face}={LEVEL_WORDS[int(lv)]}" for face, lv in zip(FACES, levels) if lv]
    return " ".join(words) if words else "none"


def object_table(scene: Scene, contacts: Contacts) -> str:
    """A numbered table of the scene's objects: name, size, centre, blocked faces (scene units)."""
    rows = [f"{'#':>3}  {'name':<16} {'size (' + scene.unit + ')':<26} {'centre':<28} blocked"]
    for i, obj in enumerate(scene.objects):
        box = obj.box
        size = " x ".join(f"{s:.1f}" for s in box.size)
        centre = ", ".join(f"{c:.1f}" for c in box.center)
        rows.append(f"{i + 1:>3}  {obj.name:<16} {size:<26} {centre:<28} {blocked_summary(contacts.levels[i])}")
    return "\n".join(rows)


def pick_object(answer: str, scene: Scene) -> str:
    """Object name for an answer that is a 1-based number from the table or a name."""
    answer = answer.strip()
    if answer.isdigit():
        number = int(answer)
        if 1 <= number <= len(scene.objects):
            return scene.objects[number - 1].name
        raise BadValueError(f"there is no object number {number}; choose 1 to {len(scene.objects)}")
    return scene.object(answer).name


def ask_until_valid(ask, say, prompt: str, parse, strict: bool):
    """Ask until ``parse(answer)`` succeeds; with ``strict`` the first bad answer raises."""
    while True:
        answer = ask(prompt)
        try:
            return parse(answer)
        except AnalogyError as exc:
            if strict:
                raise BadValueError(f"{prompt.strip()} {answer.strip()!r}: {exc}") from None
            say(f"  {exc}")


def check_point_near(point, scene: Scene, target: str, box: OrientedBox | None = None) -> np.ndarray:
    """Return ``point`` if it lies on (or within tolerance of) the target's box surface
    (``box``: its oriented box; default its AABB)."""
    oriented = aligned_box(scene.object(target).vertices) if box is None else box
    local = oriented.local
    tolerance = max(TOL.teach_point_mm * unit_scale("mm", scene.unit), TOL.teach_point_relative * float(np.linalg.norm(local.size)))
    distance = float(local.distance_to_surface(point if oriented.aligned else oriented.to_local(point))[0])
    if distance > tolerance:
        raise BadValueError(
            f"that point is {distance:.1f} {scene.unit} from {target}'s surface (at most {tolerance:.1f}); "
            "give a point on the target, e.g. 'top' or 'front 0.5 0.8'"
        )
    return point


def teach_dialogue(
    scene: Scene,
    contacts: Contacts,
    ask: Callable[[str], str],
    say: Callable[[str], None],
    target: str | None = None,
    strict: bool = False,
    check: Callable[[Example], list[str]] | None = None,
) -> Example | None:
    """Run the dialogue; returns the Example to save, or None if declined.

    ``check(example)``, if given, runs before the save question and returns
    warnings to show (``teach --verify`` simulates the example on its scene).
    """
    say(object_table(scene, contacts))
    if target is None:
        target = ask_until_valid(ask, say, "Target object (number or name): ", lambda a: pick_object(a, scene), strict)
    else:
        target = scene.object(target).name
    index = scene.index(target)
    box = scene_box(scene, target, contacts.method)
    say(f"Target {target}: blocked {blocked_summary(contacts.levels[index])}")
    operations = {}
    for op in OPERATIONS:
        point = ask_until_valid(
            ask,
            say,
            f"{op} point (x, y, z | face [u v] | edge like front-top | none): ",
            lambda a: None if is_none(a) else check_point_near(parse_point(a, box, scene.up), scene, target, box),
            strict,
        )
        if point is None:
            operations[op] = None
            continue
        vector = ask_until_valid(ask, say, f"{op} vector (x, y, z | axis like -z | face name): ", lambda a: parse_vector(a, scene.up), strict)
        operations[op] = Operation(point=point, vector=vector)
    taught = (scene, target, contacts.levels[index], contacts.fractions[index], contacts.method, operations)
    example = example_of(*taught, origin="taught")
    say(example_summary(example))
    if not box.aligned:
        say("  (the target is turned: the example is stored in its box's own frame)")
    on_scene = example if box.aligned else example_of(*taught, origin="taught", in_box_frame=False)
    for warning in check(on_scene) if check is not None else ():
        say(f"warning: {warning}")
    save = ask_until_valid(ask, say, "Save this example? [y/n]: ", _yes_no, strict)
    return example if save else None


def _yes_no(answer: str) -> bool:
    word = answer.strip().lower()
    if word in ("y", "yes"):
        return True
    if word in ("n", "no"):
        return False
    raise BadValueError("answer y or n")


def example_summary(example: Example) -> str:
    """A few lines describing an example, for the teach summary and ``kb show``."""
    lines = [
        f"scene {example.scene}  target {example.target}  ({example.unit}, {example.up}-up, contacts: {example.contact_method})",
        f"  box centre {vector_text(example.center)}  half size {vector_text(example.half_size)}",
        f"  blocked: {blocked_summary(example.levels)}",
    ]
    for op in OPERATIONS:
        o = example.operations.get(op)
        lines.append(f"  {op:<8} " + ("none" if o is None else f"point {vector_text(o.point)}  vector {vector_text(o.vector)}"))
    return "\n".join(lines)
