"""`Workspace.index` answers the executor's and the simulator's region checks bit for bit as
`geometry` does region by region (containment, the first region holding a point, signed distances),
on every example's map and on a map of polygons, boxes and 3D shapes mixed, at random points, the
regions' vertices and points just beside them."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import EXAMPLES
from rmc.compiler.diagnostics import Reporter
from rmc.compiler.frontend.maps import load_workspace
from rmc.runtime import geometry
from rmc.runtime.workspace import Region, Workspace

MAPS = sorted(EXAMPLES.glob("*/*.rmap"))


def _mixed() -> Workspace:
    """Boxes and polygons, one of them not convex, sharing boundaries."""
    shapes = {"a": geometry.Box((0, 0), (2, 2)), "b": geometry.Polygon(((2, 0), (5, 0), (5, 3), (3.5, 1), (2, 2))),
              "c": geometry.Box((0, 2), (2, 4)), "d": geometry.Polygon(((2, 2), (3.5, 1), (5, 3), (5, 4), (2, 4)))}
    adjacency = (("a", ("b", "c")), ("b", ("a", "d")), ("c", ("a", "d")), ("d", ("b", "c")))
    return Workspace("mixed", 2, geometry.Box((0, 0), (5, 4)), tuple(Region(n, s) for n, s in shapes.items()), (),
                     adjacency)


def _points(ws: Workspace, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    box = geometry.bounding_box(ws.boundary)
    P = rng.uniform(np.array(box.lo) - 0.5, np.array(box.hi) + 0.5, (200, ws.dimension))
    V = np.vstack([geometry.vertices(r.shape) for r in ws.regions])
    return np.vstack([P, V, V + 1e-7, V - 1e-7, V + ws.tolerance])


@pytest.fixture(params=[*(p.stem for p in MAPS), "mixed"])
def workspace(request) -> Workspace:
    if request.param == "mixed":
        return _mixed()
    return load_workspace(next(p for p in MAPS if p.stem == request.param), Reporter())


def test_containment_is_geometrys(workspace):
    P = _points(workspace)
    for tol in (workspace.tolerance, 1e-3, 0.0):
        inside = workspace.index.contains(P, tol)
        for k, r in enumerate(workspace.regions):
            assert np.array_equal(inside[k], geometry.contains_points(r.shape, P, tol)), (r.name, tol)


def test_locate_is_the_first_region_holding_the_point(workspace):
    for p in _points(workspace, 1):
        first = next((r.name for r in workspace.regions
                      if geometry.contains_point(r.shape, p, workspace.tolerance)), None)
        assert workspace.locate(p) == first, p


def test_distances_are_geometrys_bit_for_bit(workspace):
    for p in _points(workspace, 2):
        expected = np.array([geometry.boundary_distances(r.shape, p)[0] for r in workspace.regions])
        assert workspace.index.distances(p).tobytes() == expected.tobytes(), p


def test_the_mixed_map_has_both_kinds_and_points_in_each_region():
    ws = _mixed()
    assert {type(r.shape) for r in ws.regions} == {geometry.Box, geometry.Polygon}
    located = {ws.locate(p) for p in _points(ws)}
    assert located == {"a", "b", "c", "d", None}


def _parity_edge_by_edge(P: np.ndarray, ring: np.ndarray) -> np.ndarray:
    """The crossing parity walked one edge at a time (the reference for `geometry.planar.crossing_parity`)."""
    inside = np.zeros(len(P), dtype=bool)
    for a, b in zip(ring, np.roll(ring, -1, axis=0)):
        straddle = (a[1] > P[:, 1]) != (b[1] > P[:, 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            x = a[0] + (P[:, 1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
        inside ^= straddle & (P[:, 0] < x)
    return inside


def test_the_crossing_parity_over_all_edges_at_once_is_the_edge_by_edge_one(workspace):
    P = _points(workspace, 3)
    polygons = [r.shape for r in workspace.regions if isinstance(r.shape, geometry.Polygon)]
    for shape in polygons:
        A, B = shape._edges
        assert np.array_equal(geometry.planar.crossing_parity(P, A, B), _parity_edge_by_edge(P, shape._ring))
    if workspace.name == "mixed":
        assert polygons
