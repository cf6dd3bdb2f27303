"""Verify a ranked solution in physics: candidates in rank order per operation, fall back on failure.

:func:`verify` takes a problem and its :class:`~analogy.solve.Solution`,
builds the scene's world once, and for each operation walks the candidates in
rank order until one succeeds (or simulates all of them with ``verify_all``);
a push or pull whose target, moved rigidly along it, would meet another object
before its goal is exposed, and a pull whose cup could not carry the target's
weight and the stroke's acceleration, go after the others (:func:`_trial_order`).
The suggestion simulated is the candidate's point moved onto the target's
mesh (``surface_point``) with its vector. Every trial made is kept, in order.
A suggestion already simulated for the same operation (the same point, vector
and stroke: mirror-image rotations of a centred point often give one) is not
simulated again and costs no budget: a trial is deterministic, so it would only
repeat the result (``repeats`` says which candidate repeated which; an adapted
variant that repeats an earlier trial is skipped the same way).
:func:`check_taught` runs the same trials on a taught example's own scene
(``teach --verify``). pybullet is imported only when a world is built.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from analogy.constants import DEFAULTS, LIMITS
from analogy.errors import BadValueError, OutputFileError, cut, shown, whole_number
from analogy.examples import OPERATIONS, Example, Operation, example_of, magnitude_problem, vector_problem
from analogy.fileio import check_output_folder
from analogy.formatting import lengths_in_unit, vector_text
from analogy.solve import Candidate, Solution, json_vector, solution_to_dict, suggestions_on_mesh
from sim.params import MM_PER_M, ActionParams, CheckParams, PhysicsParams, require_trial_steps

from .adapting import Adaptation, give_up, pressed_in_vain, variants
from .problem import Problem

if TYPE_CHECKING:
    from sim.render import TrialCaption
    from sim.verify import TrialResult


@dataclass(frozen=True)
class SimSettings:
    """The three parameter sets of a simulation (see :mod:`sim.params`), the task file's overridden."""

    physics: PhysicsParams
    actions: ActionParams
    check: CheckParams


def sim_settings(task, actions=None, check=None) -> SimSettings:
    """Parameters for ``task``: its ``[physics]``, ``[actions]`` and ``[check]`` tables, then overrides.

    actions, check : None, a mapping of field overrides (``{"force_n": 40}``; None
                     values are ignored), or a ready ActionParams / CheckParams
    """
    if not isinstance(actions, ActionParams):
        actions = ActionParams.from_task(task, **dict(actions or {}))
    if not isinstance(check, CheckParams):
        check = CheckParams.from_task(task, **dict(check or {}))
    physics = PhysicsParams.from_task(task)
    require_trial_steps(physics, actions, task)  # refused before a world is built
    return SimSettings(physics, actions, check)


@dataclass(frozen=True)
class Trial:
    """One simulated suggestion: which candidate, which operation, what happened."""

    candidate: Candidate
    op: str
    result: TrialResult
    adaptation: Adaptation | None = None

    @property
    def adapted(self) -> bool:
        """True when the trial changed its candidate's suggestion (:mod:`pipeline.adapting`)."""
        return self.adaptation is not None


@dataclass(frozen=True)
class Repeat:
    """A candidate not simulated because its suggestion for ``op`` is that of the trial of rank ``same_as``."""

    op: str
    rank: int
    same_as: int


#: Two suggestions are the same when their points lie within this many mm of each other (and their
#: unit vectors within SAME_DIRECTION, their strokes equal): far below what a trial resolves (its
#: poses are rounded to 1e-6 m), well above the rounding noise of a rotated, rescaled point.
SAME_POINT_MM = 1e-6
SAME_DIRECTION = 1e-9


