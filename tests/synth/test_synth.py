"""The GR(1) synthesizer (`rmc.compiler.synth`): hand-made specs with known answers, a brute-force
explicit solver on random small specs (hypothesis), and the documented invariants of every extracted
strategy and counterstrategy (checked here by a small explicit checker, independent of the solver).
"""

from __future__ import annotations

import doctest
import importlib
import itertools
from dataclasses import replace
from functools import lru_cache

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rmc.compiler.encoding import encode_spec
from rmc.compiler.ir import (ENV, FALSE, SYS, TRUE, And, Eq, Formula, Iff, Implies, Next, Not, Or, Spec, Var,
                             Variable, evaluate)
from rmc.compiler.frontend.parser.slugsin import read_slugsin
from rmc.compiler.synth.bdd import Game
from rmc.compiler.synth.check import check as independent_check
from rmc.compiler.synth.gr1 import solve
from rmc.compiler.synth import COUNTERSTRATEGY, STRATEGY, Synthesis, synthesize
from rmc.compiler.synth.machine import Machine


def test_doctests():
    for name in ("rmc.compiler.synth", "rmc.compiler.synth.enumerate", "rmc.compiler.synth.strategy"):
        assert doctest.testmod(importlib.import_module(name)).failed == 0


# ------------------------------------------------------------------------------- explicit reference

class Explicit:
    """A Boolean spec as an explicit game: states are bit tuples (inputs + outputs)."""

    def __init__(self, spec: Spec):
        self.spec = spec
        self.inputs = [v.name for v in spec.inputs]
        self.outputs = [v.name for v in spec.outputs]
        self.names = self.inputs + self.outputs
        n = len(self.names)
        self.states = list(itertools.product((False, True), repeat=n))
        self.ins = list(itertools.product((False, True), repeat=len(self.inputs)))
        self.outs = list(itertools.product((False, True), repeat=len(self.outputs)))

        def holds(formulas, s, t=None):
            cur = dict(zip(self.names, s))
            nxt = None if t is None else dict(zip(self.names, t))
            return all(evaluate(f.expr, cur, nxt) for f in formulas)

        self.env_init = {s for s in self.states if holds(spec.env_init, s)}
        self.sys_init = {s for s in self.states if holds(spec.sys_init, s)}
        self.rho_e = {(s, x) for s in self.states for x in self.ins
                      if holds(spec.env_safety, s, x + self.outs[0])}  # env safety ignores next outputs
        self.rho_s = {(s, t) for s in self.states for t in self.states if holds(spec.sys_safety, s, t)}
        goals = lambda fs: [{(s, t) for s in self.states for t in self.states if holds((f,), s, t)}
                            for f in fs] or [{(s, t) for s in self.states for t in self.states}]
        self.A = goals(spec.env_liveness)
        self.G = goals(spec.sys_liveness)
        self.k = len(self.inputs)

    def cpre(self, T: set) -> set:
        """States from which, for every allowed next input, some legal next output lands in T."""
        out = set()
        for s in self.states:
            if all(any((s, x + y) in self.rho_s and (s, x + y) in T for y in self.outs)
                   for x in self.ins if (s, x) in self.rho_e):
                out.add(s)
        return out

    def pairs(self, target_states: set) -> set:
        return {(s, t) for s in self.states for t in target_states}

    def winning(self) -> set:
        """νZ. ∧_j μY. ∨_i νX. cpre((G_j ∧ Z') ∨ Y' ∨ (¬A_i ∧ X')), textbook iteration."""
        Z = set(self.states)
        while True:
            Z_new = set(self.states)
            for G in self.G:
                Y = set()
                while True:
                    Y_new = set()
                    for A in self.A:
                        X = set(self.states)
                        while True:
                            T = (G & self.pairs(Z)) | self.pairs(Y) | (self.pairs(X) - A)
                            X_new = self.cpre(T)
                            if X_new == X:
                                break
                            X = X_new
                        Y_new |= X
                    if Y_new == Y:
                        break
                    Y = Y_new
                Z_new &= Y
            if Z_new == Z:
                return Z
            Z = Z_new

    def realizable(self, robotics: bool) -> bool:
        Z = self.winning()
        if robotics:
            return (self.env_init & self.sys_init) <= Z
        for x in self.ins:
            if any(s[:self.k] == x for s in self.env_init):
                if not any(x + y in self.sys_init and x + y in Z for y in self.outs):
                    return False
        return True


