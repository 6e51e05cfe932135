"""Eq. (7) (rmc.runtime.qp): the active-set fast path against the cvxpy reference."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from rmc.runtime import qp


def test_projection_onto_a_corner():
    r = qp.project([2.0, 2.0], [[1.0, 0.0], [0.0, 1.0]], [1.0, 0.5])
    np.testing.assert_allclose(r.x, [1.0, 0.5])
    assert r.feasible and set(r.active) == {0, 1}


def test_interior_target_is_returned_unchanged():
    r = qp.solve([0.1, 0.0], [0.2, 0.1], 0.5, np.vstack([np.eye(2), -np.eye(2)]), np.ones(4))
    np.testing.assert_allclose(r.x, qp.target([0.1, 0.0], [0.2, 0.1], 0.5))
    assert r.active == ()


def test_infeasible_is_reported():
    r = qp.project([0.0, 0.0], [[1.0, 0.0], [-1.0, 0.0]], [-1.0, -1.0])
    assert r.status == qp.INFEASIBLE


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.integers(2, 3), st.integers(0, 10_000), st.integers(1, 40))
def test_agrees_with_cvxpy_reference(n, seed, m):
    rng = np.random.default_rng(seed)
    G = rng.normal(size=(m, n))
    h = rng.uniform(-0.5, 1.0, m)
    v, w = rng.normal(size=n), rng.normal(size=n) * 2
    fast = qp.solve(v, w, 0.7, G, h)
    ref = qp.solve_reference(v, w, 0.7, G, h)
    assert fast.feasible == ref.feasible
    if fast.feasible:
        np.testing.assert_allclose(fast.x, ref.x, atol=1e-5)
        assert np.all(G @ fast.x <= h + 1e-9)


def test_clarabel_direct_agrees():
    rng = np.random.default_rng(1)
    G = rng.normal(size=(20, 3))
    h = rng.uniform(0.1, 1.0, 20)
    v, w = rng.normal(size=3), rng.normal(size=3)
    np.testing.assert_allclose(qp.solve(v, w, 1.0, G, h).x, qp.solve_clarabel(v, w, 1.0, G, h).x, atol=1e-6)
