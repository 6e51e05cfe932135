"""Velocity-obstacle half-planes (rmc.runtime.agents): exact exclusion and reciprocity."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings, strategies as st

from rmc.runtime.agents import Agent, velocity_obstacle_constraints


def collides(p, u, q, vq, R, H, tau, n):
    t = np.linspace(0, tau, 801)[1:]
    d = (p + np.outer(t, u)) - (q + np.outer(t, vq))
    horiz = np.linalg.norm(d[:, :2], axis=1) < R
    vert = np.abs(d[:, 2]) < H if n == 3 else True
    return bool(np.any(horiz & vert))


@settings(max_examples=40, deadline=None, derandomize=True)
@given(st.integers(2, 3), st.integers(0, 10_000))
def test_every_velocity_in_the_half_plane_avoids_the_obstacle(n, seed):
    rng = np.random.default_rng(seed)
    p = np.zeros(n)
    q = rng.uniform(-3, 3, n)
    if n == 3:
        q[2] = rng.uniform(-0.8, 0.8)
    R, H = 0.6, 0.5
    if np.linalg.norm(q[:2]) < R + 0.05:
        q[:2] = (q[:2] + 1e-3) / (np.linalg.norm(q[:2]) + 1e-3) * (R + 0.3)
    vq = rng.normal(size=n) * 0.5
    other = Agent(tuple(q), tuple(vq), 0.3, 2 * 0.25, 0.0, cooperative=False)
    hp = velocity_obstacle_constraints(p, rng.normal(size=n), 0.3, 0.25, [other], 2.0)
    assert not hp.overlapping[0]
    for u in rng.normal(size=(200, n)) * 2:
        if hp.G[0] @ u <= hp.h[0] - 1e-9:
            assert not collides(p, u, q, vq, R, H, 2.0, n)


def test_reciprocal_constraints_are_opposite():
    a = Agent((0.0, 0.0), (1.0, 0.0), 0.3, epsilon=0.1)
    b = Agent((3.0, 0.2), (-1.0, 0.0), 0.3, epsilon=0.1)
    ha = velocity_obstacle_constraints(a.position, a.velocity, 0.4, 0.0, [b], 3.0)
    hb = velocity_obstacle_constraints(b.position, b.velocity, 0.4, 0.0, [a], 3.0)
    np.testing.assert_allclose(ha.G[0], -hb.G[0], atol=1e-9)
    np.testing.assert_allclose(ha.margin, hb.margin, atol=1e-9)
    assert ha.margin[0] < 0                            # on a collision course now
