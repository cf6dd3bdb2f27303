"""Verify a ranked solution: try candidates in rank order per operation, fall back on failure.

:func:`verify_solution` takes an :class:`analogy.solve.Solution` and its task,
builds the scene's world once, and for each operation walks the candidates in
rank order until one succeeds (or simulates all of them with ``verify_all``).
The suggestion simulated is the candidate's point moved onto the target's
mesh (``surface_point``) with its vector. Every trial made is kept, in order.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from analogy.examples import OPERATIONS, Example, Operation, example_of
from analogy.solve import Candidate, Solution, solution_to_dict

from .params import ActionParams, CheckParams, PhysicsParams
from .render import render_png
from .verify import TrialResult, Verifier


@dataclass(frozen=True)
class Trial:
    """One simulated suggestion: which candidate, which operation, what happened."""

    candidate: Candidate
    op: str
    result: TrialResult


@dataclass(frozen=True)
class VerifiedSolution:
    """A solution with its trials; ``first_success`` maps op -> Trial or None."""

    solution: Solution
    ops: tuple[str, ...]
    trials: tuple[Trial, ...]
    first_success: dict = field(default_factory=dict)
    images: tuple[Path, ...] = ()

    @property
    def any_success(self) -> bool:
        """True when at least one operation succeeded."""
        return any(t is not None for t in self.first_success.values())


def check_ops(ops) -> tuple[str, ...]:
    """Operation names in OPERATIONS order; BadValueError for an unknown one."""
    from analogy.errors import BadValueError

    wanted = [op.strip() for op in ops if op.strip()]
    unknown = [op for op in wanted if op not in OPERATIONS]
    if unknown or not wanted:
        raise BadValueError(f"operations are {', '.join(OPERATIONS)}; got {', '.join(wanted) or 'none'}")
    return tuple(op for op in OPERATIONS if op in wanted)


def verify_solution(
    solution: Solution,
    task,
    ops=OPERATIONS,
    verify_all: bool = False,
    physics: PhysicsParams | None = None,
    actions: ActionParams | None = None,
    check: CheckParams | None = None,
    render_dir=None,
    progress=None,
) -> VerifiedSolution:
    """Simulate the solution's candidates (see module docstring); ``progress(done, total)`` optional."""
    ops = check_ops(ops)
    jobs = [(c, op) for op in ops for c in solution.candidates if c.suggestions.get(op) is not None]
    trials: list[Trial] = []
    first: dict = {op: None for op in ops}
    images: list[Path] = []
    with Verifier(solution.scene, task, physics=physics, actions=actions, check=check) as verifier:
        for done, (candidate, op) in enumerate(jobs, start=1):
            if first[op] is None or verify_all:
                s = candidate.suggestions[op]
                result = verifier.trial(op, s.surface_point, s.vector)
                trial = Trial(candidate, op, result)
                trials.append(trial)
                if result.success and first[op] is None:
                    first[op] = trial
                if render_dir is not None:
                    images.extend(_render(verifier, trial, Path(render_dir)))
            if progress is not None:
                progress(done, len(jobs))
    return VerifiedSolution(solution, ops, tuple(trials), first, tuple(images))


def _render(verifier: Verifier, trial: Trial, folder: Path) -> list[Path]:
    """Before and after PNGs of one trial, the suggestion drawn as an arrow."""
    folder.mkdir(parents=True, exist_ok=True)
    world = verifier.world
    s = trial.candidate.suggestions[trial.op]
    stem = f"{world.scene.name}-rank{trial.candidate.rank}-{trial.op}"
    world.reset()
    arrow = (s.surface_point, s.vector, trial.op)
    before = render_png(world, folder / f"{stem}-before.png", highlight=world.task.target, arrow=arrow)
    after = render_png(
        world, folder / f"{stem}-after.png", highlight=world.task.target, arrow=arrow, poses=trial.result.final_poses
    )
    return [before, after]


def verified_to_dict(verified: VerifiedSolution) -> dict:
    """solution_to_dict plus per-candidate ``verification``, the ``trials`` in order and the ``result``."""
    data = solution_to_dict(verified.solution)
    by_rank = {c["rank"]: c for c in data["candidates"]}
    for trial in verified.trials:
        by_rank[trial.candidate.rank].setdefault("verification", {})[trial.op] = trial.result.to_dict()
    data["trials"] = [
        {
            "rank": t.candidate.rank,
            "op": t.op,
            "source": {"scene": t.candidate.example.scene, "example_id": t.candidate.example.id},
            "rotation": t.candidate.rotation,
            "success": t.result.success,
            "reason": t.result.reason,
        }
        for t in verified.trials
    ]
    data["result"] = {}
    for op in verified.ops:
        trial = verified.first_success[op]
        if trial is None:
            data["result"][op] = None
            continue
        # The suggestion simulated, as its candidate printed it: the mesh point, the box point, the vector.
        printed = by_rank[trial.candidate.rank]["suggestions"][op]
        data["result"][op] = {
            "rank": trial.candidate.rank,
            "point": printed["surface_point"],
            "box_point": printed["point"],
            "vector": printed["vector"],
        }
    if verified.images:
        data["images"] = [str(p) for p in verified.images]
    return data


def confirmed_example(verified: VerifiedSolution) -> Example | None:
    """A new example of the target holding each operation's first success, marked 'simulated'."""
    successes = {op: t for op, t in verified.first_success.items() if t is not None}
    if not successes:
        return None
    solution = verified.solution
    scene = solution.scene
    operations = {
        op: Operation(point=t.candidate.suggestions[op].surface_point, vector=t.candidate.suggestions[op].vector)
        for op, t in successes.items()
    }
    detail = "; ".join(
        f"{op} from rank {t.candidate.rank} (example {t.candidate.example.id}, {t.candidate.example.scene}, "
        f"rotation {t.candidate.rotation})"
        for op, t in successes.items()
    )
    return example_of(
        scene, solution.target, solution.levels, solution.fractions, solution.contact_method, operations,
        origin="simulated", origin_detail=f"confirmed by simulation: {detail}",
    )
