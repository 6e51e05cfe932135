"""3D solids as outward-oriented triangle surfaces: convex hulls, closed-mesh checks, coplanar shared
areas, the volume of two convex solids' intersection (halfspaces around a Chebyshev centre),
point–triangle distances and winding numbers. Arrays in, arrays out."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .base import Degeneracy, Vector, _CHUNK, _frozen_array
from .planar import _clip_convex, _convex_area, _signed_area, segment_distances


class _Hull(NamedTuple):
    vertices: np.ndarray    # (k, 3) hull vertices, in input order
    triangles: np.ndarray   # (t, 3, 3) outward-oriented facets
    A: np.ndarray           # (m, 3) unit outward normals, one per distinct facet plane
    b: np.ndarray           # (m,)   A x <= b inside
    volume: float


def _signed_volume(T: np.ndarray) -> float:
    if len(T) == 0:
        return 0.0
    o = T[0, 0]
    return float(np.einsum("ij,ij->i", T[:, 0] - o, np.cross(T[:, 1] - o, T[:, 2] - o)).sum() / 6)


def _hull3(pts: tuple[Vector, ...]) -> tuple[_Hull | None, Degeneracy | None]:
    from scipy.spatial import ConvexHull, QhullError

    P = np.array(pts, dtype=float).reshape(-1, 3)
    distinct = len(np.unique(P, axis=0))
    if distinct < 4:
        return None, Degeneracy("few_points", f"has {distinct} distinct point{'s' * (distinct != 1)}, "
                                              "fewer than 4")
    try:
        hull = ConvexHull(P)
    except QhullError:
        return None, Degeneracy("empty", "has zero volume: its points lie in one plane")
    eq = hull.equations
    T = P[hull.simplices]
    n = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    flip = np.einsum("ij,ij->i", n, eq[:, :3]) < 0
    T[flip] = T[flip][:, ::-1]
    _, first = np.unique(np.round(eq, 9), axis=0, return_index=True)
    planes = eq[np.sort(first)]
    return _Hull(_frozen_array(P[np.sort(hull.vertices)]), _frozen_array(T),
                 _frozen_array(planes[:, :3]), _frozen_array(-planes[:, 3]), float(hull.volume)), None


def _mesh_problem(F: np.ndarray) -> str | None:
    directed = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    key = np.sort(directed, axis=1)
    uniq, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    open_edges = int(np.sum(counts == 1))
    if open_edges:
        return (f"is not closed: {open_edges} edge{'s' * (open_edges != 1)} border"
                f"{'s' * (open_edges == 1)} only one triangle")
    shared = int(np.sum(counts > 2))
    if shared:
        return f"is not a surface: {shared} edge{'s' * (shared != 1)} border more than two triangles"
    forward = (directed[:, 0] < directed[:, 1]).astype(int)
    if np.any(np.bincount(inverse.ravel(), weights=forward, minlength=len(uniq)) != 1):
        return "has triangles facing inconsistent ways"
    return None


def unit_normals(T: np.ndarray) -> np.ndarray:
    n = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    norm = np.linalg.norm(n, axis=1)
    return n / np.where(norm > 0, norm, 1.0)[:, None]


def _shared_area(Ta: np.ndarray, Tb: np.ndarray, tol: float) -> float:
    if len(Ta) == 0 or len(Tb) == 0:
        return 0.0
    na, nb = unit_normals(Ta), unit_normals(Tb)
    da, db = np.einsum("ij,ij->i", na, Ta[:, 0]), np.einsum("ij,ij->i", nb, Tb[:, 0])
    lo_a, hi_a, lo_b, hi_b = Ta.min(axis=1), Ta.max(axis=1), Tb.min(axis=1), Tb.max(axis=1)
    total = 0.0
    rows = max(1, _CHUNK // (3 * len(Tb)))
    for s in range(0, len(Ta), rows):
        sl = slice(s, s + rows)
        near = np.all((lo_a[sl, None] <= hi_b[None] + tol) & (lo_b[None] <= hi_a[sl, None] + tol), axis=2)
        near &= (na[sl] @ nb.T) < -0.5
        if not near.any():
            continue
        i, j = np.nonzero(near)
        i = i + s
        off_b = np.abs(np.einsum("kj,kvj->kv", na[i], Tb[j]) - da[i, None]).max(axis=1)
        off_a = np.abs(np.einsum("kj,kvj->kv", nb[j], Ta[i]) - db[j, None]).max(axis=1)
        keep = (off_a <= tol) & (off_b <= tol)
        for p, q in zip(i[keep], j[keep]):
            total += _coplanar_overlap(Ta[p], Tb[q], na[p])
    return total


def _plane_basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    helper = np.eye(3)[int(np.argmin(np.abs(n)))]
    u = np.cross(n, helper)
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


def _coplanar_overlap(ta: np.ndarray, tb: np.ndarray, n: np.ndarray) -> float:
    u, v = _plane_basis(n)
    pa = np.column_stack([ta @ u, ta @ v])
    pb = np.column_stack([tb @ u, tb @ v])
    if _signed_area(pa) < 0:
        pa = pa[::-1]
    if _signed_area(pb) < 0:
        pb = pb[::-1]
    return _convex_area(_clip_convex(pa, pb))


def _convex_overlap(ha: tuple[np.ndarray, np.ndarray], hb: tuple[np.ndarray, np.ndarray],
                    tol: float) -> float:
    """Volume of {A_a x <= b_a} ∩ {A_b x <= b_b}: Chebyshev centre by LP, then halfspace intersection."""
    from scipy.optimize import linprog
    from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError

    A = np.vstack([ha[0], hb[0]])
    b = np.concatenate([ha[1], hb[1]])
    norms = np.linalg.norm(A, axis=1)
    res = linprog(np.array([0.0, 0.0, 0.0, -1.0]), A_ub=np.column_stack([A, norms]), b_ub=b,
                  bounds=[(None, None)] * 3 + [(0.0, None)], method="highs")
    if res.status != 0 or res.x[3] <= 1e-12 * max(1.0, float(np.abs(b).max())):
        return 0.0
    try:
        hs = HalfspaceIntersection(np.column_stack([A, -b]), res.x[:3])
        return float(ConvexHull(hs.intersections).volume)
    except QhullError:  # an intersection too thin for qhull has no volume worth reporting
        return 0.0


def _triangle_distances(P: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Distance from each point of P (m, 3) to the nearest triangle of T (t, 3, 3)."""
    out = np.empty(len(P))
    if len(T) == 0:
        out.fill(np.inf)
        return out
    n = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    n2 = np.einsum("ij,ij->i", n, n)
    rows = max(1, _CHUNK // (9 * len(T)))
    edges_a = np.concatenate([T[:, 0], T[:, 1], T[:, 2]])
    edges_b = np.concatenate([T[:, 1], T[:, 2], T[:, 0]])
    for s in range(0, len(P), rows):
        Q = P[s:s + rows]
        R = Q[:, None, :] - T[None, :, 0, :]
        h = np.einsum("mti,ti->mt", R, n) / np.where(n2 > 0, n2, 1.0)
        foot = Q[:, None, :] - h[..., None] * n[None]
        inside = np.ones(h.shape, dtype=bool)
        for k in range(3):
            a, b = T[None, :, k], T[None, :, (k + 1) % 3]
            inside &= np.einsum("mti,ti->mt", np.cross(b - a, foot - a), n) >= 0
        plane = np.where(inside & (n2 > 0), np.abs(h) * np.sqrt(n2), np.inf)
        seg = segment_distances(Q, edges_a, edges_b).reshape(len(Q), 3, len(T)).min(axis=1)
        out[s:s + rows] = np.minimum(plane, seg).min(axis=1)
    return out


def _winding_numbers(P: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Generalized winding number of a closed outward surface around each point (1 inside, 0 outside)."""
    out = np.empty(len(P))
    rows = max(1, _CHUNK // (9 * len(T)))
    for s in range(0, len(P), rows):
        Q = P[s:s + rows]
        a, b, c = (T[None, :, k, :] - Q[:, None, :] for k in range(3))
        la, lb, lc = (np.linalg.norm(x, axis=-1) for x in (a, b, c))
        num = np.einsum("mti,mti->mt", a, np.cross(b, c))
        den = (la * lb * lc + np.einsum("mti,mti->mt", a, b) * lc
               + np.einsum("mti,mti->mt", a, c) * lb + np.einsum("mti,mti->mt", b, c) * la)
        out[s:s + rows] = 2 * np.arctan2(num, den).sum(axis=1) / (4 * math.pi)
    return out
