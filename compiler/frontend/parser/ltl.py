"""Reader of the canonical LTL text of a Spec (grammar `rmc/grammar/ltl.lark`, printer
`rmc.compiler.printers.ltl`).

`read_ltl(print_ltl(spec)) == spec`, motion metadata and passes included; provenance is not read
back from the `#` comments: each formula's provenance is its span in the text being read.
Diagnostics: E0701 syntax (also a quoted name with a malformed escape, or with an escape of half a
surrogate pair, which is not text), E0702 unknown variable or value (or a Boolean used as an
enumeration and vice versa), E0703 formula not allowed in its section (`ir.section_problems`, or the
wrong `[]` / `[]<>` wrapper), E0704 variable or value declared twice.

>>> spec = read_ltl("spec s\\ninput a\\noutput b : {u, v}\\nsys safety:\\n  [](a -> next(b = v))\\n")
>>> spec.sys_safety[0].expr
Implies(lhs=Var(name='a'), rhs=Next(arg=Eq(name='b', value='v')))
"""

from __future__ import annotations

import json
from functools import lru_cache
from typing import Mapping

from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from ...diagnostics import Diagnostic, DiagnosticError, Label, Source, Span, known_names_help
from ...ir import (ENV, FALSE, SYS, TRUE, ActionPair, And, Eq, Expr, Formula, Iff, Implies, Motion,
                   Next, Not, Or, PairDeadlock, Provenance, RobotMotion, Spec, Var, Variable, section_problems)

WRAPPER = {"init": None, "safety": "always", "liveness": "always_eventually"}
WRAPPER_TEXT = {None: "a formula without `[]`", "always": "`[](...)`", "always_eventually": "`[]<>(...)`"}
WRAPPER_HELP = {"init": "initial conditions are written without `[]`, e.g. `a & !b`",
                "safety": "safety formulas are written `[](...)`",
                "liveness": "liveness formulas are written `[]<>(...)`"}


@lru_cache(maxsize=1)
def parser() -> Lark:
    return Lark.open_from_package("rmc.grammar", "ltl.lark", parser="lalr", lexer="contextual",
                                  propagate_positions=True, maybe_placeholders=False)


def read_ltl(source: Source | str, path: str = "<ltl>") -> Spec:
    """A Spec from its canonical LTL text (a `Source`, or a string named `path`)."""
    if isinstance(source, str):
        source = Source(path, source)
    text = source.text if source.text.endswith("\n") else source.text + "\n"
    try:
        tree = parser().parse(text)
    except UnexpectedInput as e:
        raise DiagnosticError(_syntax_error(source, e)) from None
    bad = _bad_strings(source, tree)
    if bad:
        raise DiagnosticError(bad)
    return _Builder(source).spec(tree)


def read_ltl_file(path) -> Spec:
    from pathlib import Path

    from ..sources import read_source

    return read_ltl(read_source(Path(path), what="LTL spec file"))


# ------------------------------------------------------------------------------- syntax errors

_TOKEN_WORDS = {"_NL": "end of line", "$END": "end of file", "IDENT": "a name", "STRING": "a quoted name"}


def _describe(terminal: str) -> str:
    if terminal in _TOKEN_WORDS:
        return _TOKEN_WORDS[terminal]
    try:
        pattern = parser().get_terminal(terminal).pattern
    except KeyError:
        return terminal
    return f"`{pattern.value}`" if pattern.type == "str" else terminal


def _syntax_error(source: Source, e: UnexpectedInput) -> Diagnostic:
    length = len(source.text)
    pos = min(getattr(e, "pos_in_stream", None) or 0, length)
    width = 1
    help = None
    if isinstance(e, UnexpectedToken):
        tok = e.token
        if tok.type in ("_NL", "$END"):
            pos = min(tok.start_pos if tok.start_pos is not None else length, length)
            found = "end of line" if tok.type == "_NL" and pos < length else "end of file"
        else:
            pos, width, found = tok.start_pos, max(1, len(tok.value)), f"`{tok.value}`"
        message = f"unexpected {found}"
        expected = sorted({_describe(t) for t in (e.accepts or e.expected)
                           if t != "COMMENT" and not t.startswith("__IGNORE")})
        if expected:
            help = "expected " + (expected[0] if len(expected) == 1 else
                                  "one of " + ", ".join(expected))
        if tok.type != "$END" and tok.value == "<->":
            help = "`<->` does not chain: add parentheses, e.g. `(a <-> b) <-> c`"
    elif isinstance(e, UnexpectedCharacters):
        ch = source.text[pos] if pos < length else ""
        message = f"unexpected character `{ch}`"
        help = "names that are not identifiers are written in double quotes, e.g. `\"my name\"`"
    elif isinstance(e, UnexpectedEOF):
        message, pos = "unexpected end of file", length
    else:  # pragma: no cover - lark has no other kinds
        message = str(e).splitlines()[0]
    start = max(0, min(pos, length))
    return Diagnostic.error("E0701", message, Label(source.span(start, start + width), "here"), help=help)


