"""The measurement tables of docs/synthesis.md are those `bench/synth.py --markdown` prints: same
headers, the rows the script selects from `expected.tsv` in its order, the documented answers slugs's,
and for the small files of the first table the answer rmc computes now (recomputed in this process).
Times and peak BDD node counts vary from run to run and are not compared. Skips without ../shared."""

from __future__ import annotations

import dataclasses
import functools

import pytest

from conftest import REPO, SHARED, bench_script

if not (SHARED / "benchmarks").is_dir():
    pytest.skip("../shared/benchmarks is not available (a user's clone has none)", allow_module_level=True)


synth = bench_script("synth")
DOC = (REPO / "docs" / "synthesis.md").read_text(encoding="utf-8").splitlines()
CASES = {case.name: case for case in synth.cases()}


@functools.cache
def _table(header: str) -> tuple[str, ...]:
    """The rows of the docs' table under `header` (its two lines)."""
    first, rule = header.splitlines()
    assert DOC.count(first) == 1, f"no single table headed {first!r} in docs/synthesis.md"
    start = DOC.index(first)
    assert DOC[start + 1] == rule, f"the table headed {first!r} has another rule line"
    end = start + 2
    while end < len(DOC) and DOC[end].startswith("|"):
        end += 1
    return tuple(DOC[start + 2:end])


def _cells(row: str) -> list[str]:
    return [cell.strip() for cell in row.strip("|").split("|")]


def _file(row: str) -> str:
    return _cells(row)[0].strip("`")


def _deterministic(row: str) -> list[str]:
    """The file and the answer: the columns that do not change from run to run."""
    return _cells(row)[:2]


def _measured(name: str, results: dict):
    """The case of a documented file with `results` as its measurement."""
    return dataclasses.replace(CASES[name], results=results)


@pytest.mark.parametrize("header", [synth.ANSWERED_HEADER, synth.UNANSWERED_HEADER],
                         ids=["answered", "unanswered"])
def test_the_headers_are_the_scripts(header):
    assert _table(header), "a table with rows"


def test_the_rows_are_the_files_the_script_selects():
    """`--heavy --slugs-answered` and `--heavy --slugs-unanswered`, in the order of expected.tsv."""
    heavy = [c for c in synth.cases() if synth.heavy(c)]
    answered = [c.name for c in heavy if not synth.slugs_unanswered(c)]
    unanswered = [c.name for c in heavy if synth.slugs_unanswered(c)]
    assert [_file(r) for r in _table(synth.ANSWERED_HEADER)] == answered
    assert [_file(r) for r in _table(synth.UNANSWERED_HEADER)] == unanswered


def test_the_first_tables_answers_are_slugss():
    for row in _table(synth.ANSWERED_HEADER):
        assert _cells(row)[1] == CASES[_file(row)].expected, row


def _result(answer: str, seconds: str, nodes: str, in_process: str = "0") -> dict:
    """A measurement that the script formats as the given cells."""
    if answer.startswith("no answer"):
        return {"status": "timeout", "wall": float(seconds.lstrip(">"))}
    return {"status": "ok", "realizable": answer in ("yes", "realizable"), "wall": float(seconds),
            "seconds": float(in_process), "bdd_nodes_peak": int(nodes.replace(",", ""))}


def test_the_first_tables_rows_are_formatted_as_the_script_does():
    """Every cell but the ratio, which the script computes from unrounded times."""
    for row in _table(synth.ANSWERED_HEADER):
        _, answer, seconds, in_process, nodes, slugs, ratio = _cells(row)
        case = _measured(_file(row), {"rmc": _result(answer, seconds, nodes, in_process),
                                      "slugs": {"status": "ok", "wall": float(slugs)}})
        assert _cells(synth.answered_row(case))[:-1] == _cells(row)[:-1], row
        assert abs(float(_cells(synth.answered_row(case))[-1]) - float(ratio)) <= 0.011, row


def test_the_second_tables_rows_are_formatted_as_the_script_does():
    for row in _table(synth.UNANSWERED_HEADER):
        _, answer, seconds, nodes = _cells(row)
        assert synth.unanswered_row(_measured(_file(row), {"rmc": _result(answer, seconds, nodes)})) == row


@pytest.mark.parametrize("name", [
    "deadlock/two_robots_ring5.slugsin",
    "deadlock/two_robots_ring5_with_added_assumptions.slugsin",
    "deadlock/local_planner_deadlocks_three_robots.slugsin",
    "deadlock/local_planner_deadlocks_3D_two_robots.slugsin",
    "slugs/generated/moving_obstacle_16x16_3glitches.slugsin",
    "slugs/ltlmop/multiRobot__one_robot_three_items__one_robot_three_items.slugsin (robotics)",
])
def test_the_first_table_has_todays_deterministic_columns(name):
    documented = next(r for r in _table(synth.ANSWERED_HEADER) if _file(r) == name)
    today = _measured(name, {"rmc": synth.measure_in_process(CASES[name]), "slugs": {}})
    assert _deterministic(synth.answered_row(today)) == _deterministic(documented)
