"""Benchmark of the batch evaluation: scenes per second with 1 and 2 worker processes.

    python benchmarks/bench_eval.py                 # 200 generated scenes (family all, seed 0), verified
    python benchmarks/bench_eval.py -n 60 --seed 5 --workers 1 2

Generates ``n`` scenes (:func:`analogy.generate.generate`, family ``all``)
into a temporary folder, evaluates them with ``verify`` against the shipped
knowledge, every operation, once per worker count, and prints the wall time,
scenes per second, the speed-up over the first worker count, and the share of
verified operations that succeeded. The results of every run are asserted
identical (``to_dict(timings=False)``). The goal is near-linear scaling: a
ratio near 2 for 2 workers on 2 free cores. Takes a few minutes.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from analogy.generate import generate  # noqa: E402
from evaluation import evaluate  # noqa: E402


def run(folder: Path, workers: int) -> tuple[float, object]:
    start = time.perf_counter()
    result = evaluate([folder], verify=True, workers=workers)
    return time.perf_counter() - start, result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-n", type=int, default=200, help="generated scenes (default 200)")
    parser.add_argument("--seed", type=int, default=0, help="generator seed (default 0)")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2], help="worker counts (default 1 2)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        generate("all", args.n, args.seed, folder)
        base, reference = None, None
        for workers in args.workers:
            seconds, result = run(folder, workers)
            rate = len(result.scenes) / seconds
            base = base or rate
            same = json.dumps(result.to_dict(timings=False))
            reference = reference or same
            assert same == reference, f"workers {workers} gave other results than workers {args.workers[0]}"
            overall = result.summary()["overall"]["with_fallback"]
            print(
                f"workers {workers}: {len(result.scenes)} scenes in {seconds:6.1f} s = {rate:5.2f} scenes/s, "
                f"x{rate / base:.2f}; errors {result.to_dict()['errors']}, "
                f"success with fallback {overall[0]}/{overall[1]}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
