"""Robot models, tracking-error tables and motion sets (rmc.runtime.models), checked by simulating f."""

from __future__ import annotations

import math
import zlib

import numpy as np
import pytest
from scipy.optimize import linprog

from rmc.runtime import models as md
from rmc.runtime.models import State

NAMES = ["holonomic", "differential_drive", "humanoid", "quadrotor"]


def test_stored_tables_are_the_rebuilt_ones():
    assert md.DATA.read_text(encoding="utf-8") == md.dump_tables()


def test_zero_error_when_the_reference_is_the_current_motion():
    m = md.model("holonomic")
    assert md.tracking_error(m, State((0.0, 0.0), (0.5, 0.2)), (0.5, 0.2)) == 0.0
    q = md.model("quadrotor")
    assert md.tracking_error(q, State((0.0, 0.0, 1.0), (0.3, 0.0, 0.1), 0.0, (0.0, 0.0, 0.0)),
                             (0.3, 0.0, 0.1)) < 1e-12


def sample_in(G, h, rng, n, scale, k=40):
    """Up to k uniform samples of {u : G u <= h}, drawn in the polytope's bounding box so that small
    sets (a quadrotor's at small epsilon) are sampled as densely as large ones."""
    bounds = [(-scale, scale)] * n
    lo, hi = np.empty(n), np.empty(n)
    for i in range(n):
        c = np.zeros(n)
        c[i] = 1.0
        lo[i] = linprog(c, A_ub=G, b_ub=h, bounds=bounds).x[i]
        hi[i] = linprog(-c, A_ub=G, b_ub=h, bounds=bounds).x[i]
    U = rng.uniform(lo, hi, (4000, n))
    return U[np.all(U @ G.T <= h, axis=1)][:k]


@pytest.mark.parametrize("name,eps", [(n, e) for n in NAMES for e in (0.05, 0.1, 0.2)])
def test_every_reference_in_the_motion_set_is_tracked_within_epsilon(name, eps):
    """Eq. (1): γ(z, u) ≤ ε for u ∈ R̂(z, ε), by simulation of the controller from random states."""
    m = md.model(name)
    n = m.dimension
    rng = np.random.default_rng(zlib.crc32(f"{name} {eps}".encode()))
    checked = 0
    for _ in range(6):
        if name == "quadrotor":
            z = State((0.0, 0.0, 1.0), tuple(rng.uniform(-0.6, 0.6, 3) * m.max_speed), 0.0,
                      tuple(rng.uniform(-0.1, 0.1, 3) * m.max_acceleration))
        elif m.controller == "lqr_unicycle":
            th, sp = rng.uniform(-math.pi, math.pi), rng.uniform(0, m.max_speed)
            z = State((0.0, 0.0), (sp * math.cos(th), sp * math.sin(th)), th)
        else:
            z = State((0.0, 0.0), tuple(rng.uniform(-0.6, 0.6, 2) * m.max_speed))
        S = md.motion_set(m, z, eps)
        if S.empty:
            continue
        for u in sample_in(S.G, S.h, rng, n, m.max_speed, 8):
            assert md.tracking_error(m, z, u) <= eps + 1e-9, (z, u)
            checked += 1
    assert checked > 0


@pytest.mark.parametrize("name,eps", [(n, e) for n in ("differential_drive", "humanoid") for e in (0.05, 0.1)])
def test_a_reference_the_unicycle_table_passes_is_tracked_within_epsilon(name, eps):
    """`models.tracks_within` (the point test the planner brakes with): every reference it passes,
    slower along the heading or anywhere on the grid's range, is tracked within ε by simulation, and
    it passes every sampled reference of the motion set (it reads the same cells)."""
    m = md.model(name)
    rng = np.random.default_rng(zlib.crc32(f"tracks {name} {eps}".encode()))
    passed = 0
    for _ in range(8):
        th, sp = rng.uniform(-math.pi, math.pi), rng.uniform(0, m.max_speed)
        heading = np.array([math.cos(th), math.sin(th)])
        z = State((0.0, 0.0), tuple(sp * heading), th)
        slower = [f * sp * heading for f in (0.0, 0.25, 0.5, 0.9)]
        anywhere = list(rng.uniform(-m.max_speed, m.max_speed, (6, 2)))
        for u in slower + anywhere:
            if md.tracks_within(m, z, u, eps):
                passed += 1
                assert md.tracking_error(m, z, u) <= eps + 1e-9, (z, u)
        S = md.motion_set(m, z, eps)
        if not S.empty:
            for u in sample_in(S.G, S.h, rng, 2, m.max_speed, 6):
                assert md.tracks_within(m, z, u, eps), (z, u)
    assert passed > 0
    assert not md.tracks_within(m, State((0.0, 0.0), (0.0, 0.0), 0.0), (2 * m.max_speed, 0.0), eps)


@pytest.mark.parametrize("name", NAMES)
def test_motion_set_holds_the_current_velocity_and_respects_the_speed_limit(name):
    m = md.model(name)
    n = m.dimension
    v = np.zeros(n)
    v[0] = 0.5 * m.max_speed
    z = State((0.0,) * n, tuple(v), 0.0, (0.0,) * n if n == 3 else None)
    S = md.motion_set(m, z, 0.1)
    assert not S.empty
    assert np.all(S.G @ v <= S.h + 1e-9)
    far = np.zeros(n)
    far[1] = 1.01 * m.max_speed
    assert not np.all(S.G @ far <= S.h)


@pytest.mark.parametrize("eps", [0.02, 0.05])
def test_quadrotor_box_at_small_epsilon_is_the_exact_linear_interval(eps):
    """At small ε the table's grid (0.05 m/s) is coarse against the feasible interval (about 0.07 m/s
    each way at ε = 0.05); the box comes from the unsaturated closed loop instead: wide, not collapsed
    onto v₀, and its faces are exactly where the error reaches the per-axis budget ε/√3."""
    m = md.model("quadrotor")
    budget = eps / math.sqrt(3)
    for a in (0.0, 0.3, -0.7):
        z = State((0.0, 0.0, 1.0), (0.4, -0.2, 0.1), 0.0, (a, 0.0, a / 2))
        S = md.motion_set(m, z, eps)
        assert not S.empty
        v0 = np.array(z.velocity)
        hi, lo = S.h[:3] - v0, -S.h[3:6] - v0                 # the box of u − v₀
        assert np.all(hi - lo > 1.2 * eps)
        for k in range(3):
            for side in (lo[k], hi[k]):
                u = v0.copy()
                u[k] += side
                axis = "h" if k < 2 else "v"
                e = md._sim_quad(m, axis, np.array([v0[k] - u[k]]), np.array([z.acceleration[k]]), 300)
                assert np.max(np.abs(e)) == pytest.approx(budget, rel=1e-4)
