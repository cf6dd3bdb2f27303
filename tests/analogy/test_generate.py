"""Scene generator: determinism, valid task files, physical sanity, blocked goals, units and turns."""

from __future__ import annotations

import hashlib
import shutil
import tomllib
from pathlib import Path

import numpy as np
import pytest

from analogy.builder import build_scene, load_description, physics_problems
from analogy.contact import analyse_contacts
from analogy.errors import BadValueError
from analogy.frames import FACE_INDEX, FACES, UNITS, to_canonical, unit_scale
from analogy.generate import (
    ALL,
    FAMILIES,
    MIN_GAP_MM,
    generate,
    generate_scene,
    turn_matrix,
    turned_face,
)
from analogy.scene import load_scene
from analogy.task import check_task, load_task

SEED = 20240611
PER_FAMILY = 6  # scenes per family in the shared batch: 36 in all


@pytest.fixture(scope="module")
def batch(tmp_path_factory) -> list[Path]:
    """Task files of PER_FAMILY scenes of every family (family ``all``), written once."""
    return generate(ALL, PER_FAMILY * len(FAMILIES), SEED, tmp_path_factory.mktemp("generated"))


def loaded(path: Path):
    """(task, scene, meta) of a generated task file, the scene loaded with the task's unit and up."""
    task = load_task(path)
    scene = load_scene(task.scene_file, unit=task.unit, up=task.up)
    return task, scene, task.extra["meta"]


def files_of(paths) -> dict[str, bytes]:
    """Every file written for ``paths`` (task, OBJ, MTL), by name."""
    return {p.name: p.read_bytes() for t in paths for p in (t, t.with_suffix(".obj"), t.with_suffix(".mtl"))}


def canonical_boxes(scene) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) lower and upper corners of every object's box, canonical frame (y-up), mm."""
    scale = UNITS[scene.unit] / UNITS["mm"]
    lo = to_canonical(np.array([o.box.lower for o in scene.objects]), scene.up) * scale
    hi = to_canonical(np.array([o.box.upper for o in scene.objects]), scene.up) * scale
    return np.minimum(lo, hi), np.maximum(lo, hi)


# --------------------------------------------------------------------------- determinism


def test_same_seed_gives_identical_bytes(tmp_path):
    first = generate(ALL, 12, 7, tmp_path / "a")
    second = generate(ALL, 12, 7, tmp_path / "b")
    assert [p.name for p in first] == [p.name for p in second]
    assert files_of(first) == files_of(second)
    assert len(files_of(first)) == 36


#: SHA-256 of task + OBJ + MTL of the first 12 scenes of family all, seed 7. A change of
#: any layout rule, turn or writer shows here; if it is meant, bump GENERATOR_VERSION
#: and update these digests (and say so in the commit message).
PINNED_SEED_7 = {
    "books-shelf-7-0000": "b7ad30e63cdfb5bc17206f7191a8f36244a4b49574f3a7e27c1e68c16869b249",
    "boxes-stack-7-0001": "1845c5753c0206f4946226186e69403f15337b8052e7d36c4a71ded5417cc46b",
    "box-corner-7-0002": "a9e43a54c0bf0adfa280eeca37a17e97c62c143fb53a02bbc389ab605c2cdd99",
    "freezer-stack-7-0003": "3d810170beb4bf11949e846eafbe8e959cdf2ee45f5011ed8154f95903944b25",
    "cans-shelf-7-0004": "70bfeacc0921a2b7c22d0c596243588477f802d4ce4756d5b405ad6d2a91ee30",
    "bread-bin-7-0005": "6cc326f5277a0f82f5391646102520328de279a88afb2df5988816d34fa8d130",
    "books-shelf-7-0006": "7b21e710975ac9aeac5a926b087c478057a85e40881ae57890c983bbc7c6c2fc",
    "boxes-stack-7-0007": "5c6fc2309f8e424d1533447c811277dc3e1db23190532f8c18c19c0e1d8a8f03",
    "box-corner-7-0008": "847b0bbb229be4f6f4b32345108f496654119e79b6bd3316a283f2f7720095d7",
    "freezer-stack-7-0009": "33e5cf20ee4ba91bbc281824ca101d2f2fccc05640ea622a7aa433b920bbb6de",
    "cans-shelf-7-0010": "4cccf6dc642c7c463e6db8339d39124ada758980355a549d3f4baca8c81050e2",
    "bread-bin-7-0011": "ca31767f7620c6444e23dcd83f1c86b176699cc973c5b4520d15d4333776154e",
}


