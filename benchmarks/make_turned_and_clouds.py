"""From a folder of generated scenes, write the same layouts turned by any angle, and as clouds.

For the any-angle and point-cloud rates of the README: the same layouts as
``analogy generate`` wrote (axis-aligned up to quarter turns), turned about the
up axis through the scene's centre by an angle drawn uniformly in
[-40, 40] degrees (so every goal face keeps its name; numpy generator seeded
with ``--seed`` and the scene's index), and scanned as a segmented depth
camera would (analogy.scan: 1 mm noise, 3 mm spacing, 20 % of the hidden side
missing, the same seed) into one labelled PLY each. Task files are copied with
their ``[scene] file`` pointing at the new scene.

    .venv/bin/python benchmarks/make_turned_and_clouds.py GENERATED_DIR TURNED_DIR CLOUD_DIR [--seed 1202]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from analogy.objects import SceneObject  # noqa: E402
from analogy.objwrite import write_mtl, write_obj  # noqa: E402
from analogy.frames import from_canonical  # noqa: E402
from analogy.scan import DEFAULT_VIEW, labelled_ply_bytes, scan  # noqa: E402
from analogy.scene import load_scene  # noqa: E402
from analogy.task import load_task  # noqa: E402

_UP = {"y": 1, "z": 2}


def turn_matrix(up: str, degrees: float) -> np.ndarray:
    """(3, 3) rotation by ``degrees`` about the scene's up axis (right-handed)."""
    a = np.radians(degrees)
    c, s = np.cos(a), np.sin(a)
    if up == "y":
        return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _task_text(task_path: Path, scene_file: str) -> str:
    text = task_path.read_text(encoding="utf-8").split("\n[[build.object]]")[0]
    return text.replace("[scene]\n", f'[scene]\nfile = "{scene_file}"\n', 1)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("generated", type=Path)
    parser.add_argument("turned", type=Path)
    parser.add_argument("clouds", type=Path)
    parser.add_argument("--seed", type=int, default=1202)
    parser.add_argument("--noise", type=float, default=1.0, help="mm")
    args = parser.parse_args(argv)
    args.turned.mkdir(parents=True, exist_ok=True)
    args.clouds.mkdir(parents=True, exist_ok=True)
    tasks = sorted(args.generated.glob("*.toml"))
    for index, task_path in enumerate(tasks):
        task = load_task(task_path)
        scene = load_scene(task.scene_file, task.unit, task.up)
        rng = np.random.default_rng([args.seed, index])
        degrees = float(rng.uniform(-40.0, 40.0))
        lo = np.min([o.box.lower for o in scene.objects], axis=0)
        hi = np.max([o.box.upper for o in scene.objects], axis=0)
        centre = (lo + hi) / 2.0
        rotation = turn_matrix(task.up, degrees)
        turned = [SceneObject(o.name, (o.vertices - centre) @ rotation.T + centre, o.faces, o.color, o.material)
                  for o in scene.objects]
        name = task_path.stem
        write_mtl(args.turned / f"{name}.mtl", turned)
        write_obj(args.turned / f"{name}.obj", turned, mtl_name=f"{name}.mtl",
                  header=f"{name} turned {degrees:.3f} degrees about {task.up}")
        (args.turned / f"{name}.toml").write_text(_task_text(task_path, f"{name}.obj"), encoding="utf-8")
        mm = {"mm": 1.0, "cm": 0.1, "m": 0.001}[task.unit]
        view = from_canonical(DEFAULT_VIEW, task.up)  # the camera looks down and to the back
        points, labels = scan(scene.objects, rng, spacing=3.0 * mm, noise=args.noise * mm, hidden_drop=0.2, view=view)
        (args.clouds / f"{name}.ply").write_bytes(labelled_ply_bytes(points, labels, scene.names,
                                                                     comments=[f"unit {task.unit}", f"up {task.up}"]))
        (args.clouds / f"{name}.toml").write_text(_task_text(task_path, f"{name}.ply"), encoding="utf-8")
    print(f"wrote {len(tasks)} turned scenes to {args.turned} and {len(tasks)} clouds to {args.clouds}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