# ------------------------------------------------------------------------------- machine invariants

def _sccs(nodes: list[int], edges: dict[int, list[int]]) -> list[set[int]]:
    """Strongly connected components (iterative Tarjan)."""
    index, low, on, stack, out = {}, {}, set(), [], []
    counter = 0
    for root in nodes:
        if root in index:
            continue
        work = [(root, iter(edges.get(root, ())))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            advanced = False
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(edges.get(w, ()))))
                    advanced = True
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            if advanced:
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = set()
                while True:
                    w = stack.pop()
                    on.discard(w)
                    comp.add(w)
                    if w == v:
                        break
                out.append(comp)
    return out


def _fair_cycle(m: Machine, edge_ok, must_cover: list[set]) -> bool:
    """Whether some cycle uses only edges with `edge_ok` and, within one SCC, edges of every set."""
    edges: dict[int, list[int]] = {}
    for a, n in enumerate(m.nodes):
        edges[a] = [b for b in n.successors if edge_ok(a, b)]
    for comp in _sccs(list(range(len(m.nodes))), edges):
        inner = [(a, b) for a in comp for b in edges[a] if b in comp]
        if not inner:
            continue
        if all(any(key(a, b) for a, b in inner) for key in must_cover):
            return True
    return False


def check_strategy(m: Machine, game: Explicit, robotics: bool) -> None:
    assert m.kind == STRATEGY
    val = [n.valuation for n in m.nodes]
    k = game.k
    for a in m.initial:
        assert val[a] in game.env_init and val[a] in game.sys_init
    if robotics:
        assert {val[a] for a in m.initial} == game.env_init & game.sys_init
    else:
        inits = sorted(val[a][:k] for a in m.initial)
        assert inits == sorted({s[:k] for s in game.env_init}), "one initial node per initial input"
    n_goals = len(game.G)
    for a, n in enumerate(m.nodes):
        (j,) = n.rank
        assert 0 <= j < n_goals
        allowed = {x for x in game.ins if (n.valuation, x) in game.rho_e}
        moves = [val[b][:k] for b in n.successors]
        assert sorted(moves) == sorted(allowed), "exactly one successor per allowed next input"
        for b in n.successors:
            t = val[b]
            assert (n.valuation, t) in game.rho_s, "successors are legal for the system"
            # the goal counter skips every goal the transition meets (slugs)
            nxt, first = j, True
            while (nxt != j or first) and (n.valuation, t) in game.G[nxt]:
                nxt, first = (nxt + 1) % n_goals, False
            assert m.nodes[b].rank == (nxt,)
    pair = lambda a, b: (val[a], val[b])
    for G in game.G:
        assert not _fair_cycle(m, lambda a, b: pair(a, b) not in G,
                               [lambda a, b, A=A: pair(a, b) in A for A in game.A]), \
            "a run meeting every environment goal misses a system goal"


def check_counterstrategy(m: Machine, game: Explicit, robotics: bool) -> None:
    assert m.kind == COUNTERSTRATEGY
    val = [n.valuation for n in m.nodes]
    k = game.k
    if robotics:
        assert len(m.initial) == 1 and val[m.initial[0]] in game.env_init & game.sys_init
    else:
        x0 = m.initial_input
        assert x0 is not None and any(s[:k] == x0 for s in game.env_init)
        assert sorted(val[a] for a in m.initial) == sorted(s for s in game.sys_init if s[:k] == x0)
    for a, n in enumerate(m.nodes):
        assert n.env_move is not None and (n.valuation, n.env_move) in game.rho_e
        answers = sorted(t for t in game.states if t[:k] == n.env_move and (n.valuation, t) in game.rho_s)
        assert sorted(val[b] for b in n.successors) == answers, "successors are all system answers"
        assert len(set(n.successors)) == len(n.successors)
        j, i, r = n.rank
        assert 0 <= j < len(game.G) and 0 <= i < len(game.A) and r >= 0
        if not n.successors:
            assert r == 0
    pair = lambda a, b: (val[a], val[b])
    for A in game.A:
        assert not _fair_cycle(m, lambda a, b: pair(a, b) not in A, []), \
            "a run misses an environment goal forever"
    assert not _fair_cycle(m, lambda a, b: True, [lambda a, b, G=G: pair(a, b) in G for G in game.G]), \
        "a run meets every system goal"


