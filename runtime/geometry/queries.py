"""Queries of one shape, dispatched by its kind: dimension, vertices, bounding box, measure, centroid,
degeneracy, convexity, halfspaces, convex parts, triangles, point containment and signed distance."""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

from .base import DEFAULT_TOL, Degeneracy, negligible
from .planar import (_on_one_line, _ring_is_convex, _self_intersection, _signed_area, _tri_areas, _triangulate_ring,
                     crossing_parity, segment_distances)
from .solid import _mesh_problem, _signed_volume, _triangle_distances, _winding_numbers
from .shapes import Box, ConvexPolyhedron, Mesh, Polygon, Shape


def dimension(shape: Shape) -> int:
    return shape.dim


def vertices(shape: Shape) -> np.ndarray:
    """The shape's vertices as a (k, n) array: box corners, the polygon's counter-clockwise ring,
    the hull's vertices (input order) or the mesh's vertices. What the planner uses as obstacle points."""
    if isinstance(shape, Box):
        if shape.dim == 2:
            (x0, y0), (x1, y1) = shape.lo, shape.hi
            return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
        axes = list(zip(shape.lo, shape.hi))
        return np.array([c[::-1] for c in itertools.product(*axes[::-1])])
    if isinstance(shape, Polygon):
        return np.array(shape._ring)
    if isinstance(shape, ConvexPolyhedron):
        return np.array(shape._hull.vertices) if shape._hull else np.array(shape.points).reshape(-1, 3)
    return np.array(shape._V)


def bounding_box(shape: Shape) -> Box:
    if isinstance(shape, Box):
        return shape
    V = vertices(shape) if not isinstance(shape, ConvexPolyhedron) else np.array(shape.points)
    V = V.reshape(-1, shape.dim)
    if len(V) == 0:
        return Box((0.0,) * shape.dim, (0.0,) * shape.dim)
    return Box(tuple(V.min(axis=0)), tuple(V.max(axis=0)))


def extent(shape: Shape) -> float:
    """The longest side of the bounding box."""
    box = bounding_box(shape)
    return max(h - l for l, h in zip(box.lo, box.hi))


def diagonal(shape: Shape) -> float:
    """The length of the bounding box's diagonal (the "size" of docs/language.md's tolerance rule)."""
    box = bounding_box(shape)
    return math.dist(box.lo, box.hi)


def measure(shape: Shape) -> float:
    """Area (2D) or volume (3D)."""
    if isinstance(shape, Box):
        return float(np.prod(np.subtract(shape.hi, shape.lo)))
    if isinstance(shape, Polygon):
        return _signed_area(shape._ring) if len(shape._ring) >= 3 else 0.0
    if isinstance(shape, ConvexPolyhedron):
        return shape._hull.volume if shape._hull else 0.0
    return abs(_signed_volume(shape.triangles)) if len(shape._F) else 0.0


def centroid(shape: Shape) -> np.ndarray:
    """The centre of mass of the shape's area or volume (mean of vertices if it has none)."""
    if isinstance(shape, Box):
        return (np.array(shape.lo) + np.array(shape.hi)) / 2
    if isinstance(shape, Polygon):
        T = triangulate(shape)
        w = np.abs(_tri_areas(T))
    else:
        T = surface_triangles(shape)
        o = T.reshape(-1, 3).mean(axis=0) if len(T) else np.zeros(3)
        w = np.einsum("ij,ij->i", T[:, 0] - o, np.cross(T[:, 1] - o, T[:, 2] - o)) / 6
        T = np.concatenate([T, np.broadcast_to(o, (len(T), 1, 3))], axis=1)
    if len(T) == 0 or abs(w.sum()) <= 0:
        V = vertices(shape)
        return V.mean(axis=0) if len(V) else np.zeros(shape.dim)
    return (T.mean(axis=1) * w[:, None]).sum(axis=0) / w.sum()


