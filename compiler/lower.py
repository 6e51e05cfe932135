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
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations
from pathlib import Path
from typing import Iterable

from . import ast
from .diagnostics import Diagnostic, Label, Reporter, Source, Span, known_names_help
from .ir import (ENV, SYS, FALSE, TRUE, ActionPair, Eq, Expr, Formula, Iff, Implies, Motion, Next, PairDeadlock,
                 Provenance, RobotMotion, Spec, Var, Variable, conj, disj, free_vars, neg, nxt,
                 section_problems)
from .parser.limits import LIMIT_CODE, MAX_ACTIONS, MAX_NUMBER, MAX_ROBOTS, MAX_SENSORS
from .room import Room
from ..runtime.workspace import Workspace
from ..stdlib import ADJUSTABLE, RobotModel, models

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


class _Lowerer:
    def __init__(self, tree: ast.MissionFile, source: Source, workspace: Workspace,
                 reporter: Reporter, options: LowerOptions):
        self.tree = tree
        self.source = source
        self.reporter = reporter
        self.options = options
        self.sym = _Symbols(workspace)
        self.sym.models = dict(models())
        self.variables: dict[str, Variable] = {}
        self.sections: dict[str, list[Formula]] = {s: [] for s in
                                                   ("env_init", "env_safety", "env_liveness",
                                                    "sys_init", "sys_safety", "sys_liveness")}
        self.goals: list[tuple[str, str, Span | None]] = []  # (robot, region, span) for reachability
        self._robot_order: dict[str, int] | None = None
        self._sensor_variables: frozenset[str] | None = None
        self.start_spans: dict[str, Span | None] = {}     # robot -> where its start region is named
        self.exceeded: set[str] = set()                  # kinds whose limit has been reported
        self.avoided: dict[str, set[str]] = {}           # robot -> regions it avoids
        self.propositions = {"sensor": 0, "action": 0}   # variables declared so far, per kind
        for r in workspace.regions:
            self.sym.decls[r.name] = _Decl("region", None)
        for o in workspace.obstacles:
            self.sym.decls.setdefault(o.name, _Decl("obstacle", None))

    # ---------------------------------------------------------------- diagnostics helpers

    def error(self, code: str, message: str, node, label: str = "", help: str | None = None,
              notes: Iterable[str] = ()) -> None:
        span = node if isinstance(node, Span) or node is None else _span(node)
        labels = (Label(span, label),) if span is not None else ()
        self.reporter.report(Diagnostic("error", code, message, labels, help, tuple(notes)))

    def warning(self, code: str, message: str, node, label: str = "", help: str | None = None,
                notes: Iterable[str] = ()) -> None:
        span = node if isinstance(node, Span) or node is None else _span(node)
        labels = (Label(span, label),) if span is not None else ()
        self.reporter.report(Diagnostic("warning", code, message, labels, help, tuple(notes)))

    def declare(self, name: ast.Name, kind: str) -> bool:
        previous = self.sym.decls.get(name.text)
        if previous is not None:
            where = f" (declared at {previous.span.location()})" if previous.span else (
                " (a region or obstacle of the map)" if previous.kind in ("region", "obstacle") else "")
            self.error("E0107", f"`{name.text}` is already declared as a {previous.kind}{where}", name,
                       f"second declaration as a {kind}",
                       help="names of robots, regions, sensors, actions, groups and models share one "
                            "namespace: rename one of them")
            return False
        self.sym.decls[name.text] = _Decl(kind, name.span)
        return True

    def unknown(self, kind: str, code: str, name: ast.Name, candidates: Iterable[str],
                label: str | None = None) -> None:
        candidates = sorted(set(candidates))
        found = self.sym.decls.get(name.text)
        notes = ()
        if found is not None and found.kind != kind:
            notes = (f"`{name.text}` is a {found.kind}, not a {kind}",)
        article = "an" if kind[0] in "aeiou" else "a"
        self.error(code, f"unknown {kind} `{name.text}`", name,
                   label or f"not {article} {kind} of this mission",
                   help=known_names_help(kind, name.text, candidates), notes=notes)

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

    # ---------------------------------------------------------------- formulas

    def add(self, section: str, expr: Expr, node, note: str = "") -> None:
        span = _span(node)
        problems = section_problems(self.variables, section, expr)
        if problems:
            if not any("system variable" in p for p in problems):
                self.error("E0201", "formula outside GR(1)", span, problems[0],
                           help="see the GR(1) fragment in docs/language.md")
            elif section == "env_init":
                self.error("E0601", "this formula cannot be an environment initial condition", span,
                           problems[0], help="environment initial conditions mention only inputs "
                           "(sensors, completions, deadlock inputs); conditions on outputs go to `sys init`")
            else:
                self.error("E0601", "this sentence cannot be an environment assumption", span, problems[0],
                           help="an environment assumption may only constrain what the environment "
                                "controls next: sensors, completions and deadlock inputs; use the past "
                                "tense (`was moving to`, `was doing`) for the robots' current commands")
            return
        self.sections[section].append(Formula(expr, Provenance(span, "lower", note)))

    def tree_name(self) -> str:
        for item in self.tree.items:
            if isinstance(item, ast.MissionHeader):
                return item.name.text
        return Path(self.tree.path).stem

    def add_initial_conditions(self) -> None:
        for robot in self.sym.robots.values():
            if robot.start is not None:
                self.add("env_init", Eq(f"{robot.name}.region", robot.start), robot, "start region")
            rest = (Eq(f"{robot.name}.target", robot.start) if robot.start else
                    conj(Implies(Eq(f"{robot.name}.region", r), Eq(f"{robot.name}.target", r))
                         for r in self.sym.regions))
            self.add("sys_init", rest, robot, "robots start at rest: heading for their own region")
        for a, owners in self.sym.actions.items():
            for name in self.prop_names(a, owners):
                self.add("env_init", neg(Var(f"{name}.done")), None, f"{name} starts not done")
                self.add("sys_init", neg(Var(name)), None, f"{name} starts inactive")
        for v in self.variables.values():
            if v.name.endswith(".blocked"):
                self.add("env_init", neg(Var(v.name)), None, "no deadlock initially (Sect. 4.1)")

    # ---------------------------------------------------------------- names in sentences

    def robot_of(self, subject: ast.Subject, ctx: _Ctx) -> str:
        if subject.is_each:
            assert ctx.robot is not None, "each-robot sentences are repeated per robot"
            return ctx.robot
        name = subject.name
        if name.text not in self.sym.robots:
            self.unknown("robot", "E0101", name, self.sym.robots)
            raise _Abort
        return name.text

    def region(self, name: ast.Name) -> str:
        if name.text not in self.sym.region_set:
            decl = self.sym.decls.get(name.text)
            if decl is not None and decl.kind == "group":
                self.error("E0108", f"`{name.text}` is a group; this place takes one region", name,
                           help=f"use `any {name.text}` or `all {name.text}` in a condition, or list the "
                                "regions")
            else:
                self.unknown("region", "E0102", name, self.sym.regions,
                             label=f"not a region of map `{self.sym.workspace.name}`")
            raise _Abort
        return name.text

    def group(self, ref: ast.GroupRef, kind: str) -> tuple[str, ...]:
        entry = self.sym.groups.get(ref.group.text)
        if entry is None:
            self.unknown("group", "E0106", ref.group, self.sym.groups)
            raise _Abort
        if entry[0] != kind:
            self.error("E0108", f"group `{ref.group.text}` holds {entry[0]}s, not {kind}s", ref.group)
            raise _Abort
        return entry[1]

    def region_list(self, names: Iterable[ast.Name]) -> list[str]:
        """Regions of a list; a group of regions in a list stands for its members."""
        out: list[str] = []
        for n in names:
            entry = self.sym.groups.get(n.text)
            if entry is not None and entry[0] == "region":
                out.extend(entry[1])
            else:
                out.append(self.region(n))
        return list(dict.fromkeys(out))

    def prop(self, kind: str, robot: str | None, name: ast.Name) -> str:
        """Variable name of a sensor or action activation, for a robot (or global)."""
        table = self.sym.sensors if kind == "sensor" else self.sym.actions
        code = "E0103" if kind == "sensor" else "E0104"
        owners = table.get(name.text)
        if owners is None:
            self.unknown(kind, code, name, table)
            raise _Abort
        if not owners:
            return name.text
        if robot is None:
            self.error(code, f"`{name.text}` is a per-robot {kind}", name, "which robot's?",
                       help=(f"write `{owners[0]} senses {name.text}`" if kind == "sensor"
                             else f"write `{owners[0]} is doing {name.text}`"))
            raise _Abort
        if robot not in owners:
            self.error(code, f"robot `{robot}` has no {kind} `{name.text}`", name,
                       help=f"declare it with `{kind} {name.text} for {', '.join(owners + (robot,))}`")
            raise _Abort
        return f"{robot}.{name.text}"

    def props(self, kind: str, robot: str | None, ref: ast.NameOrGroup) -> tuple[str, list[str]]:
        if isinstance(ref, ast.GroupRef):
            members = self.group(ref, kind)
            return ref.quant, [self.prop(kind, robot, ast.Name(m, ref.span)) for m in members]
        return "all", [self.prop(kind, robot, ref)]

    def blocked_var(self, robots: list[str], node) -> str:
        if len(robots) == 1:
            name = f"{robots[0]}.blocked"
            if name not in self.variables:
                why = ("deadlock resolution is off" if not self.options.deadlock_resolution
                       else "the mission does not declare `dynamic obstacles`")
                self.error("E0602", f"`{robots[0]} is blocked` needs singleton deadlock inputs", node,
                           why, help="add the line `dynamic obstacles`" if self.options.deadlock_resolution
                           else "compile with deadlock resolution on")
                raise _Abort
            return name
        a, b = robots
        if a == b:
            self.error("E0603", f"pairwise deadlock needs two different robots, got `{a}` twice", node)
            raise _Abort
        order = self.robot_order()
        a, b = sorted((a, b), key=order.__getitem__)
        name = f"{a}.{b}.blocked"
        if name not in self.variables:
            self.error("E0602", "pairwise deadlock inputs are not declared", node,
                       "deadlock resolution is off", help="compile with deadlock resolution on")
            raise _Abort
        return name

    # ---------------------------------------------------------------- conditions

    def cond(self, c: ast.Cond, ctx: _Ctx) -> Expr:
        def tensed(e: Expr, tense: str, node) -> Expr:
            if ctx.mode == "safety":
                return e if tense == "past" else nxt(e)
            if tense == "past":
                where = "inside `start of`/`end of`" if ctx.in_edge else "in a liveness sentence"
                self.error("E0203", f"past tense {where}", node, "about which step?",
                           help="use the present tense here; the past tense is for safety sentences "
                                "(`always`, `if ... then R does ...`), where it means the current step")
                raise _Abort
            return e

        def quantified(quant: str, items: list[Expr]) -> Expr:
            return disj(items) if quant == "any" else conj(items)

        if isinstance(c, ast.Paren):
            return self.cond(c.arg, ctx)
        if isinstance(c, ast.BoolConst):
            return TRUE if c.value else FALSE
        if isinstance(c, ast.NotC):
            return neg(self.cond(c.arg, ctx))
        if isinstance(c, ast.AndC):
            return conj(self.cond(a, ctx) for a in c.args)
        if isinstance(c, ast.OrC):
            return disj(self.cond(a, ctx) for a in c.args)
        if isinstance(c, ast.Edge):
            state = self.cond(c.arg, _Ctx("state", ctx.robot, in_edge=True))
            return conj((neg(state), nxt(state))) if c.rising else conj((state, neg(nxt(state))))
        if isinstance(c, (ast.InRegion, ast.MovingTo)):
            robot = self.robot_of(c.subject, ctx)
            var = f"{robot}.region" if isinstance(c, ast.InRegion) else f"{robot}.target"
            if isinstance(c.region, ast.GroupRef):
                e = quantified(c.region.quant, [Eq(var, r) for r in self.group(c.region, "region")])
            else:
                e = Eq(var, self.region(c.region))
            return tensed(e, c.tense, c)
        if isinstance(c, ast.Senses):
            robot = self.robot_of(c.subject, ctx)
            quant, names = self.props("sensor", robot, c.sensor)
            return tensed(quantified(quant, [Var(n) for n in names]), c.tense, c)
        if isinstance(c, ast.SensorIs):
            quant, names = self.props("sensor", None, c.sensor)
            return tensed(quantified(quant, [Var(n) for n in names]), c.tense, c)
        if isinstance(c, (ast.Doing, ast.HasDone)):
            robot = self.robot_of(c.subject, ctx)
            quant, names = self.props("action", robot, c.action)
            suffix = ".done" if isinstance(c, ast.HasDone) else ""
            return tensed(quantified(quant, [Var(n + suffix) for n in names]), c.tense, c)
        if isinstance(c, ast.Blocked):
            robots = [self.robot_of(s, ctx) for s in c.subjects]
            return tensed(Var(self.blocked_var(robots, c)), c.tense, c)
        raise AssertionError(f"unknown condition node {c!r}")

    # ---------------------------------------------------------------- sentences

    def sentences(self) -> None:
        for item in self.tree.items:
            if not isinstance(item, _SENTENCES):
                continue
            robots = list(self.sym.robots) if _mentions_each(item) else [None]
            for robot in robots:
                try:
                    self.sentence(item, _Ctx("safety", robot))
                except _Abort:
                    break

    def robot_order(self) -> dict[str, int]:
        """Each robot's place in declaration order (declarations are complete before sentences)."""
        if self._robot_order is None:
            self._robot_order = {r: i for i, r in enumerate(self.sym.robots)}
        return self._robot_order

    def sensor_variables(self) -> frozenset[str]:
        """The variable names of all sensors (declarations are complete before sentences)."""
        if self._sensor_variables is None:
            self._sensor_variables = frozenset(n for s, owners in self.sym.sensors.items()
                                               for n in self.prop_names(s, owners))
        return self._sensor_variables

    def only_sensors(self, e: Expr) -> bool:
        sensors = self.sensor_variables()
        used = free_vars(e)
        return bool(used) and all(n in sensors or n.endswith(".blocked") for n in used)

    def sentence(self, s, ctx: _Ctx) -> None:
        state = _Ctx("state", ctx.robot)
        if isinstance(s, (ast.Patrols, ast.Visits)):
            robot = self.robot_of(s.subject, ctx)
            if isinstance(s, ast.Visits) and s.group is not None:
                members = self.group(s.group, "region")
                goals = [Eq(f"{robot}.region", r) for r in members]
                if s.group.quant == "any":
                    goals = [disj(goals)]
                regions = list(members)
            else:
                regions = self.region_list(s.regions)
                goals = [Eq(f"{robot}.region", r) for r in regions]
            for g in goals:
                self.add("sys_liveness", g, s)
            self.goals.extend((robot, r, _span(s)) for r in regions)
        elif isinstance(s, ast.EventuallyVisits):
            robot = self.robot_of(s.subject, ctx)
            region = self.region(s.region)
            memory = self.variable(f"{robot}.visited.{region}", SYS)
            self.add("sys_init", neg(Var(memory)), s, "memory of `eventually visits` starts false")
            self.add("sys_safety", Iff(Next(Var(memory)), disj((Var(memory), Next(Eq(f"{robot}.region", region))))),
                     s, "memory is set on the first visit and kept")
            self.add("sys_liveness", Var(memory), s)
            self.goals.append((robot, region, _span(s)))
        elif isinstance(s, ast.GoesAndStays):
            robot = self.robot_of(s.subject, ctx)
            region = self.region(s.region)
            self.add("sys_liveness", Eq(f"{robot}.region", region), s)
            self.add("sys_safety", Implies(Next(Eq(f"{robot}.region", region)),
                                           Next(Eq(f"{robot}.target", region))), s, "once there it stays")
            self.goals.append((robot, region, _span(s)))
        elif isinstance(s, ast.Avoids):
            robot = self.robot_of(s.subject, ctx)
            start = self.sym.robots[robot].start
            for region in self.region_list(s.regions):
                if start == region:
                    self.error("E0403", f"robot `{robot}` starts in `{region}`, which it avoids", s,
                               help="change the start region or the sentence")
                    raise _Abort
                self.add("sys_safety", neg(Next(Eq(f"{robot}.target", region))), s)
                self.avoided.setdefault(robot, set()).add(region)
                if start is None:
                    self.add("env_init", neg(Eq(f"{robot}.region", region)), s,
                             "a robot that avoids a region does not start there")
        elif isinstance(s, ast.IfThen):
            then = s.then
            if isinstance(then, ast.GoesTo):
                robot = self.robot_of(then.subject, ctx)
                region = self.region(then.region)
                self.add("sys_liveness", Implies(self.cond(s.cond, state), Eq(f"{robot}.region", region)), s)
                self.goals.append((robot, region, _span(s)))
            else:
                cond = self.cond(s.cond, ctx)
                self.add("sys_safety", Implies(cond, self.consequence(then, ctx)), s)
        elif isinstance(s, ast.DoesIff):
            act = Next(Var(self.prop("action", self.robot_of(s.subject, ctx), s.action)))
            self.add("sys_safety", Iff(act, self.cond(s.cond, ctx)), s)
        elif isinstance(s, ast.DoesNotUnless):
            act = Next(Var(self.prop("action", self.robot_of(s.subject, ctx), s.action)))
            self.add("sys_safety", Implies(neg(self.cond(s.cond, ctx)), neg(act)), s)
        elif isinstance(s, ast.Always):
            e = self.cond(s.cond, ctx)
            e = neg(e) if s.negated else e
            env = s.assumed or self.only_sensors(e)
            self.add("env_safety" if env else "sys_safety", e, s)
        elif isinstance(s, ast.InfinitelyOften):
            e = self.cond(s.cond, state)
            env = s.assumed or self.only_sensors(e)
            self.add("env_liveness" if env else "sys_liveness", e, s)
        elif isinstance(s, ast.AssumeStarts):
            name = self.lname(s.sensor)
            if name not in self.sensor_variables():
                self.error("E0103", f"`{name}` is not a sensor", s.sensor,
                           help="`assume S starts false` takes a sensor (`alarm`, `nao1.garbage`)")
                raise _Abort
            self.add("env_init", Var(name) if s.value else neg(Var(name)), s)
        elif isinstance(s, ast.RawLtl):
            self.raw_ltl(s)
        else:
            raise AssertionError(f"unknown sentence {s!r}")

    def consequence(self, then: ast.Consequence, ctx: _Ctx) -> Expr:
        robot = self.robot_of(then.subject, ctx)
        if isinstance(then, ast.DoesAction):
            act = Next(Var(self.prop("action", robot, then.action)))
            return neg(act) if then.negated else act
        if isinstance(then, ast.StaysThere):
            to = f"{robot}.target"
            return conj(Implies(Eq(to, r), Next(Eq(to, r))) for r in self.sym.regions)
        raise AssertionError(f"unknown consequence {then!r}")

    # ---------------------------------------------------------------- raw LTL

    def lname(self, n: ast.LName) -> str:
        name = ".".join(p.text for p in n.parts)
        v = self.variables.get(name)
        if v is not None and v.is_bool:
            return name
        if v is not None:
            kind = "in" if v.owner == ENV else "to"
            self.error("E0204", f"`{name}` is a robot's region, not a proposition", n,
                       help=f"write `{n.parts[0].text} {kind} REGION`")
            raise _Abort
        first = n.parts[0].text
        if len(n.parts) == 1 and first in self.sym.robots:
            self.error("E0204", f"`{first}` is a robot, not a proposition", n,
                       help=f"write `{first} in REGION`, `{first} to REGION` or `{first}.SENSOR`")
            raise _Abort
        booleans = [k for k, var in self.variables.items() if var.is_bool]
        self.error("E0103", f"unknown proposition `{name}`", n, "not a sensor, action or deadlock input",
                   help=known_names_help("proposition", name, booleans))
        raise _Abort

    def raw_ltl(self, s: ast.RawLtl) -> None:
        section = s.section.replace(" ", "_")
        kind = section.split("_")[1]
        for part in _split_conjunction(s.formula):
            body = part
            while isinstance(body, ast.LParen):
                body = body.arg
            if kind == "safety":
                if not (isinstance(body, ast.LUnary) and body.op == "[]"):
                    self.error("E0201", "a safety formula must have the form `[](...)`", part,
                               "not of the form [] φ", help="write `ltl " + s.section + ": [](...)`")
                    raise _Abort
                body = body.arg
            elif kind == "liveness":
                if isinstance(body, ast.LUnary) and body.op == "[]" and _unparen(body.arg, "<>"):
                    body = _unparen(body.arg, "<>").arg
                elif isinstance(body, ast.LUnary) and body.op == "[]<>":
                    body = body.arg
                else:
                    self.error("E0201", "a liveness formula must have the form `[]<>(...)`", part,
                               "not of the form []<> φ", help="write `ltl " + s.section + ": []<>(...)`")
                    raise _Abort
            self.add(section, self.ltl(body), part)

    def ltl(self, e: ast.LExpr) -> Expr:
        if isinstance(e, ast.LParen):
            return self.ltl(e.arg)
        if isinstance(e, ast.LConst):
            return TRUE if e.value else FALSE
        if isinstance(e, ast.LName):
            return Var(self.lname(e))
        if isinstance(e, (ast.LIn, ast.LTo)):
            if e.robot.text not in self.sym.robots:
                self.unknown("robot", "E0101", e.robot, self.sym.robots)
                raise _Abort
            var = f"{e.robot.text}.region" if isinstance(e, ast.LIn) else f"{e.robot.text}.target"
            return Eq(var, self.region(e.region))
        if isinstance(e, ast.LUnary):
            if e.op == "!":
                return neg(self.ltl(e.arg))
            if e.op == "next":
                return Next(self.ltl(e.arg))
            self.error("E0201", f"`{e.op}` cannot appear here: formula outside GR(1)", e,
                       "temporal operator nested inside a GR(1) formula",
                       help="GR(1) formulas are `φ` (init), `[]φ` (safety) and `[]<>φ` (liveness), "
                            "with `next` at most once deep and no other temporal operator inside φ")
            raise _Abort
        if isinstance(e, ast.LBinary):
            a, b = self.ltl(e.lhs), self.ltl(e.rhs)
            if e.op == "&":
                return conj((a, b))
            if e.op == "|":
                return disj((a, b))
            if e.op == "->":
                return Implies(a, b)
            if e.op == "<->":
                return Iff(a, b)
        raise AssertionError(f"unknown LTL node {e!r}")

    # ---------------------------------------------------------------- result

    def check_room(self) -> None:
        """Regions too small for a robot (2D robots on 2D maps): E0406 when the robot must be there
        (its start region, a goal, or every way from its start to a goal crosses such regions);
        W0407 for the others it does not avoid (the strategy may still send it there)."""
        ws = self.sym.workspace
        robots = [r for r in self.sym.robots.values() if r.model.dimension == ws.dimension == 2]
        if not robots:
            return
        room = Room(ws)
        graph = dict(ws.adjacency)
        goals: dict[str, dict[str, Span | None]] = {r.name: {} for r in robots}
        for robot, region, span in self.goals:
            if robot in goals:
                goals[robot].setdefault(region, span)
        for r in robots:
            radius = r.model.radius + self.options.planner_margin
            found = {name: room.fits(name, radius) for name in self.sym.regions}
            small = {name for name, (fits, _) in found.items() if not fits}
            if not small:
                continue
            why = (f"`{r.name}` (model `{r.model.name}`, radius {r.model.radius:g} m) needs a disc of radius "
                   f"{radius:g} m clear of walls and obstacles: its radius plus the planner's tracking "
                   f"margin {self.options.planner_margin:g} m")

            def too_small(names: list[str], where: Span | None, label: str) -> None:
                labels = [Label(where, label)] if where is not None else []
                if r.span is not None and (where is None or where.line != r.span.line):
                    labels.append(Label(r.span, f"`{r.name}` declared here"))
                shown = ", ".join(f"`{n}`" for n in names)
                many = len(names) > 1
                room_notes = tuple(f"in `{n}` the robot's centre is at most about {found[n][1]:.3g} m from "
                                   "the nearest wall or obstacle" for n in names[:4])
                self.reporter.report(Diagnostic.error(
                    "E0406", f"region{'s' * many} {shown} {'are' if many else 'is'} too small for robot "
                             f"`{r.name}`", *labels,
                    help=f"widen {shown} in the map, or use a smaller robot model",
                    notes=(why,) + room_notes))

            reported = set()
            if r.start in small:
                too_small([r.start], self.start_spans.get(r.name), f"`{r.name}` starts here")
                reported.add(r.start)
            for name, span in goals[r.name].items():
                if name in small and name not in reported:
                    too_small([name], span, f"`{r.name}` must go to `{name}`")
                    reported.add(name)
            if r.start is not None and r.start not in small:
                seen = _reachable(graph, [r.start], small)
                for name, span in goals[r.name].items():
                    if name in seen or name in small:
                        continue
                    # the too-small regions next to where the robot can go, from which the goal is
                    # reachable (in the map, not counting sizes)
                    ways = [n for n in self.sym.regions if n in small
                            and any(m in seen for m in graph[n]) and name in _reachable(graph, [n], seen)]
                    if ways:
                        too_small(ways, span, f"every way from `{r.start}` to `{name}` crosses "
                                              f"{'them' if len(ways) > 1 else 'it'}")
                        reported.update(ways)
            rest = [n for n in self.sym.regions
                    if n in small and n not in reported and n not in self.avoided.get(r.name, ())]
            if rest:
                shown = ", ".join(f"`{n}`" for n in rest[:8]) + (", ..." if len(rest) > 8 else "")
                many = len(rest) > 1
                self.warning("W0407", f"region{'s' * many} {shown} {'are' if many else 'is'} too small for "
                             f"robot `{r.name}`", r.span, "it cannot enter " + ("them" if many else "it"),
                             help=f"the strategy may still send `{r.name}` there: add `{r.name} avoids "
                                  f"{', '.join(rest[:8])}`, or widen {'them' if many else 'it'} in the map",
                             notes=(why,))

    def check_goals(self) -> None:
        graph = dict(self.sym.workspace.adjacency)
        reachable: dict[str, set[str]] = {}
        for robot, region, span in self.goals:
            start = self.sym.robots[robot].start
            if start is None:
                continue
            if start not in reachable:
                seen, todo = {start}, [start]
                while todo:
                    for n in graph.get(todo.pop(), ()):
                        if n not in seen:
                            seen.add(n)
                            todo.append(n)
                reachable[start] = seen
            if region not in reachable[start]:
                self.warning("W0405", f"`{robot}` cannot reach `{region}` from its start region `{start}`",
                             span, "this goal is unreachable",
                             help="connect the regions in the map (`connect A B`) or change the goal")

    def spec(self) -> Spec:
        ws = self.sym.workspace
        regions = self.sym.regions
        order = {r: i for i, r in enumerate(regions)}
        adjacency = tuple((r, tuple(sorted({r, *ws.neighbours(r)}, key=order.__getitem__))) for r in regions)
        actions = tuple(ActionPair(name, name, f"{name}.done")
                        for a, owners in self.sym.actions.items() for name in self.prop_names(a, owners))
        singleton = {name for name in self.variables if name.endswith(".blocked")}
        robots = tuple(RobotMotion(r, f"{r}.region", f"{r}.target",
                                   f"{r}.blocked" if f"{r}.blocked" in singleton else None)
                       for r in self.sym.robots)
        pairs = tuple(PairDeadlock(a, b, f"{a}.{b}.blocked") for a, b in combinations(self.sym.robots, 2)
                      if f"{a}.{b}.blocked" in singleton)
        motion = Motion(robots=robots, actions=actions, regions=regions, adjacency=adjacency, pairs=pairs)
        return Spec(self.tree_name(), tuple(self.variables.values()),
                    **{k: tuple(v) for k, v in self.sections.items()}, motion=motion)