def solve_and_check(spec: Spec, robotics: bool, expected: bool | None = None) -> Synthesis:
    boolean = encode_spec(spec)
    r = synthesize(spec, robotics_init=robotics, strategy=True, counterstrategy=True)
    game = Explicit(boolean)
    assert r.realizable == game.realizable(robotics)
    if expected is not None:
        assert r.realizable == expected
    if r.realizable:
        assert r.counterstrategy is None and r.strategy is not None and r.symbolic is not None
        assert r.strategy.spec == boolean
        check_strategy(r.strategy, game, robotics)
    else:
        assert r.strategy is None and r.symbolic is None and r.counterstrategy is not None
        check_counterstrategy(r.counterstrategy, game, robotics)
    independent_check(r.strategy if r.realizable else r.counterstrategy).raise_if_failed()
    plain = synthesize(spec, robotics_init=robotics)
    assert plain.realizable == r.realizable and plain.strategy is None and plain.counterstrategy is None
    game_bdd = Game.build(boolean)
    recycled = solve(game_bdd, robotics_init=robotics, stop_early=False)
    textbook = solve(game_bdd, robotics_init=robotics, stop_early=False, recycle=False)
    assert recycled.Z == textbook.Z and recycled.realizable == textbook.realizable == r.realizable
    return r


# ---------------------------------------------------------------------------------- hand-made specs

a, b, c = Var("a"), Var("b"), Var("c")
F = lambda e: Formula(e)


def spec(inputs="a", outputs="b", **sections) -> Spec:
    variables = tuple(Variable(n, ENV) for n in inputs) + tuple(Variable(n, SYS) for n in outputs)
    return Spec("t", variables, **{k: tuple(F(e) for e in v) for k, v in sections.items()})


@pytest.mark.parametrize("robotics", [False, True])
def test_empty_spec_is_realizable(robotics):
    r = solve_and_check(spec(), robotics, True)
    assert r.stats["z_iterations"] >= 1 and r.bdd_nodes_peak > 0 and r.seconds > 0


def test_reordering_paused_for_a_block_comes_back_as_it_was_even_after_an_error():
    game = Game.build(encode_spec(spec()))
    assert game.bdd.configure()["reordering"]
    with pytest.raises(RuntimeError):
        with game.reordering_paused():
            assert not game.bdd.configure()["reordering"]
            raise RuntimeError
    assert game.bdd.configure()["reordering"]
    game.bdd.configure(reordering=False)
    with game.reordering_paused():
        pass
    assert not game.bdd.configure()["reordering"]


def test_no_variables_at_all():
    r = synthesize(Spec("empty", ()), strategy=True)
    assert r.realizable and len(r.strategy) == 1 and r.strategy.nodes[0].successors == (0,)
    r = synthesize(Spec("empty", (), sys_init=(F(FALSE),)), counterstrategy=True)
    assert not r.realizable and r.counterstrategy.initial == () and r.counterstrategy.initial_input == ()


