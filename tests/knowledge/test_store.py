"""knowledge.store: schema, migrations, transactions, concurrency, the KnowledgeBase API."""

from __future__ import annotations

import multiprocessing
import os
import shutil
import sqlite3
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from .kb_strategies import assert_same_example, examples, make_example

from analogy.errors import AnalogyError, KnowledgeBaseError, BadValueError
from analogy.examples import OPERATIONS, Operation
from knowledge import store
from knowledge.store import APPLICATION_ID, SCHEMA_VERSION, KnowledgeBase, split_statements


def raw(path) -> sqlite3.Connection:
    """A plain sqlite3 connection to inspect a file behind the store's back."""
    return sqlite3.connect(str(path))


def count_rows(path, table: str) -> int:
    with raw(path) as conn:
        return conn.execute(f"SELECT count(*) FROM {table}").fetchone()[0]


def run_workers(target, args_list, timeout=60.0) -> list:
    """Run ``target(*args)`` in one forked daemon process per args; their exit codes (None = hung, killed)."""
    ctx = multiprocessing.get_context("fork")
    workers = [ctx.Process(target=target, args=args, daemon=True) for args in args_list]
    for p in workers:
        p.start()
    for p in workers:
        p.join(timeout)
    codes = [p.exitcode for p in workers]
    for p in workers:
        if p.is_alive():
            p.kill()
            p.join()
    return codes


# -- opening, schema, migrations ------------------------------------------------------------------


def test_open_creates_a_versioned_wal_file(tmp_path):
    path = tmp_path / "new.db"
    with KnowledgeBase.open(path) as kb:
        assert kb.path == path and len(kb) == 0
    conn = raw(path)
    assert conn.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION == 2
    assert conn.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID
    assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    assert {"scenes", "examples", "operations", "meta"} <= tables


def test_schema_columns(kb):
    with kb.transaction() as conn:
        cols = {t: [r[1] for r in conn.execute(f"PRAGMA table_info({t})")] for t in ("scenes", "examples", "operations")}
    assert cols["scenes"] == ["id", "name", "path", "sha256", "unit", "up"]
    assert cols["examples"][:3] == ["id", "scene_id", "target"]
    for face in ("top", "bottom", "front", "back", "right", "left"):
        assert f"level_{face}" in cols["examples"] and f"fraction_{face}" in cols["examples"]
    assert cols["examples"][-5:] == ["contact_method", "origin", "origin_detail", "family", "seed"]  # v2 adds two
    assert cols["operations"] == ["example_id", "operation", "point_x", "point_y", "point_z", "vector_x", "vector_y",
                                  "vector_z", "stroke_mm"]


def test_foreign_keys_are_on(kb):
    with kb.transaction() as conn:
        assert conn.execute("PRAGMA foreign_keys").fetchone()[0] == 1
    with pytest.raises(KnowledgeBaseError, match="FOREIGN KEY"):
        with kb.transaction() as conn:
            conn.execute("INSERT INTO operations VALUES (999, 'push', 0, 0, 0, 0, 0, 1, NULL)")


def test_busy_timeout_is_set(kb):
    with kb.transaction() as conn:
        assert conn.execute("PRAGMA busy_timeout").fetchone()[0] == 10_000


def test_missing_file_without_create(tmp_path):
    path = tmp_path / "absent.db"
    with pytest.raises(KnowledgeBaseError, match=r"no knowledge base at .*absent\.db; create one by teaching .*analogy teach SCENE --kb"):
        KnowledgeBase.open(path, create=False)
    assert not path.exists()


def test_missing_folder(tmp_path):
    with pytest.raises(KnowledgeBaseError, match="does not exist"):
        KnowledgeBase.open(tmp_path / "nope" / "kb.db")


def test_existing_file_opens_without_create(tmp_path):
    path = tmp_path / "kb.db"
    with KnowledgeBase.open(path) as kb:
        kb.add(make_example())
    with KnowledgeBase.open(path, create=False) as kb:
        assert len(kb) == 1


