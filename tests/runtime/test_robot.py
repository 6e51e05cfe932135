"""The robot-side API of a package (docs/controller.md, "Running on a robot"): its public names, its
`repr`, the checks of observations, late steps, the action protocol, and the documented control loop
run against a simulated robot."""

from __future__ import annotations

import importlib
import math
import re
import sys

import numpy as np
import pytest

import rmc.runtime
from rmc.runtime import controller as rc, models as md
from conftest import REPO, compile_on_example1_map

# a unicycle and a humanoid, one sensor and one action, on the map of example 1 (seconds to compile)
MISSION = """\
mission robot_api
use map "example1.rmap"

robot bot1 is a differential_drive starting in G1
robot bot2 is a humanoid starting in G2
sensor garbage for bot1
action pickup for bot1
dynamic obstacles

bot1 patrols G1 and G2
bot2 patrols G2 and north_east
bot1 does pickup if and only if bot1 senses garbage
"""

NAMES = ("Agent", "Commands", "Controller", "ControllerError", "Drive", "Observation", "Obstacle", "RobotCommand",
         "RobotObservation", "State", "Tracker")


@pytest.fixture(scope="module")
def c(tmp_path_factory):
    """The compiled package, imported (it runs on its own copy of the runtime)."""
    project = compile_on_example1_map(tmp_path_factory, "robot_api", MISSION)
    sys.path.insert(0, str(project))
    try:
        yield importlib.import_module("robot_api_controller")
    finally:
        sys.path.remove(str(project))
        for name in [m for m in sys.modules if m.split(".")[0] == "robot_api_controller"]:
            del sys.modules[name]


def observation(c, ctl, t, positions=None, **robots):
    positions = positions or {r: tuple(ctl.start_position(r)) for r in ctl.robots}
    seen = {r: robots.get(r) or c.RobotObservation(positions[r], (0.0, 0.0)) for r in ctl.robots}
    return c.Observation(t, seen)


def test_public_names(c):
    for name in NAMES:
        assert getattr(rmc.runtime, name).__module__.startswith("rmc.runtime."), name
        ours = getattr(c, name) if name != "Controller" else c.Controller.__mro__[1]    # the package's binds its data
        assert ours.__module__.startswith("robot_api_controller._rmc.runtime."), name
        assert ours.__qualname__ == getattr(rmc.runtime, name).__qualname__
        assert name in c.__all__
    assert sorted(rmc.runtime.__all__) == sorted(NAMES + ("Package",))
    with pytest.raises(AttributeError, match="has no attribute 'Nope'"):
        rmc.runtime.Nope
    # an obstacle does not cooperate unless told: the robots then take the whole avoidance
    assert c.Obstacle((5.0, 3.0), (0.1, 0.0), radius=0.3).cooperative is False
    assert isinstance(c.Obstacle((5.0, 3.0), (0.1, 0.0), 0.3), c.Agent)


def test_repr_names_the_robots_regions_and_state(c):
    ctl = c.Controller(seed=0)
    text = repr(ctl)
    assert text.splitlines() == [
        "<Controller of mission 'robot_api': map 'example1' (2D), regions G1, G2, passage, north_west, north_east",
        "  robot bot1 (differential_drive, radius 0.25 m, top speed 0.8 m/s): starts in G1",
        "  robot bot2 (humanoid, radius 0.2 m, top speed 0.1 m/s): starts in G2",
        f"  strategy: {len(ctl.automaton):,} states, not started (step it with an Observation)>"]
    garbage = c.RobotObservation(tuple(ctl.start_position("bot1")), (0.0, 0.0), sensors={"garbage": True})
    for k in range(3):
        ctl.step(observation(c, ctl, 0.1 * k, bot1=garbage))
    lines = str(ctl).splitlines()
    assert re.fullmatch(r"  robot bot1 \(differential_drive, radius 0.25 m, top speed 0.8 m/s\): in G1, sent to "
                        r"\w+, active: pickup", lines[1]), lines[1]
    assert re.fullmatch(r"  robot bot2 \(humanoid, .*\): in G2, sent to \w+", lines[2]), lines[2]
    assert re.fullmatch(r"  strategy: state \d+ of [\d,]+, pursuing goal \d of \d; last observation at t = 0.2 s>",
                        lines[3]), lines[3]


def test_unknown_names_are_refused_naming_the_close_matches(c):
    ctl = c.Controller(seed=0)
    p = {r: tuple(ctl.start_position(r)) for r in ctl.robots}
    cases = [
        ({"bot": c.RobotObservation(p["bot1"], (0.0, 0.0)), "bot2": c.RobotObservation(p["bot2"], (0.0, 0.0))},
         "observation: unknown robot 'bot' (did you mean 'bot1' or 'bot2'? robots of this mission: bot1, bot2)"),
        ({"bot1": c.RobotObservation(p["bot1"], (0.0, 0.0), sensors={"garbgae": True}),
          "bot2": c.RobotObservation(p["bot2"], (0.0, 0.0))},
         "observation: robot bot1: unknown sensor 'garbgae' in sensors (did you mean 'garbage'? sensors of bot1: "
         "garbage)"),
        ({"bot1": c.RobotObservation(p["bot1"], (0.0, 0.0)),
          "bot2": c.RobotObservation(p["bot2"], (0.0, 0.0), done={"pickup": True})},
         "observation: robot bot2: unknown action 'pickup' in done (there are no actions of bot2)"),
    ]
    for robots, message in cases:
        with pytest.raises(c.ControllerError) as caught:
            ctl.step(c.Observation(0.0, robots))
        assert str(caught.value) == message
    assert ctl.state is None and ctl.time is None
    with pytest.raises(c.ControllerError, match=re.escape("unknown robot 'bot3' (did you mean 'bot1' or 'bot2'?")):
        ctl.tracker("bot3")


