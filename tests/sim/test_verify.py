"""sim.verify: the result's shape, its poses, determinism, and the errors for bad tasks."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from analogy.errors import AnalogyError, TaskFileError, BadValueError
from sim import ActionParams, GoalAlreadyMetError, NoGoalError, UnstableSceneError, Verifier, World, geometry
from sim.verify import verify
from sim._bullet import p

from .conftest import box, floor, l_prism, make

SUGGESTIONS = [
    ("pull", [100, 50, 0], [1, 0, 0]),
    ("push", [100, 50, 0], [-1, 0, 0]),
    ("spatula", [100, 0, 0], [-1, 0, 0]),
    ("pull", [50, 100, 0], [1, 1, 0]),
    ("pull", [150, 50, 0], [1, 0, 0]),  # rejected: 50 mm from the box
]


def test_to_dict_has_exactly_the_documented_keys(wall_box):
    scene, task = wall_box
    with Verifier(scene, task) as verifier:
        result = verifier.trial("pull", [100, 50, 0], [1, 0, 0])
    data = result.to_dict()
    assert list(data) == [
        "success", "reason", "held", "released", "decided_by", "peak_force_n", "exposed", "moved", "final_poses",
        "after_release", "peak_contact_n", "stalled_s", "stopped", "cup_mm", "let_go", "fell", "at_peak_force",
        "at_let_go",
    ]  # fmt: skip
    assert list(data["at_peak_force"]) == ["at_s", "force_n", "inertia_n", "weight_n", "contacts"]
    assert data["at_let_go"] is None
    assert list(data["after_release"]) == ["success", "reason", "exposed", "moved", "final_poses"]
    assert data["held"] is True and data["released"] is True and data["decided_by"] == "held"
    assert 0.0 < data["peak_force_n"] <= 50.0 and data["cup_mm"] == 40.0 and data["let_go"] == "" and data["fell"] == []
    assert list(data["exposed"]) == ["left"]
    assert list(data["moved"]) == ["Floor", "Wall", "Box"]
    assert set(data["final_poses"]["Box"]) == {"position", "quaternion"}
    assert data["final_poses"]["Wall"] == {"position": [0.0, 0.0, 0.0], "quaternion": [0.0, 0.0, 0.0, 1.0]}
    assert all(list(v) == ["mm", "deg"] for v in data["moved"].values())  # each with its unit
    assert data["moved"]["Box"]["mm"] == pytest.approx(result.moved["Box"][0])
    json.dumps(data)  # plain JSON types only


def test_failures_name_the_conditions(wall_box):
    scene, task = wall_box
    with Verifier(scene, task) as verifier:
        assert verifier.trial("pull", [100, 50, 0], [1, 0, 0]).failures == ()
        assert verifier.trial("push", [100, 50, 0], [-1, 0, 0]).failures == ("exposed",)
        assert verifier.trial("pull", [150, 50, 0], [1, 0, 0]).failures == ("rejected",)


#: Suggestions on wall_box, some of which the trial refuses before simulating (the comments say why).
PLANNED_OR_NOT = [
    ("pull", [100, 50, 0], [1, 0, 0]),
    ("pull", [150, 50, 0], [1, 0, 0]),  # 50 mm from the box
    ("pull", [0, 50, 0], [1, 0, 0]),  # the face against the wall: no cup gets there
    ("push", [100, 50, 0], [-1, 0, 0]),
    ("push", [100, 50, 0], [1, 0, 0]),  # points out of the box
    ("push", [50, 100, 0], [0, -1, 0]),
    ("spatula", [100, 0, 0], [-1, 0, 0]),
    ("spatula", [50, 0, 0], [0, 1, 0]),  # a blade driven up would start inside the floor
    ("pull", [50, 100, 0], [0, 0, 0]),  # no direction
]


@pytest.mark.parametrize("stroke_mm", [None, 30.0])
def test_rejected_says_why_exactly_when_the_trial_refuses_the_suggestion(wall_box, stroke_mm):
    """Verifier.rejected runs the trial's plan, so it is certain: a reason iff the trial is refused
    before any step, the same reason; such suggestions are tried after those that can be planned."""
    scene, task = wall_box
    with Verifier(scene, task) as verifier:
        actions = verifier.actions if stroke_mm is None else verifier.actions.with_overrides(stroke_mm=stroke_mm)
        reasons = [verifier.rejected(op, point, vector, actions) for op, point, vector in PLANNED_OR_NOT]
        for (op, point, vector), reason in zip(PLANNED_OR_NOT, reasons):
            result = verifier.trial(op, point, vector, actions)
            assert (result.stage == "rejected") == (reason is not None), (op, point, vector, result.reason)
            if reason is not None:
                assert reason == result.reason and result.steps == 0
                assert verifier.predicted_to_fail(op, point, vector, actions)
        assert sum(r is not None for r in reasons) == 5  # the five commented ones, and only those
        order = verifier.trial_order(PLANNED_OR_NOT[:3])
        assert order[0] == 0 and sorted(order[1:]) == [1, 2]


def test_final_pose_moves_the_file_vertices_onto_the_body(wall_box):
    """position/quaternion take the object's vertices as written to where the body is."""
    scene, task = wall_box
    with Verifier(scene, task) as verifier:
        half_stroke = verifier.actions.with_overrides(pull_stroke_fraction=0.5)
        result = verifier.trial("pull", [50, 100, 0], [1, 1, 0], actions=half_stroke)  # tilts the box
        world = verifier.world
        position, quaternion = result.after_release.final_poses["Box"]  # the world holds the released state now
        rotation = geometry.matrix_from_quaternion(quaternion)
        got_r, got_t = world.pose(world.body("Box"))
        np.testing.assert_allclose(rotation, got_r, atol=1e-8)
        np.testing.assert_allclose(position, got_t, atol=1e-5)
        # centre of the file box, moved, is where pybullet has the body's centre of mass (a box: the same point)
        body = world.body("Box")
        com = np.asarray(p.getBasePositionAndOrientation(body.uid, physicsClientId=world.client)[0]) / world.scale
        np.testing.assert_allclose(rotation @ body.center + np.asarray(position), com, atol=1e-4)
        assert result.moved["Box"][0] > 10.0 and result.moved["Box"][1] < 1.0  # pulled; the cup holds its attitude