def test_a_strategy_kept_as_arrays_reads_as_the_tuple_of_its_nodes():
    """Extraction keeps a strategy's nodes as arrays (`NodeTable`); read node by node, as a whole,
    or back as arrays, it is the same machine as the one with a tuple of `Node`s."""
    import numpy as np

    from rmc.compiler.synth.machine import NodeTable, node_arrays

    toggles = Not(Iff(b, Next(b)))
    m = synthesize(spec(sys_liveness=[toggles]), strategy=True).strategy
    assert isinstance(m.nodes, NodeTable) and len(m) > 1
    listed = tuple(m.nodes)
    assert [m.nodes[k] for k in range(len(m))] == list(listed) and m.nodes[-1] == listed[-1]
    assert m.nodes[1:] == listed[1:] and all(isinstance(v, bool) for v in listed[0].valuation)
    plain = replace(m, nodes=listed)
    assert plain == m and hash(plain) == hash(m)
    again, kept = node_arrays(plain), node_arrays(m)
    for field in ("valuations", "ranks", "offsets", "successors"):
        assert np.array_equal(getattr(again, field), getattr(kept, field)), field
    assert replace(m, nodes=listed[:-1] + (replace(listed[-1], rank=(9,)),)) != m


@pytest.mark.parametrize("robotics", [False, True])
def test_echo_needs_env_liveness(robotics):
    # b must follow a; b must hold infinitely often: realizable only if a does
    safety = [Iff(Next(b), Next(a))]
    solve_and_check(spec(sys_safety=safety, sys_liveness=[b]), robotics, False)
    solve_and_check(spec(sys_safety=safety, sys_liveness=[b], env_liveness=[a]), robotics, True)


def test_semantics_differ_on_initial_outputs():
    # sys init allows b either way, but only b=1 wins: default picks b, robotics must accept b=0
    s = spec(sys_safety=[Iff(Next(b), b)], sys_liveness=[b])
    solve_and_check(s, False, True)
    solve_and_check(s, True, False)


@pytest.mark.parametrize("robotics", [False, True])
def test_transition_based_goals(robotics):
    # the goal "b changes" needs next; the system can toggle b forever
    toggles = Not(Iff(b, Next(b)))
    r = solve_and_check(spec(sys_liveness=[toggles]), robotics, True)
    assert all(len(n.successors) == 2 for n in r.strategy.nodes)
    # an environment goal with next: a rises infinitely often, then b must answer each rise
    rise = And((Not(a), Next(a)))
    solve_and_check(spec(env_liveness=[rise], sys_liveness=[And((Next(b), Next(a)))],
                         sys_safety=[Implies(Next(b), Next(a))]), robotics, True)


@pytest.mark.parametrize("robotics", [False, True])
def test_no_liveness_is_a_safety_game(robotics):
    # b' = ¬a' is always possible; b' = a keeps the system guessing a' (impossible)
    solve_and_check(spec(sys_safety=[Iff(Next(b), Not(Next(a)))]), robotics, True)
    solve_and_check(spec(sys_safety=[Iff(Next(b), a), Iff(Next(b), Next(a))]), robotics, False)


@pytest.mark.parametrize("robotics", [False, True])
def test_unsatisfiable_env_init(robotics):
    r = solve_and_check(spec(env_init=[FALSE], sys_init=[FALSE], sys_liveness=[FALSE]), robotics, True)
    assert r.strategy.initial == () and len(r.strategy) == 0


@pytest.mark.parametrize("robotics", [False, True])
def test_unsatisfiable_sys_init(robotics):
    r = solve_and_check(spec(sys_init=[FALSE]), robotics, robotics)
    if not robotics:
        assert r.counterstrategy.initial == () and r.counterstrategy.initial_input in ((False,), (True,))


@pytest.mark.parametrize("robotics", [False, True])
def test_environment_cannot_move(robotics):
    # env safety is false: every state wins for the system, even with an impossible goal
    r = solve_and_check(spec(env_safety=[FALSE], sys_liveness=[FALSE]), robotics, True)
    assert all(n.successors == () for n in r.strategy.nodes)
    # the environment gets stuck after one step (a must rise, and can rise only once)
    r = solve_and_check(spec(env_safety=[And((Not(a), Next(a)))], env_init=[Not(a)], sys_liveness=[FALSE]),
                        robotics, True)
    assert any(n.successors == () for n in r.strategy.nodes)


@pytest.mark.parametrize("robotics", [False, True])
def test_system_dead_end_in_counterstrategy(robotics):
    # after a rises the system has no legal answer
    r = solve_and_check(spec(sys_safety=[Not(Next(a))], env_init=[Not(a)]), robotics, False)
    cs = r.counterstrategy
    dead = [n for n in cs.nodes if not n.successors]
    assert dead and all(n.env_move == (True,) and n.rank[2] == 0 for n in dead)


