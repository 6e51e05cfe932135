"""The `rmc` command line. `main(argv)` runs in-process and returns the exit code.

Exit codes: 0 success, 1 user error (diagnostics printed), 2 internal error (an rmc bug).
rich enters here (and in report rendering) only.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Callable, Sequence

from .. import __version__
from .diagnostics import Diagnostic, DiagnosticError, internal_error_text

EXIT_OK, EXIT_USER, EXIT_INTERNAL = 0, 1, 2


class _UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors as a diagnostic-style message and exit code 1."""

    def error(self, message: str):  # noqa: D102 - argparse hook
        raise _UsageError(f"{self.prog}: {message}\n  = help: run `{self.prog} --help` for usage")


def _console(stream=None):
    from rich.console import Console

    stream = stream or sys.stdout
    return Console(file=stream, highlight=False, soft_wrap=False,
                   width=None if stream.isatty() else 100, no_color=not stream.isatty())


MAX_ERRORS_SHOWN = 20


def _print_diagnostics(diagnostics: Sequence[Diagnostic]) -> None:
    """Print diagnostics to standard error; after `MAX_ERRORS_SHOWN` errors, only how many more."""
    from rich.text import Text

    console = _console(sys.stderr)
    shown = 0
    for i, d in enumerate(diagnostics):
        if shown == MAX_ERRORS_SHOWN:
            more = sum(e.is_error for e in diagnostics[i:])
            if more:
                console.print(f"... and {more} more error{'s' if more != 1 else ''}\n", soft_wrap=True,
                              markup=False)
                return
        shown += d.is_error
        style = {"error": "bold red", "warning": "bold yellow"}.get(d.severity, "bold")
        text = d.render()
        head, _, rest = text.partition("\n")
        console.print(Text(head, style=style) + (Text("\n" + rest) if rest else Text()), soft_wrap=True)
        console.print()


# ------------------------------------------------------------------------------------ commands

def _pipeline(path: Path, args):
    """The compile pipeline of a mission with the options of the command's flags, its front end run
    (warnings printed), and the stage cache of `--cache` (unless `--no-cache`)."""
    from .pipeline import Options, Pipeline

    baseline = getattr(args, "baseline", None)
    obstacles = getattr(args, "obstacles", None)
    if obstacles is not None and baseline is None:
        raise _UsageError("--obstacles models dynamic obstacles explicitly, which only the separation "
                          "baseline does\n  = help: add `--baseline separation`")
    if obstacles is not None and obstacles < 0:
        raise _UsageError(f"--obstacles takes a count of dynamic obstacles, not {obstacles}")
    if baseline is not None and args.no_deadlock_resolution:
        raise _UsageError("--baseline separation already runs without deadlock resolution; drop "
                          "--no-deadlock-resolution")
    wait = getattr(args, "dead_end_wait", False)
    detour = getattr(args, "detour", False)
    for flag, on in (("--dead-end-wait", wait), ("--detour", detour)):
        if on and (baseline is not None or args.no_deadlock_resolution):
            raise _UsageError(f"{flag} changes how blocked robots react, which needs deadlock resolution; "
                              "drop " + ("--baseline" if baseline is not None else "--no-deadlock-resolution")
                              + f" or {flag}")
    options = Options(deadlock_resolution=not args.no_deadlock_resolution, baseline=baseline,
                      baseline_obstacles=obstacles or 0, dead_end_wait=wait, detour=detour,
                      robotics_init=getattr(args, "robotics_init", False),
                      max_iterations=getattr(args, "max_iterations", None) or Options.max_iterations,
                      weaken=not getattr(args, "no_weaken", False), max_states=_max_states(args),
                      check=not getattr(args, "no_check", False),
                      allow=tuple(getattr(args, "allow_path", None) or ()))
    pipeline = Pipeline(path, options, cache=_cache(args))
    _print_diagnostics(pipeline.front.warnings)
    return pipeline


def _cache(args):
    """The stage cache of `--cache DIR` (default: the user's cache folder), None with `--no-cache`."""
    if getattr(args, "no_cache", True):
        return None
    from .cache import Cache

    return Cache(getattr(args, "cache", None), warn=lambda message: print(f"warning: {message}", file=sys.stderr))


