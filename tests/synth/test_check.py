"""Tests of the independent strategy and counterstrategy checker (compiler/synth/check.py).

Hand-built machines over tiny specs (correct ones pass, each kind of defect is reported naming the
node), a property test against a brute-force reference that enumerates everything with
`ir.evaluate`, a large synthetic strategy, and certificates of the synthesizer's own output.
"""

from __future__ import annotations

import doctest
import importlib
import itertools
import random
from dataclasses import replace
from collections import deque

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rmc.compiler.encoding import encode_spec, encode_valuation
from rmc.compiler.ir import (ENV, FALSE, SYS, TRUE, And, Eq, Formula, Iff, Implies, Next, Not, Or, Spec, Var,
                             Variable, conj, evaluate)
from rmc.compiler.synth.check import LIMIT, CheckReport, check, check_counterstrategy, check_strategy
from rmc.compiler.synth.machine import COUNTERSTRATEGY, STRATEGY, Machine, Node

r, g, h = Var("r"), Var("g"), Var("h")
X = Next


def F(*exprs):
    return tuple(Formula(e) for e in exprs)


def spec_of(inputs, outputs, **sections) -> Spec:
    variables = tuple(Variable(n, ENV) for n in inputs) + tuple(Variable(n, SYS) for n in outputs)
    return Spec("t", variables, **{k: F(*v) for k, v in sections.items()})


def bits(text: str) -> tuple[bool, ...]:
    return tuple(c == "1" for c in text)


def strategy(spec, rows, initial, robotics=False) -> Machine:
    """rows: (valuation as '01' text over inputs + outputs, successors[, goal index])."""
    nodes = tuple(Node(bits(row[0]), (row[2] if len(row) > 2 else 0,), tuple(row[1])) for row in rows)
    return Machine(STRATEGY, spec, tuple(v.name for v in spec.inputs), tuple(v.name for v in spec.outputs),
                   nodes, tuple(initial), robotics_init=robotics)


def counter(spec, rows, initial, initial_input=None, robotics=False) -> Machine:
    """rows: (valuation text, env move text, successors)."""
    nodes = tuple(Node(bits(v), (0, 0, 0), tuple(s), bits(move)) for v, move, s in rows)
    return Machine(COUNTERSTRATEGY, spec, tuple(v.name for v in spec.inputs),
                   tuple(v.name for v in spec.outputs), nodes, tuple(initial), robotics_init=robotics,
                   initial_input=None if initial_input is None else bits(initial_input))


def failed(report: CheckReport, *fragments: str) -> str:
    """The one problem text containing all fragments (and the report must have failed)."""
    assert not report.ok
    matching = [p for p in report.problems if all(f in p for f in fragments)]
    assert matching, f"no problem mentions {fragments}: {report.problems}"
    return matching[0]


def test_doctests():
    assert doctest.testmod(importlib.import_module("rmc.compiler.synth.check")).failed == 0


# ------------------------------------------------------------------------------------ strategies

# The system echoes the request: g' <-> r', starting with g false.
ECHO = spec_of(["r"], ["g"], sys_init=[Not(g)], sys_safety=[Iff(X(g), X(r))], env_liveness=[r],
               sys_liveness=[g])
ECHO_ROWS = [("00", [0, 2]), ("10", [0, 2]), ("11", [0, 2])]


def test_correct_strategy_passes():
    report = check_strategy(strategy(ECHO, ECHO_ROWS, [0, 1]))
    report.raise_if_failed()
    assert (report.nodes, report.edges) == (3, 6) and report.seconds >= 0
    assert check(strategy(ECHO, ECHO_ROWS, [0, 1])).ok
    assert "ok: 3 nodes, 6 edges" in str(report)


def test_missing_initial_node():
    failed(check(strategy(ECHO, ECHO_ROWS, [0])), "no initial node for input [r=1]")


def test_initial_node_violating_sys_init():
    failed(check(strategy(ECHO, ECHO_ROWS, [0, 1, 2])), "initial node 2 [r=1 | g=1]", "violates sys init #1")


def test_robotics_initial_coverage():
    assert check(strategy(ECHO, ECHO_ROWS, [0, 1], robotics=True)).ok
    failed(check(strategy(ECHO, ECHO_ROWS, [0], robotics=True)), "no initial node for [r=1 | g=0]")


def test_missing_env_move():
    rows = [("00", [0]), ("10", [0, 2]), ("11", [0, 2])]
    failed(check(strategy(ECHO, rows, [0, 1])), "node 0 [r=0 | g=0] has no successor for env move [r'=1]")


