"""Solve a problem: rank the knowledge for its target and transfer each candidate onto it."""

from __future__ import annotations

from analogy.errors import BadValueError
from analogy.solve import Solution
from analogy.solve import solve as solve_target
from knowledge.store import KnowledgeBase

from .knowledge import open_knowledge
from .options import SolveOptions
from .problem import Problem


def solve(problem: Problem, knowledge=None, options: SolveOptions | None = None) -> Solution:
    """The ranked candidates for the problem's target (scene units, scene frame).

    knowledge : None (the shipped knowledge), a knowledge base file path, an open
                KnowledgeBase, or a list of Example
    options   : contact analysis, scorer and how many candidates (:class:`SolveOptions`)

    Raises BadValueError when the problem has no target.
    """
    options = options or SolveOptions()
    if problem.target is None:
        names = ", ".join(problem.scene.names)
        raise BadValueError(f"{problem.scene.name} has no target: name one (target=NAME); objects: {names}")
    if isinstance(knowledge, (list, tuple)) or hasattr(knowledge, "arrays"):
        return _solve(problem, knowledge, options)
    if isinstance(knowledge, KnowledgeBase):
        return _solve(problem, knowledge.source(), options)
    with open_knowledge(knowledge) as kb:
        return _solve(problem, kb.source(), options)


def _solve(problem: Problem, examples, options: SolveOptions) -> Solution:
    return solve_target(
        problem.scene, problem.target, examples, contact_method=options.contact, tolerance=options.tolerance,
        weights=options.weights, top_examples=options.top_scenes, top_rotations=options.top_rotations,
    )
