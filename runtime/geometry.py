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

>>> a, b, c = Box((0, 0), (2, 2)), Box((2, 0), (4, 2)), Box((2, 2), (3, 3))
>>> shared_boundary(a, b), shared_boundary(a, c), interior_overlap(a, Box((1, 1), (3, 3)))
(2.0, 0.0, 1.0)
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple, Union

import numpy as np

Vector = tuple[float, ...]

DEFAULT_TOL = 1e-9
RAY_GRID = 64          # cells per axis of the vertical-line grid used for meshes
_LOCAL_GRID = 16       # cells per axis of the refinement grid around a witness vertex
_CHUNK = 1 << 20       # largest pairwise array built at once (elements)


def _coords(p: Any, n: int | None = None) -> Vector:
    t = tuple(float(x) for x in p)
    if n is not None and len(t) != n:
        raise ValueError(f"expected a point with {n} coordinates, got {t}")
    if not all(math.isfinite(x) for x in t):
        raise ValueError(f"point {t} has a non-finite coordinate")
    return t


def _frozen_array(a: Any, dtype=float) -> np.ndarray:
    arr = np.array(a, dtype=dtype)
    arr.flags.writeable = False
    return arr


# ------------------------------------------------------------------------------------- shapes

@dataclass(frozen=True)
class Box:
    """The axis-aligned box [lo, hi] in 2D or 3D (lo <= hi; `Box.from_corners` takes any two corners)."""

    lo: Vector
    hi: Vector

    def __post_init__(self) -> None:
        lo, hi = _coords(self.lo), _coords(self.hi)
        if len(lo) not in (2, 3) or len(hi) != len(lo):
            raise ValueError(f"box corners must both be 2D or both 3D, got {lo} and {hi}")
        if any(a > b for a, b in zip(lo, hi)):
            raise ValueError(f"box corner {lo} exceeds {hi}; use Box.from_corners")
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)

    @classmethod
    def from_corners(cls, p: Any, q: Any) -> Box:
        p, q = _coords(p), _coords(q)
        return cls(tuple(map(min, p, q)), tuple(map(max, p, q)))

    @property
    def dim(self) -> int:
        return len(self.lo)


@dataclass(frozen=True)
class Polygon:
    """A 2D simple polygon through `vertices` in either orientation; the last point joins the first.

    Repeated consecutive points (also a closing copy of the first point) are ignored by the geometry.
    """

    vertices: tuple[tuple[float, float], ...]
    _ring: np.ndarray = field(init=False, repr=False, compare=False)
    _edges: tuple[np.ndarray, np.ndarray] = field(init=False, repr=False, compare=False)   # A[k]B[k]

    def __post_init__(self) -> None:
        vs = tuple(_coords(v, 2) for v in self.vertices)
        object.__setattr__(self, "vertices", vs)
        ring = _frozen_array(_ccw_ring(vs))
        object.__setattr__(self, "_ring", ring)
        object.__setattr__(self, "_edges", (ring, _frozen_array(np.roll(ring, -1, axis=0))))

    @property
    def dim(self) -> int:
        return 2


class _Hull(NamedTuple):
    vertices: np.ndarray    # (k, 3) hull vertices, in input order
    triangles: np.ndarray   # (t, 3, 3) outward-oriented facets
    A: np.ndarray           # (m, 3) unit outward normals, one per distinct facet plane
    b: np.ndarray           # (m,)   A x <= b inside
    volume: float


@dataclass(frozen=True)
class ConvexPolyhedron:
    """The 3D convex hull of `points` (kept as given); hull vertices, facets and halfspaces derived."""

    points: tuple[Vector, ...]
    _hull: _Hull | None = field(init=False, repr=False, compare=False)
    _problem: Degeneracy | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        pts = tuple(_coords(p, 3) for p in self.points)
        object.__setattr__(self, "points", pts)
        hull, problem = _hull3(pts)
        object.__setattr__(self, "_hull", hull)
        object.__setattr__(self, "_problem", problem)

    @property
    def dim(self) -> int:
        return 3

    @property
    def triangles(self) -> np.ndarray:
        return self._hull.triangles if self._hull else np.zeros((0, 3, 3))


