"""The RML front end: golden trees and diagnostics, every form, spans, and a fuzz property."""

from __future__ import annotations

import dataclasses
import doctest
import logging
import re
from pathlib import Path

import lark
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rmc.compiler.frontend import ast
from rmc.compiler.diagnostics import DiagnosticError, Source
from rmc.compiler.frontend.format import format_map, format_mission
from rmc.compiler.frontend.parser import parse_map, parse_mission
from rmc.compiler.frontend.parser.rml import _grammar
from rmc.compiler.frontend.parser import dump as dump_module
from rmc.compiler.frontend.parser.dump import dump
from rmc.compiler.frontend.parser.errors import diagnose
from rmc.compiler.frontend.parser.forms import (CONDITION_FORMS, FORMULA_FORMS, MAP_FORMS, MISSION_FORMS,
                                                MISTAKES)

GOLDEN = Path(__file__).resolve().parents[1] / "golden" / "parse"
CASES = sorted(p.name for p in GOLDEN.iterdir() if p.suffix in (".rml", ".rmap"))


def parse(text: str, kind: str = "mission", path: str | None = None):
    path = path or ("m.rml" if kind == "mission" else "m.rmap")
    return (parse_mission if kind == "mission" else parse_map)(Source(path, text))


def errors(text: str, kind: str = "mission") -> list:
    with pytest.raises(DiagnosticError) as info:
        parse(text, kind)
    return list(info.value.diagnostics)


def render(exc: DiagnosticError) -> str:
    return "\n".join(d.render() for d in exc.diagnostics) + "\n"


def nodes(value):
    """Every syntax-tree node under `value` (dataclass instances), depth first."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        yield value
        for f in dataclasses.fields(value):
            if f.name != "span":
                yield from nodes(getattr(value, f.name))
    elif isinstance(value, tuple):
        for v in value:
            yield from nodes(v)


# ------------------------------------------------------------------------------------ goldens

@pytest.mark.parametrize("case", CASES)
def test_golden(case, golden):
    path = GOLDEN / case
    kind = "mission" if path.suffix == ".rml" else "map"
    source = Source(case, path.read_text(encoding="utf-8"))
    try:
        tree = (parse_mission if kind == "mission" else parse_map)(source)
    except DiagnosticError as e:
        assert case.startswith("err_"), render(e)
        golden.check(f"parse/{path.stem}.err", render(e))
        return
    assert not case.startswith("err_"), f"{case} should not parse"
    golden.check(f"parse/{path.stem}.ast", dump(tree))


def test_rml_md_examples_are_verbatim(shared):
    """The golden copies of the RML.md example blocks are the contract's text, unchanged."""
    text = (shared / "RML.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```\n(.*?)```", text, re.S)
    assert (GOLDEN / "rml_md_mission.rml").read_text() in blocks
    assert (GOLDEN / "rml_md_map.rmap").read_text() in blocks
    assert (GOLDEN / "rml_md_ltl.rml").read_text() in blocks


def test_examples_parse():
    root = Path(__file__).resolve().parents[2] / "examples"
    files = sorted(root.glob("*/*.rml")) + sorted(root.glob("*/*.rmap"))
    for f in files:
        parse(f.read_text(encoding="utf-8"), "mission" if f.suffix == ".rml" else "map", str(f))


def test_doctests():
    from rmc.compiler.frontend import format as format_module
    from rmc.compiler.frontend import parser as parser_module
    for module in (parser_module, dump_module, format_module):
        assert doctest.testmod(module).failed == 0


# ---------------------------------------------------------------------------------- the grammar

def test_grammars_have_no_conflicts(caplog):
    """lark resolves shift/reduce conflicts silently (as shifts): the grammars must have none."""
    caplog.set_level(logging.DEBUG, logger="lark")
    for name in ("mission.lark", "map.lark"):
        lark.Lark.open_from_package("rmc.grammar", name, parser="lalr", propagate_positions=True,
                                    maybe_placeholders=True)
    assert "conflict" not in caplog.text.lower(), caplog.text


_FILL = {"R": "nao1", "REGION": "kitchen", "MODEL": "humanoid", "SENSOR": "alarm", "ACTION": "pickup",
         "GROUP": "rooms", "COND": "alarm", "FORMULA": "[](a)", "NAME": "x", "KEY": "radius", "VALUE": "0.3",
         "FILE": "house.rmap", "P": "(0, 0)", "SHAPE": "box (0, 0) (1, 1)", "F": "a"}


def fill(form: str) -> str:
    return re.sub(r"\b[A-Z]+\b", lambda m: _FILL[m.group()], form)


