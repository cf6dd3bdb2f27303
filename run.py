#!/usr/bin/env python3
"""Analogy command line: teach manipulation knowledge, solve new scenes by analogy.

Each subcommand parses its arguments, calls one library function and prints
the result. Exit codes: 0 ok, 1 a failed check, 2 bad usage or input,
130 interrupted. ``pip install`` makes ``analogy`` equal to ``python run.py``.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import logging
import re
import sys
import time

from analogy.errors import AnalogyError, Interrupted, UsageError, closest_choice, cut, one_line, shown_names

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


# ---------------------------------------------------------------- usage errors


class _BadUsage(Exception):
    """A command line argparse refused; main prints it as one ``error:`` line and exits 2."""


_CHOICE = re.compile(r"argument (?P<name>[^:]+): invalid choice: '(?P<value>[^']*)' \(choose from (?P<choices>.*)\)")
_UNRECOGNIZED = re.compile(r"unrecognized arguments: (?P<args>.*)")
_NO_VALUE = re.compile(r"argument (?:[^:/]+/)?(?P<flag>--[\w-]+): expected one argument")


class _Renamed(argparse.Action):
    """An option that was renamed: using it is a usage error saying the new name."""

    def __init__(self, option_strings, dest, new: str, **kwargs):
        self.new = new
        super().__init__(option_strings, dest, nargs="?", **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        parser.error(f"{option_string} is now {self.new}")


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors: ``error: unknown family 'shelf'; did you mean books-shelf?``."""

    def error(self, message: str):
        raise _BadUsage(_usage_line(self, message))

    def parse_args(self, args=None, namespace=None):
        """As argparse's, but an unknown argument is matched against the chosen command's own options
        (``inspect --scorer`` is not answered "did you mean --scorer?")."""
        parsed, extras = self.parse_known_args(args, namespace)
        if extras:
            raise _BadUsage(_usage_line(_chosen(self, parsed), f"unrecognized arguments: {' '.join(extras)}"))
        return parsed


def _chosen(parser: argparse.ArgumentParser, args) -> argparse.ArgumentParser:
    """The (sub)command's parser that ``args`` were parsed by."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction) and getattr(args, action.dest, None) in action.choices:
            return _chosen(action.choices[getattr(args, action.dest)], args)
    return parser


def _usage_line(parser: argparse.ArgumentParser, message: str) -> str:
    match = _CHOICE.fullmatch(message)
    if match:
        name = match["name"].split("/")[-1].lstrip("-")
        name = "command" if name.isupper() else name.replace("_", " ")
        choices = [c.strip().strip("'") for c in match["choices"].split(",")]
        close = closest_choice(match["value"], choices, containing=True)
        hint = f"did you mean {close}?" if close else f"choose from {', '.join(choices)}"
        return f"unknown {name} {match['value']!r}; {hint}"
    match = _UNRECOGNIZED.fullmatch(message)
    if match:
        options = [o for a in _all_actions(parser) for o in a.option_strings]
        words = match["args"].split()
        hints = [f"did you mean {close}?" for w in words if w.startswith("-")
                 for close in [closest_choice(w.split("=")[0], options, cutoff=0.7)] if close]
        return f"unknown argument(s) {' '.join(words)}" + (f"; {' '.join(hints)}" if hints else "") + \
            f" (see {parser.prog} --help)"
    match = _NO_VALUE.fullmatch(message)
    if match:  # argparse takes "-34,50,125.75" for an option
        return (f"{parser.prog}: {message}; a value that starts with '-' is written attached: "
                f"{match['flag']}=-VALUE (see {parser.prog} --help)")
    return f"{parser.prog}: {message} (see {parser.prog} --help)"


def _all_actions(parser: argparse.ArgumentParser):
    """The actions of a parser and of all its subparsers."""
    for action in parser._actions:
        yield action
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield from _all_actions(sub)


# ---------------------------------------------------------------- helpers


def _emit_json(data) -> None:
    from analogy.fileio import json_text, write_stdout

    write_stdout(json_text(data))


def _problem(args):
    """The scene and task of a SCENE argument (an OBJ/... file or its task TOML), from the pipeline."""
    from pipeline import load_problem

    return load_problem(args.scene, task=args.task, unit=args.unit, up=args.up, lenient=args.lenient,
                        expose=getattr(args, "expose", None), expose_mode=getattr(args, "expose_mode", None),
                        static=getattr(args, "static", None))


def _ask_terminal(prompt: str) -> str:
    """One answer from standard input: a terminal through ``input``; anything else (a pipe, a file,
    ``/dev/zero``) one line of at most LIMITS.answers_bytes characters, so the read is bounded.
    EOFError at its end; UsageError when it is closed, not text or a line is too long."""
    from analogy.constants import LIMITS

    if sys.stdin is None:
        raise UsageError("standard input is closed (<&-): answer on a terminal, or give --answers FILE")
    if sys.stdin.isatty():
        return input(prompt)
    print(prompt, end="", flush=True)
    try:
        line = sys.stdin.readline(LIMITS.answers_bytes + 1)
    except UnicodeDecodeError as exc:
        raise UsageError(f"standard input is not text: undecodable byte {exc.object[exc.start]:#04x} "
                         "(UTF-8 expected)") from None
    if not line:
        raise EOFError
    if len(line) > LIMITS.answers_bytes:
        raise UsageError(f"standard input: an answer longer than {LIMITS.answers_bytes} characters "
                         "(LIMITS.answers_bytes); answers are short lines")
    return line.rstrip("\r\n")


def _say(text: str) -> None:
    print(text)


def _with_target(args, problem):
    """The problem with its target: --target, else the task's target, else asked on a terminal
    (the object table, with its contact analysis, only then)."""
    from analogy.teach import ask_until_valid, object_table, pick_object

    if args.target:
        return problem.with_target(args.target)
    if problem.target:
        return problem
    scene = problem.scene
    if sys.stdin is None or not sys.stdin.isatty():
        raise UsageError(f"no target: give --target NAME or a task file with [task] target; objects: "
                         f"{shown_names(scene.names)}")
    print(object_table(scene, problem.contacts(args.contact, args.tolerance), problem.task), file=sys.stderr)
    name = ask_until_valid(_ask_terminal, lambda t: print(t, file=sys.stderr), "Target object (number or name): ",
                           lambda a: pick_object(a, scene), strict=False)
    return problem.with_target(name)


class Progress:
    """A one-line progress bar on stderr (redrawn on a terminal; otherwise one line per item)."""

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
        else:  # a line per item, so a log counts every one
            sys.stderr.write(f"{self.label}: {done}/{total}\n")
        self.last = percent
        sys.stderr.flush()


def _solve_options(args):
    from pipeline import SolveOptions

    return SolveOptions(contact=args.contact, tolerance=args.tolerance, scorer=args.scorer,
                        top_scenes=args.top_scenes, top_rotations=args.top_rotations)


def _action_overrides(args) -> tuple[dict, dict]:
    """(actions, check) overrides from the command line; None values keep the task file's."""
    actions = {"stroke_mm": args.stroke, "speed_mm_s": args.speed, "force_n": args.force, "hold_s": args.hold}
    actions.update(_cup_overrides(args))
    return actions, {"clearance_mm": args.clearance, "fraction": args.fraction}


