"""Statics before simulation (sim.statics): the least force moving the target needs, and never more.

A 300 mm cube of mass m on a floor, its back against a wall, friction 0.5: lifting it needs
m g; tipping it over a bottom edge m g x 150 mm / 520 mm (its diagonal as the longest lever);
sliding it mu m g, turning it about a corner of its footprint less. An operation is ruled out
when that least force is more than its effector gives (50 N, the largest cup 37.7 N), and then
no action of it may work: the dense search of the search baseline (972 actions) confirms it at
the margin.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from evaluation.baselines import search_actions
from sim import Verifier
from sim.statics import need

from .conftest import box, cylinder, floor, make

G, MU = 9.81, 0.5


def cube(kg: float, side: float = 300.0):
    objects = [floor(half=800), box("Wall", [-800, 0, -side / 2 - 20], [800, 600, -side / 2]),
               box("Box", [-side / 2, 0, -side / 2], [side / 2, side, side / 2])]  # fmt: skip
    return make(objects, static=("Floor", "Wall"), target="Box", expose=("back",),
                extra={"physics": {"objects": {"Box": {"mass": kg}}}})  # fmt: skip


def needed(scene_task):
    scene, task = scene_task
    with Verifier(scene, task) as verifier:
        verifier.world.reset()
        return need(verifier.world), verifier.impossible(("push", "pull", "spatula"))


def test_a_cube_on_a_floor_needs_its_weight_to_lift_and_its_moment_to_tip():
    found, _ = needed(cube(10.0))
    weight = 10.0 * G
    assert found.lift_n == pytest.approx(weight)
    # the footprint is sampled at the cells' centres of a 16 x 16 grid, so its edge is 15/16 of the face's
    tip = weight * 150.0 / (300.0 * math.sqrt(3.0))
    assert 0.9 * tip <= found.tip_n <= tip
    # sliding alone takes mu m g / sqrt(1 + mu^2) at the best angle; turning about a corner takes less
    assert 0.3 * MU * weight < found.slide_n <= MU * weight / math.sqrt(1.0 + MU * MU) + 1e-9
    assert found.mu == pytest.approx(MU)


@pytest.mark.parametrize("kg", [5.0, 10.0, 40.0])
def test_the_bounds_grow_with_the_mass(kg):
    light, _ = needed(cube(kg))
    heavy, _ = needed(cube(2.0 * kg))
    for field in ("lift_n", "tip_n", "slide_n"):
        assert getattr(heavy, field) == pytest.approx(2.0 * getattr(light, field), rel=1e-6)


def test_a_light_cube_is_not_ruled_out_and_a_heavy_one_is_for_every_operation():
    _, light = needed(cube(5.0))
    _, heavy = needed(cube(100.0))
    assert light == {}
    assert set(heavy) == {"push", "pull", "spatula"}
    assert "moving Box (100.00 kg) at all needs" in heavy["pull"] and "the largest suction cup holds at most 37.7 N" in heavy["pull"]
    assert "the fingertip pushes with at most 50.0 N" in heavy["push"]


def test_a_can_on_its_side_rolls_over_its_lowest_facet_so_tipping_it_costs_next_to_nothing():
    # 32 facets of a 40 mm radius, resting on the edge of two of them: at most the 3.9 mm half-width of a
    # facet, 2 r sin(pi / 32) / 2, lies under it; its box's diagonal is 165 mm: tipping it needs less than
    # m g x 3.9 / 165 (the footprint's 16 x 16 samples are 5 mm apart: it sees the middle row)
    objects = [floor(half=500), cylinder("Can", [0, 40, 0], 40.0, 120.0, axis="x")]
    scene_task = make(objects, static=("Floor",), target="Can", expose=("bottom",),
                      extra={"physics": {"objects": {"Can": {"mass": 50.0}}}})  # fmt: skip
    found, impossible = needed(scene_task)
    facet = 40.0 * math.sin(math.pi / 32)
    assert found.tip_n <= 50.0 * G * facet / math.sqrt(80.0**2 + 80.0**2 + 120.0**2) and impossible == {}


def test_a_block_on_a_movable_support_is_not_bounded_by_tipping():
    # the support may tip with it, more easily than the block alone
    objects = [floor(), box("Base", [-100, 0, -25], [100, 50, 25]), box("Block", [-100, 50, -25], [100, 100, 25])]
    found, _ = needed(make(objects, static=("Floor",), target="Block", expose=("bottom",)))
    assert found.tip_n == 0.0 and found.slide_n > 0.0


def test_solve_verify_says_impossible_and_simulates_nothing_for_a_ruled_out_operation():
    import pipeline
    from pipeline.problem import Problem

    scene, task = cube(100.0)
    problem = Problem(scene, task)
    solution = pipeline.solve(problem)
    verified = pipeline.verify(problem, solution)
    assert set(verified.impossible) == {"push", "pull", "spatula"} and verified.trials == ()
    data = pipeline.verified_to_dict(verified)
    assert data["impossible"] == verified.impossible and all(r is None for r in data["result"].values())
    tried = pipeline.verify(problem, solution, ops=["pull"], budget=2, statics=False)
    assert not tried.impossible and len(tried.trials) == 2 and not tried.any_success


@pytest.mark.parametrize(("kg", "op"), [(20.0, "pull"), (26.0, "push")])
def test_no_action_of_the_dense_search_works_just_beyond_the_bound(kg, op):
    """Soundness at the margin: the pull is ruled out at 40 N against 37.7 N, the push at 52 N against 50 N;
    every one of the search baseline's 972 actions fails in physics."""
    scene, task = cube(kg)
    with Verifier(scene, task) as verifier:
        assert op in verifier.impossible((op,))
        verifier.world.reset()
        assert need(verifier.world).least_n < 1.1 * (37.7 if op == "pull" else 50.0)  # just beyond
        for action in search_actions(scene, "Box", op, verifier.actions.stroke_max_mm):
            params = verifier.actions if action.stroke_mm is None else verifier.actions.with_overrides(stroke_mm=action.stroke_mm)
            result = verifier.trial(op, action.point, action.vector, params)
            assert not result.success, (action, result.reason)