def test_not_sqlite_is_refused(tmp_path):
    path = tmp_path / "text.db"
    path.write_text("this is not a database at all, just some text that is long enough " * 20)
    with pytest.raises(KnowledgeBaseError, match="text.db.*not a knowledge base"):
        KnowledgeBase.open(path)


def test_foreign_sqlite_is_refused(tmp_path):
    path = tmp_path / "other.db"
    with raw(path) as conn:
        conn.execute("CREATE TABLE things (x)")
    with pytest.raises(KnowledgeBaseError, match=r"other\.db.*unknown schema.*things"):
        KnowledgeBase.open(path)


def test_legacy_db_is_refused_with_a_hint(tmp_path):
    path = tmp_path / "old.db"
    with raw(path) as conn:
        conn.execute("CREATE TABLE TargetAABB (ID INTEGER PRIMARY KEY)")
    with pytest.raises(KnowledgeBaseError, match="import_legacy"):
        KnowledgeBase.open(path)


def test_other_application_id_is_refused(tmp_path):
    path = tmp_path / "app.db"
    with raw(path) as conn:
        conn.execute("PRAGMA application_id = 1234")
        conn.execute("PRAGMA user_version = 1")
    with pytest.raises(KnowledgeBaseError, match=r"app\.db.*another application"):
        KnowledgeBase.open(path)


def test_newer_schema_is_refused(tmp_path):
    path = tmp_path / "future.db"
    KnowledgeBase.open(path).close()
    with raw(path) as conn:
        conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
    with pytest.raises(KnowledgeBaseError, match=rf"future\.db.*version {SCHEMA_VERSION + 1}, newer"):
        KnowledgeBase.open(path)


def test_migrating_an_empty_file(tmp_path):
    path = tmp_path / "empty.db"
    path.write_bytes(b"")
    with KnowledgeBase.open(path) as kb:
        assert kb.add(make_example()) == 1
    assert raw(path).execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION


def test_reading_an_empty_file_is_an_error_and_writes_nothing(tmp_path):
    # Issue 10, 8: a 0-byte file given to a read command was silently given a schema.
    path = tmp_path / "empty.db"
    path.write_bytes(b"")
    with pytest.raises(KnowledgeBaseError, match=r"empty\.db is empty \(0 bytes\), not a knowledge base"):
        KnowledgeBase.open(path, create=False)
    assert path.read_bytes() == b"" and sorted(p.name for p in tmp_path.iterdir()) == ["empty.db"]


def test_a_second_migration_is_one_more_entry(tmp_path, monkeypatch):
    path = tmp_path / "kb.db"
    with KnowledgeBase.open(path) as kb:
        kb.add(make_example())
    v2 = "ALTER TABLE examples ADD COLUMN note TEXT NOT NULL DEFAULT 'n';\nCREATE TABLE extra (x);\n"
    monkeypatch.setattr(store, "MIGRATIONS", [*store.MIGRATIONS, v2])
    with KnowledgeBase.open(path) as kb:
        assert len(kb) == 1
        with kb.transaction() as conn:
            assert conn.execute("SELECT note FROM examples").fetchone()[0] == "n"
    assert raw(path).execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION + 1


def test_a_failing_migration_changes_nothing(tmp_path, monkeypatch):
    path = tmp_path / "kb.db"
    with KnowledgeBase.open(path) as kb:
        kb.add(make_example())
    bad = "ALTER TABLE examples ADD COLUMN note TEXT;\nINSERT INTO no_such_table VALUES (1);\n"
    monkeypatch.setattr(store, "MIGRATIONS", [*store.MIGRATIONS, bad])
    with pytest.raises(KnowledgeBaseError, match="no_such_table"):
        KnowledgeBase.open(path)
    conn = raw(path)
    assert conn.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    assert "note" not in [r[1] for r in conn.execute("PRAGMA table_info(examples)")]


