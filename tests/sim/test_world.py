"""sim.world: building, masses, poses in the file's frame, settling, unstable scenes, reset."""

from __future__ import annotations

import numpy as np
import pytest

import dataclasses

from analogy.errors import BadValueError, SceneFileError
from sim import ObjectPhysics, PhysicsParams, UnstableSceneError, World, geometry
from sim._bullet import p

from .conftest import box, cylinder, floor, l_prism, make


def test_bodies_masses_and_static_objects(wall_box):
    scene, task = wall_box
    with World(scene, task) as world:
        assert [b.name for b in world.bodies] == ["Floor", "Wall", "Box"]
        assert world.body("Floor").static and world.body("Floor").mass == 0.0
        # 100 mm cube, density 600 kg/m^3
        assert world.body("Box").mass == pytest.approx(0.6)
        assert world.target.name == "Box"
        assert world.scale == 0.001
        np.testing.assert_array_equal(world.up, [0.0, 1.0, 0.0])


def test_per_object_density_and_mass_overrides(wall_box):
    scene, task = wall_box
    physics = PhysicsParams(objects=(("Box", ObjectPhysics(density=100.0)),))
    with World(scene, task, physics) as world:
        assert world.body("Box").mass == pytest.approx(0.1)
    task2 = dataclasses.replace(task, extra={"physics": {"objects": {"Box": {"mass": 2.5}}}})
    with World(scene, task2) as world:
        assert world.body("Box").mass == pytest.approx(2.5)


def test_settled_scene_stays_put_and_poses_are_identity(wall_box):
    scene, task = wall_box
    with World(scene, task) as world:
        for name, (mm, deg) in world.drift.items():
            assert mm < 0.1 and deg < 0.1, name
        rotation, t = world.pose(world.body("Box"))
        np.testing.assert_allclose(rotation, np.eye(3), atol=1e-3)
        np.testing.assert_allclose(t, 0.0, atol=0.1)
        assert world.pose(world.body("Wall"))[1].tolist() == [0.0, 0.0, 0.0]


def test_pose_is_the_motion_of_the_file_vertices():
    """Teleport a rotated, off-centre body and read back v' = R v + t in scene units."""
    objects = [floor(), box("Block", [50, 0, 20], [130, 40, 60])]
    scene, task = make(objects, static=("Floor",))
    with World(scene, task) as world:
        body = world.body("Block")
        angle = np.radians(30.0)
        rotation = np.array([[np.cos(angle), 0, np.sin(angle)], [0, 1, 0], [-np.sin(angle), 0, np.cos(angle)]])
        t = np.array([5.0, 200.0, -7.0])  # scene units (mm)
        com = rotation @ body.com + t * world.scale
        p.resetBasePositionAndOrientation(
            body.uid, com.tolist(), geometry.quaternion_from_matrix(rotation @ body.axes).tolist(), physicsClientId=world.client
        )
        got_r, got_t = world.pose(body)
        np.testing.assert_allclose(got_r, rotation, atol=1e-9)
        np.testing.assert_allclose(got_t, t, atol=1e-6)
        # and the body's surface is where the moved file box is: rays from outside along its
        # own axes through its centre hit it at its half sizes (40, 20, 20 mm)
        centre = (rotation @ body.center + t) * world.scale
        for axis, half in zip(rotation.T, (40.0, 20.0, 20.0)):
            start = centre + axis * 0.2
            hit = p.rayTest(start.tolist(), centre.tolist(), physicsClientId=world.client)[0]
            assert hit[0] == body.uid
            assert np.linalg.norm(np.asarray(hit[3]) - centre) * 1e3 == pytest.approx(half, abs=0.01)