def _cup_overrides(args) -> dict:
    """The suction cup's overrides (--cups, --vacuum); UsageError on a bad --cups list."""
    import math

    cups = None
    if args.cups is not None:
        try:
            cups = tuple(float(x) for x in args.cups.replace(" ", "").split(","))
        except ValueError:
            raise UsageError(f"--cups must be cup diameters in mm separated by commas (e.g. 20,40), got {args.cups!r}") from None
        if not all(math.isfinite(d) for d in cups):
            raise UsageError(f"--cups must be finite diameters in mm, got {args.cups!r}")
    return {"cup_diameters_mm": cups, "vacuum_kpa": args.vacuum}


# ---------------------------------------------------------------- commands


def cmd_solve(args) -> int:
    from pipeline import solution_text, solution_to_dict, solve

    problem = _problem(args)
    problem = _with_target(args, problem)
    if not args.verify:
        for flag in ("verify_all", "render", "save"):
            if getattr(args, flag):
                raise UsageError(f"--{flag.replace('_', '-')} needs --verify")
    solution = solve(problem, args.kb, _solve_options(args))
    if not args.verify:
        if args.json:
            _emit_json(solution_to_dict(solution))
        else:
            print(solution_text(solution))
        return EXIT_OK
    return _verify_and_report(args, problem, solution)


def _verify_and_report(args, problem, solution) -> int:
    from pipeline import confirmed_example, save_example, solution_text, trials_text, verified_to_dict, verify

    actions, check = _action_overrides(args)
    verified = verify(
        problem, solution, ops=args.ops, verify_all=args.verify_all, actions=actions, check=check,
        render_dir=args.render, progress=Progress("verify", args.json or args.quiet), budget=args.budget,
        adapt=not args.no_adapt,
    )
    if args.json:
        _emit_json(verified_to_dict(verified))
    else:
        print(solution_text(solution))
        print(trials_text(verified))
    if args.save:
        example = confirmed_example(verified)
        if example is None:
            print("nothing to save: no operation succeeded", file=sys.stderr)
        else:
            print(save_example(example, args.kb), file=sys.stderr)
    return EXIT_OK if verified.any_success else EXIT_FAILED


def cmd_inspect(args) -> int:
    from analogy.teach import object_table

    problem = _problem(args)
    if args.target:
        problem = problem.with_target(args.target)
    if args.render:
        from pipeline.pictures import render_scene

        print(f"wrote {one_line(str(render_scene(problem, args.render)))}", file=sys.stderr)
    if args.json:
        _emit_json(problem.inspection(args.contact, args.tolerance))
        return EXIT_OK
    contacts = problem.contacts(args.contact, args.tolerance)
    scene = problem.scene
    print(f"{scene.path} ({scene.unit}, {scene.up}-up, contacts: {contacts.method})")
    print(object_table(scene, contacts, problem.task))
    return EXIT_OK


def cmd_teach(args) -> int:
    from analogy.teach import teach_dialogue
    from pipeline import save_example

    problem = _problem(args)
    contacts = problem.contacts(args.contact, args.tolerance)
    if args.answers:
        ask, strict = _replay(args.answers), True
    else:
        ask, strict = _ask_terminal, False
    check = _physics_check(args, problem) if args.verify else None
    try:
        example = teach_dialogue(
            problem.scene, contacts, ask, _say, target=args.target or problem.target, strict=strict, check=check
        )
    except EOFError:
        where = f"{args.answers}: " if args.answers else ""
        print(f"error: {one_line(where)}the answers ended before the dialogue did; nothing saved", file=sys.stderr)
        return EXIT_USAGE
    if example is None:
        print("not saved")
        return EXIT_OK
    print(save_example(example, args.kb))
    return EXIT_OK


def _physics_check(args, problem):
    """For teach --verify: a check(example) -> op -> None or the failure reason (scene units),
    simulating each taught operation on its own scene."""
    from analogy.formatting import lengths_in_unit
    from analogy.task import require_goal
    from pipeline import check_taught

    require_goal(problem.with_target(args.target).task if args.target else problem.task)
    actions, check_overrides = _action_overrides(args)
    unit = problem.scene.unit

    def check(example) -> dict:
        verified = check_taught(problem.with_target(example.target), example, actions=actions, check=check_overrides)
        failures = {}
        for trial in verified.trials:
            result = trial.result
            reason = lengths_in_unit(result.reason, unit)
            _say(f"physics: {trial.op} {'succeeds' if result.success else 'fails'}: {reason}")
            failures[trial.op] = None if result.success else reason
        return failures

    return check


