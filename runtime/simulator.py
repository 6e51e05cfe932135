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
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import sys
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from . import geometry
from . import models as md
from .agents import Agent
from .controller import Controller, ControllerError, Observation, Package, RobotObservation
from .planner import LocalPlanner

KINDS = ("cooperative", "constant", "blocker")
COURTESY = 1.0   # m: a constant-velocity obstacle does not come closer than this to a robot in its way,
LANE = 0.5       # m: ... one ahead of it and less than this beside its path (surface to surface)
GIVE_UP = 3.0    # s: ... and after waiting this long for one, it turns to another route
LOOK_ON = 1.0    # s: a cooperative obstacle takes its next leg this far (at top speed) from the goal
STALLED = 0.1    # an obstacle closing in on its goal slower than this fraction of its top speed is stalled
MAX_OBSTACLES = 100      # beyond it a small map holds more obstacles than room, and steps take seconds
MAX_DURATION = 86_400.0  # s: one simulated day (about 860,000 steps)
FIGURES = {"plot": (".png", ".svg"), "animate": (".gif", ".mp4")}
# the simulator's phases of a step (wall seconds in `Result.phases`, beside the controller's): the
# controller's step, the collision and clearance checks, the robots' dynamics, the obstacles' moves
# (a cooperative obstacle plans like a robot), and the whole loop (the rest is bookkeeping:
# observations, sensors, actions, logs)
PHASES = ("controller", "metrics", "dynamics", "obstacles", "loop")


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


@dataclass
class Result:
    metrics: dict[str, Any]
    times: np.ndarray
    robots: dict[str, np.ndarray]            # positions over time
    obstacles: list[np.ndarray]
    obstacle_radius: float
    regions: dict[str, list[str]]            # each robot's region over time
    targets: dict[str, list[str]]            # and the region the strategy sent it to
    events: list[dict[str, Any]]
    violations: list[dict[str, Any]]
    contacts: list[dict[str, Any]]           # each collision: when, which two agents, how deep
    package: Package = field(repr=False)
    # wall seconds by phase of the loop (`PHASES`; the controller's own by `controller.PHASES`):
    # measurements, never part of the metrics
    phases: dict[str, float] = field(default_factory=dict, repr=False)


# ------------------------------------------------------------------------------ obstacles

