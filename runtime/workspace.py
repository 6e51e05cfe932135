"""A checked map: named regions and static obstacles, the boundary, and the region adjacency graph.

Built by `rmc.compiler.maps.build_workspace` from a `.rmap` file, carried as JSON by a generated
controller package, and read by the executor and local planner (DESIGN.md §9).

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
from typing import Any

from . import geometry
from .geometry import Shape

FORMAT = "rmc-workspace"
VERSION = 1
RELATIVE_TOLERANCE = 1e-6   # RML.md: adjacency "up to a tolerance of 1e-6 of the workspace size"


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
        assert len(index) == len(self.regions), "duplicate region names"
        assert set(graph) == set(index), (sorted(graph), sorted(index))
        for name, others in graph.items():
            assert name not in others, f"{name} lists itself as a neighbour"
            assert all(name in graph[o] for o in others), f"adjacency of {name} is not symmetric"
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
        for r in self.regions:
            if geometry.contains_point(r.shape, point, self.tolerance):
                return r.name
        return None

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
    def from_json(cls, data: dict[str, Any]) -> Workspace:
        if data.get("format") != FORMAT or data.get("version") != VERSION:
            raise ValueError(f"not an {FORMAT} version {VERSION} document")
        return cls(
            name=data["name"],
            dimension=int(data["dimension"]),
            boundary=geometry.from_json(data["boundary"]),
            regions=tuple(Region(r["name"], geometry.from_json(r["shape"])) for r in data["regions"]),
            obstacles=tuple(Obstacle(o["name"], geometry.from_json(o["shape"])) for o in data["obstacles"]),
            adjacency=tuple((name, tuple(others)) for name, others in data["adjacency"]),
        )

    def dumps(self) -> str:
        """Deterministic JSON text (sorted keys, one trailing newline)."""
        return json.dumps(self.to_json(), sort_keys=True, separators=(",", ":")) + "\n"

    @classmethod
    def loads(cls, text: str) -> Workspace:
        return cls.from_json(json.loads(text))
