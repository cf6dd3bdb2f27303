"""knowledge.legacy: importing the original tool's SQLite knowledge base."""

from __future__ import annotations

import hashlib
import pickle
import sqlite3

import numpy as np
import pytest

from analogy.errors import KnowledgeBaseError
from analogy.scene import file_sha256
from knowledge.legacy import MATCH_TOLERANCE_MM, find_scenes_dir, import_legacy, legacy_vector, read_legacy, scene_name
from knowledge.store import KnowledgeBase
from knowledge.textio import dumps, import_file, export_file

from .kb_strategies import assert_same_example

# The original's schema, as `sqlite3 all_scenes.db .schema` prints it (abridged to what matters).
LEGACY_SCHEMA = """
CREATE TABLE Position (ID INTEGER PRIMARY KEY, X REAL, Y REAL, Z REAL);
CREATE TABLE PushPoint (ID INTEGER PRIMARY KEY, PositionID INTEGER);
CREATE TABLE PullPoint (ID INTEGER PRIMARY KEY, PositionID INTEGER);
CREATE TABLE SpatulaPoint (ID INTEGER PRIMARY KEY, PositionID INTEGER);
CREATE TABLE PushVector (ID INTEGER PRIMARY KEY, VectorX INTEGER, VectorY INTEGER, VectorZ INTEGER);
CREATE TABLE PullVector (ID INTEGER PRIMARY KEY, VectorX INTEGER, VectorY INTEGER, VectorZ INTEGER);
CREATE TABLE SpatulaVector (ID INTEGER PRIMARY KEY, VectorX INTEGER, VectorY INTEGER, VectorZ INTEGER);
CREATE TABLE TargetAABB (
    ID INTEGER PRIMARY KEY, FileName TEXT NOT NULL, PositionID INTEGER,
    PushPointID INTEGER, PushVectorID INTEGER, PullPointID INTEGER, PullVectorID INTEGER,
    SpatulaPointID INTEGER, SpatulaVectorID INTEGER,
    HalfSizeX REAL NOT NULL, HalfSizeY REAL NOT NULL, HalfSizeZ REAL NOT NULL,
    CollidedTop INTEGER DEFAULT 0, CollidedBottom INTEGER DEFAULT 0, CollidedFront INTEGER DEFAULT 0,
    CollidedBack INTEGER DEFAULT 0, CollidedRight INTEGER DEFAULT 0, CollidedLeft INTEGER DEFAULT 0
);
"""

REFERENCE_SCENES = [
    "books-shelf", "basic-cube", "books-shelf-2", "box-corner-2", "box-corner-3", "box-corner", "boxes-shelf-2",
    "boxes-shelf", "bread", "bread-2", "cans-shelf", "cans-shelf-2", "cans-shelf-3", "cans-shelf-4", "cans-shelf-5",
    "pizza-boxes-corner", "pizza-boxes-freezer", "pizza-boxes-freezer-2",
]  # fmt: skip

# Targets found by matching the stored AABB with the reference OBJ files. books-shelf-2 has
# none: its OBJ was edited after teaching (the lying book sits 25.75 mm further along +z).
REFERENCE_TARGETS = {
    "books-shelf": "Object.3", "basic-cube": "Object.2", "books-shelf-2": "", "box-corner-2": "Object.4",
    "box-corner-3": "Object.4", "box-corner": "Object.4", "boxes-shelf-2": "Object.5", "boxes-shelf": "Object.5",
    "bread": "Object.3", "bread-2": "Object.5", "cans-shelf": "Object.3", "cans-shelf-2": "Object.9",
    "cans-shelf-3": "Object.4", "cans-shelf-4": "Object.10", "cans-shelf-5": "Object.10",
    "pizza-boxes-corner": "Object.8", "pizza-boxes-freezer": "Object.7", "pizza-boxes-freezer-2": "Object.8",
}  # fmt: skip

NO_PUSH = {"books-shelf", "bread", "cans-shelf-5", "pizza-boxes-freezer"}


