"""Lowering of missions to the GR(1) IR: the meaning of every sentence, and every semantic error."""

from __future__ import annotations

from pathlib import Path

import pytest

from rmc.compiler.diagnostics import DiagnosticError
from rmc.compiler.frontend.driver import load_mission
from rmc.compiler.ir import ENV, SYS, validate
from rmc.compiler.frontend.lower import LowerOptions
from rmc.compiler.printers.user import to_user

MAP = """\
map line
region a box (0, 0) (1, 1)
region b box (1, 0) (2, 1)
region c box (2, 0) (3, 1)
obstacle o box (0.2, 0.2) (0.4, 0.4)
"""

HEADER = """\
mission t
use map "line.rmap"
robot r1 is a holonomic starting in a
robot r2 is a holonomic starting in c
sensor s for r1, r2
sensor alarm
action act for r1, r2
action horn
dynamic obstacles
group g is a, b
group alarms is alarm
"""


def write(tmp_path: Path, body: str, header: str = HEADER, name: str = "t.rml") -> Path:
    (tmp_path / "line.rmap").write_text(MAP)
    path = tmp_path / name
    path.write_text(header + body)
    return path


def lowered(tmp_path: Path, body: str, **options):
    return load_mission(write(tmp_path, body), LowerOptions(**options))


def from_sentence(mission, line: int) -> dict[str, list[str]]:
    """The formulas whose provenance is the given line of the mission file, in user notation."""
    out: dict[str, list[str]] = {}
    for section, formulas in mission.spec.sections():
        for f in formulas:
            span = f.provenance.span
            if span is not None and span.line == line:
                out.setdefault(section, []).append(to_user(f.expr))
    return out


BODY_LINE = HEADER.count("\n") + 1

SENTENCES = [
    ("r1 patrols a and b", {"sys_liveness": ["r1 in a", "r1 in b"]}),
    ("r1 visits a, b and c infinitely often", {"sys_liveness": ["r1 in a", "r1 in b", "r1 in c"]}),
    ("r1 patrols g and c", {"sys_liveness": ["r1 in a", "r1 in b", "r1 in c"]}),
    ("r1 visits all g infinitely often", {"sys_liveness": ["r1 in a", "r1 in b"]}),
    ("r1 visits any g infinitely often", {"sys_liveness": ["r1 in a | r1 in b"]}),
    ("r1 eventually visits c", {"sys_init": ["!r1.visited.c"],
                                "sys_safety": ["next(r1.visited.c) <-> r1.visited.c | next(r1 in c)"],
                                "sys_liveness": ["r1.visited.c"]}),
    ("r1 goes to b and stays there", {"sys_liveness": ["r1 in b"],
                                      "sys_safety": ["next(r1 in b) -> next(r1 to b)"]}),
    ("r1 avoids b, c", {"sys_safety": ["!next(r1 to b)", "!next(r1 to c)"]}),
    ("if r1 senses s then r1 does act", {"sys_safety": ["next(r1.s) -> next(r1.act)"]}),
    ("if r1 sensed s then r1 does not act", {"sys_safety": ["r1.s -> !next(r1.act)"]}),
    ("if alarm then r1 goes to b", {"sys_liveness": ["alarm -> r1 in b"]}),
    ("if alarm then each robot goes to b", {"sys_liveness": ["alarm -> r1 in b", "alarm -> r2 in b"]}),
    ("if alarm then r1 stays there",
     {"sys_safety": ["next(alarm) -> (r1 to a -> next(r1 to a)) & (r1 to b -> next(r1 to b)) & "
                     "(r1 to c -> next(r1 to c))"]}),
    ("r1 does act if and only if r1 senses s", {"sys_safety": ["next(r1.act) <-> next(r1.s)"]}),
    ("r1 does not act unless alarm", {"sys_safety": ["!next(alarm) -> !next(r1.act)"]}),
    ("always not (r1 is in b and r2 is in b)", {"sys_safety": ["!(next(r1 in b) & next(r2 in b))"]}),
    ("never r1 is in c", {"sys_safety": ["!next(r1 in c)"]}),
    ("always alarm or r1 senses s", {"env_safety": ["next(alarm) | next(r1.s)"]}),
    ("infinitely often r1 is in b", {"sys_liveness": ["r1 in b"]}),
    ("infinitely often not alarm", {"env_liveness": ["!alarm"]}),
    ("assume always not (r1 was moving to b and r1 is blocked)",
     {"env_safety": ["!(r1 to b & next(r1.blocked))"]}),
    ("assume infinitely often not r1 is blocked", {"env_liveness": ["!r1.blocked"]}),
    ("assume alarm starts false", {"env_init": ["!alarm"]}),
    ("assume r1.s starts true", {"env_init": ["r1.s"]}),
    ("if start of alarm then r1 does act", {"sys_safety": ["!alarm & next(alarm) -> next(r1.act)"]}),
    ("if end of r1 is in a then r1 does act", {"sys_safety": ["r1 in a & !next(r1 in a) -> next(r1.act)"]}),
    ("if r1 is doing act then r1 does horn",
     {"sys_safety": ["next(r1.act) -> next(horn)"]}),
    ("if r1 has done act then r1 does not act", {"sys_safety": ["next(r1.act.done) -> !next(r1.act)"]}),
    ("if r1 and r2 are blocked then r1 does act", {"sys_safety": ["next(r1.r2.blocked) -> next(r1.act)"]}),
    ("if r2 and r1 were blocked then r1 does act", {"sys_safety": ["r1.r2.blocked -> next(r1.act)"]}),
    ("if r1 is in any g then r1 does act", {"sys_safety": ["next(r1 in a | r1 in b) -> next(r1.act)"]}),
    ("if r1 is moving to all g then r1 does act",
     {"sys_safety": ["next(r1 to a & r1 to b) -> next(r1.act)"]}),
    ("if any alarms then r1 does act", {"sys_safety": ["next(alarm) -> next(r1.act)"]}),
    ("ltl env safety: [](r1.s -> next(!r1.s) | r1.act)", {"env_safety": ["r1.s -> next(!r1.s) | r1.act"]}),
    ("ltl sys liveness: []<>(r1 in b) & []<>(r2 to a)", {"sys_liveness": ["r1 in b", "r2 to a"]}),
    ("ltl sys liveness: [](<>(r1 in b))", {"sys_liveness": ["r1 in b"]}),
    ("ltl env init: !alarm & true", {"env_init": ["!alarm"]}),
    ("ltl sys safety: [](r1.act.done <-> horn.done)", {"sys_safety": ["r1.act.done <-> horn.done"]}),
]