def test_a_version_1_file_is_migrated_keeping_its_examples(tmp_path):
    """A knowledge base written before learned examples existed opens, keeps everything, and gains the
    family, seed and stroke of schema version 2."""
    path = tmp_path / "v1.db"
    with raw(path) as conn:
        for statement in split_statements(store.MIGRATIONS[0]):
            conn.execute(statement)
        conn.execute("PRAGMA user_version = 1")
        conn.execute("INSERT INTO scenes (name, unit, up) VALUES ('old', 'mm', 'y')")
        conn.execute(
            "INSERT INTO examples (scene_id, target, center_x, center_y, center_z, half_x, half_y, half_z, "
            "level_top, level_bottom, level_front, level_back, level_right, level_left, contact_method, origin) "
            "VALUES (1, 'Box', 1, 2, 3, 10, 20, 30, 0, 2, 0, 1, 0, 0, 'exact', 'taught')"
        )
        conn.execute("INSERT INTO operations VALUES (1, 'pull', 1, 22, 3, 0, 1, 0)")
    with KnowledgeBase.open(path) as kb:
        (after,) = kb.examples()
    assert raw(path).execute("PRAGMA user_version").fetchone()[0] == 2
    assert (after.scene, after.target, after.family, after.seed) == ("old", "Box", "", None)
    assert after.operations["pull"].stroke_mm is None and list(after.operations["pull"].point) == [1, 22, 3]


def test_learned_fields_round_trip_and_bad_ones_are_refused(tmp_path):
    import dataclasses

    from analogy.examples import Operation

    example = make_example()
    pull = example.operations["pull"] or Operation([0, 0, 0], [0, 1, 0])
    learned = dataclasses.replace(example, family="books-shelf", seed=1007, operations={
        **example.operations, "pull": Operation(pull.point, pull.vector, stroke_mm=112.5)})
    with KnowledgeBase.open(tmp_path / "k.db") as kb:
        kb.add(learned)
        (back,) = kb.examples()
    assert (back.family, back.seed, back.operations["pull"].stroke_mm) == ("books-shelf", 1007, 112.5)
    for bad, match in ((dataclasses.replace(learned, seed=-1), "seed"),
                       (dataclasses.replace(learned, operations={**learned.operations, "pull": Operation(
                           pull.point, pull.vector, stroke_mm=-5)}), "stroke_mm")):
        with KnowledgeBase.open(tmp_path / "k.db") as kb, pytest.raises(KnowledgeBaseError, match=match):
            kb.add(bad)


def test_split_statements():
    script = "CREATE TABLE a (x CHECK (x IN ('a;b')));\nPRAGMA user_version = 3;\n"
    assert split_statements(script) == ["CREATE TABLE a (x CHECK (x IN ('a;b')));", "PRAGMA user_version = 3;"]
    with pytest.raises(ValueError):
        split_statements("CREATE TABLE a (x")


def test_closed_kb_refuses_use(tmp_path):
    kb = KnowledgeBase.open(tmp_path / "kb.db")
    kb.close()
    kb.close()
    with pytest.raises(KnowledgeBaseError, match="closed"):
        len(kb)


# -- add, get, examples --------------------------------------------------------------------------


def test_add_get_round_trip(kb):
    example = make_example(4, id=77)
    new_id = kb.add(example)
    assert new_id == 1  # the given id is ignored
    got = kb.get(new_id)
    assert got.id == new_id
    assert_same_example(got, example)
    assert got.operations["pull"] is None
    assert np.isnan(got.fractions[3])


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(batch=st.lists(examples(), min_size=1, max_size=4))
def test_store_round_trip_of_random_examples(kb, batch):
    ids = kb.add_many(batch)
    stored = kb.examples()[-len(batch) :]
    assert [e.id for e in stored] == ids
    for original, back in zip(batch, stored):
        assert_same_example(back, original)
        assert kb.get(back.id).origin_detail == original.origin_detail


def test_ids_follow_insertion_order_and_are_never_reused(kb):
    ids = [kb.add(make_example(i)) for i in range(5)]
    assert ids == sorted(ids) == [1, 2, 3, 4, 5]
    assert [e.id for e in kb.examples()] == ids
    assert [e.target for e in kb.examples()] == [f"Object.{i}" for i in range(5)]
    kb.remove([5])
    assert kb.add(make_example(9)) == 6


