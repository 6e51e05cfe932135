"""The table of Sect. 7.2: propositions and realizability against the number of dynamic obstacles.

    python bench/propositions.py [--mission FILE] [--obstacles 0,1,2,3,8] [--json OUT]

For the garbage-collection example (default), rmc's deadlock encoding (`add-deadlock-memory`, with
revision) beside the separation baseline of Fig. 1a (`--baseline separation --obstacles k`: no local
planner, agents never share a region, k obstacles modelled as region inputs). Counts are given two
ways: Boolean variables of the BDD encoding (enumerations in binary, what rmc solves), and
propositions as the paper counts them (one per region for each region variable, as LTLMoP's one-hot
encoding; Booleans one each), beside the paper's numbers. rmc's encoding does not depend on the number
of obstacles, so it is built and revised once.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent

PAPER = {"ours": 29, "baseline": {0: 20, 1: 25, 2: 30, 3: 35, 8: 80}}


def counts(spec) -> dict:
    bits = sum(v.bits for v in spec.variables)
    one_hot = sum(1 if v.is_bool else len(v.domain) for v in spec.variables)
    memory = sum(len(r.memory) for r in spec.motion.robots)
    return {"bits": bits, "propositions": one_hot, "memory": memory}


def main(argv=None) -> int:
    from rmc.compiler.driver import compile_spec
    from rmc.compiler.lower import LowerOptions
    from rmc.compiler.passes import default_pipeline
    from rmc.compiler.revise import revise
    from rmc.compiler.synth import synthesize

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--mission", default=str(REPO / "examples" / "garbage_collection" / "garbage_collection.rml"))
    parser.add_argument("--obstacles", default="0,1,2,3,8", help="comma-separated obstacle counts")
    parser.add_argument("--json", metavar="OUT", help="write the table as JSON")
    args = parser.parse_args(argv)
    ks = [int(k) for k in args.obstacles.split(",")]

    t0 = time.perf_counter()
    ours = compile_spec(args.mission)
    revision = revise(ours.spec)
    ours_row = {**counts(ours.spec), "realizable_before_revision": revision.realizable_before,
                "realizable": revision.realizable, "revisions": len(revision.assumptions),
                "seconds": round(time.perf_counter() - t0, 2)}
    rows = []
    for k in ks:
        t0 = time.perf_counter()
        base = compile_spec(args.mission, LowerOptions(deadlock_resolution=False),
                            passes=default_pipeline("separation", k))
        realizable = synthesize(base.spec).realizable
        rows.append({"obstacles": k, "baseline": {**counts(base.spec), "realizable": realizable,
                                                  "seconds": round(time.perf_counter() - t0, 2)},
                     "ours": ours_row, "paper": {"ours": PAPER["ours"], "baseline": PAPER["baseline"].get(k)}})

    print(f"{ours.mission.name}: rmc's encoding has {ours_row['memory']} memory propositions; "
          f"realizable after {ours_row['revisions']} mined assumptions "
          f"({'unrealizable' if not ours_row['realizable_before_revision'] else 'realizable'} before), "
          f"{ours_row['seconds']} s")
    header = (f"{'obstacles':>9} | {'ours bits':>9} {'props':>5} {'real.':>5} | "
              f"{'baseline bits':>13} {'props':>5} {'real.':>5} | {'paper ours':>10} {'paper baseline':>14}")
    print(header)
    print("-" * len(header))
    yes = {True: "yes", False: "no"}
    for row in rows:
        o, b, p = row["ours"], row["baseline"], row["paper"]
        print(f"{row['obstacles']:>9} | {o['bits']:>9} {o['propositions']:>5} {yes[o['realizable']]:>5} | "
              f"{b['bits']:>13} {b['propositions']:>5} {yes[b['realizable']]:>5} | "
              f"{p['ours']:>10} {p['baseline'] if p['baseline'] is not None else '-':>14}")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2, sort_keys=True) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
