"""The text formats of an :class:`~evaluation.records.Evaluation`: terminal table, JSON, CSV, Markdown.

One flat row per (scene, operation) makes the CSV (:func:`to_csv`) and the
Markdown scene table (:func:`to_markdown`); :func:`text_table` is the terminal
table and :func:`to_json` the JSON document; :func:`write_reports` writes the
files asked for (the PNG plot is :mod:`evaluation.plot`).

The terminal table and the Markdown report put the baselines in columns beside
the analogy, per scene and in the rates, name each rate for what it is
(:data:`RATE_ROWS`), give per-family rates only for families with several
scenes, and end with a legend of their terms (:data:`LEGEND`).
"""

from __future__ import annotations

import csv
import io
import itertools
import textwrap
from pathlib import Path

from analogy.fileio import json_text, write_text_atomic
from pipeline.adapting import GIVE_UP_DEG, GIVE_UP_MM, GIVE_UP_PRESSED

from .baselines import SEARCH_TRIALS
from .plot import plot_rates
from .records import Evaluation, OpResult, SceneResult
from .stats import Rate

# ----------------------------------------------------------------------------- flat rows

#: Columns of :func:`to_csv`, one row per (scene, operation); ``first_action_*`` repeat the scene's
#: first action on each of its analogy rows (empty for baselines).
CSV_COLUMNS: tuple[str, ...] = (
    "scene", "family", "path", "target", "op", "method", "top1_success", "success_with_fallback", "rank", "trials",
    "seconds", "top1_source", "top1_example_id", "top1_rotation", "top1_score", "top1_suggested", "candidates",
    "repeated", "success_source", "impossible", "first_action_op", "first_action_success", "knowledge",
    "near_copies", "error", "error_type",
)  # fmt: skip
#: Columns of the Markdown scene table.
MD_COLUMNS: tuple[str, ...] = (
    "scene", "family", "op", "top1_success", "success_with_fallback", "rank", "success_source", "trials", "seconds",
    "top1_source", "top1_rotation", "top1_score", "first_action_op", "first_action_success", "error",
)  # fmt: skip
#: Digits the Markdown report keeps (it is for reading; JSON and CSV keep every digit): seconds to the
#: millisecond, scores to 1e-3.
MD_DIGITS = {"seconds": 3, "top1_score": 3}

#: Families need at least this many scenes for a block of their own (one scene is its own row).
FAMILY_LEAST = 2


def _flat_row(s: SceneResult, op: str, method: str = "analogy") -> dict:
    r = s.results(method)[op]
    first = s.first_action if method == "analogy" else None
    return {
        "scene": s.scene, "family": s.family, "path": s.path, "target": s.target, "op": op, "method": method,
        "top1_success": r.top1_success, "success_with_fallback": r.success_with_fallback, "rank": r.rank,
        "trials": r.trials, "seconds": round(r.seconds, 6), "top1_source": r.top1_source,
        "top1_example_id": r.top1_example_id, "top1_rotation": r.top1_rotation, "top1_score": r.top1_score,
        "top1_suggested": r.top1_suggested, "candidates": r.candidates, "repeated": r.repeated,
        "success_source": r.success_source, "impossible": r.impossible,
        "first_action_op": None if first is None else first.op,
        "first_action_success": None if first is None else first.success,
        "knowledge": s.knowledge, "near_copies": " ".join(s.near_copies) or None,
        "error": s.error, "error_type": s.error_type,
    }  # fmt: skip


# ----------------------------------------------------------------------------- rates, named

#: The rows of a rates table: (label, key into Evaluation.rates, kind). ``{op}`` rows repeat per operation.
RATE_ROWS: tuple[tuple[str, str, str], ...] = (
    ("first action", "first_action", "success"),
    ("any operation, first tries", "any", "top1"),
    ("any operation, with fallback", "any", "with_fallback"),
    ("{op}, first try", "{op}", "top1"),
    ("{op}, with fallback", "{op}", "with_fallback"),
    ("all pairs, first try", "overall", "top1"),
    ("all pairs, with fallback", "overall", "with_fallback"),
)