def test_observations_from_another_copy_of_the_runtime_are_taken(c, tmp_path):
    ctl = c.Controller(seed=0)
    p = {r: tuple(ctl.start_position(r)) for r in ctl.robots}
    theirs = rmc.runtime.Observation(0.0, {r: rmc.runtime.RobotObservation(p[r], (0.0, 0.0)) for r in ctl.robots},
                                     [rmc.runtime.Obstacle((5.0, 3.0), (0.1, 0.0), 0.3, name="walker"),
                                      rmc.runtime.Agent((5.0, 4.0), (0.0, 0.0), 0.3)])
    own = ctl._checked(theirs)
    assert type(own) is c.Observation
    assert all(type(o) is c.RobotObservation for o in own.robots.values())
    assert [type(o) for o in own.obstacles] == [c.Obstacle, c.Agent]
    assert own.obstacles[0].cooperative is False and own.obstacles[0].name == "walker"
    assert set(ctl.step(theirs).robots) == {"bot1", "bot2"}
    # and the other way round: rmc's controller takes the package's classes
    theirs = rc.Controller(c.DATA)
    assert set(theirs.step(observation(c, theirs, 0.0)).robots) == {"bot1", "bot2"}
    # what is not such a copy is still refused
    with pytest.raises(c.ControllerError, match="observation: robot bot1: expected a RobotObservation, not dict"):
        ctl.step(c.Observation(0.1, {"bot1": {"position": p["bot1"]}, "bot2": own.robots["bot2"]}))


def test_late_steps_are_marked(c):
    ctl = c.Controller(seed=0)
    late = [ctl.step(observation(c, ctl, t)).late for t in (0.0, 0.1, 0.2, 0.2, 0.5, 0.6, 0.75)]
    assert late == [False, False, False, False, True, False, False]
    assert ctl.late_steps == 1


def test_the_action_protocol(c):
    ctl = c.Controller(seed=0)
    p = tuple(ctl.start_position("bot1"))

    def step(t, garbage, done):
        bot1 = c.RobotObservation(p, (0.0, 0.0), sensors={"garbage": garbage}, done={"pickup": done})
        return ctl.step(observation(c, ctl, t, bot1=bot1))

    assert step(0.0, False, False)["bot1"].actions == ()
    # a completion reported while the action is inactive breaks the mission's assumption
    commands = step(0.1, False, True)
    assert [v.text for v in commands.violations] == ["bot1.pickup is not done unless activated (Def. 2)"]
    step(0.2, False, False)
    # reported as the protocol says: done only once the action is active
    assert step(0.3, True, False)["bot1"].actions == ("pickup",)
    assert step(0.4, True, True).violations == ()
    assert step(0.5, False, True)["bot1"].actions == ()
    assert step(0.6, False, False).violations == ()
    assert [v.text for v in ctl.violations] == ["bot1.pickup is not done unless activated (Def. 2)"]


# ------------------------------------------------------------------------------ the documented loop

class SimulatedRobots:
    """The `robot` interface of the control loop in docs/controller.md, over an ideal drive per robot
    (`tests/runtime/test_tracking.IdealDrive`): garbage is seen by bot1 from 2 s to 12 s, an action completes 1 s
    after it is started."""

    def __init__(self, c):
        from test_tracking import IdealDrive

        probe = c.Controller(seed=0)
        self.c = c
        self.workspace = probe.workspace
        self.robots = {r.name: IdealDrive(r.model, md.State(tuple(probe.start_position(r.name)), (0.0, 0.0), 0.0))
                       for r in c.package.robots}
        self.drives = {name: None for name in self.robots}
        self.started = {name: {} for name in self.robots}
        self.t = 0.0
        self.visited: dict[str, set] = {name: set() for name in self.robots}
        self.done_seen = []
        self.stopped = 0

    def clock(self) -> float:
        return self.t

    def observe(self, name):
        z = self.robots[name].state
        done = {a: self.t - since >= 1.0 - 1e-9 for a, since in self.started[name].items()}
        if any(done.values()):
            self.done_seen.append((round(self.t, 2), name))
        sensors = {"garbage": 2.0 <= self.t < 12.0} if name == "bot1" else {}
        return self.c.RobotObservation(z.position, z.velocity, z.heading, sensors=sensors, done=done)

    def obstacles(self):
        # a person standing in the corner of north_west, out of everyone's way
        return [self.c.Obstacle((1.0, 6.0), (0.0, 0.0), radius=0.35)]

    def act(self, name, actions):
        self.started[name] = {a: self.started[name].get(a, self.t) for a in actions}

    def drive(self, name, drive):
        self.drives[name] = drive

    def stop(self):
        self.stopped += 1

    def sleep(self, seconds: float):
        assert seconds == pytest.approx(md.DT)
        for name, robot in self.robots.items():
            robot.apply(self.drives[name])
            region = self.workspace.locate(tuple(robot.p))
            self.visited[name].add(region)
        self.t = round(self.t + seconds, 9)