class _Obstacle:
    """A dynamic obstacle walking from region to region along the map's routes (`waypoints`)."""

    def __init__(self, name: str, kind: str, model: md.RobotModel, region: str, position: np.ndarray,
                 ctl: Controller, rng: np.random.Generator, settings: SimulationSettings, choke: str | None):
        self.name, self.kind, self.model = name, kind, model
        self.region = region
        self.state = md.State(tuple(position), tuple(np.zeros(position.size)), 0.0,
                              None if position.size == 2 else (0.0, 0.0, 0.0))
        self.ctl, self.rng, self.settings = ctl, rng, settings
        self.target = region                  # the region the current leg goes to
        self.final: np.ndarray | None = None  # the point in it where the leg ends (None: plan a leg)
        self.hold_until: float | None = None
        self.waited = 0.0
        self.held = False
        self.travelled = 0.0                  # m walked
        self.braking = 0                      # steps it wanted to move and could not (not a blocker's stand)
        self.choke = choke if kind == "blocker" else None
        self.planner = (LocalPlanner(model, ((), ctl.planners[ctl.robots[0]].bounds),
                                     replace(ctl.settings, seed=int(rng.integers(1 << 30))))
                        if kind == "cooperative" else None)

    @property
    def position(self) -> np.ndarray:
        return np.asarray(self.state.position, dtype=float)

    def agent(self, margin: float = 0.0) -> Agent:
        """The obstacle as others see it, its radius (and height) grown by `margin`."""
        eps = self.planner.settings.epsilon if self.planner else 0.0
        return Agent(self.state.position, self.state.velocity, self.model.radius + margin,
                     self.model.height + 2 * margin * (self.position.size == 3), eps, self.kind == "cooperative",
                     self.name)

    def _plan_leg(self) -> None:
        """The next leg: a neighbouring region (on the way to the passage, for a blocker that has not
        stood there yet; else at random) and a point in it (the passage's anchor, or a random one)."""
        ws, wp = self.ctl.workspace, self.ctl.waypoints
        if self.choke is not None and not self.held:
            path = _region_path(ws, self.region, self.choke)
            nxt = path[1] if len(path) > 1 else self.region
        else:
            nxt = str(self.rng.choice(ws.neighbours(self.region))) if ws.neighbours(self.region) else self.region
        self.target = nxt
        self.final = wp.anchors[nxt] if nxt == self.choke and not self.held else wp.sample(nxt, self.rng)

    def _goal(self) -> np.ndarray:
        if self.region != self.target:
            return self.ctl.waypoints.aim(self.region, self.target, self.position)
        return self.final

    def step(self, t: float, dt: float, robots: Sequence[Agent]) -> None:
        if self.hold_until is not None:
            if t < self.hold_until:
                self.state = replace(self.state, velocity=tuple(np.zeros(self.position.size)))
                return
            self.hold_until, self.held = None, True
            self.final = None
        if self.final is None:
            self._plan_leg()
        goal = self._goal()
        p = self.position
        if self.planner is None:
            self._walk(goal, dt, robots)
        else:
            # like a robot's: the regions it is in, heads for and overlaps (an obstacle in a doorway
            # overlaps the region behind it, which must not be a wall to it)
            static = self.ctl.static_pieces(self.planner, p, self.region, self.target)
            cmd = self.planner.step(self.state, goal, robots, (), static=static)
            self.state, _ = md.advance(self.model, self.state, cmd.velocity, dt, heading=cmd.heading)
        self.travelled += float(np.linalg.norm(self.position - p))
        progress = float(np.linalg.norm(goal - p) - np.linalg.norm(goal - self.position))
        seen = self.ctl.workspace.locate(self.position)
        if seen is not None:
            self.region = seen
        # a planned obstacle slows down toward its goal: it takes the next leg a second before it
        # would stop there, as a person walks on rather than stopping at every point of a route
        close = max(0.1, self.model.max_speed * (dt if self.planner is None else LOOK_ON))
        if self.final is not None and self.region == self.target and np.linalg.norm(self.position - self.final) <= close:
            if self.choke is not None and not self.held and self.region == self.choke:
                self.hold_until = t + self.settings.blocker_hold     # stand in the passage
            else:
                self.final = None
            return
        if progress >= STALLED * self.model.max_speed * dt:
            self.waited = 0.0
            return
        # stalled on its way: stopped for a robot, braking, face to face with one, or circling a point
        self.braking += 1
        self.waited += dt
        if self.waited >= GIVE_UP:          # a person who waits long enough goes elsewhere
            self.waited = 0.0
            if self.choke is not None and not self.held:     # a blocker stands here instead
                self.hold_until = t + self.settings.blocker_hold
            else:
                self._turn_away(dt, robots)

    def _turn_away(self, dt: float, robots: Sequence[Agent]) -> None:
        """A new leg, toward a neighbouring region or a point of its own (in random order, a random
        point each), whose first step leads farthest from the robots (the least surface distance
        after it; ties go to the first drawn)."""
        ws, wp = self.ctl.workspace, self.ctl.waypoints
        p = self.position
        best = None
        choices = [*ws.neighbours(self.region), self.region]
        for k in self.rng.permutation(len(choices)):
            nxt = choices[int(k)]
            self.target, self.final = nxt, wp.sample(nxt, self.rng)
            delta = self._goal() - p
            dist = float(np.linalg.norm(delta))
            if dist < 1e-9:
                continue
            q = p + delta / dist * self.model.max_speed * dt
            room = min((float(np.linalg.norm(np.asarray(a.position, dtype=float) - q)) - a.radius
                        for a in robots), default=math.inf)
            if best is None or room > best[0]:
                best = (room, self.target, self.final)
        if best is None:
            self.final = None
        else:
            _room, self.target, self.final = best

    def _walk(self, goal: np.ndarray, dt: float, robots: Sequence[Agent]) -> None:
        """Straight at constant speed toward the goal point; it stops rather than close in on a robot
        (the paper's guarantee assumes obstacles keep their velocity: they do, between turns and
        stops)."""
        p = self.position
        delta = goal - p
        dist = float(np.linalg.norm(delta))
        v = delta / dist * min(self.model.max_speed, dist / dt) if dist >= 1e-9 else np.zeros(p.size)
        if dist < 1e-9 or self._would_bump(p, v * dt, robots):
            self.state = replace(self.state, velocity=tuple(np.zeros(p.size)))
            return
        self.state = replace(self.state, position=tuple(p + v * dt), velocity=tuple(v))

    def _would_bump(self, p: np.ndarray, move: np.ndarray, robots: Sequence[Agent]) -> bool:
        """Whether the move would bring the obstacle closer to a robot in its way within `COURTESY` of
        it (surface to surface): ahead of it and less than `LANE` beside its path. Constant-velocity
        obstacles wait rather than walk into a robot, and walk on past one beside their way."""
        length = float(np.linalg.norm(move))
        if length < 1e-12:
            return False
        ahead = move / length
        for a in robots:
            c = np.asarray(a.position, dtype=float) - p
            size = a.radius + self.model.radius
            now = float(np.linalg.norm(c)) - size
            after = float(np.linalg.norm(c - move)) - size
            along = float(c @ ahead)
            beside = float(np.linalg.norm(c - along * ahead)) - size
            if after < COURTESY and after < now and along > 0 and beside < LANE:
                return True
        return False


