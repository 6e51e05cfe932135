"""The standard library of rmc: robot models as data (`models.json`).

A robot model gives the size of the robot's enclosing cylinder (radius, height, metres), its speed and
acceleration limits (m/s, m/s²), the workspace dimension it moves in, and the kind of low-level
controller that tracks a constant-velocity reference (Sect. 2.3 of the paper).

>>> m = model("humanoid")
>>> (m.radius, m.dimension, m.controller)
(0.2, 2, 'lqr_unicycle')
"""

from __future__ import annotations

import json
from dataclasses import dataclass, fields, replace
from functools import lru_cache
from importlib import resources

CONTROLLERS = ("lqr_unicycle", "lqr_double_integrator", "quadrotor_position")


@dataclass(frozen=True, slots=True)
class RobotModel:
    name: str
    description: str
    dimension: int
    radius: float
    height: float
    max_speed: float
    max_acceleration: float
    controller: str
    base: str = ""          # the standard model this one adjusts (`adjusted`); "" for a standard model

    def __post_init__(self) -> None:
        assert self.dimension in (2, 3), self.dimension
        assert self.controller in CONTROLLERS, self.controller

    @property
    def half_height(self) -> float:
        """h of the paper's enclosing cylinder of height 2h (Sect. 2.3)."""
        return self.height / 2

    def adjusted(self, name: str, **params: float) -> RobotModel:
        """A copy under a new name with some numeric parameters changed."""
        return replace(self, name=name, base=self.base or self.name,
                       description=f"{self.description} (adjusted as {name})", **params)


#: Parameters a mission may adjust in `model M is a BASE with ...` (name in RML → field).
ADJUSTABLE = {
    "radius": "radius",
    "height": "height",
    "speed": "max_speed",
    "acceleration": "max_acceleration",
}


@lru_cache(maxsize=1)
def models() -> dict[str, RobotModel]:
    """All standard robot models, by name."""
    text = resources.files(__name__).joinpath("models.json").read_text(encoding="utf-8")
    known = {f.name for f in fields(RobotModel)}
    out = {}
    for name, data in sorted(json.loads(text).items()):
        assert set(data) <= known, sorted(set(data) - known)
        out[name] = RobotModel(name=name, **data)
    return out


def model(name: str) -> RobotModel:
    return models()[name]
