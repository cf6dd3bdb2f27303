"""The knowledge base: taught examples in one SQLite file, text export, the original's import.

- :mod:`knowledge.store`    :class:`KnowledgeBase` (open, add, examples, remove, ...)
- :mod:`knowledge.legacy`   :func:`import_legacy` of the original tool's ``all_scenes.db``
- :mod:`knowledge.textio`   TOML text export and import that round-trips exactly
- :mod:`knowledge.default`  the shipped default knowledge base, built from ``knowledge/examples/*.toml``
"""

from __future__ import annotations

from .default import add_to_default, default_kb_path, ensure_default_kb
from .legacy import import_legacy, read_legacy
from .store import SCHEMA_VERSION, KnowledgeBase
from .textio import dumps, export_file, import_file, loads

__all__ = [
    "KnowledgeBase",
    "SCHEMA_VERSION",
    "add_to_default",
    "default_kb_path",
    "dumps",
    "ensure_default_kb",
    "export_file",
    "import_file",
    "import_legacy",
    "loads",
    "read_legacy",
]
