"""The space a robot may not enter, as convex pieces for the local planner's static-obstacle list.

docs/language.md: space covered by no region is not navigable; and a robot executing the
transition from α to β stays in α ∪ β (the discrete abstraction), so at that moment every other
region is an obstacle too.
`Blocked` cuts a workspace once into convex pieces, each owned by one region, by the map's static
obstacles, or by no region (walls, floor slabs, and the part of the boundary's bounding box outside a
boundary that is not a box); `Blocked.pieces` picks the ones a planning step must avoid.

Method: a vertical slab decomposition of the boundary's bounding box by the regions' surfaces. A 2D
shape is extruded over z ∈ [0, 1] (its edges become walls), so one sweep serves both dimensions.
1. z is cut at every vertex height, and inside a slab at each height where two edges swap their order
   in x: between two cuts every non-horizontal edge is a line x = a(z), and no two lines cross.
2. The lines cut each slab into strips. No edge passes through a strip, so a face that meets it spans
   it, and the faces of solids that do not overlap do not cross there: sorted in y, they cut the strip
   into cells bounded by two heights, two lines and two planes, each the convex hull of its 8 corners.
3. A cell belongs to the first region holding its centre, or to none (a wall).
4. Cells of one owner merge across a shared face where both lie between the same planes across it (the
   union is again bounded by six planes): along y, then x, then z. Edges between coplanar triangles of
   one shape are no cuts, so a triangulation does not split a face.

Exact for every shape kind (boxes, polygons, convex polyhedra, meshes; slanted faces too) up to rounding
and the workspace's tolerance `tol`: heights, lines and planes closer than `tol` are one, and a wall
cell thinner than `tol` beside a region goes to that region, so that regions the map checker calls
adjacent across such a gap stay connected. Hence every point of the bounding box farther than `tol`
from the allowed regions, and every point of a static obstacle, lies in a returned piece, and no piece
reaches more than `tol` into an allowed region. Regions and obstacles that are convex are one piece
each (their own vertices); the others are their cells.

Nothing is sampled, so there is no resolution to choose; what slanted faces cost is cells instead.
There are up to (heights × edges × faces) cells before merging, and more where edges cross in x: the
bundled maps take 1–5 ms (at most 16 pieces), a tilted 64-sided cylinder mesh 3 s (825 pieces), a
320-triangle icosphere 8 s (2751 pieces). Maps with large slanted meshes should be simplified.

>>> from rmc.runtime.workspace import Region
>>> ws = Workspace("l", 2, Box((0, 0), (2, 2)), (Region("a", Box((0, 0), (2, 1))),
...                Region("b", Box((0, 1), (1, 2)))), (), (("a", ("b",)), ("b", ("a",))))
>>> blocked = Blocked(ws)
>>> [w.tolist() for w in blocked.walls]
[[[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]]]
>>> [p.tolist() for p in blocked.pieces(["a"], (0, 1.5), (2, 2))]
[[[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]], [[0.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0]]]
"""

from __future__ import annotations

from typing import Any, Iterable, Iterator, Sequence

import numpy as np

from . import geometry
from .geometry import Box, Shape, planar, solid
from .workspace import Workspace

COPLANAR = 1e-9     # 1 − cos of the angle between two triangles on one edge below which they are one face
FLAT = 1e-9         # |y-component| of a unit normal below which a face is parallel to y (it lies on a line)
OVER = 1e-9         # barycentric slack of "this strip's centre lies over this triangle" (x, z)


