"""--json means one thing in every command: JSON on standard output, nothing else there."""

from __future__ import annotations

import json

import pytest

from tests.conftest import ROOT, SCENES
from tests.test_cli import cli

EXAMPLE = ROOT / "knowledge" / "examples" / "books-shelf-Object.3.toml"


@pytest.fixture
def kb(tmp_path, capsys):
    path = tmp_path / "k.db"
    assert cli(capsys, "kb", "import", EXAMPLE, "--kb", path)[0] == 0
    return path


@pytest.mark.parametrize(
    "argv",
    [
        ("solve", SCENES / "bread.toml", "--json"),
        ("solve", SCENES / "bread.toml", "--json", "--verify", "--ops", "pull"),
        ("inspect", SCENES / "bread.toml", "--json"),
        ("kb", "list", "--json"),
        ("kb", "show", "1", "--json"),
        ("eval", SCENES / "bread.toml", SCENES / "bread-2.toml", "--json"),
    ],
    ids=["solve", "solve-verify", "inspect", "kb-list", "kb-show", "eval"],
)
def test_json_output_is_one_json_document(capsys, kb, argv):
    code, out, _ = cli(capsys, *argv, "--kb", kb) if argv[0] in ("solve", "kb", "eval") else cli(capsys, *argv)
    assert code in (0, 1)
    json.loads(out)  # the whole of standard output is the document


def test_eval_json_on_stdout_equals_the_json_file(capsys, kb, tmp_path):
    suite = (SCENES / "bread.toml", SCENES / "bread-2.toml")
    _, printed, _ = cli(capsys, "eval", *suite, "--kb", kb, "--json", "--no-timings")
    code, table, _ = cli(capsys, "eval", *suite, "--kb", kb, "--json-file", tmp_path / "e.json", "--no-timings")
    assert code == 0 and "Evaluation of 2 scenes" in table
    assert printed == (tmp_path / "e.json").read_text(encoding="utf-8")


def test_kb_show_json_and_toml(capsys, kb, tmp_path):
    _, out, _ = cli(capsys, "kb", "show", "1", "--kb", kb, "--json")
    shown = json.loads(out)
    assert shown["id"] == 1 and shown["scene"] == "books-shelf" and set(shown["operations"]) == {"push", "pull", "spatula"}
    _, toml_text, _ = cli(capsys, "kb", "show", "1", "--kb", kb, "--toml")
    (tmp_path / "one.toml").write_text(toml_text, encoding="utf-8")
    assert cli(capsys, "kb", "import", tmp_path / "one.toml", "--kb", tmp_path / "again.db")[0] == 0
    _, again, _ = cli(capsys, "kb", "show", "1", "--kb", tmp_path / "again.db", "--json")
    assert json.loads(again) == shown


def test_eval_oracle_runs_the_dense_search_alone(capsys):
    code, out, err = cli(capsys, "eval", SCENES / "bread.toml", "--oracle", "--ops", "pull", "--json", "--quiet")
    assert code == 0, err
    data = json.loads(out)
    assert data["mode"] == "oracle" and data["settings"] == {"oracle": "search", "oracle_budget": 972, "until_feasible": False}
    assert data["scenes"][0]["pull"]["success_with_fallback"] is True and data["scenes"][0]["first_action"] is None
    code, _, err = cli(capsys, "eval", SCENES / "bread.toml", "--oracle", "--baseline", "fixed")
    assert code == 2 and err.startswith("error: the oracle is the dense search alone")
    code, _, err = cli(capsys, "eval", SCENES / "bread.toml", "--oracle", "--leave-one-out")
    assert code == 2 and "not allowed with" in err
