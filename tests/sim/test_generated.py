"""Generated scenes are at rest when simulated and their goals do not already hold."""

from __future__ import annotations

import pytest

from analogy.generate import FAMILIES, generate
from analogy.scene import load_scene
from analogy.task import load_task
from sim import Verifier


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    # Two of each family (scene i is FAMILIES[i % 6]); seed chosen arbitrarily, fixed.
    return generate("all", 2 * len(FAMILIES), 2026, tmp_path_factory.mktemp("generated"))


def test_every_family_is_covered(generated):
    families = {load_task(p).extra["meta"]["family"] for p in generated}
    assert families == set(FAMILIES)


@pytest.mark.parametrize("index", range(2 * len(FAMILIES)))
def test_generated_scene_settles_and_its_goal_does_not_hold_yet(generated, index):
    task = load_task(generated[index])
    scene = load_scene(task.scene_file, task.unit, task.up)
    # Verifier builds the world strictly (UnstableSceneError beyond 0.5 mm / 0.5 deg
    # while settling) and raises GoalAlreadyMetError if the untouched scene meets the goal.
    with Verifier(scene, task) as verifier:
        assert not verifier.baseline.success
        assert max(mm for mm, _deg in verifier.world.drift.values()) < 0.5
