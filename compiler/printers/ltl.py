"""The canonical LTL text of a Spec (grammar: `rmc/grammar/ltl.lark`; reader: `rmc.compiler.frontend.parser.ltl`).

Layout: `spec NAME`, an optional `passes` line, one `input`/`output` line per variable (an
enumeration lists its values), an optional `motion:` block, then the non-empty sections in the
order of `ir.SECTIONS`, one formula per line: init formulas bare, safety as `[](...)`, liveness as
`[]<>(...)`. Expressions use `! & | -> <->` (that precedence, `->` right associative, `<->` not
associative), `next(...)`, `true`, `false`, `x = v`; n-ary `&`/`|` print flat, and parentheses appear
only where needed, plus around `x = v` under `!` (`!(x = v)`, for legibility), so that nesting is
kept exactly (`(a & b) & c` stays a nested And). Names that are keywords or not identifiers
(`[A-Za-z0-9_][A-Za-z0-9_.@]*`, inner `-` allowed) are double-quoted with JSON escapes.
Provenance is a trailing `# location (origin) note` comment, ignored by the reader. Formulas
are printed as trees: a DAG read from slugsin memory (`$`/`?`) comes out expanded.

The reader restores everything but provenance: `read_ltl(print_ltl(s)) == s` for every Spec whose
And/Or nodes have at least two arguments (`And(())` prints as `true`, `And((a,))` as `a`).

>>> from rmc.compiler.ir import Var, Eq, Not, And, Or, Implies, Next
>>> format_expr(Implies(And((Var("a"), Or((Var("b"), Not(Eq("x", "v")))))), Next(Var("c"))))
'a & (b | !(x = v)) -> next(c)'
"""

from __future__ import annotations

import json
import re

from ..ir import (SECTION_TITLES, And, Const, Eq, Expr, Iff, Implies, Next, Not, Or, Provenance,
                  Spec, Var)

IDENT = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.@]*(?:-[A-Za-z0-9_.@]+)*")
KEYWORDS = frozenset({
    "spec", "passes", "input", "output", "motion", "robot", "region", "target", "action",
    "activation", "completion", "regions", "adjacent", "blocked", "memory", "pair", "env", "sys", "init", "safety", "liveness",
    "next", "true", "false",
})
COMMENT_COLUMN = 48

_IFF, _IMP, _OR, _AND, _NOT, _ATOM = range(1, 7)


def format_name(name: str) -> str:
    """A name as written in LTL text: bare when it is a plain identifier, else quoted."""
    if IDENT.fullmatch(name) and name not in KEYWORDS:
        return name
    return json.dumps(name, ensure_ascii=False)


def _unwrap(e: Expr) -> Expr:
    while isinstance(e, (And, Or)) and len(e.args) <= 1:
        e = e.args[0] if e.args else Const(isinstance(e, And))
    return e


def _level(e: Expr) -> int:
    if isinstance(e, Iff):
        return _IFF
    if isinstance(e, Implies):
        return _IMP
    if isinstance(e, Or):
        return _OR
    if isinstance(e, And):
        return _AND
    if isinstance(e, (Not, Eq)):  # Eq ranks below `!` so that `!(x = v)` keeps its parentheses
        return _NOT
    return _ATOM


def format_expr(expr: Expr) -> str:
    """Canonical text of an expression (iterative: formulas can be deep)."""
    out: list[str] = []
    stack: list = [(expr, 0)]
    while stack:
        item = stack.pop()
        if isinstance(item, str):
            out.append(item)
            continue
        e, need = item
        e = _unwrap(e)
        if _level(e) < need:
            stack += [")", (e, 0), "("]
            continue
        if isinstance(e, Const):
            out.append("true" if e.value else "false")
        elif isinstance(e, Var):
            out.append(format_name(e.name))
        elif isinstance(e, Eq):
            out.append(f"{format_name(e.name)} = {format_name(e.value)}")
        elif isinstance(e, Not):
            stack += [(e.arg, _ATOM if isinstance(_unwrap(e.arg), Eq) else _NOT), "!"]
        elif isinstance(e, Next):
            stack += [")", (e.arg, 0), "next("]
        elif isinstance(e, (And, Or)):
            op, need_arg = (" & ", _NOT) if isinstance(e, And) else (" | ", _AND)
            pieces: list = []
            for a in e.args:
                pieces += [(a, need_arg), op]
            stack += reversed(pieces[:-1])
        elif isinstance(e, Implies):
            stack += [(e.rhs, _IMP), " -> ", (e.lhs, _OR)]
        elif isinstance(e, Iff):
            stack += [(e.rhs, _IMP), " <-> ", (e.lhs, _IMP)]
        else:
            raise AssertionError(f"unknown expression node {e!r}")
    return "".join(out)


def provenance_text(p: Provenance) -> str:
    """`file:line:col (origin) note` (empty for a source formula without span or note)."""
    parts = []
    if p.span is not None:
        parts.append(p.span.location())
    if p.span is not None or p.origin != "source" or p.note:
        parts.append(f"({p.origin})")
    if p.note:
        parts.append(p.note)
    return " ".join(" ".join(parts).split())


def _names(names) -> str:
    return ", ".join(format_name(n) for n in names)


def print_ltl(spec: Spec, *, comments: bool = True) -> str:
    """The spec as canonical LTL text (deterministic; `comments=False` drops provenance)."""
    out = [f"spec {format_name(spec.name)}"]
    if spec.passes:
        out.append(f"passes {_names(spec.passes)}")
    for v in spec.variables:
        kind = "input" if v.owner == "env" else "output"
        domain = "" if v.domain is None else " : {" + _names(v.domain) + "}"
        out.append(f"{kind} {format_name(v.name)}{domain}")
    m = spec.motion
    if m.robots or m.actions or m.pairs or m.regions or m.adjacency:
        out.append("motion:")
        for r in m.robots:
            line = f"  robot {format_name(r.name)} : region {format_name(r.region)}, target {format_name(r.target)}"
            if r.blocked is not None:
                line += f", blocked {format_name(r.blocked)}"
            if r.memory:
                line += f", memory {_names(r.memory)}"
            out.append(line)
        for a in m.actions:
            out.append(f"  action {format_name(a.name)} : activation {format_name(a.activation)}, "
                       f"completion {format_name(a.completion)}")
        for p in m.pairs:
            out.append(f"  pair {format_name(p.first)}, {format_name(p.second)} : blocked {format_name(p.blocked)}")
        if m.regions:
            out.append(f"  regions : {_names(m.regions)}")
        for region, neighbours in m.adjacency:
            out.append(f"  adjacent {format_name(region)} :" + (f" {_names(neighbours)}" if neighbours else ""))
    for section, formulas in spec.sections():
        if not formulas:
            continue
        out.append(f"{SECTION_TITLES[section]}:")
        for f in formulas:
            text = format_expr(f.expr)
            if section.endswith("safety"):
                text = f"[]({text})"
            elif section.endswith("liveness"):
                text = f"[]<>({text})"
            line = "  " + text
            note = provenance_text(f.provenance) if comments else ""
            if note:
                line = f"{line.ljust(COMMENT_COLUMN)}  # {note}"
            out.append(line)
    return "\n".join(out) + "\n"
