"""2D polygons as counter-clockwise vertex rings: signed area, convexity, self-intersection, ear
clipping, Sutherland–Hodgman clipping of convex pieces, shared edges, point–segment distances and
crossing parity. Arrays in, arrays out: the shapes are dispatched to these in `queries`."""

from __future__ import annotations

from typing import Any

import numpy as np


def _ccw_ring(vs: tuple[tuple[float, float], ...]) -> np.ndarray:
    ring = [v for i, v in enumerate(vs) if v != vs[i - 1]] if len(vs) > 1 else list(vs)
    P = np.array(ring, dtype=float).reshape(-1, 2)
    if len(P) >= 3 and _signed_area(P) < 0:
        P = np.concatenate([P[:1], P[:0:-1]])
    return P


def _signed_area(P: np.ndarray) -> float:
    Q = P - P[0]
    x, y = Q[:, 0], Q[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (b[..., 0] - o[..., 0])


def _tri_areas(T: np.ndarray) -> np.ndarray:
    return 0.5 * cross(T[:, 0], T[:, 1], T[:, 2])


def _ring_is_convex(P: np.ndarray, tol: float) -> bool:
    if len(P) < 3:
        return False
    turns = cross(np.roll(P, 1, axis=0), P, np.roll(P, -1, axis=0))
    edge = np.linalg.norm(P - np.roll(P, 1, axis=0), axis=1)
    return bool(np.all(turns >= -tol * np.maximum(edge, 1e-300)))


def _fmt(x: float) -> str:
    r = round(x, 9)
    return str(int(r)) if r == int(r) else f"{r:g}"


def format_point(p: Any) -> str:
    """`(1, 2.5)`: a point the way a map file writes it."""
    return "(" + ", ".join(_fmt(float(c)) for c in p) + ")"


def _segment_distance_pairs(p0, p1, q0, q1) -> np.ndarray:
    """Distance between segments p0p1 and q0q1, elementwise over broadcast arrays (2D)."""
    def point_seg(p, a, b):
        d = b - a
        L2 = np.einsum("...i,...i->...", d, d)
        t = np.clip(np.einsum("...i,...i->...", p - a, d) / np.where(L2 > 0, L2, 1.0), 0.0, 1.0)
        return np.linalg.norm(p - (a + t[..., None] * d), axis=-1)

    d = np.minimum(np.minimum(point_seg(p0, q0, q1), point_seg(p1, q0, q1)),
                   np.minimum(point_seg(q0, p0, p1), point_seg(q1, p0, p1)))
    c1, c2 = cross(p0, p1, q0), cross(p0, p1, q1)
    c3, c4 = cross(q0, q1, p0), cross(q0, q1, p1)
    proper = (np.sign(c1) * np.sign(c2) < 0) & (np.sign(c3) * np.sign(c4) < 0)
    return np.where(proper, 0.0, d)


def _on_one_line(P: np.ndarray, tol: float) -> bool:
    far = P[int(np.argmax(np.linalg.norm(P - P[0], axis=1)))]
    d = far - P[0]
    length = float(np.linalg.norm(d))
    if length <= tol:
        return True
    return bool(np.all(np.abs(cross(P[0], far, P)) / length <= tol))


def _self_intersection(P: np.ndarray, tol: float) -> str | None:
    n = len(P)
    Q = np.roll(P, -1, axis=0)
    # adjacent edges that fold back onto each other
    for i in range(n):
        a, b, c = P[i - 1], P[i], Q[i]
        u, v = b - a, c - b
        if abs(cross(a, b, c)) <= tol * max(np.linalg.norm(u), np.linalg.norm(v)) and np.dot(u, v) < 0:
            return f"doubles back on itself at {format_point(b)}"
    if n < 4:
        return None
    i, j = np.triu_indices(n, 2)
    keep = ~((i == 0) & (j == n - 1))
    i, j = i[keep], j[keep]
    d = _segment_distance_pairs(P[i], Q[i], P[j], Q[j])
    hits = np.nonzero(d <= tol)[0]
    if len(hits) == 0:
        return None
    k = hits[0]
    e1 = f"{format_point(P[i[k]])}–{format_point(Q[i[k]])}"
    e2 = f"{format_point(P[j[k]])}–{format_point(Q[j[k]])}"
    return f"crosses itself: edge {e1} meets edge {e2}"


def _triangulate_ring(P: np.ndarray) -> np.ndarray:
    n = len(P)
    if n < 3:
        return np.zeros((0, 3, 2))
    scale = float(np.max(np.ptp(P, axis=0))) or 1.0
    eps = 1e-12 * scale * scale
    idx = list(range(n))
    tris: list[tuple[int, int, int]] = []
    while len(idx) > 3:
        m = len(idx)
        I = np.array(idx)
        prv, nxt = np.roll(I, 1), np.roll(I, -1)
        turn = cross(P[prv], P[I], P[nxt])
        clipped = False
        flat = np.nonzero(np.abs(turn) <= eps)[0]
        if len(flat):  # a vertex on the line between its neighbours: drop it, no triangle
            del idx[int(flat[0])]
            continue
        for k in np.nonzero(turn > 0)[0]:
            a, b, c = P[prv[k]], P[I[k]], P[nxt[k]]
            others = P[np.delete(I, [(k - 1) % m, k, (k + 1) % m])]
            if len(others):
                same = (np.all(others == a, axis=1) | np.all(others == b, axis=1)
                        | np.all(others == c, axis=1))
                inside = ((cross(a, b, others) >= -eps) & (cross(b, c, others) >= -eps)
                          & (cross(c, a, others) >= -eps) & ~same)
                if inside.any():
                    continue
            tris.append((int(prv[k]), int(I[k]), int(nxt[k])))
            del idx[int(k)]
            clipped = True
            break
        if not clipped:  # only reachable through rounding on a nearly degenerate ring
            k = int(np.argmax(turn))
            tris.append((int(prv[k]), int(I[k]), int(nxt[k])))
            del idx[k]
    if abs(cross(P[idx[0]], P[idx[1]], P[idx[2]])) > eps:
        tris.append((idx[0], idx[1], idx[2]))
    return P[np.array(tris, dtype=np.int64).reshape(-1, 3)]


def _clip_convex(subject: np.ndarray, clip: np.ndarray) -> np.ndarray:
    """Sutherland–Hodgman: the part of a polygon inside a convex counter-clockwise polygon."""
    out = list(subject)
    m = len(clip)
    for e in range(m):
        if not out:
            break
        a, b = clip[e], clip[(e + 1) % m]
        inp, out = out, []
        s = inp[-1]
        ds = cross(a, b, s)
        for p in inp:
            dp = cross(a, b, p)
            if dp >= 0:
                if ds < 0:
                    out.append(s + (p - s) * (ds / (ds - dp)))
                out.append(p)
            elif ds >= 0:
                if ds > 0:
                    out.append(s + (p - s) * (ds / (ds - dp)))
            s, ds = p, dp
    return np.array(out).reshape(-1, 2)


def _convex_area(P: np.ndarray) -> float:
    return abs(_signed_area(P)) if len(P) >= 3 else 0.0


def _polygon_overlap(Pa: np.ndarray, Pb: np.ndarray) -> float:
    Ta, Tb = _triangulate_ring(Pa), _triangulate_ring(Pb)
    if len(Ta) == 0 or len(Tb) == 0:
        return 0.0
    lo_a, hi_a, lo_b, hi_b = Ta.min(axis=1), Ta.max(axis=1), Tb.min(axis=1), Tb.max(axis=1)
    near = np.all((lo_a[:, None] < hi_b[None]) & (lo_b[None] < hi_a[:, None]), axis=2)
    total = 0.0
    for i, j in zip(*np.nonzero(near)):
        total += _convex_area(_clip_convex(Ta[i], Tb[j]))
    return total


def _shared_length(Pa: np.ndarray, Pb: np.ndarray, tol: float) -> float:
    if len(Pa) < 2 or len(Pb) < 2:
        return 0.0
    A0, B0 = Pa, Pb
    A1, B1 = np.roll(Pa, -1, axis=0), np.roll(Pb, -1, axis=0)
    La, Lb = np.linalg.norm(A1 - A0, axis=1), np.linalg.norm(B1 - B0, axis=1)
    ua, ub = (A1 - A0) / La[:, None], (B1 - B0) / Lb[:, None]

    def off_line(P, O, u):  # distance of points P[j] from the lines (O[i], u[i]) → (i, j)
        R = P[None, :, :] - O[:, None, :]
        return np.abs(u[:, None, 0] * R[..., 1] - u[:, None, 1] * R[..., 0])

    close = ((off_line(B0, A0, ua) <= tol) & (off_line(B1, A0, ua) <= tol)
             & (off_line(A0, B0, ub) <= tol).T & (off_line(A1, B0, ub) <= tol).T
             & (ua @ ub.T < 0))
    i, j = np.nonzero(close)
    if len(i) == 0:
        return 0.0
    t0 = np.einsum("ij,ij->i", B0[j] - A0[i], ua[i])
    t1 = np.einsum("ij,ij->i", B1[j] - A0[i], ua[i])
    lo = np.maximum(np.minimum(t0, t1), 0.0)
    hi = np.minimum(np.maximum(t0, t1), La[i])
    return float(np.maximum(hi - lo, 0.0).sum())


def crossing_parity(P: np.ndarray, A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Whether a ray from each point toward +x crosses the edges A[k]B[k] an odd number of times,
    all edges at once (the same arithmetic per edge and point as edge by edge)."""
    py = P[:, 1][:, None]
    a0, a1, b0, b1 = A[:, 0], A[:, 1], B[:, 0], B[:, 1]
    straddle = (a1 > py) != (b1 > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = a0 + (py - a1) * (b0 - a0) / (b1 - a1)
    return np.logical_xor.reduce(straddle & (P[:, 0][:, None] < x), axis=1)


def segment_distances(P: np.ndarray, A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """(m, s) distances from points P to segments A[k]B[k] (any dimension)."""
    d = B - A
    L2 = np.einsum("ij,ij->i", d, d)
    R = P[:, None, :] - A[None, :, :]
    t = np.clip(np.einsum("mki,ki->mk", R, d) / np.where(L2 > 0, L2, 1.0), 0.0, 1.0)
    return np.linalg.norm(R - t[..., None] * d[None], axis=-1)