def legacy_row(conn, target_id: int) -> dict:
    """The raw stored values of one TargetAABB, read straight with sqlite3."""
    conn.row_factory = sqlite3.Row
    t = conn.execute("SELECT * FROM TargetAABB WHERE ID = ?", (target_id,)).fetchone()
    pos = lambda pid: tuple(conn.execute("SELECT X, Y, Z FROM Position WHERE ID = ?", (pid,)).fetchone())  # noqa: E731
    out = {"center": pos(t["PositionID"]), "half": (t["HalfSizeX"], t["HalfSizeY"], t["HalfSizeZ"])}
    out["levels"] = tuple(t[f"Collided{f}"] for f in ("Top", "Bottom", "Front", "Back", "Right", "Left"))
    for name in ("Push", "Pull", "Spatula"):
        pid = conn.execute(f"SELECT PositionID FROM {name}Point WHERE ID = ?", (t[f"{name}PointID"],)).fetchone()[0]
        vec = conn.execute(f"SELECT VectorX, VectorY, VectorZ FROM {name}Vector WHERE ID = ?", (t[f"{name}VectorID"],))
        out[name.lower()] = (pos(pid), tuple(vec.fetchone()))
    return out


# -- the reference all_scenes.db ------------------------------------------------------------------


@pytest.fixture
def imported(kb, legacy_db):
    """kb after importing the reference all_scenes.db (scenes found beside it automatically)."""
    ids = import_legacy(kb, legacy_db)
    return kb, ids


def test_reference_has_18_examples_in_id_order(imported, legacy_db):
    kb, ids = imported
    stored = kb.examples()
    assert ids == [e.id for e in stored] and len(stored) == 18
    assert [e.scene for e in stored] == REFERENCE_SCENES
    assert [e.origin_detail for e in stored] == [f"all_scenes.db TargetAABB {i}" for i in range(1, 19)]
    for e in stored:
        assert (e.origin, e.contact_method, e.unit, e.up) == ("imported", "legacy", "mm", "y")
        assert np.all(np.isnan(e.fractions))


def test_books_shelf_2_exactly_as_stored(imported, legacy_db):
    kb, _ = imported
    e = kb.examples()[2]
    assert e.scene == "books-shelf-2"
    raw = legacy_row(sqlite3.connect(legacy_db), 3)
    assert e.center.tolist() == list(raw["center"])
    assert e.half_size.tolist() == list(raw["half"])
    assert e.half_size.tolist() == pytest.approx([89.999962, 19.9990205, 75.0000075], abs=1e-9)
    assert e.levels.tolist() == [0, 2, 0, 0, 2, 2] == list(raw["levels"])
    assert e.operations["push"].point.tolist() == list(raw["push"][0]) == [20.0, 30.0, 220.0]
    assert e.operations["push"].vector.tolist() == [0, 0, -1]
    assert e.operations["pull"].point.tolist() == list(raw["pull"][0]) == [20.0, 30.0, 70.0]
    assert e.operations["pull"].vector.tolist() == [0, 0, 1]
    assert e.operations["spatula"].point.tolist() == list(raw["spatula"][0]) == [20.0, 10.0, 220.0]
    assert e.operations["spatula"].vector.tolist() == [0, 0, -1]


def test_every_example_matches_the_raw_rows(imported, legacy_db):
    kb, _ = imported
    conn = sqlite3.connect(legacy_db)
    for i, e in enumerate(kb.examples(), 1):
        raw = legacy_row(conn, i)
        assert e.center.tolist() == list(raw["center"]) and e.half_size.tolist() == list(raw["half"])
        assert e.levels.tolist() == list(raw["levels"])
        for op in ("push", "pull", "spatula"):
            point, vector = raw[op]
            if None in point or None in vector:
                assert e.operations[op] is None
            else:
                assert e.operations[op].point.tolist() == list(point)
                assert e.operations[op].vector.tolist() == [int(v) for v in vector]


def test_operations_that_make_no_sense_are_none(imported):
    kb, _ = imported
    for e in kb.examples():
        assert (e.operations["push"] is None) == (e.scene in NO_PUSH), e.scene
        assert e.operations["pull"] is not None and e.operations["spatula"] is not None
    bread = kb.examples()[8]
    assert bread.scene == "bread" and bread.operations["push"] is None


def test_vectors_are_truncated_like_the_original(imported):
    kb, _ = imported
    corner3 = kb.examples()[4]  # PushVector 4 = (-2, -1.0, -1.22e-16), SpatulaVector 2 = (1.8e-16, -1, 1.1e-32)
    assert corner3.scene == "box-corner-3"
    assert corner3.operations["push"].vector.tolist() == [-2, -1, 0]
    assert corner3.operations["spatula"].vector.tolist() == [0, -1, 0]
    for e in kb.examples():
        for op in e.operations.values():
            if op is not None:
                assert np.array_equal(op.vector, np.trunc(op.vector))


