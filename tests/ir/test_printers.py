"""Printers of the GR(1) IR (ltl, slugsin, json) and the binary encoding: goldens, round-trip
properties, and a differential test against slugs (only when $SLUGS names its binary)."""

from __future__ import annotations

import doctest
import importlib
import json
import os
import random
import subprocess
from dataclasses import replace
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rmc.compiler.diagnostics import DiagnosticError, Source
from rmc.compiler.encoding import (bit_names, decode, decode_valuation, domain_constraint, encode_expr,
                                   encode_spec, encode_valuation)
from rmc.compiler.ir import (ENV, FALSE, SECTIONS, SYS, TRUE, ActionPair, And, Eq, Formula, Iff, Implies,
                             Motion, Next, Not, Or, PairDeadlock, Provenance, RobotMotion, Spec, Var, Variable, evaluate,
                             validate)
from rmc.compiler.frontend.parser.ltl import read_ltl
from rmc.compiler.frontend.parser.slugsin import read_slugsin
from rmc.compiler.printers import FORMATS
from rmc.compiler.printers.json import print_json, read_json, spec_to_json
from rmc.compiler.printers.ltl import format_expr, print_ltl
from rmc.compiler.printers.slugsin import prefix, print_slugsin

MODULES = ("rmc.compiler.encoding", "rmc.compiler.printers.ltl", "rmc.compiler.printers.slugsin",
           "rmc.compiler.printers.json", "rmc.compiler.frontend.parser.ltl", "rmc.compiler.frontend.parser.slugsin")
EXTENSIONS = {"ltl": "ltl", "slugsin": "slugsin", "json": "json"}


@pytest.mark.parametrize("module", MODULES)
def test_doctests(module):
    result = doctest.testmod(importlib.import_module(module))
    assert result.failed == 0 and result.attempted > 0


# ------------------------------------------------------------------------------ hand-built specs

def f(expr, prov: Provenance | None = None) -> Formula:
    return Formula(expr, prov or Provenance())


a, b, c, d = Var("a"), Var("b"), Var("c"), Var("d")
X = Next


def spec_booleans() -> Spec:
    src = Source("booleans.rml", "always a\nc follows b\nd is not c\n")
    return Spec(
        "booleans",
        (Variable("a", ENV), Variable("b", ENV), Variable("c", SYS), Variable("d", SYS)),
        env_init=(f(And((Not(a), Not(b)))), f(TRUE)),
        env_safety=(f(Implies(a, X(a)), Provenance(src.span(0, 8), "lower", "a stays")),
                    f(Iff(X(b), Not(b))),
                    f(Or((FALSE, X(Not(a)))))),
        env_liveness=(f(Or((a, b))), f(Not(X(a)))),
        sys_init=(f(Or((c, Not(d)))), f(Iff(c, a))),
        sys_safety=(f(Iff(X(c), And((a, X(b)))), Provenance(src.span(9, 20), "lower")),
                    f(Or((Not(And((c, d))), X(d)))),
                    f(Not(Iff(X(c), X(d))), Provenance(src.span(21, 31), "lower", "d is not c")),
                    f(And((And((a, b)), c, Or((Or((a, b)), d))))),
                    f(Implies(a, Implies(b, X(c)))),
                    f(Implies(Implies(a, b), X(c))),
                    f(Iff(Iff(a, b), Iff(X(c), d))),
                    f(Not(Not(Next(And((c, Not(d))))))),
                    f(X(Implies(c, Or((d, Implies(c, d))))))),
        sys_liveness=(f(c), f(And((X(d), Not(a)))), f(FALSE)),
    )