class Blocked:
    """The space outside the regions (walls, floor slabs) and each region's convex parts, as convex
    vertex arrays, for the planner's static-obstacle list (`iris.directed_polytope`'s `obstacles`).

    Pieces are (k × n) float arrays with at least n + 1 affinely independent points: counter-clockwise
    rings in 2D; in 3D the corners of a cell (x fastest, then y, then z) or a convex shape's vertices.
    """

    def __init__(self, workspace: Workspace):
        ws = workspace
        tol = ws.tolerance
        shapes = [r.shape for r in ws.regions]
        cells = _decompose(shapes, geometry.bounding_box(ws.boundary), tol)
        always = len(shapes)                    # the owner of walls and obstacles: blocked in any case
        owned: list[tuple[int, np.ndarray]] = [(always, V) for o, V in cells if o < 0]
        self._walls = len(owned)
        for r, shape in enumerate(shapes):
            if geometry.is_convex(shape, tol):
                owned.append((r, _frozen(geometry.vertices(shape))))
            else:
                owned.extend((r, V) for o, V in cells if o == r)
        for o in ws.obstacles:
            owned.extend((always, V) for V in _convex_parts(o.shape, tol))
        self.workspace = ws
        self._tol = tol
        self._index = {name: i for i, name in enumerate(ws.region_names)}
        self._pieces = tuple(V for _, V in owned)
        self._owner = np.array([o for o, _ in owned], dtype=np.intp)
        n = ws.dimension
        self._lo = np.array([V.min(axis=0) for V in self._pieces]).reshape(-1, n)
        self._hi = np.array([V.max(axis=0) for V in self._pieces]).reshape(-1, n)

    @property
    def walls(self) -> tuple[np.ndarray, ...]:
        """Convex pieces covering the boundary's bounding box outside every region."""
        return self._pieces[:self._walls]

    def __len__(self) -> int:
        """The number of pieces: walls, the regions' convex parts and the obstacles' convex parts."""
        return len(self._pieces)

    def pieces(self, allowed: Iterable[str], lo: Any, hi: Any) -> tuple[np.ndarray, ...]:
        """Convex pieces (vertex arrays) that together cover every point of the box [lo, hi] that is
        outside the union of the `allowed` regions, or inside a static obstacle: walls, convex parts of
        regions not allowed, the map's obstacles (convex parts) — only those whose bounding box meets
        [lo, hi]. Walls first, then regions in declaration order, then obstacles."""
        blocked = np.ones(len(self._index) + 1, dtype=bool)
        for name in allowed:
            try:
                blocked[self._index[name]] = False
            except KeyError:
                raise KeyError(f"no region `{name}` in map `{self.workspace.name}`") from None
        lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        meets = (self._lo <= hi + self._tol).all(axis=1) & (self._hi >= lo - self._tol).all(axis=1)
        return tuple(self._pieces[i] for i in np.flatnonzero(blocked[self._owner] & meets).tolist())


def _frozen(V: np.ndarray) -> np.ndarray:
    V = np.array(V, dtype=float)
    V.flags.writeable = False
    return V


def _convex_parts(shape: Shape, tol: float) -> list[np.ndarray]:
    """A convex shape's vertices, or the cells of the shape alone in its bounding box."""
    if geometry.is_convex(shape, tol):
        return [_frozen(geometry.vertices(shape))]
    return [V for o, V in _decompose([shape], geometry.bounding_box(shape), tol) if o == 0]


# ----------------------------------------------------------------------------------- the sweep

def _decompose(shapes: Sequence[Shape], box: Box, tol: float) -> list[tuple[int, np.ndarray]]:
    """Merged cells covering `box`, as (owner, vertex array): the index of the first shape holding the
    cell, or -1. The shapes are all 2D or all 3D and must not overlap."""
    dim = box.dim
    lo, hi = np.array(box.lo, dtype=float), np.array(box.hi, dtype=float)
    if dim == 2:
        lo, hi = np.r_[lo, 0.0], np.r_[hi, 1.0]
    surfaces = [_surface(s) for s in shapes]
    T = np.concatenate([t for t, _ in surfaces]).reshape(-1, 3, 3)
    E = np.concatenate([e for _, e in surfaces]).reshape(-1, 2, 3)
    corners, planes, centres, thin, layers = _sweep(T, E, lo, hi, tol)
    owner = _owners(shapes, centres[:, :dim])
    first = np.zeros(len(owner), dtype=bool)
    last = np.zeros(len(owner), dtype=bool)
    for layer in layers:
        for strip in layer:
            first[strip.start] = last[strip.stop - 1] = True
    # a wall cell thinner than tol goes to the region below it, else to the one above
    below = np.where(first, -1, np.roll(owner, 1))
    above = np.where(last, -1, np.roll(owner, -1))
    owner = np.where(thin & (owner < 0), np.where(below >= 0, below, above), owner)
    return [(o, _vertex_array(C, dim, tol)) for o, C in _merge(corners, planes, owner, layers, tol)]


def _surface(shape: Shape) -> tuple[np.ndarray, np.ndarray]:
    """The shape's boundary as (t, 3, 3) triangles and its cutting edges as (e, 2, 3) segments; a 2D
    shape becomes the walls of its edges over z ∈ [0, 1], cut at its vertices."""
    if shape.dim == 3:
        T = geometry.surface_triangles(shape)
        return T, _cut_edges(T)
    P = geometry.vertices(shape)
    z0, z1 = np.zeros((len(P), 1)), np.ones((len(P), 1))
    p0, p1 = np.hstack([P, z0]), np.hstack([P, z1])
    q0, q1 = np.roll(p0, -1, axis=0), np.roll(p1, -1, axis=0)
    T = np.concatenate([np.stack([p0, q0, q1], axis=1), np.stack([p0, q1, p1], axis=1)])
    return T, np.stack([p0, p1], axis=1)


