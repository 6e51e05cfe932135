"""Canonical formatting: goldens, idempotence and round trips (on files and on random trees)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rmc.compiler.frontend import ast
from rmc.compiler.diagnostics import Source
from rmc.compiler.frontend.format import format_cond, format_ltl, format_map, format_mission, format_number
from rmc.compiler.frontend.parser import parse_map, parse_mission
from rmc.compiler.frontend.parser.forms import MISSION_FORMS
from rmc.compiler.frontend.parser.limits import MAX_NUMBER

GOLDEN = Path(__file__).resolve().parents[1] / "golden"
FORMAT_CASES = sorted(p.name for p in (GOLDEN / "format").iterdir()
                      if p.suffix in (".rml", ".rmap") and ".fmt." not in p.name)
VALID_PARSE_CASES = sorted(p for p in (GOLDEN / "parse").iterdir()
                           if p.suffix in (".rml", ".rmap") and not p.name.startswith("err_"))


def _kind(path: Path | str) -> tuple:
    is_map = str(path).endswith(".rmap")
    return (parse_map, format_map) if is_map else (parse_mission, format_mission)


def reformat(text: str, path: str = "m.rml") -> str:
    parse, fmt = _kind(path)
    return fmt(parse(Source(path, text)))


@pytest.mark.parametrize("case", FORMAT_CASES)
def test_golden(case, golden):
    path = GOLDEN / "format" / case
    out = reformat(path.read_text(encoding="utf-8"), case)
    golden.check(f"format/{path.stem}.fmt{path.suffix}", out)


@pytest.mark.parametrize("path", VALID_PARSE_CASES + [GOLDEN / "format" / c for c in FORMAT_CASES],
                         ids=lambda p: p.name)
def test_idempotent_and_meaning_preserving(path):
    parse, fmt = _kind(path)
    tree = parse(Source(path.name, path.read_text(encoding="utf-8")))
    once = fmt(tree)
    again = parse(Source(path.name, once))
    assert again == tree
    assert fmt(again) == once
    assert [c.text for c in again.comments] == [c.text for c in tree.comments]


def test_numbers():
    assert [format_number(x) for x in (2.0, 0.25, -1.5, 1e-07, 1e16, 0.1 + 0.2, -0.0)] == [
        "2", "0.25", "-1.5", "1e-07", "1e+16", "0.30000000000000004", "0"]
    assert reformat("region a box (1.50, +2) (1e1, .5)", "m.rmap") == "region a box (1.5, 2) (10, 0.5)\n"


def test_lists_and_articles():
    assert reformat("nao1 patrols a,b , c") == "nao1 patrols a, b and c\n"
    assert reformat("robot r is an x") == "robot r is an x\n"
    assert reformat("model m is an x with a 1 and b 2") == "model m is an x with a 1, b 2\n"
    assert reformat("every robot avoids a") == "each robot avoids a\n"


def test_blank_lines_and_comments():
    text = "\n\n# a\n\n\n\nalways x   # t\n\n\nalways y\n\n"
    assert reformat(text) == "# a\n\nalways x  # t\n\nalways y\n"
    assert reformat("") == "" and reformat("\n\n") == ""
    assert reformat("# only\n\n\n# comments") == "# only\n\n# comments\n"


def test_comments_inside_a_statement_move_before_it():
    text = "always (a and # one\n # two\n b) # three\n"
    assert reformat(text) == "# one\n# two\nalways (a and b)  # three\n"


def test_formatter_adds_only_needed_parentheses():
    a, b, c = (ast.SensorIs(ast.Name(n)) for n in "abc")
    assert format_cond(ast.NotC(ast.AndC((a, b)))) == "not (a and b)"
    assert format_cond(ast.AndC((ast.OrC((a, b)), c))) == "(a or b) and c"
    assert format_cond(ast.OrC((ast.AndC((a, b)), c))) == "a and b or c"
    assert format_cond(ast.AndC((ast.AndC((a, b)), c))) == "(a and b) and c"
    x, y, z = (ast.LName((ast.Name(n),)) for n in "xyz")
    assert format_ltl(ast.LBinary("->", ast.LBinary("->", x, y), z)) == "(x -> y) -> z"
    assert format_ltl(ast.LBinary("->", x, ast.LBinary("->", y, z))) == "x -> y -> z"
    assert format_ltl(ast.LBinary("&", ast.LBinary("|", x, y), z)) == "(x | y) & z"
    assert format_ltl(ast.LUnary("!", ast.LBinary("&", x, y))) == "!(x & y)"
    assert format_ltl(ast.LUnary("[]", ast.LUnary("<>", x))) == "[] <>x"
    assert format_ltl(ast.LUnary("next", ast.LBinary("&", x, y))) == "next(x & y)"


# ------------------------------------------------------------------------------ random trees

_NAMES = st.sampled_from(["nao1", "nao2", "hall", "kitchen", "x", "Door_2", "living_room", "_t"])
# Region names may be words that are keywords elsewhere, where only a name can follow.
_REGION_ONLY = st.sampled_from(["start", "end", "top", "robot", "if", "is", "stairs", "opening"])


def _name(strategy=_NAMES):
    return st.builds(ast.Name, strategy)


def _names(min_size=1):
    return st.lists(_name(), min_size=min_size, max_size=4).map(tuple)


_subject = st.one_of(st.builds(ast.Subject, _name()), st.just(ast.Subject(None)))
_named_subject = st.builds(ast.Subject, _name())
_tense = st.sampled_from(["present", "past"])
_target = st.one_of(_name(), st.builds(ast.GroupRef, st.sampled_from(["any", "all"]), _name()))

_cond_atoms = st.one_of(
    st.builds(ast.InRegion, _subject, _target, _tense),
    st.builds(ast.MovingTo, _subject, _target, _tense),
    st.builds(ast.Senses, _subject, _target, _tense),
    st.builds(ast.SensorIs, _target),
    st.builds(ast.Doing, _subject, _target, _tense),
    st.builds(ast.HasDone, _subject, _target, _tense),
    st.builds(lambda s, t: ast.Blocked((s,), t), _subject, _tense),
    st.builds(lambda a, b, t: ast.Blocked((a, b), t), _named_subject, _named_subject, _tense),
    st.builds(ast.BoolConst, st.booleans()),
)


def _cond_extend(inner):
    many = st.lists(inner, min_size=2, max_size=3).map(tuple)
    return st.one_of(st.builds(ast.NotC, inner), st.builds(ast.AndC, many), st.builds(ast.OrC, many),
                     st.builds(ast.Edge, st.booleans(), inner), st.builds(ast.Paren, inner))


conds = st.recursive(_cond_atoms, _cond_extend, max_leaves=8)

_lname = st.builds(ast.LName, st.lists(_name(), min_size=1, max_size=3).map(tuple))
_ltl_atoms = st.one_of(_lname, st.builds(ast.LIn, _name(), _name(_REGION_ONLY)),
                       st.builds(ast.LTo, _name(), _name()), st.builds(ast.LConst, st.booleans()))


def _ltl_extend(inner):
    return st.one_of(st.builds(ast.LUnary, st.sampled_from(["!", "next", "[]", "[]<>", "<>"]), inner),
                     st.builds(ast.LBinary, st.sampled_from(["&", "|", "->", "<->"]), inner, inner),
                     st.builds(ast.LParen, inner))


formulas = st.recursive(_ltl_atoms, _ltl_extend, max_leaves=8)

_region = _name(st.one_of(_NAMES, _REGION_ONLY))
_consequence = st.one_of(st.builds(ast.DoesAction, _subject, _name(), st.booleans()),
                         st.builds(ast.GoesTo, _subject, _region), st.builds(ast.StaysThere, _subject))
_number = st.one_of(st.integers(-1000, 1000).map(float),
                    st.floats(-MAX_NUMBER, MAX_NUMBER, allow_nan=False, width=64))
_path = st.text(st.characters(blacklist_characters='"\n\r', blacklist_categories=("Cs",)), max_size=12)
_sections = st.sampled_from([f"{a} {b}" for a in ("env", "sys") for b in ("init", "safety", "liveness")])

mission_items = st.one_of(
    st.builds(ast.MissionHeader, _name()),
    st.builds(ast.UseMap, _path),
    st.builds(lambda n, m, s, a: ast.RobotDecl((n,), m, s, False, a), _name(), _name(),
              st.none() | _region, st.sampled_from(["a", "an"])),
    st.builds(lambda ns, m: ast.RobotDecl(ns, m, None, True), _names(), _name()),
    st.builds(ast.StartDecl, _name(), _region),
    st.builds(ast.ModelDecl, _name(), _name(),
              st.lists(st.builds(ast.ModelParam, _name(), _number), max_size=3).map(tuple),
              st.sampled_from(["a", "an"])),
    st.builds(ast.SensorDecl, _name(), _names(0)),
    st.builds(ast.ActionDecl, _name(), _names(0)),
    st.just(ast.DynamicObstacles()),
    st.builds(ast.GroupDecl, _name(), _names()),
    st.builds(ast.Patrols, _subject, _names()),
    st.builds(lambda s, r: ast.Visits(s, regions=r), _subject, _names()),
    st.builds(lambda s, g: ast.Visits(s, group=g), _subject,
              st.builds(ast.GroupRef, st.sampled_from(["any", "all"]), _name())),
    st.builds(ast.EventuallyVisits, _subject, _region),
    st.builds(ast.GoesAndStays, _subject, _region),
    st.builds(ast.Avoids, _subject, _names()),
    st.builds(ast.IfThen, conds, _consequence),
    st.builds(ast.DoesIff, _subject, _name(), conds),
    st.builds(ast.DoesNotUnless, _subject, _name(), conds),
    st.builds(lambda c, n: ast.Always(c, negated=n), conds, st.booleans()),
    st.builds(lambda c: ast.Always(c, assumed=True), conds),
    st.builds(ast.InfinitelyOften, conds, st.booleans()),
    st.builds(ast.AssumeStarts, _lname, st.booleans()),
    st.builds(ast.RawLtl, _sections, formulas),
)

_coord = st.one_of(st.integers(-50, 50).map(float), st.floats(-1e6, 1e6, allow_nan=False))
_point = st.builds(ast.Point, st.lists(_coord, min_size=2, max_size=3).map(tuple))
_shapes = st.one_of(
    st.builds(ast.BoxShape, _point, _point),
    st.builds(ast.PolygonShape, st.lists(_point, min_size=3, max_size=5).map(tuple)),
    st.builds(ast.PolyhedronShape, st.lists(_point, min_size=4, max_size=6).map(tuple)),
    st.builds(ast.MeshShape, _path),
)
map_items = st.one_of(
    st.builds(ast.MapHeader, _name()),
    st.builds(ast.DimensionDecl, st.integers(0, 9)),
    st.builds(ast.BoundaryDecl, _shapes),
    st.builds(ast.RegionDecl, _name(st.one_of(_NAMES, _REGION_ONLY)), _shapes),
    st.builds(ast.ObstacleDecl, _name(), _shapes),
    st.builds(ast.LinkDecl, st.booleans(), _name(), _name()),
)

_settings = settings(max_examples=int(__import__("os").environ.get("RMC_FUZZ", 150)), deadline=None, suppress_health_check=[HealthCheck.too_slow])


@_settings
@given(st.lists(mission_items, max_size=6).map(tuple))
def test_random_missions_round_trip(items):
    """Formatting any tree gives text that parses to a tree that formats the same and round-trips."""
    text = format_mission(ast.MissionFile("m.rml", items))
    tree = parse_mission(Source("m.rml", text))
    assert format_mission(tree) == text
    assert parse_mission(Source("m.rml", format_mission(tree))) == tree
    assert _strip(tree.items) == _strip(items)


@_settings
@given(st.lists(map_items, max_size=6).map(tuple))
def test_random_maps_round_trip(items):
    text = format_map(ast.MapFile("m.rmap", items))
    tree = parse_map(Source("m.rmap", text))
    assert tree.items == items
    assert format_map(tree) == text


def _strip(value):
    """A tree without the parentheses the formatter may add, with nested `and`/`or` flattened."""
    if isinstance(value, tuple):
        return tuple(_strip(v) for v in value)
    if isinstance(value, (ast.Paren, ast.LParen)):
        return _strip(value.arg)
    if isinstance(value, (ast.AndC, ast.OrC)):
        args = []
        for a in (_strip(x) for x in value.args):
            args.extend(a.args if type(a) is type(value) else (a,))
        return type(value)(tuple(args))
    if hasattr(value, "__dataclass_fields__"):
        return type(value)(**{f: _strip(getattr(value, f)) for f in value.__dataclass_fields__ if f != "span"})
    return value


# Random files from the sentence templates, with random spacing, dots, comments and blank lines.
_FILL = {"R": _NAMES, "REGION": st.one_of(_NAMES, _REGION_ONLY), "MODEL": _NAMES, "SENSOR": _NAMES,
         "ACTION": _NAMES, "GROUP": _NAMES, "NAME": _NAMES, "KEY": _NAMES,
         "VALUE": st.sampled_from(["1", "-2.50", "3e2", ".5", "+7"]), "FILE": st.just("a b.rmap"),
         "COND": st.sampled_from(["alarm", "nao1 is in hall and not (x or y)", "start of a", "any g"]),
         "FORMULA": st.sampled_from(["[](a -> next(b))", "[]<>(r in x)", "!a & b | c", "(a<->b)"])}


@st.composite
def template_files(draw):
    lines = []
    for _ in range(draw(st.integers(0, 8))):
        form = draw(st.sampled_from(MISSION_FORMS))
        line = re.sub(r"\b[A-Z]+\b", lambda m: draw(_FILL[m.group()]), form)
        line = line.replace(" ", draw(st.sampled_from([" ", "  ", "\t"])))
        if draw(st.booleans()):
            line += draw(st.sampled_from([".", " .", ""]))
        if draw(st.integers(0, 3)) == 0:
            line += draw(st.sampled_from(["  # why", "#x", " # (not code)"]))
        lines.append(line)
        lines.extend([""] * draw(st.integers(0, 2)))
        if draw(st.integers(0, 4)) == 0:
            lines.append(draw(st.sampled_from(["# note", "   # indented note"])))
    return "\n".join(lines)


@_settings
@given(template_files())
def test_template_files_format_idempotently(text):
    tree = parse_mission(Source("m.rml", text))
    once = format_mission(tree)
    again = parse_mission(Source("m.rml", once))
    assert again == tree
    assert format_mission(again) == once
    assert "\n\n\n" not in once and not once.startswith("\n")
    assert len(again.comments) == len(tree.comments)