def test_successor_violating_sys_safety():
    rows = [("00", [0, 1]), ("10", [0, 2]), ("11", [0, 2])]
    text = failed(check(strategy(ECHO, rows, [0, 1])), "node 0 [r=0 | g=0] → successor node 1 [r=1 | g=0]")
    assert "violates sys safety #1" in text


def test_two_successors_for_one_env_move():
    rows = [("00", [0, 2, 1]), ("10", [0, 2]), ("11", [0, 2])]
    failed(check(strategy(ECHO, rows, [0, 1])), "node 0", "two successors, 2 and 1", "[r'=1]")


def test_successor_input_the_env_cannot_choose():
    # The environment alternates its request: r' <-> !r.
    spec = spec_of(["r"], ["g"], env_safety=[Iff(X(r), Not(r))], sys_safety=[Iff(X(g), X(r))])
    assert check(strategy(spec, [("00", [1]), ("11", [0])], [0, 1])).ok
    failed(check(strategy(spec, [("00", [1, 0]), ("11", [0])], [0, 1])),
           "node 0 [r=0 | g=0] has successor 0 for env move [r'=0], which env safety forbids")


def test_bad_cycle_satisfying_env_goals_but_missing_a_sys_goal():
    spec = spec_of(["r"], ["g"], env_liveness=[r], sys_liveness=[g])
    lazy = strategy(spec, [("00", [0, 1]), ("10", [0, 1])], [0, 1])
    text = failed(check(lazy), "a cycle satisfies every env goal but never sys liveness #1")
    assert "node 0" in text or "node 1" in text
    assert check(strategy(spec, [("00", [0, 1]), ("11", [0, 1])], [0, 1])).ok


def test_liveness_with_next_is_judged_on_edges():
    # Goal "g rises" (!g & next g): a machine that keeps g on visits g-states forever but never an edge
    # where g rises; one that toggles g does.
    spec = spec_of(["r"], ["g"], sys_liveness=[And((Not(g), X(g)))])
    failed(check(strategy(spec, [("01", [0, 1]), ("11", [0, 1])], [0, 1])), "never sys liveness #1")
    toggling = [("00", [1, 3]), ("01", [0, 2]), ("10", [1, 3]), ("11", [0, 2])]
    check(strategy(spec, toggling, [0, 2])).raise_if_failed()


def test_cycle_missing_an_env_goal_is_fine():
    # Two env goals a and b; the system only answers b. The env may alternate a and b, so a cycle
    # with both satisfies env goals and must visit g: the strategy grants whenever b holds.
    spec = spec_of(["a", "b"], ["g"], env_liveness=[Var("a"), Var("b")], sys_liveness=[g])
    rows = []
    states = ["000", "011", "100", "111"]    # g copies b
    for s in states:
        rows.append((s, [0, 1, 2, 3]))
    assert check(strategy(spec, rows, [0, 1, 2, 3])).ok


def test_wrong_kind_and_unencoded_spec():
    machine = strategy(ECHO, ECHO_ROWS, [0, 1])
    failed(check_counterstrategy(machine), "kind is 'strategy'")
    enum = Spec("e", (Variable("loc", ENV, ("a", "b", "c")), Variable("g", SYS)))
    bad = Machine(STRATEGY, enum, ("loc",), ("g",), (), ())
    failed(check(bad), "Boolean encoding")


def test_structure_problems():
    machine = strategy(ECHO, ECHO_ROWS, [0, 1])
    # Machine's own assertions refuse these, so build the broken machine behind its back.
    object.__setattr__(machine, "nodes", (Node((False,), (0,), (0,)), Node(bits("10"), (0,), (7,)),
                                          Node(bits("11"), (3,), (0, 2))))
    object.__setattr__(machine, "initial", (0, 9))
    report = check(machine)
    for text in ("node 0 has 1 values, expected 2", "node 1 has successor indices [7] outside 0..2",
                 "node 2 has rank (3,)", "initial node indices [9]"):
        failed(report, text)
    broken = counter(CHOICE, CHOICE_ROWS, [0, 1, 2, 3], "0")
    object.__setattr__(broken, "nodes", (Node(bits("000"), (0,), (0,), (False,)),) + broken.nodes[1:])
    failed(check(broken), "node 0 has rank (0,), expected 3 number(s)")