def test_touching_objects_stay_touching_within_the_settle_tolerance():
    """The collision-margin fix: a stack of touching boxes does not float apart."""
    objects = [floor()] + [box(f"B{i}", [0, 40 * i, 0], [60, 40 * (i + 1), 60]) for i in range(4)]
    objects += [box("Side", [60, 0, 0], [100, 160, 60])]
    scene, task = make(objects, static=("Floor",))
    with World(scene, task) as world:
        for name, (mm, deg) in world.drift.items():
            # a pile gives by the solver's penetration per layer (B3, four layers up: 0.35 mm)
            assert mm < 0.1 * world.rest[name].depth and deg < 0.3, (name, mm, deg)
        assert [world.rest[f"B{i}"].depth for i in range(4)] == [1, 2, 3, 4] and world.rest["Side"].depth == 1


def test_bullet_margin_lifts_an_unshrunk_book_and_the_world_does_not():
    """The problem the hull shrink solves, measured: pybullet's 1 mm default margin lifts a book ~2 mm."""
    client = p.connect(p.DIRECT)
    try:
        p.setGravity(0, -9.81, 0, physicsClientId=client)
        slab = box("Floor", [-0.3, -0.02, -0.3], [0.3, 0.0, 0.3])
        book = box("Book", [-0.02, -0.09, -0.075], [0.02, 0.09, 0.075])  # centred: its origin is its centre
        shapes = [p.createCollisionShape(p.GEOM_MESH, vertices=o.vertices.tolist(), physicsClientId=client) for o in (slab, book)]
        p.createMultiBody(0.0, shapes[0], physicsClientId=client)
        uid = p.createMultiBody(0.65, shapes[1], basePosition=[0, 0.09, 0], physicsClientId=client)
        for _ in range(240):
            p.stepSimulation(physicsClientId=client)
        lift_mm = (p.getBasePositionAndOrientation(uid, physicsClientId=client)[0][1] - 0.09) * 1e3
    finally:
        p.disconnect(physicsClientId=client)
    assert 1.5 < lift_mm < 2.5
    scene, task = make([floor(), box("Book", [0, 0, 0], [40, 180, 150])], static=("Floor",))
    for margin in (0.1, 1.0):  # shrunk hulls: the margin no longer lifts anything
        with World(scene, task, PhysicsParams(margin_mm=margin)) as world:
            assert world.drift["Book"][0] < 0.1


def test_floating_object_is_reported_unstable_with_its_name():
    objects = [floor(), box("Floater", [0, 5, 0], [50, 55, 50]), box("Rest", [100, 0, 0], [150, 50, 50])]
    scene, task = make(objects, static=("Floor",))
    with pytest.raises(UnstableSceneError, match="Floater moved 5.0") as info:
        World(scene, task)
    assert set(info.value.moved) == {"Floater"}
    assert "tiny.obj" in str(info.value)


def test_overlapping_objects_are_reported_unstable_with_their_names():
    objects = [floor(), box("A", [0, 0, 0], [50, 50, 50]), box("B", [45, 0, 0], [95, 50, 50]), box("C", [200, 0, 0], [250, 50, 50])]
    scene, task = make(objects, static=("Floor",))
    with pytest.raises(UnstableSceneError) as info:
        World(scene, task)
    assert set(info.value.moved) == {"A", "B"}


def test_not_strict_keeps_an_unstable_world_and_reports_drift():
    scene, task = make([floor(), box("Floater", [0, 5, 0], [50, 55, 50])], static=("Floor",))
    with World(scene, task, strict=False) as world:
        mm, _ = world.drift["Floater"]
        assert mm == pytest.approx(5.0, abs=0.3)


def test_z_up_scene_in_centimetres_falls_along_z():
    objects = [box("Floor", [-30, -30, -2], [30, 30, 0]), box("Cube", [0, 0, 1], [10, 10, 11])]  # 1 cm above the floor
    scene, task = make(objects, static=("Floor",), unit="cm", up="z")
    with World(scene, task, strict=False) as world:
        np.testing.assert_array_equal(world.up, [0.0, 0.0, 1.0])
        rotation, t = world.pose(world.body("Cube"))
        np.testing.assert_allclose(t, [0.0, 0.0, -1.0], atol=0.02)  # scene units: cm
        assert world.body("Cube").mass == pytest.approx(0.6)  # 10 cm cube, 1 litre


