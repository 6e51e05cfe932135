"""The executor's parts: the compact automaton, the assumption monitor, deadlock sensing, waypoints."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, strategies as st

from rmc.compiler.backend.codegen import automaton_of
from rmc.compiler.frontend.driver import compile_spec
from rmc.compiler.encoding import decode_valuation
from rmc.compiler.diagnostics import Reporter
from rmc.compiler.frontend.maps import load_workspace as _load
from rmc.compiler.printers.json import expr_to_json
from rmc.compiler.synth import synthesize
from rmc.runtime.automaton import Automaton, Variable
from rmc.runtime.deadlock import DeadlockSensor, Detection, SensingSettings
from rmc.runtime.monitor import Assumption, Monitor, evaluate
from rmc.runtime.waypoints import Waypoints
from conftest import EXAMPLES


def load_workspace(path):
    reporter = Reporter()
    ws = _load(path, reporter)
    reporter.check()
    return ws


@pytest.fixture(scope="module")
def example1():
    compiled = compile_spec(EXAMPLES / "example1" / "example1.rml")
    result = synthesize(compiled.spec, strategy=True)
    return compiled, result.strategy


# ---------------------------------------------------------------------------- automaton

def test_automaton_is_the_machine_over_user_variables(example1):
    compiled, machine = example1
    a = automaton_of(machine, compiled.spec)
    assert len(a) == len(machine) and a.edges == sum(len(n.successors) for n in machine.nodes)
    assert [v.name for v in a.variables] == [v.name for v in compiled.spec.variables]
    for i, node in enumerate(machine.nodes):
        assert a.valuation(i) == decode_valuation(compiled.spec, machine.assignment(i))
        for s in node.successors:
            inputs = {a.variables[k].name: a.variables[k].value(a.values[s, k]) for k in a.inputs}
            # one successor per next input: stepping by the inputs finds exactly this one
            assert a.successor(i, inputs) == s
    for s in machine.initial:
        inputs = {a.variables[k].name: a.variables[k].value(a.values[s, k]) for k in a.inputs}
        assert a.initial_state(inputs) == s


def test_automaton_round_trips_and_is_deterministic(example1):
    compiled, machine = example1
    a = automaton_of(machine, compiled.spec)
    text = a.dumps()
    assert Automaton.loads(text) == a
    assert Automaton.loads(text).dumps() == text
    assert automaton_of(machine, compiled.spec).dumps() == text


def test_automaton_rejects_unknown_values(example1):
    compiled, machine = example1
    a = automaton_of(machine, compiled.spec)
    inputs = {a.variables[k].name: a.variables[k].value(a.values[0, k]) for k in a.inputs}
    with pytest.raises(KeyError, match="no value 'kitchen'"):
        a.successor(0, {**inputs, "blue.region": "kitchen"})
    with pytest.raises(KeyError, match="no value for input"):
        a.successor(0, {})
    with pytest.raises(ValueError, match="rmc-automaton"):
        Automaton.loads('{"format": "something"}')


def test_unanswered_input_has_no_successor():
    a = Automaton((Variable("x", "env"), Variable("y", "sys")), np.array([[0, 0], [1, 1]]), np.array([0, 0]),
                  np.array([0, 1, 2]), np.array([1, 1]), (0,))
    assert a.successor(0, {"x": True}) == 1
    assert a.successor(0, {"x": False}) is None


# ---------------------------------------------------------------------------- monitor

@given(st.booleans(), st.booleans(), st.booleans())
def test_evaluate_operators(a, b, c):
    now, nxt = {"a": a, "b": b, "r": "x" if c else "y"}, {"a": b, "b": a, "r": "y"}
    assert evaluate(["and", ["var", "a"], ["not", ["var", "b"]]], now) == (a and not b)
    assert evaluate(["or", ["var", "a"], ["var", "b"], False], now) == (a or b)
    assert evaluate(["implies", ["var", "a"], ["var", "b"]], now) == ((not a) or b)
    assert evaluate(["iff", ["var", "a"], ["var", "b"]], now) == (a == b)
    assert evaluate(["eq", "r", "x"], now) == c
    assert evaluate(["next", ["var", "a"]], now, nxt) == b
    assert evaluate(["next", ["eq", "r", "y"]], now, nxt)
    assert evaluate(True, now) and not evaluate(False, now)


def test_evaluate_rejects_what_it_cannot_judge():
    with pytest.raises(ValueError, match="one state"):
        evaluate(["next", ["var", "a"]], {"a": True})
    with pytest.raises(ValueError, match="unknown operator"):
        evaluate(["xor", True, False], {})


def test_monitor_on_the_motion_assumptions(example1):
    compiled, machine = example1
    spec = compiled.spec
    monitor = Monitor([Assumption(expr_to_json(f.expr), f.provenance.note) for f in spec.env_safety],
                      [Assumption(expr_to_json(f.expr), f.provenance.note) for f in spec.env_init])
    a = automaton_of(machine, spec)
    # every transition of the strategy (no recovery here) keeps every assumption
    for i in range(len(a)):
        for s in a.successor_states(i):
            assert monitor.broken(a.valuation(i), a.valuation(int(s))) == []
    start = a.valuation(a.initial[0])
    assert monitor.broken_initially(start) == []
    assert [x.text for x in monitor.broken_initially({**start, "blue.region": "G2"})] == ["start region"]
    # blue, in G1 heading for G1, appears in G2: a teleport breaks "ends in one of them"
    now = {**start, "blue.target": "G1"}
    broken = monitor.broken(now, {**start, "blue.region": "G2"})
    assert [x.text for x in broken] == ["blue heading from G1 to G1 ends in one of them (ψe, Def. 2)"]


# ---------------------------------------------------------------------------- deadlock sensing

def _sensor(**kw):
    return DeadlockSensor({"a": 1.0, "b": 1.0, "c": 1.0}, {"a": 0.2, "b": 0.2, "c": 0.2},
                          singles=kw.get("singles", {"a": "a.blocked", "b": "b.blocked", "c": "c.blocked"}),
                          pairs={("b", "a"): "a.b.blocked"}, settings=SensingSettings(0.1, 2.0, 1.0))


def test_singleton_deadlock_after_the_dwell_time_then_again_one_dwell_later():
    s = _sensor()
    pos = {"a": (0, 0), "b": (5, 0), "c": (9, 0)}
    speeds = {"a": 0.05, "b": 1.0, "c": 1.0}
    moving = {"a": True, "b": True, "c": True}
    seen = [s.update(t / 10, pos, speeds, moving) for t in range(0, 61)]
    times = [t / 10 for t, d in enumerate(seen) if d is not None]
    assert times == [2.0, 4.0, 6.0]
    assert seen[20] == Detection(("a",), "a.blocked")


def test_no_deadlock_when_moving_fast_or_not_sent_anywhere():
    s = _sensor()
    pos = {"a": (0, 0), "b": (5, 0), "c": (9, 0)}
    for t in range(50):
        assert s.update(t / 10, pos, {"a": 0.5, "b": 0.0, "c": 0.0}, {"a": True, "b": False, "c": False}) is None


def test_pairwise_deadlock_when_two_stuck_robots_are_close():
    s = _sensor()
    pos = {"a": (0, 0), "b": (0.9, 0), "c": (9, 0)}
    stuck = {"a": 0.0, "b": 0.0, "c": 0.0}
    moving = {"a": True, "b": True, "c": True}
    events = [d for t in range(0, 23) if (d := s.update(t / 10, pos, stuck, moving))]
    # one event per update: the pair first, the lone robot c at the next update
    assert events[:2] == [Detection(("a", "b"), "a.b.blocked"), Detection(("c",), "c.blocked")]


def test_a_stuck_robot_next_to_a_robot_held_in_its_region_is_a_pairwise_deadlock():
    """Fig. 1(c), seed 0: blue, sent back through the passage, stood behind green, whom the strategy
    held in the passage; sensed as blue's singleton deadlock (a red transition), it never ended.
    The held robot is in the way: the pairwise input lets the strategy move it."""
    s = _sensor()
    pos = {"a": (0, 0), "b": (0.9, 0), "c": (9, 0)}
    moving = {"a": True, "b": False, "c": True}
    events = [d for t in range(0, 21) if (d := s.update(t / 10, pos, {"a": 0.0, "b": 0.01, "c": 1.0}, moving))]
    assert events == [Detection(("a", "b"), "a.b.blocked")]
    # a held robot that is far away, or moving within its region, leaves a singleton deadlock
    for where, speed in (((5.0, 0), 0.01), ((0.9, 0), 0.5)):
        s = _sensor()
        pos = {"a": (0, 0), "b": where, "c": (9, 0)}
        events = [d for t in range(0, 21) if (d := s.update(t / 10, pos, {"a": 0.0, "b": speed, "c": 1.0}, moving))]
        assert events == [Detection(("a",), "a.blocked")]
    # Fig. 1(c), seed 1: b queues behind a in the passage, slow since a little after a; they were
    # reported one at a time, each while the other's dwell had started again, as singletons forever
    s = _sensor()
    pos = {"a": (0, 0), "b": (0.9, 0), "c": (9, 0)}
    moving = {"a": True, "b": True, "c": True}
    events = [d for t in range(0, 81)
              if (d := s.update(t / 10, pos, {"a": 0.0, "b": 0.0 if t >= 8 else 1.0, "c": 1.0}, moving))]
    assert events and set(events) == {Detection(("a", "b"), "a.b.blocked")}
    # two stuck robots come first
    s = _sensor(singles={})
    pos = {"a": (0, 0), "b": (0.9, 0), "c": (0.5, 0.5)}
    moving = {"a": False, "b": True, "c": True}
    events = [d for t in range(0, 21) if (d := s.update(t / 10, pos, {"a": 0.0, "b": 0.0, "c": 0.0}, moving))]
    assert events[0] == Detection(("b", "c"), None)


def test_deadlock_without_an_input_is_still_sensed():
    s = _sensor(singles={})
    pos = {"a": (0, 0), "b": (5, 0), "c": (9, 0)}
    d = [s.update(t / 10, pos, {"a": 0.0, "b": 1, "c": 1}, {"a": True, "b": True, "c": True}) for t in range(21)]
    assert d[-1] == Detection(("a",), None)


# ---------------------------------------------------------------------------- waypoints

def _follow(wp, region, target, start, steps=400):
    """Positions visited by a point that moves to `aim` 0.2 m at a time."""
    p = np.asarray(start, dtype=float)
    seen = []
    for _ in range(steps):
        goal = wp.aim(region, target, p)
        seen.append(wp.workspace.locate(p))
        d = goal - p
        if np.linalg.norm(d) < 1e-9:
            break
        p = p + d / max(1.0, np.linalg.norm(d) / 0.2)
    return p, seen


@pytest.mark.parametrize("rmap", sorted(EXAMPLES.glob("*/*.rmap")), ids=lambda p: p.stem)
def test_routes_lead_through_the_shared_boundary(rmap):
    ws = load_workspace(rmap)
    wp = Waypoints(ws, 0.4, 0.25 if ws.dimension == 3 else 0.0)
    for r in ws.regions:
        assert ws.locate(wp.anchors[r.name]) == r.name
    for (a, b), entry in wp.entries.items():
        assert ws.locate(entry) == b, (a, b)
        # from a's anchor, following the route reaches b's entry through a and b only
        end, seen = _follow(wp, a, b, wp.anchors[a])
        assert np.allclose(end, entry), (a, b)
        assert set(seen) <= {a, b}, (a, b, set(seen))
    again = Waypoints(ws, 0.4, 0.25 if ws.dimension == 3 else 0.0)
    assert all(np.array_equal(again.anchors[k], v) for k, v in wp.anchors.items())


def test_route_goes_round_the_corner():
    ws = load_workspace(EXAMPLES / "garbage_collection" / "house.rmap")
    wp = Waypoints(ws, 0.3)
    # from the bottom of the hall the straight line to the living room would cross the kitchen
    end, seen = _follow(wp, "hall", "living_room", (5.6, 0.4))
    assert set(seen) <= {"hall", "living_room"} and ws.locate(end) == "living_room"
    assert np.array_equal(wp.aim("hall", "hall", wp.anchors["hall"]), wp.anchors["hall"])


def test_quadrotors_climb_the_stairs_and_the_opening():
    ws = load_workspace(EXAMPLES / "quadrotors" / "twofloor.rmap")
    wp = Waypoints(ws, 0.4, 0.25)
    assert 2.4 <= wp.entries[("ground_floor", "opening")][2] <= 2.6
    end, seen = _follow(wp, "stairs", "upper_floor", wp.entries[("ground_floor", "stairs")])
    assert ws.locate(end) == "upper_floor" and set(seen) <= {"stairs", "upper_floor"}


BEDROOM_WALLS = """
obstacle wall_bedroom_1 box (3.95, 0) (4.05, 1.5)
obstacle wall_bedroom_2 box (3.95, 2.5) (4.05, 4)
"""


def _wall_distance(P, lo, hi):
    gap = np.maximum(np.asarray(lo) - P, 0) + np.maximum(P - np.asarray(hi), 0)
    return np.linalg.norm(gap, axis=-1)


def test_routes_pass_a_doorway_through_its_middle_and_never_cut_its_corners(tmp_path):
    """The bedroom's door is 1 m wide (y in [1.5, 2.5]) for a dilated radius of 0.3 m. Routes used to
    hug a door post at exactly the clearance and the straight line to the aim cut the post's corner,
    so that a robot's tracking error took it inside its margin, where it could stay stuck."""
    rmap = tmp_path / "house.rmap"
    rmap.write_text((EXAMPLES / "garbage_collection" / "house.rmap").read_text() + BEDROOM_WALLS)
    ws = load_workspace(rmap)
    wp = Waypoints(ws, 0.3)
    for pair in [("bedroom", "hall"), ("hall", "bedroom")]:
        assert abs(wp.entries[pair][1] - 2.0) <= 0.15, pair
    posts = [((3.95, 0.0), (4.05, 1.5)), ((3.95, 2.5), (4.05, 4.0))]
    grid = float(np.linalg.norm(wp.spacing)) / 2          # the sight line is checked at grid points
    for region, target, start in [("bedroom", "hall", wp.anchors["bedroom"]), ("hall", "bedroom", wp.anchors["hall"]),
                                  ("bedroom", "hall", (3.6, 1.3)), ("hall", "bedroom", (4.5, 1.2))]:
        p = np.asarray(start, dtype=float)
        for _ in range(200):
            goal = wp.aim(region, target, p)
            line = p + np.linspace(0, 1, 50)[:, None] * (goal - p)
            room = min(float(_wall_distance(line, lo, hi).min()) for lo, hi in posts)
            assert room >= 0.3 - grid, (region, target, p, goal, room)
            if np.linalg.norm(goal - p) < 1e-9:
                break
            p = p + (goal - p) / max(1.0, np.linalg.norm(goal - p) / 0.1)
        assert ws.locate(p) == target
