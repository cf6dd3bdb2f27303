"""Compatibility with the original tool on its own data (skips without ../shared/reference).

Each of the 18 targets of all_scenes.db is analysed from its reference scene
with the legacy contact rule and scored with the legacy scorer against the
other 17 examples. The best source and rotation must be the original's. The
one published answer is books-shelf-2 -> boxes-shelf, ('x', 'x', 'x', 'y')
(dissertation 5.2.3). For the other 17 the legacy rule reproduces the stored
contact levels exactly (tests/analogy/test_contact.py), so the original's
answer is fixed by the stored rows and the algorithm; it is pinned below.
"""

from __future__ import annotations

import pytest

from analogy.scene import load_scene
from analogy.solve import solve
from knowledge.legacy import import_legacy
from knowledge.store import KnowledgeBase

#: target scene -> (best source scene, rotation), legacy contacts and scorer.
ORIGINAL_BEST = {
    "books-shelf": ("bread", "i"),
    "basic-cube": ("boxes-shelf", "i"),
    "books-shelf-2": ("boxes-shelf", "xxxy"),  # published, dissertation 5.2.3
    "box-corner-2": ("box-corner-3", "yyyx"),
    "box-corner-3": ("box-corner-2", "xxxy"),
    "box-corner": ("box-corner-3", "i"),
    "boxes-shelf-2": ("boxes-shelf", "yyx"),
    "boxes-shelf": ("boxes-shelf-2", "yyx"),
    "bread": ("books-shelf", "i"),
    "bread-2": ("pizza-boxes-freezer-2", "i"),
    "cans-shelf": ("cans-shelf-2", "i"),
    "cans-shelf-2": ("cans-shelf", "i"),
    "cans-shelf-3": ("cans-shelf-4", "i"),
    "cans-shelf-4": ("cans-shelf-3", "i"),
    "cans-shelf-5": ("books-shelf", "i"),
    "pizza-boxes-corner": ("box-corner-3", "yyyx"),
    "pizza-boxes-freezer": ("books-shelf", "yyx"),
    "pizza-boxes-freezer-2": ("bread-2", "i"),
}


@pytest.fixture(scope="module")
def legacy_examples(tmp_path_factory, request):
    from tests.conftest import REFERENCE

    if not (REFERENCE / "knowledge" / "all_scenes.db").is_file():
        pytest.skip("reference data ../shared/reference is not present")
    path = tmp_path_factory.mktemp("compat") / "k.db"
    with KnowledgeBase.open(path) as kb:
        import_legacy(kb, REFERENCE / "knowledge" / "all_scenes.db", scenes_dir=REFERENCE / "scenes")
        return kb.examples()


def test_all_18_targets_get_the_originals_best_source_and_rotation(legacy_examples, reference):
    assert len(legacy_examples) == 18
    found = {}
    for example in legacy_examples:
        others = [e for e in legacy_examples if e.id != example.id]
        scene = load_scene(reference / "scenes" / f"{example.scene}.obj")
        # books-shelf-2's file was edited after recording, so the import cannot name
        # its target by box; it is the middle book, Object.3 (dissertation 5.2.3).
        target = example.target or "Object.3"
        best = solve(scene, target, others, contact_method="legacy").candidates[0]
        found[example.scene] = (best.example.scene, best.rotation)
    assert found == ORIGINAL_BEST


def test_the_published_case_ranks_as_the_dissertation_says(legacy_examples, reference):
    others = [e for e in legacy_examples if e.scene != "books-shelf-2"]
    scene = load_scene(reference / "scenes" / "books-shelf-2.obj")
    solution = solve(scene, "Object.3", others, contact_method="legacy")
    best = solution.candidates[0]
    assert (best.example.scene, best.rotation) == ("boxes-shelf", "xxxy")
    # Its face map is the one printed in the dissertation.
    from analogy.rotations import face_map_dict, index_of

    assert face_map_dict(index_of("xxxy")) == {
        "top": "front", "bottom": "back", "front": "left", "back": "right", "right": "bottom", "left": "top",
    }
    assert len(solution.candidates) == 9
