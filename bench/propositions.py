"""The table of Sect. 7.2: propositions and realizability against the number of dynamic obstacles.

    python bench/propositions.py [--markdown] [--no-synthesis] [--mission FILE] [--obstacles 0,1,2,3,8]
                                 [--json OUT]

For the garbage-collection example (default), rmc's deadlock encoding (`add-deadlock-memory`, with
revision) beside the separation baseline of Fig. 1a (`--baseline separation --obstacles k`: no local
planner, agents never share a region, k obstacles modelled as region inputs). Counts are given two
ways: Boolean variables of the BDD encoding (enumerations in binary, what rmc solves), and
propositions as the paper counts them (one per region for each region variable, as LTLMoP's one-hot
encoding; Booleans one each), beside the paper's numbers. rmc's encoding does not depend on the number
of obstacles, so it is built and revised once.

`--markdown` prints the table as docs/deadlock.md has it. The counts need only the front end (a
second for all rows); the realizability columns need a revision of rmc's spec and one synthesis per
baseline, which `--no-synthesis` leaves out (printed as `-`). `tests/docs/test_docs_bench_tables.py`
recomputes the columns and compares them with the docs.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
MISSION = REPO / "examples" / "garbage_collection" / "garbage_collection.rml"
OBSTACLES = (0, 1, 2, 3, 8)

PAPER = {"ours": 29, "baseline": {0: 20, 1: 25, 2: 30, 3: 35, 8: 80}}

HEADER = ("| obstacles | rmc bits | rmc props | rmc realizable | baseline bits | baseline props | "
          "baseline realizable | paper rmc | paper baseline |\n"
          "|---|---|---|---|---|---|---|---|---|")


def counts(spec) -> dict:
    bits = sum(v.bits for v in spec.variables)
    one_hot = sum(1 if v.is_bool else len(v.domain) for v in spec.variables)
    memory = sum(len(r.memory) for r in spec.motion.robots)
    return {"bits": bits, "propositions": one_hot, "memory": memory}


def measure_ours(mission: str | Path = MISSION, decide: bool = True) -> dict:
    """rmc's encoding of the mission: its counts and, with `decide`, its realizability before and after
    revision (None without)."""
    from rmc.compiler.frontend.driver import compile_spec
    from rmc.compiler.revision.revise import revise

    t0 = time.perf_counter()
    ours = compile_spec(mission)
    result = {"mission": ours.mission.name, **counts(ours.spec), "realizable_before_revision": None,
              "realizable": None, "revisions": None}
    if decide:
        revision = revise(ours.spec)
        result.update(realizable_before_revision=revision.realizable_before, realizable=revision.realizable,
                      revisions=len(revision.assumptions))
    result["seconds"] = round(time.perf_counter() - t0, 2)
    return result


def measure_baseline(k: int, mission: str | Path = MISSION, decide: bool = True) -> dict:
    """The separation baseline with k obstacles: its counts and, with `decide`, its realizability."""
    from rmc.compiler.frontend.driver import compile_spec
    from rmc.compiler.frontend.lower import LowerOptions
    from rmc.compiler.passes import default_pipeline
    from rmc.compiler.synth import synthesize

    t0 = time.perf_counter()
    base = compile_spec(mission, LowerOptions(deadlock_resolution=False), passes=default_pipeline("separation", k))
    realizable = synthesize(base.spec).realizable if decide else None
    return {**counts(base.spec), "realizable": realizable, "seconds": round(time.perf_counter() - t0, 2)}


def measure(ks=OBSTACLES, mission: str | Path = MISSION, decide: bool = True) -> list[dict]:
    """One row per obstacle count: rmc's encoding (the same in every row), the baseline, the paper's."""
    ours = measure_ours(mission, decide)
    return [{"obstacles": k, "ours": ours, "baseline": measure_baseline(k, mission, decide),
             "paper": {"ours": PAPER["ours"], "baseline": PAPER["baseline"].get(k)}} for k in ks]


def _cell(value) -> str:
    """A cell: yes / no for a verdict, `-` for what was not decided or has no number."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    return str(value)


def row(r: dict) -> str:
    """One row of the table of docs/deadlock.md."""
    o, b, p = r["ours"], r["baseline"], r["paper"]
    cells = [r["obstacles"], o["bits"], o["propositions"], o["realizable"], b["bits"], b["propositions"],
             b["realizable"], p["ours"], p["baseline"]]
    return "| " + " | ".join(_cell(c) for c in cells) + " |"


def _text(rows: list[dict]) -> str:
    o = rows[0]["ours"]
    lines = []
    if o["realizable"] is not None:
        lines.append(f"{o['mission']}: rmc's encoding has {o['memory']} memory propositions; "
                     f"{'realizable' if o['realizable'] else 'unrealizable'} after {o['revisions']} mined "
                     f"assumptions ({'realizable' if o['realizable_before_revision'] else 'unrealizable'} "
                     f"before), {o['seconds']} s")
    header = (f"{'obstacles':>9} | {'ours bits':>9} {'props':>5} {'real.':>5} | "
              f"{'baseline bits':>13} {'props':>5} {'real.':>5} | {'paper ours':>10} {'paper baseline':>14}")
    lines += [header, "-" * len(header)]
    for r in rows:
        o, b, p = r["ours"], r["baseline"], r["paper"]
        lines.append(f"{r['obstacles']:>9} | {o['bits']:>9} {o['propositions']:>5} {_cell(o['realizable']):>5} | "
                     f"{b['bits']:>13} {b['propositions']:>5} {_cell(b['realizable']):>5} | "
                     f"{p['ours']:>10} {_cell(p['baseline']):>14}")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--mission", default=str(MISSION))
    parser.add_argument("--obstacles", default=",".join(map(str, OBSTACLES)), help="comma-separated obstacle counts")
    parser.add_argument("--markdown", action="store_true", help="print the table of docs/deadlock.md")
    parser.add_argument("--no-synthesis", action="store_true",
                        help="only the counts (front end); realizability is not decided")
    parser.add_argument("--json", metavar="OUT", help="write the table as JSON")
    args = parser.parse_args(argv)
    ks = [int(k) for k in args.obstacles.split(",")]

    rows = measure(ks, args.mission, decide=not args.no_synthesis)
    print("\n".join([HEADER, *map(row, rows)]) if args.markdown else _text(rows))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2, sort_keys=True) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
