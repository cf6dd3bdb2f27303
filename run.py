#!/usr/bin/env python3
"""Analogy command line: teach manipulation knowledge, solve new scenes by analogy.

Each subcommand parses its arguments, calls one library function and prints
the result. Exit codes: 0 ok, 1 a failed check, 2 bad usage or input,
130 interrupted. ``pip install`` makes ``analogy`` equal to ``python run.py``.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from analogy.errors import AnalogyError, UsageError

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130

EPILOG = """\
examples:
  analogy solve scenes/books-shelf-2.obj              rank suggestions from the shipped knowledge
  analogy solve scenes/bread.obj --json               the same as JSON for pipelines
  analogy solve scenes/bread.obj --verify             check them in physics, falling back on failure
  analogy eval scenes --leave-one-out --verify        success rates over the shipped scenes
  analogy inspect scenes/cans-shelf.obj               objects, sizes and blocked sides
  analogy teach scenes/bread.obj --kb my.db           teach a new example by answering prompts
  analogy kb import-legacy all_scenes.db --kb K.db    import the original tool's knowledge
  analogy kb list --kb K.db                           what a knowledge base holds
"""


# ---------------------------------------------------------------- helpers


def _emit_json(data) -> None:
    from analogy.fileio import json_text, write_stdout

    write_stdout(json_text(data))


def _load(args):
    """Scene and task for a SCENE argument (an OBJ/... file or its task TOML)."""
    from analogy.scene import load_scene
    from analogy.task import check_task, default_task, load_task, task_path_for

    scene_arg = Path(args.scene)
    if scene_arg.suffix.lower() == ".toml" and args.task is None:
        args.task = str(scene_arg)
        task = load_task(scene_arg)
        scene_path = task.scene_file
    else:
        scene_path = scene_arg
        beside = task_path_for(scene_path)
        if args.task is not None:
            task = load_task(args.task)
        elif beside.is_file():
            task = load_task(beside)
        else:
            task = default_task(scene_path)
    unit = args.unit or task.unit
    up = args.up or task.up
    scene = load_scene(scene_path, unit=unit, up=up)
    if task.path is not None:
        check_task(task, scene.names)
    return scene, task


def _contacts(scene, args):
    from analogy.contact import analyse_contacts

    return analyse_contacts(scene, method=args.contact, tolerance=args.tolerance)


def _open_kb(path, create=True):
    from knowledge.default import ensure_default_kb
    from knowledge.store import KnowledgeBase

    if path is None:
        path = ensure_default_kb()
    return KnowledgeBase.open(path, create=create)


def _ask_terminal(prompt: str) -> str:
    return input(prompt)


def _say(text: str) -> None:
    print(text)


def _target(args, scene, task, contacts):
    """--target, else the task's target, else ask on a terminal."""
    from analogy.teach import ask_until_valid, object_table, pick_object

    if args.target:
        return scene.object(args.target).name
    if task.target:
        return task.target
    if not sys.stdin.isatty():
        raise UsageError(f"no target: give --target NAME or a task file with [task] target; objects: {', '.join(scene.names)}")
    print(object_table(scene, contacts), file=sys.stderr)
    return ask_until_valid(_ask_terminal, lambda t: print(t, file=sys.stderr), "Target object (number or name): ", lambda a: pick_object(a, scene), strict=False)