def degeneracy(shape: Shape, tol: float = DEFAULT_TOL) -> Degeneracy | None:
    """None for a proper shape, else why it is degenerate (zero measure up to `tol`, fewer than 3
    polygon points, a self-intersecting polygon, a mesh that is not closed)."""
    unit = "area" if shape.dim == 2 else "volume"
    if isinstance(shape, Box):
        for axis, (l, h) in enumerate(zip(shape.lo, shape.hi)):
            if h - l <= tol:
                return Degeneracy("empty", f"has zero {unit}: its corners have the same {'xyz'[axis]}")
        return None
    if isinstance(shape, Polygon):
        ring = shape._ring
        if len(ring) < 3:
            return Degeneracy("few_points", f"has {len(ring)} distinct point{'s' * (len(ring) != 1)}, "
                                            "fewer than 3")
        if _on_one_line(ring, tol):
            return Degeneracy("empty", "has zero area: its points lie on one line")
        crossing = _self_intersection(ring, tol)
        if crossing:
            return Degeneracy("self_intersecting", crossing)
    elif isinstance(shape, ConvexPolyhedron):
        if shape._problem:
            return shape._problem
    elif isinstance(shape, Mesh):
        if len(shape._F) == 0:
            return Degeneracy("empty", "has no triangles")
        problem = _mesh_problem(shape._F)
        if problem:
            return Degeneracy("open_mesh", problem)
    if negligible(measure(shape), shape.dim, tol, extent(shape)):
        where = "on one line" if shape.dim == 2 else "in one plane"
        return Degeneracy("empty", f"has zero {unit}: its points lie {where}")
    return None


def is_degenerate(shape: Shape, tol: float = DEFAULT_TOL) -> bool:
    return degeneracy(shape, tol) is not None


def is_convex(shape: Shape, tol: float = DEFAULT_TOL) -> bool:
    if isinstance(shape, (Box, ConvexPolyhedron)):
        return True
    if isinstance(shape, Polygon):
        return _ring_is_convex(shape._ring, tol)
    return False


def halfspaces(shape: Shape, tol: float = DEFAULT_TOL) -> tuple[np.ndarray, np.ndarray]:
    """(A, b) with unit-norm rows such that the shape is {x : A x <= b}; convex shapes only."""
    if isinstance(shape, Box):
        n = shape.dim
        return np.vstack([np.eye(n), -np.eye(n)]), np.concatenate([shape.hi, np.negative(shape.lo)])
    if isinstance(shape, ConvexPolyhedron):
        assert shape._hull is not None, "halfspaces of a degenerate polyhedron"
        return np.array(shape._hull.A), np.array(shape._hull.b)
    if isinstance(shape, Polygon) and _ring_is_convex(shape._ring, tol):
        P = shape._ring
        d = np.roll(P, -1, axis=0) - P
        normals = np.column_stack([d[:, 1], -d[:, 0]]) / np.linalg.norm(d, axis=1)[:, None]
        return normals, np.einsum("ij,ij->i", normals, P)
    raise ValueError(f"halfspaces of a non-convex {type(shape).__name__}")


def convex_parts(shape: Shape, tol: float = DEFAULT_TOL) -> tuple[np.ndarray, ...]:
    """Vertex arrays of convex pieces whose union is the shape (for the planner's obstacle list).

    A non-convex polygon gives its ear-clipping triangles. A mesh gives its surface triangles: a convex
    free-space region grown around a point outside the mesh that avoids them all avoids the mesh too.
    """
    if isinstance(shape, Polygon):
        if _ring_is_convex(shape._ring, tol):
            return (np.array(shape._ring),)
        return tuple(triangulate(shape))
    if isinstance(shape, Mesh):
        return tuple(shape.triangles)
    return (vertices(shape),)


def contains_point(shape: Shape, point: Any, tol: float = DEFAULT_TOL) -> bool:
    """True when `point` lies in the closed shape or within `tol` of it."""
    return bool(contains_points(shape, np.asarray(point, dtype=float)[None, :], tol)[0])


