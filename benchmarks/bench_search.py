"""Benchmark of the ``search`` baseline: trials per second per core on each shipped scene.

    python benchmarks/bench_search.py                 # every shipped scene, 60 search trials per operation
    python benchmarks/bench_search.py bread -n 120

For each scene the first ``n`` actions of the search sweep of every operation
(evaluation.baselines.search_actions) are run on one Verifier, in one process
(one core), without stopping at a success. Refused actions (the effector cannot
get there) cost almost nothing, simulated ones a whole trial, so the rate
depends on the scene. The baseline in the same run is the same scene's world
rebuilt once (what a trial would cost without saveState/restoreState): the
table gives the search rate and how many searched trials fit in one rebuild.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import pipeline  # noqa: E402
from evaluation.baselines import search_actions  # noqa: E402

OPS = ("push", "pull", "spatula")


def bench(path: Path, n: int) -> dict:
    problem = pipeline.load_problem(path)
    start = time.perf_counter()
    verifier = pipeline.open_verifier(problem)
    build_s = time.perf_counter() - start
    trials = simulated = 0
    start = time.perf_counter()
    with verifier:
        longest = verifier.actions.stroke_max_mm
        for op in OPS:
            for action in search_actions(problem.scene, problem.target, op, longest)[:n]:
                params = verifier.actions if action.stroke_mm is None else dataclasses.replace(
                    verifier.actions, stroke_mm=action.stroke_mm)
                result = verifier.trial(op, action.point, action.vector, params)
                trials += 1
                simulated += result.stage != "rejected"
    seconds = time.perf_counter() - start
    return {"scene": path.stem, "trials": trials, "simulated": simulated, "per_s": trials / seconds,
            "build_s": build_s, "per_build": build_s / (seconds / trials)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scenes", nargs="*", help="shipped scene names (default: all)")
    parser.add_argument("-n", type=int, default=60, help="search actions per operation (default 60)")
    args = parser.parse_args()
    names = args.scenes or sorted(p.stem for p in (ROOT / "scenes").glob("*.toml"))
    print(f"{'scene':<24} {'trials':>6} {'simulated':>9} {'trials/s':>9} {'world build s':>13} {'trials per build':>16}")
    rates = []
    for name in names:
        r = bench(ROOT / "scenes" / f"{name}.toml", args.n)
        rates.append(r["per_s"])
        print(f"{r['scene']:<24} {r['trials']:>6} {r['simulated']:>9} {r['per_s']:>9.1f} {r['build_s']:>13.3f} "
              f"{r['per_build']:>16.1f}")
    rates.sort()
    print(f"median {rates[len(rates) // 2]:.1f} trials/s per core, {rates[0]:.1f} to {rates[-1]:.1f}")


if __name__ == "__main__":
    main()