def test_add_many_is_one_transaction(kb):
    kb.add(make_example(0))
    batch = [make_example(1), make_example(2), make_example(3, levels=[0, 0, 0, 0, 0, 3])]
    with pytest.raises(KnowledgeBaseError, match="levels must be 0, 1 or 2"):
        kb.add_many(batch)
    assert len(kb) == 1
    assert kb.scenes() == [("scene-0", 1)]


@pytest.mark.parametrize("error", [RuntimeError, KeyboardInterrupt])
def test_exception_in_the_middle_of_add_many_rolls_back(kb, error):
    kb.add(make_example(0))

    def produce():
        yield make_example(1)
        yield make_example(2)
        raise error("interrupted")

    with pytest.raises(error):
        kb.add_many(produce())
    assert len(kb) == 1
    assert count_rows(kb.path, "operations") == 2
    assert count_rows(kb.path, "scenes") == 1


def test_interrupted_process_leaves_the_file_as_it_was(tmp_path):
    path = tmp_path / "kb.db"
    with KnowledgeBase.open(path) as kb:
        kb.add(make_example(0))
    assert run_workers(_die_in_transaction, [(str(path),)]) == [3]
    with KnowledgeBase.open(path) as kb:
        assert len(kb) == 1
        assert kb.add(make_example(1)) == 2


def _die_in_transaction(path):
    kb = KnowledgeBase.open(path)
    with kb.transaction():
        for i in range(5):
            kb.add(make_example(i))
        os._exit(3)


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("scene", "", "scene name is empty"),
        ("unit", "inch", "unit must be"),
        ("up", "x", "up must be"),
        ("contact_method", "guess", "contact_method must be"),
        ("origin", "dreamt", "origin must be"),
        ("center", [0.0, np.nan, 0.0], "center must be 3 finite"),
        ("half_size", [1.0, -1.0, 1.0], "half_size must be"),
        ("fractions", [0, 0, 0, 0, 0, 1.5], "fractions must lie"),
        ("operations", {"push": Operation([0, 0, np.inf], [0, 0, 1])}, "push point and vector must be finite"),
        ("target", "\ud800", "not valid Unicode"),
    ],
)
def test_invalid_examples_are_refused(kb, field, value, message):
    with pytest.raises(KnowledgeBaseError, match=message):
        kb.add(make_example(**{field: value}))
    assert len(kb) == 0


def test_check_constraints_guard_the_table_too(kb):
    kb.add(make_example())
    for sql in (
        "UPDATE examples SET level_top = 3",
        "UPDATE examples SET origin = 'other'",
        "UPDATE examples SET contact_method = 'other'",
        "UPDATE examples SET fraction_left = 2.0",
        "UPDATE scenes SET unit = 'ft'",
        "UPDATE operations SET operation = 'poke'",
    ):
        with pytest.raises(KnowledgeBaseError, match="CHECK"):
            with kb.transaction() as conn:
                conn.execute(sql)
    assert_same_example(kb.get(1), make_example())


def test_get_missing_lists_nearby_ids(kb):
    with pytest.raises(KnowledgeBaseError, match="holds no examples"):
        kb.get(1)
    for i in range(10):
        kb.add(make_example(i))
    kb.remove([5])
    with pytest.raises(KnowledgeBaseError, match=r"no example with id 5 .*nearby ids: 2, 3, 4, 6, 7, 8 \(9 examples, ids 1 to 10\)"):
        kb.get(5)


def test_none_round_trips_for_every_operation(kb):
    kb.add(make_example(operations={}))
    assert all(kb.get(1).operations[op] is None for op in OPERATIONS)
    assert count_rows(kb.path, "operations") == 0


def test_examples_of_an_empty_kb(kb):
    assert kb.examples() == [] and len(kb) == 0 and kb.scenes() == []


def test_many_examples_read_in_one_go(kb):
    batch = [make_example(i) for i in range(2000)]
    kb.add_many(batch)
    stored = kb.examples()
    assert len(stored) == 2000
    for i in (0, 1, 999, 1999):
        assert_same_example(stored[i], batch[i])
        assert_same_example(kb.get(stored[i].id), batch[i], check_id=False)


# -- scenes and remove ---------------------------------------------------------------------------


