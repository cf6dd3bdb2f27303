#!/usr/bin/env python3
"""Benchmark: vectorised scoring + ranking against the pure-Python loop.

Synthetic knowledge bases (seeded): contact levels 0..2 per face, half sizes
uniform in 1..300 (any unit). For each size N, times ``score_matrix`` +
``rank`` for one target (median of ``--repeat`` runs after one warm-up) and
compares with ``score_loop`` + ``rank``, measured on the ``--loop-sizes`` and
extrapolated per example (linearly, it is O(N)) to the other sizes.

Run: /tmp/venv/bin/python benchmarks/bench_scoring.py [--sizes 1000 10000 100000]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from analogy.scoring import LEGACY, rank, score_loop, score_matrix  # noqa: E402


def knowledge_base(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(n, 6) int levels 0..2 and (n, 3) float half sizes, seeded."""
    rng = np.random.default_rng(seed)
    return rng.integers(0, 3, size=(n, 6)), rng.uniform(1.0, 300.0, size=(n, 3))


def median_ms(function, repeat: int, warm_up: bool = True) -> float:
    """Median wall time of ``function()`` in ms over ``repeat`` runs (after one warm-up run)."""
    if warm_up:
        function()
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1_000, 10_000, 100_000])
    parser.add_argument("--loop-sizes", type=int, nargs="+", default=[1_000, 10_000, 100_000])
    parser.add_argument("--repeat", type=int, default=9, help="runs of the vectorised path (median)")
    parser.add_argument("--loop-repeat", type=int, default=3, help="runs of the loop (median)")
    parser.add_argument("--seed", type=int, default=2019)
    args = parser.parse_args(argv)

    rng = np.random.default_rng(args.seed)
    target_levels, target_half = rng.integers(0, 3, size=6), rng.uniform(1.0, 300.0, size=3)

    loop_ms = {}
    for n in args.loop_sizes:
        levels, half = knowledge_base(n, args.seed + n)
        loop = score_loop(target_levels, target_half, levels, half, LEGACY)
        if not np.array_equal(loop, score_matrix(target_levels, target_half, levels, half, LEGACY)):
            print(f"ERROR: score_matrix differs from score_loop at N={n}", file=sys.stderr)
            return 1
        repeat = args.loop_repeat if n <= 10_000 else 1  # the first run above was the warm-up
        loop_ms[n] = median_ms(
            lambda: rank(score_loop(target_levels, target_half, levels, half, LEGACY)), repeat, warm_up=False
        )
    per_example = loop_ms[max(loop_ms)] / max(loop_ms)

    print(f"numpy {np.__version__}, one target, LEGACY weights, seed {args.seed}")
    print(f"loop: {per_example * 1e3:.1f} us per example (24 rotations), measured at N={max(loop_ms)}")
    print(f"{'N':>8} {'score_matrix':>13} {'+ rank':>9} {'total':>9} {'loop':>11} {'speedup':>9}")
    for n in args.sizes:
        levels, half = knowledge_base(n, args.seed + n)
        scores = score_matrix(target_levels, target_half, levels, half, LEGACY)
        score_ms = median_ms(lambda: score_matrix(target_levels, target_half, levels, half, LEGACY), args.repeat)
        rank_ms = median_ms(lambda: rank(scores), args.repeat)
        total_ms = median_ms(
            lambda: rank(score_matrix(target_levels, target_half, levels, half, LEGACY)), args.repeat
        )
        measured = n in loop_ms
        loop_n = loop_ms[n] if measured else per_example * n
        mark = "" if measured else "*"
        print(
            f"{n:>8} {score_ms:>10.2f} ms {rank_ms:>6.2f} ms {total_ms:>6.2f} ms "
            f"{loop_n:>8.0f} ms{mark:1} {loop_n / total_ms:>8.0f}x"
        )
    if any(n not in loop_ms for n in args.sizes):
        print("* loop time extrapolated linearly from the per-example time above (not run at that N)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