def _replay(path):
    """An ``ask`` that returns the next non-comment line of an answers file, echoing it;
    ``ask.where()`` is (path, line number) of the answer given last."""
    from analogy.answers import numbered_answers

    answers = iter(numbered_answers(path))
    last = [None]

    def ask(prompt: str) -> str:
        item = next(answers, None)
        if item is None:
            raise EOFError
        last[0], answer = item
        print(f"{prompt}{answer}")
        return answer

    ask.where = lambda: (str(path), last[0])
    return ask


def cmd_view(args) -> int:
    from pipeline import SolveOptions, check_ops

    try:
        from viewer import Session
        from viewer.web import ViewerServer, check_address
    except ImportError as exc:
        raise UsageError(f"the viewer needs viser ({exc.name} is missing): pip install -e '.[view]'") from None
    if args.record is None:
        check_address(args.host, args.port)  # before the scene is loaded and solved
    problem = _problem(args)
    if args.target:
        problem = problem.with_target(args.target)
    actions, check = _action_overrides(args)
    session = Session(problem, knowledge=args.kb, save_kb=args.kb, verify=args.verify, ops=check_ops(args.ops),
                      options=SolveOptions(contact=args.contact, tolerance=args.tolerance), actions=actions, check=check)
    try:
        server = ViewerServer(session, host=args.host, port=args.port, serve=args.record is None)
    except OSError as exc:
        raise UsageError(f"cannot serve on {args.host}:{args.port}: {exc.strerror or exc}") from None
    try:
        if args.record:
            path = server.save_recording(args.record)
            print(f"wrote {path}: a viser recording. To view it without analogy, serve viser's web client "
                  f"(the folder viser/client/build of the viser package) and {path.name} from one folder with any "
                  f"static web server and open /?playbackPath=/{path.name}")
            return EXIT_OK
        print(f"viewer at {server.url} (Ctrl-C stops it)", flush=True)
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            kept = "; ".join(session.saved) if session.saved else "nothing was saved from the page"
            raise Interrupted(f"the viewer stopped; {kept}") from None
    finally:
        server.close()


def cmd_kb(args) -> int:
    return args.kb_func(args)


def cmd_kb_list(args) -> int:
    from pipeline import open_knowledge

    with open_knowledge(args.kb) as kb:
        examples = kb.examples()
        path = kb.path
    from analogy.teach import examples_text, examples_to_list

    if args.json:
        _emit_json(examples_to_list(examples))
    else:
        print(examples_text(examples, path))
    return EXIT_OK


def cmd_kb_show(args) -> int:
    from analogy.examples import example_to_dict
    from analogy.teach import example_summary
    from knowledge.textio import dumps
    from pipeline import open_knowledge

    with open_knowledge(args.kb) as kb:
        example = kb.get(args.id)
    if args.json:
        _emit_json(example_to_dict(example))
        return EXIT_OK
    if args.toml:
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
    from pipeline import open_knowledge

    _writable_kb(args, "remove")
    if not args.id and not args.scene:
        raise UsageError("say what to remove: --id N [N ...] or --scene NAME")
    with open_knowledge(args.kb) as kb:
        removed = kb.remove(ids=args.id or (), scene=args.scene)
    print(f"removed {removed} example(s)")
    return EXIT_OK


def cmd_kb_import_legacy(args) -> int:
    from knowledge.legacy import read_legacy
    from pipeline import open_knowledge

    target = _writable_kb(args, "import-legacy")
    examples = read_legacy(args.file, scenes_dir=args.scenes)  # the whole file read before the knowledge base is made
    with open_knowledge(target, create=True) as kb:
        ids = kb.add_many(examples)
    print(f"imported {len(ids)} example(s) from {args.file}")
    return EXIT_OK


def cmd_kb_import(args) -> int:
    from knowledge.textio import read_file
    from pipeline import open_knowledge

    target = _writable_kb(args, "import")
    examples = read_file(args.file)  # the whole file checked before the knowledge base is opened or made
    with open_knowledge(target, create=True) as kb:
        ids = kb.add_many(examples)
    print(f"imported {len(ids)} example(s) from {args.file}")
    return EXIT_OK


def cmd_kb_export(args) -> int:
    from knowledge.textio import export_file
    from pipeline import open_knowledge

    with open_knowledge(args.kb) as kb:
        export_file(kb, args.file or "-")
    if args.file not in (None, "-"):
        print(f"exported to {args.file}")
    return EXIT_OK


def cmd_kb_path(args) -> int:
    from pipeline import knowledge_path

    print(knowledge_path(None))
    return EXIT_OK


def cmd_generate(args) -> int:
    from analogy.generate import generate

    if args.settle:
        from pipeline.generating import not_at_rest
    paths = generate(args.family, args.count, args.seed, args.out_dir, progress=Progress("generate", args.quiet),
                     turn=args.turn, tilt=args.tilt, cloud=args.as_cloud, masses=args.masses,
                     settle=not_at_rest if args.settle else None)
    print(f"wrote {len(paths)} scene(s) to {args.out_dir}")
    return EXIT_OK


