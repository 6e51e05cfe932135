"""The simulated world and its clock: robots that follow the controller's reference velocities on
their model's closed loop (`models.advance`), sensors that switch on and off at random, actions that
complete `action_time` after they are activated, the dynamic obstacles (`obstacles`), and what is
measured and logged at every step (`metrics`), put together by `simulate`."""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .. import models as md
from ..controller import Commands, Controller, Observation, Package, RobotObservation
from .metrics import Body, Contacts, Kind, resolution
from .obstacles import DynamicObstacle, spawn
from .settings import SimulationSettings, check

# the simulator's phases of a step (wall seconds in `Result.phases`, beside the controller's): the
# controller's step, the collision and clearance checks, the robots' dynamics, the obstacles' moves
# (a cooperative obstacle plans like a robot), and the whole loop (the rest is bookkeeping:
# observations, sensors, actions, logs)
PHASES = ("controller", "metrics", "dynamics", "obstacles", "loop")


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



def start_states(ctl: Controller, rng: np.random.Generator, settings: SimulationSettings) -> dict[str, md.State]:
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


class _Sensors:
    """Each sensor of the package (a robot's, or a global one under the robot name "") switches on and
    off at random: it stays off for an exponential time of mean `sensor_off`, on for one of mean
    `sensor_on`."""

    def __init__(self, pkg: Package, rng: np.random.Generator, settings: SimulationSettings):
        self.pkg, self.rng, self.settings = pkg, rng, settings
        self.value = ({(r.name, s): False for r in pkg.robots for s, _v in r.sensors}
                      | {("", s): False for s, _v in pkg.sensors})
        self.switch = {k: float(rng.exponential(settings.sensor_off)) for k in sorted(self.value)}

    def step(self, t: float) -> None:
        for key in sorted(self.switch):
            if t >= self.switch[key]:
                self.value[key] = not self.value[key]
                mean = self.settings.sensor_on if self.value[key] else self.settings.sensor_off
                self.switch[key] = t + float(self.rng.exponential(mean))

    def of(self, robot: str) -> dict[str, bool]:
        """A robot's sensors, or the global ones for the robot name ""."""
        names = self.pkg.robot(robot).sensors if robot else self.pkg.sensors
        return {s: self.value[(robot, s)] for s, _v in names}


class _Actions:
    """Each robot's actions: done `action_time` after activation, undone when deactivated."""

    def __init__(self, pkg: Package, action_time: float):
        self.pkg, self.action_time = pkg, action_time
        self.done = {(r.name, a): False for r in pkg.robots for a, _on, _d in r.actions}
        self.since: dict[tuple[str, str], float] = {}

    def of(self, robot: str) -> dict[str, bool]:
        return {a: self.done[(robot, a)] for a, _on, _d in self.pkg.robot(robot).actions}

    def step(self, t: float, cmd: Commands) -> None:
        for r in self.pkg.robots:
            for a, _on, _d in r.actions:
                key = (r.name, a)
                if a in cmd[r.name].actions:
                    self.since.setdefault(key, t)
                    self.done[key] = t - self.since[key] >= self.action_time - 1e-9
                else:
                    self.since.pop(key, None)
                    self.done[key] = False


class _Log:
    """What a run records at every step: the time, each robot's position, region and target, each
    obstacle's position."""

    def __init__(self, robots: list[str], obstacles: int):
        self.times: list[float] = []
        self.positions: dict[str, list[np.ndarray]] = {n: [] for n in robots}
        self.regions: dict[str, list[str]] = {n: [] for n in robots}
        self.targets: dict[str, list[str]] = {n: [] for n in robots}
        self.obstacles: list[list[np.ndarray]] = [[] for _ in range(obstacles)]

    def record(self, t: float, states: dict[str, md.State], cmd: Commands,
               obstacles: list[DynamicObstacle]) -> None:
        self.times.append(t)
        for n, P in self.positions.items():
            P.append(np.asarray(states[n].position, dtype=float))
            self.regions[n].append(cmd[n].region)
            self.targets[n].append(cmd[n].target)
        for P, o in zip(self.obstacles, obstacles):
            P.append(o.position.copy())


