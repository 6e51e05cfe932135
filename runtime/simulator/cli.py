"""The simulator's command line, shared by `rmc simulate` and `python -m <package> simulate`: its
options (`add_arguments`, checked before anything runs by `check_arguments`), a run (`run`) and its
summary (`render`, with rich when it is installed)."""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
from pathlib import Path
from typing import Any, Callable, Sequence

from ..controller import ControllerError, Package
from .figures import FIGURES, animate, plot
from .settings import EXPECTED, KINDS, MAX_DURATION, MAX_OBSTACLES, SimulationSettings, valid
from .world import Result, simulate


def _option(name: str, parse: Callable[[str], Any]) -> Callable[[str], Any]:
    """An argparse type for the option `name`: a usage error naming what it expects."""
    def convert(text: str) -> Any:
        try:
            value = parse(text)
        except ValueError:
            value = None
        if value is None or not valid(name, value):
            raise argparse.ArgumentTypeError(f"expected {EXPECTED[name]}, not `{text}`")
        return value

    return convert


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The simulator's options (shared by `rmc simulate` and `python -m <package> simulate`)."""
    d = SimulationSettings()
    p.add_argument("--seed", type=_option("seed", int), default=0,
                   help="seed of the run (start points, obstacles, sensors)")
    p.add_argument("--obstacles", type=_option("obstacles", int), default=0, metavar="K",
                   help=f"number of dynamic obstacles (at most {MAX_OBSTACLES})")
    p.add_argument("--kind", choices=KINDS, default=d.kind, help="how the dynamic obstacles move")
    p.add_argument("--duration", type=_option("duration", float), default=d.duration, metavar="S",
                   help=f"simulated seconds (at most {MAX_DURATION:,.0f})")
    p.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    p.add_argument("--plot", metavar="OUT", help="draw the trajectories to OUT.png or OUT.svg")
    p.add_argument("--animate", metavar="OUT", help="write an animation to OUT.gif (or .mp4 with ffmpeg)")
    p.add_argument("--record", metavar="OUT", help="record the run as MCAP to OUT.mcap (needs the mcap package)")


