"""One scene of a batch: load it, solve it with its knowledge and, with ``verify``, check it in physics.

:func:`run_scene` is a pure function of (job, knowledge, settings) plus the
files they name, so any process can run it. Per operation it records the
analogy's choice (the rank-1 candidate: its source example, rotation and
score) and, with ``verify``, what physics made of the candidates tried until one
succeeded (:func:`pipeline.verify`, verify_all=False: rank order, those whose target
would not reach its goal before meeting something moved last):

- ``rank``                  the candidate rank (1-based, as ``solve`` prints it)
                            of the first success (of the candidate it was adapted
                            from, if adapted), None if none succeeded;
- ``adapted``               the success came from adapting a failed candidate;
- ``top1_success``          the first candidate tried worked as transferred (the
                            ``top1_*`` fields describe it; no candidate with a
                            suggestion for the operation is a failure of the top-1);
- ``success_with_fallback`` any candidate worked;
- ``trials``                suggestions simulated; ``seconds`` their wall time.

Per scene it records the first action (:class:`~evaluation.records.FirstAction`:
the first trial of the first operation rank 1 suggests whose candidates are not all
predicted to fail)
and its outcome, and, with ``near_copies`` set on the job (leave-one-out,
leave-family-out), which examples it left out as near-copies of the target
(:mod:`analogy.copies`): the scene is solved again without them.

In the oracle mode (``Settings.oracle``) the job solves nothing: it runs the dense
search (:func:`evaluation.baselines.search_actions`) for every operation and records
its results as the scene's ``ops``, so feasibility is decided by a method that never
sees the analogy. With ``Settings.until_feasible`` it tries the operations in
ORACLE_ORDER and stops at the first that reaches the goal (the others stay untried,
their success fields None): feasibility at a fraction of the cost.

Without ``verify`` the success fields are None. A scene that cannot be
evaluated (a task file or scene that does not load, a static target, no goal,
no knowledge left for it, an unstable world, a goal that already holds) gives a
row with ``error`` and ``error_type`` set. So does any other failure of one
scene (a bug, a numerical error deep in a library): it is logged with its
traceback, recorded on that scene with its type and message, and the suite goes
on. Only Ctrl-C (KeyboardInterrupt) and the like stop a batch.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from dataclasses import dataclass
from pathlib import Path

from analogy.constants import DEFAULTS
from analogy.copies import solution_near_copies
from analogy.errors import AnalogyError
from analogy.task import load_task, require_goal
from pipeline.options import SolveOptions
from pipeline.problem import load_problem
from pipeline.solving import solve
from pipeline.verifying import open_verifier, try_in_order, verify

from .baselines import baseline_actions, search_actions
from .modes import Knowledge, SceneJob
from .records import FIRST_ACTION_ORDER, FirstAction, OpResult, SceneResult

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Settings:
    """What every scene job needs besides its task and knowledge (plain data).

    verify    : simulate the candidates with fallback
    ops       : operations, in OPERATIONS order
    options   : how targets are matched (:class:`pipeline.options.SolveOptions`)
    baselines : baselines to run beside the analogy (needs ``verify``)
    budget    : most trials per operation for the analogy; the random baseline's samples
    adapt     : adapt failed candidates with what is left of the budget (pipeline.adapting)
    oracle    : run only the dense search, no knowledge and no analogy (needs ``verify``)
    until_feasible : the oracle stops a scene at its first operation that reaches the goal
    """

    verify: bool = False
    ops: tuple[str, ...] = DEFAULTS.ops
    options: SolveOptions = SolveOptions()
    baselines: tuple[str, ...] = ()
    budget: int = DEFAULTS.budget
    adapt: bool = True
    oracle: bool = False
    until_feasible: bool = False


def run_scene(job: SceneJob, knowledge: Knowledge, settings: Settings) -> tuple[int, SceneResult]:
    """Evaluate one scene (see the module docstring); returns (job.index, SceneResult)."""
    start = time.perf_counter()
    try:
        result = _scene(job, knowledge, settings)
    except Exception as exc:  # one scene's failure must not end the suite: record it on the scene
        if _interrupted(exc):
            raise KeyboardInterrupt from exc
        log.error("scene %s failed", job.path, exc_info=True)
        result = SceneResult(scene=Path(job.path).stem, family=None, path=job.path, target=None,
                             knowledge=0, ops=_empty_ops(settings), error=f"internal error: {exc}",
                             error_type=type(exc).__name__)
    return job.index, dataclasses.replace(result, seconds=time.perf_counter() - start)


def _interrupted(exc: BaseException) -> bool:
    """Whether a KeyboardInterrupt (Ctrl-C, or SIGTERM as run.py maps it) is in ``exc``'s chain: cleanup
    code that fails while the interrupt unwinds must not turn a stop into one scene's error."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def _failed(row: dict, ops: dict, exc: AnalogyError) -> SceneResult:
    return SceneResult(**row, ops=ops, error=str(exc), error_type=type(exc).__name__)