class Progress:
    """A one-line progress bar on stderr (redrawn on a terminal, sparse lines otherwise)."""

    def __init__(self, label: str, quiet: bool = False):
        self.label, self.quiet = label, quiet
        self.tty = sys.stderr.isatty()
        self.last = -1

    def __call__(self, done: int, total: int) -> None:
        if self.quiet or total <= 0:
            return
        percent = int(100 * done / total)
        if self.tty:
            bar = "#" * (percent * 30 // 100)
            sys.stderr.write(f"\r{self.label} [{bar:<30}] {done}/{total}")
            if done == total:
                sys.stderr.write("\n")
        elif percent // 10 != self.last // 10 or done == total:
            sys.stderr.write(f"{self.label}: {done}/{total}\n")
        self.last = percent
        sys.stderr.flush()


def _fmt(values) -> str:
    return "(" + ", ".join(f"{v:8.2f}" for v in values) + ")"


# ---------------------------------------------------------------- commands


def cmd_solve(args) -> int:
    from analogy.scoring import get_scorer
    from analogy.solve import solution_to_dict, solve

    scene, task = _load(args)
    contacts = _contacts(scene, args)
    target = _target(args, scene, task, contacts)
    weights = get_scorer(args.scorer)
    with _open_kb(args.kb, create=False) as kb:
        solution = solve(
            scene, target, kb.source(), contact_method=args.contact, tolerance=args.tolerance, weights=weights,
            top_examples=args.top_scenes, top_rotations=args.top_rotations,
        )
    if not args.verify:
        for flag in ("verify_all", "render", "save"):
            if getattr(args, flag):
                raise UsageError(f"--{flag.replace('_', '-')} needs --verify")
        if args.json:
            _emit_json(solution_to_dict(solution))
        else:
            _print_solution(solution)
        return EXIT_OK
    return _verify_and_report(args, solution, task, target)


def _sim_params(args, task):
    """Physics, action and check parameters: the task file's, overridden by the command line."""
    from sim.params import ActionParams, CheckParams, PhysicsParams

    actions = ActionParams.from_task(task, stroke_mm=args.stroke, speed_mm_s=args.speed, force_n=args.force, hold_s=args.hold)
    check = CheckParams.from_task(task, clearance_mm=args.clearance, fraction=args.fraction)
    return PhysicsParams.from_task(task), actions, check


def _verify_and_report(args, solution, task, target) -> int:
    import dataclasses

    from sim.fallback import check_ops, confirmed_example, verified_to_dict, verify_solution

    ops = check_ops(args.ops.split(","))
    task = dataclasses.replace(task, target=target)
    physics, actions, check = _sim_params(args, task)
    verified = verify_solution(
        solution, task, ops=ops, verify_all=args.verify_all, physics=physics, actions=actions, check=check,
        render_dir=args.render, progress=Progress("verify", args.json or args.quiet),
    )
    if args.json:
        _emit_json(verified_to_dict(verified))
    else:
        _print_solution(solution)
        _print_trials(verified)
    if args.save:
        example = confirmed_example(verified)
        if example is None:
            print("nothing to save: no operation succeeded", file=sys.stderr)
        else:
            print(_save_example(args.kb, example), file=sys.stderr)
    return EXIT_OK if verified.any_success else EXIT_FAILED


def _save_example(kb_path, example) -> str:
    """Save ``example`` into ``kb_path`` (or the shipped knowledge) and say where."""
    if kb_path is None:
        from knowledge.default import add_to_default

        return f"saved to the default knowledge base ({add_to_default(example)})"
    with _open_kb(kb_path, create=True) as kb:
        new_id = kb.add(example)
    return f"saved as example {new_id} in {kb_path}"


def _print_solution(solution) -> None:
    from analogy.teach import blocked_summary

    scene = solution.scene
    print(f"{scene.name}: target {solution.target} ({scene.unit}, {scene.up}-up), blocked: {blocked_summary(solution.levels)}")
    if not solution.candidates:
        print("the knowledge base is empty: teach an example first (analogy teach SCENE)")
        return
    print(f"{'rank':>4}  {'source':<28} {'rotation':<8} {'score':>7}  {'op':<8} {'point':<30} {'surface point':<30} vector")
    for c in solution.candidates:
        source = f"{c.example.scene}:{c.example.target or '?'} #{c.example.id}"
        for i, (op, s) in enumerate(c.suggestions.items()):
            head = f"{c.rank:>4}  {source:<28} {c.rotation:<8} {c.score:7.4f}" if i == 0 else " " * 51
            if s is None:
                print(f"{head}  {op:<8} none")
            else:
                print(f"{head}  {op:<8} {_fmt(s.point):<30} {_fmt(s.surface_point):<30} {_fmt(s.vector)}")


def _print_trials(verified) -> None:
    print()
    print(f"physics trials ({len(verified.trials)}):")
    for t in verified.trials:
        mark = "ok  " if t.result.success else "FAIL"
        print(f"  {mark} rank {t.candidate.rank:<2} {t.op:<8} {t.candidate.example.scene} {t.candidate.rotation:<6} {t.result.reason}")
    print("result:")
    for op in verified.ops:
        trial = verified.first_success[op]
        if trial is None:
            print(f"  {op:<8} no candidate succeeded")
        else:
            s = trial.candidate.suggestions[op]
            print(f"  {op:<8} rank {trial.candidate.rank}: point {_fmt(s.surface_point)} vector {_fmt(s.vector)}")


def cmd_inspect(args) -> int:
    from analogy.frames import FACES
    from analogy.teach import object_table

    scene, task = _load(args)
    contacts = _contacts(scene, args)
    if args.json:
        _emit_json({
            "scene": scene.name, "unit": scene.unit, "up": scene.up, "contact_method": contacts.method,
            "objects": [
                {
                    "name": o.name,
                    "center": [float(v) for v in o.box.center],
                    "size": [float(v) for v in o.box.size],
                    "triangles": int(len(o.faces)),
                    "static": o.name in task.static,
                    "contacts": {f: int(lv) for f, lv in zip(FACES, contacts.levels[i])},
                    "blocked_fraction": {f: round(float(x), 6) for f, x in zip(FACES, contacts.fractions[i])},
                }
                for i, o in enumerate(scene.objects)
            ],
        })
        return EXIT_OK
    print(f"{scene.path} ({scene.unit}, {scene.up}-up, contacts: {contacts.method})")
    print(object_table(scene, contacts))
    return EXIT_OK


def cmd_teach(args) -> int:
    from analogy.teach import teach_dialogue

    scene, task = _load(args)
    contacts = _contacts(scene, args)
    if args.answers:
        ask, strict = _replay(args.answers), True
    else:
        ask, strict = _ask_terminal, False
    check = _physics_check(args, scene, task) if args.verify else None
    try:
        example = teach_dialogue(
            scene, contacts, ask, _say, target=args.target or task.target, strict=strict, check=check
        )
    except EOFError:
        print("error: the answers ended before the dialogue did; nothing saved", file=sys.stderr)
        return EXIT_USAGE
    if example is None:
        print("not saved")
        return EXIT_OK
    if args.kb is None:
        from knowledge.default import add_to_default

        where = add_to_default(example)
        print(f"saved to the default knowledge base ({where})")
        return EXIT_OK
    with _open_kb(args.kb, create=True) as kb:
        new_id = kb.add(example)
    print(f"saved as example {new_id} in {args.kb}")
    return EXIT_OK


def _physics_check(args, scene, task):
    """For teach --verify: a check(example) that simulates each taught operation on its scene."""
    import dataclasses

    from analogy.transfer import closest_surface_points
    from sim.verify import require_goal

    require_goal(task if args.target is None else dataclasses.replace(task, target=args.target))

    def check(example) -> list[str]:
        from sim import Verifier

        goal = dataclasses.replace(task, target=example.target)
        physics, actions, check_params = _sim_params(args, goal)
        obj = scene.object(example.target)
        warnings = []
        with Verifier(scene, goal, physics=physics, actions=actions, check=check_params) as verifier:
            for op, taught in example.operations.items():
                if taught is None:
                    continue
                point = closest_surface_points(taught.point[None], obj.vertices, obj.faces)[0]
                result = verifier.trial(op, point, taught.vector)
                _say(f"physics: {op} {'succeeds' if result.success else 'fails'}: {result.reason}")
                if not result.success:
                    warnings.append(f"the taught {op} fails in simulation ({result.reason}); save anyway?")
        return warnings

    return check


def _replay(path):
    """An ``ask`` that returns the next non-comment line of an answers file, echoing it."""
    from analogy.answers import read_answers

    answers = iter(read_answers(path))

    def ask(prompt: str) -> str:
        answer = next(answers, None)
        if answer is None:
            raise EOFError
        print(f"{prompt}{answer}")
        return answer

    return ask


def cmd_kb(args) -> int:
    return args.kb_func(args)


def cmd_kb_list(args) -> int:
    with _open_kb(args.kb, create=False) as kb:
        examples = kb.examples()
        path = kb.path
    if args.json:
        _emit_json([
            {"id": e.id, "scene": e.scene, "target": e.target, "origin": e.origin, "unit": e.unit, "up": e.up,
             "operations": [op for op, o in e.operations.items() if o is not None]}
            for e in examples
        ])
        return EXIT_OK
    from analogy.teach import blocked_summary

    print(f"{path}: {len(examples)} example(s)")
    print(f"{'id':>4}  {'scene':<24} {'target':<12} {'origin':<10} {'ops':<20} blocked")
    for e in examples:
        ops = ",".join(op for op, o in e.operations.items() if o is not None) or "-"
        print(f"{e.id:>4}  {e.scene:<24} {e.target or '?':<12} {e.origin:<10} {ops:<20} {blocked_summary(e.levels)}")
    return EXIT_OK


def cmd_kb_show(args) -> int:
    from analogy.teach import example_summary
    from knowledge.textio import dumps

    with _open_kb(args.kb, create=False) as kb:
        example = kb.get(args.id)
    if args.json:
        from analogy.fileio import write_stdout

        write_stdout(dumps([example]))
        return EXIT_OK
    print(f"example {example.id} ({example.origin}{': ' + example.origin_detail if example.origin_detail else ''})")
    print(example_summary(example))
    return EXIT_OK


def _writable_kb(args, action: str):
    """The --kb path for a command that changes a knowledge base; the shipped one is text."""
    if args.kb is None:
        raise UsageError(
            f"kb {action} changes a knowledge base: give --kb FILE. The shipped knowledge is built from "
            "knowledge/examples/*.toml; add or delete files there (analogy teach without --kb adds one)"
        )
    return args.kb


def cmd_kb_remove(args) -> int:
    _writable_kb(args, "remove")
    if not args.id and not args.scene:
        raise UsageError("say what to remove: --id N [N ...] or --scene NAME")
    with _open_kb(args.kb, create=False) as kb:
        removed = kb.remove(ids=args.id or (), scene=args.scene)
    print(f"removed {removed} example(s)")
    return EXIT_OK


def cmd_kb_import_legacy(args) -> int:
    from knowledge.legacy import import_legacy

    with _open_kb(_writable_kb(args, "import-legacy"), create=True) as kb:
        ids = import_legacy(kb, args.file, scenes_dir=args.scenes)
    print(f"imported {len(ids)} example(s) from {args.file}")
    return EXIT_OK


def cmd_kb_import(args) -> int:
    from knowledge.textio import import_file

    with _open_kb(_writable_kb(args, "import"), create=True) as kb:
        ids = import_file(kb, args.file)
    print(f"imported {len(ids)} example(s) from {args.file}")
    return EXIT_OK


def cmd_kb_export(args) -> int:
    from knowledge.textio import export_file

    with _open_kb(args.kb, create=False) as kb:
        export_file(kb, args.file or "-")
    if args.file not in (None, "-"):
        print(f"exported to {args.file}")
    return EXIT_OK


def cmd_kb_path(args) -> int:
    from knowledge.default import ensure_default_kb

    print(ensure_default_kb())
    return EXIT_OK


def cmd_generate(args) -> int:
    from analogy.generate import generate

    paths = generate(args.family, args.count, args.seed, args.out_dir, progress=Progress("generate", args.quiet))
    print(f"wrote {len(paths)} scene(s) to {args.out_dir}")
    return EXIT_OK


def cmd_eval(args) -> int:
    from sim.evaluate import check_plotting, evaluate, write_reports

    if args.plot:
        check_plotting(verify=args.verify)  # fail now, not after a long evaluation
    mode = "leave-one-out" if args.leave_one_out else "single" if args.single else "kb"
    evaluation = evaluate(
        args.suite, kb_path=args.kb, mode=mode, single=args.single, verify=args.verify, ops=args.ops,
        workers=args.workers, executor=args.executor, scheduler=args.scheduler, progress=Progress("eval", args.quiet),
        top_scenes=args.top_scenes, top_rotations=args.top_rotations, contact=args.contact, tolerance=args.tolerance,
        scorer=args.scorer,
    )
    sys.stdout.write(evaluation.table())
    write_reports(evaluation, args.json, args.csv, args.markdown, args.plot, timings=not args.no_timings)
    if evaluation.partial:
        print(f"\ninterrupted: {len(evaluation.scenes)} of {evaluation.total} scenes evaluated; "
              "the files written hold those, marked partial", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_OK


def cmd_build(args) -> int:
    from analogy.builder import build_scene

    for description in args.descriptions:
        print(build_scene(description))
    return EXIT_OK


# ---------------------------------------------------------------- parser


def _scene_options(p, contact=True):
    p.add_argument("scene", help="scene file (OBJ, STL, PLY, GLB/glTF, OFF) or its task file (.toml)")
    p.add_argument("--task", metavar="FILE", help="task file (default: the .toml beside the scene)")
    p.add_argument("--unit", choices=("mm", "cm", "m"), help="scene unit (default: from the task file, else mm)")
    p.add_argument("--up", choices=("y", "z"), help="up axis (default: from the task file, else y)")
    if contact:
        p.add_argument("--contact", choices=("exact", "legacy"), default="exact",
                       help="contact analysis: exact (real meshes, default) or legacy (the original's centroid rule)")
        p.add_argument("--tolerance", type=float, metavar="T",
                       help="contact tolerance in scene units (default: 3 mm in the scene's unit)")


def _action_options(group) -> None:
    """Overrides of the task file's [actions] / [check] values (defaults: sim.params)."""
    group.add_argument("--stroke", type=float, metavar="MM", help="stroke length in mm (default: half the target's extent along the vector, three quarters for pull; 20-150)")
    group.add_argument("--speed", type=float, metavar="MM_S", help="effector speed in mm/s (default 250)")
    group.add_argument("--force", type=float, metavar="N", help="effector force limit in newtons (default 50)")
    group.add_argument("--hold", type=float, metavar="S", help="seconds the effector holds before the goal check (default 0.25)")
    group.add_argument("--clearance", type=float, metavar="MM", help="free space a face needs along its normal (default 10)")
    group.add_argument("--fraction", type=float, metavar="F", help="share of a face that must be clear (default 0.5)")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="analogy",
        description="Physics-validated suggestions for robot object manipulation, found by analogy with taught scenes.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log what happens (to stderr)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser("solve", help="suggest where to push, pull or slide a spatula on a target",
                       description="Rank taught examples for the target (top scenes x top rotations) and transfer "
                                   "their points and vectors onto it, in scene units and the scene frame.")
    _scene_options(p)
    p.add_argument("--target", metavar="NAME", help="target object (default: the task file's; else asked)")
    p.add_argument("--kb", metavar="FILE", help="knowledge base (default: the shipped one)")
    p.add_argument("--top-scenes", type=int, default=3, metavar="N", help="source examples to keep (default 3)")
    p.add_argument("--top-rotations", type=int, default=3, metavar="N", help="rotations per example (default 3)")
    p.add_argument("--scorer", default="legacy", metavar="NAME|FILE",
                   help="scoring weights: 'legacy' (Listing A.1) or a TOML file of weights")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    v = p.add_argument_group("physics verification (pybullet, headless)")
    v.add_argument("--verify", action="store_true",
                   help="simulate each operation's candidates in rank order until one exposes the goal faces; "
                        "exit 1 when no operation succeeds")
    v.add_argument("--ops", default="push,pull,spatula", metavar="LIST", help="operations to verify (default all three)")
    v.add_argument("--verify-all", action="store_true", help="simulate every candidate, not only until a success")
    v.add_argument("--render", metavar="DIR", help="write before/after PNGs of every trial into DIR")
    v.add_argument("--save", action="store_true",
                   help="store each operation's first success as a new example confirmed by simulation")
    _action_options(v)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_solve)

    p = sub.add_parser("inspect", help="list a scene's objects with sizes and blocked sides",
                       description="Load a scene, analyse contacts and list every object.")
    _scene_options(p)
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=cmd_inspect)

    p = sub.add_parser("teach", help="teach a target's push / pull / spatula by answering prompts",
                       description="List the objects, pick the target, give a point and a vector (or none) for "
                                   "push, pull and spatula, confirm. Ctrl-C or EOF saves nothing. Without --kb the "
                                   "example is added to the shipped knowledge (knowledge/examples/*.toml).")
    _scene_options(p)
    p.add_argument("--target", metavar="NAME", help="target object (default: the task file's; else asked)")
    p.add_argument("--kb", metavar="FILE", help="knowledge base to save into (created if missing)")
    p.add_argument("--answers", metavar="FILE", help="replay answers from a file, one per line (for scripts)")
    v = p.add_argument_group("physics check (pybullet, headless)")
    v.add_argument("--verify", action="store_true",
                   help="simulate what was taught on its own scene (the task file's goal) and warn before saving if it fails")
    _action_options(v)
    p.set_defaults(func=cmd_teach)

    p = sub.add_parser("kb", help="list, show, remove, import and export knowledge",
                       description="Manage a knowledge base (one SQLite file). Without --kb: the shipped default.")
    kb_sub = p.add_subparsers(dest="kb_command", metavar="ACTION", required=True)
    for name, func, help_text in (
        ("list", cmd_kb_list, "list the examples"),
        ("show", cmd_kb_show, "show one example"),
        ("remove", cmd_kb_remove, "remove examples by id or scene"),
        ("import-legacy", cmd_kb_import_legacy, "import the original tool's SQLite knowledge base"),
        ("import", cmd_kb_import, "import examples from an exported TOML file"),
        ("export", cmd_kb_export, "export all examples as TOML (readable; import reads it back exactly)"),
        ("path", cmd_kb_path, "print the path of the default knowledge base (building it if missing)"),
    ):
        q = kb_sub.add_parser(name, help=help_text, description=help_text[0].upper() + help_text[1:] + ".")
        q.add_argument("--kb", metavar="FILE", help="knowledge base file (default: the shipped one)")
        q.set_defaults(func=cmd_kb, kb_func=func)
        if name == "list":
            q.add_argument("--json", action="store_true", help="print JSON")
        elif name == "show":
            q.add_argument("id", type=int, help="example id (see kb list)")
            q.add_argument("--json", action="store_true", help="print the example as TOML text (the export format)")
        elif name == "remove":
            q.add_argument("--id", type=int, nargs="+", metavar="N", help="example ids")
            q.add_argument("--scene", metavar="NAME", help="every example of this scene")
        elif name == "import-legacy":
            q.add_argument("file", help="the original's .db file (e.g. all_scenes.db)")
            q.add_argument("--scenes", metavar="DIR", help="folder of its .obj scenes, to name the targets")
        elif name == "import":
            q.add_argument("file", help="a TOML file written by kb export")
        elif name == "export":
            q.add_argument("file", nargs="?", help="output file (default: standard output)")

    p = sub.add_parser("eval", help="evaluate a suite of scenes: how often the suggestions work",
                       description="Solve every scene of a suite (scene files, task files, folders of them) and, with "
                                   "--verify, simulate each operation's candidates with fallback; print per scene the "
                                   "outcome and success rates with 95%% Wilson score intervals.")
    p.add_argument("suite", nargs="+", metavar="SUITE", help="scene files, task files or folders of task files")
    k = p.add_mutually_exclusive_group()
    k.add_argument("--leave-one-out", action="store_true",
                   help="solve each scene with the examples of the suite's other scenes (never its own or a copy's)")
    k.add_argument("--single", metavar="SCENE", help="solve every scene with the examples of this one scene only")
    p.add_argument("--kb", metavar="FILE", help="knowledge base the examples come from (default: the shipped one)")
    p.add_argument("--verify", action="store_true", help="simulate the suggestions in pybullet, with fallback")
    p.add_argument("--ops", default="push,pull,spatula", metavar="LIST", help="operations (default all three)")
    p.add_argument("--workers", type=int, default=1, metavar="N", help="worker processes (default 1)")
    p.add_argument("--executor", choices=("local", "dask"), default="local",
                   help="local processes (default) or a Dask cluster (needs the dask extra)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address, for --executor dask")
    p.add_argument("--top-scenes", type=int, default=3, metavar="N", help="source examples to keep (default 3)")
    p.add_argument("--top-rotations", type=int, default=3, metavar="N", help="rotations per example (default 3)")
    p.add_argument("--contact", choices=("exact", "legacy"), default="exact", help="contact analysis (default exact)")
    p.add_argument("--tolerance", type=float, metavar="T", help="contact tolerance in scene units")
    p.add_argument("--scorer", default="legacy", metavar="NAME|FILE", help="scoring weights (default legacy)")
    p.add_argument("--json", metavar="FILE", help="write the results as JSON")
    p.add_argument("--csv", metavar="FILE", help="write one CSV row per scene and operation")
    p.add_argument("--markdown", metavar="FILE", help="write a Markdown report")
    p.add_argument("--plot", metavar="FILE.png", help="write a PNG of the success rates (needs --verify and the plot extra)")
    p.add_argument("--no-timings", action="store_true", help="leave wall times out of the files (identical reruns)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_eval)

    from analogy.generate import FAMILIES

    p = sub.add_parser("generate", help="write random scenes with task files, deterministic for a seed",
                       description="Generate physically plausible scenes of a family (or 'all'), each turned about "
                                   "the up axis by a multiple of 90 degrees, in mm, cm or m; every goal is blocked "
                                   "at the start.")
    p.add_argument("family", choices=FAMILIES + ("all",), help="scene family")
    p.add_argument("out_dir", metavar="OUT_DIR", help="folder to write into (created if missing)")
    p.add_argument("--count", type=int, default=10, metavar="N", help="number of scenes (default 10)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_generate)

    p = sub.add_parser("build", help="write a scene's OBJ/MTL from the description in its task file",
                       description="Build scene meshes from the [build] section of task files.")
    p.add_argument("descriptions", nargs="+", metavar="TOML", help="task files with a [build] section")
    p.set_defaults(func=cmd_build)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING, format="%(levelname)s: %(message)s")
    try:
        return args.func(args)
    except AnalogyError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("\ninterrupted; nothing saved", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
