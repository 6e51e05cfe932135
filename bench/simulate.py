"""Speed of the simulator on every example: simulated seconds per wall second, and where a step's time goes.

    python bench/simulate.py [--markdown] [--json OUT] [--examples NAME,...] [--seed N]
                             [--duration S] [--quick] [--packages DIR] [--against DIR] [--repeats N]

Compiles each example of examples/ with `rmc compile` into a temporary folder (or takes the packages
`DIR/<mission>_controller` of `--packages`), then simulates it for the duration and with the dynamic
obstacles of `RUNS` (cooperative, seed `--seed`, default 1), each run in its own process. The wall
time is that of `simulator.simulate` once the map's waypoints are built (they are built once per
process). The step time is split by phase (`Result.phases`): the controller's checks and sensing,
the strategy's step, the route point, the static pieces, the planner's motion set, IRIS, velocity
obstacles, QP and the rest of its step, then the simulator's dynamics, obstacles (a cooperative
obstacle plans like a robot), collision metrics and bookkeeping; in milliseconds per step (all robots).
`--against DIR` runs each example a second time with another rmc (DIR holds an `rmc` package, e.g. a
worktree of an earlier commit checked out as DIR/rmc), alternating the two `--repeats` times, and
reports the median wall times side by side. `--quick` runs 10 simulated seconds per example.

`--markdown` prints the table of docs/controller.md ("Speed"); its columns example, robots,
obstacles, simulated s and steps are fixed (`RUNS`) and `tests/runtime/test_bench_simulate.py` compares them
with the docs. Times vary from run to run and machine to machine.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
EXAMPLES = REPO / "examples"
# example → (simulated seconds, dynamic obstacles): the garbage run is the one issue 14 sets a target for
RUNS = {"example1": (120.0, 1), "garbage_collection": (300.0, 2), "quadrotors": (60.0, 1), "ring5": (120.0, 1)}
QUICK = 10.0
DT = 0.1            # the planning period of every example's package (`Settings.dt`)

# phase columns: heading → keys of `Result.phases` summed (a leading "-" subtracts)
PHASES = [
    ("sensing", ("controller.sensing",)),
    ("strategy", ("controller.strategy",)),
    ("route", ("controller.route",)),
    ("pieces", ("controller.pieces",)),
    ("motion set", ("controller.motion",)),
    ("IRIS", ("controller.iris",)),
    ("VO", ("controller.agents",)),
    ("QP", ("controller.qp",)),
    ("planner rest", ("controller.planner", "-controller.motion", "-controller.iris", "-controller.agents",
                      "-controller.qp")),
    ("dynamics", ("dynamics",)),
    ("obstacles", ("obstacles",)),
    ("metrics", ("metrics",)),
    ("rest", ("loop", "-controller", "-dynamics", "-obstacles", "-metrics")),
]
FIXED = ("example", "robots", "obstacles", "simulated s", "steps")
MEASURED = ("wall s", "sim s / wall s", "planner ms median")
HEADER = ("| " + " | ".join(FIXED + MEASURED + tuple(h for h, _ in PHASES)) + " |\n"
          + "|" + "---|" * (len(FIXED) + len(MEASURED) + len(PHASES)))


class UsageError(Exception):
    """A bad option: reported as one line, exit code 1."""


def steps(duration: float) -> int:
    """The simulator's number of steps for a duration (as `simulate` counts them)."""
    return int(round(duration / DT))


def robots(example: str) -> int:
    """The number of robots of an example's mission (read by rmc's front end)."""
    from rmc.compiler.frontend.driver import load_mission

    return len(load_mission(EXAMPLES / example / f"{example}.rml").robots)


def compile_example(example: str, out: Path) -> Path:
    """`rmc compile` of an example in its own process; the package's folder."""
    mission = EXAMPLES / example / f"{example}.rml"
    proc = subprocess.run([sys.executable, "-m", "rmc", "compile", str(mission), "-o", str(out), "--json"],
                          capture_output=True, text=True, cwd=REPO.parent, env=_env(None))
    if proc.returncode != 0:
        raise SystemExit(f"error: rmc compile {mission} failed:\n{proc.stderr}")
    return out / f"{example}_controller"