def test_counterstrategy_ranks_unmet_goal():
    # two system goals: b and ¬b, but b can only change when a does, and a may stay still
    s = spec(sys_safety=[Implies(Not(Iff(Next(b), b)), Not(Iff(Next(a), a)))], sys_liveness=[b, Not(b)])
    r = solve_and_check(s, False, False)
    assert {n.rank[0] for n in r.counterstrategy.nodes} <= {0, 1}


def test_several_goals_and_goal_counter():
    s = spec(inputs="a", outputs="bc", sys_liveness=[b, c, And((b, c)), Not(b)])
    r = solve_and_check(s, False, True)
    assert {n.rank for n in r.strategy.nodes} <= {(0,), (1,), (2,), (3,)}


def test_enumerations_are_encoded():
    room = Variable("room", ENV, ("hall", "kitchen", "bath"))
    goto = Variable("goto", SYS, ("hall", "kitchen", "bath"))
    s = Spec("rooms", (room, goto),
             sys_safety=(F(Iff(Next(Eq("goto", "kitchen")), Next(Eq("room", "hall")))),),
             sys_liveness=(F(Eq("goto", "kitchen")),), env_liveness=(F(Eq("room", "hall")),))
    r = solve_and_check(s, False, True)
    assert r.strategy.inputs == ("room@0.0.2", "room@1")
    for n in r.strategy.nodes:
        assert n.valuation[:2] != (True, True), "environment codes stay in the domain"


def test_slugsin_dag_formulas_translate_by_identity():
    # 60 nested memory levels: the tree expansion has 2^60 leaves, the DAG 120 nodes
    formula = "a"
    for _ in range(60):
        formula = f"$ 2 {formula} | ? 0 ? 0"
    text = f"[INPUT]\na\n[OUTPUT]\nb\n[SYS_LIVENESS]\n| b {formula}\n"
    r = synthesize(read_slugsin(text), strategy=True)
    assert r.realizable


def test_symbolic_strategy_moves():
    s = spec(sys_safety=[Iff(Next(b), Next(a))], sys_liveness=[b], env_liveness=[a])
    r = synthesize(s, strategy=True)
    sym = r.symbolic
    out, goal = sym.move({"a": False, "b": False}, 0, {"a": True})
    assert out == {"b": True} and goal == 0
    assert sym.move({"a": False, "b": True}, 0, {"a": False}) == ({"b": False}, 1 % 1)
    assert len(sym.rings) == 1 and sym.rings[0].Y[-1] == sym.Z


def test_no_global_state_between_calls():
    s = spec(sys_safety=[Iff(Next(b), Next(a))], sys_liveness=[b], env_liveness=[a])
    first = synthesize(s, strategy=True)
    second = synthesize(s, strategy=True)
    assert first.strategy == second.strategy


# ------------------------------------------------------------------------------- random small specs

def exprs(inputs, outputs, *, next_inputs: bool, next_outputs: bool, current=True, depth=3):
    leaves = []
    if current:
        leaves += [Var(n) for n in inputs + outputs]
    if next_inputs:
        leaves += [Next(Var(n)) for n in inputs]
    if next_outputs:
        leaves += [Next(Var(n)) for n in outputs]
    base = st.sampled_from(leaves) if leaves else st.sampled_from([TRUE, FALSE])
    base = st.one_of(base, st.sampled_from([TRUE, FALSE])) if leaves else base

    def extend(children):
        return st.one_of(
            children.map(Not),
            st.lists(children, min_size=2, max_size=3).map(lambda xs: And(tuple(xs))),
            st.lists(children, min_size=2, max_size=3).map(lambda xs: Or(tuple(xs))),
            st.tuples(children, children).map(lambda p: Implies(*p)),
            st.tuples(children, children).map(lambda p: Iff(*p)),
        )

    return st.recursive(base, extend, max_leaves=6)


