"""analogy generate: the --turn, --tilt and --as-cloud options."""

from __future__ import annotations

import tomllib

import run


def cli(capsys, *argv):
    code = run.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_turn_any_tilt_and_clouds(capsys, tmp_path):
    code, out, _ = cli(capsys, "generate", "books-shelf", tmp_path, "--count", "3", "--seed", "3",
                       "--turn", "any", "--tilt", "--as-cloud", "--quiet")
    assert code == 0 and out == f"wrote 3 scene(s) to {tmp_path}\n"
    for i in range(3):
        stem = tmp_path / f"books-shelf-3-{i:04d}"
        meta = tomllib.loads(stem.with_suffix(".toml").read_text(encoding="utf-8"))["meta"]
        assert meta["turn"] == "any" and meta["tilt"] is True
        assert stem.with_suffix(".ply").read_bytes().startswith(b"ply\nformat binary_little_endian 1.0\n")


def test_defaults_write_no_cloud_and_quarter_turns(capsys, tmp_path):
    assert cli(capsys, "generate", "cans-shelf", tmp_path, "--count", "2", "--quiet")[0] == 0
    assert not list(tmp_path.glob("*.ply"))
    meta = tomllib.loads((tmp_path / "cans-shelf-0-0000.toml").read_text(encoding="utf-8"))["meta"]
    assert meta["quarter_turns"] in (0, 1, 2, 3) and "turn" not in meta and "tilt" not in meta


def test_an_unknown_turn_is_a_usage_error(capsys, tmp_path):
    assert run.main(["generate", "all", str(tmp_path), "--turn", "sideways"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "sideways" in err and err.count("\n") == 1
