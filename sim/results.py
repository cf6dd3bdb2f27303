"""The records of an evaluation and their numbers: what :func:`sim.evaluate.evaluate` returns.

:class:`OpResult` is one operation of one scene, :class:`SceneResult` one scene,
:class:`Evaluation` the whole run. Evaluation computes the success rates (95 %
Wilson score intervals, :mod:`sim.stats`) per operation, overall and per scene
family, and gives its JSON document (:meth:`Evaluation.to_dict`); the other
output formats are in :mod:`sim.report`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from .stats import Z95, rate_of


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

    # -- JSON ---------------------------------------------------------------------------------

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
        from analogy.fileio import json_text

        return json_text(self.to_dict(timings))

    def title(self) -> str:
        """One line: mode, what was done, operations."""
        mode = f"single ({self.single})" if self.mode == "single" else self.mode
        what = "verified in physics" if self.verify else "analogy only (not verified)"
        return f"Evaluation: {mode}, {len(self.scenes)} scenes, {what}, ops {', '.join(self.ops)}"

    # -- other formats: made by sim.report, imported in the call (sim.report imports this module)

    def to_csv(self, timings: bool = True) -> str:
        """One row per (scene, operation): :func:`sim.report.to_csv`."""
        from .report import to_csv

        return to_csv(self, timings)

    def to_markdown(self, timings: bool = True) -> str:
        """A Markdown report: :func:`sim.report.to_markdown`."""
        from .report import to_markdown

        return to_markdown(self, timings)

    def table(self) -> str:
        """A readable fixed-width table of the scenes and the success rates, for a terminal."""
        from .report import text_table

        return text_table(self)

    def plot(self, path) -> Path:
        """Write a PNG bar chart of success rates by operation (see :func:`sim.report.plot_rates`)."""
        from .report import plot_rates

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


__all__ = ["Evaluation", "OpResult", "SceneResult"]