@dataclass(frozen=True)
class VerifiedSolution:
    """A solution with its trials; ``first_success`` maps op -> Trial or None; ``repeats`` the
    candidates not simulated because an earlier trial had simulated the same suggestion; ``impossible``
    op -> why, the operations statics ruled out before any trial (:mod:`sim.statics`); ``gave_up`` op -> why,
    the failed operations not adapted because every candidate pressed the target with the arm's force and did
    not move it (:func:`pipeline.adapting.give_up`); ``doubtful`` the operations whose every candidate was predicted
    to fail before any trial (:meth:`sim.verify.Verifier.forecast`), ``refused`` those whose every candidate the
    trial would refuse (a subset of ``doubtful``)."""

    solution: Solution
    ops: tuple[str, ...]
    trials: tuple[Trial, ...]
    first_success: dict = field(default_factory=dict)
    images: tuple[Path, ...] = ()
    repeats: tuple["Repeat", ...] = ()
    impossible: dict = field(default_factory=dict)
    gave_up: dict = field(default_factory=dict)
    doubtful: frozenset = frozenset()
    refused: frozenset = frozenset()

    @property
    def any_success(self) -> bool:
        """True when at least one operation succeeded."""
        return any(t is not None for t in self.first_success.values())


def check_ops(ops) -> tuple[str, ...]:
    """Operation names (a sequence or ``"push,pull"``) in OPERATIONS order; BadValueError for an unknown one."""
    if isinstance(ops, str):
        ops = ops.split(",")
    wanted = [op.strip() for op in ops if op.strip()]
    unknown = [op for op in wanted if op not in OPERATIONS]
    if unknown or not wanted:
        raise BadValueError(f"operations are {', '.join(OPERATIONS)}; got {', '.join(wanted) or 'none'}")
    return tuple(op for op in OPERATIONS if op in wanted)


def require_render_dir(render_dir) -> Path | None:
    """``render_dir`` as a Path, created if missing; OutputFileError now if it is a file or cannot be
    written into (:func:`analogy.fileio.check_output_folder`)."""
    if render_dir is None:
        return None
    folder = check_output_folder(render_dir)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputFileError(folder, f"cannot make the folder: {exc.strerror or exc}") from None
    return folder


