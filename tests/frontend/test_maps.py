"""The map builder (rmc.compiler.frontend.maps): workspaces of the test maps and every map diagnostic."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from rmc.compiler.frontend import ast, maps
from rmc.compiler.diagnostics import Reporter, Source
from rmc.compiler.frontend.maps import build_workspace, load_workspace
from rmc.compiler.frontend.sources import Folders
from rmc.runtime import geometry as geo
from rmc.runtime.workspace import Workspace

REPO = Path(__file__).resolve().parents[2]
MAPS = Path("tests/data/maps")           # relative to REPO: diagnostics show stable paths
CASES = Path("tests/golden/maps")

# case → the codes it must report, in order (the .err golden holds the full rendering)
EXPECTED = {
    "E0006_points": ["E0006"],
    "E0006_small": ["E0006"],
    "E0301_overlap": ["E0301", "E0301"],
    "E0301_mesh_overlap": ["E0301"],
    "E0302_outside": ["E0302", "E0302", "E0302"],
    "E0302_polygon_boundary": ["E0302"],
    "E0303_degenerate": ["E0303", "E0303", "E0303", "E0303"],
    "E0303_degenerate_3d": ["E0303", "E0303", "E0303"],
    "E0304_unknown": ["E0304", "E0304", "E0304"],
    "E0305_duplicate": ["E0305", "E0305"],
    "E0306_dimension_2d": ["E0306", "E0306", "E0306", "E0306"],
    "E0306_dimension_3d": ["E0306", "E0306"],
    "E0307_mesh": ["E0307", "E0307", "E0307"],
    "E0308_dimension": ["E0308", "E0304"],
    "E0309_duplicates": ["E0309", "E0309", "E0309"],
    "W0310_no_name": ["W0310"],
    "E0311_no_regions": ["E0311"],
    "W0312_disconnected": ["W0312"],
    "W0313_obstacle": ["W0313", "W0313"],
    "E0314_self_link": ["E0314", "E0314"],
    "W0315_disconnect": ["W0315"],
}


@pytest.fixture(autouse=True)
def at_repo(monkeypatch):
    monkeypatch.chdir(REPO)


# the test maps share the meshes of tests/data/meshes, outside their own folders
TEST_FILES = Folders.of([REPO / "tests"])


def load(path: Path) -> tuple[Workspace | None, Reporter]:
    reporter = Reporter()
    return load_workspace(path, reporter, allow=TEST_FILES), reporter


def rendered(reporter: Reporter) -> str:
    return "\n\n".join(d.render() for d in reporter.diagnostics) + "\n"


# ----------------------------------------------------------------------------------- the maps

def test_example1():
    ws, reporter = load(MAPS / "example1.rmap")
    assert reporter.diagnostics == []
    assert ws.name == "example1" and ws.dimension == 2
    assert dict(ws.adjacency) == {
        "G1": ("west_half",),
        "west_half": ("G1", "passage", "north"),
        "passage": ("west_half", "east_half"),
        "east_half": ("passage", "G2", "north"),
        "G2": ("east_half",),
        "north": ("west_half", "east_half"),   # G1 and G2 touch it at a corner only
    }
    assert ws.locate((5, 2)) == "passage" and ws.locate((5, 0.5)) is None   # the wall beside it
    assert ws.boundary == geo.Box((0, 0), (10, 6))


def test_house():
    ws, reporter = load(MAPS / "house.rmap")
    assert reporter.diagnostics == []
    assert ws.region_names == ("living_room", "kitchen", "hall", "bedroom", "bathroom")
    assert [o.name for o in ws.obstacles] == ["sofa", "table"]
    assert ws.neighbours("living_room") == ("kitchen", "hall")       # the bedroom wall is disconnected
    assert ws.neighbours("hall") == ("living_room", "kitchen", "bedroom", "bathroom")  # connect wins
    assert ws.neighbours("bedroom") == ("hall",)
    assert ws.neighbours("bathroom") == ("hall",)
    assert isinstance(ws.region("hall").shape, geo.Polygon)
    assert ws.locate((7, 7)) == "hall" and ws.locate((9, 7)) == "bathroom"
    assert ws.locate((6, 1)) == "living_room"     # on a shared wall: the region declared first
    assert ws.tolerance == pytest.approx(1e-6 * (12 ** 2 + 8 ** 2) ** 0.5)


def test_two_floor():
    ws, reporter = load(MAPS / "two_floor.rmap")
    assert reporter.diagnostics == []
    assert ws.dimension == 3
    assert dict(ws.adjacency) == {
        "ground_floor": ("shaft", "stairs"),
        "upper_floor": ("shaft", "stairs"),
        "shaft": ("ground_floor", "upper_floor"),
        "stairs": ("ground_floor", "upper_floor"),
    }
    stairs = ws.region("stairs").shape
    assert isinstance(stairs, geo.Mesh) and isinstance(ws.region("shaft").shape, geo.ConvexPolyhedron)
    assert geo.shared_boundary(stairs, ws.region("ground_floor").shape, ws.tolerance) == pytest.approx(5.7)
    assert geo.shared_boundary(stairs, ws.region("upper_floor").shape, ws.tolerance) == pytest.approx(12.0)
    assert ws.locate((4.5, 0.5, 0.5)) == "stairs" and ws.locate((4.5, 4.5, 0.5)) is None  # under a step
    assert ws.locate((2, 2, 1)) == "ground_floor"  # the pillar stands in the ground floor
    assert ws.obstacle("pillar").shape == geo.Box((2, 2, 0), (2.4, 2.4, 2.4))


@pytest.mark.parametrize("name", ["example1", "house", "two_floor"])
def test_workspace_json_round_trip(name):
    ws, _ = load(MAPS / f"{name}.rmap")
    text = ws.dumps()
    back = Workspace.loads(text)
    assert back == ws and back.dumps() == text
    assert back.adjacency == ws.adjacency


def test_examples_build_cleanly():
    for path in sorted(Path("examples").glob("*/*.rmap")):
        ws, reporter = load(path)
        assert ws is not None, rendered(reporter)
        assert not [d for d in reporter.diagnostics if d.is_error], rendered(reporter)


# --------------------------------------------------------------------------------- diagnostics

@pytest.mark.parametrize("case", sorted(EXPECTED))
def test_diagnostic_goldens(case, golden):
    ws, reporter = load(CASES / f"{case}.rmap")
    golden.check(f"maps/{case}.err", rendered(reporter))
    assert [d.code for d in reporter.diagnostics] == EXPECTED[case]
    assert (ws is None) == reporter.has_errors
    for d in reporter.diagnostics:
        assert d.labels and d.help, d.render()


def test_every_case_is_listed():
    assert sorted(p.stem for p in CASES.glob("*.rmap")) == sorted(EXPECTED)


def test_every_code_has_a_golden():
    documented = set(re.findall(r"^\| ([EW]\d{4}) \|", maps.__doc__, re.M))
    assert len(documented) == 16
    assert documented <= {code for codes in EXPECTED.values() for code in codes}


def test_e0501_missing_map_named_by_a_mission(golden, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    mission = Source("mission.rml", 'mission m\nuse map "nowhere.rmap"\n')
    start = mission.text.index('"nowhere')
    reporter = Reporter()
    assert load_workspace(Path("nowhere.rmap"), reporter,
                          referenced_from=mission.span(start, start + len('"nowhere.rmap"'))) is None
    Path("folder.rmap").mkdir()
    Path("latin1.rmap").write_bytes("map caf\xe9\n".encode("latin-1"))
    assert load_workspace(Path("folder.rmap"), reporter) is None
    assert load_workspace(Path("latin1.rmap"), reporter) is None
    assert [d.code for d in reporter.diagnostics] == ["E0501"] * 3
    golden.check("maps/E0501_unreadable.err", rendered(reporter))


def test_parse_errors_are_reported(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("bad.rmap").write_text("map bad\nregion a box (0, 0)\n")
    ws, reporter = load(Path("bad.rmap"))
    assert ws is None and reporter.has_errors


# ------------------------------------------------------------------------------ tolerance rules

def two_boxes(second: tuple[tuple[float, ...], tuple[float, ...]], links=()) -> tuple[Workspace | None, Reporter]:
    def box(lo, hi):
        return ast.BoxShape(ast.Point(lo), ast.Point(hi))

    tree = ast.MapFile("t.rmap", (ast.MapHeader(ast.Name("t")),
                                  ast.RegionDecl(ast.Name("a"), box((0, 0), (10, 10))),
                                  ast.RegionDecl(ast.Name("b"), box(*second)), *links))
    reporter = Reporter()
    return build_workspace(tree, Source("t.rmap", ""), base_dir=Path("."), reporter=reporter), reporter


def test_gap_below_tolerance_is_adjacent():
    ws, reporter = two_boxes(((10 + 1e-8, 0), (20, 10)))      # tol = 1e-6 * 22.4
    assert ws.neighbours("a") == ("b",) and reporter.diagnostics == []


def test_gap_above_tolerance_is_not_adjacent():
    ws, reporter = two_boxes(((10.001, 0), (20, 10)))
    assert ws.neighbours("a") == () and [d.code for d in reporter.diagnostics] == ["W0312"]


def test_overlap_below_tolerance_is_no_error():
    ws, reporter = two_boxes(((10 - 1e-8, 0), (20, 10)))
    assert ws is not None and ws.neighbours("a") == ("b",)


def test_shared_piece_below_tolerance_is_not_adjacent():
    ws, _ = two_boxes(((10, 10 - 1e-9), (20, 20)))            # they share 1e-9 m of wall
    assert ws.neighbours("a") == ()


def test_hand_built_tree_without_spans():
    """Trees built in code have no spans: diagnostics then carry no labels, and nothing breaks."""
    ws, reporter = two_boxes(((5, 0), (20, 10)), links=(ast.LinkDecl(True, ast.Name("a"), ast.Name("c")),))
    assert ws is None
    assert [d.code for d in reporter.diagnostics] == ["E0301", "E0304"]
    assert all(not d.labels for d in reporter.diagnostics)


def test_warnings_alone_still_build():
    ws, reporter = load(CASES / "W0312_disconnected.rmap")
    assert ws is not None and not reporter.has_errors and reporter.warnings