def test_concave_dynamic_object_is_decomposed_and_holds_a_box_in_its_notch():
    """A box resting inside an L's notch would be pushed out if the L were its convex hull."""
    objects = [floor(), l_prism("L", 0.0), box("Small", [40, 20, 10], [70, 50, 40])]
    scene, task = make(objects, static=("Floor",))
    with World(scene, task) as world:
        assert world.body("L").parts > 1
        assert world.drift["Small"][0] < 0.5


def test_reset_restores_the_settled_state_exactly(wall_box):
    scene, task = wall_box
    with World(scene, task) as world:
        body = world.body("Box")
        before = p.getBasePositionAndOrientation(body.uid, physicsClientId=world.client)
        p.resetBaseVelocity(body.uid, [0.5, 0, 0], [0, 0, 0], physicsClientId=world.client)
        world.step(50)
        assert p.getBasePositionAndOrientation(body.uid, physicsClientId=world.client) != before
        world.reset()
        assert p.getBasePositionAndOrientation(body.uid, physicsClientId=world.client) == before


def test_two_builds_settle_identically(three_books):
    scene, task = three_books
    with World(scene, task) as a, World(scene, task) as b:
        assert a.drift == b.drift
        assert a.client != b.client


def test_unknown_static_name_is_a_task_error(wall_box):
    from analogy.errors import TaskFileError

    scene, task = wall_box
    bad = dataclasses.replace(task, static=("Floor", "Shelf"))
    with pytest.raises(TaskFileError, match="'Shelf'"):
        World(scene, bad)


def _pile_scene(objects):
    return make([floor(half=400.0), *objects], static=("Floor",), target=objects[-1].name, expose=("bottom",))


@pytest.mark.parametrize(
    "name, objects",
    [
        ("ten boxes", [box(f"B{i}", [0, 50 * i, 0], [100, 50 * (i + 1), 100]) for i in range(10)]),
        # thin wide trays: five rest after 1 s; ten (test_ten_thin_trays_...) may be caught mid-burst at 1 s
        # and are settled on until the burst has died out
        ("five trays", [box(f"T{i}", [0, 20 * i, 0], [300, 20 * (i + 1), 300]) for i in range(5)]),
        ("standing cans", [cylinder(f"C{i}", [70 * i - 200, 50, 0], 30, 100) for i in range(6)]),
        ("lying cans", [cylinder(f"C{i}", [0, 30, 70 * i - 150], 30, 100, axis="x") for i in range(4)]),
    ],
)  # fmt: skip
def test_piles_and_rows_come_to_rest_and_are_accepted(name, objects):
    from sim import Verifier

    scene, task = _pile_scene(objects)
    with Verifier(scene, task) as verifier:  # builds, settles, checks the untouched goal
        world = verifier.world
        assert not verifier.baseline.success  # the goal is checked: the bottom is on the floor
        for body, rest in world.rest.items():
            assert rest.why == "" and max(rest.rate_mm_s, rest.speed_mm_s) < world.settle_rate_mm_s, (body, rest)
        if name.startswith("ten"):
            assert max(r.depth for r in world.rest.values()) == 10
        result = verifier.trial("pull", objects[-1].box.center + [0, objects[-1].box.half_size[1], 0], [0, 1, 0])
        assert result.stage == "simulated"


def test_a_ten_box_stack_jitters_under_sequential_impulses_and_rests_under_dantzig():
    scene, task = _pile_scene([box(f"B{i}", [0, 50 * i, 0], [100, 50 * (i + 1), 100]) for i in range(10)])
    with pytest.raises(UnstableSceneError, match="still moving at"):
        World(scene, task, PhysicsParams(solver="pgs"))
    with World(scene, task) as world:
        assert world.physics.solver == "dantzig" and world.drift["B9"][0] < 2.0


