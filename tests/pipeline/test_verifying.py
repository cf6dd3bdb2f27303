"""The order verify tries candidates in (rank order, those whose target's motion meets something before
the goal last), and suggestions it does not simulate twice."""

from __future__ import annotations

import numpy as np
import pytest

import pipeline
from analogy.generate.scenes import generate_scene, write_scene
from sim.verify import LIKELY, PREDICTED, REFUSED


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
            forecasts = [verifier.forecast(op, c.suggestions[op].surface_point, c.suggestions[op].vector)
                         for c in ranked]
            expected = [c.rank for tier in (LIKELY, PREDICTED, REFUSED) for c, f in zip(ranked, forecasts) if f == tier]
            repeated = {r.rank for r in verified.repeats if r.op == op}
            tried = [t.candidate.rank for t in verified.trials if t.op == op]
            assert tried == [rank for rank in expected if rank not in repeated]  # the three groups each in rank order
            moved += tried != [c.rank for c in ranked if c.rank not in repeated]
    assert moved  # the scene does show the reordering


def test_the_first_candidate_tried_is_the_eval_top1(bread_bin):
    problem, solution = bread_bin
    verified = pipeline.verify(problem, solution, ops=["pull"])
    first = verified.first_success["pull"]
    pulls = [t for t in verified.trials if t.op == "pull"]
    assert first is pulls[0] and first.candidate.rank != 1  # the pull toward the open side, ranked second


def _same_suggestion(a, b, op: str) -> bool:
    sa, sb = a.suggestions[op], b.suggestions[op]
    return bool(np.allclose(sa.surface_point, sb.surface_point, rtol=0, atol=1e-9)
                and np.allclose(sa.vector / np.linalg.norm(sa.vector), sb.vector / np.linalg.norm(sb.vector), atol=1e-9)
                and sa.stroke_mm == sb.stroke_mm)


def test_a_suggestion_already_simulated_is_not_simulated_again(bread_bin):
    problem, solution = bread_bin
    verified = pipeline.verify(problem, solution, ops=["pull", "push"], budget=None, adapt=False, verify_all=True)
    assert verified.repeats  # mirror-image rotations of a centred point: the scene has some
    by_rank = {c.rank: c for c in solution.candidates}
    trial_of = {(t.op, t.candidate.rank): t for t in verified.trials}
    for r in verified.repeats:
        assert (r.op, r.rank) not in trial_of and (r.op, r.same_as) in trial_of  # repeats one that ran
        assert _same_suggestion(by_rank[r.rank], by_rank[r.same_as], r.op)
    for op in ("pull", "push"):  # and every distinct suggestion ran once
        ran = [by_rank[t.candidate.rank] for t in verified.trials if t.op == op]
        assert not any(_same_suggestion(a, b, op) for i, a in enumerate(ran) for b in ran[:i])
    # the JSON says which trial a candidate repeats instead of a verification of its own
    data = pipeline.verified_to_dict(verified)
    for r in verified.repeats:
        candidate = next(c for c in data["candidates"] if c["rank"] == r.rank)
        assert candidate["same_as"][r.op] == r.same_as and r.op not in candidate.get("verification", {})


def test_repeats_cost_no_budget(bread_bin):
    """With a budget of as many trials as there are distinct pulls, every distinct pull runs."""
    problem, solution = bread_bin
    everything = pipeline.verify(problem, solution, ops=["pull"], budget=None, adapt=False, verify_all=True)
    distinct = [t.candidate.rank for t in everything.trials]
    assert everything.repeats and len(distinct) < sum(c.suggestions.get("pull") is not None for c in solution.candidates)
    budgeted = pipeline.verify(problem, solution, ops=["pull"], budget=len(distinct), adapt=False, verify_all=True)
    assert [t.candidate.rank for t in budgeted.trials] == distinct
    assert [t.result.to_dict() for t in budgeted.trials] == [t.result.to_dict() for t in everything.trials]


def test_only_the_same_op_point_direction_and_stroke_is_a_repeat():
    """_earlier: a repeat is the same op, point (within SAME_POINT_MM), direction (any length) and stroke."""
    from pipeline.verifying import SAME_POINT_MM, _earlier, _Simulated, _suggestion

    ran = _Simulated(*_suggestion("pull", [0.1, 0.2, 0.3], [0.0, 2.0, 0.0], None), trial="first")
    mm_per_unit = 1000.0  # a scene in metres
    near = SAME_POINT_MM / mm_per_unit / 2
    assert _earlier([ran], "pull", [0.1 + near, 0.2, 0.3], [0.0, 5.0, 0.0], None, mm_per_unit) == "first"
    assert _earlier([ran], "pull", [0.1 + 1e-6, 0.2, 0.3], [0.0, 1.0, 0.0], None, mm_per_unit) is None  # 1 um away
    assert _earlier([ran], "push", [0.1, 0.2, 0.3], [0.0, 1.0, 0.0], None, mm_per_unit) is None
    assert _earlier([ran], "pull", [0.1, 0.2, 0.3], [0.0, 1.0, 1e-6], None, mm_per_unit) is None
    assert _earlier([ran], "pull", [0.1, 0.2, 0.3], [0.0, 1.0, 0.0], 80.0, mm_per_unit) is None
    assert _earlier([], "pull", [0.1, 0.2, 0.3], [0.0, 1.0, 0.0], None, mm_per_unit) is None