def _allowed(args):
    """The folders `--allow-path` opens to `use map` and `mesh` beyond the files' own folders."""
    from .frontend.sources import Folders

    return Folders.of(getattr(args, "allow_path", None) or ())


def _write_output(target: str | Path, text: str, what: str) -> None:
    """Write a file the user asked for; a diagnostic (not a traceback) when that is impossible."""
    try:
        Path(target).write_text(text, encoding="utf-8")
    except OSError as exc:
        raise DiagnosticError(_output_error(target, what, exc)) from None


def _output_error(target: str | Path, what: str, exc: OSError) -> Diagnostic:
    return Diagnostic.error("E0508", f"cannot write the {what} `{target}`: {exc.strerror or exc}",
                            help="name a file in a folder that exists and that you may write to")


def _check_output_folder(out: Path) -> None:
    """Refuse an output folder that cannot hold a package before any long work starts."""
    if out.is_symlink() or (out.exists() and not out.is_dir()):
        raise DiagnosticError(Diagnostic.error(
            "E0508", f"the output folder `{out}` is {'a symbolic link' if out.is_symlink() else 'not a folder'}",
            help="give -o a folder (it is created when missing)"))
    existing = out
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir() or not os.access(existing, os.W_OK | os.X_OK):
        raise DiagnosticError(Diagnostic.error(
            "E0508", f"cannot create the output folder `{out}`: `{existing}` is not a folder you may write to",
            help="give -o a folder you may write to"))


def _progress(args):
    """A progress callback for long work: a spinner on an interactive standard error, else silent."""
    if args.json or not sys.stderr.isatty():
        return None, None
    console = _console(sys.stderr)
    status = console.status("synthesizing")
    status.start()
    return status, (lambda message: status.update(message))


def _revise(pipeline, args, *, strategy: bool = False):
    """Algorithm 1 on a mission (`Pipeline.revision`), with a spinner; the revision and the check
    fields. With `strategy`, the revision's last solve extracts the strategy (`revision.synthesis.strategy`,
    checked unless `--no-check`; its fields are in the check fields). A revision reused from the cache
    is said on standard error."""
    from .revision.explain import forbidden_fields, sentence
    from .revision.revise import RevisionInterrupted

    status, progress = _progress(args)
    pipeline.progress = None if progress is None else (lambda _stage, message: progress(message))
    try:
        revision = pipeline.revision(strategy=strategy)
        checks = pipeline.checks(revision)
    except RevisionInterrupted as stop:
        if status is not None:
            status.stop()
            status = None
        print(f"{stop}; {len(stop.assumptions)} assumption(s) mined so far (not pruned):", file=sys.stderr)
        for a in stop.assumptions:
            print(f"  {sentence(a)}", file=sys.stderr)
        raise KeyboardInterrupt from None
    finally:
        if status is not None:
            status.stop()
    if "revise" in pipeline.reused and not args.json:
        print(f"note: reused the revision kept in the cache `{pipeline.cache.folder}` (--no-cache revises "
              "again)", file=sys.stderr)
    result = revision.synthesis
    fields = {"realizable": revision.realizable, "realizable_before_revision": revision.realizable_before,
              "revisions": len(revision.assumptions), "iterations": revision.iterations,
              "seconds": round(result.seconds, 6), "bdd_nodes_peak": result.bdd_nodes_peak,
              "revision_seconds": round(revision.seconds, 6), "revision_reused": "revise" in pipeline.reused,
              **forbidden_fields(revision)}
    if revision.problem is not None:
        fields["problem"] = revision.problem.render()
    fields.update(checks)
    return revision, fields


def _emit(summary: dict, args, render: Callable) -> int:
    """Print a summary as JSON (`--json`) or as rich tables."""
    if args.json:
        print(json.dumps(summary, indent=2, sort_keys=True))
    else:
        render(_console(), summary)
    return EXIT_OK


def _cmd_check(args) -> int:
    from . import report

    path = Path(args.file)
    if path.suffix == ".rmap":
        return _check_map(path, args)
    pipeline = _pipeline(path, args)
    compiled = pipeline.front
    summary = _summary(compiled)
    if compiled.spec.motion.deadlock_inputs and not args.no_revision:
        revision, fields = _revise(pipeline, args)
        summary.update(fields)
        from .revision.explain import sentence

        summary["revision_sentences"] = [sentence(a) for a in revision.assumptions]
    else:
        fields = _synthesize(compiled.spec, args, strategy=False, counterstrategy=False)[1]
        summary.update(fields, realizable_before_revision=fields["realizable"], revisions=0, iterations=0)
    return _emit(summary, args, report.render_check)


