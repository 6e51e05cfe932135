"""The dynamic obstacles of the simulated world (the package docstring describes the three kinds):
`DynamicObstacle` walks from region to region along the map's routes; `spawn` places them where
they fit, away from the robots."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Sequence

import numpy as np

from .. import models as md
from ..agents import Agent
from ..controller import Controller
from ..planner import LocalPlanner
from .settings import SimulationSettings

COURTESY = 1.0   # m: a constant-velocity obstacle does not come closer than this to a robot in its way,
LANE = 0.5       # m: ... one ahead of it and less than this beside its path (surface to surface)
GIVE_UP = 3.0    # s: ... and after waiting this long for one, it turns to another route
LOOK_ON = 1.0    # s: a cooperative obstacle takes its next leg this far (at top speed) from the goal
STALLED = 0.1    # an obstacle closing in on its goal slower than this fraction of its top speed is stalled


class DynamicObstacle:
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



def obstacle_model(ctl: Controller, settings: SimulationSettings) -> md.RobotModel:
    """The obstacles' model: the holonomic robot (2D) or the quadrotor (3D), resized and slowed
    (the tracking tables of the base model stay valid: they only shrink the reachable velocities)."""
    first = ctl.package.robots[0].model
    speed = settings.obstacle_speed * min(r.model.max_speed for r in ctl.package.robots)
    if first.dimension == 3:
        return replace(md.model("quadrotor"), radius=first.radius, height=first.height, max_speed=speed)
    return replace(md.model("holonomic"), radius=settings.obstacle_radius, max_speed=speed)


def spawn(ctl: Controller, rng: np.random.Generator, settings: SimulationSettings,
               robots: dict[str, md.State]) -> list[DynamicObstacle]:
    model = obstacle_model(ctl, settings)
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
        out.append(DynamicObstacle(f"obstacle{k + 1}", settings.kind, model, region, p, ctl, rng, settings, choke))
    return out