@pytest.mark.parametrize("form", MISSION_FORMS)
def test_every_mission_form_parses(form):
    assert len(parse(fill(form)).items) == 1


@pytest.mark.parametrize("form", MAP_FORMS)
def test_every_map_form_parses(form):
    assert len(parse(fill(form), "map").items) == 1


@pytest.mark.parametrize("form", CONDITION_FORMS)
def test_every_condition_form_parses(form):
    assert isinstance(parse("always " + fill(form)).items[0], ast.Always)


@pytest.mark.parametrize("form", FORMULA_FORMS)
def test_every_formula_form_parses(form):
    assert isinstance(parse("ltl sys safety: " + fill(form)).items[0], ast.RawLtl)


# --------------------------------------------------------------------------------- meanings

def test_lists_mean_the_same():
    trees = [parse(f"nao1 patrols {x}").items[0] for x in ("a, b and c", "a, b, c", "a and b and c",
                                                           "a, b, and c")]
    assert all(t == trees[0] for t in trees)
    assert [n.text for n in trees[0].regions] == ["a", "b", "c"]


def test_and_in_conditions_is_conjunction():
    cond = parse("always a and b").items[0].cond
    assert cond == ast.AndC((ast.SensorIs(ast.Name("a")), ast.SensorIs(ast.Name("b"))))


def test_tenses():
    pairs = {"is in x": (ast.InRegion, "present"), "was in x": (ast.InRegion, "past"),
             "is moving to x": (ast.MovingTo, "present"), "was moving to x": (ast.MovingTo, "past"),
             "senses x": (ast.Senses, "present"), "sensed x": (ast.Senses, "past"),
             "is doing x": (ast.Doing, "present"), "was doing x": (ast.Doing, "past"),
             "has done x": (ast.HasDone, "present"), "had done x": (ast.HasDone, "past"),
             "is blocked": (ast.Blocked, "present"), "was blocked": (ast.Blocked, "past")}
    for text, (kind, tense) in pairs.items():
        cond = parse(f"always r {text}").items[0].cond
        assert type(cond) is kind and cond.tense == tense, text


def test_precedence_not_and_or():
    cond = parse("always not a and b or c").items[0].cond
    a, b, c = (ast.SensorIs(ast.Name(n)) for n in "abc")
    assert cond == ast.OrC((ast.AndC((ast.NotC(a), b)), c))
    assert parse("always start of a and b").items[0].cond == ast.AndC((ast.Edge(True, a), b))


def test_pairwise_blocked():
    cond = parse("always x and r1 and r2 were blocked").items[0].cond
    r1, r2 = ast.Subject(ast.Name("r1")), ast.Subject(ast.Name("r2"))
    assert cond == ast.AndC((ast.SensorIs(ast.Name("x")), ast.Blocked((r1, r2), "past")))
    assert parse("always r1 and r2 are blocked").items[0].cond == ast.Blocked((r1, r2))
    [d] = errors("always not r2 are blocked")
    assert d.code == "E0002" and d.primary.text == "r2 are blocked"


def test_subjects_and_groups():
    s = parse("if any alarms then every robot goes to hall").items[0]
    assert s.cond == ast.SensorIs(ast.GroupRef("any", ast.Name("alarms")))
    assert s.then.subject.is_each
    v = parse("each robot visits all rooms infinitely often").items[0]
    assert v.subject.is_each and v.group == ast.GroupRef("all", ast.Name("rooms")) and v.regions == ()


def test_declarations():
    r = parse("robot eve is an holonomic starting in hall").items[0]
    assert (r.article, r.model.text, r.start.text, r.plural) == ("an", "holonomic", "hall", False)
    rs = parse("robots a, b and c are quadrotor").items[0]
    assert rs.plural and [n.text for n in rs.names] == ["a", "b", "c"]
    m = parse("model fast is a holonomic with speed 2, radius -0.5 and height 1e1").items[0]
    assert [(p.key.text, p.value) for p in m.params] == [("speed", 2.0), ("radius", -0.5), ("height", 10.0)]
    assert parse("assume nao1.garbage starts true").items[0] == ast.AssumeStarts(
        ast.LName((ast.Name("nao1"), ast.Name("garbage"))), True)
    assert parse('use map "a b/c.rmap"').items[0].path == "a b/c.rmap"