@st.composite
def random_specs(draw):
    n_in = draw(st.integers(1, 3))
    n_out = draw(st.integers(1, 6 - n_in if n_in < 3 else 3))
    inputs = [f"i{k}" for k in range(n_in)]
    outputs = [f"o{k}" for k in range(n_out)]
    e = lambda **kw: exprs(inputs, outputs, **kw)
    section = lambda strat, hi: st.lists(strat, max_size=hi)
    variables = tuple(Variable(n, ENV) for n in inputs) + tuple(Variable(n, SYS) for n in outputs)
    env_init = draw(section(exprs(inputs, [], next_inputs=False, next_outputs=False), 1))
    sys_init = draw(section(e(next_inputs=False, next_outputs=False), 1))
    env_safety = draw(section(e(next_inputs=True, next_outputs=False), 2))
    sys_safety = draw(section(e(next_inputs=True, next_outputs=True), 2))
    env_live = draw(section(e(next_inputs=True, next_outputs=True), 2))
    sys_live = draw(section(e(next_inputs=True, next_outputs=True), 2))
    return Spec("random", variables, tuple(map(F, env_init)), tuple(map(F, env_safety)),
                tuple(map(F, env_live)), tuple(map(F, sys_init)), tuple(map(F, sys_safety)),
                tuple(map(F, sys_live)))


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_specs(), st.booleans())
def test_random_specs_agree_with_explicit_solver(s, robotics):
    solve_and_check(s, robotics)


@st.composite
def random_enum_specs(draw):
    """One 3-valued input and one 3-valued output (4 bits, with domain constraints)."""
    room = Variable("r", ENV, ("p", "q", "s"))
    act = Variable("g", SYS, ("p", "q", "s"))
    atoms = [Eq("r", v) for v in room.domain] + [Eq("g", v) for v in act.domain]
    nexts = [Next(x) for x in atoms]
    pick = lambda pool: st.recursive(st.sampled_from(pool),
                                     lambda ch: st.one_of(ch.map(Not),
                                                          st.tuples(ch, ch).map(lambda p: Or(p)),
                                                          st.tuples(ch, ch).map(lambda p: And(p))),
                                     max_leaves=4)
    cur_in = [x for x in atoms if x.name == "r"]
    env_next = nexts[:3]
    return Spec("enum", (room, act),
                env_init=tuple(map(F, draw(st.lists(pick(cur_in), max_size=1)))),
                env_safety=tuple(map(F, draw(st.lists(pick(atoms + env_next), max_size=1)))),
                env_liveness=tuple(map(F, draw(st.lists(pick(atoms + nexts), max_size=1)))),
                sys_init=tuple(map(F, draw(st.lists(pick(atoms), max_size=1)))),
                sys_safety=tuple(map(F, draw(st.lists(pick(atoms + nexts), max_size=2)))),
                sys_liveness=tuple(map(F, draw(st.lists(pick(atoms + nexts), max_size=2)))))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_enum_specs(), st.booleans())
def test_random_enumeration_specs_agree_with_explicit_solver(s, robotics):
    solve_and_check(s, robotics)