@dataclass(frozen=True)
class _Ctx:
    mode: str                 # "safety": present tense = next state; "state": present = this state
    robot: str | None = None  # the robot bound by `each robot`
    in_edge: bool = False


class _Abort(Exception):
    """Stop lowering the current sentence; its diagnostic has been reported."""


_SENTENCES = (ast.Patrols, ast.Visits, ast.EventuallyVisits, ast.GoesAndStays, ast.Avoids, ast.IfThen,
              ast.DoesIff, ast.DoesNotUnless, ast.Always, ast.InfinitelyOften, ast.AssumeStarts,
              ast.RawLtl)


def _mentions_each(node) -> bool:
    """Whether a sentence has an `each robot` subject anywhere (then it repeats per robot)."""
    if isinstance(node, ast.Subject):
        return node.is_each
    if isinstance(node, tuple):
        return any(_mentions_each(x) for x in node)
    fields_ = getattr(node, "__dataclass_fields__", None)
    if fields_ is None:
        return False
    return any(_mentions_each(getattr(node, f)) for f in fields_ if f != "span")


def _split_conjunction(e: ast.LExpr) -> list[ast.LExpr]:
    """Top-level `&` of temporal parts (`[]a & []b`) become separate formulas."""
    if isinstance(e, ast.LBinary) and e.op == "&" and _is_temporal(e.lhs) and _is_temporal(e.rhs):
        return _split_conjunction(e.lhs) + _split_conjunction(e.rhs)
    return [e]


def _is_temporal(e: ast.LExpr) -> bool:
    while isinstance(e, ast.LParen):
        e = e.arg
    return (isinstance(e, ast.LUnary) and e.op in ("[]", "[]<>")) or (
        isinstance(e, ast.LBinary) and e.op == "&" and _is_temporal(e.lhs) and _is_temporal(e.rhs))


def _unparen(e: ast.LExpr, op: str):
    while isinstance(e, ast.LParen):
        e = e.arg
    return e if isinstance(e, ast.LUnary) and e.op == op else None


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


def _reachable(graph: dict[str, tuple[str, ...]], start: list[str], avoid: set[str]) -> set[str]:
    """The regions reachable from `start` without entering `avoid`."""
    seen, todo = set(start), list(start)
    while todo:
        for n in graph.get(todo.pop(), ()):
            if n not in seen and n not in avoid:
                seen.add(n)
                todo.append(n)
    return seen