def test_spec_problems():
    swapped = Machine(STRATEGY, ECHO, ("g",), ("r",), (), ())
    failed(check(swapped), "differ from the spec's inputs=['r'] outputs=['g']")
    peeking = spec_of(["r"], ["g"], env_safety=[Iff(X(r), X(g))])
    failed(check(strategy(peeking, ECHO_ROWS, [0, 1])), "env safety #1 mentions `g'`, which it may not")


def test_problems_are_capped():
    spec = spec_of(["r"], ["g"], sys_safety=[FALSE])
    rows = [("00" if i % 2 == 0 else "10", [0, 1]) for i in range(60)]
    report = check(strategy(spec, rows, [0, 1]))
    assert not report.ok and len(report.problems) <= LIMIT + 1
    assert "stopped" in report.problems[-1]


# An enumerated sensor and command, through the binary encoding (two bits each, one code unused).
ROBOT_USER = Spec("robot", (Variable("loc", ENV, ("a", "b", "c")), Variable("go", SYS, ("a", "b", "c"))))
ROBOT = encode_spec(ROBOT_USER.with_added(env_safety=F(conj(Iff(X(Eq("loc", v)), Eq("go", v)) for v in "abc")),
                                          sys_safety=F(X(Eq("go", "c"))), sys_liveness=F(Eq("loc", "c"))))


def robot_bits(loc, go) -> str:
    values = encode_valuation(ROBOT_USER, {"loc": loc, "go": go})
    return "".join("1" if values[v.name] else "0" for v in ROBOT.variables)


def test_enumerations_through_encode_spec():
    rows = [(robot_bits("a", "c"), [2]), (robot_bits("b", "c"), [2]), (robot_bits("c", "c"), [2])]
    check(strategy(ROBOT, rows, [0, 1, 2])).raise_if_failed()
    failed(check(strategy(ROBOT, rows, [0, 2])), "no initial node for input [loc@0.0.2=1 loc@1=0]")


def test_enumeration_code_outside_the_domain():
    # Node 3 commands code 3 of `go` (no value); it is a successor of node 2.
    rows = [(robot_bits("a", "c"), [2]), (robot_bits("b", "c"), [2]), (robot_bits("c", "c"), [3]),
            (robot_bits("c", "c")[:2] + "11", [3])]
    text = failed(check(strategy(ROBOT, rows, [0, 1, 2])), "node 2", "→ successor node 3")
    assert "`go` takes one of its 3 values" in text


# ---------------------------------------------------------------------------- counterstrategies

# Unrealizable: the system may grant only when the request comes, and the environment never requests.
CHOICE = spec_of(["r"], ["g", "h"], sys_safety=[Implies(X(g), X(r))], sys_liveness=[g])
CHOICE_ROWS = [("000", "0", [0, 1]), ("001", "0", [0, 1]), ("010", "0", [0, 1]), ("011", "0", [0, 1])]


def test_correct_counterstrategy_passes():
    report = check(counter(CHOICE, CHOICE_ROWS, [0, 1, 2, 3], "0"))
    report.raise_if_failed()
    assert (report.nodes, report.edges) == (4, 8)


def test_counterstrategy_missing_a_sys_answer():
    rows = [("000", "0", [0])] + CHOICE_ROWS[1:]
    failed(check(counter(CHOICE, rows, [0, 1, 2, 3], "0")),
           "node 0 [r=0 | g=0 h=0] misses the sys answer [g'=0 h'=1]")


def test_counterstrategy_missing_an_initial_node():
    failed(check(counter(CHOICE, CHOICE_ROWS, [0, 1, 2], "0")), "no initial node for [r=0 | g=1 h=1]")


def test_counterstrategy_initial_node_with_other_input():
    rows = CHOICE_ROWS + [("100", "0", [0, 1])]
    failed(check(counter(CHOICE, rows, [0, 1, 2, 3, 4], "0")), "initial node 4", "initial input [r=0]")


def test_counterstrategy_answer_violating_sys_safety():
    rows = [("000", "0", [0, 1, 2])] + CHOICE_ROWS[1:]
    failed(check(counter(CHOICE, rows, [0, 1, 2, 3], "0")), "node 0", "→ successor node 2", "sys safety #1")


def test_counterstrategy_successor_not_taking_the_env_move():
    rows = [("000", "0", [0, 1, 4])] + CHOICE_ROWS[1:] + [("100", "1", [])]
    failed(check(counter(CHOICE, rows, [0, 1, 2, 3], "0")), "node 0", "successor node 4",
           "not its env move [r'=0]")


