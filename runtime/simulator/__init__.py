"""The simulator (docs/controller.md): a generated controller driving its robots among dynamic obstacles.

Robots integrate their model's closed loop (`models.advance`) on the reference velocity the controller
commands, once per planning period. Dynamic obstacles move among the regions along routes through the
map's doorways (`waypoints`), of one of three kinds:

- `constant`: straight legs at constant speed, ignoring everyone (the robots take full responsibility),
  turning at each route point, and not coming closer than `COURTESY` to a robot in its way (ahead, less
  than `LANE` beside its path: it stops, and after `GIVE_UP` seconds of waiting turns to another route,
  one whose first step leads away from the robots where there is one): it does not walk into a robot
  that has nowhere to go, and walks on past one beside its way;
- `cooperative`: the same routes, but planned with the local planner like a robot (reciprocal avoidance,
  the paper's Sect. 7 setting); stalled (closing in on its goal slower than `STALLED` of its top
  speed: face to face with a robot, braking, or circling a point) for `GIVE_UP` seconds, it too
  turns to another route;
- `blocker`: scripted to walk to the narrowest passage of the map (the region with the smallest depth
  among those with two or more neighbours), stop there for `blocker_hold` seconds, then walk on at
  constant speed. Robots in its way stop it like a `constant` one; after `GIVE_UP` seconds of waiting
  it stands where it is as if it had arrived (it waited for ever for robots that waited for it).

The controller sees each obstacle's position and velocity, its radius grown by `sensing_margin` (the
allowance a real perception system adds; collisions are counted with the true radii). Sensors follow
random on/off processes, actions complete `action_time` after they are activated.
Everything random comes from one seeded generator: a run is a function of the package and settings.

Metrics (`Result.metrics`): `collisions` (pairs of agents whose true shapes overlap — distance below the
sum of the true radii in 2D, overlapping cylinders in 3D — counted once per contact), `static_collisions`
(a robot's true shape leaving the regions or entering a static obstacle, once per contact),
`min_clearance` (least surface distance between two agents), `deadlocks` (deadlock events sensed by the
controller), `deadlocks_resolved` (those after which a robot of the event entered the region the
strategy sent it to, other than the one it was stuck in, within `resolve_window` seconds),
`deadlocks_answered` (the strategy reacted), `assumption_violations`,
`goals_reached` (system goals met, counted by the strategy's goal index), `distance_travelled` (by all
robots, m), `steps`, `braking_steps`, `planner_ms_median`, `obstacle_speed` (the obstacles' top
speed, m/s), and for each dynamic obstacle `obstacle_distance` (m walked) and
`obstacle_braking_share` (the share of steps it was stalled on its way, closing in on its goal
slower than `STALLED` of its top speed: stopped for a robot, braking, face to face with one, or
circling a point; a blocker's stand does not count).

Layout: `world` (the clock, robots, sensors, actions and `simulate`), `obstacles` (the dynamic
obstacles), `metrics` (what is measured, with agents typed as robot or obstacle), `settings` (what a
run is told and the checks of the options), `figures` (matplotlib) and `cli` (the command line).
"""

from __future__ import annotations

from .cli import add_arguments, check_arguments, main, render, run
from .figures import FIGURES, animate, draw, plot, save
from .obstacles import COURTESY, GIVE_UP, LANE, LOOK_ON, STALLED
from .settings import EXPECTED, KINDS, MAX_DURATION, MAX_OBSTACLES, SimulationSettings
from .world import PHASES, Result, simulate

__all__ = [
    "COURTESY", "EXPECTED", "FIGURES", "GIVE_UP", "KINDS", "LANE", "LOOK_ON", "MAX_DURATION", "MAX_OBSTACLES",
    "PHASES", "Result", "STALLED", "SimulationSettings", "add_arguments", "animate", "check_arguments", "draw",
    "main", "plot", "render", "run", "save", "simulate",
]
