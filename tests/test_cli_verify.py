"""solve --verify and teach --verify end to end on shipped scenes (real pybullet)."""

from __future__ import annotations

import json
import shutil

import pytest

from tests.conftest import ROOT, SCENES
from tests.test_cli import cli

EXAMPLES = ROOT / "knowledge" / "examples"


@pytest.fixture
def kb(tmp_path, capsys):
    """Knowledge of books-shelf and cans-shelf only, in a temp file."""
    path = tmp_path / "k.db"
    for name in ("books-shelf-Object.3.toml", "cans-shelf-Object.3.toml"):
        assert cli(capsys, "kb", "import", EXAMPLES / name, "--kb", path)[0] == 0
    return path


def copy_scene(name, folder, task_text=None):
    """Copy a shipped scene (obj, mtl, toml) into ``folder``; optionally replace its task file."""
    for suffix in (".obj", ".mtl", ".toml"):
        shutil.copy(SCENES / f"{name}{suffix}", folder / f"{name}{suffix}")
    if task_text is not None:
        (folder / f"{name}.toml").write_text(task_text)
    return folder / f"{name}.obj"


def test_solve_verify_json_reports_trials_and_results(capsys, kb):
    code, out, err = cli(capsys, "solve", SCENES / "bread.obj", "--kb", kb, "--verify", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert set(data["result"]) == {"push", "pull", "spatula"}
    pull = data["result"]["pull"]
    assert pull is not None and pull["rank"] >= 1 and len(pull["point"]) == 3 and len(pull["vector"]) == 3
    verified = [c for c in data["candidates"] if "verification" in c]
    assert verified
    trial = next(iter(verified[0]["verification"].values()))
    assert set(trial) >= {"success", "reason", "exposed", "moved", "final_poses", "released"}
    assert set(trial["final_poses"]) == {f"Object.{i}" for i in range(1, 9)}
    pose = trial["final_poses"]["Object.3"]
    assert len(pose["position"]) == 3 and len(pose["quaternion"]) == 4
    # Fallback stops at the first success per operation: no trials after it.
    pulls = [t for t in data["trials"] if t["op"] == "pull"]
    assert pulls[-1]["rank"] == pull["rank"] and pulls[-1]["success"]
    assert not any(t["success"] for t in pulls[:-1])


def test_solve_verify_is_byte_for_byte_deterministic(capsys, kb):
    argv = ("solve", SCENES / "cans-shelf.obj", "--kb", kb, "--verify", "--json", "--ops", "push,pull")
    first = cli(capsys, *argv)[1]
    second = cli(capsys, *argv)[1]
    assert first == second and json.loads(first)["result"]["pull"] is not None


def test_verify_all_simulates_every_candidate(capsys, kb):
    code, out, _ = cli(capsys, "solve", SCENES / "bread.obj", "--kb", kb, "--verify", "--verify-all", "--ops", "pull", "--json")
    data = json.loads(out)
    assert len([t for t in data["trials"] if t["op"] == "pull"]) == len(data["candidates"])


def test_exit_1_when_no_operation_succeeds(capsys, tmp_path):
    db = tmp_path / "k.db"
    assert cli(capsys, "kb", "import", EXAMPLES / "books-shelf-Object.3.toml", "--kb", db)[0] == 0
    # books-shelf has no spatula and no push: nothing to try, so nothing succeeds.
    code, out, _ = cli(capsys, "solve", SCENES / "bread.obj", "--kb", db, "--verify", "--ops", "spatula,push")
    assert code == 1
    assert "no suggestion for this operation" in out and "no candidate succeeded" not in out


def test_render_writes_a_picture_per_trial_and_a_contact_sheet(capsys, kb, tmp_path):
    folder = tmp_path / "renders"
    code, out, err = cli(capsys, "solve", SCENES / "cans-shelf.obj", "--kb", kb, "--verify", "--verify-all", "--ops", "pull",
                         "--render", folder, "--quiet", "--json")
    assert code == 0, err
    trials = json.loads(out)["trials"]
    pictures = sorted(folder.glob("cans-shelf-rank*-pull.png"))
    assert len(pictures) == len(trials) > 1
    sheet = folder / "cans-shelf-trials.png"
    assert sheet.is_file()
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in [*pictures, sheet])


