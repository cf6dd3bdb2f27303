"""Batch evaluation: solve (and verify) every scene of a suite, with success rates.

:func:`evaluate` takes a suite (task files, scene files, folders of them),
picks the knowledge per scene by mode, runs one job per scene and returns an
:class:`Evaluation`: per scene and operation the analogy's top choice and,
with ``verify``, what physics made of it; success rates with 95 % Wilson
score intervals (:mod:`sim.stats`) per operation, overall and per generated
scene family; the same as a table, JSON, CSV, Markdown and a PNG plot.

Knowledge modes (examples always come from a knowledge base, default the
shipped one, :func:`knowledge.default.ensure_default_kb`):

``kb``            every example of the knowledge base, for every scene.
``leave-one-out`` for each scene, the examples of the *other* scenes of the
                  suite: an example belongs to a suite scene when its scene
                  name or its scene file's SHA-256 is that scene's; the scene's
                  own examples, and those of any suite scene of the same name
                  or content (a renamed copy), are left out. Examples of scenes
                  outside the suite are not used. Every suite scene needs an
                  example (UsageError naming those without).
``single``        only the examples whose scene name is ``single`` (the
                  dissertation's "taught on one scene" column), for every scene
                  of the suite (the named scene itself included, if present).

Per scene and operation (:class:`OpResult`): the top-ranked candidate (rank 1
of top_scenes x top_rotations) is the analogy's choice: its source example,
rotation and score. With ``verify`` the candidates are simulated in rank order
until one succeeds (:func:`sim.fallback.verify_solution`, verify_all=False):

- ``rank``                  the candidate rank (1-based, as ``solve`` prints it)
                            of the first success, None if none succeeded;
- ``top1_success``          rank == 1: the top-ranked candidate had a suggestion
                            for this operation and it worked (a top candidate
                            without one, "none", is a failure of the top-1);
- ``success_with_fallback`` any candidate worked;
- ``trials``                suggestions simulated; ``seconds`` their wall time.

Without ``verify`` the success fields are None.

Errors: a scene that cannot be evaluated (a task file or scene that does not
load, a static target, no goal, no knowledge left for it, an unstable world, a
goal that already holds) gives a row with ``error`` set. Such a row counts as
*not successful* in every rate (it stays in n: the suite asked for it), and the
summary reports how many errors each rate holds. Anything that is not an
:class:`~analogy.errors.AnalogyError` is a bug and propagates.

Every scene job is a pure function of (task path, knowledge, settings):
:func:`run_scene`, so it runs the same in this process (``workers=1``), in
spawned worker processes (``workers=N``, one pybullet client each) or on a
Dask cluster (``executor="dask"``). Knowledge travels as the text format of
:mod:`knowledge.textio` plus the example ids, never as pickled user data.
Results are identical whatever runs them (same order, same values); only the
``seconds`` differ, and ``to_dict(timings=False)`` leaves them out.

Ctrl-C (or a ``progress`` callback raising KeyboardInterrupt) stops the
evaluation: the pool is terminated and the scenes finished so far are
returned, in suite order, with ``partial=True``.
"""

from __future__ import annotations

import contextlib
import csv
import functools
import io
import json
import logging
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from analogy.errors import AnalogyError, UsageError
from analogy.examples import OPERATIONS

from .stats import Z95, Rate, rate_of

log = logging.getLogger(__name__)

MODES: tuple[str, ...] = ("kb", "leave-one-out", "single")
EXECUTORS: tuple[str, ...] = ("local", "dask")

#: Scene file suffixes a suite may name directly (the task file beside them is used).
_SCENE_SUFFIXES = (".obj", ".stl", ".ply", ".off", ".glb", ".gltf")


# ----------------------------------------------------------------------------- results


