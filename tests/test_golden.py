"""Pinned outputs: ``solve --json``, ``solve --verify --json`` and ``eval --json`` on the shipped scenes.

Each command's output is reduced to a SHA-256 digest stored in
``tests/golden/digests.json``. A refactoring must leave every digest as it is;
a change that is meant to change behaviour (new physics, new knowledge) updates
them on purpose, and says so in its commit::

    python -m tests.test_golden --update

The eval output names the knowledge base by its absolute path, which depends
on where the repository lies, so that one field is left out of its digest.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import sys
import tempfile
from pathlib import Path

import pytest

from tests.conftest import ROOT, SCENES

DIGESTS = ROOT / "tests" / "golden" / "digests.json"
SHIPPED = sorted(p.stem for p in SCENES.glob("*.toml"))


def commands() -> dict[str, tuple[str, ...]]:
    """Name -> argv of every pinned command (paths relative to the repository root)."""
    pinned = {}
    for name in SHIPPED:
        pinned[f"solve {name}"] = ("solve", f"scenes/{name}.toml", "--json")
        pinned[f"solve --verify {name}"] = ("solve", f"scenes/{name}.toml", "--verify", "--json", "--quiet")
    pinned["eval --leave-one-out --verify"] = (
        "eval", "scenes", "--leave-one-out", "--verify", "--json-file", "{out}", "--no-timings", "--quiet",
    )
    return pinned


def run(argv) -> str:
    """Output of ``analogy ARGV`` run in-process from the repository root.

    Standard output, or the file written where ARGV says ``{out}``.
    """
    import run as cli

    out, err = io.StringIO(), io.StringIO()
    cwd = os.getcwd()
    with tempfile.TemporaryDirectory() as folder:
        target = Path(folder) / "out.json"
        argv = [str(target) if a == "{out}" else a for a in argv]
        try:
            os.chdir(ROOT)
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                code = cli.main(argv)
        except SystemExit as exc:
            code = exc.code
        finally:
            os.chdir(cwd)
        if code not in (0, 1):
            raise AssertionError(f"analogy {' '.join(argv)} exited {code}: {err.getvalue()}")
        return target.read_text(encoding="utf-8") if "{out}" in argv or target.exists() else out.getvalue()


def digest(name: str, text: str) -> str:
    """SHA-256 of a command's output; eval's absolute ``kb`` path is left out."""
    if name.startswith("eval"):
        data = json.loads(text)
        data.pop("kb", None)
        text = json.dumps(data, indent=2)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


@pytest.mark.parametrize("name", sorted(commands()))
def test_output_is_pinned(name):
    expected = json.loads(DIGESTS.read_text(encoding="utf-8"))
    assert name in expected, f"no pinned digest for {name!r}: run python -m tests.test_golden --update"
    text = run(commands()[name])
    assert digest(name, text) == expected[name], (
        f"the output of 'analogy {' '.join(commands()[name])}' changed; if that is intended, "
        "run python -m tests.test_golden --update and say why in the commit"
    )


def update() -> None:
    """Recompute and write every digest."""
    digests = {name: digest(name, run(argv)) for name, argv in sorted(commands().items())}
    DIGESTS.parent.mkdir(parents=True, exist_ok=True)
    DIGESTS.write_text(json.dumps(digests, indent=2) + "\n", encoding="utf-8")
    print(f"wrote {len(digests)} digests to {DIGESTS}")


if __name__ == "__main__":
    if sys.argv[1:] != ["--update"]:
        sys.exit("usage: python -m tests.test_golden --update")
    sys.path.insert(0, str(ROOT))
    update()