def verify(
    problem: Problem,
    solution: Solution,
    ops=DEFAULTS.ops,
    verify_all: bool = False,
    actions=None,
    check=None,
    render_dir=None,
    progress=None,
    budget: int | None = DEFAULTS.budget,
    adapt: bool = True,
    record=None,
    statics: bool = True,
) -> VerifiedSolution:
    """Simulate the solution's candidates (see the module docstring).

    problem    : the problem solved (its task gives the goal); its target must be the solution's
    ops        : operations to verify, in any order (run in OPERATIONS order)
    verify_all : simulate every candidate, not only until the first success per operation
    actions, check : overrides of the action and goal-check parameters (:func:`sim_settings`)
    render_dir : folder for a picture of every trial (before and at the check, side by side, with
                 what happened written on it) and a contact sheet of them all (created; checked
                 before simulating)
    progress   : progress(done, total) after each candidate
    budget     : at most this many trials per operation, candidates and adaptations together
                 (None: every candidate, and no adaptation limit beyond the variants)
    adapt      : when every candidate of an operation failed, spend the rest of the budget on small
                 changes of the failed ones, in rank order, round robin, those predicted to fail last
                 (:mod:`pipeline.adapting`);
                 not with ``verify_all``, which shows the candidates as they are
    record     : record(verifier, trial, recorder) after each trial, the trial having been run
                 with a :class:`sim.recording.Recorder` (the browser viewer replays them); results
                 are the same with or without it
    statics    : an operation that statics rules out before any simulation (the least force moving
                 the target needs is more than its effector gives, :mod:`sim.statics`) is not tried and
                 is named in ``impossible``; False tries it anyway
    """
    ops = check_ops(ops)
    budget = check_budget(budget)
    folder = require_render_dir(render_dir)
    trials: list[Trial] = []
    first: dict = {op: None for op in ops}
    spent = {op: 0 for op in ops}
    images: list[Path] = []
    pictures: list = []
    repeats: list[Repeat] = []
    simulated: list[_Simulated] = []
    with open_verifier(problem, solution.target, actions, check) as verifier:
        impossible = verifier.impossible(ops) if statics else {}
        ordered = {op: _trial_order(verifier, op, solution.candidates) for op in ops if op not in impossible}
        orders = {op: order for op, (order, _, _) in ordered.items()}
        doubtful = frozenset(op for op, (_, every, _) in ordered.items() if every)
        refused = frozenset(op for op, (_, _, every) in ordered.items() if every)
        jobs = sum(len(order) for order in orders.values())
        mm_per_unit = verifier.world.scale * MM_PER_M

        def run(candidate, op, point, vector, params=None, adaptation=None) -> tuple[Trial, bool]:
            """(the trial of the suggestion, True), or (the earlier trial that simulated the same
            suggestion, False) without simulating it again."""
            stroke = (params or verifier.actions).stroke_mm
            same = _earlier(simulated, op, point, vector, stroke, mm_per_unit)
            if same is not None:
                return same, False
            recorder = None if folder is None and record is None else _recorder()
            result = verifier.trial(op, point, vector, params, recorder=recorder)
            trial = Trial(candidate, op, result, adaptation)
            trials.append(trial)
            simulated.append(_Simulated(*_suggestion(op, point, vector, stroke), trial))
            if record is not None:
                record(verifier, trial, recorder)
            if folder is not None:
                pictures.append(_render(verifier, trial, trial_names(trials)[-1], recorder, folder, verifier.check))
                images.append(pictures[-1][0])
            return trial, True

        done = 0

        def tick(_candidate) -> None:
            nonlocal done
            done += 1
            if progress is not None:
                progress(done, jobs)

        for op, order in orders.items():
            def attempt(candidate, op=op) -> tuple[Trial, bool, bool]:
                s = candidate.suggestions[op]
                trial, new = run(candidate, op, s.surface_point, s.vector, with_stroke(verifier.actions, s.stroke_mm))
                if not new:
                    repeats.append(Repeat(op, candidate.rank, trial.candidate.rank))
                return trial, new, new and trial.result.success

            _, first[op], spent[op] = try_in_order(order, attempt, budget, every=verify_all, after=tick)
        gave_up: dict = {}
        if adapt and not verify_all:
            for op in ops:
                if first[op] is None and op not in impossible:
                    left = None if budget is None else budget - spent[op]
                    failed = [t for t in trials if t.op == op]
                    why = give_up(solution.target, failed, verifier.actions.force_n)
                    if why is not None:
                        gave_up[op] = why
                        continue
                    first[op] = _adapt(problem, solution, op, failed, verifier, left, run)
        if len(pictures) > 1:
            images.append(_sheet([entry for _, entry in pictures], folder / f"{solution.scene.name}-trials.png"))
    return VerifiedSolution(solution, ops, tuple(trials), first, tuple(images), tuple(repeats), impossible, gave_up,
                            doubtful, refused)


def try_in_order(items, attempt, budget: int | None = None, every: bool = False, after=None) -> tuple:
    """Try ``items`` in order until one succeeds or ``budget`` attempts are spent (None: no limit).

    ``attempt(item)`` -> (outcome, counted, success); an attempt not counted (a suggestion simulated
    before) spends no budget and cannot be the success. With ``every``, go on after the first
    success (the budget still holds). ``after(item)`` follows every item, tried or not (progress).
    Returns (the first success's 1-based index or None, its outcome or None, attempts counted).
    verify's candidates, the eval's baselines and learn's explorations all go through here.
    """
    index, first, spent = None, None, 0
    for i, item in enumerate(items, start=1):
        if (first is None or every) and (budget is None or spent < budget):
            outcome, counted, success = attempt(item)
            if counted:
                spent += 1
                if success and first is None:
                    index, first = i, outcome
        if after is not None:
            after(item)
    return index, first, spent


@dataclass(frozen=True)
class _Simulated:
    """What a trial simulated: op, point (3,) scene units, unit vector (3,), stroke asked for (mm, None =
    automatic), and the trial."""

    op: str
    point: np.ndarray
    direction: np.ndarray
    stroke_mm: float | None
    trial: Trial


def _suggestion(op: str, point, vector, stroke_mm) -> tuple:
    point = np.asarray(point, dtype=np.float64)
    vector = np.asarray(vector, dtype=np.float64)
    length = float(np.linalg.norm(vector))
    return op, point, vector / length if np.isfinite(length) and length > 0 else vector, stroke_mm