@dataclass(frozen=True)
class OpResult:
    """One operation of one scene.

    top1_success, success_with_fallback : bool, or None without verification
    rank        : candidate rank (1-based) of the first success, None if none
    trials      : suggestions simulated for this operation
    seconds     : wall time of those trials (not part of the comparable result)
    top1_source, top1_example_id, top1_rotation, top1_score : the rank-1 candidate
                  (source scene name, example id, rotation name, score); None without candidates
    top1_suggested : whether the rank-1 candidate has a suggestion for this operation
    candidates  : candidates with a suggestion for this operation (at most top_scenes x top_rotations)
    success_source : source scene name of the candidate that succeeded, None if none
    """

    top1_success: bool | None = None
    success_with_fallback: bool | None = None
    rank: int | None = None
    trials: int = 0
    seconds: float = field(default=0.0, compare=False)
    top1_source: str | None = None
    top1_example_id: int | None = None
    top1_rotation: str | None = None
    top1_score: float | None = None
    top1_suggested: bool = False
    candidates: int = 0
    success_source: str | None = None

    def to_dict(self, timings: bool = True) -> dict:
        """The JSON shape of one operation (``seconds`` only with ``timings``)."""
        data = {
            "top1_success": self.top1_success,
            "success_with_fallback": self.success_with_fallback,
            "rank": self.rank,
            "trials": self.trials,
        }
        if timings:
            data["seconds"] = round(self.seconds, 6)
        data.update(
            top1_source=self.top1_source,
            top1_example_id=self.top1_example_id,
            top1_rotation=self.top1_rotation,
            top1_score=self.top1_score,
            top1_suggested=self.top1_suggested,
            candidates=self.candidates,
            success_source=self.success_source,
        )
        return data


@dataclass(frozen=True)
class SceneResult:
    """One scene of the suite: its per-operation results, or the error that stopped it.

    scene     : the scene's name (its file's stem)
    family    : the task file's ``[meta] family`` (generated scenes), else None
    path      : the task file, as the suite named it
    target    : the task's target object, or None
    knowledge : how many examples the scene was solved with
    ops       : op -> OpResult, in the evaluation's operation order
    error     : why the scene could not be (fully) evaluated, or None
    seconds   : wall time of the whole job (load, solve, world, trials)
    """

    scene: str
    family: str | None
    path: str
    target: str | None
    knowledge: int
    ops: dict
    error: str | None = None
    seconds: float = field(default=0.0, compare=False)

    def to_dict(self, timings: bool = True) -> dict:
        """{"scene", "family", "path", "target", "knowledge", "error", ["seconds"], op: {...}, ...}."""
        data = {
            "scene": self.scene,
            "family": self.family,
            "path": self.path,
            "target": self.target,
            "knowledge": self.knowledge,
            "error": self.error,
        }
        if timings:
            data["seconds"] = round(self.seconds, 6)
        for op, result in self.ops.items():
            data[op] = result.to_dict(timings)
        return data


