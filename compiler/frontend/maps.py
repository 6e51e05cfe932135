"""Map files to workspaces: check a parsed `.rmap` file and build its `Workspace` (docs/language.md, "Maps").

Diagnostics, in the order they are looked for:

| code  | severity | what                                                                         |
|-------|----------|------------------------------------------------------------------------------|
| E0309 | error    | a second `map`, `dimension` or `boundary` line                               |
| W0310 | warning  | no `map NAME` line: the map is named after the file (stem, made a valid name) |
| E0308 | error    | a dimension other than 2 or 3                                                |
| E0305 | error    | a name declared twice (regions and obstacles share one namespace)           |
| E0306 | error    | a point with the wrong number of coordinates; a 2D-only shape (`polygon`) in a 3D map or a 3D-only shape (`polyhedron`, `mesh`) in a 2D map |
| E0307 | error    | a mesh file that is missing or unreadable (path relative to the map file)    |
| E0303 | error    | an empty or degenerate shape: zero area or volume, fewer than 3 polygon points, a self-intersecting polygon, a mesh that is not closed |
| E0311 | error    | a map without regions                                                        |
| E0302 | error    | a region not inside the boundary                                             |
| E0301 | error    | two regions whose interiors overlap                                          |
| E0304 | error    | `connect`/`disconnect` of a name that is not a region                        |
| E0314 | error    | `connect`/`disconnect` of a region with itself                               |
| W0315 | warning  | `disconnect` of regions that are not adjacent (the line has no effect)       |
| W0312 | warning  | the adjacency graph has more than one component                              |
| W0313 | warning  | an obstacle outside the boundary or outside every region                     |
| E0006 | error    | a bound of `parser.limits` exceeded: regions, obstacles, points, the map's size |

Tolerance: all geometry uses `tol = 1e-6 * size`, `size` the diagonal of the boundary's bounding box
(the declared boundary, else the bounding box of the regions). Two regions are adjacent when their
boundaries share more than `tol` of length (2D) or `tol * size` of area (3D); they overlap when their
interiors share more than `tol * size` of area (2D) or `tol * size**2` of volume (3D): a sliver
thinner than `tol` counts for nothing. Adjacency is then (geometric − `disconnect`) ∪ `connect`, so a
pair both connected and disconnected is connected.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Iterable

import numpy as np

from . import ast
from ..diagnostics import (Diagnostic, DiagnosticError, Label, Reporter, Source, Span,
                           known_names_help)
from .sources import MAX_MESH_BYTES, Folders, read_bytes
from ...runtime import geometry as geo
from ...runtime.workspace import RELATIVE_TOLERANCE, Obstacle, Region, Workspace
from .parser.limits import (LIMIT_CODE, MAX_OBSTACLES, MAX_POINT_PAIRS, MAX_POINTS, MAX_REGIONS,
                            MIN_MAP_SIZE)

_SHAPE_NOUN = {ast.BoxShape: "box", ast.PolygonShape: "polygon", ast.PolyhedronShape: "polyhedron",
               ast.MeshShape: "mesh"}


def load_workspace(path: Path, reporter: Reporter, *, referenced_from: Span | None = None,
                   allow: Folders = Folders()) -> Workspace | None:
    """Read, parse and build the map file at `path` (None, with diagnostics, when that fails).

    A missing or unreadable file is E0501, labelled at `referenced_from` (the `use map "..."` string of
    a mission) when given. Meshes must lie in the map's folder (or below it) or in a folder of `allow`.
    """
    from .parser import parse_map
    from .sources import read_source

    path = Path(path)
    try:
        source = read_source(path, what="map file", code="E0501", referenced_from=referenced_from)
        tree = parse_map(source)
    except DiagnosticError as exc:
        for d in exc.diagnostics:
            reporter.report(d)
        return None
    return build_workspace(tree, source, base_dir=path.parent, reporter=reporter, allow=allow)


def build_workspace(tree: ast.MapFile, source: Source, *, base_dir: Path, reporter: Reporter,
                    allow: Folders = Folders()) -> Workspace | None:
    """Check a parsed map and build its workspace; None only when errors were reported."""
    return _Builder(tree, source, Path(base_dir), reporter, allow).build()


def _labels(*pairs: tuple[Span | None, str]) -> tuple[Label, ...]:
    return tuple(Label(span, message) for span, message in pairs if span is not None)


def _declared_points(decl: ast.RegionDecl | ast.ObstacleDecl) -> int:
    """The points of a declared shape, before it is built (a mesh counts once it is loaded)."""
    shape = decl.shape
    if isinstance(shape, (ast.PolygonShape, ast.PolyhedronShape)):
        return len(shape.points)
    if isinstance(shape, ast.BoxShape):
        return 2 ** len(shape.lo.coords)
    return 0


def _stem_name(path: str) -> str:
    name = re.sub(r"[^A-Za-z0-9_]", "_", Path(path).stem) or "map"
    return "_" + name if name[0].isdigit() else name


def _quantity(value: float, dim: int, exact: bool = True) -> str:
    unit = "m²" if dim == 2 else "m³"
    return f"{'' if exact else 'about '}{value:.6g} {unit}"


class _Builder:
    def __init__(self, tree: ast.MapFile, source: Source, base_dir: Path, reporter: Reporter,
                 allow: Folders = Folders()):
        self.tree = tree
        self.allow = allow
        self.source = source
        self.base_dir = base_dir
        self.reporter = reporter
        self.errors_before = sum(d.is_error for d in reporter.diagnostics)
        self.name = ""
        self.dim: int | None = 2
        self.dim_declared = False
        self.tol = 0.0
        self.size = 0.0
        self.meshes: dict[Path, geo.Mesh | str] = {}

    # ---------------------------------------------------------------- reporting

    def error(self, code: str, message: str, *labels: tuple[Span | None, str], help: str | None = None,
              notes: Iterable[str] = ()) -> None:
        self.reporter.report(Diagnostic("error", code, message, _labels(*labels), help, tuple(notes)))

    def warning(self, code: str, message: str, *labels: tuple[Span | None, str], help: str | None = None,
                notes: Iterable[str] = ()) -> None:
        self.reporter.report(Diagnostic("warning", code, message, _labels(*labels), help, tuple(notes)))

    @property
    def failed(self) -> bool:
        return sum(d.is_error for d in self.reporter.diagnostics) > self.errors_before

    @property
    def unit(self) -> str:
        return "area" if self.dim == 2 else "volume"

    # ---------------------------------------------------------------- the checks

    def build(self) -> Workspace | None:
        items = self.tree.items
        self.header(items)
        boundary_decl = self.dimension_and_boundary(items)
        regions, obstacles = self.declarations(items)
        if not regions:
            self.no_regions(items)
        if self.dim is None or not self.within_work_limit(regions + obstacles, [], _declared_points):
            # no geometry to check (E0308, or too much of it), only names
            self.links(items, {name for name, *_ in regions}, {name for name, *_ in obstacles}, None)
            return None

        boundary = self.shape(boundary_decl.shape, "the boundary") if boundary_decl else None
        built = [(name, decl, self.shape(decl.shape, f"region `{name}`")) for name, decl in regions]
        built_obs = [(name, decl, self.shape(decl.shape, f"obstacle `{name}`")) for name, decl in obstacles]
        self.set_tolerance(boundary, [s for *_, s in built if s is not None])
        if 0 < self.size < MIN_MAP_SIZE:
            span = boundary_decl.shape.span if boundary is not None else built[0][1].name.span
            self.error(LIMIT_CODE, f"map `{self.name}` is too small: it spans {self.size:.3g} m",
                       (span, f"maps span at least {MIN_MAP_SIZE * 1000:g} mm"),
                       help="coordinates are metres: scale the map up")
            return None
        if boundary is not None and not self.proper(boundary, boundary_decl.shape, "the boundary"):
            boundary = None
        valid = [(n, d, s) for n, d, s in built if s is not None and self.proper(s, d.shape, f"region `{n}`")]
        valid_obs = [(n, d, s) for n, d, s in built_obs
                     if s is not None and self.proper(s, d.shape, f"obstacle `{n}`")]
        all_valid = len(valid) == len(regions) and bool(regions)

        if boundary is not None:
            for name, decl, shape in valid:
                self.inside_boundary(name, decl, shape, boundary, boundary_decl)
        # Pairs whose bounding boxes are apart share nothing: only the others are checked.
        near_all = _near_pairs([s for *_, s in valid + valid_obs], self.tol)
        near = [(i, j) for i, j in near_all if j < len(valid)]
        near_obs = [(i, j - len(valid)) for i, j in near_all if i < len(valid) <= j]
        if not self.within_work_limit(valid + valid_obs, near + [(i, j + len(valid)) for i, j in near_obs],
                                      lambda shape: len(geo.vertices(shape))):
            return None
        self.overlaps(valid, near)
        geometric = self.geometric_adjacency(valid, near)
        links = self.links(items, {n for n, *_ in regions}, {n for n, *_ in obstacles},
                           geometric if all_valid else None)
        if self.failed or not regions:
            return None

        region_names = [n for n, *_ in regions]
        connected, disconnected = links
        edges = (geometric - disconnected) | connected
        order = {r: i for i, r in enumerate(region_names)}
        neighbours: dict[str, list[str]] = {r: [] for r in region_names}
        for a, b in map(tuple, edges):
            neighbours[a].append(b)
            neighbours[b].append(a)
        adjacency = tuple((r, tuple(sorted(neighbours[r], key=order.__getitem__))) for r in region_names)
        self.connectivity(regions, adjacency)
        if boundary is None:
            boundary = self.default_boundary([s for *_, s in valid])
        self.obstacles_placed(valid_obs, boundary, boundary_decl is not None, [s for *_, s in valid], near_obs)
        return Workspace(self.name, self.dim, boundary,
                         tuple(Region(n, s) for n, _, s in valid),
                         tuple(Obstacle(n, s) for n, _, s in valid_obs), adjacency)

    def header(self, items: tuple[ast.MapItem, ...]) -> None:
        headers = [i for i in items if isinstance(i, ast.MapHeader)]
        for extra in headers[1:]:
            self.error("E0309", "the map is named twice",
                       (extra.span, "second `map` line"), (headers[0].span, "first named here"),
                       help="keep one `map NAME` line")
        if headers:
            self.name = headers[0].name.text
            return
        self.name = _stem_name(self.source.path)
        first = items[0].span if items and items[0].span is not None else self.source.span(0, 0)
        self.warning("W0310", "the map has no `map NAME` line", (first, "expected `map NAME` before this"),
                     notes=(f"the map is named `{self.name}`, after its file",),
                     help=f"start the file with `map {self.name}`")

    def dimension_and_boundary(self, items: tuple[ast.MapItem, ...]) -> ast.BoundaryDecl | None:
        dims = [i for i in items if isinstance(i, ast.DimensionDecl)]
        for extra in dims[1:]:
            self.error("E0309", "the dimension is declared twice",
                       (extra.span, "second `dimension` line"), (dims[0].span, "first declared here"),
                       help="keep one `dimension` line")
        if dims:
            self.dim_declared = True
            value = dims[0].value
            if value in (2, 3):
                self.dim = value
            else:
                self.dim = None
                self.error("E0308", f"invalid dimension `{value}`", (dims[0].span, "maps are 2D or 3D"),
                           help="write `dimension 2` (the default) or `dimension 3`")
        bounds = [i for i in items if isinstance(i, ast.BoundaryDecl)]
        for extra in bounds[1:]:
            self.error("E0309", "the boundary is declared twice",
                       (extra.span, "second `boundary` line"), (bounds[0].span, "first declared here"),
                       help="keep one `boundary` line (without one, the boundary is the regions' "
                            "bounding box)")
        return bounds[0] if bounds else None

    def declarations(self, items):
        seen: dict[str, tuple[str, ast.Name]] = {}
        regions: list[tuple[str, ast.RegionDecl]] = []
        obstacles: list[tuple[str, ast.ObstacleDecl]] = []
        too_many: set[str] = set()
        for item in items:
            if not isinstance(item, (ast.RegionDecl, ast.ObstacleDecl)):
                continue
            kind = "region" if isinstance(item, ast.RegionDecl) else "obstacle"
            kept, limit = (regions, MAX_REGIONS) if kind == "region" else (obstacles, MAX_OBSTACLES)
            if len(kept) >= limit:
                if kind not in too_many:
                    too_many.add(kind)
                    self.error(LIMIT_CODE, f"too many {kind}s: a map has at most {limit:,}",
                               (item.name.span, f"{kind} number {limit + 1:,}"),
                               help=f"merge {kind}s, or split the workspace into several maps")
                continue
            name = item.name.text
            if name in seen:
                first_kind, first = seen[name]
                self.error("E0305", f"the name `{name}` is declared twice",
                           (item.name.span, f"{kind} `{name}` declared again here"),
                           (first.span, f"first declared here, as {'an' if first_kind == 'obstacle' else 'a'} "
                                        f"{first_kind}"),
                           help="regions and obstacles share one namespace: rename one of them")
                continue
            seen[name] = (kind, item.name)
            (regions if kind == "region" else obstacles).append((name, item))
        return regions, obstacles

    def within_work_limit(self, named, near: list[tuple[int, int]], points_of) -> bool:
        """False (reported) when checking the shapes of `named` ((name, declaration, shape) or (name,
        declaration) entries) would compare more than `MAX_POINT_PAIRS` pairs of points: the checks
        of one shape are quadratic in its points (`points_of` an entry's shape or declaration), those
        of two shapes whose bounding boxes meet (`near`) take the product of their points."""
        points = [points_of(entry[-1]) for entry in named]
        work = [n * n for n in points]
        for i, j in near:
            work[i] += points[i] * points[j]
        if sum(work) <= MAX_POINT_PAIRS:
            return True
        worst = int(np.argmax(work))
        name, decl = named[worst][:2]
        self.error(LIMIT_CODE, f"map `{self.name}` is too detailed to check",
                   (decl.name.span, f"`{name}` has {points[worst]:,} points"),
                   notes=(f"its shapes have {sum(points):,} points; checking them would compare "
                          f"{sum(work):,} pairs of points, more than {MAX_POINT_PAIRS:,}",),
                   help="simplify the outlines: a polygon or polyhedron needs a point only where its "
                        "boundary turns")
        return False

    def no_regions(self, items) -> None:
        headers = [i for i in items if isinstance(i, ast.MapHeader)]
        span = headers[0].name.span if headers else (items[0].span if items else self.source.span(0, 0))
        example = "(0, 0) (4, 3)" if self.dim != 3 else "(0, 0, 0) (4, 3, 2.5)"
        self.error("E0311", f"map `{self.name}` has no regions", (span, "declares no region"),
                   help=f"declare at least one region, e.g. `region room box {example}`")

    # ---------------------------------------------------------------- shapes

    def points_ok(self, points: tuple[ast.Point, ...], what: str) -> bool:
        for p in points:
            if len(p.coords) != self.dim:
                want = "(x, y)" if self.dim == 2 else "(x, y, z)"
                if not self.dim_declared and len(p.coords) == 3:
                    help = "add `dimension 3` at the top of the map for a 3D map"
                else:
                    help = f"write every point of this {self.dim}D map as {want}"
                self.error("E0306", f"a {len(p.coords)}D point in a {self.dim}D map",
                           (p.span, f"expected {self.dim} coordinates {want}"),
                           notes=(f"in the shape of {what}",), help=help)
                return False
        return True

    def shape(self, node: ast.Shape, what: str) -> geo.Shape | None:
        """The geometry of a shape node; None (reported) when its points or kind do not fit."""
        noun = _SHAPE_NOUN[type(node)]
        if isinstance(node, ast.PolygonShape) and self.dim == 3:
            self.error("E0306", f"`polygon` is a 2D shape, but map `{self.name}` is 3D",
                       (node.span, "a polygon in a 3D map"),
                       help="use `polyhedron` with 3D points (their convex hull), `box` or `mesh`")
            return None
        if isinstance(node, (ast.PolyhedronShape, ast.MeshShape)) and self.dim == 2:
            self.error("E0306", f"`{noun}` is a 3D shape, but map `{self.name}` is 2D",
                       (node.span, f"a {noun} in a 2D map"),
                       help=("use `polygon` or `box` in a 2D map, or declare `dimension 3`"))
            return None
        if isinstance(node, (ast.PolygonShape, ast.PolyhedronShape)) and len(node.points) > MAX_POINTS:
            self.error(LIMIT_CODE, f"{what} has {len(node.points):,} points",
                       (node.span, f"a {noun} has at most {MAX_POINTS:,} points"),
                       help="simplify the outline, or split it into several regions")
            return None
        if isinstance(node, ast.BoxShape):
            if not self.points_ok((node.lo, node.hi), what):
                return None
            return geo.Box.from_corners(node.lo.coords, node.hi.coords)
        if isinstance(node, ast.PolygonShape):
            return geo.Polygon(tuple(p.coords for p in node.points)) if self.points_ok(node.points, what) else None
        if isinstance(node, ast.PolyhedronShape):
            if not self.points_ok(node.points, what):
                return None
            return geo.ConvexPolyhedron(tuple(p.coords for p in node.points))
        return self.mesh(node)

    def string_span(self, node: ast.MeshShape) -> Span | None:
        span = node.span
        if span is None:
            return None
        at = span.text.find('"')
        end = span.text.rfind('"')
        return span.source.span(span.start + at, span.start + end + 1) if 0 <= at < end else span

    def mesh(self, node: ast.MeshShape) -> geo.Mesh | None:
        label = self.string_span(node)
        try:
            path = self.allow.resolve(self.base_dir, node.path, what="mesh file", code="E0505", span=label)
        except DiagnosticError as exc:
            for d in exc.diagnostics:
                self.reporter.report(d)
            return None
        if path not in self.meshes:
            if not os.path.exists(path):      # also for a name the file system cannot hold
                self.meshes[path] = "missing"
            elif os.path.isdir(path):
                self.meshes[path] = "a directory"
            else:
                try:
                    data = read_bytes(path, what="mesh file", code="E0307", limit=MAX_MESH_BYTES, referenced_from=label)
                    self.meshes[path] = geo.load_mesh(path, data)
                except DiagnosticError as exc:
                    self.meshes[path] = exc.diagnostics[0]
                except geo.MeshError as exc:
                    self.meshes[path] = str(exc)
        loaded = self.meshes[path]
        if isinstance(loaded, geo.Mesh):
            return loaded
        if isinstance(loaded, Diagnostic):
            self.reporter.report(loaded)
            return None
        shown = os.path.normpath(path)
        help = "mesh paths are relative to the folder of the map file"
        if loaded == "missing":
            self.error("E0307", f"mesh file `{node.path}` not found", (label, "no such file"),
                       notes=(f"looked for `{shown}`",), help=help)
        elif loaded == "a directory":
            self.error("E0307", f"mesh file `{node.path}` is a directory", (label, "not a file"),
                       notes=(f"looked at `{shown}`",), help=help)
        else:
            self.error("E0307", f"cannot read mesh file `{node.path}`", (label, "not a triangle mesh"),
                       notes=(f"reading `{shown}`: {loaded}",),
                       help="give an STL, OBJ or PLY file with a closed triangle surface")
        return None

    def set_tolerance(self, boundary: geo.Shape | None, shapes: list[geo.Shape]) -> None:
        box = geo.bounding_box(boundary) if boundary is not None else self.default_boundary(shapes)
        self.size = geo.diagonal(box) if box is not None else 0.0
        self.tol = RELATIVE_TOLERANCE * self.size

    def default_boundary(self, shapes: list[geo.Shape]) -> geo.Box | None:
        if not shapes:
            return None
        boxes = [geo.bounding_box(s) for s in shapes]
        lo = tuple(min(b.lo[k] for b in boxes) for k in range(self.dim))
        hi = tuple(max(b.hi[k] for b in boxes) for k in range(self.dim))
        return geo.Box(lo, hi)

    def proper(self, shape: geo.Shape, node: ast.Shape, what: str) -> bool:
        problem = geo.degeneracy(shape, self.tol)
        if problem is None:
            return True
        noun = _SHAPE_NOUN[type(node)]
        message = {"self_intersecting": f"{what} is not a simple polygon",
                   "open_mesh": f"{what} is not a closed mesh"}.get(problem.kind, f"{what} is empty")
        if problem.kind == "self_intersecting":
            help = "list the points in order around the boundary (either direction)"
        elif problem.kind == "open_mesh":
            help = ("close the mesh: every edge must border exactly two triangles that face the same "
                    "way (mesh editors can repair this)")
        else:
            help = {"box": "opposite corners must differ in every coordinate",
                    "polygon": "a polygon needs 3 or more points, not all on one line",
                    "polyhedron": "a polyhedron needs 4 or more points, not all in one plane",
                    "mesh": "the mesh must enclose a volume"}[noun]
        self.error("E0303", message, (node.span, f"this {noun} {problem.reason}"), help=help)
        return False

    # ---------------------------------------------------------------- relations

    def inside_boundary(self, name: str, decl: ast.RegionDecl, shape: geo.Shape, boundary: geo.Shape,
                        boundary_decl: ast.BoundaryDecl) -> None:
        if geo.contains_shape(shape, boundary, self.tol):
            return
        outside = geo.outside_measure(shape, boundary, self.tol)
        exact = geo.overlap_is_exact(shape, boundary)
        if geo.negligible(geo.measure(shape) - outside, self.dim, self.tol, self.size):
            note = "the region lies entirely outside the boundary"
        elif not geo.negligible(outside, self.dim, self.tol, self.size):
            note = f"{_quantity(outside, self.dim, exact)} of it lie outside the boundary"
        else:
            inside = geo.contains_points(boundary, geo.vertices(shape), self.tol)
            corner = geo.vertices(shape)[int(inside.argmin())]
            note = f"its point {geo.format_point(corner)} lies outside the boundary"
        self.error("E0302", f"region `{name}` is not inside the boundary",
                   (decl.name.span, "extends outside the boundary"),
                   (boundary_decl.shape.span, "the boundary"),
                   notes=(note,), help="enlarge the boundary, or move the region inside it")

    def overlaps(self, valid, near: list[tuple[int, int]]) -> None:
        for i, j in near:
            (a, decl_a, sa), (b, decl_b, sb) = valid[i], valid[j]
            amount = geo.interior_overlap(sa, sb, self.tol)
            if geo.negligible(amount, self.dim, self.tol, self.size):
                continue
            self.error("E0301", f"regions `{a}` and `{b}` overlap",
                       (decl_b.name.span, f"overlaps `{a}`"), (decl_a.name.span, f"`{a}` declared here"),
                       notes=(f"they share {_quantity(amount, self.dim, geo.overlap_is_exact(sa, sb))}",),
                       help="regions must not overlap: shrink one of them, or make the shared part "
                            "a region of its own")

    def geometric_adjacency(self, valid, near: list[tuple[int, int]]) -> set[frozenset[str]]:
        edges = set()
        for i, j in near:
            (a, _, sa), (b, _, sb) = valid[i], valid[j]
            shared = geo.shared_boundary(sa, sb, self.tol)
            if not geo.negligible(shared, self.dim - 1, self.tol, self.size):
                edges.add(frozenset((a, b)))
        return edges

    def links(self, items, regions: set[str], obstacles: set[str],
              geometric: set[frozenset[str]] | None) -> tuple[set[frozenset[str]], set[frozenset[str]]]:
        connected: set[frozenset[str]] = set()
        disconnected: set[frozenset[str]] = set()
        for link in items:
            if not isinstance(link, ast.LinkDecl):
                continue
            verb = "connect" if link.connect else "disconnect"
            ok = True
            for end in (link.a, link.b):
                if end.text in regions:
                    continue
                ok = False
                if end.text in obstacles:
                    self.error("E0304", f"`{end.text}` is an obstacle, not a region",
                               (end.span, "an obstacle"), help=f"only regions can be named in `{verb}`")
                else:
                    self.error("E0304", f"unknown region `{end.text}`",
                               (end.span, f"not a region of map `{self.name}`"),
                               help=known_names_help("region", end.text, regions))
            if not ok:
                continue
            if link.a.text == link.b.text:
                prep = "to" if link.connect else "from"
                self.error("E0314", f"cannot {verb} region `{link.a.text}` {prep} itself",
                           (link.b.span, "the same region again"),
                           help="name two different regions (a region is always reachable from itself)")
                continue
            pair = frozenset((link.a.text, link.b.text))
            if link.connect:
                connected.add(pair)
                continue
            disconnected.add(pair)
            if geometric is not None and pair not in geometric:
                what = "length" if self.dim == 2 else "area"
                self.warning("W0315", f"`{link.a.text}` and `{link.b.text}` are not adjacent",
                             (link.span, "this `disconnect` has no effect"),
                             notes=(f"their boundaries share no piece of positive {what}",),
                             help="remove this line")
        return connected, disconnected

    def connectivity(self, regions, adjacency) -> None:
        graph = dict(adjacency)
        component: dict[str, int] = {}
        groups: list[list[str]] = []
        for name, _ in regions:
            if name in component:
                continue
            component[name] = len(groups)
            group, todo = [name], [name]
            while todo:
                for other in graph[todo.pop()]:
                    if other not in component:
                        component[other] = len(groups)
                        group.append(other)
                        todo.append(other)
            groups.append(group)
        if len(groups) < 2:
            return
        decls = dict(regions)
        order = {name: i for i, (name, _) in enumerate(regions)}
        first = groups[0][0]
        labels = []
        for group in groups[1:]:
            more = len(group) - 1
            text = f"cannot be reached from `{first}`"
            if more:
                text = f"this and {more} more region{'s' * (more != 1)} {text}"
            labels.append((decls[group[0]].name.span, text))
        listing = "; ".join("{" + ", ".join(sorted(g, key=order.__getitem__)) + "}" for g in groups)
        what = "length" if self.dim == 2 else "area"
        self.warning("W0312", f"map `{self.name}` is disconnected: its regions form {len(groups)} "
                              "separate groups", *labels,
                     notes=(f"groups: {listing}",),
                     help=f"add `connect A B` where a door joins two groups, or check the coordinates: "
                          f"regions are adjacent when their boundaries share a piece of positive {what}")

    def obstacles_placed(self, valid_obs, boundary: geo.Shape, declared: bool,
                         regions: list[geo.Shape], pairs: list[tuple[int, int]]) -> None:
        """W0313; `pairs` are the (region, obstacle) pairs whose bounding boxes meet."""
        near: list[list[int]] = [[] for _ in valid_obs]
        for r, k in pairs:
            near[k].append(r)
        for k, (name, decl, shape) in enumerate(valid_obs):
            if declared and geo.negligible(geo.interior_overlap(shape, boundary, self.tol), self.dim,
                                           self.tol, self.size):
                where = "the boundary"
            elif all(geo.negligible(geo.interior_overlap(shape, regions[r], self.tol), self.dim, self.tol,
                                    self.size) for r in near[k]):
                where = "every region"
            else:
                continue
            self.warning("W0313", f"obstacle `{name}` lies outside {where}",
                         (decl.name.span, f"not inside {'the boundary' if where == 'the boundary' else 'any region'}"),
                         notes=("space outside the regions is not navigable, so this obstacle blocks nothing",),
                         help="move the obstacle into a region, or remove it")


def _near_pairs(shapes: list[geo.Shape], tol: float) -> list[tuple[int, int]]:
    """The pairs (i, j), i < j, in order, of shapes whose bounding boxes are within `tol` of each
    other in every coordinate: every pair for which the pairwise measures of `geometry` can be
    nonzero (they test exactly this first, with the same comparisons, and return 0 otherwise)."""
    if len(shapes) < 2:
        return []
    boxes = [geo.bounding_box(s) for s in shapes]
    return near_box_pairs(np.array([b.lo for b in boxes], dtype=float),
                          np.array([b.hi for b in boxes], dtype=float), tol)


def near_box_pairs(lo: np.ndarray, hi: np.ndarray, tol: float) -> list[tuple[int, int]]:
    """The pairs (i, j), i < j, in order, of boxes [lo[i], hi[i]] within `tol` of each other in every
    coordinate (`hi[i] >= lo[j] - tol` and `hi[j] >= lo[i] - tol` in each).

    Sort and sweep along the coordinate in which the boxes are most spread out: a box is compared
    (all coordinates at once) only with the boxes that start at most the longest extent before it."""
    n = len(lo)
    if n < 2:
        return []
    extent = hi - lo
    span = hi.max(axis=0) - lo.min(axis=0)
    axis = int(np.argmax(span / (extent.sum(axis=0) + tol * n + 1e-300)))
    order = np.argsort(lo[:, axis], kind="stable")
    L, H = lo[order], hi[order]
    first = np.searchsorted(L[:, axis], L[:, axis] - float(extent[:, axis].max()) - tol, side="left")
    pairs: list[tuple[int, int]] = []
    for j in range(1, n):
        w = slice(int(first[j]), j)
        near = np.all((H[w] >= L[j] - tol) & (H[j] >= L[w] - tol), axis=1)
        for i in (np.flatnonzero(near) + first[j]).tolist():
            a, b = int(order[i]), int(order[j])
            pairs.append((a, b) if a < b else (b, a))
    pairs.sort()
    return pairs
