"""Realizability on the benchmark corpora of ../shared equals slugs's answers in `expected.tsv`.

Every row with `ci == yes` (the deadlock corpus has no `ci` column: all its rows count), with the
slugs options of the row (`--sysInitRoboticsSemantics` is `robotics_init`). Skips without ../shared.
"""

from __future__ import annotations

import csv
import time
from pathlib import Path

import pytest

from rmc.compiler.parser.slugsin import read_slugsin_file
from rmc.compiler.synth import synthesize

CORPORA = ("slugs", "deadlock")
BUDGET_SECONDS = 60.0


def rows(shared: Path) -> list[tuple[Path, bool, bool]]:
    out = []
    for corpus in CORPORA:
        table = shared / "benchmarks" / corpus / "expected.tsv"
        with table.open() as f:
            for row in csv.DictReader(f, delimiter="\t"):
                if (row.get("ci") or "yes") != "yes" or row["realizable"] not in ("yes", "no"):
                    continue
                robotics = "--sysInitRoboticsSemantics" in (row.get("slugs_options") or "")
                out.append((table.parent / row["file"], robotics, row["realizable"] == "yes"))
    return out


def test_realizability_matches_slugs(shared):
    cases = rows(shared)
    assert len(cases) > 90
    started = time.perf_counter()
    wrong = []
    for path, robotics, expected in cases:
        result = synthesize(read_slugsin_file(path), robotics_init=robotics)
        if result.realizable != expected:
            wrong.append(f"{path.relative_to(shared)}{' (robotics)' if robotics else ''}: "
                         f"expected {'realizable' if expected else 'unrealizable'}")
    elapsed = time.perf_counter() - started
    assert not wrong, "\n".join(wrong)
    assert elapsed < BUDGET_SECONDS, f"the corpus took {elapsed:.1f} s"


@pytest.mark.parametrize("name, robotics", [
    ("slugs/orig/firefighting.slugsin", False),
    ("slugs/ltlmop/two_robot_negotiation__city__full__alice__alice_stayInPlace.slugsin", True),
    ("slugs/orig/unrealizable1.slugsin", False),
    ("slugs/orig/semantics_diference.slugsin", True),
])
def test_machines_on_corpus_files(shared, name, robotics):
    """Small corpus files: the extracted machine's size and shape (checked by the checker later)."""
    spec = read_slugsin_file(shared / "benchmarks" / name)
    result = synthesize(spec, robotics_init=robotics, strategy=True, counterstrategy=True)
    machine = result.strategy if result.realizable else result.counterstrategy
    assert machine is not None and len(machine) > 0 and machine.initial
    assert all(0 <= s < len(machine) for n in machine.nodes for s in n.successors)
