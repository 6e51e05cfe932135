"""The shape values (`Box`, `Polygon`, `ConvexPolyhedron`, `Mesh`), reading a mesh file, and their
plain JSON form."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Union

import numpy as np

from .base import Degeneracy, Vector, _coords, _frozen_array
from .planar import _ccw_ring
from .solid import _Hull, _hull3, _signed_volume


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