def test_render_writes_one_file_per_trial_even_for_a_candidate_tried_again_adapted(capsys, tmp_path):
    # books-shelf-2's pushes all fail: after the candidates, some are tried again adapted, one of them twice
    folder = tmp_path / "renders"
    code, out, err = cli(capsys, "solve", SCENES / "books-shelf-2.toml", "--verify", "--ops", "push", "--budget", "7",
                         "--render", folder, "--quiet", "--json")
    assert code == 1, err
    data = json.loads(out)
    names, adapted = [], {}
    for t in data["trials"]:
        if "adapted" in t:
            adapted[t["rank"]] = adapted.get(t["rank"], 0) + 1
        names.append(f"rank{t['rank']}-push" + (f"-a{adapted[t['rank']]}" if "adapted" in t else ""))
    twice = [rank for rank, count in adapted.items() if count >= 2]
    assert twice, data["trials"]
    rank = twice[0]
    assert {f"rank{rank}-push", f"rank{rank}-push-a1", f"rank{rank}-push-a2"} <= set(names)  # once named alike, later ones overwrote
    expected = {f"books-shelf-2-{name}.png" for name in names} | {"books-shelf-2-trials.png"}
    assert {p.name for p in folder.iterdir()} == expected and len(expected) == len(data["trials"]) + 1
    assert sorted(data["images"]) == sorted(str(folder / name) for name in expected)


def test_inspect_render_draws_the_scene(capsys, tmp_path):
    from tests.sim.test_render import read_png

    code, out, err = cli(capsys, "inspect", SCENES / "bread.obj", "--render", tmp_path / "pictures")
    assert code == 0 and err == f"wrote {tmp_path / 'pictures' / 'bread.png'}\n" and "Object.1" in out
    image = read_png((tmp_path / "pictures" / "bread.png").read_bytes())
    assert image.shape[1] == 800 and image.shape[0] > 600  # the scene under a title line
    code, _, err = cli(capsys, "inspect", SCENES / "bread.obj", "--render", tmp_path / "x.png")  # issue 19: a folder now
    assert code == 2 and "--render takes a folder now, as for solve and simulate" in err


def test_save_stores_the_first_successes_as_a_simulated_example(capsys, kb):
    code, _, err = cli(capsys, "solve", SCENES / "bread.obj", "--kb", kb, "--verify", "--save", "--quiet")
    assert code == 0 and "saved as example" in err
    listed = json.loads(cli(capsys, "kb", "list", "--kb", kb, "--json")[1])
    saved = listed[-1]
    assert saved["scene"] == "bread" and saved["origin"] == "simulated" and "pull" in saved["operations"]
    shown = cli(capsys, "kb", "show", str(saved["id"]), "--kb", kb)[1]
    assert "confirmed by simulation" in shown


def test_verify_flags_need_verify(capsys, kb):
    code, _, err = cli(capsys, "solve", SCENES / "bread.obj", "--kb", kb, "--save")
    assert code == 2 and "--save needs --verify" in err


def test_task_without_goal_is_exit_2(capsys, kb, tmp_path):
    text = (SCENES / "bread.toml").read_text().replace('expose = ["right", "left"]', "expose = []")
    assert "expose = []" in text
    scene = copy_scene("bread", tmp_path, text)
    code, _, err = cli(capsys, "solve", scene, "--kb", kb, "--verify")
    assert code == 2 and "no goal" in err


def test_static_target_is_exit_2(capsys, kb):
    code, _, err = cli(capsys, "solve", SCENES / "bread.obj", "--kb", kb, "--verify", "--target", "Object.1")
    assert code == 2 and "static" in err


def test_expose_naming_no_face_is_exit_2(capsys, kb, tmp_path):
    text = (SCENES / "bread.toml").read_text().replace('expose = ["right", "left"]', 'expose = ["sideways"]')
    scene = copy_scene("bread", tmp_path, text)
    code, _, err = cli(capsys, "solve", scene, "--kb", kb, "--verify")
    assert code == 2 and "'sideways'" in err and "faces are" in err


def test_unknown_op_is_exit_2(capsys, kb):
    code, _, err = cli(capsys, "solve", SCENES / "bread.obj", "--kb", kb, "--verify", "--ops", "poke")
    assert code == 2 and "poke" in err


