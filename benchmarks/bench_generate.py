"""Time generating 500 scenes (family ``all``) into a temporary folder.

Each scene is drawn, built, checked (physics sanity, goal blocked by the exact
contact analysis) and written as task TOML + OBJ + MTL. Prints the wall time,
scenes per second and the time per family (median of several runs,
perf_counter). Target: 500 scenes well under 60 s.

    /tmp/venv/bin/python benchmarks/bench_generate.py [--count 500] [--seed 1] [--runs 3]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from analogy.generate import ALL, FAMILIES, family_of, generate, generate_scene  # noqa: E402

TARGET_S = 60.0


def time_generate(count: int, seed: int) -> tuple[float, int]:
    """Seconds to generate ``count`` scenes into a fresh temporary folder, and the bytes written."""
    with tempfile.TemporaryDirectory(prefix="analogy-bench-") as tmp:
        start = time.perf_counter()
        paths = generate(ALL, count, seed, tmp)
        seconds = time.perf_counter() - start
        written = sum(p.stat().st_size for p in Path(tmp).iterdir())
    assert len(paths) == count
    return seconds, written


def per_family(count: int, seed: int) -> dict[str, float]:
    """Mean milliseconds per scene of each family (drawn, built and checked; not written)."""
    spent: dict[str, list[float]] = defaultdict(list)
    for index in range(count):
        family = family_of(ALL, index)
        start = time.perf_counter()
        generate_scene(family, seed, index)
        spent[family].append(time.perf_counter() - start)
    return {family: 1000 * statistics.mean(spent[family]) for family in FAMILIES if spent[family]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=500, help="scenes per run (default 500)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--runs", type=int, default=3, help="timed runs (median reported)")
    args = parser.parse_args(argv)
    results = [time_generate(args.count, args.seed) for _ in range(args.runs)]
    times = [seconds for seconds, _ in results]
    median = statistics.median(times)
    print(f"generate {args.count} scenes (family all, seed {args.seed}): median {median:.2f} s, "
          f"best {min(times):.2f} s over {args.runs} runs; {args.count / median:.0f} scenes/s; "
          f"{results[0][1] / 1e6:.1f} MB written")
    print(f"target {TARGET_S:.0f} s: {'met' if median < TARGET_S else 'MISSED'} ({median / TARGET_S:.1%} of it)")
    for family, ms in per_family(min(args.count, 120), args.seed).items():
        print(f"  {family:14s} {ms:6.1f} ms per scene (draw, build, check)")
    return 0 if median < TARGET_S else 1


if __name__ == "__main__":
    sys.exit(main())
