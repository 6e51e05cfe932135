"""Readers of the GR(1) IR: `.slugsin` (every benchmark file of ../shared, slugs's memory and section
rules, long and deep lines) and canonical LTL text, with a golden `.err` for each diagnostic code."""

from __future__ import annotations

import csv
import os
import subprocess
from pathlib import Path

import pytest

from rmc.compiler.diagnostics import DiagnosticError, Source
from rmc.compiler.ir import ENV, FALSE, SYS, TRUE, And, Eq, Iff, Implies, Next, Not, Or, Var, validate
from rmc.compiler.frontend.parser.ltl import read_ltl
from rmc.compiler.frontend.parser.slugsin import HEADER_OF_SECTION, SECTION_OF_HEADER, read_slugsin, read_slugsin_file
from rmc.compiler.printers.json import read_json
from rmc.compiler.printers.ltl import print_ltl
from rmc.compiler.printers.slugsin import print_slugsin

SLUGS = os.environ.get("SLUGS")


def corpus(shared: Path) -> list[Path]:
    files = sorted((shared / "benchmarks" / "slugs").rglob("*.slugsin")) + \
        sorted((shared / "benchmarks" / "deadlock").glob("*.slugsin"))
    assert files, "no benchmark files under ../shared/benchmarks"
    return files


def count_lines(text: str) -> tuple[dict[str, int], int, int]:
    """Formulas per section and inputs/outputs, by a plain scan (independent of the reader)."""
    counts = {s: 0 for s in HEADER_OF_SECTION}
    section = None
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        if line.startswith("["):
            section = SECTION_OF_HEADER[line]
        else:
            counts[section] += 1
    return counts, counts.pop("input"), counts.pop("output")


# ---------------------------------------------------------------------------------- benchmark corpus

def test_reads_every_benchmark_file(shared):
    for path in corpus(shared):
        spec = read_slugsin_file(path)
        counts, inputs, outputs = count_lines(path.read_text())
        assert spec.name == path.stem
        assert (len(spec.inputs), len(spec.outputs)) == (inputs, outputs), path
        assert spec.formula_count() == counts, path
        assert all(v.is_bool for v in spec.variables)
        first = next((g for _, fs in spec.sections() for g in fs), None)
        if first is not None:
            assert first.provenance.span.path == str(path)
            assert first.provenance.span.text == path.read_text().splitlines()[first.provenance.span.line - 1].strip()
        # Printing and reading again reaches a fixpoint (formulas keep their memory sharing).
        again = read_slugsin(print_slugsin(spec), path.name)
        assert print_slugsin(again, comments=False) == print_slugsin(spec, comments=False), path


def test_benchmark_ltl_and_json_round_trip(shared):
    from rmc.compiler.printers.json import print_json

    for name in ("converted/water_reservoir.slugsin", "orig/simple_safety_example.slugsin",
                 "generated/moving_obstacle_8x8_0glitches.slugsin"):
        spec = read_slugsin_file(shared / "benchmarks" / "slugs" / name)
        assert not validate(spec)
        assert read_ltl(print_ltl(spec)) == spec
        assert read_json(print_json(spec)) == spec


def differential_files(shared: Path, limit: float = 0.15) -> list[tuple[Path, str, bool]]:
    """(file, slugs options, realizable) of the fast benchmark files whose answer is known."""
    out = []
    for folder in ("slugs", "deadlock"):
        with open(shared / "benchmarks" / folder / "expected.tsv", newline="") as table:
            for row in csv.DictReader(table, delimiter="\t"):
                seconds = row.get("slugs_seconds", "").lstrip(">")
                if row["realizable"] in ("yes", "no") and row["file"].endswith(".slugsin") \
                        and seconds and float(seconds) <= limit:
                    out.append((shared / "benchmarks" / folder / row["file"], row.get("slugs_options") or "",
                                row["realizable"] == "yes"))
    return out