def _cmd_explain(args) -> int:
    from . import report
    from .revision.explain import revision_summary

    path = Path(args.file)
    if args.figure and Path(args.figure).suffix not in (".png", ".svg"):
        raise _UsageError(f"cannot draw `{args.figure}`: the figure is written as .png or .svg")
    pipeline = _pipeline(path, args)
    compiled = pipeline.front
    revision, fields = _revise(pipeline, args, strategy=bool(args.strategy))
    summary = {"mission": compiled.mission.name, "file": compiled.mission.path,
               **revision_summary(revision, compiled.spec),
               "seconds": fields["seconds"], "memory_propositions": _memory_count(compiled.spec)}
    if args.strategy and revision.realizable:
        result = revision.synthesis
        _write_machine(result.strategy, args.strategy, revision.spec)
        summary.update({k: v for k, v in fields.items() if k.startswith("strategy")})
        summary["recovery_edges"] = result.stats["recovery_edges"]
    if args.figure:
        from .revision.figure import draw_revisions

        try:
            draw_revisions(compiled.mission.workspace, revision, compiled.spec, args.figure)
        except OSError as exc:
            raise DiagnosticError(_output_error(args.figure, "figure", exc)) from None
        summary["figure"] = args.figure
    _emit(summary, args, report.render_explain)
    if revision.problem is not None:
        _print_diagnostics([revision.problem])
        return EXIT_USER
    return EXIT_OK


def _build_package(args, out: Path) -> tuple[dict, Path | None]:
    """Compile, revise, extract and write the package under `out`: the summary and the project
    directory (None when no revision makes the mission realizable; the summary then has the problem)."""
    from .backend.codegen import naming_warnings
    from .revision.explain import revision_summary

    path = Path(args.file)
    if path.suffix != ".rml":
        raise _UsageError(f"`rmc {args.command}` takes a mission (.rml), not `{path}`")
    if getattr(args, "obstacles", None):
        raise _UsageError("--obstacles with the separation baseline models dynamic obstacles as regions the "
                          "controller cannot observe; compile the baseline without --obstacles")
    pipeline = _pipeline(path, args)
    compiled = pipeline.front
    _print_diagnostics(naming_warnings(compiled.mission))
    revision, fields = _revise(pipeline, args, strategy=True)
    summary = {"mission": compiled.mission.name, "file": compiled.mission.path,
               **revision_summary(revision, compiled.spec),
               "seconds": fields["seconds"], "memory_propositions": _memory_count(compiled.spec),
               "revision_reused": fields["revision_reused"]}
    if revision.problem is not None:
        summary["_problem"] = revision.problem
        return summary, None
    root, written = pipeline.package(out)
    summary.update({k: v for k, v in fields.items() if k.startswith("strategy")})
    summary.update(written, output=str(root))
    return summary, root


def _cmd_compile(args) -> int:
    from . import report

    _check_output_folder(Path(args.output))
    summary, root = _build_package(args, Path(args.output))
    if root is None:
        problem = summary.pop("_problem")
        _emit(summary, args, report.render_explain)
        _print_diagnostics([problem])
        return EXIT_USER
    return _emit(summary, args, report.render_compile)


def _cmd_simulate(args) -> int:
    import tempfile

    from ..runtime import simulator
    from ..runtime.controller import ControllerError

    path = Path(args.file)
    try:
        simulator.check_arguments(args)     # before a compile that may take minutes
        if path.suffix == ".rml":
            with tempfile.TemporaryDirectory(prefix="rmc-simulate-") as tmp:
                # --obstacles of `simulate` counts simulated obstacles, not the baseline's modelled ones
                summary, root = _build_package(argparse.Namespace(**{**vars(args), "obstacles": None,
                                                                     "json": True}), Path(tmp))
                if root is None:
                    raise DiagnosticError([summary["_problem"]])
                if not args.json:
                    print(f"compiled {summary['package']}: {summary['strategy_states']:,} states, "
                          f"{len(summary['revisions'])} mined assumptions", file=sys.stderr)
                return simulator.run(root, args)
        if path.suffix in (".rmap", ".slugsin", ".ltl", ".json"):
            raise _UsageError(f"`rmc simulate` takes a mission (.rml) or a package from `rmc compile`, "
                              f"not `{path}`")
        return simulator.run(path, args)
    except ControllerError as exc:
        raise DiagnosticError(Diagnostic.error("E1001", str(exc))) from None


