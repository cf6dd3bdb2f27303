"""The records of an evaluation and their numbers: what :func:`evaluation.evaluate` returns.

:class:`OpResult` is one operation of one scene, :class:`FirstAction` the one
action the engine would recommend for a scene, :class:`SceneResult` one scene,
:class:`Evaluation` the whole run. Evaluation computes the success rates (95 %
Wilson score intervals, :mod:`evaluation.stats`) per operation, overall and per
scene family, and gives its JSON document (:meth:`Evaluation.to_dict`); the
output formats are in :mod:`evaluation.formats` and :mod:`evaluation.plot`.
These records import no pybullet and no knowledge base.

The rates, named for what they are (the JSON keys in brackets):

- ``first action`` [``first_action``]: the single action the engine would recommend
  without simulating (:class:`FirstAction`) reached the goal as transferred;
- per operation, ``first try`` [``top1``]: that operation's first trial reached the
  goal (the first candidate of its trial order: rank order, except that candidates
  a test without simulation predicts to fail go last, so it need not be rank 1);
- per operation, ``with fallback`` [``with_fallback``]: some trial of it reached the
  goal within the budget (candidates in trial order, then adaptations);
- ``any operation`` [``any``]: some operation's first try (with fallback: some trial
  of some operation) reached the goal: up to one try per operation, the first
  action's among them;
- ``all pairs`` [``overall``]: every (scene, operation) pair counted once.
"""

from __future__ import annotations

from dataclasses import dataclass, field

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
    repeated    : of those, how many were not simulated because an earlier trial had simulated the
                  same suggestion (pipeline.verify); they cost no trial
    success_source : source scene name of the candidate that succeeded, None if none
    adapted     : the success was an adaptation of a failed candidate (pipeline.adapting)
    impossible  : why a test without simulation rules the operation out (statics, issue 22),
                  None when nothing rules it out (verify's VerifiedSolution.impossible)
    gave_up     : why the failed operation was not adapted (no trial moved the target,
                  pipeline.adapting.give_up), None when it was adapted or succeeded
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
    repeated: int = 0
    success_source: str | None = None
    adapted: bool = False
    impossible: str | None = None
    gave_up: str | None = None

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
            repeated=self.repeated,
            success_source=self.success_source,
            adapted=self.adapted,
            impossible=self.impossible,
            gave_up=self.gave_up,
        )
        return data


#: The order in which the first action considers the operations: by their first-try success on
#: training scenes (seed 1000, the six box families, 10 each, shipped knowledge, 2026-12-22): pull 42/60,
#: push 16/60, spatula 9/60. (It was OPERATIONS order, push first, for the 7001 tables.)
FIRST_ACTION_ORDER = ("pull", "push", "spatula")