@pytest.mark.skipif(not SLUGS, reason="set SLUGS to the slugs binary to run differential tests")
def test_slugs_agrees_on_reprinted_benchmarks(shared, tmp_path):
    cases = differential_files(shared)
    assert len(cases) >= 40
    wrong = []
    for path, options, expected in cases:
        out = tmp_path / path.name
        out.write_text(print_slugsin(read_slugsin_file(path)))
        done = subprocess.run([SLUGS, *options.split(), str(out)], capture_output=True, text=True, timeout=60)
        got = "RESULT: Specification is realizable." in done.stderr
        if got != expected or "RESULT:" not in done.stderr:
            wrong.append((path.name, options, expected, done.stderr[-300:]))
    assert not wrong


# ------------------------------------------------------------------------------- slugsin reader

HEAD = "[INPUT]\na\nb\n[OUTPUT]\nc\nd\n"


def one(body: str, section: str = "[SYS_TRANS]"):
    spec = read_slugsin(f"{HEAD}{section}\n{body}\n", "t.slugsin")
    formulas = [g for _, fs in spec.sections() for g in fs]
    assert len(formulas) == 1
    return formulas[0].expr


def test_operators():
    a, b, c = Var("a"), Var("b"), Var("c")
    assert one("^ a b") == Not(Iff(a, b))
    assert one("| ! a 0") == Or((Not(a), FALSE))
    assert one("& a & b c") == And((a, b, c))
    assert one("& & a b c") == And((a, b, c))
    assert one("& | a b | c 1") == And((Or((a, b)), Or((c, TRUE))))
    assert one("| a' ! c'") == Or((Next(a), Not(Next(c))))


def test_memory_is_shared_and_scoped():
    e = one("$ 3 | a b & ? 0 c | ? 1 ? 0")
    inner_and, inner_or = e.args
    assert inner_or is inner_and.args[0]  # `? 0` is the very object of element 0
    assert e == Or((And((Or((Var("a"), Var("b"))), Var("c"))), Or((Var("a"), Var("b")))))
    # A nested `$` has its own memory; afterwards `?` refers to the outer one again.
    e = one("$ 2 a & $ 2 b ! ? 0 ? 0")
    assert e == And((Not(Var("b")), Var("a")))
    # Memory elements do not join the chains they are recalled into.
    e = one("$ 2 & a b & ? 0 c")
    assert e == And((And((Var("a"), Var("b"))), Var("c")))


def test_sections_may_repeat_or_be_missing():
    spec = read_slugsin("# comment\n\n   # indented comment\n[OUTPUT]\nc\n[INPUT]\na\n[SYS_LIVENESS]\nc\n"
                        "[INPUT]\nb\n[SYS_LIVENESS]\n  | a b  \r\n", "x/y/t.slugsin")
    assert spec.name == "t"
    assert [(v.name, v.owner) for v in spec.variables] == [("c", SYS), ("a", ENV), ("b", ENV)]
    assert [g.expr for g in spec.sys_liveness] == [Var("c"), Or((Var("a"), Var("b")))]
    assert spec.sys_liveness[1].provenance.span.location() == "x/y/t.slugsin:13:3"
    assert spec.formula_count() == {"env_init": 0, "env_safety": 0, "env_liveness": 0, "sys_init": 0,
                                    "sys_safety": 0, "sys_liveness": 2}
    assert read_slugsin("", "empty.slugsin").variables == ()


def test_allowed_variables_follow_slugs():
    assert one("a", "[ENV_INIT]") == Var("a")
    assert one("& a c", "[SYS_INIT]") == And((Var("a"), Var("c")))
    assert one("& a' c", "[ENV_TRANS]") == And((Next(Var("a")), Var("c")))
    assert one("& a' c'", "[ENV_LIVENESS]") == And((Next(Var("a")), Next(Var("c"))))
    assert one("& a' c'", "[SYS_LIVENESS]") == And((Next(Var("a")), Next(Var("c"))))


