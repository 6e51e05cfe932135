"""The per-robot quadratic program of Eq. (7), Sect. 5.2 of the paper.

    u* = argmin  ω‖u − v‖² + ‖u − w‖²   subject to  G u ≤ h,

where v is the current velocity, w = ū + repulsion the corrected preferred velocity, and the rows of
(G, h) are the motion set R̂(z, ε), the free-space set F(p, ε) and one velocity-obstacle half-plane per
neighbour. Completing the square, the cost is (1 + ω)‖u − c‖² + const with c = (ω v + w)/(1 + ω): the
solution is the Euclidean projection of c onto the polytope {G u ≤ h}.

Three solvers of the same problem:

- `project` (the fast path): the dual active-set method of Goldfarb and Idnani (1983) for a unit
  Hessian, in numpy. In R² and R³ at most n constraints are active, so it finishes in a handful of
  small rank updates; it detects infeasibility exactly (a violated row that is a non-negative
  combination of active rows).
- `solve_reference`: the problem formulated once in cvxpy and solved by Clarabel (used by tests).
- `solve_clarabel`: the same problem through Clarabel's own Python API, for the benchmark's comparison.

cvxpy and clarabel are imported inside the functions that need them, never at module level.

References
- D. Goldfarb, A. Idnani, "A numerically stable dual method for solving strictly convex quadratic
  programs", Mathematical Programming 27 (1983).
- J. Alonso-Mora et al., "Collision avoidance for aerial vehicles in multi-agent scenarios",
  Autonomous Robots 39 (2015), the cost of Eq. (7).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

OPTIMAL = "optimal"
INFEASIBLE = "infeasible"


@dataclass(frozen=True, eq=False)
class QPResult:
    """`x` the minimizer (the last iterate when infeasible), `active` the indices of the rows of G
    active at x with positive multipliers `multipliers`, `status` OPTIMAL or INFEASIBLE."""

    x: np.ndarray
    status: str
    active: tuple[int, ...] = ()
    multipliers: tuple[float, ...] = ()
    iterations: int = 0

    @property
    def feasible(self) -> bool:
        return self.status == OPTIMAL


def project(c, G, h, *, tol: float = 1e-10, max_iterations: int | None = None) -> QPResult:
    """The point of {x : G x ≤ h} nearest to c (Goldfarb–Idnani with H = I).

    Rows need not be normalized; violations are compared after dividing by the row norm, so `tol` is
    a distance. An all-zero row with h < 0 makes the problem infeasible; with h ≥ 0 it is ignored.

    >>> r = project([2.0, 2.0], [[1.0, 0.0], [0.0, 1.0]], [1.0, 0.5])
    >>> r.x.tolist(), sorted(r.active)
    ([1.0, 0.5], [0, 1])
    """
    x = np.array(c, dtype=float)
    G = np.asarray(G, dtype=float).reshape(-1, x.size)
    h = np.asarray(h, dtype=float).reshape(-1)
    m, n = G.shape
    if m == 0:
        return QPResult(x, OPTIMAL)
    norms = np.sqrt(np.einsum("ij,ij->i", G, G))
    zero = norms < 1e-300
    if np.any(zero & (h < -tol)):
        return QPResult(x, INFEASIBLE)
    scale = np.where(zero, 1.0, norms)
    Gn = G / scale[:, None]
    hn = np.where(zero, np.inf, h / scale)
    limit = max_iterations if max_iterations is not None else 10 * (m + n) + 10

    active: list[int] = []
    lam: list[float] = []
    it = 0
    while True:
        viol = Gn @ x - hn
        p = int(np.argmax(viol))
        if viol[p] <= tol:
            break
        g = Gn[p]
        lam_p = 0.0
        while True:
            it += 1
            if it > limit:
                return QPResult(x, INFEASIBLE, tuple(active), tuple(lam), it)
            if active:
                N = Gn[active]                              # (q, n)
                # multiplier direction; the tiny ridge keeps nearly parallel active rows from
                # blowing r up (they are then all but dependent, and z below comes out ~0)
                NN = N @ N.T
                r = np.linalg.solve(NN + 1e-12 * np.eye(len(active)), N @ g)
                z = g - N.T @ r                             # primal direction (null space of N)
            else:
                r = np.zeros(0)
                z = g
            # largest step keeping the active multipliers non-negative (a blocking row leaves)
            t2, k = np.inf, -1
            for j in range(len(active)):
                if r[j] > 1e-12:
                    t = lam[j] / r[j]
                    if t < t2:
                        t2, k = t, j
            zz = float(z @ z)
            if zz <= 1e-12:
                if k < 0:
                    return QPResult(x, INFEASIBLE, tuple(active), tuple(lam), it)
                lam = [lj - t2 * rj for lj, rj in zip(lam, r)]
                lam_p += t2
                del active[k], lam[k]
                continue
            t1 = (float(g @ x) - hn[p]) / zz
            if t2 < t1:
                x = x - t2 * z
                lam = [lj - t2 * rj for lj, rj in zip(lam, r)]
                lam_p += t2
                del active[k], lam[k]
                continue
            x = x - t1 * z
            lam = [lj - t1 * rj for lj, rj in zip(lam, r)]
            active.append(p)
            lam.append(lam_p + t1)
            break
    keep = [i for i, l in enumerate(lam) if l > 0.0]
    return QPResult(x, OPTIMAL, tuple(active[i] for i in keep),
                    tuple(lam[i] / scale[active[i]] for i in keep), it)


def target(v, w, omega: float) -> np.ndarray:
    """The point c whose projection minimizes ω‖u − v‖² + ‖u − w‖²."""
    return (omega * np.asarray(v, dtype=float) + np.asarray(w, dtype=float)) / (1.0 + omega)


def solve(v, w, omega: float, G, h, *, tol: float = 1e-10) -> QPResult:
    """Eq. (7) by the fast path."""
    return project(target(v, w, omega), G, h, tol=tol)


def solve_reference(v, w, omega: float, G, h) -> QPResult:
    """Eq. (7) formulated in cvxpy and solved by Clarabel: the reference the tests compare against."""
    import cvxpy as cp

    v = np.asarray(v, dtype=float)
    w = np.asarray(w, dtype=float)
    G = np.asarray(G, dtype=float).reshape(-1, v.size)
    h = np.asarray(h, dtype=float).reshape(-1)
    u = cp.Variable(v.size)
    cost = omega * cp.sum_squares(u - v) + cp.sum_squares(u - w)
    problem = cp.Problem(cp.Minimize(cost), [G @ u <= h] if len(h) else [])
    problem.solve(solver=cp.CLARABEL, tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12)
    if problem.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
        return QPResult(np.full(v.size, np.nan), INFEASIBLE)
    x = np.asarray(u.value, dtype=float)
    slack = h - G @ x
    active = tuple(int(i) for i in np.flatnonzero(slack <= 1e-7 * (1 + np.abs(h))))
    return QPResult(x, OPTIMAL, active)


def solve_clarabel(v, w, omega: float, G, h) -> QPResult:
    """Eq. (7) through Clarabel's Python API directly (no cvxpy): P = 2(1 + ω) I, q = −2(ω v + w)."""
    import clarabel
    from scipy import sparse

    v = np.asarray(v, dtype=float)
    n = v.size
    G = np.asarray(G, dtype=float).reshape(-1, n)
    h = np.asarray(h, dtype=float).reshape(-1)
    P = sparse.csc_matrix(2.0 * (1.0 + omega) * np.eye(n))
    q = -2.0 * (omega * v + np.asarray(w, dtype=float))
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    solver = clarabel.DefaultSolver(P, q, sparse.csc_matrix(G), h, [clarabel.NonnegativeConeT(len(h))],
                                    settings)
    sol = solver.solve()
    if str(sol.status) not in ("Solved", "AlmostSolved", "SolverStatus.Solved"):
        return QPResult(np.full(n, np.nan), INFEASIBLE)
    return QPResult(np.asarray(sol.x, dtype=float), OPTIMAL)