@pytest.mark.parametrize(
    "objects, moving",
    [
        ([box("Floater", [0, 1, 0], [100, 101, 100])], {"Floater"}),  # 1 mm up: it falls 1 mm and lies still
        ([box("A", [0, 0, 0], [100, 100, 100]), box("B", [50, 95, 0], [150, 195, 100])], {"B"}),  # 5 mm overlap
        ([box("Post", [0, 0, 0], [20, 300, 20]), box("Top", [0, 300, 0], [120, 320, 20])], {"Post", "Top"}),  # tips
    ],
)
def test_what_really_moves_is_still_refused_with_the_objects_named(objects, moving):
    scene, task = _pile_scene(objects)
    with pytest.raises(UnstableSceneError) as info:
        World(scene, task)
    assert moving <= set(info.value.moved) and "drifted" in str(info.value)


def test_settle_window_and_rate_are_checked():
    with pytest.raises(BadValueError, match="settle_window_s"):
        PhysicsParams().with_overrides(settle_window_s=5.0)
    with pytest.raises(BadValueError, match="solver must be one of dantzig, pgs"):
        PhysicsParams().with_overrides(solver="euler")


def _trays(width: float, thickness: float, count: int = 10) -> list:
    return [box(f"T{i}", [0, thickness * i, 0], [width, thickness * (i + 1), width]) for i in range(count)]


@pytest.mark.parametrize(
    "floor_half, width, thickness, extended",
    [
        (400.0, 300.0, 20.0, True),  # caught mid-burst at 1 s (T9 at 9.6 mm/s), at rest at 1.25 s
        (300.0, 200.0, 25.0, True),
        (400.0, 200.0, 15.0, True),
        (400.0, 350.0, 25.0, True),
        (300.0, 300.0, 20.0, False),  # at rest at 1 s: never settled further
        (600.0, 250.0, 20.0, False),
    ],
)  # fmt: skip
def test_ten_thin_trays_are_accepted_once_their_motion_has_died_out(floor_half, width, thickness, extended):
    """Bullet's contact manifold (four points, one new per step) sometimes drops a corner of a tray's face
    contact; the tray rocks into that corner, 1 mm deep, and is pushed back within ~0.3 s. A scene caught
    in such a burst at 1 s is settled on in further 0.25 s windows while the motion dies out."""
    from sim import Verifier

    objects = _trays(width, thickness)
    scene, task = make([floor(half=floor_half), *objects], static=("Floor",), target="T9", expose=("bottom",))
    with Verifier(scene, task) as verifier:
        world = verifier.world
        assert not verifier.baseline.success  # the goal is checked: the bottom tray is on the floor
        assert (world.settled_s > world.physics.settle_s) == extended
        assert world.settled_s <= world.physics.settle_max_s
        assert max(r.depth for r in world.rest.values()) == 10
        for name, rest in world.rest.items():
            assert rest.why == "" and max(rest.rate_mm_s, rest.speed_mm_s) < world.settle_rate_mm_s, (name, rest)
            assert world.drift[name][0] <= world.settle_tolerance_mm * rest.depth and world.drift[name][1] < 0.5
    if extended:  # judged at 1 s, as before settling waited for the motion to die out, they are refused
        with pytest.raises(UnstableSceneError, match="still moving at"):
            World(scene, task, PhysicsParams(settle_max_s=1.0))


def test_the_generated_book_scene_caught_mid_burst_at_one_second_is_accepted(tmp_path):
    """books-shelf 2026-0084 (solid 600 kg/m^3, as it was found): book 7 (Object.9) rocks against book 8
    at 0.8-1.2 s (0.54 mm out and 7.9 mm/s at 1 s, refused before) and is back within 0.01 mm of its
    place at 1.25 s."""
    from analogy.generate.scenes import generate_scene, write_scene
    from analogy.scene import load_scene
    from analogy.task import load_task
    from sim import Verifier

    task = load_task(write_scene(generate_scene("books-shelf", 2026, 84, masses="solid600"), tmp_path))
    scene = load_scene(task.scene_file, task.unit, task.up)
    with pytest.raises(UnstableSceneError, match=r"Object\.9 moved 0\.54 .*still moving at 7\.89 mm/s") as info:
        World(scene, task, PhysicsParams(settle_max_s=1.0))
    assert set(info.value.moved) == {"Object.9"}
    with Verifier(scene, task) as verifier:
        world = verifier.world
        assert world.settled_s == pytest.approx(1.25)
        assert world.drift["Object.9"][0] < 0.05 and world.rest["Object.9"].why == ""
        assert not verifier.baseline.success  # the target's sides are still blocked: the goal is checked