def test_teach_verify_asks_per_failing_operation_keep_redo_or_drop(capsys, tmp_path):
    answers = tmp_path / "a.answers"
    answers.write_text("none\nfront\n0, -1, 0\nnone\nk\ny\n")  # pulls the slice down into the bin's floor; keep it
    code, out, _ = cli(capsys, "teach", SCENES / "bread.toml", "--answers", answers, "--kb", tmp_path / "t.db", "--verify")
    assert code == 0
    assert "pull fails in simulation (" in out and "redo it, keep it anyway, or drop it? [r/k/d]: k" in out
    assert "-> point (" in out and "mm, on the front face of Object.3" in out  # echoed right after the answer
    assert "-> vector (0, -1, 0) = -y, out of the bottom face" in out
    assert "pull kept" in out and "saved as example" in out


def test_teach_verify_redo_asks_that_operation_again_and_checks_again(capsys, tmp_path):
    from pipeline import open_knowledge

    answers = tmp_path / "a.answers"
    # The first pull drags the slice down into the bin; the redo is the shipped one (knowledge/teach/bread.answers).
    answers.write_text("none\nfront\n0, -1, 0\nnone\nr\nfront 0.5 0.8\n0, 0, 1\ny\n")
    db = tmp_path / "t.db"
    code, out, _ = cli(capsys, "teach", SCENES / "bread.toml", "--answers", answers, "--kb", db, "--verify")
    assert code == 0, out
    assert out.count("physics: pull") == 2 and "physics: pull succeeds" in out
    with open_knowledge(db) as kb:
        (example,) = kb.examples()
    assert list(example.operations["pull"].vector) == [0, 0, 1]


def test_a_bad_answer_names_the_answers_file_and_line(capsys, tmp_path):
    answers = tmp_path / "a.answers"
    answers.write_text("# push\nnone\n# pull\nfront\nsideways\n")
    code, _, err = cli(capsys, "teach", SCENES / "bread.toml", "--answers", answers, "--kb", tmp_path / "t.db")
    assert code == 2 and err.startswith(f"error: {answers}:5: pull vector") and "'sideways'" in err
    answers.write_text("none\n")
    code, _, err = cli(capsys, "teach", SCENES / "bread.toml", "--answers", answers, "--kb", tmp_path / "t.db")
    assert code == 2 and err.startswith(f"error: {answers}: the answers ended")


def test_a_mesh_without_a_task_file_takes_its_goal_and_furniture_from_the_command_line(capsys, kb, tmp_path):
    for suffix in (".obj", ".mtl"):
        shutil.copy(SCENES / f"bread{suffix}", tmp_path / f"bread{suffix}")
    mesh = tmp_path / "bread.obj"
    solve = ["solve", mesh, "--target", "Object.3", "--kb", kb, "--verify", "--ops", "pull", "--quiet"]
    code, _, err = cli(capsys, *solve)
    assert code == 2 and "give them with --expose FACES" in err and "bread.toml" in err
    code, _, err = cli(capsys, *solve, "--expose", "right,lfet")
    assert code == 2 and "'lfet' is not a face to expose; did you mean left?" in err
    code, _, err = cli(capsys, *solve, "--expose", "right,left", "--expose-mode", "al")
    assert code == 2 and "did you mean all?" in err
    code, _, err = cli(capsys, *solve, "--expose", "right,left", "--static", "Object.1,Objekt.2")
    assert code == 2 and "'Objekt.2'" in err and "Object.2" in err
    # bread.toml's goal and furniture, given on the command line: the same trials as with the task file
    furniture = "Object.1,Object.2,Object.6,Object.7,Object.8"
    code, out, err = cli(capsys, *solve, "--expose", "right,left", "--expose-mode", "all", "--static", furniture, "--json")
    assert code == 0, err
    given = json.loads(out)["trials"]
    task = SCENES / "bread.toml"
    code, out, _ = cli(capsys, "solve", task, "--kb", kb, "--verify", "--ops", "pull", "--quiet", "--json")
    assert [(t["rank"], t["success"], t["reason"]) for t in given] == \
        [(t["rank"], t["success"], t["reason"]) for t in json.loads(out)["trials"]]
    # --expose overrides the task file's goal (right and left): the check looks at the bottom instead
    code, out, _ = cli(capsys, "solve", task, "--kb", kb, "--verify", "--ops", "pull", "--quiet", "--json",
                       "--expose", "bottom", "--budget", "1")
    reason = json.loads(out)["trials"][0]["reason"]
    assert "bottom exposed" in reason and "right" not in reason