def requesting_rows(move="1"):
    """Every node requests; successors are all four answers to r'=1 (nodes 4..7)."""
    answers = [4, 5, 6, 7]
    return [(f"0{y}", move, answers) for y in ("00", "01", "10", "11")] + \
           [(f"1{y}", move, answers) for y in ("00", "01", "10", "11")]


def test_counterstrategy_cycle_visiting_all_sys_goals():
    text = failed(check(counter(CHOICE, requesting_rows(), [0, 1, 2, 3], "0")),
                  "a cycle satisfies every sys goal")
    assert "nodes " in text


def test_counterstrategy_env_move_violating_env_safety():
    spec = spec_of(["r"], ["g", "h"], env_safety=[Implies(r, Not(X(r)))], sys_safety=[Implies(X(g), X(r))],
                   sys_liveness=[g])
    failed(check(counter(spec, requesting_rows(), [0, 1, 2, 3], "0")),
           "node 4 [r=1 | g=0 h=0] makes env move [r'=1], which violates env safety #1")


def test_counterstrategy_cycle_missing_an_env_goal():
    spec = spec_of(["r"], ["g"], env_liveness=[r], sys_safety=[Not(X(g))], sys_liveness=[g])
    lazy = counter(spec, [("00", "0", [0]), ("01", "0", [0])], [0, 1], "0")
    failed(check(lazy), "a cycle never satisfies env liveness #1", "nodes 0 → 0")
    good = counter(spec, [("00", "1", [2]), ("01", "1", [2]), ("10", "1", [2])], [0, 1], "0")
    check(good).raise_if_failed()


def test_counterstrategy_initial_input_and_robotics():
    spec = spec_of(["r"], ["g"], env_init=[Not(r)], env_liveness=[r], sys_safety=[Not(X(g))],
                   sys_liveness=[g])
    rows = [("00", "1", [2]), ("01", "1", [2]), ("10", "1", [2])]
    assert check(counter(spec, rows, [0, 1], "0")).ok
    failed(check(counter(spec, rows, [2], "1")), "initial input [r=1] violates env init #1")
    assert check(counter(spec, rows, [1], robotics=True)).ok
    failed(check(counter(spec, rows, [0, 1], robotics=True)), "exactly one initial node")
    failed(check(counter(spec, rows, [2], robotics=True)), "initial node 2", "env init #1")
    failed(check(counter(spec, rows, [0, 1])), "initial input is None")


def test_counterstrategy_dead_end_is_allowed():
    spec = spec_of(["r"], ["g"], sys_safety=[Implies(X(r), FALSE)], sys_liveness=[g])
    assert check(counter(spec, [("00", "1", []), ("01", "1", [])], [0, 1], "0")).ok


# ----------------------------------------------------------------- brute-force reference (property)

def valuations(names):
    return [dict(zip(names, vs)) for vs in itertools.product((False, True), repeat=len(names))]


def holds(formulas, cur, nxt=None) -> bool:
    return all(evaluate(f.expr, cur, nxt) for f in formulas)


def reach(n, edges):
    """Reflexive-transitive reachability sets."""
    adj = [[] for _ in range(n)]
    for a, b in edges:
        adj[a].append(b)
    out = []
    for u in range(n):
        seen, todo = {u}, [u]
        while todo:
            for v in adj[todo.pop()]:
                if v not in seen:
                    seen.add(v)
                    todo.append(v)
        out.append(seen)
    return out


def closed_walk_through_all(n, edges, groups) -> bool:
    """Is there a closed walk over `edges` that uses an edge of every group (groups: lists of edges)?"""
    r_ = reach(n, edges)
    return any(all(any(a in r_[u] and u in r_[b] for a, b in grp) for grp in groups) for u in range(n))


def reference(m: Machine) -> tuple[bool, bool]:
    """(initial conditions and safety hold, liveness holds), by enumeration with `ir.evaluate`."""
    return reference_safety(m), reference_liveness(m)