def test_scenes_are_deduplicated_and_counted(kb):
    kb.add_many([make_example(i) for i in range(7)])
    assert kb.scenes() == [("scene-0", 3), ("scene-1", 2), ("scene-2", 2)]
    assert count_rows(kb.path, "scenes") == 3
    kb.add(make_example(0, scene_sha256="cd" * 32))  # same name, other file content: another scenes row
    assert kb.scenes()[0] == ("scene-0", 4)
    assert count_rows(kb.path, "scenes") == 4


def test_remove_by_ids_removes_operations(kb):
    kb.add_many([make_example(i) for i in range(4)])
    assert count_rows(kb.path, "operations") == 8
    assert kb.remove([2, 3]) == 2
    assert [e.id for e in kb.examples()] == [1, 4]
    assert count_rows(kb.path, "operations") == 4
    with raw(kb.path) as conn:
        assert {r[0] for r in conn.execute("SELECT DISTINCT example_id FROM operations")} == {1, 4}


def test_remove_by_scene(kb):
    kb.add_many([make_example(i) for i in range(6)])
    assert kb.remove(scene="scene-1") == 2
    assert kb.scenes() == [("scene-0", 2), ("scene-2", 2)]
    assert count_rows(kb.path, "scenes") == 2
    assert kb.remove(ids=[1], scene="scene-2") == 3
    assert [e.id for e in kb.examples()] == [4]


def test_remove_unknown_scene_lists_known_ones(kb):
    kb.add_many([make_example(i) for i in range(3)])
    with pytest.raises(KnowledgeBaseError, match="no examples of scene 'kitchen'.*known scenes: scene-0, scene-1, scene-2"):
        kb.remove(scene="kitchen")
    assert len(kb) == 3


def test_remove_unknown_id_removes_nothing(kb):
    kb.add_many([make_example(i) for i in range(3)])
    with pytest.raises(KnowledgeBaseError, match="no example with id 9.*nearby ids: 1, 2, 3"):
        kb.remove([1, 9])
    assert len(kb) == 3


def test_remove_nothing_is_a_usage_error(kb):
    with pytest.raises(BadValueError):
        kb.remove()
    assert issubclass(BadValueError, AnalogyError)


def test_meta(kb):
    assert kb.get_meta("x") is None and kb.get_meta("x", "d") == "d"
    kb.set_meta("x", "1")
    kb.set_meta("x", "2")
    assert kb.get_meta("x") == "2"


def test_journal_mode_choice_is_kept(tmp_path):
    path = tmp_path / "kb.db"
    with KnowledgeBase.open(path) as kb:
        kb.set_journal_mode("delete")
        with pytest.raises(BadValueError):
            kb.set_journal_mode("memory")
    with KnowledgeBase.open(path) as kb:
        kb.add(make_example())
    assert raw(path).execute("PRAGMA journal_mode").fetchone()[0] == "delete"
    assert not (tmp_path / "kb.db-wal").exists()


def test_nested_transactions_join_the_outer_one(kb):
    with pytest.raises(RuntimeError):
        with kb.transaction():
            kb.add(make_example(0))
            kb.add_many([make_example(1)])
            raise RuntimeError
    assert len(kb) == 0


# -- two processes at once -----------------------------------------------------------------------


def _add_thirty(path, worker, barrier):
    barrier.wait(timeout=20)  # both start together; a partner that died cannot hang us
    with KnowledgeBase.open(path) as kb:
        for i in range(30):
            kb.add(make_example(i, origin_detail=f"worker {worker} #{i}"))


@pytest.mark.parametrize("precreate", [True, False])
def test_two_processes_write_at_once(tmp_path, precreate):
    path = tmp_path / "shared.db"
    if precreate:
        KnowledgeBase.open(path).close()
    barrier = multiprocessing.get_context("fork").Barrier(2)
    assert run_workers(_add_thirty, [(str(path), w, barrier) for w in (1, 2)]) == [0, 0]
    with KnowledgeBase.open(path) as kb:
        stored = kb.examples()
    ids = [e.id for e in stored]
    assert len(stored) == 60 and len(set(ids)) == 60 and ids == sorted(ids)
    details = {e.origin_detail for e in stored}
    assert details == {f"worker {w} #{i}" for w in (1, 2) for i in range(30)}
    for w in (1, 2):  # each worker's examples keep their order
        mine = [int(e.origin_detail.split("#")[1]) for e in stored if e.origin_detail.startswith(f"worker {w} ")]
        assert mine == list(range(30))


