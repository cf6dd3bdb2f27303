"""The three actions on tiny scenes whose answers are known, and the checks before simulating."""

from __future__ import annotations

import numpy as np
import pytest

from analogy.errors import BadValueError
from sim import ActionParams, Verifier

from .conftest import box, cylinder, floor, make


@pytest.fixture
def wall_verifier(wall_box):
    scene, task = wall_box
    with Verifier(scene, task) as verifier:
        yield verifier


def test_pulling_a_box_away_from_its_wall_exposes_the_wall_side(wall_verifier):
    result = wall_verifier.trial("pull", [100, 50, 0], [1, 0, 0])  # grip the free right face, pull right
    assert result.success, result.reason
    assert result.exposed["left"] == 1.0
    assert result.reason.startswith("goal reached while held: left exposed 1.00 >= 0.50")
    # the goal's travel (10 mm: the wall side needs 10 mm clear) plus the 10 mm margin, not 0.75 x 100 mm;
    # the impedance drive lags its set point by friction / K (3 N / 2444 N/m ~ 1 mm)
    assert result.moved["Box"][0] == pytest.approx(20.0, abs=2.0)
    assert result.stroke_mm == 20.0 and result.cup_mm == 40.0 and result.held and result.released
    by_fraction = wall_verifier.trial("pull", [100, 50, 0], [1, 0, 0], ActionParams(goal_margin_mm=None))
    assert by_fraction.success and by_fraction.stroke_mm == 75.0
    assert by_fraction.moved["Box"][0] == pytest.approx(75.0, abs=2.0)


def test_pushing_a_box_into_its_wall_exposes_nothing(wall_verifier):
    result = wall_verifier.trial("push", [100, 50, 0], [-1, 0, 0])
    assert not result.success
    assert result.reason == "while held: no face exposed: left 0.00 < 0.50; after release: no face exposed: left 0.00 < 0.50"
    assert result.moved["Box"][0] < 1.0  # the force limit stops the fingertip at the wall
    assert result.stalled_s > 0.0 and 49.0 <= result.peak_force_n <= 50.0 * 1.05  # it stalled at the limit
    assert result.stage == "simulated" and result.steps > 0


def test_spatula_slides_under_a_free_box_and_lifts_it():
    scene, task = make([floor(), box("Box", [0, 0, -50], [100, 60, 50])], static=("Floor",), target="Box", expose=("bottom",))
    with Verifier(scene, task) as verifier:
        edges = (([100, 0, 0], [-1, 0, 0]), ([50, 0, 50], [0, 0, -1]), ([0, 0, 0], [1, 0, 0]), ([50, 0, -50], [0, 0, 1]))
        tilts = []
        for point, vector in edges:  # under each bottom edge, towards the box
            result = verifier.trial("spatula", point, vector)
            tilts.append(result.moved["Box"][1])
            assert 10.0 < result.moved["Box"][1] < 30.0, (point, result.moved)  # lifted and tilted on the blade
            assert result.moved["Box"][0] < 30.0  # not shoved away
            assert result.peak_force_n <= 50.0 * 1.05
            # the blade under the bottom is an obstacle: only the part beside it counts as exposed
            assert 0.3 < result.exposed["bottom"] < 0.5 and not result.success, result.reason
            assert not result.after_release.success  # let go, it falls back onto the floor
    assert max(tilts) - min(tilts) < 1.0  # the four edges of a symmetric box behave alike


def test_pushing_the_middle_book_sideways_moves_its_neighbour_and_fails_still():
    objects = [floor("Shelf")]
    for i, (name, height) in enumerate((("Left", 180), ("Book", 240), ("Right", 180))):
        objects.append(box(name, [-60 + 40 * i, 0, -75], [-20 + 40 * i, height, 75]))
    scene, task = make(objects, static=("Shelf",), target="Book", expose=("left", "right"), mode="all", still=("Left", "Right"))
    with Verifier(scene, task) as verifier:  # above the left book, push right
        result = verifier.trial("push", [-20, 220, 0], [1, 0, 0], verifier.actions.with_overrides(stroke_mm=40))
    assert not result.success and "still" in result.failures
    assert "Right moved" in result.reason and "(limit 10 mm / 10 deg)" in result.reason
    mm, deg = result.moved["Right"]
    assert mm >= 10.0 or deg >= 10.0
    assert result.moved["Left"][0] < 1.0