def _scene(job: SceneJob, knowledge: Knowledge, settings: Settings) -> SceneResult:
    path = Path(job.path)
    examples = knowledge.examples()
    if job.examples is not None:
        examples = [examples[i] for i in job.examples]
    row = dict(scene=path.stem, family=None, path=job.path, target=None, knowledge=len(examples))
    failed = _empty_ops(settings)
    try:
        task = load_task(path)
        row.update(scene=task.scene_file.stem, family=_family(task), target=task.target)
        problem = load_problem(task.scene_file, task=task)
        require_goal(task)
    except AnalogyError as exc:
        return _failed(row, failed, exc)
    if settings.oracle:
        try:
            return SceneResult(**row, ops=_oracle(problem, settings))
        except AnalogyError as exc:
            return _failed(row, failed, exc)
    if not examples:
        return SceneResult(**row, ops=failed, error="no knowledge for this scene: no example to solve it with",
                           error_type="NoKnowledge")
    try:
        solution = solve(problem, examples, settings.options)
        copies = ()
        if job.near_copies:
            solution, examples, copies = _without_near_copies(problem, solution, examples, settings)
            row.update(knowledge=len(examples), near_copies=copies)
            if not examples:
                return SceneResult(**row, ops=failed, error="no knowledge for this scene: every example left is "
                                   f"a near-copy of its target ({', '.join(copies)})", error_type="NoKnowledge")
    except AnalogyError as exc:
        return _failed(row, failed, exc)
    choices = {op: _choice(solution, op) for op in settings.ops}
    if not settings.verify:
        return SceneResult(**row, ops=choices)  # no first action: its rule needs the trial order, so a world
    try:
        verified = verify(problem, solution, ops=settings.ops, verify_all=False, budget=settings.budget,
                          adapt=settings.adapt)
        first_action = _first_action(solution, settings.ops, verified)
    except AnalogyError as exc:
        ops = {op: dataclasses.replace(c, top1_success=False, success_with_fallback=False) for op, c in choices.items()}
        return _failed(row, ops, exc)
    ops = {}
    for op, choice in choices.items():
        trials = [t for t in verified.trials if t.op == op]
        first = verified.first_success[op]
        rank = None if first is None else first.candidate.rank
        if trials:
            choice = dataclasses.replace(choice, **_described(trials[0].candidate, op))
        ops[op] = dataclasses.replace(
            choice, top1_success=first is not None and first is trials[0], success_with_fallback=first is not None,
            rank=rank, trials=len(trials), seconds=sum((t.result.wall_s for t in trials), 0.0),
            repeated=sum(r.op == op for r in verified.repeats),
            success_source=None if first is None else first.candidate.example.scene,
            adapted=first is not None and first.adapted, impossible=verified.impossible.get(op),
            gave_up=verified.gave_up.get(op),
        )  # fmt: skip
    if not settings.baselines:
        return SceneResult(**row, ops=ops, first_action=first_action)
    try:
        baselines = _baselines(problem, solution.fractions, settings)
    except AnalogyError as exc:
        return _failed(row, ops, exc)
    return SceneResult(**row, ops=ops, baselines=baselines, first_action=first_action)


def _without_near_copies(problem, solution, examples: list, settings: Settings) -> tuple:
    """(solution, examples, names): the examples that are no near-copy of the solved target
    (:func:`analogy.copies.solution_near_copies`), the solution without them (solved again only
    when some were left out) and the sorted scene names of those left out."""
    copies = solution_near_copies(solution, examples)
    if not copies.any():
        return solution, examples, ()
    names = tuple(sorted({e.scene for e, c in zip(examples, copies) if c}))
    kept = [e for e, c in zip(examples, copies) if not c]
    return (solve(problem, kept, settings.options) if kept else solution), kept, names


def _first_action(solution, ops, verified) -> FirstAction:
    """The scene's :class:`FirstAction` (its rule is there), its outcome that of ``verified``'s first
    trial of its operation."""
    if not solution.candidates:
        return FirstAction(success=False)
    best = solution.candidates[0]
    suggested = [op for op in FIRST_ACTION_ORDER
                 if op in ops and best.suggestions.get(op) is not None and op not in verified.impossible]
    if not suggested:  # nothing to recommend: no suggestion, or only for operations statics rules out
        return FirstAction(success=False, **_candidate_fields(best))
    likely = [op for op in suggested if op not in verified.doubtful]
    possible = [op for op in suggested if op not in verified.refused]  # a prediction may be wrong, a refusal not
    op = (likely or possible or suggested)[0]
    trial = next(t for t in verified.trials if t.op == op)  # rank 1 suggests op: its order is not empty
    return FirstAction(op=op, success=bool(trial.result.success), rank=trial.candidate.rank,
                       doubtful=op in verified.doubtful, **_candidate_fields(trial.candidate))


