"""bench/simulate.py: the speed table of docs/controller.md has the script's header and fixed columns
(example, robots, obstacles, simulated seconds, steps; times are never compared), bad options are
one-line errors, and the simulator's phase timings cover its loop without touching the metrics,
which stay those of tests/golden/simulate/ for fixed seeds (`--update-goldens` after a change of
behaviour meant as one)."""

from __future__ import annotations

import contextlib
import io
import json
import re

import pytest

from conftest import EXAMPLES, REPO, bench_script, doc_table
from rmc.compiler.cli import main as rmc
from rmc.runtime import controller
from rmc.runtime.simulator import PHASES, simulate

bench = bench_script("simulate")
DOC = (REPO / "docs" / "controller.md").read_text(encoding="utf-8").splitlines()
NUMBER = re.compile(r"\d+(\.\d+)?×?|-")
# fixed runs whose metrics are golden: (seed, obstacles, kind, simulated seconds)
GOLDEN_RUNS = [(1, 1, "cooperative", 20.0), (2, 1, "constant", 20.0), (3, 2, "blocker", 15.0)]


def _cells(line: str) -> list[str]:
    assert line.startswith("| ") and line.endswith(" |"), line
    return [c.strip() for c in line[2:-2].split(" | ")]


def _documented() -> list[list[str]]:
    return [_cells(line) for line in doc_table(DOC, bench.HEADER, DOC.index("## Speed"))]


def test_the_header_is_the_scripts():
    start = DOC.index(bench.HEADER.splitlines()[0], DOC.index("## Speed"))
    assert DOC[start:start + 2] == bench.HEADER.splitlines()
    assert len(_cells(DOC[start])) == len(bench.FIXED) + len(bench.MEASURED) + len(bench.PHASES)


def test_the_documented_fixed_columns_are_the_scripts_runs():
    rows = _documented()
    assert [r[0] for r in rows] == [f"`{name}`" for name in bench.RUNS], "one row per example, in order"
    for cells in rows:
        name = cells[0].strip("`")
        assert cells[:len(bench.FIXED)] == bench.fixed_cells(name, bench.RUNS[name][0])
        assert all(NUMBER.fullmatch(c) for c in cells[len(bench.FIXED):]), cells


def test_fixed_cells_count_what_the_runs_are():
    assert bench.fixed_cells("garbage_collection", 300.0) == ["`garbage_collection`", "2", "2", "300", "3,000"]
    assert sorted(bench.RUNS) == sorted(p.stem for p in EXAMPLES.glob("*/*.rml"))


def test_the_table_formats_a_row_as_the_docs_do():
    phases = {h: x for (h, _), x in zip(bench.PHASES, [0.004, 0.42, 1.0, 3.14159, 12.6] * 3)}
    row = {"example": "ring5", "simulated_seconds": 120.0, "wall_seconds": 9.87, "speed": 12.16,
           "planner_ms_median": 0.995, "phases_ms_per_step": phases}
    line = bench.table([row]).splitlines()[2]
    cells = _cells(line)
    assert cells[:8] == ["`ring5`", "2", "1", "120", "1,200", "9.9", "12×", "1.0"]
    assert cells[8:13] == ["0.00", "0.42", "1.0", "3.1", "13"]
    documented = {r[0]: r for r in _documented()}["`ring5`"]
    assert len(cells) == len(documented)


@pytest.mark.parametrize("argv, message", [
    (["--examples", "nope"], "unknown example 'nope'"),
    (["--examples", ","], "(none given)"),
    (["--duration", "-1"], "expected a positive number of seconds"),
    (["--duration", "nan"], "expected a positive number of seconds"),
    (["--seed", "x"], "expected a whole number of at least 0"),
    (["--repeats", "0"], "expected a whole number of at least 1"),
    (["--quick", "--duration", "5"], "exclude each other"),
    (["--packages", "/nonexistent"], "no example1_controller"),
    (["--against", "/nonexistent"], "holds no rmc package"),
    (["--json", "/nonexistent/out.json"], "cannot write"),
    (["--worker", "[1, 2"], "--worker takes"),
])
def test_bad_options_are_one_line_errors(capsys, argv, message):
    try:
        code = bench.main(argv)
    except SystemExit as exc:
        code = exc.code
    assert code == 1
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and err.startswith("error: bench/simulate.py: "), err


@pytest.fixture(scope="module")
def example1(tmp_path_factory):
    out = tmp_path_factory.mktemp("package")
    with contextlib.redirect_stdout(io.StringIO()):
        assert rmc(["compile", str(EXAMPLES / "example1" / "example1.rml"), "-o", str(out), "--json"]) == 0
    return out / "example1_controller"


def test_phases_cover_the_loop_and_stay_out_of_the_metrics(example1):
    r = simulate(example1, seed=1, duration=3.0, obstacles=1)
    assert set(r.phases) == set(PHASES) | {f"controller.{k}" for k in controller.PHASES}
    assert all(v >= 0 for v in r.phases.values()), r.phases
    parts = sum(r.phases[k] for k in ("controller", "metrics", "dynamics", "obstacles"))
    assert parts <= r.phases["loop"]
    mine = sum(r.phases[f"controller.{k}"] for k in ("sensing", "strategy", "route", "pieces", "planner"))
    assert mine <= r.phases["controller"]
    stages = sum(r.phases[f"controller.{k}"] for k in ("motion", "iris", "agents", "qp"))
    assert 0 < stages <= r.phases["controller.planner"]
    assert not any("phase" in k or k.endswith("_seconds") for k in r.metrics)


def test_the_worker_reports_a_run(example1):
    out = bench.worker(str(example1), 1, 2.0, 1)
    assert out["steps"] == 20 and out["wall_seconds"] > 0
    assert all((k[1:] if k[0] == "-" else k) in out["phases"] for _, keys in bench.PHASES for k in keys)


@pytest.mark.parametrize("seed, obstacles, kind, duration", GOLDEN_RUNS)
def test_metrics_of_fixed_runs_are_the_golden_ones(example1, golden, seed, obstacles, kind, duration):
    """`rmc simulate --json` of fixed runs, less the planner's median time: speedups change nothing."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert rmc(["simulate", str(example1), "--seed", str(seed), "--obstacles", str(obstacles), "--kind", kind,
                    "--duration", f"{duration:g}", "--json"]) == 0
    metrics = json.loads(out.getvalue())
    del metrics["planner_ms_median"]
    golden.check(f"simulate/example1.seed{seed}.json", json.dumps(metrics, indent=2, sort_keys=True) + "\n")
