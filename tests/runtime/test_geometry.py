"""Golden values and properties of the map geometry (rmc.runtime.geometry)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from rmc.runtime import geometry as g
from rmc.runtime.geometry import Box, ConvexPolyhedron, Mesh, Polygon

MESHES = Path(__file__).resolve().parents[1] / "data" / "meshes"
TOL = 1e-9

L_SHAPE = Polygon(((0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)))


def cube_polyhedron(lo=(0, 0, 0), hi=(1, 1, 1)) -> ConvexPolyhedron:
    return ConvexPolyhedron(tuple(map(tuple, g.vertices(Box(lo, hi)))))


@pytest.fixture(scope="module")
def cube_mesh() -> Mesh:
    return g.load_mesh(MESHES / "cube.stl")


@pytest.fixture(scope="module")
def l_prism() -> Mesh:
    return g.load_mesh(MESHES / "l_prism.stl")


# ------------------------------------------------------------------------------- 2D golden values

def test_unit_square_area():
    assert g.measure(Box((0, 0), (1, 1))) == 1.0
    assert g.measure(Polygon(((0, 0), (1, 0), (1, 1), (0, 1)))) == 1.0
    assert g.measure(Polygon(((0, 0), (0, 1), (1, 1), (1, 0)))) == 1.0  # clockwise


def test_boxes_sharing_an_edge_of_length_2():
    a, b = Box((0, 0), (2, 2)), Box((2, 0), (4, 2))
    assert g.shared_boundary(a, b, TOL) == 2.0
    assert g.interior_overlap(a, b, TOL) == 0.0
    # the same through the polygon path
    pa, pb = (Polygon(tuple(map(tuple, g.vertices(s)))) for s in (a, b))
    assert g.shared_boundary(pa, pb, TOL) == pytest.approx(2.0)
    assert g.interior_overlap(pa, pb, TOL) == pytest.approx(0.0, abs=1e-12)


def test_boxes_touching_at_a_corner_are_not_adjacent():
    a, b = Box((0, 0), (2, 2)), Box((2, 2), (3, 3))
    assert g.shared_boundary(a, b, TOL) == 0.0
    pa, pb = (Polygon(tuple(map(tuple, g.vertices(s)))) for s in (a, b))
    assert g.shared_boundary(pa, pb, TOL) == 0.0


def test_partial_edge_and_collinear_vertices():
    a = Polygon(((0, 0), (1, 0), (2, 0), (2, 2), (0, 2)))      # a vertex in the middle of an edge
    b = Box((1.5, -1), (4, 0))
    assert g.shared_boundary(a, b, TOL) == pytest.approx(0.5)
    assert g.measure(a) == 4.0
    assert len(g.triangulate(a)) == 2


def test_l_shape():
    assert g.measure(L_SHAPE) == 3.0
    assert g.triangulate(L_SHAPE).shape == (4, 3, 2)
    assert g.interior_overlap(L_SHAPE, Box((0.5, 0.5), (1.5, 1.5)), TOL) == pytest.approx(0.75)
    notch = Box((1, 1), (2, 2))
    assert g.interior_overlap(L_SHAPE, notch, TOL) == pytest.approx(0.0, abs=1e-12)
    assert g.shared_boundary(L_SHAPE, notch, TOL) == pytest.approx(2.0)
    assert g.shared_boundary(notch, L_SHAPE, TOL) == pytest.approx(2.0)
    assert g.interior_overlap(L_SHAPE, L_SHAPE, TOL) == pytest.approx(3.0)
    assert not g.is_convex(L_SHAPE)
    np.testing.assert_allclose(g.centroid(L_SHAPE), [5 / 6, 5 / 6])


def test_l_shape_containment():
    assert g.contains_point(L_SHAPE, (0.5, 1.5))
    assert not g.contains_point(L_SHAPE, (1.5, 1.5))                 # in the notch
    assert g.contains_point(L_SHAPE, (1.5, 1.0 + 1e-10), 1e-9)       # on the notch's edge, within tol
    assert not g.contains_point(L_SHAPE, (1.5, 1.0 + 1e-6), 1e-9)
    assert g.contains_shape(Box((0, 0), (1, 2)), L_SHAPE, TOL)
    assert not g.contains_shape(Box((0.5, 0.5), (1.5, 1.5)), L_SHAPE, TOL)
    assert g.outside_measure(Box((0.5, 0.5), (1.5, 1.5)), L_SHAPE, TOL) == pytest.approx(0.25)
    assert g.contains_shape(L_SHAPE, Box((0, 0), (2, 2)), TOL)
    assert not g.contains_shape(L_SHAPE, Box((0, 0), (2, 1.9)), TOL)


def test_u_boundary_corner_check_is_not_enough():
    u = Polygon(((0, 0), (10, 0), (10, 10), (7, 10), (7, 3), (3, 3), (3, 10), (0, 10)))
    bridge = Box((0, 5), (10, 8))
    assert all(g.contains_points(u, g.vertices(bridge), TOL))
    assert not g.contains_shape(bridge, u, TOL)
    assert g.outside_measure(bridge, u, TOL) == pytest.approx(12.0)


def test_degenerate_2d():
    assert g.degeneracy(Box((0, 0), (1, 1)), TOL) is None
    assert g.degeneracy(Box((0, 0), (0, 1)), TOL).kind == "empty"
    assert g.degeneracy(Polygon(((0, 0), (1, 1))), TOL).kind == "few_points"
    assert g.degeneracy(Polygon(((0, 0), (1, 1), (2, 2))), TOL).kind == "empty"
    bowtie = g.degeneracy(Polygon(((0, 0), (2, 2), (2, 0), (0, 2))), TOL)
    assert bowtie.kind == "self_intersecting" and "(0, 0)–(2, 2)" in bowtie.reason
    spike = Polygon(((0, 0), (2, 0), (2, 2), (2, 1)))     # goes back along its own edge
    assert g.degeneracy(spike, TOL).kind == "self_intersecting"
    touching = Polygon(((0, 0), (4, 0), (4, 4), (2, 0.0), (0, 4)))   # a vertex on another edge
    assert g.degeneracy(touching, TOL).kind == "self_intersecting"
    closed_twice = Polygon(((0, 0), (1, 0), (1, 1), (0, 0)))   # repeats its first point: allowed
    assert g.degeneracy(closed_twice, TOL) is None and g.measure(closed_twice) == 0.5


def test_polygon_halfspaces_and_convex_parts():
    square = Polygon(((0, 0), (0, 2), (2, 2), (2, 0)))
    A, b = g.halfspaces(square)
    assert np.all(A @ np.array([1, 1]) <= b) and not np.all(A @ np.array([3, 1]) <= b)
    with pytest.raises(ValueError):
        g.halfspaces(L_SHAPE)
    parts = g.convex_parts(L_SHAPE)
    assert sum(abs(g.planar._signed_area(p)) for p in parts) == pytest.approx(3.0)


# ------------------------------------------------------------------------------- 3D golden values

def test_3d_boxes_face_edge_overlap():
    a = Box((0, 0, 0), (1, 1, 1))
    assert g.measure(a) == 1.0
    face, edge = Box((1, 0, 0), (2, 1, 1)), Box((1, 1, 0), (2, 2, 1))
    corner = Box((1, 1, 1), (2, 2, 2))
    assert g.shared_boundary(a, face, TOL) == 1.0
    assert g.shared_boundary(a, edge, TOL) == 0.0
    assert g.shared_boundary(a, corner, TOL) == 0.0
    assert g.interior_overlap(a, face, TOL) == 0.0
    assert g.interior_overlap(a, Box((0.5, 0.5, 0.5), (2, 2, 2)), TOL) == 0.125
    half_face = Box((0.5, 0.5, 1), (3, 3, 2))
    assert g.shared_boundary(a, half_face, TOL) == 0.25
    # the general (triangle surface) path agrees with the box formula
    ta = g.surface_triangles(a)
    assert g.solid._shared_area(ta, g.surface_triangles(face), TOL) == pytest.approx(1.0)
    assert g.solid._shared_area(ta, g.surface_triangles(edge), TOL) == pytest.approx(0.0, abs=1e-12)
    assert g.solid._shared_area(ta, g.surface_triangles(half_face), TOL) == pytest.approx(0.25)


def test_polyhedron():
    cube = cube_polyhedron()
    assert g.measure(cube) == pytest.approx(1.0)
    assert len(g.vertices(cube)) == 8 and g.surface_triangles(cube).shape == (12, 3, 3)
    A, b = g.halfspaces(cube)
    assert A.shape == (6, 3)
    tetra = ConvexPolyhedron(((0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (0.1, 0.1, 0.1)))
    assert g.measure(tetra) == pytest.approx(1 / 6)
    assert len(g.vertices(tetra)) == 4                               # the interior point is no vertex
    assert g.interior_overlap(cube, Box((0.5, 0.5, 0.5), (2, 2, 2)), TOL) == pytest.approx(0.125)
    assert g.interior_overlap(tetra, cube, TOL) == pytest.approx(1 / 6)
    assert g.interior_overlap(tetra, Box((0, 0, -1), (1, 1, 0)), TOL) == 0.0
    # the tetrahedron's slanted face against a polyhedron on its other side
    other = ConvexPolyhedron(((1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1)))
    assert g.interior_overlap(tetra, other, TOL) == pytest.approx(0.0, abs=1e-9)
    assert g.shared_boundary(tetra, other, TOL) == pytest.approx(math.sqrt(3) / 2)
    assert g.shared_boundary(cube, Box((1, 0, 0), (2, 1, 1)), TOL) == pytest.approx(1.0)
    assert g.contains_shape(tetra, cube, TOL) and not g.contains_shape(cube, tetra, TOL)
    np.testing.assert_allclose(g.centroid(tetra), [0.25, 0.25, 0.25])


def test_degenerate_3d():
    flat = ConvexPolyhedron(((0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)))
    assert g.degeneracy(flat, TOL).kind == "empty"
    assert g.degeneracy(ConvexPolyhedron(((0, 0, 0), (1, 0, 0), (0, 1, 0))), TOL).kind == "few_points"
    assert g.degeneracy(Box((0, 0, 0), (1, 1, 0)), TOL).kind == "empty"
    assert g.degeneracy(g.load_mesh(MESHES / "open_cube.stl"), TOL).kind == "open_mesh"
    assert g.measure(flat) == 0.0 and g.interior_overlap(flat, Box((0, 0, 0), (1, 1, 1))) == 0.0


def test_mesh_cube(cube_mesh):
    m = cube_mesh
    assert g.degeneracy(m, TOL) is None
    assert g.measure(m) == pytest.approx(1.0)
    np.testing.assert_allclose(g.centroid(m), [0.5, 0.5, 0.5])
    assert g.shared_boundary(m, Box((1, 0, 0), (2, 1, 1)), TOL) == pytest.approx(1.0)
    assert g.shared_boundary(m, Box((1, 1, 0), (2, 2, 1)), TOL) == pytest.approx(0.0, abs=1e-12)
    assert g.shared_boundary(m, cube_polyhedron((0, 0, 1), (1, 1, 2)), TOL) == pytest.approx(1.0)
    assert g.interior_overlap(m, Box((1, 0, 0), (2, 1, 1)), TOL) == pytest.approx(0.0, abs=1e-12)
    assert g.interior_overlap(m, Box((0, 0, 1), (1, 1, 2)), TOL) == pytest.approx(0.0, abs=1e-12)
    assert g.interior_overlap(m, Box((0.5, 0.5, 0.5), (2, 2, 2)), TOL) == pytest.approx(0.125, rel=1e-9)
    assert g.interior_overlap(m, m, TOL) == pytest.approx(1.0)
    assert not g.overlap_is_exact(m, Box((0, 0, 0), (1, 1, 1)))
    assert g.contains_point(m, (0.5, 0.5, 0.5)) and not g.contains_point(m, (1.5, 0.5, 0.5))
    assert g.contains_point(m, (1 + 1e-10, 0.5, 0.5), 1e-9)
    assert g.contains_shape(m, Box((0, 0, 0), (1, 1, 1)), TOL)
    assert not g.contains_shape(m, Box((0, 0, 0), (0.9, 1, 1)), TOL)
    assert g.contains_shape(Box((0.1, 0.1, 0.1), (0.9, 0.9, 0.9)), m, TOL)


def test_mesh_small_overlap_found_by_witness_vertex(cube_mesh):
    # far thinner than a grid cell: found through the box's corner inside the cube
    sliver = Box((0.99, 0.5, 0.5), (1.5, 0.501, 0.501))
    assert g.interior_overlap(cube_mesh, sliver, TOL) == pytest.approx(0.01 * 0.001 * 0.001, rel=1e-6)


def test_non_convex_mesh(l_prism):
    assert g.measure(l_prism) == pytest.approx(3.0)
    assert not g.is_convex(l_prism)
    notch = Box((1, 1, 0), (2, 2, 1))
    assert g.interior_overlap(l_prism, notch, TOL) == pytest.approx(0.0, abs=1e-9)
    assert g.shared_boundary(l_prism, notch, TOL) == pytest.approx(2.0)
    assert not g.contains_point(l_prism, (1.5, 1.5, 0.5))
    # sampled estimate: within a few percent of the exact 0.75
    est = g.interior_overlap(l_prism, Box((0.5, 0.5, 0), (1.5, 1.5, 1)), TOL)
    assert est == pytest.approx(0.75, rel=0.05)
    assert not g.contains_shape(Box((0.5, 0.5, 0), (1.5, 1.5, 1)), l_prism, TOL)
    assert g.contains_shape(Box((0, 0, 0), (1, 2, 1)), l_prism, TOL)
    assert g.outside_measure(Box((0.5, 0.5, 0), (1.5, 1.5, 1)), l_prism, TOL) == pytest.approx(0.25, rel=0.1)
    assert len(g.convex_parts(l_prism)) == len(l_prism.faces)


def test_load_mesh_errors():
    with pytest.raises(g.MeshError):
        g.load_mesh(MESHES / "not_a_mesh.stl")


def test_stairs_mesh_is_closed():
    stairs = g.load_mesh(MESHES / "stairs.stl")
    assert g.degeneracy(stairs, TOL) is None
    assert g.measure(stairs) == pytest.approx(18.5)


# ------------------------------------------------------------------------ vertices and JSON

def test_vertices():
    np.testing.assert_array_equal(g.vertices(Box((0, 0), (2, 1))), [[0, 0], [2, 0], [2, 1], [0, 1]])
    corners = g.vertices(Box((0, 0, 0), (1, 2, 3)))
    assert corners.shape == (8, 3) and corners[1].tolist() == [1, 0, 0] and corners[7].tolist() == [1, 2, 3]
    cw = Polygon(((0, 0), (0, 1), (1, 1), (1, 0)))
    np.testing.assert_array_equal(g.vertices(cw), [[0, 0], [1, 0], [1, 1], [0, 1]])


def test_json_round_trip(cube_mesh):
    shapes = [Box((0, 0), (1, 2.5)), Box((0, 0, 0), (1, 1, 1)), L_SHAPE, cube_polyhedron(), cube_mesh,
              Box.from_corners((3, 0), (1, 2))]
    for s in shapes:
        data = g.to_json(s)
        text = json.dumps(data, sort_keys=True)
        back = g.from_json(json.loads(text))
        assert back == s and type(back) is type(s)
        assert json.dumps(g.to_json(back), sort_keys=True) == text
    assert g.to_json(Box((0, 0), (1, 2.5))) == {"type": "box", "lo": [0.0, 0.0], "hi": [1.0, 2.5]}
    assert g.to_json(Box.from_corners((3, 0), (1, 2))) == {"type": "box", "lo": [1.0, 0.0], "hi": [3.0, 2.0]}


def test_runtime_geometry_stays_light():
    code = ("import sys, rmc.runtime.geometry, rmc.runtime.workspace; "
            "bad = [m for m in sys.modules if m == 'trimesh' or m.startswith('rmc.compiler')]; "
            "sys.exit(1 if bad else 0)")
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


# ------------------------------------------------------------------------------------ properties

coord = st.integers(-6, 6)


@st.composite
def int_boxes(draw, dim):
    lo = [draw(coord) for _ in range(dim)]
    size = [draw(st.integers(1, 5)) for _ in range(dim)]
    return Box(tuple(lo), tuple(a + s for a, s in zip(lo, size)))


def exact_overlap(a: Box, b: Box) -> float:
    return float(np.prod([max(0, min(ah, bh) - max(al, bl))
                          for al, ah, bl, bh in zip(a.lo, a.hi, b.lo, b.hi)]))


def as_polygon(box: Box, rotate: int = 0, reverse: bool = False) -> Polygon:
    ring = [tuple(v) for v in g.vertices(box)]
    ring = ring[rotate:] + ring[:rotate]
    return Polygon(tuple(reversed(ring)) if reverse else tuple(ring))


@settings(max_examples=60, deadline=None)
@given(int_boxes(2), int_boxes(2), st.integers(0, 3), st.booleans())
def test_2d_boxes_match_the_product_formula(a, b, rotate, reverse):
    expected = exact_overlap(a, b)
    assert g.interior_overlap(a, b, TOL) == expected
    pa, pb = as_polygon(a, rotate, reverse), as_polygon(b)
    assert g.interior_overlap(pa, pb, TOL) == pytest.approx(expected, abs=1e-9)
    assert g.interior_overlap(pa, b, TOL) == pytest.approx(expected, abs=1e-9)
    shared = g.shared_boundary(a, b, TOL)
    assert shared == g.shared_boundary(b, a, TOL)
    assert g.shared_boundary(pa, pb, TOL) == pytest.approx(shared, abs=1e-9)
    assert g.shared_boundary(pb, pa, TOL) == pytest.approx(shared, abs=1e-9)


@settings(max_examples=40, deadline=None)
@given(int_boxes(3), int_boxes(3))
def test_3d_boxes_match_the_product_formula(a, b):
    expected = exact_overlap(a, b)
    assert g.interior_overlap(a, b, TOL) == expected
    pa = ConvexPolyhedron(tuple(map(tuple, g.vertices(a))))
    assert g.interior_overlap(pa, b, TOL) == pytest.approx(expected, abs=1e-7)
    shared = g.shared_boundary(a, b, TOL)
    assert shared == g.shared_boundary(b, a, TOL)
    assert g.solid._shared_area(g.surface_triangles(a), g.surface_triangles(b), TOL) == pytest.approx(shared, abs=1e-9)
    assert g.shared_boundary(pa, b, TOL) == pytest.approx(shared, abs=1e-9)


@st.composite
def star_polygons(draw):
    """Simple (possibly non-convex) polygons: vertices at increasing angles around the origin."""
    n = draw(st.integers(3, 9))
    cuts = sorted(draw(st.lists(st.floats(0.02, 0.98), min_size=n, max_size=n, unique=True)))
    radii = draw(st.lists(st.floats(0.5, 3.0), min_size=n, max_size=n))
    angles = [2 * math.pi * c for c in cuts]
    if any(b - a < 0.05 for a, b in zip(angles, angles[1:] + [angles[0] + 2 * math.pi])):
        angles = [2 * math.pi * k / n for k in range(n)]
    if max(b - a for a, b in zip(angles, angles[1:] + [angles[0] + 2 * math.pi])) >= math.pi:
        angles = [2 * math.pi * k / n for k in range(n)]
    return Polygon(tuple((round(r * math.cos(t), 3), round(r * math.sin(t), 3)) for r, t in zip(radii, angles)))


@settings(max_examples=60, deadline=None)
@given(star_polygons(), int_boxes(2), st.tuples(coord, coord))
def test_polygon_orientation_and_translation_invariance(poly, box, shift):
    rev = Polygon(tuple(reversed(poly.vertices)))
    area = g.measure(poly)
    tris = g.triangulate(poly)
    assert float(np.abs(g.planar._tri_areas(tris)).sum()) == pytest.approx(area, rel=1e-9)
    assert g.measure(rev) == pytest.approx(area, rel=1e-12)
    ov = g.interior_overlap(poly, box, TOL)
    assert 0 <= ov <= min(area, g.measure(box)) + 1e-9
    assert g.interior_overlap(rev, box, TOL) == pytest.approx(ov, abs=1e-9)
    assert g.interior_overlap(box, poly, TOL) == pytest.approx(ov, abs=1e-9)
    sb = g.shared_boundary(poly, box, TOL)
    assert g.shared_boundary(rev, box, TOL) == pytest.approx(sb, abs=1e-9)
    assert g.shared_boundary(box, poly, TOL) == pytest.approx(sb, abs=1e-9)
    dx, dy = shift
    moved = Polygon(tuple((x + dx, y + dy) for x, y in poly.vertices))
    moved_box = Box((box.lo[0] + dx, box.lo[1] + dy), (box.hi[0] + dx, box.hi[1] + dy))
    assert g.interior_overlap(moved, moved_box, TOL) == pytest.approx(ov, abs=1e-9)
    assert g.shared_boundary(moved, moved_box, TOL) == pytest.approx(sb, abs=1e-9)
    assert g.interior_overlap(poly, poly, TOL) == pytest.approx(area, rel=1e-9)


@settings(max_examples=40, deadline=None)
@given(star_polygons(), st.integers(-3, 3))
def test_polygon_overlap_is_additive(poly, cut):
    """Splitting a box in two splits the overlap exactly (inclusion–exclusion, the cut has no area)."""
    whole, left, right = Box((-4, -4), (4, 4)), Box((-4, -4), (cut, 4)), Box((cut, -4), (4, 4))
    total = g.interior_overlap(poly, whole, TOL)
    assert total == pytest.approx(g.measure(poly), rel=1e-9)
    parts = g.interior_overlap(poly, left, TOL) + g.interior_overlap(poly, right, TOL)
    assert parts == pytest.approx(total, rel=1e-9, abs=1e-9)
    assert g.shared_boundary(left, right, TOL) == 8.0


@settings(max_examples=40, deadline=None)
@given(star_polygons(), star_polygons(), st.tuples(st.integers(-2, 2), st.integers(-2, 2)))
def test_polygon_pairs(p, q, shift):
    assert g.degeneracy(p, TOL) is None
    q = Polygon(tuple((x + shift[0], y + shift[1]) for x, y in q.vertices))
    ov = g.interior_overlap(p, q, TOL)
    assert g.interior_overlap(q, p, TOL) == pytest.approx(ov, abs=1e-9)
    assert 0 <= ov <= min(g.measure(p), g.measure(q)) + 1e-9
    assert g.shared_boundary(p, q, TOL) == pytest.approx(g.shared_boundary(q, p, TOL), abs=1e-9)
    assert g.outside_measure(p, q, TOL) == pytest.approx(g.measure(p) - ov, abs=1e-9)


def box_mesh(box: Box) -> Mesh:
    corners = [tuple(v) for v in g.vertices(box)]
    index = {v: i for i, v in enumerate(corners)}
    faces = [tuple(index[tuple(v)] for v in tri) for tri in g.surface_triangles(box)]
    return Mesh(tuple(corners), tuple(faces))


@settings(max_examples=30, deadline=None)
@given(int_boxes(3), int_boxes(3))
def test_sampled_mesh_overlap_is_exact_on_aligned_boxes(a, b):
    """Each vertical line is cut exactly; on axis-aligned boxes the grid footprint is exact too."""
    ma = box_mesh(a)
    assert g.degeneracy(ma, TOL) is None
    assert g.interior_overlap(ma, b, TOL) == pytest.approx(exact_overlap(a, b), rel=1e-9, abs=1e-9)
    assert g.interior_overlap(ma, box_mesh(b), TOL) == pytest.approx(exact_overlap(a, b), rel=1e-9, abs=1e-9)
    assert g.shared_boundary(ma, b, TOL) == pytest.approx(g.shared_boundary(a, b, TOL), abs=1e-9)
    assert g.contains_shape(ma, b, TOL) == g.contains_shape(a, b, TOL)
