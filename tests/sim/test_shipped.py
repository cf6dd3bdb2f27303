"""The shipped scenes (scenes/*.toml): they settle, their goals are meaningful, and known actions reach them."""

from __future__ import annotations

import json

import pytest

from sim import PhysicsParams, Verifier, World

from .conftest import SCENES, SHIPPED, load_shipped

#: The settle tolerance every shipped scene must meet (the spec: 0.5 mm and 0.5 degrees).
SETTLE_MM, SETTLE_DEG = 0.5, 0.5

#: Per shipped scene and operation, a suggestion (point, vector; scene units and frame) that
#: reaches the scene's goal: the best of a search over face centres and edge points x the 18
#: axis and diagonal directions, ranked by how many of 12 jittered variants (point +-3 mm per
#: axis, vector +-0.08 noise) also pass. Operations without an entry found nothing that works.
#: These are the candidates for the taught knowledge.
SUGGESTIONS = {
    "books-shelf": {
        "pull": ([20, 100, 170.75], [0, 1, 1]),  # 1.00 exposed; 12/12 of jittered variants pass
    },
    "books-shelf-2": {
        "pull": ([20, 50, 170.75], [0, 1, 0]),  # 1.00 exposed; 12/12 of jittered variants pass
        "spatula": ([20, 10, 245.75], [0, 0, -1]),  # 0.75 exposed; 6/12 of jittered variants pass
    },
    "box-corner": {
        "pull": ([-70, 80, 749.88], [-1, 0, 1]),  # 1.00 exposed; 11/12 of jittered variants pass
    },
    "box-corner-2": {
        "push": ([-370, -175, 449.88], [1, 1, 0]),  # 0.88 exposed; 10/12 of jittered variants pass
        "pull": ([-70, -170, 449.88], [0, 1, 0]),  # 1.00 exposed; 12/12 of jittered variants pass
        "spatula": ([-70, -220, 749.88], [0, 0, -1]),  # 0.62 exposed; 10/12 of jittered variants pass
    },
    "box-corner-3": {
        "pull": ([205, 80, 749.88], [-1, 1, 0]),  # 1.00 exposed; 12/12 of jittered variants pass
    },
    "boxes-shelf": {
        "push": ([85, 110, 155], [-1, 0, 1]),  # 1.00 exposed; 11/12 of jittered variants pass
        "pull": ([-40, 210, 155], [1, 0, 1]),  # 1.00 exposed; 12/12 of jittered variants pass
    },
    "boxes-shelf-2": {
        "pull": ([17.593, 160, 270], [1, 1, 0]),  # 0.92 exposed; 12/12 of jittered variants pass
        "spatula": ([-232.407, 110, 145], [1, 0, 0]),  # 0.62 exposed; 10/12 of jittered variants pass
    },
    "bread": {
        "pull": ([20, 118, 140], [0, 1, 1]),  # 1.00 exposed; 12/12 of jittered variants pass
    },
    "bread-2": {
        "push": ([-140, 68, 140], [0, 1, -1]),  # 0.75 exposed; 10/12 of jittered variants pass
        "pull": ([-140, 70, 80], [1, 1, 0]),  # 1.00 exposed; 12/12 of jittered variants pass
    },
    "cans-shelf": {
        "push": ([20, 85, 150], [0, -1, -1]),  # 1.00 exposed; 11/12 of jittered variants pass
        "pull": ([20, 160, 120], [0, 1, 1]),  # 1.00 exposed; 12/12 of jittered variants pass
        "spatula": ([20, 10, 150], [0, 0, -1]),  # 0.72 exposed; 10/12 of jittered variants pass
    },
    "cans-shelf-2": {
        "push": ([20, 160, 90], [0, 0, 1]),  # 1.00 exposed; 11/12 of jittered variants pass
        "pull": ([20, 310, 120], [0, 1, 1]),  # 1.00 exposed; 12/12 of jittered variants pass
        "spatula": ([20, 160, 150], [0, 0, -1]),  # 0.92 exposed; 7/12 of jittered variants pass
    },
    "pizza-boxes-freezer": {
        "push": ([-250, 5, 300], [0, 1, -1]),  # 0.88 exposed; 10/12 of jittered variants pass
        "pull": ([-250, 10, 150], [1, 1, 0]),  # 1.00 exposed; 12/12 of jittered variants pass
        "spatula": ([-250, -40, 300], [0, 0, -1]),  # 0.75 exposed; 6/12 of jittered variants pass
    },
    "pizza-boxes-freezer-2": {
        "push": ([-550, 85, 300], [0, 1, -1]),  # 0.88 exposed; 10/12 of jittered variants pass
        "pull": ([-550, 110, 150], [1, 1, 0]),  # 1.00 exposed; 12/12 of jittered variants pass
        "spatula": ([-550, 60, 300], [0, 0, -1]),  # 0.75 exposed; 9/12 of jittered variants pass
    },
}

def _ids(paths):
    return [p.stem for p in paths]


def _shipped_or_skip():
    if not SHIPPED:
        pytest.skip(f"no shipped scenes in {SCENES}")


@pytest.mark.parametrize("path", SHIPPED, ids=_ids(SHIPPED))
def test_shipped_scene_settles_within_half_a_millimetre_and_degree(path):
    scene, task = load_shipped(path)
    with World(scene, task, PhysicsParams.from_task(task), strict=False) as world:
        for name, (mm, deg) in world.drift.items():
            assert mm <= SETTLE_MM and deg <= SETTLE_DEG, f"{path.stem}: {name} moved {mm:.3f} mm / {deg:.3f} deg"


@pytest.mark.parametrize("path", SHIPPED, ids=_ids(SHIPPED))
def test_shipped_goal_fails_untouched_and_the_known_actions_reach_it(path):
    if path.stem not in SUGGESTIONS:
        pytest.skip(f"no known suggestion for {path.stem} yet")
    scene, task = load_shipped(path)
    physics = PhysicsParams.from_task(task)
    with Verifier(scene, task, physics=physics) as verifier:  # raises if the goal already holds
        assert not verifier.baseline.success
        for op, (point, vector) in SUGGESTIONS[path.stem].items():
            result = verifier.trial(op, point, vector)
            assert result.success, f"{path.stem} {op}: {result.reason}"
            assert result.stage == "simulated"


def test_known_suggestions_cover_every_shipped_scene():
    _shipped_or_skip()
    missing = sorted(set(_ids(SHIPPED)) - set(SUGGESTIONS))
    assert not missing, f"shipped scenes without a known working suggestion: {missing}"


def test_determinism_on_a_shipped_scene():
    path = SCENES / "books-shelf-2.toml"
    if not path.is_file():
        pytest.skip("books-shelf-2 is not shipped")
    scene, task = load_shipped(path)
    known = SUGGESTIONS["books-shelf-2"]
    suggestions = [(op, *known[op]) for op in sorted(known)] + [("push", [20, 30, 245.75], [0, 0, -1])]
    with Verifier(scene, task) as verifier:
        reused = [json.dumps(verifier.trial(*s).to_dict()) for s in suggestions]
    fresh = []
    for suggestion in suggestions:
        with Verifier(scene, task) as verifier:
            fresh.append(json.dumps(verifier.trial(*suggestion).to_dict()))
    assert reused == fresh
