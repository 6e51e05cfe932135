"""The plain checker (`synth/plaincheck.py`): strategies against the spec before its binary encoding.

Each mutation the checker exists for is applied and caught: a wrong binary encoding (which the BDD
checker, reading the same encoding, cannot see), a dropped transition, and a recovery edge that breaks
an assumption the user wrote rather than a mined one.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rmc.compiler import encoding
from rmc.compiler.frontend.driver import compile_spec
from rmc.compiler.revision.revise import revise
from rmc.compiler.synth import synthesize
from rmc.compiler.synth.check import check
from rmc.compiler.synth.plaincheck import _bits, check_plain
from conftest import EXAMPLES
from test_synth import random_enum_specs, random_specs

RING5 = EXAMPLES / "ring5" / "ring5.rml"
EXAMPLE1 = EXAMPLES / "example1" / "example1.rml"


def region_in(spec, bits, names) -> str:
    """The region of the first robot in a row of bits (`names` the machine's names of those bits)."""
    region = next(v for v in spec.variables if v.name == spec.motion.robots[0].region)
    position = {name: i for i, name in enumerate(names)}
    return region.domain[sum(bits[position[b]] << i for i, b in enumerate(_bits(region)))]


@pytest.fixture(scope="module")
def revised():
    revision = revise(compile_spec(RING5).spec, strategy=True)
    assert revision.realizable and revision.synthesis.strategy.recovery
    return revision


def test_a_revised_strategy_with_recovery_passes(revised):
    report = check_plain(revised.synthesis.strategy, revised.spec, revised.mined)
    assert report.ok, report.problems
    assert not report.skipped
    assert report.edges == sum(len(n.successors) for n in revised.synthesis.strategy.nodes)


def test_recovery_edges_are_judged_against_the_mined_assumptions_only(revised):
    """The machine has edges that break mined assumptions (its recovery); without naming those
    assumptions as mined, the same edges are rejected."""
    report = check_plain(revised.synthesis.strategy, revised.spec, ())
    assert not report.ok
    assert any("forbid" in p for p in report.problems)


def test_a_wrong_binary_encoding_is_caught(monkeypatch):
    """Values numbered from the other end (value i gets the code of k-1-i): the BDD checker, which reads
    the machine through that same encoding, passes it; the plain checker decodes the bits by the
    documented layout and finds the machine wrong."""
    spec = compile_spec(EXAMPLE1).spec
    right = encoding.value_bits

    def flipped(var, value):
        return right(var, var.domain[len(var.domain) - 1 - var.index(value)])

    monkeypatch.setattr(encoding, "value_bits", flipped)
    machine = synthesize(spec, strategy=True).strategy
    assert check(machine).ok
    monkeypatch.undo()
    assert check_plain(synthesize(spec, strategy=True).strategy, spec).ok
    report = check_plain(machine, spec)
    assert not report.ok
    assert any("initial" in p for p in report.problems)


def test_a_dropped_transition_is_caught(revised):
    machine = revised.synthesis.strategy
    k = next(i for i, n in enumerate(machine.nodes) if len(n.successors) > 1)
    nodes = list(machine.nodes)
    nodes[k] = replace(nodes[k], successors=nodes[k].successors[1:])
    report = check_plain(replace(machine, nodes=tuple(nodes)), revised.spec, revised.mined)
    assert not report.ok
    assert any(p.startswith(f"node {k} has no successor") for p in report.problems)


def test_a_recovery_edge_that_breaks_a_users_assumption_is_caught(revised):
    """An edge to a node where a robot has jumped to a region its motion cannot reach (the motion
    encoding's ψe is an assumption of the user's mission, not a mined one)."""
    machine, spec = revised.synthesis.strategy, revised.spec

    def region_of(node) -> str:
        return region_in(spec, node.valuation, machine.variables)

    far = {a: [b for b in spec.motion.regions if b not in spec.motion.adj(a)] for a in spec.motion.regions}
    regions = [region_of(node) for node in machine.nodes]
    for k, node in enumerate(machine.nodes):
        targets = [j for j, there in enumerate(regions) if there in far[regions[k]]]
        if targets and node.successors:
            break
    else:
        pytest.fail("no node has a region out of reach")
    nodes = list(machine.nodes)
    nodes[k] = replace(node, successors=node.successors[:-1] + (targets[0],))
    report = check_plain(replace(machine, nodes=tuple(nodes)), spec, revised.mined)
    assert not report.ok
    assert any(f"edge {k} → {targets[0]} answers an input the environment's own assumptions forbid" in p
               for p in report.problems)


def test_a_missed_goal_on_a_cycle_is_caught():
    """A machine that loops without ever meeting the system's goal, while the environment meets its own."""
    from rmc.compiler.ir import ENV, SYS, Formula, Spec, Var, Variable
    from rmc.compiler.synth.machine import Machine, Node

    spec = Spec("loop", (Variable("r", ENV), Variable("g", SYS)), sys_liveness=(Formula(Var("g")),))
    good = Machine("strategy", spec, ("r",), ("g",),
                   (Node((False, True), (0,), (0, 1)), Node((True, True), (0,), (0, 1))), (0, 1))
    assert check_plain(good, spec).ok
    bad = replace(good, nodes=tuple(replace(n, valuation=(n.valuation[0], False)) for n in good.nodes))
    report = check_plain(bad, spec)
    assert not report.ok and any("system goal 1" in p for p in report.problems)
    assert not check(bad).ok


def test_a_code_that_stands_for_no_value_is_caught(revised):
    machine, spec = revised.synthesis.strategy, revised.spec
    region = next(v for v in spec.variables if v.name == spec.motion.robots[0].region)
    if len(region.domain) == 1 << len(_bits(region)):
        pytest.skip("every code is a value")
    position = {name: i for i, name in enumerate(machine.variables)}
    valuation = list(machine.nodes[0].valuation)
    for b in _bits(region):
        valuation[position[b]] = True
    nodes = (replace(machine.nodes[0], valuation=tuple(valuation)),) + machine.nodes[1:]
    report = check_plain(replace(machine, nodes=nodes), spec, revised.mined)
    assert not report.ok and "stands for no value" in report.problems[0]


def test_both_checkers_pass_a_strategy_without_recovery():
    """example1 is realizable as it stands: its strategy has no recovery, and both checkers pass it."""
    spec = compile_spec(EXAMPLE1).spec
    result = synthesize(spec, strategy=True)
    assert check(result.strategy).ok
    assert not result.strategy.recovery
    report = check_plain(result.strategy, spec)
    assert report.ok, report.problems


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(spec=st.one_of(random_specs(), random_enum_specs()), robotics=st.booleans())
def test_every_machine_extracted_from_a_random_spec_passes_both_checkers(spec, robotics):
    """The strategy of a realizable spec, the counterstrategy of an unrealizable one."""
    result = synthesize(spec, robotics_init=robotics, strategy=True, counterstrategy=True)
    machine = result.strategy if result.realizable else result.counterstrategy
    assert check(machine).ok
    report = check_plain(machine, spec)
    assert report.ok, report.problems


@pytest.fixture(scope="module")
def counter():
    spec = compile_spec(RING5).spec
    machine = synthesize(spec, counterstrategy=True).counterstrategy
    assert machine is not None
    return machine, spec


def test_a_counterstrategy_passes_and_a_dropped_answer_is_caught(counter):
    machine, spec = counter
    assert check_plain(machine, spec).ok
    k = next(i for i, n in enumerate(machine.nodes) if len(n.successors) > 1)
    nodes = list(machine.nodes)
    nodes[k] = replace(nodes[k], successors=nodes[k].successors[1:])
    report = check_plain(replace(machine, nodes=tuple(nodes)), spec)
    assert not report.ok and report.problems[0].startswith(f"node {k} lists")


def test_a_counterstrategy_move_the_assumptions_forbid_is_caught(counter):
    """A node given the move of another node from which a robot could not get there in one step."""
    machine, spec = counter
    for k, node in enumerate(machine.nodes):
        at = region_in(spec, node.valuation, machine.variables)
        other = next((o for o in machine.nodes
                      if region_in(spec, o.env_move, machine.inputs) not in spec.motion.adj(at)), None)
        if other is not None:
            break
    else:
        pytest.fail("every move stays within reach")
    nodes = list(machine.nodes)
    nodes[k] = replace(node, env_move=other.env_move)
    report = check_plain(replace(machine, nodes=tuple(nodes)), spec)
    assert f"the move of node {k} breaks the environment's assumptions" in report.problems


def test_the_pipeline_adds_the_bdd_checker_where_the_plain_one_leaves_a_part_out(monkeypatch):
    from rmc.compiler.pipeline import check_machines
    from rmc.compiler.synth import check as bdd_check
    from rmc.compiler.synth import plaincheck

    spec = compile_spec(EXAMPLE1).spec
    result = synthesize(spec, strategy=True)
    calls = []
    real = bdd_check.check
    monkeypatch.setattr(bdd_check, "check", lambda m: calls.append(m) or real(m))
    fields = check_machines(result, spec)
    assert fields["strategy_checked"] and "check_skipped" not in fields and not calls
    monkeypatch.setattr(plaincheck, "MAX_GRID", 1)
    fields = check_machines(result, spec)
    assert fields["strategy_checked"] and fields["check_skipped"] and calls == [result.strategy]
    assert check_machines(result, spec, enabled=False) == {"strategy_states": len(result.strategy)}


def test_rows_are_told_apart_beyond_sixty_four_bits():
    from rmc.compiler.synth.plaincheck import _ids, _repeated

    rng = np.random.default_rng(0)
    wide = [rng.integers(0, 2, 50) for _ in range(70)]   # 2^70 valuations: no mixed-radix code
    ids = _ids(wide)
    rows = np.stack(wide, axis=1)
    for a in range(50):
        for b in range(50):
            assert (ids[a] == ids[b]) == bool((rows[a] == rows[b]).all())
    assert not _repeated(wide)
    assert _repeated([np.concatenate([c, c[:1]]) for c in wide])