def test_pushing_the_middle_book_back_exposes_its_sides(three_books):
    scene, task = three_books
    with Verifier(scene, task) as verifier:
        result = verifier.trial("push", [0, 90, 75], [0, 0, -1])
        by_fraction = verifier.trial("push", [0, 90, 75], [0, 0, -1], ActionParams(goal_margin_mm=None))
    assert result.success, result.reason
    # the goal asks for 70 mm (4 of the 8 rows of rays past the neighbours' 150 mm), plus the 10 mm margin
    assert result.stroke_mm == 80.0 and result.moved["Book"][0] == pytest.approx(80.0, abs=3.0)
    assert max(result.moved["Left"][0], result.moved["Right"][0]) < 2.0
    # without the goal's travel: half the book's 150 mm depth
    assert by_fraction.stroke_mm == 75.0 and by_fraction.moved["Book"][0] == pytest.approx(75.0, abs=3.0)


def test_goal_travel_is_the_shortest_rigid_motion_that_exposes_the_goal(three_books):
    from sim.actions import goal_travel_mm
    from sim.goal import clear_travel_m, goal_travel_m

    scene, task = three_books
    with Verifier(scene, task) as verifier:
        world, check, params = verifier.world, verifier.check, verifier.actions
        world.reset()
        # a side is free once more than 3.5 of its 8 rows (18.75 mm each) are past the neighbours: > 65.6 mm
        assert goal_travel_m(world, check, [0, 0, -1], 0.15, 0.005) == pytest.approx(0.070)
        assert goal_travel_m(world, check, [0, 0, 1], 0.15, 0.005) == pytest.approx(0.070)
        assert goal_travel_m(world, check, [0, 0, 1], 0.06, 0.005) is None  # not within 60 mm
        # lifted: 4 of its 8 rows (22.5 mm each) above the neighbours' 180 mm tops once past 78.75 mm
        assert goal_travel_m(world, check, [0, 1, 0], 0.075, 0.005) is None
        assert goal_travel_m(world, check, [0, 1, 0], 0.15, 0.005) == pytest.approx(0.080)
        # within the clear travel only: a side pushed into a neighbour reads as free once its rays
        # start inside it (Bullet reports no ray that starts inside a shape)
        assert clear_travel_m(world, [1, 0, 0], 0.15, 0.002) == pytest.approx(0.0, abs=1e-4)
        assert clear_travel_m(world, [0, 0, 1], 0.15, 0.002) == pytest.approx(0.15)
        assert goal_travel_mm(world, check, "pull", np.array([0.0, 0.0, 1.0]), params) == pytest.approx(70.0)
        assert goal_travel_mm(world, check, "push", np.array([1.0, 0.0, 0.0]), params) is None  # into Right
        assert goal_travel_mm(world, check, "spatula", np.array([0.0, 0.0, -1.0]), params) is None
        # a push pressing down at 30 degrees slides the book along its level part: the stroke is longer
        slanted = np.array([0.0, -0.5, -np.sqrt(0.75)])
        assert goal_travel_mm(world, check, "push", slanted, params) == pytest.approx(70.0 / np.sqrt(0.75))
        assert verifier.goal_before_contact("push", [-1, 0, 0]) is False
        assert verifier.goal_before_contact("pull", [0, 0, 1]) is True
        assert verifier.goal_before_contact("spatula", [0, 0, 1]) is None
        # candidates whose motion runs into something are tried after the others, each group in order
        # (these pushes are refused as well: a fingertip cannot start between the books)
        order = verifier.trial_order([("push", [-20, 90, 0], [1, 0, 0]), ("pull", [0, 90, 75], [0, 0, 1]),
                                      ("push", [20, 90, 0], [-1, 0, 0]), ("spatula", [0, 0, 75], [0, 0, -1])])
        assert order == [1, 3, 0, 2]


