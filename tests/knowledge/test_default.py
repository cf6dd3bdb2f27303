"""knowledge.default: the default knowledge base rebuilt from example text files."""

from __future__ import annotations

import multiprocessing
import os
import sqlite3

import pytest

from analogy.errors import KnowledgeBaseError
from knowledge import default
from knowledge.default import (
    add_to_default,
    EXAMPLES_DIR,
    HASH_KEY,
    PACKAGE_DIR,
    default_kb_path,
    ensure_default_kb,
    example_files,
    examples_hash,
)
from knowledge.store import KnowledgeBase
from knowledge.textio import dumps, read_file

from .kb_strategies import assert_same_example, make_example


@pytest.fixture
def examples_dir(tmp_path):
    """A folder of three example files whose sorted order differs from their writing order."""
    folder = tmp_path / "examples"
    folder.mkdir()
    for name, i in (("b-second.toml", 2), ("c-third.toml", 3), ("a-first.toml", 1)):
        (folder / name).write_text(dumps([make_example(i)]), encoding="utf-8")
    (folder / "README.txt").write_text("not an example")
    return folder


def built(path):
    with KnowledgeBase.open(path, create=False) as kb:
        return kb.examples(), kb.get_meta(HASH_KEY)


def test_builds_in_sorted_file_name_order(tmp_path, examples_dir):
    path = ensure_default_kb(tmp_path / "out" / "default.db", examples_dir)
    assert path == tmp_path / "out" / "default.db"
    stored, digest = built(path)
    assert [e.target for e in stored] == ["Object.1", "Object.2", "Object.3"]
    for i, e in enumerate(stored, 1):
        assert_same_example(e, make_example(i))
    assert digest == examples_hash(example_files(examples_dir))


def test_is_not_rebuilt_when_current(tmp_path, examples_dir, monkeypatch):
    path = ensure_default_kb(tmp_path / "default.db", examples_dir)
    inode = os.stat(path).st_ino
    monkeypatch.setattr(default, "build_kb", lambda *a: pytest.fail("rebuilt a current knowledge base"))
    assert ensure_default_kb(path, examples_dir) == path
    assert os.stat(path).st_ino == inode


@pytest.mark.parametrize("change", ["edit", "add", "remove", "rename"])
def test_is_rebuilt_when_the_files_change(tmp_path, examples_dir, change):
    path = ensure_default_kb(tmp_path / "default.db", examples_dir)
    _, old_digest = built(path)
    if change == "edit":
        (examples_dir / "b-second.toml").write_text(dumps([make_example(7)]), encoding="utf-8")
        expected = ["Object.1", "Object.7", "Object.3"]
    elif change == "add":
        (examples_dir / "d-fourth.toml").write_text(dumps([make_example(4)]), encoding="utf-8")
        expected = ["Object.1", "Object.2", "Object.3", "Object.4"]
    elif change == "remove":
        (examples_dir / "a-first.toml").unlink()
        expected = ["Object.2", "Object.3"]
    else:
        (examples_dir / "a-first.toml").rename(examples_dir / "z-last.toml")
        expected = ["Object.2", "Object.3", "Object.1"]
    ensure_default_kb(path, examples_dir)
    stored, digest = built(path)
    assert [e.target for e in stored] == expected
    assert digest != old_digest


def test_a_broken_file_is_rebuilt(tmp_path, examples_dir):
    path = tmp_path / "default.db"
    path.write_text("garbage " * 100)
    ensure_default_kb(path, examples_dir)
    assert len(built(path)[0]) == 3


def test_a_bad_example_file_leaves_the_old_db_and_no_temp_file(tmp_path, examples_dir):
    path = ensure_default_kb(tmp_path / "default.db", examples_dir)
    before = path.read_bytes()
    (examples_dir / "b-second.toml").write_text("[[example]]\nscene = 1\n", encoding="utf-8")
    with pytest.raises(KnowledgeBaseError, match=r"b-second\.toml: example 1"):
        ensure_default_kb(path, examples_dir)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["default.db", "examples"]


def test_an_interrupted_build_leaves_no_half_file(tmp_path, examples_dir, monkeypatch):
    def interrupt(self, key, value):
        raise KeyboardInterrupt

    monkeypatch.setattr(KnowledgeBase, "set_meta", interrupt)
    with pytest.raises(KeyboardInterrupt):
        ensure_default_kb(tmp_path / "default.db", examples_dir)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["examples"]


def test_the_built_file_has_no_wal_beside_it(tmp_path, examples_dir):
    path = ensure_default_kb(tmp_path / "default.db", examples_dir)
    with KnowledgeBase.open(path) as kb:
        assert len(kb) == 3
        assert not path.with_name("default.db-wal").exists()
    assert sqlite3.connect(path).execute("PRAGMA journal_mode").fetchone()[0] == "delete"


def test_empty_and_missing_examples_folder(tmp_path):
    (tmp_path / "none").mkdir()
    assert built(ensure_default_kb(tmp_path / "empty.db", tmp_path / "none"))[0] == []
    with pytest.raises(KnowledgeBaseError, match="examples folder .* does not exist"):
        ensure_default_kb(tmp_path / "x.db", tmp_path / "missing")


