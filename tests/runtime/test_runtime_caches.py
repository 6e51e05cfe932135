"""What the planner computes once and reuses gives, bit for bit, what computing it afresh gives: the
prism of a robot's shape, the obstacles converted for IRIS, the direction grid's sizes of the
velocity obstacles."""

from __future__ import annotations

import math

import numpy as np

from rmc.runtime import agents as ag
from rmc.runtime import iris
from rmc.runtime.geometry import Box, vertices


def _prism_afresh(center: np.ndarray, radius: float, half_height: float, sides: int) -> np.ndarray:
    k = np.arange(sides)
    R = radius / math.cos(math.pi / sides)
    ring = np.column_stack([R * np.cos(2 * math.pi * k / sides), R * np.sin(2 * math.pi * k / sides)])
    if center.size == 2:
        return center + ring
    top = np.column_stack([ring, np.full(sides, half_height)])
    bot = np.column_stack([ring, np.full(sides, -half_height)])
    return center + np.vstack([top, bot])


def test_cylinder_points_are_the_prism_and_a_fresh_array():
    for center in (np.array([1.5, -2.25]), np.array([0.1, 0.2, 0.3])):
        for radius, half, sides in ((0.45, 0.2, 16), (0.35, 0.0, 32), (0.45, 0.2, 16)):
            P = iris.cylinder_points(center, radius, half, sides)
            assert P.tobytes() == _prism_afresh(center, radius, half, sides).tobytes()
            P += 1.0                                     # the caller's to change: the cache is not
            assert iris.cylinder_points(center, radius, half, sides).tobytes() == \
                _prism_afresh(center, radius, half, sides).tobytes()


def _boxes(n: int, count: int, seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        c = rng.uniform(0, 10, n)
        if np.linalg.norm(c - 5) > 1.2:
            h = rng.uniform(0.1, 0.6, n)
            out.append(np.asarray(vertices(Box(tuple(c - h), tuple(c + h)))))
    return out


def test_prepared_obstacles_give_the_same_polytopes():
    for n in (2, 3):
        obs = _boxes(n, 40, n) + [np.zeros((0, n))]      # an empty one is skipped either way
        bounds = (np.vstack([np.eye(n), -np.eye(n)]), np.r_[np.full(n, 10.0), np.zeros(n)])
        p, u = np.full(n, 5.0), np.r_[0.6, 0.2, np.zeros(n - 2)]
        fresh = iris.directed_polytope(obs, bounds, p, u, 2.0, 0.45, 0.3)
        prepared = iris.prepare(obs, n)
        assert iris.prepare(prepared, n) is prepared
        again = iris.directed_polytope(prepared, bounds, p, u, 2.0, 0.45, 0.3, start=None)
        assert again.polytope.sources == fresh.polytope.sources
        for name in ("A", "b", "C", "d"):
            assert getattr(again.polytope, name).tobytes() == getattr(fresh.polytope, name).tobytes()
        assert again.G.tobytes() == fresh.G.tobytes() and again.h.tobytes() == fresh.h.tobytes()


def test_margins_with_the_grids_sizes_are_the_margins():
    rng = np.random.default_rng(4)
    for n in (2, 3):
        D = ag._directions(n)
        a = 5
        c, w0 = rng.normal(size=(a, n)) * 2, rng.normal(size=(a, n))
        R, H = rng.uniform(0.3, 1.0, a), rng.uniform(0.1, 0.5, a)
        Nd = np.broadcast_to(D, (a,) + D.shape)
        assert ag._margins(Nd, c, w0, R, H, 2.0, ag._direction_sizes(n)).tobytes() == \
            ag._margins(Nd, c, w0, R, H, 2.0).tobytes()


def _outcome(obs, bounds, p, u, start):
    try:
        r = iris.directed_polytope(obs, bounds, p, u, 2.0, 0.45, 0.3, start=start)
    except iris.SeedInObstacle as exc:
        return "raised: " + str(exc)
    P = r.polytope
    return (P.A.tobytes(), P.b.tobytes(), P.C.tobytes(), P.d.tobytes(), P.sources, r.G.tobytes(), r.h.tobytes(),
            r.factor, r.tried)


def test_look_ahead_points_skipped_as_blocked_change_no_region(monkeypatch):
    """Among walls and boxes, look-ahead points whose prism lies in an obstacle are skipped without
    running IRIS; the regions (and the errors) are those of running it, warm or cold."""
    skipped = []
    blocked = iris._blocked
    monkeypatch.setattr(iris, "_blocked", lambda *a: skipped.append(blocked(*a)) or skipped[-1])
    rng = np.random.default_rng(7)
    for n in (2, 3):
        obs = _boxes(n, 30, 10 + n)
        bounds = (np.vstack([np.eye(n), -np.eye(n)]), np.r_[np.full(n, 10.0), np.zeros(n)])
        warm = None
        for _ in range(25):
            p = rng.uniform(1, 9, n)
            u = rng.normal(size=n)
            u *= rng.uniform(0.5, 2.5) / np.linalg.norm(u)
            monkeypatch.setattr(iris, "SKIP_BLOCKED", True)
            fast = _outcome(obs, bounds, p, u, warm)
            monkeypatch.setattr(iris, "SKIP_BLOCKED", False)
            assert _outcome(obs, bounds, p, u, warm) == fast
            if not isinstance(fast, str):
                warm = iris.directed_polytope(obs, bounds, p, u, 2.0, 0.45, 0.3, start=warm).polytope
    assert any(skipped) and not all(skipped), "some look-ahead points were blocked, others not"


def test_blocked_means_a_required_point_deep_in_an_obstacle():
    box = np.asarray(vertices(Box((0.0, 0.0), (1.0, 1.0))))
    obs = iris.prepare([box, np.array([[2.0, 2.0], [3.0, 3.0]])], 2)      # the segment has no interior
    seed = np.zeros(2)
    assert iris._blocked(obs, seed, np.array([[0.5, 0.5], [5.0, 5.0]]), 1e-9)
    assert not iris._blocked(obs, seed, np.array([[1.0, 0.5], [2.5, 2.5], [-0.1, 0.5]]), 1e-9)
