"""Assumption revision on the repository's missions: the "Results" table of docs/deadlock.md.

    python bench/revision.py [--markdown] [--json OUT] [MISSION ...]

For each mission (default: `tests/data/corridor` with and without obstacles and every example), in
this process: realizability before and after Algorithm 1, the mined assumptions (`never` / `again`),
the iterations, the forbidden fraction and the revision time. `--markdown` prints the table as
docs/deadlock.md has it; every column but the time is deterministic, and
`tests/test_docs_tables.py` recomputes them for the small missions and compares with the docs.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
MISSIONS = {
    "tests/data/corridor/corridor.rml": "one robot, two rooms, one corridor",
    "tests/data/corridor/corridor_no_obstacles.rml": "the same without `dynamic obstacles`",
    "examples/example1/example1.rml": "two robots, two routes",
    "examples/quadrotors/quadrotors.rml": "two floors, two routes",
    "examples/garbage_collection/garbage_collection.rml": "Sect. 7.1",
    "examples/ring5/ring5.rml": "the authors' ring",
}
HEADER = ("| mission | before | after | mined (never / again) | iterations | forbidden fraction | revision s |\n"
          "|---|---|---|---|---|---|---|")


def measure(path: str) -> dict:
    """Revise one mission (the repository's copy of `rmc` on the path)."""
    from rmc.compiler.driver import compile_spec
    from rmc.compiler.revise import NEVER, revise

    revision = revise(compile_spec(REPO / path).spec)
    never = sum(a.kind == NEVER for a in revision.assumptions)
    return {"mission": path, "before": revision.realizable_before, "after": revision.realizable,
            "mined": len(revision.assumptions), "never": never, "again": len(revision.assumptions) - never,
            "iterations": revision.iterations,
            "forbidden_fraction": None if revision.forbidden is None else round(revision.forbidden.fraction, 2),
            "seconds": round(revision.seconds, 1)}


def _verdict(ok: bool) -> str:
    return "realizable" if ok else "unrealizable"


def row(r: dict) -> str:
    """One row of the table; the deterministic columns come first (see `tests/test_docs_tables.py`)."""
    what = MISSIONS.get(r["mission"])
    name = f"`{r['mission']}`" + (f" ({what})" if what else "")
    fraction = "—" if r["forbidden_fraction"] is None else f"{r['forbidden_fraction']:.2f}"
    return (f"| {name} | {_verdict(r['before'])} | {_verdict(r['after'])} | {r['mined']} ({r['never']} / "
            f"{r['again']}) | {r['iterations']} | {fraction} | {r['seconds']:.1f} |")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("missions", nargs="*", help="mission files relative to the repository")
    parser.add_argument("--markdown", action="store_true", help="print the table of docs/deadlock.md")
    parser.add_argument("--json", metavar="OUT", help="write the rows as JSON")
    args = parser.parse_args(argv)
    rows = []
    for path in args.missions or list(MISSIONS):
        rows.append(measure(path))
        if not args.markdown:
            print(json.dumps(rows[-1]), flush=True)
    if args.markdown:
        print(HEADER)
        for r in rows:
            print(row(r))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
