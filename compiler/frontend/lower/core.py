"""The core of the lowering: `_Lowerer`, which combines the mixins of the submodules by concern, with
its state (`__init__`), the diagnostics helpers, the formula sections and the resulting `Spec`."""

from __future__ import annotations

from itertools import combinations
from pathlib import Path
from typing import TYPE_CHECKING, Iterable

from .. import ast
from ...diagnostics import Diagnostic, Label, Reporter, Source, Span, known_names_help
from ...ir import (ActionPair, Eq, Expr, Formula, Implies, Motion, PairDeadlock, Provenance, RobotMotion, Spec,
                   Var, Variable, conj, neg, section_problems)
from ....runtime.workspace import Workspace
from ....stdlib import models
from .checks import _ChecksMixin
from .ltl import _LtlMixin
from .names import _NamesMixin
from .sentences import _SentencesMixin
from .symbols import _Decl, _Symbols, _SymbolsMixin, _span

if TYPE_CHECKING:
    from . import LowerOptions


class _Lowerer(_SymbolsMixin, _NamesMixin, _SentencesMixin, _LtlMixin, _ChecksMixin):
    """The lowering of one mission; the mixins' methods share the state set up here."""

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

    # ---------------------------------------------------------------- result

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
