"""Time loading a 1-million-point labelled point cloud as a scene (read + one mesh per object).

Scans the shipped scene cans-shelf-2 (11 objects: a board, a wall, nine cans) with
analogy.scan at the spacing that gives about a million points (1 mm noise, 20 % of the
hidden side missing, seeded), writes the labelled binary PLY to a temporary folder, and
times, median of several runs (perf_counter):

- ``read_ply``: parsing the file (points, labels, names);
- ``load_scene``: parsing plus reconstructing every object (analogy.clouds);
- baseline in the same run: ``trimesh.load`` of the same file (trimesh's PLY loader,
  which only parses it into a PointCloud).

Goal: load_scene under 2 s.

    .venv/bin/python benchmarks/bench_clouds.py [--runs 5] [--points 1000000]
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from analogy.clouds import read_ply  # noqa: E402
from analogy.scan import labelled_ply_bytes, scan  # noqa: E402
from analogy.scene import load_scene  # noqa: E402
from timing import median_seconds  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="timed runs (median reported)")
    parser.add_argument("--points", type=int, default=1_000_000, help="points in the cloud (about)")
    args = parser.parse_args(argv)
    import trimesh

    scene = load_scene(ROOT / "scenes" / "cans-shelf-2.obj")
    area = sum(0.5 * float(np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1).sum())
               for t in (o.triangles for o in scene.objects))
    spacing = math.sqrt(area / (args.points / 0.93))  # about 7 % are dropped on the hidden side
    points, labels = scan(scene.objects, np.random.default_rng(0), spacing=spacing, noise=1.0, hidden_drop=0.2)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "cans-shelf-2.ply"
        path.write_bytes(labelled_ply_bytes(points, labels, scene.names))
        print(f"cloud: {len(points):,} points, {len(scene.names)} objects, {path.stat().st_size / 1e6:.1f} MB")
        read, _ = median_seconds(lambda: read_ply(path), args.runs)
        load, best = median_seconds(lambda: load_scene(path), args.runs)
        base, _ = median_seconds(lambda: trimesh.load(str(path), process=False), args.runs)
        loaded = load_scene(path)
        err = max(float(np.abs(a.box.size - b.box.size).max()) for a, b in zip(loaded.objects, scene.objects))
    print(f"read_ply            {read:.3f} s")
    print(f"load_scene          {load:.3f} s (best {best:.3f} s); goal < 2 s: {'met' if load < 2.0 else 'NOT met'}")
    print(f"trimesh.load (base) {base:.3f} s  (load_scene is {load / base:.1f}x trimesh's parse)")
    print(f"largest box size error of the reconstruction: {err:.2f} mm")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