def test_same_inputs_same_bytes_fresh_and_reset_worlds(wall_box):
    scene, task = wall_box
    fresh = []
    for suggestion in SUGGESTIONS:
        with Verifier(scene, task) as verifier:
            fresh.append(json.dumps(verifier.trial(*suggestion).to_dict()))
    with Verifier(scene, task) as verifier:
        reused = [json.dumps(r.to_dict()) for r in verifier.run(SUGGESTIONS)]
        backwards = [json.dumps(verifier.trial(*s).to_dict()) for s in reversed(SUGGESTIONS)][::-1]
    assert reused == fresh
    assert backwards == fresh
    assert len(set(fresh)) == len(fresh)


def test_determinism_on_three_books_with_every_operation(three_books):
    scene, task = three_books
    suggestions = [("push", [0, 90, 75], [0, 0, -1]), ("spatula", [0, 0, 75], [0, 0, -1]), ("pull", [0, 180, 60], [0, 1, 0])]
    with Verifier(scene, task) as a:
        first = [a.trial(*s).to_dict() for s in suggestions]
        again = [a.trial(*s).to_dict() for s in suggestions]
    with Verifier(scene, task) as b:
        other = [b.trial(*s).to_dict() for s in reversed(suggestions)][::-1]
    assert first == again == other


def test_determinism_with_a_concave_decomposed_object():
    """Bodies with fixed links (convex pieces) are known to trouble restoreState: not here."""
    objects = [floor(), l_prism("L", 0.0), box("Small", [40, 20, 10], [70, 50, 40]), box("Block", [100, 0, 0], [150, 50, 50])]
    scene, task = make(objects, static=("Floor",), target="Small", expose=("bottom",))
    suggestions = [("pull", [55, 50, 25], [0, 1, 0]), ("spatula", [55, 20, 40], [0, 0, -1]), ("push", [0, 50, 25], [1, 0, 0])]
    with Verifier(scene, task) as verifier:
        reused = [r.to_dict() for r in verifier.run(suggestions)]
    fresh = []
    for suggestion in suggestions:
        with Verifier(scene, task) as verifier:
            fresh.append(verifier.trial(*suggestion).to_dict())
    assert reused == fresh
    assert reused[0]["success"]  # lifted out of the notch
    assert not reused[1]["success"] and "the target Small fell" in reused[1]["reason"]  # the blade flips it off the ledge


def test_verify_on_a_scene_builds_and_on_a_world_reuses(wall_box):
    scene, task = wall_box
    built = verify(scene, task, "pull", [100, 50, 0], [1, 0, 0])
    with World(scene, task) as world:
        reused = verify(world, None, "pull", [100, 50, 0], [1, 0, 0])
        assert verify(world, task, "pull", [100, 50, 0], [1, 0, 0]).to_dict() == reused.to_dict()
    assert built.to_dict() == reused.to_dict()
    assert built.success and built.op == "pull" and built.point == (100.0, 50.0, 0.0)


