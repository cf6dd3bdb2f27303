"""Exceptions of the analogy engine.

Every failure a user can cause raises a subclass of :class:`AnalogyError`, one
class per kind of bad input, each carrying where it came from:

- :class:`SceneFileError`, :class:`TaskFileError`, :class:`WeightsFileError`
  (all :class:`FileError`): a file and, where known, its line;
- :class:`UnknownObjectError`: a name the scene does not hold, with the valid ones;
- :class:`KnowledgeBaseError`: a knowledge base file or entry;
- :class:`BadValueError`: a value out of range or of the wrong kind (library code);
- :class:`UsageError`: a command-line value (the command line only).

The CLI turns these into one line ``error: ...`` and exit code 2; anything
else is a bug.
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


class AnswersFileError(FileError):
    """A teach answers file (``teach --answers``) holds an answer the dialogue refuses."""


class UnknownObjectError(AnalogyError):
    """A name was asked for that the scene does not hold; lists the valid names."""

    def __init__(self, name: str, valid, where: str = "the scene"):
        self.name = name
        self.valid = list(valid)
        shown = ", ".join(self.valid) if self.valid else "(none)"
        super().__init__(f"no object named {name!r} in {where}; valid names: {shown}")


class NoGoalError(TaskFileError):
    """The task names no target or no face to expose, so nothing can be verified."""


class GoalAlreadyMetError(TaskFileError):
    """The goal already holds in the untouched scene, so the task file cannot be right."""


class KnowledgeBaseError(AnalogyError):
    """A knowledge base file is unreadable, of an unknown schema, or an entry is missing."""


class BadValueError(AnalogyError, ValueError):
    """A value given to the library is out of range or of the wrong kind (a unit, a face, a stroke)."""


class WeightsFileError(FileError):
    """A scorer weights file (TOML) is missing, malformed or has unknown keys."""


class UsageError(BadValueError):
    """A command-line value is not acceptable (raised by the command line only)."""
