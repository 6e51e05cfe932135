"""Where a robot aims while the strategy holds it in a region or sends it to a neighbouring one.

The strategy speaks of regions; the local planner needs a point (DESIGN.md §9). Per region an
*anchor*, its deepest sampled point (where a robot waits; depth is the distance to the region's
boundary and to the static obstacles); per adjacent pair (α, β) a *doorway*: the
*entry*, the point of β nearest to α among those at least `clearance` deep (or half of β's depth when
β is thinner), and the *exit*, the point of α equally deep nearest to the entry. A robot in α sent to β
aims at the entry once the straight line to it stays in α ∪ β, else at the exit first, so it crosses
into β through the shared boundary and never through a third region.

Points are chosen among a deterministic grid of `SAMPLES` points per axis of each region's bounding box
(ties broken by the distance to the region's anchor, then by grid order), so they depend only on the
map and the clearance.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable

import numpy as np

from . import geometry
from .workspace import Workspace

SAMPLES = 17          # grid points per axis of a region's bounding box
LINE_SAMPLES = 24     # points checked along a straight line of sight


@dataclass(frozen=True)
class Doorway:
    exit: np.ndarray    # in the region left
    entry: np.ndarray   # in the region entered


def _grid(shape: geometry.Shape) -> np.ndarray:
    box = geometry.bounding_box(shape)
    lo, hi = np.array(box.lo), np.array(box.hi)
    axes = [np.linspace(a, b, SAMPLES + 2)[1:-1] for a, b in zip(lo, hi)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(lo))


def _closest(points: np.ndarray, score: np.ndarray, tiebreak: np.ndarray, resolution: float) -> np.ndarray:
    """The point of least score (scores within `resolution` tie), ties to the least `tiebreak`."""
    order = np.lexsort((tiebreak, np.round(score / resolution)))
    return points[order[0]]


class Waypoints:
    """Anchors and doorways of a workspace for robots that need `clearance` (dilated radius) around
    them."""

    def __init__(self, workspace: Workspace, clearance: float):
        self.workspace = workspace
        self.clearance = float(clearance)
        self._samples: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self.anchors: dict[str, np.ndarray] = {}
        for r in workspace.regions:
            P = _grid(r.shape)
            depth = geometry.boundary_distances(r.shape, P)
            for o in workspace.obstacles:       # depth in free space: static obstacles count as walls
                depth = np.minimum(depth, -geometry.boundary_distances(o.shape, P))
            inside = depth > 0
            if not inside.any():
                raise ValueError(f"region `{r.name}` is too thin to hold a sample point")
            P, depth = P[inside], depth[inside]
            centre = np.mean(geometry.vertices(geometry.bounding_box(r.shape)), axis=0)
            self.anchors[r.name] = _closest(P, -depth, np.linalg.norm(P - centre, axis=1), self._step(r.shape))
            self._samples[r.name] = (P, depth)
        self.doorways: dict[tuple[str, str], Doorway] = {}
        for a, neighbours in workspace.adjacency:
            for b in neighbours:
                entry = self._deep_point(b, lambda P: -geometry.boundary_distances(workspace.region(a).shape, P))
                exit_ = self._deep_point(a, lambda P: np.linalg.norm(P - entry, axis=1))
                self.doorways[(a, b)] = Doorway(exit_, entry)

    def _step(self, shape: geometry.Shape) -> float:
        """Scores closer than this tie (a quarter of the sampling step)."""
        return geometry.extent(shape) / (4 * SAMPLES)

    def _deep_point(self, region: str, distance) -> np.ndarray:
        P, depth = self._samples[region]
        need = min(self.clearance, 0.5 * float(depth.max()))
        P = P[depth >= need]
        return _closest(P, distance(P), np.linalg.norm(P - self.anchors[region], axis=1),
                        self._step(self.workspace.region(region).shape))

    def within(self, regions: Iterable[str], a: Any, b: Any) -> bool:
        """Whether the straight line from a to b stays in the union of `regions` (sampled)."""
        shapes = [self.workspace.region(r).shape for r in regions]
        t = np.linspace(0.0, 1.0, LINE_SAMPLES)[:, None]
        P = np.asarray(a, dtype=float) * (1 - t) + np.asarray(b, dtype=float) * t
        tol = self.workspace.tolerance
        inside = np.zeros(len(P), dtype=bool)
        for s in shapes:
            inside |= geometry.contains_points(s, P, tol)
        return bool(inside.all())

    def aim(self, region: str, target: str, position: Any) -> np.ndarray:
        """The point a robot in `region` heading for `target` steers to now."""
        if target == region:
            return self.anchors[region]
        door = self.doorways.get((region, target))
        if door is None:
            return self.anchors[target]        # not adjacent: the strategy never asks for this
        if self.within((region, target), position, door.entry):
            return door.entry
        return door.exit