def reference_safety(m: Machine) -> bool:
    spec = m.spec
    ins, outs = m.inputs, m.outputs
    val = [dict(zip(m.variables, node.valuation)) for node in m.nodes]
    init_ok = lambda v: holds(spec.env_init, v) and holds(spec.sys_init, v)
    starts = {tuple(val[i][n] for n in m.variables) for i in m.initial}
    if m.kind == STRATEGY:
        if not all(init_ok(val[i]) for i in m.initial):
            return False
        if m.robotics_init:
            if any(init_ok(v) and tuple(v.values()) not in starts for v in valuations(m.variables)):
                return False
        elif any(holds(spec.env_init, x) and tuple(x.values()) not in {s[:len(ins)] for s in starts}
                 for x in valuations(ins)):
            return False
        for u, node in enumerate(m.nodes):
            got = [tuple(val[s][n] for n in ins) for s in node.successors]
            allowed = {tuple(x[n] for n in ins) for x in valuations(ins)
                       if holds(spec.env_safety, val[u], {**x, **{n: False for n in outs}})}
            if len(set(got)) != len(got) or set(got) != allowed:
                return False
            if not all(holds(spec.sys_safety, val[u], val[s]) for s in node.successors):
                return False
        return True
    if m.robotics_init:
        if len(m.initial) != 1 or not init_ok(val[m.initial[0]]):
            return False
    else:
        x0 = dict(zip(ins, m.initial_input))
        wanted = {tuple(x0[n] for n in ins) + tuple(y[n] for n in outs) for y in valuations(outs)
                  if holds(spec.sys_init, {**x0, **y})}
        if not holds(spec.env_init, x0) or starts != wanted:
            return False
    for u, node in enumerate(m.nodes):
        move = dict(zip(ins, node.env_move))
        if not holds(spec.env_safety, val[u], {**move, **{n: False for n in outs}}):
            return False
        got = [tuple(val[s][n] for n in m.variables) for s in node.successors]
        wanted = {tuple(move[n] for n in ins) + tuple(y[n] for n in outs) for y in valuations(outs)
                  if holds(spec.sys_safety, val[u], {**move, **y})}
        if len(set(got)) != len(got) or set(got) != wanted:
            return False
    return True


def reference_liveness(m: Machine) -> bool:
    """Over all edges of the machine (reachable from the initial nodes or not)."""
    val = [dict(zip(m.variables, node.valuation)) for node in m.nodes]
    env_goals = [f.expr for f in m.spec.env_liveness] or [TRUE]
    sys_goals = [f.expr for f in m.spec.sys_liveness] or [TRUE]
    edges = [(u, s) for u, node in enumerate(m.nodes) for s in node.successors]
    sat = lambda goal, e: evaluate(goal, val[e[0]], val[e[1]])
    n = len(m.nodes)
    if m.kind == STRATEGY:
        for goal in sys_goals:
            sub = [e for e in edges if not sat(goal, e)]
            if closed_walk_through_all(n, sub, [[e for e in sub if sat(a, e)] for a in env_goals]):
                return False
        return True
    for goal in env_goals:
        sub = [e for e in edges if not sat(goal, e)]
        r_ = reach(n, sub)
        if any(a in r_[b] for a, b in sub):
            return False
    return not closed_walk_through_all(n, edges, [[e for e in edges if sat(j, e)] for j in sys_goals])


def expressions(names_now, names_next):
    leaves = [st.just(Var(n)) for n in names_now] + [st.just(Next(Var(n))) for n in names_next] + \
             [st.just(TRUE), st.just(FALSE)]
    return st.recursive(st.one_of(*leaves), lambda kids: st.one_of(
        kids.map(Not), st.tuples(kids, kids).map(And), st.tuples(kids, kids).map(Or),
        st.tuples(kids, kids).map(lambda t: Implies(*t)), st.tuples(kids, kids).map(lambda t: Iff(*t))),
        max_leaves=5)


def formulas(draw, names_now, names_next, count, edge=False):
    """Up to `count` random formulas; with `edge`, often a current-state part combined with a next-state
    part, so that goals judged on edges matter."""
    expr = expressions(names_now, names_next)
    if edge:
        split = st.tuples(st.sampled_from([And, Or, Iff]), expressions(names_now, ()), expressions((), names_next))
        expr = st.one_of(expr, split.map(lambda t: t[0]((t[1], t[2])) if t[0] is not Iff else Iff(t[1], t[2])))
    return [draw(expr) for _ in range(draw(st.integers(0, count)))]


