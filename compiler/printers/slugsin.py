"""The `.slugsin` printer: a Spec in the input format of the slugs GR(1) synthesizer.

Sections `[INPUT] [OUTPUT] [ENV_INIT] [SYS_INIT] [ENV_TRANS] [SYS_TRANS] [ENV_LIVENESS]
[SYS_LIVENESS]` are always printed, in this order (an empty liveness section means `1` to slugs).
Enumerations become their bits (`rmc.compiler.encoding`) and their domain constraints are added.
Each formula is one line in prefix notation over `! & | ^ 1 0`: `next` is pushed down to the
variables (`x'`); n-ary `&`/`|` nest to the right (`& a & b c`), an And directly inside an And
joining its chain; `a -> b` is `| ! a b`, `a <-> b` is `! ^ a b` and `!(a <-> b)` is `^ a b`.
Sub-formulas shared by identity (a DAG, as read from a slugsin file that uses memory) are written
once with slugs's memory `$ N ...` / `? i`; formulas built as trees print plain. Provenance goes
in a `#` comment line above its formula (slugs accepts comments only at the start of a line).

>>> from rmc.compiler.ir import Spec, Variable, Formula, Implies, Next, Var, ENV, SYS
>>> spec = Spec("s", (Variable("a", ENV), Variable("b", SYS)),
...             sys_safety=(Formula(Implies(Var("a"), Next(Var("b")))),))
>>> print(print_slugsin(spec, comments=False))
[INPUT]
a
<BLANKLINE>
[OUTPUT]
b
<BLANKLINE>
[ENV_INIT]
<BLANKLINE>
[SYS_INIT]
<BLANKLINE>
[ENV_TRANS]
<BLANKLINE>
[SYS_TRANS]
| ! a b'
<BLANKLINE>
[ENV_LIVENESS]
<BLANKLINE>
[SYS_LIVENESS]
<BLANKLINE>
"""

from __future__ import annotations

from ..diagnostics import Diagnostic, DiagnosticError
from ..encoding import encode_spec
from ..ir import And, Const, Eq, Expr, Formula, Iff, Implies, Next, Not, Or, Spec, Var
from .ltl import provenance_text

HEADERS = (
    ("env_init", "[ENV_INIT]"),
    ("sys_init", "[SYS_INIT]"),
    ("env_safety", "[ENV_TRANS]"),
    ("sys_safety", "[SYS_TRANS]"),
    ("env_liveness", "[ENV_LIVENESS]"),
    ("sys_liveness", "[SYS_LIVENESS]"),
)
OPERATORS = frozenset({"!", "&", "|", "^", "$", "?", "1", "0"})
SPACE = " \t\n\v\f\r"  # what slugs (C++ `>>`, boost::trim) treats as white space


def print_slugsin(spec: Spec, *, comments: bool = True) -> str:
    """The spec in slugs's input format (deterministic; `comments=False` drops all `#` lines)."""
    bits = encode_spec(spec)
    _check_names(bits)
    out: list[str] = []
    if comments:
        out.append(_comment(f"rmc spec {spec.name}"))
        if spec.passes:
            out.append(_comment("passes: " + ", ".join(spec.passes)))
    out.append("[INPUT]")
    out.extend(v.name for v in bits.inputs)
    out.extend(["", "[OUTPUT]"])
    out.extend(v.name for v in bits.outputs)
    for section, header in HEADERS:
        out.extend(["", header])
        for f in bits.section(section):
            if comments:
                note = provenance_text(f.provenance)
                if note:
                    out.append(_comment(note))
            out.append(prefix(f.expr, what=f))
    return "\n".join(out) + "\n"


def _comment(text: str) -> str:
    return "# " + " ".join(text.split())


def _check_names(spec: Spec) -> None:
    names = {v.name for v in spec.variables}
    for v in spec.variables:
        n = v.name
        problem = None
        if not n:
            problem = "is empty"
        elif any(c in SPACE for c in n):
            problem = "contains white space"
        elif n in OPERATORS:
            problem = "is a slugs operator"
        elif n[0] in "#[":
            problem = f"starts with `{n[0]}`"
        elif n.endswith("'") and n[:-1] in names:
            problem = f"clashes with the next-state copy of `{n[:-1]}`"
        if problem:
            raise DiagnosticError(Diagnostic.error(
                "E0721", f"variable `{n}` cannot be written in slugsin: its name {problem}",
                help="slugs reads a variable name as one token that is not an operator"))