def _candidate_fields(candidate) -> dict:
    """FirstAction's description of ``candidate``."""
    return dict(source=candidate.example.scene, example_id=candidate.example.id, rotation=candidate.rotation,
                score=float(round(candidate.score, 9)))


#: The oracle's operation order when it stops at the first feasible one: the operation most often
#: possible first (pull: 16 of 18 development scenes of seed 2026, push 8, spatula 5), so it stops soonest.
ORACLE_ORDER = ("pull", "push", "spatula")


def _oracle(problem, settings: Settings) -> dict:
    """op -> OpResult of the dense search alone (the feasibility oracle): its actions in their own order
    until one reaches the goal; with ``until_feasible``, the operations in ORACLE_ORDER until one does
    (the rest an untried OpResult())."""
    ops = [op for op in ORACLE_ORDER if op in settings.ops] if settings.until_feasible else settings.ops
    out = {}
    with open_verifier(problem) as verifier:
        longest = verifier.actions.stroke_max_mm
        for op in ops:
            if settings.until_feasible and any(r.success_with_fallback for r in out.values()):
                out[op] = OpResult()
            else:
                out[op] = run_actions(verifier, search_actions(problem.scene, problem.target, op, longest))
    return {op: out[op] for op in settings.ops}


def _baselines(problem, fractions, settings: Settings) -> dict:
    """name -> {op: OpResult}: each baseline's actions simulated in order until one succeeds."""
    out = {}
    with open_verifier(problem) as verifier:
        longest = verifier.actions.stroke_max_mm
        for name in settings.baselines:
            out[name] = {}
            for op in settings.ops:
                actions = baseline_actions(name, problem.scene, problem.target, fractions, op, settings.budget, longest)
                if name != "search":  # tried in the analogy's order; the sweep keeps its own
                    actions = [actions[i] for i in verifier.trial_order([(a.op, a.point, a.vector) for a in actions])]
                out[name][op] = run_actions(verifier, actions)
    return out


def _empty_ops(settings: Settings) -> dict:
    flag = False if settings.verify else None
    return {op: OpResult(top1_success=flag, success_with_fallback=flag) for op in settings.ops}


def first_success(verifier, actions) -> tuple[int | None, object, float]:
    """Simulate ``actions`` (evaluation.baselines.Action) in order until one succeeds:
    (its 1-based index or None, its TrialResult or None, wall seconds of the trials run)."""
    seconds = 0.0

    def attempt(action) -> tuple:
        nonlocal seconds
        params = verifier.actions if action.stroke_mm is None else dataclasses.replace(
            verifier.actions, stroke_mm=action.stroke_mm
        )
        result = verifier.trial(action.op, action.point, action.vector, params)
        seconds += result.wall_s
        return result, True, result.success

    i, result, _ = try_in_order(actions, attempt)
    return i, result, seconds


def run_actions(verifier, actions) -> OpResult:
    """Simulate ``actions`` in order until one succeeds (:func:`first_success`); its OpResult."""
    i, _, seconds = first_success(verifier, actions)
    if i is not None:
        return OpResult(top1_success=i == 1, success_with_fallback=True, rank=i, trials=i, seconds=seconds,
                        candidates=len(actions))
    return OpResult(top1_success=False, success_with_fallback=False, trials=len(actions), seconds=seconds,
                    candidates=len(actions))


def _choice(solution, op: str) -> OpResult:
    """The analogy's choice for ``op``: the rank-1 candidate (success fields None)."""
    if not solution.candidates:
        return OpResult()
    return OpResult(**_described(solution.candidates[0], op),
                    candidates=sum(1 for c in solution.candidates if c.suggestions.get(op) is not None))


def _described(candidate, op: str) -> dict:
    """The ``top1_*`` fields of an OpResult for ``candidate``."""
    return dict(top1_source=candidate.example.scene, top1_example_id=candidate.example.id,
                top1_rotation=candidate.rotation, top1_score=float(round(candidate.score, 9)),
                top1_suggested=candidate.suggestions.get(op) is not None)


def _family(task) -> str | None:
    meta = task.extra.get("meta")
    if isinstance(meta, dict) and isinstance(meta.get("family"), str):
        return meta["family"]
    return None
