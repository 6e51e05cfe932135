"""The benchmark table of docs/planner.md is the one `bench/planner.py --markdown` prints: same header,
same row labels and targets in the same order (the fixed columns), numbers where the script puts them.
Times are never compared."""

from __future__ import annotations

import re

import pytest

from conftest import REPO, bench_script, doc_table

planner = bench_script("planner")

DOC = (REPO / "docs" / "planner.md").read_text(encoding="utf-8").splitlines()
# a number, or several joined by " / ", each optionally followed by "×"
NUMBERS = re.compile(r"\d+(\.\d+)?×?( / \d+(\.\d+)?×?)*")


def _cells(line: str) -> list[str]:
    assert line.startswith("|") and line.endswith("|"), line
    return [c.strip() for c in line[1:-1].split("|")]


def _without_numbers(line: str) -> str:
    """The line as written, with the fast, reference and ratio cells blanked."""
    parts = line.split("|")
    return "|".join(parts[:2] + ["#"] * 3 + parts[5:])


def _documented_rows() -> list[str]:
    return doc_table(DOC, planner.HEADER, DOC.index("## Benchmark"))


def _measurements() -> dict[str, float]:
    """Every key the table reads, with values of several magnitudes."""
    keys = [k for _, *columns, _ in planner.ROWS for group in columns for k in group]
    return {k: value for k, value in zip(keys, [0.042, 6.2, 147.6, 3.14159, 0.0996, 1261.0, 9.96] * len(keys))}


def test_the_header_is_the_scripts():
    start = DOC.index(planner.HEADER.splitlines()[0], DOC.index("## Benchmark"))
    assert DOC[start:start + 2] == planner.HEADER.splitlines()


def test_the_documented_labels_and_targets_are_the_scripts_in_order():
    documented = [_cells(line) for line in _documented_rows()]
    assert [(c[0], c[-1]) for c in documented] == [(label, target) for label, *_, target in planner.ROWS]
    for cells in documented:
        assert len(cells) == 5 and all(NUMBERS.fullmatch(c) for c in cells[1:4]), cells


def test_the_table_formats_measurements_as_the_docs_do():
    lines = planner.table(_measurements()).splitlines()
    assert lines[:2] == planner.HEADER.splitlines()
    documented = _documented_rows()
    assert len(lines) - 2 == len(documented)
    for line, doc in zip(lines[2:], documented):
        cells, doc_cells = _cells(line), _cells(doc)
        assert (cells[0], cells[-1]) == (doc_cells[0], doc_cells[-1])
        assert len(cells) == len(doc_cells) == 5
        for cell, doc_cell in zip(cells[1:4], doc_cells[1:4]):
            assert NUMBERS.fullmatch(cell), cell
            assert cell.count("/") == doc_cell.count("/") and cell.count("×") == doc_cell.count("×"), (cell, doc_cell)
        assert _without_numbers(line) == _without_numbers(doc), "labels, targets and spacing as written"


def test_numbers_have_the_docs_precision():
    assert [planner.number(x) for x in (0.042, 0.097, 6.2, 4.0, 58.4, 147.6, 0.0996, 9.96)] == \
        ["0.042", "0.097", "6.2", "4.0", "58", "148", "0.10", "10"]


@pytest.mark.slow
def test_the_script_prints_the_table_end_to_end(capsys):
    assert planner.main(["--markdown", "--repeats", "3", "--ref-repeats", "3"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[:2] == planner.HEADER.splitlines()
    assert [(_cells(line)[0], _cells(line)[-1]) for line in lines[2:]] == \
        [(_cells(doc)[0], _cells(doc)[-1]) for doc in _documented_rows()]
    assert all(NUMBERS.fullmatch(c) for line in lines[2:] for c in _cells(line)[1:4])