def test_frozen_v1_schema_agrees_with_the_python_constants():
    from analogy.frames import FACES, UNITS, UP_AXES

    v1 = store.MIGRATIONS[0]
    assert f"PRAGMA application_id = {APPLICATION_ID};" in v1
    quoted = lambda values: ", ".join(f"'{v}'" for v in values)  # noqa: E731
    assert f"unit IN ({quoted(UNITS)})" in v1 and f"up IN ({quoted(UP_AXES)})" in v1
    assert f"origin IN ({quoted(store.ORIGINS)})" in v1
    assert f"contact_method IN ({quoted(store.CONTACT_METHODS)})" in v1
    assert f"operation IN ({quoted(OPERATIONS)})" in v1
    for face in FACES:
        assert f"level_{face} INTEGER NOT NULL CHECK (level_{face} IN (0, 1, 2))" in v1


def test_source_gives_the_same_arrays_and_examples_as_examples(tmp_path):
    from analogy.examples import ExampleList
    from tests.knowledge.kb_strategies import assert_same_example, make_example

    with KnowledgeBase.open(tmp_path / "k.db") as kb:
        kb.add_many([make_example(i, up="z" if i % 2 else "y") for i in range(40)])
        source, listed = kb.source(), ExampleList(kb.examples())
        assert len(source) == len(listed) == 40
        for ours, theirs in zip(source.arrays(), listed.arrays()):
            assert np.array_equal(ours, theirs)
        for i in (0, 7, 39):
            assert_same_example(source.example(i), listed.example(i), check_id=True)


# -- issue 10: hostile and careless input -------------------------------------------------------------


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("center", [0.0, 1e307, 0.0], "center must be 3 finite numbers within"),
        ("half_size", [0.0, 0.0, 0.0], "half_size must be 3 finite numbers > 0"),
        ("half_size", [10.0, 1e-9, 10.0], "is flat"),
        ("half_size", [1.0, 2e9, 1.0], "at most 1e+09"),
        ("operations", {"push": Operation([0, 0, 0], [0, 0, 0])}, "push vector [0.0, 0.0, 0.0] cannot be used: it is zero"),
        ("operations", {"pull": Operation([0, 0, 0], [1e308, 1e308, 0])}, "beyond 1e+09"),
        ("operations", {"spatula": Operation([0, 0, 0], [1e-320, 0, 0])}, "too short to give a direction"),
        ("operations", {"push": Operation([2e9, 0, 0], [0, 0, 1])}, "push point [2000000000.0, 0.0, 0.0]"),
    ],
)
def test_examples_solve_could_not_use_are_refused(kb, field, value, message):
    # Issue 10, 10 and 11: zero boxes and vectors that overflow or underflow when normalised were stored.
    with pytest.raises(KnowledgeBaseError) as info:
        kb.add(make_example(**{field: value}))
    assert message in str(info.value)
    assert len(kb) == 0


def _edited(tmp_path, *statements):
    """A knowledge base of examples 1-3, then changed behind the store's back (CHECK constraints off, as a
    hand edit would): its path."""
    path = tmp_path / "kb.db"
    with KnowledgeBase.open(path) as kb:
        kb.add_many([make_example(i, scene="s") for i in range(3)])
    with raw(path) as conn:
        conn.execute("PRAGMA ignore_check_constraints = ON")
        for sql in statements:
            conn.execute(sql)
    return path