def test_generated_bytes_are_pinned(tmp_path):
    """Scenes of a seed reproduce byte for byte across releases (and across refactorings)."""
    digests = {}
    for task in generate(ALL, len(PINNED_SEED_7), 7, tmp_path):
        h = hashlib.sha256()
        for path in (task, task.with_suffix(".obj"), task.with_suffix(".mtl")):
            h.update(path.read_bytes())
        digests[task.stem] = h.hexdigest()
    assert digests == PINNED_SEED_7


def test_scene_i_does_not_depend_on_count(tmp_path):
    for family in ("books-shelf", "cans-shelf", ALL):
        few = generate(family, 3, 11, tmp_path / f"{family}-3")
        many = generate(family, 10, 11, tmp_path / f"{family}-10")
        assert files_of(few) == {k: v for k, v in files_of(many[:3]).items()}


def test_all_makes_the_same_files_as_each_family_alone(tmp_path):
    mixed = generate(ALL, 8, 5, tmp_path / "all")
    for k, path in enumerate(mixed):
        family = FAMILIES[k % len(FAMILIES)]
        assert path.name == f"{family}-5-{k:04d}.toml"
        assert path.read_bytes() == generate_scene(family, 5, k).task_text.encode("utf-8")


def test_the_global_random_state_plays_no_part():
    import random

    np.random.seed(1)
    random.seed(1)
    a = generate_scene("bread-bin", 3, 4).task_text
    np.random.seed(2)
    random.seed(2)
    np.random.random(10)
    assert generate_scene("bread-bin", 3, 4).task_text == a


def test_different_seeds_and_indices_differ():
    for family in FAMILIES:
        texts = {generate_scene(family, seed, index).task_text for seed in (1, 2) for index in (0, 1)}
        assert len(texts) == 4, family


def test_file_names_and_meta(batch):
    assert len(batch) == PER_FAMILY * len(FAMILIES)
    for k, path in enumerate(batch):
        family = FAMILIES[k % len(FAMILIES)]
        assert path.name == f"{family}-{SEED}-{k:04d}.toml"
        assert path.with_suffix(".obj").is_file() and path.with_suffix(".mtl").is_file()
        meta = tomllib.loads(path.read_text(encoding="utf-8"))["meta"]
        assert (meta["family"], meta["seed"], meta["index"]) == (family, SEED, k)
        assert meta["quarter_turns"] in (0, 1, 2, 3)
        assert isinstance(meta["parameters"], dict) and meta["parameters"]


# --------------------------------------------------------------------------- validity


def test_every_family_writes_valid_task_files(batch):
    seen = set()
    for path in batch:
        task, scene, meta = loaded(path)
        seen.add(meta["family"])
        check_task(task, scene.names)
        assert task.has_goal and task.expose_mode in ("all", "any")
        assert task.static and set(task.still) <= set(scene.names) - set(task.static)
        assert (task.unit, task.up) == (meta["unit"], meta["up"])
        assert task.scene_file == path.with_suffix(".obj")
    assert seen == set(FAMILIES)


def test_scenes_are_physically_sane(batch):
    """No overlap, no gap between 0 and MIN_GAP_MM, every loose object resting on something."""
    for path in batch:
        task, scene, _ = loaded(path)
        near_gap = (MIN_GAP_MM - 0.001) * unit_scale("mm", task.unit)
        assert physics_problems(scene.objects, static=task.static, up=task.up, near_gap=near_gap) == [], path.name


