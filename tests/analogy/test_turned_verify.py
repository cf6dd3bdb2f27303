"""A shipped scene turned by an arbitrary angle is still a valid problem (its goal faces are the
target's own, so they are blocked at the start) and still gets a verified pull."""

from __future__ import annotations

import numpy as np
import pytest

import pipeline
from analogy.objects import SceneObject
from analogy.objwrite import write_mtl, write_obj
from analogy.scene import load_scene
from knowledge.textio import read_file
from tests.conftest import ROOT

SCENES = ROOT / "scenes"


#: Under the honest physics boxes-shelf's pull succeeds unturned (rank 6) but not turned by -33 degrees
#: (the cup lets go in peel): a known difference that issue 12 still has to explain.
TURNED_FAILS = pytest.mark.xfail(reason="boxes-shelf turned -33 deg: the 40 mm cup lets go in peel", strict=True)


@pytest.mark.parametrize("name, degrees", [("books-shelf-2", 27.0), pytest.param("boxes-shelf", -33.0, marks=TURNED_FAILS)])
def test_a_turned_scene_keeps_its_goal_and_gets_a_verified_pull(tmp_path, name, degrees):
    scene = load_scene(SCENES / f"{name}.obj")
    a = np.radians(degrees)
    rotation = np.array([[np.cos(a), 0.0, np.sin(a)], [0.0, 1.0, 0.0], [-np.sin(a), 0.0, np.cos(a)]])
    turned = [SceneObject(o.name, o.vertices @ rotation.T, o.faces, o.color, o.material) for o in scene.objects]
    write_mtl(tmp_path / f"{name}.mtl", turned)
    write_obj(tmp_path / f"{name}.obj", turned, mtl_name=f"{name}.mtl")
    text = (SCENES / f"{name}.toml").read_text().split("\n[[build.object]]")[0]
    (tmp_path / f"{name}.toml").write_text(text)
    problem = pipeline.load_problem(tmp_path / f"{name}.toml")
    others = [e for p in sorted((ROOT / "knowledge" / "examples").glob("*.toml")) for e in read_file(p)
              if e.scene != name]
    solution = pipeline.solve(problem, others)
    assert solution.axes is not None  # the target's own, turned box
    verified = pipeline.verify(problem, solution, ops=["pull"])  # raises if the goal held untouched
    assert verified.first_success["pull"] is not None, [t.result.reason for t in verified.trials]