def test_target_names_resolved_for_the_scenes_present(imported, reference):
    kb, _ = imported
    for e in kb.examples():
        obj = reference / "scenes" / f"{e.scene}.obj"
        assert obj.is_file()
        assert e.target == REFERENCE_TARGETS[e.scene], e.scene
        if e.target:
            assert e.scene_sha256 == file_sha256(obj) and e.scene_path == str(obj.resolve())
        else:
            assert e.scene_sha256 == "" and e.scene_path == ""


def test_without_scenes_targets_stay_unnamed(kb, legacy_db, tmp_path):
    ids = import_legacy(kb, legacy_db, scenes_dir=tmp_path)
    assert len(ids) == 18
    assert all(e.target == "" and e.scene_sha256 == "" for e in kb.examples())


def test_export_import_exactness_on_the_imported_kb(imported, tmp_path):
    kb, _ = imported
    first = tmp_path / "legacy.toml"
    export_file(kb, first)
    with KnowledgeBase.open(tmp_path / "copy.db") as copy:
        import_file(copy, first)
        for a, b in zip(kb.examples(), copy.examples(), strict=True):
            assert_same_example(a, b)
        assert dumps(copy.examples()) == first.read_text(encoding="utf-8")


def test_books_shelf_db(kb, reference):
    ids = import_legacy(kb, reference / "knowledge" / "books-shelf.db")
    assert len(ids) == 1
    e = kb.get(ids[0])
    assert (e.scene, e.target, e.origin_detail) == ("books-shelf", "Object.3", "books-shelf.db TargetAABB 1")


def test_import_leaves_the_legacy_file_untouched(kb, legacy_db):
    before = hashlib.sha256(legacy_db.read_bytes()).hexdigest()
    import_legacy(kb, legacy_db)
    assert hashlib.sha256(legacy_db.read_bytes()).hexdigest() == before
    assert not legacy_db.with_name(legacy_db.name + "-wal").exists()


# -- synthetic legacy files ------------------------------------------------------------------------

CUBE_FACES = "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n"


def cube_obj(name: str, lo, hi, offset: int) -> str:
    """One named box object in OBJ text; vertex indices start after ``offset`` earlier vertices."""
    corners = [(x, y, z) for z in (lo[2], hi[2]) for (x, y) in ((lo[0], lo[1]), (hi[0], lo[1]), (hi[0], hi[1]), (lo[0], hi[1]))]
    lines = [f"o {name}"] + [f"v {x} {y} {z}" for x, y, z in corners]
    faces = "".join(
        "f " + " ".join(str(int(i) + offset) for i in line.split()[1:]) + "\n" for line in CUBE_FACES.splitlines()
    )
    return "\n".join(lines) + "\n" + faces


def make_legacy(path, targets, positions, points=(), vectors=()):
    """Write a legacy database. ``targets``: dicts of TargetAABB columns; the rest: rows per table."""
    conn = sqlite3.connect(path)
    conn.executescript(LEGACY_SCHEMA)
    conn.executemany("INSERT INTO Position VALUES (?, ?, ?, ?)", positions)
    for table, row in points:
        conn.execute(f"INSERT INTO {table} VALUES (?, ?)", row)
    for table, row in vectors:
        conn.execute(f"INSERT INTO {table} VALUES (?, ?, ?, ?)", row)
    for t in targets:
        cols = ", ".join(t)
        conn.execute(f"INSERT INTO TargetAABB ({cols}) VALUES ({', '.join('?' * len(t))})", list(t.values()))
    conn.commit()
    conn.close()
    return path


def target(tid, file_name, position, half, levels=(0, 2, 0, 0, 0, 0), ops=None):
    row = {"ID": tid, "FileName": file_name, "PositionID": position, "HalfSizeX": half[0], "HalfSizeY": half[1],
           "HalfSizeZ": half[2]}  # fmt: skip
    for face, level in zip(("Top", "Bottom", "Front", "Back", "Right", "Left"), levels):
        row[f"Collided{face}"] = level
    for name, (point_id, vector_id) in (ops or {}).items():
        row[f"{name}PointID"], row[f"{name}VectorID"] = point_id, vector_id
    return row


