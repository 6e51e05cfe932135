"""What the simulator measures of a run, with the true shapes: the surface distance of two agents,
collisions between them and with the map (`Contacts`), and whether a deadlock event was resolved
(`resolution`). Definitions in the package docstring."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from .. import geometry
from ..controller import Controller


class Kind(enum.Enum):
    """What an agent of the world is: robots and dynamic obstacles are told apart by this, never by name."""

    ROBOT = "robot"
    OBSTACLE = "obstacle"


@dataclass(frozen=True)
class Body:
    """An agent's true shape at one instant: its centre, radius and (3D) half height."""

    name: str
    kind: Kind
    position: np.ndarray
    radius: float
    half_height: float


def separation(p: np.ndarray, q: np.ndarray, r1: float, r2: float, h1: float, h2: float) -> float:
    """Surface distance between two agents' true shapes (negative when they overlap)."""
    if p.size == 2:
        return float(np.linalg.norm(p - q)) - r1 - r2
    horizontal = float(np.linalg.norm(p[:2] - q[:2])) - r1 - r2
    vertical = abs(float(p[2] - q[2])) - h1 - h2
    return max(horizontal, vertical)


FOOTPRINT_SIDES = 32   # points around a robot's true disc (or cylinder) checked against the map


def footprint(p: np.ndarray, radius: float, half_height: float) -> np.ndarray:
    """The centre and points on the boundary of the robot's true shape (the disc or cylinder itself,
    not a polygon around it: between two points the disc bulges out by r (1 − cos(π/32)) < 0.5% r)."""
    from ..iris import cylinder_points

    inscribed = radius * math.cos(math.pi / FOOTPRINT_SIDES)   # cylinder_points circumscribes
    return np.vstack([p, cylinder_points(p, inscribed, half_height, FOOTPRINT_SIDES)])


def outside_free(ctl: Controller, points: np.ndarray) -> bool:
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


def watched_pairs(bodies: Sequence[Body]) -> list[tuple[Body, Body]]:
    """The pairs of agents whose clearance counts: every pair but two dynamic obstacles (among
    themselves they are not the robots' business)."""
    return [(a, b) for i, a in enumerate(bodies) for b in bodies[i + 1:]
            if not (a.kind is Kind.OBSTACLE and b.kind is Kind.OBSTACLE)]


class Contacts:
    """Collisions (each contact once, while it lasts), static collisions of the robots and the least
    clearance, instant by instant (`observe`), with a record of each contact."""

    def __init__(self, ctl: Controller):
        self.ctl = ctl
        self.collisions = 0
        self.static_collisions = 0
        self.min_clearance = math.inf
        self.contacts: list[dict[str, Any]] = []      # each collision: when, which two agents, how deep
        self._touching: set[tuple[str, str]] = set()
        self._outside: set[str] = set()

    def observe(self, t: float, bodies: Sequence[Body]) -> None:
        for a, b in watched_pairs(bodies):
            gap = separation(a.position, b.position, a.radius, b.radius, a.half_height, b.half_height)
            self.min_clearance = min(self.min_clearance, gap)
            pair = (a.name, b.name)
            if gap < 0:
                if pair not in self._touching:
                    self.collisions += 1
                    self._touching.add(pair)
                    self.contacts.append({"time": round(t, 3), "agents": list(pair), "gap": round(gap, 4)})
            else:
                self._touching.discard(pair)
        for body in bodies:
            if body.kind is not Kind.ROBOT:
                continue
            if outside_free(self.ctl, footprint(body.position, body.radius, body.half_height)):
                if body.name not in self._outside:
                    self.static_collisions += 1
                    self._outside.add(body.name)
                    self.contacts.append({"time": round(t, 3), "agents": [body.name, "static"],
                                          "position": [round(float(x), 3) for x in body.position]})
            else:
                self._outside.discard(body.name)


def resolution(event: dict, regions: dict[str, list[str]], targets: dict[str, list[str]], window: float,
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
