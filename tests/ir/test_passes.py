"""Passes: goldens per pass on the examples, and the invariants of encode-motion (Definition 2)."""

from __future__ import annotations

import dataclasses
import itertools

import pytest
from hypothesis import given, settings, strategies as st

from rmc.compiler.frontend.driver import load_mission
from rmc.compiler.ir import (ENV, SYS, ActionPair, Motion, Not, RobotMotion, Spec, Var, Variable, evaluate,
                             validate)
from rmc.compiler.passes import default_pipeline, run_pipeline
from rmc.compiler.passes.encode_motion import EncodeMotion
from rmc.compiler.printers import print_ltl
from conftest import EXAMPLES, REPO

MISSIONS = sorted(p.relative_to(REPO) for p in EXAMPLES.glob("*/*.rml")) + sorted(
    p.relative_to(REPO) for p in (REPO / "tests" / "data" / "corridor").glob("*.rml"))   # small maps


@pytest.fixture(autouse=True)
def at_repository_root(monkeypatch):
    monkeypatch.chdir(REPO)


@pytest.mark.parametrize("mission", MISSIONS, ids=lambda p: p.stem)
def test_goldens_per_pass(golden, mission):
    spec = load_mission(mission).spec
    golden.check(f"passes/lower/{mission.stem}.ltl", print_ltl(spec))
    seen = []
    spec = run_pipeline(spec, default_pipeline(), observer=lambda p, before, after: seen.append((p.name, after)))
    assert [name for name, _ in seen] == [p.name for p in default_pipeline()] == list(spec.passes)
    for name, after in seen:
        golden.check(f"passes/{name}/{mission.stem}.ltl", print_ltl(after))
    assert validate(spec) == []


def test_a_pass_that_drops_a_variable_is_refused():
    """Every pass keeps the variables of its input under their names (a later stage's machines then
    read in the user's names); one that does not is an internal error of the pipeline."""
    spec = load_mission(MISSIONS[0]).spec

    class Dropping:
        name = "dropping"

        def apply(self, s):
            return dataclasses.replace(s, variables=s.variables[1:], passes=s.passes + (self.name,))

    with pytest.raises(AssertionError, match="dropping"):
        run_pipeline(spec, (Dropping(),))


# ------------------------------------------------------------------------ encode-motion invariants

@st.composite
def motions(draw):
    """A random connected-or-not region graph, 1-3 robots, 0-2 actions."""
    n = draw(st.integers(1, 5))
    regions = tuple(f"q{i}" for i in range(n))
    pairs = [p for p in itertools.combinations(regions, 2) if draw(st.booleans())]
    adjacency = tuple((r, tuple(x for x in regions if x == r or (r, x) in pairs or (x, r) in pairs))
                      for r in regions)
    robots = tuple(RobotMotion(f"r{i}", f"r{i}.region", f"r{i}.target") for i in range(draw(st.integers(1, 3))))
    actions = tuple(ActionPair(f"a{i}", f"a{i}", f"a{i}.done") for i in range(draw(st.integers(0, 2))))
    variables = tuple(itertools.chain(
        (Variable(r.region, ENV, regions) for r in robots),
        (Variable(a.completion, ENV) for a in actions),
        (Variable(r.target, SYS, regions) for r in robots),
        (Variable(a.activation, SYS) for a in actions)))
    return Spec("random", variables, motion=Motion(robots, actions, regions, adjacency))


def states(spec: Spec, draw_value):
    return {v.name: draw_value(v) for v in spec.variables}