def _cut_edges(T: np.ndarray) -> np.ndarray:
    """The edges of a closed surface's triangles as (e, 2, 3) segments, without those between two
    coplanar triangles that face the same way (they lie inside one planar face and cut nothing)."""
    E = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
    tri = np.tile(np.arange(len(T)), 3)
    d = E[:, 0] - E[:, 1]
    swap = d[np.arange(len(d)), np.argmax(d != 0, axis=1)] > 0    # smaller endpoint first
    E[swap] = E[swap][:, ::-1]
    keys, inverse, counts = np.unique(E.reshape(-1, 6), axis=0, return_inverse=True, return_counts=True)
    summed = np.zeros((len(keys), 3))
    np.add.at(summed, inverse.ravel(), solid.unit_normals(T)[tri])
    inner = (counts == 2) & (np.einsum("ij,ij->i", summed, summed) > 4 - 2 * COPLANAR)
    return keys[~inner].reshape(-1, 2, 3)


def _levels(values: np.ndarray, lo: float, hi: float, tol: float) -> np.ndarray:
    """lo, the values strictly inside (lo, hi) (the first of each run closer than tol), and hi."""
    v = np.sort(values[(values > lo + tol) & (values < hi - tol)])
    if len(v):
        v = v[np.r_[True, np.diff(v) > tol]]
    return np.r_[lo, v, hi]


def _sweep(T: np.ndarray, E: np.ndarray, lo: np.ndarray, hi: np.ndarray, tol: float
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[list[range]]]:
    """The cells of the box [lo, hi] cut by the triangles T along the edges E (steps 1 and 2).

    Returns the cells' corners (N, 2, 2, 2, 3), indexed [z end, x end, y end]; their bounding planes
    (N, 4, 4) besides the two heights, as rows (unit normal, offset) of the left and right line and the
    lower and upper face; their centres (N, 3); whether each is thinner than tol; and per layer
    between two heights, bottom to top, the index ranges of its strips, left to right, each listing
    its cells bottom to top (in y)."""
    heights = _levels(T[:, :, 2].ravel(), lo[2], hi[2], tol)
    N = solid.unit_normals(T)
    faces = np.abs(N[:, 1]) > FLAT
    T, N = T[faces], N[faces]
    offset = np.einsum("ij,ij->i", N, T[:, 0])
    t_lo, t_hi = T[:, :, 2].min(axis=1), T[:, :, 2].max(axis=1)
    up = E[:, 0, 2] <= E[:, 1, 2]
    e_lo, e_hi = np.where(up[:, None], E[:, 0], E[:, 1]), np.where(up[:, None], E[:, 1], E[:, 0])
    steep = e_hi[:, 2] - e_lo[:, 2] > tol
    rise = np.where(steep, e_hi[:, 2] - e_lo[:, 2], 1.0)
    corners: list[np.ndarray] = []
    planes: list[np.ndarray] = []
    centres: list[np.ndarray] = []
    thin: list[np.ndarray] = []
    layers: list[list[range]] = []
    count = 0
    for z0, z1 in zip(heights[:-1], heights[1:]):
        e = np.flatnonzero(steep & (e_lo[:, 2] <= z0 + tol) & (e_hi[:, 2] >= z1 - tol))
        slope = (e_hi[e, 0] - e_lo[e, 0]) / rise[e]
        at0 = e_lo[e, 0] + slope * (z0 - e_lo[e, 2])
        X = np.clip(np.vstack([np.column_stack([at0, at0 + slope * (z1 - z0)]),
                               [[lo[0], lo[0]], [hi[0], hi[0]]]]), lo[0], hi[0])
        d0, d1 = X[:, None, 0] - X[None, :, 0], X[:, None, 1] - X[None, :, 1]
        i, j = np.nonzero((d0 > tol) & (d1 < -tol))
        swaps = z0 + (z1 - z0) * d0[i, j] / (d0[i, j] - d1[i, j])
        t = np.flatnonzero((t_lo <= z0 + tol) & (t_hi >= z1 - tol))
        cuts = _levels(swaps, z0, z1, tol)
        for s0, s1 in zip(cuts[:-1], cuts[1:]):
            a = X[:, 0] + (X[:, 1] - X[:, 0]) * ((s0 - z0) / (z1 - z0))
            b = X[:, 0] + (X[:, 1] - X[:, 0]) * ((s1 - z0) / (z1 - z0))
            order = np.lexsort((b, a, a + b))
            a, b = a[order], b[order]
            keep = np.r_[True, (np.diff(a) > tol) | (np.diff(b) > tol)]
            a, b = np.maximum.accumulate(a[keep]), np.maximum.accumulate(b[keep])
            layer = []
            for C, H, centre, flat in _strips(T[t], N[t], offset[t], a, b, s0, s1, lo[1], hi[1], tol):
                corners.append(C)
                planes.append(H)
                centres.append(centre)
                thin.append(flat)
                layer.append(range(count, count + len(C)))
                count += len(C)
            layers.append(layer)
    return (np.concatenate(corners).reshape(-1, 2, 2, 2, 3), np.concatenate(planes).reshape(-1, 4, 4),
            np.concatenate(centres).reshape(-1, 3), np.concatenate(thin).astype(bool), layers)


