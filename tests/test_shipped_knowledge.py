"""The shipped knowledge base's examples on their own scenes' physics check: each taught operation
passes, except those listed in FAILS, which fail under the honest physics (issue 8) with the real
masses of the shipped scenes (issue 21) and say so in their knowledge/teach/*.answers file."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from analogy.scene import load_scene
from analogy.task import load_task
from analogy.transfer import closest_surface_points
from knowledge.textio import loads
from sim import Verifier
from tests.conftest import ROOT, SCENES

EXAMPLES = sorted((ROOT / "knowledge" / "examples").glob("*.toml"))
ANSWERS = ROOT / "knowledge" / "teach"

#: Taught operations that fail on their own scene under the honest physics: a simulated sweep
#: found no replacement, so the original's answer is kept and its answers file says why.
FAILS = {
    ("books-shelf-2", "spatula"): "the blade on the bottom face covers it: 0.25 exposed",
    # statics: sliding the 13.2 kg box (a half-packed 600 mm cube) on the floor (friction 0.5) takes a horizontal
    # 0.5 x 13.2 x 9.81 = 65 N; a 50 N force tilted up by t gives 50 cos t + 0.5 x 50 sin t <= 55.9 N of it, so the
    # 50 N drive cannot slide it; tipping it about a bottom edge away from its walls takes 129.5 N x 0.3 m / 0.849 m
    # = 45.7 N of pull at the best lever (the top's far edge), over the 40 mm cup's 37.7 N, and a push would tip it
    # into a wall; turning it on the floor sim.statics does not rule out, and no trial found a way (it passed as
    # 4.3 kg, a density chosen for it)
    ("box-corner", "pull"): "13.2 kg: 65 N of floor friction over the 50 N drive; the 40 mm cup lets go",
    ("box-corner-2", "push"): "the fingertip stalls at 50 N: 0.00 exposed",
    ("boxes-shelf", "push"): "the 0.28 kg box slides along the back boxes without turning: 0.25 exposed",
    ("boxes-shelf-2", "spatula"): "the 0.90 kg box rides the blade's whole stroke: 3 of 8 ray columns clear, 0.38",
    ("pizza-boxes-freezer", "push"): "the fingertip stalls at 50 N: 0.25 exposed",
    ("pizza-boxes-freezer-2", "spatula"): "the blade stalls at 50 N at the joint under the top box",
}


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
            assert result.peak_force_n <= verifier.actions.force_n * 1.05
            if (example.scene, op) in FAILS:
                assert not result.success, f"{example.scene} {op} passes now: take it off FAILS and its answers file's note"
                text = (ANSWERS / f"{example.scene}.answers").read_text()
                section = re.split(r"^# (?:push|pull|spatula|save)$", text.split(f"# {op}\n", 1)[1], flags=re.M)[0]
                assert "honest physics: FAILS on its own scene" in section
            else:
                assert result.success, f"{example.scene} {op}: {result.reason}"