@pytest.mark.parametrize("sentence, expected", SENTENCES, ids=[s for s, _ in SENTENCES])
def test_sentence_meaning(tmp_path, sentence, expected):
    mission = lowered(tmp_path, sentence + "\n")
    assert from_sentence(mission, BODY_LINE) == expected
    assert validate(mission.spec) == []


def test_declared_variables(tmp_path):
    spec = lowered(tmp_path, "r1 patrols a\n").spec
    env = [(v.name, v.domain) for v in spec.inputs]
    sys = [(v.name, v.domain) for v in spec.outputs]
    assert env == [("r1.region", ("a", "b", "c")), ("r2.region", ("a", "b", "c")),
                   ("r1.s", None), ("r2.s", None), ("alarm", None),
                   ("r1.act.done", None), ("r2.act.done", None), ("horn.done", None),
                   ("r1.blocked", None), ("r2.blocked", None), ("r1.r2.blocked", None)]
    assert sys == [("r1.target", ("a", "b", "c")), ("r2.target", ("a", "b", "c")),
                   ("r1.act", None), ("r2.act", None), ("horn", None)]
    assert all(v.owner == ENV for v in spec.inputs) and all(v.owner == SYS for v in spec.outputs)


def test_initial_conditions(tmp_path):
    spec = lowered(tmp_path, "r1 patrols a\n").spec
    assert [to_user(f.expr) for f in spec.env_init] == [
        "r1 in a", "r2 in c", "!r1.act.done", "!r2.act.done", "!horn.done",
        "!r1.blocked", "!r2.blocked", "!r1.r2.blocked"]
    assert [to_user(f.expr) for f in spec.sys_init] == ["r1 to a", "r2 to c", "!r1.act", "!r2.act", "!horn"]


def test_robot_without_start_may_start_anywhere(tmp_path):
    header = HEADER.replace("robot r2 is a holonomic starting in c\n", "robot r2 is a holonomic\n")
    mission = load_mission(write(tmp_path, "r2 avoids c\n", header=header))
    assert "r2 in c" not in [to_user(f.expr) for f in mission.spec.env_init]
    assert [to_user(f.expr) for f in mission.spec.sys_init][1] == \
        "(r2 in a -> r2 to a) & (r2 in b -> r2 to b) & (r2 in c -> r2 to c)"
    assert "!(r2 in c)" in [to_user(f.expr) for f in mission.spec.env_init]


def test_starts_in_statement(tmp_path):
    header = HEADER.replace("robot r2 is a holonomic starting in c\n", "robot r2 is a holonomic\nr2 starts in b\n")
    mission = load_mission(write(tmp_path, "r2 patrols a\n", header=header))
    assert [r.start for r in mission.robots] == ["a", "b"]


def test_no_deadlock_resolution_declares_no_deadlock_inputs(tmp_path):
    spec = lowered(tmp_path, "r1 patrols a\n", deadlock_resolution=False).spec
    assert not [v for v in spec.variables if v.name.endswith(".blocked")]


def test_motion_metadata(tmp_path):
    motion = lowered(tmp_path, "r1 patrols a\n").spec.motion
    assert motion.regions == ("a", "b", "c")
    assert dict(motion.adjacency) == {"a": ("a", "b"), "b": ("a", "b", "c"), "c": ("b", "c")}
    assert [r.name for r in motion.robots] == ["r1", "r2"]
    assert [(a.activation, a.completion) for a in motion.actions] == [
        ("r1.act", "r1.act.done"), ("r2.act", "r2.act.done"), ("horn", "horn.done")]


