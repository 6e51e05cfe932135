"""A checked map: named regions and static obstacles, the boundary, and the region adjacency graph.

Built by `rmc.compiler.frontend.maps.build_workspace` from a `.rmap` file, carried as JSON by a generated
controller package, and read by the executor and local planner (docs/controller.md).

>>> box = geometry.Box
>>> ws = Workspace("strip", 2, box((0, 0), (2, 1)),
...                (Region("a", box((0, 0), (1, 1))), Region("b", box((1, 0), (2, 1)))), (),
...                (("a", ("b",)), ("b", ("a",))))
>>> ws.neighbours("a"), ws.locate((1.5, 0.5))
(('b',), 'b')
>>> Workspace.loads(ws.dumps()) == ws
True
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from . import geometry
from .geometry import Shape
from .integrity import DataError, MAX_ITEMS, array, at, choice, integer, number, obj, parse_json, string, unique

FORMAT = "rmc-workspace"
VERSION = 1
RELATIVE_TOLERANCE = 1e-6   # docs/language.md: adjacency "up to a tolerance of 1e-6 of the workspace size"
MAX_NAME = 1000             # characters of a region's or obstacle's name
_SHAPES = {"box": ("lo", "hi"), "polygon": ("vertices",), "polyhedron": ("points",), "mesh": ("vertices", "faces")}
_DIMENSIONS = {"box": (2, 3), "polygon": (2,), "polyhedron": (3,), "mesh": (3,)}
_FEWEST = {"polygon": 3, "polyhedron": 4, "mesh": 4}    # points a shape of that kind has at least


@dataclass(frozen=True)
class Region:
    name: str
    shape: Shape


@dataclass(frozen=True)
class Obstacle:
    name: str
    shape: Shape


@dataclass(frozen=True)
class Workspace:
    """Regions in declaration order; `adjacency` holds, per region and in that order, its neighbours
    (declaration order, never the region itself). The graph is symmetric."""

    name: str
    dimension: int
    boundary: Shape
    regions: tuple[Region, ...]
    obstacles: tuple[Obstacle, ...]
    adjacency: tuple[tuple[str, tuple[str, ...]], ...]
    _index: dict[str, int] = field(init=False, repr=False, compare=False)
    _graph: dict[str, tuple[str, ...]] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        index = {r.name: i for i, r in enumerate(self.regions)}
        graph = dict(self.adjacency)
        unique([r.name for r in self.regions], "regions")
        unique([name for name, _ in self.adjacency], "adjacency")
        if set(graph) != set(index):
            odd = sorted(set(graph) ^ set(index))[0]
            raise DataError(f"`adjacency` {'lists' if odd in graph else 'does not list'} `{odd}`, "
                            f"{'which is not a region' if odd in graph else 'a region'}")
        for i, (name, others) in enumerate(self.adjacency):
            for other in others:
                if other == name:
                    raise DataError(f"`adjacency[{i}]`: `{name}` lists itself as a neighbour")
                if other not in graph:
                    raise DataError(f"`adjacency[{i}]`: `{name}` lists `{other}`, which is not a region")
                if name not in graph[other]:
                    raise DataError(f"`adjacency[{i}]`: `{name}` lists `{other}` but not the other way round")
        object.__setattr__(self, "_index", index)
        object.__setattr__(self, "_graph", graph)

    @property
    def region_names(self) -> tuple[str, ...]:
        return tuple(r.name for r in self.regions)

    @property
    def size(self) -> float:
        """The workspace size: the diagonal of the boundary's bounding box."""
        return geometry.diagonal(self.boundary)

    @property
    def tolerance(self) -> float:
        """The absolute length tolerance of every geometric decision on this map."""
        return RELATIVE_TOLERANCE * self.size

    def region(self, name: str) -> Region:
        try:
            return self.regions[self._index[name]]
        except KeyError:
            raise KeyError(f"no region `{name}` in map `{self.name}`") from None

    def obstacle(self, name: str) -> Obstacle:
        for o in self.obstacles:
            if o.name == name:
                return o
        raise KeyError(f"no obstacle `{name}` in map `{self.name}`")

    def neighbours(self, name: str) -> tuple[str, ...]:
        """The regions adjacent to `name`, in declaration order (not `name` itself)."""
        try:
            return self._graph[name]
        except KeyError:
            raise KeyError(f"no region `{name}` in map `{self.name}`") from None

    def locate(self, point: Any) -> str | None:
        """The first region (declaration order) whose closed shape holds `point` up to the tolerance;
        a point on a shared boundary belongs to the region declared first. None if in no region."""
        return self.index.locate(point)

    @cached_property
    def index(self) -> RegionIndex:
        """The regions as arrays, for checks made at every step (`RegionIndex`)."""
        return RegionIndex(self)

    # ---------------------------------------------------------------------------- JSON

    def to_json(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "version": VERSION,
            "name": self.name,
            "dimension": self.dimension,
            "boundary": geometry.to_json(self.boundary),
            "regions": [{"name": r.name, "shape": geometry.to_json(r.shape)} for r in self.regions],
            "obstacles": [{"name": o.name, "shape": geometry.to_json(o.shape)} for o in self.obstacles],
            "adjacency": [[name, list(others)] for name, others in self.adjacency],
        }

    @classmethod
    def from_json(cls, data: Any) -> Workspace:
        """The workspace of a document, every field checked (`integrity.DataError` names the first
        that is wrong: finite coordinates of the map's dimension, shapes that are shapes, names,
        a symmetric adjacency over the regions)."""
        if not isinstance(data, dict) or data.get("format") != FORMAT or data.get("version") != VERSION:
            raise DataError(f"not an {FORMAT} version {VERSION} document")
        obj(data, "", ("format", "version", "name", "dimension", "boundary", "regions", "obstacles", "adjacency"))
        dim = choice(data["dimension"], "dimension", (2, 3))

        def named(kind: str, i: int, item: Any) -> tuple[str, Shape]:
            where = f"{kind}[{i}]"
            obj(item, where, ("name", "shape"))
            return string(item["name"], at(where, "name"), MAX_NAME), _shape(item["shape"], at(where, "shape"), dim)

        regions = tuple(Region(*named("regions", i, r)) for i, r in enumerate(array(data["regions"], "regions")))
        if not regions:
            raise DataError("`regions` is empty: the map has no region")
        obstacles = tuple(Obstacle(*named("obstacles", i, o))
                          for i, o in enumerate(array(data["obstacles"], "obstacles")))
        adjacency = []
        for i, entry in enumerate(array(data["adjacency"], "adjacency")):
            where = f"adjacency[{i}]"
            name, others = array(entry, where, 2)
            others = array(others, at(where, 1))
            adjacency.append((string(name, at(where, 0), MAX_NAME),
                              tuple(string(o, at(at(where, 1), j), MAX_NAME) for j, o in enumerate(others))))
        return cls(name=string(data["name"], "name", MAX_NAME), dimension=dim,
                   boundary=_shape(data["boundary"], "boundary", dim), regions=regions, obstacles=obstacles,
                   adjacency=tuple(adjacency))

    def dumps(self) -> str:
        """Deterministic JSON text (sorted keys, one trailing newline)."""
        return json.dumps(self.to_json(), sort_keys=True, separators=(",", ":")) + "\n"

    @classmethod
    def loads(cls, text: str | bytes) -> Workspace:
        return cls.from_json(parse_json(text.encode() if isinstance(text, str) else text))