#: The terms of the tables, explained (the end of the terminal table and of the Markdown report):
#: term -> its explanation; :func:`legend` picks those a table uses.
LEGEND: dict[str, str] = {
    "first action": "the one action the engine recommends without simulating: of the operations the "
    "best-scored candidate (rank 1) suggests and statics does not rule out, in pull, push, spatula order, the "
    "first with a candidate a test without simulation does not predict to fail (if none has, the first with a "
    "candidate the trial would not refuse, else the first), "
    "with its first candidate in trial order. ok when it reaches the goal as transferred.",
    "first try": "per operation (JSON top1): its first trial reached the goal. The trial order is rank order, "
    "except that candidates predicted to fail (their target would meet something before its goal or be carried "
    "off what carries it, or a pull's cup could not carry it) go after the rest and those the trial would refuse "
    "last, so the first try need not be rank 1.",
    "with fallback": "some trial of the operation reached the goal within the budget: the candidates in trial "
    "order, then small changes of the failed ones (adaptation).",
    "any operation": "the scene counts once when some operation reached the goal; its first tries are up to "
    "one try per operation, the first action's among them.",
    "ok rank N (k trials)": "the candidate ranked N (as solve prints it) reached the goal at the k-th trial of "
    "the operation; k can be below N, as ranks without a suggestion for the operation and repeated "
    "suggestions cost no trial and candidates predicted to fail go last. adapted: a small change of that "
    "candidate reached it. (1 trial) is the first try.",
    "FAIL (k trials)": "nothing reached the goal. k can be below the budget: a suggestion already simulated is "
    "not simulated again and costs nothing, and adaptation can run out of variants to try.",
    "gave up": f"every candidate pressed on the target with at least {GIVE_UP_PRESSED:.0%} of the arm's force "
    f"and moved it less than {GIVE_UP_MM:g} mm and {GIVE_UP_DEG:g} degrees, so no adaptation was tried (the "
    "reason is in the JSON's gave_up).",
    "impossible (statics)": "statics ruled the operation out before any trial: moving the target needs more "
    "force than its effector gives (the numbers are in the JSON's impossible).",
    "fixed, random, search": "baselines without knowledge, on the same scenes in the same physics, tried in "
    "the analogy's trial order (search: its own sweep); per scene, the operations that reached the goal.",
    "possible (trial k)": "the dense search reached the goal with the operation at its k-th action; not "
    "found (k trials): none of its k actions did.",
    "not tried": "--until-feasible: an earlier operation (pull, push, spatula order) reached the goal, so the "
    "search stopped there.",
    "oracle-feasible": f"the dense search (up to {SEARCH_TRIALS} trials per operation, never told what the "
    "analogy did) reached the goal with some operation.",
    "k/n p% [lo-hi%]": "k successes of n scenes (all pairs: of n scene-operation pairs) with the 95 % Wilson "
    "score interval; a scene that could not be evaluated counts as a failure.",
    "time": "wall time of the scene: loading, solving, building the world and every trial, baselines included.",
}


def legend(e: Evaluation, timings: bool = True) -> list[str]:
    """The LEGEND terms the tables of ``e`` use, as "term: explanation" lines."""
    if e.mode == "oracle":
        terms = ["possible (trial k)", *(["not tried"] if e.settings.get("until_feasible") else []), "oracle-feasible",
                 "k/n p% [lo-hi%]"]
    else:
        terms = [*(["first action"] if e.has_first_action() else []), "first try", "with fallback", "any operation",
                 "ok rank N (k trials)", "FAIL (k trials)",
                 *(["gave up"] if any(r.gave_up for s in e.scenes for r in s.ops.values()) else []),
                 *(["impossible (statics)"] if any(r.impossible for s in e.scenes for r in s.ops.values()) else []),
                 *(["fixed, random, search"] if e.baselines else []),
                 *(["oracle-feasible"] if "search" in e.baselines else []), "k/n p% [lo-hi%]"]
    terms += ["time"] if timings else []
    return [f"{term}: {LEGEND[term]}" for term in terms]