def test_the_footprint_is_what_rests_on_something():
    # a box overhanging its shelf's edge by a quarter: only the part on the shelf is footprint
    objects = [box("Shelf", [-200, -20, -100], [0, 0, 100]), box("Box", [-150, 0, -50], [50, 60, 50])]
    scene, task = make(objects, static=("Shelf",), target="Box", expose=("bottom",))
    from sim.statics import support_samples

    with Verifier(scene, task) as verifier:
        verifier.world.reset()
        samples = support_samples(verifier.world) * 1000.0  # mm
    assert len(samples) > 0 and np.all(samples[:, 0] <= 0.5)
    assert np.all(np.abs(samples[:, 1]) < 1.0)  # on the bottom face


def slab(kg: float, height: float = 15.0):
    """A 100 x 100 mm slab ``height`` mm thick on a floor, walled in on the back, left and right and under a
    plate: only its front face (100 x ``height`` mm) is free, so only cups narrower than the slab fit; the
    goal, its back face, needs it pulled forward. The cup (sim.actions.cup_fits): 16 rim samples at its
    radius R must lie on the face, R cos(pi / 16) = 0.98 R from its edges; a 15 mm slab takes the 10 mm cup
    (holds 60 kPa x pi (5 mm)^2 / 2 = 2.4 N) and no larger."""
    objects = [floor(half=300), box("Back", [-70, 0, -70], [70, 60, -50]), box("Left", [-70, 0, -50], [-50, 60, 50]),
               box("Right", [50, 0, -50], [70, 60, 50]), box("Plate", [-70, height, -50], [70, height + 20, 50]),
               box("Slab", [-50, 0, -50], [50, height, 50])]  # fmt: skip
    return make(objects, static=("Floor", "Back", "Left", "Right", "Plate"), target="Slab", expose=("back",),
                extra={"physics": {"objects": {"Slab": {"mass": kg}}}})  # fmt: skip


