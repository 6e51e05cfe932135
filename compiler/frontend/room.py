"""Room for a robot in the regions of a 2D map: the largest disc that fits in each region, clear of
walls (the space outside every region), static obstacles and the boundary's bounding box, for the
check that a robot fits where it must go (E0406, W0407 in `lower`). The criterion is the runtime's:
the planner keeps the robot's disc grown by its tracking margin out of all of them."""

from __future__ import annotations

import numpy as np

from ...runtime import geometry as geo
from ...runtime.geometry.planar import segment_distances
from ...runtime.workspace import Workspace


class Room:
    """How much room a robot's disc finds in each region of a 2D workspace.

    The planner keeps a robot's disc (grown by its tracking margin) out of the walls (the space
    outside every region), the static obstacles and the outside of the boundary's bounding box; the
    disc may reach into any region (`runtime.navigable`, `runtime.controller`). So a region fits a
    disc of radius c when some point of it has clearance D >= c: D is the distance to the boundary of
    the union of the regions (their edges less the parts two regions share, up to the map's
    tolerance), to the obstacles and to the bounding box's sides. D is 1-Lipschitz.

    `fits` first tries the region's centroid and centre against the region's own boundary and the
    obstacles (enough for every region that is not narrow); otherwise it runs a branch and bound
    over cells of the region's bounding box: a cell whose centre has clearance D and half-diagonal
    δ holds no point of clearance c when D + δ < c, and no point of the region when its centre is
    farther than δ from it. A fit is found, or every cell is pruned (no fit), or cells get smaller
    than `_PRECISION` or too many (then the region counts as fitting: only proven misfits are
    reported)."""

    _PRECISION = 1e-4        # m: the smallest cell side, and the slack of the comparison
    _MAX_CELLS = 20_000      # cells per level at most

    def __init__(self, workspace: Workspace):
        self.ws = workspace
        self.tol = workspace.tolerance
        box = geo.bounding_box(workspace.boundary)
        self.lo, self.hi = np.array(box.lo), np.array(box.hi)
        boxes = [geo.bounding_box(o.shape) for o in workspace.obstacles]
        self.obstacle_lo = np.array([b.lo for b in boxes]).reshape(-1, 2)
        self.obstacle_hi = np.array([b.hi for b in boxes]).reshape(-1, 2)
        self._walls: tuple[np.ndarray, np.ndarray] | None = None
        self._memo: dict[tuple[str, float], tuple[bool, float]] = {}

    def fits(self, region: str, radius: float) -> tuple[bool, float]:
        """Whether a disc of `radius` fits in `region`, and the most clearance found there."""
        key = (region, radius)
        if key not in self._memo:
            self._memo[key] = self._fits(self.ws.region(region).shape, radius)
        return self._memo[key]

    def _fits(self, shape: geo.Shape, radius: float) -> tuple[bool, float]:
        slack = max(self.tol, self._PRECISION)
        box = geo.bounding_box(shape)
        lo, hi = np.array(box.lo), np.array(box.hi)
        reach = radius + float(np.linalg.norm(hi - lo))
        obstacles = [self.ws.obstacles[k].shape for k in np.flatnonzero(np.all(
            (self.obstacle_lo <= hi + reach) & (self.obstacle_hi >= lo - reach), axis=1)).tolist()]
        P = np.array([geo.centroid(shape), (lo + hi) / 2])
        D = np.minimum(geo.boundary_distances(shape, P), self._clearance(P, obstacles, None))
        if D.max() >= radius - slack:
            return True, float(D.max())
        A, B = self.walls()
        near = np.all((np.minimum(A, B) <= hi + reach) & (np.maximum(A, B) >= lo - reach), axis=1)
        walls = (A[near], B[near])
        extent = hi - lo
        side = max(float(extent.min()), float(extent.max()) / 64, self._PRECISION)
        counts = np.maximum(1, np.ceil(extent / side).astype(int))
        half = extent / counts / 2
        axes = [lo[k] + half[k] * (2 * np.arange(counts[k]) + 1) for k in range(2)]
        C = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 2)
        best = 0.0
        while True:
            depth = geo.boundary_distances(shape, C)
            D = self._clearance(C, obstacles, walls)
            inside = depth >= -self.tol
            if inside.any():
                best = max(best, float(D[inside].max()))
                if best >= radius - slack:
                    return True, best
            delta = float(np.linalg.norm(half))
            keep = (depth >= -delta) & (D + delta >= radius - slack)
            if not keep.any():
                return False, best
            if delta < self._PRECISION or 4 * int(keep.sum()) > self._MAX_CELLS:
                return True, best
            half = half / 2
            offsets = np.array([[-1, -1], [-1, 1], [1, -1], [1, 1]]) * half
            C = (C[keep][:, None, :] + offsets[None, :, :]).reshape(-1, 2)

    def _clearance(self, P: np.ndarray, obstacles: list[geo.Shape],
                   walls: tuple[np.ndarray, np.ndarray] | None) -> np.ndarray:
        """Distance from each point to the bounding box's sides, the obstacles (0 inside one) and,
        when given, the walls' segments."""
        D = np.minimum(P - self.lo, self.hi - P).min(axis=1)
        for o in obstacles:
            D = np.minimum(D, np.maximum(-geo.boundary_distances(o, P), 0.0))
        if walls is not None and len(walls[0]):
            D = np.minimum(D, segment_distances(P, *walls).min(axis=1))
        return D

    def walls(self) -> tuple[np.ndarray, np.ndarray]:
        """The boundary of the union of the regions, as segments A[k]B[k]: the regions' edges without
        the parts that lie on another region's edge (within the tolerance). Built on first use."""
        if self._walls is None:
            self._walls = _union_boundary([r.shape for r in self.ws.regions], self.tol)
        return self._walls


