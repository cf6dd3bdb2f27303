"""Knowledge learned from simulation: ``analogy learn``.

Every scene of a suite is solved with the knowledge it starts from (by
default the shipped knowledge) plus what the knowledge base learned into
already holds, as they were when the run started (so the result does not
depend on the order or the number of workers), verified and adapted like ``solve --verify``; each operation that
reached the goal becomes part of one new example of the scene's target, with
origin ``simulated``, the generated scene's family and seed, and the stroke
where one was asked for. An example is left out as a near-duplicate when the
knowledge base already holds one with the same contact signature (the six
blocked levels) whose operations cover each new one: a point within
:data:`SAME_POINT` of the box (relative to its half sizes, canonical frame)
and a vector within :data:`SAME_ANGLE_DEG`.

With ``explore`` (``analogy learn --explore``, for training scenes), an
operation the analogy and its adaptations could not do is tried with the
search baseline's dense sweep (:func:`explored`), and its first success
becomes that operation of the example, saying so in ``origin_detail``.

Each scene is committed on its own, with a mark in the knowledge base's meta
table (``learned:<sha256 of the scene file>``), so an interrupted run keeps
what it committed and a second run over the same suite skips every scene it
has seen (it adds nothing).
"""

from __future__ import annotations

import dataclasses
import functools
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analogy.constants import DEFAULTS
from analogy.errors import AnalogyError, Interrupted
from analogy.examples import OPERATIONS, Example, Operation
from analogy.frames import half_sizes_to_canonical, to_canonical
from analogy.scene import file_sha256
from analogy.task import load_task, require_goal
from pipeline.knowledge import open_knowledge
from pipeline.options import SolveOptions
from pipeline.problem import load_problem
from pipeline.solving import solve
from pipeline.verifying import check_budget, check_ops, confirmed_example, open_verifier, verify

from .baselines import search_actions
from .executors import check_workers, ordered_map
from .modes import Knowledge, example_matches
from .scenejob import first_success
from .suite import collect_suite

#: Two taught points are the same action when they differ by less than this share of each half size.
SAME_POINT = 0.1
#: ... and their vectors by less than this angle (degrees).
SAME_ANGLE_DEG = 15.0

_MARK = "learned:"


@dataclass(frozen=True)
class Learned:
    """What one scene gave: ``status`` is added, duplicate, nothing (no operation worked), error or skipped."""

    path: str
    scene: str
    status: str
    ops: tuple[str, ...] = ()
    detail: str = ""
    example_id: int | None = None


def learn_scene(path: str, knowledge: Knowledge, ops, budget: int, options: SolveOptions,
                explore: bool = False) -> tuple[Example | None, str]:
    """(the example a scene teaches, or None, and why not): solve, verify and adapt one scene; with
    ``explore``, the operations the analogy could not do are tried with the search sweep."""
    try:
        task = load_task(path)
        require_goal(task)
        problem = load_problem(task.scene_file, task=task)
        sha = file_sha256(task.scene_file)
        examples = [e for e in knowledge.examples() if not example_matches(e, task.scene_file.stem, sha)]
        if not examples:
            return None, "no knowledge to solve it with"
        solution = solve(problem, examples, options)
        verified = verify(problem, solution, ops=ops, budget=budget)
        missing = [op for op in ops if verified.first_success.get(op) is None]
        found = explored(problem, missing) if explore and missing else {}
    except AnalogyError as exc:
        return None, f"error: {exc}"
    example = confirmed_example(verified, found)
    if example is None:
        return None, "no operation reached the goal"
    meta = task.extra.get("meta") if isinstance(task.extra.get("meta"), dict) else {}
    family = meta.get("family") if isinstance(meta.get("family"), str) else ""
    seed = meta.get("seed") if isinstance(meta.get("seed"), int) and meta.get("seed") >= 0 else None
    index = f", index {meta['index']}" if isinstance(meta.get("index"), int) else ""
    detail = f"learned by analogy learn{f' on {family} seed {seed}{index}' if family else ''}; {example.origin_detail}"
    return dataclasses.replace(example, family=family, seed=seed, origin_detail=detail), ""


def explored(problem, ops) -> dict:
    """op -> (Operation, how it was found): the first success of the search sweep
    (:func:`evaluation.baselines.search_actions`) for each of ``ops``, where it finds one.

    Exploration for training scenes only: it costs up to SEARCH_TRIALS (972) trials per operation, so a user's
    ``solve --verify`` never runs it; what it finds is stored and transferred by analogy like any
    other example.
    """
    found = {}
    with open_verifier(problem) as verifier:
        longest = verifier.actions.stroke_max_mm
        for op in ops:
            actions = search_actions(problem.scene, problem.target, op, longest)
            i, result, _ = first_success(verifier, actions)
            if i is not None:
                action = actions[i - 1]
                stroke = None if action.stroke_mm is None else float(result.stroke_mm)
                found[op] = (Operation(action.point, action.vector, stroke),
                             f"found by the search sweep (action {i} of {len(actions)})")
    return found


def covered(new: Example, known) -> bool:
    """True when some example of ``known`` has ``new``'s contact signature and an equivalent action for
    each of ``new``'s operations (see the module docstring)."""
    for old in known:  # points and vectors are compared in the canonical frame, whatever each scene's up
        if not np.array_equal(old.levels, new.levels):
            continue
        if all(_same(new, old, op) for op in OPERATIONS if new.operations.get(op) is not None):
            return True
    return False


