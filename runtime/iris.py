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
edges, and in 3D triangles of vertex triples, vectorized over obstacles), and the ellipsoid by a
primal-dual interior-point method on the 5 (2D) or 9 (3D) unknowns of (C, d). `free_polytope_reference`
runs the same alternation with cvxpy: one QP per obstacle for the nearest point and the log-det program.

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
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Sequence

import numpy as np

from . import qp

TOLERANCE = 2e-2          # relative growth of det C below which the alternation stops (as in IRIS)
MAX_ITERATIONS = 20
SIGMA = 0.1               # centring of the ellipsoid's interior-point steps, after a short step
SIGMA_FAST = 0.02         # and after a nearly full one
THIN = 1e-4               # relative size of the infinitesimal axes of a seed ellipsoid
LOOKAHEAD = (1.0, 0.7, 0.5, 0.3, 0.15, 0.0)   # Algorithm 2, line 1: τ, 0.7τ, 0.5τ, …, 0


class SeedInObstacle(ValueError):
    """A required point (or the seed) cannot be kept apart from an obstacle or lies outside the bounds."""


@dataclass(frozen=True, eq=False)
class Polytope:
    """{x : A x ≤ b} with unit-norm rows, and its inscribed ellipsoid {C y + d : ‖y‖ ≤ 1}.

    `sources[i]` is -1 for a row of the bounds and the obstacle's index for a separating plane.
    """

    A: np.ndarray
    b: np.ndarray
    C: np.ndarray
    d: np.ndarray
    sources: tuple[int, ...] = ()
    iterations: int = 0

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
        return Polytope(self.A, self.b - offsets, self.C, self.d, self.sources, self.iterations)


# ------------------------------------------------------------------------------- nearest points