def _bad_strings(source: Source, tree: Tree) -> list[Diagnostic]:
    """E0701 for quoted names that are not text: a malformed escape (`"\\x"`, `"\\u12"`), or an
    escape of half a surrogate pair (`"\\udc80"`), which no file, terminal or printer can hold."""
    found = []
    strings = (c for t in tree.iter_subtrees_topdown() for c in t.children
               if isinstance(c, Token) and c.type == "STRING")
    for tok in strings:
        start = tok.start_pos
        try:
            value = json.loads(tok.value)
        except json.JSONDecodeError as e:
            at = start + min(e.pos, len(tok.value) - 1)
            found.append(Diagnostic.error(
                "E0701", "malformed escape in a quoted name", Label(source.span(at, at + 1), "here"),
                help='the escapes are those of JSON: `\\"`, `\\\\`, `\\n`, `\\t`, `\\uXXXX`, ...'))
            continue
        lone = next((ch for ch in value if 0xD800 <= ord(ch) <= 0xDFFF), None)
        if lone is not None:
            found.append(Diagnostic.error(
                "E0701", f"a quoted name holds half a surrogate pair (`\\u{ord(lone):04x}`), which is not "
                         "a character", Label(source.span(start, tok.end_pos), "not valid text"),
                help="write the character itself, or both halves of its pair (`\\ud83d\\ude00`)"))
    return found


# -------------------------------------------------------------------------------------- building

def _name(tok: Token) -> str:
    return json.loads(tok.value) if tok.type == "STRING" else tok.value


