"""Batch evaluation: solve (and verify) every scene of a suite, with success rates.

This module holds collecting the suite, the knowledge modes, the per-scene
job and its executors, and :func:`evaluate`. It takes a suite (task files,
scene files, folders of them), picks the knowledge per scene by mode, runs one
job per scene and returns an :class:`~sim.results.Evaluation`: per scene and
operation the analogy's top choice and, with ``verify``, what physics made of
it, with success rates (:mod:`sim.results`). :mod:`sim.report` writes it as a
table, CSV, Markdown and a PNG plot. The names of both stay importable from here.

Knowledge modes (examples always come from a knowledge base, default the
shipped one, :func:`knowledge.default.ensure_default_kb`):

``kb``            every example of the knowledge base, for every scene.
``leave-one-out`` for each scene, the examples of the *other* scenes of the
                  suite: an example belongs to a suite scene when its scene
                  name or its scene file's SHA-256 is that scene's; the scene's
                  own examples, and those of any suite scene of the same name
                  or content (a renamed copy), are left out. Examples of scenes
                  outside the suite are not used. Every suite scene needs an
                  example (BadValueError naming those without).
``single``        only the examples whose scene name is ``single`` (the
                  dissertation's "taught on one scene" column), for every scene
                  of the suite (the named scene itself included, if present).

Per scene and operation (:class:`~sim.results.OpResult`): the top-ranked candidate (rank 1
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
import functools
import logging
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

from analogy.errors import AnalogyError, BadValueError
from analogy.examples import OPERATIONS

# The records and the report functions lived here: importable from here too (__all__).
from .report import CSV_COLUMNS, MD_COLUMNS, check_plotting, plot_rates, write_reports
from .results import Evaluation, OpResult, SceneResult

log = logging.getLogger(__name__)

MODES: tuple[str, ...] = ("kb", "leave-one-out", "single")
EXECUTORS: tuple[str, ...] = ("local", "dask")

# ----------------------------------------------------------------------------- the suite


def collect_suite(paths) -> list[Path]:
    """The task files of a suite, in order, each once.

    Each path is a task file (.toml), a scene file (the task file beside it,
    same stem, is used) or a folder (every ``*.toml`` in it with a ``[task]``
    target, sorted by name; one that does not parse is kept, to show as an
    error row). Raises BadValueError for a missing path, a scene without a task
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
                raise BadValueError(f"no task files with a [task] target in folder {path}")
            found += inside
        elif not path.exists():
            raise BadValueError(f"no such scene, task file or folder: {path}")
        elif path.suffix.lower() == ".toml":
            found.append(path)
        else:
            beside = task_path_for(path)
            if not beside.is_file():
                raise BadValueError(
                    f"{path} has no task file beside it ({beside.name}); evaluation needs a task with a target "
                    "and faces to expose"
                )
            found.append(beside)
    if not found:
        raise BadValueError("the suite is empty: give scene files, task files or folders of them")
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
    BadValueError naming the suite scenes without any example.
    """
    known = [i for i in identities if i is not None]
    missing = sorted({name for name, sha in known if not any(example_matches(e, name, sha) for e in examples)})
    if missing:
        raise BadValueError(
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

    Raises BadValueError for bad arguments, a missing knowledge base, leave-one-out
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
            raise BadValueError(f"{name} must be a whole number >= 1, got {value!r}")
    if contact not in ("exact", "legacy"):
        raise BadValueError(f"contact must be exact or legacy, got {contact!r}")
    from analogy.scoring import get_scorer

    get_scorer(scorer)  # fail now, not in every job
    return Settings(bool(verify), ops, top_scenes, top_rotations, contact, tolerance, str(scorer))


def _check_mode(mode: str, single) -> str:
    if mode not in MODES:
        raise BadValueError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
    if (mode == "single") != (single is not None):
        raise BadValueError("mode 'single' needs the scene name (--single SCENE), and only it takes one")
    return mode


def _check_executor(executor: str, scheduler) -> str:
    if executor not in EXECUTORS:
        raise BadValueError(f"executor must be one of {', '.join(EXECUTORS)}, got {executor!r}")
    if executor == "dask":
        if scheduler is None:
            raise BadValueError("--executor dask needs --scheduler ADDRESS (e.g. tcp://127.0.0.1:8786)")
        _import_distributed()
    elif scheduler is not None:
        raise BadValueError("--scheduler is for --executor dask")
    return executor


def _check_workers(workers) -> int:
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise BadValueError(f"workers must be a whole number >= 1, got {workers!r}")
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
            raise BadValueError(f"no examples of scene {single!r} in {kb_file}; its scenes: {scenes}")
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
        raise BadValueError(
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
        raise BadValueError(f"cannot reach the Dask scheduler {scheduler}: {exc}") from None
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
    "MD_COLUMNS",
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