def _rate_rows(e: Evaluation, rates_by_method: dict) -> list[tuple[str, list]]:
    """(label, [Rate or None per method]) for each row of RATE_ROWS that some method has; a run of
    ``{op}`` rows is given once per operation (its first try, then its fallback)."""
    expanded = []
    for per_op, group in itertools.groupby(RATE_ROWS, key=lambda row: "{op}" in row[1]):
        group = list(group)
        ops = e.ops if per_op else (None,)
        expanded += [(label.format(op=op), key.format(op=op), kind) for op in ops for label, key, kind in group]
    rows = []
    for label, key, kind in expanded:
        cells = [(rates or {}).get(key, {}).get(kind) for rates in rates_by_method.values()]
        if any(c is not None for c in cells):
            rows.append((label, cells))
    return rows


def _methods(e: Evaluation) -> list[str]:
    return ["analogy", *e.baselines]


def _method_label(e: Evaluation, method: str) -> str:
    if e.mode == "oracle":
        return "oracle (search)"
    if method == "random":
        return f"random ({e.settings.get('budget')})"
    return method


# ----------------------------------------------------------------------------- CSV and Markdown


def to_json(evaluation: Evaluation, timings: bool = True) -> str:
    """The JSON document (:meth:`Evaluation.to_dict`) as indented text ending in a newline (strict JSON:
    a non-finite number is an error naming its key, never ``NaN`` or ``Infinity``)."""
    return json_text(evaluation.to_dict(timings))


