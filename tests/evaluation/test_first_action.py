"""The first action: the one action the engine recommends without simulating, and what physics makes of it."""

from __future__ import annotations

import pytest

import pipeline
from analogy.examples import OPERATIONS
from analogy.generate.scenes import generate_scene, write_scene
from evaluation import evaluate
from evaluation.formats import text_table
from tests.conftest import SCENES


@pytest.fixture(scope="module")
def moved_back(tmp_path_factory):
    """box-corner-7001-0047 (development seed 7001), pull: the trial order moves rank 1 back (predicted to
    fail), rank 2's pull, tried first, reaches the goal; rank 1's does not."""
    path = write_scene(generate_scene("box-corner", 7001, 47), tmp_path_factory.mktemp("corner"))
    return path, evaluate([path], verify=True, ops="pull").scenes[0]


def test_the_first_action_is_the_first_trial_when_rank_1_is_predicted_to_fail(moved_back):
    _, scene = moved_back
    first, pull = scene.first_action, scene.ops["pull"]
    assert pull.top1_success and pull.rank == 2  # the first try: rank 2, moved before rank 1
    assert (first.op, first.rank, first.doubtful, first.success) == ("pull", 2, False, True)
    assert (first.source, first.rotation, first.score) == (pull.top1_source, pull.top1_rotation, pull.top1_score)


def test_the_first_action_is_chosen_before_any_trial(moved_back):
    """Its candidate is the trial order's first, which a test without simulation decides: rank 1's pull
    is predicted to fail on the settled scene, rank 2's is not (and rank 1's, simulated, fails)."""
    path, scene = moved_back
    problem = pipeline.load_problem(path.with_suffix(".obj"), task=path)
    solution = pipeline.solve(problem)
    with pipeline.open_verifier(problem, solution.target) as verifier:
        predicted = [verifier.predicted_to_fail("pull", c.suggestions["pull"].surface_point,
                                                c.suggestions["pull"].vector) for c in solution.candidates[:2]]
    assert predicted == [True, False]
    assert (solution.candidates[1].example.id, solution.candidates[1].rotation) == (
        scene.first_action.example_id, scene.first_action.rotation)
    every = pipeline.verify(problem, solution, ops=["pull"], verify_all=True, budget=None)
    rank1 = next(t for t in every.trials if t.candidate.rank == 1)
    assert rank1.result.success is False


@pytest.fixture(scope="module")
def shipped():
    """Three shipped scenes, every operation, every example but the scene's own and its near-copies."""
    paths = [SCENES / f"{name}.toml" for name in ("boxes-shelf", "bread-2", "box-corner")]
    return evaluate(paths, mode="leave-family-out", verify=True, workers=2)


def test_the_first_action_follows_its_rule_on_every_scene(shipped):
    """Of rank 1's operations, the first (pull, push, spatula) whose candidates are not all predicted to
    fail (if every one is doubtful, its first operation); its outcome is that operation's first try."""
    from evaluation.records import FIRST_ACTION_ORDER

    for scene in shipped.scenes:
        first = scene.first_action
        assert first.op in OPERATIONS
        op = scene.ops[first.op]
        assert op.top1_success is first.success
        assert (op.top1_source, op.top1_rotation, op.top1_score) == (first.source, first.rotation, first.score)
        earlier = FIRST_ACTION_ORDER[:FIRST_ACTION_ORDER.index(first.op)]
        assert all(not scene.ops[o].top1_suggested for o in earlier) or first.doubtful is False
    rates = shipped.rates()
    assert rates["first_action"]["success"].n == len(shipped.scenes)
    assert shipped.summary()["first_action"]["success"] == rates["first_action"]["success"].as_list()


def test_no_first_action_without_a_candidate_is_a_failure(tmp_path):
    empty = tmp_path / "empty.db"
    with pipeline.open_knowledge(empty, create=True):
        pass
    result = evaluate([SCENES / "bread.toml"], kb_path=empty, verify=True, ops="pull")
    assert result.scenes[0].error_type == "NoKnowledge" and result.scenes[0].first_action is None
    assert result.rates()["first_action"]["success"].k == 0 and result.rates()["first_action"]["errors"] == 1