def _earlier(simulated: list, op: str, point, vector, stroke_mm, mm_per_unit: float) -> Trial | None:
    """The first trial in ``simulated`` (:class:`_Simulated`) of the same suggestion: the same op and
    stroke asked for, the point within SAME_POINT_MM, the unit vector within SAME_DIRECTION; or None."""
    op, point, direction, stroke_mm = _suggestion(op, point, vector, stroke_mm)
    for done in simulated:
        if (done.op == op and done.stroke_mm == stroke_mm
                and np.linalg.norm(done.point - point) * mm_per_unit <= SAME_POINT_MM
                and np.linalg.norm(done.direction - direction) <= SAME_DIRECTION):
            return done.trial
    return None


def _trial_order(verifier, op: str, candidates) -> tuple[list[Candidate], bool, bool]:
    """The candidates with a suggestion for ``op``, in the order they are tried: rank order, except
    that those predicted to fail go after the rest (the target, moved rigidly along the suggestion,
    would meet another object before its goal is exposed, a pull's cup could not carry its weight and
    the stroke's acceleration, or the stroke would carry the target off what carries it) and those the
    trial would refuse (its effector cannot get to the point: certain) after them
    (:meth:`sim.verify.Verifier.trial_order`). And whether every one of them is predicted to fail (the
    operation is doubtful), and whether every one would be refused."""
    from sim.verify import LIKELY, REFUSED

    usable = [c for c in candidates if c.suggestions.get(op) is not None]
    triples = [(op, c.suggestions[op].surface_point, c.suggestions[op].vector) for c in usable]
    forecasts = [verifier.forecast(*t, with_stroke(verifier.actions, c.suggestions[op].stroke_mm))
                 for t, c in zip(triples, usable)]
    order = [usable[i] for i in verifier.trial_order(triples, forecasts)]
    return order, bool(forecasts) and LIKELY not in forecasts, bool(forecasts) and set(forecasts) == {REFUSED}


def with_stroke(params, stroke_mm):
    """``params`` with a learned stroke (clamped to the actions' range), or as they are without one."""
    if stroke_mm is None:
        return params
    return dataclasses.replace(params, stroke_mm=float(np.clip(stroke_mm, params.stroke_min_mm, params.stroke_max_mm)))


def _recorder():
    from sim.recording import Recorder

    return Recorder()


def _adapt(problem, solution: Solution, op: str, failed: list, verifier, left: int | None, run) -> Trial | None:
    """Variants of the failed candidates of ``op`` run (``run``, as verify's) round robin in rank order
    until one succeeds (returned) or ``left`` trials are spent (None); a candidate that pressed on the
    target in vain (:func:`pipeline.adapting.pressed_in_vain`) has none. As with the candidates, the
    variants predicted to fail (:meth:`sim.verify.Verifier.forecast`) wait: they are run, round robin in the
    same order, once every other variant has been, and those the trial would refuse after them."""
    from sim.verify import LIKELY, PREDICTED, REFUSED

    params = verifier.actions
    limits = (params.stroke_min_mm, params.stroke_max_mm)
    queues = [
        [(t.candidate, v) for v in variants(problem, solution.target, t.candidate, op, t.result,
                                             solution.fractions, limits)]
        for t in failed if not pressed_in_vain(solution.target, t.result, params.force_n)
    ]
    tiers = {LIKELY: queues, PREDICTED: [[] for _ in queues], REFUSED: [[] for _ in queues]}  # in trial order
    spent = 0
    for tier, rounds in tiers.items():
        while any(rounds) and (left is None or spent < left):
            for i, queue in enumerate(rounds):
                if not queue or (left is not None and spent >= left):
                    continue
                candidate, variant = queue.pop(0)
                stroke = variant.adaptation.stroke_mm
                if stroke is None:
                    stroke = candidate.suggestions[op].stroke_mm  # a learned stroke stays unless changed
                actions = with_stroke(params, stroke)
                if tier == LIKELY:
                    forecast = verifier.forecast(op, variant.point, variant.vector, actions)
                    if forecast != LIKELY:
                        tiers[forecast][i].append((candidate, variant))
                        continue
                trial, new = run(candidate, op, variant.point, variant.vector, actions, variant.adaptation)
                if not new:
                    continue  # the same suggestion as an earlier trial: no new information, no budget
                spent += 1
                if trial.result.success:
                    return trial
    return None


