"""From a reference velocity to what a robot's drive takes (docs/controller.md, "Running on a robot").

The planner's guarantee (Sect. 5) is for a robot that follows each reference p₀ + u·t, from the point
p₀ where it was when the reference came, with its model's low-level controller (`models`: the closed
loop f of Eq. (1), whose tracking error γ the motion sets bound by ε). `Tracker` is that controller,
to run on the robot every `models.DT` (0.02 s) from the robot's measured state:

    tracker = Tracker(model)                            # once per robot
    tracker.follow(commands[name], state, time)         # at every controller step (every 0.1 s)
    drive = tracker.drive(state, time)                  # every 0.02 s: send drive.speed, drive.turn_rate

`Drive` holds, in the map's frame and SI units: for unicycles (`lqr_unicycle`: differential drive,
humanoid) the forward `speed` v (m/s, ≥ 0) and `turn_rate` ω (rad/s, counter-clockwise) to hold for
the next period; for every model the `velocity` to have at the end of it and the `acceleration` that
leads there (for a quadrotor, the acceleration setpoint of its attitude loop). A reference older than
`timeout` (the controller stopped answering) is not followed: the robot brakes at its limit.

>>> from rmc.runtime.models import State, model
>>> t = Tracker(model("humanoid"))
>>> t.follow((0.1, 0.0), State((1.0, 1.0), (0.1, 0.0), 0.0), time=0.0)     # east at 0.1 m/s
>>> d = t.drive(State((1.0, 0.9), (0.1, 0.0), 0.0), time=0.0)                 # 10 cm right of the path
>>> round(d.speed, 3), d.turn_rate > 0                                        # full speed, turning left
(0.1, True)
>>> t.drive(State((1.0, 1.0), (0.1, 0.0), 0.0), time=1.0).stale                # no new reference for 1 s
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import models as md
from .models import RobotModel, State

TIMEOUT = 0.5    # s: beyond it a reference is stale; braking then ends well within the planner's horizon τ


@dataclass(frozen=True, eq=False)
class Drive:
    """One period's command for the robot (see the module docstring); `stale`: braking because the
    reference is older than the tracker's timeout (or there is none yet)."""

    velocity: np.ndarray
    acceleration: np.ndarray
    speed: float | None = None
    turn_rate: float | None = None
    stale: bool = False


