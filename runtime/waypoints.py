"""Where a robot steers while the strategy holds it in a region or sends it to a neighbouring one.

The strategy speaks of regions; the local planner needs a point (docs/controller.md). The map is sampled on
one grid over the boundary's bounding box, fine enough that every region holds at least
`LAYERS` grid layers across along each axis. A grid point *fits* when the robot's dilated shape (a disc
of radius `clearance`, or in 3D a cylinder of that radius and half-height `half_height`) centred there
lies in the union of the regions and outside the static obstacles, checked on the shape's outline; a
thin region (a floor opening) fits a robot whose body reaches into the regions beside it.

A fitting point is *roomy* when every grid point within `ROOM` times the clearance of it (across, in
plan) fits too: the shape fits there with that much more room, so a robot that strays from its
reference by its tracking bound is still clear of the walls.

- The *anchor* of a region: its fitting point deepest inside it (where a robot waits).
- The *entry* of a pair (α, β) of adjacent regions: the fitting point of β, at least one grid step
  inside it, nearest to α; a roomy one where β has roomy points.
- The *route* of (α, β): shortest paths over the fitting points whose centre lies in α ∪ β (grid
  neighbours, diagonals included) to β's entry, or for α = β, within α to its anchor. A step to or
  from a point that is not roomy costs `TIGHT` times its length, so routes pass a doorway through its
  middle and round a corner at a distance when there is room for it.

Routes keep a diagonal grid step away from third regions where they can, and the entry is the
candidate with the most room to them. `aim` follows the route from the grid point nearest the robot
up to `LOOKAHEAD` metres ahead, to the farthest point whose straight line from the robot stays in
α ∪ β on fitting points (so it never cuts a wall's corner; a goal where nothing fits is exempt), so
a robot in α sent to β goes round corners and through doorways and enters β through their shared
boundary, never through a third region. Everything depends only on the map and the sizes:
deterministic.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import geometry
from .workspace import Workspace

LAYERS = 3            # grid layers across every region, along each axis, at least
MAX_POINTS = 60_000   # grid points at most (the spacing grows to keep to it)
OUTLINE_SIDES = 12    # sides of the polygon around a robot's dilated disc checked for a fit
LOOKAHEAD = 0.8       # m along the route to the point the robot steers to, at most
SIGHT_SAMPLES = 6     # points checked on the straight line to it (it must stay in the route's regions)
_SIGHT = np.linspace(0.0, 1.0, SIGHT_SAMPLES)[1:, None]
ROOM = 0.5            # a roomy point has this many times the clearance of room beyond the fitting shape
TIGHT = 3.0           # cost factor of a route's step to or from a point that is not roomy


@dataclass(frozen=True)
class Route:
    """Shortest paths to a goal point over grid points: `next[i]` the following point (−1 at the
    goal or off the route), `cost[i]` the length left (inf off the route)."""

    goal: np.ndarray
    nodes: np.ndarray      # indices of the grid points on the route's graph
    next: np.ndarray
    cost: np.ndarray


def _closest(points: np.ndarray, score: np.ndarray, tiebreak: np.ndarray, resolution: float) -> int:
    """The index of the least score (scores within `resolution` tie), ties to the least `tiebreak`."""
    return int(np.lexsort((tiebreak, np.round(score / resolution)))[0])


class Waypoints:
    """Anchors, entries and routes of a workspace for robots of a given dilated size."""

    def __init__(self, workspace: Workspace, clearance: float, half_height: float = 0.0):
        self.workspace = workspace
        self.clearance = float(clearance)
        self.half_height = float(half_height)
        self._grid()
        names = workspace.region_names
        self.anchors: dict[str, np.ndarray] = {}
        for k, r in enumerate(workspace.regions):
            idx = self._in_region(k)
            centre = np.mean(geometry.vertices(geometry.bounding_box(r.shape)), axis=0)
            P = self.points[idx]
            best = _closest(P, -self.depth[idx], np.linalg.norm(P - centre, axis=1), self.step / 4)
            self.anchors[r.name] = P[best]
        self.entries: dict[tuple[str, str], np.ndarray] = {}
        self.routes: dict[tuple[str, str], Route] = {}
        for a, neighbours in workspace.adjacency:
            ka = names.index(a)
            self.routes[(a, a)] = self._route((ka,), self.anchors[a])
            for b in neighbours:
                kb = names.index(b)
                idx = self._in_region(kb, inside=True)
                clear = self._clear_of_others(idx, (ka, kb))
                idx = idx[clear] if clear.any() else idx
                idx = idx[self.roomy[idx]] if self.roomy[idx].any() else idx
                P = self.points[idx]
                away = -self.signed[ka, idx]
                best = _closest(P, away, -self._room(idx, (ka, kb)), self.step / 4)
                self.entries[(a, b)] = P[best]
                self.routes[(a, b)] = self._route((ka, kb), P[best])

    # ------------------------------------------------------------------------------ the grid

    def _grid(self) -> None:
        ws = self.workspace
        box = geometry.bounding_box(ws.boundary)
        lo, hi = np.array(box.lo, dtype=float), np.array(box.hi, dtype=float)
        n = lo.size
        thinnest = np.min([np.subtract(geometry.bounding_box(r.shape).hi, geometry.bounding_box(r.shape).lo)
                           for r in ws.regions], axis=0)
        spacing = np.minimum(thinnest / LAYERS, self.clearance / 2)
        counts = np.maximum(2, np.ceil((hi - lo) / spacing).astype(int))
        while np.prod(counts) > MAX_POINTS:
            counts = np.maximum(2, (counts * 0.9).astype(int))
        spacing = (hi - lo) / counts
        axes = [lo[i] + spacing[i] * (np.arange(counts[i]) + 0.5) for i in range(n)]
        self.shape = tuple(int(c) for c in counts)
        self.spacing = spacing
        self.lo = lo
        self.step = float(spacing.min())
        self.points = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, n)
        tol = ws.tolerance
        region = np.full(len(self.points), -1)
        depth = np.full(len(self.points), -np.inf)
        self.signed = np.empty((len(ws.regions), len(self.points)))   # signed distance to each region
        for k, r in enumerate(ws.regions):
            d = geometry.boundary_distances(r.shape, self.points)
            self.signed[k] = d
            hit = (region < 0) & (d >= -tol)
            region[hit] = k
            depth[hit] = d[hit]
        self.region = region
        self.depth = depth
        self.fits = (region >= 0) & self._fits(self.points)
        self.roomy = self._roomy()

    def _roomy(self) -> np.ndarray:
        """The fitting points whose grid points within ROOM × clearance across fit too (an erosion)."""
        from scipy.ndimage import binary_erosion

        room = ROOM * self.clearance
        reach = np.floor(room / self.spacing[:2] + 1e-9).astype(int)
        axes = [np.arange(-k, k + 1) for k in reach] + [np.zeros(1, dtype=int)] * (len(self.shape) - 2)
        offsets = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
        footprint = np.linalg.norm(offsets[..., :2] * self.spacing[:2], axis=-1) <= room + 1e-9
        grid = self.fits.reshape(self.shape)
        return binary_erosion(grid, structure=footprint, border_value=0).ravel()

    def _outline(self) -> np.ndarray:
        """Offsets of the points checked around a grid point: the centre and the polygon circumscribing
        the disc (3D: at the bottom, middle and top of the cylinder)."""
        from .iris import cylinder_points

        n = self.workspace.dimension
        ring = cylinder_points(np.zeros(n), self.clearance, self.half_height, OUTLINE_SIDES)
        if n == 3:     # the middle ring too: a slab thinner than the body must not slip between rings
            ring = np.vstack([ring, cylinder_points(np.zeros(n), self.clearance, 0.0, OUTLINE_SIDES)[:OUTLINE_SIDES]])
        return np.vstack([np.zeros(n), ring])

    def _fits(self, P: np.ndarray) -> np.ndarray:
        ws = self.workspace
        offsets = self._outline()
        Q = (P[:, None, :] + offsets[None, :, :]).reshape(-1, P.shape[1])
        tol = ws.tolerance
        free = np.zeros(len(Q), dtype=bool)
        for r in ws.regions:
            box = geometry.bounding_box(r.shape)
            near = ~free & np.all((Q >= np.array(box.lo) - tol) & (Q <= np.array(box.hi) + tol), axis=1)
            if near.any():
                free[near] = geometry.contains_points(r.shape, Q[near], tol)
        for o in ws.obstacles:
            hit = np.flatnonzero(free)
            if len(hit):
                free[hit] = ~geometry.contains_points(o.shape, Q[hit], 0.0)
        return free.reshape(len(P), len(offsets)).all(axis=1)

    def _in_region(self, k: int, inside: bool = False) -> np.ndarray:
        """Grid points of region k where a robot fits (all of its points when none fits); with `inside`,
        at least a grid step deep when there are such, so that a robot there is sensed in it."""
        idx = np.flatnonzero(self.region == k)
        if len(idx) == 0:
            raise ValueError(f"region `{self.workspace.regions[k].name}` holds no grid point")
        fit = idx[self.fits[idx]]
        idx = fit if len(fit) else idx
        if inside:
            deep = idx[self.depth[idx] >= min(self.step, 0.5 * float(self.depth[idx].max()))]
            idx = deep if len(deep) else idx
        return idx

    def _room(self, idx: np.ndarray, regions: tuple[int, ...]) -> np.ndarray:
        """Distance from grid points to the nearest region other than `regions` (inf when none)."""
        others = [k for k in range(len(self.workspace.regions)) if k not in regions]
        if not others:
            return np.full(len(idx), np.inf)
        return np.min(-self.signed[np.ix_(others, idx)], axis=0)

    def _clear_of_others(self, idx: np.ndarray, regions: tuple[int, ...]) -> np.ndarray:
        """Grid points more than a diagonal grid step from every other region: a robot's centre on
        the way between them does not touch a third region."""
        return self._room(idx, regions) > float(np.linalg.norm(self.spacing))

    # ------------------------------------------------------------------------------ routes

    def _route(self, regions: tuple[int, ...], goal: np.ndarray) -> Route:
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import dijkstra

        member = np.isin(self.region, regions) & self.fits
        clear = member.copy()
        clear[member] = self._clear_of_others(np.flatnonzero(member), regions)
        if clear.any():
            member = clear
        nodes = np.flatnonzero(member)
        local = np.full(len(self.points), -1)
        local[nodes] = np.arange(len(nodes))
        grid = np.arange(len(self.points)).reshape(self.shape)
        rows, cols, lengths = [], [], []
        n = len(self.shape)
        for off in itertools.product((-1, 0, 1), repeat=n):
            if off <= (0,) * n:          # each undirected edge once: offsets after zero in order
                continue
            src = grid[tuple(slice(max(0, -o), s - max(0, o)) for o, s in zip(off, self.shape))]
            dst = grid[tuple(slice(max(0, o), s - max(0, -o)) for o, s in zip(off, self.shape))]
            src, dst = src.ravel(), dst.ravel()
            ok = member[src] & member[dst]
            rows.append(local[src[ok]])
            cols.append(local[dst[ok]])
            tight = ~(self.roomy[src[ok]] & self.roomy[dst[ok]])
            lengths.append(float(np.linalg.norm(np.array(off) * self.spacing)) * np.where(tight, TIGHT, 1.0))
        if len(nodes) == 0:
            return Route(goal, nodes, np.zeros(0, dtype=int), np.zeros(0))
        r, c, w = np.concatenate(rows), np.concatenate(cols), np.concatenate(lengths)
        graph = coo_matrix((np.concatenate([w, w]), (np.concatenate([r, c]), np.concatenate([c, r]))),
                           shape=(len(nodes), len(nodes))).tocsr()
        start = int(np.argmin(np.linalg.norm(self.points[nodes] - goal, axis=1)))
        cost, pred = dijkstra(graph, indices=start, return_predecessors=True)
        return Route(goal, nodes, np.where(pred >= 0, pred, -1), cost)

    def aim(self, region: str, target: str, position: Any) -> np.ndarray:
        """The point a robot in `region` heading for `target` (itself when staying) steers to now."""
        route = self.routes.get((region, target))
        p = np.asarray(position, dtype=float)
        if route is None:
            return self.anchors[target]        # not adjacent: the strategy never asks for this
        reach = np.isfinite(route.cost)
        if not reach.any():
            return route.goal
        candidates = np.flatnonzero(reach)
        i = int(candidates[np.argmin(np.linalg.norm(self.points[route.nodes[candidates]] - p, axis=1))])
        ahead = [i]
        travelled = 0.0
        while route.next[ahead[-1]] >= 0 and travelled < LOOKAHEAD:
            j = int(route.next[ahead[-1]])
            travelled += float(np.linalg.norm(self.points[route.nodes[j]] - self.points[route.nodes[ahead[-1]]]))
            ahead.append(j)
        points = [route.goal if route.next[k] < 0 else self.points[route.nodes[k]] for k in ahead]
        # the farthest of them seen from p along a straight line through the route's regions only
        allowed = {region, target}
        t = _SIGHT
        Q = np.vstack([p * (1 - t) + q * t for q in points])
        located = self._locate(Q).reshape(len(points), -1)
        # (a goal where the robot does not fit, in a region too tight for any fitting point, is exempt)
        clear = self.fits[self._nearest(Q)].reshape(len(points), -1).all(axis=1)
        clear |= ~self.fits[self._nearest(np.asarray(points))]
        names = self.workspace.region_names
        ok = clear & np.array([all(k >= 0 and names[k] in allowed for k in row) for row in located])
        best = int(np.flatnonzero(ok)[-1]) if ok.any() else 0
        return points[best]

    def _locate(self, Q: np.ndarray) -> np.ndarray:
        """The region index of each point (first in map order), −1 for none."""
        out = np.full(len(Q), -1)
        index = self.workspace.index
        tol = index.tolerance
        boxes = index.in_boxes(Q, tol) if len(index.boxes) else None
        for k, r in enumerate(self.workspace.regions):
            free = out < 0
            if free.any():
                if index.is_box[k]:         # a box's test is exact per point: all of them at once
                    out[free & boxes[index.slot[k]]] = k
                else:
                    hit = geometry.contains_points(r.shape, Q[free], tol)
                    out[np.flatnonzero(free)[hit]] = k
        return out

    # ------------------------------------------------------------------------------ queries

    def depth_of(self, region: str) -> float:
        """The greatest depth of a grid point inside the region."""
        k = self.workspace.region_names.index(region)
        return float(self.depth[self.region == k].max())

    def sample(self, region: str, rng: np.random.Generator) -> np.ndarray:
        """A random grid point of the region where a robot fits, a grid step deep."""
        idx = self._in_region(self.workspace.region_names.index(region), inside=True)
        return self.points[int(idx[int(rng.integers(len(idx)))])].copy()

    def fitting(self, point: Any) -> bool:
        """Whether a robot fits at the grid point nearest `point`."""
        return bool(self.fits[self._nearest(np.asarray(point, dtype=float)[None, :])[0]])

    def _nearest(self, Q: np.ndarray) -> np.ndarray:
        """The index of the grid point nearest each point (clipped to the grid)."""
        i = np.clip(np.floor((Q - self.lo) / self.spacing).astype(int), 0, np.array(self.shape) - 1)
        return np.ravel_multi_index(tuple(i.T), self.shape)