def test_the_goal_options_are_in_the_help(capsys):
    for command in ("solve", "simulate", "view", "teach"):
        with pytest.raises(SystemExit):
            cli(capsys, command, "--help")
        out = capsys.readouterr().out
        assert "--expose FACES" in out and "--expose-mode {all,any}" in out and "--static NAMES" in out, command


def test_teach_verify_needs_a_goal(capsys, tmp_path):
    text = (SCENES / "bread.toml").read_text().replace('expose = ["right", "left"]', "expose = []")
    scene = copy_scene("bread", tmp_path, text)
    answers = tmp_path / "a.answers"
    answers.write_text("none\nnone\nnone\ny\n")
    code, _, err = cli(capsys, "teach", scene, "--answers", answers, "--kb", tmp_path / "t.db", "--verify")
    assert code == 2 and "no goal" in err


SHIPPED = sorted(p.stem for p in SCENES.glob("*.toml"))

#: Shipped scenes where no operation of the shipped knowledge reaches the goal under the honest physics
#: (issue 8) with the scenes' real masses (issue 21): box-corner's 13.2 kg box (a half-packed 600 mm cube)
#: needs 65 N to slide on its floor, over the 50 N drive, and 45.7 N of pull to tip away from its walls,
#: over the 40 mm cup's 37.7 N (statics: tests/test_shipped_knowledge.py, knowledge/teach/box-corner.answers).
#: (box-corner-3 was here at 10.8 kg; its real 1.44 kg box comes out with the taught pull.)
NOTHING_WORKS = {"box-corner"}


@pytest.mark.parametrize("name", SHIPPED)
def test_solve_verify_on_every_shipped_scene_with_the_shipped_knowledge(capsys, name):
    code, out, err = cli(capsys, "solve", SCENES / f"{name}.obj", "--verify", "--json", "--quiet")
    if name in NOTHING_WORKS:
        assert code == 1 and not any(r for r in json.loads(out)["result"].values()), err
        return
    assert code == 0, err
    data = json.loads(out)
    successes = {op: r for op, r in data["result"].items() if r is not None}
    assert successes, data["trials"]
    # Each reported success is a trial that succeeded, with that rank.
    for op, r in successes.items():
        assert any(t["op"] == op and t["rank"] == r["rank"] and t["success"] for t in data["trials"])


def test_render_into_a_file_is_refused_before_anything_is_simulated(capsys, kb, tmp_path):
    taken = tmp_path / "not-a-folder"
    taken.write_text("")
    code, out, err = cli(capsys, "solve", SCENES / "bread.obj", "--kb", kb, "--verify", "--render", taken)
    assert code == 2 and out == ""
    assert err == f"error: {taken}: is not a folder\n"


def test_solve_verify_all_names_the_repeated_suggestions(capsys):
    """Mirror-image rotations of books-shelf's centred pull repeat a suggestion: simulated once, named."""
    code, out, err = cli(capsys, "solve", SCENES / "books-shelf.toml", "--verify", "--verify-all", "--ops", "pull",
                         "--quiet")
    assert code == 0, err
    line = next(x for x in out.splitlines() if "not simulated again" in x)
    repeated = [int(r) for r in line.split(":", 1)[1].replace("pull rank", "").replace("(= rank", "").replace(")", "")
                .replace(",", " ").split()]
    pairs = list(zip(repeated[::2], repeated[1::2]))
    trial_ranks = [int(x.split()[2]) for x in out.splitlines() if x.strip().startswith(("ok", "FAIL"))]
    assert pairs and all(r not in trial_ranks and same in trial_ranks for r, same in pairs)
    code, out, err = cli(capsys, "solve", SCENES / "books-shelf.toml", "--verify", "--verify-all", "--ops", "pull",
                         "--json")
    same_as = {c["rank"]: c["same_as"]["pull"] for c in json.loads(out)["candidates"] if "same_as" in c}
    assert same_as == dict(pairs)
