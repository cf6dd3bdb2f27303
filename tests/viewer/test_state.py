"""viewer.state: the viewer's session goes through the pipeline: solve, verify with recordings, teach, save."""

from __future__ import annotations

import numpy as np
import pytest

from analogy.errors import BadValueError
from pipeline import load_problem, open_knowledge
from tests.conftest import SCENES
from viewer.state import Session, ray_hit


@pytest.fixture(scope="module")
def verified():
    return Session(load_problem(SCENES / "books-shelf-2.toml"), verify=True, ops=("pull",))


def test_a_verified_session_has_recorded_trials_like_solve_verify(verified):
    assert verified.trials and all(t.trial.op == "pull" for t in verified.trials)
    first = verified.trials[0]
    assert first.recorder.frames and first.recorder.check_frame is not None
    assert first.label.startswith("rank 1 pull ok")
    assert "Object.3" in verified.summary() and first.label in verified.summary()
    assert {rank for _, _, rank in verified.arrows("pull")} == {c.rank for c in verified.solution.candidates
                                                               if c.suggestions["pull"] is not None}


def test_clicking_another_object_makes_it_the_target_and_solves_again():
    session = Session(load_problem(SCENES / "books-shelf-2.toml"))
    session.set_target("Object.4")
    assert session.target == "Object.4" and session.solution.target == "Object.4"
    assert "Object.4" not in session.problem.task.still
    with pytest.raises(BadValueError, match="furniture"):
        session.set_target("Object.1")


def test_teaching_from_the_viewer_saves_the_same_example_as_the_prompts(tmp_path):
    kb = tmp_path / "k.db"
    session = Session(load_problem(SCENES / "books-shelf-2.toml"), save_kb=kb)
    box = session.scene.object("Object.3").box
    point = box.center + np.array([0.0, 0.0, box.half_size[2]])  # the middle of the front face
    line = session.teach("pull", point, "front")
    assert "front face" in line and "mm" in line
    with pytest.raises(BadValueError):
        session.teach("pull", point + [0, 0, 500], "front")  # far from the target, as the prompts refuse
    with pytest.raises(BadValueError):
        session.teach("pull", point, "0, 0, 0")
    trials = session.simulate_taught()
    assert [t.trial.op for t in trials] == ["pull"] and trials[0].recorder.frames
    assert "saved as example" in session.save_taught()
    with open_knowledge(kb) as base:
        (example,) = base.examples()
    assert example.target == "Object.3" and example.origin == "taught"
    np.testing.assert_allclose(example.operations["pull"].vector, [0, 0, 1])
    assert example.operations["push"] is None


def test_ray_hit_finds_the_nearest_surface_point():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [0, 1, 1]], float)
    faces = np.array([[0, 1, 2], [3, 4, 5]])
    np.testing.assert_allclose(ray_hit(vertices, faces, [0.2, 0.2, 5], [0, 0, -1]), [0.2, 0.2, 1])
    assert ray_hit(vertices, faces, [2, 2, 5], [0, 0, -1]) is None