def check_budget(budget) -> int | None:
    """``budget`` if it is None or a whole number of trials per operation from 1 to LIMITS.budget, else
    BadValueError."""
    return None if budget is None else whole_number("the trial budget per operation", budget, 1, LIMITS.budget)


def open_verifier(problem: Problem, target: str | None = None, actions=None, check=None):
    """A :class:`sim.verify.Verifier` for the problem's goal on ``target`` (default the problem's):
    its world built and settled once, for many trials. Use it as a context manager."""
    from sim.verify import Verifier

    task = dataclasses.replace(problem.task, target=target or problem.target)
    settings = sim_settings(task, actions, check)
    return Verifier(problem.scene, task, physics=settings.physics, actions=settings.actions, check=settings.check)


def simulate(problem: Problem, op: str, point, vector, actions=None, check=None, render_dir=None) -> TrialResult:
    """Perform one action the user gives, with the physics of :func:`verify` (``analogy simulate``).

    op            : push | pull | spatula
    point, vector : (3,) scene units and scene frame: where the effector acts, the direction it moves
    actions, check: overrides of the action and goal-check parameters (:func:`sim_settings`)
    render_dir    : folder for before/after PNGs (created; checked before simulating)

    Raises BadValueError for an unknown op, a zero / non-finite vector or a point off the target's
    surface (farther than a taught point may be, :func:`analogy.teach.point_tolerance`), NoGoalError
    without a goal.
    """
    for name, value, problem_of in (("point", point, _point_problem), ("vector", vector, vector_problem)):
        why = problem_of(np.asarray(value, dtype=np.float64).reshape(-1))
        if why:
            raise BadValueError(f"the {name} {_shown_numbers(value)} cannot be used: {why}")
    _check_on_target(problem, point)
    folder = require_render_dir(render_dir)
    with open_verifier(problem, None, actions, check) as verifier:
        recorder = None if folder is None else _recorder()
        result = verifier.trial(op, point, vector, recorder=recorder)
        if folder is not None:
            from sim.render import TrialCaption, trial_image, write_png

            caption = TrialCaption(
                scene=problem.scene.name, rank=None, op=result.op, source="your action", rotation=None,
                success=result.success, reason=result.reason, refused=result.stage == "rejected",
                point=result.point, vector=result.vector, unit=problem.scene.unit,
            )
            image = trial_image(verifier.world, caption, recorder, verifier.check, result.final_poses)
            write_png(image, folder / f"{problem.scene.name}-{result.op}.png", streams=False)
    return result


def _shown_numbers(value) -> str:
    """``value`` for an error message: ``(1, 2, 3)`` for numbers (never ``np.float64(...)``), cut short."""
    try:
        return cut(vector_text(value, ".6g"))
    except (TypeError, ValueError):
        return shown(value)


def _point_problem(point: np.ndarray) -> str | None:
    """Why ``point`` cannot be a point in a scene (not 3 finite numbers, beyond TOL.max_coordinate), or None."""
    if point.shape != (3,) or not np.all(np.isfinite(point)):
        return "it is not 3 finite numbers"
    return magnitude_problem(point)


def _check_on_target(problem: Problem, point) -> None:
    """BadValueError unless ``point`` (3,) scene units lies on the target's mesh, within a taught point's tolerance."""
    from analogy.teach import point_tolerance
    from analogy.transfer import closest_surface_points

    if problem.target is None:
        return  # no target: open_verifier says so
    obj = problem.scene.object(problem.target)
    point = np.asarray(point, dtype=np.float64).reshape(1, 3)
    off = float(np.linalg.norm(point[0] - closest_surface_points(point, obj.vertices, obj.faces)[0]))
    tolerance = point_tolerance(problem.scene, obj.box.size)
    if off > tolerance:
        unit = problem.scene.unit
        raise BadValueError(
            f"the point ({', '.join(f'{v:g}' for v in point[0])}) is {off:.1f} {unit} from {obj.name}'s surface "
            f"(at most {tolerance:.1f} {unit}): give a point on the target (analogy inspect lists its size and centre)"
        )