class _Tape:
    """The messages of a recorded run (`runtime.record`, imported only when a run is recorded)."""

    def __init__(self, path: str | Path, pkg: Package, seed: int, dt: float, obstacle_radius: float):
        from ..record import FORMAT, VERSION, Recorder

        self.recorder = Recorder(path)
        self.recorder.write("/rmc/run", 0.0, {
            "format": FORMAT, "version": VERSION, "mission": pkg.manifest["mission"], "seed": seed, "dt": dt,
            "robots": [{"name": r.name, "model": r.model.name, "radius": r.model.radius,
                        "half_height": r.model.half_height} for r in pkg.robots],
            "obstacle_radius": obstacle_radius, "workspace": pkg.workspace.to_json()})

    def step(self, obs: Observation, cmd: Commands, goal: int) -> None:
        t = obs.time
        self.recorder.write("/rmc/observation", t, {
            "t": t, "sensors": dict(obs.sensors),
            "robots": {n: {"position": r.position, "velocity": r.velocity, "heading": r.heading,
                           "sensors": dict(r.sensors), "done": dict(r.done)} for n, r in obs.robots.items()},
            "obstacles": [{"position": o.position, "velocity": o.velocity, "radius": o.radius} for o in obs.obstacles]})
        self.recorder.write("/rmc/command", t, {"t": t, "robots": {
            n: {"velocity": c.velocity, "region": c.region, "target": c.target, "waypoint": c.waypoint,
                "actions": list(c.actions), "status": c.status, "reason": c.reason} for n, c in cmd.robots.items()}})
        self.recorder.write("/rmc/strategy", t, {"t": t, "state": int(cmd.state), "goal": goal,
                                                 "stepped": bool(cmd.stepped)})

    def finish(self, events: list[dict], violations: list[dict], metrics: dict) -> None:
        try:
            for e in events:
                self.recorder.write("/rmc/deadlock", float(e["time"]), e)
            for v in violations:
                self.recorder.write("/rmc/violation", float(v["time"]), v)
            self.recorder.write("/rmc/metrics", float(metrics["duration"]), metrics)
        finally:
            self.recorder.close()


def simulate(package: Package | str | Path, *, seed: int = 0, settings: SimulationSettings | None = None,
             progress: Callable[[float], None] | None = None, record: str | Path | None = None,
             **overrides: Any) -> Result:
    """Run a controller package in the simulator. `overrides` are fields of `SimulationSettings`.
    `record` names an MCAP file that receives the run as it goes (`runtime.record`)."""
    settings = replace(settings or SimulationSettings(), **overrides)
    check(seed, settings)
    pkg = package if isinstance(package, Package) else Package.load(package)
    ctl = Controller(pkg, seed=seed)
    rng = np.random.default_rng(seed)
    dt = ctl.settings.dt
    states = start_states(ctl, rng, settings)
    obstacles = spawn(ctl, rng, settings, states)
    models = {r.name: r.model for r in pkg.robots}
    sensors = _Sensors(pkg, rng, settings)
    actions = _Actions(pkg, settings.action_time)
    steps = int(round(settings.duration / dt))
    names = list(states)
    log = _Log(names, len(obstacles))
    contacts = Contacts(ctl)
    planner_ms: list[float] = []
    goals = 0
    last_goal = None
    braking = 0
    travelled = 0.0
    clock = time.perf_counter
    spent = dict.fromkeys(PHASES, 0.0)
    tape = _Tape(record, pkg, seed, dt, obstacles[0].model.radius if obstacles else 0.0) if record else None
    start = clock()
    try:
        for k in range(steps + 1):
            t = k * dt
            sensors.step(t)
            obs = Observation(t, {n: RobotObservation(
                states[n].position, states[n].velocity, states[n].heading, states[n].acceleration,
                sensors.of(n), actions.of(n)) for n in names},
                tuple(o.agent(settings.sensing_margin) for o in obstacles), sensors.of(""))
            t0 = clock()
            cmd = ctl.step(obs)
            spent["controller"] += clock() - t0
            goal = int(ctl.automaton.goal[cmd.state])
            if last_goal is not None and goal != last_goal:
                goals += 1
            last_goal = goal
            log.record(t, states, cmd, obstacles)
            if tape is not None:
                tape.step(obs, cmd, goal)
            # clearance and collisions at this instant (true shapes)
            t0 = clock()
            contacts.observe(t, [Body(n, Kind.ROBOT, np.asarray(states[n].position, dtype=float), models[n].radius,
                                      models[n].half_height) for n in names]
                             + [Body(o.name, Kind.OBSTACLE, o.position, o.model.radius, o.model.half_height)
                                for o in obstacles])
            spent["metrics"] += clock() - t0
            if k == steps:
                break
            actions.step(t, cmd)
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
    except BaseException:
        if tape is not None:      # a run cut short leaves a readable recording of its steps
            tape.recorder.close()
        raise
    spent["loop"] = clock() - start
    events = [asdict(e) for e in ctl.events]
    for e in events:
        e.update(resolution(e, log.regions, log.targets, settings.resolve_window, dt))
    metrics = {
        "seed": seed,
        "duration": settings.duration,
        "obstacles": settings.obstacles,
        "obstacle_kind": settings.kind,
        "collisions": contacts.collisions,
        "static_collisions": contacts.static_collisions,
        "min_clearance": round(contacts.min_clearance, 4) if math.isfinite(contacts.min_clearance) else None,
        "deadlocks": len(events),
        "deadlocks_resolved": sum(e["resolved"] for e in events),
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
    violations = [asdict(v) for v in ctl.violations]
    if tape is not None:
        tape.finish(events, violations, metrics)
    return Result(metrics, np.array(log.times), {n: np.array(v) for n, v in log.positions.items()},
                  [np.array(v) for v in log.obstacles], obstacles[0].model.radius if obstacles else 0.0,
                  log.regions, log.targets, events, violations, contacts.contacts, pkg,
                  spent | {f"controller.{k}": v for k, v in ctl.timing.items()})
