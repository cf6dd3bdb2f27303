"""The shipped default knowledge base, rebuilt from the example text files in the repo.

The default knowledge base is reproducible from text: ``knowledge/examples/*.toml``
(one file per taught example in the :mod:`knowledge.textio` format), loaded in
sorted file-name order, then ``knowledge/learned/*.toml`` (examples learned by
``analogy learn`` on generated training scenes; ``knowledge/learned/reproduce.sh``
rebuilds them). :func:`ensure_default_kb` (re)builds the SQLite file
when it is missing, unreadable, or when the SHA-256 of the example files
(names and contents, plus the schema version) differs from the one stored in
its ``meta`` table. A build goes into a uniquely named temp file in the same
folder, then ``os.replace``: an interrupted build leaves no half file, and
concurrent builders each replace the file whole with the same content.

The built file uses a rollback journal (``journal_mode = delete``) rather than
WAL, so replacing it never strands a ``-wal`` file that belongs to the old one.
"""

from __future__ import annotations

import hashlib
import logging
import os
import re
import uuid
from pathlib import Path

from analogy.errors import KnowledgeBaseError
from analogy.fileio import write_bytes_new

from .store import SCHEMA_VERSION, KnowledgeBase, check_example
from .textio import dumps, read_file

log = logging.getLogger(__name__)

PACKAGE_DIR = Path(__file__).resolve().parent
#: The shipped example files, one taught example per ``*.toml``.
EXAMPLES_DIR = PACKAGE_DIR / "examples"
#: Examples learned from simulation on generated training scenes, loaded after the taught ones.
LEARNED_DIR = PACKAGE_DIR / "learned"
DEFAULT_NAME = "default.db"
#: ``meta`` key holding :func:`examples_hash` of the files a default KB was built from.
HASH_KEY = "examples_sha256"


def cache_dir() -> Path:
    """Per-user cache folder: ``$XDG_CACHE_HOME/analogy`` or ``~/.cache/analogy``."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "analogy"


def default_kb_path() -> Path:
    """``knowledge/default.db`` in the package folder, or in :func:`cache_dir` if that folder is not writable."""
    if os.access(PACKAGE_DIR, os.W_OK):
        return PACKAGE_DIR / DEFAULT_NAME
    return cache_dir() / DEFAULT_NAME


def example_files(examples_dir) -> list[Path]:
    """The ``*.toml`` files of ``examples_dir`` in sorted file-name order."""
    examples_dir = Path(examples_dir)
    if not examples_dir.is_dir():
        raise KnowledgeBaseError(f"examples folder {examples_dir} does not exist")
    return sorted((p for p in examples_dir.glob("*.toml") if p.is_file()), key=lambda p: p.name)


def examples_hash(files) -> str:
    """Hex SHA-256 of the schema version and every file's name and bytes, in the given order."""
    digest = hashlib.sha256(f"analogy default knowledge base, schema {SCHEMA_VERSION}\n".encode())
    for path in files:
        data = Path(path).read_bytes()
        digest.update(f"{Path(path).name}\0{len(data)}\0".encode("utf-8"))
        digest.update(data)
    return digest.hexdigest()


def stored_hash(path) -> str | None:
    """The examples hash a default KB at ``path`` was built from; None if missing or unreadable."""
    path = Path(path)
    if not path.is_file():
        return None
    try:
        with KnowledgeBase.open(path, create=False) as kb:
            return kb.get_meta(HASH_KEY)
    except KnowledgeBaseError as exc:
        log.warning("default knowledge base %s is unusable and will be rebuilt: %s", path, exc)
        return None


def build_kb(path, files, digest: str | None = None) -> Path:
    """Build a knowledge base of the examples in ``files`` (in order) at ``path``, atomically."""
    path = Path(path)
    examples = [example for f in files for example in read_file(f)]
    digest = digest or examples_hash(files)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex}.tmp")
    try:
        with KnowledgeBase.open(tmp) as kb:
            with kb.transaction():
                kb.add_many(examples)
                kb.set_meta(HASH_KEY, digest)
            kb.set_journal_mode("delete")
        os.replace(tmp, path)
    finally:
        for leftover in (tmp, Path(f"{tmp}-wal"), Path(f"{tmp}-shm"), Path(f"{tmp}-journal")):
            leftover.unlink(missing_ok=True)
    log.info("built default knowledge base %s from %d example files", path, len(files))
    return path


def ensure_default_kb(path=None, examples_dir=None) -> Path:
    """Path of an up-to-date default knowledge base, (re)building it if needed.

    path         : the database file; default :func:`default_kb_path` (a prebuilt,
                   current ``default.db`` in a read-only package folder is used as is)
    examples_dir : folder of ``*.toml`` example files; default ``knowledge/examples``

    Raises KnowledgeBaseError naming the example file at fault if one does not
    parse; an existing database is then left as it was.
    """
    shipped = examples_dir is None
    examples_dir = Path(examples_dir) if examples_dir is not None else EXAMPLES_DIR
    files = example_files(examples_dir)
    if shipped and LEARNED_DIR.is_dir():
        files += example_files(LEARNED_DIR)
    digest = examples_hash(files)
    if path is None:
        packaged = PACKAGE_DIR / DEFAULT_NAME
        if examples_dir.resolve() == EXAMPLES_DIR and stored_hash(packaged) == digest:
            return packaged
        path = default_kb_path()
    path = Path(path)
    if stored_hash(path) == digest:
        return path
    if not files:
        log.warning("no example files (*.toml) in %s: the default knowledge base is empty", examples_dir)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        return build_kb(path, files, digest)
    except OSError as exc:
        raise KnowledgeBaseError(
            f"cannot build the default knowledge base at {path}: {exc.strerror or exc}; give --kb FILE, "
            "or set XDG_CACHE_HOME to a folder you may write"
        ) from None


def example_file_name(example) -> str:
    """``<scene>-<target>.toml`` with anything but letters, digits, ``.``, ``_`` and ``-`` made ``_``."""
    stem = f"{example.scene}-{example.target}" if example.target else example.scene
    safe = re.sub(r"[^A-Za-z0-9._-]", "_", stem).strip("._") or "example"
    return f"{safe}.toml"


def add_to_default(example, examples_dir=None, path=None) -> Path:
    """Save ``example`` as a new file in the shipped examples folder and rebuild the default KB.

    The file is ``<scene>-<target>.toml`` (``-2``, ``-3``, ... appended when
    taken), written whole or not at all; it is loaded in file-name order like
    every other example file. Returns the new file's path.
    """
    examples_dir = Path(examples_dir) if examples_dir is not None else EXAMPLES_DIR
    if not examples_dir.is_dir():
        raise KnowledgeBaseError(f"examples folder {examples_dir} does not exist")
    check_example(example)
    text = dumps([example])
    base = example_file_name(example)[: -len(".toml")]
    data = text.encode("utf-8")
    for n in range(1, 10_000):
        target = examples_dir / (f"{base}.toml" if n == 1 else f"{base}-{n}.toml")
        if write_bytes_new(target, data):  # atomic and never overwrites: False if the name is taken
            break
    else:
        raise KnowledgeBaseError(f"no free file name for {base}.toml in {examples_dir}")
    ensure_default_kb(path, None if examples_dir.resolve() == EXAMPLES_DIR else examples_dir)
    return target