def spec_enums() -> Spec:
    regions = ("r1", "r2", "r3")
    src = Source("enums.rml", "robot goes to r3\n")
    return Spec(
        "enums",
        (Variable("bot.region", ENV, regions), Variable("bot.target", SYS, regions),
         Variable("heading", SYS, ("n", "e", "s", "w")), Variable("mode", SYS, ("m0", "m1", "m2", "m3", "m4")),
         Variable("only", ENV, ("one",)), Variable("alarm", ENV)),
        env_init=(f(Eq("bot.region", "r1")), f(Eq("only", "one"))),
        env_safety=(f(Implies(And((Eq("bot.region", "r1"), Eq("bot.target", "r2"))),
                              Or((X(Eq("bot.region", "r1")), X(Eq("bot.region", "r2"))))),
                      Provenance(None, "encode-motion", "bot heading from r1 to r2 ends in one of them")),),
        env_liveness=(f(Or((Not(Eq("bot.target", "r3")), X(Eq("bot.region", "r3"))))),),
        sys_init=(f(And((Eq("heading", "n"), Eq("mode", "m0"), Not(Eq("bot.target", "r3"))))),),
        sys_safety=(f(Implies(X(Eq("bot.region", "r1")), Or((X(Eq("bot.target", "r1")), X(Eq("bot.target", "r2")))))),
                    f(Iff(X(Var("alarm")), X(Eq("mode", "m4")))),
                    f(Implies(Eq("heading", "w"), X(Not(Eq("heading", "e")))))),
        sys_liveness=(f(Eq("bot.region", "r3"), Provenance(src.span(0, 16), "lower", "goal")),
                      f(Or((Eq("mode", "m2"), Eq("mode", "m3"))))),
        motion=Motion(robots=(RobotMotion("bot", "bot.region", "bot.target"),),
                      actions=(ActionPair("beep", "beep", "beep.done"),),
                      regions=regions,
                      adjacency=(("r1", ("r1", "r2")), ("r2", ("r1", "r2", "r3")), ("r3", ("r2", "r3")))),
        passes=("lower", "encode-motion"),
    )


def spec_quoting() -> Spec:
    """Names that are keywords or not identifiers (all still valid slugs tokens)."""
    return Spec(
        "quoting-1",
        (Variable("next", ENV), Variable("true", SYS), Variable("a-b", SYS, ("0", "1", "spec")),
         Variable("x@1'y", ENV), Variable("ünï", SYS)),
        sys_init=(f(And((Var("true"), Eq("a-b", "spec")))),),
        sys_safety=(f(Implies(X(Var("next")), X(Eq("a-b", "0")))), f(Or((Var("x@1'y"), Var("ünï"))))),
    )


def spec_shared() -> Spec:
    """A DAG: one sub-formula object used twice (printed with slugs memory)."""
    s = Or((X(a), And((X(b), c))))
    t = Iff(s, X(c))
    return Spec("shared", (Variable("a", ENV), Variable("b", ENV), Variable("c", SYS)),
                sys_safety=(f(And((Implies(s, X(c)), t, Not(t)))), f(Or((s, s)))),
                sys_liveness=(f(And((t, Iff(X(c), s)))),))


CASES = {"booleans": spec_booleans, "enums": spec_enums, "quoting": spec_quoting, "shared": spec_shared}


@pytest.mark.parametrize("fmt", sorted(FORMATS))
@pytest.mark.parametrize("case", sorted(CASES))
def test_golden(golden, case, fmt):
    spec = CASES[case]()
    assert not validate(spec)
    text = FORMATS[fmt](spec)
    golden.check(f"printers/{case}.{EXTENSIONS[fmt]}", text)
    assert FORMATS[fmt](spec) == text  # deterministic


@pytest.mark.parametrize("case", sorted(CASES))
def test_golden_round_trips(case):
    spec = CASES[case]()
    assert read_ltl(print_ltl(spec)) == spec
    assert read_json(print_json(spec)) == spec
    back = read_slugsin(print_slugsin(spec), f"{case}.slugsin")
    assert_equivalent(encode_spec(spec), back, random.Random(case), 64)


def test_ltl_expression_syntax():
    assert format_expr(And((Or((a, b)), c))) == "(a | b) & c"
    assert format_expr(Or((And((a, b)), c))) == "a & b | c"
    assert format_expr(Implies(Implies(a, b), c)) == "(a -> b) -> c"
    assert format_expr(Implies(a, Implies(b, c))) == "a -> b -> c"
    assert format_expr(Iff(Iff(a, b), c)) == "(a <-> b) <-> c"
    assert format_expr(Iff(Implies(a, b), Or((c, d)))) == "a -> b <-> c | d"
    assert format_expr(Not(Eq("x", "v"))) == "!(x = v)"
    assert format_expr(Not(Not(a))) == "!!a"
    assert format_expr(Not(X(Eq("x", "v")))) == "!next(x = v)"
    assert format_expr(And((Eq("x", "v"), Eq("y", "w")))) == "x = v & y = w"
    assert format_expr(And(())) == "true" and format_expr(Or((a,))) == "a"


