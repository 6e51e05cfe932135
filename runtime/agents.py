"""Avoidance of other agents (Sect. 5.1): velocity obstacles of cylinders, linearized to half-planes.

Agent j seen from robot i: relative position c = p_j − p_i, combined dilated radius R = r̂_i + r̂_j and
half-height H = ĥ_i + ĥ_j (r̂ = r + ε, ĥ = h + ε with h half the height). Reference velocity u of i
collides within the horizon τ with j moving at v_j iff w = u − v_j lies in the truncated cone

    VO = ∪_{t ∈ (0, τ]} (c + Cyl(R, H)) / t,

a convex set (a disc Cyl in 2D). Its support function in a unit direction n is
σ_VO(n) = (nᵀc + σ_Cyl(n)) / τ when nᵀc + σ_Cyl(n) ≤ 0 and +∞ otherwise, with
σ_Cyl(n) = R‖n_H‖ + H|n_V|. The half-plane {w : nᵀw ≥ σ_VO(n)} therefore never meets VO, for any such
n: the linearization picks the n that maximizes the margin g(n) = nᵀw₀ − σ_VO(n) of the current
relative velocity w₀ = v_i − v_j (the signed distance of w₀ to VO, as in the paper's "n_j, b_j
maximize the margin subject to A_j ∩ VO = ∅"). The search over n is a direction grid refined twice;
whatever direction it settles on, the half-plane is exact, so the search's accuracy costs only margin,
never safety.

Responsibility λ (½ between robots running this planner, 1 against a non-cooperative obstacle):
nᵀ(u − v_i) ≥ −λ g. Two robots that both take half satisfy nᵀ(u_i − u_j) ≥ σ_VO(n): their reference
trajectories do not bring the dilated cylinders into contact within τ (reciprocity as in [2]); the
direction grid is symmetric under n → −n so both robots find opposite normals.

References
- J. Alonso-Mora, T. Naegeli, R. Siegwart, P. Beardsley, "Collision avoidance for aerial vehicles in
  multi-agent scenarios", Autonomous Robots 39 (2015).
- J. van den Berg, S. Guy, M. Lin, D. Manocha, "Reciprocal n-body collision avoidance", ISRR 2009.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Sequence

import numpy as np


@dataclass(frozen=True)
class Agent:
    """A neighbouring robot or a dynamic obstacle: its position and velocity now, its true `radius`
    and full `height` (ignored in 2D), the tracking bound `epsilon` it keeps, and whether it runs this
    planner (`cooperative`: half responsibility) or keeps its velocity (full responsibility)."""

    position: tuple[float, ...]
    velocity: tuple[float, ...]
    radius: float
    height: float = 0.0
    epsilon: float = 0.0
    cooperative: bool = True
    name: str = ""


@dataclass(frozen=True, eq=False)
class HalfPlanes:
    """Rows G u ≤ h, one per agent in order, with the margin g of the current velocity for each."""

    G: np.ndarray
    h: np.ndarray
    margin: np.ndarray
    overlapping: np.ndarray


@lru_cache(maxsize=4)
def _directions(n: int) -> np.ndarray:
    """A direction grid symmetric under negation: 720 angles in 2D, about 2000 points in 3D."""
    if n == 2:
        a = np.arange(720) * (2 * math.pi / 720)
        return np.column_stack([np.cos(a), np.sin(a)])
    k = 1000
    i = np.arange(k) + 0.5
    z = i / k                                            # a Fibonacci lattice on the upper hemisphere
    phi = i * math.pi * (3 - math.sqrt(5))
    rho = np.sqrt(1 - z * z)
    half = np.column_stack([rho * np.cos(phi), rho * np.sin(phi), z])
    return np.vstack([half, -half])


def _tangent_basis(N: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors orthogonal to each row of N (3D), odd in N: basis(−n) = −basis(n)."""
    # the helper axis depends on |n| only, so the construction is odd in n
    helper = np.where((np.abs(N[:, 0]) < 0.9)[:, None], np.array([1.0, 0, 0]), np.array([0, 1.0, 0]))
    e1 = np.cross(N, helper)
    e1 /= np.linalg.norm(e1, axis=1)[:, None]
    e2 = np.cross(N, e1)
    return e1, e2


@lru_cache(maxsize=4)
def _direction_sizes(n: int) -> tuple[np.ndarray, np.ndarray | None]:
    """The horizontal norm and the vertical size (3D) of each direction of `_directions(n)`, which
    `_margins` weighs by the agents' radii and half heights."""
    D = _directions(n)
    if n == 2:
        return np.linalg.norm(D, axis=-1), None
    return np.linalg.norm(D[..., :2], axis=-1), np.abs(D[..., 2])


def _margins(Nd: np.ndarray, c: np.ndarray, w0: np.ndarray, R: np.ndarray, H: np.ndarray,
             tau: float, sizes: tuple[np.ndarray, np.ndarray | None] | None = None) -> np.ndarray:
    """g(n) for directions Nd (a, m, n) and agents a; −inf where the cone condition fails. `sizes`:
    the directions' horizontal norms and vertical sizes when known (the same for every agent)."""
    if sizes is not None:
        sig = R[:, None] * sizes[0] if Nd.shape[-1] == 2 else R[:, None] * sizes[0] + H[:, None] * sizes[1]
    elif Nd.shape[-1] == 2:
        sig = R[:, None] * np.linalg.norm(Nd, axis=-1)
    else:
        sig = R[:, None] * np.linalg.norm(Nd[..., :2], axis=-1) + H[:, None] * np.abs(Nd[..., 2])
    k = np.einsum("amn,an->am", Nd, c) + sig
    g = np.einsum("amn,an->am", Nd, w0) - k / tau
    return np.where(k <= 0, g, -np.inf)