@settings(max_examples=60, deadline=None)
@given(spec=motions(), data=st.data())
def test_encode_motion_means_definition_2(spec, data):
    out = EncodeMotion().apply(spec)
    assert out.variables == spec.variables and out.passes == ("encode-motion",) and validate(out) == []
    m = spec.motion
    adj = dict(m.adjacency)
    assert len(out.sys_safety) == len(m.robots) * len(m.regions)
    assert len(out.env_safety) == len(m.robots) * sum(len(a) for a in adj.values()) + 2 * len(m.actions)
    assert len(out.env_liveness) == len(m.robots) + len(m.actions)

    def value(v: Variable):
        return data.draw(st.sampled_from(v.domain)) if v.domain else data.draw(st.booleans())

    now, then = states(spec, value), states(spec, value)
    env_ok = all(evaluate(f.expr, now, then) for f in out.env_safety)
    sys_ok = all(evaluate(f.expr, now, then) for f in out.sys_safety)
    live = [evaluate(f.expr, now, then) for f in out.env_liveness]
    for r in m.robots:
        here, target, nxt_region, nxt_target = now[r.region], now[r.target], then[r.region], then[r.target]
        # ψe: a motion ends where it started or where it was heading (when heading to a neighbour)
        if target in adj[here] and nxt_region not in (here, target):
            assert not env_ok
        # ψs: the next activation is adjacent to the next completion
        if nxt_target not in adj[nxt_region]:
            assert not sys_ok
    for a in m.actions:
        act, done, done_next = now[a.activation], now[a.completion], then[a.completion]
        if (act and done and not done_next) or (not act and not done and done_next):
            assert not env_ok
    # ψg: the liveness holds exactly when the motion completes or its activation changes
    for r, holds in zip(m.robots, live):
        assert holds == (then[r.region] == now[r.target] or then[r.target] != now[r.target])
    for a, holds in zip(m.actions, live[len(m.robots):]):
        act, act_next, done_next = now[a.activation], then[a.activation], then[a.completion]
        assert holds == ((act and (done_next or not act_next)) or (not act and (not done_next or act_next)))
    # and nothing else is constrained: a step that obeys the rules above satisfies every formula
    legal_env = all(
        (now[r.target] not in adj[now[r.region]]) or then[r.region] in (now[r.region], now[r.target])
        for r in m.robots) and all(
        not ((now[a.activation] and now[a.completion] and not then[a.completion])
             or (not now[a.activation] and not now[a.completion] and then[a.completion])) for a in m.actions)
    assert env_ok == legal_env
    assert sys_ok == all(then[r.target] in adj[then[r.region]] for r in m.robots)


# ------------------------------------------------------------------ add-deadlock-memory invariants

@st.composite
def deadlock_specs(draw):
    """encode-motion output of a random map with 1-3 robots, singleton and pairwise deadlock inputs."""
    from rmc.compiler.ir import PairDeadlock

    spec = draw(motions())
    singleton = draw(st.booleans())
    robots = tuple(RobotMotion(r.name, r.region, r.target, f"{r.name}.blocked" if singleton else None)
                   for r in spec.motion.robots)
    pairs = tuple(PairDeadlock(a.name, b.name, f"{a.name}.{b.name}.blocked")
                  for a, b in itertools.combinations(robots, 2))
    extra = [Variable(r.blocked, ENV) for r in robots if r.blocked] + [Variable(p.blocked, ENV) for p in pairs]
    spec = Spec(spec.name, spec.variables + tuple(extra),
                motion=Motion(robots, spec.motion.actions, spec.motion.regions, spec.motion.adjacency, pairs))
    return EncodeMotion().apply(spec)


