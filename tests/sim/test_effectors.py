"""Effectors a real robot has: force limits on the force vector's length, a suction cup with
hardware limits, effectors as obstacles, and a goal that holds after the robot lets go."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sim import ActionParams, Verifier, World
from sim import actions
from sim.goal import Measures, exposed_fraction
from sim.params import CheckParams, CupLimits
from sim.verify import verdict

from .conftest import box, floor, make

#: Friction between scene objects (PhysicsParams.friction) and standard gravity.
MU, G = 0.5, 9.81


def _heavy_box(newtons: float):
    """A 100 mm box on a floor that needs ``newtons`` to slide: mu m g = newtons."""
    mass = newtons / (MU * G)
    extra = {"physics": {"objects": {"Box": {"mass": mass}}}}
    return make([floor(), box("Box", [-50, 0, -50], [50, 100, 50])], static=("Floor",), target="Box", expose=("bottom",), extra=extra)


def _push_directions():
    """(point on the box's side at mid height, horizontal unit vector into it): face normals and 30 / 45 degrees off them."""
    out = []
    for face_angle in (0.0, 90.0, 180.0, 270.0):
        normal = np.array([math.cos(math.radians(face_angle)), 0.0, math.sin(math.radians(face_angle))])
        point = -50.0 * normal + np.array([0.0, 50.0, 0.0])
        for off in (0.0, 30.0, -45.0):
            a = math.radians(face_angle + off)
            out.append((point, np.array([math.cos(a), 0.0, math.sin(a)])))
    return out


def test_a_box_needing_55_n_stays_under_a_50_n_limit_in_any_horizontal_direction():
    scene, task = _heavy_box(55.0)
    with Verifier(scene, task, actions=ActionParams(force_n=50.0)) as verifier:
        for point, direction in _push_directions():
            result = verifier.trial("push", point, direction)
            assert result.stage == "simulated"
            assert result.moved["Box"][0] < 1.0, (direction, result.moved["Box"])
            assert result.peak_force_n <= 50.0 * 1.05
            assert result.stalled_s > 0.0  # the fingertip stalled instead of pushing harder


def test_the_same_box_moves_under_a_60_n_limit():
    scene, task = _heavy_box(55.0)
    with Verifier(scene, task, actions=ActionParams(force_n=60.0)) as verifier:
        for point, direction in _push_directions()[::3]:  # straight at each face
            result = verifier.trial("push", point, direction)
            assert result.moved["Box"][0] > 10.0, (direction, result.moved["Box"])
            assert 55.0 <= result.peak_force_n <= 60.0 * 1.05


def test_the_cup_is_refused_before_simulating_when_none_fits_on_a_6_mm_edge():
    plate = box("Plate", [-100, 0, -3], [100, 150, 3])  # 6 mm thick, standing on its edge
    scene, task = make([floor(), plate], static=("Floor",), target="Plate", expose=("bottom",))
    with Verifier(scene, task) as verifier:
        result = verifier.trial("pull", [0, 150, 0], [0, 1, 0])  # on the 6 mm top edge
        assert result.stage == "rejected" and result.steps == 0
        assert result.reason.startswith("the suction cup does not fit at (0, 150, 0): no cup (10, 20, 30, 40 mm)")
        assert result.peak_force_n == 0.0
        flat = verifier.trial("pull", [0, 75, 3], [0, 1, 0])  # on the broad face: the 40 mm cup fits
        assert flat.stage == "simulated" and flat.cup_mm == 40.0


def test_the_cup_holds_the_targets_orientation():
    slice_ = box("Slice", [0, 0, -60], [20, 120, 60])  # a bread slice standing on a board
    scene, task = make([floor(), slice_], static=("Floor",), target="Slice", expose=("bottom",))
    with Verifier(scene, task) as verifier:
        lift = verifier.actions.with_overrides(stroke_mm=90.0)  # 0.75 x 120 mm: more than the goal's 25 mm
        result = verifier.trial("pull", [20, 60, 0], [0, 1, 0], lift)  # cup on the broad side, lift
    assert result.held and result.cup_mm == 40.0 and not result.let_go, result.reason
    assert result.moved["Slice"][1] < 5.0  # no free swinging about the cup
    assert result.moved["Slice"][0] > 40.0


def test_an_overloaded_cup_lets_go_with_a_reason_and_the_trial_goes_on():
    scene, task = _heavy_box(98.1 * MU)  # 10 kg: 98 N to lift, a 40 mm cup holds 37.7 N
    with Verifier(scene, task) as verifier:
        result = verifier.trial("pull", [0, 100, 0], [0, 1, 0])
    assert not result.success and result.stage == "simulated"
    assert "the 40 mm suction cup let go after" in result.let_go and "pull-off" in result.let_go
    assert "holds 37.7 N" in result.let_go and result.let_go in result.reason
    assert result.peak_force_n <= 37.7 * 1.001  # the cup never carried more than it holds
    assert result.moved["Box"][0] < 2.0


def test_cup_limits_follow_vacuum_times_area_over_the_safety_factor():
    cups = ActionParams().cups()
    assert [c.diameter_mm for c in cups] == [40.0, 30.0, 20.0, 10.0]
    forty = cups[0]
    assert forty.hold_n == pytest.approx(60e3 * math.pi * 0.02**2 / 2.0)  # 37.7 N
    assert forty.shear_n == pytest.approx(0.5 * forty.hold_n)
    assert forty.peel_nm == pytest.approx(forty.hold_n * 0.02)
    utilisation, what = forty.load(forty.hold_n / 2, forty.shear_n / 2, 0.0, 0.0)
    assert utilisation == pytest.approx(1.0) and what.startswith("pull-off")
    assert CupLimits(10, 1, 1, 1, 1).load(0, 0, 2.0, 0)[0] == 2.0


def test_effectors_are_obstacles_of_the_exposure_check():
    scene, task = make([floor(), box("Box", [0, 0, -50], [100, 100, 50])], static=("Floor",), target="Box", expose=("left",))
    with World(scene, task) as world:
        check = CheckParams()
        assert exposed_fraction(world, "left", check) == 1.0
        blade = ("blade", actions.blade_vertices(0.12, 0.12, ActionParams()) - [[-0.06, 0.0015, 0.0]])
        uid = actions._make_body(world, blade, [-0.0018, 0.05, 0.0], [0.0, 0.0, 0.7071068, 0.7071068], ActionParams())
        try:  # a blade standing against the left face covers it
            assert exposed_fraction(world, "left", check, effectors=True) < 0.2
            assert exposed_fraction(world, "left", check) == 1.0
        finally:
            from sim._bullet import p

            p.removeBody(uid, physicsClientId=world.client)


def test_books_shelf_2_spatula_fails_with_the_blade_as_an_obstacle():
    from .conftest import SCENES, load_shipped

    scene, task = load_shipped(SCENES / "books-shelf-2.toml")
    with Verifier(scene, task) as verifier:
        result = verifier.trial("spatula", [20, 10, 245.75], [0, 0, -1])
    assert not result.success and result.exposed["bottom"] < 0.5


def test_nothing_may_fall_a_neighbour_not_in_still_that_tips_over_fails_the_trial():
    objects = [floor(), box("Wall", [-20, 0, -100], [0, 200, 100]), box("Box", [0, 0, -50], [100, 100, 50]),
               box("Plank", [100, 0, -30], [110, 200, 30])]  # fmt: skip
    scene, task = make(objects, static=("Floor", "Wall"), target="Box", expose=("left",))
    with Verifier(scene, task) as verifier:
        result = verifier.trial("pull", [50, 100, 0], [1, 0.1, 0])  # slide the box right, into the plank
    assert not result.success and "fell" in result.failures
    assert "Plank tipped over" in result.reason or "Plank fell" in result.reason
    assert result.exposed["left"] == 1.0  # the goal itself was reached


def test_lifted_and_held_succeeds_by_held_though_it_falls_back_when_released():
    scene, task = make([floor(), box("Box", [0, 0, -50], [100, 40, 50])], static=("Floor",), target="Box", expose=("bottom",))
    with Verifier(scene, task) as verifier:
        result = verifier.trial("pull", [50, 40, 0], [0, 1, 0])
    assert result.success and result.held and not result.released and result.decided_by == "held"
    assert result.reason.startswith("goal reached while held: bottom exposed 1.00")
    data = result.to_dict()
    assert data["held"] is True and data["released"] is False and data["peak_force_n"] > 0.0


def _measures(success, failures=()):
    return Measures(success, "goal reached: top exposed 1.00 >= 0.50" if success else "no face exposed: top 0.00 < 0.50",
                    {}, {}, {}, failures)  # fmt: skip


@pytest.mark.parametrize(
    "held, released, fell, decided",
    [(True, False, (), "held"), (False, True, (), "released"), (True, True, (), "held"), (False, False, (), ""),
     (True, True, ("Can fell",), "")],
)  # fmt: skip
def test_the_verdict_needs_the_goal_held_or_released_and_nothing_fallen(held, released, fell, decided):
    success, reason, decided_by, failures = verdict(
        _measures(held, () if held else ("exposed",)), _measures(released), fell, ""
    )
    assert decided_by == decided and success == bool(decided)
    if decided == "released":
        assert reason.startswith("goal reached after release")
    if fell:
        assert failures == ("fell",) and "Can fell" in reason


def test_world_frame_torques_and_forces_act_in_the_world_frame_on_a_turned_base():
    """The drives rely on it (pybullet once had the torque frames swapped for a base: bullet3 #1949)."""
    from sim._bullet import p

    client = p.connect(p.DIRECT)
    try:
        p.setGravity(0, 0, 0, physicsClientId=client)
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.1, 0.05, 0.02], physicsClientId=client)
        turned = p.getQuaternionFromEuler([0.0, math.pi / 2, 0.0])
        uid = p.createMultiBody(1.0, shape, baseOrientation=turned, physicsClientId=client)
        p.applyExternalTorque(uid, -1, [0.01, 0, 0], p.WORLD_FRAME, physicsClientId=client)
        p.stepSimulation(physicsClientId=client)
        omega = np.asarray(p.getBaseVelocity(uid, physicsClientId=client)[1])
        assert omega[0] > 0 and abs(omega[1]) + abs(omega[2]) < 1e-6 * abs(omega[0])
        p.resetBaseVelocity(uid, [0, 0, 0], [0, 0, 0], physicsClientId=client)
        p.applyExternalForce(uid, -1, [0, 1.0, 0], [0.1, 0, 0], p.WORLD_FRAME, physicsClientId=client)  # at a world point
        p.stepSimulation(physicsClientId=client)
        linear, angular = (np.asarray(v) for v in p.getBaseVelocity(uid, physicsClientId=client))
        assert linear[1] > 0 and angular[2] > 0  # r x F = x x y = +z
    finally:
        p.disconnect(physicsClientId=client)


