"""Deadlock sensing for the executor (docs/controller.md, "The executor"; Sect. 4.1 of the paper).

A robot is *stuck* when the strategy sends it to another region and its speed stays below a threshold
(a fraction of its top speed) for a dwell time. Two stuck robots closer than a distance (between their
surfaces) are in *pairwise* deadlock (input x^ij); so are a stuck robot and any slow robot as close:
one the strategy holds in its region is in its way, and only the pairwise input lets the strategy
move it (Eq. (4): one of the two reacts; a held robot reacts by leaving); one whose own dwell started
again (it was just reported, or it queues behind the first) blocks it as much. A stuck robot alone
is in *singleton* deadlock (x^i, which exists only with `dynamic obstacles`). The sensor reports
rising edges: one event per detection, after which the robots' dwell timers start again, so a robot
that stays stuck is reported again one dwell later. At most one event per update (the environment
assumption "at most one deadlock input at a time"); others wait for the next update.

>>> s = DeadlockSensor({"a": 1.0}, {"a": 0.2}, singles={"a": "a.blocked"}, pairs={})
>>> [s.update(t, {"a": (0.0, 0.0)}, {"a": 0.0}, {"a": True}) for t in (0.0, 1.0, 2.0, 3.0)]
[None, None, None, Detection(robots=('a',), input='a.blocked', onset=0.0)]
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np


@dataclass(frozen=True)
class SensingSettings:
    speed_fraction: float = 0.1   # stuck below this fraction of the robot's top speed
    dwell: float = 3.0            # ... for this long (s)
    distance: float = 1.0         # two stuck robots closer than this (surface to surface, m) block each other
    hold: float = 5.0             # s a raised input stays up (unless a robot of it changes region first)


@dataclass(frozen=True)
class Detection:
    robots: tuple[str, ...]
    input: str | None             # the deadlock input to raise; None when the spec has none for it
    onset: float = field(default=0.0, compare=False)   # when the robots became slow (the dwell began)


class DeadlockSensor:
    """`max_speeds` and `radii` by robot; `singles` the singleton input of each robot that has one;
    `pairs` the pairwise input of each (first, second) robot pair."""

    def __init__(self, max_speeds: Mapping[str, float], radii: Mapping[str, float], *,
                 singles: Mapping[str, str], pairs: Mapping[tuple[str, str], str],
                 settings: SensingSettings = SensingSettings()):
        self.robots = tuple(max_speeds)
        self.max_speeds = dict(max_speeds)
        self.radii = dict(radii)
        self.singles = dict(singles)
        self.pairs = {tuple(sorted(k)): v for k, v in pairs.items()}
        self.settings = settings
        self._slow_since: dict[str, float | None] = {r: None for r in self.robots}

    def reset(self, robot: str, time: float | None = None) -> None:
        """Start a robot's dwell timer again (after it was redirected, or when it moves)."""
        self._slow_since[robot] = time

    def update(self, time: float, positions: Mapping[str, object], speeds: Mapping[str, float],
               moving: Mapping[str, bool]) -> Detection | None:
        """One sensing step at `time`: `moving[r]` says whether the strategy sends r to another region."""
        s = self.settings
        stuck = []
        slow = {r: speeds[r] < s.speed_fraction * self.max_speeds[r] for r in self.robots}
        for r in self.robots:
            if not (moving[r] and slow[r]):
                self._slow_since[r] = None
                continue
            if self._slow_since[r] is None:
                self._slow_since[r] = time
            if time - self._slow_since[r] >= s.dwell - 1e-9:
                stuck.append(r)
        if not stuck:
            return None

        def close(a: str, b: str) -> bool:
            gap = float(np.linalg.norm(np.subtract(positions[a], positions[b]))) - self.radii[a] - self.radii[b]
            return gap < s.distance

        def pair(a: str, b: str, onset: float) -> Detection:
            for r in (a, b):
                if self._slow_since[r] is not None:
                    self._slow_since[r] = time
            return Detection(tuple(sorted((a, b), key=self.robots.index)), self.pairs.get(tuple(sorted((a, b)))),
                             onset)

        for i, a in enumerate(stuck):
            for b in stuck[i + 1:]:
                if close(a, b):
                    return pair(a, b, min(self._slow_since[a], self._slow_since[b]))
        for a in stuck:
            for b in self.robots:
                if b != a and slow[b] and close(a, b):
                    return pair(a, b, self._slow_since[a])
        a = stuck[0]
        onset = self._slow_since[a]
        self._slow_since[a] = time
        return Detection((a,), self.singles.get(a), onset)
