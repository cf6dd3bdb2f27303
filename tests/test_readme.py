"""The README's promises that code can check: its Python example runs, its commands are the parser's, its
links lead somewhere. The glossary (docs/knowledge.md) and the synopses (docs/cli.md) are checked in test_docs.py."""

from __future__ import annotations

import re
import subprocess
import sys

from analogy.rotations import glossary
from tests.conftest import ROOT

README = (ROOT / "README.md").read_text(encoding="utf-8")


def first_block(language: str) -> str:
    match = re.search(rf"```{language}\n(.*?)```", README, re.S)
    assert match, f"the README has no ```{language} block"
    return match.group(1)


def test_the_first_python_block_runs_as_written_from_the_repository_root():
    code = first_block("python")
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    # The ranked candidate, then one line per trial: rank, op, success, reason.
    assert lines[0].split()[0] == "1"
    trials = [line.split(maxsplit=3) for line in lines[1:]]
    assert trials and all(t[1] == "pull" and t[2] in ("True", "False") for t in trials)


def test_the_solve_output_shown_is_the_programs_own():
    """Every line of the README's ```text block of `analogy solve scenes/books-shelf-2.toml --verify` is a
    line the program prints for it, in the same order (``...`` marks lines left out): a change of
    knowledge or trial order that changes the output must change the README too."""
    shown = [line for line in first_block("text").splitlines() if line != "..."]
    assert shown[0].startswith("books-shelf-2: target")
    result = subprocess.run([sys.executable, "run.py", "solve", "scenes/books-shelf-2.toml", "--verify", "--quiet"],
                            cwd=ROOT, capture_output=True, text=True, timeout=300)
    printed = result.stdout.splitlines()
    missing = [line for line in shown if line not in printed]
    assert not missing, f"the README shows lines the program does not print: {missing[:3]}"
    at = [printed.index(line) for line in shown]
    assert at == sorted(at), "the README shows the program's lines in another order"


def test_the_readme_is_a_short_guide():
    assert len(README.splitlines()) <= 250, "the README is a newcomer's guide: the details belong in docs/"


def _anchors(page) -> set[str]:
    """GitHub's anchors of a Markdown page's headings: lower case, punctuation dropped, spaces to hyphens."""
    titles = re.findall(r"^#+ (.+)$", page.read_text(encoding="utf-8"), re.M)
    return {re.sub(r"[^\w\- ]", "", title.lower()).replace(" ", "-") for title in titles}


def test_every_relative_link_of_the_readme_and_docs_leads_somewhere():
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for target, anchor in re.findall(r"\]\(([^)#:]*)(?:#([^)]*))?\)", page.read_text(encoding="utf-8")):
            path = page.parent / target if target else page
            assert path.exists(), f"{page.relative_to(ROOT)} links to {target}, which is missing"
            if anchor and path.suffix == ".md":
                assert anchor in _anchors(path), f"{page.relative_to(ROOT)} links to {target}#{anchor}: no such heading"


def test_the_readme_lists_every_command_as_the_parser_has_it():
    from tests.test_docs import COMMANDS_BEGIN, COMMANDS_END, UPDATE, _parser, updated_readme

    assert COMMANDS_BEGIN in README and COMMANDS_END in README, "the README has lost its generated list of commands"
    assert updated_readme(README, _parser()) == README, f"the README's list of commands has drifted: run {UPDATE}"


def test_solve_help_lists_every_rotation(capsys):
    import pytest

    import run

    with pytest.raises(SystemExit):
        run.main(["solve", "--help"])
    out = capsys.readouterr().out
    for line in glossary():
        assert line in out
