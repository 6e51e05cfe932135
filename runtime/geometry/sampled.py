"""The approximate measures of anything that involves a `Mesh` (`interior_overlap`,
`outside_measure`): vertical lines on a deterministic jittered grid, each cut exactly against the
solids, integrated across the grid (see the package docstring for the error)."""

from __future__ import annotations

import numpy as np

from .base import _CHUNK
from .planar import cross
from .shapes import Mesh, Shape
from .queries import _depths, bounding_box, halfspaces, vertices


RAY_GRID = 64          # cells per axis of the vertical-line grid used for meshes
_LOCAL_GRID = 16       # cells per axis of the refinement grid around a witness vertex


def _grid(lo: np.ndarray, hi: np.ndarray, cells: int) -> tuple[np.ndarray, float]:
    """One jittered sample per cell of a cells×cells grid over [lo, hi] (x, y), and the cell area."""
    rng = np.random.default_rng(20150401)  # fixed: results are deterministic
    i, j = np.meshgrid(np.arange(cells), np.arange(cells), indexing="ij")
    jitter = rng.uniform(0.0, 1.0, size=(cells, cells, 2))
    frac = np.stack([i + jitter[..., 0], j + jitter[..., 1]], axis=-1).reshape(-1, 2) / cells
    size = hi - lo
    return lo + frac * size, float(size[0] * size[1]) / (cells * cells)


def _z_intervals(shape: Shape, xy: np.ndarray) -> list[list[tuple[float, float]]]:
    """For each vertical line (x, y), the z-intervals where it lies inside the shape."""
    if isinstance(shape, Mesh):
        return _mesh_z_intervals(shape.triangles, xy)
    A, b = halfspaces(shape)
    lower, upper = np.full(len(xy), -np.inf), np.full(len(xy), np.inf)
    ok = np.ones(len(xy), dtype=bool)
    rhs = b[None, :] - xy @ A[:, :2].T
    for k, az in enumerate(A[:, 2]):
        if az > 1e-12:
            upper = np.minimum(upper, rhs[:, k] / az)
        elif az < -1e-12:
            lower = np.maximum(lower, rhs[:, k] / az)
        else:
            ok &= rhs[:, k] >= 0
    return [[(lo, hi)] if good and lo < hi else [] for lo, hi, good in zip(lower, upper, ok)]


def _mesh_z_intervals(T: np.ndarray, xy: np.ndarray) -> list[list[tuple[float, float]]]:
    n = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    faces = np.abs(n[:, 2]) > 0
    T, n = T[faces], n[faces]
    out: list[list[tuple[float, float]]] = []
    rows = max(1, _CHUNK // (4 * max(1, len(T))))
    for s in range(0, len(xy), rows):
        Q = xy[s:s + rows]
        w = []
        for k in range(3):
            a, b = T[None, :, (k + 1) % 3, :2], T[None, :, (k + 2) % 3, :2]
            w.append(cross(a, b, Q[:, None, :]))
        area = w[0] + w[1] + w[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            l0, l1, l2 = w[0] / area, w[1] / area, w[2] / area
        hit = (l0 >= 0) & (l1 >= 0) & (l2 >= 0) & (area != 0)
        z = l0 * T[None, :, 0, 2] + l1 * T[None, :, 1, 2] + l2 * T[None, :, 2, 2]
        enter = n[:, 2] < 0  # an outward normal pointing down: going up, the line enters
        for r in range(len(Q)):
            sel = np.nonzero(hit[r])[0]
            if len(sel) == 0:
                out.append([])
                continue
            order = np.lexsort((~enter[sel], z[r, sel]))
            zs, steps = z[r, sel][order], np.where(enter[sel][order], 1, -1)
            pieces, depth, start = [], 0, 0.0
            for zk, step in zip(zs, steps):
                if depth <= 0 < depth + step:
                    start = zk
                elif depth > 0 >= depth + step and zk > start:
                    pieces.append((float(start), float(zk)))
                depth += step
            out.append(pieces)
    return out


def _intervals_length(I: list[tuple[float, float]]) -> float:
    return sum(h - l for l, h in I)


def _intervals_common(I: list[tuple[float, float]], J: list[tuple[float, float]]) -> float:
    total, i, j = 0.0, 0, 0
    while i < len(I) and j < len(J):
        lo, hi = max(I[i][0], J[j][0]), min(I[i][1], J[j][1])
        if hi > lo:
            total += hi - lo
        if I[i][1] < J[j][1]:
            i += 1
        else:
            j += 1
    return total


def _sampled_overlap_in(a: Shape, b: Shape, lo: np.ndarray, hi: np.ndarray, cells: int) -> float:
    if np.any(hi - lo <= 0):
        return 0.0
    xy, cell = _grid(lo, hi, cells)
    Ia, Ib = _z_intervals(a, xy), _z_intervals(b, xy)
    return cell * sum(_intervals_common(p, q) for p, q in zip(Ia, Ib) if p and q)


def _sampled_overlap(a: Shape, b: Shape, tol: float) -> float:
    ba, bb = bounding_box(a), bounding_box(b)
    lo = np.maximum(ba.lo, bb.lo)[:2]
    hi = np.minimum(ba.hi, bb.hi)[:2]
    estimate = _sampled_overlap_in(a, b, lo, hi, RAY_GRID)
    if estimate > 0:
        return estimate
    # No grid line met the overlap; a vertex of one solid deep inside the other still proves one.
    for p, q in ((a, b), (b, a)):
        V = vertices(p)
        depth = _depths(q, V)
        for k in np.nonzero(depth > tol)[0]:
            r = depth[k]
            local = _sampled_overlap_in(a, b, np.maximum(lo, V[k, :2] - r), np.minimum(hi, V[k, :2] + r),
                                        _LOCAL_GRID)
            if local > 0:
                return local
    return 0.0


def _sampled_outside(inner: Shape, outer: Shape) -> float:
    box = bounding_box(inner)
    lo, hi = np.array(box.lo[:2]), np.array(box.hi[:2])
    if np.any(hi - lo <= 0):
        return 0.0
    xy, cell = _grid(lo, hi, RAY_GRID)
    Ii, Io = _z_intervals(inner, xy), _z_intervals(outer, xy)
    return cell * sum(_intervals_length(p) - _intervals_common(p, q) for p, q in zip(Ii, Io) if p)