@dataclass(frozen=True)
class Evaluation:
    """The outcome of :func:`evaluate`: settings, scenes in suite order, and whether it was cut short.

    mode     : "kb", "leave-one-out" or "single"
    ops      : operations evaluated, in OPERATIONS order
    verify   : whether suggestions were simulated
    scenes   : SceneResult per finished scene, in suite order
    partial  : True when interrupted before every scene finished
    total    : scenes in the suite
    kb       : the knowledge base the examples came from
    single   : the scene name of mode "single", else None
    settings : top_scenes, top_rotations, contact, scorer
    """

    mode: str
    ops: tuple[str, ...]
    verify: bool
    scenes: tuple[SceneResult, ...]
    partial: bool = False
    total: int = 0
    kb: str = ""
    single: str | None = None
    settings: dict = field(default_factory=dict)

    # -- numbers ------------------------------------------------------------------------------

    def rates(self, scenes=None, z: float = Z95) -> dict | None:
        """{op: {"top1": Rate, "with_fallback": Rate, "errors": n}, "overall": {...}}, None without verify.

        ``overall`` pools every (scene, operation) pair. Error rows count as
        failures.
        """
        if not self.verify:
            return None
        scenes = self.scenes if scenes is None else scenes
        out = {}
        for op in self.ops:
            out[op] = _rates([s.ops[op] for s in scenes], [s.error for s in scenes], z)
        rows = [s.ops[op] for s in scenes for op in self.ops]
        out["overall"] = _rates(rows, [s.error for s in scenes for _ in self.ops], z)
        return out

    def families(self) -> list[str]:
        """Scene families present (generated scenes), sorted."""
        return sorted({s.family for s in self.scenes if s.family is not None})

    def summary(self) -> dict:
        """{op: {"top1": [k, n, lo, hi], "with_fallback": [...], "errors": e}, "overall": {...}}.

        Without verification: the same keys with None for the rates.
        """
        return _summary_dict(self, self.scenes)

    def family_summary(self) -> dict:
        """family -> the :meth:`summary` of its scenes (generated suites; {} otherwise)."""
        return {f: _summary_dict(self, [s for s in self.scenes if s.family == f]) for f in self.families()}

    # -- outputs ------------------------------------------------------------------------------

    def to_dict(self, timings: bool = True) -> dict:
        """The JSON document. Deterministic: with ``timings=False`` byte-identical between runs."""
        return {
            "mode": self.mode,
            "ops": list(self.ops),
            "verify": self.verify,
            "partial": self.partial,
            "total": self.total,
            "done": len(self.scenes),
            "errors": sum(1 for s in self.scenes if s.error is not None),
            "kb": self.kb,
            "single": self.single,
            "settings": dict(self.settings),
            "scenes": [s.to_dict(timings) for s in self.scenes],
            "summary": self.summary(),
            "families": self.family_summary(),
        }

    def to_json(self, timings: bool = True) -> str:
        """:meth:`to_dict` as indented JSON text, ending in a newline."""
        return json.dumps(self.to_dict(timings), indent=2) + "\n"

    def to_csv(self, timings: bool = True) -> str:
        """One row per (scene, operation); booleans true/false, None as an empty field."""
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        columns = [c for c in CSV_COLUMNS if timings or c != "seconds"]
        writer.writerow(columns)
        for s in self.scenes:
            for op in self.ops:
                row = _flat_row(s, op)
                writer.writerow([_csv_value(row[c]) for c in columns])
        return buffer.getvalue()

    def to_markdown(self, timings: bool = True) -> str:
        """A Markdown report: the per-scene table, then success rates (and per family)."""
        lines = [f"# {self.title()}", ""]
        if self.partial:
            lines += [f"**Partial:** interrupted after {len(self.scenes)} of {self.total} scenes.", ""]
        columns = [c for c in MD_COLUMNS if timings or c != "seconds"]
        lines += ["## Scenes", "", _md_row(columns), _md_row(["---"] * len(columns))]
        for s in self.scenes:
            for op in self.ops:
                row = _flat_row(s, op)
                lines.append(_md_row([_md_value(row[c]) for c in columns]))
        lines.append("")
        if self.verify:
            lines += ["## Success rates (95 % Wilson score intervals)", ""]
            lines += _md_rates(self.rates())
            for family in self.families():
                lines += ["", f"### Family {family}", ""]
                lines += _md_rates(self.rates([s for s in self.scenes if s.family == family]))
            lines.append("")
        return "\n".join(lines)

    def title(self) -> str:
        """One line: mode, what was done, operations."""
        mode = f"single ({self.single})" if self.mode == "single" else self.mode
        what = "verified in physics" if self.verify else "analogy only (not verified)"
        return f"Evaluation: {mode}, {len(self.scenes)} scenes, {what}, ops {', '.join(self.ops)}"

    def table(self) -> str:
        """A readable fixed-width table of the scenes and the success rates, for a terminal."""
        return _text_table(self)

    def plot(self, path) -> Path:
        """Write a PNG bar chart of success rates by operation (see :func:`plot_rates`)."""
        return plot_rates([self], path)


