"""pipeline.adapting: what a failed candidate's variants change, and how verify spends the budget on them."""

from __future__ import annotations

import json

import numpy as np
import pytest

import pipeline
from analogy.transfer import closest_surface_points
from pipeline.adapting import Adaptation, direction_name, pressed_in_vain, variants
from tests.conftest import SCENES


def test_the_one_line_description():
    a = Adaptation(2, point_mm=14.2, point_toward="left", tilt_deg=15, tilt_toward="up", stroke_mm=110)
    assert a.describe() == "rank 2, adapted: point 14 mm toward left, vector tilted 15 deg up, stroke 110 mm"
    assert Adaptation(1, stroke_mm=150).describe() == "rank 1, adapted: stroke 150 mm"
    assert a.changes() == "point 14 mm toward left, vector tilted 15 deg up, stroke 110 mm"
    assert json.loads(json.dumps(a.to_dict()))["from_rank"] == 2


@pytest.mark.parametrize("up, direction, name", [("y", (0, 1, 0), "up"), ("y", (0, 0, 1), "front"),
                                                 ("z", (0, -1, 0.1), "front"), ("z", (-1, 0, 0), "left")])
def test_directions_are_named_by_the_nearest_face(up, direction, name):
    assert direction_name(direction, up) == name


@pytest.fixture(scope="module")
def box_corner():
    """box-corner solved with the taught examples of the other shipped scenes (the learned ones keep only the
    operations that worked, and none of those near it pushes)."""
    problem = pipeline.load_problem(SCENES / "box-corner.toml")
    with pipeline.open_knowledge() as kb:
        others = [e for e in kb.examples() if e.scene != "box-corner" and e.origin == "taught"]
    solution = pipeline.solve(problem, others)
    return problem, solution


@pytest.fixture(scope="module")
def freezer():
    """pizza-boxes-freezer solved with the shipped knowledge: its push reaches the goal only adapted."""
    problem = pipeline.load_problem(SCENES / "pizza-boxes-freezer.toml")
    return problem, pipeline.solve(problem)


class Failed:
    """A trial outcome as variants() reads it (stage, failures, stroke used)."""

    def __init__(self, stage, failures, stroke_mm):
        self.stage, self.failures, self.stroke_mm = stage, failures, stroke_mm


#: What variants() gets for a refused trial and for one that moved the target 60 mm, not far enough.
REFUSED, SHORT = Failed("rejected", ("rejected",), 0.0), Failed("simulated", ("exposed",), 60.0)


def _variants(box_corner, candidate, op, failed):
    """variants() of ``candidate``'s ``op`` after ``failed``, strokes allowed 20-150 mm."""
    problem, solution = box_corner
    return variants(problem, problem.target, candidate, op, failed, solution.fractions, (20.0, 150.0))


def test_variants_depend_on_how_the_trial_failed_and_stay_on_the_target(box_corner):
    problem, solution = box_corner
    candidate = next(c for c in solution.candidates if c.suggestions["push"] is not None)
    obj = problem.scene.object(problem.target)
    rejected = _variants(box_corner, candidate, "push", REFUSED)
    short = _variants(box_corner, candidate, "push", SHORT)
    assert rejected[0].adaptation.point_mm > 0 and rejected[0].adaptation.stroke_mm is None
    assert short[0].adaptation.stroke_mm == pytest.approx(90.0) and short[0].adaptation.point_mm == 0
    original = candidate.suggestions["push"].vector
    for v in rejected + short:
        assert np.allclose(closest_surface_points(v.point[None], obj.vertices, obj.faces)[0], v.point, atol=1e-6)
        assert np.linalg.norm(v.vector) == pytest.approx(np.linalg.norm(original))
        assert v.adaptation.from_rank == candidate.rank
    again = _variants(box_corner, candidate, "push", REFUSED)
    assert [v.adaptation for v in again] == [v.adaptation for v in rejected]  # deterministic


def test_verify_spends_at_most_the_budget_and_adapts_only_after_every_candidate(freezer):
    problem, solution = freezer
    verified = pipeline.verify(problem, solution, ops=["push"], budget=12)
    pushes = [t for t in verified.trials if t.op == "push"]
    assert len(pushes) <= 12
    adapted = [i for i, t in enumerate(pushes) if t.adapted]
    plain = [i for i, t in enumerate(pushes) if not t.adapted]
    assert adapted and plain
    assert max(plain) < min(adapted)  # the ranked candidates first
    ranks = [pushes[i].adaptation.from_rank for i in adapted]
    tried = [pushes[i].candidate.rank for i in plain
             if not pressed_in_vain(problem.target, pushes[i].result, 50.0)]  # these are not adapted
    assert ranks[: len(tried)] == tried[: len(ranks)]  # round robin in rank order
    never = pipeline.verify(problem, solution, ops=["push"], budget=12, adapt=False)
    assert not any(t.adapted for t in never.trials)


