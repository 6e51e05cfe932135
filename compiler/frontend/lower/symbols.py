"""Declarations: the symbol table (`_Decl`, `_Symbols`), the collection of the mission's
declarations in checked form (robots, models, start regions, sensors, actions, groups) and the
variables they declare."""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations

from .. import ast
from ...diagnostics import Span, known_names_help
from ...ir import ENV, SYS, Variable
from ..parser.limits import LIMIT_CODE, MAX_ACTIONS, MAX_NUMBER, MAX_ROBOTS, MAX_SENSORS
from ....runtime.workspace import Workspace
from ....stdlib import ADJUSTABLE, RobotModel
from . import RESERVED_SUFFIXES, Robot

# ------------------------------------------------------------------------------------- symbols

@dataclass
class _Decl:
    kind: str            # "robot", "region", "sensor", "action", "group", "model", "obstacle"
    span: Span | None


@dataclass
class _Symbols:
    workspace: Workspace
    robots: dict[str, Robot] = field(default_factory=dict)
    models: dict[str, RobotModel] = field(default_factory=dict)
    sensors: dict[str, tuple[str, ...]] = field(default_factory=dict)   # name → robots (() = global)
    actions: dict[str, tuple[str, ...]] = field(default_factory=dict)
    groups: dict[str, tuple[str, tuple[str, ...]]] = field(default_factory=dict)  # name → kind, members
    decls: dict[str, _Decl] = field(default_factory=dict)
    dynamic_obstacles: bool = False
    regions: tuple[str, ...] = field(init=False)
    region_set: frozenset[str] = field(init=False)

    def __post_init__(self) -> None:
        self.regions = tuple(r.name for r in self.workspace.regions)
        self.region_set = frozenset(self.regions)


def _span(node) -> Span | None:
    return getattr(node, "span", None)


