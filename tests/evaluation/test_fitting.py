"""evaluation.fitting: weights fitted to physics outcomes, exact on the vectors it tries."""

from __future__ import annotations

import json

import pytest

from analogy.scoring import LEGACY, load_weights
from evaluation import evaluate
from evaluation.fitting import (
    best_vector,
    cross_validate,
    scene_outcomes,
    top1_successes,
    weight_vectors,
    weights_toml,
)
from pipeline import open_knowledge
from tests.conftest import SCENES
from tests.test_cli import cli


@pytest.fixture(scope="module")
def shipped():
    with open_knowledge() as kb:
        return kb.examples()


def test_the_vectors_start_with_the_legacy_weights_and_are_seeded():
    first, again, other = weight_vectors(8, seed=3), weight_vectors(8, seed=3), weight_vectors(8, seed=4)
    assert first[0] is LEGACY and len(first) == 9
    assert first == again and first != other


def test_a_weights_file_reads_back_exactly(tmp_path):
    for weights in weight_vectors(6, seed=1):
        path = tmp_path / "w.toml"
        path.write_text(weights_toml(weights, "a comment\nof two lines"))
        assert load_weights(path) == weights


def test_the_fit_counts_what_eval_measures_and_picks_the_best_vector(shipped):
    """The legacy vector's top-1 outcomes, from the fit's own trials, are eval's first actions where
    those take rank 1 (pull only: rank 1's pull, simulated by another path) with the same knowledge:
    every example but the scene's own and its near-copies (leave-family-out, for scenes of no family);
    and the vector chosen has the most successes, the first on a tie."""
    suite = sorted(SCENES.glob("*.toml"))
    vectors = weight_vectors(2, seed=0)
    outcomes = [o for o in (scene_outcomes(path, shipped, vectors, ("pull",)) for path in suite) if o.error is None]
    loo = evaluate(suite, mode="leave-family-out", verify=True, ops="pull", adapt=False)
    totals = [sum(o.success[o.top1[v]][0] for o in outcomes) for v in range(len(vectors))]
    firsts = {s.scene: s.first_action for s in loo.scenes}
    at_rank_1 = [o for o in outcomes if firsts[o.scene].rank == 1]
    assert len(at_rank_1) >= len(outcomes) // 2  # the trial order moves rank 1 back in a few scenes only
    assert [o.success[o.top1[0]][0] for o in at_rank_1] == [firsts[o.scene].success for o in at_rank_1]
    chosen = best_vector(outcomes, len(vectors))
    assert totals[chosen] == max(totals) and chosen == totals.index(max(totals))
    report = cross_validate(outcomes, len(vectors), 2)
    assert sum(f["scenes"] for f in report) == len(outcomes)


def test_cross_validation_chooses_on_the_other_folds(shipped):
    vectors = weight_vectors(3, seed=0)
    outcomes = [scene_outcomes(SCENES / f"{n}.toml", shipped, vectors, ("pull",)) for n in ("bread", "cans-shelf")]
    report = cross_validate(outcomes, len(vectors), 2)
    assert [f["legacy_top1"] for f in report] == [top1_successes([o], 0) for o in outcomes]


def test_fit_weights_command_writes_a_scorer_file(capsys, tmp_path):
    out = tmp_path / "fitted.toml"
    code, text, err = cli(capsys, "fit-weights", SCENES / "bread.toml", SCENES / "cans-shelf.toml", "--ops", "pull",
                          "--samples", "3", "--folds", "2", "--out", out, "--json", "--quiet")
    assert code == 0, err
    data = json.loads(text)
    assert data["vectors"] == 4 and len(data["cross_validation"]) == 2
    assert "training top-1" in out.read_text()
    code, _, err = cli(capsys, "solve", SCENES / "bread.toml", "--scorer", out, "--json")
    assert code == 0, err