def test_slugsin_prefix_forms():
    assert prefix(Implies(a, b)) == "| ! a b"
    assert prefix(Iff(a, b)) == "! ^ a b"
    assert prefix(Not(Iff(a, b))) == "^ a b"
    assert prefix(And((a, b, c))) == "& a & b c"
    assert prefix(Or((a,))) == "a" and prefix(Or(())) == "0" and prefix(And(())) == "1"
    assert prefix(X(And((a, Not(b))))) == "& a' ! b'"
    s = And((a, b))
    assert prefix(Or((s, s))) == "$ 2 & a b | ? 0 ? 0"
    assert prefix(Or((X(s), s, X(s)))) == "$ 2 & a' b' | ? 0 | & a b ? 0"
    lit = Not(a)
    assert prefix(Or((lit, lit))) == "| ! a ! a"  # `? i` would not be shorter


def test_slugsin_printer_errors(golden):
    out = []
    for spec in (Spec("s", (Variable("x y", ENV),)),
                 Spec("s", (Variable("a", ENV), Variable("a'", SYS))),
                 Spec("s", (Variable("a", SYS),), sys_safety=(f(X(Not(X(a)))),)),
                 Spec("s", (Variable("x", ENV, ("u", "v", "w")), Variable("x@1", SYS)))):
        with pytest.raises(DiagnosticError) as e:
            print_slugsin(spec)
        out.append(str(e.value))
    golden.check("printers/errors/printer.err", "\n\n".join(out) + "\n")


def test_slugsin_comments_option():
    text = print_slugsin(spec_booleans(), comments=False)
    assert "#" not in text
    assert print_slugsin(spec_booleans()).count("# booleans.rml:") == 3


def test_printers_do_not_recurse():
    e = Var("a")
    for _ in range(20_000):
        e = Not(And((e, Var("b"))))  # alternating operators: nothing flattens
    spec = Spec("deep", (Variable("a", ENV), Variable("b", SYS)), sys_liveness=(f(e),))
    texts = {name: printer(spec) for name, printer in FORMATS.items()}
    assert texts["ltl"].count("!(") == 20_000
    back = read_slugsin(texts["slugsin"], "deep.slugsin")
    assert print_slugsin(back, comments=False) == print_slugsin(spec, comments=False)


# ----------------------------------------------------------------------------------- encoding

@pytest.mark.parametrize("k", range(1, 18))
def test_domain_constraint_exact(k):
    var = Variable("x", SYS, tuple(f"v{i}" for i in range(k)))
    names = bit_names(var)
    assert len(names) == max(1, (k - 1).bit_length())
    assert names[0] == f"x@0.0.{k - 1}" and all(n == f"x@{i}" for i, n in enumerate(names) if i)
    constraint = domain_constraint(var)
    assert (constraint is None) == (k == 1 << len(names))
    for code in range(1 << len(names)):
        bits = {n: bool(code >> j & 1) for j, n in enumerate(names)}
        inside = decode(var, bits) is not None
        assert inside == (code < k)
        assert constraint is None or evaluate(constraint, bits) == inside
        if inside:
            assert encode_valuation(Spec("s", (var,)), {"x": decode(var, bits)}) == bits


def test_encode_spec_adds_domain_constraints():
    spec = encode_spec(spec_enums())
    assert all(v.is_bool for v in spec.variables)
    notes = {s: [g.provenance.note for g in spec.section(s) if g.provenance.origin == "encoding"] for s in SECTIONS}
    assert notes["env_init"] == ["`bot.region` takes one of its 3 values", "`only` takes its only value"]
    assert notes["env_safety"] == notes["env_init"]
    assert notes["sys_init"] == ["`bot.target` takes one of its 3 values", "`mode` takes one of its 5 values"]
    assert notes["sys_safety"] == notes["sys_init"]
    assert not notes["env_liveness"] and not notes["sys_liveness"]
    assert not validate(spec)


def test_encoding_name_clash():
    with pytest.raises(DiagnosticError, match="E0720"):
        encode_spec(Spec("s", (Variable("x", ENV, ("u", "v", "w")), Variable("x@1", SYS))))


# ------------------------------------------------------------------------- random specs (hypothesis)

