"""Sentences: the conditions and sentence forms of the language lowered to formulas, with the
sentence context (`_Ctx`) and the abort of one sentence (`_Abort`)."""

from __future__ import annotations

from dataclasses import dataclass

from .. import ast
from ...ir import FALSE, SYS, TRUE, Eq, Expr, Iff, Implies, Next, Var, conj, disj, free_vars, neg, nxt
from .symbols import _span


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


class _SentencesMixin:
    """Lowering conditions and sentences (a mixin of `_Lowerer`)."""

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