def test_raw_ltl_precedence():
    f = parse("ltl sys safety: a -> b -> c <-> !d | e & f").items[0].formula
    a, b, c, d, e, g = (ast.LName((ast.Name(n),)) for n in "abcdef")
    assert f == ast.LBinary("<->", ast.LBinary("->", a, ast.LBinary("->", b, c)),
                            ast.LBinary("|", ast.LUnary("!", d), ast.LBinary("&", e, g)))
    assert parse("ltl env safety: <>a").items[0].formula == ast.LUnary("<>", a)
    assert parse("ltl sys liveness: []<>a").items[0].formula == ast.LUnary("[]<>", a)
    assert parse("ltl sys liveness: [] <>a").items[0].formula == ast.LUnary("[]", ast.LUnary("<>", a))
    s = parse("ltl sys init: r in x & r to y & r1.r2.blocked").items[0]
    assert s.section == "sys init"
    assert s.formula.lhs.lhs == ast.LIn(ast.Name("r"), ast.Name("x"))


def test_keywords_as_names():
    tree = parse("robot hall is a humanoid starting in start\nhall patrols bedroom, door, top and end\n"
                 "hall avoids bottom, stairs, opening, living_room, kitchen\nregion_x starts in robot")
    assert [n.text for n in tree.items[1].regions] == ["bedroom", "door", "top", "end"]
    m = parse("region box box (0, 0) (1, 1)\nregion region polygon (0, 0) (1, 0) (0, 1)", "map")
    assert [i.name.text for i in m.items] == ["box", "region"]


def test_line_structure_and_comments():
    tree = parse("# top\nnao1 patrols a and b.  # why\nalways (a and\n  # inside\n  b)  # end\n")
    assert len(tree.items) == 2
    assert [(c.text, c.line, c.trailing) for c in tree.comments] == [
        ("# top", 1, False), ("# why", 2, True), ("# inside", 4, False), ("# end", 5, True)]
    assert parse("always a.").items == parse("always a").items
    assert parse('use map "x#y.rmap"  # c').items[0].path == "x#y.rmap"
    assert parse("").items == () and parse("\n\n# only\n").items == ()
    assert parse("always a\r\nalways b\r\n").items == parse("always a\nalways b").items


def test_map_forms():
    m = parse("map h\ndimension 3\nboundary box (0, 0, 0) (1, 1, 1)\nregion a mesh \"a.stl\"\n"
              "obstacle o polyhedron (0,0,0) (1,0,0) (0,1,0) (0,0,1)\nconnect a b\ndisconnect b c", "map")
    kinds = [type(i).__name__ for i in m.items]
    assert kinds == ["MapHeader", "DimensionDecl", "BoundaryDecl", "RegionDecl", "ObstacleDecl", "LinkDecl",
                     "LinkDecl"]
    assert m.items[1].value == 3 and m.items[2].shape.hi.coords == (1.0, 1.0, 1.0)
    assert m.items[3].shape == ast.MeshShape("a.stl") and [i.connect for i in m.items[5:]] == [True, False]
    assert parse("region a box (0, 0) (1, 1, 1)", "map").items[0].shape.hi.coords == (1.0, 1.0, 1.0)


# ------------------------------------------------------------------------------------- spans

@pytest.mark.parametrize("case", [c for c in CASES if not c.startswith("err_")])
def test_spans_cover_their_text(case):
    path = GOLDEN / case
    tree = parse(path.read_text(encoding="utf-8"), "mission" if path.suffix == ".rml" else "map")
    for item in tree.items:
        for node in nodes(item):
            span = node.span
            assert span is not None, node
            assert span.text == span.text.strip() and span.text, (node, span.text)
            if isinstance(node, ast.Name):
                assert span.text == node.text
            if isinstance(node, (ast.Paren, ast.LParen)):
                assert span.text[0] == "(" and span.text[-1] == ")"
            for child in nodes(tuple(getattr(node, f.name) for f in dataclasses.fields(node) if f.name != "span")):
                assert span.start <= child.span.start and child.span.end <= span.end, (node, child)
        assert not item.span.text.endswith("."), item.span.text


# ------------------------------------------------------------------------------------ errors

@pytest.mark.parametrize("code,text,kind", [
    ("E0001", "nao1 patrol kitchen", "mission"),
    ("E0001", "hello world", "mission"),
    ("E0001", "regoin a box (0, 0) (1, 1)", "map"),
    ("E0002", "if alarm then nao1 goes to", "mission"),
    ("E0003", 'use map "house.rmap', "mission"),
    ("E0003", "sensor g@rbage", "mission"),
    ("E0004", "always (a and b", "mission"),
    ("E0004", "always a)", "mission"),
    ("E0005", "region a box (0, 0) (1, 1, 1, 1)", "map"),
    ("E0005", "region a box (0, 0) (1.2.3, 1)", "map"),
    ("E0005", "dimension two", "map"),
    ("E0005", "model m is a holonomic with radius big", "mission"),
])
def test_error_codes(code, text, kind):
    [d] = errors(text, kind)
    assert d.code == code
    assert d.help and d.primary is not None
    rendered = d.render()
    assert rendered.startswith(f"error[{code}]") and "^" in rendered and "--> m." in rendered


