"""Success rates over the generated scenes that can be done at all, from `analogy eval --json-file` results.

A scene is *shown feasible* when some method in any of the given files (the
analogy with any knowledge, or a baseline: all run under the same physics)
reached its goal with some operation: one working action proves it. A scene
none of them solved counts as infeasible only if the dense search baseline
ran on it and failed too; the table says how many unsolved scenes the
search did not cover (then the feasible count is a lower bound).

    python benchmarks/feasible_table.py --universe timing.json shipped=shipped.json taught=taught.json \\
        --proof old.json search.json

``--universe FILE``: the scenes to count (the scene names of that run);
``LABEL=FILE``: one row for its analogy and one per baseline it ran;
``--proof FILE...``: runs used only as proof (e.g. the search run on the
scenes every row failed). Prints Markdown.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from generalization_table import OPS, _any, _cell  # noqa: E402  (the same cells as the other tables)


def _methods(scene: dict) -> dict:
    """method -> {op: result} of one scene row: the analogy and each baseline that ran."""
    out = {"analogy": {op: scene[op] for op in OPS if scene.get(op)}}
    out.update(scene.get("baselines") or {})
    return out


def _scenes(path: str) -> dict:
    return {s["scene"]: s for s in json.loads(Path(path).read_text())["scenes"]}


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--universe", required=True, metavar="FILE", help="the run whose scenes are counted")
    parser.add_argument("rows", nargs="*", metavar="LABEL=FILE", help="a row per run: its analogy and baselines")
    parser.add_argument("--proof", nargs="*", default=[], metavar="FILE", help="runs used only as proof")
    args = parser.parse_args(argv)
    universe = set(_scenes(args.universe))
    rows = [(label, _scenes(path)) for label, _, path in (a.partition("=") for a in args.rows)]
    runs = [scenes for _, scenes in rows] + [_scenes(p) for p in args.proof]
    feasible, searched = set(), set()
    for scenes in runs:
        for name, scene in scenes.items():
            if name not in universe:
                continue
            methods = _methods(scene)
            if any(_any(results, "success_with_fallback") for results in methods.values()):
                feasible.add(name)
            if "search" in methods:
                searched.add(name)
    unsolved = universe - feasible
    print(f"{len(feasible)} of {len(universe)} scenes shown feasible (some method reached the goal); "
          f"{len(unsolved)} unsolved, of which the dense search ran on {len(unsolved & searched)} (and failed: "
          f"a scene it solved is feasible)" + ("" if unsolved <= searched else ": the feasible count is a lower bound")
          + ".\n")
    print("| method | any operation, top-1, over feasible | any operation, with fallback, over feasible |")
    print("|---|---|---|")
    for label, scenes in rows:
        methods = sorted({m for s in scenes.values() for m in _methods(s)}, key=lambda m: (m != "analogy", m))
        for method in methods:
            res = [_methods(scenes[n]).get(method, {}) for n in sorted(feasible) if n in scenes]
            name = label if method == "analogy" else f"baseline {method} ({label})"
            print(f"| {name} | {_cell(sum(_any(r, 'top1_success') for r in res), len(res))} | "
                  f"{_cell(sum(_any(r, 'success_with_fallback') for r in res), len(res))} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
