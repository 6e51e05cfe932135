"""Assumption revision on the repository's missions: the "Results" table of docs/deadlock.md.

    python bench/revision.py [--markdown] [--json OUT] [MISSION ...]
    python bench/revision.py --rules

For each mission (default: `tests/data/corridor` with and without obstacles and every example), in
this process: realizability before and after Algorithm 1, the mined assumptions (`never` / `again`),
the iterations, the forbidden fraction and the revision time. `--markdown` prints the table as
docs/deadlock.md has it; every column but the time is deterministic, and
`tests/docs/test_docs_tables.py` recomputes them for the small missions and compares with the docs.

`--rules` compares Eq. (2) with the dead-end wait (`--dead-end-wait`) and the detour (`--detour`) on the
corridor and on the missions of `bench/paper.py` (the table of docs/deadlock.md, "The detour").
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
MISSIONS = {
    "tests/data/corridor/corridor.rml": "one robot, two rooms, one corridor",
    "tests/data/corridor/corridor_no_obstacles.rml": "the same without `dynamic obstacles`",
    "examples/example1/example1.rml": "two robots, two routes",
    "examples/quadrotors/quadrotors.rml": "two floors, two routes",
    "examples/garbage_collection/garbage_collection.rml": "Sect. 7.1",
    "examples/ring5/ring5.rml": "the authors' ring",
    "tests/data/five_rooms/five_rooms.rml": "two robots, five rooms, three sensors, four patrol goals",
}
HEADER = ("| mission | before | after | mined (never / again) | iterations | forbidden fraction | revision s |\n"
          "|---|---|---|---|---|---|---|")
RULES = {"Eq. (2)": {}, "dead-end wait": {"dead_end_wait": True}, "detour": {"detour": True}}   # -> passes
RULE_MISSIONS = {       # the table's first cell -> the mission
    "`tests/data/corridor`": "tests/data/corridor/corridor.rml",
    "`examples/garbage_collection` (walled house of `bench/paper.py`)": "walled house",
    "`examples/example1` (with `dynamic obstacles`, as in `bench/paper.py`)": "example1 with obstacles",
    "`examples/quadrotors`": "examples/quadrotors/quadrotors.rml",
}
RULES_HEADER = ("| mission | rule | mined (never / again) | forbidden fraction |\n"
                "|---|---|---|---|")


def _variant(name: str, build: Path) -> Path:
    """The missions of `bench/paper.py`: the garbage collection on the map with walls and doors, and
    example1 with `dynamic obstacles`."""
    spec = importlib.util.spec_from_file_location("bench_paper", REPO / "bench" / "paper.py")
    paper = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(paper)
    if name == "walled house":
        return paper.variant("garbage_collection", build, map_extra=paper.HOUSE_WALLS)
    return paper.variant("example1", build, mission_extra="dynamic obstacles\n")


def measure(path: str | Path, *, dead_end_wait: bool = False, detour: bool = False) -> dict:
    """Revise one mission (the repository's copy of `rmc` on the path), with Eq. (2)'s rule, the
    dead-end wait or the detour."""
    from rmc.compiler.frontend.driver import compile_spec
    from rmc.compiler.passes import default_pipeline
    from rmc.compiler.revision.revise import NEVER, revise

    passes = default_pipeline(dead_end_wait=dead_end_wait, detour=detour)
    revision = revise(compile_spec(REPO / path, passes=passes).spec)
    never = sum(a.kind == NEVER for a in revision.assumptions)
    return {"mission": path, "before": revision.realizable_before, "after": revision.realizable,
            "mined": len(revision.assumptions), "never": never, "again": len(revision.assumptions) - never,
            "iterations": revision.iterations,
            "forbidden_fraction": None if revision.forbidden is None else round(revision.forbidden.fraction, 2),
            "seconds": round(revision.seconds, 1)}


def _verdict(ok: bool) -> str:
    return "realizable" if ok else "unrealizable"


def row(r: dict) -> str:
    """One row of the table; the deterministic columns come first (see `tests/docs/test_docs_tables.py`)."""
    what = MISSIONS.get(r["mission"])
    name = f"`{r['mission']}`" + (f" ({what})" if what else "")
    return (f"| {name} | {_verdict(r['before'])} | {_verdict(r['after'])} | {r['mined']} ({r['never']} / "
            f"{r['again']}) | {r['iterations']} | {_fraction(r)} | {r['seconds']:.1f} |")


def _fraction(r: dict) -> str:
    return "—" if r["forbidden_fraction"] is None else f"{r['forbidden_fraction']:.2f}"


def rule_rows(mission: str, build: Path) -> list[str]:
    """The rows of the rules table for one mission of `RULE_MISSIONS`, one per rule of `RULES` (the
    mission named in the first)."""
    path = RULE_MISSIONS[mission]
    if not path.endswith(".rml"):
        path = _variant(path, build)
    rows = []
    for k, (rule, options) in enumerate(RULES.items()):
        r = measure(path, **options)
        first = "| |" if k else f"| {mission} |"
        rows.append(f"{first} {rule} | {r['mined']} ({r['never']} / {r['again']}) | {_fraction(r)} |")
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("missions", nargs="*", help="mission files relative to the repository")
    parser.add_argument("--markdown", action="store_true", help="print the table of docs/deadlock.md")
    parser.add_argument("--json", metavar="OUT", help="write the rows as JSON")
    parser.add_argument("--rules", action="store_true",
                        help="Eq. (2) against the dead-end wait and the detour (the table of docs/deadlock.md, \"The detour\")")
    args = parser.parse_args(argv)
    if args.rules:
        print(RULES_HEADER)
        with tempfile.TemporaryDirectory(prefix="rmc-rules-") as build:
            for mission in RULE_MISSIONS:
                for line in rule_rows(mission, Path(build)):
                    print(line, flush=True)
        return 0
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
