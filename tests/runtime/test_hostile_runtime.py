"""Hostile input to a compiled controller and to the simulator's command line: each bad value is a
ControllerError (or exit code 1) naming what is wrong, and one robot's bad data never stops another."""

from __future__ import annotations

import argparse
import math
import re
import subprocess
import sys
import warnings

import numpy as np
import pytest

from rmc.compiler.cli import main
from rmc.runtime import simulator
from rmc.runtime.agents import Agent
from rmc.runtime.controller import Controller, ControllerError, Observation, RobotObservation
from rmc.runtime.models import State
from rmc.runtime.planner import LocalPlanner
from conftest import compile_on_example1_map

# two robots with a sensor and an action each and a global sensor, on the map of example 1: a few
# hundred states, compiled in seconds
MISSION = """\
mission hostile
use map "example1.rmap"

robot blue is a holonomic starting in G1
robot green is a holonomic starting in G2
sensor garbage for blue and green
sensor alarm
action pickup for blue and green

blue patrols G1 and G2
green patrols G1 and G2
blue does pickup if and only if blue senses garbage
"""

GAP = (5.0, 0.5)     # inside the map's boundary, in none of its regions


@pytest.fixture(scope="module")
def package(tmp_path_factory):
    return compile_on_example1_map(tmp_path_factory, "hostile", MISSION)


def _robot(position, velocity=(0.0, 0.0), **kw) -> RobotObservation:
    return RobotObservation(tuple(position), tuple(velocity), **kw)


class Driver:
    """A controller started at its robots' anchors, stepped every 0.1 s with observations that
    change only where a test says so."""

    def __init__(self, package):
        self.ctl = Controller(package)
        self.positions = {r: tuple(float(x) for x in self.ctl.start_position(r)) for r in self.ctl.robots}
        self.t = 0.0
        self.last = self.ctl.step(self.observation())

    def observation(self, t=None, robots=None, **kw) -> Observation:
        seen = {r: _robot(p) for r, p in self.positions.items()}
        seen.update(robots or {})
        return Observation(self.t if t is None else t, seen, **kw)

    def step(self, **kw):
        self.t = round(self.t + 0.1, 6)
        self.last = self.ctl.step(self.observation(**kw))
        return self.last

    def until_green_moves(self):
        """Step until the strategy sends green to another region (the patrol begins)."""
        for _ in range(20):
            c = self.step()
            if c["green"].target != c["green"].region:
                return c
        raise AssertionError("the strategy never sent green anywhere")


@pytest.fixture
def drive(package):
    return Driver(package)


# ---------------------------------------------------------------------------- rejected observations

def _blue(**kw):
    return lambda d: d.observation(robots={"blue": _robot(d.positions["blue"], **kw)})


def _at(position, velocity=(0.0, 0.0)):
    return lambda d: d.observation(robots={"blue": _robot(position, velocity)})


def _with(**kw):
    return lambda d: d.observation(**kw)


def _obstacle(**kw):
    fields = {"position": (5.0, 3.0), "velocity": (0.1, 0.0), "radius": 0.25, "cooperative": False} | kw
    return lambda d: d.observation(obstacles=[Agent(**fields, name="walker")])