@lru_cache(maxsize=64)
def _index_sets(k: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    pairs = np.array(list(itertools.combinations(range(k), 2)), dtype=np.intp).reshape(-1, 2)
    triples = (np.array(list(itertools.combinations(range(k), 3)), dtype=np.intp).reshape(-1, 3)
               if n == 3 else np.zeros((0, 3), dtype=np.intp))
    return pairs, triples


def _nearest_on_hulls(Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For a batch Y (M, k, n) of vertex sets, the point of each convex hull nearest to the origin and
    its squared norm. Exact when the origin lies outside the hull: the nearest point lies on a vertex,
    an edge (2D), or a triangle of three vertices (3D), and segments or triangles through the interior
    are never nearer than the boundary."""
    M, k, n = Y.shape
    best = Y                                             # candidates: the vertices
    pairs, triples = _index_sets(k, n)
    cands = [Y]
    if len(pairs):
        a, b = Y[:, pairs[:, 0]], Y[:, pairs[:, 1]]
        e = b - a
        ee = np.einsum("mpi,mpi->mp", e, e)
        t = np.clip(-np.einsum("mpi,mpi->mp", a, e) / np.where(ee > 0, ee, 1.0), 0.0, 1.0)
        cands.append(a + t[..., None] * e)
    if len(triples):
        a, b, c = Y[:, triples[:, 0]], Y[:, triples[:, 1]], Y[:, triples[:, 2]]
        nrm = np.cross(b - a, c - a)
        nn = np.einsum("mpi,mpi->mp", nrm, nrm)
        ok = nn > 1e-24 * (np.einsum("mpi,mpi->mp", b - a, b - a) ** 2 + 1e-300)
        x = nrm * (np.einsum("mpi,mpi->mp", a, nrm) / np.where(ok, nn, 1.0))[..., None]
        inside = ok
        for p, q in ((a, b), (b, c), (c, a)):
            inside = inside & (np.einsum("mpi,mpi->mp", np.cross(q - p, x - p), nrm) >= 0.0)
        cands.append(np.where(inside[..., None], x, np.inf))
    best = np.concatenate(cands, axis=1)
    sq = np.einsum("mpi,mpi->mp", best, best)
    j = np.argmin(sq, axis=1)
    rows = np.arange(M)
    return best[rows, j], sq[rows, j]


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


def _separated(V: np.ndarray, a: np.ndarray, b: float, tol: float) -> bool:
    return bool(np.all(V @ a >= b - tol))


# ------------------------------------------------------------------------------- separating planes

class _Obstacles:
    """Obstacle vertex arrays, padded to one (N, k_max, n) array by repeating each one's last vertex
    (a repeated vertex changes neither the hull nor any test below)."""

    def __init__(self, obstacles: Sequence[Any], n: int):
        items = [np.asarray(o, dtype=float).reshape(-1, n) for o in obstacles]
        items = [V for V in items if len(V)]
        self.n = n
        self.counts = np.array([len(V) for V in items], dtype=np.intp)
        kmax = int(self.counts.max()) if len(items) else 1
        if len(items) and np.all(self.counts == kmax):
            self.V = np.stack(items) if items else np.zeros((0, kmax, n))
        else:
            self.V = np.zeros((len(items), kmax, n))
            for i, V in enumerate(items):
                self.V[i, :len(V)] = V
                self.V[i, len(V):] = V[-1]
        self.items = items
        self.scale = max(1.0, float(np.max(np.abs(self.V)))) if len(items) else 1.0


def _drop_outside(obs: _Obstacles, A: np.ndarray, b: np.ndarray, tol: float) -> np.ndarray:
    """Indices of obstacles not excluded by a single row of the bounds."""
    if not len(obs.items):
        return np.zeros(0, dtype=np.intp)
    out = np.all(obs.V @ A.T >= b - tol, axis=1).any(axis=1)
    return np.flatnonzero(~out)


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
    """IRIS's plane step (line 5 of Algorithm 2) for the obstacles `candidates`."""
    n = obs.n
    if not len(candidates):
        return np.zeros((0, n)), np.zeros(0), []
    Cinv = np.linalg.inv(C)
    V = obs.V[candidates]
    counts = obs.counts[candidates]
    Y = (V - d) @ Cinv                                   # C symmetric: C⁻¹ (x − d) for every vertex
    # visiting order: the nearest vertex in ellipsoid coordinates (cheap, as in IRIS's implementation)
    order = np.argsort(np.min(np.einsum("mki,mki->mk", Y, Y), axis=1), kind="stable")
    V, Y, counts, ids = V[order], Y[order], counts[order], candidates[order]
    alive = np.ones(len(ids), dtype=bool)
    rows_a: list[np.ndarray] = []
    rows_b: list[float] = []
    sources: list[int] = []
    cache: dict[int, np.ndarray] = {}
    pos = 0
    while True:
        live = np.flatnonzero(alive[pos:])
        if not len(live):
            break
        pos += int(live[0])
        if pos not in cache:
            # exact nearest points for the next few live obstacles, batched by vertex count
            nxt = pos + live[:batch] - live[0]
            for k in np.unique(counts[nxt]):
                js = nxt[counts[nxt] == k]
                if n == 3 and k > 10:
                    for j in js:
                        cache[int(j)] = _nearest_on_hull_large(Y[j, :k])[0]
                else:
                    y, _ = _nearest_on_hulls(Y[js, :k])
                    for j, yj in zip(js, y):
                        cache[int(j)] = yj
        y = cache.pop(pos)
        i = int(ids[pos])
        if float(y @ y) <= (tol / obs.scale) ** 2:
            raise SeedInObstacle(f"the ellipsoid's centre lies in obstacle {i}")
        x = C @ y + d
        a = Cinv @ y
        a = a / np.linalg.norm(a)
        b = float(a @ x)
        # the nearest point is a supporting point only when the centre is outside the hull
        if not _separated(V[pos], a, b, tol * 10):
            raise SeedInObstacle(f"the ellipsoid's centre lies in obstacle {i}")
        if len(require) and np.max(require @ a) > b - tol:
            try:
                a, b = _fallback_plane(obs.items[i], np.vstack([require, d[None]]), tol)
            except SeedInObstacle:                       # the centre may go: the next ellipsoid re-centres
                a, b = _fallback_plane(obs.items[i], require, tol)
        rows_a.append(a)
        rows_b.append(b)
        sources.append(i)
        alive[pos] = False
        rest = pos + 1 + np.flatnonzero(alive[pos + 1:])
        if len(rest):
            gone = np.all(V[rest] @ a >= b - tol, axis=1)
            alive[rest[gone]] = False
        pos += 1
    return np.array(rows_a).reshape(-1, n), np.array(rows_b), sources


# ------------------------------------------------------------------------------- inscribed ellipsoid

@lru_cache(maxsize=4)
def _sym_layout(n: int):
    """The coordinates of a symmetric n×n matrix: the diagonal, then the upper triangle. Returns the
    index pairs (P, Q), the matrix of coordinate indices, the weights making gᵀ E_k a = w_k (g_P a_Q +
    g_Q a_P), and B whose columns are vec(E_k), for Hessians of log det."""
    pairs = [(i, i) for i in range(n)] + list(itertools.combinations(range(n), 2))
    P = np.array([p for p, _ in pairs], dtype=np.intp)
    Q = np.array([q for _, q in pairs], dtype=np.intp)
    index = np.zeros((n, n), dtype=np.intp)
    B = np.zeros((n * n, len(pairs)))
    for k, (p, q) in enumerate(pairs):
        index[p, q] = index[q, p] = k
        B[p * n + q, k] = 1.0
        B[q * n + p, k] = 1.0
    w = np.where(P == Q, 0.5, 1.0)
    return P, Q, index, w, B


def _sym_coords(C: np.ndarray) -> np.ndarray:
    P, Q, _, _, _ = _sym_layout(C.shape[0])
    return C[P, Q].copy()


def _positive_definite(C: np.ndarray) -> bool:
    # Sylvester's criterion: every leading principal minor positive
    if C[0, 0] <= 0:
        return False
    m2 = C[0, 0] * C[1, 1] - C[0, 1] * C[1, 0]
    if m2 <= 0:
        return False
    return C.shape[0] == 2 or float(np.linalg.det(C)) > 0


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
                        *, tol: float = 1e-9, max_iterations: int = 100) -> tuple[np.ndarray, np.ndarray]:
    """The maximum-volume ellipsoid {C y + d : ‖y‖ ≤ 1} in {A x ≤ b} (A rows unit, polytope bounded).

    Primal-dual interior-point method (Boyd & Vandenberghe, Sect. 11.7) on z = (entries of C, d) for
    min −log det C s.t. fᵢ = ‖C aᵢ‖ + aᵢᵀ d − bᵢ ≤ 0. `start` is a strictly interior guess (warm start);
    without one the Chebyshev ball is used. `tol` bounds the duality gap of log det C.

    >>> C, d = inscribed_ellipsoid(np.array([[1., 0], [0, 1], [-1, 0], [0, -1]]), np.array([1., 1, 0, 0]))
    >>> np.round(C, 6).tolist(), np.round(d, 6).tolist()
    ([[0.5, 0.0], [0.0, 0.5]], [0.5, 0.5])
    """
    A = np.asarray(A, dtype=float)
    b = np.asarray(b, dtype=float)
    m, n = A.shape
    P, Q, index, wk, B = _sym_layout(n)
    K = len(P)
    # ∇² of ‖C aᵢ‖ needs Mᵢᵀ Mᵢ with Mᵢ = [E_1 aᵢ … E_K aᵢ]
    Mi = np.zeros((m, n, K))
    for k in range(K):
        Mi[:, P[k], k] += A[:, Q[k]]
        if P[k] != Q[k]:
            Mi[:, Q[k], k] += A[:, P[k]]
    MtM = np.einsum("ipk,ipl->ikl", Mi, Mi).reshape(m, K * K)
    guess = _fit_inside(A, b, *start) if start is not None else None
    if guess is None:
        c, rad = chebyshev_center(A, b)
        if rad <= 0:
            raise SeedInObstacle("the polytope has no interior")
        guess = (0.9 * rad * np.eye(n), c)
    C, d = guess
    x = _sym_coords(C)
    d = np.array(d, dtype=float)
    g = A @ C
    r = np.sqrt(np.einsum("ip,ip->i", g, g))
    s = b - A @ d - r
    lam = 1.0 / (m * s)
    ww2 = 2.0 * np.outer(wk, wk)
    zeros_n = np.zeros(n)
    sigma = SIGMA
    for _ in range(max_iterations):
        Ci = np.linalg.inv(C)
        grad0 = -2.0 * wk * Ci[P, Q]                     # ∂(−log det C)/∂x_k = −tr(C⁻¹ E_k)
        X = Ci[Q[:, None], P[None, :]]                   # tr(C⁻¹ E_k C⁻¹ E_l), E_k = w_k(e_p e_qᵀ + e_q e_pᵀ)
        H0 = ww2 * (X * X.T + Ci[Q[:, None], Q[None, :]] * Ci[P[:, None], P[None, :]])
        q = (g[:, P] * A[:, Q] + g[:, Q] * A[:, P]) * (wk / r[:, None])   # ∂‖C aᵢ‖/∂x
        J = np.hstack([q, A])
        g0 = np.concatenate([grad0, zeros_n])
        rd = g0 + J.T @ lam
        mu = float(s @ lam) / m
        if mu * m < tol and float(np.max(np.abs(rd))) < tol:
            break
        w = lam / r
        H = (J.T * (lam / s)) @ J
        H[:K, :K] += H0 + (w @ MtM).reshape(K, K) - (q.T * w) @ q
        # path following toward the centre at a tenth of the current gap; s = b − A d − ‖C a‖ changes
        # by −J Δz to first order
        rc = sigma * mu - lam * s
        try:
            dz = np.linalg.solve(H, -rd - J.T @ (rc / s))
        except np.linalg.LinAlgError:
            break
        ds = -(J @ dz)
        dl = (rc - lam * ds) / s
        dx, dd = dz[:K], dz[K:]
        dC = dx[index]
        step = min(1.0, 0.99 * _max_step(lam, dl), 0.99 * _max_step_soc(A, b, g, d, s, A @ dC, dd))
        while not _positive_definite(x[index] + step * dC) and step > 1e-12:
            step *= 0.5
        x = x + step * dx
        C = x[index]
        d = d + step * dd
        g = A @ C
        r = np.sqrt(np.einsum("ip,ip->i", g, g))
        s = b - A @ d - r
        lam = lam + step * dl
        sigma = SIGMA_FAST if step > 0.9 else SIGMA
        if s.min() <= 0:                                 # rounding at the boundary: stop where we were
            break
    return C, d


def _max_step_soc(A, b, g, d, s, h, dd) -> float:
    """The largest α ≤ 1 keeping ‖(g + α h)ᵢ‖ ≤ bᵢ − aᵢ·(d + α dd) − 0.01 sᵢ for every row: the
    exact step to the (shrunk) boundary of the second-order cone constraints, by the quadratic in α."""
    beta = b - A @ d - 0.01 * s
    e = A @ dd
    qa = np.einsum("ip,ip->i", h, h) - e * e
    qb = 2.0 * (np.einsum("ip,ip->i", g, h) + beta * e)
    qc = np.einsum("ip,ip->i", g, g) - beta * beta       # < 0: strictly inside now
    # the first α > 0 where qa α² + qb α + qc = 0, or where β − α e reaches 0
    disc = qb * qb - 4.0 * qa * qc
    with np.errstate(divide="ignore", invalid="ignore"):
        sq = np.sqrt(np.maximum(disc, 0.0))
        r1 = np.where(np.abs(qa) > 1e-300, (-qb + sq) / (2.0 * qa), -qc / qb)
        lin = np.where(e > 0, beta / e, np.inf)
    r1 = np.where((disc >= 0) & (r1 > 0), r1, np.inf)
    return float(min(1.0, np.min(r1), np.min(lin)))


def _max_step(v: np.ndarray, dv: np.ndarray) -> float:
    """The largest α ≤ 1 with v + α dv ≥ 0 (v > 0)."""
    neg = dv < 0
    return min(1.0, float(np.min(-v[neg] / dv[neg]))) if neg.any() else 1.0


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
    alternation from a previous ellipsoid (a Polytope or (C, d)). Raises `SeedInObstacle` when the seed
    or a required point is in an obstacle or outside the bounds.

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
    obs = _Obstacles(obstacles, n)
    scale = max(obs.scale, float(np.max(np.abs(pts))), 1.0)
    tol_abs = tol * scale
    candidates = _drop_outside(obs, A0, b0, tol_abs)
    if start is not None:
        C, d = (start.C, start.d) if isinstance(start, Polytope) else start
        C, d = np.asarray(C, dtype=float), np.asarray(d, dtype=float)
        if np.any(A0 @ d >= b0):
            C, d = seed_ellipsoid(S, scale)
    else:
        C, d = seed_ellipsoid(S, scale)
    P = None
    for it in range(1, max_iterations + 1):
        Ap, bp, src = separating_planes(obs, candidates, C, d, R, tol_abs)
        A = np.vstack([A0, Ap])
        b = np.concatenate([b0, bp])
        C1, d1 = inscribed_ellipsoid(A, b, (C, d))
        P = Polytope(A, b, C1, d1, (-1,) * len(b0) + tuple(src), it)
        done = _growth(C1, C) < tolerance
        C, d = C1, d1
        if done:
            break
    return P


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
    k = np.arange(sides)
    R = radius / math.cos(math.pi / sides)
    ring = np.column_stack([R * np.cos(2 * math.pi * k / sides), R * np.sin(2 * math.pi * k / sides)])
    if center.size == 2:
        return center + ring
    top = np.column_stack([ring, np.full(sides, half_height)])
    bot = np.column_stack([ring, np.full(sides, -half_height)])
    return center + np.vstack([top, bot])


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


def directed_polytope(obstacles: Sequence[Any], bounds: tuple[Any, Any], p: Any, u_pref: Any, tau: float,
                      radius: float, half_height: float, *, start: Polytope | None = None,
                      lookahead: Sequence[float] = LOOKAHEAD, at_p: tuple[float, float] | None = None,
                      **kw) -> DirectedRegion:
    """Algorithm 2: the largest collision-free directed polytope from p toward p + ū·τ.

    Tries q = p + ū·s·τ for s in `lookahead`; each try runs IRIS seeded with the segment p–q and
    requiring the dilated robot's shape (the prism circumscribing the cylinder of `radius`,
    `half_height`) at p and at q inside; the first success is returned. `at_p` replaces the sizes
    required at p (the planner's recovery uses the true sizes there). Raises `SeedInObstacle` when even
    q = p fails.
    """
    p = np.asarray(p, dtype=float)
    u = np.asarray(u_pref, dtype=float)
    rp, hp = at_p if at_p is not None else (radius, half_height)
    last: SeedInObstacle | None = None
    for tried, s in enumerate(lookahead, 1):
        q = p + u * (s * tau)
        seed = np.vstack([p, q]) if s > 0 and np.linalg.norm(q - p) > 1e-9 else p
        req = np.vstack([cylinder_points(p, rp, hp), cylinder_points(q, radius, half_height)])
        try:
            P = free_polytope(obstacles, bounds, seed, require=req, start=start, **kw)
        except SeedInObstacle as exc:
            last = exc
            start = None
            continue
        off = cylinder_support(P.A, radius / math.cos(math.pi / SIDES), half_height)
        fb = P.b - off
        # F(p, ε): p + u τ ∈ free  ⇔  (A τ) u ≤ b' − A p  (p itself is inside by construction)
        return DirectedRegion(P, P.A, fb, q, s, P.A * tau, fb - P.A @ p, tried)
    raise last if last is not None else SeedInObstacle("no look-ahead point")