@dataclass(frozen=True)
class FirstAction:
    """The one action the engine would recommend for a scene without simulating, and its outcome.

    The action is the first trial of one operation: the first candidate of its trial order (rank
    order, except that candidates a test without simulation predicts to fail go after the rest, and
    those the trial would refuse last: :meth:`sim.verify.Verifier.forecast`, decided on the settled
    scene before any action).
    The operation is, of those asked for that the best-scored candidate (rank 1) suggests and statics
    does not rule out (:mod:`sim.statics`), in FIRST_ACTION_ORDER (pull, push, spatula), the first
    whose trial order has a candidate not predicted to fail; when every one is doubtful, the first
    with a candidate the trial would not refuse (a prediction may be wrong, a refusal is certain), and
    else the first of them. No simulated outcome of an action chooses it, and its outcome is that trial's.

    op       : the operation, None when rank 1 suggests none of those asked for that statics
               leaves (or there is no candidate): then the first action fails
    success  : it reached the goal as transferred (not adapted). Without verification a scene
               has no FirstAction: the rule needs the trial order, so the settled world
    rank     : the rank of the candidate it takes (1 unless the trial order moved rank 1 back)
    doubtful : every candidate of ``op`` was predicted to fail (so was every operation's)
    source, example_id, rotation, score : that candidate, None without candidates
    """

    op: str | None = None
    success: bool | None = None
    rank: int | None = None
    doubtful: bool = False
    source: str | None = None
    example_id: int | None = None
    rotation: str | None = None
    score: float | None = None

    def to_dict(self) -> dict:
        """The JSON shape: every field."""
        return {"op": self.op, "success": self.success, "rank": self.rank, "doubtful": self.doubtful,
                "source": self.source, "example_id": self.example_id, "rotation": self.rotation,
                "score": self.score}  # fmt: skip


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
    error_type: the kind of that error: an input error's class (``SceneFileError``,
                ``UnstableSceneError``, ...) or, for a failure of the engine itself,
                the exception's class (``LinAlgError``); None without error
    seconds   : wall time of the whole job (load, solve, world, trials)
    baselines : baseline name -> {op: OpResult}, the baselines run on this scene
    first_action : the engine's one recommended action (:class:`FirstAction`), None when the
                analogy did not run (an error before solving, the oracle mode)
    near_copies : names of the example scenes left out as near-copies of the target
                (:mod:`analogy.copies`; leave-one-out and leave-family-out), sorted
    """

    scene: str
    family: str | None
    path: str
    target: str | None
    knowledge: int
    ops: dict
    error: str | None = None
    error_type: str | None = None
    seconds: float = field(default=0.0, compare=False)
    baselines: dict = field(default_factory=dict)
    first_action: FirstAction | None = None
    near_copies: tuple[str, ...] = ()

    def results(self, method: str = "analogy") -> dict:
        """op -> OpResult of the analogy or of a baseline (failures where that baseline did not run)."""
        if method == "analogy":
            return self.ops
        return self.baselines.get(method) or {op: OpResult(False, False) for op in self.ops}

    def to_dict(self, timings: bool = True) -> dict:
        """{"scene", "family", "path", "target", "knowledge", "error", "error_type", ["seconds"], op: {...}, ...}."""
        data = {
            "scene": self.scene,
            "family": self.family,
            "path": self.path,
            "target": self.target,
            "knowledge": self.knowledge,
            "error": self.error,
            "error_type": self.error_type,
        }
        if timings:
            data["seconds"] = round(self.seconds, 6)
        data["first_action"] = None if self.first_action is None else self.first_action.to_dict()
        data["near_copies"] = list(self.near_copies)
        for op, result in self.ops.items():
            data[op] = result.to_dict(timings)
        data["baselines"] = {
            name: {op: r.to_dict(timings) for op, r in ops.items()} for name, ops in self.baselines.items()
        }
        return data


@dataclass(frozen=True)
class Evaluation:
    """The outcome of :func:`evaluate`: settings, scenes in suite order, and whether it was cut short.

    mode     : "kb", "leave-one-out", "single", "leave-family-out" or "oracle" (:data:`MODE_WORDS`)
    ops      : operations evaluated, in OPERATIONS order
    verify   : whether suggestions were simulated
    scenes   : SceneResult per finished scene, in suite order
    partial  : True when interrupted before every scene finished
    total    : scenes in the suite
    kb       : the knowledge base the examples came from ("" for the oracle)
    single   : the scene name of mode "single", else None
    settings : top_scenes, top_rotations, contact, scorer, budget (the oracle: its method and
               most trials per operation)
    baselines: the baselines run beside the analogy (evaluation.baselines), in order

    In mode "oracle" the scenes' ``ops`` hold the dense search's results (no knowledge, no analogy).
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
    baselines: tuple[str, ...] = ()

    # -- numbers ------------------------------------------------------------------------------

    def rates(self, scenes=None, z: float = Z95, method: str = "analogy") -> dict | None:
        """{op: {"top1": Rate, "with_fallback": Rate, "errors": n}, "overall": {...}, "any": {...}
        [, "first_action": {"success": Rate, "errors": n}]}.

        ``method`` is "analogy" or a baseline's name. ``top1`` is the operation's first
        try, ``overall`` pools every (scene, operation) pair; ``any`` counts the scenes where
        at least one operation reached the goal (top1: with its first try);
        ``first_action`` (the analogy only, not the oracle) the scenes whose
        :class:`FirstAction` reached it. Error rows count as failures. None without verification.
        """
        if not self.verify:
            return None
        scenes = self.scenes if scenes is None else scenes
        errors = [s.error for s in scenes]
        out = {}
        for op in self.ops:
            out[op] = _rates([s.results(method)[op] for s in scenes], errors, z)
        rows = [s.results(method)[op] for s in scenes for op in self.ops]
        out["overall"] = _rates(rows, [e for e in errors for _ in self.ops], z)
        out["any"] = _rates([_any(s.results(method), self.ops) for s in scenes], errors, z)
        if self.has_first_action(method):
            first = [s.first_action is not None and s.first_action.success is True for s in scenes]
            out["first_action"] = {"success": rate_of(sum(first), len(first), z),
                                   "errors": sum(1 for e in errors if e is not None)}
        return out

    def has_first_action(self, method: str = "analogy") -> bool:
        """Whether ``method`` has a first action: the analogy has, baselines and the oracle have not."""
        return method == "analogy" and self.mode != "oracle"

    def feasible(self, op: str | None = None) -> list[SceneResult]:
        """The scenes the dense search (the ``search`` baseline, or the oracle mode's own results) reached
        the goal in: with ``op``, or with some operation (``op`` None); [] when it did not run."""
        method = "analogy" if self.mode == "oracle" else "search"
        if self.mode != "oracle" and "search" not in self.baselines:
            return []
        if op is None:
            return [s for s in self.scenes if _any(s.results(method), self.ops).success_with_fallback]
        return [s for s in self.scenes if s.results(method)[op].success_with_fallback]

    def possible_rates(self, method: str = "analogy", z: float = Z95) -> dict | None:
        """Per operation, the rates over the scenes where the ``search`` baseline reached the goal with it
        (where the operation can work at all), and ``any`` and ``first_action``: over the scenes where
        search reached the goal with some operation (the scenes known to be feasible); None unless search
        ran beside the analogy."""
        if not self.verify or "search" not in self.baselines or self.mode == "oracle":
            return None
        out = {}
        for op in self.ops:
            possible = self.feasible(op)
            out[op] = _rates([s.results(method)[op] for s in possible], [s.error for s in possible], z)
        feasible = self.feasible()
        over = self.rates(feasible, z, method)
        out["any"] = over["any"]
        if "first_action" in over:
            out["first_action"] = over["first_action"]
        return out

    def families(self, least: int = 1) -> list[str]:
        """Scene families present (generated scenes) with at least ``least`` scenes, sorted."""
        counts = {}
        for s in self.scenes:
            if s.family is not None:
                counts[s.family] = counts.get(s.family, 0) + 1
        return sorted(f for f, n in counts.items() if n >= least)

    def summary(self, method: str = "analogy") -> dict:
        """{op: {"top1": [k, n, lo, hi], "with_fallback": [...], "errors": e}, "overall": {...}, "any": {...},
        ["first_action": {"success": [k, n, lo, hi], "errors": e},] "possible": {op: {...}} or None}.

        Without verification: the same keys with None for the rates.
        """
        data = _summary_dict(self, self.scenes, method)
        possible = self.possible_rates(method)
        data["possible"] = None if possible is None else {k: _rate_lists(r) for k, r in possible.items()}
        return data

    def family_summary(self, method: str = "analogy") -> dict:
        """family -> the :meth:`summary` of its scenes (generated suites; {} otherwise)."""
        return {f: _summary_dict(self, [s for s in self.scenes if s.family == f], method) for f in self.families()}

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
            "baselines": {
                name: {"summary": self.summary(name), "families": self.family_summary(name)} for name in self.baselines
            },
        }

    def title(self) -> str:
        """One line: how many scenes, what was done, operations and budget."""
        what = "verified in physics" if self.verify else "analogy only (not verified)"
        budget = self.settings.get("oracle_budget") if self.mode == "oracle" else self.settings.get("budget")
        tail = f", budget {budget} trials per operation" if self.verify and budget else ""
        return f"Evaluation of {len(self.scenes)} scenes, {what}, operations {', '.join(self.ops)}{tail}"

    def knowledge_line(self) -> str:
        """The mode in plain words: which examples each scene was solved with."""
        if self.mode == "oracle":
            return (f"no knowledge: the feasibility oracle alone, the dense search on every scene (up to "
                    f"{self.settings.get('oracle_budget')} trials per operation, stopping at the first success)")
        source = self.kb
        if self.mode == "kb":
            shipped = self.settings.get("shipped_kb", False)
            return f"knowledge: the {'shipped ' if shipped else ''}knowledge base {source}"
        if self.mode == "single":
            return f"knowledge: only the examples of scene {self.single} (from {source})"
        return f"knowledge: {MODE_WORDS[self.mode]} (from {source})"