def test_a_pull_whose_cup_cannot_lift_the_target_is_predicted_and_tried_last(three_books):
    """Books of 4000 kg/m^3 (4.3 kg): lifting one takes 4.3 x (9.81 + 1.2) = 47.6 N, more than the largest
    cup holds (40 mm: 37.7 N); sliding it out along the shelf takes only its 5.2 N of acceleration."""
    from sim.params import PhysicsParams

    scene, task = three_books
    top, up, front, out = [0, 180, 0], [0, 1, 0], [0, 90, 75], [0, 0, 1]
    with Verifier(scene, task) as light:
        assert light.cup_overloaded("pull", top, up) is False  # 0.65 kg: 7.1 N
    with Verifier(scene, task, physics=PhysicsParams(density=4000.0)) as heavy:
        assert heavy.cup_overloaded("pull", top, up) is True
        assert heavy.cup_overloaded("pull", front, out) is False
        assert heavy.cup_overloaded("push", top, [0, -1, 0]) is None
        assert heavy.cup_overloaded("pull", [0, 400, 0], up) is None  # nowhere near the book: no plan
        assert heavy.trial_order([("pull", top, up), ("pull", front, out)]) == [1, 0]
        lift = heavy.trial("pull", top, up)
    assert not lift.success and lift.let_go  # the physics agrees: the cup lets go


def test_the_cup_load_estimate_is_weight_and_acceleration_split_on_the_cup():
    from sim.actions import Plan, cup_start_utilisation
    from sim.params import ActionParams

    params = ActionParams()
    cup = params.cups()[0]
    up = np.array([0.0, 1.0, 0.0])

    def load(direction, normal, mass):
        plan_ = Plan("pull", np.asarray(direction, float), 50.0, np.zeros(3), np.array([0.0, 0, 0, 1]), (), ("cup", (0.02, 0.02)),
                     cup=cup, normal=np.asarray(normal, float))
        return cup_start_utilisation(plan_, mass, up, params)

    assert load(up, up, 2.0) == pytest.approx(2.0 * (9.81 + 1.2) / cup.hold_n)  # a lift straight off the top
    assert load([0, 0, 1], [0, 0, 1], 2.0) == pytest.approx(2.0 * 1.2 / cup.hold_n)  # out along the shelf: no weight
    assert load([0, -1, 0], [0, -1, 0], 2.0) == pytest.approx(2.0 * 1.2 / cup.hold_n)  # down: weight helps, not counted
    assert load(up, up, 4.0) == pytest.approx(2.0 * load(up, up, 2.0))  # linear in the mass
    # sideways to the cup's axis the load is shear, which holds half as much
    assert load([0, 0, 1], up, 2.0) == pytest.approx(2.0 * 1.2 / cup.shear_n)


@pytest.mark.parametrize("shape, rolls", [("can", True), ("box", False)])
def test_a_pushed_can_rolls_and_a_box_slides(shape, rolls):
    body = cylinder("Thing", [0, 30, 0], 30, 100, axis="z") if shape == "can" else box("Thing", [-30, 0, -50], [30, 60, 50])
    scene, task = make([floor(), body], static=("Floor",), target="Thing", expose=("bottom",))
    with Verifier(scene, task) as verifier:
        result = verifier.trial("push", [-30, 30, 0], [1, 0, 0])
    mm, deg = result.moved["Thing"]
    assert mm > 20.0
    if rolls:
        assert deg > 60.0  # turned about its axis: it rolled
    else:
        assert deg < 5.0


def test_the_force_limit_bounds_the_action():
    def push(mass):
        scene, task = make(
            [floor(), box("Box", [0, 0, -50], [100, 100, 50])], static=("Floor",), target="Box", expose=("bottom",),
            extra={"physics": {"objects": {"Box": {"mass": mass}}}},
        )  # fmt: skip
        with Verifier(scene, task) as verifier:
            return verifier.trial("push", [0, 50, 0], [1, 0, 0]).moved["Box"][0]

    assert push(1.0) > 45.0  # 5 N of friction: the stroke (50 mm) goes through
    assert push(100.0) < 1.0  # 490 N of friction against a 50 N drive: it does not move


