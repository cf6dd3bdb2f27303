"""The shipped scenes (scenes/*.toml): they settle, their goals are meaningful, and known actions reach them."""

from __future__ import annotations

import json

import pytest

from sim import PhysicsParams, Verifier, World

from .conftest import SCENES, SHIPPED, load_shipped

#: The settle tolerance every shipped scene must meet (the spec: 0.5 mm and 0.5 degrees).
SETTLE_MM, SETTLE_DEG = 0.5, 0.5

#: Per shipped scene and operation, a suggestion (point, vector; scene units and frame) that
#: reaches the scene's goal under the honest physics (force-vector limits, the suction cup,
#: nothing may fall): the earlier table's entries that still pass, and otherwise the shipped
#: knowledge's (knowledge/teach/*.answers say where it was replaced by a simulated sweep's
#: action), or since the shipped scenes' real masses (issue 21), where the earlier one fails, the
#: shipped knowledge's verified suggestion or a small sweep's. Comments: exposed fractions while held
#: and the drive's peak force, as measured when the entry was made.
SUGGESTIONS = {
    "books-shelf-2": {
        "pull": ([20, 50, 170.75], [0, 1, 0]),  # bottom 1.00 exposed, peak 8.0 N
        # spatula: nothing known works (the sweep found nothing)
    },
    "books-shelf": {
        # the spine straight out; up and out, the book hangs 23 degrees on the bellows and, let go, tips over the edge
        "pull": ([20, 100, 170.75], [0, 0, 1]),  # left 0.75, right 0.75 exposed, peak 4.9 N
    },
    "box-corner-2": {
        # push: nothing known works (the sweep found nothing)
        "pull": ([-70, -170, 449.88], [0, 1, 0]),  # bottom 1.00 exposed, peak 11.0 N
        "spatula": ([-70, -220, 749.88], [0, 0, -1]),  # bottom 0.56 exposed, peak 29.7 N
    },
    "box-corner-3": {
        # the 1.44 kg box (10.8 kg at 600 kg/m^3, when the sweep found nothing)
        "pull": ([205, 80, 749.88], [-1, 1, 0]),  # right 1.00 exposed, peak 31.7 N
    },
    "box-corner": {
        # none known: the 13.2 kg box needs 65 N to slide or 45.7 N of pull to tip (NO_LONGER)
    },
    "boxes-shelf-2": {
        "push": ([17.593, 160.0, 270.0], [0.0, 2.190670698, -0.448287736]),  # bottom 0.91 exposed, peak 43.3 N
        "pull": ([17.593, 210.0, 145.0], [0.0, 1.0, 0.0]),  # bottom 1.00 exposed, peak 11.3 N
    },
    "boxes-shelf": {
        "push": ([85, 110, 155], [-2, 0, 1]),  # back 0.62 exposed, peak 3.4 N (a small sweep's, real masses)
        "pull": ([-40.0, 210.0, 155.0], [0.0, 1.0, 0.0]),  # back 0.81 exposed, peak 3.7 N
    },
    "bread-2": {
        "push": ([-80.0, 60.0, 80.0], [-1.0, 2.0, 0.0]),  # bottom 0.75 exposed, peak 41.0 N
        "pull": ([-176.0, 70.0, 44.0], [0.0, 1.0, 0.0]),  # bottom 1.00 exposed, peak 2.6 N
    },
    "bread": {
        "pull": ([20.0, 106.0, 140.0], [0.0, 0.0, 1.0]),  # right 0.75, left 0.75 exposed, peak 1.4 N
    },
    "cans-shelf-2": {
        "push": ([20.0, 235.0, 150.0], [0.0, 0.0, -1.0]),  # left 0.67, right 0.80 exposed, peak 3.3 N
        # straight up; up and out, the can tilts on the bellows and tips over when let go
        "pull": ([20, 310, 120], [0, 1, 0]),  # left 0.81, right 0.81 exposed, peak 3.3 N
        "spatula": ([20, 160, 150], [0, 0, -1]),  # left 0.94, right 0.94 exposed, peak 6.2 N
    },
    "cans-shelf": {
        "push": ([20, 85, 150], [0, -1, -1]),  # left 1.00, right 0.88 exposed, peak 4.7 N
        # straight up; up and out, the can is let down near the shelf's edge and rolls off it
        "pull": ([20, 160, 120], [0, 1, 0]),  # left 0.81, right 0.81 exposed, peak 3.3 N
        "spatula": ([20, 10, 150], [0, 0, -1]),  # left 0.73, right 0.73 exposed, peak 6.8 N
    },
    "pizza-boxes-freezer-2": {
        "push": ([-400, 85, 150], [-1, 2, 0]),  # bottom 0.62 exposed, peak 50.0 N (the taught one; failed at 2.7 kg)
        "pull": ([-550, 110, 150], [1, 1, 0]),  # bottom 1.00 exposed, peak 31.8 N
        # spatula: nothing known works (the sweep found nothing)
    },
    "pizza-boxes-freezer": {
        # push: nothing known works (the sweep found nothing)
        "pull": ([-250.0, 10.0, 150.0], [0.0, 1.0, 0.0]),  # bottom 1.00 exposed, peak 7.9 N
        "spatula": ([-250, -40, 300], [0, 0, -1]),  # bottom 0.50 exposed, peak 9.1 N (failed under 2.7 kg boxes)
    },
}

