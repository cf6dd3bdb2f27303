"""The real scenes: scenes/real/*.toml, built from pybullet_data models referenced by path.

Each loads (its models with pybullet's loaders), is at rest, its committed OBJ (the books and
boxes of a [build] section) is what the description builds, what a person would do (its
[person] table) reaches the goal in simulation, and ``solve --verify`` with the shipped knowledge
gives what is pinned here: a scene the knowledge cannot solve is information, not hidden.
Also the Kiva pod as its STL mesh (10,184 triangles, not closed), written into an OBJ with books
standing in a bin, as a new user would: it loads with no physics hints and is solved.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

import pipeline
from analogy.builder import build_scene
from analogy.generate.real import jenga_task, kiva_pod_obj, standing_books

REAL = Path(__file__).resolve().parent.parent / "scenes" / "real"
TASKS = sorted(REAL.glob("*.toml"))

#: solve --verify with the shipped knowledge: operation -> whether it succeeds, per scene.
#: jenga: rank 1 (jenga-1000-0062, learned on a training tower) pushes the block half out and a
#: spatula does the same; the pull stops at the goal's travel plus 10 mm and leaves the block on its
#: support (with the fraction rule's stroke, 3/4 of the block's 150 mm, it drew the block 112 mm out:
#: after release it tipped off). (Before the learned knowledge had Jenga examples, no top candidate
#: had a push and nothing freed it.)
SOLVED = {
    "jenga": {"push": True, "pull": True, "spatula": True},
    "kiva-books": {"push": False, "pull": True, "spatula": False},
    "kiva-box-stack": {"push": False, "pull": True, "spatula": False},
    "kiva-lying-book": {"push": False, "pull": True, "spatula": True},
    "tray-bricks": {"push": True, "pull": True, "spatula": False},  # its top candidates suggest no spatula
}


def test_the_real_scenes_are_the_pinned_ones():
    assert [p.stem for p in TASKS] == sorted(SOLVED)


@pytest.mark.parametrize("task_path", TASKS, ids=lambda p: p.stem)
def test_a_real_scene_references_pybullet_data_and_builds_what_is_committed(task_path, tmp_path):
    text = task_path.read_text(encoding="utf-8")
    assert 'file = "pybullet_data:' in text  # referenced, never copied
    if "[[build.object]]" in text:
        built = build_scene(task_path, tmp_path / task_path.with_suffix(".obj").name)
        assert built.read_bytes() == task_path.with_suffix(".obj").read_bytes()


@pytest.fixture(scope="module")
def solved():
    """name -> (problem, verified solution with the shipped knowledge), each scene solved once."""
    results = {}
    for task_path in TASKS:
        problem = pipeline.load_problem(task_path)
        results[task_path.stem] = problem, pipeline.verify(problem, pipeline.solve(problem))
    return results


@pytest.mark.parametrize("name", sorted(SOLVED))
def test_solve_verify_with_the_shipped_knowledge(solved, name):
    _, verified = solved[name]
    got = {op: verified.first_success.get(op) is not None for op in ("push", "pull", "spatula")}
    assert got == SOLVED[name]


@pytest.mark.parametrize("task_path", TASKS, ids=lambda p: p.stem)
def test_what_a_person_would_do_reaches_the_goal(solved, task_path):
    person = tomllib.loads(task_path.read_text(encoding="utf-8"))["person"]
    problem, _ = solved[task_path.stem]
    result = pipeline.simulate(problem, person["op"], person["point"], person["vector"])
    assert result.success, result.reason


def _pod_obj(folder: Path) -> Path:
    """The Kiva pod's STL as the static object Pod of an OBJ in mm with six books standing in its middle
    bin on the 0.8 m shelf, their backs 40-55 mm off its centre panel; a task file without physics."""
    (folder / "pod.toml").write_text('[scene]\nstatic = ["Pod"]\n[task]\ntarget = "Book3"\n'
                                     'expose = ["left", "right"]\nexpose_mode = "all"\n', encoding="ascii")
    return kiva_pod_obj(folder / "pod.obj", standing_books())


def test_the_jenga_scene_is_the_generated_tower_of_three_layers():
    text = (REAL / "jenga.toml").read_text(encoding="utf-8")
    head, tail = text.split("[scene]")[0], text[text.index("\n# What a person"):]
    assert text == jenga_task(3, "Block5", head).rstrip("\n") + "\n" + tail


def test_the_kiva_pod_stl_with_standing_books_loads_at_rest_and_is_solved(tmp_path):
    """The issue's scene: before, the open pod collided as its hull and the books fell 5-8 m through it."""
    problem = pipeline.load_problem(_pod_obj(tmp_path))
    assert len(problem.scene.object("Pod").faces) == 10184
    solution = pipeline.solve(problem)
    verified = pipeline.verify(problem, solution)
    assert verified.any_success
    # the bin is judged on its real surfaces: rank 1's cup cannot come down onto the book, its
    # approach runs into the pod (so the trial would refuse it, and it goes last); rank 2's pull
    # from the front frees both sides
    pull = solution.candidates[0].suggestions["pull"]
    with pipeline.open_verifier(problem, solution.target) as verifier:
        assert "into static Pod" in verifier.rejected("pull", pull.surface_point, pull.vector)
    assert verified.first_success["pull"] is not None and verified.first_success["pull"].candidate.rank == 2
