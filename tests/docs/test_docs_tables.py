"""The tables of docs/ that a script writes stay what the script computes now: every deterministic
column is recomputed for the small missions and compared with the docs (times are not compared)."""

from __future__ import annotations

import pytest

from conftest import REPO, bench_script, doc_table


def _without_time(line: str) -> str:
    return line.rsplit("|", 2)[0]


revision = bench_script("revision")
DOC = (REPO / "docs" / "deadlock.md").read_text(encoding="utf-8").splitlines()


def test_the_results_table_is_the_scripts():
    start = DOC.index(revision.HEADER.splitlines()[0])
    assert DOC[start + 1] == revision.HEADER.splitlines()[1]
    rows = [line for line in DOC[start + 2:start + 2 + len(revision.MISSIONS)]]
    assert [r.split("`")[1] for r in rows] == list(revision.MISSIONS), "one row per mission, in order"


@pytest.mark.parametrize("mission", ["tests/data/corridor/corridor.rml",
                                     "tests/data/corridor/corridor_no_obstacles.rml",
                                     "examples/example1/example1.rml", "examples/ring5/ring5.rml",
                                     "tests/data/five_rooms/five_rooms.rml"])
def test_the_results_table_has_todays_deterministic_columns(mission):
    documented = next(line for line in DOC if line.startswith(f"| `{mission}`"))
    assert _without_time(revision.row(revision.measure(mission))) == _without_time(documented)


def test_the_rules_table_has_todays_corridor_rows(tmp_path):
    """The table of the rules (docs/deadlock.md, "The detour"): its header, its missions, and the
    corridor's row for each rule."""
    start = DOC.index(revision.RULES_HEADER.splitlines()[0])
    assert DOC[start + 1] == revision.RULES_HEADER.splitlines()[1]
    per = len(revision.RULES)
    rows = DOC[start + 2:start + 2 + per * len(revision.RULE_MISSIONS)]
    assert [r.split(" | ")[0][2:] for r in rows[::per]] == list(revision.RULE_MISSIONS), "a row per rule"
    assert [r.split(" | ")[1] for r in rows] == list(revision.RULES) * len(revision.RULE_MISSIONS)
    corridor = next(iter(revision.RULE_MISSIONS))
    assert revision.rule_rows(corridor, tmp_path) == rows[:per]


paper = bench_script("paper")
propositions = bench_script("propositions")
PAPER_DOC = (REPO / "docs" / "paper.md").read_text(encoding="utf-8").splitlines()


@pytest.mark.parametrize("variant", ["separation", "no resolution"])
def test_the_paper_fig1_compile_rows_have_todays_sizes(variant, tmp_path):
    """docs/paper.md (bench/paper.py): the strategy's states and transitions and the memory
    propositions of the two small variants of Fig. 1, compiled now as the script compiles them."""
    documented = next(r for r in doc_table(PAPER_DOC, paper.COMPILE_HEADER) if r.startswith(f"| {variant} |"))
    mission = paper.variant("example1", tmp_path, mission_extra="dynamic obstacles\n")
    summary = paper.compile_variant(mission, paper.VARIANTS[variant], tmp_path / "out")
    assert _without_time(paper.compile_row(variant, summary)) == _without_time(documented)


def test_the_paper_propositions_table_has_todays_counts():
    """docs/paper.md, Sect. 7.2: every column but realizability, from the front end."""
    rows = doc_table(PAPER_DOC, paper.PROPOSITIONS_HEADER)
    measured = propositions.measure(decide=False)
    assert len(rows) == len(measured)

    def counts(line: str) -> list[str]:
        cells = line.split("|")[1:-1]
        return [c.strip() for k, c in enumerate(cells) if k not in (3, 5)]

    assert [counts(paper.propositions_row(r)) for r in measured] == [counts(r) for r in rows]
