"""What a simulation run is told: `SimulationSettings`, the obstacle kinds, and the bounds and checks
of the options a user gives (`EXPECTED`, `valid`, `check`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..controller import ControllerError

KINDS = ("cooperative", "constant", "blocker")
MAX_OBSTACLES = 100      # beyond it a small map holds more obstacles than room, and steps take seconds
MAX_DURATION = 86_400.0  # s: one simulated day (about 860,000 steps)


@dataclass(frozen=True)
class SimulationSettings:
    duration: float = 120.0        # simulated seconds
    obstacles: int = 0             # dynamic obstacles
    kind: str = "cooperative"      # of the obstacles: one of KINDS
    obstacle_speed: float = 0.6    # fraction of the slowest robot's top speed
    obstacle_radius: float = 0.25  # m (3D: the obstacle is the size of the first robot)
    action_time: float = 1.0       # s from activation to completion
    sensor_on: float = 10.0        # mean s a sensor stays on
    sensor_off: float = 60.0       # mean s a sensor stays off
    resolve_window: float = 60.0   # s within which a deadlock must be left to count as resolved
    blocker_hold: float = 40.0     # s a blocker stands in the passage
    sensing_margin: float = 0.1    # m added to an obstacle's radius when it is reported to the controller
    random_start: bool = True      # start robots at random points of their start regions (else anchors)



EXPECTED = {"seed": "a whole number of at least 0",
            "obstacles": f"a whole number from 0 to {MAX_OBSTACLES}",
            "duration": f"a positive number of seconds, at most {MAX_DURATION:,.0f}"}


def valid(name: str, value: Any) -> bool:
    """Whether `value` is one the simulator takes for the option `name` (see `EXPECTED`)."""
    whole = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if name == "seed":
        return whole and value >= 0
    if name == "obstacles":
        return whole and 0 <= value <= MAX_OBSTACLES
    real = whole or isinstance(value, (float, np.floating))
    return real and 0 < value <= MAX_DURATION          # false for nan



def check(seed: Any, settings: SimulationSettings) -> None:
    """Raise ControllerError for a seed or settings the simulator cannot run with."""
    for name, value in (("seed", seed), ("obstacles", settings.obstacles), ("duration", settings.duration)):
        if not valid(name, value):
            raise ControllerError(f"{name} = {value!r}: expected {EXPECTED[name]}")
    if settings.kind not in KINDS:
        raise ControllerError(f"unknown obstacle kind `{settings.kind}` (one of {', '.join(KINDS)})")