def _textbook_env_levels(game: Game, start):
    """The environment's dual fixpoint of `counter` iterated as written: every νY from `start`,
    every μX from false and to its fixpoint, levels until Z stops growing."""
    bdd, prime = game.bdd, game.prime
    ecpre = lambda T: ~game.env_forall(game.sys_step(~T))
    levels, Z = [], bdd.false
    while True:
        Ys, Xs = [], []
        for G in game.sys_goals:
            Y = start
            while True:
                live = (~G | prime(Z)) & prime(Y)
                rows, Y_new = [], Y
                for A in game.env_goals:
                    rings = [bdd.false]
                    while (nxt := ecpre(live & (A | prime(rings[-1])))) != rings[-1]:
                        rings.append(nxt)
                    rows.append(rings)
                    Y_new &= rings[-1]
                if Y_new == Y:
                    break
                Y = Y_new
            Ys.append(Y)
            Xs.append(rows)
        Z_next = Z
        for Y in Ys:
            Z_next |= Y
        if Z_next == Z:
            return Z, levels
        levels.append((Z, Ys, Xs))
        Z = Z_next


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_specs(), st.booleans())
def test_the_environments_levels_are_those_of_the_textbook_iteration(s, complete):
    """`counter.env_solve` (νY started at the environment's safety fixpoint, μX stopped once it
    covers Y, no level after Z reaches `start`) gives the textbook's winning region, the same levels
    and the same Y per level, and rings that are a prefix of the textbook's ending at a cover of Y."""
    from rmc.compiler.synth.counter import env_solve

    game = Game.build(encode_spec(s))
    solution = solve(game, stop_early=False)
    start = ~solution.Z if complete else game.bdd.true
    W, levels = env_solve(game, start)
    W_ref, ref = _textbook_env_levels(game, start)
    assert W == W_ref
    assert len(levels) == len(ref)
    for level, (below, Ys, Xs) in zip(levels, ref):
        assert level.below == below and level.Y == Ys
        for j, Y in enumerate(Ys):
            for rings, textbook in zip(level.X[j], Xs[j]):
                assert rings == textbook[:len(rings)]
                assert (Y & ~rings[-1]) == game.bdd.false


@settings(max_examples=80, deadline=None)
@given(tables=st.lists(st.integers(0, 255), min_size=1, max_size=4), edges=st.integers(0, 255),
       i=st.integers(0, 3))
def test_edges_split_by_the_next_environment_goal_as_the_explicit_counterstrategy_counts(tables, edges, i):
    """`cuts._by_next_goal` sends every edge to the goal the explicit counterstrategy pursues next:
    past every goal the edge meets, from i on, back at i after meeting them all."""
    from rmc.compiler.synth.cuts import _by_next_goal
    from rmc.compiler.synth.cudd import cudd

    bdd = cudd.BDD()
    names = ["a", "b", "c"]
    bdd.declare(*names)
    points = list(itertools.product([False, True], repeat=3))

    def of(table: int):
        u = bdd.false
        for k, p in enumerate(points):
            if table >> k & 1:
                u |= bdd.cube(dict(zip(names, p)))
        return u

    goals = [of(t) for t in tables]
    i %= len(goals)
    parts = list(_by_next_goal(bdd, of(edges), goals, i))
    for k, p in enumerate(points):
        if not edges >> k & 1:
            continue
        meets = [t >> k & 1 for t in tables]
        nxt, first = i, True
        while (nxt != i or first) and meets[nxt]:
            nxt, first = (nxt + 1) % len(goals), False
        point = bdd.cube(dict(zip(names, p)))
        assert [n for n, part in parts if (part & point) != bdd.false] == [nxt]
    union = bdd.false
    for _n, part in parts:
        union |= part
    assert union == of(edges)


def test_size_limits_raise_before_listing():
    from rmc.compiler.synth import MachineTooLarge, synthesize as solve

    spec = read_slugsin("[INPUT]\na\nb\n[OUTPUT]\nc\n[SYS_TRANS]\n! ^ c' a'\n[ENV_LIVENESS]\na\n"
                        "[SYS_LIVENESS]\nc\n")
    whole = solve(spec, strategy=True).strategy
    states, edges = len(whole), sum(len(n.successors) for n in whole.nodes)
    assert solve(spec, strategy=True, max_states=states, max_edges=edges).strategy is not None
    with pytest.raises(MachineTooLarge) as info:
        solve(spec, strategy=True, max_states=states - 1)
    assert (info.value.states, info.value.edges) == (states, edges)
    with pytest.raises(MachineTooLarge):
        solve(spec, strategy=True, max_edges=edges - 1)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_specs(), st.booleans())
def test_edges_listed_one_word_each_give_the_machine_two_words_each_give(s, robotics):
    from rmc.compiler.synth import strategy

    one = synthesize(s, strategy=True, robotics_init=robotics)
    if not one.realizable:
        return
    try:
        strategy.ONE_WORD_EDGES = False
        two = synthesize(s, strategy=True, robotics_init=robotics)
    finally:
        strategy.ONE_WORD_EDGES = True
    assert one.strategy.initial == two.strategy.initial and tuple(one.strategy.nodes) == tuple(two.strategy.nodes)