def test_a_13_kg_crate_against_a_wall_is_not_freed_by_a_diagonal_50_n_action():
    """The issue's case: sliding it needs mu m g = 64 N; a per-axis 50 N limit used to free it diagonally."""
    extra = {"physics": {"objects": {"Crate": {"mass": 13.0}}}}
    objects = [floor(), box("Wall", [-20, 0, -200], [0, 300, 200]), box("Crate", [0, 0, -100], [200, 200, 100])]
    scene, task = make(objects, static=("Floor", "Wall"), target="Crate", expose=("left",), extra=extra)
    with Verifier(scene, task) as verifier:
        for op, point, vector in (("push", [200, 100, 0], [-1, 0, 0]), ("push", [100, 100, 100], [0.7071, 0, -0.7071]),
                                  ("pull", [100, 200, 0], [1, 0, 1]), ("pull", [200, 100, 0], [1, 0, 1])):  # fmt: skip
            result = verifier.trial(op, point, vector)
            assert not result.success and result.moved["Crate"][0] < 5.0, (op, vector, result.reason)
            assert result.peak_force_n <= 50.0 * 1.05


from hypothesis import HealthCheck, assume, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@pytest.fixture(scope="module")
def crate_verifier():
    extra = {"physics": {"objects": {"Crate": {"mass": 8.0}}}}
    objects = [floor(), box("Wall", [-20, 0, -200], [0, 300, 200]), box("Crate", [0, 0, -100], [200, 200, 100])]
    scene, task = make(objects, static=("Floor", "Wall"), target="Crate", expose=("left",), extra=extra)
    with Verifier(scene, task) as verifier:
        yield verifier


