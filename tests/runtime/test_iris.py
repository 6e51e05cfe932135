"""IRIS free-space polytopes and Algorithm 2 (rmc.runtime.iris): golden values and properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.optimize import linprog

from rmc.runtime import iris
from rmc.runtime.geometry import Box, vertices


def unit_box(n):
    return np.vstack([np.eye(n), -np.eye(n)]), np.r_[np.ones(n), np.zeros(n)]


def meets(V, A, b, tol=1e-5):
    """Whether conv(V) meets {A x ≤ b − tol} (an LP over the convex weights)."""
    k = len(V)
    res = linprog(np.zeros(k), A_ub=(A @ V.T), b_ub=b - tol, A_eq=np.ones((1, k)), b_eq=[1.0],
                  bounds=[(0, None)] * k, method="highs")
    return res.status == 0


def test_unit_square_seeded_off_centre():
    P = iris.free_polytope([], unit_box(2), [0.1, 0.1])
    np.testing.assert_allclose(P.C, 0.5 * np.eye(2), atol=1e-6)
    np.testing.assert_allclose(P.d, [0.5, 0.5], atol=1e-6)


def test_unit_cube_gives_the_inscribed_ball():
    P = iris.free_polytope([], unit_box(3), [0.2, 0.7, 0.4])
    np.testing.assert_allclose(P.C, 0.5 * np.eye(3), atol=1e-6)
    np.testing.assert_allclose(P.d, [0.5] * 3, atol=1e-6)


def test_rectangle_gives_the_ellipse_of_its_axes():
    A, b = np.vstack([np.eye(2), -np.eye(2)]), np.array([2.0, 1.0, 0.0, 0.0])
    C, d = iris.inscribed_ellipsoid(A, b)
    np.testing.assert_allclose(C, np.diag([1.0, 0.5]), atol=1e-6)
    np.testing.assert_allclose(d, [1.0, 0.5], atol=1e-6)


def test_box_beside_the_seed_is_excluded_and_a_far_one_is_outside_anyway():
    near = vertices(Box((0.6, 0.0), (0.8, 1.0)))      # a wall across the square
    far = vertices(Box((3.0, 3.0), (4.0, 4.0)))       # outside the bounds
    P = iris.free_polytope([near, far], unit_box(2), [0.2, 0.5])
    assert not meets(near, P.A, P.b)
    assert P.contains([0.2, 0.5])
    assert P.contains([0.55, 0.5])                    # free space up to the wall stays in
    assert not P.contains([0.7, 0.5])
    assert 1 not in P.sources                         # the far box needs no plane


def test_required_points_stay_inside_and_an_obstacle_on_them_is_refused():
    wall = vertices(Box((0.45, 0.0), (0.55, 0.4)))
    req = np.array([[0.2, 0.8], [0.8, 0.8]])
    P = iris.free_polytope([wall], unit_box(2), [0.2, 0.8], require=req)
    assert all(P.contains(r) for r in req)
    assert not meets(wall, P.A, P.b)
    with pytest.raises(iris.SeedInObstacle):
        iris.free_polytope([wall], unit_box(2), [0.2, 0.2], require=[[0.2, 0.2], [0.8, 0.2]])


def test_seed_in_an_obstacle_is_refused():
    with pytest.raises(iris.SeedInObstacle):
        iris.free_polytope([vertices(Box((0.0, 0.0), (0.5, 0.5)))], unit_box(2), [0.25, 0.25])


def test_warm_start_reaches_the_same_region():
    rng = np.random.default_rng(3)
    obs = [vertices(Box(tuple(c - 0.3), tuple(c + 0.3))) for c in rng.uniform(0, 10, (60, 2))
           if np.linalg.norm(c - 5) > 1.5]
    bounds = (np.vstack([np.eye(2), -np.eye(2)]), np.r_[np.full(2, 10.0), np.zeros(2)])
    P = iris.free_polytope(obs, bounds, [5.0, 5.0])
    Q = iris.free_polytope(obs, bounds, [5.0, 5.0], start=P)
    assert Q.iterations == 1
    assert Q.volume == pytest.approx(P.volume, rel=0.05)


@pytest.mark.parametrize("n", [2, 3])
def test_fast_path_agrees_with_the_cvxpy_reference(n):
    rng = np.random.default_rng(n)
    obs = []
    while len(obs) < 12:
        c = rng.uniform(0, 6, n)
        if np.linalg.norm(c - 3) > 1.0:
            obs.append(vertices(Box(tuple(c - 0.3), tuple(c + 0.3))))
    bounds = (np.vstack([np.eye(n), -np.eye(n)]), np.r_[np.full(n, 6.0), np.zeros(n)])
    P = iris.free_polytope(obs, bounds, np.full(n, 3.0))
    R = iris.free_polytope_reference(obs, bounds, np.full(n, 3.0))
    assert P.volume == pytest.approx(R.volume, rel=1e-3)
    np.testing.assert_allclose(P.d, R.d, atol=1e-3)


def test_inscribed_ellipsoid_agrees_with_log_det_reference():
    rng = np.random.default_rng(0)
    for n in (2, 3):
        for _ in range(3):
            A = rng.normal(size=(20, n))
            A /= np.linalg.norm(A, axis=1)[:, None]
            b = rng.uniform(0.5, 2.0, 20)
            C, d = iris.inscribed_ellipsoid(A, b)
            Cr, dr = iris.inscribed_ellipsoid_reference(A, b)
            np.testing.assert_allclose(C, Cr, atol=5e-5)
            np.testing.assert_allclose(d, dr, atol=5e-5)


@st.composite
def scenes(draw):
    n = draw(st.sampled_from([2, 3]))
    seed = draw(st.integers(0, 10_000))
    count = draw(st.integers(0, 25))
    rng = np.random.default_rng(seed)
    p = rng.uniform(3, 7, n)
    q = p + rng.uniform(-1.5, 1.5, n)
    obs = []
    for _ in range(count):
        c = rng.uniform(0, 10, n)
        h = rng.uniform(0.1, 0.8, n)
        V = vertices(Box(tuple(c - h), tuple(c + h)))
        if not meets(V, np.vstack([np.eye(n), -np.eye(n)]),
                     np.r_[np.maximum(p, q) + 0.3, -np.minimum(p, q) + 0.3], tol=0):
            obs.append(V)
    return n, p, q, obs


@settings(max_examples=25, deadline=None, derandomize=True)
@given(scenes())
def test_property_contains_seed_and_required_points_and_excludes_obstacles(scene):
    n, p, q, obs = scene
    bounds = (np.vstack([np.eye(n), -np.eye(n)]), np.r_[np.full(n, 10.0), np.zeros(n)])
    P = iris.free_polytope(obs, bounds, np.vstack([p, q]), require=[p, q])
    assert P.contains(p, 1e-7) and P.contains(q, 1e-7)
    for V in obs:
        assert not meets(V, P.A, P.b)
    # the ellipsoid lies inside the polytope: ‖C a_i‖ + a_iᵀ d ≤ b_i
    assert np.all(np.linalg.norm(P.A @ P.C, axis=1) + P.A @ P.d <= P.b + 1e-7)
    np.testing.assert_allclose(np.linalg.norm(P.A, axis=1), 1.0)


@settings(max_examples=15, deadline=None, derandomize=True)
@given(scenes())
def test_property_directed_region_keeps_the_dilated_robot_free(scene):
    n, p, q, obs = scene
    bounds = (np.vstack([np.eye(n), -np.eye(n)]), np.r_[np.full(n, 10.0), np.zeros(n)])
    radius, half = 0.2, 0.15
    try:
        R = iris.directed_polytope(obs, bounds, p, (q - p) / 2.0, 2.0, radius, half)
    except iris.SeedInObstacle:
        return
    # every free position keeps the dilated cylinder inside the polytope, hence off every obstacle
    ring = iris.cylinder_points(np.zeros(n), radius, half) * np.cos(np.pi / iris.SIDES)
    corner_free = R.free_A @ p <= R.free_b + 1e-9
    assert np.all(corner_free)
    for x in (p, R.lookahead):
        assert np.all(R.polytope.A @ (x + ring).T <= R.polytope.b[:, None] + 1e-7)
    # and F(p, ε) is (free − p)/τ
    u = (R.lookahead - p) / 2.0
    assert np.all(R.G @ u <= R.h + 1e-7)


def thin_starts(count, seed=5):
    """Bounded random polytopes, some far from the origin, each with a thin ellipsoid inside (the
    kind a segment seed gives)."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        n = int(rng.choice([2, 3]))
        m = int(rng.integers(n + 2, 30))
        A = rng.normal(size=(m, n))
        A /= np.linalg.norm(A, axis=1)[:, None]
        A = np.vstack([A, np.eye(n), -np.eye(n)])
        b = np.r_[rng.uniform(0.2, 2, m), np.ones(2 * n)]
        off = rng.normal(size=n) * 10 ** rng.uniform(0, 4)
        b = b + A @ off
        u = rng.normal(size=n)
        u /= np.linalg.norm(u)
        C = 1e-5 * np.eye(n) + 0.05 * np.outer(u, u)
        d = off + rng.normal(size=n) * 0.01
        if np.all(A @ d < b):
            yield A, b, C, d


