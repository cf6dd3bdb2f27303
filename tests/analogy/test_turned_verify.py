"""A shipped scene turned by an arbitrary angle is still a valid problem (its goal faces are the
target's own, so they are blocked at the start) and still gets a verified pull, with the stroke of
the unturned scene."""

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


def _turned_problem(tmp_path, name, degrees):
    scene = load_scene(SCENES / f"{name}.obj")
    a = np.radians(degrees)
    rotation = np.array([[np.cos(a), 0.0, np.sin(a)], [0.0, 1.0, 0.0], [-np.sin(a), 0.0, np.cos(a)]])
    turned = [SceneObject(o.name, o.vertices @ rotation.T, o.faces, o.color, o.material) for o in scene.objects]
    write_mtl(tmp_path / f"{name}.mtl", turned)
    write_obj(tmp_path / f"{name}.obj", turned, mtl_name=f"{name}.mtl")
    text = (SCENES / f"{name}.toml").read_text().split("\n[[build.object]]")[0]
    (tmp_path / f"{name}.toml").write_text(text)
    return pipeline.load_problem(tmp_path / f"{name}.toml"), rotation


#: boxes-shelf turned -33 degrees lost its pull (rank 6, the 40 mm cup let go in peel and the box fell off
#: the shelf) because the stroke was measured on the target's axis-aligned box: 150 mm instead of 52.5.
@pytest.mark.parametrize("name, degrees", [("books-shelf-2", 27.0), ("boxes-shelf", -33.0)])
def test_a_turned_scene_keeps_its_goal_and_gets_a_verified_pull(tmp_path, name, degrees):
    problem, _ = _turned_problem(tmp_path, name, degrees)
    others = [e for p in sorted((ROOT / "knowledge" / "examples").glob("*.toml")) for e in read_file(p)
              if e.scene != name]
    solution = pipeline.solve(problem, others)
    assert solution.axes is not None  # the target's own, turned box
    verified = pipeline.verify(problem, solution, ops=["pull"])  # raises if the goal held untouched
    assert verified.first_success["pull"] is not None, [t.result.reason for t in verified.trials]


@pytest.mark.parametrize("degrees", [-33.0, 12.5, 40.0])
def test_a_turned_target_gets_the_stroke_and_blade_of_the_unturned_one(tmp_path, degrees):
    from sim import ActionParams, World
    from sim.actions import plan

    plans = []
    for angle in (0.0, degrees):
        folder = tmp_path / f"a{angle}"
        folder.mkdir()
        problem, rotation = _turned_problem(folder, "boxes-shelf", angle)
        with World(problem.scene, problem.task) as world:
            params = ActionParams.from_task(problem.task)
            for op, point, vector in (("pull", [-40, 50, 190], [0, 0, 1]), ("spatula", [-40, 10, 190], [0, 0, -1])):
                planned = plan(world, op, rotation @ np.array(point, float), rotation @ np.array(vector, float), params)
                assert not isinstance(planned, str), planned
                plans.append((op, planned.stroke_mm, planned.shape))
    for (op, stroke, shape), (op_t, stroke_t, shape_t) in zip(plans[:2], plans[2:]):
        assert op == op_t and stroke == pytest.approx(stroke_t, abs=1e-4)  # the OBJ's 6 digits, no more
        assert shape[0] == shape_t[0] and np.allclose(np.asarray(shape[1]), np.asarray(shape_t[1]), atol=1e-6)


def test_what_still_differs_when_turned_is_bullet_s_friction_pyramid():
    """Under the Dantzig solver Bullet clamps friction along two directions fixed to the world's axes
    (bullet3 issues #2590, PR #4539): a box sliding 33 degrees off them meets friction 0.69 instead of
    0.5, so the turned boxes-shelf pull needs 24.7 N where the unturned one needs 18.0 N (it holds)."""
    import pybullet as pb

    from sim._bullet import quiet

    def sliding_friction(degrees):
        c = pb.connect(pb.DIRECT)
        try:
            pb.setGravity(0, -9.81, 0, physicsClientId=c)
            with quiet():
                pb.setPhysicsEngineParameter(fixedTimeStep=1 / 240, numSolverIterations=70, globalCFM=1e-6,
                                             constraintSolverType=pb.CONSTRAINT_SOLVER_LCP_DANTZIG, physicsClientId=c)
            floor = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[1, 0.01, 1], physicsClientId=c)
            pb.createMultiBody(0, floor, basePosition=[0, -0.01, 0], physicsClientId=c)
            a = np.radians(degrees)
            cube = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[0.05] * 3, physicsClientId=c)
            body = pb.createMultiBody(1.0, cube, basePosition=[0, 0.05, 0], physicsClientId=c,
                                      baseOrientation=pb.getQuaternionFromEuler([0, -a, 0]))
            for uid in (0, body):
                pb.changeDynamics(uid, -1, lateralFriction=np.sqrt(0.5), physicsClientId=c)
            for _ in range(60):
                pb.stepSimulation(physicsClientId=c)
            along = np.array([np.sin(a), 0.0, np.cos(a)])
            pb.resetBaseVelocity(body, (0.5 * along).tolist(), [0, 0, 0], physicsClientId=c)
            for _ in range(12):
                pb.stepSimulation(physicsClientId=c)
            v = np.asarray(pb.getBaseVelocity(body, physicsClientId=c)[0]) @ along
            return (0.5 - v) / (12 / 240) / 9.81
        finally:
            pb.disconnect(c)

    assert sliding_friction(0.0) == pytest.approx(0.5, abs=0.02)
    assert sliding_friction(33.0) == pytest.approx(0.5 * (np.cos(np.radians(33)) + np.sin(np.radians(33))), abs=0.03)