def test_loose_objects_stand_inside_what_carries_them(batch):
    """Centre of every loose object's box over the footprint of an object its bottom lies on."""
    for path in batch:
        task, scene, _ = loaded(path)
        lo, hi = canonical_boxes(scene)
        centre = (lo + hi) / 2
        for i, obj in enumerate(scene.objects):
            if obj.name in task.static:
                continue
            carriers = [
                j for j in range(len(scene.objects))
                if j != i and abs(hi[j, 1] - lo[i, 1]) < 1e-6
                and np.all(lo[j, [0, 2]] <= centre[i, [0, 2]]) and np.all(centre[i, [0, 2]] <= hi[j, [0, 2]])
            ]
            assert carriers, f"{path.name}: {obj.name} does not stand over a carrier"


def test_the_goal_is_blocked_at_the_start(batch):
    """Exact contact analysis: every exposed face blocked for mode all, at least one for any.

    A box in a corner touches (or nearly) every wall it is asked to free a side
    from, so there all of them are blocked too, whatever the turn."""
    for path in batch:
        task, scene, meta = loaded(path)
        levels, _ = analyse_contacts(scene).of(scene, task.target)
        blocked = [levels[FACE_INDEX[face]] > 0 for face in task.expose]
        assert (all(blocked) if task.expose_mode == "all" else any(blocked)), (path.name, levels.tolist())
        if meta["family"] == "box-corner":
            assert all(blocked), (path.name, task.expose, levels.tolist())


def test_goals_follow_the_dissertation(batch):
    goals = {
        "books-shelf": ({"left", "right"}, "all", 2),
        "cans-shelf": ({"left", "right"}, "all", 2),
        "bread-bin": ({"left", "right"}, "all", 2),
        "boxes-stack": ({"bottom"}, "any", None),
        "freezer-stack": ({"bottom"}, "any", None),
    }
    for path in batch:
        task, _, meta = loaded(path)
        family, layout_expose = meta["family"], set(meta["layout_expose"])
        assert {turned_face(f, meta["quarter_turns"]) for f in layout_expose} == set(task.expose)
        if family == "box-corner":
            assert layout_expose == set(meta["parameters"]["walls"]) and task.expose_mode == "any"
            continue
        faces, mode, still = goals[family]
        assert (layout_expose, task.expose_mode) == (faces, mode), path.name
        if still is not None:
            assert len(task.still) == still
        if family == "boxes-stack":
            assert 1 <= len(task.still) <= 2  # the boxes under the top box of a stack 2-3 high


def test_rebuilding_the_task_file_gives_the_same_scene(batch, tmp_path):
    """The [build] section describes exactly the written meshes (build_scene writes the same bytes)."""
    for path in batch:
        specs = generate_scene(*_key(path)).specs
        described = load_description(path)
        assert [(s.name, s.shape, s.lower, s.upper, s.base, s.axis, s.radius, s.height, s.segments, s.color)
                for s in described] == [
            (s.name, s.shape, s.lower, s.upper, s.base, s.axis, s.radius, s.height, s.segments, s.color)
            for s in specs]
        copy = tmp_path / path.name
        shutil.copy(path, copy)
        build_scene(copy)
        assert copy.with_suffix(".obj").read_bytes() == path.with_suffix(".obj").read_bytes()
        assert copy.with_suffix(".mtl").read_bytes() == path.with_suffix(".mtl").read_bytes()


def _key(path: Path) -> tuple[str, int, int]:
    meta = tomllib.loads(path.read_text(encoding="utf-8"))["meta"]
    return meta["family"], meta["seed"], meta["index"]


def test_cans_are_32_sided_cylinders(batch):
    cans = [p for p in batch if "cans-shelf" in p.name]
    for path in cans:
        task, scene, _ = loaded(path)
        loose = [o for o in scene.objects if o.name not in task.static]
        assert loose and all(len(o.vertices) == 2 * 32 + 2 for o in loose)
        assert all(s.axis == task.up for s in load_description(path) if s.shape == "cylinder")