@pytest.fixture
def synthetic(tmp_path):
    """A legacy db in <tmp>/knowledge/ with a scenes folder beside it holding shelf.obj (two boxes)."""
    (tmp_path / "knowledge").mkdir()
    scenes = tmp_path / "scenes"
    scenes.mkdir()
    (scenes / "shelf.obj").write_text(
        cube_obj("Board", (-50, -5, -50), (50, 0, 50), 0) + cube_obj("Book", (0, 0, 0), (10, 40, 30), 8)
    )
    (scenes / "shelf.pkl").write_bytes(pickle.dumps({"never": "read"}))
    path = make_legacy(
        tmp_path / "knowledge" / "old.db",
        targets=[
            # inserted out of ID order on purpose
            target(7, "./scenes/pkl/shelf.pkl", 1, (5.0, 20.0, 15.0), ops={"Push": (1, 1), "Pull": (2, 2), "Spatula": (3, 3)}),
            target(2, "./scenes/pkl/other.pkl", 4, (1.0, 1.0, 1.0), levels=(2, 1, 0, 1, 2, 0)),
            target(5, "C:\\data\\pkl\\shelf.pkl", 5, (5.0, 20.0, 15.0)),
        ],
        positions=[(1, 5.0, 20.0, 15.0), (2, 5.0, 40.0, 15.0), (3, None, None, None), (4, 0.0, 0.0, 0.0),
                   (5, 5.0 + 2 * MATCH_TOLERANCE_MM, 20.0, 15.0), (6, 0.0, 0.0, 30.0)],  # fmt: skip
        points=[("PushPoint", (1, 2)), ("PullPoint", (2, 6)), ("SpatulaPoint", (3, 3))],
        vectors=[("PushVector", (1, 0.0, -1.0, 3.67394039744206e-16)), ("PullVector", (2, 1.9, None, 0)),
                 ("SpatulaVector", (3, 1, 0, 0))],  # fmt: skip
    )
    return path


def test_synthetic_import(kb, synthetic, monkeypatch):
    monkeypatch.setattr(pickle, "load", lambda *a, **k: pytest.fail("unpickled"))
    monkeypatch.setattr(pickle, "loads", lambda *a, **k: pytest.fail("unpickled"))
    ids = import_legacy(kb, synthetic)
    stored = kb.examples()
    assert [e.origin_detail for e in stored] == ["old.db TargetAABB 2", "old.db TargetAABB 5", "old.db TargetAABB 7"]
    assert [e.id for e in stored] == ids
    other, moved, shelf = stored
    # TargetAABB 7: matched, push truncated, pull vector NULL -> None, spatula point NULL -> None
    assert (shelf.scene, shelf.target) == ("shelf", "Book")
    assert shelf.scene_sha256 == file_sha256(synthetic.parent.parent / "scenes" / "shelf.obj")
    assert shelf.operations["push"].point.tolist() == [5.0, 40.0, 15.0]
    assert shelf.operations["push"].vector.tolist() == [0, -1, 0]
    assert shelf.operations["pull"] is None and shelf.operations["spatula"] is None
    # TargetAABB 2: no scene file, no operation ids
    assert (other.scene, other.target, other.scene_sha256, other.scene_path) == ("other", "", "", "")
    assert other.levels.tolist() == [2, 1, 0, 1, 2, 0]
    assert all(op is None for op in other.operations.values())
    # TargetAABB 5: a Windows path; its centre is 2 tolerances off the Book: not matched
    assert (moved.scene, moved.target, moved.scene_sha256) == ("shelf", "", "")


def test_scenes_dir_beside_the_db_and_explicit(tmp_path, synthetic):
    assert find_scenes_dir(synthetic) == synthetic.parent.parent / "scenes"
    inner = synthetic.parent / "scenes"
    inner.mkdir()
    (synthetic.parent.parent / "scenes").rename(tmp_path / "elsewhere")
    assert find_scenes_dir(synthetic) == inner
    examples = read_legacy(synthetic, scenes_dir=tmp_path / "elsewhere")
    assert [e.target for e in examples] == ["", "", "Book"]
    with pytest.raises(KnowledgeBaseError, match="does not exist"):
        read_legacy(synthetic, scenes_dir=tmp_path / "nowhere")


def test_bad_level_aborts_the_whole_import(kb, tmp_path):
    path = make_legacy(
        tmp_path / "bad.db",
        targets=[target(1, "a.pkl", 1, (1, 1, 1)), target(2, "b.pkl", 1, (1, 1, 1), levels=(0, 3, 0, 0, 0, 0))],
        positions=[(1, 0.0, 0.0, 0.0)],
    )
    with pytest.raises(KnowledgeBaseError, match=r"bad\.db TargetAABB 2: Collided\* values must be 0, 1 or 2"):
        import_legacy(kb, path)
    assert len(kb) == 0