def test_model_declaration(tmp_path):
    header = "model scout is a holonomic with radius 0.1, speed 2\n" + HEADER.replace(
        "robot r2 is a holonomic", "robot r2 is a scout")
    mission = load_mission(write(tmp_path, "r1 patrols a\n", header=header))
    scout = mission.robots[1].model
    assert (scout.name, scout.radius, scout.max_speed, scout.controller) == (
        "scout", 0.1, 2.0, "lqr_double_integrator")


# ------------------------------------------------------------------------------------ diagnostics

ERRORS = [
    ("unknown_region", "r1 patrols bb\n", "E0102"),
    ("unknown_robot", "r3 patrols a\n", "E0101"),
    ("unknown_sensor", "if r1 senses ss then r1 does act\n", "E0103"),
    ("per_robot_sensor_bare", "if s then r1 does act\n", "E0103"),
    ("unknown_action", "if alarm then r1 does actt\n", "E0104"),
    ("unknown_group", "r1 visits all gg infinitely often\n", "E0106"),
    ("group_as_region", "r1 goes to g and stays there\n", "E0108"),
    ("past_tense_in_liveness", "infinitely often r1 was in b\n", "E0203"),
    ("assumption_on_commands", "assume always r1 is moving to b\n", "E0601"),
    ("pairwise_with_itself", "if r1 and r1 are blocked then r1 does act\n", "E0603"),
    ("eventually_in_ltl", "ltl sys safety: [](<>(r1 in b))\n", "E0201"),
    ("safety_without_always", "ltl sys safety: r1 in b\n", "E0201"),
    ("nested_next", "ltl sys safety: [](next(next(alarm)))\n", "E0201"),
    ("env_init_with_output", "ltl env init: horn\n", "E0601"),
    ("ltl_unknown_name", "ltl env liveness: []<>(alrm)\n", "E0103"),
    ("ltl_robot_as_proposition", "ltl sys liveness: []<>(r1)\n", "E0204"),
    ("avoid_start", "r1 avoids a\n", "E0403"),
]


@pytest.mark.parametrize("case, body, code", ERRORS, ids=[c for c, _, _ in ERRORS])
def test_semantic_errors(tmp_path, golden, case, body, code):
    with pytest.raises(DiagnosticError) as info:
        lowered(tmp_path, body)
    diagnostics = info.value.diagnostics
    assert diagnostics[0].code == code
    assert diagnostics[0].primary is not None, "every error points at the input"
    text = "\n\n".join(d.render() for d in diagnostics).replace(str(tmp_path) + "/", "")
    golden.check(f"lower/{case}.err", text + "\n")


HEADER_ERRORS = [
    ("unknown_model", HEADER.replace("is a holonomic starting in a", "is a holonomik starting in a"), "E0105"),
    ("start_obstacle", HEADER.replace("starting in a", "starting in o"), "E0401"),
    ("start_outside", HEADER.replace("starting in a", "starting in zz"), "E0401"),
    ("duplicate_name", HEADER + "sensor a\n", "E0107"),
    ("two_starts", HEADER + "r1 starts in b\n", "E0402"),
    ("reserved_name", HEADER + "sensor done\n", "E0112"),
    ("mixed_group", HEADER + "group mix is a, alarm\n", "E0108"),
    ("bad_model_parameter", "model m is a holonomic with radius 0, wheels 3\n" + HEADER, "E0111"),
    ("no_robots", "mission t\nuse map \"line.rmap\"\nsensor alarm\n", "E0109"),
    ("blocked_without_dynamic_obstacles", HEADER.replace("dynamic obstacles\n", "")
     + "if r1 is blocked then r1 does act\n", "E0602"),
    ("missing_map", HEADER.replace('"line.rmap"', '"nothere.rmap"'), "E0501"),
    ("no_map", HEADER.replace('use map "line.rmap"\n', ""), "E0502"),
]


@pytest.mark.parametrize("case, header, code", HEADER_ERRORS, ids=[c for c, _, _ in HEADER_ERRORS])
def test_declaration_errors(tmp_path, golden, case, header, code):
    with pytest.raises(DiagnosticError) as info:
        load_mission(write(tmp_path, "", header=header))
    diagnostics = info.value.diagnostics
    assert diagnostics[0].code == code
    text = "\n\n".join(d.render() for d in diagnostics).replace(str(tmp_path) + "/", "")
    golden.check(f"lower/{case}.err", text + "\n")


def test_unreachable_goal_is_a_warning(tmp_path):
    (tmp_path / "line.rmap").write_text(MAP + "region island box (5, 5) (6, 6)\n")
    path = tmp_path / "t.rml"
    path.write_text(HEADER + "r1 patrols island\n")
    mission = load_mission(path)
    assert "W0405" in [d.code for d in mission.warnings]