def _cmd_replay(args) -> int:
    """A recorded run (`rmc simulate --record`) read back: its message counts and metrics, and with
    `--plot` / `--animate` the run drawn from the recording alone (`runtime.record`)."""
    from ..runtime.controller import ControllerError
    from ..runtime.simulator import cli as sim

    try:
        if not sim._have("mcap"):
            raise ControllerError("`rmc replay` reads MCAP with the mcap package, which is not installed "
                                  "(pip install mcap)")
        for option in ("plot", "animate"):
            if getattr(args, option):
                if not sim._have("matplotlib"):
                    raise ControllerError(f"--{option} needs matplotlib, which is not installed "
                                          "(pip install matplotlib)")
                sim._check_output(option, getattr(args, option))
        from ..runtime.record import RecordingError, read, result_of

        try:
            recording = read(args.recording)
            result = result_of(recording)
        except RecordingError as exc:
            raise ControllerError(str(exc)) from None
        summary = {"recording": args.recording, "mission": recording.run["mission"],
                   "messages": {topic: len(m) for topic, m in sorted(recording.messages.items())},
                   "metrics": result.metrics}
        from ..runtime.simulator.figures import animate, plot

        if args.plot:
            sim._write("plot", args.plot, lambda: plot(result, args.plot))
            summary["plot"] = args.plot
        if args.animate:
            sim._write("animate", args.animate, lambda: animate(result, args.animate))
            summary["animation"] = args.animate
    except ControllerError as exc:
        raise DiagnosticError(Diagnostic.error("E1003", str(exc))) from None
    if args.json:
        print(json.dumps(summary, indent=2, sort_keys=True))
    else:
        print(f"{args.recording}: {summary['mission']}, "
              + ", ".join(f"{n} {topic}" for topic, n in summary["messages"].items()))
        for written in (args.plot, args.animate):
            if written:
                print(f"wrote {written}")
    return EXIT_OK


def _cmd_verify(args) -> int:
    from ..runtime.integrity import verify

    problems = verify(args.package)
    if args.json:
        print(json.dumps({"package": args.package, "ok": not problems, "problems": problems}, indent=2))
    elif not problems:
        print(f"{args.package}: the package is intact (every file matches its manifest, every field is valid)")
    if problems and not args.json:
        _print_diagnostics([Diagnostic.error("E1002", p) for p in problems])
    return EXIT_USER if problems else EXIT_OK


def _memory_count(spec) -> int:
    return sum(len(r.memory) for r in spec.motion.robots)


def _check_map(path: Path, args) -> int:
    from . import report
    from .diagnostics import Reporter
    from .frontend.maps import load_workspace

    reporter = Reporter()
    ws = load_workspace(path, reporter, allow=_allowed(args))
    reporter.check()
    _print_diagnostics(reporter.warnings)
    return _emit(_map_summary(ws), args, report.render_map)


def _map_summary(ws) -> dict:
    return {
        "map": ws.name,
        "dimension": ws.dimension,
        "regions": [r.name for r in ws.regions],
        "obstacles": [o.name for o in ws.obstacles],
        "adjacency": {r: list(n) for r, n in ws.adjacency},
    }


def _summary(compiled) -> dict:
    m, spec = compiled.mission, compiled.spec
    sides = {}
    for side, vs in (("env", spec.inputs), ("sys", spec.outputs)):
        sides[side] = {"variables": [v.name for v in vs], "bits": sum(v.bits for v in vs)}
    return {
        "mission": m.name,
        "file": m.path,
        **_map_summary(m.workspace),
        "robots": [{"name": r.name, "model": r.model.name, "start": r.start,
                    "radius": r.model.radius, "max_speed": r.model.max_speed} for r in m.robots],
        "sensors": list(m.sensors),
        "actions": list(m.actions),
        "dynamic_obstacles": m.dynamic_obstacles,
        "variables": sides,
        "propositions": {"env": sides["env"]["bits"], "sys": sides["sys"]["bits"],
                         "total": sides["env"]["bits"] + sides["sys"]["bits"]},
        "memory_propositions": _memory_count(spec),
        "formulas": spec.formula_count(),
        "passes": list(spec.passes),
        "warnings": [d.render() for d in compiled.warnings],
    }