def _build(path, folder, barrier):
    barrier.wait(timeout=20)
    for _ in range(5):
        ensure_default_kb(path, folder)
        os.utime(folder / "a-first.toml")  # same content: the hash, not the time, decides


def test_concurrent_builders(tmp_path, examples_dir):
    path = tmp_path / "default.db"
    ctx = multiprocessing.get_context("fork")
    barrier = ctx.Barrier(3)
    workers = [ctx.Process(target=_build, args=(path, examples_dir, barrier), daemon=True) for _ in range(3)]
    for p in workers:
        p.start()
    for p in workers:
        p.join(60)
    codes = [p.exitcode for p in workers]
    for p in workers:
        if p.is_alive():
            p.kill()
    assert codes == [0, 0, 0]
    stored, digest = built(path)
    assert [e.target for e in stored] == ["Object.1", "Object.2", "Object.3"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["default.db", "examples"]


def test_default_path_in_the_package_or_the_user_cache(tmp_path, monkeypatch):
    monkeypatch.setattr(os, "access", lambda path, mode: True)
    assert default_kb_path() == PACKAGE_DIR / "default.db"
    monkeypatch.setattr(os, "access", lambda path, mode: False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    assert default_kb_path() == tmp_path / "cache" / "analogy" / "default.db"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert default_kb_path() == tmp_path / "home" / ".cache" / "analogy" / "default.db"


def test_read_only_package_builds_in_the_cache(tmp_path, monkeypatch, examples_dir):
    monkeypatch.setattr(os, "access", lambda path, mode: False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setattr(default, "EXAMPLES_DIR", examples_dir)
    monkeypatch.setattr(default, "LEARNED_DIR", tmp_path / "no-learned")
    monkeypatch.setattr(default, "PACKAGE_DIR", tmp_path / "read-only-package")
    path = ensure_default_kb()
    assert path == tmp_path / "cache" / "analogy" / "default.db"
    assert len(built(path)[0]) == 3


def test_the_default_holds_the_taught_then_the_learned_examples(tmp_path, monkeypatch):
    from knowledge.default import LEARNED_DIR
    from knowledge.textio import read_file

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setattr(os, "access", lambda path, mode: False)  # build in the cache, not the package
    stored, _ = built(ensure_default_kb())
    taught = [e for p in example_files(EXAMPLES_DIR) for e in read_file(p)]
    learned = [e for p in example_files(LEARNED_DIR) for e in read_file(p)]
    assert learned and all(e.origin == "simulated" and e.family and e.seed == 1000 for e in learned)
    assert [e.scene for e in stored] == [e.scene for e in taught + learned]


def test_the_shipped_examples_build(tmp_path):
    path = ensure_default_kb(tmp_path / "shipped.db", EXAMPLES_DIR)
    stored, _ = built(path)
    assert len(stored) >= len(example_files(EXAMPLES_DIR))
    assert all(e.scene for e in stored)


def test_a_current_prebuilt_db_in_a_read_only_package_is_used(tmp_path, monkeypatch, examples_dir):
    package = tmp_path / "package"
    package.mkdir()
    ensure_default_kb(package / "default.db", examples_dir)
    monkeypatch.setattr(default, "EXAMPLES_DIR", examples_dir)
    monkeypatch.setattr(default, "LEARNED_DIR", tmp_path / "no-learned")
    monkeypatch.setattr(default, "PACKAGE_DIR", package)
    monkeypatch.setattr(os, "access", lambda path, mode: False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    assert ensure_default_kb() == package / "default.db"
    assert not (tmp_path / "cache").exists()


def test_add_to_default_writes_a_new_file_and_rebuilds(tmp_path, examples_dir):
    path = tmp_path / "default.db"
    ensure_default_kb(path, examples_dir)
    new = make_example(5, scene='my "scene"/1', target="Object.5")
    first = add_to_default(new, examples_dir, path)
    second = add_to_default(new, examples_dir, path)
    assert (first.name, second.name) == ("my__scene__1-Object.5.toml", "my__scene__1-Object.5-2.toml")
    assert_same_example(read_file(first)[0], new)
    stored, _ = built(path)
    assert len(stored) == 5
    assert [e.target for e in stored] == ["Object.1", "Object.2", "Object.3", "Object.5", "Object.5"]
    assert not [p for p in examples_dir.iterdir() if p.name.startswith(".")]


def test_add_to_default_refuses_a_bad_example(tmp_path, examples_dir):
    with pytest.raises(KnowledgeBaseError, match="levels"):
        add_to_default(make_example(levels=[9] * 6), examples_dir, tmp_path / "d.db")
    assert len(example_files(examples_dir)) == 3


def test_a_default_that_cannot_be_built_is_a_knowledge_base_error(tmp_path):
    # Issue 10: no traceback when the cache folder cannot be made (a file stands where it would go).
    blocker = tmp_path / "cache"
    blocker.write_text("not a folder")
    with pytest.raises(KnowledgeBaseError, match=r"cannot build the default knowledge base at .*cache/analogy/default\.db"):
        ensure_default_kb(blocker / "analogy" / "default.db", EXAMPLES_DIR)
