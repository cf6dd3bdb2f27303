"""Fixtures of the knowledge tests: a fresh temp-file knowledge base, the original's database."""

from __future__ import annotations

import pytest

from knowledge.store import KnowledgeBase


@pytest.fixture
def kb(tmp_path):
    """A new, empty knowledge base in a temp file."""
    with KnowledgeBase.open(tmp_path / "kb.db") as base:
        yield base


@pytest.fixture
def legacy_db(reference):
    """The original tool's all_scenes.db (skips when the reference data is absent)."""
    path = reference / "knowledge" / "all_scenes.db"
    if not path.is_file():
        pytest.skip("reference all_scenes.db is not present")
    return path