def _load_spec(path: Path, args, *, default_reader: str | None = None):
    """A Spec from a mission (`.rml`, through the pipeline) or a spec file (.slugsin/.ltl/.json).

    With `default_reader`, files of other extensions are read in that format (slugs corpora use .txt).
    """
    from .frontend.sources import read_source

    suffix = path.suffix
    if suffix == ".rml":
        return _pipeline(path, args).front.spec
    if suffix not in SPEC_READERS and default_reader is not None:
        suffix = default_reader
    if suffix not in SPEC_READERS:
        raise DiagnosticError(Diagnostic.error(
            "E0504", f"cannot tell the kind of `{path}` from its extension `{suffix or '(none)'}`",
            help="rmc reads missions (.rml), maps (.rmap), and specs (" + ", ".join(sorted(SPEC_READERS)) + ")"))
    return _spec_reader(suffix)(read_source(path, what="specification file"))


# spec readers by extension: (module under rmc.compiler, function), imported only when used
SPEC_READERS = {".slugsin": ("frontend.parser.slugsin", "read_slugsin"), ".ltl": ("frontend.parser.ltl", "read_ltl"),
                ".json": ("printers.json", "read_json")}


def _spec_reader(suffix: str) -> Callable:
    import importlib

    module, function = SPEC_READERS[suffix]
    return getattr(importlib.import_module(f"{__package__}.{module}"), function)


def _cmd_export(args) -> int:
    from .printers import FORMATS

    if args.revised:
        path = Path(args.file)
        if path.suffix != ".rml":
            raise _UsageError(f"--revised revises a mission (.rml), not `{path}`")
        args.json = True     # no spinner: the spec may go to standard output
        args.robotics_init = False
        revision, _fields = _revise(_pipeline(path, args), args)
        if revision.problem is not None:
            raise DiagnosticError([revision.problem])
        spec = revision.spec
    else:
        spec = _load_spec(Path(args.file), args)
    text = FORMATS[args.format](spec)
    if args.output and args.output != "-":
        _write_output(args.output, text, "output file")
    else:
        sys.stdout.write(text)
    return EXIT_OK


def _synthesize(spec, args, *, strategy: bool, counterstrategy: bool) -> tuple[object, dict]:
    """Solve, extract what was asked, check every extracted machine; the result and its JSON fields."""
    from .pipeline import check_machines, too_large
    from .synth import MachineTooLarge, synthesize

    max_states = _max_states(args)
    try:
        result = synthesize(spec, robotics_init=args.robotics_init, strategy=strategy,
                            counterstrategy=counterstrategy, max_states=max_states,
                            max_edges=10 * max_states)
    except MachineTooLarge as big:
        raise DiagnosticError(too_large(big)) from None
    fields = {"realizable": result.realizable, "seconds": round(result.seconds, 6),
              "bdd_nodes_peak": result.bdd_nodes_peak}
    fields.update(check_machines(result, spec, enabled=not getattr(args, "no_check", False)))
    return result, fields


def _max_states(args) -> int:
    from .synth.machine import MAX_STATES

    return getattr(args, "max_states", None) or MAX_STATES


def _write_machine(machine, target: str, original) -> None:
    from .synth import export

    if target.endswith(".json"):
        text = export.to_json(machine)
    elif target.endswith(".dot"):
        text = export.to_dot(machine, original)
    else:
        text = export.to_slugs_text(machine)
    if target == "-":
        sys.stdout.write(text)
    else:
        _write_output(target, text, "strategy file")


