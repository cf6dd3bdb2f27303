"""Wall time of a whole ``analogy solve`` (and ``solve --verify``), process start included.

Baseline measured in the same run: starting Python and importing numpy (the
floor any numpy tool pays). Prints the median of several runs and the ratio.

    python benchmarks/bench_solve.py [--scene scenes/books-shelf-2.obj] [--runs 7]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


VERIFY_SCENES = ("scenes/books-shelf-2.obj", "scenes/bread.obj", "scenes/cans-shelf-2.obj")


def wall(cmd: list[str], runs: int, ok=(0,)) -> float:
    """Median wall seconds of ``cmd`` over ``runs`` runs (after one warm-up)."""
    times = []
    for i in range(runs + 1):
        start = time.perf_counter()
        code = subprocess.run(cmd, cwd=ROOT, capture_output=True).returncode
        if code not in ok:
            raise SystemExit(f"{' '.join(cmd)} exited {code}")
        if i:
            times.append(time.perf_counter() - start)
    return statistics.median(times)


def big_kb(path: Path, n: int) -> Path:
    """A knowledge base of ``n`` copies of the shipped bread example (targets renamed)."""
    import dataclasses

    sys.path.insert(0, str(ROOT))
    from knowledge.store import KnowledgeBase
    from knowledge.textio import loads

    (example,) = loads((ROOT / "knowledge" / "examples" / "bread-Object.3.toml").read_text())
    with KnowledgeBase.open(path) as kb:
        kb.add_many([dataclasses.replace(example, target=f"Object.{i}") for i in range(n)])
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scene", default="scenes/books-shelf-2.obj")
    parser.add_argument("--runs", type=int, default=7)
    args = parser.parse_args()
    baseline = wall([sys.executable, "-c", "import numpy"], args.runs)
    solve = wall([sys.executable, "run.py", "solve", args.scene, "--json"], args.runs)
    print(f"python + import numpy      {baseline * 1000:8.1f} ms")
    print(f"analogy solve {args.scene}  {solve * 1000:8.1f} ms   ratio to baseline {solve / baseline:5.2f}x")
    with tempfile.TemporaryDirectory() as folder:
        kb = big_kb(Path(folder) / "big.db", 100_000)
        t = wall([sys.executable, "run.py", "solve", "scenes/bread.obj", "--kb", str(kb), "--json"], args.runs)
        print(f"analogy solve scenes/bread.obj with a 100k-example knowledge base  {t * 1000:8.1f} ms   "
              f"ratio to baseline {t / baseline:5.2f}x")
    for scene in VERIFY_SCENES:
        # exit code 1 (nothing succeeded) is a result, not a failure of the benchmark
        t = wall([sys.executable, "run.py", "solve", scene, "--verify", "--json", "--quiet"], max(3, args.runs // 2), ok=(0, 1))
        print(f"analogy solve {scene} --verify  {t * 1000:8.1f} ms   ratio to baseline {t / baseline:5.2f}x")


if __name__ == "__main__":
    main()