@st.composite
def machines(draw):
    """A tiny random spec and a machine built greedily for it (goal counters as memory), with rare
    random mutations: about a third of the machines are correct."""
    n_in = draw(st.integers(1, 2))
    n_out = draw(st.integers(1, 3 if n_in == 1 else 2))
    ins = [f"x{i}" for i in range(n_in)]
    outs = [f"y{i}" for i in range(n_out)]
    allv = ins + outs
    spec = spec_of(ins, outs,
                   env_init=formulas(draw, ins, [], 1), sys_init=formulas(draw, allv, [], 1),
                   env_safety=formulas(draw, allv, ins, 2), sys_safety=formulas(draw, allv, allv, 2),
                   env_liveness=formulas(draw, allv, allv, 2, edge=True),
                   sys_liveness=formulas(draw, allv, allv, 2, edge=True))
    kind = draw(st.sampled_from([STRATEGY, COUNTERSTRATEGY]))
    robotics = draw(st.booleans())
    rnd = random.Random(draw(st.integers(0, 2 ** 32)))   # many choices: one seed is faster to draw
    flip = lambda: rnd.random() < 0.03
    env_goals = [f.expr for f in spec.env_liveness] or [TRUE]
    sys_goals = [f.expr for f in spec.sys_liveness] or [TRUE]
    xs, ys = valuations(ins), valuations(outs)
    env_ok = lambda v, x: holds(spec.env_safety, v, {**x, **{n: False for n in outs}})
    sys_ok = lambda v, x, y: holds(spec.sys_safety, v, {**x, **y})
    init_ok = lambda v: holds(spec.env_init, v) and holds(spec.sys_init, v)
    index: dict = {}
    table: list = []          # [valuation, memory, successors, env move]
    queue: deque = deque()

    def node(v, memory) -> int:
        k = (tuple(v[n] for n in allv), memory)
        if k not in index:
            index[k] = len(table)
            table.append([v, memory, [], None])
            queue.append(k)
        return index[k]

    initial, initial_input = [], None
    start = 0 if kind == STRATEGY else (rnd.randrange(len(sys_goals)), 0)
    states = valuations(allv)
    if kind == STRATEGY and robotics:
        initial = [node(v, start) for v in states if init_ok(v) != flip()]
    elif kind == STRATEGY:
        for x in xs:
            if holds(spec.env_init, x) != flip():
                good = [y for y in ys if holds(spec.sys_init, {**x, **y})] or ys
                initial.append(node({**x, **rnd.choice(good)}, start))
    elif robotics:
        good = [v for v in states if init_ok(v)]
        initial = [node(rnd.choice(good if good and not flip() else states), start)]
    else:
        good = [x for x in xs if holds(spec.env_init, x)]
        x0 = rnd.choice(good if good and not flip() else xs)
        initial_input = tuple(x0[n] for n in ins)
        initial = [node({**x0, **y}, start) for y in ys if holds(spec.sys_init, {**x0, **y}) != flip()]
    while queue:
        entry = table[index[queue.popleft()]]
        v, memory = entry[0], entry[1]
        if kind == STRATEGY:
            for x in xs:
                if env_ok(v, x) == flip():
                    continue
                legal = [y for y in ys if sys_ok(v, x, y) != flip()] or [rnd.choice(ys)]
                hits = [y for y in legal if evaluate(sys_goals[memory], v, {**x, **y})]
                nxt = (memory + 1) % len(sys_goals) if hits else memory
                entry[2].append(node({**x, **rnd.choice(hits or legal)}, nxt))
        else:
            blocked, goal = memory

            def score(x):
                legal = [y for y in ys if sys_ok(v, x, y)]
                block = not any(evaluate(sys_goals[blocked], v, {**x, **y}) for y in legal)
                reach = all(evaluate(env_goals[goal], v, {**x, **y}) for y in legal)
                return 3 if not legal else 2 * block + reach

            moves = [x for x in xs if env_ok(v, x)]
            moves = xs if not moves or flip() else moves
            best = max(map(score, moves))
            x = rnd.choice([x for x in moves if score(x) == best])
            entry[3] = tuple(x[n] for n in ins)
            for y in ys:
                if sys_ok(v, x, y) != flip():
                    nxt = (goal + 1) % len(env_goals) if evaluate(env_goals[goal], v, {**x, **y}) else goal
                    entry[2].append(node({**x, **y}, (blocked, nxt)))
    nodes = tuple(Node(tuple(v[n] for n in allv), (memory,) if kind == STRATEGY else memory + (0,),
                       tuple(succ), move) for v, memory, succ, move in table)
    return Machine(kind, spec, tuple(ins), tuple(outs), nodes, tuple(initial), robotics_init=robotics,
                   initial_input=initial_input)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(machines())
def test_verdict_equals_brute_force(machine):
    report = check(machine)
    safe, live = reference(machine)
    assert report.ok == (safe and live), report.problems
    # Liveness is judged on all edges even when safety fails, so its verdict can be compared alone.
    cycles = any(p.startswith("a cycle") for p in report.problems)
    if not any(p.startswith("(checking stopped") for p in report.problems):
        assert cycles == (not live), report.problems


