"""Large convex regions of free space: IRIS and the directed polytope of Algorithm 2 (Sect. 5.1).

IRIS alternates two steps until the ellipsoid's volume stops growing:

1. *Separating planes* (Deits & Tedrake, Sect. III-A): in the coordinates of the current ellipsoid
   E = {C y + d : ‖y‖ ≤ 1} each obstacle (the convex hull of its vertices) has a point nearest to the
   centre; obstacles are visited nearest first and each one not yet excluded adds the plane tangent to
   the ellipsoid's level set through that point. A plane that would cut off a required point is
   replaced by a plane separating the obstacle from the required points and the centre.
2. *Maximum-volume inscribed ellipsoid* of the polytope {A x ≤ b}: max log det C subject to
   ‖C aᵢ‖ + aᵢᵀ d ≤ bᵢ (the semidefinite program of step 7 of Algorithm 2).

`free_polytope` is the fast path: nearest points on the obstacles' hulls in closed form (vertices,
edges, and in 3D triangles of vertex triples, from the vertices' Gram matrix, vectorized over
obstacles), the exclusion test of each new plane as one product over the surviving obstacles, and the
ellipsoid by a primal-dual interior-point method on the 5 (2D) or 9 (3D) unknowns of (C, d), warm-started
from the previous ellipsoid and its multipliers; intermediate ellipsoids are solved to a looser gap and
only the last one to the full one. `free_polytope_reference` runs the same alternation with cvxpy: one
QP per obstacle for the nearest point and the log-det program.

`directed_polytope` is Algorithm 2: seeded with the directed ellipsoid of the segment from the robot's
position p toward look-ahead points p + ū·s for s = τ, 0.7τ, 0.5τ, …, 0, requiring the robot's shape
at both ends inside, then shrunk by the support function of the robot's dilated cylinder so that every
point of the result is a free position for the centre of the dilated robot.

References
- R. Deits, R. Tedrake, "Computing large convex regions of obstacle-free space through semidefinite
  programming", WAFR 2014.
- J. DeCastro et al., ISRR 2015, Algorithm 2.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Sequence

import numpy as np
from scipy.linalg.lapack import dpotrf as _potrf, dpotrs as _potrs

from . import qp

TOLERANCE = 2e-2          # relative growth of det C below which the alternation stops (as in IRIS)
MAX_ITERATIONS = 20
SIGMA = 0.1               # centring of the ellipsoid's interior-point steps, after a short step
SIGMA_FAST = 0.02         # and after a nearly full one
CENTRING = 0.1            # extra centring of a badly centred iterate (LOQO's rule, scaled), one whose
CENTRED = 0.02            # smallest λᵢ sᵢ is below this fraction of the mean after a short step
LOOSE_GAP = 1e-6          # duality gap of the ellipsoids of intermediate IRIS iterations
WARM_MARGIN = 0.9         # a warm-start ellipsoid is scaled to this fraction of the largest copy that fits
THIN = 1e-4               # relative size of the infinitesimal axes of a seed ellipsoid
LOOKAHEAD = (1.0, 0.7, 0.5, 0.3, 0.15, 0.0)   # Algorithm 2, line 1: τ, 0.7τ, 0.5τ, …, 0


class SeedInObstacle(ValueError):
    """A required point (or the seed) cannot be kept apart from an obstacle or lies outside the bounds."""


@dataclass(frozen=True, eq=False)
class Polytope:
    """{x : A x ≤ b} with unit-norm rows, and its inscribed ellipsoid {C y + d : ‖y‖ ≤ 1}.

    `sources[i]` is -1 for a row of the bounds and the obstacle's index for a separating plane;
    `multipliers` are the ellipsoid's multipliers per row (they warm-start the next solve).
    """

    A: np.ndarray
    b: np.ndarray
    C: np.ndarray
    d: np.ndarray
    sources: tuple[int, ...] = ()
    iterations: int = 0
    multipliers: np.ndarray | None = None

    @property
    def dim(self) -> int:
        return self.A.shape[1]

    @property
    def volume(self) -> float:
        """The ellipsoid's volume."""
        n = self.dim
        return float(np.linalg.det(self.C)) * math.pi ** (n / 2) / math.gamma(n / 2 + 1)

    def contains(self, x: Any, tol: float = 1e-9) -> bool:
        return bool(np.all(self.A @ np.asarray(x, dtype=float) <= self.b + tol))

    def shrunk(self, offsets: np.ndarray) -> Polytope:
        """The same rows moved inward by `offsets` (one per row)."""
        return Polytope(self.A, self.b - offsets, self.C, self.d, self.sources, self.iterations,
                        self.multipliers)


# ------------------------------------------------------------------------------- nearest points