def _region_path(ws, start: str, goal: str) -> list[str]:
    """A shortest path of regions (breadth first, neighbours in map order)."""
    previous: dict[str, str | None] = {start: None}
    frontier = [start]
    while frontier and goal not in previous:
        nxt = []
        for r in frontier:
            for n in ws.neighbours(r):
                if n not in previous:
                    previous[n] = r
                    nxt.append(n)
        frontier = nxt
    if goal not in previous:
        return [start]
    path = [goal]
    while previous[path[-1]] is not None:
        path.append(previous[path[-1]])
    return path[::-1]


def _choke_region(ctl: Controller) -> str:
    """The narrowest region with two or more neighbours (the map's passage), else the narrowest."""
    wp, ws = ctl.waypoints, ctl.workspace
    depth = {r.name: wp.depth_of(r.name) for r in ws.regions}
    passages = [r for r in depth if len(ws.neighbours(r)) >= 2] or list(depth)
    return min(passages, key=lambda r: (depth[r], ws.region_names.index(r)))


# ------------------------------------------------------------------------------ metrics

def _separation(p: np.ndarray, q: np.ndarray, r1: float, r2: float, h1: float, h2: float) -> float:
    """Surface distance between two agents' true shapes (negative when they overlap)."""
    if p.size == 2:
        return float(np.linalg.norm(p - q)) - r1 - r2
    horizontal = float(np.linalg.norm(p[:2] - q[:2])) - r1 - r2
    vertical = abs(float(p[2] - q[2])) - h1 - h2
    return max(horizontal, vertical)


FOOTPRINT_SIDES = 32   # points around a robot's true disc (or cylinder) checked against the map


def _footprint(p: np.ndarray, radius: float, half_height: float) -> np.ndarray:
    """The centre and points on the boundary of the robot's true shape (the disc or cylinder itself,
    not a polygon around it: between two points the disc bulges out by r (1 − cos(π/32)) < 0.5% r)."""
    from .iris import cylinder_points

    inscribed = radius * math.cos(math.pi / FOOTPRINT_SIDES)   # cylinder_points circumscribes
    return np.vstack([p, cylinder_points(p, inscribed, half_height, FOOTPRINT_SIDES)])


def _outside_free(ctl: Controller, points: np.ndarray) -> bool:
    """Whether some point lies in no region or inside a static obstacle (beyond the tolerance)."""
    ws = ctl.workspace
    tol = 1e-3
    inside = ws.index.contains(points, tol).any(axis=0)
    if not inside.all():
        return True
    for o in ws.obstacles:
        if np.any(geometry.boundary_distances(o.shape, points) > tol):
            return True
    return False


# ------------------------------------------------------------------------------ the run

def _start_states(ctl: Controller, rng: np.random.Generator, settings: SimulationSettings) -> dict[str, md.State]:
    states: dict[str, md.State] = {}
    taken: list[tuple[np.ndarray, float]] = []
    regions = ctl.workspace.region_names
    for r in ctl.package.robots:
        region = r.start or regions[int(rng.integers(len(regions)))]
        p = ctl.waypoints.anchors[region].copy()
        if settings.random_start:
            for _ in range(50):
                q = ctl.waypoints.sample(region, rng)
                if all(np.linalg.norm(q - o) > rad + r.model.radius + 0.3 for o, rad in taken):
                    p = q
                    break
        taken.append((p, r.model.radius))
        heading = float(rng.uniform(-math.pi, math.pi)) if r.model.controller == "lqr_unicycle" else 0.0
        states[r.name] = md.State(tuple(p), tuple(np.zeros(p.size)), heading,
                                  None if p.size == 2 else (0.0, 0.0, 0.0))
    return states


def _obstacle_model(ctl: Controller, settings: SimulationSettings) -> md.RobotModel:
    """The obstacles' model: the holonomic robot (2D) or the quadrotor (3D), resized and slowed
    (the tracking tables of the base model stay valid: they only shrink the reachable velocities)."""
    first = ctl.package.robots[0].model
    speed = settings.obstacle_speed * min(r.model.max_speed for r in ctl.package.robots)
    if first.dimension == 3:
        return replace(md.model("quadrotor"), radius=first.radius, height=first.height, max_speed=speed)
    return replace(md.model("holonomic"), radius=settings.obstacle_radius, max_speed=speed)


def _obstacles(ctl: Controller, rng: np.random.Generator, settings: SimulationSettings,
               robots: dict[str, md.State]) -> list[_Obstacle]:
    model = _obstacle_model(ctl, settings)
    starts = {r.start for r in ctl.package.robots}
    regions = [r for r in ctl.workspace.region_names if r not in starts] or list(ctl.workspace.region_names)
    choke = _choke_region(ctl)
    out = []
    for k in range(settings.obstacles):
        for _ in range(100):
            region = regions[int(rng.integers(len(regions)))]
            p = ctl.waypoints.sample(region, rng)
            clear = all(np.linalg.norm(p - np.asarray(s.position)) > 2 * model.radius + 1.0 for s in robots.values())
            clear = clear and all(np.linalg.norm(p - o.position) > 3 * model.radius for o in out)
            if clear:
                break
        out.append(_Obstacle(f"obstacle{k + 1}", settings.kind, model, region, p, ctl, rng, settings, choke))
    return out


