"""Robot models, tracking-error tables and motion sets (rmc.runtime.models), checked by simulating f."""

from __future__ import annotations

import math

import numpy as np
import pytest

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
    U = rng.uniform(-scale, scale, (4000, n))
    return U[np.all(U @ G.T <= h, axis=1)][:k]


@pytest.mark.parametrize("name,eps", [(n, e) for n in NAMES for e in (0.05, 0.1, 0.2)
                                      if not (n == "quadrotor" and e < 0.1)])
def test_every_reference_in_the_motion_set_is_tracked_within_epsilon(name, eps):
    """Eq. (1): γ(z, u) ≤ ε for u ∈ R̂(z, ε), by simulation of the controller from random states."""
    m = md.model(name)
    n = m.dimension
    rng = np.random.default_rng(hash((name, eps)) % 2**32)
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