SAFE_NAMES = ("a", "b", "c", "x.y", "nao1.region", "nao1.pickup", "next", "true", "a-b", "v_1", "9lives",
              "spec", "env", "r@2", "ünï", "x'y")
EXOTIC_NAMES = SAFE_NAMES + ("with space", 'quo"te', "back\\slash", "new\nline", "", "->", "#")
VALUES = ("bedroom", "hall", "kitchen", "0", "1", "true", "next", "a b", "x-y", "v.2", "", "é")
ORIGINS = ("source", "lower", "encode-motion", "odd origin")
PROV_SOURCE = Source("mission.rml", "first line\nsecond line\n\nfourth\n")


@st.composite
def provenances(draw):
    span = None
    if draw(st.booleans()):
        start = draw(st.integers(0, len(PROV_SOURCE.text)))
        span = PROV_SOURCE.span(start, draw(st.integers(start, len(PROV_SOURCE.text))))
    return Provenance(span, draw(st.sampled_from(ORIGINS)), draw(st.text(max_size=12)))


def atoms(variables):
    options = [st.sampled_from([TRUE, FALSE])]
    bools = [Var(v.name) for v in variables if v.is_bool]
    eqs = [Eq(v.name, x) for v in variables if not v.is_bool for x in v.domain]
    if bools:
        options.append(st.sampled_from(bools))
    if eqs:
        options.append(st.sampled_from(eqs))
    return st.one_of(*options)


def grow(base, max_leaves=12):
    return st.recursive(base, lambda kids: st.one_of(
        kids.map(Not),
        st.lists(kids, min_size=2, max_size=4).map(lambda xs: And(tuple(xs))),
        st.lists(kids, min_size=2, max_size=4).map(lambda xs: Or(tuple(xs))),
        st.tuples(kids, kids).map(lambda p: Implies(*p)),
        st.tuples(kids, kids).map(lambda p: Iff(*p))), max_leaves=max_leaves)


def section_exprs(variables, section):
    """Expressions allowed in `section` (so that the LTL reader accepts them)."""
    env = [v for v in variables if v.owner == ENV]
    if section == "env_init":
        return grow(atoms(env))
    if section == "sys_init":
        return grow(atoms(variables))
    primed = env if section == "env_safety" else variables
    return grow(st.one_of(atoms(variables), grow(atoms(primed), 4).map(Next)))


@st.composite
def variable_lists(draw, names):
    chosen = draw(st.lists(st.sampled_from(names), min_size=1, max_size=5, unique=True))
    out = []
    for name in chosen:
        k = draw(st.sampled_from((None, None, 1, 2, 3, 4, 5)))
        domain = None if k is None else tuple(draw(st.lists(st.sampled_from(VALUES), min_size=k, max_size=k,
                                                            unique=True)))
        out.append(Variable(name, draw(st.sampled_from((ENV, SYS))), domain))
    return tuple(out)


@st.composite
def motions(draw, names):
    n = st.sampled_from(names)
    if not draw(st.booleans()):
        return Motion()
    regions = tuple(draw(st.lists(n, max_size=3, unique=True)))
    return Motion(
        robots=tuple(RobotMotion(*draw(st.tuples(n, n, n)), draw(st.none() | n),
                                 tuple(draw(st.lists(n, max_size=3))))
                     for _ in range(draw(st.integers(0, 2)))),
        actions=tuple(ActionPair(*draw(st.tuples(n, n, n))) for _ in range(draw(st.integers(0, 2)))),
        regions=regions,
        adjacency=tuple((r, tuple(draw(st.lists(n, max_size=3)))) for r in regions),
        pairs=tuple(PairDeadlock(*draw(st.tuples(n, n, n))) for _ in range(draw(st.integers(0, 2)))))


@st.composite
def specs(draw, names=SAFE_NAMES, values=VALUES):
    variables = draw(variable_lists(names))
    sections = {s: tuple(Formula(e, draw(provenances()))
                         for e in draw(st.lists(section_exprs(variables, s), max_size=3)))
                for s in SECTIONS}
    return Spec(draw(st.sampled_from(names + ("garbage_collection",))), variables,
                motion=draw(motions(names)), passes=tuple(draw(st.lists(st.sampled_from(ORIGINS), max_size=3))),
                **sections)