def to_csv(evaluation: Evaluation, timings: bool = True) -> str:
    """One row per (scene, operation); booleans true/false, None as an empty field."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    columns = [c for c in CSV_COLUMNS if timings or c != "seconds"]
    writer.writerow(columns)
    for s in evaluation.scenes:
        for method in ("analogy", *evaluation.baselines):
            for op in evaluation.ops:
                row = _flat_row(s, op, method)
                writer.writerow([_csv_value(row[c]) for c in columns])
    return buffer.getvalue()


def to_markdown(evaluation: Evaluation, timings: bool = True) -> str:
    """A Markdown report: the per-scene table, then the success rates with the baselines beside the analogy
    (over all scenes, over the oracle-feasible ones when search ran, per family), then the legend."""
    e = evaluation
    lines = [f"# {e.title()}", "", e.knowledge_line(), ""]
    if e.partial:
        lines += [f"**Partial:** interrupted after {len(e.scenes)} of {e.total} scenes.", ""]
    columns = [c for c in MD_COLUMNS if timings or c != "seconds"]
    lines += ["## Scenes", "", _md_row(columns), _md_row(["---"] * len(columns))]
    for s in e.scenes:
        for op in e.ops:
            row = _flat_row(s, op)
            lines.append(_md_row([_md_value(row[c], MD_DIGITS.get(c)) for c in columns]))
    lines.append("")
    if e.verify:
        methods = _methods(e)
        lines += [f"## Success rates over all {len(e.scenes)} scenes (95 % Wilson score intervals)", ""]
        lines += _md_rates(e, {m: e.rates(method=m) for m in methods})
        if e.possible_rates() is not None:
            lines += ["", f"## Over the {len(e.feasible())} oracle-feasible scenes (the dense search reached the "
                      "goal; per operation: over the scenes where it reached it with that operation)", ""]
            lines += _md_rates(e, {m: e.possible_rates(m) for m in methods})
        for family in e.families(FAMILY_LEAST):
            scenes = [s for s in e.scenes if s.family == family]
            lines += ["", f"### Family {family} ({len(scenes)} scenes)", ""]
            lines += _md_rates(e, {m: e.rates(scenes, method=m) for m in methods})
        lines += ["", "## Legend", ""] + [f"- {item}" for item in legend(e, timings)]
        lines.append("")
    return "\n".join(lines)


def _csv_value(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _md_value(value, digits: int | None = None) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.{digits if digits is not None else 3}f}"
    return str(value).replace("|", "\\|").replace("\n", " ")


def _md_row(cells) -> str:
    return "| " + " | ".join(cells) + " |"


def _md_rates(e: Evaluation, rates_by_method: dict) -> list[str]:
    """A Markdown table: one row per rate (RATE_ROWS), one column per method: ``k/n (rate) [lo – hi]``."""
    head = ["rate", *(_method_label(e, m) for m in rates_by_method)]
    lines = [_md_row(head), _md_row(["---"] * len(head))]
    for label, cells in _rate_rows(e, rates_by_method):
        lines.append(_md_row([label, *("-" if r is None else _md_rate(r) for r in cells)]))
    errors = [str((rates or {}).get("any", {}).get("errors", "-")) for rates in rates_by_method.values()]
    lines.append(_md_row(["scenes with errors (failures)", *errors]))
    return lines


def _md_rate(rate: Rate) -> str:
    if rate.n == 0:
        return f"0/0 [{rate.lo:.4f} – {rate.hi:.4f}]"
    return f"{rate.k}/{rate.n} ({rate.k / rate.n:.4f}) [{rate.lo:.4f} – {rate.hi:.4f}]"


# ----------------------------------------------------------------------------- text table


def _cell(r: OpResult, verify: bool, oracle: bool = False) -> str:
    if not verify:
        if r.top1_source is None:
            return "-"
        mark = "" if r.top1_suggested else " (none)"
        return f"{r.top1_source} {r.top1_rotation} {r.top1_score:.3f}{mark}"
    count = f"{r.trials} trial{'s' if r.trials != 1 else ''}"
    trials = f"({count})"
    if oracle:
        if r.success_with_fallback is None:
            return "not tried"
        return f"possible (trial {r.rank})" if r.success_with_fallback else f"not found {trials}"
    if r.impossible:
        return "impossible (statics)"
    if r.success_with_fallback:
        return f"ok rank {r.rank}" + (" adapted" if r.adapted else "") + f" {trials}"
    if r.candidates == 0 and r.top1_source is not None:
        return "FAIL (no suggestion)"
    return f"FAIL ({count}, gave up)" if r.gave_up else f"FAIL {trials}"


def _first_cell(s: SceneResult) -> str:
    first = s.first_action
    if first is None or first.success is None:
        return "-"
    if first.op is None:
        return "FAIL (none)"
    return f"{'ok' if first.success else 'FAIL'} {first.op}"


def _baseline_cell(s: SceneResult, method: str, ops) -> str:
    results = s.results(method)
    done = [op for op in ops if results[op].success_with_fallback]
    return " ".join(done) if done else "none"


def _pct(rate: Rate | None) -> str:
    if rate is None:
        return "-"
    if rate.n == 0:
        return "-/0"
    return f"{rate.k}/{rate.n} {100 * rate.k / rate.n:3.0f}% [{100 * rate.lo:.0f}-{100 * rate.hi:.0f}%]"


def _columns(header: list[str], rows: list[list[str]], gap: str = "  ") -> list[str]:
    """Fixed-width lines: each column as wide as its widest cell (header included), trailing spaces cut."""
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    return [gap.join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in [header, *rows]]


def text_table(e: Evaluation, timings: bool = True) -> str:
    """A readable fixed-width table of the scenes and the success rates, for a terminal (see the module
    docstring); ``timings`` adds each scene's wall time."""
    oracle = e.mode == "oracle"
    lines = [e.title() + (f"  (PARTIAL: {len(e.scenes)} of {e.total})" if e.partial else ""), e.knowledge_line(), ""]
    families = any(s.family is not None for s in e.scenes)
    first = e.verify and e.has_first_action()
    header = ["scene", *(["family"] if families else []), *(["first action"] if first else []), *e.ops,
              *e.baselines, *(["time"] if timings else [])]
    rows, notes = [], {}
    for s in e.scenes:
        row = [s.scene, *([s.family or "-"] if families else []), *([_first_cell(s)] if first else []),
               *(_cell(s.ops[op], e.verify, oracle) for op in e.ops),
               *(_baseline_cell(s, m, e.ops) for m in e.baselines), *([f"{s.seconds:.2f} s"] if timings else [])]
        rows.append(row)
        notes[len(rows) - 1] = ([f"near-copies left out: {', '.join(s.near_copies)}"] if s.near_copies else []) + (
            [f"error: {s.error}"] if s.error is not None else [])
    table = _columns(header, rows)
    lines.append(table[0])
    for i, line in enumerate(table[1:]):
        lines.append(line)
        lines += [f"{'':<{len(rows[i][0])}}  {note}" for note in notes[i]]
    if e.verify:
        lines += [""] + (_oracle_summary(e) if oracle else _text_summary(e))
        lines += ["", "legend:"] + [wrapped for item in legend(e, timings) for wrapped in
                                    textwrap.wrap(item, 100, initial_indent="  ", subsequent_indent="      ")]
    return "\n".join(lines) + "\n"