class _Builder:
    def __init__(self, source: Source):
        self.source = source
        self.diagnostics: list[Diagnostic] = []
        self.variables: dict[str, Variable] = {}

    def span(self, node: Tree | Token) -> Span:
        if isinstance(node, Token):
            return self.source.span(node.start_pos, node.end_pos)
        return self.source.span(node.meta.start_pos, node.meta.end_pos)

    def error(self, code: str, message: str, node, label: str = "", help: str | None = None,
              extra: tuple[Label, ...] = ()) -> None:
        self.diagnostics.append(Diagnostic.error(code, message, Label(self.span(node), label), *extra,
                                                 help=help))

    def spec(self, tree: Tree) -> Spec:
        name = _name(tree.children[0])
        passes: tuple[str, ...] = ()
        motion = Motion()
        sections: dict[str, list[Formula]] = {}
        declared_at: dict[str, Token] = {}
        pending: list[Tree] = []
        for item in tree.children[1:]:
            if item.data == "passes":
                passes = tuple(_name(t) for t in item.children)
            elif item.data in ("input", "output"):
                self.declare(item, declared_at)
            elif item.data == "motion":
                motion = self.motion(item)
            else:
                pending.append(item)
        skeleton = Spec(name, tuple(self.variables.values()))
        for item in pending:
            head = item.children[0]
            owner, kind = (t.value for t in head.children)
            section = f"{owner}_{kind}"
            for formula in item.children[1:]:
                f = self.formula(formula, section, kind, skeleton.variable_table)
                if f is not None:
                    sections.setdefault(section, []).append(f)
        if self.diagnostics:
            raise DiagnosticError(self.diagnostics)
        return Spec(name, skeleton.variables, motion=motion, passes=passes,
                    **{s: tuple(fs) for s, fs in sections.items()})

    def declare(self, item: Tree, declared_at: dict[str, Token]) -> None:
        tok = item.children[0]
        name = _name(tok)
        domain = None
        if len(item.children) > 1:
            values: dict[str, Token] = {}
            for v in item.children[1].children:
                value = _name(v)
                if value in values:
                    self.error("E0704", f"value `{value}` is listed twice", v, "listed again",
                               extra=(Label(self.span(values[value]), "first listed here"),))
                values.setdefault(value, v)
            domain = tuple(values)
        if name in declared_at:
            self.error("E0704", f"variable `{name}` is declared twice", tok, "declared again",
                       extra=(Label(self.span(declared_at[name]), "first declared here"),))
            return
        declared_at[name] = tok
        self.variables[name] = Variable(name, ENV if item.data == "input" else SYS, domain)

    def motion(self, item: Tree) -> Motion:
        robots, actions, pairs, regions, adjacency = [], [], [], (), []
        for entry in item.children:
            if entry.data == "robot":
                names = [_name(t) for t in entry.children if not isinstance(t, Tree)]
                extra = {t.data: tuple(_name(c) for c in t.children) for t in entry.children if isinstance(t, Tree)}
                blocked = extra.get("robot_blocked", (None,))[0]
                robots.append(RobotMotion(*names, blocked, extra.get("robot_memory", ())))
                continue
            names = tuple(_name(t) for t in entry.children)
            if entry.data == "action":
                actions.append(ActionPair(*names))
            elif entry.data == "pair":
                pairs.append(PairDeadlock(*names))
            elif entry.data == "regions":
                regions = names
            else:
                adjacency.append((names[0], names[1:]))
        return Motion(tuple(robots), tuple(actions), regions, tuple(adjacency), tuple(pairs))

    def formula(self, node: Tree | Token, section: str, kind: str,
                table: Mapping[str, Variable]) -> Formula | None:
        wrapper = node.data if isinstance(node, Tree) and node.data in WRAPPER_TEXT else None
        if wrapper != WRAPPER[kind]:
            self.error("E0703", f"{WRAPPER_TEXT[wrapper]} cannot stand in section `{section.replace('_', ' ')}`",
                       node, "wrong form for this section",
                       help=WRAPPER_HELP[kind])
            return None
        body = node.children[0] if wrapper else node
        before = len(self.diagnostics)
        expr = self.expr(body)
        if len(self.diagnostics) > before:
            return None
        for problem in section_problems(table, section, expr):
            self.error("E0703", f"formula not allowed in `{section.replace('_', ' ')}`: {problem}", node,
                       "this formula")
        return Formula(expr, Provenance(self.span(node)))

    def expr(self, root: Tree | Token) -> Expr:
        """Build an expression bottom-up without recursion."""
        done: dict[int, Expr] = {}
        stack: list[tuple[Tree | Token, bool]] = [(root, False)]
        while stack:
            node, ready = stack.pop()
            if isinstance(node, Tree) and node.data in ("disj", "conj", "not_", "next_", "iff", "implies") \
                    and not ready:
                stack.append((node, True))
                stack.extend((c, False) for c in node.children)
                continue
            done[id(node)] = self.node(node, [done.get(id(c)) for c in node.children]
                                       if isinstance(node, Tree) else [])
        return done[id(root)]

    def node(self, node: Tree | Token, kids: list[Expr]) -> Expr:
        if isinstance(node, Token):  # a bare name is parsed as a `var` tree; never here
            raise AssertionError(node)
        kind = node.data
        if kind == "true":
            return TRUE
        if kind == "false":
            return FALSE
        if kind == "disj":
            return Or(tuple(kids))
        if kind == "conj":
            return And(tuple(kids))
        if kind == "not_":
            return Not(kids[0])
        if kind == "next_":
            return Next(kids[0])
        if kind == "implies":
            return Implies(kids[0], kids[1])
        if kind == "iff":
            return Iff(kids[0], kids[1])
        if kind == "var":
            tok = node.children[0]
            name = _name(tok)
            v = self.lookup(name, tok)
            if v is not None and not v.is_bool:
                self.error("E0702", f"`{name}` is an enumeration, not a Boolean", tok, "used as a Boolean",
                           help=f"compare it with a value, e.g. `{name} = {v.domain[0]}`")
            return Var(name)
        if kind == "eq":
            tok, value_tok = node.children
            name, value = _name(tok), _name(value_tok)
            v = self.lookup(name, tok)
            if v is not None and v.is_bool:
                self.error("E0702", f"`{name}` is a Boolean, not an enumeration", value_tok,
                           "compared with a value", help=f"write `{name}` or `!{name}`")
            elif v is not None and value not in v.domain:
                self.error("E0702", f"`{value}` is not a value of `{name}`", value_tok, "unknown value",
                           help=known_names_help("value", value, v.domain))
            return Eq(name, value)
        raise AssertionError(f"unexpected parse tree node {kind}")

    def lookup(self, name: str, tok: Token) -> Variable | None:
        v = self.variables.get(name)
        if v is None:
            self.error("E0702", f"unknown variable `{name}`", tok, "not declared",
                       help=known_names_help("variable", name, self.variables))
        return v