#: The knowledge modes in plain words (the text table's knowledge line, docs/evaluation.md).
MODE_WORDS = {
    "kb": "the knowledge base, every example, for every scene",
    "leave-one-out": "leave-one-out: each scene solved with the other scenes' examples, near-copies left out",
    "single": "only the examples of one scene, for every scene",
    "leave-family-out": "leave-family-out: each scene solved without the examples learned on its own "
                        "family, near-copies left out",
    "oracle": "no knowledge: the dense search alone, the feasibility oracle",
}


def _rates(results, errors, z) -> dict:
    top1 = [r.top1_success is True for r in results]
    fallback = [r.success_with_fallback is True for r in results]
    n = len(results)
    return {
        "top1": rate_of(sum(top1), n, z),
        "with_fallback": rate_of(sum(fallback), n, z),
        "errors": sum(1 for e in errors if e is not None),
    }


def _any(results: dict, ops) -> OpResult:
    """One scene's "any operation" outcome: top-1 if some operation's first try worked."""
    return OpResult(
        top1_success=any(results[op].top1_success is True for op in ops),
        success_with_fallback=any(results[op].success_with_fallback is True for op in ops),
    )


def _rate_lists(rates: dict) -> dict:
    if "success" in rates:  # the first action
        return {"success": rates["success"].as_list(), "errors": rates["errors"]}
    return {"top1": rates["top1"].as_list(), "with_fallback": rates["with_fallback"].as_list(),
            "errors": rates["errors"]}  # fmt: skip


def _summary_dict(evaluation: Evaluation, scenes, method: str = "analogy") -> dict:
    rates = evaluation.rates(scenes, method=method)
    keys = (*evaluation.ops, "overall", "any")
    if rates is None:
        errors = sum(1 for s in scenes if s.error is not None)
        data = {
            k: {"top1": None, "with_fallback": None, "errors": errors * (len(evaluation.ops) if k == "overall" else 1)}
            for k in keys
        }
        if evaluation.has_first_action(method):
            data["first_action"] = {"success": None, "errors": errors}
        return data
    return {k: _rate_lists(rates[k]) for k in (*keys, "first_action") if k in rates}


__all__ = ["FIRST_ACTION_ORDER", "MODE_WORDS", "Evaluation", "FirstAction", "OpResult", "SceneResult"]