def _strips(T: np.ndarray, N: np.ndarray, offset: np.ndarray, a: np.ndarray, b: np.ndarray,
            s0: float, s1: float, y_lo: float, y_hi: float, tol: float
            ) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """For each strip between consecutive lines (x = a at z = s0, x = b at z = s1), its cells between
    the planes of the triangles over it: (corners, planes, centres, thin) as in `_sweep`."""
    # the strip's corners in (x, z): left and right at s0, left and right at s1, and its centre
    X = np.column_stack([a[:-1], a[1:], b[:-1], b[1:]])
    X = np.column_stack([X, X.mean(axis=1)])
    Z = np.array([s0, s0, s1, s1, (s0 + s1) / 2])
    P = T[:, :, [0, 2]]
    q = np.column_stack([X[:, 4], np.full(len(X), Z[4])])[:, None, :]
    w = [planar.cross(P[None, :, (k + 1) % 3], P[None, :, (k + 2) % 3], q) for k in range(3)]
    area = w[0] + w[1] + w[2]
    over = np.all([wk / area >= -OVER for wk in w], axis=0)          # (strips, triangles)
    # the lines as planes through the y direction
    side = np.column_stack([np.full(len(a), s1 - s0), np.zeros(len(a)), a - b])
    side /= np.linalg.norm(side, axis=1)[:, None]
    side = np.column_stack([side, side[:, 0] * a + side[:, 2] * s0])
    bottom, top = np.array([0.0, 1.0, 0.0, y_lo]), np.array([0.0, 1.0, 0.0, y_hi])
    for k in range(len(X)):
        sel = np.flatnonzero(over[k])
        Y = (offset[sel, None] - N[sel, 0, None] * X[k] - N[sel, 2, None] * Z) / N[sel, 1, None]
        Y = np.clip(np.vstack([np.full(5, y_lo), Y, np.full(5, y_hi)]), y_lo, y_hi)
        F = np.vstack([bottom, np.column_stack([N[sel], offset[sel]]), top])
        order = np.argsort(Y[:, 4], kind="stable")
        Y, F = Y[order], F[order]
        keep = np.r_[True, (np.abs(np.diff(Y, axis=0)) > tol).any(axis=1)]
        Y, F = np.maximum.accumulate(Y[keep], axis=0), F[keep]
        ny = np.abs(F[:, 1])
        c = len(Y) - 1
        C = np.empty((c, 2, 2, 2, 3))
        C[..., 0] = X[k, :4].reshape(1, 2, 2, 1)
        C[..., 1] = np.stack([Y[:-1, :4], Y[1:, :4]], axis=-1).reshape(c, 2, 2, 2)
        C[..., 2] = Z[:4].reshape(1, 2, 2, 1)
        centres = np.column_stack([np.full(c, X[k, 4]), (Y[:-1, 4] + Y[1:, 4]) / 2, np.full(c, Z[4])])
        H = np.empty((c, 4, 4))
        H[:, 0], H[:, 1], H[:, 2], H[:, 3] = side[k], side[k + 1], F[:-1], F[1:]
        gap = (Y[1:, :4] - Y[:-1, :4]).max(axis=1) * np.minimum(ny[:-1], ny[1:])
        yield C, H, centres, gap <= tol


def _owners(shapes: Sequence[Shape], P: np.ndarray) -> np.ndarray:
    """The index of the first shape holding each point (in its interior: a cell's centre is never on a
    face), or -1."""
    owner = np.full(len(P), -1, dtype=np.intp)
    for r, shape in enumerate(shapes):
        box = geometry.bounding_box(shape)
        near = np.flatnonzero((owner < 0) & np.all((P >= box.lo) & (P <= box.hi), axis=1))
        if len(near):
            owner[near[geometry.contains_points(shape, P[near], 0.0)]] = r
    return owner