REJECTED = {
    # sensors and action completions are bools, nothing else
    "sensor string": (_blue(sensors={"garbage": "false"}),
                      "observation: robot blue: sensors['garbage'] = 'false' is not a bool"),
    "sensor nan": (_blue(sensors={"garbage": math.nan}), "robot blue: sensors['garbage'] = nan is not a bool"),
    "sensor none": (_blue(sensors={"garbage": None}), "robot blue: sensors['garbage'] = None is not a bool"),
    "sensor int": (_blue(sensors={"garbage": 1}), "robot blue: sensors['garbage'] = 1 is not a bool"),
    "sensor numpy float": (_blue(sensors={"garbage": np.float64(0.0)}),
                           "robot blue: sensors['garbage'] = 0.0 is not a bool"),
    "sensors not a mapping": (_blue(sensors=["garbage"]), "robot blue: sensors = ['garbage'] is not a mapping"),
    "unknown sensor": (_blue(sensors={"garbag": True}),
                       "robot blue: unknown sensor 'garbag' in sensors (did you mean 'garbage'? "
                       "sensors of blue: garbage)"),
    "done string": (_blue(done={"pickup": "yes"}), "robot blue: done['pickup'] = 'yes' is not a bool"),
    "unknown action": (_blue(done={"pickp": True}),
                       "robot blue: unknown action 'pickp' in done (did you mean 'pickup'? actions of blue: pickup)"),
    "global sensor value": (_with(sensors={"alarm": "on"}), "observation: sensors['alarm'] = 'on' is not a bool"),
    "unknown global sensor": (_with(sensors={"alarn": True}),
                              "observation: unknown global sensor 'alarn' in sensors (did you mean 'alarm'? "
                              "global sensors: alarm)"),
    # robots: all of the mission's, no other
    "unknown robot": (lambda d: d.observation(robots={"bleu": _robot(d.positions["blue"])}),
                      "observation: unknown robot 'bleu' (did you mean 'blue'? robots of this mission: blue, green)"),
    "missing robot": (lambda d: Observation(d.t, {"blue": _robot(d.positions["blue"])}),
                      "observation: no state for robot green"),
    "robot not a RobotObservation": (lambda d: d.observation(robots={"blue": {"position": (1, 1)}}),
                                     "observation: robot blue: expected a RobotObservation, not dict"),
    # positions, velocities, headings, accelerations: finite real numbers of the map's dimension
    "position string": (_at(("1.4", 1.9)), "observation: robot blue: position[0] = '1.4' is not a real number"),
    "position bool": (_at((True, 1.9)), "robot blue: position[0] = True is not a real number"),
    "position nan": (_at((math.nan, 1.9)), "robot blue: position[0] = nan is not finite"),
    "position inf": (_at((1.4, -math.inf)), "robot blue: position[1] = -inf is not finite"),
    "position numpy nan": (lambda d: d.observation(robots={"blue": RobotObservation(np.array([1.4, np.nan]),
                                                                                    np.zeros(2))}),
                           "robot blue: position[1] = nan is not finite"),
    "position 3D on a 2D map": (_at((1.4, 1.9, 0.0)),
                                "robot blue: position = (1.4, 1.9, 0.0) has 3 values; map `example1` is 2D"),
    "position a string": (lambda d: d.observation(robots={"blue": RobotObservation("1.4,1.9", (0, 0))}),
                          "robot blue: position = '1.4,1.9' is not a sequence of 2 numbers"),
    "position out of range": (_at((1e300, 1.9)), "robot blue: position[0] = 1e+300 is out of range (beyond ±1e6)"),
    "huge int": (_at((10 ** 400, 1.9)), re.compile(r"robot blue: position\[0\] = 1000+\.\.\. is not finite")),
    "velocity nan": (_at((1.4, 1.9), (0.0, math.nan)), "robot blue: velocity[1] = nan is not finite"),
    "velocity string": (_at((1.4, 1.9), ("0", 0.0)), "robot blue: velocity[0] = '0' is not a real number"),
    "heading nan": (_blue(heading=math.nan), "robot blue: heading = nan is not finite"),
    "heading string": (_blue(heading="north"), "robot blue: heading = 'north' is not a real number"),
    "acceleration wrong dimension": (_blue(acceleration=(0.0, 0.0, 0.0)),
                                     "robot blue: acceleration = (0.0, 0.0, 0.0) has 3 values"),
    # time: finite, never going back
    "time nan": (_with(t=math.nan), "observation: time = nan is not finite"),
    "time string": (_with(t="0.5"), "observation: time = '0.5' is not a real number"),
    "time going back": (lambda d: d.observation(t=d.t - 0.05),
                        re.compile(r"observation: time = \S+ is before the last observation's \S+: "
                                   "time must not go back")),
    # obstacles: Agents with finite values and a positive radius
    "obstacle nan position": (_obstacle(position=(math.nan, 3.0)),
                              "observation: obstacles[0] ('walker').position[0] = nan is not finite"),
    "obstacle inf velocity": (_obstacle(velocity=(math.inf, 0.0)),
                              "obstacles[0] ('walker').velocity[0] = inf is not finite"),
    "obstacle zero radius": (_obstacle(radius=0.0), "obstacles[0] ('walker').radius = 0.0 is not positive"),
    "obstacle negative radius": (_obstacle(radius=-0.3), "obstacles[0] ('walker').radius = -0.3 is not positive"),
    "obstacle nan radius": (_obstacle(radius=math.nan), "obstacles[0] ('walker').radius = nan is not finite"),
    "obstacle negative height": (_obstacle(height=-1.0), "obstacles[0] ('walker').height = -1.0 is negative"),
    "obstacle 3D on a 2D map": (_obstacle(position=(5.0, 3.0, 1.0)),
                                "obstacles[0] ('walker').position = (5.0, 3.0, 1.0) has 3 values"),
    "obstacle cooperative string": (_obstacle(cooperative="no"),
                                    "obstacles[0] ('walker').cooperative = 'no' is not a bool"),
    "obstacle not an Agent": (_with(obstacles=[(5.0, 3.0)]), "observation: obstacles[0] = (5.0, 3.0) is not an Agent"),
    "obstacles not a sequence": (_with(obstacles=Agent((5.0, 3.0), (0.0, 0.0), 0.25)),
                                 "observation: obstacles is a Agent, not a sequence of Agents"),
    "not an Observation": (lambda d: {"time": d.t}, "observation: expected an Observation, not dict"),
}