@pytest.fixture
def lipped():
    """The wall box with a static lip 15 mm to the right of the box (10 mm thick)."""
    objects = [floor(), box("Wall", [-20, 0, -150], [0, 200, 150]), box("Box", [0, 0, -50], [100, 100, 50])]
    objects.append(box("Lip", [115, 0, -100], [125, 200, 100]))
    scene, task = make(objects, static=("Floor", "Wall", "Lip"), target="Box", expose=("left",))
    with Verifier(scene, task) as verifier:
        yield verifier


@pytest.mark.parametrize(
    "op, point, vector, reason",
    [
        ("push", [120, 50, 0], [-1, 0, 0], "the point (120, 50, 0) lies 5.0 mm inside Lip"),
        ("push", [100, 50, 0], [-1, 0, 0], "the fingertip cannot reach the point: 5 mm before its start"),
        ("pull", [100, 50, 0], [1, 0, 0], "suction cup's start position overlaps static Lip by 12.0 mm"),
        ("pull", [0, 50, 0], [1, 0, 0], "the 10 mm suction cup's start position overlaps static Wall by 18.0 mm"),
        ("pull", [150, 50, 0], [1, 0, 0], "the pull point (150, 50, 0) is 50.0 mm from Box's surface (limit 5 mm)"),
        ("spatula", [100, 0, 0], [-1, 0, 0], "the blade's start position overlaps static Lip"),
        ("push", [50, 100, 0], [0, 1, 0], "does not point into Box at (50, 100, 0)"),
        ("push", [50, 50, 50], [0, 0, 0], "the vector is zero"),
        ("push", [50, 50, np.nan], [0, 0, 1], "not finite"),
    ],
)
def test_bad_suggestions_fail_before_simulating_with_a_reason(lipped, op, point, vector, reason):
    result = lipped.trial(op, point, vector)
    assert not result.success
    assert result.stage == "rejected" and result.steps == 0
    assert reason in result.reason
    assert result.moved["Box"][0] < 0.5  # nothing happened
    assert result.after_release.exposed == result.exposed
    assert result.peak_force_n == 0.0 and not result.held and not result.released


def test_the_way_in_from_above_is_free(lipped):
    result = lipped.trial("push", [50, 100, 0], [0, -1, 0])
    assert result.stage == "simulated"


@pytest.mark.parametrize(
    "op, point, vector", [("poke", [0, 0, 0], [1, 0, 0]), ("push", [0, 0], [1, 0, 0]), ("push", [0, 0, 0], "x")]
)
def test_malformed_suggestions_are_usage_errors(wall_verifier, op, point, vector):
    with pytest.raises(BadValueError):
        wall_verifier.trial(op, point, vector)


def test_a_target_pushed_off_its_table_has_fallen():
    objects = [box("Table", [-100, -20, -100], [100, 0, 100]), box("Ground", [-400, -320, -400], [400, -300, 400])]
    objects.append(box("Box", [40, 0, -30], [100, 60, 30]))
    scene, task = make(objects, static=("Table", "Ground"), target="Box", expose=("bottom",))
    with Verifier(scene, task) as verifier:
        result = verifier.trial("push", [40, 30, 0], [1, 0, 0], verifier.actions.with_overrides(stroke_mm=100))
    assert not result.success
    assert result.failures == ("fell",)  # its bottom may well face up now: it fell, that decides
    assert "the target Box fell: its lowest point dropped 300.0 mm (limit 20.0 mm)" in result.reason


def _tray(name: str, half: float, wall: float) -> "object":
    """A static tray without a top, an open mesh: floor y = 0 (its faces 2 mm thick), walls ``wall`` high."""
    import dataclasses

    def upward(obj):
        tri = obj.vertices[obj.faces]
        return np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])[:, 1] > 0.0

    whole = box(name, [-half, -2, -half], [half, wall, half])
    inner = box(name, [-half + 2, 0, -half + 2], [half - 2, wall, half - 2])  # its faces turned inwards
    faces = np.concatenate([whole.faces[~upward(whole)], inner.faces[~upward(inner)][:, ::-1] + len(whole.vertices)])
    return dataclasses.replace(whole, vertices=np.concatenate([whole.vertices, inner.vertices]), faces=faces)


