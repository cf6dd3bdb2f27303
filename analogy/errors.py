"""Exceptions of the analogy engine.

Every failure a user can cause (a bad file, an unknown name, a malformed
answer) raises a subclass of :class:`AnalogyError`. The CLI turns these into
one line ``error: ...`` and exit code 2; anything else is a bug.
"""

from __future__ import annotations


class AnalogyError(Exception):
    """Base class: a problem with the user's input, reported without traceback."""


class FileError(AnalogyError):
    """An input file is wrong; the message names the file and, where known, the line."""

    def __init__(self, path, message: str, line: int | None = None):
        self.path = str(path)
        self.line = line
        self.reason = message
        where = f"{self.path}:{line}" if line is not None else self.path
        super().__init__(f"{where}: {message}")


class SceneFileError(FileError):
    """A scene file (OBJ, MTL, STL, ...) is missing, malformed or unusable."""


class TaskFileError(FileError):
    """A task file (TOML beside a scene) does not parse or does not fit the scene."""


class UnknownObjectError(AnalogyError):
    """A name was asked for that the scene does not hold; lists the valid names."""

    def __init__(self, name: str, valid, where: str = "the scene"):
        self.name = name
        self.valid = list(valid)
        shown = ", ".join(self.valid) if self.valid else "(none)"
        super().__init__(f"no object named {name!r} in {where}; valid names: {shown}")


class KnowledgeBaseError(AnalogyError):
    """A knowledge base file is unreadable, of an unknown schema, or an entry is missing."""


class UsageError(AnalogyError):
    """A command-line value or an interactive answer is not acceptable."""