def test_unknown_sentence_names_the_closest_form():
    [d] = errors("nao1 patrol kitchen and bedroom")
    assert d.help == 'did you mean "R patrols REGION and REGION"?'
    assert d.primary.text == "patrol"
    [d] = errors("nao1 go to kitchen")
    assert "R goes to REGION and stays there" in d.help


def test_expected_in_words():
    [d] = errors("if alarm then nao1 goes to")
    assert d.message == "expected a region name after `goes to`"
    assert (d.primary.start, d.primary.end) == (26, 26)


def test_every_error_line_is_reported():
    ds = errors("nao1 patrol a\nalways (a\nnao1 patrols a and b\nuse map \"x\nsensor\n")
    assert [(d.code, d.primary.line) for d in ds] == [("E0001", 1), ("E0004", 2), ("E0003", 4), ("E0002", 5)]


def test_unclosed_parenthesis_recovers_after_its_line():
    ds = errors("always (a and\nnao1 patrol b\nalways b")
    assert [(d.code, d.primary.line) for d in ds] == [("E0004", 1), ("E0001", 2)]


@pytest.mark.parametrize("mistake", MISTAKES, ids=lambda m: m.message[:40])
def test_mistake_examples_get_their_message(mistake):
    grammar = _grammar(mistake.kind)
    for example in mistake.examples:
        failure = grammar.parse_chunk(example)
        assert not isinstance(failure, lark.Tree), example
        d = diagnose(grammar.errors, Source("m", example), 0, example, failure)
        assert (d.code, d.message) == (mistake.code, mistake.message), example


# -------------------------------------------------------------------------------------- fuzz

_SEED_FILES = [p for p in sorted(GOLDEN.iterdir()) if p.suffix in (".rml", ".rmap")]
_ALPHABET = list("()\"#.,:!&|-<>[]_ \n\tax9+") + ["and", "is", "in", " if ", "then", "é", "\r", "->", "[]<>"]


@st.composite
def mutated(draw):
    path = draw(st.sampled_from(_SEED_FILES))
    text = path.read_text(encoding="utf-8")
    for _ in range(draw(st.integers(1, 6))):
        op = draw(st.sampled_from(["insert", "delete", "duplicate", "swap"]))
        i = draw(st.integers(0, len(text)))
        j = draw(st.integers(i, min(len(text), i + 12)))
        if op == "insert":
            text = text[:i] + draw(st.sampled_from(_ALPHABET)) + text[i:]
        elif op == "delete":
            text = text[:i] + text[j:]
        elif op == "duplicate":
            text = text[:j] + text[i:j] + text[j:]
        else:
            k = draw(st.integers(0, len(text)))
            a, b = sorted((i, k))
            text = text[:a] + text[b:b + (j - i)] + text[a + (j - i):b] + text[a:a + (j - i)] + text[b + (j - i):]
    return ("mission" if path.suffix == ".rml" else "map"), text


@settings(max_examples=int(__import__("os").environ.get("RMC_FUZZ", 250)), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_fuzz_only_diagnostics(case):
    """Mutated files parse or fail with diagnostics; whatever parses formats back to the same tree."""
    kind, text = case
    try:
        tree = parse(text, kind)
    except DiagnosticError as e:
        for d in e.diagnostics:
            assert d.code in ("E0001", "E0002", "E0003", "E0004", "E0005")
            assert d.primary is not None and d.help
            d.render()
        return
    fmt = (format_mission if kind == "mission" else format_map)(tree)
    again = parse(fmt, kind)
    assert again == tree, fmt
    assert (format_mission if kind == "mission" else format_map)(again) == fmt


def test_deep_nesting_is_a_diagnostic_not_a_crash():
    assert parse("always " + "(" * 50 + "a" + ")" * 50).items
    [d] = errors("always " + "(" * 500 + "a" + ")" * 500)
    assert d.code == "E0002" and "nested too deeply" in d.message
    [d] = errors("ltl sys safety: " + " & ".join(["a"] * 2000))
    assert "nested too deeply" in d.message
    assert len(parse("always " + " and ".join(["a"] * 3000)).items[0].cond.args) == 3000


@settings(max_examples=int(__import__("os").environ.get("RMC_FUZZ", 150)), deadline=None)
@given(st.text(st.characters(blacklist_categories=("Cs",)), max_size=80), st.sampled_from(["mission", "map"]))
def test_random_text_only_diagnostics(text, kind):
    try:
        parse(text, kind)
    except DiagnosticError as e:
        assert all(d.primary is not None and d.help for d in e.diagnostics)
