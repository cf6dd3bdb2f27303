"""The output formats of an :class:`~sim.results.Evaluation`, besides its JSON.

One flat row per (scene, operation) makes the CSV (:func:`to_csv`) and the
Markdown scene table (:func:`to_markdown`); :func:`text_table` is the terminal
table, :func:`plot_rates` the PNG bar chart (matplotlib, checked beforehand by
:func:`check_plotting`); :func:`write_reports` writes the files asked for.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

from analogy.errors import BadValueError

from .results import Evaluation, OpResult, SceneResult
from .stats import Rate

# ----------------------------------------------------------------------------- flat rows

#: Columns of :func:`to_csv`, one row per (scene, operation).
CSV_COLUMNS: tuple[str, ...] = (
    "scene", "family", "path", "target", "op", "top1_success", "success_with_fallback", "rank", "trials",
    "seconds", "top1_source", "top1_example_id", "top1_rotation", "top1_score", "top1_suggested", "candidates",
    "success_source", "knowledge", "error",
)  # fmt: skip
#: Columns of the Markdown scene table.
MD_COLUMNS: tuple[str, ...] = (
    "scene", "family", "op", "top1_success", "success_with_fallback", "rank", "trials", "seconds",
    "top1_source", "top1_rotation", "top1_score", "error",
)  # fmt: skip


def _flat_row(s: SceneResult, op: str) -> dict:
    r = s.ops[op]
    return {
        "scene": s.scene, "family": s.family, "path": s.path, "target": s.target, "op": op,
        "top1_success": r.top1_success, "success_with_fallback": r.success_with_fallback, "rank": r.rank,
        "trials": r.trials, "seconds": round(r.seconds, 6), "top1_source": r.top1_source,
        "top1_example_id": r.top1_example_id, "top1_rotation": r.top1_rotation, "top1_score": r.top1_score,
        "top1_suggested": r.top1_suggested, "candidates": r.candidates, "success_source": r.success_source,
        "knowledge": s.knowledge, "error": s.error,
    }  # fmt: skip


# ----------------------------------------------------------------------------- CSV and Markdown


def to_csv(evaluation: Evaluation, timings: bool = True) -> str:
    """One row per (scene, operation); booleans true/false, None as an empty field."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    columns = [c for c in CSV_COLUMNS if timings or c != "seconds"]
    writer.writerow(columns)
    for s in evaluation.scenes:
        for op in evaluation.ops:
            row = _flat_row(s, op)
            writer.writerow([_csv_value(row[c]) for c in columns])
    return buffer.getvalue()


def to_markdown(evaluation: Evaluation, timings: bool = True) -> str:
    """A Markdown report: the per-scene table, then success rates (and per family)."""
    lines = [f"# {evaluation.title()}", ""]
    if evaluation.partial:
        lines += [f"**Partial:** interrupted after {len(evaluation.scenes)} of {evaluation.total} scenes.", ""]
    columns = [c for c in MD_COLUMNS if timings or c != "seconds"]
    lines += ["## Scenes", "", _md_row(columns), _md_row(["---"] * len(columns))]
    for s in evaluation.scenes:
        for op in evaluation.ops:
            row = _flat_row(s, op)
            lines.append(_md_row([_md_value(row[c]) for c in columns]))
    lines.append("")
    if evaluation.verify:
        lines += ["## Success rates (95 % Wilson score intervals)", ""]
        lines += _md_rates(evaluation.rates())
        for family in evaluation.families():
            lines += ["", f"### Family {family}", ""]
            lines += _md_rates(evaluation.rates([s for s in evaluation.scenes if s.family == family]))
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