@pytest.mark.parametrize(
    "sql, phrase",
    [
        ("UPDATE operations SET point_x = 'abc' WHERE example_id = 2", "column push.point_x holds 'abc', not a number"),
        ("UPDATE operations SET vector_z = x'00ff' WHERE example_id = 2", "column push.vector_z holds b'\\x00\\xff'"),
        ("UPDATE examples SET level_top = 7 WHERE id = 2", "levels must be 0, 1 or 2 per face"),
        ("UPDATE examples SET level_top = 0.5 WHERE id = 2", "levels must be 0, 1 or 2 per face"),
        ("UPDATE examples SET half_y = 0 WHERE id = 2", "half_size must be 3 finite numbers > 0"),
        ("UPDATE examples SET fraction_left = 2 WHERE id = 2", "fractions must lie in [0, 1]"),
        ("UPDATE examples SET origin = 'other' WHERE id = 2", "origin must be one of"),
        ("UPDATE operations SET vector_x = 0, vector_y = 0, vector_z = 0 WHERE example_id = 2", "it is zero"),
        ("UPDATE scenes SET unit = 'ft' WHERE id = (SELECT scene_id FROM examples WHERE id = 2)", "unit must be one of"),
    ],
)
def test_rows_edited_by_hand_are_refused_as_they_are_read(tmp_path, sql, phrase):
    # Issue 10, 5: a hand-edited knowledge base gave tracebacks in kb list and solve.
    path = _edited(tmp_path, sql)
    with KnowledgeBase.open(path, create=False) as kb:
        for read in (kb.examples, lambda: kb.get(2)):
            with pytest.raises(KnowledgeBaseError) as info:
                read()
            message = str(info.value)
            assert message.startswith(f"{path}: example 2: ") and phrase in message, message
            assert f"kb remove --id 2 --kb {path}" in message
        kb.get(1)  # the others still read
        kb.get(3)


@pytest.mark.parametrize(
    "sql, phrase",
    [
        ("UPDATE examples SET half_x = 'wide' WHERE id = 2", "column half_x holds 'wide'"),
        ("UPDATE examples SET level_left = 9 WHERE id = 2", "levels must be 0, 1 or 2"),
        ("UPDATE scenes SET up = 'x'", "up must be one of y, z"),
    ],
)
def test_the_scoring_arrays_are_checked_too(tmp_path, sql, phrase):
    path = _edited(tmp_path, sql)
    with KnowledgeBase.open(path, create=False) as kb:
        with pytest.raises(KnowledgeBaseError, match=r"kb\.db: example \d: ") as info:
            kb.source()
    assert phrase in str(info.value)


@pytest.mark.parametrize("example_id", [2**63, -(2**63) - 1, 10**30, -(10**30)])
def test_ids_beyond_sqlite_integers_name_no_example(kb, example_id):
    # Issue 10, 6: kb show / kb remove --id with such an id crashed with OverflowError.
    kb.add(make_example())
    with pytest.raises(KnowledgeBaseError, match=f"no example with id {example_id} "):
        kb.get(example_id)
    with pytest.raises(KnowledgeBaseError, match=f"no example with id {example_id} "):
        kb.remove([1, example_id])
    assert len(kb) == 1


def test_ids_must_be_whole_numbers(kb):
    with pytest.raises(BadValueError, match="whole number"):
        kb.get(1.5)
    with pytest.raises(BadValueError, match="whole number"):
        kb.remove(["one"])


def _snapshot(folder):
    return {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in sorted(folder.iterdir())}


@pytest.mark.parametrize("journal", ["wal", "delete"])
def test_opening_without_create_is_read_only_and_writes_nothing(tmp_path, journal):
    # Issue 10, 8: read commands open the file read-only (mode=ro) and never write to it.
    path = tmp_path / "kb.db"
    with KnowledgeBase.open(path) as kb:
        kb.add_many([make_example(i) for i in range(3)])
        kb.set_journal_mode(journal)
    before = _snapshot(tmp_path)
    with KnowledgeBase.open(path, create=False) as kb:
        assert len(kb.examples()) == 3 and len(kb.source()) == 3 and kb.get(2).id == 2
        with pytest.raises(sqlite3.OperationalError, match="readonly"):
            kb._db.execute("DELETE FROM examples")
    after = _snapshot(tmp_path)
    assert after["kb.db"] == before["kb.db"]
    # SQLite's own lock files of a WAL reader may appear beside it, holding no data.
    assert set(after) - {"kb.db-shm", "kb.db-wal"} == set(before) and after.get("kb.db-wal", (b"",))[0] == b""