#: Operations of the earlier table that no longer reach the goal under the honest physics, and
#: for which the sweep (faces x 9 face points x 5 directions) found nothing, and those that stopped
#: reaching it with the shipped scenes' real masses (issue 21; "real masses:"): (point, vector, why).
NO_LONGER = {
    ("books-shelf-2", "spatula"): ([20, 10, 245.75], [0, 0, -1], "the blade on the bottom covers it: 0.25 exposed"),
    # statics: sliding 13.2 kg on the floor (friction 0.5) takes 65 N horizontally; a 50 N force gives at most
    # 50 (cos t + 0.5 sin t) <= 55.9 N of it, so no 50 N action slides the box; tipping it away from its walls
    # takes 45.7 N of pull at the best lever, over the 40 mm cup's 37.7 N (tests/test_shipped_knowledge.py)
    ("box-corner", "pull"): ([-70.0, -100.0, 749.88], [0.0, 0.0, 1.0], "real masses: 13.2 kg needs 65 N to slide"),
    ("box-corner-2", "push"): ([-370, -175, 449.88], [1, 1, 0], "stalls at 50 N: 0.00 exposed"),
    ("boxes-shelf", "push"): ([85, 110, 155], [-1, 0, 1], "real masses: the 0.28 kg box slides without turning"),
    ("boxes-shelf-2", "spatula"): ([267.593, 130.0, 145.0], [-1.0, -0.0, -0.0],
                                   "real masses: the 0.90 kg box rides the whole stroke: 0.38 exposed"),
    ("pizza-boxes-freezer", "push"): ([-250, 5, 300], [0, 1, -1], "stalls at 50 N: 0.25 exposed"),
    ("pizza-boxes-freezer-2", "push"): ([-550, 85, 300], [0, 1, -1], "stalls at 50 N: 0.12 exposed"),
    ("pizza-boxes-freezer-2", "spatula"): ([-550, 60, 300], [0, 0, -1], "stalls at 50 N: 0.00 exposed"),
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
            assert result.peak_force_n <= verifier.actions.force_n * 1.05


@pytest.mark.parametrize("key", sorted(NO_LONGER), ids=["-".join(k) for k in sorted(NO_LONGER)])
def test_suggestions_that_passed_under_the_old_physics_fail_under_the_honest_one(key):
    name, op = key
    point, vector, _why = NO_LONGER[key]
    scene, task = load_shipped(SCENES / f"{name}.toml")
    with Verifier(scene, task) as verifier:
        result = verifier.trial(op, point, vector)
    assert not result.success and result.stage == "simulated", result.reason
    assert result.peak_force_n <= verifier.actions.force_n * 1.05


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
    suggestions.append(("spatula", *NO_LONGER[("books-shelf-2", "spatula")][:2]))
    with Verifier(scene, task) as verifier:
        reused = [json.dumps(verifier.trial(*s).to_dict()) for s in suggestions]
    fresh = []
    for suggestion in suggestions:
        with Verifier(scene, task) as verifier:
            fresh.append(json.dumps(verifier.trial(*suggestion).to_dict()))
    assert reused == fresh
