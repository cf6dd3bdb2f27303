"""The order verify tries candidates in: rank order, those whose target's motion meets something before the goal last."""

from __future__ import annotations

import pytest

import pipeline
from analogy.generate.scenes import generate_scene, write_scene


@pytest.fixture(scope="module")
def bread_bin(tmp_path_factory):
    """A generated bread bin whose taught pull ties with its mirror image (toward the bin's wall)."""
    path = write_scene(generate_scene("bread-bin", 1300, 35), tmp_path_factory.mktemp("bread"))
    problem = pipeline.load_problem(path.with_suffix(".obj"), task=path)
    with pipeline.open_knowledge() as kb:
        taught = [e for e in kb.examples() if e.origin != "simulated"]
    return problem, pipeline.solve(problem, taught)


def test_candidates_whose_motion_meets_something_first_are_tried_last(bread_bin):
    problem, solution = bread_bin
    verified = pipeline.verify(problem, solution, ops=["pull", "push"], budget=None, adapt=False, verify_all=True)
    moved = 0
    with pipeline.open_verifier(problem) as verifier:
        for op in ("pull", "push"):
            ranked = [c for c in solution.candidates if c.suggestions.get(op) is not None]
            blocked = [verifier.goal_before_contact(op, c.suggestions[op].vector) is False for c in ranked]
            expected = [c.rank for c, b in zip(ranked, blocked) if not b] + [c.rank for c, b in zip(ranked, blocked) if b]
            tried = [t.candidate.rank for t in verified.trials if t.op == op]
            assert tried == expected  # every candidate once, the two groups each in rank order
            moved += tried != [c.rank for c in ranked]
    assert moved  # the scene does show the reordering


def test_the_first_candidate_tried_is_the_eval_top1(bread_bin):
    problem, solution = bread_bin
    verified = pipeline.verify(problem, solution, ops=["pull"])
    first = verified.first_success["pull"]
    pulls = [t for t in verified.trials if t.op == "pull"]
    assert first is pulls[0] and first.candidate.rank != 1  # the pull toward the open side, ranked second