# ----------------------------------------------------------------------------- a large strategy

def counter_spec(width: int, extra: int) -> Spec:
    """The env counts x up when its current `inc` is set; the system copies x to y (y = x always)."""
    xs = [Var(f"x{k}") for k in range(width)]
    ys = [Var(f"y{k}") for k in range(width)]
    zs = [Var(f"z{k}") for k in range(extra)]
    inc = Var("inc")
    step = []
    for k in range(width):
        carry = conj([inc] + xs[:k])
        step.append(Iff(X(xs[k]), Not(Iff(xs[k], carry))))
    copy = [Iff(X(y), X(x)) for x, y in zip(xs, ys)] + [Not(X(z)) for z in zs]
    return Spec("counter", tuple(Variable(v.name, ENV) for v in xs + [inc]) +
                tuple(Variable(v.name, SYS) for v in ys + zs),
                env_init=F(*[Not(x) for x in xs]),
                sys_init=F(*[Iff(x, y) for x, y in zip(xs, ys)], *[Not(z) for z in zs]),
                env_safety=F(*step), sys_safety=F(*copy), env_liveness=F(inc),
                sys_liveness=F(conj([Not(y) for y in ys]), ys[-1]))


def counter_strategy(width: int, extra: int) -> Machine:
    spec = counter_spec(width, extra)
    size = 1 << width

    def idx(value, inc):
        return 2 * value + inc

    nodes = []
    for value in range(size):
        for inc in (0, 1):
            nxt = (value + inc) % size
            vbits = tuple(bool(value >> k & 1) for k in range(width))
            val = vbits + (bool(inc),) + vbits + (False,) * extra
            nodes.append(Node(val, (0,), (idx(nxt, 0), idx(nxt, 1))))
    return Machine(STRATEGY, spec, tuple(v.name for v in spec.inputs), tuple(v.name for v in spec.outputs),
                   tuple(nodes), (0, 1))


def test_large_strategy():
    machine = counter_strategy(12, 3)        # 8192 nodes, 16384 edges, 28 bits: checked in bulk
    report = check(machine)
    report.raise_if_failed()
    assert report.nodes == 8192 and report.edges == 16384
    # Break the counter's wrap-around: from all ones the system's copy is lost and goal y = 0 is missed.
    top = len(machine.nodes) - 1
    nodes = list(machine.nodes)
    nodes[top] = Node(nodes[top].valuation, (0,), (top - 1, top))
    broken = Machine(STRATEGY, machine.spec, machine.inputs, machine.outputs, tuple(nodes), (0, 1))
    failed(check(broken), f"node {top} ", "no successor for env move")


# --------------------------------------------------------------------------- synthesizer output

def _synthesize():
    from rmc.compiler.synth import synthesize     # a broken install fails here, it is never skipped

    return synthesize


SMALL = {
    "echo": ECHO,
    "robot": ROBOT,
    "choice (unrealizable)": CHOICE,
    "never (unrealizable)": spec_of(["r"], ["g"], env_liveness=[r], sys_safety=[Not(X(g))], sys_liveness=[g]),
    "alternate": spec_of(["a", "b"], ["g", "h"], env_safety=[Iff(X(Var("a")), Not(Var("a")))],
                         env_liveness=[Var("a"), Var("b")], sys_safety=[Implies(X(g), X(Var("b")))],
                         sys_liveness=[g, Or((h, Not(h)))]),
}


BENCHMARKS = [("slugs/converted/water_reservoir.slugsin", False),
              ("slugs/converted/specification_debugging_examples_section_3_2_errorneous_spec.slugsin", False),
              ("slugs/ltlmop/multiRobot__one_robot_patrol__one_robot_patrol.slugsin", True),
              ("slugs/generated/factory_assembly_3x3_1_1errors.slugsin", False)]


@pytest.mark.parametrize("path,robotics", BENCHMARKS)
def test_synthesized_benchmarks_pass(shared, path, robotics):
    synthesize = _synthesize()
    from rmc.compiler.frontend.parser.slugsin import read_slugsin
    file = shared / "benchmarks" / path
    spec = read_slugsin(file.read_text(), file.name)
    result = synthesize(spec, robotics_init=robotics, strategy=True, counterstrategy=True)
    machine = result.strategy if result.realizable else result.counterstrategy
    assert machine is not None and len(machine) > 0
    check(machine).raise_if_failed()