def _literal(message: str | re.Pattern) -> str | re.Pattern:
    """Plain messages are matched literally, compiled ones as patterns."""
    return message if isinstance(message, re.Pattern) else re.escape(message)


@pytest.mark.parametrize("case", sorted(REJECTED))
def test_a_bad_observation_is_rejected_naming_the_field(drive, case):
    build, message = REJECTED[case]
    before = (drive.ctl.state, drive.ctl.time, dict(drive.ctl.regions))
    with pytest.raises(ControllerError, match=_literal(message)):
        drive.ctl.step(build(drive))
    # nothing of the rejected observation was taken: the controller goes on as before
    assert (drive.ctl.state, drive.ctl.time, dict(drive.ctl.regions)) == before
    c = drive.step()
    assert c["blue"].status == "ok" and c["green"].status == "ok"


def test_bools_of_numpy_and_the_same_time_again_are_taken(drive):
    c = drive.step(robots={"blue": _robot(drive.positions["blue"], sensors={"garbage": np.True_},
                                          done={"pickup": np.False_})}, sensors={"alarm": np.bool_(False)})
    assert c["blue"].status == "ok"
    again = drive.ctl.step(drive.observation())           # time does not advance: allowed
    assert again.time == c.time


def test_a_robot_outside_every_region_at_the_start_cannot_start(package):
    ctl = Controller(package)
    green = tuple(ctl.start_position("green"))
    with pytest.raises(ControllerError, match=r"robot blue at \(5, 0.5\) is in no region of map `example1`"):
        ctl.step(Observation(0.0, {"blue": _robot(GAP), "green": _robot(green)}))


# ---------------------------------------------------------------------------- a robot leaving the map