@lru_cache(maxsize=64)
def _candidates(k: int, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The candidate sets for the nearest point of a hull of k vertices in Rⁿ: every vertex, every
    pair (an edge or a chord) and, in 3D, every triple. Returns the vertex indices of each candidate
    as triples `idx` (c, 3) (a vertex i is (i, i, i), a pair (i, j, j)), and flat indices into the
    k × k Gram matrix for the pairs (G_ii, G_ij, G_jj) and the triples (G_aa, G_ab, G_ac, G_bb, G_bc,
    G_cc)."""
    verts = np.arange(k, dtype=np.intp)
    pairs = np.array(list(itertools.combinations(range(k), 2)), dtype=np.intp).reshape(-1, 2)
    triples = (np.array(list(itertools.combinations(range(k), 3)), dtype=np.intp).reshape(-1, 3)
               if n == 3 else np.zeros((0, 3), dtype=np.intp))
    idx = np.vstack([np.column_stack([verts, verts, verts]),
                     np.column_stack([pairs[:, 0], pairs[:, 1], pairs[:, 1]]), triples])
    i, j = pairs[:, 0], pairs[:, 1]
    gp = np.stack([i * k + i, i * k + j, j * k + j])
    a, b, c = triples[:, 0], triples[:, 1], triples[:, 2]
    gt = np.stack([a * k + a, a * k + b, a * k + c, b * k + b, b * k + c, c * k + c])
    return idx, verts * (k + 1), gp, gt


def _nearest_on_hulls(Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For a batch Y (M, k, n) of vertex sets, the point of each convex hull nearest to the origin and
    its squared norm. Exact when the origin lies outside the hull: the nearest point lies on a vertex,
    an edge (2D), or a triangle of three vertices (3D); every candidate is a point of the hull, so
    chords and triangles through the interior are never nearer than the boundary.

    Everything is computed from the Gram matrix of the vertices: for a pair (a, b) the nearest point
    a + t (b − a) with t = clip(−a·(b − a)/‖b − a‖²); for a triple the minimizer a + s e₁ + t e₂ over
    its plane (kept when s, t ≥ 0 and s + t ≤ 1), whose squared norm is ‖a‖² + s a·e₁ + t a·e₂. Only
    the winner of each set is formed as a point."""
    M, k, n = Y.shape
    idx, gv, gp, gt = _candidates(k, n)
    # candidate-major throughout (rows: candidates, columns: the M sets), so every operand is contiguous
    G = np.ascontiguousarray(np.matmul(Y, Y.transpose(0, 2, 1)).reshape(M, k * k).T)
    npair, ntri = gp.shape[1], gt.shape[1]
    sq = np.empty((k + npair + ntri, M))
    W = np.zeros((3, k + npair + ntri, M))
    sq[:k] = G[gv]
    W[0, :k] = 1.0
    if npair:
        gii, gij, gjj = G[gp]                            # each (pairs, M)
        ae = gij - gii
        ee = gii - 2.0 * gij + gjj
        t = np.minimum(np.maximum(-ae / np.where(ee > 0, ee, 1.0), 0.0), 1.0)
        sq[k:k + npair] = gii + t * (2.0 * ae + t * ee)
        W[0, k:k + npair] = 1.0 - t
        W[1, k:k + npair] = t
    if ntri:
        gaa, gab, gac, gbb, gbc, gcc = G[gt]             # each (triples, M)
        a1, a2 = gab - gaa, gac - gaa                    # a·e₁, a·e₂
        e11, e22 = gaa - 2.0 * gab + gbb, gaa - 2.0 * gac + gcc
        e12 = gbc - gab - gac + gaa
        det = e11 * e22 - e12 * e12
        ok = det > 1e-12 * e11 * e22
        det = np.where(ok, det, 1.0)
        s = (a2 * e12 - a1 * e22) / det
        t = (a1 * e12 - a2 * e11) / det
        ok &= (s >= 0.0) & (t >= 0.0) & (s + t <= 1.0)
        lo = k + npair
        sq[lo:] = np.where(ok, gaa + s * a1 + t * a2, np.inf)
        W[0, lo:] = 1.0 - s - t
        W[1, lo:] = s
        W[2, lo:] = t
    j = np.argmin(sq, axis=0)
    rows = np.arange(M)
    pts = Y[rows[:, None], idx[j]]                       # (M, 3, n)
    x = np.einsum("cm,mcn->mn", W[:, j, rows], pts)
    return x, np.einsum("mn,mn->m", x, x)


def _nearest_on_hull_large(Y: np.ndarray) -> tuple[np.ndarray, float]:
    """`_nearest_on_hulls` for one vertex set with many vertices: through the hull's facets (3D)."""
    k, n = Y.shape
    if n == 2 or k <= 10:
        x, sq = _nearest_on_hulls(Y[None])
        return x[0], float(sq[0])
    from scipy.spatial import ConvexHull, QhullError

    try:
        T = Y[ConvexHull(Y).simplices]                   # (f, 3, 3) facet triangles
    except QhullError:                                   # flat: all triples are needed
        x, sq = _nearest_on_hulls(Y[None])
        return x[0], float(sq[0])
    x, sq = _nearest_on_hulls(T)
    j = int(np.argmin(sq))
    return x[j], float(sq[j])


# ------------------------------------------------------------------------------- separating planes

class _Obstacles:
    """Obstacle vertex arrays, padded to one (N, k_max, n) array by repeating each one's last vertex
    (a repeated vertex changes neither the hull nor any test below). Empty vertex arrays are skipped;
    `ids[i]` is the position in the caller's list of the i-th kept obstacle."""

    def __init__(self, obstacles: Sequence[Any], n: int):
        self.n = n
        V = None
        if isinstance(obstacles, np.ndarray) or len(obstacles):
            try:                                         # one conversion when all have the same shape
                V = np.asarray(obstacles, dtype=float)
            except ValueError:
                V = None
        if V is not None and V.ndim == 3 and V.shape[1] > 0 and V.shape[2] == n:
            self.V = np.ascontiguousarray(V)
            self.counts = np.full(len(V), V.shape[1], dtype=np.intp)
            self.ids = np.arange(len(V), dtype=np.intp)
        else:
            items = [np.asarray(o, dtype=float).reshape(-1, n) for o in obstacles]
            self.ids = np.array([i for i, W in enumerate(items) if len(W)], dtype=np.intp)
            items = [items[i] for i in self.ids]
            self.counts = np.array([len(W) for W in items], dtype=np.intp)
            kmax = int(self.counts.max()) if len(items) else 1
            self.V = np.zeros((len(items), kmax, n))
            for i, W in enumerate(items):
                self.V[i, :len(W)] = W
                self.V[i, len(W):] = W[-1]
        self.X = np.ascontiguousarray(self.V.transpose(2, 1, 0))      # coordinate-major (n, k, N)
        self.scale = max(1.0, float(np.max(np.abs(self.V)))) if len(self.V) else 1.0
        self._facets: tuple[np.ndarray, np.ndarray] | None = None     # for `holds_deep`, when first asked

    def __len__(self) -> int:
        return len(self.V)

    def vertices(self, i: int) -> np.ndarray:
        return self.V[i, :self.counts[i]]

    def holds_deep(self, points: np.ndarray, depth: float) -> bool:
        """Whether some point lies inside some obstacle's hull, farther than `depth` from its boundary
        (obstacles whose hull is flat never do)."""
        if self._facets is None:
            rows = [_hull_facets(self.vertices(i)) for i in range(len(self))]
            kept = [F for F in rows if len(F)]
            self._facets = (np.vstack(kept) if kept else np.zeros((0, self.n + 1)),
                            np.cumsum([0] + [len(F) for F in kept])[:-1])
        E, starts = self._facets
        if not len(E):
            return False
        M = points @ E[:, :-1].T + E[:, -1]                  # ≤ 0 inside each facet's halfspace
        return bool((np.maximum.reduceat(M, starts, axis=1) < -depth).any())


@lru_cache(maxsize=4096)
def _facets_of(key: bytes, n: int) -> np.ndarray:
    from scipy.spatial import ConvexHull, QhullError

    V = np.frombuffer(key).reshape(-1, n)
    try:
        E = ConvexHull(V).equations                      # unit outward normals and offsets
    except (QhullError, ValueError):                     # flat, or too few points: no interior
        return np.zeros((0, n + 1))
    E.flags.writeable = False
    return E


def _hull_facets(V: np.ndarray) -> np.ndarray:
    """The facets (a, c) of a vertex set's convex hull, a·x + c ≤ 0 inside with unit a, as rows
    (kept per vertex set: the same map pieces recur at every step)."""
    V = np.ascontiguousarray(V, dtype=float)
    return _facets_of(V.tobytes(), V.shape[1])


def prepare(obstacles: Sequence[Any] | _Obstacles, n: int) -> _Obstacles:
    """Obstacle vertex arrays in the form the plane step reads (an `_Obstacles` is taken as it is),
    so that several polytopes among the same obstacles convert them once."""
    return obstacles if isinstance(obstacles, _Obstacles) and obstacles.n == n else _Obstacles(obstacles, n)


def _drop_outside(obs: _Obstacles, A: np.ndarray, b: np.ndarray, tol: float) -> np.ndarray:
    """Indices of obstacles not excluded by a single row of the bounds."""
    N = len(obs)
    if not N:
        return np.zeros(0, dtype=np.intp)
    k = obs.V.shape[1]
    low = (A @ obs.X.reshape(obs.n, k * N)).reshape(len(b), k, N).min(axis=1)
    return np.flatnonzero(~(low >= (b - tol)[:, None]).any(axis=0))


def _fallback_plane(V: np.ndarray, S: np.ndarray, tol: float) -> tuple[np.ndarray, float]:
    """A plane a·x = b (unit a) with the obstacle V on the far side (a·v ≥ b) and every point of S
    strictly on the near side: a hard-margin separation of the two point sets, solved by `qp.project`
    on (a, β) with S's centroid at the origin, then moved onto the obstacle."""
    o = S.mean(axis=0)
    Vc, Sc = V - o, S - o
    n = V.shape[1]
    # a·v − β ≥ 1 for v ∈ V, a·s − β ≤ −1 for s ∈ S   →   G z ≤ h with z = (a, β)
    G = np.vstack([np.hstack([-Vc, np.ones((len(Vc), 1))]), np.hstack([Sc, -np.ones((len(Sc), 1))])])
    h = -np.ones(len(G))
    r = qp.project(np.zeros(n + 1), G, h, tol=1e-12)
    if not r.feasible:
        raise SeedInObstacle("an obstacle meets the required points")
    a = r.x[:n]
    a = a / np.linalg.norm(a)
    b = float(np.min(V @ a))
    if np.max(S @ a) > b - tol:
        raise SeedInObstacle("an obstacle meets the required points")
    return a, b


def separating_planes(obs: _Obstacles, candidates: np.ndarray, C: np.ndarray, d: np.ndarray,
                      require: np.ndarray, tol: float, batch: int = 16
                      ) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """IRIS's plane step (line 5 of Algorithm 2) for the obstacles `candidates` (indices into `obs`).
    Returns the rows and, for each, the obstacle's position in the caller's list.

    The obstacles not yet excluded are kept as one compact coordinate-major array, so that the test
    "entirely beyond the new plane" is one matrix-vector product and one reduction over the survivors
    only."""
    n = obs.n
    if not len(candidates):
        return np.zeros((0, n)), np.zeros(0), []
    Cinv = np.linalg.inv(C)
    N = len(candidates)
    k = obs.V.shape[1]
    X = obs.X[:, :, candidates]                          # (n, k, N)
    Y = (Cinv @ (X.reshape(n, k * N) - d[:, None])).reshape(n, k, N)   # C⁻¹ (x − d) per vertex
    # visiting order: the nearest vertex in ellipsoid coordinates (cheap, as in IRIS's implementation)
    order = np.argsort(np.einsum("ikm,ikm->km", Y, Y).min(axis=0), kind="stable")
    X, Y, ids = X[:, :, order], Y[:, :, order], candidates[order]
    counts = obs.counts[ids]
    uniform = bool(np.all(counts == k))
    live = np.arange(N)                                  # positions (in visiting order) not yet excluded
    Xl = X                                               # their vertices
    rows_a: list[np.ndarray] = []
    rows_b: list[float] = []
    sources: list[int] = []
    cache: dict[int, np.ndarray] = {}
    while len(live):
        pos = int(live[0])
        if pos not in cache:
            # exact nearest points for the next few live obstacles, batched by vertex count
            nxt = live[:batch]
            for kk in ((k,) if uniform else np.unique(counts[nxt])):
                js = nxt if uniform else nxt[counts[nxt] == kk]
                Yj = Y[:, :kk, js].transpose(2, 1, 0)
                if n == 3 and kk > 10:
                    for j, Yv in zip(js.tolist(), Yj):
                        cache[j] = _nearest_on_hull_large(Yv)[0]
                else:
                    y, _ = _nearest_on_hulls(Yj)
                    for j, yj in zip(js.tolist(), y):
                        cache[j] = yj
        y = cache.pop(pos)
        i = int(ids[pos])
        if float(y @ y) <= (tol / obs.scale) ** 2:
            raise SeedInObstacle(f"the ellipsoid's centre lies in obstacle {int(obs.ids[i])}")
        a = Cinv @ y
        a = a / math.sqrt(float(a @ a))
        b = float(a @ (C @ y + d))
        # the nearest point is a supporting point only when the centre is outside the hull
        if not np.all(a @ X[:, :, pos] >= b - tol * 10):
            raise SeedInObstacle(f"the ellipsoid's centre lies in obstacle {int(obs.ids[i])}")
        if len(require) and np.max(require @ a) > b - tol:
            try:
                a, b = _fallback_plane(obs.vertices(i), np.vstack([require, d[None]]), tol)
            except SeedInObstacle:                       # the centre may go: the next ellipsoid re-centres
                a, b = _fallback_plane(obs.vertices(i), require, tol)
        rows_a.append(a)
        rows_b.append(b)
        sources.append(int(obs.ids[i]))
        # every obstacle entirely beyond the new plane is excluded, and so is this one
        keep = (a @ Xl.reshape(n, -1)).reshape(k, len(live)).min(axis=0) < b - tol
        keep[0] = False
        live = live[keep]
        Xl = Xl[:, :, keep]
    return np.array(rows_a).reshape(-1, n), np.array(rows_b), sources


# ------------------------------------------------------------------------------- inscribed ellipsoid

class _Layout:
    """The coordinates x of a symmetric n×n matrix C = Σ_k x_k E_k (the diagonal, then the upper
    triangle; E_k = e_p e_pᵀ or e_p e_qᵀ + e_q e_pᵀ) and the index arrays the interior-point method
    gathers with: C = x[index]; x = C.flat[pq]; tr(C⁻¹ E_k) = 2 w_k C⁻¹.flat[pq]; and
    tr(C⁻¹ E_k C⁻¹ E_l) = 2 w_k w_l (C⁻¹_{q_k p_l} C⁻¹_{p_k q_l} + C⁻¹_{q_k q_l} C⁻¹_{p_k p_l})."""

    def __init__(self, n: int):
        pairs = [(i, i) for i in range(n)] + list(itertools.combinations(range(n), 2))
        self.n, self.K = n, len(pairs)
        self.P = P = np.array([p for p, _ in pairs], dtype=np.intp)
        self.Q = Q = np.array([q for _, q in pairs], dtype=np.intp)
        self.index = np.zeros((n, n), dtype=np.intp)
        for k, (p, q) in enumerate(pairs):
            self.index[p, q] = self.index[q, p] = k
        self.w = np.where(P == Q, 0.5, 1.0)
        self.grad = -2.0 * self.w
        self.ww2 = 2.0 * np.outer(self.w, self.w)
        self.pq = P * n + Q
        self.qp = Q[:, None] * n + P[None, :]
        self.qq = Q[:, None] * n + Q[None, :]
        self.ppi = P[:, None] * n + P[None, :]
        self.off = np.flatnonzero(P != Q)


@lru_cache(maxsize=4)
def _layout(n: int) -> _Layout:
    return _Layout(n)


def _positive_definite(C: np.ndarray) -> bool:
    """Sylvester's criterion: every leading principal minor positive (2 × 2 or 3 × 3)."""
    c = C.tolist()
    if c[0][0] <= 0:
        return False
    m2 = c[0][0] * c[1][1] - c[0][1] * c[1][0]
    if m2 <= 0:
        return False
    if len(c) == 2:
        return True
    (a, b, e), (_, f, g), (_, _, k) = c                  # symmetric: the upper triangle suffices
    return a * (f * k - g * g) - b * (b * k - g * e) + e * (b * g - f * e) > 0


def _fit_inside(A: np.ndarray, b: np.ndarray, C: np.ndarray, d: np.ndarray, margin: float = 0.9
                ) -> tuple[np.ndarray, np.ndarray] | None:
    """(C', d): C scaled (up or down) to `margin` times the largest copy about d inside {A x ≤ b};
    None if d is not interior."""
    s = b - A @ d
    if np.any(s <= 0):
        return None
    r = np.linalg.norm(A @ C, axis=1)
    f = float(np.min(s / np.maximum(r, 1e-300)))
    return C * (margin * f), d


def _rounded(A: np.ndarray, b: np.ndarray, C: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A start for the interior-point method: (C, d) itself, or, when C is much thinner than the
    ball about d that fits (a seed ellipsoid of a segment), the mean of the two, which is inside
    whenever both are and is far better centred."""
    d = np.asarray(d, dtype=float)
    rho = float(np.min(b - A @ d))
    if rho <= 0:
        return C, d
    if float(np.linalg.eigvalsh(C)[0]) >= 0.1 * rho:
        return C, d
    C1 = _fit_inside(A, b, C, d, 1.0)
    return (0.5 * (C1[0] + rho * np.eye(len(d))), d) if C1 is not None else (C, d)


def chebyshev_center(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float]:
    """The centre and radius of the largest ball in {A x ≤ b} (rows unit), by linear programming."""
    from scipy.optimize import linprog

    m, n = A.shape
    res = linprog(np.r_[np.zeros(n), -1.0], A_ub=np.hstack([A, np.ones((m, 1))]), b_ub=b,
                  bounds=[(None, None)] * n + [(0, None)], method="highs")
    if res.status != 0:
        raise SeedInObstacle("the polytope is empty")
    return res.x[:n], float(res.x[n])


def inscribed_ellipsoid(A: np.ndarray, b: np.ndarray, start: tuple[np.ndarray, np.ndarray] | None = None,
                        *, tol: float = 1e-9, max_iterations: int = 100,
                        multipliers: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The maximum-volume ellipsoid {C y + d : ‖y‖ ≤ 1} in {A x ≤ b} (A rows unit, polytope bounded).

    Primal-dual interior-point method (Boyd & Vandenberghe, Sect. 11.7) on z = (entries of C, d) for
    min −log det C s.t. fᵢ = ‖C aᵢ‖ + aᵢᵀ d − bᵢ ≤ 0. `start` is a strictly interior guess (warm start);
    without one the Chebyshev ball is used. The multipliers start on the central path through the
    starting point (λᵢ sᵢ = μ₀ with μ₀ the least-squares fit of the dual residual), or, where
    `multipliers` gives a number (NaN: none), at the multiplier of a previous solve of a similar
    polytope (`Polytope.multipliers`); a start changes the iterations, not the optimum. `tol` bounds
    the duality gap of log det C. Every iterate is strictly inside: a step that rounding would put on
    or beyond a face is not taken.

    >>> C, d = inscribed_ellipsoid(np.array([[1., 0], [0, 1], [-1, 0], [0, -1]]), np.array([1., 1, 0, 0]))
    >>> np.round(C, 6).tolist(), np.round(d, 6).tolist()
    ([[0.5, 0.0], [0.0, 0.5]], [0.5, 0.5])
    """
    C, d, _ = _inscribed(A, b, start, tol, max_iterations, multipliers)
    return C, d


def _inscribed(A, b, start, tol, max_iterations, multipliers, resume: bool = False):
    """`inscribed_ellipsoid`, also returning the final multipliers. With `resume`, (start,
    multipliers) is an iterate of a previous call on the same polytope, continued as it is."""
    A = np.ascontiguousarray(A, dtype=float)
    b = np.asarray(b, dtype=float)
    m, n = A.shape
    L = _layout(n)
    K, P, Q = L.K, L.P, L.Q
    if resume:
        guess = start
    else:
        guess = None if start is None else _fit_inside(A, b, *_rounded(A, b, *start), margin=WARM_MARGIN)
    if guess is None:
        c, rad = chebyshev_center(A, b)
        if rad <= 0:
            raise SeedInObstacle("the polytope has no interior")
        guess = (0.9 * rad * np.eye(n), c)
    # ∇²‖C aᵢ‖ needs Mᵢᵀ Mᵢ with Mᵢ = [E_1 aᵢ … E_K aᵢ] (C aᵢ = Mᵢ x)
    Mi = np.zeros((m, n, K))
    Mi[:, P, np.arange(K)] = A[:, Q]
    Mi[:, Q[L.off], L.off] += A[:, P[L.off]]
    MtM3 = np.matmul(Mi.transpose(0, 2, 1), Mi)
    MtM = MtM3.reshape(m, K * K)
    C = np.array(guess[0], dtype=float)
    d = np.array(guess[1], dtype=float)
    g = A @ C
    r = np.sqrt(np.einsum("ip,ip->i", g, g))
    s = b - A @ d - r
    J = np.empty((m, K + n))                             # ∇fᵢ: (∂‖C aᵢ‖/∂x, aᵢ)
    J[:, K:] = A
    g0 = np.zeros(K + n)                                 # ∇(−log det C)

    def linearize():
        Ci = _inverse(C)
        g0[:K] = L.grad * Ci.flat[L.pq]
        J[:, :K] = (MtM3 @ C.flat[L.pq]) / r[:, None]          # Mᵢᵀ C aᵢ / ‖C aᵢ‖, C aᵢ = Mᵢ x
        return Ci

    Ci = linearize()
    if resume:
        lam = np.array(multipliers, dtype=float)
    else:
        v = J.T @ (1.0 / s)
        mu0 = -float(g0 @ v) / float(v @ v)
        lam = (mu0 if mu0 > 0 else 1.0 / m) / s
        if multipliers is not None:
            lam = np.where(np.isnan(multipliers), lam, np.maximum(multipliers, 1e-3 * lam))
    sigma = SIGMA
    step = 1.0
    for _ in range(max_iterations):
        q = J[:, :K]
        rd = J.T @ lam + g0
        gap = float(s @ lam)
        if gap < tol and float(np.abs(rd).max()) < tol:
            break
        w = lam / r
        X = Ci.flat[L.qp]
        H = (J.T * (lam / s)) @ J
        H0 = L.ww2 * (X * X.T + Ci.flat[L.qq] * Ci.flat[L.ppi])        # ∇²(−log det C)
        H[:K, :K] += H0 + (w @ MtM).reshape(K, K) - (q.T * w) @ q      # + Σ λᵢ ∇²‖C aᵢ‖
        # path following toward the centre at σ times the current gap; s = b − A d − ‖C a‖ changes
        # by −J Δz to first order. A poorly centred iterate after a short step (some λᵢ sᵢ far below
        # the mean: the step ran into a face) is pulled back toward the central path before it jams
        # (the rule of LOQO, scaled down)
        xi = float((lam * s).min()) * m / gap
        if xi < CENTRED and step < 0.5:
            sigma = max(sigma, CENTRING * min(0.05 * (1.0 - xi) / xi, 2.0) ** 3) if xi > 0 else 1.0
        rc = sigma * gap / m - lam * s
        F, info = _potrf(H, lower=False, clean=False, overwrite_a=True)
        if info != 0:
            break
        dz = _potrs(F, -rd - J.T @ (rc / s))[0]
        dl = (rc + lam * (J @ dz)) / s
        dd = dz[K:]
        dC = dz[:K][L.index]
        h = A @ dC
        # the longest step keeping λ > 0 and every slack above 1 % of its value: first try the dual
        # bound alone (the slacks are needed at the new point anyway), then the exact cone step
        step = min(1.0, 0.99 * _max_step(lam, dl))
        for exact in (False, True):
            if exact:
                step = min(step, 0.99 * _max_step_soc(r, s, g, h, A @ dd))
            while step > 1e-12 and not _positive_definite(C + step * dC):
                step *= 0.5
            g1 = g + step * h
            r1 = np.sqrt(np.einsum("ip,ip->i", g1, g1))
            d1 = d + step * dd
            s1 = b - A @ d1 - r1
            if (s1 >= 0.01 * s).all():
                break
        if step <= 1e-12 or not (s1 > 0).all():          # rounding at the boundary: stop where we are
            break
        C, d, g, r, s = C + step * dC, d1, g1, r1, s1
        lam = lam + step * dl
        sigma = SIGMA_FAST if step > 0.9 else SIGMA
        Ci = linearize()
    return C, d, lam


def _max_step_soc(r: np.ndarray, s: np.ndarray, g: np.ndarray, h: np.ndarray, e: np.ndarray) -> float:
    """The largest α ≤ 1 keeping ‖(g + α h)ᵢ‖ ≤ βᵢ − α eᵢ for every row, with g = A C, r = ‖g‖ row by
    row, h = A ΔC, e = A Δd and βᵢ = rᵢ + 0.99 sᵢ (the slack may shrink to 1 % of its value): the exact
    step to the shrunk boundary of the second-order cone constraints, as the first positive root of
    qa α² + qb α + qc (qc = rᵢ² − βᵢ² < 0 now), computed without cancellation as
    α = 2 qc / (−qb − √disc) where that is positive; and β − α e must stay ≥ 0."""
    beta = r + 0.99 * s
    qa = np.einsum("ip,ip->i", h, h) - e * e
    qb = 2.0 * (np.einsum("ip,ip->i", g, h) + beta * e)
    qc = -0.99 * s * (r + beta)
    disc = qb * qb - 4.0 * qa * qc
    den = -qb - np.sqrt(np.maximum(disc, 0.0))
    hit = (disc >= 0) & (den < 0)
    root = np.where(hit, 2.0 * qc / np.where(hit, den, -1.0), np.inf)
    lin = np.where(e > 0, beta / np.where(e > 0, e, 1.0), np.inf)
    return min(1.0, float(root.min()), float(lin.min()))


def _max_step(v: np.ndarray, dv: np.ndarray) -> float:
    """The largest α ≤ 1 with v + α dv ≥ 0 (v > 0)."""
    worst = float((dv / v).min())
    return 1.0 if worst >= -1.0 else -1.0 / worst


def _inverse(C: np.ndarray) -> np.ndarray:
    """C⁻¹ of a symmetric positive definite 2 × 2 or 3 × 3 matrix, by its adjugate."""
    c = C.tolist()
    if len(c) == 2:
        (a, b), (_, e) = c
        det = a * e - b * b
        return np.array([[e / det, -b / det], [-b / det, a / det]])
    (a, b, e), (_, f, g), (_, _, k) = c
    A11, A12, A13 = f * k - g * g, e * g - b * k, b * g - e * f
    A22, A23, A33 = a * k - e * e, b * e - a * g, a * f - b * b
    det = a * A11 + b * A12 + e * A13
    return np.array([[A11, A12, A13], [A12, A22, A23], [A13, A23, A33]]) / det


def inscribed_ellipsoid_reference(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The maximum-volume inscribed ellipsoid as the log-det program of IRIS, in cvxpy (Clarabel)."""
    import cvxpy as cp

    m, n = A.shape
    C = cp.Variable((n, n), PSD=True)
    d = cp.Variable(n)
    cons = [cp.norm(C @ A[i], 2) + A[i] @ d <= b[i] for i in range(m)]
    prob = cp.Problem(cp.Maximize(cp.log_det(C)), cons)
    prob.solve(solver=cp.CLARABEL)
    if prob.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
        raise SeedInObstacle(f"log-det program: {prob.status}")
    Cv = np.asarray(C.value, dtype=float)
    return (Cv + Cv.T) / 2, np.asarray(d.value, dtype=float)


# ------------------------------------------------------------------------------- IRIS

def _normalized(bounds: tuple[Any, Any], n: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    A, b = bounds
    A = np.asarray(A, dtype=float)
    b = np.asarray(b, dtype=float).reshape(-1)
    A = A.reshape(len(b), -1) if n is None else A.reshape(len(b), n)
    norms = np.linalg.norm(A, axis=1)
    assert np.all(norms > 0), "a bounds row is zero"
    return A / norms[:, None], b / norms


def seed_ellipsoid(seed: Any, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """A point gives a small ball; a segment (2 × n) its directed ellipsoid: one axis the segment,
    the others infinitesimally thin (Algorithm 2, line 3)."""
    S = np.asarray(seed, dtype=float)
    if S.ndim == 1:
        return THIN * scale * np.eye(S.size), S.copy()
    p, q = S[0], S[-1]
    n = p.size
    length = float(np.linalg.norm(q - p))
    if length <= THIN * scale:
        return THIN * scale * np.eye(n), (p + q) / 2
    u = (q - p) / length
    # an orthonormal basis with u first (Householder reflection of e_1 onto u)
    e = np.zeros(n)
    e[0] = 1.0
    v = e - u
    Q = np.eye(n) - 2.0 * np.outer(v, v) / float(v @ v) if float(v @ v) > 1e-12 else np.eye(n)
    radii = np.full(n, THIN * scale)
    radii[0] = length / 2
    return (Q * radii) @ Q.T, (p + q) / 2


def _growth(C1: np.ndarray, C0: np.ndarray) -> float:
    d0 = float(np.linalg.det(C0))
    return (float(np.linalg.det(C1)) - d0) / max(d0, 1e-300)


def free_polytope(obstacles: Sequence[Any], bounds: tuple[Any, Any], seed: Any, *,
                  require: Sequence[Any] = (), start: Polytope | tuple[np.ndarray, np.ndarray] | None = None,
                  tolerance: float = TOLERANCE, max_iterations: int = MAX_ITERATIONS,
                  tol: float = 1e-9) -> Polytope:
    """A large convex obstacle-free polytope around `seed` (IRIS), containing every `require` point.

    `obstacles` are (k_i × n) vertex arrays (each obstacle their convex hull); `bounds` is (A, b) with
    the region of interest {A x ≤ b}; `seed` a point or a segment (2 × n). `start` warm-starts the
    alternation from a previous ellipsoid (a Polytope or (C, d)); a start that does not work here (its
    centre outside the bounds or inside an obstacle) is dropped for the seed. Raises `SeedInObstacle`
    when the seed or a required point is in an obstacle or outside the bounds.

    >>> P = free_polytope([], (np.vstack([np.eye(2), -np.eye(2)]), [1, 1, 0, 0]), [0.1, 0.1])
    >>> np.round(P.C, 6).tolist(), np.round(P.d, 6).tolist()
    ([[0.5, 0.0], [0.0, 0.5]], [0.5, 0.5])
    """
    S = np.asarray(seed, dtype=float)
    n = S.shape[-1]
    A0, b0 = _normalized(bounds, n)
    R = np.asarray(require, dtype=float).reshape(-1, n)
    pts = np.vstack([S.reshape(-1, n), R])
    if np.any(pts @ A0.T > b0 + tol):
        raise SeedInObstacle("the seed or a required point lies outside the bounds")
    obs = prepare(obstacles, n)
    scale = max(obs.scale, float(np.max(np.abs(pts))), 1.0)
    tol_abs = tol * scale
    candidates = _drop_outside(obs, A0, b0, tol_abs)
    run = (obs, candidates, A0, b0, R, tol_abs, tolerance, max_iterations)
    if start is not None:
        C, d = (start.C, start.d) if isinstance(start, Polytope) else start
        C, d = np.asarray(C, dtype=float), np.asarray(d, dtype=float)
        if np.all(A0 @ d < b0):
            prior = start if isinstance(start, Polytope) else None
            try:
                return _iris(*run, C, d, prior)
            except SeedInObstacle:                       # e.g. the old centre is in an obstacle now
                pass
    return _iris(*run, *seed_ellipsoid(S, scale), None)


def _iris(obs: _Obstacles, candidates: np.ndarray, A0: np.ndarray, b0: np.ndarray, R: np.ndarray,
          tol_abs: float, tolerance: float, max_iterations: int, C: np.ndarray, d: np.ndarray,
          prior: Polytope | None) -> Polytope:
    """The alternation of `free_polytope` from the ellipsoid (C, d); `prior` (a Polytope with
    multipliers) warm-starts the first ellipsoid solve, each solve the next."""
    P = prior if prior is not None and prior.multipliers is not None else None
    for it in range(1, max_iterations + 1):
        Ap, bp, src = separating_planes(obs, candidates, C, d, R, tol_abs)
        A = np.vstack([A0, Ap])
        b = np.concatenate([b0, bp])
        sources = (-1,) * len(b0) + tuple(src)
        # the ellipsoid of an intermediate polytope only places the next planes and measures the
        # growth: it is solved to a looser gap, and the last one is then continued to the full one.
        # Warm from a previous region, the first polytope is usually the last: solved fully at once.
        gap = 1e-9 if it == 1 and prior is not None else LOOSE_GAP
        C1, d1, lam = _inscribed(A, b, (C, d), gap, 100, _carried(P, sources))
        done = _growth(C1, C) < tolerance or it == max_iterations
        if done and gap > 1e-9:
            C1, d1, lam = _inscribed(A, b, (C1, d1), 1e-9, 100, lam, resume=True)
        P = Polytope(A, b, C1, d1, sources, it, lam)
        C, d = C1, d1
        if done:
            break
    return P


def _carried(P: Polytope | None, sources: tuple[int, ...]) -> np.ndarray | None:
    """The multipliers of P for the rows `sources` (bounds rows by position, planes by obstacle);
    NaN for a row with no counterpart."""
    if P is None or P.multipliers is None:
        return None
    nb = sum(1 for x in sources if x < 0)
    if sum(1 for x in P.sources if x < 0) != nb:
        return None
    by_obstacle = {x: lam for x, lam in zip(P.sources[nb:], P.multipliers[nb:].tolist())}
    return np.array(P.multipliers[:nb].tolist() + [by_obstacle.get(x, math.nan) for x in sources[nb:]])


def free_polytope_reference(obstacles: Sequence[Any], bounds: tuple[Any, Any], seed: Any, *,
                            require: Sequence[Any] = (), tolerance: float = TOLERANCE,
                            max_iterations: int = MAX_ITERATIONS, tol: float = 1e-9) -> Polytope:
    """`free_polytope` with cvxpy for both steps: a QP per visited obstacle for its nearest point in
    ellipsoid coordinates, and the log-det program for the ellipsoid (the IRIS formulation)."""
    import cvxpy as cp

    S = np.asarray(seed, dtype=float)
    n = S.shape[-1]
    A0, b0 = _normalized(bounds, n)
    R = np.asarray(require, dtype=float).reshape(-1, n)
    items = [np.asarray(o, dtype=float).reshape(-1, n) for o in obstacles]
    scale = max([1.0, float(np.max(np.abs(S)))] + [float(np.max(np.abs(V))) for V in items if len(V)])
    tol_abs = tol * scale
    C, d = seed_ellipsoid(S, scale)
    P = None
    for it in range(1, max_iterations + 1):
        Cinv = np.linalg.inv(C)
        order = sorted(range(len(items)),
                       key=lambda i: float(np.min(np.sum(((items[i] - d) @ Cinv) ** 2, axis=1))))
        rows_a, rows_b, src = [], [], []
        alive = [not np.any(np.all(items[i] @ A0.T >= b0 - tol_abs, axis=0)) for i in range(len(items))]
        for i in order:
            if not alive[i]:
                continue
            Y = (items[i] - d) @ Cinv
            lam = cp.Variable(len(Y), nonneg=True)
            y = Y.T @ lam
            cp.Problem(cp.Minimize(cp.sum_squares(y)), [cp.sum(lam) == 1]).solve(solver=cp.CLARABEL)
            yv = Y.T @ np.asarray(lam.value).ravel()
            a = Cinv @ yv
            a /= np.linalg.norm(a)
            b = float(a @ (C @ yv + d))
            if len(R) and np.max(R @ a) > b - tol_abs:
                a, b = _fallback_plane(items[i], np.vstack([R, d[None]]), tol_abs)
            rows_a.append(a)
            rows_b.append(b)
            src.append(i)
            for j in range(len(items)):
                if alive[j] and np.all(items[j] @ a >= b - 1e-7 * scale):
                    alive[j] = False
        A = np.vstack([A0] + [np.array(rows_a).reshape(-1, n)])
        b = np.concatenate([b0, np.array(rows_b)])
        C1, d1 = inscribed_ellipsoid_reference(A, b)
        P = Polytope(A, b, C1, d1, (-1,) * len(b0) + tuple(src), it)
        done = _growth(C1, C) < tolerance
        C, d = C1, d1
        if done:
            break
    return P


# ------------------------------------------------------------------------------- Algorithm 2

def cylinder_support(A: np.ndarray, radius: float, half_height: float) -> np.ndarray:
    """Support function of the cylinder (disc in 2D) of `radius` and `half_height` at each row of A."""
    if A.shape[1] == 2:
        return radius * np.linalg.norm(A, axis=1)
    return radius * np.linalg.norm(A[:, :2], axis=1) + half_height * np.abs(A[:, 2])


SIDES = 16                # sides of the polygon circumscribing the robot's disc


def cylinder_points(center: np.ndarray, radius: float, half_height: float, sides: int = SIDES) -> np.ndarray:
    """Vertices of the prism circumscribing the cylinder (the polygon circumscribing the disc in 2D)."""
    return center + _prism(center.size, float(radius), float(half_height), sides)


@lru_cache(maxsize=256)
def _prism(n: int, radius: float, half_height: float, sides: int) -> np.ndarray:
    """`cylinder_points` about the origin (read only: a few sizes recur at every step)."""
    k = np.arange(sides)
    R = radius / math.cos(math.pi / sides)
    ring = np.column_stack([R * np.cos(2 * math.pi * k / sides), R * np.sin(2 * math.pi * k / sides)])
    if n == 3:
        top = np.column_stack([ring, np.full(sides, half_height)])
        bot = np.column_stack([ring, np.full(sides, -half_height)])
        ring = np.vstack([top, bot])
    ring.flags.writeable = False
    return ring


@dataclass(frozen=True, eq=False)
class DirectedRegion:
    """The result of Algorithm 2: `polytope` (IRIS region in position space), `free` the positions of
    the dilated robot's centre that keep it inside (each row moved in by the cylinder's support),
    `lookahead` the point q that was kept, and the velocity set F(p, ε) = (free − p)/τ as (G, h)."""

    polytope: Polytope
    free_A: np.ndarray
    free_b: np.ndarray
    lookahead: np.ndarray
    factor: float
    G: np.ndarray
    h: np.ndarray
    tried: int = 1


SKIP_BLOCKED = True       # skip a look-ahead point whose IRIS must fail (`_blocked`), but the last


def _blocked(obs: _Obstacles, seed: np.ndarray, require: np.ndarray, tol: float) -> bool:
    """Whether `free_polytope` must raise SeedInObstacle for this seed and these required points,
    from any start: a required point lies inside an obstacle, deeper than a thousand times the
    tolerance. Every plane IRIS keeps has the required points within the tolerance on its near side,
    so none excludes that obstacle; IRIS then visits it, and no plane, its own or the fallback's,
    separates it from a point inside it."""
    n = obs.n
    scale = max(obs.scale, float(np.max(np.abs(np.vstack([seed.reshape(-1, n), require])))), 1.0)
    return obs.holds_deep(require, 1e3 * tol * scale)


def directed_polytope(obstacles: Sequence[Any], bounds: tuple[Any, Any], p: Any, u_pref: Any, tau: float,
                      radius: float, half_height: float, *, start: Polytope | None = None,
                      lookahead: Sequence[float] = LOOKAHEAD, at_p: tuple[float, float] | None = None,
                      **kw) -> DirectedRegion:
    """Algorithm 2: the largest collision-free directed polytope from p toward p + ū·τ.

    Tries q = p + ū·s·τ for s in `lookahead`; each try runs IRIS seeded with the segment p–q and
    requiring the dilated robot's shape (the prism circumscribing the cylinder of `radius`,
    `half_height`) at p and at q inside; the first success is returned. `at_p` replaces the sizes
    required at p (the planner's recovery uses the true sizes there; they also apply to q = p).
    Raises `SeedInObstacle` when even q = p fails.
    """
    p = np.asarray(p, dtype=float)
    u = np.asarray(u_pref, dtype=float)
    obstacles = prepare(obstacles, p.size)          # once for every look-ahead point
    rp, hp = at_p if at_p is not None else (radius, half_height)
    last: SeedInObstacle | None = None
    for tried, s in enumerate(lookahead, 1):
        q = p + u * (s * tau)
        seed = np.vstack([p, q]) if s > 0 and np.linalg.norm(q - p) > 1e-9 else p
        # at s = 0, q is p itself: only the sizes required at p apply (else the recovery's last try
        # would require the dilated shape at p after all, and a drifted robot could never recover)
        req = (cylinder_points(p, rp, hp) if seed.ndim == 1 else
               np.vstack([cylinder_points(p, rp, hp), cylinder_points(q, radius, half_height)]))
        if SKIP_BLOCKED and tried < len(lookahead) and _blocked(obstacles, seed, req, kw.get("tol", 1e-9)):
            last = SeedInObstacle("an obstacle meets the required points")
            start = None
            continue
        try:
            P = free_polytope(obstacles, bounds, seed, require=req, start=start, **kw)
        except SeedInObstacle as exc:
            last = exc
            start = None
            continue
        off = cylinder_support(P.A, radius / math.cos(math.pi / SIDES), half_height)
        fb = P.b - off
        # F(p, ε): p + u τ ∈ free  ⇔  (A τ) u ≤ b' − A p  (p itself is inside unless `at_p` relaxed it)
        return DirectedRegion(P, P.A, fb, q, s, P.A * tau, fb - P.A @ p, tried)
    raise last if last is not None else SeedInObstacle("no look-ahead point")
