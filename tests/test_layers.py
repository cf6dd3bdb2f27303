"""The layers you can draw: which package may import which, no cycles, pybullet only to simulate.

    analogy (pure core)  <-  knowledge (storage), sim (physics)  <-  pipeline  <-  evaluation, viewer  <-  run.py

The import graph is read from the source (every ``import`` and ``from``,
function-local ones included), so a sideways or upward import, or two modules
importing each other, fails here.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import ROOT

PACKAGES = ("analogy", "knowledge", "sim", "pipeline", "evaluation", "viewer")

#: package -> the packages of ours it may import.
ALLOWED = {
    "analogy": set(),
    "knowledge": {"analogy"},
    "sim": {"analogy"},
    "pipeline": {"analogy", "knowledge", "sim"},
    "evaluation": {"analogy", "knowledge", "sim", "pipeline"},
    "viewer": {"analogy", "sim", "pipeline"},
}


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports_of(path: Path) -> set[str]:
    """Absolute names of our modules imported by the file at ``path`` (anywhere in it)."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            found.add(target)
            # ``from pkg import sub`` may name a submodule.
            found.update(f"{target}.{alias.name}" for alias in node.names)
    return {m for m in found if m.split(".")[0] in PACKAGES}


def graph() -> dict[str, set[str]]:
    modules = {module_name(p): p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")}
    return {name: {m for m in imports_of(path) if m in modules and m != name} for name, path in modules.items()}


def test_no_package_imports_a_layer_above_or_beside_it():
    wrong = [
        f"{name} imports {target}"
        for name, targets in graph().items()
        for target in targets
        if target.split(".")[0] != name.split(".")[0] and target.split(".")[0] not in ALLOWED[name.split(".")[0]]
    ]
    assert not wrong, wrong


def test_no_import_cycles_between_modules():
    edges = graph()
    # A package's __init__ re-exporting its own modules is not a cycle worth reporting.
    edges = {m: {t for t in ts if not (t == m.rpartition(".")[0])} for m, ts in edges.items()}
    state: dict[str, int] = {}
    cycles = []

    def visit(node, trail):
        state[node] = 1
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                cycles.append(trail[trail.index(nxt):] + [nxt] if nxt in trail else [node, nxt])
            elif nxt not in state:
                visit(nxt, trail + [nxt])
        state[node] = 2

    for start in sorted(edges):
        if start not in state:
            visit(start, [start])
    assert not cycles, cycles


@pytest.mark.parametrize(
    "modules",
    [
        "analogy, analogy.solve, analogy.teach",
        "knowledge, knowledge.store, knowledge.textio",
        "sim, sim.params, sim.errors",
        "pipeline",
        "evaluation, evaluation.records, evaluation.formats",
        "viewer, viewer.state",
        "run",
    ],
)
def test_importing_loads_no_pybullet(modules):
    """pybullet loads only when something is simulated (a fresh interpreter for each set)."""
    code = f"import sys; import {modules}; print('pybullet' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "False"


def test_building_the_command_line_loads_no_pybullet():
    code = "import sys, run; run.build_parser(); print('pybullet' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "False"
