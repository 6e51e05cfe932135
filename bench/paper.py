"""The paper's experiments (Sect. 7 of DeCastro et al., ISRR 2015), reproduced: writes docs/paper.md.

    python bench/paper.py [--seeds 10] [--jobs 2] [--out docs/paper.md] [--quick]

Compiles every variant with `rmc compile` (one process each: its wall time is the synthesis time
reported), simulates each on the same seeds with `rmc.runtime.simulator` (in `--jobs` worker
processes), draws the figures into docs/figures/ and writes the tables with the definitions used.
`--quick` runs 2 seeds and short durations (a smoke test of the script, not the reported numbers).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
EXAMPLES = REPO / "examples"
FIGURES = "figures"

# variant name → rmc compile options
VARIANTS = {
    "separation": ["--baseline", "separation"],
    "no resolution": ["--no-deadlock-resolution"],
    "integrated": [],
    "integrated, detour": ["--detour"],
}
LETTERS = "abcd"   # the panels of Fig. 1, one per variant


# The house of Fig. 3a has doors; the bundled map leaves the region boundaries open. Sect. 7.1 runs on
# the same map with walls (static obstacles) that leave a 1 m door in each shared boundary.
HOUSE_WALLS = """
obstacle wall_bedroom_1 box (3.95, 0) (4.05, 1.5)
obstacle wall_bedroom_2 box (3.95, 2.5) (4.05, 4)
obstacle wall_bathroom_1 box (3.95, 4) (4.05, 5)
obstacle wall_bathroom_2 box (3.95, 6) (4.05, 7)
obstacle wall_living_1 box (5.95, 3) (6.05, 4.5)
obstacle wall_living_2 box (5.95, 5.5) (6.05, 7)
obstacle wall_kitchen_1 box (5.95, 0) (6.05, 1)
obstacle wall_kitchen_2 box (5.95, 2) (6.05, 3)
obstacle wall_between_1 box (6.05, 2.95) (9.5, 3.05)
obstacle wall_between_2 box (10.5, 2.95) (12, 3.05)
"""


def variant(example: str, build: Path, *, mission_extra: str = "", map_extra: str = "") -> Path:
    """A copy of a bundled example with lines added to its mission and its map."""
    src = EXAMPLES / example
    dst = build / f"{example}-variant"
    dst.mkdir(parents=True, exist_ok=True)
    for f in sorted(src.iterdir()):
        text = f.read_text(encoding="utf-8") if f.suffix in (".rml", ".rmap") else None
        if text is None:
            (dst / f.name).write_bytes(f.read_bytes())
            continue
        extra = mission_extra if f.suffix == ".rml" else map_extra
        (dst / f.name).write_text(text + extra, encoding="utf-8")
    return dst / f"{example}.rml"


def compile_variant(mission: Path, options: list[str], out: Path) -> dict:
    """`rmc compile` in its own process; its JSON summary plus the process's wall time."""
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "rmc", "compile", str(mission), "-o", str(out), "--json", *options],
                          capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"rmc compile {mission} {' '.join(options)} failed:\n{proc.stderr}")
    summary = json.loads(proc.stdout)
    summary["process_seconds"] = round(seconds, 1)
    return summary


def _run(job: tuple[str, int, dict]) -> dict:
    from rmc.runtime.simulator import simulate

    package, seed, options = job
    r = simulate(package, seed=seed, **options)
    return {"metrics": r.metrics, "events": r.events, "contacts": r.contacts, "robots": len(r.robots)}


def simulate_all(jobs: list[tuple[str, int, dict]], workers: int) -> list[dict]:
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(_run, jobs))


def experiment(mission: Path, variants: dict[str, list[str]], options: dict, seeds: list[int], build: Path,
               jobs: int) -> tuple[dict, dict, dict]:
    """Each variant compiled and simulated on the same seeds: (compile summaries, packages, runs)."""
    compiled, packages, runs = {}, {}, {}
    for name, flags in variants.items():
        out_dir = build / (mission.stem + "-" + name.replace(" ", "-"))
        compiled[name] = compile_variant(mission, flags, out_dir)
        packages[name] = str(out_dir / f"{compiled[name]['package']}")
        runs[name] = simulate_all([(packages[name], s, options) for s in seeds], jobs)
    return compiled, packages, runs