def _cmd_synth(args) -> int:
    spec = _load_spec(Path(args.file), args, default_reader=".slugsin")
    wants_machine = args.strategy is not None
    result, fields = _synthesize(spec, args, strategy=wants_machine,
                                 counterstrategy=args.counterstrategy)
    machine = result.strategy if result.realizable else result.counterstrategy
    if machine is not None and args.strategy is not None:
        _write_machine(machine, args.strategy, spec)
    elif args.strategy is not None:
        print("note: the specification is unrealizable, so there is no strategy to write; "
              "add --counterstrategy to write the environment's winning strategy", file=sys.stderr)
    # a machine written to standard output keeps it for itself: the verdict goes to standard error
    verdict = sys.stderr if args.strategy == "-" and machine is not None else sys.stdout
    if args.json:
        print(json.dumps(fields, sort_keys=True), file=verdict)
    else:
        print(f"RESULT: {'realizable' if result.realizable else 'unrealizable'}", file=verdict)
    return EXIT_OK


def _cmd_fmt(args) -> int:
    from .frontend.format import format_map, format_mission
    from .frontend.parser import parse_map, parse_mission
    from .frontend.sources import read_source

    status = EXIT_OK
    for name in args.files:
        path = Path(name)
        is_map = path.suffix == ".rmap"
        source = read_source(path, what="map file" if is_map else "mission file")
        text = format_map(parse_map(source)) if is_map else format_mission(parse_mission(source))
        if args.check:
            if text != source.text:
                print(f"{path}: not canonically formatted (run `rmc fmt --write {path}`)", file=sys.stderr)
                status = EXIT_USER
        elif args.write:
            if text != source.text:
                _write_output(path, text, "formatted file")
        else:
            sys.stdout.write(text)
    return status


# ------------------------------------------------------------------------------------ parser