def test_held_decides_when_the_target_drops_back_harmlessly_after_release():
    scene, task = make([floor(), box("Box", [0, 0, 0], [100, 60, 100])], static=("Floor",), target="Box", expose=("bottom",))
    with Verifier(scene, task) as verifier:
        result = verifier.trial("pull", [50, 60, 50], [0, 1, 0])  # lift it by its top
    assert result.success and result.held and result.decided_by == "held"  # while held, it hangs above the floor
    # pull stroke: the goal's 15 mm (the first 5 mm step past the 10 mm clearance) plus the 10 mm margin,
    # less the drive's lag
    assert result.stroke_mm == 25.0 and result.moved["Box"][0] == pytest.approx(25.0, abs=2.0)
    assert not result.released and not result.after_release.success  # let go, it drops back: nothing fell
    assert result.after_release.reason == "no face exposed: bottom 0.00 < 0.50"
    assert result.after_release.moved["Box"][0] < 1.0 and result.fell == ()


def test_task_without_a_goal_raises(wall_box):
    scene, task = wall_box
    with pytest.raises(NoGoalError, match="no goal.*target"):
        Verifier(scene, dataclasses.replace(task, target=None, expose=()))
    with pytest.raises(NoGoalError, match="no faces of 'Box' to free; give them with --expose FACES"):
        Verifier(scene, dataclasses.replace(task, expose=()))  # a task of no file
    with pytest.raises(NoGoalError, match=r"\[task\] expose lists no face"):
        Verifier(scene, dataclasses.replace(task, expose=(), path=scene.path.with_suffix(".toml")))
    assert issubclass(NoGoalError, TaskFileError)


def test_a_static_target_is_a_task_error(wall_box):
    scene, task = wall_box
    with pytest.raises(TaskFileError, match="listed as static"):
        Verifier(scene, dataclasses.replace(task, static=("Floor", "Wall", "Box")))


def test_a_goal_that_already_holds_means_the_task_is_wrong(wall_box):
    scene, task = wall_box
    with pytest.raises(GoalAlreadyMetError, match="already holds.*right exposed 1.00"):
        Verifier(scene, dataclasses.replace(task, expose=("right",)))
    # "any" with one exposed face already holds too
    with pytest.raises(GoalAlreadyMetError):
        Verifier(scene, dataclasses.replace(task, expose=("left", "top"), expose_mode="any"))
    # "all" with one blocked face is a fine task
    with Verifier(scene, dataclasses.replace(task, expose=("left", "top"), expose_mode="all")) as verifier:
        assert verifier.baseline.exposed == {"left": 0.0, "top": 1.0}


def test_unstable_scene_raises_before_any_trial():
    scene, task = make([floor(), box("Floater", [0, 5, 0], [50, 55, 50])], static=("Floor",), target="Floater", expose=("bottom",))
    with pytest.raises(UnstableSceneError, match="Floater"):
        Verifier(scene, task)
    assert issubclass(UnstableSceneError, AnalogyError)


def test_a_world_of_another_task_is_refused(wall_box):
    scene, task = wall_box
    with World(scene, task) as world:
        with pytest.raises(BadValueError, match="another task"):
            Verifier(scene, dataclasses.replace(task, target="Wall", static=("Floor",)), world=world)


def test_goal_check_parameters_change_the_verdict(wall_box):
    from sim import CheckParams

    scene, task = wall_box
    fraction_rule = ActionParams(goal_margin_mm=None)  # the stroke alone would follow the goal (below)
    with Verifier(scene, task, check=CheckParams(clearance_mm=80.0), actions=fraction_rule) as verifier:
        result = verifier.trial("pull", [100, 50, 0], [1, 0, 0])  # 50 mm away from the wall: not 80
    assert not result.success and result.exposed["left"] == 0.0
    with Verifier(scene, task, check=CheckParams(clearance_mm=80.0)) as verifier:
        longer = verifier.trial("pull", [100, 50, 0], [1, 0, 0])  # the goal's travel sets the stroke
    assert longer.success and longer.stroke_mm > result.stroke_mm, (longer.reason, longer.stroke_mm, result.stroke_mm)