def test_long_and_deep_lines_are_read():
    """50,000 operators wide or deep: the reader is iterative (no recursion limit); its speed is
    measured by bench/frontend.py, not here."""
    n = 50_000
    wide = "& " * n + " ".join(["a", "b"] * ((n + 2) // 2))[: 2 * (n + 1) - 1]
    deep = "! " * n + "a"
    zigzag = "& a | b " * (n // 2) + "c"
    e = one(wide)
    assert isinstance(e, And) and len(e.args) == n + 1
    e = one(deep)
    for _ in range(n):
        e = e.arg
    assert e == Var("a")
    e = one(zigzag)
    for _ in range(n // 2):
        assert isinstance(e, And) and e.args[0] == Var("a")
        e = e.args[1].args[1]
    assert e == Var("c")


# --------------------------------------------------------------------------- diagnostics (goldens)

SLUGSIN_ERRORS = {
    "E0711_missing_operand": HEAD + "[SYS_TRANS]\n| a & b\n",
    "E0711_stray_token": HEAD + "[SYS_TRANS]\n| a b c\n",
    "E0711_recall_undefined": HEAD + "[SYS_TRANS]\n$ 2 a | ? 1 b\n",
    "E0711_recall_outside_memory": HEAD + "[SYS_TRANS]\n& ? 0 a\n",
    "E0711_memory_without_size": HEAD + "[SYS_TRANS]\n$ a\n",
    "E0711_outside_section": "a\n[INPUT]\na\n",
    "E0711_name_with_space": "[INPUT]\nmy var\n",
    "E0712_undeclared": HEAD + "[SYS_LIVENESS]\n| a ccc\n",
    "E0712_declared_later": "[INPUT]\na\n[SYS_INIT]\n& a z\n[OUTPUT]\nz\n",
    "E0711_comment_after_formula": HEAD + "[SYS_INIT]\na # comment\n",
    "E0712_hash_inside_line": HEAD + "[SYS_INIT]\n& a # comment\n",
    "E0713_declared_twice": "[INPUT]\na\n[OUTPUT]\nb\na\n",
    "E0713_primed_name": "[INPUT]\na\n[OUTPUT]\na'\n",
    "E0714_primed_output_in_env_trans": HEAD + "[ENV_TRANS]\n| a' c'\n",
    "E0714_output_in_env_init": HEAD + "[ENV_INIT]\n& a c\n",
    "E0714_primed_in_sys_init": HEAD + "[SYS_INIT]\n& a b'\n",
    "E0715_unknown_section": HEAD + "[SYS_LIVENESSES]\na\n",
    "several_errors": HEAD + "[SYS_TRANS]\n& a\n[ENV_INIT]\nc\n[GOALS]\n",
}

LTL_ERRORS = {
    "E0701_unexpected_token": "spec s\ninput a\nsys init:\n  a & & a\n",
    "E0701_chained_iff": "spec s\ninput a\nsys init:\n  a <-> a <-> a\n",
    "E0701_unexpected_character": "spec s\ninput a\nsys init:\n  a ~ a\n",
    "E0701_missing_spec": "input a\n",
    "E0701_unclosed": "spec s\ninput a\nsys init:\n  (a & a\n",
    "E0702_unknown_variable": "spec s\ninput alarm\nsys init:\n  alarn\n",
    "E0702_unknown_value": "spec s\ninput r : {hall, kitchen}\nenv init:\n  r = kitchn\n",
    "E0702_enumeration_as_boolean": "spec s\ninput r : {hall, kitchen}\nenv init:\n  !r\n",
    "E0702_boolean_compared": "spec s\ninput a\nenv init:\n  a = hall\n",
    "E0703_next_in_init": "spec s\ninput a\nenv init:\n  next(a)\n",
    "E0703_wrapper": "spec s\ninput a\nenv init:\n  [](a)\nsys liveness:\n  [](a)\nsys safety:\n  a\n",
    "E0703_env_safety_next_output": "spec s\ninput a\noutput b\nenv safety:\n  [](a -> next(b))\n",
    "E0703_nested_next": "spec s\ninput a\nsys safety:\n  [](next(next(a)))\n",
    "E0704_declared_twice": "spec s\ninput a\noutput a\n",
    "E0704_value_twice": "spec s\ninput r : {x, y, x}\n",
}

JSON_ERRORS = {
    "E0731_not_json": '{"format": "rmc-spec",\n "version": 1,,}\n',
    "E0731_version": '{"format": "rmc-spec", "version": 2}\n',
    "E0731_schema": '{"format": "rmc-spec", "version": 1, "name": "s", "passes": [], "variables": [],'
                    ' "motion": {"robots": [], "actions": [], "regions": [], "adjacency": []},'
                    ' "env_init": [{"formula": ["xor", true, false], "provenance": {"origin": "source",'
                    ' "note": ""}}], "env_safety": [], "env_liveness": [], "sys_init": [], "sys_safety": [],'
                    ' "sys_liveness": []}\n',
}


def rendered(reader, text: str, path: str) -> str:
    with pytest.raises(DiagnosticError) as e:
        reader(Source(path, text))
    return "\n\n".join(d.render() for d in e.value.diagnostics) + "\n"


@pytest.mark.parametrize("case", sorted(SLUGSIN_ERRORS))
def test_slugsin_diagnostics(golden, case):
    text = rendered(read_slugsin, SLUGSIN_ERRORS[case], f"{case}.slugsin")
    if case.startswith("E0"):
        assert text.startswith(f"error[{case[:5]}]")
    golden.check(f"printers/errors/slugsin_{case}.err", text)


@pytest.mark.parametrize("case", sorted(LTL_ERRORS))
def test_ltl_diagnostics(golden, case):
    text = rendered(read_ltl, LTL_ERRORS[case], f"{case}.ltl")
    assert text.startswith(f"error[{case[:5]}]")
    golden.check(f"printers/errors/ltl_{case}.err", text)


@pytest.mark.parametrize("case", sorted(JSON_ERRORS))
def test_json_diagnostics(golden, case):
    text = rendered(read_json, JSON_ERRORS[case], f"{case}.json")
    assert text.startswith(f"error[{case[:5]}]")
    golden.check(f"printers/errors/json_{case}.err", text)


# ---------------------------------------------------------------------------------- LTL reader

def test_ltl_reader_is_lenient_about_layout():
    text = ("# a comment first\n\nspec s   # trailing comment\ninput a\n\noutput r : { x , y }\n"
            "sys liveness:\n   []<>( r = y )\n\n# between\nenv init:\n!a\nsys liveness:\n  [] <> (a)\n")
    spec = read_ltl(text)
    assert [g.expr for g in spec.sys_liveness] == [Eq("r", "y"), Var("a")]
    assert spec.env_init[0].expr == Not(Var("a"))
    assert spec.sys_liveness[1].provenance.span.location() == "<ltl>:14:3"
    assert read_ltl(print_ltl(spec)) == spec


def test_ltl_precedence_and_nesting():
    spec = read_ltl("spec s\ninput a\ninput b\ninput c\nenv init:\n  !a & b | c -> a <-> b\n"
                    "  a & b & c\n  (a & b) & c\n  a -> b -> c\n  !!a\n")
    a, b, c = Var("a"), Var("b"), Var("c")
    assert [g.expr for g in spec.env_init] == [
        Iff(Implies(Or((And((Not(a), b)), c)), a), b),
        And((a, b, c)),
        And((And((a, b)), c)),
        Implies(a, Implies(b, c)),
        Not(Not(a)),
    ]
    spec = read_ltl('spec s\ninput r : {"x y", next}\nenv init:\n  !r = "x y"\n  r = "next"\n')
    assert [g.expr for g in spec.env_init] == [Not(Eq("r", "x y")), Eq("r", "next")]