@st.composite
def any_specs(draw):
    """Any IR the dataclasses allow: nested next, And/Or of any arity, names and values of any text."""
    variables = draw(variable_lists(EXOTIC_NAMES))
    names = [v.name for v in variables] + ["undeclared"]
    leaf = st.one_of(st.sampled_from([TRUE, FALSE]), st.sampled_from(names).map(Var),
                     st.tuples(st.sampled_from(names), st.text(max_size=3)).map(lambda p: Eq(*p)))
    expr = st.recursive(leaf, lambda kids: st.one_of(
        kids.map(Not), kids.map(Next),
        st.lists(kids, max_size=3).map(lambda xs: And(tuple(xs))),
        st.lists(kids, max_size=3).map(lambda xs: Or(tuple(xs))),
        st.tuples(kids, kids).map(lambda p: Implies(*p)), st.tuples(kids, kids).map(lambda p: Iff(*p))),
        max_leaves=10)
    sections = {s: tuple(Formula(e, draw(provenances())) for e in draw(st.lists(expr, max_size=2)))
                for s in SECTIONS}
    return Spec(draw(st.text(max_size=8)), variables, motion=draw(motions(EXOTIC_NAMES)),
                passes=tuple(draw(st.lists(st.text(max_size=5), max_size=2))), **sections)