@settings(max_examples=80, deadline=None)
@given(spec=deadlock_specs(), data=st.data(), wait=st.booleans(), detour=st.booleans())
def test_add_deadlock_memory_means_eqs_2_to_5(spec, data, wait, detour):
    """The formulas mean Eqs. (2)-(5), and with `dead_end_wait` the dead-end variant of (2): in a
    region whose only neighbour is β, a robot remembering β stays exactly while one of its inputs is up;
    with `detour` a robot remembering a blocked transition α → β that moves into a third region γ with
    another exit remembers, in γ, the slot pointing back at α."""
    from rmc.compiler.passes.add_deadlock_memory import AddDeadlockMemory

    out = AddDeadlockMemory(dead_end_wait=wait, detour=detour).apply(spec)
    assert validate(out) == [] and out.passes[-1] == "add-deadlock-memory"
    if not spec.motion.deadlock_inputs:   # nothing can block: the pass changes nothing
        assert out.variables == spec.variables and out.formula_count() == spec.formula_count()
        return
    m = out.motion
    d = max(len(ns) for _, ns in m.adjacency)
    assert all(len(r.memory) == d for r in m.robots)
    new_names = {v.name for v in out.variables} - {v.name for v in spec.variables}
    assert new_names == {y for r in m.robots for y in r.memory} | (
        {f"{r.name}.memory.back" for r in m.robots} if detour else set())
    added = lambda section: [f for f in out.section(section) if f.provenance.origin == "add-deadlock-memory"]

    def value(v: Variable):
        return data.draw(st.sampled_from(v.domain)) if v.domain else data.draw(st.booleans())

    now, then = states(out, value), states(out, value)
    sys_ok = all(evaluate(f.expr, now, then) for f in added("sys_safety"))
    env_ok = all(evaluate(f.expr, now, then) for f in added("env_safety"))

    def rises(x):
        return not now[x] and then[x]

    def stays(r):
        return now[r.region] == then[r.region]

    def stuck_slot(r):   # the slot of the transition robot r is stuck on, when it stays put
        here = now[r.region]
        return m.slots(here).index(now[r.target]) if stays(r) and now[r.target] in m.slots(here) else None

    def carried(r):   # the slot of the new region that a detour sets, or None
        here, there = now[r.region], then[r.region]
        back = m.slots(here)
        if not detour or now[f"{r.name}.memory.back"] or there == here or there not in back or len(m.slots(there)) <= 2:
            return None
        if any(now[r.memory[k]] and back[k] != there for k in range(1, len(back))):
            return m.slots(there).index(here)
        return None

    expected = True
    for r in m.robots:
        here_next = then[r.region]
        slots = m.slots(here_next)
        carry = carried(r)
        if carry is not None and not then[r.memory[carry]]:
            expected = False                                        # detour: carried into the new region
        if detour:
            b = f"{r.name}.memory.back"
            if (carry is not None and not then[b]) or (now[b] and stays(r) != then[b]) or (
                    not now[b] and carry is None and then[b]):
                expected = False                                    # detour: marked carried, held while it stays
        for k, y in enumerate(r.memory):
            if then[y] and k >= len(slots):
                expected = False                                    # slot unused in this region
            edges = ([rises(r.blocked)] if r.blocked else []) + [
                rises(p.blocked) for p in m.pairs if r.name in (p.first, p.second)]
            up = ([then[r.blocked]] if r.blocked else []) + [
                then[p.blocked] for p in m.pairs if r.name in (p.first, p.second)]
            dead_end = wait and len(slots) == 2 and k == 1
            if then[y] and k < len(slots) and not dead_end and then[r.target] in (here_next, slots[k]):
                expected = False                                    # (2)
            if then[y] and dead_end and any(up) != (then[r.target] == here_next):
                expected = False                                    # (2), dead-end variant
            if now[y] and stays(r) != then[y] and not (k == carry and then[y]):
                expected = False                                    # (3) held, cleared on leaving
            if not now[y] and not any(edges) and then[y] and k != carry:
                expected = False                                    # (5)
        if r.blocked and rises(r.blocked) and stuck_slot(r) is not None and not then[r.memory[stuck_slot(r)]]:
            expected = False                                        # (3) set
    for p in m.pairs:
        if rises(p.blocked):
            ok = False
            for name in (p.first, p.second):
                r = m.robot(name)
                k = stuck_slot(r)
                ok |= k is None or then[r.memory[k]]
            expected &= ok                                          # (4)
    assert sys_ok == expected

    inputs = m.deadlock_inputs
    env_expected = sum(then[x] for x in inputs) <= 1 and all(
        not then[p.blocked] or then[m.robot(p.second).region] in m.adj(then[m.robot(p.first).region])
        for p in m.pairs)
    assert env_ok == env_expected
    assert [f.expr for f in added("env_liveness")] == [Not(Var(x)) for x in inputs]
    backs = [f"{r.name}.memory.back" for r in m.robots] if detour else []
    assert [f.expr for f in added("sys_init")] == [Not(Var(y)) for r in m.robots for y in r.memory] + [
        Not(Var(b)) for b in backs]