def _parts(node: Expr, primed: bool, what: Formula, refs: dict[int, int]) -> tuple[list, int]:
    """The token sequence of one node (strings are tokens, (Expr, primed) pairs are children) and
    its own token count."""
    if isinstance(node, Var):
        return [node.name + "'" if primed else node.name], 1
    if isinstance(node, Const):
        return ["1" if node.value else "0"], 1
    if isinstance(node, Next):
        if primed:
            where = what.provenance.span
            raise DiagnosticError(Diagnostic.error(
                "E0722", "cannot print a nested `next` in slugsin"
                + (f" (formula from {where.location()})" if where else ""),
                help="slugs formulas relate the current state and the next one only"))
        return [(node.arg, True)], 0
    if isinstance(node, Not):
        if isinstance(node.arg, Iff):
            return ["^", (node.arg.lhs, primed), (node.arg.rhs, primed)], 1
        return ["!", (node.arg, primed)], 1
    if isinstance(node, (And, Or)):
        op, unit = ("&", "1") if isinstance(node, And) else ("|", "0")
        args: list[Expr] = []
        todo = list(reversed(node.args))
        while todo:  # an And directly under an And (used nowhere else) joins its chain
            x = todo.pop()
            if type(x) is type(node) and refs[id(x)] == 1:
                todo.extend(reversed(x.args))
            else:
                args.append(x)
        if not args:
            return [unit], 1
        seq: list = []
        for a in args[:-1]:
            seq += [op, (a, primed)]
        seq.append((args[-1], primed))
        return seq, len(args) - 1
    if isinstance(node, Implies):
        return ["|", "!", (node.lhs, primed), (node.rhs, primed)], 2
    if isinstance(node, Iff):
        return ["!", "^", (node.lhs, primed), (node.rhs, primed)], 2
    assert not isinstance(node, Eq), f"enumeration left after encoding: {node}"
    raise AssertionError(f"unknown expression node {node!r}")


def prefix(expr: Expr, what: Formula | None = None) -> str:
    """One Boolean formula in slugs prefix notation, with `$`/`?` memory for shared sub-formulas.

    A sub-formula is shared when the same object (with the same primedness) is reached twice and
    writing it takes more than the two tokens of `? i`.
    """
    what = what or Formula(expr)
    parents: dict[int, int] = {id(expr): 1}
    seen, todo = {id(expr)}, [expr]
    while todo:
        for c in todo.pop().children():
            parents[id(c)] = parents.get(id(c), 0) + 1
            if id(c) not in seen:
                seen.add(id(c))
                todo.append(c)
    root = (id(expr), False)
    parts: dict[tuple[int, bool], list] = {}
    refs: dict[tuple[int, bool], int] = {root: 1}
    order: list[tuple[int, bool]] = []  # post-order: children first
    own: dict[tuple[int, bool], int] = {}
    stack: list[tuple[Expr, bool, bool]] = [(expr, False, False)]
    while stack:
        node, primed, ready = stack.pop()
        key = (id(node), primed)
        if ready:
            order.append(key)
            continue
        if key in parts:
            continue
        seq, own[key] = _parts(node, primed, what, parents)
        parts[key] = seq = [item if isinstance(item, str) else ((id(item[0]), item[1]), item)
                            for item in seq]
        stack.append((node, primed, True))
        for item in reversed(seq):
            if not isinstance(item, str):
                child, (child_node, child_primed) = item
                refs[child] = refs.get(child, 0) + 1
                if child not in parts:  # may be pushed twice; expanded once, at the first pop
                    stack.append((child_node, child_primed, False))
    size: dict[tuple[int, bool], int] = {}
    index: dict[tuple[int, bool], int] = {}
    for key in order:
        total = own[key]
        for item in parts[key]:
            if not isinstance(item, str):
                total += 2 if item[0] in index else size[item[0]]
        size[key] = total
        if key != root and refs[key] > 1 and total > 2:
            index[key] = len(index)
    out: list[str] = []
    if index:
        out += ["$", str(len(index) + 1)]
        for key in index:
            _emit(key, parts, index, out)
    _emit(root, parts, index, out)
    return " ".join(out)


def _emit(key: tuple[int, bool], parts: dict, index: dict, out: list[str]) -> None:
    """Append the tokens of `key` (expanded at the top, shared children as `? i`)."""
    stack: list = [(key, True)]
    while stack:
        item = stack.pop()
        if isinstance(item, str):
            out.append(item)
            continue
        k, top = item
        if not top and k in index:
            out += ["?", str(index[k])]
            continue
        for p in reversed(parts[k]):
            stack.append(p if isinstance(p, str) else (p[0], False))
