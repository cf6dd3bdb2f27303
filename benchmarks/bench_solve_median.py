"""Median wall time of ``solve SCENE --verify --json`` over the shipped scenes, this checkout against another.

    python benchmarks/bench_solve_median.py ../old-checkout      # a checkout of another revision, with its .venv

Each shipped scene is solved and verified (every operation, fallback and adaptation, process start
included) by both checkouts in turn, scene after scene, so a machine that slows down slows both. Prints
per checkout the median, mean and slowest wall time, the ratio of the medians, and each scene's times.

Python runs as a user's does: bytecode is cached (PYTHONDONTWRITEBYTECODE is dropped from the environment,
and one untimed solve per checkout writes the caches first). Without the cache every process compiles
every module it imports again (0.24 s of a 1.3-2 s solve at 392e42e), which would charge a checkout for
its lines of source rather than for its work.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def wall(checkout: Path, scene: str) -> float:
    """Seconds of one ``solve scenes/SCENE.toml --verify --json`` run in ``checkout`` with its own .venv,
    bytecode cached as by default (see the module)."""
    env = {key: value for key, value in os.environ.items() if key != "PYTHONDONTWRITEBYTECODE"}
    start = time.perf_counter()
    subprocess.run([str(checkout / ".venv" / "bin" / "python"), "run.py", "solve", f"scenes/{scene}.toml", "--verify",
                    "--json"], cwd=checkout, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    return time.perf_counter() - start


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("other", type=Path, help="the other checkout (its .venv/bin/python runs it)")
    args = parser.parse_args(argv)
    checkouts = {"other": args.other.resolve(), "this": ROOT}
    scenes = sorted(p.stem for p in (ROOT / "scenes").glob("*.toml"))
    times: dict = {name: [] for name in checkouts}
    for path in checkouts.values():
        wall(path, scenes[0])  # untimed: writes the bytecode caches
    for scene in scenes:
        for name, path in checkouts.items():
            times[name].append(wall(path, scene))
    for name, values in times.items():
        print(f"{name:6s} median {statistics.median(values):.2f} s, mean {statistics.mean(values):.2f} s, "
              f"slowest {max(values):.2f} s")
    print(f"this checkout's median: {statistics.median(times['this']) / statistics.median(times['other']):.2f} x the other's")
    for scene, other, this in zip(scenes, times["other"], times["this"]):
        print(f"  {scene:24s} {other:6.2f} {this:6.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