def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="rmc", description="Reactive Mission Compiler: multi-robot missions (RML) to "
                     "provably correct, collision-free controllers.")
    parser.add_argument("--version", action="version", version=f"rmc {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    check = sub.add_parser("check", help="parse and lower a mission (or check a map) and summarize it",
                           description="Parse a mission and its map, lower them to GR(1), run the "
                           "passes and print a summary. A .rmap file is checked on its own.")
    check.add_argument("file", help="a mission (.rml) or map (.rmap) file")
    check.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    _mission_options(check)
    check.add_argument("--robotics-init", action="store_true",
                       help="decide realizability with slugs's --sysInitRoboticsSemantics")
    check.add_argument("--no-revision", action="store_true",
                       help="decide realizability only, without mining deadlock assumptions")
    check.add_argument("--max-iterations", type=_positive, metavar="N", help=argparse.SUPPRESS)
    check.add_argument("--no-weaken", action="store_true", help=WEAKEN_HELP)
    check.set_defaults(run=_cmd_check)

    comp = sub.add_parser("compile", help="compile a mission into a controller package",
                          description="Parse, lower and synthesize a mission (revising its deadlock "
                          "assumptions when needed, Algorithm 1) and write a pip-installable package "
                          "<mission>_controller with the strategy, the map, the robot models and the planner "
                          "settings. Exits 1 when no revision makes the mission realizable.")
    comp.add_argument("file", help="a mission (.rml)")
    comp.add_argument("-o", "--output", default="build", metavar="DIR",
                      help="directory to write the package project into (default: build)")
    comp.add_argument("--json", action="store_true", help="print the result as one JSON object")
    _revision_options(comp)
    comp.add_argument("--max-states", type=_positive, metavar="N",
                      help="largest strategy written, in states (default 1,000,000)")
    _mission_options(comp)
    comp.set_defaults(run=_cmd_compile)

    sim = sub.add_parser("simulate", help="run a mission or a compiled package in the simulator",
                         description="Simulate a controller package (from `rmc compile`), or compile a mission "
                         "first and simulate it: robots follow their models under the controller among "
                         "dynamic obstacles; prints collisions, clearance, deadlocks and goals.")
    sim.add_argument("file", help="a mission (.rml) or a package directory written by `rmc compile`")
    from ..runtime.simulator import add_arguments

    add_arguments(sim)
    sim.add_argument("--robotics-init", action="store_true", help=argparse.SUPPRESS)
    sim.add_argument("--max-iterations", type=_positive, metavar="N", help=argparse.SUPPRESS)
    sim.add_argument("--no-weaken", action="store_true", help=argparse.SUPPRESS)
    sim.add_argument("--max-states", type=_positive, metavar="N", help=argparse.SUPPRESS)
    _mission_options(sim, obstacles=False)
    sim.set_defaults(run=_cmd_simulate)

    replay = sub.add_parser("replay", help="read back a run recorded by `rmc simulate --record`",
                            description="Read a run recorded as MCAP (`rmc simulate --record run.mcap`): print "
                            "its message counts and metrics, and draw it from the recording alone.")
    replay.add_argument("recording", help="an MCAP file written by `rmc simulate --record`")
    replay.add_argument("--plot", metavar="OUT", help="draw the recorded run to OUT.png or OUT.svg")
    replay.add_argument("--animate", metavar="OUT", help="animate the recorded run to OUT.gif (or .mp4 with ffmpeg)")
    replay.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    replay.set_defaults(run=_cmd_replay)

    verify = sub.add_parser("verify", help="check a controller package against its manifest",
                            description="Check a package written by `rmc compile`: every data file against "
                            "its sha256 in the manifest, every field of the strategy, map, models and "
                            "assumptions, and the generated code. Exits 1 and names each problem when the "
                            "package was changed or damaged.")
    verify.add_argument("package", help="the package's project folder, import package or data folder")
    verify.add_argument("--json", action="store_true", help="print the result as one JSON object")
    verify.set_defaults(run=_cmd_verify)

    explain = sub.add_parser("explain", help="mine and explain the deadlock assumptions a mission needs",
                             description="Run the revision of Sect. 4.2 (Algorithm 1) on a mission: when "
                             "it is unrealizable because dynamic obstacles or other robots could trap "
                             "the robots, find the promises the environment must keep, check them and "
                             "say them in English. Exits 1 when no revision makes the mission realizable.")
    explain.add_argument("file", help="a mission (.rml)")
    explain.add_argument("--json", action="store_true", help="print the result as one JSON object")
    explain.add_argument("--figure", metavar="OUT", help="draw the map with one marker per transition "
                         "(green: deadlock allowed, yellow: not repeatedly, red: not allowed) to OUT.png or OUT.svg")
    explain.add_argument("--strategy", metavar="OUT",
                         help="write the revised spec's strategy, with recovery (it also answers moves "
                         "that break a mined assumption where it can), as OUT.json, OUT.dot or slugs text")
    _revision_options(explain)
    _mission_options(explain)
    explain.set_defaults(run=_cmd_explain)

    export = sub.add_parser("export", help="print the GR(1) specification in a given format",
                            description="Print the specification of a mission after the passes, or "
                            "convert a spec file (.slugsin, .ltl, .json) to another format.")
    export.add_argument("file", help="a mission (.rml) or a spec file (.slugsin, .ltl, .json)")
    export.add_argument("--format", "-f", required=True, choices=("ltl", "slugsin", "json"),
                        help="output format")
    export.add_argument("-o", "--output", help="write to this file instead of standard output")
    export.add_argument("--revised", action="store_true",
                        help="the spec after assumption revision (Algorithm 1), with the mined assumptions")
    _mission_options(export)
    export.set_defaults(run=_cmd_export)

    synth = sub.add_parser("synth", help="decide realizability of a GR(1) spec and extract strategies",
                           description="Solve the GR(1) game of a specification (.slugsin and slugs's "
                           ".txt corpora, .ltl, .json, or a mission .rml). Prints `RESULT: realizable` or "
                           "`RESULT: unrealizable` and exits 0; 1 for bad input.")
    synth.add_argument("file", help="a spec file (.slugsin, .ltl, .json; other extensions are read as "
                       "slugsin) or a mission (.rml)")
    synth.add_argument("--robotics-init", action="store_true",
                       help="every state satisfying both initial conditions must be winning "
                       "(slugs's --sysInitRoboticsSemantics)")
    synth.add_argument("--counterstrategy", action="store_true",
                       help="when unrealizable, extract the environment's winning strategy")
    synth.add_argument("--strategy", metavar="OUT",
                       help="extract the explicit strategy (or, with --counterstrategy, the "
                       "counterstrategy) and write it: OUT.json (rmc-strategy JSON), OUT.dot "
                       "(Graphviz), anything else in slugs's text format; `-` for standard output "
                       "(the RESULT line or JSON then goes to standard error)")
    synth.add_argument("--max-states", type=_positive, metavar="N",
                       help="largest explicit machine listed, in states (default 1,000,000; "
                       "transitions up to 10 N)")
    synth.add_argument("--no-check", action="store_true",
                       help="do not run the independent checker on extracted machines")
    synth.add_argument("--json", action="store_true", help="print one JSON object instead of RESULT")
    synth.add_argument("--no-deadlock-resolution", action="store_true", help=argparse.SUPPRESS)
    _allow_option(synth)
    synth.set_defaults(run=_cmd_synth)

    fmt = sub.add_parser("fmt", help="print missions or maps in canonical formatting",
                         description="Canonical formatting of .rml and .rmap files (comments kept). "
                         "Idempotent.")
    fmt.add_argument("files", nargs="+", metavar="FILE", help="mission (.rml) or map (.rmap) files")
    mode = fmt.add_mutually_exclusive_group()
    mode.add_argument("--check", action="store_true", help="exit 1 if a file is not canonical")
    mode.add_argument("--write", "-w", action="store_true", help="rewrite the files in place")
    fmt.set_defaults(run=_cmd_fmt)
    return parser