@pytest.mark.parametrize(
    "objects, moving",
    [
        ([box("Floater", [0, 1, 0], [100, 101, 100])], {"Floater"}),  # fell: lies still, drifted
        ([box("A", [0, 0, 0], [100, 100, 100]), box("B", [50, 95, 0], [150, 195, 100])], {"B"}),  # overlap
        ([box("Post", [0, 0, 0], [20, 300, 20]), box("Top", [0, 300, 0], [120, 320, 20])], {"Post", "Top"}),  # tips
    ],
)
def test_what_fell_overlaps_or_tips_is_refused_at_one_second_without_settling_on(objects, moving):
    scene, task = _pile_scene(objects)
    with World(scene, task, strict=False) as world:
        assert world.settled_s == world.physics.settle_s
        assert moving <= {n for n, r in world.rest.items() if r.why}


def test_motion_that_does_not_die_out_is_refused_with_the_objects_and_their_rates():
    """A block sliding down a 27 degree ramp (friction 0.5 < tan 27 deg) speeds up: settled on for one
    window, it is faster than before, and is refused with its name and rates."""
    import trimesh

    turn = trimesh.transformations.rotation_matrix(np.radians(27.0), [0, 0, 1])[:3, :3]
    ramp, block = box("Ramp", [-400, -20, -100], [400, 0, 100]), box("Block", [-40, 0, -40], [40, 60, 40])
    objects = [dataclasses.replace(o, vertices=o.vertices @ turn.T) for o in (ramp, block)]
    scene, task = make(objects, static=("Ramp",))
    with pytest.raises(UnstableSceneError, match=r"Block moved .*still moving at .*settled 1\.25 s: its motion is "
                                                 r"not dying out \(the scene's fastest [0-9.]+ mm/s, then [0-9.]+ mm/s\)"):
        World(scene, task)


def test_a_scene_at_rest_at_one_second_is_never_settled_further(three_books):
    """Byte for byte the world of today: the same drift, rest and settled state as a world that may not
    settle on at all (settle_max_s = settle_s)."""
    scene, task = _pile_scene([box(f"B{i}", [0, 50 * i, 0], [100, 50 * (i + 1), 100]) for i in range(10)])
    for scene, task in ((scene, task), three_books):
        with World(scene, task) as world, World(scene, task, PhysicsParams(settle_max_s=1.0)) as fixed:
            assert world.settled_s == fixed.settled_s == 1.0
            assert world.drift == fixed.drift and world.rest == fixed.rest
            for a, b in zip(world.bodies, fixed.bodies):
                assert p.getBasePositionAndOrientation(a.uid, physicsClientId=world.client) == \
                    p.getBasePositionAndOrientation(b.uid, physicsClientId=fixed.client)


def test_settle_max_s_and_decay_are_checked():
    with pytest.raises(BadValueError, match="settle_max_s must be in"):
        PhysicsParams().with_overrides(settle_max_s=61.0)
    with pytest.raises(BadValueError, match="settle_decay must be in"):
        PhysicsParams().with_overrides(settle_decay=0.0)
    assert PhysicsParams().with_overrides(settle_max_s=0.0).settle_max_s == 0.0  # no settling on


def _open_box(name, lower, upper, keep) -> "SceneObject":
    """A box object from ``lower`` to ``upper`` with only the faces whose outward normal passes ``keep``."""
    whole = box(name, lower, upper)
    tri = whole.vertices[whole.faces]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return dataclasses.replace(whole, faces=whole.faces[keep(normals)])