def _rates(results, errors, z) -> dict:
    top1 = [r.top1_success is True for r in results]
    fallback = [r.success_with_fallback is True for r in results]
    n = len(results)
    return {
        "top1": rate_of(sum(top1), n, z),
        "with_fallback": rate_of(sum(fallback), n, z),
        "errors": sum(1 for e in errors if e is not None),
    }


def _summary_dict(evaluation: Evaluation, scenes) -> dict:
    rates = evaluation.rates(scenes)
    keys = (*evaluation.ops, "overall")
    if rates is None:
        errors = sum(1 for s in scenes if s.error is not None)
        return {
            k: {"top1": None, "with_fallback": None, "errors": errors * (len(evaluation.ops) if k == "overall" else 1)}
            for k in keys
        }
    return {
        k: {"top1": rates[k]["top1"].as_list(), "with_fallback": rates[k]["with_fallback"].as_list(),
            "errors": rates[k]["errors"]}
        for k in keys
    }  # fmt: skip


# ----------------------------------------------------------------------------- flat rows

#: Columns of :meth:`Evaluation.to_csv`, one row per (scene, operation).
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


def _text_table(e: Evaluation) -> str:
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
    """Raise UsageError unless a plot can be made: ``verify`` is set and matplotlib imports.

    Call it before a long evaluation whose plot is asked for.
    """
    if not verify:
        raise UsageError("a plot of success rates needs a verified evaluation (--verify)")
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise UsageError(
            "plotting needs matplotlib, which is not installed: pip install matplotlib (or analogy[plot])"
        ) from None


