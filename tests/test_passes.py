"""Passes: goldens per pass on the examples, and the invariants of encode-motion (Definition 2)."""

from __future__ import annotations

import itertools

import pytest
from hypothesis import given, settings, strategies as st

from rmc.compiler.driver import load_mission
from rmc.compiler.ir import (ENV, SYS, ActionPair, Motion, RobotMotion, Spec, Variable, evaluate,
                             validate)
from rmc.compiler.passes import Inverse, default_pipeline, run_pipeline, translate_back
from rmc.compiler.passes.encode_motion import EncodeMotion
from rmc.compiler.printers import print_ltl
from conftest import EXAMPLES, REPO

MISSIONS = sorted(p.relative_to(REPO) for p in EXAMPLES.glob("*/*.rml"))


@pytest.fixture(autouse=True)
def at_repository_root(monkeypatch):
    monkeypatch.chdir(REPO)


@pytest.mark.parametrize("mission", MISSIONS, ids=lambda p: p.stem)
def test_goldens_per_pass(golden, mission):
    spec = load_mission(mission).spec
    golden.check(f"passes/lower/{mission.stem}.ltl", print_ltl(spec))
    seen = []
    spec, inverses = run_pipeline(spec, default_pipeline(),
                                  observer=lambda p, before, after: seen.append((p.name, after)))
    assert [name for name, _ in seen] == [p.name for p in default_pipeline()] == list(spec.passes)
    for name, after in seen:
        golden.check(f"passes/{name}/{mission.stem}.ltl", print_ltl(after))
    assert validate(spec) == []


def test_inverses_hide_added_variables():
    inverses = (Inverse("a", hidden=("m1",)), Inverse("b", hidden=("m2",)))
    assert translate_back({"x": True, "m1": False, "m2": True}, inverses) == {"x": True}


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
    out, inverse = EncodeMotion().apply(spec)
    assert inverse.hidden == () and out.passes == ("encode-motion",) and validate(out) == []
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