def test_a_trial_that_moves_nothing_skips_the_release_and_keeps_its_verdict(monkeypatch):
    """A 20 kg box against a wall, pushed into the wall at its middle: statics says it cannot move (the wall
    takes any push into it), so the world at the end of the hold is the start, and the release is not
    simulated: the after-release measures are the start's and the verdict is the one a full release gives."""
    objects = [floor(), box("Wall", [-20, 0, -150], [0, 200, 150]), box("Box", [0, 0, -50], [100, 100, 50])]
    scene, task = make(objects, static=("Floor", "Wall"), target="Box", expose=("left",),
                       extra={"physics": {"objects": {"Box": {"mass": 20.0}}}})  # fmt: skip
    with Verifier(scene, task) as verifier:
        skipped = verifier.trial("push", (100, 50, 0), (-1, 0, 0))
        assert skipped.after_release == verifier.baseline and not skipped.success
        monkeypatch.setattr(Verifier, "_as_it_was", lambda self, goal: False)
        full = verifier.trial("push", (100, 50, 0), (-1, 0, 0))
    assert full.steps > skipped.steps
    assert (full.success, full.failures) == (skipped.success, skipped.failures)
    assert full.after_release.exposed == pytest.approx(skipped.after_release.exposed, abs=0.01)
    assert all(mm < 0.5 and deg < 0.5 for mm, deg in full.after_release.moved.values())


def test_a_trial_stops_settling_once_something_fell_below_all_the_furniture(monkeypatch):
    """A 50 mm box at the edge of a 200 mm shelf (nothing under it), pushed 100 mm off it: once it is
    below the shelf nothing can stop it, so the release stops settling there; the verdict is the same
    as after the whole release_max_s, and the drop it reports is shorter (books-shelf-2's book pushed off
    its shelf: 644 mm, where the whole 2 s of free fall made it 13.6 m)."""
    objects = [floor("Shelf", half=100.0), box("Box", [40, 0, -25], [90, 50, 25])]
    scene, task = make(objects, static=("Shelf",), target="Box", expose=("bottom",))
    params = ActionParams(stroke_mm=100.0)
    with Verifier(scene, task) as verifier:
        stopped = verifier.trial("push", (40, 25, 0), (1, 0, 0), params)
        monkeypatch.setattr(World, "fallen_off", lambda self: False)
        full = verifier.trial("push", (40, 25, 0), (1, 0, 0), params)
    assert stopped.fell and full.fell and not stopped.success and not full.success
    assert stopped.steps < full.steps
    def drop(result):
        return float(result.fell[0].split("dropped ")[1].split(" mm")[0])

    assert 20.0 < drop(stopped) < drop(full)


def test_a_trial_is_the_same_whether_its_plan_was_made_before_or_not(wall_box):
    """The trial order's tests plan each suggestion and the trial reuses that plan (Verifier._plan): the
    result may not depend on it, nor on how often the suggestion was tried."""
    scene, task = wall_box
    suggestions = PLANNED_OR_NOT[:4] + [("spatula", [100, 0, 0], [-1, 0, 0])]
    with Verifier(scene, task) as fresh:
        expected = [fresh.trial(*s).to_dict() for s in suggestions]
    with Verifier(scene, task) as planned:
        assert [planned.predicted_to_fail(*s) for s in suggestions] == [False, True, True, True, False]  # the push meets the wall
        got = [planned.trial(*s).to_dict() for s in suggestions]
        again = [planned.trial(*s).to_dict() for s in reversed(suggestions)][::-1]
    assert got == expected and again == expected


def test_a_pull_stops_once_its_goal_is_met_instead_of_drawing_the_target_off_its_shelf():
    """A 180 mm deep block on a 200 mm deep board, its back against a wall, its back face to be freed by a
    pull on its front. The goal's travel is short (10 mm clear of the wall, plus the margin), and the pull stops
    there: the block stays on the board. Pulled on by three quarters of its depth (135 mm, the fraction rule),
    its centre of mass ends 25 mm past the board's front edge (the board ends at z = 100 mm, the centre of mass
    starts at z = -10 mm), and it falls when let go."""
    objects = [box("Board", [-100, -20, -100], [100, 0, 100]), box("Wall", [-100, 0, -140], [100, 100, -100]),
               box("Block", [-50, 0, -100], [50, 40, 80])]
    scene, task = make(objects, static=("Board", "Wall"), target="Block", expose=("back",))
    front, out = [0.0, 20.0, 80.0], [0.0, 0.0, 1.0]
    with Verifier(scene, task) as verifier:
        stopped = verifier.trial("pull", front, out)
        pulled_on = verifier.trial("pull", front, out, ActionParams(goal_margin_mm=None))
    assert stopped.success and stopped.stroke_mm < 40.0, (stopped.reason, stopped.stroke_mm)
    assert pulled_on.stroke_mm == 135.0
    assert not pulled_on.success and "fell" in pulled_on.failures, pulled_on.reason