def _standing_books(floor_y: float = 0.0) -> list:
    """Six books of 25-34 x 205-230 x 145-160 mm standing side by side on y = floor_y, 4 mm off z = 6."""
    sizes = [(28, 215, 150), (34, 230, 160), (30, 220, 150), (25, 205, 145), (32, 225, 155), (30, 210, 150)]
    x, books = -sum(s[0] for s in sizes) / 2.0, []
    for i, (t, h, d) in enumerate(sizes, 1):
        books.append(box(f"Book{i}", [x, floor_y, 10], [x + t, floor_y + h, 10 + d]))
        x += t
    return books


def test_books_stand_still_on_a_thin_open_sheet_as_on_a_solid_board():
    """The Kiva pod's bin floors are 0.9 mm sheets, their undersides 0.9 mm below the faces the books
    stand on. As one triangle mesh, those undersides took contact points of the floor's (Bullet keeps
    four per pair of shapes) and all six books rocked: 1.2 mm and 0.6 degrees after 1 s, refused. Split
    by the way they face, every book is within 0.05 mm and 0.01 degrees."""
    sheet = box("Shelf", [-200, -0.9, 0], [200, 0, 300])
    back = _open_box("Back", [-200, 0, 0], [200, 300, 6], lambda n: n[:, 2] > 0.9)  # one face: open
    scene, task = make([sheet, back, *_standing_books()], static=("Shelf", "Back"))
    with World(scene, task, PhysicsParams(static_shape="mesh")) as world:
        for name, (mm, deg) in world.drift.items():
            assert mm < 0.05 and deg < 0.01, (name, mm, deg)


def test_an_open_static_mesh_collides_as_its_surfaces_not_its_hull():
    """A tray (a box without its top) holding a box: as its hull, the tray would be a solid block and
    push the box out of it; as its triangle mesh the box rests on the tray's floor."""
    tray = _open_box("Tray", [-100, 0, -100], [100, 40, 100], lambda n: n[:, 1] < 0.9)
    inside = box("Box", [-30, 0, -30], [30, 60, 30])
    scene, task = make([tray, inside], static=("Tray",))
    with World(scene, task) as world:
        mm, deg = world.drift["Box"]
        assert mm < 0.05 and deg < 0.01


def test_a_table_with_an_open_underside_holds_what_stands_on_it():
    table = _open_box("Table", [-300, 700, -200], [300, 740, 200], lambda n: n[:, 1] > -0.9)
    books = _standing_books(floor_y=740.0)
    scene, task = make([table, *books], static=("Table",))
    with World(scene, task) as world:
        assert max(mm for mm, _ in world.drift.values()) < 0.05


def test_an_open_dynamic_mesh_is_filled_with_a_warning_naming_it(caplog):
    lidless = _open_box("Crate", [-50, 0, -40], [50, 60, 40], lambda n: n[:, 1] < 0.9)
    scene, task = make([floor(), lidless], static=("Floor",))
    with caplog.at_level("WARNING", logger="sim.world"), World(scene, task) as world:
        assert world.body("Crate").mass == pytest.approx(0.1 * 0.06 * 0.08 * 600.0)  # the whole box's volume
        assert world.drift["Crate"][0] < 0.05
    assert "Crate is not closed: its 1 hole(s) were filled" in caplog.text


def test_an_open_dynamic_mesh_that_cannot_be_filled_is_its_hull_with_a_warning(caplog):
    whole = box("Scrap", [-50, 0, -40], [50, 60, 40])
    faces = whole.faces[1:].copy()
    faces[0] = faces[0, ::-1]  # one face wound against its neighbours: no hole to fill
    scene, task = make([floor(), dataclasses.replace(whole, faces=faces)], static=("Floor",))
    with caplog.at_level("WARNING", logger="sim.world"), World(scene, task) as world:
        assert world.body("Scrap").mass == pytest.approx(0.1 * 0.06 * 0.08 * 600.0)
    assert "Scrap is not closed and its holes cannot be filled: it collides and weighs as its convex hull" in caplog.text


