"""The propositions table (Sect. 7.2) and the scaling table of docs/deadlock.md stay what
`bench/propositions.py` and `bench/scaling.py` compute now: their headings are the scripts', and the
deterministic columns are recomputed and compared with the docs (times, nodes and memory are not)."""

from __future__ import annotations


import pytest

from conftest import REPO, bench_script, doc_table


propositions = bench_script("propositions")
scaling = bench_script("scaling")
DOC = (REPO / "docs" / "deadlock.md").read_text(encoding="utf-8").splitlines()


def _cells(line: str) -> list[str]:
    assert line.startswith("| ") and line.endswith(" |"), f"not a table row: {line!r}"
    return [cell.strip() for cell in line[2:-2].split(" | ")]


def _table(header: str) -> tuple[list[str], list[str]]:
    """The headings and the row lines of the docs' table whose two heading lines are `header`."""
    return _cells(header.splitlines()[0]), doc_table(DOC, header)


def _by_heading(headings: list[str], line: str) -> dict[str, str]:
    cells = _cells(line)
    assert len(cells) == len(headings), f"{len(cells)} cells under {len(headings)} headings: {line!r}"
    return dict(zip(headings, cells))


def _value(cell: str):
    """A cell as the scripts hold it before formatting: a verdict, a count, a decimal, or text."""
    if cell in ("yes", "no"):
        return cell == "yes"
    if cell.isdigit():
        return int(cell)
    try:
        return float(cell)
    except ValueError:
        return None if cell in ("", "-") else cell


# ---- Propositions against dynamic obstacles (bench/propositions.py)

DECIDED = ("rmc realizable", "baseline realizable")


def _propositions_rows() -> dict[int, dict[str, str]]:
    headings, lines = _table(propositions.HEADER)
    return {int(_cells(line)[0]): _by_heading(headings, line) for line in lines}


def test_the_propositions_table_is_the_scripts():
    headings, lines = _table(propositions.HEADER)
    assert headings == _cells(propositions.HEADER.splitlines()[0])
    assert list(_propositions_rows()) == list(propositions.OBSTACLES), "one row per obstacle count, in order"
    for line in lines:        # every documented row is in the script's format
        c = {k: _value(v) for k, v in _by_heading(headings, line).items()}
        r = {"obstacles": c["obstacles"],
             "ours": {"bits": c["rmc bits"], "propositions": c["rmc props"], "realizable": c["rmc realizable"]},
             "baseline": {"bits": c["baseline bits"], "propositions": c["baseline props"],
                          "realizable": c["baseline realizable"]},
             "paper": {"ours": c["paper rmc"], "baseline": c["paper baseline"]}}
        assert propositions.row(r) == line


def test_the_propositions_table_has_todays_counts():
    """Bits and propositions of rmc's encoding and of the baseline need only the front end."""
    documented = _propositions_rows()
    headings = _cells(propositions.HEADER.splitlines()[0])
    for r in propositions.measure(propositions.OBSTACLES, decide=False):
        today = _by_heading(headings, propositions.row(r))
        assert {k: v for k, v in today.items() if k not in DECIDED} == \
            {k: v for k, v in documented[r["obstacles"]].items() if k not in DECIDED}


@pytest.mark.slow
def test_the_propositions_table_has_todays_realizability():
    """A revision of garbage collection and two syntheses of the baseline (0 and 1 obstacle)."""
    documented = _propositions_rows()
    headings = _cells(propositions.HEADER.splitlines()[0])
    for r in propositions.measure((0, 1), decide=True):
        assert _by_heading(headings, propositions.row(r)) == documented[r["obstacles"]]


# ---- Scaling (bench/scaling.py)

DETERMINISTIC = ("family", "props", "iter", "mined", "result")
ONE_ROBOT = [scaling.Family(kind, size, 1, True, sensors)
             for kind, size in (("grid", 2), ("grid", 3), ("ring", 4), ("ring", 8)) for sensors in (False, True)]


def _scaling_header() -> str:
    """The docs' table has the columns of `--against` (it was measured beside an earlier rmc) or not."""
    for header in (scaling.HEADER_AGAINST, scaling.HEADER):
        if header.splitlines()[0] in DOC:
            return header
    pytest.fail("docs/deadlock.md has no table headed as bench/scaling.py prints it")


def _scaling_rows() -> dict[str, dict[str, str]]:
    headings, lines = _table(_scaling_header())
    return {_cells(line)[0]: _by_heading(headings, line) for line in lines}


def test_the_scaling_table_is_the_scripts():
    header = _scaling_header()
    against = header == scaling.HEADER_AGAINST
    assert scaling.table([]) == scaling.HEADER
    assert scaling.header(against=True) == scaling.HEADER_AGAINST
    headings, lines = _table(header)
    for line in lines:        # every documented row is in the script's format
        keys = {h: k for k, h in scaling.columns(against)}
        r = {keys[h]: _value(v) for h, v in _by_heading(headings, line).items()}
        assert scaling.row(r, against=against) == line


def test_the_scaling_table_lists_the_one_robot_families():
    documented = [name for name in _scaling_rows() if ", 1 robot" in name]
    assert documented == [family.name for family in ONE_ROBOT]


@pytest.mark.parametrize("family", ONE_ROBOT, ids=lambda family: family.name)
def test_the_scaling_table_has_todays_deterministic_columns(family):
    """One `rmc check --json` process; propositions, iterations, mined assumptions and the verdict."""
    documented = _scaling_rows()[family.name]
    header = _scaling_header()
    today = _by_heading(_cells(header.splitlines()[0]),
                        scaling.row(scaling.measure(family, timeout=600.0, slugs=None),
                                    against=header == scaling.HEADER_AGAINST))
    assert {k: today[k] for k in DETERMINISTIC} == {k: documented[k] for k in DETERMINISTIC}