@pytest.mark.parametrize("wait", [False, True])
def test_dead_end_wait_lets_a_blocked_robot_wait_only_while_it_is_blocked(wait):
    """Two regions a, b (each a dead end): the robot in a heading for b is blocked. Eq. (2) leaves it
    no target (neither a nor b); the dead-end variant makes it wait in a (it backs off the doorway)
    while the input is up and sends it on toward b once the input falls."""
    from rmc.compiler.passes.add_deadlock_memory import AddDeadlockMemory

    regions = ("a", "b")
    r = RobotMotion("r", "r.region", "r.target", "r.blocked")
    spec = Spec("dead_end", (Variable("r.region", ENV, regions), Variable("r.blocked", ENV),
                             Variable("r.target", SYS, regions)),
                motion=Motion((r,), (), regions, (("a", ("a", "b")), ("b", ("a", "b")))))
    out = AddDeadlockMemory(dead_end_wait=wait).apply(EncodeMotion().apply(spec))
    rules = [f.expr for f in out.sys_safety if f.provenance.origin == "add-deadlock-memory"]

    def allowed(now: dict, then: dict) -> bool:
        base = {"r.region": "a", "r.memory.0": False, "r.memory.1": False}
        return all(evaluate(e, base | now, base | then) for e in rules)

    blocked = {"r.target": "b", "r.blocked": False}
    for target in regions:   # the step in which the input rises and the memory of slot 1 (b) is set
        assert allowed(blocked, {"r.target": target, "r.blocked": True, "r.memory.1": True}) == (wait and target == "a")
    waiting = {"r.target": "a", "r.blocked": True, "r.memory.1": True}
    for target in regions:   # the input falls while it still remembers: it must head out again
        assert allowed(waiting, {"r.target": target, "r.blocked": False, "r.memory.1": True}) == (wait and target == "b")


@pytest.mark.parametrize("detour", [False, True])
def test_detour_carries_the_memory_into_the_region_a_robot_backs_off_into(detour):
    """Example 1's shape: G1 and G2 joined by a passage and, around, by the north. Blocked in the
    passage toward G2, the robot backs off into G1. With the paper's rule it forgets there (and the
    shortest way sends it straight back into the passage); with `detour` it remembers, in G1, the
    slot pointing back at the passage, so it must leave G1 by the north, and forgets once it has
    (a carried memory is not carried again: it would send the robot on out of G2)."""
    from rmc.compiler.passes.add_deadlock_memory import AddDeadlockMemory

    regions = ("G1", "G2", "north", "passage")
    adjacency = (("G1", ("G1", "north", "passage")), ("G2", ("G2", "north", "passage")),
                 ("north", ("G1", "G2", "north")), ("passage", ("G1", "G2", "passage")))
    r = RobotMotion("r", "r.region", "r.target", "r.blocked")
    spec = Spec("example1", (Variable("r.region", ENV, regions), Variable("r.blocked", ENV),
                             Variable("r.target", SYS, regions)),
                motion=Motion((r,), (), regions, adjacency))
    out = AddDeadlockMemory(detour=detour).apply(EncodeMotion().apply(spec))
    m = out.motion
    rules = [f.expr for f in out.sys_safety if f.provenance.origin == "add-deadlock-memory"]
    memory = out.motion.robots[0].memory

    def state(region, target, *slots_of, back=False):
        s = {"r.region": region, "r.target": target, "r.blocked": False, "r.memory.back": back}
        return s | {y: False for y in memory} | {memory[m.slots(region).index(x)]: True for x in slots_of}

    def allowed(now: dict, then: dict) -> bool:
        return all(evaluate(e, now, then) for e in rules)

    backing = state("passage", "G1", "G2")         # remembers G2 from the passage, heads back to G1
    assert allowed(backing, state("G1", "north", "passage", back=detour)) == detour
    assert allowed(backing, state("G1", "north")) == (not detour)
    remembering = state("G1", "north", "passage", back=detour)
    for target in m.slots("G1"):                  # remembering it, the robot may head only for the north
        assert allowed(remembering, state("G1", target, "passage", back=detour)) == (target == "north")
    assert allowed(remembering, state("north", "G2"))
    assert not allowed(remembering, state("north", "G2", "G1"))
    assert allowed(remembering, state("north", "G2", back=True)) == (not detour)     # b is cleared, if any