def _env(rmc_parent: str | None) -> dict[str, str]:
    """The environment of a child process that imports the rmc in `rmc_parent`, else this checkout's
    (found through its parent folder when the checkout is named rmc, else as installed)."""
    env = dict(os.environ)
    first = rmc_parent or (str(REPO.parent) if REPO.name == "rmc" else None)
    if first:
        env["PYTHONPATH"] = os.pathsep.join([first] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    return env


def worker(package: str, seed: int, duration: float, obstacles: int) -> dict:
    """One run in this process, with whichever rmc is first on the path (the waypoints built first)."""
    import time

    from rmc.runtime.controller import Controller, Package
    from rmc.runtime.simulator import simulate

    pkg = Package.load(package)
    Controller(pkg, seed=seed)
    with contextlib.redirect_stdout(io.StringIO()):
        t = time.perf_counter()
        r = simulate(pkg, seed=seed, duration=duration, obstacles=obstacles, kind="cooperative")
        wall = time.perf_counter() - t
    return {"wall_seconds": wall, "planner_ms_median": r.metrics["planner_ms_median"],
            "phases": getattr(r, "phases", {}), "steps": r.metrics["steps"]}


def run_once(package: Path, seed: int, duration: float, obstacles: int, rmc_parent: str | None) -> dict:
    """`worker` in a fresh process of this script (the rmc of `rmc_parent`, else this checkout's)."""
    job = json.dumps([str(package), seed, duration, obstacles])
    proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--worker", job], capture_output=True,
                          text=True, cwd=tempfile.gettempdir(), env=_env(rmc_parent))
    if proc.returncode != 0:
        raise SystemExit(f"error: simulating {package} failed:\n{proc.stderr}")
    return json.loads(proc.stdout)