# --------------------------------------------------------------------------- units, turns, up


def test_units_turns_and_up_axes_vary(batch):
    metas = [loaded(p)[2] for p in batch]
    assert {m["unit"] for m in metas} == {"mm", "cm", "m"}
    assert {m["quarter_turns"] for m in metas} == {0, 1, 2, 3}
    assert {m["up"] for m in metas} == {"y", "z"}


def test_z_up_scenes_load_with_z_up(batch):
    z_up = [p for p in batch if load_task(p).up == "z"]
    assert z_up
    for path in z_up:
        task, scene, _ = loaded(path)
        assert scene.up == "z"
        # the up axis of a z-up scene is z: every loose object's bottom lies on a top along z
        assert physics_problems(scene.objects, static=task.static, up="z",
                                near_gap=0.49 * unit_scale("mm", task.unit)) == []


def test_the_same_sizes_in_every_unit(batch):
    """Book and slice sizes in [meta.parameters] (mm) are the target's box in the scene's unit."""
    rows = [p for p in batch if p.name.startswith(("books-shelf", "bread-bin"))]
    for path in rows:
        task, scene, meta = loaded(path)
        params, k = meta["parameters"], meta["parameters"]["target_position"]
        expected = [params["thickness_mm"][k], params["height_mm"][k], params["depth_mm"][k]]
        lo, hi = canonical_boxes(scene)
        i = scene.index(task.target)
        size = hi[i] - lo[i]
        turned = np.abs(turn_matrix(meta["quarter_turns"])) @ np.array(expected, dtype=float)
        np.testing.assert_allclose(size, turned, atol=1e-6)


def test_turned_face_follows_a_counter_clockwise_quarter_turn():
    assert [turned_face("left", k) for k in range(4)] == ["left", "front", "right", "back"]
    assert [turned_face("right", k) for k in range(4)] == ["right", "back", "left", "front"]
    for k in range(4):
        assert turned_face("top", k) == "top" and turned_face("bottom", k) == "bottom"
        assert sorted(turned_face(f, k) for f in FACES) == sorted(FACES)
        assert round(np.linalg.det(turn_matrix(k))) == 1


def test_turning_moves_the_goal_with_the_target():
    """Over many scenes of one family the goal faces are left/right or front/back, as turned."""
    seen = set()
    for index in range(12):
        scene = generate_scene("books-shelf", 99, index)
        seen.add(frozenset(scene.expose))
        assert set(scene.expose) == {turned_face(f, scene.quarter_turns) for f in ("left", "right")}
    assert seen == {frozenset({"left", "right"}), frozenset({"front", "back"})}


# --------------------------------------------------------------------------- errors


@pytest.mark.parametrize(
    "args, match",
    [
        (("shelves", 1, 0), "unknown scene family 'shelves'; families are books-shelf"),
        (("books-shelf", -1, 0), "count must be an integer >= 0, got -1"),
        (("books-shelf", 2.5, 0), "count must be an integer >= 0"),
        (("books-shelf", 1, -3), "seed must be an integer >= 0, got -3"),
        (("books-shelf", 1, True), "seed must be an integer >= 0, got True"),
    ],
)
def test_bad_arguments_raise_usage_errors(tmp_path, args, match):
    with pytest.raises(BadValueError, match=match):
        generate(*args, tmp_path)


def test_an_output_folder_that_is_a_file_is_a_usage_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x", encoding="utf-8")
    with pytest.raises(BadValueError, match="cannot create the output folder"):
        generate("box-corner", 1, 0, blocker)


def test_count_zero_writes_nothing(tmp_path):
    assert generate(ALL, 0, 0, tmp_path / "empty") == []
    assert list((tmp_path / "empty").iterdir()) == []


def test_generate_scene_refuses_all():
    with pytest.raises(BadValueError, match="unknown scene family 'all'"):
        generate_scene(ALL, 0, 0)