def _union_boundary(shapes: list[geo.Shape], tol: float) -> tuple[np.ndarray, np.ndarray]:
    """The edges of non-overlapping 2D shapes, less the parts two of them share: where an edge of
    another shape lies along it (both ends within `tol` of its line), the stretch between their
    projections is inside the union."""
    from .maps import near_box_pairs

    rings = [geo.vertices(s) for s in shapes]
    A = np.concatenate([r for r in rings]).reshape(-1, 2)
    B = np.concatenate([np.roll(r, -1, axis=0) for r in rings]).reshape(-1, 2)
    owner = np.concatenate([np.full(len(r), k) for k, r in enumerate(rings)])
    d = B - A
    length2 = np.einsum("ij,ij->i", d, d)
    real = length2 > tol * tol
    A, B, owner, d, length2 = A[real], B[real], owner[real], d[real], length2[real]
    covered: dict[int, list[tuple[float, float]]] = {}
    for i, j in near_box_pairs(np.minimum(A, B), np.maximum(A, B), tol):
        if owner[i] == owner[j]:
            continue
        rel = {(e, f): np.array([A[f], B[f]]) - A[e] for e, f in ((i, j), (j, i))}
        off = {(e, f): float(np.max(np.abs(r[:, 0] * d[e, 1] - r[:, 1] * d[e, 0]))) / np.sqrt(length2[e])
               for (e, f), r in rel.items()}
        if min(off.values()) > tol:
            continue            # not along each other
        for (e, f), r in rel.items():
            t = np.clip(r @ d[e] / length2[e], 0.0, 1.0)
            if t.max() > t.min():
                covered.setdefault(e, []).append((float(t.min()), float(t.max())))
    starts, ends = [], []
    for e in range(len(A)):
        rest, at = [], 0.0
        for t0, t1 in sorted(covered.get(e, ())):
            if t0 > at:
                rest.append((at, t0))
            at = max(at, t1)
        if at < 1.0:
            rest.append((at, 1.0))
        scale = float(np.sqrt(length2[e]))
        for t0, t1 in rest:
            if (t1 - t0) * scale > tol:
                starts.append(A[e] + t0 * d[e])
                ends.append(A[e] + t1 * d[e])
    return np.array(starts).reshape(-1, 2), np.array(ends).reshape(-1, 2)