def contains_points(shape: Shape, points: Any, tol: float = DEFAULT_TOL) -> np.ndarray:
    """`contains_point` for each row of a (m, n) array."""
    P = np.asarray(points, dtype=float).reshape(-1, shape.dim)
    if isinstance(shape, Box):
        return np.all((P >= np.array(shape.lo) - tol) & (P <= np.array(shape.hi) + tol), axis=1)
    if isinstance(shape, Polygon):
        if len(shape._ring) < 2:
            return np.zeros(len(P), dtype=bool)
        A, B = shape._edges
        return (segment_distances(P, A, B).min(axis=1) <= tol) | crossing_parity(P, A, B)
    if isinstance(shape, ConvexPolyhedron):
        if shape._hull is None:
            return np.zeros(len(P), dtype=bool)
        return np.max(P @ shape._hull.A.T - shape._hull.b, axis=1) <= tol
    T = shape.triangles
    if len(T) == 0:
        return np.zeros(len(P), dtype=bool)
    lo, hi = T.reshape(-1, 3).min(axis=0) - tol, T.reshape(-1, 3).max(axis=0) + tol
    box = np.all((P >= lo) & (P <= hi), axis=1)     # nothing outside the bounding box is in it
    inside = np.zeros(len(P), dtype=bool)
    if box.any():
        inside[box] = _winding_numbers(P[box], T) > 0.5
    near = box & ~inside
    if tol > 0 and near.any():
        inside[near] = _triangle_distances(P[near], T) <= tol
    return inside


def boundary_distances(shape: Shape, points: Any) -> np.ndarray:
    """Signed distance of each row of a (m, n) array to the shape's boundary: positive inside (the
    depth), negative outside (minus the distance to the shape). Exact for every shape kind."""
    P = np.asarray(points, dtype=float).reshape(-1, shape.dim)
    if isinstance(shape, Box):
        lo, hi = np.array(shape.lo), np.array(shape.hi)
        inside = np.minimum(P - lo, hi - P).min(axis=1)
        outside = np.linalg.norm(np.maximum(np.maximum(lo - P, P - hi), 0.0), axis=1)
        return np.where(inside >= 0, inside, -outside)
    if isinstance(shape, Polygon) and len(shape._ring) >= 2:
        # the distance to the edges once, for the sign as well (`contains_points` with tol 0)
        A, B = shape._edges
        d = segment_distances(P, A, B).min(axis=1)
        return np.where((d <= 0.0) | crossing_parity(P, A, B), d, -d)
    if shape.dim == 2:
        ring = _ring_of(shape)
        d = segment_distances(P, ring, np.roll(ring, -1, axis=0)).min(axis=1)
    else:
        d = _triangle_distances(P, surface_triangles(shape))
    return np.where(contains_points(shape, P, 0.0), d, -d)


def _depths(shape: Shape, P: np.ndarray) -> np.ndarray:
    """For 3D shapes: distance to the boundary for points inside, -1 for points outside."""
    T = surface_triangles(shape)
    if len(T) == 0 or len(P) == 0:
        return -np.ones(len(P))
    if isinstance(shape, Mesh):
        inside = _winding_numbers(P, T) > 0.5
    else:
        A, b = halfspaces(shape)
        inside = np.max(P @ A.T - b, axis=1) < 0
    d = _triangle_distances(P, T)
    return np.where(inside, d, -1.0)


def _ring_of(shape: Shape) -> np.ndarray:
    if isinstance(shape, Box):
        return vertices(shape)
    assert isinstance(shape, Polygon), shape
    return shape._ring


def surface_triangles(shape: Shape) -> np.ndarray:
    """The boundary of a 3D shape as a (t, 3, 3) array of outward-oriented triangles."""
    if isinstance(shape, Mesh):
        return shape.triangles
    if isinstance(shape, ConvexPolyhedron):
        return np.array(shape.triangles)
    assert isinstance(shape, Box) and shape.dim == 3, shape
    C = vertices(shape)  # index bits: x = 1, y = 2, z = 4
    quads = [(0, 2, 6, 4), (1, 5, 7, 3), (0, 4, 5, 1), (2, 3, 7, 6), (0, 1, 3, 2), (4, 6, 7, 5)]
    T = np.array([[C[q[0]], C[q[1]], C[q[2]]] for q in quads] + [[C[q[0]], C[q[2]], C[q[3]]] for q in quads])
    centre = C.mean(axis=0)
    n = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    flip = np.einsum("ij,ij->i", n, T.mean(axis=1) - centre) < 0
    T[flip] = T[flip][:, ::-1]
    return T


def triangulate(shape: Shape) -> np.ndarray:
    """Ear-clipping triangulation of a 2D shape as a (t, 3, 2) array of counter-clockwise triangles."""
    return _triangulate_ring(_ring_of(shape))