def cmd_eval(args) -> int:
    from evaluation import evaluate
    from evaluation.formats import text_table, to_json, write_reports
    from evaluation.plot import check_plotting

    if args.plot:
        check_plotting(verify=args.verify)  # fail now, not after a long evaluation
    mode = ("leave-one-out" if args.leave_one_out else "single" if args.single
            else "leave-family-out" if args.leave_family_out else "oracle" if args.oracle else "kb")
    evaluation = evaluate(
        args.suite, kb_path=args.kb, mode=mode, single=args.single, verify=args.verify, ops=args.ops,
        workers=args.workers, executor=args.executor, scheduler=args.scheduler,
        progress=Progress("eval", args.quiet or args.json), options=_solve_options(args),
        baselines=args.baseline or (), budget=args.budget, adapt=not args.no_adapt,
        until_feasible=args.until_feasible,
    )
    timings = not args.no_timings
    sys.stdout.write(to_json(evaluation, timings) if args.json else text_table(evaluation, timings))
    write_reports(evaluation, args.json_file, args.csv, args.markdown, args.plot, timings=timings)
    if evaluation.partial:
        print(f"\ninterrupted: {len(evaluation.scenes)} of {evaluation.total} scenes evaluated; "
              "the files written hold those, marked partial", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_OK


def cmd_learn(args) -> int:
    from evaluation.learning import learn, learned_text, learned_to_dict

    report = learn(args.suite, args.kb, ops=args.ops, budget=args.budget, workers=args.workers,
                   options=_solve_options(args), progress=Progress("learn", args.quiet or args.json),
                   start_from=args.start_from, use_start=not args.alone, explore=args.explore)
    if args.json:
        _emit_json(learned_to_dict(report, args.kb))
    else:
        print(learned_text(report, args.kb))
    return EXIT_OK


def cmd_fit_weights(args) -> int:
    from evaluation.fitting import fit_comment, fit_text, fit_weights, weights_toml
    from pipeline import check_ops, open_knowledge

    with open_knowledge(args.kb) as kb:
        examples = kb.examples()
    fit = fit_weights(args.suite, examples, check_ops(args.ops), samples=args.samples, seed=args.seed,
                      folds=args.folds, progress=Progress("fit", args.quiet or args.json))
    comment = fit_comment(fit, args.suite, args.kb, args.ops, args.seed)
    text = weights_toml(fit.weights, comment)
    if args.out:
        from analogy.fileio import write_text_atomic

        write_text_atomic(args.out, text)
    if args.json:
        _emit_json(fit.to_dict())
    else:
        print(fit_text(fit, comment, args.out))
    return EXIT_OK


def cmd_build(args) -> int:
    from analogy.builder import build_scene

    for description in args.descriptions:
        print(build_scene(description))
    return EXIT_OK


def _render_folder(text: str) -> str:
    """An ``inspect --render`` value: a folder; the old FILE.png spelling is refused saying so."""
    from pathlib import Path

    if text.lower().endswith(".png") and not Path(text).is_dir():
        raise argparse.ArgumentTypeError(f"--render takes a folder now, as for solve and simulate: --render DIR writes "
                                         f"DIR/<scene>.png (got {cut(text)!r})")
    return text


def _triple(text: str, flag: str):
    """(3,) floats from "x,y,z" given to ``flag``; UsageError otherwise (finite numbers only)."""
    import math

    shown = str(text)[:80]
    parts = [t.strip() for t in str(text).split(",")]
    try:
        values = [float(t) for t in parts]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise UsageError(f"{flag} must be three finite numbers x,y,z, got {shown!r}")
    return values


def cmd_simulate(args) -> int:
    from pipeline import simulate, simulation_text, simulation_to_dict

    point, vector = _triple(args.point, "--point"), _triple(args.vector, "--vector")
    problem = _problem(args)
    if problem.target is None:
        raise UsageError("simulate needs a target: name it in the task file ([task] target)")
    actions, check = _action_overrides(args)
    result = simulate(problem, args.op, point, vector, actions=actions, check=check, render_dir=args.render)
    if args.json:
        _emit_json(simulation_to_dict(problem, result))
    else:
        print(simulation_text(problem, result))
    return EXIT_OK if result.success else EXIT_FAILED


def _simulate_parser(sub) -> None:
    p = sub.add_parser("simulate", help="perform one push, pull or spatula you give, in physics",
                       description="Perform one action (scene units and frame) with the physics of solve --verify "
                                   "and print the verdict: exit 0 when the goal is reached and nothing fell, 1 when "
                                   "not, 2 for bad input.")
    _scene_options(p, contact=False)
    p.add_argument("--op", required=True, choices=("push", "pull", "spatula"), help="the action")
    p.add_argument("--point", required=True, metavar="X,Y,Z", help="where the effector acts (scene units)")
    p.add_argument("--vector", required=True, metavar="X,Y,Z", help="direction of the motion (scene frame)")
    p.add_argument("--json", action="store_true", help="print the trial as one JSON object")
    p.add_argument("--render", metavar="DIR", help="write before/after PNGs into DIR")
    _goal_options(p)
    _action_options(p)
    p.set_defaults(func=cmd_simulate, writes={"render": "folder"})


# ---------------------------------------------------------------- outputs

#: What the kb actions write: argument dest -> kind (see _check_outputs).
_KB_WRITES = {"export": {"file": "file"}, "import": {"kb": "knowledge-file"}, "import-legacy": {"kb": "knowledge-file"}}


def _check_outputs(args) -> None:
    """Refuse now, before any work, every output the command could not write: a folder given as a file,
    a missing or read-only folder, ``/dev/full``, a text file given as the knowledge base. What each
    command writes is declared beside its parser (``set_defaults(writes={dest: kind})``): "file",
    "folder", "knowledge" (a knowledge base; none: the shipped examples), "knowledge-file" (only when
    one is named) and "saved-knowledge" (only with --save)."""
    from analogy.fileio import check_output_file, check_output_folder
    from pipeline import check_writable_knowledge

    for dest, kind in getattr(args, "writes", {}).items():
        value = getattr(args, dest, None)
        if kind == "knowledge" or (kind == "saved-knowledge" and args.save):
            check_writable_knowledge(value)
        elif value is None or value == "-":
            continue
        elif kind == "knowledge-file":
            check_writable_knowledge(value)
        elif kind == "file":
            check_output_file(value)
        elif kind == "folder":
            check_output_folder(value)


# ---------------------------------------------------------------- parser


def _scene_options(p, contact=True):
    p.add_argument("scene", help="scene file (OBJ, STL, PLY, GLB/glTF, OFF) or its task file (.toml)")
    p.add_argument("--task", metavar="FILE", help="task file (default: the .toml beside the scene)")
    p.add_argument("--unit", choices=("mm", "cm", "m"), help="scene unit (default: from the task file, else mm)")
    p.add_argument("--up", choices=("y", "z"), help="up axis (default: from the task file, else y)")
    p.add_argument("--lenient", action="store_true",
                   help="an unknown key in the task file's [scene] / [task] is a warning, not an error")
    if contact:
        _contact_options(p)


def _contact_options(p) -> None:
    """How contacts are found (every command that analyses a scene)."""
    from analogy.constants import DEFAULTS, TOL

    p.add_argument("--contact", choices=("exact", "legacy"), default=DEFAULTS.contact,
                   help=f"contact analysis: exact (real meshes) or legacy (the original's centroid rule); "
                        f"default {DEFAULTS.contact}")
    p.add_argument("--tolerance", type=float, metavar="T",
                   help=f"contact tolerance in scene units (default: {TOL.contact_mm:g} mm in the scene's unit)")


def _matching_options(p) -> None:
    """How targets are matched against the knowledge (solve and eval)."""
    from analogy.constants import DEFAULTS

    p.add_argument("--top-scenes", type=int, default=DEFAULTS.top_scenes, metavar="N",
                   help=f"source examples to keep (default {DEFAULTS.top_scenes})")
    p.add_argument("--top-rotations", type=int, default=DEFAULTS.top_rotations, metavar="N",
                   help=f"rotations per example (default {DEFAULTS.top_rotations})")
    p.add_argument("--scorer", default=DEFAULTS.scorer, metavar="NAME|FILE",
                   help=f"scoring weights: 'legacy' (Listing A.1) or a TOML file of weights (default {DEFAULTS.scorer})")


def _action_options(group) -> None:
    """Overrides of the task file's [actions] / [check] values; the defaults printed are sim.params'."""
    from sim.params import ActionParams, CheckParams

    a, c = ActionParams(), CheckParams()
    group.add_argument("--stroke", type=float, metavar="MM",
                       help=f"stroke length in mm (default: where the goal's travel is known, a pull's is that travel "
                            f"plus {a.goal_margin_mm:g} mm and a push's at least that; else {a.stroke_fraction:g} of the "
                            f"target's extent along the vector, {a.pull_stroke_fraction:g} for pull; "
                            f"{a.stroke_min_mm:g}-{a.stroke_max_mm:g})")
    group.add_argument("--speed", type=float, metavar="MM_S", help=f"effector speed in mm/s (default {a.speed_mm_s:g})")
    group.add_argument("--force", type=float, metavar="N", help=f"effector force limit in newtons (default {a.force_n:g})")
    group.add_argument("--hold", type=float, metavar="S",
                       help=f"seconds the effector holds before the goal check (default {a.hold_s:g})")
    group.add_argument("--cups", metavar="MM,MM", help="suction cup diameters in mm, the largest that fits is used "
                       f"(default {','.join(f'{d:g}' for d in a.cup_diameters_mm)})")
    group.add_argument("--vacuum", type=float, metavar="KPA",
                       help=f"vacuum under the suction cup in kPa (default {a.vacuum_kpa:g})")
    group.add_argument("--clearance", type=float, metavar="MM",
                       help=f"free space a face needs along its normal (default {c.clearance_mm:g})")
    group.add_argument("--fraction", type=float, metavar="F",
                       help=f"share of a face that must be clear (default {c.fraction:g})")


def _goal_options(group) -> None:
    """The faces to free and the furniture, overriding the task file's (a mesh without one has neither)."""
    from analogy.frames import FACES
    from analogy.task import EXPOSE_MODES

    group.add_argument("--expose", metavar="FACES",
                       help=f"faces of the target to free, comma-separated ({','.join(FACES)}); overrides the task "
                            "file's [task] expose; a scene without a task file needs it to simulate")
    group.add_argument("--expose-mode", choices=EXPOSE_MODES,
                       help="all: every face to expose must be free; any: one is enough (default: the task "
                            "file's [task] expose_mode, else any)")
    group.add_argument("--static", metavar="NAMES",
                       help="furniture that does not move (shelf, floor, walls), comma-separated object names; "
                            "overrides the task file's [scene] static (without it every object falls)")


def _ops_option(p, what: str) -> None:
    from analogy.constants import DEFAULTS

    p.add_argument("--ops", default=",".join(DEFAULTS.ops), metavar="LIST",
                   help=f"operations to {what} (default {','.join(DEFAULTS.ops)})")


def _rotation_glossary() -> str:
    from analogy.rotations import glossary

    return "rotation names (quarter turns about x and y, last letter first; canonical frame, y-up):\n  " + \
        "\n  ".join(glossary())


#: The rates of ``eval``, named for what they are (its --help epilog; docs/evaluation.md says the same).
_EVAL_RATES = """\
the rates (JSON keys in brackets):
  first action [first_action]   the one action the engine recommends without simulating:
                                the first operation, in pull, push, spatula order (of --ops),
                                that the best-scored candidate (rank 1) suggests, statics does
                                not rule out and a test without simulation does not predict
                                to fail for every candidate (if each is, the first with a
                                candidate the trial would not refuse, else the first of them),
                                with its first candidate in trial order. No simulated outcome
                                chooses it.
  first try [top1]              per operation: its first trial reached the goal (rank order,
                                those predicted to fail after the rest, those the trial would
                                refuse last: not always rank 1)
  with fallback [with_fallback] per operation: some trial within --budget reached it
  any operation [any]           some operation's first try (with fallback: some trial)
  all pairs [overall]           every (scene, operation) pair counted once
  oracle-feasible               over the scenes where the dense search (--baseline search,
                                or --oracle) reached the goal, never seeing the analogy
"""


def build_parser() -> argparse.ArgumentParser:
    from analogy.constants import DEFAULTS, TOL
    from evaluation.baselines import SEARCH_TRIALS

    parser = Parser(
        prog="analogy",
        description="Physics-validated suggestions for robot object manipulation, found by analogy with taught scenes.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log what happens (to stderr)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser("solve", help="suggest where to push, pull or slide a spatula on a target",
                       description="Rank taught examples for the target (top scenes x top rotations) and transfer "
                                   "their points and vectors onto it, in scene units and the scene frame.",
                       epilog=_rotation_glossary(), formatter_class=argparse.RawDescriptionHelpFormatter)
    _scene_options(p)
    p.add_argument("--target", metavar="NAME", help="target object (default: the task file's; else asked)")
    p.add_argument("--kb", metavar="FILE", help="knowledge base (default: the shipped one)")
    _matching_options(p)
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    v = p.add_argument_group("physics verification (pybullet, headless)")
    v.add_argument("--verify", action="store_true",
                   help="simulate each operation's candidates in rank order until one exposes the goal faces "
                        "(a push or pull whose target would meet something before its goal, moved along it, "
                        "or would be carried off what carries it, or a pull whose cup could not carry the "
                        "target's weight, acceleration and contact friction, goes after the rest, and a "
                        "suggestion the trial would refuse, its effector unable to get to the point, last); "
                        "exit 1 when no operation succeeds")
    _ops_option(v, "verify")
    _goal_options(v)
    v.add_argument("--verify-all", action="store_true", help="simulate every candidate, not only until a success")
    v.add_argument("--budget", type=int, default=DEFAULTS.budget, metavar="N",
                   help="most trials per operation: the candidates in rank order, then adaptations of the failed "
                        f"ones (point moved, vector tilted, stroke changed); a suggestion already simulated is not "
                        f"simulated again and costs none (default {DEFAULTS.budget})")
    v.add_argument("--no-adapt", action="store_true", help="try the candidates as transferred only, no adaptation")
    v.add_argument("--render", metavar="DIR", help="write before/after PNGs of every trial into DIR")
    v.add_argument("--save", action="store_true",
                   help="store each operation's first success as a new example confirmed by simulation")
    _action_options(v)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_solve, writes={"render": "folder", "kb": "saved-knowledge"})

    p = sub.add_parser("inspect", help="list a scene's objects with sizes and blocked sides",
                       description="Load a scene, analyse contacts and list every object.")
    _scene_options(p)
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--render", metavar="DIR", type=_render_folder,
                   help="also draw the scene into DIR/<scene>.png: objects named, the target's faces named, "
                        "the up axis (a folder, as for solve and simulate)")
    p.add_argument("--target", metavar="NAME", help="the object whose faces are named (default: the task file's)")
    p.set_defaults(func=cmd_inspect, writes={"render": "folder"})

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
    _goal_options(v)
    _action_options(v)
    p.set_defaults(func=cmd_teach, writes={"kb": "knowledge"})

    p = sub.add_parser("view", help="an interactive 3D view in the browser: candidates, trials, teaching",
                       description="Serve a 3D view of the scene (viser; pip install -e '.[view]'): the target "
                                   "highlighted, the ranked candidates as arrows per operation, with --verify every "
                                   "trial replayable with its verdict. Click an object to make it the target; teach "
                                   "from the page (point, operation, vector, simulate, save). Listens on "
                                   "127.0.0.1 only, unless --host says otherwise.")
    _scene_options(p)
    p.add_argument("--target", metavar="NAME", help="target object (default: the task file's; else click one)")
    p.add_argument("--kb", metavar="FILE", help="knowledge base to solve with and save taught examples into "
                                                "(default: the shipped one)")
    p.add_argument("--verify", action="store_true", help="simulate the candidates (with fallback) and record the trials")
    _ops_option(p, "verify")
    _goal_options(p)
    p.add_argument("--port", type=int, default=8080, metavar="N",
                   help="port to serve on, 0-65535 (default 8080; 0: any free one)")
    p.add_argument("--host", default="127.0.0.1", metavar="H",
                   help="interface to listen on (default 127.0.0.1: this machine only)")
    p.add_argument("--record", metavar="FILE.viser",
                   help="write a recording (the scene and every trial played) that viser's web client opens "
                        "without a running server, then exit; no server is started")
    p.add_argument("--save", action=_Renamed, new="--record FILE.viser", help=argparse.SUPPRESS)
    _action_options(p.add_argument_group("physics (as for solve --verify)"))
    p.set_defaults(func=cmd_view, writes={"record": "file"})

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
        q.set_defaults(func=cmd_kb, kb_func=func, writes=_KB_WRITES.get(name, {}))
        if name == "list":
            q.add_argument("--json", action="store_true", help="print JSON")
        elif name == "show":
            q.add_argument("id", type=int, help="example id (see kb list)")
            q.add_argument("--json", action="store_true", help="print the example as JSON")
            q.add_argument("--toml", action="store_true", help="print the example as TOML text (the export format)")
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
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="Solve every scene of a suite (scene files, task files, folders of them) and,\n"
                                   "with --verify, simulate each operation's candidates with fallback; print per\n"
                                   "scene the outcome and its time, then success rates with 95% Wilson score\n"
                                   "intervals, the baselines in columns beside the analogy, and a legend.",
                       epilog=_EVAL_RATES)
    p.add_argument("suite", nargs="+", metavar="SUITE", help="scene files, task files or folders of task files")
    k = p.add_mutually_exclusive_group()
    k.add_argument("--leave-one-out", action="store_true",
                   help="solve each scene with the examples of the suite's other scenes, never its own, a copy's "
                        "or a near-copy's (the same target box within "
                        f"{100 * TOL.near_copy_relative:g} %% under one of the 24 rotations, in the same contacts)")
    k.add_argument("--single", metavar="SCENE", help="solve every scene with the examples of this one scene only")
    k.add_argument("--leave-family-out", action="store_true",
                   help="solve each generated scene without the examples learned on its own family (taught ones "
                        "stay; near-copies go): transfer across kinds of scene")
    k.add_argument("--oracle", action="store_true",
                   help="no knowledge: run only the dense search on every scene (the feasibility oracle, up to "
                        f"{SEARCH_TRIALS} trials per operation, stopping at the first success); implies --verify. "
                        "Its --json-file is what benchmarks/feasible_table.py --oracle reads")
    p.add_argument("--until-feasible", action="store_true",
                   help="with --oracle: stop each scene's search at the first operation that reaches the goal "
                        "(pull, push, spatula order): which scenes are feasible, at a fraction of the cost; the "
                        "operations after it stay untried, so per-operation 'possible' is a lower bound")
    p.add_argument("--kb", metavar="FILE", help="knowledge base the examples come from (default: the shipped one)")
    p.add_argument("--verify", action="store_true", help="simulate the suggestions in pybullet, with fallback")
    _ops_option(p, "evaluate")
    p.add_argument("--baseline", metavar="LIST",
                   help="run no-knowledge baselines beside the analogy, on the same scenes in the same run: "
                        "fixed (a two-line rule), random (--budget random actions per operation), search (a dense "
                        "sweep of a few hundred actions: can the operation work at all?); e.g. fixed,random,search")
    p.add_argument("--budget", type=int, default=DEFAULTS.budget, metavar="N",
                   help="most trials per operation for the analogy (its distinct candidates, then adaptations of the "
                        f"failed ones), and the random baseline's samples (default {DEFAULTS.budget})")
    p.add_argument("--no-adapt", action="store_true", help="try the candidates as transferred only, no adaptation")
    p.add_argument("--workers", type=int, default=1, metavar="N", help="worker processes (default 1)")
    p.add_argument("--executor", choices=("local", "dask"), default="local",
                   help="local processes (default) or a Dask cluster (needs the dask extra)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address, for --executor dask")
    _matching_options(p)
    _contact_options(p)
    p.add_argument("--json", action="store_true", help="print the results as JSON instead of the table")
    p.add_argument("--json-file", metavar="FILE", help="write the results as JSON into FILE")
    p.add_argument("--csv", metavar="FILE", help="write one CSV row per scene and operation")
    p.add_argument("--markdown", metavar="FILE", help="write a Markdown report")
    p.add_argument("--plot", metavar="FILE.png", help="write a PNG of the success rates (needs --verify and the plot extra)")
    p.add_argument("--no-timings", action="store_true",
                   help="leave wall times out of the table and the files (identical reruns)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_eval, writes=dict.fromkeys(("json_file", "csv", "markdown", "plot"), "file"))

    _simulate_parser(sub)

    from analogy.generate import FAMILIES

    p = sub.add_parser("generate", help="write random scenes with task files, deterministic for a seed",
                       description="Generate physically plausible scenes of a family (or 'all'), each turned about "
                                   "the up axis by a multiple of 90 degrees (or any angle, --turn any), in mm, cm "
                                   "or m; every goal is blocked at the start. kiva-books, kiva-stack and jenga are "
                                   "made of pybullet_data's Kiva pod, table and Jenga blocks, referenced by path "
                                   "(m, z-up, never turned or tilted).")
    p.add_argument("family", choices=FAMILIES + ("all",), help="scene family")
    p.add_argument("out_dir", metavar="OUT_DIR", help="folder to write into (created if missing)")
    p.add_argument("--count", type=int, default=10, metavar="N", help="number of scenes (default 10)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")
    p.add_argument("--turn", choices=("quarter", "any"), default="quarter",
                   help="turn each scene about up by a multiple of 90 degrees (quarter, the default: seeds give "
                        "the scenes they always gave) or by any angle (the same layouts, turned; no [build])")
    p.add_argument("--tilt", action="store_true",
                   help="lean one book or bread slice on its neighbour or a wall (5-20 degrees) where one fits "
                        "and stays at rest (no [build])")
    p.add_argument("--as-cloud", action="store_true",
                   help="also write each scene as one labelled point cloud <name>.ply (binary PLY, a per-point "
                        "int 'label' and 'obj_info label K NAME' lines; see analogy.generate.cloud)")
    p.add_argument("--masses", choices=("real", "solid600"), default="real",
                   help="real (the default): write each loose object's mass, what such a thing weighs (books, "
                        "cardboard boxes, frozen pizzas, cans, bread; analogy.generate.masses), into "
                        "[physics.objects]; solid600: no masses, every object solid 600 kg/m^3 (the scenes a seed "
                        "gave before, byte for byte; jenga's blocks weigh what jenga.urdf says either way)")
    p.add_argument("--settle", action="store_true",
                   help="build and settle each scene in pybullet, as a trial would, and draw it again while it "
                        "does not come to rest (about 1 generated scene in 100; [meta] settle_redraws says how "
                        "often); slower: a world per scene, 0.2-2 s each")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_generate, writes={"out_dir": "folder"})

    p = sub.add_parser("learn", help="learn knowledge from simulation: solve, verify and adapt every scene of a suite",
                       description="Solve every scene of a suite with the knowledge base as it was when the run "
                                   "started, verify and adapt the suggestions in physics, and store each scene's "
                                   "verified operations as one new example (origin simulated, with the generated "
                                   "scene's family and seed and the stroke that worked). Near-duplicates are left "
                                   "out; each scene is committed on its own, so Ctrl-C keeps what was done and a "
                                   "second run skips the scenes already learned.")
    p.add_argument("suite", nargs="+", metavar="SUITE", help="scene files, task files or folders of them")
    p.add_argument("--kb", metavar="FILE", required=True, help="knowledge base to learn into (created if missing)")
    p.add_argument("--from", dest="start_from", metavar="FILE",
                   help="knowledge to solve with besides --kb's own (default: the shipped one)")
    p.add_argument("--alone", action="store_true", help="solve with --kb's own examples only")
    _ops_option(p, "learn")
    p.add_argument("--budget", type=int, default=DEFAULTS.budget, metavar="N",
                   help=f"most trials per operation (default {DEFAULTS.budget})")
    p.add_argument("--explore", action="store_true",
                   help="where the analogy and its adaptations fail on an operation, try the search sweep "
                        f"(up to {SEARCH_TRIALS} trials) and learn its first success: for training scenes, slow")
    p.add_argument("--workers", type=int, default=1, metavar="N", help="worker processes (default 1)")
    _matching_options(p)
    _contact_options(p)
    p.add_argument("--json", action="store_true", help="print what each scene gave as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_learn, writes={"kb": "knowledge-file"})

    p = sub.add_parser("fit-weights", help="fit the scorer's weights to physics outcomes on training scenes",
                       description="Simulate, per training scene, the top-1 pair of every candidate weight vector "
                                   "(the legacy weights and seeded perturbations), pick the vector with the most "
                                   "top-1 successes, report k-fold cross-validated top-1 beside the legacy weights, "
                                   "and write a weights file for --scorer. Use training scenes only: a figure "
                                   "measured on them is a training figure.")
    p.add_argument("suite", nargs="+", metavar="SUITE", help="training scene files, task files or folders of them")
    p.add_argument("--kb", metavar="FILE", help="knowledge base (default: the shipped one); a scene's own examples "
                                                "and near-copies of its target are never used for it")
    p.add_argument("--out", metavar="WEIGHTS.toml", help="write the fitted weights here")
    _ops_option(p, "count")
    p.add_argument("--samples", type=int, default=64, metavar="N", help="perturbed weight vectors tried (default 64)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the perturbations (default 0)")
    p.add_argument("--folds", type=int, default=5, metavar="K", help="cross-validation folds (default 5)")
    p.add_argument("--json", action="store_true", help="print the fit as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_fit_weights, writes={"out": "file"})

    p = sub.add_parser("build", help="write a scene's OBJ/MTL from the description in its task file",
                       description="Build scene meshes from the [build] section of task files.")
    p.add_argument("descriptions", nargs="+", metavar="TOML", help="task files with a [build] section")
    p.set_defaults(func=cmd_build)
    return parser


def main(argv=None) -> int:
    if sys.stdout is None or sys.stderr is None:  # started with >&- or 2>&-
        return _closed_stream()
    _escape_unencodable()
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except _BadUsage as exc:
        print(f"error: {one_line(cut(str(exc), 300))}", file=sys.stderr)
        return EXIT_USAGE
    handler = logging.StreamHandler()
    handler.setFormatter(_OneLineFormatter("%(levelname)s: %(message)s"))
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING, handlers=[handler])
    try:
        with _sigterm_interrupts():
            _check_outputs(args)  # every output path, before any work
            code = args.func(args)
        sys.stdout.flush()  # a full disk or a closed pipe shows here, not as Python's "Exception ignored"
        return code
    except AnalogyError as exc:
        print(f"error: {one_line(str(exc))}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt as exc:
        kept = getattr(exc, "kept", None)
        print(f"\ninterrupted; {one_line(kept)}" if kept else "\ninterrupted; nothing saved", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        _quiet_stdout()
        return EXIT_OK
    except OSError as exc:
        if exc.errno not in (errno.ENOSPC, errno.EIO, errno.EDQUOT):
            raise
        _quiet_stdout()
        print(f"error: cannot write the output: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_USAGE


def _closed_stream() -> int:
    """Exit 2 at once when standard output or error is closed: what the command prints would be lost, and
    the next file opened would take its place. The error says so on whichever stream is open."""
    if sys.stderr is not None:
        print("error: standard output is closed (>&-); send it to /dev/null to discard it", file=sys.stderr)
    return EXIT_USAGE


def _escape_unencodable() -> None:
    """Print what the output's encoding cannot hold as escapes (``\\xe9``) instead of failing, e.g. a
    non-ASCII object name under PYTHONIOENCODING=ascii (JSON is ASCII anyway)."""
    for stream in (sys.stdout, sys.stderr):
        if getattr(stream, "errors", None) == "strict" and hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="backslashreplace")


class _OneLineFormatter(logging.Formatter):
    """Log lines with control characters escaped: a name with a newline cannot forge an ``error:`` line."""

    def format(self, record) -> str:
        return one_line(super().format(record))


@contextlib.contextmanager
def _sigterm_interrupts():
    """SIGTERM inside the block acts as Ctrl-C (KeyboardInterrupt), so what Ctrl-C keeps is kept: an
    evaluation's partial results, the scenes learned or generated so far. Main thread only."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _quiet_stdout() -> None:
    """Point standard output at /dev/null, so the interpreter's final flush cannot fail again."""
    import os

    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError):
        pass


if __name__ == "__main__":
    sys.exit(main())