def test_a_robot_outside_every_region_is_reported_once_and_stopped_while_the_other_goes_on(drive):
    c = drive.until_green_moves()
    state, targets = c.state, (c["blue"].target, c["green"].target)
    regions = (c["blue"].region, c["green"].region)
    out = drive.step(robots={"blue": _robot(GAP, (0.3, 0.0))})
    assert [v.text for v in out.violations] == ["blue is outside every region of map `example1` at (5, 0.5)"]
    assert not out.violations[0].answered
    assert np.array_equal(out["blue"].velocity, np.zeros(2))
    assert out["blue"].status == "braking" and "outside every region" in out["blue"].reason
    # the strategy holds its state, and blue's region is the last one it was seen in
    assert (out.state, out.stepped) == (state, False)
    assert (out["blue"].region, out["blue"].target, out["green"].target) == (regions[0],) + targets
    assert out["green"].status == "ok" and np.linalg.norm(out["green"].velocity) > 0.01
    for _ in range(5):                                     # still outside: reported once per excursion
        again = drive.step(robots={"blue": _robot(GAP)})
        assert again.violations == () and again.state == state and again["green"].status == "ok"
    assert out.deadlock is None
    back = drive.step()
    assert back.violations == () and back["blue"].status == "ok"
    assert drive.step(robots={"blue": _robot(GAP)}).violations[0].text.startswith("blue is outside")
    assert sum("outside every region" in v.text for v in drive.ctl.violations) == 2


# ---------------------------------------------------------------------------- one robot's bad data

@pytest.mark.parametrize("bad", ["position", "velocity", "obstacle"])
def test_nan_from_one_robot_or_obstacle_never_makes_the_other_brake(drive, bad):
    drive.until_green_moves()
    x, y = drive.positions["blue"]
    hostile = {"position": drive.observation(robots={"blue": _robot((math.nan, y))}),
               "velocity": drive.observation(robots={"blue": _robot((x, y), (math.nan, 0.0))}),
               "obstacle": drive.observation(obstacles=[Agent((math.nan, 3.0), (0.0, 0.0), 0.25,
                                                              cooperative=False)])}[bad]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(ControllerError, match="is not finite"):
            drive.ctl.step(hostile)
        for _ in range(3):
            c = drive.step()
            assert c["green"].status == "ok", c["green"].reason
            assert c["blue"].status == "ok", c["blue"].reason
    assert [str(w.message) for w in caught] == []


def test_far_obstacles_and_a_robot_far_outside_raise_no_numerical_warnings(drive):
    drive.until_green_moves()
    far = [Agent((1e6, 3.0), (0.0, 0.0), 0.25, cooperative=False), Agent((5.0, -1e6), (0.0, 1e6), 0.25)]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        c = drive.step(obstacles=far)
        assert c["green"].status == "ok" and c["blue"].status == "ok"
        c = drive.step(robots={"blue": _robot((-1e6, 1e6))})
        assert c["green"].status == "ok" and c["blue"].status == "braking"
    assert [str(w.message) for w in caught] == []


def test_the_planner_refuses_non_finite_input_rather_than_braking():
    planner = LocalPlanner("holonomic")
    state = State((0.0, 0.0), (0.0, 0.0))
    with pytest.raises(ValueError, match="non-finite agent `walker`"):
        planner.step(state, (1.0, 0.0), [Agent((math.nan, 1.0), (0.0, 0.0), 0.3, name="walker")])
    with pytest.raises(ValueError, match="non-finite planner input"):
        planner.step(State((0.0, 0.0), (math.inf, 0.0)), (1.0, 0.0))
    assert planner.step(state, (1.0, 0.0), [Agent((3.0, 1.0), (0.0, 0.0), 0.3, name="walker")]).status == "ok"


# ---------------------------------------------------------------------------- the simulator's options