def simulation_to_dict(problem: Problem, result: TrialResult) -> dict:
    """The JSON of ``simulate --json``: scene, op, point, vector and the trial's record (to_dict)."""
    record = {"scene": problem.scene.name, "op": result.op, "point": list(result.point), "vector": list(result.vector)}
    record.update(result.to_dict())
    return record


def simulation_text(problem: Problem, result: TrialResult) -> str:
    """What ``simulate`` prints: the verdict, what was exposed, whether the goal held with the effector
    holding and after it let go, and how far each movable object moved (lengths in scene units)."""
    unit = problem.scene.unit
    lines = [f"{'ok' if result.success else 'FAIL'}: {lengths_in_unit(result.reason, unit)}"]
    for face, value in result.exposed.items():
        lines.append(f"  {face} exposed {value:.2f} (share of the face clear, while held)")
    if result.stage != "simulated":
        return "\n".join(lines)
    cup = f", {result.cup_mm:g} mm suction cup" if result.cup_mm else ""
    lines.append(f"  goal met while held: {'yes' if result.held else 'no'}; after letting go: "
                 f"{'yes' if result.released else 'no'}; peak force {result.peak_force_n:.1f} N{cup}")
    static = set(problem.task.static)
    moved = [f"{name} {mm:.1f} mm, {deg:.1f} deg" for name, (mm, deg) in result.moved.items() if name not in static]
    if moved:
        lines.append(lengths_in_unit(f"  moved (while held, from the scene file): {'; '.join(moved)}", unit))
    return "\n".join(lines)


def taught_solution(problem: Problem, example: Example) -> Solution:
    """A taught example as the one candidate of its own scene: rank 1, rotation ``i``, its points
    moved onto the target's mesh, as :func:`verify` simulates them."""
    obj = problem.scene.object(example.target)
    taught = {op: None if o is None else (o.point, o.vector, o.stroke_mm) for op, o in example.operations.items()}
    suggestions = suggestions_on_mesh(taught, obj)
    candidate = Candidate(rank=1, example=example, rotation="i", score=float("nan"), example_rank=1,
                          rotation_rank=1, suggestions=suggestions)
    return Solution(problem.scene, example.target, obj.box, example.levels, example.fractions,
                    example.contact_method, (candidate,))


def check_taught(problem: Problem, example: Example, actions=None, check=None, record=None) -> VerifiedSolution:
    """Simulate each operation of a taught example on its own scene, with the problem's goal
    (``record`` as in :func:`verify`)."""
    ops = [op for op in OPERATIONS if example.operations.get(op) is not None]
    solution = taught_solution(problem, example)
    if not ops:
        return VerifiedSolution(solution, (), (), {})
    return verify(problem, solution, ops=ops, verify_all=True, actions=actions, check=check, record=record)


def trial_names(trials) -> list[str]:
    """A short name for each trial, distinct within ``trials`` and the same on every run: ``rank4-push``
    for rank 4's push as transferred, ``rank4-push-a2`` for the second adapted trial made from it (in
    the order they ran). Picture files and the viewer's trial list are named by it. verify makes at most
    one unadapted trial per rank and operation; should a sequence hold more (trials of several
    verifications put together), the later ones get ``-2``, ``-3``... so the names stay distinct."""
    names: list[str] = []
    adapted: dict[str, int] = {}
    for t in trials:
        name = f"rank{t.candidate.rank}-{t.op}"
        if t.adapted:
            adapted[name] = adapted.get(name, 0) + 1
            name = f"{name}-a{adapted[name]}"
        unique, k = name, 2
        while unique in names:
            unique, k = f"{name}-{k}", k + 1
        names.append(unique)
    return names


def caption(trial: Trial, scene, name: str = "") -> "TrialCaption":
    """The title of a trial's picture in ``scene`` (the analogy Scene solved): :class:`sim.render.TrialCaption`;
    ``name`` the trial's short name (:func:`trial_names`)."""
    from sim.render import TrialCaption

    c, result = trial.candidate, trial.result
    return TrialCaption(
        scene=scene.name, rank=c.rank, op=trial.op,
        source=f"{c.example.scene}:{c.example.target or '?'} #{c.example.id}", rotation=c.rotation,
        success=result.success, reason=result.reason, refused=result.stage == "rejected",
        point=tuple(float(x) for x in result.point), vector=tuple(float(x) for x in result.vector), unit=scene.unit,
        name=name, adapted=trial.adaptation.changes() if trial.adapted else "",
    )


