"""Rates over all scenes and over the oracle-feasible ones, from `analogy eval --json-file` results.

Feasible is decided by the oracle alone: a run of ``analogy eval SUITE --oracle``
(the dense search on every scene, up to 972 trials per operation, never seeing
the analogy). A scene is feasible when the oracle reached its goal with some
operation; an operation is possible in a scene when the oracle reached the goal
with it. Every run given must cover the oracle's scenes (the rates are over
exactly those).

    analogy eval T --oracle --workers 2 --json-file oracle.json
    analogy eval T --verify --workers 2 --baseline fixed,random --json-file shipped.json
    python benchmarks/feasible_table.py --oracle oracle.json shipped=shipped.json lfo=lfo.json

``LABEL=FILE``: one row for the analogy of that run and one per baseline it ran
(beside it, same run). Prints Markdown: the oracle's counts; first action, any
operation's first tries and any operation with fallback, each over all scenes and
over the feasible ones; then per operation, over the scenes where it is possible.

``--check-impossible``: also check that no operation the oracle solved is declared
impossible before simulation (an ``impossible`` reason on a run's record, issue 22);
exit 1 listing them if one is.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from analogy.errors import BadValueError  # noqa: E402
from benchmarks.generalization_table import _cell as _rate_cell  # noqa: E402  (the same cells as the other tables)
from evaluation.feasibility import (  # noqa: E402
    contradictions, methods_of, named_impossible, rate_over, read_oracle, scene_rows,
)

#: The headline columns: (title, outcome key of evaluation.feasibility.outcome).
HEADLINE = (("first action", "first_action"), ("any operation, first tries", "any_top1"),
            ("any operation, with fallback", "any_fallback"))  # fmt: skip


def _cell(rate) -> str:
    return "-" if rate is None else _cell_of(rate.k, rate.n)


def _cell_of(k: int, n: int) -> str:
    return _rate_cell(k, n) if n else "-/0"


def _read(path: str) -> dict:
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise BadValueError(f"cannot read {path}: {exc}") from None


def _label(label: str, method: str, document: dict) -> str:
    if method == "analogy":
        return label
    budget = f", budget {document['settings'].get('budget')}" if method == "random" else ""
    return f"baseline {method} ({label}{budget})"


def tables(oracle_doc: dict, runs: list[tuple[str, dict]]) -> list[str]:
    """The Markdown lines of the tables (see the module docstring)."""
    oracle = read_oracle(oracle_doc)
    ops = list(oracle_doc["ops"])
    everything, feasible = list(oracle.scenes), [n for n in oracle.scenes if n in oracle.feasible]
    lines = [f"Oracle: the dense search on every one of the {len(everything)} scenes (up to {oracle.budget} trials "
             f"per operation, stopping at the first success; it never sees the analogy): {len(feasible)} feasible "
             f"(some operation reached the goal), {len(everything) - len(feasible)} not"
             + (f", of which {len(oracle.errors)} the oracle could not evaluate" if oracle.errors else "") + ".", ""]
    head = ["method"] + [f"{title}, {over}" for title, _ in HEADLINE
                         for over in (f"all {len(everything)}", f"{len(feasible)} feasible")]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    rows = [(label, method, doc, scene_rows(doc, oracle, label)) for label, doc in runs for method in methods_of(doc)]
    for label, method, doc, scenes in rows:
        cells = [_cell(rate_over(scenes, names, method, ops, what)) for _, what in HEADLINE
                 for names in (everything, feasible)]
        lines.append(f"| {_label(label, method, doc)} | " + " | ".join(cells) + " |")
    if oracle.until_feasible:
        lines += ["", "Per operation: not measured (the oracle ran --until-feasible: it stopped each scene at "
                  "its first operation that reached the goal)."]
        return lines + _named_impossible(oracle, runs, ops, everything, feasible)
    lines += ["", "Per operation, over the scenes where the oracle reached the goal with it:", ""]
    head = ["method"] + [f"{op} {kind}, of {len(oracle.possible[op])}" for op in ops
                         for kind in ("first try", "with fallback")]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for label, method, doc, scenes in rows:
        names = {op: [n for n in oracle.scenes if n in oracle.possible[op]] for op in ops}
        cells = [_cell(rate_over(scenes, names[op], method, ops, f"{op}:{key}")) for op in ops
                 for key in ("top1_success", "success_with_fallback")]
        lines.append(f"| {_label(label, method, doc)} | " + " | ".join(cells) + " |")
    return lines + _named_impossible(oracle, runs, ops, everything, feasible)


def _named_impossible(oracle, runs, ops, everything, feasible) -> list[str]:
    """Per run, the scenes it names impossible before any trial, over the infeasible and the feasible ones."""
    lines = []
    infeasible = [n for n in everything if n not in oracle.feasible]
    lines += ["", "Named impossible before any trial (statics ruled out every operation), per run:", ""]
    lines += [f"| named impossible by | of the {len(infeasible)} infeasible | of the {len(feasible)} feasible |", "|---|---|---|"]
    for label, doc in runs:
        scenes = scene_rows(doc, oracle, label)
        named = {n for n, row in scenes.items() if named_impossible(row, ops)}
        lines.append(f"| {label} | {_cell_of(len(named & set(infeasible)), len(infeasible))} | "
                     f"{_cell_of(len(named & set(feasible)), len(feasible))} |")
    return lines


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--oracle", required=True, metavar="FILE", help="the eval --oracle run: decides feasible")
    parser.add_argument("rows", nargs="*", metavar="LABEL=FILE", help="a row per run: its analogy and baselines")
    parser.add_argument("--check-impossible", action="store_true",
                        help="exit 1 if an operation the oracle solved is declared impossible in a run")
    args = parser.parse_args(argv)
    try:
        oracle_doc = _read(args.oracle)
        runs = [(label, _read(path)) for label, _, path in (a.partition("=") for a in args.rows)]
        print("\n".join(tables(oracle_doc, runs)))
        if args.check_impossible:
            found = [(label, *c) for label, doc in runs for c in contradictions(oracle_doc, doc)]
            print()
            for label, scene, op, reason in found:
                print(f"UNSOUND: {label}: {scene} {op} is declared impossible ({reason}), the oracle solved it")
            if found:
                return 1
            print("sound: no operation the oracle solved is declared impossible in "
                  + ", ".join(label for label, _ in runs))
    except BadValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