@dataclass(frozen=True)
class Mesh:
    """A 3D triangle mesh: `vertices` (points) and `faces` (vertex index triples); meant to be closed.

    The faces are used outward-oriented: if the signed volume is negative every face is flipped.
    """

    vertices: tuple[Vector, ...]
    faces: tuple[tuple[int, int, int], ...]
    _V: np.ndarray = field(init=False, repr=False, compare=False)
    _F: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        vs = tuple(_coords(v, 3) for v in self.vertices)
        fs = tuple(tuple(int(i) for i in f) for f in self.faces)
        if any(len(f) != 3 or min(f) < 0 or max(f) >= len(vs) for f in fs):
            raise ValueError("mesh faces must be triples of valid vertex indices")
        V = np.array(vs, dtype=float).reshape(-1, 3)
        F = np.array(fs, dtype=np.int64).reshape(-1, 3)
        if len(F) and _signed_volume(V[F]) < 0:
            F = F[:, ::-1]
        object.__setattr__(self, "vertices", vs)
        object.__setattr__(self, "faces", fs)
        object.__setattr__(self, "_V", _frozen_array(V))
        object.__setattr__(self, "_F", _frozen_array(F, np.int64))

    @property
    def dim(self) -> int:
        return 3

    @property
    def triangles(self) -> np.ndarray:
        return self._V[self._F]


Shape = Union[Box, Polygon, ConvexPolyhedron, Mesh]


class MeshError(ValueError):
    """A mesh file could not be read as a triangle mesh."""


def load_mesh(path: str | Path, data: bytes | None = None) -> Mesh:
    """Read an STL, OBJ or PLY file (anything trimesh reads) as a `Mesh`, merging duplicate vertices;
    with `data`, those are the file's bytes (already read) and `path` only gives the file type."""
    import io

    import trimesh  # only here: the runtime needs it for nothing else

    try:
        if data is None:
            loaded = trimesh.load(str(path), force="mesh")
        else:
            loaded = trimesh.load(io.BytesIO(data), file_type=Path(path).suffix.lstrip(".").lower() or None,
                                  force="mesh")
    except Exception as exc:  # trimesh raises many types; this is the one seam to it
        raise MeshError(f"{type(exc).__name__}: {exc}") from exc
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise MeshError("the file holds no triangles")
    return Mesh(loaded.vertices.tolist(), loaded.faces.tolist())


# ---------------------------------------------------------------------------- basic queries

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


def negligible(value: float, k: int, tol: float, size: float) -> bool:
    """True when a k-dimensional measure is no more than a sliver of thickness `tol` and size `size`."""
    return value <= tol * size ** (k - 1)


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


class Degeneracy(NamedTuple):
    """Why a shape cannot be a region: `kind` is "few_points", "self_intersecting", "empty" or
    "open_mesh"; `reason` completes "this <shape> ..." (e.g. "has zero area")."""

    kind: str
    reason: str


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


# ---------------------------------------------------------------------------- points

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
        return (_segment_distances(P, A, B).min(axis=1) <= tol) | _crossing_parity(P, A, B)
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
        d = _segment_distances(P, A, B).min(axis=1)
        return np.where((d <= 0.0) | _crossing_parity(P, A, B), d, -d)
    if shape.dim == 2:
        ring = _ring_of(shape)
        d = _segment_distances(P, ring, np.roll(ring, -1, axis=0)).min(axis=1)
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


# ------------------------------------------------------------------------ pairwise measures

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


# ---------------------------------------------------------------------------------- 2D

def _ccw_ring(vs: tuple[tuple[float, float], ...]) -> np.ndarray:
    ring = [v for i, v in enumerate(vs) if v != vs[i - 1]] if len(vs) > 1 else list(vs)
    P = np.array(ring, dtype=float).reshape(-1, 2)
    if len(P) >= 3 and _signed_area(P) < 0:
        P = np.concatenate([P[:1], P[:0:-1]])
    return P


def _ring_of(shape: Shape) -> np.ndarray:
    if isinstance(shape, Box):
        return vertices(shape)
    assert isinstance(shape, Polygon), shape
    return shape._ring