def test_the_first_write_reopens_a_read_only_base_for_writing(tmp_path):
    path = tmp_path / "kb.db"
    with KnowledgeBase.open(path) as kb:
        kb.add_many([make_example(i) for i in range(3)])
    with KnowledgeBase.open(path, create=False) as kb:
        source = kb.source()
        assert kb.remove([2]) == 1
        assert kb.add(make_example(9)) == 4
        assert [e.id for e in kb.examples()] == [1, 3, 4] and source.example(0).id == 1


def test_a_folder_that_cannot_be_written_is_read_as_immutable(tmp_path, monkeypatch):
    # A WAL file in a folder one may not write: SQLite cannot make its -shm file even to read,
    # which is "attempt to write a readonly database" (root cannot reproduce it, so it is simulated).
    path = tmp_path / "kb.db"
    with KnowledgeBase.open(path) as kb:
        kb.add(make_example())
    real_connect, uris = sqlite3.connect, []

    def connect(target, *args, **kwargs):
        uris.append(target)
        conn = real_connect(target, *args, **kwargs)
        return conn if "immutable=1" in target or "mode=ro" not in target else _NoShm(conn)

    monkeypatch.setattr(store.sqlite3, "connect", connect)
    with KnowledgeBase.open(path, create=False) as kb:
        assert len(kb.examples()) == 1
    assert uris[-1].endswith("?mode=ro&immutable=1")
    Path(f"{path}-wal").write_bytes(b"changes not yet merged")
    with pytest.raises(KnowledgeBaseError, match=r"kb\.db-wal beside it holds changes not yet merged"):
        KnowledgeBase.open(path, create=False)


class _NoShm:
    """A connection whose first read fails as SQLite does when it cannot create the -shm file."""

    def __init__(self, conn):
        self._conn = conn

    def execute(self, sql, *args):
        if sql.startswith("SELECT"):
            exc = sqlite3.OperationalError("attempt to write a readonly database")
            exc.sqlite_errorname = "SQLITE_READONLY_DIRECTORY"
            raise exc
        return self._conn.execute(sql, *args)

    def close(self):
        self._conn.close()


@pytest.mark.skipif(os.geteuid() != 0 or not shutil.which("su"), reason="needs root to run a reader as nobody")
def test_a_folder_that_cannot_be_written_is_read_for_real(tmp_path):
    # The same as the previous test without simulation, when a reader can be started as 'nobody'.
    folder = Path(tempfile.mkdtemp(prefix="analogy-ro-"))
    try:
        path = folder / "kb.db"
        with KnowledgeBase.open(path) as kb:
            kb.add(make_example())
        root = str(Path(__file__).resolve().parents[2])
        probe = f"import sys; sys.path.insert(0, {root!r}); import knowledge.store"
        code = f"{probe}; kb = knowledge.store.KnowledgeBase.open({str(path)!r}, create=False); print(len(kb.examples()))"
        os.chmod(folder, 0o555)
        os.chmod(path, 0o444)
        python = sys.executable
        check = subprocess.run(["su", "nobody", "-s", "/bin/sh", "-c", f"'{python}' -c \"{probe}\""],
                               capture_output=True, text=True, timeout=60)
        if check.returncode != 0:
            pytest.skip("this Python cannot be run as nobody")
        done = subprocess.run(["su", "nobody", "-s", "/bin/sh", "-c", f"'{python}' -c \"{code}\""],
                              capture_output=True, text=True, timeout=60)
        assert done.returncode == 0 and done.stdout.strip() == "1", done.stderr
    finally:
        os.chmod(folder, 0o755)
        shutil.rmtree(folder)


def test_a_device_or_fifo_is_not_a_knowledge_base(tmp_path):
    fifo = tmp_path / "pipe.db"
    os.mkfifo(fifo)
    for create in (True, False):
        with pytest.raises(KnowledgeBaseError, match=r"pipe\.db is a pipe \(FIFO\), not a knowledge base file"):
            KnowledgeBase.open(fifo, create=create)
    with pytest.raises(KnowledgeBaseError, match=r"/dev/zero is a character device, not a knowledge base file"):
        KnowledgeBase.open("/dev/zero", create=False)
