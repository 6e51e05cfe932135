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