def test_inscribed_ellipsoid_from_a_thin_start_reaches_the_optimum_and_stays_inside():
    """A thin start used to jam the interior-point method against a face (a slack at 1e-8 with the
    gap still 1e-2): it stopped at the iteration limit far from the optimum, once even outside."""
    for j, (A, b, C0, d0) in enumerate(thin_starts(300)):
        C, d = iris.inscribed_ellipsoid(A, b, (C0, d0))
        assert np.all(np.linalg.norm(A @ C, axis=1) + A @ d <= b), j
        if j % 10 == 0:
            Cc, dc = iris.inscribed_ellipsoid(A, b)
            np.testing.assert_allclose(C, Cc, atol=1e-5 * np.abs(Cc).max())
            np.testing.assert_allclose(d, dc, atol=1e-5 * (1 + np.abs(dc).max()))


@pytest.mark.parametrize("n", [2, 3])
def test_segment_seed_agrees_with_the_cvxpy_reference(n):
    """Algorithm 2 seeds IRIS with a segment; the first ellipsoid then starts thin."""
    obs, bounds = [], (np.vstack([np.eye(n), -np.eye(n)]), np.r_[np.full(n, 20.0), np.zeros(n)])
    rng = np.random.default_rng(0)
    while len(obs) < 50:
        c = rng.uniform(0, 20, n)
        if np.linalg.norm(c - 10) >= 1.5:
            h = rng.uniform(0.1, 0.5, n)
            obs.append(vertices(Box(tuple(c - h), tuple(c + h))))
    p = np.full(n, 10.0)
    seg = np.vstack([p, p + np.r_[0.4, np.full(n - 1, 0.2)]])
    P = iris.free_polytope(obs, bounds, seg, require=seg)
    R = iris.free_polytope_reference(obs, bounds, seg, require=seg)
    assert P.sources == R.sources
    assert P.volume == pytest.approx(R.volume, rel=1e-3)