class _SymbolsMixin:
    """Collecting the declarations and declaring the variables (a mixin of `_Lowerer`)."""

    # ---------------------------------------------------------------- declarations

    def collect_declarations(self) -> None:
        items = self.tree.items
        for item in items:
            if isinstance(item, ast.ModelDecl):
                self.declare_model(item)
        for item in items:
            if isinstance(item, ast.RobotDecl):
                for name in item.names:
                    if not self.within_limit("robot", MAX_ROBOTS, len(self.sym.robots), name):
                        break
                    model = self.resolve_model(item.model)
                    if self.declare(name, "robot") and model is not None:
                        start = self.resolve_start(item.start) if item.start else None
                        self.sym.robots[name.text] = Robot(name.text, model, start, name.span)
                        if start is not None:
                            self.start_spans[name.text] = item.start.span
        for item in items:
            if isinstance(item, ast.StartDecl):
                self.apply_start(item)
            elif isinstance(item, (ast.SensorDecl, ast.ActionDecl)):
                self.declare_prop(item)
            elif isinstance(item, ast.DynamicObstacles):
                self.sym.dynamic_obstacles = True
        for item in items:
            if isinstance(item, ast.GroupDecl):
                self.declare_group(item)
        if not self.sym.robots and not self.reporter.has_errors:
            header = next((i for i in self.tree.items if isinstance(i, ast.MissionHeader)), None)
            self.error("E0109", "the mission declares no robot",
                       header.name if header else self.source.span(0, 0), "this mission has no robots",
                       help="add a line such as `robot r1 is a holonomic starting in REGION`")

    def within_limit(self, kind: str, limit: int, count: int, node) -> bool:
        """False, reported once per kind, when `count` declared already reach `limit`."""
        if count < limit:
            return True
        if kind not in self.exceeded:
            self.exceeded.add(kind)
            self.error(LIMIT_CODE, f"too many {kind}s: a mission has at most {limit:,}", node,
                       f"beyond the first {limit:,}",
                       help="this many cannot be synthesized or simulated in reasonable time; split the "
                            "mission, or merge what can be merged")
        return False

    def declare_model(self, item: ast.ModelDecl) -> None:
        base = self.sym.models.get(item.base.text)
        if base is None:
            self.unknown("model", "E0105", item.base, self.sym.models)
            return
        params = {}
        for p in item.params:
            key = ADJUSTABLE.get(p.key.text)
            if key is None:
                self.error("E0110", f"unknown model parameter `{p.key.text}`", p.key,
                           help=known_names_help("parameter", p.key.text, ADJUSTABLE))
            elif p.value <= 0:
                self.error("E0111", f"model parameter `{p.key.text}` must be positive", p,
                           f"{p.value:g} is not > 0")
            elif not p.value <= MAX_NUMBER:
                self.error("E0111", f"model parameter `{p.key.text}` is too large", p,
                           f"{p.value:g} is more than {MAX_NUMBER:,.0f}")
            else:
                params[key] = float(p.value)
        if self.declare(item.name, "model"):
            self.sym.models[item.name.text] = base.adjusted(item.name.text, **params)

    def resolve_model(self, name: ast.Name) -> RobotModel | None:
        model = self.sym.models.get(name.text)
        if model is None:
            self.unknown("model", "E0105", name, self.sym.models,
                         label="not a robot model of the standard library or this file")
        elif model.dimension == 3 and self.sym.workspace.dimension == 2 or (
                model.dimension == 2 and self.sym.workspace.dimension == 3):
            self.warning("W0404", f"robot model `{model.name}` moves in {model.dimension}D but the map "
                         f"is {self.sym.workspace.dimension}D", name,
                         help="check the model or the map's `dimension`")
        return model

    def resolve_start(self, region: ast.Name) -> str | None:
        if region.text in self.sym.region_set:
            return region.text
        kind = self.sym.decls.get(region.text)
        if kind is not None and kind.kind == "obstacle":
            self.error("E0401", f"start region `{region.text}` is a static obstacle", region,
                       "robots cannot start inside an obstacle",
                       help="choose a region of the map: " + ", ".join(f"`{r}`" for r in self.sym.regions[:8]))
        else:
            self.error("E0401", f"start region `{region.text}` is not a region of the map", region,
                       "outside the map", help=known_names_help("region", region.text, self.sym.regions))
        return None

    def apply_start(self, item: ast.StartDecl) -> None:
        robot = self.sym.robots.get(item.robot.text)
        if robot is None:
            if item.robot.text not in self.sym.decls:
                self.unknown("robot", "E0101", item.robot, self.sym.robots)
            return
        start = self.resolve_start(item.region)
        if start is None:
            return
        if robot.start is not None and robot.start != start:
            self.error("E0402", f"robot `{robot.name}` already starts in `{robot.start}`", item.region,
                       "second start region", help="give each robot one start region")
            return
        self.sym.robots[robot.name] = Robot(robot.name, robot.model, start, robot.span)
        self.start_spans.setdefault(robot.name, item.region.span)

    def declare_prop(self, item: ast.SensorDecl | ast.ActionDecl) -> None:
        kind = "sensor" if isinstance(item, ast.SensorDecl) else "action"
        robots = []
        for r in item.robots:
            decl = self.sym.decls.get(r.text)
            if decl is None or decl.kind != "robot":
                self.unknown("robot", "E0101", r, self.sym.robots)
            else:
                robots.append(r.text)
        if item.name.text in RESERVED_SUFFIXES:
            self.error("E0112", f"`{item.name.text}` is a reserved name", item.name,
                       f"cannot name a {kind}", help="reserved: " + ", ".join(RESERVED_SUFFIXES))
            return
        table = self.sym.sensors if kind == "sensor" else self.sym.actions
        added = max(len(robots), 1)
        if not self.within_limit(f"{kind} proposition", MAX_SENSORS if kind == "sensor" else MAX_ACTIONS,
                                 self.propositions[kind] + added - 1, item.name):
            return
        if self.declare(item.name, kind):
            table[item.name.text] = tuple(robots)
            self.propositions[kind] += added

    def declare_group(self, item: ast.GroupDecl) -> None:
        kinds = []
        for m in item.members:
            decl = self.sym.decls.get(m.text)
            if decl is None:
                self.error("E0106", f"unknown group member `{m.text}`", m,
                           "not a region, sensor or action",
                           help=known_names_help("name", m.text,
                                                 list(self.sym.regions) + list(self.sym.sensors)
                                                 + list(self.sym.actions)))
            elif decl.kind not in ("region", "sensor", "action"):
                self.error("E0108", f"`{m.text}` is a {decl.kind}; groups hold regions, sensors or actions", m)
            else:
                kinds.append(decl.kind)
        if len(set(kinds)) > 1:
            self.error("E0108", f"group `{item.name.text}` mixes " + " and ".join(k + "s" for k in sorted(set(kinds))),
                       item, help="a group holds only regions, only sensors or only actions")
            return
        if self.declare(item.name, "group") and kinds:
            self.sym.groups[item.name.text] = (kinds[0], tuple(m.text for m in item.members))

    # ---------------------------------------------------------------- variables

    def variable(self, name: str, owner: str, domain: tuple[str, ...] | None = None) -> str:
        if name not in self.variables:
            self.variables[name] = Variable(name, owner, domain)
        return name

    def declare_variables(self) -> None:
        regions = self.sym.regions
        robots = list(self.sym.robots)
        for r in robots:
            self.variable(f"{r}.region", ENV, regions)
        for s, owners in self.sym.sensors.items():
            for name in self.prop_names(s, owners):
                self.variable(name, ENV)
        for a, owners in self.sym.actions.items():
            for name in self.prop_names(a, owners):
                self.variable(f"{name}.done", ENV)
        if self.options.deadlock_resolution:
            if self.sym.dynamic_obstacles:
                for r in robots:
                    self.variable(f"{r}.blocked", ENV)
            for r1, r2 in combinations(robots, 2):
                self.variable(f"{r1}.{r2}.blocked", ENV)
        for r in robots:
            self.variable(f"{r}.target", SYS, regions)
        for a, owners in self.sym.actions.items():
            for name in self.prop_names(a, owners):
                self.variable(name, SYS)

    @staticmethod
    def prop_names(name: str, owners: tuple[str, ...]) -> list[str]:
        return [f"{r}.{name}" for r in owners] if owners else [name]
