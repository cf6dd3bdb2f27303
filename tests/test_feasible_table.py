"""benchmarks/feasible_table.py: which scenes count as feasible, and the rates over them."""

from __future__ import annotations

import importlib.util
import json

from tests.conftest import ROOT


def _table():
    spec = importlib.util.spec_from_file_location("feasible_table", ROOT / "benchmarks" / "feasible_table.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _op(top1: bool, fallback: bool) -> dict:
    return {"top1_success": top1, "success_with_fallback": fallback, "trials": 1}


def _scene(name: str, analogy: tuple, baselines: dict | None = None) -> dict:
    row = {"scene": name, "push": _op(*analogy), "pull": _op(False, False)}
    if baselines:
        row["baselines"] = {b: {"push": _op(*r)} for b, r in baselines.items()}
    return row


def _write(path, scenes) -> str:
    path.write_text(json.dumps({"scenes": scenes}))
    return str(path)


def test_a_scene_is_feasible_when_any_method_in_any_file_solved_it(tmp_path, capsys):
    universe = _write(tmp_path / "u.json", [_scene(n, (False, False)) for n in "abcd"])
    rows = _write(tmp_path / "r.json", [
        _scene("a", (True, True), {"fixed": (False, False)}),
        _scene("b", (False, True), {"fixed": (True, True)}),
        _scene("c", (False, False), {"fixed": (False, False)}),
        _scene("d", (False, False), {"fixed": (False, False)}),
        _scene("e", (True, True)),  # outside the universe: never counted
    ])
    proof = _write(tmp_path / "p.json", [
        _scene("c", (False, False), {"search": (False, True)}),
        _scene("d", (False, False), {"search": (False, False)}),
    ])
    assert _table().main(["--universe", universe, f"run={rows}", "--proof", proof]) == 0
    out = capsys.readouterr().out
    assert out.startswith("3 of 4 scenes shown feasible") and "1 unsolved, of which the dense search ran on 1" in out
    assert "lower bound" not in out
    assert "| run | 1/3 33%" in out and "| 2/3 67%" in out  # a top-1, a and b with fallback, of a b c
    assert "| baseline fixed (run) | 1/3 33%" in out


def test_unsolved_scenes_the_search_never_saw_make_the_count_a_lower_bound(tmp_path, capsys):
    universe = _write(tmp_path / "u.json", [_scene(n, (False, False)) for n in "ab"])
    rows = _write(tmp_path / "r.json", [_scene("a", (True, True)), _scene("b", (False, False))])
    assert _table().main(["--universe", universe, f"run={rows}"]) == 0
    assert "ran on 0 (and failed" in (out := capsys.readouterr().out) and "lower bound" in out
