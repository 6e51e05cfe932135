"""Measures of two shapes, dispatched by their kinds: interior overlap, the part of one outside
the other, containment and shared boundary (what makes two regions adjacent)."""

from __future__ import annotations

import numpy as np

from .base import DEFAULT_TOL, negligible
from .planar import _polygon_overlap, _shared_length
from .solid import _convex_overlap, _shared_area
from .shapes import Box, Mesh, Shape
from .queries import (_ring_of, bounding_box, contains_points, extent, halfspaces, is_convex, measure,
                      surface_triangles, vertices)
from .sampled import _sampled_outside, _sampled_overlap


def _boxes_apart(a: Shape, b: Shape, tol: float) -> bool:
    ba, bb = bounding_box(a), bounding_box(b)
    return any(ah < bl - tol or bh < al - tol for al, ah, bl, bh in zip(ba.lo, ba.hi, bb.lo, bb.hi))


def _check_dims(a: Shape, b: Shape) -> None:
    if a.dim != b.dim:
        raise ValueError(f"shapes of different dimensions: {a.dim}D and {b.dim}D")


def overlap_is_exact(a: Shape, b: Shape) -> bool:
    """False when `interior_overlap(a, b)` is a sampled estimate (a mesh is involved)."""
    return not (isinstance(a, Mesh) or isinstance(b, Mesh))


def interior_overlap(a: Shape, b: Shape, tol: float = DEFAULT_TOL) -> float:
    """Area (2D) or volume (3D) of the intersection of the interiors of `a` and `b`.

    Exact for boxes, polygons and convex polyhedra; a sampled estimate when a mesh is involved (see the
    module docstring). Shapes that only touch give 0 up to rounding.
    """
    _check_dims(a, b)
    if _boxes_apart(a, b, tol) or measure(a) <= 0 or measure(b) <= 0:
        return 0.0
    if isinstance(a, Box) and isinstance(b, Box):
        widths = np.minimum(a.hi, b.hi) - np.maximum(a.lo, b.lo)
        return float(np.prod(np.maximum(widths, 0.0)))
    if a.dim == 2:
        return _polygon_overlap(_ring_of(a), _ring_of(b))
    if isinstance(a, Mesh) or isinstance(b, Mesh):
        return _sampled_overlap(a, b, tol)
    return _convex_overlap(halfspaces(a), halfspaces(b), tol)


def outside_measure(inner: Shape, outer: Shape, tol: float = DEFAULT_TOL) -> float:
    """Area or volume of the part of `inner` that lies outside `outer` (a sampled estimate for meshes)."""
    _check_dims(inner, outer)
    if inner.dim == 3 and (isinstance(inner, Mesh) or isinstance(outer, Mesh)):
        return _sampled_outside(inner, outer)
    return max(0.0, measure(inner) - interior_overlap(inner, outer, tol))


def contains_shape(inner: Shape, outer: Shape, tol: float = DEFAULT_TOL) -> bool:
    """True when `inner` lies inside `outer` up to `tol`: its vertices are within `tol` of `outer` and
    (for a non-convex `outer`) the part of it outside `outer` is negligible."""
    _check_dims(inner, outer)
    if not np.all(contains_points(outer, vertices(inner), tol)):
        return False
    if is_convex(outer, tol):
        return True
    return negligible(outside_measure(inner, outer, tol), inner.dim, tol, extent(inner))


def shared_boundary(a: Shape, b: Shape, tol: float = DEFAULT_TOL) -> float:
    """Length (2D) or area (3D) of the boundary the two shapes share with their interiors on opposite
    sides (what makes two regions adjacent). Exact for every shape kind."""
    _check_dims(a, b)
    if _boxes_apart(a, b, tol):
        return 0.0
    if isinstance(a, Box) and isinstance(b, Box):
        return _box_shared(a, b, tol)
    if a.dim == 2:
        return _shared_length(_ring_of(a), _ring_of(b), tol)
    return _shared_area(surface_triangles(a), surface_triangles(b), tol)


def _box_shared(a: Box, b: Box, tol: float) -> float:
    lo, hi = np.maximum(a.lo, b.lo), np.minimum(a.hi, b.hi)
    widths = np.maximum(hi - lo, 0.0)
    total = 0.0
    for k in range(a.dim):
        if abs(a.hi[k] - b.lo[k]) <= tol or abs(b.hi[k] - a.lo[k]) <= tol:
            total += float(np.prod(np.delete(widths, k)))
    return total