def _render(verifier, trial: Trial, name: str, recorder, folder: Path, check) -> tuple[Path, object]:
    """The picture of one trial (:func:`sim.render.trial_picture`), written as ``SCENE-NAME.png`` (``name`` from
    :func:`trial_names`, so no trial overwrites another): (path, the picture for the contact sheet)."""
    from sim.render import trial_picture, write_png

    world = verifier.world
    picture = trial_picture(world, caption(trial, world.scene, name), recorder, check, trial.result.final_poses)
    return write_png(picture.image, folder / f"{world.scene.name}-{name}.png", streams=False), picture


def _sheet(pictures, path: Path) -> Path:
    from sim.render import contact_sheet, write_png

    return write_png(contact_sheet(pictures), path, streams=False)


def verified_to_dict(verified: VerifiedSolution) -> dict:
    """solution_to_dict plus per-candidate ``verification``, the ``trials`` in order and the ``result``.

    A candidate's ``verification`` holds the trial of its suggestion as transferred; a candidate whose
    suggestion was not simulated again because an earlier trial had simulated the same one has
    ``same_as`` instead: op -> the rank of that trial's candidate. Adapted trials
    (:mod:`pipeline.adapting`) appear only in ``trials``, each with ``adapted`` (what changed), the
    ``point`` and ``vector`` simulated and its whole ``verification`` record.
    """
    data = solution_to_dict(verified.solution)
    by_rank = {c["rank"]: c for c in data["candidates"]}
    for trial in verified.trials:
        if not trial.adapted:
            by_rank[trial.candidate.rank].setdefault("verification", {})[trial.op] = trial.result.to_dict()
    for repeat in verified.repeats:
        by_rank[repeat.rank].setdefault("same_as", {})[repeat.op] = repeat.same_as
    data["trials"] = [_trial_dict(t) for t in verified.trials]
    data["result"] = {}
    for op in verified.ops:
        trial = verified.first_success[op]
        if trial is None:
            data["result"][op] = None
        elif trial.adapted:
            data["result"][op] = {
                "rank": trial.candidate.rank, "point": json_vector(trial.result.point), "vector": json_vector(trial.result.vector),
                "adapted": trial.adaptation.to_dict(),
            }
        else:
            # The suggestion simulated, as its candidate printed it: the mesh point, the box point, the vector.
            printed = by_rank[trial.candidate.rank]["suggestions"][op]
            data["result"][op] = {
                "rank": trial.candidate.rank,
                "point": printed["surface_point"],
                "box_point": printed["point"],
                "vector": printed["vector"],
            }
    if verified.impossible:
        data["impossible"] = dict(verified.impossible)
    if verified.gave_up:
        data["gave_up"] = dict(verified.gave_up)
    if verified.images:
        data["images"] = [str(p) for p in verified.images]
    return data


def _trial_dict(t: Trial) -> dict:
    entry = {
        "rank": t.candidate.rank,
        "op": t.op,
        "source": {"scene": t.candidate.example.scene, "example_id": t.candidate.example.id},
        "rotation": t.candidate.rotation,
        "success": t.result.success,
        "reason": t.result.reason,
    }
    if t.adapted:
        entry.update(adapted=t.adaptation.to_dict(), point=json_vector(t.result.point), vector=json_vector(t.result.vector),
                     verification=t.result.to_dict())
    return entry