def test_a_model_body_has_the_urdfs_mass_and_friction_and_its_pose_maps_its_triangles(tmp_path):
    """jenga.urdf: 0.05 kg and lateral friction 0.5 (as the object's coefficient: each body sqrt(0.5));
    pybullet ignores the file's 1 kg m^2 inertia and computes the box's. Turned and moved, the pose
    takes the triangles the analysis read onto where pybullet has the box now."""
    from analogy.scene import load_scene
    from analogy.task import load_task

    path = tmp_path / "blocks.toml"
    path.write_text('[scene]\nunit = "mm"\nup = "y"\nstatic = ["Floor"]\nfile = "floor.obj"\n'
                    '[[scene.models]]\nfile = "pybullet_data:jenga/jenga.urdf"\nname = "Block"\nposition = [0, 15, 0]\n'
                    '[physics.objects."Heavy"]\nmass = 0.2\n'
                    '[[scene.models]]\nfile = "pybullet_data:jenga/jenga.urdf"\nname = "Heavy"\nposition = [0, 15, 100]\n',
                    encoding="utf-8")
    slab = floor()
    lines = ["o Floor"] + [f"v {x} {y} {z}" for x, y, z in slab.vertices] + [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in slab.faces]
    (tmp_path / "floor.obj").write_text("\n".join(lines) + "\n", encoding="utf-8")
    task = load_task(path)
    scene = load_scene(task.scene_file, task.unit, task.up, models=task.models)
    with World(scene, task) as world:
        block = world.body("Block")
        assert block.mass == pytest.approx(0.05) and world.body("Heavy").mass == pytest.approx(0.2)
        info = p.getDynamicsInfo(block.uid, -1, physicsClientId=world.client)
        assert info[1] == pytest.approx(np.sqrt(0.5))
        np.testing.assert_allclose(info[2], np.array([0.05**2 + 0.03**2, 0.15**2 + 0.03**2, 0.15**2 + 0.05**2]) * 0.05 / 12, rtol=1e-6)
        assert world.drift["Block"][0] < 0.05
        # the body's own frame is the URDF's (x the long side, z the thin one): the identity puts the
        # block's 150 mm along x, 50 along y and 30 along z, whatever turned it onto the scene's up
        p.resetBasePositionAndOrientation(block.uid, [0.2, 0.1, 0.0], [0, 0, 0, 1], physicsClientId=world.client)
        rotation, t = world.pose(block)
        moved = block.obj.vertices @ rotation.T + t
        np.testing.assert_allclose(moved.min(axis=0), [125, 75, -15], atol=1e-6)
        np.testing.assert_allclose(moved.max(axis=0), [275, 125, 15], atol=1e-6)


def test_a_world_of_more_movable_objects_than_the_limit_is_refused_before_it_is_built(monkeypatch):
    # Issue 23: under the Dantzig solver a step costs about the cube of the bodies in contact (100 boxes on a
    # floor: 200 s per simulated second), so a scene of many objects is refused, naming the file and the limit.
    from sim.params import MAX_BODIES, MAX_DYNAMIC_BODIES

    connected = []
    monkeypatch.setattr(p, "connect", lambda *a, **k: connected.append(a) or 0)
    boxes = [box(f"B{i}", [30 * i, 0, 0], [30 * i + 20, 20, 20]) for i in range(MAX_DYNAMIC_BODIES + 1)]
    scene, task = make([floor(half=2000.0), *boxes], static=("Floor",), target="B0", expose=("top",))
    with pytest.raises(SceneFileError, match=f"tiny.obj: the scene has {MAX_DYNAMIC_BODIES + 1} movable objects; "
                                             f"the physics simulates at most {MAX_DYNAMIC_BODIES} "
                                             r"\(sim.params.MAX_DYNAMIC_BODIES\)"):
        World(scene, task)
    statics = [box(f"S{i}", [30 * i, 0, 100], [30 * i + 20, 20, 120]) for i in range(MAX_BODIES)]
    scene, task = make([*statics, boxes[0]], static=tuple(s.name for s in statics), target="B0", expose=("top",))
    with pytest.raises(SceneFileError, match=f"the scene has {MAX_BODIES + 1} objects"):
        World(scene, task)
    assert connected == []


