"""Generated scenes checked in physics (pipeline.generating, ``analogy generate --settle``): a scene
pybullet cannot bring to rest is drawn again, the others are written as they always were."""

from __future__ import annotations

import pytest

from analogy.errors import AnalogyError
from analogy.generate.scenes import MAX_SETTLE_REDRAWS, generate, generate_scene, write_scene
from pipeline.generating import not_at_rest


def test_a_scene_that_does_not_come_to_rest_is_named_and_its_redraw_does(tmp_path):
    """freezer-stack-9101-0102 (the round of 47135d8's error row): a pizza box rocking faster at each
    window of settling. Drawn once more, the scene (another layout) comes to rest, and says so."""
    first, again = tmp_path / "first", tmp_path / "again"
    first.mkdir(), again.mkdir()
    refused = write_scene(generate_scene("freezer-stack", 9101, 102), first)
    why = not_at_rest(refused)
    assert why is not None and "not at rest" in why and "Object.8" in why
    redrawn = write_scene(generate_scene("freezer-stack", 9101, 102, redraws=1), again)
    assert not_at_rest(redrawn) is None
    text = redrawn.read_text(encoding="utf-8")
    assert "settle_redraws = 1" in text and "settle_redraws" not in refused.read_text(encoding="utf-8")
    assert text != refused.read_text(encoding="utf-8")


def test_a_scene_at_rest_is_written_as_without_the_check(tmp_path):
    plain, checked = tmp_path / "plain", tmp_path / "checked"
    generate("box-corner", 2, 5, plain)
    generate("box-corner", 2, 5, checked, settle=not_at_rest)
    for name in ("box-corner-5-0000", "box-corner-5-0001"):
        for suffix in (".toml", ".obj", ".mtl"):
            assert (plain / f"{name}{suffix}").read_bytes() == (checked / f"{name}{suffix}").read_bytes()


def test_generate_draws_a_refused_scene_again_and_gives_up_naming_it(tmp_path):
    """The redraw loop itself, with checks that refuse by what the file says (no physics needed)."""
    seen = []

    def first_refused(path):
        seen.append(path.read_text(encoding="utf-8"))
        return None if "settle_redraws" in seen[-1] else "refused: the first draw"

    [path] = generate("bread-bin", 1, 3, tmp_path / "once", settle=first_refused)
    assert len(seen) == 2 and "settle_redraws = 1" in path.read_text(encoding="utf-8")
    again = generate("bread-bin", 1, 3, tmp_path / "twice", settle=first_refused)
    assert again[0].read_bytes() == path.read_bytes()  # deterministic
    with pytest.raises(AnalogyError, match=f"bread-bin-3-0000: not one of {MAX_SETTLE_REDRAWS + 1} layouts passed "
                                           "the physics check; the last: never"):
        generate("bread-bin", 1, 3, tmp_path / "never", settle=lambda path: "never")
