"""Lowering: a checked RML mission (syntax tree + workspace) to the GR(1) IR (docs/design.md,
docs/language.md).

Names of the variables it declares (the printers and later passes rely on them):

| variable            | owner | domain   | meaning                                               |
|---------------------|-------|----------|-------------------------------------------------------|
| `R.region`          | env   | regions  | completion: robot R is in the region                  |
| `R.target`          | sys   | regions  | activation: robot R is heading for the region         |
| `S` / `R.S`         | env   | Boolean  | global / per-robot sensor                             |
| `A` / `R.A`         | sys   | Boolean  | action activation                                     |
| `A.done`/`R.A.done` | env   | Boolean  | action completion                                     |
| `R.blocked`         | env   | Boolean  | singleton deadlock (with `dynamic obstacles`)         |
| `R1.R2.blocked`     | env   | Boolean  | pairwise deadlock (two or more robots)                |
| `R.visited.X`       | sys   | Boolean  | memory of `R eventually visits X`                     |

Tense: in safety sentences the present tense is about the next state and the past tense about the
current state; in liveness sentences conditions are about the current state (past tense is an error);
`start of C` is ¬C ∧ ○C and `end of C` is C ∧ ¬○C, for C read as a state predicate.

The lowering is split by concern, one module each: `symbols` (the declarations in checked form and the
variables they declare), `names` (names in sentences resolved against those declarations), `sentences`
(conditions, the sentence forms and the tense of each), `ltl` (raw `ltl` sentences), `checks` (the room
and reachability checks of the regions a robot must visit) and `core` (`_Lowerer`, which combines them
as mixins, with the diagnostics helpers, the formula sections and the resulting `Spec`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .. import ast
from ...diagnostics import Diagnostic, Reporter, Source, Span
from ...ir import Spec
from ....runtime.workspace import Workspace
from ....stdlib import RobotModel

RESERVED_SUFFIXES = ("region", "target", "blocked", "done", "visited")


@dataclass(frozen=True)
class LowerOptions:
    """Options of the lowering. `deadlock_resolution=False` declares no deadlock inputs.

    `planner_margin` is the local planner's tracking bound ε (`runtime.planner.Settings.epsilon`, which
    compiled packages use): the planner keeps a robot's disc grown by it clear of walls and static
    obstacles, so a region fits a robot when such a disc fits there (`check_room`)."""

    deadlock_resolution: bool = True
    planner_margin: float = 0.1


@dataclass(frozen=True)
class Robot:
    name: str
    model: RobotModel
    start: str | None
    span: Span | None = field(default=None, compare=False)


@dataclass(frozen=True)
class Mission:
    """The result of lowering: the declarations in checked form and the GR(1) spec."""

    name: str
    path: str
    workspace: Workspace
    robots: tuple[Robot, ...]
    sensors: tuple[str, ...]
    actions: tuple[str, ...]
    dynamic_obstacles: bool
    groups: tuple[tuple[str, str, tuple[str, ...]], ...]
    spec: Spec
    warnings: tuple[Diagnostic, ...] = ()


# The submodules import the public names above from this package, so it imports them only now.
from .core import _Lowerer  # noqa: E402


# ------------------------------------------------------------------------------------- entry points

def lower(tree: ast.MissionFile, source: Source, workspace: Workspace, *, reporter: Reporter,
          options: LowerOptions = LowerOptions()) -> Mission | None:
    """Check a parsed mission against its workspace and lower it to a Spec (None on errors)."""
    lw = _Lowerer(tree, source, workspace, reporter, options)
    lw.collect_declarations()
    if reporter.has_errors:
        return None
    lw.declare_variables()
    lw.add_initial_conditions()
    lw.sentences()
    if reporter.has_errors:
        return None
    lw.check_room()
    if reporter.has_errors:
        return None
    lw.check_goals()
    return Mission(
        name=lw.tree_name(), path=tree.path, workspace=workspace,
        robots=tuple(lw.sym.robots.values()), sensors=tuple(lw.sym.sensors),
        actions=tuple(lw.sym.actions), dynamic_obstacles=lw.sym.dynamic_obstacles,
        groups=tuple((g, k, m) for g, (k, m) in lw.sym.groups.items()),
        spec=lw.spec(), warnings=reporter.warnings)
