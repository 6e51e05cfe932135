"""Geometry of map shapes: measure, containment, overlap and shared boundary.

Shapes are frozen values: `Box` (axis-aligned, 2D or 3D), `Polygon` (2D simple polygon, either
orientation, possibly non-convex), `ConvexPolyhedron` (3D convex hull of points) and `Mesh` (3D closed
triangle mesh, possibly non-convex). The compiler checks maps with them (overlaps, containment,
adjacency, docs/language.md, "Maps"); the runtime's planner reads them as vertex arrays, halfspaces and convex
parts (docs/planner.md).

Methods
- 2D: a shape is a counter-clockwise vertex ring. Area by the shoelace formula; overlap by ear clipping
  both rings into triangles and clipping every triangle pair (Sutherland–Hodgman); shared boundary as
  the summed overlap of collinear, oppositely oriented edge pairs. Exact up to rounding.
- 3D: a shape is an outward-oriented triangle surface. Shared boundary as the summed intersection area
  of coplanar, oppositely facing triangle pairs (exact). Overlap of two convex shapes (boxes, polyhedra)
  as the volume of the intersection of their halfspaces, built around a Chebyshev centre found by linear
  programming (exact).
- Anything that involves a `Mesh` in `interior_overlap` or `outside_measure` is *approximate* (there
  is no convex decomposition here): the solids are cut by vertical lines on a deterministic, jittered
  grid of `RAY_GRID`² cells; each line's intersection with a solid is exact (interval arithmetic over
  the crossings with its triangles), only the integration across the grid is a sampled estimate, whose
  error is about one cell width times the perimeter of the overlap's footprint. Overlaps whose
  footprint falls between grid lines can be missed; a vertex of one solid lying inside the other sends
  the search to a finer local grid around that vertex, so small overlaps at a corner are found.
  Containment in a convex shape, shared boundaries and point queries stay exact for meshes.

Tolerance: every function takes an absolute length `tol`. A point within `tol` of a shape is in it;
edges and faces within `tol` of each other's line or plane count as collinear or coplanar; and a set of
dimension k counts as having positive measure only when its measure exceeds `tol * size**(k - 1)`
(`negligible`), that is when it is thicker than `tol` across a piece of size `size`.

Only numpy and scipy are imported at module level; trimesh is imported by `load_mesh` alone.

Layout, by shape kind: `shapes` (the values, mesh files, JSON), `planar` (2D rings), `solid` (3D
surfaces and convex solids), `sampled` (the approximate measures of meshes), dispatched by kind in
`queries` (one shape) and `measures` (two shapes); `base` holds what they share. Every public name is
imported here: `from rmc.runtime import geometry` is the one way in.

>>> a, b, c = Box((0, 0), (2, 2)), Box((2, 0), (4, 2)), Box((2, 2), (3, 3))
>>> shared_boundary(a, b), shared_boundary(a, c), interior_overlap(a, Box((1, 1), (3, 3)))
(2.0, 0.0, 1.0)
"""

from __future__ import annotations

from .base import DEFAULT_TOL, Degeneracy, negligible
from .measures import contains_shape, interior_overlap, outside_measure, overlap_is_exact, shared_boundary
from .planar import format_point
from .queries import (boundary_distances, bounding_box, centroid, contains_point, contains_points, convex_parts,
                      degeneracy, diagonal, dimension, extent, halfspaces, is_convex, is_degenerate, measure,
                      surface_triangles, triangulate, vertices)
from .sampled import RAY_GRID
from .shapes import Box, ConvexPolyhedron, Mesh, MeshError, Polygon, Shape, from_json, load_mesh, to_json

__all__ = [
    "Box", "ConvexPolyhedron", "DEFAULT_TOL", "Degeneracy", "Mesh", "MeshError", "Polygon", "RAY_GRID", "Shape",
    "boundary_distances", "bounding_box", "centroid", "contains_point", "contains_points", "contains_shape",
    "convex_parts", "degeneracy", "diagonal", "dimension", "extent", "format_point", "from_json", "halfspaces",
    "interior_overlap", "is_convex", "is_degenerate", "load_mesh", "measure", "negligible", "outside_measure",
    "overlap_is_exact", "shared_boundary", "surface_triangles", "to_json", "triangulate", "vertices",
]
