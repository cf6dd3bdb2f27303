"""Wall time of a whole ``analogy solve`` on a shipped scene, process start included.

Baseline measured in the same run: starting Python and importing numpy (the
floor any numpy tool pays). Prints the median of several runs and the ratio.

    python benchmarks/bench_solve.py [--scene scenes/books-shelf-2.obj] [--runs 7]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def wall(cmd: list[str], runs: int) -> float:
    """Median wall seconds of ``cmd`` over ``runs`` runs (after one warm-up)."""
    subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True)
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scene", default="scenes/books-shelf-2.obj")
    parser.add_argument("--runs", type=int, default=7)
    args = parser.parse_args()
    baseline = wall([sys.executable, "-c", "import numpy"], args.runs)
    solve = wall([sys.executable, "run.py", "solve", args.scene, "--json"], args.runs)
    print(f"python + import numpy      {baseline * 1000:8.1f} ms")
    print(f"analogy solve {args.scene}  {solve * 1000:8.1f} ms   ratio to baseline {solve / baseline:5.2f}x")


if __name__ == "__main__":
    main()