BAD_OPTIONS = [
    (["--duration", "nan"], "argument --duration: expected a positive number of seconds"),
    (["--duration", "inf"], "argument --duration: expected a positive number of seconds"),
    (["--duration", "-5"], "argument --duration: expected a positive number of seconds"),
    (["--duration", "0"], "argument --duration: expected a positive number of seconds"),
    (["--duration", "1e12"], "at most 86,400, not `1e12`"),
    (["--seed", "-1"], "argument --seed: expected a whole number of at least 0, not `-1`"),
    (["--seed", "1.5"], "argument --seed: expected a whole number of at least 0, not `1.5`"),
    (["--obstacles", "-1"], "argument --obstacles: expected a whole number from 0 to 100, not `-1`"),
    (["--obstacles", "1000000"], "argument --obstacles: expected a whole number from 0 to 100, not `1000000`"),
    (["--kind", "ghost"], "argument --kind: invalid choice: 'ghost'"),
    (["--duration", "0.5", "--plot", "run.jpg"], "--plot: cannot write `run.jpg`: write .png or .svg"),
    (["--duration", "0.5", "--animate", "run.avi"], "--animate: cannot write `run.avi`: write .gif or .mp4"),
    (["--duration", "0.5", "--plot", "{tmp}/no/such/folder/run.png"], "no folder"),
    (["--duration", "0.5", "--plot", "{tmp}"], "write .png or .svg"),
]


@pytest.mark.parametrize("options, message", BAD_OPTIONS, ids=lambda x: " ".join(x) if isinstance(x, list) else "")
def test_rmc_simulate_refuses_bad_options(package, tmp_path, capsys, options, message):
    options = [o.replace("{tmp}", str(tmp_path)) for o in options]
    assert main(["simulate", str(package), *options]) == 1
    err = capsys.readouterr().err
    assert message in err, err
    assert "Traceback" not in err


@pytest.mark.parametrize("options, message", BAD_OPTIONS[:2] + BAD_OPTIONS[5:6] + BAD_OPTIONS[8:9] + BAD_OPTIONS[12:13],
                         ids=lambda x: " ".join(x) if isinstance(x, list) else "")
def test_the_package_simulate_refuses_bad_options_in_process(package, tmp_path, capsys, options, message):
    options = [o.replace("{tmp}", str(tmp_path)) for o in options]
    assert simulator.main(["simulate", *options], package=package, prog="python -m hostile_controller") == 1
    err = capsys.readouterr().err
    assert message in err and err.startswith("error: "), err


def test_python_m_package_simulate_exits_1_on_a_bad_option(package, tmp_path):
    for options, message in [(["--duration", "nan"], "argument --duration: expected a positive number"),
                             (["--duration", "0.5", "--plot", str(tmp_path / "missing" / "run.png")], "no folder")]:
        done = subprocess.run([sys.executable, "-m", "hostile_controller", "simulate", *options], cwd=package,
                              capture_output=True, text=True, timeout=300)
        assert done.returncode == 1, done.stderr
        assert message in done.stderr and "Traceback" not in done.stderr, done.stderr


def test_simulate_refuses_bad_settings(package):
    for kw, message in [({"duration": math.nan}, "duration = nan: expected a positive number"),
                        ({"seed": -1}, "seed = -1: expected a whole number of at least 0"),
                        ({"obstacles": 101}, "obstacles = 101: expected a whole number from 0 to 100"),
                        ({"obstacles": True}, "obstacles = True"),
                        ({"kind": "ghost"}, "unknown obstacle kind `ghost`")]:
        with pytest.raises(ControllerError, match=_literal(message)):
            simulator.simulate(package, **kw)


def test_a_huge_seed_runs(package):
    r = simulator.simulate(package, seed=2 ** 64 + 1, duration=0.3, obstacles=1)
    assert r.metrics["seed"] == 2 ** 64 + 1 and r.metrics["collisions"] == 0


def test_run_checks_a_namespace_it_did_not_parse(package):
    args = argparse.Namespace(seed=0, obstacles=0, kind="constant", duration=float("nan"), json=True, plot=None,
                              animate=None)
    with pytest.raises(ControllerError, match="--duration takes a positive number of seconds"):
        simulator.run(package, args)
    with pytest.raises(ControllerError, match="--kind takes one of"):
        simulator.run(package, argparse.Namespace(**{**vars(args), "duration": 1.0, "kind": "ghost"}))