def simulate(package: Package | str | Path, *, seed: int = 0, settings: SimulationSettings | None = None,
             progress: Callable[[float], None] | None = None, **overrides: Any) -> Result:
    """Run a controller package in the simulator. `overrides` are fields of `SimulationSettings`."""
    settings = replace(settings or SimulationSettings(), **overrides)
    for name, value in (("seed", seed), ("obstacles", settings.obstacles), ("duration", settings.duration)):
        if not _valid(name, value):
            raise ControllerError(f"{name} = {value!r}: expected {EXPECTED[name]}")
    if settings.kind not in KINDS:
        raise ControllerError(f"unknown obstacle kind `{settings.kind}` (one of {', '.join(KINDS)})")
    pkg = package if isinstance(package, Package) else Package.load(package)
    ctl = Controller(pkg, seed=seed)
    rng = np.random.default_rng(seed)
    dt = ctl.settings.dt
    states = _start_states(ctl, rng, settings)
    obstacles = _obstacles(ctl, rng, settings, states)
    models = {r.name: r.model for r in pkg.robots}
    sensors = {(r.name, s): False for r in pkg.robots for s, _v in r.sensors} | {("", s): False for s, _v in pkg.sensors}
    sensor_switch = {k: float(rng.exponential(settings.sensor_off)) for k in sorted(sensors)}
    active_since: dict[tuple[str, str], float] = {}
    done = {(r.name, a): False for r in pkg.robots for a, _on, _d in r.actions}
    steps = int(round(settings.duration / dt))
    names = list(states)
    agents_r = {n: (models[n].radius, models[n].half_height) for n in names}
    contact: set[tuple[str, str]] = set()
    contacts: list[dict[str, Any]] = []
    static_contact: set[str] = set()
    collisions = static_collisions = 0
    min_clear = math.inf
    planner_ms: list[float] = []
    traj = {n: [] for n in names}
    obs_traj: list[list[np.ndarray]] = [[] for _ in obstacles]
    region_log: dict[str, list[str]] = {n: [] for n in names}
    target_log: dict[str, list[str]] = {n: [] for n in names}
    times = []
    goals = 0
    last_goal = None
    braking = 0
    travelled = 0.0
    t = 0.0
    clock = time.perf_counter
    spent = dict.fromkeys(PHASES, 0.0)
    start = clock()
    for k in range(steps + 1):
        t = k * dt
        for key in sorted(sensor_switch):
            if t >= sensor_switch[key]:
                sensors[key] = not sensors[key]
                sensor_switch[key] = t + float(rng.exponential(settings.sensor_on if sensors[key] else settings.sensor_off))
        obs = Observation(t, {n: RobotObservation(
            states[n].position, states[n].velocity, states[n].heading, states[n].acceleration,
            {s: sensors[(n, s)] for s, _v in pkg.robot(n).sensors},
            {a: done[(n, a)] for a, _on, _d in pkg.robot(n).actions}) for n in names},
            tuple(o.agent(settings.sensing_margin) for o in obstacles),
            {s: sensors[("", s)] for s, _v in pkg.sensors})
        t0 = clock()
        cmd = ctl.step(obs)
        spent["controller"] += clock() - t0
        goal = int(ctl.automaton.goal[cmd.state])
        if last_goal is not None and goal != last_goal:
            goals += 1
        last_goal = goal
        times.append(t)
        for n in names:
            traj[n].append(np.asarray(states[n].position, dtype=float))
            region_log[n].append(cmd[n].region)
            target_log[n].append(cmd[n].target)
        for j, o in enumerate(obstacles):
            obs_traj[j].append(o.position.copy())
        # clearance and collisions at this instant (true shapes)
        t0 = clock()
        positions = [(n, np.asarray(states[n].position, dtype=float), *agents_r[n], False) for n in names]
        positions += [(o.name, o.position, o.model.radius, o.model.half_height, True) for o in obstacles]
        for a, b in _watched_pairs(positions):
            gap = _separation(a[1], b[1], a[2], b[2], a[3], b[3])
            min_clear = min(min_clear, gap)
            pair = (a[0], b[0])
            if gap < 0:
                if pair not in contact:
                    collisions += 1
                    contact.add(pair)
                    contacts.append({"time": round(t, 3), "agents": list(pair), "gap": round(gap, 4)})
            else:
                contact.discard(pair)
        for n, p, r, h, _obstacle in positions[:len(names)]:
            if _outside_free(ctl, _footprint(p, r, h)):
                if n not in static_contact:
                    static_collisions += 1
                    static_contact.add(n)
                    contacts.append({"time": round(t, 3), "agents": [n, "static"],
                                     "position": [round(float(x), 3) for x in p]})
            else:
                static_contact.discard(n)
        spent["metrics"] += clock() - t0
        if k == steps:
            break
        # actions: done `action_time` after activation, undone when deactivated
        for r in pkg.robots:
            for a, _on, _d in r.actions:
                key = (r.name, a)
                if a in cmd[r.name].actions:
                    active_since.setdefault(key, t)
                    done[key] = t - active_since[key] >= settings.action_time - 1e-9
                else:
                    active_since.pop(key, None)
                    done[key] = False
        t0 = clock()
        for n in names:
            c = cmd[n]
            planner_ms.append(c.planner_ms)
            braking += c.status != "ok"
            before = np.asarray(states[n].position, dtype=float)
            states[n], _ = md.advance(models[n], states[n], c.velocity, dt, heading=c.heading)
            travelled += float(np.linalg.norm(np.asarray(states[n].position) - before))
        t1 = clock()
        spent["dynamics"] += t1 - t0
        robot_agents = [ctl._agent(n, obs.robots[n]) for n in names]
        for o in obstacles:
            o.step(t, dt, robot_agents)
        spent["obstacles"] += clock() - t1
        if progress is not None:
            progress((k + 1) / steps)
    spent["loop"] = clock() - start
    events = [asdict(e) for e in ctl.events]
    resolved = 0
    for e in events:
        e.update(_resolution(e, region_log, target_log, settings.resolve_window, dt))
        resolved += e["resolved"]
    metrics = {
        "seed": seed,
        "duration": settings.duration,
        "obstacles": settings.obstacles,
        "obstacle_kind": settings.kind,
        "collisions": collisions,
        "static_collisions": static_collisions,
        "min_clearance": round(min_clear, 4) if math.isfinite(min_clear) else None,
        "deadlocks": len(events),
        "deadlocks_resolved": resolved,
        "deadlocks_answered": sum(e["answered"] for e in events),
        "assumption_violations": len(ctl.violations),
        "goals_reached": goals,
        "distance_travelled": round(travelled, 3),
        "steps": steps,
        "braking_steps": braking,
        "planner_ms_median": round(float(np.median(planner_ms)), 3) if planner_ms else 0.0,
        "obstacle_speed": round(obstacles[0].model.max_speed, 4) if obstacles else None,
        "obstacle_distance": [round(o.travelled, 3) for o in obstacles],
        "obstacle_braking_share": [round(o.braking / max(steps, 1), 4) for o in obstacles],
    }
    return Result(metrics, np.array(times), {n: np.array(v) for n, v in traj.items()},
                  [np.array(v) for v in obs_traj], obstacles[0].model.radius if obstacles else 0.0, region_log,
                  target_log, events, [asdict(v) for v in ctl.violations], contacts, pkg,
                  spent | {f"controller.{k}": v for k, v in ctl.timing.items()})