class _ForceProbe:
    """The largest drive force of a trial as pybullet received it, not as the drive recorded it: every
    force handed to ``applyExternalForce`` on the target (the cup pulls it) or on another body (the
    fingertip or blade, less its own weight, which the arm carries: ``effector_mass_kg`` g up). Used as
    ``sim.actions.p`` for one trial; everything else is real pybullet.

    (Not the contact force on the target: a blade under the crate passes the crate's weight to the floor,
    75.9 N under a 5 N drive, which is support, not drive.)"""

    def __init__(self, world, params: ActionParams):
        self.world, self.real, self.peak_n = world, actions.p, 0.0
        self.weight = params.effector_mass_kg * G * np.asarray(world.up)

    def __enter__(self):
        actions.p = self
        return self

    def __exit__(self, *exc):
        actions.p = self.real

    def __getattr__(self, name):
        return getattr(self.real, name)

    def applyExternalForce(self, uid, link, force, position, frame, physicsClientId):  # noqa: N802 (pybullet's name)
        drive = np.asarray(force) - (0.0 if uid == self.world.target.uid else self.weight)
        self.peak_n = max(self.peak_n, float(np.linalg.norm(drive)))
        return self.real.applyExternalForce(uid, link, force, position, frame, physicsClientId=physicsClientId)