def test_missing_target_position(kb, tmp_path):
    path = make_legacy(tmp_path / "nopos.db", targets=[target(1, "a.pkl", 9, (1, 1, 1))], positions=[])
    with pytest.raises(KnowledgeBaseError, match=r"nopos\.db TargetAABB 1: the target's Position"):
        import_legacy(kb, path)


def test_a_negative_half_size_is_refused(kb, tmp_path):
    path = make_legacy(tmp_path / "neg.db", targets=[target(1, "a.pkl", 1, (1, -1, 1))], positions=[(1, 0, 0, 0)])
    with pytest.raises(KnowledgeBaseError, match="half_size"):
        import_legacy(kb, path)
    assert len(kb) == 0


def test_not_a_legacy_file(kb, tmp_path):
    text = tmp_path / "notes.db"
    text.write_text("hello " * 200)
    with pytest.raises(KnowledgeBaseError, match=r"notes\.db is not a knowledge base of the original"):
        import_legacy(kb, text)
    other = tmp_path / "other.db"
    sqlite3.connect(other).execute("CREATE TABLE x (y)")
    with pytest.raises(KnowledgeBaseError, match=r"other\.db is not .* no TargetAABB table"):
        import_legacy(kb, other)
    with pytest.raises(KnowledgeBaseError, match=r"kb\.db is not .* no TargetAABB table"):
        import_legacy(kb, kb.path)  # our own format is not the original's
    with pytest.raises(KnowledgeBaseError, match=r"no legacy knowledge base at .*absent\.db"):
        import_legacy(kb, tmp_path / "absent.db")
    assert len(kb) == 0


def test_a_table_without_the_needed_columns(kb, tmp_path):
    path = tmp_path / "cols.db"
    conn = sqlite3.connect(path)
    conn.executescript(LEGACY_SCHEMA.replace("HalfSizeZ REAL NOT NULL,", "Depth REAL,"))
    conn.close()
    with pytest.raises(KnowledgeBaseError, match="TargetAABB lacks columns HalfSizeZ"):
        import_legacy(kb, path)


def test_helpers():
    assert legacy_vector([3.67394039744206e-16, -1.0, 2]).tolist() == [0, -1, 2]
    assert legacy_vector([-1.9, 0.99, 1]).tolist() == [-1, 0, 1]  # int() truncates toward zero
    assert legacy_vector([1, None, 0]) is None
    assert scene_name("./scenes/pkl/books-shelf-2.pkl") == "books-shelf-2"
    assert scene_name("C:\\x\\pizza-boxes-freezer.pkl") == "pizza-boxes-freezer"
    assert scene_name("bread") == "bread"


# -- issue 10: hostile and careless input -------------------------------------------------------------


def test_a_vector_that_truncates_to_zero_leaves_the_operation_out(kb, tmp_path, caplog):
    path = make_legacy(
        tmp_path / "zero.db",
        targets=[target(1, "a.pkl", 1, (1, 1, 1), ops={"Push": (1, 1)})],
        positions=[(1, 0.0, 0.0, 0.0)],
        points=[("PushPoint", (1, 1))],
        vectors=[("PushVector", (1, 0.5, -0.9, 0.0))],
    )
    with caplog.at_level("WARNING", logger="knowledge.legacy"):
        (example,) = read_legacy(path)
    assert example.operations["push"] is None and "truncates to (0, 0, 0); the operation is left out" in caplog.text
    assert len(import_legacy(kb, path)) == 1


@pytest.mark.parametrize("half, phrase", [((0, 0, 0), "half_size must be 3 finite numbers > 0"),
                                          ((1e307, 1, 1), "at most 1e+09")])
def test_rows_the_store_would_refuse_name_the_legacy_row(kb, tmp_path, half, phrase):
    # Issue 10, 11: the same checks as teach and kb import, naming the file and the TargetAABB id.
    path = make_legacy(tmp_path / "bad.db", targets=[target(4, "a.pkl", 1, half)], positions=[(1, 0.0, 0.0, 0.0)])
    with pytest.raises(KnowledgeBaseError, match=r"^bad\.db TargetAABB 4: cannot store example") as info:
        import_legacy(kb, path)
    assert phrase in str(info.value) and len(kb) == 0


def test_a_legacy_path_that_is_not_a_file(kb, tmp_path):
    with pytest.raises(KnowledgeBaseError, match="no legacy knowledge base at"):
        import_legacy(kb, tmp_path / "absent.db")
    with pytest.raises(KnowledgeBaseError, match="it is a folder, not a regular file"):
        import_legacy(kb, tmp_path)