def plot_rates(evaluations, path) -> Path:
    """PNG of success rates by operation (and overall): per evaluation (mode) a top-1 and a fallback bar,
    with 95 % Wilson intervals as error bars. Needs matplotlib (Agg backend, no display).

    Raises UsageError if matplotlib is missing or an evaluation was not verified.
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
        raise UsageError(f"cannot write the plot {path}: {exc.strerror or exc}") from None
    return path


def write_reports(evaluation: Evaluation, json_path=None, csv_path=None, markdown_path=None, plot_path=None,
                  timings: bool = True) -> list[Path]:
    """Write the requested files (any may be None); returns the paths written. UsageError if one cannot be."""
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
            raise UsageError(f"cannot write {path}: {exc.strerror or exc}") from None
        written.append(path)
    if plot_path is not None:
        written.append(evaluation.plot(plot_path))
    return written


# ----------------------------------------------------------------------------- the suite


def collect_suite(paths) -> list[Path]:
    """The task files of a suite, in order, each once.

    Each path is a task file (.toml), a scene file (the task file beside it,
    same stem, is used) or a folder (every ``*.toml`` in it with a ``[task]``
    target, sorted by name; one that does not parse is kept, to show as an
    error row). Raises UsageError for a missing path, a scene without a task
    file, or a suite without any task file.
    """
    from analogy.task import task_path_for

    if isinstance(paths, (str, Path)):
        paths = [paths]
    found: list[Path] = []
    for given in paths:
        path = Path(given)
        if path.is_dir():
            inside = sorted((p for p in path.glob("*.toml") if p.is_file() and _has_target(p)), key=lambda p: p.name)
            if not inside:
                raise UsageError(f"no task files with a [task] target in folder {path}")
            found += inside
        elif not path.exists():
            raise UsageError(f"no such scene, task file or folder: {path}")
        elif path.suffix.lower() == ".toml":
            found.append(path)
        else:
            beside = task_path_for(path)
            if not beside.is_file():
                raise UsageError(
                    f"{path} has no task file beside it ({beside.name}); evaluation needs a task with a target "
                    "and faces to expose"
                )
            found.append(beside)
    if not found:
        raise UsageError("the suite is empty: give scene files, task files or folders of them")
    seen, unique = set(), []
    for path in found:
        key = path.resolve()
        if key not in seen:
            seen.add(key)
            unique.append(path)
    return unique


def _has_target(path: Path) -> bool:
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return True  # keep it: the job reports why it does not load
    task = data.get("task")
    return isinstance(task, dict) and "target" in task


# ----------------------------------------------------------------------------- knowledge


@dataclass(frozen=True)
class Knowledge:
    """Examples as plain data for a worker: knowledge.textio text and their ids (in order)."""

    text: str
    ids: tuple

    @classmethod
    def of(cls, examples) -> Knowledge:
        """The Knowledge of a list of Example (ids kept)."""
        from knowledge.textio import dumps

        return cls(dumps(examples), tuple(e.id for e in examples))

    def examples(self) -> list:
        """The Example list back, ids set (parsed once per process and text)."""
        return list(_parse_knowledge(self.text, self.ids))


@functools.lru_cache(maxsize=4)
def _parse_knowledge(text: str, ids: tuple) -> tuple:
    import dataclasses

    from knowledge.textio import loads

    examples = loads(text, "<knowledge sent to a worker>")
    return tuple(dataclasses.replace(e, id=i) for e, i in zip(examples, ids))


def example_matches(example, name: str, sha256: str | None) -> bool:
    """True when ``example`` was taught on the scene called ``name`` or on a file of content ``sha256``."""
    return example.scene == name or bool(sha256 and example.scene_sha256 and example.scene_sha256 == sha256)


def leave_one_out(identities, examples) -> list[tuple[int, ...] | None]:
    """Per suite scene, the positions (into ``examples``) of its leave-one-out knowledge.

    identities : per suite scene (name, sha256 of its scene file or None), or None for a
                 scene that does not load (its entry is None too: the job reports the error)

    A scene's knowledge is every example of another suite scene (matched by
    name or content, :func:`example_matches`), minus every example matching the
    scene itself or any suite scene of the same name or content. Raises
    UsageError naming the suite scenes without any example.
    """
    known = [i for i in identities if i is not None]
    missing = sorted({name for name, sha in known if not any(example_matches(e, name, sha) for e in examples)})
    if missing:
        raise UsageError(
            f"leave-one-out needs a taught example of every scene of the suite; the knowledge base has none for: "
            f"{', '.join(missing)} (teach them with: analogy teach SCENE --kb FILE, or use --kb / --single)"
        )
    of_suite = [any(example_matches(e, name, sha) for name, sha in known) for e in examples]
    result: list[tuple[int, ...] | None] = []
    for identity in identities:
        if identity is None:
            result.append(None)
            continue
        name, sha = identity
        group = [(n, s) for n, s in known if n == name or (sha is not None and s == sha)]
        keep = tuple(
            i for i, e in enumerate(examples)
            if of_suite[i] and not any(example_matches(e, n, s) for n, s in group)
        )  # fmt: skip
        result.append(keep)
    return result


def _identity(task_path: Path) -> tuple[str, str | None] | None:
    """(scene name, scene file sha256) of a task file, None when it does not load."""
    from analogy.scene import file_sha256
    from analogy.task import load_task

    try:
        task = load_task(task_path)
    except AnalogyError:
        return None
    try:
        sha = file_sha256(task.scene_file)
    except OSError:
        sha = None
    return task.scene_file.stem, sha


# ----------------------------------------------------------------------------- one scene


@dataclass(frozen=True)
class Settings:
    """What every scene job needs besides its task and knowledge (plain data)."""

    verify: bool = False
    ops: tuple[str, ...] = OPERATIONS
    top_scenes: int = 3
    top_rotations: int = 3
    contact: str = "exact"
    tolerance: float | None = None
    scorer: str = "legacy"


@dataclass(frozen=True)
class SceneJob:
    """One scene to evaluate: its task file and the positions of its examples in the Knowledge (None: all)."""

    index: int
    path: str
    examples: tuple[int, ...] | None = None


def run_scene(job: SceneJob, knowledge: Knowledge, settings: Settings) -> tuple[int, SceneResult]:
    """Evaluate one scene: load, solve, and with ``settings.verify`` simulate with fallback.

    A pure function of its arguments (plus the files they name), so any process
    can run it; returns (job.index, SceneResult). AnalogyErrors become the
    row's ``error``.
    """
    start = time.perf_counter()
    result = _scene(job, knowledge, settings)
    return job.index, _with_seconds(result, time.perf_counter() - start)


def _with_seconds(result: SceneResult, seconds: float) -> SceneResult:
    import dataclasses

    return dataclasses.replace(result, seconds=seconds)


def _scene(job: SceneJob, knowledge: Knowledge, settings: Settings) -> SceneResult:
    from analogy.scene import load_scene
    from analogy.scoring import get_scorer
    from analogy.solve import solve
    from analogy.task import check_task, load_task

    from .verify import require_goal

    path = Path(job.path)
    examples = knowledge.examples()
    if job.examples is not None:
        examples = [examples[i] for i in job.examples]
    row = dict(scene=path.stem, family=None, path=job.path, target=None, knowledge=len(examples))
    failed = _empty_ops(settings)
    try:
        task = load_task(path)
        row.update(scene=task.scene_file.stem, family=_family(task), target=task.target)
        scene = load_scene(task.scene_file, task.unit, task.up)
        check_task(task, scene.names)
        require_goal(task)
    except AnalogyError as exc:
        return SceneResult(**row, ops=failed, error=str(exc))
    if not examples:
        return SceneResult(**row, ops=failed, error="no knowledge for this scene: no example to solve it with")
    try:
        solution = solve(
            scene, task.target, examples, contact_method=settings.contact, tolerance=settings.tolerance,
            weights=get_scorer(settings.scorer), top_examples=settings.top_scenes, top_rotations=settings.top_rotations,
        )  # fmt: skip
    except AnalogyError as exc:
        return SceneResult(**row, ops=failed, error=str(exc))
    choices = {op: _choice(solution, op) for op in settings.ops}
    if not settings.verify:
        return SceneResult(**row, ops=choices)
    from .fallback import verify_solution

    try:
        verified = verify_solution(solution, task, ops=settings.ops, verify_all=False)
    except AnalogyError as exc:
        ops = {op: _replace(c, top1_success=False, success_with_fallback=False) for op, c in choices.items()}
        return SceneResult(**row, ops=ops, error=str(exc))
    ops = {}
    for op, choice in choices.items():
        trials = [t for t in verified.trials if t.op == op]
        first = verified.first_success[op]
        rank = None if first is None else first.candidate.rank
        ops[op] = _replace(
            choice, top1_success=rank == 1, success_with_fallback=first is not None, rank=rank, trials=len(trials),
            seconds=sum((t.result.wall_s for t in trials), 0.0),
            success_source=None if first is None else first.candidate.example.scene,
        )  # fmt: skip
    return SceneResult(**row, ops=ops)


def _replace(result: OpResult, **changes) -> OpResult:
    import dataclasses

    return dataclasses.replace(result, **changes)


def _empty_ops(settings: Settings) -> dict:
    flag = False if settings.verify else None
    return {op: OpResult(top1_success=flag, success_with_fallback=flag) for op in settings.ops}


def _choice(solution, op: str) -> OpResult:
    """The analogy's choice for ``op``: the rank-1 candidate (success fields None)."""
    if not solution.candidates:
        return OpResult()
    top = solution.candidates[0]
    return OpResult(
        top1_source=top.example.scene,
        top1_example_id=top.example.id,
        top1_rotation=top.rotation,
        top1_score=float(round(top.score, 9)),
        top1_suggested=top.suggestions.get(op) is not None,
        candidates=sum(1 for c in solution.candidates if c.suggestions.get(op) is not None),
    )


