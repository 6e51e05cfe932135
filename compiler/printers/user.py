"""IR expressions in the user's notation: RML raw-LTL syntax with robots and regions by name.

`R.region = X` prints as `R in X`, `R.target = X` as `R to X`; other names print as they are.
Used by the language reference, explanations and error messages, not for machine round trips
(the canonical `.ltl` format is in `ltl.py`).

>>> from rmc.compiler.ir import Eq, Implies, Next, Var
>>> print(to_user(Implies(Var("alarm"), Next(Eq("nao1.target", "hall")))))
alarm -> next(nao1 to hall)
"""

from __future__ import annotations

from ..ir import And, Const, Eq, Expr, Iff, Implies, Next, Not, Or, Var

_PREC = {Iff: 1, Implies: 2, Or: 3, And: 4, Not: 5}


def _atom(e: Expr) -> str:
    if isinstance(e, Const):
        return "true" if e.value else "false"
    if isinstance(e, Var):
        return e.name
    assert isinstance(e, Eq), e
    robot, _, kind = e.name.rpartition(".")
    if kind == "region" and robot:
        return f"{robot} in {e.value}"
    if kind == "target" and robot:
        return f"{robot} to {e.value}"
    return f"{e.name} = {e.value}"


def to_user(e: Expr, context: int = 0) -> str:
    """Text of `e`; parentheses only where precedence needs them (and around `R in X` under `!`)."""
    if isinstance(e, (Const, Var, Eq)):
        return _atom(e)
    if isinstance(e, Next):
        return f"next({to_user(e.arg)})"
    prec = _PREC[type(e)]
    if isinstance(e, Not):
        inner = to_user(e.arg, prec)
        text = "!" + (f"({inner})" if isinstance(e.arg, Eq) else inner)
    elif isinstance(e, (And, Or)):
        op = " & " if isinstance(e, And) else " | "
        text = op.join(to_user(a, prec + 1) for a in e.args)
    elif isinstance(e, Implies):  # right-associative
        text = to_user(e.lhs, prec + 1) + " -> " + to_user(e.rhs, prec)
    else:
        text = to_user(e.lhs, prec + 1) + " <-> " + to_user(e.rhs, prec + 1)
    return f"({text})" if prec < context else text