def test_a_world_reads_its_model_files_as_they_are_when_it_is_built(tmp_path):
    """pybullet caches the model files a physics client reads (World._configure turns it on, so a Jenga
    tower's blocks share one read of their URDF); each world has its own client, so a world built after the
    file changed has the new shape, never the one an earlier world read."""
    from analogy.scene import load_scene
    from analogy.task import load_task

    slab = floor()
    lines = ["o Floor"] + [f"v {x} {y} {z}" for x, y, z in slab.vertices] + [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in slab.faces]
    (tmp_path / "floor.obj").write_text("\n".join(lines) + "\n", encoding="utf-8")
    path = tmp_path / "cube.toml"
    path.write_text('[scene]\nunit = "mm"\nup = "y"\nstatic = ["Floor"]\nfile = "floor.obj"\n'
                    '[[scene.models]]\nfile = "cube.urdf"\nname = "Cube"\nposition = [0, 1, 0]\n', encoding="utf-8")
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    sizes = []
    for side_m in (0.04, 0.08):
        corners = [(x, y, z) for x in (0, side_m) for y in (0, side_m) for z in (0, side_m)]
        lines = [f"v {x} {y} {z}" for x, y, z in corners]
        lines += [f"f {a + 1} {b + 1} {c + 1}\nf {a + 1} {c + 1} {d + 1}" for a, b, c, d in quads]
        (tmp_path / "cube.obj").write_text("\n".join(lines) + "\n", encoding="utf-8")
        (tmp_path / "cube.urdf").write_text(  # the centre of mass in the cube's middle, so it stands
            f'<?xml version="1.0"?><robot name="cube"><link name="base"><inertial><origin xyz="{side_m / 2} '
            f'{side_m / 2} {side_m / 2}"/><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" '
            'izz="1e-4"/></inertial><collision><geometry><mesh filename="cube.obj"/></geometry></collision></link></robot>',
            encoding="utf-8")
        task = load_task(path)
        scene = load_scene(task.scene_file, task.unit, task.up, models=task.models)
        with World(scene, task) as world:
            low, high = p.getAABB(world.body("Cube").uid, physicsClientId=world.client)
            sizes.append(float(high[0] - low[0]) * 1000.0)
    assert sizes[1] - sizes[0] == pytest.approx(40.0, abs=0.01)  # pybullet's AABB adds the shape's margin to both


def _stack_on_a_shelf(gap_mm: float = 30.0, plank: bool = True):
    """Under a static board: a 200 mm box on the floor carrying a 100 mm box, which carries a 50 mm box,
    the board ``gap_mm`` above the top box; with ``plank``, beside them a bridge (a plank lying on the
    bottom box and on a post). Every box is 100 mm deep; the goal is the bottom box's bottom face."""
    objects = [floor(half=600),
               box("Bottom", [-100, 0, -50], [100, 100, 50]),
               box("Middle", [-50, 100, -50], [50, 150, 50]),
               box("Top", [-25, 150, -50], [25, 200, 50]),
               box("Board", [-300, 200 + gap_mm, -60], [300, 220 + gap_mm, 60])]  # fmt: skip
    if plank:
        objects += [box("Post", [200, 0, -50], [260, 100, 50]), box("Plank", [60, 100, -50], [240, 120, 50])]
    return make(objects, static=("Floor", "Board"), target="Bottom", expose=("bottom",))


def test_riders_are_what_rests_on_an_object_and_on_nothing_else():
    """The middle and top boxes rest on the bottom one alone (the top one through the middle one); the
    plank rests on it and on the post, so it is not carried; nothing rests on the top box."""
    scene, task = _stack_on_a_shelf()
    with World(scene, task) as world:
        names = lambda name: [b.name for b in world.riders(world.body(name))]  # noqa: E731
        assert names("Bottom") == ["Middle", "Top"]
        assert names("Middle") == ["Top"]
        assert names("Top") == [] and names("Post") == []