def totals(runs: list[dict]) -> dict:
    m = [r["metrics"] for r in runs]
    events = [e for r in runs for e in r["events"]]
    from rmc.runtime.simulator import SimulationSettings

    window = SimulationSettings().resolve_window
    cut_short = sum(1 for r in runs for e in r["events"]
                    if not e["resolved"] and e["time"] + window > r["metrics"]["duration"] + 1e-9)
    return {
        "cut_short": cut_short,
        "runs": len(m),
        "collisions": sum(x["collisions"] for x in m),
        "static_collisions": sum(x["static_collisions"] for x in m),
        "min_clearance": min((x["min_clearance"] for x in m if x["min_clearance"] is not None), default=None),
        "deadlocks": len(events),
        "resolved": sum(e["resolved"] for e in events),
        "answered": sum(e["answered"] for e in events),
        "unanswered_with_input": sum(1 for e in events if e["input"] is not None and not e["answered"]),
        "without_input": sum(1 for e in events if e["input"] is None),
        "violations": sum(x["assumption_violations"] for x in m),
        "goals": sum(x["goals_reached"] for x in m),
        "robot_hours": sum(x["duration"] * r["robots"] for x, r in zip(m, runs)) / 3600.0,
        "planner_ms_median": sorted(x["planner_ms_median"] for x in m)[len(m) // 2] if m else None,
    }


def figure(panels: list[tuple[str, int, dict, str]], path: Path, three_d: bool = False) -> None:
    """One run per panel (package, seed, options, title), re-simulated here (runs are deterministic)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rmc.runtime.simulator import draw, save, simulate

    fig = plt.figure(figsize=(5.2 * len(panels), 4.2))
    for i, (package, seed, options, title) in enumerate(panels, 1):
        ax = fig.add_subplot(1, len(panels), i, projection="3d" if three_d else None)
        draw(ax, simulate(package, seed=seed, **options), title)
    fig.tight_layout()
    save(fig, path)
    plt.close(fig)


def _row(name: str, t: dict) -> str:
    clearance = "-" if t["min_clearance"] is None else f"{t['min_clearance']:.3f}"
    return (f"| {name} | {t['runs']} | {t['collisions']} | {t['static_collisions']} | {clearance} | {t['deadlocks']} | "
            f"{t['resolved']} | {t['cut_short']} | {t['answered']} | {t['unanswered_with_input']} | "
            f"{t['without_input']} | {t['violations']} | {t['goals']} | {t['goals'] / t['robot_hours']:.1f} |")


COMPILE_HEADER = "| variant | strategy states | transitions | memory propositions | compile s |\n|---|---|---|---|---|"
PROPOSITIONS_HEADER = ("| dynamic obstacles | rmc propositions (paper's count) | rmc Boolean variables | realizable | "
                       "baseline propositions | baseline realizable | paper: ours | paper: baseline |\n"
                       "|---|---|---|---|---|---|---|---|")


def compile_row(name: str, s: dict) -> str:
    """A row of Fig. 1's compile table from an `rmc compile --json` summary; every column but the
    last (seconds) is deterministic (`tests/docs/test_docs_tables.py`)."""
    return (f"| {name} | {s['strategy_states']:,} | {s['strategy_transitions']:,} | {s['memory_propositions']} | "
            f"{s['process_seconds']} |")


def propositions_row(row: dict) -> str:
    """A row of Sect. 7.2's table from a row of `bench/propositions.py --json`."""
    yes = {True: "yes", False: "no", None: "-"}
    o, b, p = row["ours"], row["baseline"], row["paper"]
    return (f"| {row['obstacles']} | {o['propositions']} | {o['bits']} | {yes[o.get('realizable')]} | "
            f"{b['propositions']} | {yes[b.get('realizable')]} | {p['ours']} | "
            f"{p['baseline'] if p['baseline'] is not None else '-'} |")


HEADER = ("| variant | runs | collisions | static collisions | min clearance (m) | deadlocks | resolved | "
          "unresolved, run over first | answered | unanswered (red) | no input | assumption violations | "
          "goals reached | goals per robot-hour |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")


def resolved_share(t: dict) -> str:
    """"k of n resolved (p %)", and the share among the deadlocks whose window the run did not cut
    short (those the run could decide), when some were cut short."""
    def pct(a: int, b: int) -> str:
        return f"{100 * a / b:.0f} %" if b else "-"

    text = f"{t['resolved']} of {t['deadlocks']} resolved ({pct(t['resolved'], t['deadlocks'])})"
    decided = t["deadlocks"] - t["cut_short"]
    if t["cut_short"]:
        text += f"; {t['resolved']} of the {decided} whose window ended within the run ({pct(t['resolved'], decided)})"
    return text


def _ratio(a: int, b: int) -> str:
    return f"{a / b:.1f}×" if b else f"{a} (none without)"


def first_seed(runs: list[dict], seeds: list[int], test, what: str, quick: bool) -> int:
    """The first seed whose run has the property a figure's caption states (`what`). None is an error,
    never a silent fallback to a seed without it; `--quick` (a smoke test) warns and goes on."""
    for seed, r in zip(seeds, runs):
        if test(r):
            return seed
    message = f"bench/paper.py: no seed of {len(seeds)} has {what}; the figure would not show it"
    if not quick:
        raise SystemExit(message)
    print(message + " (--quick: seed 0 drawn)", file=sys.stderr)
    return seeds[0]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=10, help="initial conditions per experiment (default 10)")
    parser.add_argument("--jobs", type=int, default=2, help="simulation worker processes (default 2)")
    parser.add_argument("--out", default=str(REPO / "docs" / "paper.md"))
    parser.add_argument("--quick", action="store_true", help="2 seeds, short runs: checks the script only")
    args = parser.parse_args(argv)
    seeds = list(range(2 if args.quick else args.seeds))
    scale = 0.2 if args.quick else 1.0
    out = Path(args.out)
    figures = out.parent / FIGURES
    figures.mkdir(parents=True, exist_ok=True)
    build = Path(tempfile.mkdtemp(prefix="rmc-paper-"))
    started = time.perf_counter()
    report: list[str] = []

    # ---- Fig. 1: example 1 four ways
    # with a person who may stand in the passage (`dynamic obstacles`), as a blocker in the runs
    e1 = variant("example1", build, mission_extra="dynamic obstacles\n")
    e1_options = {"duration": 120.0 * scale, "obstacles": 1, "kind": "blocker"}
    e1_compiled, e1_pkgs, e1_runs = experiment(e1, VARIANTS, e1_options, seeds, build, args.jobs)
    stuck = first_seed(e1_runs["no resolution"], seeds, lambda r: bool(r["events"]),
                       "a deadlock sensed without resolution (Fig. 1b)", args.quick)
    figure([(e1_pkgs[n], stuck, e1_options, f"({c}) {n}, seed {stuck}") for c, n in zip(LETTERS, VARIANTS)],
           figures / "fig1.png")

    # ---- Sect. 7.1: garbage collection, 2 dynamic obstacles
    gc = variant("garbage_collection", build, map_extra=HOUSE_WALLS)
    gc_variants = {"no resolution": ["--no-deadlock-resolution"], "integrated": [],
                   "integrated, dead-end wait": ["--dead-end-wait"]}
    gc_options = {"duration": 300.0 * scale, "obstacles": 2, "kind": "cooperative"}
    gc_compiled, gc_pkgs, gc_runs = experiment(gc, gc_variants, gc_options, seeds, build, args.jobs)
    # the ceiling of the goals: the integrated package on the same seeds with no obstacle at all
    gc_free = simulate_all([(gc_pkgs["integrated"], s, {**gc_options, "obstacles": 0}) for s in seeds], args.jobs)
    subprocess.run([sys.executable, "-m", "rmc", "explain", str(gc), "--figure", str(figures / "fig3a.png")],
                   check=True, capture_output=True)
    resolved_seed = first_seed(gc_runs["integrated"], seeds, lambda r: any(e["resolved"] for e in r["events"]),
                               "a resolved deadlock in the house (Sect. 7.1)", args.quick)
    figure([(gc_pkgs["integrated"], resolved_seed, gc_options, f"integrated, seed {resolved_seed}")],
           figures / "garbage_run.png")

    # ---- Sect. 7.2: propositions
    props_json = build / "propositions.json"
    subprocess.run([sys.executable, str(REPO / "bench" / "propositions.py"), "--json", str(props_json)],
                   check=True, capture_output=True)
    props = json.loads(props_json.read_text())

    # ---- Sect. 7.3: quadrotors, one dynamic obstacle that blocks the opening
    qd = EXAMPLES / "quadrotors" / "quadrotors.rml"
    qd_options = {"duration": 90.0 * scale, "obstacles": 1, "kind": "blocker"}
    qd_variants = {"no resolution": ["--no-deadlock-resolution"], "integrated": [],   # no dead end there
                   "integrated, detour": ["--detour"]}
    qd_compiled, qd_pkgs, qd_runs = experiment(qd, qd_variants, qd_options, seeds, build, args.jobs)
    q_seed = first_seed(qd_runs["integrated"], seeds, lambda r: any(e["resolved"] for e in r["events"]),
                        "a resolved deadlock of the quadrotors (Sect. 7.3)", args.quick)
    figure([(qd_pkgs[n], q_seed, qd_options, f"{n}, seed {q_seed}") for n in qd_variants], figures / "fig4.png",
           three_d=True)

    # ---- the report
    w = report.append
    w("# The paper's experiments, reproduced\n")
    w("Generated by `python bench/paper.py` (do not edit by hand). "
      f"{len(seeds)} seeds per experiment; {time.perf_counter() - started:.0f} s on this machine. "
      "Paper: DeCastro, Alonso-Mora, Raman, Rus, Kress-Gazit, *Collision-Free Reactive Mission and Motion "
      "Planning for Multi-Robot Systems*, ISRR 2015, Sect. 7.\n")
    w("## Definitions\n")
    w("- **Collision**: two agents (robots, dynamic obstacles) whose *true* shapes overlap — centres closer than "
      "the sum of the true radii in 2D; overlapping enclosing cylinders (radius and height) in 3D — counted "
      "once per contact. **Static collision**: a robot's true shape leaving the regions (space covered by no "
      "region is not navigable) or entering a static obstacle. **Clearance**: the least surface distance "
      "between two agents over a run.")
    w("- **Deadlock**: sensed by the controller (`rmc.runtime.deadlock`): a robot the strategy sends to another "
      "region whose speed stays below 10% of its top speed for 3 s; such a robot within 1 m of another robot "
      "as slow (stuck too, held in its region by the strategy, or queuing) is in pairwise deadlock with it. Sensed again while nothing changes, it is the same deadlock. **Answered**: the "
      "deadlock input was raised and the strategy took a transition for it (it redirected a robot). "
      "**Unanswered (red)**: the input was raised but the strategy has no transition for it — the mined "
      "assumptions promise it does not happen there (red transitions of Fig. 3a). **No input**: the "
      "compiled mission has no deadlock input for it (compiled without deadlock resolution, or a singleton "
      "deadlock in a mission without `dynamic obstacles`). **Resolved**: within 60 s a robot of the deadlock "
      "entered the region the strategy sent it to, other than the one it was stuck in. **Unresolved, run over "
      "first**: not resolved, sensed less than 60 s before the run ended (the window was cut short).")
    w("- **Goals reached**: system liveness goals met, counted when the strategy's goal index advances.")
    w("- **Obstacle models** (`rmc.runtime.simulator`): *cooperative* obstacles walk random routes through the "
      "map's doorways, planned with the same local planner as the robots (reciprocal avoidance), as in the "
      "paper's experiments; *blocker*s walk to the map's narrowest passage (the thinnest region with two or "
      "more neighbours), stand there 40 s (where they stalled, when robots keep them from its middle), then "
      "walk on at constant velocity, waiting for a robot in their way (within 1 m ahead, less than 0.5 m beside "
      "their path). An obstacle stalled on its way for 3 s turns to the route leading farthest "
      "from the robots. Obstacles move at 60% of the "
      "slowest robot's top speed and are reported to the controller with a 0.1 m sensing margin.")
    w("- **Changed since the runs of runtime 3daf40a** (the numbers then, for comparison): a blocker waited "
      "for any robot within 1 m that it came closer to, also one beside its path, and robots kept to "
      "obstacles that do not cooperate the kinematic stopping distance v²/(2a) + v·dt, about half of what "
      "their closed loop needs. Then: Fig. 1 (c) 0 collisions, 78 of 83 deadlocks resolved, 41 goals; the "
      "house, integrated, 2 of 2 resolved, 44 goals; the quadrotors, integrated, 14 of 14 resolved, "
      "1 collision (a quadrotor following a blocker that stopped dead).\n")

    w("## Fig. 1: Example 1 four ways\n")
    w("Two holonomic robots swap G1 and G2 (`examples/example1` with `dynamic obstacles` added), and one "
      f"blocker that walks to the passage and stands there 40 s; {e1_options['duration']:g} s per run. "
      "(a) the separation baseline of Fig. 1a (no two agents in one region; obstacles not modelled), "
      "(b) the local planner without deadlock resolution (Fig. 1b), (c) integrated (Fig. 1c), (d) integrated with "
      "the detour (`--detour`, docs/deadlock.md: a robot that backs off into a region leaves it by another exit).\n")
    w(HEADER)
    for name in VARIANTS:
        w(_row(f"({LETTERS[list(VARIANTS).index(name)]}) {name}", totals(e1_runs[name])))
    w("\nDeadlocks: " + "; ".join(f"({LETTERS[list(VARIANTS).index(n)]}) {resolved_share(totals(e1_runs[n]))}"
                                for n in VARIANTS) + ".\n")
    w(COMPILE_HEADER)
    for name, s in e1_compiled.items():
        w(compile_row(name, s))
    w(f"\n![Fig. 1](figures/fig1.png)\n\nSeed {stuck}: the first seed whose run without resolution has a "
      "sensed deadlock (crosses: sensed deadlocks, green resolved, red not).\n")

    w("## Sect. 7.1: garbage collection with two dynamic obstacles\n")
    gi = gc_compiled["integrated"]
    w(f"Two humanoids (0.1 m/s), {len(seeds)} initial conditions × 2 cooperative dynamic obstacles, "
      f"{gc_options['duration']:g} s per run; the same seeds without deadlock resolution. The map is "
      "`examples/garbage_collection/house.rmap` with walls that leave a 1 m door in every shared "
      "boundary (the house of Fig. 3a has doors; `HOUSE_WALLS` in `bench/paper.py`).\n")
    gw = gc_compiled["integrated, dead-end wait"]
    w("| | rmc | rmc, dead-end wait | paper |\n|---|---|---|---|")
    w(f"| synthesis (compile, revise, recovering strategy, checked) | {gi['process_seconds']} s | "
      f"{gw['process_seconds']} s | 84 s |")
    w(f"| automaton states | {gi['strategy_states']:,} | {gw['strategy_states']:,} | 5,836 |")
    w(f"| memory propositions | {gi['memory_propositions']} | {gw['memory_propositions']} | 4 |")
    w(f"| mined assumptions | {len(gi['revisions'])} | {len(gw['revisions'])} | (Fig. 3a) |")
    w(f"| forbidden fraction (`docs/deadlock.md`) | {gi['forbidden_fraction']} | {gw['forbidden_fraction']} | - |")
    w("")
    w(HEADER)
    for name in gc_variants:
        w(_row(name, totals(gc_runs[name])))
    free = totals(gc_free)
    w(_row("integrated, no obstacles (ceiling)", free))
    t, tw, t0 = (totals(gc_runs[n]) for n in ("integrated", "integrated, dead-end wait", "no resolution"))
    w(f"\nPaper: 0 collisions, 47 of 51 deadlocks resolved, the rest on red transitions. rmc: {t['collisions']} "
      f"collisions, {resolved_share(t)}, {t['unanswered_with_input']} on red "
      f"transitions, {_ratio(t['goals'], t0['goals'])} the goals of the run without resolution; with the "
      f"dead-end wait {resolved_share(tw)}, {tw['unanswered_with_input']} on red "
      f"transitions, {_ratio(tw['goals'], t0['goals'])} the goals. With no obstacle at all the robots reach "
      f"{free['goals']} goals on the same seeds ({_ratio(free['goals'], t0['goals'])} the run without "
      "resolution): no resolution can reach more than that ceiling.\n")
    w("Per seed (integrated):\n")
    w("| seed | collisions | min clearance | deadlocks | resolved | answered | goals |\n|---|---|---|---|---|---|---|")
    for seed, r in zip(seeds, gc_runs["integrated"]):
        m = r["metrics"]
        w(f"| {seed} | {m['collisions']} | {m['min_clearance']} | {m['deadlocks']} | {m['deadlocks_resolved']} | "
          f"{m['deadlocks_answered']} | {m['goals_reached']} |")
    w("\nMined assumptions (Fig. 3a: red not allowed, yellow allowed in part, green allowed):\n")
    for text in gi["revisions"]:
        w(f"- {text['text']}")
    w("\nWith the dead-end wait:\n")
    for text in gw["revisions"]:
        w(f"- {text['text']}")
    w("\n![Fig. 3a](figures/fig3a.png)\n")
    w(f"![garbage run](figures/garbage_run.png)\n\nSeed {resolved_seed}, integrated.\n")

    w("## Sect. 7.2: propositions against the number of dynamic obstacles\n")
    w(PROPOSITIONS_HEADER)
    for row in props:
        w(propositions_row(row))
    w("\nrmc's encoding does not depend on the number of obstacles; `docs/deadlock.md` explains the "
      "difference in counts (the paper counts no memories; its baseline leaves out the garbage propositions).\n")

    w("## Sect. 7.3: quadrotors in the two-floor workspace\n")
    w(f"Two quadrotors and one dynamic obstacle (a blocker that stands in the vertical opening), "
      f"{qd_options['duration']:g} s per run.\n")
    w(HEADER)
    for name in qd_variants:
        w(_row(name, totals(qd_runs[name])))
    w("")
    w("| variant | strategy states | memory propositions | mined assumptions | compile s |\n|---|---|---|---|---|")
    for name, s in qd_compiled.items():
        w(f"| {name} | {s['strategy_states']:,} | {s['memory_propositions']} | {len(s['revisions'])} | "
          f"{s['process_seconds']} |")
    w(f"\n![Fig. 4](figures/fig4.png)\n\nSeed {q_seed}.\n")
    qt, qdt = totals(qd_runs["integrated"]), totals(qd_runs["integrated, detour"])
    w(f"With resolution {resolved_share(qt)}, {qt['answered']} answered by "
      f"the strategy and {qt['unanswered_with_input']} on red transitions; with the detour {resolved_share(qdt)}, "
      f"{qdt['unanswered_with_input']} on red transitions. Which transitions are red is the "
      "revision's choice: a blocker standing in the opening meets a quadrotor on a red transition where the "
      "mined assumptions forbid that deadlock, and the paper's run (the blocked robot takes the stairs "
      "instead) happens only where it is allowed. The mined assumptions:\n")
    for text in qd_compiled["integrated"]["revisions"]:
        w(f"- {text['text']}")
    w("\nWith the detour:\n")
    for text in qd_compiled["integrated, detour"]["revisions"]:
        w(f"- {text['text']}")
    w("")
    out.write_text("\n".join(report) + "\n", encoding="utf-8")
    print(f"wrote {out} and {figures}/ in {time.perf_counter() - started:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