def _check_output(option: str, target: str, suffixes: tuple[str, ...] | None = None) -> None:
    """Refuse a figure (or, with its `suffixes`, another file) that cannot be written (wrong suffix,
    no such folder, no right to write) before the simulation runs."""
    path = Path(target)
    suffixes = suffixes or FIGURES[option]
    if path.suffix not in suffixes:
        raise ControllerError(f"--{option}: cannot write `{target}`: write {' or '.join(suffixes)}")
    if path.suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise ControllerError(f"--{option}: writing .mp4 needs ffmpeg on the PATH; write a .gif instead")
    folder = path.parent
    if path.is_dir():
        raise ControllerError(f"--{option}: `{target}` is a folder; name a file in it")
    if not folder.is_dir():
        raise ControllerError(f"--{option}: cannot write `{target}`: no folder `{folder}`")
    if not os.access(folder, os.W_OK | os.X_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise ControllerError(f"--{option}: cannot write `{target}`: permission denied")


def _have(module: str) -> bool:
    """Whether `module` can be imported (a package's own copy of the runtime may run without it)."""
    import importlib.util

    return importlib.util.find_spec(module) is not None


def check_arguments(args: argparse.Namespace) -> None:
    """Raise ControllerError for options the simulator cannot run with (values argparse did not
    parse itself, figures that cannot be written or drawn without matplotlib)."""
    for name in ("seed", "obstacles", "duration"):
        value = getattr(args, name)
        if not valid(name, value):
            raise ControllerError(f"--{name} takes {EXPECTED[name]}, not {value!r}")
    if args.kind not in KINDS:
        raise ControllerError(f"--kind takes one of {', '.join(KINDS)}, not {args.kind!r}")
    for option in FIGURES:
        if getattr(args, option):
            if not _have("matplotlib"):
                raise ControllerError(f"--{option} needs matplotlib, which is not installed "
                                      "(pip install matplotlib, or leave the option out)")
            _check_output(option, getattr(args, option))
    if getattr(args, "record", None):
        if not _have("mcap"):
            raise ControllerError("--record needs the mcap package, which is not installed "
                                  "(pip install mcap, or leave the option out)")
        _check_output("record", args.record, (".mcap",))


def _write(option: str, target: str, write: Callable[[], Any]) -> None:
    try:
        write()
    except OSError as exc:
        raise ControllerError(f"--{option}: cannot write `{target}`: {exc.strerror or exc}") from None


def run(package: Package | str | Path, args: argparse.Namespace, *, out=None) -> int:
    """Simulate with parsed options, print the summary (or JSON) to `out` (standard output), write
    figures; the exit code."""
    out = out or sys.stdout
    check_arguments(args)
    bar = None
    progress = None
    if not args.json and sys.stderr.isatty() and _have("rich"):
        from rich.progress import Progress

        bar = Progress(transient=True)
        bar.start()
        task = bar.add_task("simulating", total=1.0)
        progress = lambda f: bar.update(task, completed=f)  # noqa: E731
    try:
        result = simulate(package, seed=args.seed, obstacles=args.obstacles, kind=args.kind,
                          duration=args.duration, progress=progress, record=getattr(args, "record", None))
    except OSError as exc:
        raise ControllerError(f"--record: cannot write `{args.record}`: {exc.strerror or exc}") from None
    finally:
        if bar is not None:
            bar.stop()
    if args.plot:
        _write("plot", args.plot, lambda: plot(result, args.plot))
        result.metrics["plot"] = args.plot
    if args.animate:
        _write("animate", args.animate, lambda: animate(result, args.animate))
        result.metrics["animation"] = args.animate
    if getattr(args, "record", None):
        result.metrics["recording"] = args.record
    if args.json:
        print(json.dumps(result.metrics | {"events": result.events}, indent=2, sort_keys=True), file=out)
    else:
        render(result, out)
    return 0


def render(result: Result, out=None) -> None:
    """A one-screen summary of a run (with rich, or as plain lines without it), to `out` (standard output)."""
    out = out or sys.stdout
    m = result.metrics
    pkg = result.package
    title = (f"simulated {pkg.manifest['mission']}: {m['duration']:g} s, seed {m['seed']}, "
             f"{m['obstacles']} {m['obstacle_kind']} dynamic obstacle(s)")
    rows = [("collisions (true radii)", m["collisions"]), ("static collisions", m["static_collisions"]),
            ("minimum clearance (m)", m["min_clearance"]),
            ("deadlocks sensed", m["deadlocks"]), ("deadlocks resolved", m["deadlocks_resolved"]),
            ("answered by the strategy", m["deadlocks_answered"]),
            ("assumption violations", m["assumption_violations"]), ("goals reached", m["goals_reached"]),
            ("steps", m["steps"]), ("planner median (ms)", m["planner_ms_median"])]
    if _have("rich"):
        from rich.console import Console
        from rich.markup import escape
        from rich.table import Table

        console = Console(file=out, highlight=False, width=None if out.isatty() else 100, no_color=not out.isatty())
        console.print("[bold]simulated[/bold]" + escape(title[len("simulated"):]))
        table = Table("metric", "value", title="Run", title_justify="left")
        for k, v in rows:
            table.add_row(k, "-" if v is None else str(v))
        console.print(table)
        show = lambda text: console.print(escape(text))  # noqa: E731
    else:
        print(title, file=out)
        width = max(len(k) for k, _v in rows)
        for k, v in rows:
            print(f"  {k:<{width}}  {'-' if v is None else v}", file=out)
        show = lambda text: print(text, file=out)  # noqa: E731
    for e in result.events[:5]:
        when = (f"resolved {e['resolution_seconds']:g} s after onset" if e["resolved"] else "not resolved")
        show(f"  deadlock at t = {e['time']:.1f} s: {', '.join(e['robots'])} in {', '.join(e['regions'])} "
             f"toward {', '.join(e['targets'])}, " + ("answered" if e["answered"] else "unanswered") + f", {when}")
    for v in result.violations[:5]:
        show(f"  assumption broken at t = {v['time']:.1f} s: {v['text']} ({v['where']})"
             + ("" if v["answered"] else " — no answer, the controller held its state"))
    for key, what in (("plot", "trajectories"), ("animation", "animation")):
        if key in m:
            show(f"{what}: {m[key]}")


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors as `rmc` does: one message and exit code 1 (not 2)."""

    def error(self, message: str):  # noqa: D102 - argparse hook
        self.exit(1, f"error: {self.prog}: {message}\n  = help: run `{self.prog} --help` for usage\n")


def main(argv: Sequence[str], *, package: str | Path, prog: str) -> int:
    """`python -m <package> simulate ...`; the exit code (0, or 1 for a user error)."""
    parser = _Parser(prog=prog, description="Run this controller package in the simulator.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sim = sub.add_parser("simulate", help="simulate the mission and print its metrics")
    add_arguments(sim)
    try:
        args = parser.parse_args(list(argv))
    except SystemExit as exc:            # --help (0) and usage errors (1)
        return exc.code if isinstance(exc.code, int) else 0
    if args.command != "simulate":
        parser.print_help()
        return 1
    try:
        return run(package, args)
    except ControllerError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