@pytest.mark.parametrize("robotics", [False, True])
@pytest.mark.parametrize("name", sorted(SMALL))
def test_synthesized_machines_pass(name, robotics):
    synthesize = _synthesize()
    spec = SMALL[name]
    result = synthesize(spec, robotics_init=robotics, strategy=True, counterstrategy=True)
    machines = [m for m in (getattr(result, "strategy", None), getattr(result, "counterstrategy", None)) if m]
    assert machines, f"{name}: no machine produced"
    for machine in machines:
        check(machine).raise_if_failed()


def random_formula(rng: random.Random, bits: int, least: int):
    """A checker BDD manager over `bits` bits and a random formula of `least` to 12 literals, built
    with ∧, ∨, nand and ⇔ (so complemented edges occur)."""
    from rmc.compiler.synth.check import _Bdd

    b = _Bdd([f"b{i}" for i in range(bits)])
    bdd = b.manager
    u = bdd.true if rng.random() < 0.5 else bdd.false
    for _ in range(rng.randint(least, 12)):
        lit = bdd.var(rng.choice(b.cur + b.nxt))
        lit = ~lit if rng.random() < 0.5 else lit
        u = {0: u & lit, 1: u | lit, 2: ~(u & lit), 3: u.equiv(lit)}[rng.randrange(4)]
    return b, u


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_walk_evaluation_equals_restriction(seed):
    """The checker's BDD walk (complemented edges included) agrees with dd's `let` on random formulas."""
    rng = random.Random(seed)
    b, u = random_formula(rng, 6, 1)
    bdd = b.manager
    for _ in range(8):
        assignment = {v: rng.random() < 0.5 for v in b.cur + b.nxt}
        assert b.holds(u, assignment) == (bdd.let(assignment, u) == bdd.true)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_bulk_evaluation_equals_walk(seed):
    """`bulkcheck.Evaluator` (all assignments in lockstep, deduplicated per support) agrees with the
    checker's walk on every edge of random formulas over current and next bits."""
    import numpy as np

    from rmc.compiler.synth.bulkcheck import Evaluator

    rng = random.Random(seed)
    b, u = random_formula(rng, 5, 0)
    values = np.array([[rng.random() < 0.5 for _ in range(5)] for _ in range(6)], dtype=bool)
    src = np.array([rng.randrange(6) for _ in range(20)], dtype=np.int64)
    dst = np.array([rng.randrange(6) for _ in range(20)], dtype=np.int64)
    got = Evaluator(b, u).on_edges(values, src, dst)
    for e in range(20):
        assignment = {**dict(zip(b.cur, map(bool, values[src[e]]))), **dict(zip(b.nxt, map(bool, values[dst[e]])))}
        assert bool(got[e]) == b.holds(u, assignment)


def walk_and_bulk(machine: Machine) -> tuple[bool, bool] | None:
    """The node-by-node verdict on transitions and liveness, and the bulk one, for one strategy."""
    from rmc.compiler.synth import check as checker
    from rmc.compiler.synth.bulkcheck import verdict

    try:
        walk = checker._Checker(machine, checker._Problems(limit=10**9))
        walk.structure()
    except checker._Stop:
        return None         # a machine the structural checks reject
    try:
        walk.strategy_transitions([tuple(map(bool, n.valuation)) for n in machine.nodes])
    except checker._Stop:
        pass
    return not walk.p.kept, verdict(walk)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(machines(), st.booleans())
def test_bulk_verdict_equals_walk(machine, recovery):
    """The bulk verdict of large strategies is the node-by-node one, on random strategies with and
    without recovery (where successors for inputs ρe forbids are allowed and left out of liveness)."""
    if machine.kind != STRATEGY:
        return
    verdicts = walk_and_bulk(replace(machine, recovery=recovery))
    if verdicts is not None:
        walk, bulk = verdicts
        assert walk == bulk


def test_bulk_check_finds_a_broken_large_strategy():
    """A large strategy goes through the bulk verdict; a defect sends it to the walk, which names it."""
    machine = counter_strategy(12, 3)
    nodes = list(machine.nodes)
    top = len(nodes) - 1
    nodes[top] = Node(nodes[top].valuation, (0,), (top - 1, top))
    broken = replace(machine, nodes=tuple(nodes))
    failed(check(broken), f"node {top} ", "no successor for env move")
    nodes = list(machine.nodes)
    nodes[5] = Node(nodes[5].valuation, (0,), nodes[5].successors[:1] + (nodes[5].successors[1] ^ 2,))
    failed(check(replace(machine, nodes=tuple(nodes))), "node 5 ")