class RegionIndex:
    """A map's regions prepared for the executor's and the simulator's checks at every step: the
    corners of the box regions stacked into arrays, so that a point is tested against all boxes at
    once; other shapes go through `geometry` one by one. Every answer is, bit for bit, what
    `geometry.contains_points` and `geometry.boundary_distances` give region by region."""

    def __init__(self, ws: Workspace):
        self.names = ws.region_names
        self.shapes = tuple(r.shape for r in ws.regions)
        self.tolerance = ws.tolerance
        self.is_box = [isinstance(s, geometry.Box) for s in self.shapes]
        self.boxes = np.flatnonzero(self.is_box)
        self.slot = np.cumsum(self.is_box) - 1            # a box region's row in `lo` and `hi`
        n = ws.dimension
        self.lo = np.array([self.shapes[k].lo for k in self.boxes], dtype=float).reshape(-1, n)
        self.hi = np.array([self.shapes[k].hi for k in self.boxes], dtype=float).reshape(-1, n)
        self._grown = {self.tolerance: (self.lo - self.tolerance, self.hi + self.tolerance)}

    def in_boxes(self, P: np.ndarray, tol: float) -> np.ndarray:
        """(boxes, m): whether each point lies in each box region, within `tol`."""
        if tol not in self._grown:
            self._grown[tol] = (self.lo - tol, self.hi + tol)
        lo, hi = self._grown[tol]
        return np.all((P[None] >= lo[:, None]) & (P[None] <= hi[:, None]), axis=2)

    def contains(self, points: Any, tol: float) -> np.ndarray:
        """(regions, m): `geometry.contains_points` of every region for the rows of `points`."""
        P = np.asarray(points, dtype=float).reshape(-1, self.lo.shape[1])
        out = np.empty((len(self.shapes), len(P)), dtype=bool)
        out[self.boxes] = self.in_boxes(P, tol)
        for k in range(len(self.shapes)):
            if not self.is_box[k]:
                out[k] = geometry.contains_points(self.shapes[k], P, tol)
        return out

    def locate(self, point: Any) -> str | None:
        """`Workspace.locate`: the first region holding the point within the map's tolerance."""
        P = np.asarray(point, dtype=float)[None, :]
        inside = self.in_boxes(P, self.tolerance)[:, 0]
        for k in range(len(self.shapes)):
            if inside[self.slot[k]] if self.is_box[k] else geometry.contains_points(self.shapes[k], P, self.tolerance)[0]:
                return self.names[k]
        return None

    def distances(self, point: Any) -> np.ndarray:
        """The signed distance of a point to every region's boundary (`geometry.boundary_distances`)."""
        p = np.asarray(point, dtype=float).reshape(-1)
        out = np.empty(len(self.shapes))
        lo, hi = self.lo, self.hi
        inside = np.minimum(p - lo, hi - p).min(axis=1)
        outside = np.linalg.norm(np.maximum(np.maximum(lo - p, p - hi), 0.0), axis=1)
        out[self.boxes] = np.where(inside >= 0, inside, -outside)
        for k, shape in enumerate(self.shapes):
            if not self.is_box[k]:
                out[k] = geometry.boundary_distances(shape, p)[0]
        return out