@pytest.mark.parametrize(("height", "cup_mm"), [(15.0, 10.0), (19.0, 10.0), (20.0, 20.0), (45.0, 40.0)])
def test_the_largest_cup_is_the_largest_that_lies_on_a_free_patch(height, cup_mm):
    from sim.statics import largest_cup

    scene, task = slab(1.0, height)
    with Verifier(scene, task) as verifier:
        verifier.world.reset()
        assert largest_cup(verifier.world, verifier.actions).diameter_mm == cup_mm


def test_a_cup_is_not_bounded_on_a_round_target():
    from sim.statics import largest_cup

    objects = [floor(half=500), cylinder("Can", [0, 40, 0], 40.0, 120.0, axis="x")]
    scene, task = make(objects, static=("Floor",), target="Can", expose=("bottom",))
    with Verifier(scene, task) as verifier:
        verifier.world.reset()
        assert largest_cup(verifier.world, verifier.actions).diameter_mm == 40.0


def test_a_pull_is_ruled_out_when_no_cup_that_fits_holds_enough_and_every_dense_pull_fails():
    """2 kg: sliding or turning it needs 4.0 N (mu 0.5), more than the 10 mm cup's 2.4 N, less than the 40 mm
    cup's 37.7 N (the largest cup of all does not rule it out); every pull of the dense search fails."""
    scene, task = slab(2.0)
    with Verifier(scene, task) as verifier:
        why = verifier.impossible(("push", "pull", "spatula"))
        assert set(why) == {"pull"} and "no cup of 20 mm or more fits a free flat patch" in why["pull"]
        assert "at most 2.4 N" in why["pull"]
        verifier.world.reset()
        assert 2.4 < need(verifier.world).least_n < 37.7
        for action in search_actions(scene, "Slab", "pull", verifier.actions.stroke_max_mm):
            params = verifier.actions if action.stroke_mm is None else verifier.actions.with_overrides(stroke_mm=action.stroke_mm)
            result = verifier.trial("pull", action.point, action.vector, params)
            assert not result.success, (action, result.reason)


@pytest.mark.parametrize(("kg", "height"), [(1.0, 15.0), (2.0, 20.0)])
def test_a_pull_just_inside_the_cup_bound_is_not_ruled_out(kg, height):
    # 1 kg needs 2.0 N, under the 10 mm cup's 2.4 N; a 20 mm slab takes the 20 mm cup (9.4 N) against 4.0 N
    scene, task = slab(kg, height)
    with Verifier(scene, task) as verifier:
        assert verifier.impossible(("pull",)) == {}


#: Development scenes (seed 7001) where all 540 actions of the dense search (before its 15-degree tilts) fail for every operation, and a
#: pull found by hand reaches the goal: kiva-books 42, a 40 mm cup on the free front strip of the book's left
#: face pulled straight forward 30 mm (a pure shear pull, which the search does not try); freezer-stack 30, a
#: 30 mm cup on the pizza box's open side pulled 95 mm sideways, half its bottom off the box under it and its
#: centre of mass still on it (the search strokes only the automatic length and 150 mm: both pull it off).
MISSED = [
    ("kiva-books", 42, [-0.086, 0.80, 1.64], [0.0, -1.0, 0.0], 30.0, 40.0),
    ("freezer-stack", 30, [-11.1, -12.0, 8.475], [-1.0, 0.0, 0.0], 95.0, 30.0),
]