@settings(max_examples=12, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    op=st.sampled_from(["push", "pull", "spatula"]),
    azimuth=st.floats(0.0, 2.0 * math.pi),
    elevation=st.floats(-0.3, 1.2),
    force=st.floats(5.0, 120.0),
)
def _peak_force_property(verifier, stages, op, azimuth, elevation, force):
    direction = np.array([math.cos(azimuth) * math.cos(elevation), math.sin(elevation), math.sin(azimuth) * math.cos(elevation)])
    if op == "pull":
        point = [100.0, 200.0, 0.0]  # the cup on the top face
    else:  # at the face the direction points into, mid height (spatula: at the floor)
        axis = 0 if abs(direction[0]) >= abs(direction[2]) else 2
        point = [100.0, 0.0 if op == "spatula" else 100.0, 0.0]
        point[axis] = (0.0 if axis == 0 else -100.0) if direction[axis] > 0 else (200.0 if axis == 0 else 100.0)
    params = ActionParams(force_n=force)
    with _ForceProbe(verifier.world, params) as probe:
        result = verifier.trial(op, point, direction, params)
    assume(result.stage == "simulated")  # a refused action drives nothing: it proves nothing either
    assert probe.peak_n <= force * 1.05, (op, force, probe.peak_n, result.reason)
    stages.append((result.stage, probe.peak_n / force))


def test_the_force_the_target_feels_never_exceeds_the_limit_by_more_than_5_percent(crate_verifier):
    """The property over 12 drawn actions that are simulated (a refused one drives nothing), the force as
    pybullet received it (not the drive's record); some of them drive at the limit."""
    stages = []
    _peak_force_property(crate_verifier, stages)
    assert len(stages) == 12 and all(stage == "simulated" for stage, _ in stages), stages
    assert max(ratio for _, ratio in stages) >= 0.95, stages  # the bound is met at the limit, not far below it


def test_breads_slice_pulled_by_its_top_edge_tilts_on_the_bellows():
    """A slice pulled up and out near its top edge turns about its foot; the cup's bellows follows it up to its
    range (21.8 degrees). The slice weighs its real 70 g (issue 21): the 20 mm cup holds it there, and let go
    in front of the bin's open side the slice falls (at 173 g, solid 600 kg/m^3, the lip carried the moment
    and the cup peeled off at 23.8 degrees; under a ball-joint pull the slice once "succeeded" turned 115
    degrees; under a rigid cup it let go at once)."""
    from .conftest import SCENES, load_shipped

    scene, task = load_shipped(SCENES / "bread.toml")
    with Verifier(scene, task) as verifier:
        # at the fraction rule's stroke (3/4 of the slice's extent): the goal's travel would stop short of this
        fraction = dataclasses.replace(verifier.actions, goal_margin_mm=None)
        edge = verifier.trial("pull", [20, 118, 140], [0, 1, 1], fraction)  # near the slice's top edge
        good = verifier.trial("pull", [20, 106, 140], [0, 0, 1], fraction)  # the shipped knowledge's pull
    assert not edge.success and edge.held and not edge.let_go and edge.failures == ("fell",)
    assert 21.8 <= edge.moved["Object.3"][1] < 30.0  # it followed the slice until its bellows bottomed out
    assert good.success and good.held and good.moved["Object.3"][1] < 5.0 and good.moved["Object.3"][0] > 50.0