def trials_text(verified: VerifiedSolution) -> str:
    """What ``solve --verify`` prints after the solution's table: a blank line, every trial (ok or FAIL,
    its reason in scene units, its adaptation), the repeats left out, and the result per operation."""
    unit = verified.solution.scene.unit
    lines = ["", f"physics trials ({len(verified.trials)}):"]
    sources = [t.candidate.example.scene for t in verified.trials]
    width = max([len(s) for s in sources] + [6])
    rotations = max([len(t.candidate.rotation) for t in verified.trials] + [8])
    ranks = max([len(str(t.candidate.rank)) for t in verified.trials] + [1])
    if verified.trials:
        lines.append(f"  {'':4} {'rank':<{ranks + 5}} {'op':<8} {'source':<{width}} {'rotation':<{rotations}} reason ({unit})")
    for t, source in zip(verified.trials, sources):
        mark = "ok  " if t.result.success else "FAIL"
        how = f"  ({t.adaptation.describe()})" if t.adapted else ""
        lines.append(f"  {mark} rank {t.candidate.rank:<{ranks}} {t.op:<8} {source:<{width}} "
                     f"{t.candidate.rotation:<{rotations}} {lengths_in_unit(t.result.reason, unit)}{how}")
    if verified.repeats:
        repeated = ", ".join(f"{r.op} rank {r.rank} (= rank {r.same_as})" for r in verified.repeats)
        lines.append(f"  not simulated again, the same suggestion as an earlier trial: {repeated}")
    lines.append("result:")
    for op in verified.ops:
        trial = verified.first_success[op]
        suggested = any(c.suggestions.get(op) is not None for c in verified.solution.candidates)
        if op in verified.impossible:
            lines.append(f"  {op:<8} impossible, not simulated: {verified.impossible[op]}")  # sim.statics
        elif trial is None and not suggested:
            lines.append(f"  {op:<8} no suggestion for this operation")
        elif trial is None and op in verified.gave_up:
            lines.append(f"  {op:<8} no candidate succeeded; {verified.gave_up[op]}")
        elif trial is None:
            lines.append(f"  {op:<8} no candidate succeeded")
        elif trial.adapted:
            lines.append(f"  {op:<8} {trial.adaptation.describe()}: point {vector_text(trial.result.point, '8.2f')} "
                         f"vector {vector_text(trial.result.vector, '8.2f')}")
        else:
            s = trial.candidate.suggestions[op]
            lines.append(f"  {op:<8} rank {trial.candidate.rank}: point {vector_text(s.surface_point, '8.2f')} "
                         f"vector {vector_text(s.vector, '8.2f')}")
    return "\n".join(lines)


def _simulated(trial: Trial):
    """(point, vector, stroke_mm) the trial simulated: its candidate's, or the adapted ones; the stroke
    only where one was asked for (None: the automatic stroke worked)."""
    if trial.adapted:
        stroke = trial.adaptation.stroke_mm
        if stroke is None:
            stroke = trial.candidate.suggestions[trial.op].stroke_mm
        return (np.asarray(trial.result.point, dtype=np.float64), np.asarray(trial.result.vector, dtype=np.float64),
                None if stroke is None else float(trial.result.stroke_mm))
    s = trial.candidate.suggestions[trial.op]
    return s.surface_point, s.vector, None if s.stroke_mm is None else float(trial.result.stroke_mm)


def confirmed_example(verified: VerifiedSolution, found: dict | None = None) -> Example | None:
    """A new example of the target holding each operation's first success, marked 'simulated'.

    found : op -> (Operation, how it was found) for operations that worked in other trials on the same
            scene (``analogy learn --explore``: the search sweep), used where the analogy had no success
    """
    successes = {op: t for op, t in verified.first_success.items() if t is not None}
    extra = {op: f for op, f in (found or {}).items() if op not in successes}
    if not successes and not extra:
        return None
    solution = verified.solution
    scene = solution.scene
    operations = {op: Operation(*_simulated(t)) for op, t in successes.items()}
    operations.update({op: operation for op, (operation, _) in extra.items()})
    operations = {op: operations[op] for op in OPERATIONS if op in operations}
    detail = "; ".join(
        [f"{op} from rank {t.candidate.rank} (example {t.candidate.example.id}, {t.candidate.example.scene}, "
         f"rotation {t.candidate.rotation})" + (f", {t.adaptation.describe()}" if t.adapted else "")
         for op, t in successes.items()] + [f"{op} {how}" for op, (_, how) in extra.items()]
    )
    return example_of(
        scene, solution.target, solution.levels, solution.fractions, solution.contact_method, operations,
        origin="simulated", origin_detail=f"confirmed by simulation: {detail}",
    )
