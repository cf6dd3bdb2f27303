"""Benchmark of sim trials: one World reused (restoreState) vs a World rebuilt for every trial.

    python benchmarks/bench_sim.py                  # every shipped scene, 10 trials each way
    python benchmarks/bench_sim.py books-shelf-2 -n 30

For each scene the same suggestion (the target's top face centre, pulled
straight up, a trial every scene can run) is verified ``n`` times on one
Verifier, then ``n`` times building a fresh World each time (the baseline).
Prints the build time, the mean wall time per trial both ways in ms, their
ratio, and the settle drift. Results are identical both ways (asserted).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from analogy.frames import FACE_INDEX, scene_normals  # noqa: E402
from analogy.scene import load_scene  # noqa: E402
from analogy.task import load_task  # noqa: E402
from sim import Verifier, World  # noqa: E402


def suggestion(world: World) -> tuple[str, np.ndarray, np.ndarray]:
    """Pull the target's top face centre along up (scene units and frame)."""
    target = world.target
    up = scene_normals(world.scene.up)[FACE_INDEX["top"]]
    point = target.center + up * target.half_size
    return "pull", point, up.astype(float)


def bench(path: Path, n: int) -> dict:
    task = load_task(path)
    scene = load_scene(task.scene_file, task.unit, task.up)
    start = time.perf_counter()
    verifier = Verifier(scene, task)
    build_ms = (time.perf_counter() - start) * 1e3
    op, point, vector = suggestion(verifier.world)
    verifier.trial(op, point, vector)  # warm up
    start = time.perf_counter()
    reused = [verifier.trial(op, point, vector) for _ in range(n)]
    reuse_ms = (time.perf_counter() - start) * 1e3 / n
    drift = verifier.world.drift
    verifier.close()
    start = time.perf_counter()
    rebuilt = []
    for _ in range(n):
        with Verifier(scene, task) as fresh:
            rebuilt.append(fresh.trial(op, point, vector))
    rebuild_ms = (time.perf_counter() - start) * 1e3 / n
    same = {json.dumps(r.to_dict()) for r in reused + rebuilt}
    assert len(same) == 1, f"{path.stem}: reused and rebuilt worlds disagree"
    return {
        "scene": path.stem,
        "bodies": len(scene.objects),
        "build_ms": build_ms,
        "reuse_ms": reuse_ms,
        "rebuild_ms": rebuild_ms,
        "ratio": rebuild_ms / reuse_ms,
        "steps": reused[0].steps,
        "drift_mm": max((d[0] for d in drift.values()), default=0.0),
        "drift_deg": max((d[1] for d in drift.values()), default=0.0),
        "success": reused[0].success,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="*", help="scene names in scenes/ (default: every scenes/*.toml)")
    parser.add_argument("-n", "--trials", type=int, default=10, help="trials each way per scene (default 10)")
    args = parser.parse_args(argv)
    shipped = sorted((ROOT / "scenes").glob("*.toml"), key=lambda path: path.stem)
    paths = [ROOT / "scenes" / f"{name}.toml" for name in args.scenes] or shipped
    if not paths:
        print("no scenes to benchmark", file=sys.stderr)
        return 1
    header = (
        f"{'scene':24s} {'bodies':>6s} {'build ms':>9s} {'reuse ms':>9s} {'rebuild ms':>11s} "
        f"{'ratio':>6s} {'steps':>6s} {'drift mm':>9s} {'drift deg':>9s}"
    )
    print(header)
    rows = []
    for path in paths:
        row = bench(path, args.trials)
        rows.append(row)
        print(
            f"{row['scene']:24s} {row['bodies']:6d} {row['build_ms']:9.1f} {row['reuse_ms']:9.1f} {row['rebuild_ms']:11.1f} "
            f"{row['ratio']:6.1f} {row['steps']:6d} {row['drift_mm']:9.3f} {row['drift_deg']:9.3f}"
        )
    reuse = np.mean([r["reuse_ms"] for r in rows])
    rebuild = np.mean([r["rebuild_ms"] for r in rows])
    print(f"{'mean':24s} {'':6s} {'':9s} {reuse:9.1f} {rebuild:11.1f} {rebuild / reuse:6.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
