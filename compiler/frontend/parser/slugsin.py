"""Reader of slugs's `.slugsin` input format into a Spec over Booleans.

Follows slugs's own reader (`GR1Context::init`): lines are trimmed; empty lines and lines starting
with `#` are skipped; `[SECTION]` lines switch sections (which may repeat or be missing); in
`[INPUT]`/`[OUTPUT]` each line declares one variable `x` (and with it `x'`); elsewhere each line is
one formula in prefix notation over `! & | ^ 1 0`, memory `$ N f1 ... fN` (value fN; inside, `? i`
recalls f(i+1)) and variables, `x'` being `next(x)`. Variables must be declared before they are used.
Allowed variables per section (slugs's rules): ENV_INIT current inputs; SYS_INIT current inputs and
outputs; ENV_TRANS everything but next outputs; SYS_TRANS and both liveness sections everything.

IR mapping: `^ a b` is `!(a <-> b)`; `& a & b c` (nested in place) is the n-ary `a & b & c`; a
formula recalled with `? i` is the same Python object as its definition, so formulas that use memory
are DAGs (their tree expansion can be exponential: traverse them memoized by identity, e.g. with
`rmc.compiler.encoding.map_leaves`). Each formula's provenance is the span of its line.

Diagnostics: E0711 syntax (unknown or missing operands, stray tokens, line outside a section),
E0712 undeclared variable, E0713 variable declared twice, E0714 variable not allowed in the section,
E0715 unknown section header.

>>> spec = read_slugsin("[INPUT]\\na\\n[OUTPUT]\\nb\\n[SYS_TRANS]\\n| ! a & b' b\\n", "t.slugsin")
>>> spec.name, [v.name for v in spec.variables], spec.sys_safety[0].expr
('t', ['a', 'b'], Or(args=(Not(arg=Var(name='a')), And(args=(Next(arg=Var(name='b')), Var(name='b'))))))
"""

from __future__ import annotations

import re
import sys
from collections import deque
from pathlib import Path

from ...diagnostics import Diagnostic, DiagnosticError, Label, Source, Span, did_you_mean
from ...ir import ENV, FALSE, SYS, TRUE, And, Expr, Formula, Iff, Next, Not, Or, Provenance, Spec, Var, Variable

SECTION_OF_HEADER = {
    "[INPUT]": "input",
    "[OUTPUT]": "output",
    "[ENV_INIT]": "env_init",
    "[SYS_INIT]": "sys_init",
    "[ENV_TRANS]": "env_safety",
    "[SYS_TRANS]": "sys_safety",
    "[ENV_LIVENESS]": "env_liveness",
    "[SYS_LIVENESS]": "sys_liveness",
}
HEADER_OF_SECTION = {v: k for k, v in SECTION_OF_HEADER.items()}

# (owner, primed) pairs each formula section may mention, as in slugs.
_ALL = frozenset({(ENV, False), (SYS, False), (ENV, True), (SYS, True)})
ALLOWED = {
    "env_init": frozenset({(ENV, False)}),
    "sys_init": frozenset({(ENV, False), (SYS, False)}),
    "env_safety": _ALL - {(SYS, True)},
    "sys_safety": _ALL,
    "env_liveness": _ALL,
    "sys_liveness": _ALL,
}
_WHY = {
    "env_init": "initial assumptions may mention current inputs only",
    "sys_init": "initial guarantees may mention current variables only",
    "env_safety": "environment transitions may not mention next outputs",
}
_ARITY = {"&": 2, "|": 2, "^": 2, "!": 1}
_SKIP = "unknown section"
# White space as slugs (C++ `>>` and boost::trim in the C locale) sees it; not Python's wider set.
SPACE = " \t\n\v\f\r"
_SPACES = re.compile(f"[{re.escape(SPACE)}]+")
_TOKEN = re.compile(f"[^{re.escape(SPACE)}]+")


class _Chain:
    """An n-ary `&`/`|` being built from in-place nesting (mutable; owned by one parent)."""

    __slots__ = ("op", "items")

    def __init__(self, op: str, items: deque):
        self.op = op
        self.items = items


def _final(v: Expr | _Chain) -> Expr:
    if isinstance(v, _Chain):
        return (And if v.op == "&" else Or)(tuple(v.items))
    return v


def _combine(op: str, x: Expr | _Chain, y: Expr | _Chain) -> _Chain:
    """`op x y`, flattening operands that are chains of the same operator (amortized linear)."""
    xc = isinstance(x, _Chain) and x.op == op
    yc = isinstance(y, _Chain) and y.op == op
    if xc and yc:
        if len(x.items) >= len(y.items):
            x.items.extend(y.items)
            return x
        y.items.extendleft(reversed(x.items))
        return y
    if xc:
        x.items.append(_final(y))
        return x
    if yc:
        y.items.appendleft(_final(x))
        return y
    return _Chain(op, deque((_final(x), _final(y))))


