"""`rmc.runtime.tracking`: a drive that does what the tracker says moves as the model's closed loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rmc.runtime import models as md
from rmc.runtime.models import State
from rmc.runtime.tracking import Tracker


class IdealDrive:
    """A robot that carries out each `Drive` exactly for one period: a unicycle ramps its speed to the
    commanded one while turning at the commanded rate, a holonomic base ramps its velocity, a
    quadrotor's attitude loop follows the acceleration setpoint (its exact discretization)."""

    def __init__(self, model, z: State):
        self.model = model
        self.p = np.array(z.position, dtype=float)
        self.v = np.array(z.velocity, dtype=float)
        self.heading = float(z.heading)
        self.a = np.zeros(3) if z.acceleration is None else np.array(z.acceleration, dtype=float)

    @property
    def state(self) -> State:
        return State(tuple(self.p), tuple(self.v), self.heading, tuple(self.a) if self.p.size == 3 else None)

    def apply(self, d) -> None:
        dt = md.DT
        if d.speed is not None:
            sub = 4
            h, speed = dt / sub, float(np.linalg.norm(self.v))
            for k in range(sub):
                mid = speed + (d.speed - speed) * (k + 0.5) / sub
                th = self.heading + 0.5 * h * d.turn_rate
                self.p = self.p + h * mid * np.array([math.cos(th), math.sin(th)])
                self.heading += h * d.turn_rate
            self.v = d.speed * np.array([math.cos(self.heading), math.sin(self.heading)])
        elif self.p.size == 2:
            self.p = self.p + dt * (self.v + d.velocity) / 2
            self.v = d.velocity
        else:
            for k in range(3):
                _K, Ad, Bd = md._quad_gains("h" if k < 2 else "v")
                self.p[k], self.v[k], self.a[k] = np.array([self.p[k], self.v[k], self.a[k]]) @ Ad.T + d.acceleration[k] * Bd


def run(model, z: State, command, duration: float, **options) -> tuple[np.ndarray, list]:
    tracker = Tracker(model, **options)
    robot = IdealDrive(model, z)
    tracker.follow(command, z, 0.0)
    path, drives = [robot.p.copy()], []
    for k in range(int(round(duration / md.DT))):
        d = tracker.drive(robot.state, k * md.DT)
        robot.apply(d)
        path.append(robot.p.copy())
        drives.append(d)
    return np.array(path), drives


CASES = [
    ("holonomic", State((0.0, 0.0), (0.2, 0.1)), (0.6, -0.3)),
    ("differential_drive", State((0.0, 0.0), (0.3, 0.0), 0.0), (0.3, 0.25)),
    ("differential_drive", State((1.0, 2.0), (0.0, 0.0), 2.0), (0.0, 0.0)),
    ("humanoid", State((0.0, 0.0), (0.05, 0.0), 0.0), (0.06, 0.03)),
    ("humanoid", State((0.0, 0.0), (0.0, 0.08), math.pi / 2), (-0.05, 0.08)),
    ("quadrotor", State((0.0, 0.0, 1.0), (0.3, 0.0, 0.0), 0.0, (0.0, 0.0, 0.0)), (0.8, 0.2, -0.1)),
]


@pytest.mark.parametrize("name, z, u", CASES)
def test_an_ideal_drive_moves_as_the_models_closed_loop(name, z, u):
    model = md.model(name)
    path, drives = run(model, z, u, 3.0, timeout=10.0)
    expected = md.simulate(model, z, u, 3.0)
    assert np.abs(path - expected).max() < 1e-6          # the model integrates in its body frame: rounding
    reference = np.asarray(z.position) + np.asarray(u) * np.arange(len(path))[:, None] * md.DT
    assert np.linalg.norm(path - reference, axis=1).max() == pytest.approx(md.tracking_error(model, z, u, 3.0))
    if model.controller == "lqr_unicycle":
        turn = md.dynamics(model).turn_rate
        assert all(0.0 <= d.speed <= model.max_speed and abs(d.turn_rate) <= turn for d in drives)
    else:
        assert all(d.speed is None and d.turn_rate is None for d in drives)


def test_a_turn_on_the_spot_follows_the_model():
    model = md.model("differential_drive")
    z = State((1.0, 1.0), (0.0, 0.0), 0.0)
    command = type("Command", (), {"velocity": np.zeros(2), "heading": math.pi / 2})()
    path, drives = run(model, z, command, 1.0)
    expected_state, expected = md.advance(model, z, (0.0, 0.0), 1.0, heading=math.pi / 2)
    assert np.abs(path - expected).max() < 1e-9
    assert drives[0].turn_rate == md.dynamics(model).turn_rate and drives[0].speed == 0.0
    assert abs(drives[-1].turn_rate) < 1e-9


@pytest.mark.parametrize("name", ["holonomic", "differential_drive", "quadrotor"])
def test_a_stale_reference_brakes_to_rest(name):
    model = md.model(name)
    n = model.dimension
    z = State((0.0,) * n, (model.max_speed,) + (0.0,) * (n - 1), 0.0)
    path, drives = run(model, z, (model.max_speed,) + (0.0,) * (n - 1), 3.0, timeout=0.5)
    fresh = [d for k, d in enumerate(drives) if k * md.DT <= 0.5]
    stale = [d for k, d in enumerate(drives) if k * md.DT > 0.5 + 1e-9]
    assert not any(d.stale for d in fresh) and all(d.stale for d in stale)
    # nearly at rest after the stopping time v/a (a quadrotor: its horizontal limit a/√2, and its
    # attitude loop lags), and at rest in the end, never reversing
    limit = model.max_acceleration / (math.sqrt(2) if name == "quadrotor" else 1)
    stop = model.max_speed / limit + (0.5 if name == "quadrotor" else 0.05)
    assert float(np.linalg.norm(stale[int(round(stop / md.DT))].velocity)) < 0.05 * model.max_speed
    assert float(np.linalg.norm(stale[-1].velocity)) < 1e-3
    assert all(d.velocity[0] >= -1e-9 for d in stale)


def test_no_reference_yet_is_stale_and_bad_input_is_refused():
    tracker = Tracker(md.model("humanoid"))
    z = State((0.0, 0.0), (0.0, 0.0), 0.0)
    assert tracker.drive(z, 0.0).stale and tracker.drive(z, 0.0).speed == 0.0
    with pytest.raises(ValueError, match=r"reference velocity \[1.0, 2.0, 3.0\] is not 2 finite numbers"):
        tracker.follow((1.0, 2.0, 3.0), z, 0.0)
    with pytest.raises(ValueError, match="is not 2 finite numbers"):
        tracker.follow((math.nan, 0.0), z, 0.0)
    with pytest.raises(ValueError, match="timeout = 0 is not a positive number"):
        Tracker(md.model("humanoid"), timeout=0)
    with pytest.raises(TypeError, match="expected a State or a RobotObservation, not tuple"):
        tracker.drive((0.0, 0.0), 0.0)