@pytest.mark.parametrize(("family", "index", "point", "vector", "stroke_mm", "cup_mm"), MISSED)
def test_a_pull_the_dense_search_misses_is_not_ruled_out(tmp_path, family, index, point, vector, stroke_mm, cup_mm):
    """Soundness on development scenes the oracle calls infeasible: statics rules out no operation, the cup
    bound allows the cup that does it, and that pull reaches the goal."""
    from analogy.generate.scenes import generate_scene, write_scene
    from pipeline.problem import load_problem
    from sim.statics import largest_cup

    problem = load_problem(write_scene(generate_scene(family, 7001, index), tmp_path))
    with Verifier(problem.scene, problem.task) as verifier:
        assert verifier.impossible(("push", "pull", "spatula")) == {}
        verifier.world.reset()
        assert largest_cup(verifier.world, verifier.actions).diameter_mm >= cup_mm
        result = verifier.trial("pull", point, vector, verifier.actions.with_overrides(stroke_mm=stroke_mm))
        assert result.success and result.cup_mm == cup_mm, result.reason


# ----------------------------------------------------------------------------- predictions for the trial order
def shelf_block():
    """A 200 mm block lying on a static 200 mm shelf board of the same length, free above: the centre of
    mass is over the board until the block has moved 100 mm along x (half its length, as a Jenga block
    pulled out of its layer); the grid of its footprint samples is 12.5 mm, so between 100 - 12.5 and
    100 + 12.5 mm the answer may go either way."""
    objects = [box("Board", [-100, -20, -50], [100, 0, 50]), box("Block", [-100, 0, -25], [100, 30, 25])]
    return make(objects, static=("Board",), target="Block", expose=("bottom",))


@pytest.mark.parametrize(("shift_mm", "off"), [(0.0, False), (40.0, False), (80.0, False), (120.0, True),
                                               (160.0, True), (-120.0, True)])
def test_a_block_is_carried_off_its_board_once_its_centre_of_mass_leaves_it(shift_mm, off):
    from sim.statics import carried_off

    scene, task = shelf_block()
    with Verifier(scene, task) as verifier:
        verifier.world.reset()
        assert carried_off(verifier.world, [shift_mm / 1000.0, 0.0, 0.0]) is off
        # along z the board is 100 mm deep under a 50 mm block: 40 mm still carries it, 60 mm does not
        assert carried_off(verifier.world, [0.0, 0.0, 0.04]) is False
        assert carried_off(verifier.world, [0.0, 0.0, 0.06]) is True


def test_only_the_level_part_of_a_shift_counts_and_a_wide_floor_always_carries():
    from sim.statics import carried_off

    scene, task = cube(5.0)
    with Verifier(scene, task) as verifier:
        verifier.world.reset()
        assert carried_off(verifier.world, [0.0, 0.5, 0.0]) is False  # straight up: it lands where it was
        assert carried_off(verifier.world, [0.15, 0.0, 0.15]) is False  # the floor reaches 800 mm out
    scene, task = shelf_block()
    with Verifier(scene, task) as verifier:
        verifier.world.reset()
        assert carried_off(verifier.world, [0.12, 0.3, 0.0]) is True  # lifted, but let go beyond the board


def test_a_can_on_its_side_rests_on_the_band_of_its_lowest_facets_and_is_carried_off_its_floors_end():
    from sim.statics import carried_off, footprint

    objects = [floor(half=500), cylinder("Can", [0, 40, 0], 40.0, 120.0, axis="x")]
    scene, task = make(objects, static=("Floor",), target="Can", expose=("bottom",))
    with Verifier(scene, task) as verifier:
        verifier.world.reset()
        assert footprint(verifier.world).on_area
        assert carried_off(verifier.world, [0.2, 0.0, 0.0]) is False
        assert carried_off(verifier.world, [0.6, 0.0, 0.0]) is True  # the floor ends 500 mm out