class Tracker:
    """The low-level controller of `model` (its `models.CONTROLLERS` entry, limits and turn rate)."""

    period = md.DT      # s between two `drive` calls: the controller's sampling period in the model

    def __init__(self, model: RobotModel, *, timeout: float = TIMEOUT):
        if not timeout > 0:
            raise ValueError(f"timeout = {timeout!r} is not a positive number of seconds")
        self.model = model
        self.dynamics = md.dynamics(model)
        self.timeout = float(timeout)
        self._u: np.ndarray | None = None
        self._p0 = np.zeros(model.dimension)
        self._t0 = 0.0
        self._heading0 = 0.0
        self._turn_to: float | None = None

    def follow(self, command: Any, state: Any, time: float) -> None:
        """Take a new reference at `time` (s): a controller's `RobotCommand` (its `velocity`, and the
        `heading` to turn to on the spot when it has one) or a velocity alone, from the robot's `state`
        now (a `models.State` or a `RobotObservation`)."""
        z = _state(state)
        velocity = getattr(command, "velocity", command)
        u = np.asarray(velocity, dtype=float).reshape(-1)
        if u.shape != (self.model.dimension,) or not np.isfinite(u).all():
            raise ValueError(f"reference velocity {u.tolist()} is not {self.model.dimension} finite numbers")
        self._u = u
        self._p0 = np.asarray(z.position, dtype=float).copy()
        self._t0 = float(time)
        self._heading0 = float(z.heading)
        self._turn_to = getattr(command, "heading", None)

    def drive(self, state: Any, time: float) -> Drive:
        """The command for the period that starts at `time` (s), from the robot's measured `state`."""
        z = _state(state)
        p = np.asarray(z.position, dtype=float)
        v = np.asarray(z.velocity, dtype=float)
        t = float(time) - self._t0
        stale = self._u is None or t > self.timeout
        d, dt = self.dynamics, md.DT
        if d.controller == "lqr_unicycle":
            return self._unicycle(z, p, v, t, stale)
        if stale and d.controller == "lqr_double_integrator":
            a = _brake(v, d.max_acceleration, dt)
        elif d.controller == "lqr_double_integrator":
            kp, kv = md._di_gains(**md.CONTROLLERS["lqr_double_integrator"])
            a = -kp * (p - self._p0 - self._u * t) - kv * (v - self._u)
            norm = float(np.linalg.norm(a))
            if norm > d.max_acceleration:
                a *= d.max_acceleration / norm
        else:
            a0 = np.zeros(3) if z.acceleration is None else np.asarray(z.acceleration, dtype=float)
            e, de = p - self._p0 - self._u * t, v - self._u
            a = np.empty(3)
            for k in range(3):
                axis = "h" if k < 2 else "v"
                limit = d.max_acceleration / math.sqrt(2) if axis == "h" else d.max_acceleration
                if stale:
                    # toward rest through the attitude lag τ (ȧ = (c − a)/τ): c = −v/τ − a places both
                    # poles at −2/τ, critically damped (a plain deceleration would overshoot)
                    lag = md.CONTROLLERS["quadrotor_position"]["tau_h" if axis == "h" else "tau_v"]
                    command = -float(v[k]) / lag - float(a0[k])
                else:
                    command = -float(md._quad_gains(axis)[0] @ np.array([e[k], de[k], a0[k]]))
                a[k] = min(limit, max(-limit, command))
        return Drive(v + a * dt, a, stale=stale)

    def _unicycle(self, z: State, p: np.ndarray, v: np.ndarray, t: float, stale: bool) -> Drive:
        d, dt = self.dynamics, md.DT
        th = float(z.heading)
        speed = float(np.linalg.norm(v))
        if stale or self._turn_to is not None:
            # braking at the limit; a turn on the spot (`models.turn_in_place`) when the planner asked for one
            a = -min(d.max_acceleration, speed / dt)
            w = 0.0 if stale else max(-d.turn_rate, min(d.turn_rate, math.remainder(self._turn_to - th, 2 * math.pi) / dt))
        else:
            c = md.CONTROLLERS["lqr_unicycle"]
            k1, k2 = md._di_gains(c["q_p"], c["q_v"], c["r"])
            ky = math.sqrt(c["q_y"] / c["r"])
            u = self._u
            s = float(np.linalg.norm(u))
            # a reference at rest keeps the heading the robot had when it came (the model's body frame)
            thr = math.atan2(u[1], u[0]) if s > 1e-9 else self._heading0
            kth = math.sqrt(c["q_th"] / c["r"] + 2 * s * ky)
            ex, ey = (float(x) for x in p - self._p0 - u * t)
            e_par = math.cos(thr) * ex + math.sin(thr) * ey
            e_perp = -math.sin(thr) * ex + math.cos(thr) * ey
            e_th = math.remainder(th - thr, 2 * math.pi)
            a = min(d.max_acceleration, max(-d.max_acceleration, -k1 * e_par - k2 * (speed * math.cos(e_th) - s)))
            w = min(d.turn_rate, max(-d.turn_rate, -ky * e_perp - kth * e_th))
        new_speed = min(d.max_speed, max(0.0, speed + a * dt))
        heading = th + w * dt
        velocity = new_speed * np.array([math.cos(heading), math.sin(heading)])
        return Drive(velocity, (velocity - v) / dt, new_speed, w, stale)


def _state(state: Any) -> State:
    """A `models.State` from one, or from anything with a `state` property (a `RobotObservation`)."""
    z = getattr(state, "state", state)
    if not isinstance(z, State) and type(z).__name__ != "State":
        raise TypeError(f"expected a State or a RobotObservation, not {type(state).__name__}")
    return z


def _brake(v: np.ndarray, max_acceleration: float, dt: float) -> np.ndarray:
    """The acceleration that slows `v` toward rest at the limit, without reversing it within `dt`."""
    speed = float(np.linalg.norm(v))
    if speed < 1e-12:
        return np.zeros_like(v)
    return -v / speed * min(max_acceleration, speed / dt)
