"""analogy generate: the --turn, --tilt, --as-cloud, --masses and --settle options."""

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


def test_masses_real_by_default_and_solid600_on_request(capsys, tmp_path):
    """--masses real (the default) writes each loose object's mass; solid600 writes none (the old scenes)."""
    assert cli(capsys, "generate", "bread-bin", tmp_path / "real", "--count", "1", "--seed", "4", "--quiet")[0] == 0
    assert cli(capsys, "generate", "bread-bin", tmp_path / "solid", "--count", "1", "--seed", "4",
               "--masses", "solid600", "--quiet")[0] == 0
    real = tomllib.loads((tmp_path / "real" / "bread-bin-4-0000.toml").read_text(encoding="utf-8"))
    solid = tomllib.loads((tmp_path / "solid" / "bread-bin-4-0000.toml").read_text(encoding="utf-8"))
    masses = [t["mass"] for t in real["physics"]["objects"].values()]
    assert masses and all(0.005 < kg < 0.2 for kg in masses)  # slices of bread: grams, not kilograms
    assert real["meta"]["masses"] == "real" and "physics" not in solid and "masses" not in solid["meta"]


def test_an_unknown_masses_option_is_a_usage_error(capsys, tmp_path):
    assert run.main(["generate", "all", str(tmp_path), "--masses", "heavy"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "heavy" in err and err.count("\n") == 1


def test_settle_checks_each_scene_in_physics_and_keeps_those_at_rest(capsys, tmp_path):
    """All nine families, one scene each (jenga and the Kiva families included): each comes to rest, so
    --settle writes the same bytes as without it (tests/pipeline/test_generating.py redraws one that does
    not)."""
    plain, settled = tmp_path / "plain", tmp_path / "settled"
    assert cli(capsys, "generate", "all", plain, "--count", "9", "--seed", "4", "--quiet")[0] == 0
    code, out, _ = cli(capsys, "generate", "all", settled, "--count", "9", "--seed", "4", "--settle", "--quiet")
    assert code == 0 and out == f"wrote 9 scene(s) to {settled}\n"
    written = sorted(p.name for p in plain.iterdir())
    assert written == sorted(p.name for p in settled.iterdir()) and len(written) >= 9 * 2
    for name in written:
        assert (plain / name).read_bytes() == (settled / name).read_bytes(), name