def _signed_area(P: np.ndarray) -> float:
    Q = P - P[0]
    x, y = Q[:, 0], Q[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (b[..., 0] - o[..., 0])


def _tri_areas(T: np.ndarray) -> np.ndarray:
    return 0.5 * _cross(T[:, 0], T[:, 1], T[:, 2])


def _ring_is_convex(P: np.ndarray, tol: float) -> bool:
    if len(P) < 3:
        return False
    turns = _cross(np.roll(P, 1, axis=0), P, np.roll(P, -1, axis=0))
    edge = np.linalg.norm(P - np.roll(P, 1, axis=0), axis=1)
    return bool(np.all(turns >= -tol * np.maximum(edge, 1e-300)))


def _fmt(x: float) -> str:
    r = round(x, 9)
    return str(int(r)) if r == int(r) else f"{r:g}"


def format_point(p: Any) -> str:
    """`(1, 2.5)`: a point the way a map file writes it."""
    return "(" + ", ".join(_fmt(float(c)) for c in p) + ")"


def _segment_distance_pairs(p0, p1, q0, q1) -> np.ndarray:
    """Distance between segments p0p1 and q0q1, elementwise over broadcast arrays (2D)."""
    def point_seg(p, a, b):
        d = b - a
        L2 = np.einsum("...i,...i->...", d, d)
        t = np.clip(np.einsum("...i,...i->...", p - a, d) / np.where(L2 > 0, L2, 1.0), 0.0, 1.0)
        return np.linalg.norm(p - (a + t[..., None] * d), axis=-1)

    d = np.minimum(np.minimum(point_seg(p0, q0, q1), point_seg(p1, q0, q1)),
                   np.minimum(point_seg(q0, p0, p1), point_seg(q1, p0, p1)))
    c1, c2 = _cross(p0, p1, q0), _cross(p0, p1, q1)
    c3, c4 = _cross(q0, q1, p0), _cross(q0, q1, p1)
    proper = (np.sign(c1) * np.sign(c2) < 0) & (np.sign(c3) * np.sign(c4) < 0)
    return np.where(proper, 0.0, d)


def _on_one_line(P: np.ndarray, tol: float) -> bool:
    far = P[int(np.argmax(np.linalg.norm(P - P[0], axis=1)))]
    d = far - P[0]
    length = float(np.linalg.norm(d))
    if length <= tol:
        return True
    return bool(np.all(np.abs(_cross(P[0], far, P)) / length <= tol))


def _self_intersection(P: np.ndarray, tol: float) -> str | None:
    n = len(P)
    Q = np.roll(P, -1, axis=0)
    # adjacent edges that fold back onto each other
    for i in range(n):
        a, b, c = P[i - 1], P[i], Q[i]
        u, v = b - a, c - b
        if abs(_cross(a, b, c)) <= tol * max(np.linalg.norm(u), np.linalg.norm(v)) and np.dot(u, v) < 0:
            return f"doubles back on itself at {format_point(b)}"
    if n < 4:
        return None
    i, j = np.triu_indices(n, 2)
    keep = ~((i == 0) & (j == n - 1))
    i, j = i[keep], j[keep]
    d = _segment_distance_pairs(P[i], Q[i], P[j], Q[j])
    hits = np.nonzero(d <= tol)[0]
    if len(hits) == 0:
        return None
    k = hits[0]
    e1 = f"{format_point(P[i[k]])}–{format_point(Q[i[k]])}"
    e2 = f"{format_point(P[j[k]])}–{format_point(Q[j[k]])}"
    return f"crosses itself: edge {e1} meets edge {e2}"


def triangulate(shape: Shape) -> np.ndarray:
    """Ear-clipping triangulation of a 2D shape as a (t, 3, 2) array of counter-clockwise triangles."""
    return _triangulate_ring(_ring_of(shape))


def _triangulate_ring(P: np.ndarray) -> np.ndarray:
    n = len(P)
    if n < 3:
        return np.zeros((0, 3, 2))
    scale = float(np.max(np.ptp(P, axis=0))) or 1.0
    eps = 1e-12 * scale * scale
    idx = list(range(n))
    tris: list[tuple[int, int, int]] = []
    while len(idx) > 3:
        m = len(idx)
        I = np.array(idx)
        prv, nxt = np.roll(I, 1), np.roll(I, -1)
        turn = _cross(P[prv], P[I], P[nxt])
        clipped = False
        flat = np.nonzero(np.abs(turn) <= eps)[0]
        if len(flat):  # a vertex on the line between its neighbours: drop it, no triangle
            del idx[int(flat[0])]
            continue
        for k in np.nonzero(turn > 0)[0]:
            a, b, c = P[prv[k]], P[I[k]], P[nxt[k]]
            others = P[np.delete(I, [(k - 1) % m, k, (k + 1) % m])]
            if len(others):
                same = (np.all(others == a, axis=1) | np.all(others == b, axis=1)
                        | np.all(others == c, axis=1))
                inside = ((_cross(a, b, others) >= -eps) & (_cross(b, c, others) >= -eps)
                          & (_cross(c, a, others) >= -eps) & ~same)
                if inside.any():
                    continue
            tris.append((int(prv[k]), int(I[k]), int(nxt[k])))
            del idx[int(k)]
            clipped = True
            break
        if not clipped:  # only reachable through rounding on a nearly degenerate ring
            k = int(np.argmax(turn))
            tris.append((int(prv[k]), int(I[k]), int(nxt[k])))
            del idx[k]
    if abs(_cross(P[idx[0]], P[idx[1]], P[idx[2]])) > eps:
        tris.append((idx[0], idx[1], idx[2]))
    return P[np.array(tris, dtype=np.int64).reshape(-1, 3)]


def _clip_convex(subject: np.ndarray, clip: np.ndarray) -> np.ndarray:
    """Sutherland–Hodgman: the part of a polygon inside a convex counter-clockwise polygon."""
    out = list(subject)
    m = len(clip)
    for e in range(m):
        if not out:
            break
        a, b = clip[e], clip[(e + 1) % m]
        inp, out = out, []
        s = inp[-1]
        ds = _cross(a, b, s)
        for p in inp:
            dp = _cross(a, b, p)
            if dp >= 0:
                if ds < 0:
                    out.append(s + (p - s) * (ds / (ds - dp)))
                out.append(p)
            elif ds >= 0:
                if ds > 0:
                    out.append(s + (p - s) * (ds / (ds - dp)))
            s, ds = p, dp
    return np.array(out).reshape(-1, 2)


def _convex_area(P: np.ndarray) -> float:
    return abs(_signed_area(P)) if len(P) >= 3 else 0.0


def _polygon_overlap(Pa: np.ndarray, Pb: np.ndarray) -> float:
    Ta, Tb = _triangulate_ring(Pa), _triangulate_ring(Pb)
    if len(Ta) == 0 or len(Tb) == 0:
        return 0.0
    lo_a, hi_a, lo_b, hi_b = Ta.min(axis=1), Ta.max(axis=1), Tb.min(axis=1), Tb.max(axis=1)
    near = np.all((lo_a[:, None] < hi_b[None]) & (lo_b[None] < hi_a[:, None]), axis=2)
    total = 0.0
    for i, j in zip(*np.nonzero(near)):
        total += _convex_area(_clip_convex(Ta[i], Tb[j]))
    return total


def _shared_length(Pa: np.ndarray, Pb: np.ndarray, tol: float) -> float:
    if len(Pa) < 2 or len(Pb) < 2:
        return 0.0
    A0, B0 = Pa, Pb
    A1, B1 = np.roll(Pa, -1, axis=0), np.roll(Pb, -1, axis=0)
    La, Lb = np.linalg.norm(A1 - A0, axis=1), np.linalg.norm(B1 - B0, axis=1)
    ua, ub = (A1 - A0) / La[:, None], (B1 - B0) / Lb[:, None]

    def off_line(P, O, u):  # distance of points P[j] from the lines (O[i], u[i]) → (i, j)
        R = P[None, :, :] - O[:, None, :]
        return np.abs(u[:, None, 0] * R[..., 1] - u[:, None, 1] * R[..., 0])

    close = ((off_line(B0, A0, ua) <= tol) & (off_line(B1, A0, ua) <= tol)
             & (off_line(A0, B0, ub) <= tol).T & (off_line(A1, B0, ub) <= tol).T
             & (ua @ ub.T < 0))
    i, j = np.nonzero(close)
    if len(i) == 0:
        return 0.0
    t0 = np.einsum("ij,ij->i", B0[j] - A0[i], ua[i])
    t1 = np.einsum("ij,ij->i", B1[j] - A0[i], ua[i])
    lo = np.maximum(np.minimum(t0, t1), 0.0)
    hi = np.minimum(np.maximum(t0, t1), La[i])
    return float(np.maximum(hi - lo, 0.0).sum())


def _crossing_parity(P: np.ndarray, A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Whether a ray from each point toward +x crosses the edges A[k]B[k] an odd number of times,
    all edges at once (the same arithmetic per edge and point as edge by edge)."""
    py = P[:, 1][:, None]
    a0, a1, b0, b1 = A[:, 0], A[:, 1], B[:, 0], B[:, 1]
    straddle = (a1 > py) != (b1 > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = a0 + (py - a1) * (b0 - a0) / (b1 - a1)
    return np.logical_xor.reduce(straddle & (P[:, 0][:, None] < x), axis=1)


def _segment_distances(P: np.ndarray, A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """(m, s) distances from points P to segments A[k]B[k] (any dimension)."""
    d = B - A
    L2 = np.einsum("ij,ij->i", d, d)
    R = P[:, None, :] - A[None, :, :]
    t = np.clip(np.einsum("mki,ki->mk", R, d) / np.where(L2 > 0, L2, 1.0), 0.0, 1.0)
    return np.linalg.norm(R - t[..., None] * d[None], axis=-1)


# ---------------------------------------------------------------------------------- 3D

def _signed_volume(T: np.ndarray) -> float:
    if len(T) == 0:
        return 0.0
    o = T[0, 0]
    return float(np.einsum("ij,ij->i", T[:, 0] - o, np.cross(T[:, 1] - o, T[:, 2] - o)).sum() / 6)


def _hull3(pts: tuple[Vector, ...]) -> tuple[_Hull | None, Degeneracy | None]:
    from scipy.spatial import ConvexHull, QhullError

    P = np.array(pts, dtype=float).reshape(-1, 3)
    distinct = len(np.unique(P, axis=0))
    if distinct < 4:
        return None, Degeneracy("few_points", f"has {distinct} distinct point{'s' * (distinct != 1)}, "
                                              "fewer than 4")
    try:
        hull = ConvexHull(P)
    except QhullError:
        return None, Degeneracy("empty", "has zero volume: its points lie in one plane")
    eq = hull.equations
    T = P[hull.simplices]
    n = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    flip = np.einsum("ij,ij->i", n, eq[:, :3]) < 0
    T[flip] = T[flip][:, ::-1]
    _, first = np.unique(np.round(eq, 9), axis=0, return_index=True)
    planes = eq[np.sort(first)]
    return _Hull(_frozen_array(P[np.sort(hull.vertices)]), _frozen_array(T),
                 _frozen_array(planes[:, :3]), _frozen_array(-planes[:, 3]), float(hull.volume)), None


def _mesh_problem(F: np.ndarray) -> str | None:
    directed = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    key = np.sort(directed, axis=1)
    uniq, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    open_edges = int(np.sum(counts == 1))
    if open_edges:
        return (f"is not closed: {open_edges} edge{'s' * (open_edges != 1)} border"
                f"{'s' * (open_edges == 1)} only one triangle")
    shared = int(np.sum(counts > 2))
    if shared:
        return f"is not a surface: {shared} edge{'s' * (shared != 1)} border more than two triangles"
    forward = (directed[:, 0] < directed[:, 1]).astype(int)
    if np.any(np.bincount(inverse.ravel(), weights=forward, minlength=len(uniq)) != 1):
        return "has triangles facing inconsistent ways"
    return None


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


def _unit_normals(T: np.ndarray) -> np.ndarray:
    n = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    norm = np.linalg.norm(n, axis=1)
    return n / np.where(norm > 0, norm, 1.0)[:, None]


def _shared_area(Ta: np.ndarray, Tb: np.ndarray, tol: float) -> float:
    if len(Ta) == 0 or len(Tb) == 0:
        return 0.0
    na, nb = _unit_normals(Ta), _unit_normals(Tb)
    da, db = np.einsum("ij,ij->i", na, Ta[:, 0]), np.einsum("ij,ij->i", nb, Tb[:, 0])
    lo_a, hi_a, lo_b, hi_b = Ta.min(axis=1), Ta.max(axis=1), Tb.min(axis=1), Tb.max(axis=1)
    total = 0.0
    rows = max(1, _CHUNK // (3 * len(Tb)))
    for s in range(0, len(Ta), rows):
        sl = slice(s, s + rows)
        near = np.all((lo_a[sl, None] <= hi_b[None] + tol) & (lo_b[None] <= hi_a[sl, None] + tol), axis=2)
        near &= (na[sl] @ nb.T) < -0.5
        if not near.any():
            continue
        i, j = np.nonzero(near)
        i = i + s
        off_b = np.abs(np.einsum("kj,kvj->kv", na[i], Tb[j]) - da[i, None]).max(axis=1)
        off_a = np.abs(np.einsum("kj,kvj->kv", nb[j], Ta[i]) - db[j, None]).max(axis=1)
        keep = (off_a <= tol) & (off_b <= tol)
        for p, q in zip(i[keep], j[keep]):
            total += _coplanar_overlap(Ta[p], Tb[q], na[p])
    return total


def _plane_basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    helper = np.eye(3)[int(np.argmin(np.abs(n)))]
    u = np.cross(n, helper)
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


def _coplanar_overlap(ta: np.ndarray, tb: np.ndarray, n: np.ndarray) -> float:
    u, v = _plane_basis(n)
    pa = np.column_stack([ta @ u, ta @ v])
    pb = np.column_stack([tb @ u, tb @ v])
    if _signed_area(pa) < 0:
        pa = pa[::-1]
    if _signed_area(pb) < 0:
        pb = pb[::-1]
    return _convex_area(_clip_convex(pa, pb))


def _convex_overlap(ha: tuple[np.ndarray, np.ndarray], hb: tuple[np.ndarray, np.ndarray],
                    tol: float) -> float:
    """Volume of {A_a x <= b_a} ∩ {A_b x <= b_b}: Chebyshev centre by LP, then halfspace intersection."""
    from scipy.optimize import linprog
    from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError

    A = np.vstack([ha[0], hb[0]])
    b = np.concatenate([ha[1], hb[1]])
    norms = np.linalg.norm(A, axis=1)
    res = linprog(np.array([0.0, 0.0, 0.0, -1.0]), A_ub=np.column_stack([A, norms]), b_ub=b,
                  bounds=[(None, None)] * 3 + [(0.0, None)], method="highs")
    if res.status != 0 or res.x[3] <= 1e-12 * max(1.0, float(np.abs(b).max())):
        return 0.0
    try:
        hs = HalfspaceIntersection(np.column_stack([A, -b]), res.x[:3])
        return float(ConvexHull(hs.intersections).volume)
    except QhullError:  # an intersection too thin for qhull has no volume worth reporting
        return 0.0


def _triangle_distances(P: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Distance from each point of P (m, 3) to the nearest triangle of T (t, 3, 3)."""
    out = np.empty(len(P))
    if len(T) == 0:
        out.fill(np.inf)
        return out
    n = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    n2 = np.einsum("ij,ij->i", n, n)
    rows = max(1, _CHUNK // (9 * len(T)))
    edges_a = np.concatenate([T[:, 0], T[:, 1], T[:, 2]])
    edges_b = np.concatenate([T[:, 1], T[:, 2], T[:, 0]])
    for s in range(0, len(P), rows):
        Q = P[s:s + rows]
        R = Q[:, None, :] - T[None, :, 0, :]
        h = np.einsum("mti,ti->mt", R, n) / np.where(n2 > 0, n2, 1.0)
        foot = Q[:, None, :] - h[..., None] * n[None]
        inside = np.ones(h.shape, dtype=bool)
        for k in range(3):
            a, b = T[None, :, k], T[None, :, (k + 1) % 3]
            inside &= np.einsum("mti,ti->mt", np.cross(b - a, foot - a), n) >= 0
        plane = np.where(inside & (n2 > 0), np.abs(h) * np.sqrt(n2), np.inf)
        seg = _segment_distances(Q, edges_a, edges_b).reshape(len(Q), 3, len(T)).min(axis=1)
        out[s:s + rows] = np.minimum(plane, seg).min(axis=1)
    return out


def _winding_numbers(P: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Generalized winding number of a closed outward surface around each point (1 inside, 0 outside)."""
    out = np.empty(len(P))
    rows = max(1, _CHUNK // (9 * len(T)))
    for s in range(0, len(P), rows):
        Q = P[s:s + rows]
        a, b, c = (T[None, :, k, :] - Q[:, None, :] for k in range(3))
        la, lb, lc = (np.linalg.norm(x, axis=-1) for x in (a, b, c))
        num = np.einsum("mti,mti->mt", a, np.cross(b, c))
        den = (la * lb * lc + np.einsum("mti,mti->mt", a, b) * lc
               + np.einsum("mti,mti->mt", a, c) * lb + np.einsum("mti,mti->mt", b, c) * la)
        out[s:s + rows] = 2 * np.arctan2(num, den).sum(axis=1) / (4 * math.pi)
    return out


# ------------------------------------------------------------ sampled measures for meshes

def _grid(lo: np.ndarray, hi: np.ndarray, cells: int) -> tuple[np.ndarray, float]:
    """One jittered sample per cell of a cells×cells grid over [lo, hi] (x, y), and the cell area."""
    rng = np.random.default_rng(20150401)  # fixed: results are deterministic
    i, j = np.meshgrid(np.arange(cells), np.arange(cells), indexing="ij")
    jitter = rng.uniform(0.0, 1.0, size=(cells, cells, 2))
    frac = np.stack([i + jitter[..., 0], j + jitter[..., 1]], axis=-1).reshape(-1, 2) / cells
    size = hi - lo
    return lo + frac * size, float(size[0] * size[1]) / (cells * cells)


def _z_intervals(shape: Shape, xy: np.ndarray) -> list[list[tuple[float, float]]]:
    """For each vertical line (x, y), the z-intervals where it lies inside the shape."""
    if isinstance(shape, Mesh):
        return _mesh_z_intervals(shape.triangles, xy)
    A, b = halfspaces(shape)
    lower, upper = np.full(len(xy), -np.inf), np.full(len(xy), np.inf)
    ok = np.ones(len(xy), dtype=bool)
    rhs = b[None, :] - xy @ A[:, :2].T
    for k, az in enumerate(A[:, 2]):
        if az > 1e-12:
            upper = np.minimum(upper, rhs[:, k] / az)
        elif az < -1e-12:
            lower = np.maximum(lower, rhs[:, k] / az)
        else:
            ok &= rhs[:, k] >= 0
    return [[(lo, hi)] if good and lo < hi else [] for lo, hi, good in zip(lower, upper, ok)]


def _mesh_z_intervals(T: np.ndarray, xy: np.ndarray) -> list[list[tuple[float, float]]]:
    n = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    faces = np.abs(n[:, 2]) > 0
    T, n = T[faces], n[faces]
    out: list[list[tuple[float, float]]] = []
    rows = max(1, _CHUNK // (4 * max(1, len(T))))
    for s in range(0, len(xy), rows):
        Q = xy[s:s + rows]
        w = []
        for k in range(3):
            a, b = T[None, :, (k + 1) % 3, :2], T[None, :, (k + 2) % 3, :2]
            w.append(_cross(a, b, Q[:, None, :]))
        area = w[0] + w[1] + w[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            l0, l1, l2 = w[0] / area, w[1] / area, w[2] / area
        hit = (l0 >= 0) & (l1 >= 0) & (l2 >= 0) & (area != 0)
        z = l0 * T[None, :, 0, 2] + l1 * T[None, :, 1, 2] + l2 * T[None, :, 2, 2]
        enter = n[:, 2] < 0  # an outward normal pointing down: going up, the line enters
        for r in range(len(Q)):
            sel = np.nonzero(hit[r])[0]
            if len(sel) == 0:
                out.append([])
                continue
            order = np.lexsort((~enter[sel], z[r, sel]))
            zs, steps = z[r, sel][order], np.where(enter[sel][order], 1, -1)
            pieces, depth, start = [], 0, 0.0
            for zk, step in zip(zs, steps):
                if depth <= 0 < depth + step:
                    start = zk
                elif depth > 0 >= depth + step and zk > start:
                    pieces.append((float(start), float(zk)))
                depth += step
            out.append(pieces)
    return out


def _intervals_length(I: list[tuple[float, float]]) -> float:
    return sum(h - l for l, h in I)


def _intervals_common(I: list[tuple[float, float]], J: list[tuple[float, float]]) -> float:
    total, i, j = 0.0, 0, 0
    while i < len(I) and j < len(J):
        lo, hi = max(I[i][0], J[j][0]), min(I[i][1], J[j][1])
        if hi > lo:
            total += hi - lo
        if I[i][1] < J[j][1]:
            i += 1
        else:
            j += 1
    return total


def _sampled_overlap_in(a: Shape, b: Shape, lo: np.ndarray, hi: np.ndarray, cells: int) -> float:
    if np.any(hi - lo <= 0):
        return 0.0
    xy, cell = _grid(lo, hi, cells)
    Ia, Ib = _z_intervals(a, xy), _z_intervals(b, xy)
    return cell * sum(_intervals_common(p, q) for p, q in zip(Ia, Ib) if p and q)


def _sampled_overlap(a: Shape, b: Shape, tol: float) -> float:
    ba, bb = bounding_box(a), bounding_box(b)
    lo = np.maximum(ba.lo, bb.lo)[:2]
    hi = np.minimum(ba.hi, bb.hi)[:2]
    estimate = _sampled_overlap_in(a, b, lo, hi, RAY_GRID)
    if estimate > 0:
        return estimate
    # No grid line met the overlap; a vertex of one solid deep inside the other still proves one.
    for p, q in ((a, b), (b, a)):
        V = vertices(p)
        depth = _depths(q, V)
        for k in np.nonzero(depth > tol)[0]:
            r = depth[k]
            local = _sampled_overlap_in(a, b, np.maximum(lo, V[k, :2] - r), np.minimum(hi, V[k, :2] + r),
                                        _LOCAL_GRID)
            if local > 0:
                return local
    return 0.0


def _sampled_outside(inner: Shape, outer: Shape) -> float:
    box = bounding_box(inner)
    lo, hi = np.array(box.lo[:2]), np.array(box.hi[:2])
    if np.any(hi - lo <= 0):
        return 0.0
    xy, cell = _grid(lo, hi, RAY_GRID)
    Ii, Io = _z_intervals(inner, xy), _z_intervals(outer, xy)
    return cell * sum(_intervals_length(p) - _intervals_common(p, q) for p, q in zip(Ii, Io) if p)


# ---------------------------------------------------------------------------------- JSON

def to_json(shape: Shape) -> dict[str, Any]:
    """A plain, deterministic dict for a shape (coordinates as the floats it holds)."""
    if isinstance(shape, Box):
        return {"type": "box", "lo": list(shape.lo), "hi": list(shape.hi)}
    if isinstance(shape, Polygon):
        return {"type": "polygon", "vertices": [list(v) for v in shape.vertices]}
    if isinstance(shape, ConvexPolyhedron):
        return {"type": "polyhedron", "points": [list(p) for p in shape.points]}
    return {"type": "mesh", "vertices": [list(v) for v in shape.vertices],
            "faces": [list(f) for f in shape.faces]}


def from_json(data: dict[str, Any]) -> Shape:
    """The inverse of `to_json`."""
    kind = data.get("type")
    if kind == "box":
        return Box(tuple(data["lo"]), tuple(data["hi"]))
    if kind == "polygon":
        return Polygon(tuple(tuple(v) for v in data["vertices"]))
    if kind == "polyhedron":
        return ConvexPolyhedron(tuple(tuple(p) for p in data["points"]))
    if kind == "mesh":
        return Mesh(tuple(tuple(v) for v in data["vertices"]), tuple(tuple(f) for f in data["faces"]))
    raise ValueError(f"unknown shape type {kind!r}")
