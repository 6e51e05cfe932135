"""The benchmark corpora of ../shared: realizability equals slugs's answers in `expected.tsv`, and every
machine extracted from a small file passes the independent checker.

Rows with `ci == yes` (the deadlock corpus has no `ci` column: its rows count when slugs needs under a
second), with the slugs options of the row (`--sysInitRoboticsSemantics` is `robotics_init`). Machines
are extracted where slugs listed an explicit strategy (its state count is in the row). Skips without
../shared.
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from rmc.compiler.frontend.parser.slugsin import read_slugsin_file
from rmc.compiler.synth import synthesize
from rmc.compiler.synth.check import check
from conftest import SHARED

CORPORA = ("slugs", "deadlock")


def rows(shared: Path) -> list[tuple[Path, bool, bool, bool]]:
    """(file, robotics_init, realizable, slugs extracted a machine) of every CI row."""
    out = []
    for corpus in CORPORA:
        table = shared / "benchmarks" / corpus / "expected.tsv"
        if not table.is_file():
            continue
        with table.open() as f:
            for row in csv.DictReader(f, delimiter="\t"):
                if row["realizable"] not in ("yes", "no"):
                    continue
                if "ci" in row:
                    small = row["ci"] == "yes"
                    listed = (row.get("slugs_strategy_states") or "").isdigit()
                else:
                    small = listed = float(row["slugs_seconds"]) < 1.0
                if small:
                    robotics = "--sysInitRoboticsSemantics" in (row.get("slugs_options") or "")
                    out.append((table.parent / row["file"], robotics, row["realizable"] == "yes", listed))
    return out


def _name(case) -> str:
    path, robotics = case[0], case[1]
    return f"{path.parent.name}/{path.name}{' (robotics)' if robotics else ''}"


CASES = rows(SHARED) if SHARED.is_dir() else []


def test_realizability_matches_slugs(shared):
    assert len(CASES) > 80
    wrong = []
    for path, robotics, expected, _ in CASES:
        result = synthesize(read_slugsin_file(path), robotics_init=robotics)
        if result.realizable != expected:
            wrong.append(f"{_name((path, robotics))}: expected {'realizable' if expected else 'unrealizable'}")
    assert not wrong, "\n".join(wrong)


LISTED = [c for c in CASES if c[3]] or [pytest.param(None, marks=pytest.mark.skip(
    reason="../shared is not available (a user's clone has none)"))]


@pytest.mark.parametrize("case", LISTED, ids=lambda c: _name(c) if c else "no-corpus")
def test_corpus_machines_pass_the_checker(case):
    path, robotics, expected, _ = case
    result = synthesize(read_slugsin_file(path), robotics_init=robotics, strategy=True, counterstrategy=True)
    assert result.realizable == expected
    machine = result.strategy if expected else result.counterstrategy
    assert machine is not None and len(machine) > 0 and machine.initial
    check(machine).raise_if_failed()


@pytest.mark.parametrize("name, robotics", [
    ("slugs/orig/firefighting.slugsin", False),
    ("slugs/ltlmop/two_robot_negotiation__city__full__alice__alice_stayInPlace.slugsin", True),
    ("slugs/orig/unrealizable1.slugsin", False),
    ("slugs/orig/semantics_diference.slugsin", True),
])
def test_machines_on_corpus_files(shared, name, robotics):
    """Small corpus files: the extracted machine's shape, and the checker's verdict."""
    spec = read_slugsin_file(shared / "benchmarks" / name)
    result = synthesize(spec, robotics_init=robotics, strategy=True, counterstrategy=True)
    machine = result.strategy if result.realizable else result.counterstrategy
    assert machine is not None and len(machine) > 0 and machine.initial
    assert all(0 <= s < len(machine) for n in machine.nodes for s in n.successors)
    check(machine).raise_if_failed()