def test_a_warm_start_centred_in_an_obstacle_falls_back_to_the_seed():
    """The previous step's ellipsoid may be centred where an obstacle is now (a moving robot, a
    changed map): the start is dropped, not the region, and Algorithm 2 keeps its full look-ahead."""
    bounds = (np.vstack([np.eye(2), -np.eye(2)]), np.r_[np.full(2, 10.0), np.zeros(2)])
    old = iris.free_polytope([], bounds, [5.0, 5.0])
    block = vertices(Box((4.5, 4.5), (5.5, 5.5)))           # now over the old centre
    seed = [2.0, 2.0]
    P = iris.free_polytope([block], bounds, seed, start=old)
    Q = iris.free_polytope([block], bounds, seed)
    np.testing.assert_allclose(P.C, Q.C, atol=1e-6)
    np.testing.assert_allclose(P.d, Q.d, atol=1e-6)
    R = iris.directed_polytope([block], bounds, [2.0, 2.0], [0.5, 0.0], 2.0, 0.2, 0.0, start=old)
    assert R.factor == 1.0 and R.tried == 1


def test_sources_name_obstacles_by_their_place_in_the_list_even_after_an_empty_one():
    wall = vertices(Box((0.6, 0.0), (0.8, 1.0)))
    P = iris.free_polytope([np.zeros((0, 2)), wall], unit_box(2), [0.2, 0.5])
    assert P.sources[4:] == (1,)
