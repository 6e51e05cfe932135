"""The online half of rmc: geometry, executor and local planner. Never imports rmc.compiler.

The names a robot's program needs are here (docs/controller.md, "Running on a robot"):

>>> from rmc.runtime import Observation, RobotObservation, Obstacle, Tracker
>>> Obstacle((5.0, 3.0), (0.2, 0.0), radius=0.25).cooperative
False
"""

import importlib

# Loaded on first use: the compiler imports runtime modules (geometry for maps) without the planner.
_EXPORTS = {
    "Agent": "agents",
    "Commands": "controller",
    "Controller": "controller",
    "ControllerError": "controller",
    "Observation": "controller",
    "Obstacle": "controller",
    "Package": "controller",
    "RobotCommand": "controller",
    "RobotObservation": "controller",
    "State": "models",
    "Drive": "tracking",
    "Tracker": "tracking",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
