"""The local planner of Sect. 5: one collision-free reference velocity per robot and step.

    LocalPlanner(model, map, settings).step(state, goal, neighbours, obstacles) -> Command

Per step: the preferred velocity ū toward the goal (capped so the robot can stop there), the repulsive
correction, the motion set R̂(z, ε) (`models`), the free-space set F(p, ε) from Algorithm 2 (`iris`),
one velocity-obstacle half-plane per neighbour and dynamic obstacle (`agents`), and the QP of Eq. (7)
(`qp`). If the QP is infeasible (or the robot's dilated shape is not free), the command is passive-safety
braking (Sect. 6): the last feasible reference velocity, scaled down so the robot comes to rest within
the stopping time, reported in `Command.status`.

The planner is deterministic: a step is a function of its inputs, the settings (including `seed`, which
fixes the small perturbation of ū that breaks symmetric head-on encounters) and the previous steps
(the warm-start ellipsoid, the last feasible velocity and the step counter).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Any, Sequence

import numpy as np

from . import agents as ag
from . import iris
from . import models as md
from . import qp
from .agents import Agent
from .models import RobotModel, State

FEASIBLE = "ok"
BRAKING = "braking"
AT_REST = 0.01                       # a unicycle slower than this fraction of its top speed may turn on the spot
TURN_STEP = math.pi / 8              # the headings a unicycle at rest tries when Eq. (7) is infeasible
STOPPING_STEPS = 100                 # planning periods a braking robot is followed for at most (`_stopping_table`)
STOPPING_SPEEDS = 16                 # speeds in the table of stopping distances


@dataclass(frozen=True)
class Settings:
    tau: float = 2.0                 # horizon τ (s), longer than the time to stop
    epsilon: float = 0.1             # tracking bound ε (m)
    omega: float = 0.5               # ω: weight of ‖u − v‖² in Eq. (7)
    dt: float = 0.1                  # planning period (s): braking decays over this step
    repulsion_distance: float = 0.3  # surface distance below which agents repel (m)
    repulsion_gain: float = 0.02
    local_extent: float | None = None  # half-size of the local box for IRIS (default: v_max τ + 2 r)
    perturbation: float = 0.01       # relative size of the deterministic perturbation of ū
    seed: int = 0


@dataclass(frozen=True, eq=False)
class Command:
    """`velocity` the reference velocity u*; `status` FEASIBLE or BRAKING (with `reason`); `active`
    labels of the constraints active at u* ("motion", "static", "speed", "agent:<name>"); `timing`
    in milliseconds per stage; `preferred` the corrected preferred velocity ū + repulsion; `heading`
    (a braking unicycle at rest only) the heading to turn to on the spot (`models.turn_in_place`)."""

    velocity: np.ndarray
    status: str
    active: tuple[str, ...] = ()
    timing: dict[str, float] = field(default_factory=dict)
    preferred: np.ndarray | None = None
    reason: str = ""
    region: iris.DirectedRegion | None = None
    heading: float | None = None       # braking unicycle at rest: turn on the spot toward this heading

    @property
    def braking(self) -> bool:
        return self.status == BRAKING


def _map_obstacles(space: Any, n: int) -> tuple[list[np.ndarray], tuple[np.ndarray, np.ndarray] | None]:
    """Vertex arrays of the map's static obstacles (convex parts) and its boundary's halfspaces."""
    if space is None:
        return [], None
    from . import geometry

    if isinstance(space, tuple) and len(space) == 2:        # (obstacles, bounds) given directly
        obs, bounds = space
        return [np.asarray(o, dtype=float).reshape(-1, n) for o in obs], bounds
    parts: list[np.ndarray] = []
    for o in space.obstacles:
        parts.extend(np.asarray(p, dtype=float) for p in geometry.convex_parts(o.shape))
    boundary = space.boundary
    if not geometry.is_convex(boundary):
        boundary = geometry.bounding_box(boundary)
    return parts, geometry.halfspaces(boundary)


def _check_finite(p: np.ndarray, v: np.ndarray, goal: Any, agents: Sequence[Agent]) -> None:
    """Refuse non-finite input: it would make every constraint NaN, and the step braking."""
    if not (np.isfinite(p).all() and np.isfinite(v).all() and np.isfinite(np.asarray(goal, dtype=float)).all()):
        raise ValueError(f"non-finite planner input: position {p.tolist()}, velocity {v.tolist()}, goal {goal}")
    for a in agents:
        if not (np.isfinite(np.asarray(a.position, dtype=float)).all()
                and np.isfinite(np.asarray(a.velocity, dtype=float)).all()
                and math.isfinite(a.radius) and math.isfinite(a.height) and math.isfinite(a.epsilon)):
            raise ValueError(f"non-finite agent `{a.name}`: position {a.position}, velocity {a.velocity}, "
                             f"radius {a.radius}")


class LocalPlanner:
    """Sect. 5 for one robot. `model` a RobotModel or a stdlib model name; `map` a Workspace, a pair
    (obstacle vertex arrays, (A, b) bounds), or None for open space."""

    def __init__(self, model: RobotModel | str, map: Any = None, settings: Settings | None = None):
        self.model = md.model(model) if isinstance(model, str) else model
        self.settings = settings or Settings()
        n = self.model.dimension
        self.obstacles, self.bounds = _map_obstacles(map, n)
        self._rng = np.random.default_rng(self.settings.seed)
        self._warm: iris.Polytope | None = None
        self._last: np.ndarray | None = None      # the last feasible reference velocity

    @property
    def dilated_radius(self) -> float:
        return self.model.radius + self.settings.epsilon

    @property
    def dilated_half_height(self) -> float:
        return self.model.half_height + self.settings.epsilon

    def preferred_velocity(self, position: np.ndarray, goal: Any) -> np.ndarray:
        """Toward the goal at full speed, slowing so that the robot can stop there."""
        m = self.model
        delta = np.asarray(goal, dtype=float) - position
        dist = float(np.linalg.norm(delta))
        if dist < 1e-9:
            return np.zeros_like(position)
        speed = min(m.max_speed, math.sqrt(2 * m.max_acceleration * dist) * 0.5, dist / self.settings.dt)
        return delta / dist * speed

    @property
    def local_extent(self) -> float:
        """Half-size of the box around the robot in which free space is computed."""
        return self.settings.local_extent or (self.model.max_speed * self.settings.tau + 2 * self.dilated_radius
                                              + 2 * self.dilated_half_height)

    def _local_bounds(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = p.size
        ext = self.local_extent
        A = np.vstack([np.eye(n), -np.eye(n)])
        b = np.concatenate([p + ext, ext - p])
        if self.bounds is not None:
            Ab, bb = self.bounds
            A = np.vstack([A, Ab])
            b = np.concatenate([b, bb])
        return A, b

    def step(self, state: State, goal: Any, neighbours: Sequence[Agent] = (),
             obstacles: Sequence[Agent] = (), static: Sequence[np.ndarray] | None = None,
             away: Sequence[tuple[np.ndarray, float]] = ()) -> Command:
        """One planning step toward `goal`. `static` replaces the map's static obstacles for this step
        (the executor passes the space outside the regions the robot may be in, `navigable`); `away`
        pairs (n, s) of a unit vector and a speed with n·u ≥ −s (the executor passes one per region the
        robot's centre is close to but is neither in nor sent to: it may move along it, and toward it
        only as fast as it can still stop short of it), dropped when they make Eq. (7) infeasible."""
        s = self.settings
        m = self.model
        t0 = time.perf_counter()
        p = np.asarray(state.position, dtype=float)
        # converted once for the look-ahead points and the retries below
        static_obstacles = iris.prepare(self.obstacles if static is None else list(static), p.size)
        v = np.asarray(state.velocity, dtype=float)
        others = list(neighbours) + [Agent(o.position, o.velocity, o.radius, o.height, o.epsilon, False, o.name)
                                     for o in obstacles]
        _check_finite(p, v, goal, others)
        pref = self.preferred_velocity(p, goal)
        if s.perturbation and np.linalg.norm(pref) > 0:
            pref = pref + s.perturbation * np.linalg.norm(pref) * self._rng.uniform(-1, 1, p.size)
        w = pref + ag.repulsion(p, m.radius, others, s.repulsion_distance, s.repulsion_gain)
        timing: dict[str, float] = {}

        t = time.perf_counter()
        motion = md.motion_set(m, state, s.epsilon)
        timing["motion_ms"] = (time.perf_counter() - t) * 1e3
        t = time.perf_counter()
        region = None
        bounds = self._local_bounds(p)
        recovering = False
        try:
            region = iris.directed_polytope(static_obstacles, bounds, p, pref, s.tau, self.dilated_radius,
                                            self.dilated_half_height, start=self._warm)
        except iris.SeedInObstacle:
            # the robot drifted (within ε) closer than r + ε: require only its true shape at p
            recovering = True
            try:
                region = iris.directed_polytope(static_obstacles, bounds, p, pref, s.tau, self.dilated_radius,
                                                self.dilated_half_height,
                                                at_p=(m.radius, m.half_height))
            except iris.SeedInObstacle as exc:
                timing["iris_ms"] = (time.perf_counter() - t) * 1e3
                return self._brake(v, f"no free region: {exc}", timing, w, t0)
        self._warm = region.polytope
        timing["iris_ms"] = (time.perf_counter() - t) * 1e3
        t = time.perf_counter()
        hp = ag.velocity_obstacle_constraints(p, v, self.dilated_radius, self.dilated_half_height, others, s.tau)
        timing["agents_ms"] = (time.perf_counter() - t) * 1e3
        if motion.empty:
            return self._brake(v, "no reference velocity keeps the tracking error within ε", timing, w, t0)
        away = [(np.asarray(n, dtype=float), float(speed)) for n, speed in away]
        G, h, labels = _constraints(motion, region, hp, others, away)
        t = time.perf_counter()
        res = qp.solve(v, w, s.omega, G, h)
        if not res.feasible and away:
            # keeping off a region yields to avoiding the agents: entering it breaks an assumption the
            # strategy recovers from, a collision nothing does
            away = []
            G, h, labels = _constraints(motion, region, hp, others)
            res = qp.solve(v, w, s.omega, G, h)
        if not res.feasible:
            # pinned between an agent and the walls with the margins of r + ε: try once more with the
            # robot's true shape in the free space and the velocity obstacles (the others keep theirs)
            try:
                free = region if recovering else iris.directed_polytope(
                    static_obstacles, bounds, p, pref, s.tau, self.dilated_radius, self.dilated_half_height,
                    at_p=(m.radius, m.half_height))
            except iris.SeedInObstacle:
                free = None
            if free is not None:
                hp = ag.velocity_obstacle_constraints(p, v, m.radius, m.half_height, others, s.tau)
                G, h, labels = _constraints(motion, free, hp, others, away)
                res, region = qp.solve(v, w, s.omega, G, h), free
                recovering = recovering or res.feasible
        if not res.feasible:
            heading = self._turn(state, region, hp, others, away, w)
            timing["qp_ms"] = (time.perf_counter() - t) * 1e3
            if heading is not None:
                cmd = self._brake(v, "turning in place: Eq. (7) is infeasible at this heading", timing, w, t0,
                                  region)
                return replace(cmd, heading=heading)
            return self._brake(v, "Eq. (7) is infeasible", timing, w, t0, region)
        timing["qp_ms"] = (time.perf_counter() - t) * 1e3
        x = self._slower(state, res.x, w, G, h, labels)
        self._last = x.copy()
        timing["total_ms"] = (time.perf_counter() - t0) * 1e3
        active = tuple(dict.fromkeys(labels[i] for i in res.active))
        return Command(x, FEASIBLE, active, timing, w,
                       reason="recovering: true shape required at p" if recovering else "", region=region)

    def _slower(self, state: State, x: np.ndarray, w: np.ndarray, G, h, labels) -> np.ndarray:
        """A unicycle asked (by `w`) to go slower than the QP's answer `x`, which slows it by less than
        half a period of braking (near rest its motion set holds no slower reference, and the robot
        would creep on at that speed): `x` shortened by one period of braking, toward the speed of
        `w`, when the tracking table bounds that reference within ε (`models.tracks_within`) and it
        keeps every other row of Eq. (7). Otherwise `x`."""
        m = self.model
        speed, wanted, now = (float(np.linalg.norm(a)) for a in (x, w, state.velocity))
        brake = m.max_acceleration * self.settings.dt
        if m.controller != "lqr_unicycle" or speed == 0 or wanted >= speed or speed < now - brake / 2:
            return x
        slower = x * (max(wanted, speed - brake) / speed)
        rest = np.array([label != "motion" for label in labels])
        if np.all(G[rest] @ slower <= h[rest] + 1e-9) and md.tracks_within(m, state, slower, self.settings.epsilon):
            return slower
        return x

    def _turn(self, state: State, region, hp, others, away, w) -> float | None:
        """For a unicycle at rest whose heading admits no reference of Eq. (7): the nearest heading
        (in steps of TURN_STEP) at which one would be feasible with the same free space and velocity
        obstacles, or None. Turning on the spot keeps a disc's footprint, so the turn is as safe as
        standing still; it is what frees a robot that stopped facing a wall inside its margin, where
        the motion set (no reference behind a unicycle at rest) leaves nothing that restores it."""
        m = self.model
        if m.controller != "lqr_unicycle" or float(np.linalg.norm(state.velocity)) > AT_REST * m.max_speed:
            return None
        zero = tuple(np.zeros(len(state.position)))
        for delta in _turns():
            heading = state.heading + delta
            motion = md.motion_set(m, replace(state, velocity=zero, heading=heading), self.settings.epsilon)
            if motion.empty:
                continue
            G, h, _ = _constraints(motion, region, hp, others, away)
            if qp.solve(np.zeros(len(zero)), w, self.settings.omega, G, h).feasible:
                return heading
        return None

    def _brake(self, v, reason, timing, w, t0, region=None) -> Command:
        """Passive safety: slow down along the last feasible reference, reaching rest within the
        stopping time v/a_max. Before any feasible step the robot's own velocity v takes its place:
        a robot that is moving is slowed down, never told to stop on the spot."""
        if self._last is None:
            self._last = np.array(v, dtype=float)
        self._last = _slowed(self._last, v, self.model.max_acceleration, self.settings.dt)
        timing["total_ms"] = (time.perf_counter() - t0) * 1e3
        return Command(self._last.copy(), BRAKING, (), timing, w, reason, region)

    def stopping_distance(self, velocity: Any) -> float:
        """How far from where it is the robot gets when, moving steadily at `velocity`, it starts
        braking one planning period from now (Sect. 6's passive safety, as `_brake` slows the
        reference), measured on its own closed loop: the tracking controller lags its reference, so
        this is about twice the kinematic v²/(2 a_max) + v·dt. The room a robot keeps to obstacles
        that may stop at any time. Interpolated in a table of speeds built once per model."""
        speeds, distances = _stopping_table(self.model, self.settings.dt)
        return float(np.interp(float(np.linalg.norm(velocity)), speeds, distances))


def _slowed(reference: np.ndarray, v: Any, max_acceleration: float, dt: float) -> np.ndarray:
    """One planning period of braking: `reference` shortened by a_max·dt. The slowing starts from the
    robot's own speed along it when that is lower (the robot lags behind a reference that was speeding
    up), so braking does not first spend steps above the speed actually reached."""
    speed = float(np.linalg.norm(reference))
    if speed == 0:
        return reference
    along = float(np.asarray(v, dtype=float) @ reference) / speed
    return reference * (max(0.0, min(speed, along) - max_acceleration * dt) / speed)


@lru_cache(maxsize=64)
def _stopping_table(model: RobotModel, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """`LocalPlanner.stopping_distance` at STOPPING_SPEEDS speeds from 0 to 1.5 v_max: the farthest
    the closed loop (`models.advance`) gets from steady motion (at rest attitude for a quadrotor) while
    it follows the braking reference, the first period still at full speed; the larger of a horizontal
    and (3D) a vertical motion."""
    n = model.dimension
    speeds = np.linspace(0.0, 1.5 * model.max_speed, STOPPING_SPEEDS)
    distances = np.zeros_like(speeds)
    for i, speed in enumerate(speeds):
        for axis in range(1 if n == 2 else 2):
            u = np.zeros(n)
            u[2 * axis] = speed
            z = State(tuple(np.zeros(n)), tuple(u), 0.0, tuple(np.zeros(n)) if n == 3 else None)
            for _ in range(STOPPING_STEPS):
                z, path = md.advance(model, z, u, dt)
                distances[i] = max(distances[i], float(np.max(np.linalg.norm(path, axis=1))))
                if not u.any() and float(np.linalg.norm(z.velocity)) < AT_REST * model.max_speed:
                    break
                u = _slowed(u, z.velocity, model.max_acceleration, dt)
    return speeds, distances


def _turns() -> list[float]:
    """Heading offsets to try, nearest first: ±TURN_STEP, ±2·TURN_STEP, …, π."""
    n = round(math.pi / TURN_STEP)
    return [sign * k * TURN_STEP for k in range(1, n + 1) for sign in ((1,) if k == n else (1, -1))]


def _constraints(motion, free, hp, others, away=()) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """The rows of Eq. (7): the motion set, the free-space polytope, one velocity-obstacle half-plane
    per agent, with the label of each row ("motion", "static", "agent:<name>"), and n·u ≥ −s for each
    (n, s) of `away` ("region")."""
    rows = [(motion.G, motion.h, "motion"), (free.G, free.h, "static")]
    rows += [(hp.G[j:j + 1], hp.h[j:j + 1], f"agent:{a.name or j}") for j, a in enumerate(others)]
    rows += [(-n[None, :], np.array([speed]), "region") for n, speed in away]
    G = np.vstack([r[0] for r in rows])
    h = np.concatenate([r[1] for r in rows])
    return G, h, [r[2] for r in rows for _ in range(len(r[1]))]