def _watched_pairs(agents: list[tuple]) -> list[tuple[tuple, tuple]]:
    """The pairs of agents whose clearance counts: every pair but two dynamic obstacles (among
    themselves they are not the robots' business). Each agent is (name, position, radius, half height,
    is an obstacle); robots and obstacles are told apart by that flag, never by name."""
    return [(a, b) for i, a in enumerate(agents) for b in agents[i + 1:] if not (a[4] and b[4])]


def _resolution(event: dict, regions: dict[str, list[str]], targets: dict[str, list[str]], window: float,
                dt: float) -> dict[str, Any]:
    """Whether a robot of the event completed a transition the strategy asked for (it entered the
    region it was sent to, other than the one it was stuck in) within `window` seconds after it
    (`resolved`), and when, from the deadlock's onset (its robots became slow): `sensing_seconds` to
    its detection, `redirect_seconds` from detection to the first new target the strategy gave one of
    its robots (None when none did within the window), `motion_seconds` from that target (or the
    detection, when the robot went on toward its old one) to entering the region, and
    `resolution_seconds` from onset to entering it (None when not resolved)."""
    start = int(round(event["time"] / dt))
    stop = start + int(round(window / dt)) + 1
    onset = event["onset"] if event.get("onset") is not None else event["time"]
    redirected = entered = None
    for robot, stuck, old in zip(event["robots"], event["regions"], event["targets"]):
        seen, sent = regions[robot], targets[robot]
        for k in range(start, min(len(seen), stop)):
            if sent[k] != old:
                redirected = k if redirected is None else min(redirected, k)
                break
        for k in range(start + 1, min(len(seen), stop)):
            if seen[k] != stuck and seen[k] != seen[k - 1] and seen[k] == sent[k - 1]:
                entered = k if entered is None else min(entered, k)
                break
    detected = event["time"]
    out = {"resolved": entered is not None, "sensing_seconds": round(detected - onset, 3),
           "redirect_seconds": None if redirected is None else round(redirected * dt - detected, 3),
           "motion_seconds": None, "resolution_seconds": None}
    if entered is not None:
        since = redirected if redirected is not None and redirected <= entered else start
        out["motion_seconds"] = round((entered - since) * dt, 3)
        out["resolution_seconds"] = round(entered * dt - onset, 3)
    return out


