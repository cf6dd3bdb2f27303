"""sim.params: defaults, the task file's [physics] / [actions] / [check] tables, overrides."""

from __future__ import annotations

from pathlib import Path

import pytest

from analogy.errors import TaskFileError, BadValueError
from analogy.task import Task
from sim.params import ActionParams, CheckParams, ObjectPhysics, PhysicsParams


def _task(**extra) -> Task:
    return Task(path=Path("scene.toml"), scene_file=Path("scene.obj"), extra=extra)


def test_defaults_are_documented_values():
    physics, actions, check = PhysicsParams(), ActionParams(), CheckParams()
    assert (physics.density, physics.friction, physics.time_step_s) == (600.0, 0.5, 1.0 / 240.0)
    assert (actions.stroke_mm, actions.stroke_fraction, actions.force_n, actions.fingertip_radius_mm) == (None, 0.5, 50.0, 5.0)
    assert (check.fraction, check.clearance_mm, check.still_mm, check.still_deg) == (0.5, 10.0, 10.0, 10.0)
    assert (check.fall_drop_mm, check.fall_height_fraction, check.fall_scene_fraction, check.fall_tilt_deg) == (20.0, 0.25, 0.05, 45.0)
    assert (actions.cup_diameters_mm, actions.vacuum_kpa, actions.cup_safety_factor, actions.cup_shear_mu) == (
        (10.0, 20.0, 30.0, 40.0), 60.0, 2.0, 0.5)
    assert (actions.speed_mm_s, actions.accel_mm_s2, actions.arm_stiffness_n_m) == (250.0, 1200.0, 3000.0)
    for params in (physics, actions, check):
        assert params.validate() is None


def test_from_task_reads_every_table_and_object_overrides():
    task = _task(
        physics={"density": 300, "friction": 0.4, "objects": {"Object.3": {"density": 100.0, "friction": 0.2}}},
        actions={"stroke_mm": 60, "force_n": 30},
        check={"clearance_mm": 15, "grid": 4},
    )
    physics = PhysicsParams.from_task(task)
    assert physics.density == 300.0 and physics.friction == 0.4
    assert physics.object("Object.3") == ObjectPhysics(density=100.0, friction=0.2)
    assert physics.object("Object.9") == ObjectPhysics()
    actions = ActionParams.from_task(task)
    assert actions.stroke_mm == 60.0 and actions.force_n == 30.0
    check = CheckParams.from_task(task)
    assert check.clearance_mm == 15.0 and check.grid == 4 and isinstance(check.grid, int)


def test_action_and_check_keys_may_live_in_physics_but_the_specific_table_wins():
    task = _task(physics={"force_n": 20, "fraction": 0.7}, actions={"force_n": 40})
    assert ActionParams.from_task(task).force_n == 40.0
    assert CheckParams.from_task(task).fraction == 0.7
    assert PhysicsParams.from_task(task).density == 600.0


def test_a_task_without_tables_gives_the_defaults():
    task = _task()
    assert PhysicsParams.from_task(task) == PhysicsParams()
    assert ActionParams.from_task(task) == ActionParams()
    assert CheckParams.from_task(task) == CheckParams()


@pytest.mark.parametrize(
    "extra, match",
    [
        ({"physics": {"densty": 3}}, "unknown key 'densty'"),
        ({"actions": {"stroke": 3}}, "unknown key 'stroke'"),
        ({"physics": {"density": -1}}, "density must be > 0"),
        ({"physics": {"density": "heavy"}}, "density must be a number"),
        ({"physics": {"objects": {"A": {"colour": 1}}}}, "unknown key 'colour'"),
        ({"physics": {"objects": {"A": {"mass": 0}}}}, "mass must be > 0"),
        ({"check": {"fraction": 1.5}}, r"fraction must be in \(0, 1\]"),
        ({"check": {"grid": 2.5}}, "grid must be a whole number"),
        ({"actions": {"stroke_min_mm": 50, "stroke_max_mm": 10}}, "stroke_min_mm"),
        ({"physics": {"static_shape": "hull"}}, "static_shape must be one of"),
        ({"physics": 3}, r"\[physics\] must be a table"),
    ],
)
def test_bad_task_tables_raise_task_file_errors_naming_the_key(extra, match):
    task = _task(**extra)
    with pytest.raises(TaskFileError, match=match) as info:
        PhysicsParams.from_task(task)
        ActionParams.from_task(task)
        CheckParams.from_task(task)
    assert "scene.toml" in str(info.value)


def test_overrides_replace_fields_ignore_none_and_reject_bad_values():
    params = ActionParams.from_task(_task(actions={"force_n": 30}), stroke_mm=40, force_n=None)
    assert params.stroke_mm == 40.0 and params.force_n == 30.0
    assert params.with_overrides(speed_mm_s=100).speed_mm_s == 100.0
    with pytest.raises(BadValueError, match="no parameter 'speed'"):
        params.with_overrides(speed=100)
    with pytest.raises(BadValueError, match=r"force_n must be in \(0, 1000\] N"):
        params.with_overrides(force_n=0)
    with pytest.raises(BadValueError, match="must be a number"):
        CheckParams().with_overrides(fraction="half")