def _best_directions(c: np.ndarray, w0: np.ndarray, R: np.ndarray, H: np.ndarray, tau: float
                     ) -> tuple[np.ndarray, np.ndarray]:
    a, n = c.shape
    D = _directions(n)
    Nd = np.broadcast_to(D, (a,) + D.shape)
    g = _margins(Nd, c, w0, R, H, tau, _direction_sizes(n))
    j = np.argmax(g, axis=1)
    best = D[j]
    step = 2 * math.pi / 720 if n == 2 else math.sqrt(4 * math.pi / len(D))
    for _ in range(2):
        offs = np.linspace(-step, step, 21 if n == 2 else 9)
        if n == 2:
            ang = np.arctan2(best[:, 1], best[:, 0])[:, None] + offs[None, :]
            cand = np.stack([np.cos(ang), np.sin(ang)], axis=-1)
        else:
            e1, e2 = _tangent_basis(best)
            A1, A2 = np.meshgrid(offs, offs, indexing="ij")
            cand = (best[:, None, :] + A1.reshape(1, -1, 1) * e1[:, None, :]
                    + A2.reshape(1, -1, 1) * e2[:, None, :])
            cand /= np.linalg.norm(cand, axis=-1, keepdims=True)
        cand = np.concatenate([best[:, None, :], cand], axis=1)
        gc = _margins(cand, c, w0, R, H, tau)
        j = np.argmax(gc, axis=1)
        best = cand[np.arange(a), j]
        step = step / 10 if n == 2 else step / 4
    gbest = _margins(best[:, None, :], c, w0, R, H, tau)[:, 0]
    return best, gbest


def velocity_obstacle_constraints(position: Any, velocity: Any, radius: float, half_height: float,
                                  agents: Sequence[Agent], tau: float) -> HalfPlanes:
    """One half-plane G_j u ≤ h_j per agent: the linearized velocity obstacle of Sect. 5.1.

    `radius` and `half_height` are the robot's dilated sizes r + ε and h + ε; each agent is dilated
    by its own ε. Agents whose dilated cylinders already overlap (no exact half-plane exists) get the
    constraint "move apart": nᵀ(u − v_j) ≥ penetration / τ along the line of centres (in 3D the axis,
    horizontal or vertical, of the smaller penetration), shared by responsibility.
    """
    p = np.asarray(position, dtype=float)
    v = np.asarray(velocity, dtype=float)
    n = p.size
    if not agents:
        return HalfPlanes(np.zeros((0, n)), np.zeros(0), np.zeros(0), np.zeros(0, dtype=bool))
    P = np.array([a.position for a in agents], dtype=float).reshape(-1, n)
    Vj = np.array([a.velocity for a in agents], dtype=float).reshape(-1, n)
    R = radius + np.array([a.radius + a.epsilon for a in agents])
    H = half_height + np.array([a.height / 2 + a.epsilon for a in agents])
    lam = np.array([0.5 if a.cooperative else 1.0 for a in agents])
    c = P - p
    w0 = v - Vj
    best, g = _best_directions(c, w0, R, H, tau)
    over = ~np.isfinite(g)
    if over.any():
        # overlapping already: separate along the line of centres (horizontal first in 3D), at a rate
        # that undoes the penetration of the dilated shapes within τ
        cc = -c[over]
        if n == 3:
            horiz = np.linalg.norm(cc[:, :2], axis=1)
            pen_h = R[over] - horiz
            pen_v = H[over] - np.abs(cc[:, 2])
            vert = pen_v < pen_h
            pen = np.where(vert, pen_v, pen_h)
            cc = np.where(vert[:, None], np.column_stack([np.zeros((len(cc), 2)), np.sign(cc[:, 2]) + (cc[:, 2] == 0)]),
                          np.column_stack([cc[:, :2], np.zeros(len(cc))]))
        else:
            pen = R[over] - np.linalg.norm(cc, axis=1)
        nrm = np.linalg.norm(cc, axis=1)
        fallback = np.zeros_like(cc)
        fallback[..., 0] = 1.0
        cc = np.where(nrm[:, None] > 1e-12, cc / np.maximum(nrm, 1e-300)[:, None], fallback)
        best[over] = cc
        g[over] = np.einsum("an,an->a", cc, w0[over]) - np.maximum(pen, 0.0) / tau
    # nᵀ(u − v) ≥ −λ g   ⇔   −nᵀ u ≤ −nᵀ v + λ g
    G = -best
    h = -(best @ v) + lam * g
    return HalfPlanes(G, h, g, over)


def repulsion(position: Any, radius: float, agents: Sequence[Agent], distance: float, gain: float
              ) -> np.ndarray:
    """The repulsive velocity of Sect. 5.2: away from each agent closer than `distance` (surface to
    surface, horizontally), with magnitude gain·(1/d − 1/distance), d floored at a tenth of it."""
    p = np.asarray(position, dtype=float)
    out = np.zeros_like(p)
    for a in agents:
        q = np.asarray(a.position, dtype=float)
        delta = p - q
        flat = delta.copy()
        if p.size == 3:
            flat[2] = 0.0
        dist = float(np.linalg.norm(flat))
        gap = dist - radius - a.radius
        if gap >= distance or dist < 1e-12:
            continue
        gap = max(gap, 0.1 * distance)
        out += gain * (1.0 / gap - 1.0 / distance) * flat / dist
    return out
