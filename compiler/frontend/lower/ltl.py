"""Raw LTL: the `ltl` sentences, checked for the GR(1) form of their section and lowered to
formulas."""

from __future__ import annotations

from .. import ast
from ...diagnostics import known_names_help
from ...ir import ENV, FALSE, TRUE, Eq, Expr, Iff, Implies, Next, Var, conj, disj, neg
from .sentences import _Abort


class _LtlMixin:
    """Lowering raw `ltl` sentences (a mixin of `_Lowerer`)."""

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