def _positive(text: str) -> int:
    """An argparse type: a whole number of at least 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, not `{text}`") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a number of at least 1, not {value}")
    return value


WEAKEN_HELP = ("keep the mined assumptions as pruning leaves them, without the search for weaker ones "
               "(`again` for `never`, conditions on where the other robots are)")


def _revision_options(p: argparse.ArgumentParser) -> None:
    """The options of the commands that revise a mission (`explain`, `compile`)."""
    p.add_argument("--robotics-init", action="store_true",
                   help="slugs's --sysInitRoboticsSemantics for every synthesis")
    p.add_argument("--max-iterations", type=_positive, metavar="N",
                   help="stop after N rounds of mining (default 20)")
    p.add_argument("--no-weaken", action="store_true", help=WEAKEN_HELP)


def _allow_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--allow-path", action="append", metavar="DIR",
                   help="let `use map` and `mesh` paths lead into DIR (repeatable); by default they must stay "
                        "in the folder of the file that names them")


def _mission_options(p: argparse.ArgumentParser, obstacles: bool = True) -> None:
    from .passes import BASELINES

    p.add_argument("--no-deadlock-resolution", action="store_true",
                   help="declare no deadlock inputs (the paper's local planner without resolution, Fig. 1b)")
    p.add_argument("--dead-end-wait", action="store_true",
                   help="a robot blocked in a region with a single exit waits until it is no longer blocked "
                        "(instead of Eq. (2)'s rule, which leaves it no move there); see docs/deadlock.md")
    p.add_argument("--detour", action="store_true",
                   help="a robot that backs off from a deadlock into a region with another exit leaves by "
                        "that exit instead of retrying the door it was blocked at; see docs/deadlock.md")
    _allow_option(p)
    p.add_argument("--cache", metavar="DIR",
                   help="keep revisions in DIR and reuse them when the spec and options match (default: "
                        "$RMC_CACHE_DIR, else the user's cache folder, e.g. ~/.cache/rmc)")
    p.add_argument("--no-cache", action="store_true", help="revise again, neither reading nor writing the cache")
    p.add_argument("--baseline", choices=BASELINES,
                   help="build the baseline of Fig. 1a instead: no local planner, agents never share a region")
    if obstacles:
        p.add_argument("--obstacles", type=int, metavar="K",
                       help="with --baseline separation: model K dynamic obstacles explicitly")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line on `argv` (default: sys.argv[1:]) and return the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(list(sys.argv[1:] if argv is None else argv))
        if getattr(args, "run", None) is None:
            parser.print_help()
            return EXIT_USER
        return args.run(args)
    except _UsageError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_USER
    except DiagnosticError as exc:
        _print_diagnostics(exc.diagnostics)
        errors = sum(d.is_error for d in exc.diagnostics)
        print(f"error: aborting due to {errors} previous error{'s' if errors != 1 else ''}", file=sys.stderr)
        return EXIT_USER
    except SystemExit as exc:  # --help and --version
        return exc.code if isinstance(exc.code, int) else EXIT_OK
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return EXIT_OK
    except Exception as exc:  # every other exception is an rmc bug
        print(internal_error_text(exc), file=sys.stderr)
        return EXIT_INTERNAL


def entry_point() -> None:
    sys.exit(main())