def test_the_verifier_predicts_a_long_pull_off_the_board_and_not_a_short_one():
    scene, task = shelf_block()
    with Verifier(scene, task) as verifier:
        end, out = [100.0, 15.0, 0.0], [1.0, 0.0, 0.0]
        long = verifier.actions.with_overrides(stroke_mm=150.0)  # the fraction rule's: 0.75 x 200 mm, clamped
        assert verifier.carried_off("pull", end, out, long) is True  # 140 mm: past the middle
        assert verifier.predicted_to_fail("pull", end, out, long)
        assert verifier.carried_off("pull", end, out, verifier.actions.with_overrides(stroke_mm=50.0)) is False
        # the automatic stroke: the goal's 90 mm plus the 10 mm margin, meant to move it 90 mm: still carried
        assert verifier.carried_off("pull", end, out) is False
        assert verifier.carried_off("spatula", end, out) is None  # a blade lifts, it does not carry
        result = verifier.trial("pull", end, out, long)  # and in physics it falls off when let go
        assert not result.success and "fell" in result.failures, result.reason


def test_the_carried_off_prediction_moves_the_target_by_the_stroke_less_the_goal_margin():
    """The automatic stroke is the goal's travel plus goal_margin_mm (10 mm) for the target's lag behind the
    drive, so the prediction moves the target by the stroke less that margin: the travel the stroke is meant
    to give. Along z the block's centre of mass leaves the 100 mm deep board after 50 mm (the footprint grid
    is 3.1 mm there): a 56 mm push is meant to move it 46 mm and stays carried; with no margin it moves the
    whole 56 mm and is carried off (a Jenga block pushed out to its goal, 5 mm short of its balance point,
    was put last by the whole stroke and then reached its goal)."""
    scene, task = shelf_block()
    with Verifier(scene, task) as verifier:
        back, forward = [0.0, 15.0, -25.0], [0.0, 0.0, 1.0]
        stroke = verifier.actions.with_overrides(stroke_mm=56.0)
        assert verifier.carried_off("push", back, forward, stroke) is False
        assert verifier.carried_off("push", back, forward, stroke.with_overrides(goal_margin_mm=0.0)) is True
        assert verifier.carried_off("push", back, forward, stroke.with_overrides(stroke_mm=66.0)) is True


def two_boxes():
    """A 10 kg box 200 mm wide on a floor under a 5 kg box 160 mm wide; the bottom one is the target."""
    objects = [floor(half=500), box("Box", [-100, 0, -100], [100, 100, 100]), box("Top", [-80, 100, -80], [80, 150, 80])]
    scene, task = make(objects, static=("Floor",), target="Box", expose=("top",),
                       extra={"physics": {"objects": {"Box": {"mass": 10.0}, "Top": {"mass": 5.0}}}})  # fmt: skip
    return scene, task


def test_contact_friction_is_mu_times_every_load_the_motion_slides_over():
    """A 10 kg box on a floor under a 5 kg box, friction 0.5 everywhere: sliding it sideways rubs on the
    floor under 15 kg and under the top box's 5 kg, mu (15 + 5) g = 98 N; lifting it leaves the floor and
    slides nothing sideways (the top box's contact is pressed, not slid)."""
    from sim.statics import contact_friction_n

    scene, task = two_boxes()
    with Verifier(scene, task) as verifier:
        verifier.world.reset()
        assert contact_friction_n(verifier.world, np.array([1.0, 0.0, 0.0])) == pytest.approx(MU * 20.0 * G, rel=0.02)
        assert contact_friction_n(verifier.world, np.array([0.0, 1.0, 0.0])) == pytest.approx(0.0, abs=1e-6)


def test_contact_friction_leaves_out_what_the_target_carries():
    """The same two boxes: sliding the bottom one sideways with the top one carried along (World.riders)
    rubs on the floor only, under both: mu 15 g = 74 N, not the 98 N of the top box held still."""
    from sim.statics import contact_friction_n

    scene, task = two_boxes()
    with Verifier(scene, task) as verifier:
        world = verifier.world
        world.reset()
        riders = world.riders(world.target)
        assert [b.name for b in riders] == ["Top"]
        assert contact_friction_n(world, np.array([1.0, 0.0, 0.0]), riders) == pytest.approx(MU * 15.0 * G, rel=0.02)
