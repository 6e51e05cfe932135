"""The executor of a generated controller package (docs/controller.md, Sect. 3.2 "Online").

    ctl = Controller(data_dir, seed=0)
    commands = ctl.step(observation)

Each step: sense each robot's region (with hysteresis: a robot is in a new region once its centre is
`HYSTERESIS` inside it), sense deadlock (`deadlock`), take a discrete step of the strategy (`automaton`) when the
inputs changed or every `stutter_period` seconds otherwise, check the step against the environment's
assumptions (`monitor`), and plan each robot's reference velocity toward the point that serves its
target region (`waypoints`) with the local planner of Sect. 5 (`planner`), never leaving the regions
it may be in (`navigable`). Obstacles that do not cooperate get, beyond the velocity obstacles of
Sect. 5, the room the robot needs to stop (`LocalPlanner.stopping_distance`), around them and in 3D
above and below them too: they may stop or turn at any time.

When the strategy has no answer to the observed inputs (a broken assumption without recovery), the
controller reports the violation and carries on from a state of the strategy that matches the
observation (preferring one that pursues the same goal; every state of the strategy is winning), or
keeps its state when there is none; a deadlock it cannot answer (a red transition of Fig. 3a) is
reported as unanswered and the robot keeps trying. Nothing here imports the compiler.

An observation is checked whole before any of it is used (`Controller.validate`): a bad value is a
ControllerError naming the robot and the field, never a planner fed NaN. A robot whose centre leaves
every region is reported once per excursion (a `Violation`) and stopped; while any robot is outside,
the strategy holds its state (it cannot be told where that robot is) and the others go on toward the
targets it gave them.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import numbers
import time as _time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..stdlib import RobotModel
from . import geometry, integrity, models, navigable
from .agents import Agent
from .automaton import Automaton
from .deadlock import DeadlockSensor, Detection, SensingSettings
from .integrity import DataError
from .models import State
from .monitor import Assumption, Monitor, assumptions_from_json
from .planner import BRAKING, LocalPlanner, Settings
from .tracking import Tracker
from .waypoints import Waypoints
from .workspace import Workspace

FORMAT = "rmc-controller"
VERSION = 2
STUTTER_PERIOD = 0.2     # s between discrete steps while the inputs do not change
HYSTERESIS = 0.05        # m a robot's centre must be inside a new region before it counts as there
HOLD_IN, HOLD_OUT = 0.25, 0.6   # m: a staying robot this close to its region's anchor holds where it is,
                                # until pushed this far from it
# the phases of a step that `Controller.timing` sums (seconds): checking the observation and sensing
# regions and deadlock; the strategy's step and the monitor; each robot's route point (`waypoints`);
# its static pieces and the regions to keep off (`navigable`); and its planner step (`planner`, of
# which `motion`, `iris`, `agents` and `qp` are the planner's own stages, `Command.timing`)
PHASES = ("sensing", "strategy", "route", "pieces", "planner", "motion", "iris", "agents", "qp")


class ControllerError(Exception):
    """The controller cannot go on (for example: no initial state for the observed inputs)."""


# ------------------------------------------------------------------------------ package data

@dataclass(frozen=True)
class RobotSpec:
    """One robot of the package: its model, start region and the names of its variables."""

    name: str
    model: RobotModel
    start: str | None
    region: str
    target: str
    blocked: str | None
    memory: tuple[str, ...]
    sensors: tuple[tuple[str, str], ...]           # (sensor name, variable)
    actions: tuple[tuple[str, str, str], ...]      # (action name, activation, completion)


@dataclass(frozen=True)
class Package:
    """What a generated package carries, read from its data directory."""

    manifest: dict[str, Any]
    automaton: Automaton
    workspace: Workspace
    monitor: Monitor
    robots: tuple[RobotSpec, ...]
    pairs: tuple[tuple[str, str, str], ...]        # (first, second, pairwise deadlock input)
    sensors: tuple[tuple[str, str], ...]           # global sensors: (name, variable)
    planner: Settings
    sensing: SensingSettings

    @classmethod
    def load(cls, path: str | Path) -> Package:
        """Read a package given as its data directory, its import package or its project folder.

        Every data file is checked against its sha256 in the manifest before any is read, then
        every field of every file (`rmc.runtime.integrity`); any failure is a ControllerError naming
        the file and the field. The tables of the robots' models are registered (`models`)."""
        data = data_directory(path)
        manifest = _checked(data / integrity.MANIFEST, lambda: read_manifest(data))
        files = {name: _checked(data / name, lambda: integrity.read_listed(data, name, manifest))
                 for name in integrity.DATA_FILES}
        automaton = _checked(data / "automaton.json", lambda: Automaton.loads(files["automaton.json"]))
        workspace = _checked(data / "workspace.json", lambda: Workspace.loads(files["workspace.json"]))
        variables = {v.name: (v.owner, v.domain) for v in automaton.variables}
        safety, initial = _checked(data / "assumptions.json", lambda: assumptions_from_json(
            integrity.parse_json(files["assumptions.json"]), variables))
        _checked(data / integrity.MANIFEST, lambda: integrity.check_manifest(
            manifest, automaton, workspace, integrity.digest(files["workspace.json"])))
        robots = tuple(RobotSpec(
            r["name"], RobotModel(**r["model"]), r["start"], r["region"], r["target"], r["blocked"],
            tuple(r["memory"]), tuple((s, v) for s, v in r["sensors"]),
            tuple((a, on, done) for a, on, done in r["actions"])) for r in manifest["robots"])
        tables = _checked(data / "models.json", lambda: models.load_package_models(
            integrity.parse_json(files["models.json"]), [r.model for r in robots]))
        _checked(data / "models.json", lambda: models.register_tables(tables))
        return cls(manifest, automaton, workspace, Monitor(safety, initial), robots,
                   tuple((a, b, x) for a, b, x in manifest["pairs"]),
                   tuple((s, v) for s, v in manifest["sensors"]),
                   Settings(**manifest["planner"]), SensingSettings(**manifest["sensing"]))

    def robot(self, name: str) -> RobotSpec:
        for r in self.robots:
            if r.name == name:
                return r
        raise KeyError(f"no robot `{name}` in this mission (robots: {', '.join(r.name for r in self.robots)})")