@settings(max_examples=60, deadline=None)
@given(s=random_specs(), cut=st.integers(0, 3))
def test_warm_start_from_a_stronger_environment_reaches_the_same_fixpoint(s, cut):
    """νZ started from the winning region of the game with more env safety gives the winning
    region of the game with less (used when pruning mined assumptions)."""
    from rmc.compiler.synth.bdd import Game
    from rmc.compiler.synth.gr1 import solve

    weak = replace(s, env_safety=s.env_safety[:cut])
    game = Game.build(weak)
    strong = game.with_env_safety([game.translate(f.expr) for f in s.env_safety[cut:]])
    Z_strong = solve(strong, stop_early=False).Z
    plain = solve(game, stop_early=False)
    warm = solve(game, stop_early=False, start=Z_strong)
    assert warm.Z == plain.Z and warm.realizable == plain.realizable
    assert (plain.Z & ~Z_strong) == game.bdd.false


@settings(max_examples=80, deadline=None)
@given(s=random_specs(), cut=st.integers(0, 3))
def test_the_safety_game_within_a_stronger_environments_region_bounds_the_winning_region(s, cut):
    """The system's safety game inside the winning region of a game with more environment safety
    contains the winning region, and an early stop on it is right (`gr1._safe_within`)."""
    from rmc.compiler.synth.gr1 import _safe_within

    weak = replace(s, env_safety=s.env_safety[:cut])
    game = Game.build(weak)
    strong = game.with_env_safety([game.translate(f.expr) for f in s.env_safety[cut:]])
    plain = solve(game, stop_early=False)
    bound = _safe_within(game, solve(strong, stop_early=False).Z, False, {})
    if bound is None:
        assert not plain.realizable
    else:
        assert (plain.Z & ~bound) == game.bdd.false


def test_a_trial_the_environment_wins_by_safety_stops_before_any_goal_pass():
    """Once the environment may raise `a`, the system must both keep and drop `c`: the safety game
    loses the initial state and no goal pass runs."""
    text = ("[INPUT]\na\n[OUTPUT]\nc\n[ENV_INIT]\n! a\n[SYS_INIT]\nc\n[SYS_TRANS]\nc'\n| ! a' ! c'\n"
            "[SYS_LIVENESS]\nc\n")
    game = Game.build(read_slugsin(text))
    strong = game.with_env_safety([game.translate(Not(Next(Var("a"))))])
    warm = solve(strong, stop_early=False)
    assert warm.realizable
    trial = solve(game, warm=warm)
    assert not trial.realizable and trial.stats["z_iterations"] == 0
    assert trial.stats["safety_iterations"] == 1
    assert not solve(game, stop_early=False).realizable


@settings(max_examples=80, deadline=None)
@given(s=random_specs(), cut=st.integers(0, 3), goal=st.integers(0, 2))
def test_warm_iterates_from_a_stronger_environment_reach_the_same_fixpoint(s, cut, goal):
    """Every νX of the first pass started from the iterates of the game with more env safety (and
    νZ from its winning region) gives the same winning region, complete or stopped early, and the
    same rings to extract a strategy from."""
    from rmc.compiler.synth.bdd import Game
    from rmc.compiler.synth.gr1 import solve

    weak = replace(s, env_safety=s.env_safety[:cut])
    game = Game.build(weak)
    strong = game.with_env_safety([game.translate(f.expr) for f in s.env_safety[cut:]])
    warm = solve(strong, stop_early=False)
    plain = solve(game, stop_early=False, rings=True)
    warmed = solve(game, stop_early=False, warm=warm, rings=True)
    assert warmed.Z == plain.Z and warmed.realizable == plain.realizable
    assert [r.Y for r in warmed.rings] == [r.Y for r in plain.rings]
    early = solve(game, warm=warm, first_goal=goal)
    assert early.realizable == plain.realizable
    # the iterates of a solve warmed twice are those of the same game again
    again = solve(game, stop_early=False, warm=warmed)
    assert again.Z == plain.Z