def documented_loop() -> str:
    text = (REPO / "docs" / "controller.md").read_text(encoding="utf-8")
    section = text[text.index("### A control loop"):]
    start = section.index("```python\n") + len("```python\n")
    return section[start:section.index("```\n", start)]


def test_the_documented_control_loop_runs(c, capsys):
    code = documented_loop()
    assert len(code.strip().splitlines()) <= 32
    namespace: dict = {}
    exec(compile(code.replace("garbage_collection_controller", "robot_api_controller"), "controller.md", "exec"),
         namespace)
    robot = SimulatedRobots(c)
    ctl = namespace["control_loop"](robot, 40.0)
    assert robot.t == pytest.approx(40.0) and robot.stopped == 1
    assert ctl.violations == [] and ctl.late_steps == 0 and capsys.readouterr().out == ""
    assert None not in robot.visited["bot1"] | robot.visited["bot2"]       # never outside the regions
    assert {"G1", "passage", "G2"} <= robot.visited["bot1"]
    # the humanoid walks (at 0.1 m/s it is still on its way, turned back once by a sensed deadlock)
    assert np.linalg.norm(robot.robots["bot2"].p - ctl.start_position("bot2")) > 0.3
    # the pickup ran while garbage was seen, and its completion was reported after it started
    assert robot.done_seen and 3.0 <= robot.done_seen[0][0] < 13.0
    assert all(name == "bot1" for _t, name in robot.done_seen)


def test_the_documented_loop_stops_the_robots_on_a_bad_reading(c):
    namespace: dict = {}
    exec(compile(documented_loop().replace("garbage_collection_controller", "robot_api_controller"), "controller.md",
                 "exec"), namespace)
    robot = SimulatedRobots(c)
    good = robot.observe
    robot.observe = lambda name: (c.RobotObservation((math.nan, 0.0), (0.0, 0.0)) if robot.t > 1.0 - 1e-9
                                  else good(name))
    with pytest.raises(c.ControllerError, match=r"robot bot1: position\[0\] = nan is not finite"):
        namespace["control_loop"](robot, 5.0)
    assert robot.stopped == 1
    assert np.isfinite(robot.robots["bot1"].p).all()


def _walked_while_holding(c, robot: str, settle: float = 0.0) -> tuple[int, float]:
    """Simulate the package for 120 s: the stays of `robot` in which it came within `HOLD_IN` of its
    region's anchor, and how far it moved in them from `settle` seconds after that on."""
    from pathlib import Path

    from rmc.runtime.controller import HOLD_IN, Controller
    from rmc.runtime.simulator import simulate

    r = simulate(Path(c.__file__).parent, seed=0, duration=120.0, obstacles=0)
    anchors = Controller(r.package).waypoints.anchors
    p, regions, targets = r.robots[robot], r.regions[robot], r.targets[robot]
    walked, held = 0.0, 0
    k = 0
    while k < len(p):
        j = k
        while j < len(p) and regions[j] == targets[j] == regions[k]:
            j += 1
        close = [i for i in range(k, j) if np.linalg.norm(p[i] - anchors[regions[k]]) < HOLD_IN]
        if close:
            held += 1
            since = int(np.searchsorted(r.times, r.times[close[0]] + settle))
            walked += float(np.linalg.norm(np.diff(p[since:j], axis=0), axis=1).sum()) if since < j else 0.0
        k = max(j, k + 1)
    return held, walked


def test_a_staying_differential_drive_stops_instead_of_creeping_on(c):
    """bot1, a differential drive told to hold a point, slowed to about 0.08 m/s and kept that speed
    for as long as it stayed: its motion set above rest holds no slower reference. It now brakes to a
    stop along its heading, a reference the tracking table bounds within ε. Counted from 3 s after it
    came close (braking from its top speed takes less)."""
    held, walked = _walked_while_holding(c, "bot1", settle=3.0)
    assert held >= 1 and walked < 0.1, (held, walked)


def test_a_staying_humanoid_holds_a_point_instead_of_circling_its_anchor(c):
    """bot2, a humanoid told to stay in the north east, used to circle its anchor (0.1 m/s, about
    0.15 m round it) for as long as it stayed: 2.2 m walked over the stays of 120 s after reaching
    it. Within `HOLD_IN` of the anchor it now holds where it is."""
    held, walked = _walked_while_holding(c, "bot2")
    assert held >= 1 and walked < 0.5, (held, walked)
