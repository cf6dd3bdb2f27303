"""Every example of the shipped knowledge base passes its own scene's physics check."""

from __future__ import annotations

from pathlib import Path

import pytest

from analogy.scene import load_scene
from analogy.task import load_task
from analogy.transfer import closest_surface_points
from knowledge.textio import loads
from sim import Verifier
from tests.conftest import ROOT, SCENES

EXAMPLES = sorted((ROOT / "knowledge" / "examples").glob("*.toml"))


def test_every_shipped_scene_is_taught():
    taught = {loads(p.read_text(), p)[0].scene for p in EXAMPLES}
    assert taught == {p.stem for p in SCENES.glob("*.toml")}


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_shipped_example_succeeds_on_its_own_scene(path: Path):
    (example,) = loads(path.read_text(), path)
    task = load_task(SCENES / f"{example.scene}.toml")
    scene = load_scene(task.scene_file, task.unit, task.up)
    assert scene.sha256 == example.scene_sha256, "the scene changed since it was taught: teach it again"
    target = scene.object(example.target)
    taught = {op: o for op, o in example.operations.items() if o is not None}
    assert taught, "an example with no operation teaches nothing"
    with Verifier(scene, task) as verifier:
        for op, o in taught.items():
            point = closest_surface_points(o.point[None], target.vertices, target.faces)[0]
            result = verifier.trial(op, point, o.vector)
            assert result.success, f"{example.scene} {op}: {result.reason}"