def _text_summary(e: Evaluation) -> list[str]:
    methods = _methods(e)
    lines = [f"success over all {len(e.scenes)} scenes (k/n, 95% Wilson score interval):"]
    lines += _text_rates(e, {m: e.rates(method=m) for m in methods})
    if e.possible_rates() is not None:
        lines += ["", f"over the {len(e.feasible())} oracle-feasible scenes (the dense search reached the goal; "
                  "per operation: over the scenes where it reached it with that operation):"]
        lines += _text_rates(e, {m: e.possible_rates(m) for m in methods})
    blocks = e.families(FAMILY_LEAST)
    if blocks:
        lines += ["", f"per family (families of {FAMILY_LEAST} or more scenes):"]
        header = ["family", "scenes", *(["first action"] if e.has_first_action() else []),
                  "any, first tries", "any, with fallback", *(f"{_method_label(e, m)}, any" for m in e.baselines)]
        rows = []
        for family in blocks:
            scenes = [s for s in e.scenes if s.family == family]
            rates = {m: e.rates(scenes, method=m) for m in methods}
            a = rates["analogy"]
            rows.append([family, str(len(scenes)),
                         *([_pct(a["first_action"]["success"])] if "first_action" in a else []),
                         _pct(a["any"]["top1"]), _pct(a["any"]["with_fallback"]),
                         *(_pct(rates[m]["any"]["with_fallback"]) for m in e.baselines)])  # fmt: skip
        lines += ["  " + line for line in _columns(header, rows)]
    return lines


def _text_rates(e: Evaluation, rates_by_method: dict) -> list[str]:
    header = ["", *(_method_label(e, m) for m in rates_by_method)]
    rows = [[label, *(_pct(r) for r in cells)] for label, cells in _rate_rows(e, rates_by_method)]
    errors = [str((rates or {}).get("any", {}).get("errors", "-")) for rates in rates_by_method.values()]
    rows.append(["scenes with errors (failures)", *errors])
    return ["  " + line for line in _columns(header, rows)]


def _oracle_summary(e: Evaluation) -> list[str]:
    rates = e.rates()
    lines = [f"oracle over all {len(e.scenes)} scenes (k/n, 95% Wilson score interval):"]
    rows = [["feasible (some operation reached the goal)", _pct(rates["any"]["with_fallback"])]]
    untried = e.settings.get("until_feasible")
    rows += [[f"{op} possible" + (" (at least: --until-feasible)" if untried else ""), _pct(rates[op]["with_fallback"])]
             for op in e.ops]
    rows.append(["scenes with errors (not feasible)", str(rates["any"]["errors"])])
    return lines + ["  " + line for line in _columns(["", "oracle (search)"], rows)]


# ----------------------------------------------------------------------------- files


def write_reports(evaluation: Evaluation, json_path=None, csv_path=None, markdown_path=None, plot_path=None,
                  timings: bool = True) -> list[Path]:
    """Write the requested files (any may be None); returns the paths written. OutputFileError naming one that cannot be."""
    written = []
    for path, text in ((json_path, to_json), (csv_path, to_csv), (markdown_path, to_markdown)):
        if path is None:
            continue
        written.append(write_text_atomic(path, text(evaluation, timings)))
    if plot_path is not None:
        written.append(plot_rates([evaluation], plot_path))
    return written


__all__ = ["CSV_COLUMNS", "LEGEND", "MD_COLUMNS", "RATE_ROWS", "legend", "text_table", "to_csv", "to_json",
           "to_markdown", "write_reports"]
