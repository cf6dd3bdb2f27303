"""sim.world's physics-based scene refinement of reconstructed objects (SceneObject.noise set):
shallow overlaps taken apart, small gaps closed, drift allowed within the scan's noise; what
really floats or overlaps is still refused with its name."""

from __future__ import annotations

import dataclasses

import pytest

from sim import PhysicsParams, UnstableSceneError, World

from .conftest import box, floor, make


def _scanned(obj, noise_mm=1.0):
    """``obj`` as if reconstructed from a scan whose noise was ``noise_mm`` (one standard deviation)."""
    return dataclasses.replace(obj, noise=noise_mm)


def test_a_scan_s_shallow_overlap_and_gap_are_refined_and_accepted():
    # A 1.2 mm into B (under 3 sigma), C 1.5 mm above the floor (under 3 sigma): noise, not a scene that moves
    a, b = box("A", [0, 0, 0], [50, 80, 50]), box("B", [48.8, 0, 0], [98.8, 80, 50])
    c = box("C", [200, 1.5, 0], [250, 51.5, 50])
    modelled = make([floor(), a, b, c], static=("Floor",))
    with pytest.raises(UnstableSceneError):  # as modelled meshes, exactly the same shapes are refused
        World(*modelled)
    scene, task = make([floor(), _scanned(a), _scanned(b), _scanned(c)], static=("Floor",))
    with World(scene, task) as world:
        assert world.refined["C"] == pytest.approx(1.5, abs=0.05)  # set down onto the floor
        assert world.refined["A"] == pytest.approx(0.6, abs=0.1) and world.refined["B"] == pytest.approx(0.6, abs=0.1)
        assert all(mm <= 3.0 and deg < 0.5 for mm, deg in world.drift.values())
        assert world.penetration(world.body("A").uid, world.body("B").uid) < 1e-4


def test_a_scan_whose_objects_really_float_or_overlap_is_still_refused_with_the_names():
    objects = [floor(), _scanned(box("Floater", [0, 5, 0], [50, 55, 50])), _scanned(box("Rest", [100, 0, 0], [150, 50, 50]))]
    with pytest.raises(UnstableSceneError, match=r"Floater moved 5\.0.*3 x its scan's noise 1\.00 mm") as info:
        World(*make(objects, static=("Floor",)))
    assert set(info.value.moved) == {"Floater"}
    deep = [floor(), _scanned(box("A", [0, 0, 0], [50, 50, 50])), _scanned(box("B", [40, 0, 0], [90, 50, 50]))]
    with pytest.raises(UnstableSceneError) as info:  # 10 mm deep: no scan noise of 1 mm does that
        World(*make(deep, static=("Floor",)))
    assert set(info.value.moved) == {"A", "B"}


def test_the_refinement_bound_scales_with_the_measured_noise_and_the_parameter():
    objects = [floor(), _scanned(box("C", [0, 1.5, 0], [50, 51.5, 50]), noise_mm=0.25)]  # 6 sigma up: it falls
    with pytest.raises(UnstableSceneError, match="C moved 1.5"):
        World(*make(objects, static=("Floor",)))
    scene, task = make(objects, static=("Floor",))
    with World(scene, task, PhysicsParams(refine_sigmas=8.0)) as world:
        assert world.refined["C"] == pytest.approx(1.5, abs=0.05)
    with pytest.raises(Exception, match="refine_sigmas must be > 0"):
        PhysicsParams(refine_sigmas=0.0).with_overrides(density=600.0)
