"""Binary encoding of enumerations into Boolean bits (shared by the printers and the BDD synthesizer).

An enumeration with k values uses ⌈log2 k⌉ bits (at least one); value number i is the bit vector of
i, bit 0 least significant. Bits are named like the integer variables of slugs's structured input:
`name@0.0.MAX` for bit 0 (MAX = k - 1), then `name@1`, `name@2`, ... Booleans keep their name.
When k is not a power of two the bit vectors k..2^n-1 encode nothing: the *domain constraint*
(index <= MAX) is assumed by the environment for its variables (env init, and next in env safety)
and guaranteed by the system for its own (sys init, and next in sys safety).

>>> x = Variable("x", ENV, ("a", "b", "c"))
>>> bit_names(x)
('x@0.0.2', 'x@1')
>>> spec = Spec("s", (x,))
>>> encode_expr(Eq("x", "b"), spec)
And(args=(Var(name='x@0.0.2'), Not(arg=Var(name='x@1'))))
>>> domain_constraint(x)
Or(args=(Not(arg=Var(name='x@1')), Not(arg=Var(name='x@0.0.2'))))
>>> decode(x, {"x@0.0.2": False, "x@1": True})
'c'
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable, Mapping

from .diagnostics import Diagnostic, DiagnosticError
from .ir import (ENV, TRUE, And, Const, Eq, Expr, Formula, Iff, Implies, Next, Not, Or,
                 Provenance, Spec, Var, Variable, fold)

ORIGIN = "encoding"


def bit_names(var: Variable) -> tuple[str, ...]:
    """The Boolean variables that stand for `var`, bit 0 first."""
    if var.is_bool:
        return (var.name,)
    first = f"{var.name}@0.0.{len(var.domain) - 1}"
    return (first,) + tuple(f"{var.name}@{i}" for i in range(1, var.bits))


def value_bits(var: Variable, value: str) -> tuple[bool, ...]:
    """The bit vector of one value, bit 0 first."""
    i = var.index(value)
    return tuple(bool(i >> j & 1) for j in range(var.bits))


def eq_bits(var: Variable, value: str) -> Expr:
    """`var = value` as a conjunction of bit literals (bit 0 first; a single literal for 1 bit)."""
    literals = [Var(b) if on else Not(Var(b)) for b, on in zip(bit_names(var), value_bits(var, value))]
    return literals[0] if len(literals) == 1 else And(tuple(literals))


def domain_constraint(var: Variable) -> Expr | None:
    """`index(var) <= k - 1` over the bits (most significant first); None when all codes are values."""
    if var.is_bool or len(var.domain) == 1 << var.bits:
        return None
    bits = bit_names(var)
    top = len(var.domain) - 1
    # Build "bits[j..0] <= top[j..0]" from bit 0 upwards: at a 1 of `top` the bit may be 0 or the
    # rest must fit; at a 0 the bit must be 0 and the rest must fit.
    rest: Expr = TRUE
    for j in range(var.bits):
        literal = Not(Var(bits[j]))
        if top >> j & 1:
            rest = TRUE if rest == TRUE else _flat(Or, literal, rest)
        else:
            rest = literal if rest == TRUE else _flat(And, literal, rest)
    assert rest != TRUE, var
    return rest


def _flat(kind: type, first: Expr, rest: Expr) -> Expr:
    return kind((first,) + rest.args) if isinstance(rest, kind) else kind((first, rest))


def map_leaves(expr: Expr, leaf: Callable[[Expr], Expr]) -> Expr:
    """Rebuild `expr` with each Const/Var/Eq replaced by `leaf(node)` (`ir.fold`: sub-expressions
    shared by identity stay shared)."""
    def visit(node: Expr, _primed: bool, kids: list[Expr]) -> Expr:
        if not kids and not isinstance(node, (And, Or)):
            return leaf(node)
        return _REBUILD[type(node)](node, kids)

    return fold(expr, visit)


_REBUILD: dict[type, Callable[[Expr, list[Expr]], Expr]] = {
    Not: lambda n, k: Not(k[0]),
    Next: lambda n, k: Next(k[0]),
    And: lambda n, k: And(tuple(k)),
    Or: lambda n, k: Or(tuple(k)),
    Implies: lambda n, k: Implies(k[0], k[1]),
    Iff: lambda n, k: Iff(k[0], k[1]),
}


def encode_expr(expr: Expr, spec: Spec) -> Expr:
    """`expr` over the bits of `spec`'s variables: each `x = v` becomes a conjunction of literals."""
    variables = {v.name: v for v in spec.variables}

    def leaf(node: Expr) -> Expr:
        if isinstance(node, Eq):
            return eq_bits(variables[node.name], node.value)
        assert isinstance(node, (Const, Var)), node
        assert isinstance(node, Const) or variables[node.name].is_bool, node
        return node

    return map_leaves(expr, leaf)