def _family(task) -> str | None:
    meta = task.extra.get("meta")
    if isinstance(meta, dict) and isinstance(meta.get("family"), str):
        return meta["family"]
    return None


# ----------------------------------------------------------------------------- evaluate


def evaluate(
    suite_paths,
    kb_path=None,
    mode: str = "kb",
    single: str | None = None,
    verify: bool = False,
    ops=OPERATIONS,
    workers: int = 1,
    executor: str = "local",
    scheduler=None,
    progress=None,
    top_scenes: int = 3,
    top_rotations: int = 3,
    contact: str = "exact",
    tolerance: float | None = None,
    scorer: str = "legacy",
) -> Evaluation:
    """Evaluate a suite (see the module docstring); returns an Evaluation.

    suite_paths  task files, scene files or folders (:func:`collect_suite`)
    kb_path      knowledge base file; None: the shipped one
    mode         "kb", "leave-one-out" or "single" (then ``single`` names the scene)
    verify       simulate the candidates in pybullet, with fallback
    ops          operations, a sequence or "push,pull"
    workers      processes for executor "local" (1: this process)
    executor     "local" or "dask" (``scheduler``: a Dask scheduler address or a distributed.Client)
    progress     progress(done, total) after each scene; may raise KeyboardInterrupt to stop
    top_scenes, top_rotations, contact, tolerance, scorer: as for ``solve``

    Raises UsageError for bad arguments, a missing knowledge base, leave-one-out
    without examples of some scenes, a missing optional dependency (dask).
    """
    from .fallback import check_ops

    settings = _settings(verify, ops, top_scenes, top_rotations, contact, tolerance, scorer, check_ops)
    mode, executor, workers = _check_mode(mode, single), _check_executor(executor, scheduler), _check_workers(workers)
    paths = collect_suite(suite_paths)
    kb_file, examples = _load_knowledge(kb_path)
    jobs, examples = _jobs(paths, examples, mode, single, kb_file)
    knowledge = Knowledge.of(examples)
    results: dict[int, SceneResult] = {}

    def collect(index: int, result: SceneResult) -> None:
        results[index] = result
        if progress is not None:
            progress(len(results), len(jobs))

    partial = False
    try:
        if executor == "dask":
            _run_dask(jobs, knowledge, settings, scheduler, collect)
        elif workers == 1 or len(jobs) == 1:
            for job in jobs:
                collect(*run_scene(job, knowledge, settings))
        else:
            _run_pool(jobs, knowledge, settings, workers, collect)
    except KeyboardInterrupt:
        partial = True
        log.warning("evaluation interrupted after %d of %d scenes", len(results), len(jobs))
    partial = partial or len(results) < len(jobs)
    return Evaluation(
        mode=mode, ops=settings.ops, verify=settings.verify, scenes=tuple(results[i] for i in sorted(results)),
        partial=partial, total=len(jobs), kb=str(kb_file), single=single if mode == "single" else None,
        settings={"top_scenes": top_scenes, "top_rotations": top_rotations, "contact": contact,
                  "tolerance": tolerance, "scorer": str(scorer)},
    )  # fmt: skip