def test_operations_statics_rules_out_are_recorded_and_never_the_first_action(tmp_path):
    """box-corner-3000-0002 (development seed 3000, solid 600 kg/m^3): a 163 kg box in a corner; statics rules out every
    operation before any trial, so each record names why, and there is no action to recommend."""
    path = write_scene(generate_scene("box-corner", 3000, 2, masses="solid600"), tmp_path)
    scene = evaluate([path], verify=True).scenes[0]
    for op in OPERATIONS:
        assert scene.ops[op].impossible.startswith("moving Object.3 (163.34 kg) at all needs")
        assert scene.ops[op].trials == 0 and scene.ops[op].success_with_fallback is False
    assert scene.first_action.op is None and scene.first_action.success is False
    assert scene.first_action.source is not None  # rank 1 exists; only its operations are ruled out
    table = text_table(evaluate([path], verify=True, ops="pull"))
    assert "impossible (statics)" in table and "statics ruled the operation out" in table


def test_the_first_action_takes_pull_before_push_when_rank_1_has_both():
    """bread-2: rank 1 suggests a push and a pull and neither is predicted to fail, so the first action is
    the pull (FIRST_ACTION_ORDER: pull first, the operation most often right at the first try on
    training scenes); with --ops push alone it is the push."""
    from evaluation.records import FIRST_ACTION_ORDER

    assert FIRST_ACTION_ORDER[0] == "pull" and sorted(FIRST_ACTION_ORDER) == sorted(OPERATIONS)
    both = evaluate([SCENES / "bread-2.toml"], verify=True, ops="push,pull").scenes[0]
    assert both.ops["push"].top1_suggested and both.ops["pull"].top1_suggested
    assert both.first_action.op == "pull" and not both.first_action.doubtful
    alone = evaluate([SCENES / "bread-2.toml"], verify=True, ops="push").scenes[0]
    assert alone.first_action.op == "push"


def test_a_doubtful_first_action_is_never_a_refused_one(tmp_path):
    """freezer-stack-9101-0057 (development seed 9101), pull: every candidate is predicted to fail, and the
    trial would refuse rank 1 (its cup cannot get past the freezer's wall). A prediction may be wrong and a
    refusal is certain, so the first action is the first candidate that is only predicted, and every
    refused trial comes after every predicted one."""
    from sim.verify import PREDICTED, REFUSED

    path = write_scene(generate_scene("freezer-stack", 9101, 57), tmp_path)
    problem = pipeline.load_problem(path.with_suffix(".obj"), task=path)
    solution = pipeline.solve(problem)
    pulls = [c for c in solution.candidates if c.suggestions.get("pull") is not None]
    with pipeline.open_verifier(problem, solution.target) as verifier:
        forecasts = {c.rank: verifier.forecast("pull", c.suggestions["pull"].surface_point, c.suggestions["pull"].vector)
                     for c in pulls}
    assert forecasts[1] == REFUSED and PREDICTED in forecasts.values() and 0 not in forecasts.values()
    scene = evaluate([path], verify=True, ops="pull").scenes[0]
    first = scene.first_action
    assert first.doubtful and forecasts[first.rank] == PREDICTED
    assert first.rank == min(rank for rank, f in forecasts.items() if f == PREDICTED)
    verified = pipeline.verify(problem, solution, ops=["pull"], adapt=False, budget=None)
    tiers = [forecasts[t.candidate.rank] for t in verified.trials]
    assert tiers == sorted(tiers)  # the predicted ones, then the refused ones


def test_an_operation_whose_every_candidate_is_refused_gives_way_to_a_doubtful_one():
    """The rule on records alone: pull comes first, but every pull would be refused and the pushes are
    only predicted to fail, so the push is the first action; with no refusal the pull is."""
    from types import SimpleNamespace as NS

    from evaluation.scenejob import _first_action

    example = NS(scene="taught", id=7)
    best = NS(suggestions={"pull": object(), "push": object()}, rank=1, example=example, rotation="i", score=6.0)
    trials = [NS(op=op, result=NS(success=op == "push"), candidate=best) for op in ("pull", "push")]
    both = frozenset({"pull", "push"})
    refused = NS(impossible={}, doubtful=both, refused=frozenset({"pull"}), trials=trials)
    assert _first_action(NS(candidates=[best]), ("push", "pull"), refused).op == "push"
    predicted = NS(impossible={}, doubtful=both, refused=frozenset(), trials=trials)
    assert _first_action(NS(candidates=[best]), ("push", "pull"), predicted).op == "pull"