def encode_spec(spec: Spec) -> Spec:
    """`spec` over Booleans only: bits for enumerations, domain constraints appended to the sections.

    Motion metadata and the pass list are kept unchanged.
    """
    variables: list[Variable] = []
    for v in spec.variables:
        variables.extend(Variable(b, v.owner) for b in bit_names(v))
    names = [v.name for v in variables]
    if len(set(names)) != len(names):
        clash = sorted({n for n in names if names.count(n) > 1})
        raise DiagnosticError(Diagnostic.error(
            "E0720", f"the binary encoding of enumerations clashes with variable `{clash[0]}`",
            help="rename the Boolean variable: names `x@i` and `x@0.0.N` stand for the bits of "
                 "enumeration `x`"))
    added: dict[str, list[Formula]] = {s: [] for s in ("env_init", "env_safety", "sys_init", "sys_safety")}
    for v in spec.variables:
        constraint = domain_constraint(v)
        if constraint is None:
            continue
        side = "env" if v.owner == ENV else "sys"
        k = len(v.domain)
        prov = Provenance(None, ORIGIN, f"`{v.name}` takes " + ("its only value" if k == 1 else f"one of its {k} values"))
        added[f"{side}_init"].append(Formula(constraint, prov))
        added[f"{side}_safety"].append(Formula(Next(constraint), prov))
    sections = {name: tuple(Formula(encode_expr(f.expr, spec), f.provenance) for f in formulas)
                + tuple(added.get(name, ())) for name, formulas in spec.sections()}
    return replace(spec, variables=tuple(variables), **sections)


def boolean_spec(spec: Spec) -> Spec:
    """The spec the BDD game is built on: `spec` itself when every variable is Boolean, else its
    binary encoding (`encode_spec`)."""
    return spec if all(v.is_bool for v in spec.variables) else encode_spec(spec)


def encode_valuation(spec: Spec, valuation: Mapping[str, object]) -> dict[str, bool]:
    """Bits of a valuation of `spec`'s variables (Booleans map to bool, enumerations to a value)."""
    bits: dict[str, bool] = {}
    for v in spec.variables:
        if v.is_bool:
            bits[v.name] = bool(valuation[v.name])
        else:
            bits.update(zip(bit_names(v), value_bits(v, valuation[v.name])))
    return bits


def decode(var: Variable, bits: Mapping[str, bool]) -> object:
    """The value of `var` under a valuation of its bits; None for a code outside the domain."""
    names = bit_names(var)
    if var.is_bool:
        return bool(bits[names[0]])
    i = sum(1 << j for j, b in enumerate(names) if bits[b])
    return var.domain[i] if i < len(var.domain) else None


def decode_valuation(spec: Spec, bits: Mapping[str, bool]) -> dict[str, object]:
    """A valuation of `spec`'s variables from one of their bits (see `decode`)."""
    return {v.name: decode(v, bits) for v in spec.variables}


__all__ = ["bit_names", "value_bits", "eq_bits", "domain_constraint", "map_leaves", "encode_expr",
           "encode_spec", "encode_valuation", "decode", "decode_valuation"]