def test_stroke_is_a_fraction_of_the_extent_clamped():
    params = ActionParams()
    assert params.stroke_for(150.0) == 75.0
    assert params.stroke_for(150.0, "spatula") == 75.0
    assert params.stroke_for(150.0, "pull") == 112.5
    assert params.stroke_for(10.0) == params.stroke_min_mm
    assert params.stroke_for(1000.0) == params.stroke_max_mm
    assert params.with_overrides(stroke_mm=33).stroke_for(1000.0) == 33.0


def test_a_pull_stops_at_the_goals_travel_and_a_push_goes_at_least_its_fraction():
    """Where the goal's travel is known: a pull's stroke is it plus the 10 mm margin (the cup carries the target
    along), a push's the longer of that and half the extent (a fingertip only presses), both clamped."""
    params = ActionParams()
    assert params.stroke_for(150.0, "pull", goal_mm=20.0) == 30.0  # not 0.75 x 150 = 112.5
    assert params.stroke_for(150.0, "push", goal_mm=20.0) == 75.0  # half the extent is longer
    assert params.stroke_for(150.0, "push", goal_mm=70.0) == 80.0
    assert params.stroke_for(150.0, "pull", goal_mm=5.0) == params.stroke_min_mm
    assert params.stroke_for(150.0, "pull", goal_mm=145.0) == params.stroke_max_mm
    assert ActionParams(goal_margin_mm=None).stroke_for(150.0, "pull", goal_mm=20.0) == 112.5
    assert params.with_overrides(stroke_mm=33).stroke_for(150.0, "pull", goal_mm=20.0) == 33.0


def test_cup_diameters_are_a_list_from_the_task_file_and_checked():
    assert ActionParams.from_task(_task(actions={"cup_diameters_mm": [15, 25]})).cup_diameters_mm == (15.0, 25.0)
    with pytest.raises(TaskFileError, match="cup_diameters_mm must be a list of numbers"):
        ActionParams.from_task(_task(actions={"cup_diameters_mm": ["big"]}))
    with pytest.raises(TaskFileError, match=r"cup_diameters_mm must be in \(0, 500\] mm"):
        ActionParams.from_task(_task(actions={"cup_diameters_mm": [10, -5]}))
    with pytest.raises(BadValueError, match="vacuum_kpa must be in"):
        ActionParams().with_overrides(vacuum_kpa=200.0)


# -- issue 23: bounds on the work and on physical values --------------------------------------------


@pytest.mark.parametrize("physics, match", [
    ({"time_step_s": 1e-9}, r"time_step_s must be in \[0.0001, 0.02\] s, got 1e-09"),
    ({"settle_s": 60, "settle_max_s": 60, "time_step_s": 1e-4},  # inside every per-value limit: 600,000 steps
     "settling would take up to 600,000 steps .* more than the 14,400 a world build may take"),
    ({"solver_iterations": 10**9}, "solver_iterations must be 1 to 1000, got 1000000000"),
    ({"friction": 1e300}, "friction must be at most 10"),
    ({"density": 1e300}, "density must be at most 22600 kg/m.3 .osmium"),
    ({"restitution": 2}, "restitution must be at most 1 .above 1 a bounce gains energy"),
    ({"objects": {"A": {"mass": 1e300}}}, r"objects.'A'.mass must be at most 1e\+06 kg"),
    ({"objects": {"A": {"spinning_friction": 5}}}, r"objects.'A'.spinning_friction must be at most 1 m"),
])
def test_values_that_ask_unbounded_work_or_nothing_real_are_refused_naming_the_key(physics, match):
    with pytest.raises(TaskFileError, match=match) as info:
        PhysicsParams.from_task(_task(physics=physics))
    assert str(info.value).startswith("scene.toml: [physics] ")


def test_the_step_bounds_are_the_documented_limits_at_the_default_step():
    from sim.params import MAX_SETTLE_STEPS, MAX_TRIAL_STEPS, MAX_MOTION_S, ACTION_RANGES

    default = PhysicsParams().time_step_s
    assert MAX_SETTLE_STEPS == round(60.0 / default)  # settle_s and settle_max_s at most 60 s
    longest_waits = sum(ACTION_RANGES[name][1] for name in ("stall_s", "hold_s", "release_s"))
    assert MAX_TRIAL_STEPS == round((MAX_MOTION_S + longest_waits) / default)
    assert PhysicsParams(settle_s=60.0, settle_max_s=60.0).validate() is None  # the documented extreme is accepted
    assert PhysicsParams(time_step_s=2e-4, settle_max_s=2.0).validate() is None  # a finer step with a shorter settle


def test_trial_steps_bound_the_longest_trial_and_refuse_too_many():
    from sim.params import MAX_TRIAL_STEPS, require_trial_steps, trial_steps

    actions = ActionParams()
    physics = PhysicsParams()
    seconds = ((actions.gap_mm + actions.stroke_max_mm + actions.lift_mm) / actions.speed_mm_s
               + 4 * actions.speed_mm_s / actions.accel_mm_s2 + actions.stall_s + actions.hold_s + actions.release_s)
    assert trial_steps(physics, actions) == pytest.approx(seconds / physics.time_step_s, abs=1)
    require_trial_steps(physics, actions, _task())  # the defaults: a few hundred steps
    fine = PhysicsParams(time_step_s=1.1e-4, settle_max_s=1.5)
    assert trial_steps(fine, actions) > MAX_TRIAL_STEPS
    with pytest.raises(TaskFileError, match=r"scene.toml: \[physics\] and \[actions\]: a trial could take up to 23,376"):
        require_trial_steps(fine, actions, _task())