FAST = settings(max_examples=60, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@FAST
@given(specs(names=EXOTIC_NAMES))
def test_ltl_round_trip(spec):
    text = print_ltl(spec)
    assert read_ltl(text) == spec
    assert print_ltl(read_ltl(text), comments=False) == print_ltl(spec, comments=False)


@FAST
@given(any_specs())
def test_json_round_trip(spec):
    text = print_json(spec)
    assert json.loads(text) == spec_to_json(spec)
    back = read_json(text, check=False)
    assert back == spec
    assert [[(g.provenance.origin, g.provenance.note) for g in fs] for _, fs in back.sections()] == \
           [[(g.provenance.origin, g.provenance.note) for g in fs] for _, fs in spec.sections()]


@FAST
@given(any_specs())
def test_json_restores_spans_with_sources(spec):
    text = print_json(spec)
    back = read_json(text, sources={PROV_SOURCE.path: PROV_SOURCE}, check=False)
    assert print_json(back) == text
    for (_, ours), (_, theirs) in zip(spec.sections(), back.sections()):
        for g, h in zip(ours, theirs):
            assert (g.provenance.span is None) == (h.provenance.span is None)
            if g.provenance.span is not None:
                assert (h.provenance.span.start, h.provenance.span.end) == (g.provenance.span.start,
                                                                            g.provenance.span.end)


def random_valuation(rng: random.Random, spec: Spec) -> dict[str, object]:
    return {v.name: rng.random() < 0.5 if v.is_bool else rng.choice(v.domain) for v in spec.variables}


SEEDS = st.integers(0, 2**32 - 1).map(random.Random)  # valuations from a seed: little entropy drawn


@FAST
@given(specs(), SEEDS)
def test_encode_expr_preserves_meaning(spec, rng):
    for _, formulas in spec.sections():
        for g in formulas:
            encoded = encode_expr(g.expr, spec)
            for _ in range(8):
                now, nxt = random_valuation(rng, spec), random_valuation(rng, spec)
                bits_now, bits_nxt = encode_valuation(spec, now), encode_valuation(spec, nxt)
                assert decode_valuation(spec, bits_now) == now
                assert evaluate(g.expr, now, nxt) == evaluate(encoded, bits_now, bits_nxt)


def assert_equivalent(expected: Spec, actual: Spec, rng: random.Random, samples: int) -> None:
    """Same Boolean variables (inputs first) and formula by formula the same truth on random bits."""
    assert [(v.name, v.owner) for v in actual.variables] == \
           [(v.name, v.owner) for v in expected.inputs + expected.outputs]
    for section in SECTIONS:
        ours, theirs = expected.section(section), actual.section(section)
        assert len(ours) == len(theirs), section
        for g, h in zip(ours, theirs):
            for _ in range(samples):
                now = {v.name: rng.random() < 0.5 for v in expected.variables}
                nxt = {v.name: rng.random() < 0.5 for v in expected.variables}
                assert evaluate(g.expr, now, nxt) == evaluate(h.expr, now, nxt), (section, g, h)


@FAST
@given(specs(), SEEDS)
def test_slugsin_round_trip_is_equivalent(spec, rng):
    text = print_slugsin(spec)
    back = read_slugsin(text, "random.slugsin")
    assert_equivalent(encode_spec(spec), back, rng, 16)
    assert read_slugsin(print_slugsin(back), "random.slugsin") == back  # a fixpoint after one round


# --------------------------------------------------------------------------- slugs differential

SLUGS = os.environ.get("SLUGS")
needs_slugs = pytest.mark.skipif(not SLUGS, reason="set SLUGS to the slugs binary to run differential tests")


def run_slugs(text: str, tmp_path: Path, name: str, options: tuple[str, ...] = ()) -> bool:
    path = tmp_path / f"{name}.slugsin"
    path.write_text(text, encoding="utf-8")
    done = subprocess.run([SLUGS, *options, str(path)], capture_output=True, text=True, timeout=120)
    if "RESULT: Specification is realizable." in done.stderr:
        return True
    if "RESULT: Specification is unrealizable." in done.stderr:
        return False
    raise AssertionError(f"slugs gave no result for {name}:\n{done.stdout}\n{done.stderr}")


def differential_cases() -> dict[str, tuple[Spec, bool]]:
    x, y = Var("x"), Var("y")
    bools = (Variable("x", ENV), Variable("y", SYS))
    echo = Spec("echo", bools, sys_safety=(f(Iff(X(y), X(x))),), sys_liveness=(f(y),),
                env_liveness=(f(x),))
    three = ("a", "b", "c")
    nowhere = And(tuple(Not(Eq("t", v)) for v in three))
    robot_vars = (Variable("r", ENV, three), Variable("t", SYS, three))
    adjacency = {"a": ("a", "b"), "b": ("a", "b", "c"), "c": ("b", "c")}
    robot = Spec(
        "robot", robot_vars,
        env_init=(f(Eq("r", "a")),),
        env_safety=tuple(f(Implies(Eq("t", v), X(Eq("r", v)))) for v in three),
        sys_safety=tuple(f(Implies(X(Eq("r", v)), Or(tuple(X(Eq("t", w)) for w in adjacency[v])))) for v in three),
        sys_liveness=(f(Eq("r", "a")), f(Eq("r", "c"))))
    s = And((X(x), X(y)))
    return {
        "echo": (echo, True),
        "echo_without_fairness": (Spec("echo_without_fairness", bools, sys_safety=echo.sys_safety,
                                       sys_liveness=echo.sys_liveness), False),
        # Without the domain constraint the system could pick the unused code 11 of `t`.
        "sys_domain": (Spec("sys_domain", (Variable("t", SYS, three),), sys_liveness=(f(nowhere),)), False),
        # Without it the environment could stay at the unused code of `r` forever.
        "env_domain": (Spec("env_domain", (Variable("r", ENV, three),),
                            sys_liveness=(f(Or(tuple(Eq("r", v) for v in three))),)), True),
        "robot": (robot, True),
        "robot_never_c": (robot.with_added(sys_safety=(f(Not(X(Eq("t", "c")))),)), False),
        # The environment may keep `alarm` on (then `mode` stays m4), or the robot in r1.
        "enums": (spec_enums(), False),
        "enums_mode_goal": (replace(spec_enums(), sys_liveness=spec_enums().sys_liveness[1:],
                                    env_liveness=(f(Not(Var("alarm"))),)), True),
        "shared_false": (Spec("shared_false", bools, sys_safety=(f(Implies(X(x), Iff(s, Not(s)))),)), False),
        "shared_true": (Spec("shared_true", bools, sys_safety=(f(Implies(X(x), Iff(s, s))),)), True),
    }


@needs_slugs
@pytest.mark.parametrize("name", sorted(differential_cases()))
def test_slugs_agrees(tmp_path, name):
    spec, expected = differential_cases()[name]
    text = print_slugsin(spec)
    if name.startswith("shared"):
        assert text.count("$ 2 ") == 1
    assert run_slugs(text, tmp_path, name) == expected


@needs_slugs
@pytest.mark.parametrize("case", sorted(CASES))
def test_slugs_loads_goldens(tmp_path, case):
    run_slugs(print_slugsin(CASES[case]()), tmp_path, case)
