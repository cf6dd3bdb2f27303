"""evaluation.baselines: the no-knowledge rules, their determinism, and how eval reports them."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest

import pipeline
from analogy.errors import BadValueError
from analogy.frames import FACE_INDEX, scene_normals
from analogy.transfer import closest_surface_points
from evaluation import evaluate
from evaluation.baselines import (
    SEARCH_TRIALS,
    SIDES,
    baseline_actions,
    check_baselines,
    fixed_actions,
    open_side,
    random_actions,
    search_actions,
)
from evaluation.formats import text_table, to_csv, to_markdown
from tests.conftest import SCENES


@pytest.fixture(scope="module")
def bread():
    problem = pipeline.load_problem(SCENES / "bread.toml")
    fractions = problem.contacts().of(problem.scene, problem.target)[1]
    return problem, fractions


def test_the_open_side_is_the_least_blocked_side_face():
    fractions = np.array([0.0, 1.0, 0.9, 0.2, 0.2, 0.7])  # top bottom front back right left
    assert open_side(fractions) == "back"  # back and right tie at 0.2: FACES order
    assert open_side(np.array([0.0, 0.0, np.nan, 1.0, 1.0, 0.5])) == "left"  # unknown counts as blocked


def test_fixed_rule_pulls_the_top_centre_up_and_toward_the_open_side(bread):
    problem, fractions = bread
    (action,) = fixed_actions(problem.scene, problem.target, fractions, "pull")
    side = open_side(fractions)
    normals = scene_normals(problem.scene.up)
    expected = normals[FACE_INDEX["top"]] + normals[FACE_INDEX[side]]
    assert np.allclose(action.vector, expected / np.linalg.norm(expected))
    box = problem.scene.object(problem.target).box
    up = 1 if problem.scene.up == "y" else 2
    assert action.point[up] == pytest.approx(box.center[up] + box.half_size[up], abs=1e-6)
    assert side in SIDES


def test_fixed_push_and_spatula_move_toward_and_in_from_the_open_side(bread):
    problem, fractions = bread
    n_side = scene_normals(problem.scene.up)[FACE_INDEX[open_side(fractions)]]
    (push,) = fixed_actions(problem.scene, problem.target, fractions, "push")
    (spatula,) = fixed_actions(problem.scene, problem.target, fractions, "spatula")
    assert np.allclose(push.vector, n_side) and np.allclose(spatula.vector, -n_side)


def test_random_actions_are_seeded_on_the_surface_and_in_the_right_hemisphere(bread):
    problem, _ = bread
    obj = problem.scene.object(problem.target)
    first = random_actions(problem.scene, problem.target, "pull", 25)
    again = random_actions(problem.scene, problem.target, "pull", 25)
    assert len(first) == 25
    assert all(np.array_equal(a.point, b.point) and np.array_equal(a.vector, b.vector) for a, b in zip(first, again))
    points = np.array([a.point for a in first])
    on_mesh = closest_surface_points(points, obj.vertices, obj.faces)
    assert np.allclose(points, on_mesh, atol=1e-6)
    assert np.allclose([np.linalg.norm(a.vector) for a in first], 1.0)
    # Where a sample lies on the box's top face, the pull goes up, the push and spatula down.
    up = 1 if problem.scene.up == "y" else 2
    top = obj.box.center[up] + obj.box.half_size[up]
    for op, sign in (("pull", 1.0), ("push", -1.0), ("spatula", -1.0)):
        many = random_actions(problem.scene, problem.target, op, 400)
        on_top = [a for a in many if abs(a.point[up] - top) < 1e-6]
        assert on_top and all(sign * a.vector[up] >= 0 for a in on_top)
    pushes = random_actions(problem.scene, problem.target, "push", 25)
    assert not np.array_equal(pushes[0].point, first[0].point)  # another operation, another seed


def test_search_sweeps_faces_points_directions_and_strokes(bread):
    problem, _ = bread
    actions = search_actions(problem.scene, problem.target, "pull", 150.0)
    assert len(actions) == SEARCH_TRIALS == 6 * 9 * (1 + 4 + 4) * 2
    assert {a.stroke_mm for a in actions} == {None, 150.0}
    assert np.allclose([np.linalg.norm(a.vector) for a in actions], 1.0)
    assert baseline_actions("search", problem.scene, problem.target, None, "pull", 9, 150.0)[0].op == "pull"
    # every (point, direction, stroke) once
    keys = {(tuple(np.round(a.point, 9)), tuple(np.round(a.vector, 9)), a.stroke_mm) for a in actions}
    assert len(keys) == len(actions)


def test_the_search_sweeps_the_steep_tilts_before_the_shallow_ones(bread):
    """The first 540 actions are the sweep as it was (the normal and 45-degree tilts), so a scene it solved
    is solved by the same action; the 432 after them are tilted 15 degrees. The angle of an action is
    measured to the normal of the box face its point came from, the axis its vector leans along most."""
    problem, _ = bread
    for op in ("pull", "push"):
        vectors = np.array([a.vector for a in search_actions(problem.scene, problem.target, op, 150.0)])
        nearest = np.abs(vectors).max(axis=1)  # cos of the angle to the nearest axis: the face's normal
        angles = np.degrees(np.arccos(np.clip(nearest, -1.0, 1.0)))
        first, then = angles[:540], angles[540:]
        assert set(np.round(first, 6)) == {0.0, 45.0} and np.sum(np.isclose(first, 0.0)) == 6 * 9 * 2
        assert len(then) == 432 and np.allclose(then, 15.0)


def test_unknown_baseline_and_baselines_without_physics_are_refused():
    with pytest.raises(BadValueError, match="unknown baseline 'smart'; baselines are fixed, random, search"):
        check_baselines("fixed,smart")
    with pytest.raises(BadValueError, match="--verify"):
        evaluate([SCENES / "bread.toml"], baselines="fixed")
    with pytest.raises(BadValueError, match="budget"):
        evaluate([SCENES / "bread.toml"], verify=True, budget=0)


@pytest.fixture(scope="module")
def with_baselines():
    return evaluate([SCENES / "bread.toml", SCENES / "cans-shelf.toml"], verify=True, ops="pull",
                    baselines="fixed,random,search", budget=4)


def test_every_scene_has_each_baselines_records(with_baselines):
    data = with_baselines.to_dict(timings=False)
    assert list(data["baselines"]) == ["fixed", "random", "search"]
    for scene in data["scenes"]:
        assert list(scene["baselines"]) == ["fixed", "random", "search"]
        assert scene["baselines"]["random"]["pull"]["candidates"] == 4  # the budget
        assert scene["baselines"]["fixed"]["pull"]["candidates"] == 1
        assert set(scene["baselines"]["search"]["pull"]) == set(scene["pull"])
    assert set(data["summary"]) == {"pull", "overall", "any", "first_action", "possible"}
    for summary in (b["summary"] for b in data["baselines"].values()):
        assert set(summary) == {"pull", "overall", "any", "possible"}  # a baseline has no first action
    for summary in (data["summary"], *(b["summary"] for b in data["baselines"].values())):
        assert summary["possible"]["pull"]["top1"][1] <= 2


def test_any_counts_scenes_where_some_operation_worked(with_baselines):
    rates = with_baselines.rates()
    k = sum(any(s.ops[op].success_with_fallback for op in with_baselines.ops) for s in with_baselines.scenes)
    assert rates["any"]["with_fallback"].k == k and rates["any"]["with_fallback"].n == 2


def test_possible_any_counts_over_the_scenes_search_found_feasible(with_baselines):
    feasible = [s for s in with_baselines.scenes
                if any(s.results("search")[op].success_with_fallback for op in with_baselines.ops)]
    for method in ("analogy", "fixed", "search"):
        rate = with_baselines.possible_rates(method)["any"]["with_fallback"]
        assert rate.n == len(feasible)
        assert rate.k == sum(any(s.results(method)[op].success_with_fallback for op in with_baselines.ops)
                             for s in feasible)
    assert with_baselines.possible_rates("search")["any"]["with_fallback"].k == len(feasible)


def test_reports_show_the_baselines_in_columns_beside_the_analogy(with_baselines):
    table = text_table(with_baselines, timings=False)
    lines = table.splitlines()
    assert lines[3].split() == ["scene", "first", "action", "pull", "fixed", "random", "search"]
    for scene, line in zip(with_baselines.scenes, lines[4:6]):
        cells = line.split("  ")
        done = ["pull" if scene.results(m)["pull"].success_with_fallback else "none"
                for m in ("fixed", "random", "search")]
        assert [c.strip() for c in cells if c.strip()][-3:] == done  # per scene: what each baseline reached
    head = next(line for line in lines if line.strip().startswith("analogy"))
    assert head.split() == ["analogy", "fixed", "random", "(4)", "search"]  # the summary's columns
    assert "oracle-feasible" in table and "over the" in table
    rows = list(csv.DictReader(io.StringIO(to_csv(with_baselines))))
    assert [r["method"] for r in rows[:4]] == ["analogy", "fixed", "random", "search"]
    assert len(rows) == 2 * 1 * 4
    assert "| rate | analogy | fixed | random (4) | search |" in to_markdown(with_baselines)


def test_the_budget_caps_the_analogys_trials():
    capped = evaluate([SCENES / "box-corner.toml"], verify=True, ops="push", budget=1)
    assert capped.scenes[0].ops["push"].trials <= 1


def test_baseline_results_are_identical_on_rerun(with_baselines):
    again = evaluate([SCENES / "bread.toml", SCENES / "cans-shelf.toml"], verify=True, ops="pull",
                     baselines="fixed,random,search", budget=4)
    assert json.dumps(again.to_dict(timings=False)) == json.dumps(with_baselines.to_dict(timings=False))


def test_the_oracle_is_the_dense_search_alone(with_baselines):
    """``eval --oracle``: per scene the search's own results, no knowledge, no first action, the same
    as the search baseline run beside the analogy (it never sees the analogy either way)."""
    oracle = evaluate([SCENES / "bread.toml", SCENES / "cans-shelf.toml"], mode="oracle", ops="pull")
    assert oracle.verify and oracle.kb == "" and oracle.baselines == ()
    assert oracle.settings == {"oracle": "search", "oracle_budget": SEARCH_TRIALS, "until_feasible": False}
    assert SEARCH_TRIALS == 972
    for scene, beside in zip(oracle.scenes, with_baselines.scenes):
        assert scene.knowledge == 0 and scene.first_action is None
        assert scene.ops == beside.results("search")  # every field, seconds aside
    assert "first_action" not in oracle.rates()
    assert [s.scene for s in oracle.feasible()] == [s.scene for s in with_baselines.feasible()]
    table = text_table(oracle)
    assert "no knowledge: the feasibility oracle alone" in table and "possible (trial" in table
    with pytest.raises(BadValueError, match="takes no --baseline"):
        evaluate([SCENES / "bread.toml"], mode="oracle", baselines="fixed")


def test_the_oracle_until_feasible_stops_at_the_first_operation_that_works():
    """bread: the full oracle finds pull and push possible; --until-feasible tries pull first (ORACLE_ORDER),
    stops there, and leaves push untried; feasibility is the same, the work less."""
    paths = [SCENES / "bread.toml"]
    full = evaluate(paths, mode="oracle", ops="push,pull")
    quick = evaluate(paths, mode="oracle", ops="push,pull", until_feasible=True)
    assert full.scenes[0].ops["pull"].success_with_fallback and full.scenes[0].ops["push"].trials > 0
    assert quick.scenes[0].ops["pull"] == full.scenes[0].ops["pull"]
    assert quick.scenes[0].ops["push"].success_with_fallback is None and quick.scenes[0].ops["push"].trials == 0
    assert [s.scene for s in quick.feasible()] == [s.scene for s in full.feasible()]
    assert quick.settings["until_feasible"] is True and "not tried" in text_table(quick)
    with pytest.raises(BadValueError, match="is for the oracle"):
        evaluate(paths, until_feasible=True)