# ------------------------------------------------------------------------------ figures

def _draw_map(ax, ws) -> None:
    from matplotlib.patches import Polygon as Patch

    for r in ws.regions:
        ring = geometry.vertices(geometry.bounding_box(r.shape)) if ws.dimension == 3 else None
        if ring is None:
            pts = geometry.triangulate(r.shape) if not geometry.is_convex(r.shape) else [geometry.vertices(r.shape)]
            for tri in pts:
                ax.add_patch(Patch(np.asarray(tri), closed=True, facecolor="#f2f2f2", edgecolor="none"))
            outline = np.asarray(geometry.vertices(r.shape))
            ax.add_patch(Patch(outline, closed=True, fill=False, edgecolor="#999999", linewidth=0.8))
            c = np.mean(outline, axis=0)
            ax.text(c[0], c[1], r.name, ha="center", va="center", fontsize=7, color="#666666")
    for o in ws.obstacles:
        for part in geometry.convex_parts(o.shape):
            if ws.dimension == 2:
                from scipy.spatial import ConvexHull

                hull = np.asarray(part)[ConvexHull(part).vertices]
                ax.add_patch(Patch(hull, closed=True, facecolor="#555555", edgecolor="none"))


COLOURS = ("tab:blue", "tab:green", "tab:purple", "tab:brown", "tab:pink", "tab:cyan")


def draw(ax, result: Result, title: str | None = None) -> None:
    """Trajectories of one run on a matplotlib axis (2D, or a 3D axis for 3D maps): robots in colour
    from their start dot, obstacles dashed orange, deadlock events as crosses (green resolved, red not)."""
    ws = result.package.workspace
    box = geometry.bounding_box(ws.boundary)
    three = ws.dimension == 3
    if not three:
        _draw_map(ax, ws)
    dt = float(result.times[1] - result.times[0]) if len(result.times) > 1 else 1.0
    for i, (n, P) in enumerate(result.robots.items()):
        if len(P):
            c = COLOURS[i % len(COLOURS)]
            ax.plot(*P.T, color=c, linewidth=1.2, label=n)
            ax.plot(*P[0], "o", color=c, markersize=4)
    for j, P in enumerate(result.obstacles):
        if len(P):
            ax.plot(*P.T, color="tab:orange", linewidth=0.8, linestyle="--",
                    label="dynamic obstacle" if j == 0 else None)
    for e in result.events:
        P = result.robots[e["robots"][0]]
        k = min(len(P) - 1, int(round(e["time"] / dt)))
        ax.plot(*P[k], "x", color="green" if e["resolved"] else "red", markersize=7)
    ax.set_xlim(box.lo[0], box.hi[0])
    ax.set_ylim(box.lo[1], box.hi[1])
    if three:
        ax.set_zlim(box.lo[2], box.hi[2])
    else:
        ax.set_aspect("equal")
    m = result.metrics
    if title is None:
        title = (f"{result.package.manifest['mission']}: seed {m['seed']}, {m['obstacles']} {m['obstacle_kind']} "
                 f"obstacle(s), {m['collisions']} collisions, {m['deadlocks_resolved']}/{m['deadlocks']} "
                 "deadlocks resolved")
    ax.set_title(title, fontsize=8)
    ax.legend(fontsize=7, loc="upper right")


def save(fig, path: str | Path) -> Path:
    """Save a figure as png or svg (svg without date and with a fixed hash salt: deterministic)."""
    import matplotlib

    path = Path(path)
    if path.suffix == ".svg":
        matplotlib.rcParams["svg.hashsalt"] = "rmc"
        fig.savefig(path, metadata={"Date": None})
    else:
        fig.savefig(path, dpi=120)
    return path


def plot(result: Result, path: str | Path) -> Path:
    """`draw` one run to a png or svg file."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(7, 5))
    ax = fig.add_subplot(111, projection="3d" if result.package.workspace.dimension == 3 else None)
    draw(ax, result)
    fig.tight_layout()
    save(fig, path)
    plt.close(fig)
    return Path(path)


def animate(result: Result, path: str | Path, *, fps: int = 10, speedup: float = 4.0) -> Path:
    """An animation of the run (gif with pillow; mp4 needs ffmpeg on the PATH)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter

    path = Path(path)
    if path.suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise ControllerError("writing .mp4 needs ffmpeg on the PATH; write a .gif instead")
    if path.suffix not in (".gif", ".mp4"):
        raise ControllerError(f"cannot animate to `{path}`: write .gif or .mp4")
    ws = result.package.workspace
    dt = float(result.times[1] - result.times[0]) if len(result.times) > 1 else 0.1
    stride = max(1, int(round(speedup / (fps * dt))))
    frames = range(0, len(result.times), stride)
    fig = plt.figure(figsize=(6, 4.5))
    three = ws.dimension == 3
    ax = fig.add_subplot(111, projection="3d") if three else fig.add_subplot(111)
    box = geometry.bounding_box(ws.boundary)

    def draw(k: int):
        ax.clear()
        if not three:
            _draw_map(ax, ws)
            ax.set_aspect("equal")
        ax.set_xlim(box.lo[0], box.hi[0])
        ax.set_ylim(box.lo[1], box.hi[1])
        if three:
            ax.set_zlim(box.lo[2], box.hi[2])
        for i, (n, P) in enumerate(result.robots.items()):
            c = COLOURS[i % len(COLOURS)]
            ax.plot(*P[:k + 1].T, color=c, linewidth=0.8)
            ax.scatter(*P[k], color=c, s=30)
        for P in result.obstacles:
            ax.scatter(*P[k], color="tab:orange", s=30)
        ax.set_title(f"t = {result.times[k]:.1f} s", fontsize=8)

    anim = FuncAnimation(fig, draw, frames=frames)
    writer = PillowWriter(fps=fps) if path.suffix == ".gif" else FFMpegWriter(fps=fps)
    anim.save(str(path), writer=writer)
    plt.close(fig)
    return path