def test_effectors_in_an_open_tray_are_judged_on_its_surfaces_not_its_hull():
    """A box in a tray (open at the top: its hull would be a solid block): the blade slides in on the
    tray's floor, the cup comes down onto the box from above; a blade through the tray's wall is refused."""
    tray = _tray("Tray", 150.0, 40.0)
    scene, task = make([tray, box("Box", [-30, 0, -30], [30, 60, 30])], static=("Tray",), target="Box", expose=("bottom",))
    with Verifier(scene, task) as verifier:
        slide = verifier.trial("spatula", [-30, 0, 0], [1, 0, 0])
        pull = verifier.trial("pull", [0, 60, 0], [0, 1, 0])
        through = verifier.trial("spatula", [-30, 0, 0], [1, 0, 0], verifier.actions.with_overrides(stroke_mm=120))  # a blade 160 mm long
    assert slide.stage == "simulated" and slide.moved["Box"][1] > 5.0, slide.reason  # under it and lifting
    assert pull.stage == "simulated" and pull.success, pull.reason
    assert through.stage != "simulated" and "static Tray" in through.reason, through.reason


def test_the_goal_travel_of_a_lift_takes_what_the_target_carries_along():
    """The bottom box of a stack under a board 30 mm above the top box (tests/sim/test_world.py, without the
    plank, which rests on the bottom box and would block a lift): lifting
    it, its riders (the middle and top boxes) come along and the top box meets the board after 30 mm; the
    bottom face is free 10 mm up (the goal check's clearance) once more than half its area is 10 mm clear,
    so the goal travel is 15 mm (5 mm steps), found within the clear travel. Without the riders the middle
    box, resting on it, blocks the lift at once and no travel reaches the goal."""
    from sim.actions import goal_travel_mm
    from sim.goal import clear_travel_m, goal_travel_m

    from .test_world import _stack_on_a_shelf

    scene, task = _stack_on_a_shelf(plank=False)
    with Verifier(scene, task) as verifier:
        world, check, params = verifier.world, verifier.check, verifier.actions
        world.reset()
        riders = world.riders(world.target)
        up = [0.0, 1.0, 0.0]
        assert clear_travel_m(world, up, 0.15, 0.002) == pytest.approx(0.0, abs=1e-3)
        assert clear_travel_m(world, up, 0.15, 0.002, riders) == pytest.approx(0.030, abs=1.5e-3)
        assert goal_travel_m(world, check, up, clear_travel_m(world, up, 0.15, 0.002), 0.005) is None
        assert goal_travel_m(world, check, up, 0.030, 0.005, riders) == pytest.approx(0.015)
        assert goal_travel_mm(world, check, "pull", np.array(up), params) == pytest.approx(15.0)
        assert verifier.goal_before_contact("pull", up) is True


def test_riders_keep_covering_the_face_they_rest_on():
    """A box carrying another on its top, the goal its top: moved together, the rider goes on covering
    it, so no travel of a lift exposes the top (the rays meet the rider where it sits on the target)."""
    from sim.goal import goal_travel_m

    objects = [floor(half=500), box("Box", [-100, 0, -100], [100, 100, 100]), box("Rider", [-90, 100, -90], [90, 150, 90])]
    scene, task = make(objects, static=("Floor",), target="Box", expose=("top",))
    with Verifier(scene, task) as verifier:
        world = verifier.world
        world.reset()
        riders = world.riders(world.target)
        assert [b.name for b in riders] == ["Rider"]
        assert goal_travel_m(world, verifier.check, [0.0, 1.0, 0.0], 0.15, 0.005, riders) is None
        # sliding it out from under the rider would free the top, but the rider comes along
        assert goal_travel_m(world, verifier.check, [1.0, 0.0, 0.0], 0.15, 0.005, riders) is None
        assert goal_travel_m(world, verifier.check, [1.0, 0.0, 0.0], 0.15, 0.005) is not None
