"""The compiler's front half as functions: file → parsed mission → workspace → Spec → passes.

This is the Python API that the command line mirrors. Every user error surfaces as a
`DiagnosticError`; warnings are returned with the result.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from . import ast
from ..diagnostics import Diagnostic, DiagnosticError, Label, Reporter
from ..ir import Spec
from .lower import LowerOptions, Mission, lower
from ..passes import Observer, Pass, default_pipeline, run_pipeline
from .sources import Folders, read_source


@dataclass(frozen=True)
class Compiled:
    """A lowered mission and the spec after the pipeline."""

    mission: Mission
    spec: Spec

    @property
    def warnings(self) -> tuple[Diagnostic, ...]:
        return self.mission.warnings


def load_mission(path: str | Path, options: LowerOptions = LowerOptions(), *,
                 allow: Folders = Folders()) -> Mission:
    """Read, parse and lower a mission file and the map it uses. The map (and its meshes) must lie in
    the mission's folder or below it, or in a folder of `allow`."""
    from .maps import load_workspace
    from .parser import parse_mission

    path = Path(path)
    source = read_source(path, what="mission file")
    tree = parse_mission(source)
    uses = [item for item in tree.items if isinstance(item, ast.UseMap)]
    if not uses:
        raise DiagnosticError(Diagnostic.error(
            "E0502", "the mission does not name its map", Label(source.span(0, 0), "expected `use map`"),
            help='add a line `use map "house.rmap"` (the path is relative to the mission file)'))
    if len(uses) > 1:
        raise DiagnosticError(Diagnostic.error(
            "E0503", "the mission names more than one map", Label(uses[1].span, "second map"),
            Label(uses[0].span, "first map"), help="keep one `use map` line"))
    map_path = allow.resolve(path.parent, uses[0].path, what="map file", code="E0505", span=uses[0].span)
    reporter = Reporter()
    workspace = load_workspace(map_path, reporter, referenced_from=uses[0].span, allow=allow)
    reporter.check()
    assert workspace is not None
    mission = lower(tree, source, workspace, reporter=reporter, options=options)
    reporter.check()
    assert mission is not None
    return mission


def compile_spec(path: str | Path, options: LowerOptions = LowerOptions(),
                 passes: tuple[Pass, ...] | None = None, observer: Observer | None = None, *,
                 allow: Folders = Folders()) -> Compiled:
    """Load a mission (its files confined as `load_mission` says) and run the pass pipeline (default:
    `default_pipeline()`) on its spec."""
    mission = load_mission(path, options, allow=allow)
    spec = run_pipeline(mission.spec, default_pipeline() if passes is None else passes, observer)
    return Compiled(mission, spec)