# ---------------------------------------------------------------- trial names (pictures, the viewer's list)

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from pipeline.adapting import Adaptation  # noqa: E402
from sim.goal import Measures  # noqa: E402
from sim.verify import TrialResult  # noqa: E402
from tests.conftest import SCENES  # noqa: E402

_SHELF = pipeline.load_problem(SCENES / "books-shelf-2.toml")
_CANDIDATES = pipeline.solve(_SHELF).candidates


def _trial(rank: int, op: str, stroke_mm: float | None) -> pipeline.Trial:
    """A trial of candidate ``rank``'s ``op``, adapted (its stroke changed) unless ``stroke_mm`` is None."""
    measures = Measures(False, "no face exposed", {}, {}, {})
    result = TrialResult(False, "no face exposed", {}, {}, {}, measures, op=op)
    adaptation = None if stroke_mm is None else Adaptation(rank, stroke_mm=stroke_mm)
    return pipeline.Trial(_CANDIDATES[rank - 1], op, result, adaptation)


#: Sequences of trials: (rank, op, adapted stroke or None); a rank's op may come unadapted more than once.
_trials = st.lists(st.tuples(st.integers(1, len(_CANDIDATES)), st.sampled_from(("push", "pull", "spatula")),
                             st.none() | st.floats(10, 200)), max_size=40)


@settings(max_examples=200, deadline=None)
@given(_trials)
def test_every_trial_gets_its_own_name(specs):
    trials = [_trial(*spec) for spec in specs]
    names = pipeline.trial_names(trials)
    assert len(set(names)) == len(names) == len(trials)
    assert pipeline.trial_names(trials) == names  # the same on every run
    # Named by rank, operation and the how-manieth adaptation of that rank's operation it is.
    seen: dict = {}
    for trial, name in zip(trials, names):
        key = (trial.candidate.rank, trial.op)
        assert name.startswith(f"rank{trial.candidate.rank}-{trial.op}")
        if trial.adapted:
            seen[key] = seen.get(key, 0) + 1
            assert name.startswith(f"rank{trial.candidate.rank}-{trial.op}-a{seen[key]}")


def test_verify_names_its_adapted_trials_after_their_candidate():
    verified = pipeline.verify(_SHELF, pipeline.solve(_SHELF), ops=["push"], budget=8)
    names = pipeline.trial_names(verified.trials)
    plain = sum(not t.adapted for t in verified.trials)
    assert 0 < plain < len(verified.trials) and [t.adapted for t in verified.trials] == [False] * plain + [True] * (
        len(verified.trials) - plain)  # every candidate as transferred, then adaptations
    assert names[:plain] == [f"rank{t.candidate.rank}-push" for t in verified.trials[:plain]]  # each once
    count: dict = {}
    for name, t in zip(names[plain:], verified.trials[plain:]):
        count[t.candidate.rank] = count.get(t.candidate.rank, 0) + 1
        assert name == f"rank{t.candidate.rank}-push-a{count[t.candidate.rank]}"
    assert len(set(names)) == len(names)


def test_adapted_variants_predicted_to_fail_are_tried_after_the_others():
    """bread-2's spatula: every candidate fails, and of its variants those the trial order's tests
    predict to fail (most of them blade starts inside the bin) wait until every other has been tried."""
    from pipeline.verifying import with_stroke
    from tests.conftest import ROOT

    problem = pipeline.load_problem(ROOT / "scenes" / "bread-2.toml")
    with pipeline.open_knowledge() as kb:
        solution = pipeline.solve(problem, kb.examples())
    verified = pipeline.verify(problem, solution, ops=["spatula"], budget=None)
    adapted = [t for t in verified.trials if t.adaptation is not None]
    assert adapted and verified.first_success["spatula"] is adapted[-1]  # an adaptation succeeded
    with pipeline.open_verifier(problem) as verifier:
        flags = []
        for t in adapted:
            stroke = t.adaptation.stroke_mm if t.adaptation.stroke_mm is not None else t.candidate.suggestions["spatula"].stroke_mm
            flags.append(verifier.predicted_to_fail("spatula", t.result.point, t.result.vector,
                                                    with_stroke(verifier.actions, stroke)))
    assert flags == sorted(flags)  # none predicted to fail before one that is not
    assert not flags[-1]  # the success was found before any waiting variant was run