def test_adapted_trials_are_reported_with_their_changes_and_poses(freezer):
    problem, solution = freezer
    verified = pipeline.verify(problem, solution, ops=["push"], budget=12)
    data = pipeline.verified_to_dict(verified)
    entries = [t for t in data["trials"] if "adapted" in t]
    assert entries and len(entries) == sum(t.adapted for t in verified.trials)
    for entry in entries:
        assert set(entry["adapted"]) == {"from_rank", "point_mm", "point_toward", "tilt_deg", "tilt_toward", "stroke_mm"}
        assert "final_poses" in entry["verification"] and len(entry["point"]) == 3
    first = verified.first_success["push"]
    if first is not None and first.adapted:
        assert data["result"]["push"]["adapted"]["from_rank"] == first.candidate.rank


def test_an_adapted_success_is_never_a_top1_success(tmp_path):
    from evaluation import evaluate

    result = evaluate([SCENES / "pizza-boxes-freezer.toml", SCENES / "box-corner.toml"], verify=True, ops="push",
                      mode="kb")
    assert any(scene.ops["push"].adapted for scene in result.scenes)  # pizza-boxes-freezer's
    for scene in result.scenes:
        r = scene.ops["push"]
        if r.adapted:
            assert r.success_with_fallback and not r.top1_success


def test_a_refused_pull_first_tries_the_face_centres(box_corner):
    problem, solution = box_corner
    candidate = next(c for c in solution.candidates if c.suggestions["pull"] is not None)
    obj = problem.scene.object(problem.target)
    found = _variants(box_corner, candidate, "pull", REFUSED)
    box = obj.box
    centres = [box.center + n * box.half_size for n in np.eye(3).tolist() + (-np.eye(3)).tolist()]
    first = found[0].point
    # The first variant lies on the mesh straight out from a face centre of the box.
    assert any(np.allclose(closest_surface_points(np.array(c)[None], obj.vertices, obj.faces)[0], first)
               for c in centres)


class Pressed:
    """A trial as give_up() reads it: ``.result`` with stage, moved (object -> (mm, deg)) and the
    effector's peak contact force on the target (N)."""

    def __init__(self, stage, mm, deg, pressed_n=50.0, name="T"):
        moved = {name: (mm, deg)} if stage == "simulated" else {}
        self.result = type("R", (), {"stage": stage, "moved": moved, "peak_contact_n": pressed_n})()


@pytest.mark.parametrize("trials, gives_up", [
    ([], False),                                                          # nothing tried
    ([Pressed("rejected", 0, 0)], False),                                 # refused: a moved point may get there
    ([Pressed("simulated", 0.0, 0.0)], True),                             # the arm's 50 N in vain
    ([Pressed("simulated", 4.9, 4.9), Pressed("simulated", 0, 0, 45.0)], True),  # below both, at 90 %
    ([Pressed("simulated", 0, 0), Pressed("rejected", 0, 0)], False),     # one refused
    ([Pressed("simulated", 0, 0, 44.9)], False),                          # stalled on something else
    ([Pressed("simulated", 0.0, 0.0), Pressed("simulated", 5.0, 0.0)], False),  # one moved it 5 mm
    ([Pressed("simulated", 0.0, 5.0)], False),                            # or turned it 5 degrees
])
def test_give_up_only_when_every_candidate_pressed_the_target_in_vain(trials, gives_up):
    from pipeline.adapting import give_up

    why = give_up("T", trials, 50.0)
    assert (why is not None) == gives_up
    if why:
        assert "T with the arm's 50 N" in why


def test_verify_gives_up_on_a_box_the_drive_cannot_move_and_says_so(box_corner):
    """box-corner's 13.2 kg box stands in the corner of two walls. Statics: sliding it asks
    mu W = 0.5 x 13.2 kg x 9.81 = 64.7 N, tipping it over its front edge W x 300 mm / 600 mm = 64.7 N,
    both above the 50 N drive, and the walls leave no turn; so no push moves it, verify adapts none and
    says why."""
    problem, solution = box_corner
    verified = pipeline.verify(problem, solution, ops=["push"], budget=12)
    assert verified.first_success["push"] is None
    simulated = [t for t in verified.trials if t.result.stage == "simulated"]
    assert simulated and all(t.result.moved[problem.target][0] < 5 for t in simulated)
    assert all(t.result.peak_contact_n >= 45 for t in verified.trials)
    assert "pressed Object.4 with the arm's 50 N" in verified.gave_up["push"]
    assert not any(t.adapted for t in verified.trials)
    assert pipeline.verified_to_dict(verified)["gave_up"] == verified.gave_up
