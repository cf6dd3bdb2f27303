"""The teach dialogue, driven through its ask/say callables on a shipped scene."""

from __future__ import annotations

import numpy as np
import pytest

from analogy.contact import analyse_contacts
from analogy.errors import UnknownObjectError, BadValueError
from analogy.scene import load_scene
from analogy.teach import pick_object, teach_dialogue
from tests.conftest import SCENES


@pytest.fixture(scope="module")
def shelf():
    scene = load_scene(SCENES / "books-shelf.obj")
    return scene, analyse_contacts(scene)


def scripted(answers):
    """An ask() that returns answers in order and records the prompts."""
    queue = list(answers)
    prompts = []

    def ask(prompt):
        prompts.append(prompt)
        if not queue:
            raise EOFError
        return queue.pop(0)

    return ask, prompts


def test_dialogue_builds_the_taught_example(shelf):
    scene, contacts = shelf
    said = []
    ask, prompts = scripted(["3", "none", "top 0.5 0.9", "0, -1, 2", "bottom-front", "-z", "y"])
    example = teach_dialogue(scene, contacts, ask, said.append)
    assert example is not None and example.target == "Object.3"
    box = scene.object("Object.3").box
    assert example.operations["push"] is None
    pull = example.operations["pull"]
    assert np.allclose(pull.point, [box.center[0], box.upper[1], box.lower[2] + 0.9 * box.size[2]])
    assert np.array_equal(pull.vector, [0, -1, 2])
    spatula = example.operations["spatula"]
    assert np.allclose(spatula.point, [box.center[0], box.lower[1], box.upper[2]])
    assert np.array_equal(spatula.vector, [0, 0, -1])
    assert list(example.levels) == list(contacts.levels[scene.index("Object.3")])
    assert example.origin == "taught" and example.scene == "books-shelf"
    assert "Object.3" in said[0] and "blocked" in said[0]  # the object table came first


def test_bad_answers_are_explained_and_asked_again(shelf):
    scene, contacts = shelf
    said = []
    ask, prompts = scripted(
        ["99", "Object.77", "Object.3", "9999, 0, 0", "none", "top", "0, 0, 0", "+y", "none", "maybe", "n"]
    )
    example = teach_dialogue(scene, contacts, ask, said.append)
    assert example is None  # declined at the end: nothing to save
    text = "\n".join(said)
    assert "no object number 99" in text
    assert "no object named 'Object.77'" in text
    assert "from Object.3's surface" in text  # the far point
    assert "vector is zero" in text
    assert "answer y or n" in text


def test_strict_mode_raises_on_the_first_bad_answer(shelf):
    scene, contacts = shelf
    ask, _ = scripted(["3", "up the wall"])
    with pytest.raises(BadValueError, match="push point"):
        teach_dialogue(scene, contacts, ask, lambda _t: None, strict=True)


def test_eof_and_ctrl_c_propagate_so_nothing_is_saved(shelf):
    scene, contacts = shelf
    ask, _ = scripted(["3", "none"])
    with pytest.raises(EOFError):
        teach_dialogue(scene, contacts, ask, lambda _t: None)

    def interrupt(_prompt):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        teach_dialogue(scene, contacts, interrupt, lambda _t: None)


def test_pick_object_by_number_or_name(shelf):
    scene, _ = shelf
    assert pick_object("1", scene) == scene.objects[0].name
    assert pick_object("Object.4", scene) == "Object.4"
    with pytest.raises(UnknownObjectError, match="valid names"):
        pick_object("Object.99", scene)
    with pytest.raises(BadValueError, match="no object number 0"):
        pick_object("0", scene)