# ------------------------------------------------------------------------------ command line

EXPECTED = {"seed": "a whole number of at least 0",
            "obstacles": f"a whole number from 0 to {MAX_OBSTACLES}",
            "duration": f"a positive number of seconds, at most {MAX_DURATION:,.0f}"}


def _valid(name: str, value: Any) -> bool:
    """Whether `value` is one the simulator takes for the option `name` (see `EXPECTED`)."""
    whole = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if name == "seed":
        return whole and value >= 0
    if name == "obstacles":
        return whole and 0 <= value <= MAX_OBSTACLES
    real = whole or isinstance(value, (float, np.floating))
    return real and 0 < value <= MAX_DURATION          # false for nan


def _option(name: str, parse: Callable[[str], Any]) -> Callable[[str], Any]:
    """An argparse type for the option `name`: a usage error naming what it expects."""
    def convert(text: str) -> Any:
        try:
            value = parse(text)
        except ValueError:
            value = None
        if value is None or not _valid(name, value):
            raise argparse.ArgumentTypeError(f"expected {EXPECTED[name]}, not `{text}`")
        return value

    return convert


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The simulator's options (shared by `rmc simulate` and `python -m <package> simulate`)."""
    d = SimulationSettings()
    p.add_argument("--seed", type=_option("seed", int), default=0,
                   help="seed of the run (start points, obstacles, sensors)")
    p.add_argument("--obstacles", type=_option("obstacles", int), default=0, metavar="K",
                   help=f"number of dynamic obstacles (at most {MAX_OBSTACLES})")
    p.add_argument("--kind", choices=KINDS, default=d.kind, help="how the dynamic obstacles move")
    p.add_argument("--duration", type=_option("duration", float), default=d.duration, metavar="S",
                   help=f"simulated seconds (at most {MAX_DURATION:,.0f})")
    p.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    p.add_argument("--plot", metavar="OUT", help="draw the trajectories to OUT.png or OUT.svg")
    p.add_argument("--animate", metavar="OUT", help="write an animation to OUT.gif (or .mp4 with ffmpeg)")