def _same(new: Example, old: Example, op: str) -> bool:
    a, b = new.operations.get(op), old.operations.get(op)
    if b is None:
        return False
    rel_a = to_canonical(a.point - new.center, new.up) / half_sizes_to_canonical(new.half_size, new.up)
    rel_b = to_canonical(b.point - old.center, old.up) / half_sizes_to_canonical(old.half_size, old.up)
    if np.abs(rel_a - rel_b).max() > SAME_POINT:
        return False
    va, vb = to_canonical(a.vector, new.up), to_canonical(b.vector, old.up)
    cos = float(va @ vb / (np.linalg.norm(va) * np.linalg.norm(vb)))
    return cos >= np.cos(np.radians(SAME_ANGLE_DEG))


def learn(suite, kb_path, ops=DEFAULTS.ops, budget: int = DEFAULTS.budget, workers: int = 1,
          options: SolveOptions | None = None, progress=None, start_from=None, use_start: bool = True,
          explore: bool = False) -> list[Learned]:
    """Learn from every scene of ``suite`` into knowledge base file ``kb_path`` (see the module docstring).

    start_from : the knowledge base the scenes are solved with besides ``kb_path``'s own examples
                 (None: the shipped one); ``use_start=False`` solves with ``kb_path``'s alone
    explore    : try the search sweep on the operations the analogy could not do (:func:`explored`)
    progress(done, total) after each scene. Ctrl-C stops after the scenes committed so far, raising
    :class:`~analogy.errors.Interrupted` saying what was kept. Bad ``budget``, ``workers`` or ``ops``
    raise BadValueError before the knowledge base is opened or made.
    """
    budget, workers, ops = check_budget(budget), check_workers(workers), check_ops(ops)
    start = []
    if use_start:
        with open_knowledge(start_from) as base:
            start = base.examples()
    options = options or SolveOptions()
    paths = [str(p) for p in collect_suite(suite)]
    report: list[Learned] = []
    with open_knowledge(kb_path, create=True) as kb:
        snapshot = start + kb.examples()
        seen = {key[len(_MARK):] for key in kb.meta_keys(_MARK)}
        todo = []
        for path in paths:
            sha = _scene_sha(path)
            if sha is not None and sha in seen:
                report.append(Learned(path, Path(path).stem, "skipped", detail="learned in an earlier run"))
            else:
                todo.append((path, sha))
        knowledge = Knowledge.of(snapshot)
        work = functools.partial(learn_scene, knowledge=knowledge, ops=ops, budget=budget, options=options,
                                 explore=explore)
        known = list(snapshot)
        done = len(report)
        try:
            _learn_all(kb, todo, ordered_map(work, [p for p, _ in todo], workers), known, report, progress, len(paths))
        except KeyboardInterrupt:
            learned = report[done:]
            added = sum(1 for r in learned if r.status == "added")
            raise Interrupted(f"{len(learned)} of {len(todo)} scene(s) were learned and kept in {kb_path} "
                              f"({added} example(s) added); a second run skips them") from None
    return report


def _learn_all(kb, todo, results, known: list, report: list, progress, total: int) -> None:
    """Commit each scene's result as it arrives, one transaction each, appending it to ``report``."""
    for (path, sha), (example, why) in zip(todo, results):
        with kb.transaction():
            if example is None:
                entry = Learned(path, Path(path).stem, "error" if why.startswith("error") else "nothing", detail=why)
            elif covered(example, known):
                entry = Learned(path, example.scene, "duplicate", _ops(example), "an equivalent example is known")
            else:
                new_id = kb.add(example)
                known.append(dataclasses.replace(example, id=new_id))
                entry = Learned(path, example.scene, "added", _ops(example), example_id=new_id)
            if sha is not None:
                kb.set_meta(_MARK + sha, json.dumps({"scene": entry.scene, "status": entry.status}))
        report.append(entry)
        if progress is not None:
            progress(len(report), total)


#: The statuses of :class:`Learned`, in the order their counts are reported.
STATUSES = ("added", "duplicate", "nothing", "error", "skipped")


def learned_counts(report) -> dict:
    """status -> how many scenes of ``report`` (Learned records) ended so, every status of STATUSES."""
    return {status: sum(1 for r in report if r.status == status) for status in STATUSES}


def learned_to_dict(report, kb) -> dict:
    """The JSON of ``learn --json``: the knowledge base, the counts and one record per scene."""
    return {"kb": str(kb), "counts": learned_counts(report), "scenes": [
        {"path": r.path, "scene": r.scene, "status": r.status, "ops": list(r.ops), "detail": r.detail,
         "example_id": r.example_id} for r in report]}


def learned_text(report, kb) -> str:
    """What ``learn`` prints: a line per scene (its status and what it gave) and the counts."""
    width = max([len(r.scene) for r in report] + [5])
    lines = []
    for r in report:
        what = f"example {r.example_id} ({', '.join(r.ops)})" if r.status == "added" else r.detail
        lines.append(f"{r.scene:<{width}}  {r.status:<9}  {what}")
    counts = learned_counts(report)
    lines.append(", ".join(f"{n} {status}" for status, n in counts.items()) + f" ({len(report)} scenes) -> {kb}")
    return "\n".join(lines)


def _ops(example: Example) -> tuple[str, ...]:
    return tuple(op for op in OPERATIONS if example.operations.get(op) is not None)


def _scene_sha(task_path: str) -> str | None:
    try:
        return file_sha256(load_task(task_path).scene_file)
    except (AnalogyError, OSError):
        return None