def _point(value: Any, where: str, dim: int) -> list[float]:
    return [number(x, at(where, k)) for k, x in enumerate(array(value, where, dim))]


def _shape(doc: Any, where: str, dim: int) -> Shape:
    """A shape of the map's dimension, from its JSON form (`geometry.to_json`), checked."""
    kind = choice(obj(doc, where).get("type"), at(where, "type"), _SHAPES)
    obj(doc, where, ("type", *_SHAPES[kind]))
    if dim not in _DIMENSIONS[kind]:
        raise DataError(f"`{where}` is a {kind} in a {dim}D map")
    if kind == "box":
        lo, hi = _point(doc["lo"], at(where, "lo"), dim), _point(doc["hi"], at(where, "hi"), dim)
        for k, (a, b) in enumerate(zip(lo, hi)):
            if a > b:
                raise DataError(f"`{at(at(where, 'lo'), k)}` = {a:g} exceeds `{at(at(where, 'hi'), k)}` = {b:g}")
        return geometry.Box(tuple(lo), tuple(hi))
    key = _SHAPES[kind][0]
    points = [_point(p, at(at(where, key), i), dim) for i, p in enumerate(array(doc[key], at(where, key)))]
    if len(points) < _FEWEST[kind]:
        raise DataError(f"`{at(where, key)}` has {len(points)} points, fewer than a {kind} has")
    if kind == "polygon":
        return geometry.Polygon(tuple(map(tuple, points)))
    if kind == "polyhedron":
        shape = geometry.ConvexPolyhedron(tuple(map(tuple, points)))
        if shape._problem is not None:
            raise DataError(f"`{where}` is not a polyhedron: it {shape._problem.reason}")
        return shape
    faces = array(doc["faces"], at(where, "faces"), max_length=MAX_ITEMS)
    triples = [tuple(integer(v, at(at(at(where, "faces"), i), k), 0, len(points),
                             f"is not a vertex (the mesh has {len(points)})")
                     for k, v in enumerate(array(f, at(at(where, "faces"), i), 3)))
               for i, f in enumerate(faces)]
    return geometry.Mesh(tuple(map(tuple, points)), tuple(triples))