# ----------------------------------------------------------------------------------- merging

def _merge(corners: np.ndarray, planes: np.ndarray, owner: np.ndarray, layers: list[list[range]],
           tol: float) -> list[tuple[int, np.ndarray]]:
    """Cells of one owner joined along y within a strip, along x within a layer, then along z (step 4);
    in the order of their first cell."""
    pieces: list[_Piece] = []
    below: dict[tuple[int, bytes], _Piece] = {}
    for layer in layers:
        left: dict[tuple[int, bytes], _Piece] = {}
        built: list[_Piece] = []
        for strip in layer:
            column: list[_Piece] = []
            for i in strip:
                cell = _Piece(int(owner[i]), corners[i], planes[i])
                if column and column[-1].owner == cell.owner:      # one plane between them: convex
                    column[-1].extend(cell, 2)
                else:
                    column.append(cell)
            here = {}
            for piece in column:
                prev = left.get(piece.key(1, 0, tol))
                if prev is not None and prev.continues(piece, 1, tol):
                    prev.extend(piece, 1)
                    piece = prev
                else:
                    built.append(piece)
                here[piece.key(1, 1, tol)] = piece
            left = here
        above = {}
        for piece in built:
            prev = below.get(piece.key(0, 0, tol))
            if prev is not None and prev.continues(piece, 0, tol):
                prev.extend(piece, 0)
                piece = prev
            else:
                pieces.append(piece)
            above[piece.key(0, 1, tol)] = piece
        below = above
    return [(p.owner, p.corners) for p in pieces]


_ENDS = np.stack(np.meshgrid([0, 1], [0, 1], [0, 1], indexing="ij"), axis=-1).reshape(8, 3)
# for a join along z (0) or x (1): which of the 8 corners (z, x, y ends, in `corners.reshape(8, 3)`
# order) must lie on which of the four planes (left, right: x end 0, 1; lower, upper: y end 0, 1)
_ON = {0: np.column_stack([_ENDS[:, 1] == 0, _ENDS[:, 1] == 1, _ENDS[:, 2] == 0, _ENDS[:, 2] == 1]),
       1: np.column_stack([np.zeros((8, 2), dtype=bool), _ENDS[:, 2] == 0, _ENDS[:, 2] == 1])}


class _Piece:
    """Merged cells: the owner, the corners [z end, x end, y end] and the four bounding planes
    (left, right, lower, upper) as in `_sweep`."""

    def __init__(self, owner: int, corners: np.ndarray, planes: np.ndarray):
        self.owner, self.corners, self.planes = owner, corners, planes

    def key(self, axis: int, end: int, tol: float) -> tuple[int, bytes]:
        """The owner and the face at `end` (0 low, 1 high) along `axis`, rounded to tol."""
        face = np.take(self.corners, end, axis=axis)
        return self.owner, np.round(face / tol).astype(np.int64).tobytes()

    def continues(self, other: _Piece, axis: int, tol: float) -> bool:
        """True when `other` starts at this piece's high face along `axis` and both lie between the
        same planes across that axis (their union is then convex)."""
        if np.abs(np.take(self.corners, 1, axis=axis) - np.take(other.corners, 0, axis=axis)).max() > tol:
            return False
        on = _ON[axis]
        for p, q in ((self, other), (other, self)):
            off = p.corners.reshape(8, 3) @ q.planes[:, :3].T - q.planes[:, 3]
            if np.abs(off[on]).max() > tol:
                return False
        return True

    def extend(self, other: _Piece, axis: int) -> None:
        """Take `other` in, across this piece's high face along `axis`."""
        self.corners = np.stack([np.take(self.corners, 0, axis=axis), np.take(other.corners, 1, axis=axis)],
                                axis=axis)
        if axis == 1:
            self.planes = np.vstack([self.planes[:1], other.planes[1:2], self.planes[2:]])
        elif axis == 2:
            self.planes = np.vstack([self.planes[:3], other.planes[3:]])


def _vertex_array(C: np.ndarray, dim: int, tol: float) -> np.ndarray:
    """A cell's distinct corners: a counter-clockwise ring in 2D (z = 0), x fastest, y, z in 3D."""
    P = C[0, [0, 1, 1, 0], [0, 0, 1, 1], :2] if dim == 2 else C.transpose(0, 2, 1, 3).reshape(8, 3)
    close = np.linalg.norm(P[:, None] - P[None], axis=-1) <= tol
    return _frozen(P[~np.tril(close, -1).any(axis=1)])