def _md_value(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return repr(value)
    return str(value).replace("|", "\\|").replace("\n", " ")


def _md_row(cells) -> str:
    return "| " + " | ".join(cells) + " |"


def _md_rates(rates: dict) -> list[str]:
    head = ["op", "top-1 k", "n", "top-1 rate", "top-1 95% CI", "fallback k", "fallback rate", "fallback 95% CI", "errors"]
    lines = [_md_row(head), _md_row(["---"] * len(head))]
    for key, r in rates.items():
        t, f = r["top1"], r["with_fallback"]
        lines.append(_md_row([
            key, str(t.k), str(t.n), _md_rate(t), f"{t.lo:.4f} – {t.hi:.4f}",
            str(f.k), _md_rate(f), f"{f.lo:.4f} – {f.hi:.4f}", str(r["errors"]),
        ]))  # fmt: skip
    return lines


def _md_rate(rate: Rate) -> str:
    return "-" if rate.rate is None else f"{rate.rate:.4f}"


# ----------------------------------------------------------------------------- text table


def _cell(r: OpResult, verify: bool) -> str:
    if not verify:
        if r.top1_source is None:
            return "-"
        mark = "" if r.top1_suggested else " (none)"
        return f"{r.top1_source} {r.top1_rotation} {r.top1_score:.3f}{mark}"
    if r.success_with_fallback:
        how = "ok top-1" if r.top1_success else f"ok rank {r.rank}"
    elif r.candidates == 0 and r.top1_source is not None:
        return "FAIL (no suggestion)"
    else:
        how = "FAIL"
    return f"{how} ({r.trials} trial{'s' if r.trials != 1 else ''})"


def _pct(rate: Rate) -> str:
    if rate.n == 0:
        return "-/0"
    return f"{rate.k}/{rate.n} {100 * rate.k / rate.n:3.0f}% [{100 * rate.lo:.0f}-{100 * rate.hi:.0f}%]"


def text_table(e: Evaluation) -> str:
    """A readable fixed-width table of the scenes and the success rates, for a terminal."""
    lines = [e.title() + (f"  (PARTIAL: {len(e.scenes)} of {e.total})" if e.partial else "")]
    lines.append(f"knowledge: {e.kb}")
    width = max([len("scene")] + [len(s.scene) for s in e.scenes])
    fam = max([len("family")] + [len(s.family or "-") for s in e.scenes])
    cells = {s.scene + s.path: [_cell(s.ops[op], e.verify) for op in e.ops] for s in e.scenes}
    col = max([22] + [len(c) for row in cells.values() for c in row])
    lines.append((f"{'scene':<{width}}  {'family':<{fam}}  " + "  ".join(f"{op:<{col}}" for op in e.ops)).rstrip())
    for s in e.scenes:
        row = "  ".join(f"{c:<{col}}" for c in cells[s.scene + s.path]).rstrip()
        lines.append(f"{s.scene:<{width}}  {s.family or '-':<{fam}}  {row}")
        if s.error is not None:
            lines.append(f"{'':<{width}}  error: {s.error}")
    if e.verify:
        lines.append("")
        lines.append("success, 95% Wilson score interval:")
        lines += _text_rates(e.rates(), "")
        for family in e.families():
            lines.append(f"family {family}:")
            lines += _text_rates(e.rates([s for s in e.scenes if s.family == family]), "  ")
    return "\n".join(lines) + "\n"


def _text_rates(rates: dict, indent: str) -> list[str]:
    lines = [f"{indent}{'':<9}{'top-1':<24}{'with fallback':<24}errors"]
    for key, r in rates.items():
        lines.append(f"{indent}{key:<9}{_pct(r['top1']):<24}{_pct(r['with_fallback']):<24}{r['errors']}")
    return lines


# ----------------------------------------------------------------------------- plot


def check_plotting(verify: bool = True) -> None:
    """Raise BadValueError unless a plot can be made: ``verify`` is set and matplotlib imports.

    Call it before a long evaluation whose plot is asked for.
    """
    if not verify:
        raise BadValueError("a plot of success rates needs a verified evaluation (--verify)")
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise BadValueError(
            "plotting needs matplotlib, which is not installed: pip install matplotlib (or analogy[plot])"
        ) from None


def plot_rates(evaluations, path) -> Path:
    """PNG of success rates by operation (and overall): per evaluation (mode) a top-1 and a fallback bar,
    with 95 % Wilson intervals as error bars. Needs matplotlib (Agg backend, no display).

    Raises BadValueError if matplotlib is missing or an evaluation was not verified.
    """
    evaluations = list(evaluations)
    check_plotting(verify=bool(evaluations) and all(e.verify for e in evaluations))
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    keys = list(dict.fromkeys(k for e in evaluations for k in (*e.ops, "overall")))
    series = []
    for e in evaluations:
        rates = e.rates()
        label = f"single {e.single}" if e.mode == "single" else e.mode
        for kind, name in (("top1", "top-1"), ("with_fallback", "with fallback")):
            series.append((f"{label}, {name}", [rates.get(k, {}).get(kind) for k in keys]))
    figure = Figure(figsize=(max(5.0, 1.6 * len(keys) + 1.0), 4.0), dpi=100)
    FigureCanvasAgg(figure)
    axes = figure.add_subplot(1, 1, 1)
    width = 0.8 / len(series)
    for i, (label, rates) in enumerate(series):
        xs = [j + (i - (len(series) - 1) / 2) * width for j in range(len(keys))]
        ys = [r.rate if r is not None and r.rate is not None else 0.0 for r in rates]
        low = [y - r.lo if r is not None and r.n else 0.0 for y, r in zip(ys, rates)]
        high = [r.hi - y if r is not None and r.n else 0.0 for y, r in zip(ys, rates)]
        axes.bar(xs, ys, width=width, label=label, yerr=[low, high], capsize=3)
    axes.set_xticks(range(len(keys)), keys)
    axes.set_ylim(0.0, 1.05)
    axes.set_ylabel("success rate (95% Wilson interval)")
    n = max(len(e.scenes) for e in evaluations)
    axes.set_title(f"Success rates over {n} scenes" + (" (partial)" if any(e.partial for e in evaluations) else ""))
    axes.legend(fontsize="small", loc="upper right")
    figure.tight_layout()
    path = Path(path)
    try:
        figure.savefig(path, format="png")
    except OSError as exc:
        raise BadValueError(f"cannot write the plot {path}: {exc.strerror or exc}") from None
    return path


def write_reports(evaluation: Evaluation, json_path=None, csv_path=None, markdown_path=None, plot_path=None,
                  timings: bool = True) -> list[Path]:
    """Write the requested files (any may be None); returns the paths written. BadValueError if one cannot be."""
    written = []
    for path, text in (
        (json_path, evaluation.to_json if json_path else None),
        (csv_path, evaluation.to_csv if csv_path else None),
        (markdown_path, evaluation.to_markdown if markdown_path else None),
    ):
        if path is None:
            continue
        path = Path(path)
        try:
            path.write_text(text(timings), encoding="utf-8", newline="\n")
        except OSError as exc:
            raise BadValueError(f"cannot write {path}: {exc.strerror or exc}") from None
        written.append(path)
    if plot_path is not None:
        written.append(evaluation.plot(plot_path))
    return written


__all__ = [
    "CSV_COLUMNS",
    "MD_COLUMNS",
    "check_plotting",
    "plot_rates",
    "text_table",
    "to_csv",
    "to_markdown",
    "write_reports",
]