def data_directory(path: str | Path) -> Path:
    """The data directory of a package given as its data, its import package or its project folder."""
    p = Path(path)
    for candidate in (p, p / "data", p / p.name / "data"):
        if (candidate / "manifest.json").is_file():
            return candidate
    raise ControllerError(f"`{p}` is not a controller package (no data/manifest.json); "
                          "make one with `rmc compile MISSION.rml -o DIR`")


def _checked(path: Path, read: Callable[[], Any]) -> Any:
    """`read()`, whose failures on what a package carries become a ControllerError naming the file."""
    try:
        return read()
    except (ValueError, TypeError, KeyError, IndexError) as exc:     # DataError is a ValueError
        detail = str(exc) if isinstance(exc, ValueError) else f"{type(exc).__name__}: {exc}"
        raise ControllerError(f"{path}: {detail}") from None


def read_manifest(data: Path) -> dict[str, Any]:
    """The manifest in a package's data directory, of this format and version; its other fields
    are not checked yet (`integrity.DataError` otherwise)."""
    try:
        doc = integrity.parse_json(integrity.read_bytes(data / integrity.MANIFEST))
    except OSError as exc:
        raise DataError(f"the file cannot be read ({exc.strerror})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise DataError(f"not an {FORMAT} package")
    if doc.get("version") != VERSION:
        raise DataError(f"`version` = {integrity.show(doc.get('version'))}: this runtime reads {FORMAT} version "
                        f"{VERSION} packages (compile the mission again with this rmc)")
    return doc


# ------------------------------------------------------------------------------ observations

@dataclass(frozen=True)
class RobotObservation:
    """What the controller needs to know of one robot: its state (see `models.State`; the map's frame,
    m, m/s, rad counter-clockwise from its x axis), its sensors and the completion of its actions, by
    name (docs/controller.md, "Running on a robot")."""

    position: tuple[float, ...]
    velocity: tuple[float, ...]
    heading: float = 0.0
    acceleration: tuple[float, ...] | None = None
    sensors: Mapping[str, bool] = field(default_factory=dict)
    done: Mapping[str, bool] = field(default_factory=dict)

    @property
    def state(self) -> State:
        return State(tuple(self.position), tuple(self.velocity), self.heading, self.acceleration)


@dataclass(frozen=True)
class Obstacle(Agent):
    """A dynamic obstacle in view (docs/controller.md, "Running on a robot"): its centre `position` (m)
    and `velocity` (m/s) in the map's frame, the `radius` (m) of the circle, or in 3D of the cylinder
    of full `height`, that holds its body (grown by what its sensing may be off by), and `epsilon`
    (m), a further margin kept around it (for an obstacle that runs this planner, its tracking bound).
    Not `cooperative` unless it runs this planner too: the robots then take the whole avoidance on
    themselves and keep the room they need to stop."""

    cooperative: bool = False


@dataclass(frozen=True)
class Observation:
    """One observation of the world at `time` (s): every robot, the dynamic obstacles in view
    (`Obstacle`s, or any `agents.Agent`; `cooperative` ones avoid the robots too) and the global sensors."""

    time: float
    robots: Mapping[str, RobotObservation]
    obstacles: Sequence[Agent] = ()
    sensors: Mapping[str, bool] = field(default_factory=dict)


# An observation is checked whole before anything of it is used (`Controller.validate`): one robot's
# bad value must not reach the planners of the others. The checks are a few comparisons per number and
# per name (one per numpy array), so that they cost little next to a planning step.

def _plain(x: object) -> str:
    """A value as the user wrote it (numpy scalars shown as the Python value they hold), cut short."""
    text = repr(x.item()) if isinstance(x, np.generic) else repr(x)
    return text if len(text) <= 60 else text[:57] + "..."


def _is_bool(x: object) -> bool:
    return type(x) is bool or isinstance(x, np.bool_)


LIMIT = 1e6   # m, m/s, m/s²: beyond it a value is a measuring fault, not a state (and squares stay far from overflow)


def _real(what: str, x: object, limit: float = math.inf) -> float:
    """`x` as a float if it is a finite real number (not a bool, not a string) of magnitude at most `limit`."""
    t = type(x)
    if not (t is float or t is int) and (isinstance(x, (bool, np.bool_)) or not isinstance(x, numbers.Real)):
        raise ControllerError(f"{what} = {_plain(x)} is not a real number")
    try:
        value = float(x)
    except OverflowError:             # an int beyond the range of floats
        value = math.inf
    if not math.isfinite(value):
        raise ControllerError(f"{what} = {_plain(x)} is not finite")
    if abs(value) > limit:
        raise ControllerError(f"{what} = {_plain(x)} is out of range (beyond ±{limit:.0e})".replace("e+0", "e"))
    return value


def _vector(what: str, v: object, dimension: int, map_name: str) -> None:
    """`v` is `dimension` finite real numbers (a tuple, a list or a one-dimensional numpy array)."""
    if isinstance(v, np.ndarray):
        if v.shape != (dimension,):
            raise ControllerError(f"{what} has shape {v.shape}; map `{map_name}` is {dimension}D: give "
                                  f"{dimension} numbers")
        if v.dtype.kind in "iuf":
            bad = ~(np.abs(v) <= LIMIT)
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                _real(f"{what}[{i}]", v[i], LIMIT)
            return
    elif not isinstance(v, (tuple, list)):
        raise ControllerError(f"{what} = {_plain(v)} is not a sequence of {dimension} numbers")
    if len(v) != dimension:
        raise ControllerError(f"{what} = {_plain(v)} has {len(v)} value{'s' if len(v) != 1 else ''}; "
                              f"map `{map_name}` is {dimension}D: give {dimension} numbers")
    for i, x in enumerate(v):
        _real(f"{what}[{i}]", x, LIMIT)


def _choices(name: object, known: Sequence[str], kind: str) -> str:
    """`(did you mean 'x' or 'y'? <kind>: a, b)` for an unknown name (up to three close matches)."""
    close = difflib.get_close_matches(name, known, n=3) if isinstance(name, str) else []
    close.sort(key=lambda k: (-difflib.SequenceMatcher(None, name, k).ratio(), known.index(k)))   # ties: as known
    hint = f"did you mean {' or '.join(map(repr, close))}? " if close else ""
    return f" ({hint}{kind}: {', '.join(known)})" if known else f" (there are no {kind})"


def _flags(where: str, attr: str, flags: object, known: Sequence[str], kind: str, kinds: str) -> None:
    """`flags` maps names among `known` to bools (Python's or numpy's; nothing else counts as one)."""
    if not isinstance(flags, Mapping):
        raise ControllerError(f"{where}{attr} = {_plain(flags)} is not a mapping of names to bools")
    for name, value in flags.items():
        if name not in known:
            raise ControllerError(f"{where}unknown {kind} {_plain(name)} in {attr}{_choices(name, known, kinds)}")
        if not _is_bool(value):
            raise ControllerError(f"{where}{attr}[{_plain(name)}] = {_plain(value)} is not a bool")


def _adopted(value: Any, cls: type) -> Any:
    """`value` as a `cls` when it is one of the same-named dataclass with the same fields from another
    copy of this runtime (each package carries one, and rmc has its own), so that an observation
    built with `rmc.runtime` steps a package's controller; anything else unchanged."""
    if isinstance(value, cls) or type(value).__name__ != cls.__name__ or not dataclasses.is_dataclass(value):
        return value
    names = [f.name for f in dataclasses.fields(cls)]
    if [f.name for f in dataclasses.fields(value)] != names:
        return value
    return cls(**{name: getattr(value, name) for name in names})


def _own(obs: Any) -> Any:
    """An observation whose parts (robots, obstacles) made by another copy of the runtime are made
    again with this one's classes (`_adopted`); the same object when none is."""
    obs = _adopted(obs, Observation)
    if not isinstance(obs, Observation):
        return obs
    robots, obstacles = obs.robots, obs.obstacles
    if isinstance(robots, Mapping) and any(type(o) is not RobotObservation for o in robots.values()):
        robots = {name: _adopted(o, RobotObservation) for name, o in robots.items()}
    if (isinstance(obstacles, (list, tuple)) and any(not isinstance(o, Agent) for o in obstacles)):
        obstacles = [_adopted(_adopted(o, Obstacle), Agent) for o in obstacles]
    if robots is obs.robots and obstacles is obs.obstacles:
        return obs
    return replace(obs, robots=robots, obstacles=obstacles)


def _obstacle(what: str, o: object, dimension: int, map_name: str) -> None:
    if not isinstance(o, Agent):
        raise ControllerError(f"{what} = {_plain(o)} is not an Agent (give an Obstacle(position, velocity, radius))")
    _vector(f"{what}.position", o.position, dimension, map_name)
    _vector(f"{what}.velocity", o.velocity, dimension, map_name)
    if _real(f"{what}.radius", o.radius, LIMIT) <= 0:
        raise ControllerError(f"{what}.radius = {_plain(o.radius)} is not positive")
    for name in ("height", "epsilon"):
        value = getattr(o, name)
        if _real(f"{what}.{name}", value, LIMIT) < 0:
            raise ControllerError(f"{what}.{name} = {_plain(value)} is negative")
    if not _is_bool(o.cooperative):
        raise ControllerError(f"{what}.cooperative = {_plain(o.cooperative)} is not a bool")


@dataclass(frozen=True, eq=False)
class RobotCommand:
    """For one robot: the reference velocity to track, the region it is in and the one it heads for,
    the point it steers to, its active actions, and the planner's status ("ok" or "braking").
    `heading` (unicycles at rest, braking): turn on the spot toward this heading (rad, world frame)
    instead of tracking the velocity; None otherwise."""

    velocity: np.ndarray
    region: str
    target: str
    waypoint: np.ndarray
    actions: tuple[str, ...]
    status: str
    reason: str = ""
    planner_ms: float = 0.0
    heading: float | None = None


@dataclass
class DeadlockEvent:
    """A sensed deadlock: when, which robots, where they were and where they headed, the input it
    raised (None when the spec has none: no deadlock resolution), whether the strategy answered, how
    many times it was sensed again while it lasted, and when its robots became slow (`onset`: the
    sensor's dwell began; `time` is when the dwell ended)."""

    time: float
    robots: tuple[str, ...]
    regions: tuple[str, ...]
    targets: tuple[str, ...]
    input: str | None
    answered: bool
    repeats: int = 0
    onset: float | None = None


@dataclass(frozen=True)
class Violation:
    """An environment assumption broken by an observed step; `answered`: the strategy went on."""

    time: float
    text: str
    where: str
    answered: bool


@dataclass(frozen=True, eq=False)
class Commands:
    """The controller's answer to one observation."""

    time: float
    robots: Mapping[str, RobotCommand]
    state: int
    stepped: bool
    deadlock: DeadlockEvent | None = None
    violations: tuple[Violation, ...] = ()
    late: bool = False           # the observation came more than 1.5 planning periods after the last one

    def __getitem__(self, robot: str) -> RobotCommand:
        return self.robots[robot]


# ------------------------------------------------------------------------------ the controller

class Controller:
    """Steps the strategy and plans every robot's motion (see the module docstring).

    `seed` fixes the planners' symmetry-breaking perturbation; `planner` and `sensing` override the
    package's settings; `stutter_period` is the time between discrete steps while inputs stay the same.
    """

    def __init__(self, data: str | Path | Package, *, seed: int = 0, planner: Settings | None = None,
                 sensing: SensingSettings | None = None, stutter_period: float = STUTTER_PERIOD):
        self.package = data if isinstance(data, Package) else Package.load(data)
        pkg = self.package
        self.workspace = pkg.workspace
        self.automaton = pkg.automaton
        self.settings = replace(planner or pkg.planner, seed=seed)
        self.stutter_period = stutter_period
        self.robots = tuple(r.name for r in pkg.robots)
        # the boundary's bounding box bounds every planning step; what lies inside it but outside the
        # regions (and the static obstacles) comes from `navigable` step by step
        bounds = geometry.halfspaces(geometry.bounding_box(self.workspace.boundary))
        self.planners = {r.name: LocalPlanner(r.model, ((), bounds), replace(self.settings, seed=seed * 7919 + i))
                         for i, r in enumerate(pkg.robots)}
        self.waypoints = _waypoints(self.workspace, max(p.dilated_radius for p in self.planners.values()),
                                    max(p.dilated_half_height for p in self.planners.values()))
        self.blocked = navigable.Blocked(self.workspace)
        self.sensor = DeadlockSensor(
            {r.name: r.model.max_speed for r in pkg.robots}, {r.name: r.model.radius for r in pkg.robots},
            singles={r.name: r.blocked for r in pkg.robots if r.blocked},
            pairs={(a, b): x for a, b, x in pkg.pairs}, settings=sensing or pkg.sensing)
        self.state: int | None = None
        self.inputs: dict[str, Any] = {}
        self.regions: dict[str, str] = {}
        self._last_step = -math.inf
        self._broken: set[str] = set()
        self.events: list[DeadlockEvent] = []
        self._open: dict[tuple[str, ...], DeadlockEvent] = {}   # the last event of each robot set
        self._held: tuple[Detection, float] | None = None       # the raised input and until when it stays up
        self._holding: set[str] = set()     # staying robots that reached their anchor and hold where they are
        self.violations: list[Violation] = []
        self.time: float | None = None               # of the last observation taken
        self.outside: set[str] = set()               # robots now outside every region
        # robots whose last command was passive-safety braking: they keep no reciprocal share of the
        # avoidance, so the others take all of it (`_plan`)
        self._braked: frozenset[str] = frozenset()
        self.late_steps = 0                          # observations that came late (`Commands.late`)
        self._names = {r.name: (tuple(s for s, _v in r.sensors), tuple(x for x, _on, _d in r.actions))
                       for r in pkg.robots}
        self.timing = dict.fromkeys(PHASES, 0.0)     # seconds spent in each phase of `step`, summed
        self._distances: tuple[bytes | None, np.ndarray] = (None, np.zeros(0))   # the last point's, by region

    def __repr__(self) -> str:
        """The mission, its map and regions, each robot's model, region, target and active actions, and
        the strategy's state (one line each)."""
        pkg, ws, a = self.package, self.workspace, self.automaton
        names = [r.name for r in ws.regions]
        shown = ", ".join(names[:12]) + (f", … ({len(names) - 12} more)" if len(names) > 12 else "")
        lines = [f"<Controller of mission {pkg.manifest.get('mission', '?')!r}: map {ws.name!r} "
                 f"({ws.dimension}D), regions {shown}"]
        out = self.outputs()
        for r in pkg.robots:
            if self.state is None:
                where = f"starts in {r.start}" if r.start else "starts in any region"
            else:
                where = f"in {self.regions[r.name]}, sent to {out[r.target]}"
                if r.name in self.outside:
                    where += ", now outside every region"
            actions = [name for name, on, _done in r.actions if out.get(on)]
            where += f", active: {', '.join(actions)}" if actions else ""
            lines.append(f"  robot {r.name} ({r.model.name}, radius {r.model.radius:g} m, "
                         f"top speed {r.model.max_speed:g} m/s): {where}")
        if self.state is None:
            lines.append(f"  strategy: {len(a):,} states, not started (step it with an Observation)>")
        else:
            goal = f", pursuing goal {int(a.goal[self.state]) + 1} of {a.goals}"
            lines.append(f"  strategy: state {self.state} of {len(a):,}{goal}; last observation at "
                         f"t = {self.time:g} s>")
        return "\n".join(lines)

    # ---------------------------------------------------------------------------- helpers

    def tracker(self, robot: str, **options: Any) -> Tracker:
        """The low-level controller that turns this robot's reference velocities into its drive's
        commands (`tracking.Tracker`; `options`: its `timeout`)."""
        if robot not in self._names:
            raise ControllerError(f"unknown robot {_plain(robot)}" + _choices(robot, self.robots, "robots of this mission"))
        return Tracker(self.package.robot(robot).model, **options)

    def start_position(self, robot: str) -> np.ndarray:
        """Where a robot waits in its start region (its anchor), for simulations."""
        r = self.package.robot(robot)
        return self.waypoints.anchors[r.start or self.workspace.regions[0].name].copy()

    def outputs(self) -> dict[str, Any]:
        """The strategy's current outputs by variable (empty before the first step)."""
        if self.state is None:
            return {}
        a = self.automaton
        return {a.variables[k].name: a.variables[k].value(a.values[self.state, k]) for k in a.outputs}

    def _sense_region(self, robot: RobotSpec, position: Sequence[float]) -> str | None:
        """The region a robot is in: where its centre is, once it is `HYSTERESIS` deep in it (or a
        quarter of the region's depth, for thin regions), so that a robot on a boundary does not
        flicker between two regions. None when its centre is in no region (after the first step;
        at the first step that is an error: the controller cannot start)."""
        seen = self.workspace.locate(position)
        current = self.regions.get(robot.name)
        if current is None:
            if seen is None:
                raise ControllerError(f"robot {robot.name} at {_point(position)} "
                                      f"is in no region of map `{self.workspace.name}`")
            return seen
        if seen is None:
            return None           # outside every region: `_excursions`
        if seen == current:
            return current
        depth = float(geometry.boundary_distances(self.workspace.region(seen).shape, position)[0])
        return seen if depth >= min(HYSTERESIS, 0.25 * self.waypoints.depth_of(seen)) else current

    def _inputs(self, obs: Observation, regions: Mapping[str, str], detection: Detection | None) -> dict[str, Any]:
        pkg = self.package
        values: dict[str, Any] = {}
        for r in pkg.robots:
            o = obs.robots[r.name]
            values[r.region] = regions[r.name]
            for name, var in r.sensors:
                values[var] = bool(o.sensors.get(name, False))
            for name, _on, done in r.actions:
                values[done] = bool(o.done.get(name, False))
            if r.blocked:
                values[r.blocked] = False
        for name, var in pkg.sensors:
            values[var] = bool(obs.sensors.get(name, False))
        for _a, _b, x in pkg.pairs:
            values[x] = False
        if detection is not None and detection.input is not None:
            values[detection.input] = True
        elif self._held is not None:
            values[self._held[0].input] = True
        return values

    def _excursions(self, obs: Observation, seen: Mapping[str, str | None]) -> tuple[Violation, ...]:
        """Robots that left every region at this step (each excursion reported once, when it begins);
        `outside` becomes the robots now outside."""
        new = []
        for r in self.robots:
            if seen[r] is not None:
                self.outside.discard(r)
            elif r not in self.outside:
                self.outside.add(r)
                new.append(Violation(obs.time, f"{r} is outside every region of map `{self.workspace.name}` at "
                                     f"{_point(obs.robots[r].position)}", "region sensing", False))
        self.violations.extend(new)
        return tuple(new)

    def _step_holding(self, now: Mapping[str, Any], inputs: dict[str, Any]) -> tuple[dict[str, Any], int | None]:
        """The inputs and the successor while a deadlock input is held up. The hold is the executor's,
        not the environment's, so the input falls when an assumption forbids it in the state reached
        since (a `never` one names the input's value, not its rise: it would count as a violation on
        every step it stays up) or when the strategy has no answer with it up."""
        down = dict(inputs)
        down[self._held[0].input] = False
        monitor = self.package.monitor
        if not (monitor.broken(now, inputs) and not monitor.broken(now, down)):
            nxt = self.automaton.successor(self.state, inputs)
            if nxt is not None:
                return inputs, nxt
        self._held = None
        return down, self.automaton.successor(self.state, down)

    def _report(self, time: float, broken: list[Assumption], answered: bool) -> tuple[Violation, ...]:
        """Violations that begin at this step (an assumption broken again and again counts once)."""
        texts = {a.text for a in broken}
        new = tuple(Violation(time, a.text, a.where, answered) for a in broken if a.text not in self._broken)
        self._broken = texts
        self.violations.extend(new)
        return new

    # ---------------------------------------------------------------------------- stepping

    def validate(self, obs: Observation) -> None:
        """Raise ControllerError, naming the robot (or obstacle) and the field, unless `obs` is one this
        controller can take: every robot of the mission and no other, positions and velocities (and
        accelerations, when given) of the map's dimension in finite real numbers, finite headings,
        sensors and action completions of known names given as bools, obstacles as `Agent`s with
        finite values and a positive radius, and a finite time no earlier than the last observation's
        (the same time again is allowed). Changes nothing.

        Parts made with another copy of the runtime (`rmc.runtime`'s classes given to a package's
        controller, which runs on the package's own copy) are taken as this copy's."""
        self._checked(obs)

    def _checked(self, obs: Observation) -> Observation:
        """`validate`; the observation in this copy's classes (`_own`)."""
        obs = _own(obs)
        if not isinstance(obs, Observation):
            raise ControllerError(f"observation: expected an Observation, not {type(obs).__name__}")
        n, map_name = self.workspace.dimension, self.workspace.name
        time = _real("observation: time", obs.time)
        if self.time is not None and time < self.time:
            raise ControllerError(f"observation: time = {_plain(obs.time)} is before the last observation's "
                                  f"{self.time!r}: time must not go back")
        robots = obs.robots
        if not isinstance(robots, Mapping):
            raise ControllerError(f"observation: robots = {_plain(robots)} is not a mapping of robot names to "
                                  "RobotObservation")
        extra = next((r for r in robots if r not in self._names), None)
        if extra is not None:
            raise ControllerError(f"observation: unknown robot {_plain(extra)}"
                                  + _choices(extra, self.robots, "robots of this mission"))
        missing = [r for r in self.robots if r not in robots]
        if missing:
            raise ControllerError("observation: no state for robot" + ("s " if len(missing) > 1 else " ")
                                  + ", ".join(missing))
        for name in self.robots:
            o = robots[name]
            what = f"observation: robot {name}"
            if not isinstance(o, RobotObservation):
                raise ControllerError(f"{what}: expected a RobotObservation, not {type(o).__name__}")
            _vector(f"{what}: position", o.position, n, map_name)
            _vector(f"{what}: velocity", o.velocity, n, map_name)
            _real(f"{what}: heading", o.heading)
            if o.acceleration is not None:
                _vector(f"{what}: acceleration", o.acceleration, n, map_name)
            sensors, actions = self._names[name]
            _flags(f"{what}: ", "sensors", o.sensors, sensors, "sensor", f"sensors of {name}")
            _flags(f"{what}: ", "done", o.done, actions, "action", f"actions of {name}")
        _flags("observation: ", "sensors", obs.sensors, tuple(s for s, _v in self.package.sensors), "global sensor",
               "global sensors")
        if isinstance(obs.obstacles, (str, bytes, Mapping)) or not isinstance(obs.obstacles, Sequence):
            raise ControllerError(f"observation: obstacles is a {type(obs.obstacles).__name__}, not a sequence of "
                                  "Agents")
        for i, x in enumerate(obs.obstacles):
            label = getattr(x, "name", "")
            _obstacle(f"observation: obstacles[{i}]" + (f" ({label!r})" if label else ""), x, n, map_name)
        return obs

    def step(self, obs: Observation) -> Commands:
        """Take one observation (checked first by `validate`: nothing of a rejected one is used) and
        answer every robot's command."""
        t0 = _time.perf_counter()
        obs = self._checked(obs)
        late = self.time is not None and obs.time - self.time > 1.5 * self.settings.dt
        self.late_steps += late
        self.time = float(obs.time)
        pkg, a = self.package, self.automaton
        seen = {r.name: self._sense_region(r, obs.robots[r.name].position) for r in pkg.robots}
        excursions = self._excursions(obs, seen)
        regions = {r: s if s is not None else self.regions[r] for r, s in seen.items()}
        moved = {r for r in self.robots if r in self.regions and regions[r] != self.regions[r]}
        if moved:       # a deadlock of a robot that changed region is over
            self._open = {k: e for k, e in self._open.items() if not moved & set(k)}
        if self._held is not None and (moved & set(self._held[0].robots) or obs.time >= self._held[1] - 1e-9):
            self._held = None
        out = self.outputs()
        detection = None
        if self.outside:
            # the strategy cannot be told where an outside robot is: hold its state (no discrete step,
            # no deadlock sensing, whose dwell timers start again once every robot is back) and keep
            # that robot's last region
            for r in self.robots:
                self.sensor.reset(r)
            self.regions = regions
            self.timing["sensing"] += _time.perf_counter() - t0
            return Commands(obs.time, self._plan(obs, regions), self.state, False, None, excursions, late)
        if self.state is not None:
            speeds = {r: float(np.linalg.norm(obs.robots[r].velocity)) for r in self.robots}
            positions = {r: obs.robots[r].position for r in self.robots}
            moving = {r.name: out[r.target] != regions[r.name] for r in pkg.robots}
            detection = self.sensor.update(obs.time, positions, speeds, moving)
            if detection is not None and detection.input is not None and self._held is not None:
                if detection.input == self._held[0].input:
                    detection = None     # the held input is still up: the same deadlock, being answered
                else:
                    self._held = None    # one deadlock input at a time: a new one replaces the held one
        t1 = _time.perf_counter()
        self.timing["sensing"] += t1 - t0
        inputs = self._inputs(obs, regions, detection)
        stepped = False
        violations: tuple[Violation, ...] = ()
        event = None
        if self.state is None:
            broken = pkg.monitor.broken_initially(inputs)
            first = a.initial_state(inputs)
            if first is None:
                why = "; ".join(b.text for b in broken) or "the strategy has no initial state for them"
                raise ControllerError(f"cannot start: the observed inputs {_show(inputs)} are not a start the "
                                      f"mission allows ({why})")
            self.state, stepped = first, True
        elif inputs != self.inputs or obs.time - self._last_step >= self.stutter_period - 1e-9:
            now = a.valuation(self.state)
            if detection is None and self._held is not None:
                inputs, nxt = self._step_holding(now, inputs)
            else:
                nxt = a.successor(self.state, inputs)
            if nxt is None and detection is not None and detection.input is not None:
                # the strategy cannot answer this deadlock (a red transition): go on without it
                event = self._event(obs.time, detection, regions, out, answered=False)
                inputs[detection.input] = False
                detection = None
                nxt = a.successor(self.state, inputs)
            broken = pkg.monitor.broken(now, inputs)
            violations = self._report(obs.time, broken, nxt is not None)
            if nxt is None:
                # no answer: carry on from a state of the strategy that matches what is observed (every
                # state of the strategy is winning), keeping the goal it pursued when one matches
                matching = a.states_with(inputs, int(a.goal[self.state]))
                if len(matching):
                    nxt = int(matching[0])
            if nxt is not None:
                self.state, stepped = nxt, True
        if detection is not None:
            event = self._event(obs.time, detection, regions, out,
                                answered=detection.input is not None and stepped)
            if event.answered and detection.input is not None:
                # the input stays up a while: a robot allowed to wait for the deadlock to pass (the
                # dead-end variant) waits that long instead of one step
                self._held = (detection, obs.time + self.sensor.settings.hold)
        if stepped:
            self._last_step = obs.time
            self.inputs = inputs
        self.regions = regions
        self.timing["strategy"] += _time.perf_counter() - t1
        return Commands(obs.time, self._plan(obs, regions), self.state, stepped, event, violations, late)

    def _event(self, time: float, d: Detection, regions, out, *, answered: bool) -> DeadlockEvent:
        """Record a sensed deadlock. A detection of the same robots in the same regions, heading for the
        same targets, with no region change since the last one, is that deadlock still going on: it
        counts as a repeat of the last event, not as a new one."""
        pkg = self.package
        e = DeadlockEvent(time, d.robots, tuple(regions[r] for r in d.robots),
                          tuple(out[pkg.robot(r).target] for r in d.robots), d.input, answered, onset=d.onset)
        last = self._open.get(d.robots)
        if last is not None and (last.regions, last.targets) == (e.regions, e.targets):
            last.repeats += 1
            last.answered = last.answered or answered
            return last
        self.events.append(e)
        self._open[d.robots] = e
        return e

    # ---------------------------------------------------------------------------- motion

    def _agent(self, name: str, o: RobotObservation) -> Agent:
        p = self.planners[name]
        return Agent(tuple(o.position), tuple(o.velocity), p.model.radius, p.model.height, p.settings.epsilon,
                     True, name)

    def _plan(self, obs: Observation, regions: Mapping[str, str]) -> dict[str, RobotCommand]:
        """Every robot's command. A robot outside every region is stopped (zero reference velocity,
        status braking); the others avoid it as an obstacle that does not cooperate, and so they avoid
        a robot that was braking at the last step: the reciprocal half of the avoidance (Sect. 5.1)
        holds only between robots that follow their planner, and a braking robot does not (a robot
        behind one that braked in a passage, keeping its half, ran into it)."""
        out = self.outputs()
        pkg = self.package
        agents = {r: self._agent(r, obs.robots[r]) for r in self.robots}
        for r in self.outside | self._braked:
            agents[r] = replace(agents[r], cooperative=False)
        cooperative = [o for o in obs.obstacles if o.cooperative]
        others = [o for o in obs.obstacles if not o.cooperative]
        commands = {}
        for r in pkg.robots:
            o = obs.robots[r.name]
            planner = self.planners[r.name]
            region, target = regions[r.name], out[r.target]
            p = np.asarray(o.position, dtype=float)
            actions = tuple(name for name, on, _done in r.actions if out[on])
            if r.name in self.outside:
                commands[r.name] = RobotCommand(np.zeros(p.size), region, target, p, actions, BRAKING,
                                                f"stopped: outside every region of map `{self.workspace.name}`")
                continue
            t0 = _time.perf_counter()
            aim = self._hold(r.name, region, target, p, self.waypoints.aim(region, target, p))
            t1 = _time.perf_counter()
            static = self.static_pieces(planner, p, region, target)
            neighbours = [agents[n] for n in self.robots if n != r.name] + cooperative
            obstacles = []
            if others:       # the table of stopping distances is built on first use, only where needed
                room = planner.stopping_distance(o.velocity)
                obstacles = [replace(x, radius=x.radius + room, height=x.height + 2 * room * (p.size == 3))
                             for x in others]
            away = self._away(planner, p, region, target)
            t2 = _time.perf_counter()
            cmd = planner.step(o.state, aim, neighbours, obstacles, static=static, away=away)
            timing = self.timing
            timing["planner"] += _time.perf_counter() - t2
            timing["route"] += t1 - t0
            timing["pieces"] += t2 - t1
            for stage in ("motion", "iris", "agents", "qp"):
                timing[stage] += cmd.timing.get(stage + "_ms", 0.0) * 1e-3
            commands[r.name] = RobotCommand(cmd.velocity, region, target, aim, actions, cmd.status, cmd.reason,
                                            cmd.timing.get("total_ms", 0.0), cmd.heading)
        self._braked = frozenset(n for n, c in commands.items() if c.status == BRAKING and n not in self.outside)
        return commands

    def _hold(self, robot: str, region: str, target: str, p: np.ndarray, aim: np.ndarray) -> np.ndarray:
        """Where a robot steers: `aim`, except for a staying robot that came within `HOLD_IN` of its
        region's anchor: it holds where it is (zero preferred velocity), until pushed `HOLD_OUT` from
        it. Steering for the anchor itself, a unicycle circles it for ever."""
        if target != region:
            self._holding.discard(robot)
            return aim
        gap = float(np.linalg.norm(p - aim))
        if robot in self._holding and gap > HOLD_OUT:
            self._holding.discard(robot)
        elif gap < HOLD_IN:
            self._holding.add(robot)
        return p.copy() if robot in self._holding else aim

    def static_pieces(self, planner: LocalPlanner, p: np.ndarray, region: str, target: str) -> list[np.ndarray]:
        """The static obstacles of one planning step near p: the space outside the region an agent is
        in, the one it heads for, and every region its dilated shape overlaps (`navigable`)."""
        allowed = {region, target} | self._touched(p, _reach(planner, p))
        ext = planner.local_extent
        return self.blocked.pieces(sorted(allowed), p - ext, p + ext)

    def _away(self, planner: LocalPlanner, p: np.ndarray, region: str,
              target: str) -> list[tuple[np.ndarray, float]]:
        """For each region that the robot is neither in nor sent to and that its centre could reach
        within a step (closer than ε plus one step at top speed): the unit vector n away from it (minus
        the gradient of its signed distance at p) and the speed s toward it from which the robot can
        still stop ε short of it (`approach_speed`). The planner keeps n·u ≥ −s, so that avoiding an
        agent along a boundary does not carry the robot's centre into a third region (a move the
        strategy's environment assumptions rule out: from α toward β the robot ends in α or β), while
        a robot whose way to its target runs toward that region (a quadrotor above the opening in the
        floor, over the ground floor) still moves on. Only regions that near: a robot whose shape
        merely overlaps one (a quadrotor under the floor above) must stay free to move along it."""
        s = planner.settings
        near = s.epsilon + planner.model.max_speed * s.dt
        h = 1e-4
        probes = np.vstack([p[None, :], p + np.vstack([np.eye(p.size), -np.eye(p.size)]) * h])
        out = []
        for name in sorted(self._touched(p, near) - {region, target}):
            shape = self.workspace.region(name).shape
            d = geometry.boundary_distances(shape, probes)
            grad = (d[1:1 + p.size] - d[1 + p.size:]) / (2 * h)
            norm = float(np.linalg.norm(grad))
            if norm > 1e-9:
                out.append((-grad / norm, approach_speed(-float(d[0]) - s.epsilon, planner.model.max_acceleration,
                                                         s.dt)))
        return out

    def _touched(self, p: np.ndarray, reach: float) -> set[str]:
        """Regions within `reach` of the robot's centre: never an obstacle while the robot overlaps them."""
        key = p.tobytes()
        if self._distances[0] != key:       # static_pieces and _away ask for the same point in turn
            self._distances = (key, self.workspace.index.distances(p))
        return {name for name, d in zip(self.workspace.region_names, self._distances[1].tolist()) if d > -reach}


def _reach(planner: LocalPlanner, p: np.ndarray) -> float:
    """How far from its centre an agent's dilated shape reaches (its radius, or the half diagonal of
    its cylinder in 3D)."""
    return planner.dilated_radius if p.size == 2 else math.hypot(planner.dilated_radius, planner.dilated_half_height)


_WAYPOINTS: dict[tuple[str, float, float], Waypoints] = {}


def _waypoints(workspace: Workspace, clearance: float, half_height: float) -> Waypoints:
    """Waypoints depend only on the map and the sizes: built once per process (a 3D map takes seconds)."""
    key = (workspace.dumps(), clearance, half_height)
    if key not in _WAYPOINTS:
        _WAYPOINTS[key] = Waypoints(workspace, clearance, half_height)
    return _WAYPOINTS[key]


def approach_speed(room: float, max_acceleration: float, dt: float) -> float:
    """The highest speed toward a boundary `room` away from which a robot can still stop before it,
    braking at `max_acceleration` one planning period `dt` late: the s ≥ 0 with s·dt + s²/(2a) = room
    (kinematic: the closed loop lags and travels farther, `LocalPlanner.stopping_distance`, but
    entering a third region breaks an assumption the strategy recovers from, unlike a collision); 0
    when there is no room."""
    if room <= 0:
        return 0.0
    a = max_acceleration
    return a * (math.sqrt(dt * dt + 2 * room / a) - dt)


def _show(values: Mapping[str, Any]) -> str:
    return "{" + ", ".join(f"{k}={v}" for k, v in sorted(values.items())) + "}"


def _point(position: Sequence[float]) -> str:
    return "(" + ", ".join(f"{round(float(x), 3):g}" for x in position) + ")"