def _settings(verify, ops, top_scenes, top_rotations, contact, tolerance, scorer, check_ops) -> Settings:
    if isinstance(ops, str):
        ops = ops.split(",")
    ops = check_ops(list(ops))
    for name, value in (("top_scenes", top_scenes), ("top_rotations", top_rotations)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise UsageError(f"{name} must be a whole number >= 1, got {value!r}")
    if contact not in ("exact", "legacy"):
        raise UsageError(f"contact must be exact or legacy, got {contact!r}")
    from analogy.scoring import get_scorer

    get_scorer(scorer)  # fail now, not in every job
    return Settings(bool(verify), ops, top_scenes, top_rotations, contact, tolerance, str(scorer))


def _check_mode(mode: str, single) -> str:
    if mode not in MODES:
        raise UsageError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
    if (mode == "single") != (single is not None):
        raise UsageError("mode 'single' needs the scene name (--single SCENE), and only it takes one")
    return mode


def _check_executor(executor: str, scheduler) -> str:
    if executor not in EXECUTORS:
        raise UsageError(f"executor must be one of {', '.join(EXECUTORS)}, got {executor!r}")
    if executor == "dask":
        if scheduler is None:
            raise UsageError("--executor dask needs --scheduler ADDRESS (e.g. tcp://127.0.0.1:8786)")
        _import_distributed()
    elif scheduler is not None:
        raise UsageError("--scheduler is for --executor dask")
    return executor


def _check_workers(workers) -> int:
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise UsageError(f"workers must be a whole number >= 1, got {workers!r}")
    return workers


def _load_knowledge(kb_path):
    from knowledge.default import ensure_default_kb
    from knowledge.store import KnowledgeBase

    kb_file = Path(kb_path) if kb_path is not None else ensure_default_kb()
    with KnowledgeBase.open(kb_file, create=False) as kb:
        return kb_file, kb.examples()


def _jobs(paths, examples, mode, single, kb_file):
    """(jobs, examples to send): the per-scene knowledge of the mode."""
    if mode == "kb":
        return [SceneJob(i, str(p)) for i, p in enumerate(paths)], examples
    if mode == "single":
        chosen = [e for e in examples if e.scene == single]
        if not chosen:
            scenes = ", ".join(sorted({e.scene for e in examples})) or "(none)"
            raise UsageError(f"no examples of scene {single!r} in {kb_file}; its scenes: {scenes}")
        return [SceneJob(i, str(p)) for i, p in enumerate(paths)], chosen
    keep = leave_one_out([_identity(p) for p in paths], examples)
    return [SceneJob(i, str(p), k if k is not None else ()) for i, (p, k) in enumerate(zip(paths, keep))], examples


# ----------------------------------------------------------------------------- executors


def _worker_init() -> None:
    """Pool workers ignore Ctrl-C: the parent catches it and terminates them."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def _sigint_ignored():
    """Ignore SIGINT inside the block (main thread only; elsewhere a no-op): children inherit it."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _run_pool(jobs, knowledge, settings, workers, collect) -> None:
    """Run the jobs in ``workers`` spawned processes; ``collect`` each result as it arrives."""
    import multiprocessing

    context = multiprocessing.get_context("spawn")
    task = functools.partial(run_scene, knowledge=knowledge, settings=settings)
    with _sigint_ignored():  # spawned children start with Ctrl-C ignored, before the initializer runs
        pool = context.Pool(processes=min(workers, len(jobs)), initializer=_worker_init)
    try:
        for index, result in pool.imap_unordered(task, jobs, chunksize=1):
            collect(index, result)
    except BaseException:
        pool.terminate()
        raise
    else:
        pool.close()
    finally:
        pool.join()


def _import_distributed():
    try:
        import distributed
    except ImportError:
        raise UsageError(
            "--executor dask needs dask and distributed, which are not installed: pip install 'dask[distributed]' "
            "(or analogy[dask])"
        ) from None
    return distributed


def _run_dask(jobs, knowledge, settings, scheduler, collect) -> None:
    """Run the jobs on a Dask cluster (``scheduler``: an address or a distributed.Client)."""
    distributed = _import_distributed()
    own = not isinstance(scheduler, distributed.Client)
    try:
        client = distributed.Client(scheduler, set_as_default=False) if own else scheduler
    except (OSError, ValueError, TimeoutError) as exc:
        raise UsageError(f"cannot reach the Dask scheduler {scheduler}: {exc}") from None
    futures = []
    try:
        shared = client.scatter(knowledge, broadcast=True)
        futures = [client.submit(run_scene, job, shared, settings, pure=False) for job in jobs]
        for future in distributed.as_completed(futures, loop=client.loop):
            index, result = future.result()
            collect(index, result)
    except BaseException:
        if futures:
            client.cancel(futures)
        raise
    finally:
        if own:
            client.close()



__all__ = [
    "CSV_COLUMNS",
    "EXECUTORS",
    "MODES",
    "Evaluation",
    "Knowledge",
    "OpResult",
    "SceneJob",
    "SceneResult",
    "Settings",
    "check_plotting",
    "collect_suite",
    "evaluate",
    "example_matches",
    "leave_one_out",
    "plot_rates",
    "run_scene",
    "write_reports",
]
