"""Names in sentences: robots, regions, groups, sensors, actions and deadlock inputs resolved against
the declarations."""

from __future__ import annotations

from typing import Iterable

from .. import ast
from .sentences import _Abort, _Ctx


class _NamesMixin:
    """Resolving the names a sentence mentions (a mixin of `_Lowerer`)."""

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