def _count(token: str) -> int | None:
    """A memory size or index: ASCII digits only (`str.isdigit` also takes `²`), as an int; one too
    long to convert quickly is larger than any line, hence `sys.maxsize`."""
    if not (token.isascii() and token.isdigit()):
        return None
    return int(token) if len(token) <= 18 else sys.maxsize


def _ascii_help(tokens: list[str], i: int, what: str) -> str | None:
    if i < len(tokens) and tokens[i].isdigit():
        return f"the {what} is written with the digits 0-9, not `{tokens[i][:12]}`"
    return None


class _LineError(Exception):
    """A problem at token `index` of the current line (turned into a Diagnostic by the reader)."""

    def __init__(self, code: str, index: int, message: str, label: str = "", help: str | None = None):
        super().__init__(message)
        self.code, self.index, self.message, self.label, self.help = code, index, message, label, help


class _Reader:
    def __init__(self, source: Source):
        self.source = source
        self.names: dict[str, tuple[str, int]] = {}  # declared name -> (owner, line offset)
        self.variables: list[Variable] = []
        self.sections: dict[str, list[Formula]] = {s: [] for s in ALLOWED}
        self.diagnostics: list[Diagnostic] = []
        self.atoms: dict[str, tuple[str, bool, Expr]] = {}  # token -> (owner, primed, expr)

    def read(self) -> Spec:
        text = self.source.text
        section: str | None = None
        start = 0
        length = len(text)
        while start <= length:
            end = text.find("\n", start)
            if end < 0:
                end = length
            line = text[start:end]
            stripped = line.strip(SPACE)
            if stripped and stripped[0] != "#":
                offset = start + (len(line) - len(line.lstrip(SPACE)))
                span = self.source.span(offset, offset + len(stripped))
                if stripped[0] == "[":
                    section = self.header(stripped, span, section)
                elif section is None:
                    self.error("E0711", "line outside any section", span, "this line",
                               help="start the file with a section header such as `[INPUT]`")
                    section = _SKIP  # one report is enough until the next header
                elif section is _SKIP:
                    pass  # the lines of an unknown section (already reported)
                elif section in ("input", "output"):
                    self.declare(stripped, span, ENV if section == "input" else SYS)
                else:
                    try:
                        expr = self.formula(stripped, section)
                    except _LineError as e:
                        self.line_error(e, stripped, span)
                    else:
                        self.sections[section].append(Formula(expr, Provenance(span)))
            start = end + 1
        if self.diagnostics:
            raise DiagnosticError(self.diagnostics)
        return Spec(Path(self.source.path).stem, tuple(self.variables),
                    **{s: tuple(fs) for s, fs in self.sections.items()})

    def error(self, code: str, message: str, span: Span, label: str = "", help: str | None = None,
              extra: tuple[Label, ...] = ()) -> None:
        self.diagnostics.append(Diagnostic.error(code, message, Label(span, label), *extra, help=help))

    def header(self, stripped: str, span: Span, section: str | None) -> str | None:
        if stripped in SECTION_OF_HEADER:
            return SECTION_OF_HEADER[stripped]
        self.error("E0715", f"unknown section header `{stripped}`", span, "not a slugs section",
                   help=did_you_mean(stripped, SECTION_OF_HEADER)
                   or "sections are " + ", ".join(f"`{h}`" for h in SECTION_OF_HEADER))
        return _SKIP

    def declare(self, name: str, span: Span, owner: str) -> None:
        if _SPACES.search(name):
            self.error("E0711", "a variable declaration must be a single name", span,
                       "contains white space", help="declare one variable per line")
            return
        clash = next((n for n in (name, name + "'", name[:-1] if name.endswith("'") else None)
                      if n is not None and n in self.names), None)
        if clash is not None:
            first = self.source.span(self.names[clash][1], self.names[clash][1] + len(clash))
            what = "declared twice" if clash == name else f"clashes with `{clash}` (slugs adds `x'` for every `x`)"
            self.error("E0713", f"variable `{name}` {what}", span, "declared here",
                       extra=(Label(first, "first declared here"),),
                       help="slugs forbids using a variable name twice")
            return
        self.names[name] = (owner, span.start)
        self.variables.append(Variable(name, owner))

    def atom(self, token: str) -> tuple[str, bool, Expr] | None:
        found = self.atoms.get(token)
        if found is None:
            if token in self.names:
                found = (self.names[token][0], False, Var(token))
            elif token.endswith("'") and token[:-1] in self.names:
                found = (self.names[token[:-1]][0], True, Next(Var(token[:-1])))
            else:
                return None
            self.atoms[token] = found
        return found

    def formula(self, line: str, section: str) -> Expr:
        """Parse one prefix formula (iteratively: lines can nest thousands deep)."""
        tokens = _TOKEN.findall(line)
        allowed = ALLOWED[section]
        frames: list[list] = []  # [operator, operands, needed, token index]
        memories: list[list] = []  # operand lists of the enclosing `$` frames, innermost last
        result: Expr | None = None
        n = len(tokens)
        i = 0
        while i < n:
            t = tokens[i]
            if result is not None:
                raise _LineError("E0711", i, f"stray token `{t}` after a complete formula",
                                 "not part of the formula",
                                 help="slugs reads `#` as a comment only at the start of a line"
                                 if t.startswith("#") else "write one formula per line")
            arity = _ARITY.get(t)
            if arity is not None:
                frames.append([t, [], arity, i])
                i += 1
                continue
            if t == "$":
                count = _count(tokens[i + 1]) if i + 1 < n else None
                if count is None or count == 0:
                    raise _LineError("E0711", i, "`$` must be followed by a positive number of elements",
                                     "memory without a size", help=_ascii_help(tokens, i + 1, "size"))
                if count > n:       # beyond any line's reach (and maybe beyond an int's digits)
                    raise _LineError("E0711", i, f"`$` announces more elements than the line has tokens "
                                                 f"left ({n - i - 2})", "memory larger than its line")
                frame = ["$", [], count, i]
                frames.append(frame)
                memories.append(frame[1])
                i += 2
                continue
            if t == "?":
                k = _count(tokens[i + 1]) if i + 1 < n else None
                if k is None:
                    raise _LineError("E0711", i, "`?` must be followed by a memory index",
                                     "recall without an index", help=_ascii_help(tokens, i + 1, "index"))
                shown = tokens[i + 1] if len(tokens[i + 1]) <= 12 else tokens[i + 1][:12] + "..."
                if not memories:
                    raise _LineError("E0711", i, f"`? {shown}` outside any `$` memory", "nothing to recall")
                if k >= len(memories[-1]):
                    raise _LineError("E0711", i,
                                     f"`? {shown}` recalls a memory element that is not defined yet",
                                     f"{len(memories[-1])} element(s) defined so far",
                                     help="`? i` refers to the (i+1)-th element of the innermost `$`")
                value: Expr | _Chain = memories[-1][k]
                i += 1
            elif t == "1":
                value = TRUE
            elif t == "0":
                value = FALSE
            else:
                found = self.atom(t)
                if found is None:
                    raise self.undeclared(t, i)
                owner, primed, value = found
                if (owner, primed) not in allowed:
                    raise _LineError(
                        "E0714", i, f"`{t}` is not allowed in {HEADER_OF_SECTION[section]}",
                        ("the next value of " if primed else "") + ("an input" if owner == ENV else "an output"),
                        help=_WHY.get(section))
            i += 1
            while frames:  # hand the operand up, completing frames
                frame = frames[-1]
                operands = frame[1]
                operands.append(_final(value) if frame[0] == "$" else value)
                if len(operands) < frame[2]:
                    break
                frames.pop()
                op = frame[0]
                if op == "$":
                    memories.pop()
                    value = operands[-1]
                elif op == "!":
                    value = Not(_final(operands[0]))
                elif op == "^":
                    value = Not(Iff(_final(operands[0]), _final(operands[1])))
                else:
                    value = _combine(op, operands[0], operands[1])
            else:
                result = _final(value)
        if frames:
            op, operands, needed, at = frames[-1]
            what = f"`$ {needed}` needs {needed} element(s)" if op == "$" else \
                f"`{op}` needs {needed} operand(s)"
            raise _LineError("E0711", at, f"premature end of line: {what}, found {len(operands)}",
                             "operator missing operands")
        assert result is not None  # the line is not empty
        return result

    def undeclared(self, token: str, index: int) -> _LineError:
        base = token[:-1] if token.endswith("'") else token
        help = did_you_mean(base, self.names)
        if token.startswith("#"):
            help = "slugs reads `#` as a comment only at the start of a line"
        elif base in self.later_names():
            help = "it is declared further down; slugs needs declarations before use"
        return _LineError("E0712", index, f"undeclared variable `{token}`", "not declared in [INPUT] or [OUTPUT]",
                          help=help)

    def later_names(self) -> set[str]:
        """Every name declared anywhere in the file (only computed for error messages)."""
        names, section = set(), None
        for line in self.source.text.split("\n"):
            stripped = line.strip(SPACE)
            if stripped.startswith("["):
                section = SECTION_OF_HEADER.get(stripped, section)
            elif stripped and stripped[0] != "#" and section in ("input", "output"):
                names.add(stripped)
        return names

    def line_error(self, e: _LineError, stripped: str, span: Span) -> None:
        tokens = list(_TOKEN.finditer(stripped))
        m = tokens[min(e.index, len(tokens) - 1)]
        at = self.source.span(span.start + m.start(), span.start + m.end())
        self.error(e.code, e.message, at, e.label, help=e.help)


def read_slugsin(source: Source | str, path: str = "<slugsin>") -> Spec:
    """A Spec over Booleans from slugsin text (a `Source`, or a string named `path`)."""
    if isinstance(source, str):
        source = Source(path, source)
    return _Reader(source).read()


def read_slugsin_file(path: str | Path) -> Spec:
    """Read a `.slugsin` file (the spec is named after the file's stem)."""
    from ..sources import read_source

    return read_slugsin(read_source(Path(path), what="slugsin file"))
