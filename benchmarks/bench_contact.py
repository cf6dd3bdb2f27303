"""Time analyse_contacts on a ~100k-triangle scene of touching shapes.

Builds the scene of make_big_scene.py (subdivided boxes, a cylinder and
icospheres, all touching), writes it to a temporary OBJ, loads it with
load_scene and times both methods (median of several runs, perf_counter).
Target: exact well under 1 s.

    /tmp/venv/bin/python benchmarks/bench_contact.py [--runs 7]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from make_big_scene import big_scene_meshes, write_obj  # noqa: E402
from timing import median_seconds  # noqa: E402

from analogy.contact import analyse_contacts  # noqa: E402
from analogy.scene import load_scene  # noqa: E402



def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7, help="timed runs per method (median reported)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "big-scene.obj"
        triangles = write_obj(path, big_scene_meshes())
        start = time.perf_counter()
        scene = load_scene(path)
        load = time.perf_counter() - start
    print(f"scene: {len(scene.objects)} objects, {triangles} triangles (load_scene {load:.3f} s)")
    for method in ("exact", "legacy"):
        analyse_contacts(scene, method=method)  # warm up
        median, best = median_seconds(lambda: analyse_contacts(scene, method=method), args.runs)
        print(f"analyse_contacts method={method}: median {median:.3f} s, best {best:.3f} s over {args.runs} runs")
    contacts = analyse_contacts(scene)
    for obj, levels in zip(scene.objects, contacts.levels):
        print(f"  {obj.name:10s} {len(obj.faces):6d} triangles, levels {levels.tolist()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
