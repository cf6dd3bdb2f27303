"""Time and peak memory of reading a large OBJ: the bulk numpy reader against a baseline, same run.

Writes an OBJ of about ``--size-mb`` megabytes into a temp folder (closed
UV spheres of random sizes, one ``o`` block each, ``v`` and ``f`` lines as 3D
programs write them), then reads it in fresh child processes with:

- ``bulk``:     analogy.objfile.read_obj as shipped (numpy, block by block);
- ``lines``:    the same reader forced through its line-by-line pass on every
                block, which is the reader as it was before the bulk pass (baseline);
- ``trimesh``:  trimesh.load(..., process=False), where trimesh is installed.

Each child reports wall time (perf_counter around read_obj alone) and peak
memory: the growth of the process's peak resident set (``ru_maxrss``) across
the read, which counts numpy's buffers too. The goal (issue 10): a 200 MB OBJ
in under 10 s and under 4 times the file's size.

    .venv/bin/python benchmarks/bench_objfile.py [--size-mb 200] [--baselines lines,trimesh]

Exits 1 when the bulk reader misses the goal. ``--load-scene`` times
analogy.scene.load_scene (reader + checks + hash) instead of read_obj.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

GOAL_SECONDS = 10.0
GOAL_MEMORY_RATIO = 4.0


def _sphere(rng, rings: int, segments: int):
    """(vertices (n, 3), 0-based triangles (m, 3)) of a closed UV sphere of random radius and place."""
    import numpy as np

    radius = rng.uniform(5.0, 50.0)
    centre = rng.uniform(-1000.0, 1000.0, size=3)
    theta = np.linspace(0.0, np.pi, rings + 1)[1:-1]
    phi = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    ring = np.stack([np.sin(t) * np.cos(p), np.cos(t), np.sin(t) * np.sin(p)], axis=-1).reshape(-1, 3)
    vertices = np.concatenate([[[0.0, 1.0, 0.0]], ring, [[0.0, -1.0, 0.0]]]) * radius + centre
    grid = 1 + np.arange((rings - 1) * segments).reshape(rings - 1, segments)
    right = np.roll(grid, -1, axis=1)
    quads_a = np.stack([grid[:-1], grid[1:], right[1:]], axis=-1).reshape(-1, 3)
    quads_b = np.stack([grid[:-1], right[1:], right[:-1]], axis=-1).reshape(-1, 3)
    top = np.stack([np.zeros(segments, int), grid[0], right[0]], axis=-1)[:, [0, 2, 1]]
    bottom_index = len(vertices) - 1
    bottom = np.stack([np.full(segments, bottom_index), grid[-1], right[-1]], axis=-1)[:, [0, 1, 2]]
    return vertices, np.concatenate([top, quads_a, quads_b, bottom])


def write_big_obj(path: Path, size_mb: float, seed: int = 0) -> int:
    """Write spheres until the file holds about ``size_mb`` MB; returns the triangle count."""
    import numpy as np

    rng = np.random.default_rng(seed)
    target = size_mb * 1e6
    written = triangles = 0
    first = 1
    with open(path, "w", encoding="ascii", newline="\n") as handle:
        handle.write("# bench_objfile.py: closed UV spheres\n")
        k = 0
        while written < target:
            vertices, faces = _sphere(rng, rings=64, segments=128)
            lines = [f"o sphere.{k}\n"]
            lines += [f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in vertices.tolist()]
            lines += [f"f {a} {b} {c}\n" for a, b, c in (faces + first).tolist()]
            text = "".join(lines)
            handle.write(text)
            written += len(text)
            triangles += len(faces)
            first += len(vertices)
            k += 1
    return triangles


def _child(mode: str, path: str, load_scene: bool) -> dict:
    """Read ``path`` once with ``mode``; wall seconds and peak resident growth in bytes."""
    import numpy as np  # noqa: F401  (imports are not part of the measurement)

    from analogy import objfile
    from analogy.scene import load_scene as _load_scene

    if mode == "lines":
        objfile._Reader._read_bulk = lambda self, block, first_line: False
    if mode == "trimesh":
        import trimesh

        def read():
            return trimesh.load(path, force="scene", process=False)
    elif load_scene:
        def read():
            return _load_scene(path)
    else:
        def read():
            return objfile.read_obj(path)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    start = time.perf_counter()
    result = read()
    seconds = time.perf_counter() - start
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    count = len(result.objects) if hasattr(result, "objects") else len(getattr(result, "geometry", result))
    return {"mode": mode, "seconds": seconds, "peak_growth": peak - before, "objects": count}


def _measure(mode: str, path: Path, load_scene: bool) -> dict:
    command = [sys.executable, __file__, "--child", mode, str(path)] + (["--load-scene"] if load_scene else [])
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        return {"mode": mode, "error": (done.stderr.strip().splitlines() or ["failed"])[-1]}
    return json.loads(done.stdout)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size-mb", type=float, default=200.0, help="OBJ size to write (default 200)")
    parser.add_argument("--baselines", default="lines,trimesh",
                        help="comma-separated baselines among lines, trimesh, or 'none' (default lines,trimesh)")
    parser.add_argument("--load-scene", action="store_true", help="time load_scene instead of read_obj")
    parser.add_argument("--child", nargs=2, metavar=("MODE", "FILE"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        print(json.dumps(_child(args.child[0], args.child[1], args.load_scene)))
        return 0

    baselines = [] if args.baselines == "none" else [b for b in args.baselines.split(",") if b]
    if "trimesh" in baselines:
        try:
            import trimesh  # noqa: F401
        except ImportError:
            baselines.remove("trimesh")
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "big.obj"
        start = time.perf_counter()
        triangles = write_big_obj(path, args.size_mb)
        size = path.stat().st_size
        print(f"wrote {path.name}: {size / 1e6:.1f} MB, {triangles} triangles in {time.perf_counter() - start:.1f} s")
        results = [_measure(mode, path, args.load_scene) for mode in ["bulk", *baselines]]
    what = "load_scene" if args.load_scene else "read_obj"
    print(f"{'reader':<10} {'seconds':>8} {'peak MB':>9} {'x file':>7}   ({what})")
    for r in results:
        if "error" in r:
            print(f"{r['mode']:<10} error: {r['error']}")
            continue
        print(f"{r['mode']:<10} {r['seconds']:8.2f} {r['peak_growth'] / 1e6:9.1f} {r['peak_growth'] / size:7.2f}")
    bulk = results[0]
    if "error" in bulk:
        return 1
    if size < 100e6:
        print("goal: stated for 200 MB (below 100 MB, fixed costs of a few tens of MB dominate); not checked")
        return 0
    scaled = GOAL_SECONDS * size / 200e6
    ok = bulk["seconds"] < scaled and bulk["peak_growth"] < GOAL_MEMORY_RATIO * size
    print(f"goal (under {scaled:.1f} s, i.e. 10 s per 200 MB, and under {GOAL_MEMORY_RATIO:g}x the file): "
          f"{'met' if ok else 'MISSED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