def measure(example: str, package: Path, seed: int, duration: float, against: str | None, repeats: int) -> dict:
    """One row: the example's run `repeats` times (alternating with the rmc of `against`), medians."""
    _, obstacles = RUNS[example]
    ours, theirs = [], []
    for _ in range(repeats):
        ours.append(run_once(package, seed, duration, obstacles, None))
        if against:
            theirs.append(run_once(package, seed, duration, obstacles, against))
    best = sorted(ours, key=lambda r: r["wall_seconds"])[len(ours) // 2]
    n = best["steps"] + 1               # the loop runs the controller once more, at the end
    row = {"example": example, "robots": robots(example), "obstacles": obstacles, "simulated_seconds": duration,
           "steps": best["steps"], "seed": seed, "wall_seconds": statistics.median(r["wall_seconds"] for r in ours),
           "planner_ms_median": best["planner_ms_median"],
           "phases_ms_per_step": {h: sum(-best["phases"][k[1:]] if k[0] == "-" else best["phases"][k] for k in keys)
                                  * 1e3 / n for h, keys in PHASES} if best["phases"] else {}}
    row["speed"] = duration / row["wall_seconds"]
    if against:
        row["against"] = against
        row["against_wall_seconds"] = statistics.median(r["wall_seconds"] for r in theirs)
        row["against_planner_ms_median"] = statistics.median(r["planner_ms_median"] for r in theirs)
        row["speedup"] = row["against_wall_seconds"] / row["wall_seconds"]
        row["runs"] = {"ours": [round(r["wall_seconds"], 2) for r in ours],
                       "against": [round(r["wall_seconds"], 2) for r in theirs]}
    return row


def _number(x: float) -> str:
    return f"{x:.0f}" if abs(x) >= 9.95 else f"{x:.2f}" if abs(x) < 0.995 else f"{x:.1f}"


def fixed_cells(example: str, duration: float) -> list[str]:
    """The fixed columns of an example's row: name, robots, obstacles, simulated seconds, steps."""
    return [f"`{example}`", str(robots(example)), str(RUNS[example][1]), f"{duration:g}", f"{steps(duration):,}"]


def row_line(r: dict) -> str:
    """One line of the table."""
    phases = r["phases_ms_per_step"]
    cells = fixed_cells(r["example"], r["simulated_seconds"]) + [
        _number(r["wall_seconds"]), _number(r["speed"]) + "×", _number(r["planner_ms_median"])]
    cells += [_number(phases[h]) if h in phases else "-" for h, _ in PHASES]
    return "| " + " | ".join(cells) + " |"


def table(rows: list[dict]) -> str:
    """The table of docs/controller.md, header included; phases in ms per step."""
    return "\n".join([HEADER] + [row_line(r) for r in rows])


def _positive(kind: type, what: str):
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            value = None
        if value is None or not value > 0 or value != value or value == float("inf"):
            raise argparse.ArgumentTypeError(f"expected {what}, not `{text}`")
        return value
    return parse


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number of at least 0, not `{text}`")
    return value


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # noqa: D102 - argparse hook
        self.exit(1, f"error: {self.prog}: {message}\n")


def parse(argv: list[str] | None) -> argparse.Namespace:
    """The options, checked (UsageError for what argparse does not check itself)."""
    ap = _Parser(prog="bench/simulate.py", description=__doc__.splitlines()[0])
    ap.add_argument("--markdown", action="store_true", help="print the table of docs/controller.md")
    ap.add_argument("--json", metavar="OUT", help="write the rows as JSON to OUT")
    ap.add_argument("--examples", default=",".join(RUNS), help="comma-separated examples (default: all)")
    ap.add_argument("--seed", type=_seed, default=1)
    ap.add_argument("--duration", type=_positive(float, "a positive number of seconds"), default=None,
                    help="simulated seconds of every run (default: per example, `RUNS`)")
    ap.add_argument("--quick", action="store_true", help=f"{QUICK:g} simulated seconds per example")
    ap.add_argument("--packages", metavar="DIR", help="take DIR/<mission>_controller instead of compiling")
    ap.add_argument("--against", metavar="DIR", help="also run each example with the rmc package in DIR/rmc")
    ap.add_argument("--repeats", type=_positive(int, "a whole number of at least 1"), default=1)
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        return args
    names = [n.strip() for n in args.examples.split(",") if n.strip()]
    unknown = [n for n in names if n not in RUNS]
    if unknown or not names:
        raise UsageError(f"--examples: unknown example {', '.join(map(repr, unknown)) or '(none given)'} "
                         f"(examples: {', '.join(RUNS)})")
    args.examples = names
    if args.duration is not None and args.duration > 86_400:
        raise UsageError("--duration: at most 86,400 simulated seconds")
    if args.quick and args.duration is not None:
        raise UsageError("--quick and --duration exclude each other")
    if args.packages:
        missing = [n for n in names if not (Path(args.packages) / f"{n}_controller").is_dir()]
        if missing:
            raise UsageError(f"--packages: no {', '.join(f'{n}_controller' for n in missing)} in `{args.packages}`")
    if args.against and not (Path(args.against) / "rmc" / "__init__.py").is_file():
        raise UsageError(f"--against: `{args.against}` holds no rmc package (DIR/rmc/__init__.py)")
    if args.json:
        folder = Path(args.json).resolve().parent
        if not folder.is_dir() or Path(args.json).is_dir():
            raise UsageError(f"--json: cannot write `{args.json}`")
    return args


def main(argv: list[str] | None = None) -> int:
    try:
        args = parse(argv)
    except UsageError as exc:
        print(f"error: bench/simulate.py: {exc}", file=sys.stderr)
        return 1
    if args.worker:               # the rmc of the child's path: never this checkout's in front of it
        try:
            package, seed, duration, obstacles = json.loads(args.worker)
        except (ValueError, TypeError):
            print("error: bench/simulate.py: --worker takes [package, seed, duration, obstacles] as JSON",
                  file=sys.stderr)
            return 1
        print(json.dumps(worker(package, seed, duration, obstacles)))
        return 0
    sys.path.insert(0, str(REPO.parent))      # run from a checkout without installing
    rows = []
    with tempfile.TemporaryDirectory(prefix="rmc-bench-simulate-") as tmp:
        for name in args.examples:
            package = (Path(args.packages) / f"{name}_controller" if args.packages
                       else compile_example(name, Path(tmp)))
            duration = QUICK if args.quick else args.duration or RUNS[name][0]
            rows.append(measure(name, package.resolve(), args.seed, duration, args.against, args.repeats))
            r = rows[-1]
            print(f"{name}: {r['simulated_seconds']:g} s simulated in {r['wall_seconds']:.1f} s"
                  + (f" ({r['against_wall_seconds']:.1f} s with {args.against})" if args.against else ""),
                  file=sys.stderr, flush=True)
            if not args.markdown:
                print(json.dumps(r), flush=True)
    if args.markdown:
        print(table(rows))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