def _check_output(option: str, target: str) -> None:
    """Refuse a figure that cannot be written (wrong suffix, no such folder, no right to write)
    before the simulation runs."""
    path = Path(target)
    suffixes = FIGURES[option]
    if path.suffix not in suffixes:
        raise ControllerError(f"--{option}: cannot write `{target}`: write {' or '.join(suffixes)}")
    if path.suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise ControllerError(f"--{option}: writing .mp4 needs ffmpeg on the PATH; write a .gif instead")
    folder = path.parent
    if path.is_dir():
        raise ControllerError(f"--{option}: `{target}` is a folder; name a file in it")
    if not folder.is_dir():
        raise ControllerError(f"--{option}: cannot write `{target}`: no folder `{folder}`")
    if not os.access(folder, os.W_OK | os.X_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise ControllerError(f"--{option}: cannot write `{target}`: permission denied")


def _have(module: str) -> bool:
    """Whether `module` can be imported (a package's own copy of the runtime may run without it)."""
    import importlib.util

    return importlib.util.find_spec(module) is not None


def check_arguments(args: argparse.Namespace) -> None:
    """Raise ControllerError for options the simulator cannot run with (values argparse did not
    parse itself, figures that cannot be written or drawn without matplotlib)."""
    for name in ("seed", "obstacles", "duration"):
        value = getattr(args, name)
        if not _valid(name, value):
            raise ControllerError(f"--{name} takes {EXPECTED[name]}, not {value!r}")
    if args.kind not in KINDS:
        raise ControllerError(f"--kind takes one of {', '.join(KINDS)}, not {args.kind!r}")
    for option in FIGURES:
        if getattr(args, option):
            if not _have("matplotlib"):
                raise ControllerError(f"--{option} needs matplotlib, which is not installed "
                                      "(pip install matplotlib, or leave the option out)")
            _check_output(option, getattr(args, option))


def _write(option: str, target: str, write: Callable[[], Any]) -> None:
    try:
        write()
    except OSError as exc:
        raise ControllerError(f"--{option}: cannot write `{target}`: {exc.strerror or exc}") from None


def run(package: Package | str | Path, args: argparse.Namespace, *, out=None) -> int:
    """Simulate with parsed options, print the summary (or JSON) to `out` (standard output), write
    figures; the exit code."""
    out = out or sys.stdout
    check_arguments(args)
    bar = None
    progress = None
    if not args.json and sys.stderr.isatty() and _have("rich"):
        from rich.progress import Progress

        bar = Progress(transient=True)
        bar.start()
        task = bar.add_task("simulating", total=1.0)
        progress = lambda f: bar.update(task, completed=f)  # noqa: E731
    try:
        result = simulate(package, seed=args.seed, obstacles=args.obstacles, kind=args.kind,
                          duration=args.duration, progress=progress)
    finally:
        if bar is not None:
            bar.stop()
    if args.plot:
        _write("plot", args.plot, lambda: plot(result, args.plot))
        result.metrics["plot"] = args.plot
    if args.animate:
        _write("animate", args.animate, lambda: animate(result, args.animate))
        result.metrics["animation"] = args.animate
    if args.json:
        print(json.dumps(result.metrics | {"events": result.events}, indent=2, sort_keys=True), file=out)
    else:
        render(result, out)
    return 0


def render(result: Result, out=None) -> None:
    """A one-screen summary of a run (with rich, or as plain lines without it), to `out` (standard output)."""
    out = out or sys.stdout
    m = result.metrics
    pkg = result.package
    title = (f"simulated {pkg.manifest['mission']}: {m['duration']:g} s, seed {m['seed']}, "
             f"{m['obstacles']} {m['obstacle_kind']} dynamic obstacle(s)")
    rows = [("collisions (true radii)", m["collisions"]), ("static collisions", m["static_collisions"]),
            ("minimum clearance (m)", m["min_clearance"]),
            ("deadlocks sensed", m["deadlocks"]), ("deadlocks resolved", m["deadlocks_resolved"]),
            ("answered by the strategy", m["deadlocks_answered"]),
            ("assumption violations", m["assumption_violations"]), ("goals reached", m["goals_reached"]),
            ("steps", m["steps"]), ("planner median (ms)", m["planner_ms_median"])]
    if _have("rich"):
        from rich.console import Console
        from rich.markup import escape
        from rich.table import Table

        console = Console(file=out, highlight=False, width=None if out.isatty() else 100, no_color=not out.isatty())
        console.print("[bold]simulated[/bold]" + escape(title[len("simulated"):]))
        table = Table("metric", "value", title="Run", title_justify="left")
        for k, v in rows:
            table.add_row(k, "-" if v is None else str(v))
        console.print(table)
        show = lambda text: console.print(escape(text))  # noqa: E731
    else:
        print(title, file=out)
        width = max(len(k) for k, _v in rows)
        for k, v in rows:
            print(f"  {k:<{width}}  {'-' if v is None else v}", file=out)
        show = lambda text: print(text, file=out)  # noqa: E731
    for e in result.events[:5]:
        when = (f"resolved {e['resolution_seconds']:g} s after onset" if e["resolved"] else "not resolved")
        show(f"  deadlock at t = {e['time']:.1f} s: {', '.join(e['robots'])} in {', '.join(e['regions'])} "
             f"toward {', '.join(e['targets'])}, " + ("answered" if e["answered"] else "unanswered") + f", {when}")
    for v in result.violations[:5]:
        show(f"  assumption broken at t = {v['time']:.1f} s: {v['text']} ({v['where']})"
             + ("" if v["answered"] else " — no answer, the controller held its state"))
    for key, what in (("plot", "trajectories"), ("animation", "animation")):
        if key in m:
            show(f"{what}: {m[key]}")


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors as `rmc` does: one message and exit code 1 (not 2)."""

    def error(self, message: str):  # noqa: D102 - argparse hook
        self.exit(1, f"error: {self.prog}: {message}\n  = help: run `{self.prog} --help` for usage\n")


def main(argv: Sequence[str], *, package: str | Path, prog: str) -> int:
    """`python -m <package> simulate ...`; the exit code (0, or 1 for a user error)."""
    parser = _Parser(prog=prog, description="Run this controller package in the simulator.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sim = sub.add_parser("simulate", help="simulate the mission and print its metrics")
    add_arguments(sim)
    try:
        args = parser.parse_args(list(argv))
    except SystemExit as exc:            # --help (0) and usage errors (1)
        return exc.code if isinstance(exc.code, int) else 0
    if args.command != "simulate":
        parser.print_help()
        return 1
    try:
        return run(package, args)
    except ControllerError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
