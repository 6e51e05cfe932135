"""The blocked space of a map as convex pieces (rmc.runtime.navigable): exact results on hand maps and
the bundled ones, and cover / tightness / exactness on random maps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings, strategies as st
from scipy.spatial import ConvexHull

from rmc.compiler.diagnostics import Reporter
from rmc.compiler.frontend.maps import load_workspace
from rmc.compiler.frontend.sources import Folders
from rmc.runtime import geometry as geo, iris
from rmc.runtime.geometry import Box, ConvexPolyhedron, Polygon
from rmc.runtime.navigable import Blocked
from rmc.runtime.workspace import Obstacle, Region, Workspace

REPO = Path(__file__).resolve().parents[2]
MAPS = sorted(REPO.glob("examples/*/*.rmap")) + sorted(REPO.glob("tests/data/maps/*.rmap"))


def load(path: Path | str) -> Workspace:
    ws = load_workspace(REPO / path, Reporter(), allow=Folders.of([REPO / "tests"]))
    assert ws is not None, path
    return ws


def workspace(boundary, regions, obstacles=()) -> Workspace:
    """A map of the given shapes, regions r0, r1, … and obstacles o0, o1, … (no adjacency needed)."""
    regs = tuple(Region(f"r{i}", s) for i, s in enumerate(regions))
    return Workspace("test", boundary.dim, boundary, regs,
                     tuple(Obstacle(f"o{i}", s) for i, s in enumerate(obstacles)),
                     tuple((r.name, ()) for r in regs))


def measure(V: np.ndarray) -> float:
    return float(ConvexHull(V).volume)


def covered(pieces, P: np.ndarray, margin: float = 1e-9) -> np.ndarray:
    """Whether each point lies in the convex hull of some piece, `margin` outside it included (a
    negative margin asks for that depth inside)."""
    out = np.zeros(len(P), dtype=bool)
    for V in pieces:
        H = ConvexHull(V).equations
        out |= (P @ H[:, :-1].T + H[:, -1]).max(axis=1) <= margin
    return out


def boxes_of(pieces) -> list[tuple[tuple[float, ...], tuple[float, ...]]]:
    """The pieces as sorted (lo, hi) corner pairs, asserting that each is an axis-aligned box."""
    out = []
    for V in pieces:
        assert len(V) == 2 ** V.shape[1] and np.allclose(measure(V), np.prod(np.ptp(V, axis=0)))
        out.append((tuple(V.min(axis=0).round(9)), tuple(V.max(axis=0).round(9))))
    return sorted(out)


def parts(blocked: Blocked, ws: Workspace, name: str) -> list[np.ndarray]:
    """The pieces of region `name`: those returned when it alone is not allowed, less the others."""
    box = geo.bounding_box(ws.boundary)
    others = [r for r in ws.region_names if r != name]
    always = {id(V) for V in blocked.pieces(ws.region_names, box.lo, box.hi)}
    return [V for V in blocked.pieces(others, box.lo, box.hi) if id(V) not in always]


def check(ws: Workspace, allowed, rng, samples: int = 4000) -> Blocked:
    """Exactness (the walls and the regions' parts tile the bounding box), cover and tightness on
    random points for one allowed set."""
    blocked = Blocked(ws)
    box = geo.bounding_box(ws.boundary)
    lo, hi = np.array(box.lo), np.array(box.hi)
    tol = ws.tolerance
    tiles = list(blocked.walls) + [V for name in ws.region_names for V in parts(blocked, ws, name)]
    assert sum(map(measure, tiles)) == pytest.approx(float(np.prod(hi - lo)), rel=1e-9)
    P = lo + rng.random((samples, len(lo))) * (hi - lo)
    pieces = blocked.pieces(allowed, lo, hi)
    near_allowed = np.zeros(len(P), dtype=bool)
    in_allowed = np.zeros(len(P), dtype=bool)
    for r in ws.regions:
        if r.name in allowed:
            near_allowed |= geo.contains_points(r.shape, P, tol)
            in_allowed |= geo.contains_points(r.shape, P, 0.0)
    in_obstacle = np.zeros(len(P), dtype=bool)
    for o in ws.obstacles:
        in_obstacle |= geo.contains_points(o.shape, P, 0.0)
    assert covered(pieces, P)[~near_allowed | in_obstacle].all(), "a blocked point is in no piece"
    assert not covered(pieces, P, -tol)[in_allowed & ~in_obstacle].any(), "a piece reaches into an allowed region"
    return blocked


# ----------------------------------------------------------------------------------- hand maps

def test_l_shaped_map_walls_are_the_missing_square():
    ws = workspace(Box((0, 0), (2, 2)), [Box((0, 0), (2, 1)), Box((0, 1), (1, 2))])
    blocked = Blocked(ws)
    assert boxes_of(blocked.walls) == [((1, 1), (2, 2))]
    assert boxes_of(blocked.pieces(["r0"], (0, 0), (2, 2))) == [((0, 1), (1, 2)), ((1, 1), (2, 2))]
    assert boxes_of(blocked.pieces(["r0", "r1"], (0, 0), (2, 2))) == [((1, 1), (2, 2))]


def test_l_shaped_boundary_blocks_the_rest_of_its_bounding_box():
    L = Polygon(((0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)))
    blocked = Blocked(workspace(L, [L]))
    assert boxes_of(blocked.walls) == [((1, 1), (2, 2))]
    assert sum(map(measure, parts(blocked, blocked.workspace, "r0"))) == pytest.approx(3.0)


def test_non_convex_polygon_region():
    U = Polygon(((0, 0), (3, 0), (3, 3), (2, 3), (2, 1), (1, 1), (1, 3), (0, 3)))
    ws = workspace(Box((0, 0), (3, 3)), [U])
    blocked = check(ws, ["r0"], np.random.default_rng(0))
    assert boxes_of(blocked.walls) == [((1, 1), (2, 3))]
    assert boxes_of(parts(blocked, ws, "r0")) == [((0, 0), (1, 3)), ((1, 0), (2, 1)), ((2, 0), (3, 3))]


def test_polygons_touching_along_a_slanted_edge_leave_no_wall():
    ws = workspace(Box((0, 0), (4, 2)), [Polygon(((0, 0), (4, 0), (1, 2), (0, 2))),
                                          Polygon(((4, 0), (4, 2), (1, 2)))])
    blocked = check(ws, ["r1"], np.random.default_rng(1))
    assert blocked.walls == ()
    assert [len(V) for V in blocked.pieces(["r1"], (0, 0), (4, 2))] == [4]    # r0, a trapezoid


@pytest.mark.parametrize("gap, walls", [(0.3, 0), (3.0, 1)])
def test_a_gap_within_the_tolerance_is_no_wall(gap, walls):
    """Regions the map checker calls adjacent across a gap thinner than the tolerance stay joined;
    a gap of a few tolerances is a (thin) wall, in x as in y."""
    for axis in (0, 1):
        tol = 1e-6 * np.hypot(2, 2)
        top = np.array([2.0, 2.0])
        mid = np.array([2.0, 2.0])
        mid[axis] = 1.0
        start = np.zeros(2)
        start[axis] = 1.0 + gap * tol
        ws = workspace(Box((0, 0), (2, 2)), [Box((0, 0), tuple(mid)), Box(tuple(start), tuple(top))])
        assert len(Blocked(ws).walls) == walls


def test_a_mesh_region_and_a_mesh_obstacle():
    prism = geo.load_mesh(REPO / "tests/data/meshes/l_prism.stl")    # the L of (0,0)–(2,2), z in [0, 1]
    ws = workspace(Box((0, 0, 0), (3, 3, 2)), [prism])
    blocked = check(ws, [], np.random.default_rng(2))
    assert sum(map(measure, blocked.walls)) == pytest.approx(18.0 - 3.0)
    assert boxes_of(parts(blocked, ws, "r0")) == [((0, 0, 0), (1, 2, 1)), ((1, 0, 0), (2, 1, 1))]
    ws = workspace(Box((0, 0, 0), (3, 3, 2)), [Box((0, 0, 0), (3, 3, 2))], [prism])
    blocked = check(ws, ["r0"], np.random.default_rng(3))
    assert blocked.walls == ()
    assert boxes_of(blocked.pieces(["r0"], (0, 0, 0), (3, 3, 2))) == [((0, 0, 0), (1, 2, 1)),
                                                                       ((1, 0, 0), (2, 1, 1))]


# ----------------------------------------------------------------------------------- bundled maps

def test_example1_blocks_the_space_between_the_passage_and_the_rooms():
    ws = load("examples/example1/example1.rmap")
    blocked = Blocked(ws)
    assert boxes_of(blocked.walls) == [((3, 0), (7, 1.5)), ((3, 2.5), (7, 4))]
    pieces = blocked.pieces(["G1", "passage"], (0, 0), (10, 6))
    assert boxes_of(pieces) == sorted(boxes_of(blocked.walls) + [((0, 4), (5, 6)), ((5, 4), (10, 6)),
                                                                 ((7, 0), (10, 4))])
    # a step's local box near G1's door: the north rooms and the far room are not returned
    assert boxes_of(blocked.pieces(["G1", "passage"], (2, 1), (3.5, 3))) == [((3, 0), (7, 1.5)),
                                                                            ((3, 2.5), (7, 4))]
    check(ws, ["G1", "passage"], np.random.default_rng(4))


def test_twofloor_blocks_the_slab_outside_the_opening_and_under_the_stairs():
    ws = load("examples/quadrotors/twofloor.rmap")
    blocked = Blocked(ws)
    walls = blocked.walls
    opening = 1 - 0.4 * 0.4 / 2                      # the pentagon (0,0) (1,0) (1,0.6) (0.6,1) (0,1)
    under_stairs = 0.65 + 1.3 + 1.95 + 2.6           # x in [4, 5]: below the four steps
    assert sum(map(measure, walls)) == pytest.approx((20 - opening) * 0.2 + under_stairs)
    P = np.array([[2, 2.5, 2.5], [0.9, 0.9, 2.45], [3.9, 0.1, 2.59], [4.5, 3.0, 0.5],   # blocked
                  [0.5, 0.5, 2.5], [0.7, 0.7, 2.5], [4.5, 0.5, 0.3], [4.5, 3.0, 2.5],   # the opening, stairs
                  [1, 1, 1], [2, 2, 4]])
    assert covered(walls, P, -ws.tolerance).tolist() == [True] * 4 + [False] * 6
    # going up through the opening: the upper floor, the stairs and the pillar are in the way
    pieces = blocked.pieces(["ground_floor", "opening"], (0, 0, 0), (5, 5, 5))
    assert covered(pieces, P, -ws.tolerance).tolist() == [True] * 4 + [False] * 2 + [True] * 2 + [False, True]
    assert covered(pieces, np.array([[2.2, 2.2, 1.0]])).all()                          # the pillar
    check(ws, ["ground_floor", "opening"], np.random.default_rng(5))
    check(ws, ["stairs", "upper_floor"], np.random.default_rng(6))


def test_house_has_no_walls_and_blocks_the_other_rooms():
    ws = load("examples/garbage_collection/house.rmap")
    blocked = Blocked(ws)
    assert blocked.walls == ()
    pieces = blocked.pieces(["hall", "kitchen"], (0, 0), (12, 7))
    assert boxes_of(pieces) == [((0, 0), (4, 4)), ((0, 4), (4, 7)), ((6, 3), (12, 7)), ((8, 1), (9.5, 2)),
                                ((9, 5.5), (11, 6.5))]
    assert boxes_of(blocked.pieces(["hall", "kitchen"], (7, 0.5), (12, 2.5))) == [((8, 1), (9.5, 2))]
    check(ws, ["hall", "kitchen"], np.random.default_rng(7))


@pytest.mark.parametrize("path", MAPS, ids=lambda p: str(p.relative_to(REPO)))
def test_bundled_maps_are_exact_and_deterministic(path):
    ws = load(path)
    blocked, again = Blocked(ws), Blocked(ws)
    lo, hi = geo.bounding_box(ws.boundary).lo, geo.bounding_box(ws.boundary).hi
    first, second = blocked.pieces([], lo, hi), again.pieces([], lo, hi)
    assert len(first) == len(second) == len(blocked)
    assert all(a.dtype == float and np.array_equal(a, b) for a, b in zip(first, second))
    for V in first:   # usable as IRIS obstacles: full-dimensional hulls
        assert V.ndim == 2 and V.shape[1] == ws.dimension and np.linalg.matrix_rank(V[1:] - V[0]) == ws.dimension
    names = ws.region_names
    check(ws, names[::2], np.random.default_rng(8))


def test_pieces_filters_by_bounding_box_and_names():
    ws = load("tests/data/maps/house.rmap")
    blocked = Blocked(ws)
    everything = blocked.pieces([], (0, 0), (12, 8))
    rng = np.random.default_rng(9)
    for _ in range(50):
        a, b = rng.uniform(-1, 13, 2), rng.uniform(-1, 9, 2)
        lo, hi = np.array([min(a), min(b)]), np.array([max(a), max(b)])
        expected = [V for V in everything if np.all(V.min(axis=0) <= hi) and np.all(V.max(axis=0) >= lo)]
        got = blocked.pieces([], lo, hi)
        assert len(got) == len(expected) and all(x is y for x, y in zip(got, expected))
    with pytest.raises(KeyError, match="garage"):
        blocked.pieces(["hall", "garage"], (0, 0), (12, 8))


@pytest.mark.parametrize("path, allowed, p, goal", [
    ("examples/example1/example1.rmap", ["G1", "passage"], (2.5, 2.0), (5.0, 2.0)),
    ("examples/quadrotors/twofloor.rmap", ["ground_floor", "opening"], (0.5, 0.5, 1.8), (0.5, 0.5, 3.0)),
])
def test_pieces_are_obstacles_for_the_directed_polytope(path, allowed, p, goal):
    ws = load(path)
    n = ws.dimension
    p = np.array(p)
    lo, hi = p - 2.0, p + 2.0
    A = np.vstack([np.eye(n), -np.eye(n)])
    bounds = (A, np.r_[np.minimum(hi, ws.boundary.hi), -np.maximum(lo, ws.boundary.lo)])
    region = iris.directed_polytope(Blocked(ws).pieces(allowed, lo, hi), bounds, p, np.array(goal) - p,
                                    1.0, 0.2, 0.1)
    # the inscribed ellipsoid stays inside the allowed regions
    u = np.random.default_rng(10).normal(size=(500, n))
    X = region.polytope.d + (u / np.linalg.norm(u, axis=1)[:, None]) @ region.polytope.C.T
    inside = np.zeros(len(X), dtype=bool)
    for name in allowed:
        inside |= geo.contains_points(ws.region(name).shape, X, 1e-6)
    assert inside.all()


# ----------------------------------------------------------------------------------- random maps

def grid(rng, n: int, cells: int) -> list[np.ndarray]:
    """Uneven grid coordinates, `cells` cells per axis."""
    return [np.r_[0.0, np.cumsum(rng.uniform(0.2, 1.5, cells))] for _ in range(n)]


def random_boxes(rng, coords: list[np.ndarray], count: int) -> list[Box]:
    """Up to `count` boxes with corners on the grid, not overlapping one another."""
    cells = len(coords[0]) - 1
    taken = np.zeros((cells,) * len(coords), dtype=bool)
    out = []
    for _ in range(count):
        a, b = rng.integers(0, cells, len(coords)), rng.integers(0, cells, len(coords))
        lo, hi = np.minimum(a, b), np.maximum(a, b) + 1
        block = tuple(slice(l, h) for l, h in zip(lo, hi))
        if not taken[block].any():
            taken[block] = True
            out.append(Box(tuple(c[l] for c, l in zip(coords, lo)), tuple(c[h] for c, h in zip(coords, hi))))
    return out


@settings(max_examples=40, deadline=None, derandomize=True)
@given(st.integers(2, 3), st.integers(0, 2**32 - 1))
def test_random_box_maps(n, seed):
    """Random boxes on a grid as regions (the rest of the grid's box is walls), then with two random
    obstacles that may straddle them."""
    rng = np.random.default_rng(seed)
    coords = grid(rng, n, 5 if n == 2 else 4)
    boundary = Box(tuple(0.0 for _ in coords), tuple(c[-1] for c in coords))
    regions = random_boxes(rng, coords, 8)
    allowed = [f"r{i}" for i in range(len(regions)) if rng.random() < 0.5]
    check(workspace(boundary, regions), allowed, rng)
    check(workspace(boundary, regions, random_boxes(rng, coords, 2)), allowed, rng)


@settings(max_examples=10, deadline=None, derandomize=True)
@given(st.integers(0, 2**32 - 1))
def test_random_slanted_polyhedra(seed):
    """Two random convex polyhedra on either side of a random plane, in the unit cube: their edges
    cross in x, so the slabs are cut between vertex heights."""
    rng = np.random.default_rng(seed)
    normal = rng.normal(size=3)
    P = rng.random((60, 3))
    side = (P - 0.5) @ normal / np.linalg.norm(normal)
    A, B = P[side < -0.05][:rng.integers(4, 9)], P[side > 0.05][:rng.integers(4, 9)]
    assume(len(A) >= 4 and len(B) >= 4)
    ws = workspace(Box((0, 0, 0), (1, 1, 1)), [ConvexPolyhedron(tuple(map(tuple, A))),
                                                 ConvexPolyhedron(tuple(map(tuple, B)))])
    check(ws, ["r0"], rng)


@settings(max_examples=20, deadline=None, derandomize=True)
@given(st.integers(0, 2**32 - 1))
def test_random_polygons(seed):
    """A square cut by a random polyline into two non-convex polygons; the lower one beside a random
    star-shaped polygon."""
    rng = np.random.default_rng(seed)
    xs = np.r_[0.0, np.sort(rng.uniform(0.2, 3.8, 4)), 4.0]
    ys = rng.uniform(0.5, 1.5, len(xs))
    line = list(zip(xs, ys))
    low = Polygon(tuple([(0.0, 0.0), (4.0, 0.0)] + line[::-1]))
    angles = np.sort(rng.uniform(0, 2 * np.pi, 7))
    radii = rng.uniform(0.2, 0.9, 7)
    star = Polygon(tuple(zip(2 + radii * np.cos(angles), 3 + radii * np.sin(angles))))
    high = Polygon(tuple(line + [(4.0, 4.0), (0.0, 4.0)]))
    ws = workspace(Box((0, 0), (4, 4)), [low, star])
    check(ws, ["r0"], rng)
    check(workspace(Box((0, 0), (4, 4)), [low, high]), ["r1"], rng)
