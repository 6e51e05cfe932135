"""Mission (`.rml`) and map (`.rmap`) files to `rmc.compiler.frontend.ast` trees, with the lark grammars."""

from __future__ import annotations

import functools
import re

from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedInput, VisitError

from .. import ast
from ...diagnostics import Diagnostic, DiagnosticError, Label, Source
from .build import MapBuilder, MissionBuilder
from .errors import ErrorContext, Failure, diagnose
from .limits import LIMIT_CODE, MAX_NAME, MAX_PATH
from .lines import split_statements

__all__ = ["parse_mission", "parse_map"]


def parse_mission(source: Source) -> ast.MissionFile:
    """The syntax tree of a mission file; raises `DiagnosticError` on syntax errors."""
    items, comments = _parse(_grammar("mission"), MissionBuilder, source)
    return ast.MissionFile(source.path, items, comments)


def parse_map(source: Source) -> ast.MapFile:
    """The syntax tree of a map file; raises `DiagnosticError` on syntax errors."""
    items, comments = _parse(_grammar("map"), MapBuilder, source)
    return ast.MapFile(source.path, items, comments)


class _Grammar:
    def __init__(self, kind: str):
        self.kind = kind
        self.lark = Lark.open_from_package("rmc.grammar", f"{kind}.lark", parser="lalr", lexer="contextual",
                                           propagate_positions=True, maybe_placeholders=True)
        self.errors = ErrorContext(kind, self.lark, self.parse_chunk)

    def parse_chunk(self, text: str) -> Tree | Failure:
        """The parse tree of one statement, or what went wrong (with the tokens read before)."""
        parser = self.lark.parse_interactive(text)
        tokens: list[Token] = []
        try:
            for tok in parser.iter_parse():
                tokens.append(tok)
            return parser.feed_eof(tokens[-1] if tokens else None)
        except UnexpectedInput as e:
            state = parser.parser_state
            accepts = frozenset() if isinstance(e, UnexpectedCharacters) else frozenset(parser.accepts())
            return Failure(e, tokens, state.position, accepts)


# Later passes recurse over formulas: beyond this parse-tree depth (about 90 nested parentheses, or a
# chain of 300 `&`s in raw LTL) a statement is refused here rather than overflowing the stack there.
MAX_DEPTH = 300


def _depth(tree: Tree) -> int:
    deepest, stack = 0, [(tree, 1)]
    while stack:
        node, depth = stack.pop()
        deepest = max(deepest, depth)
        stack.extend((c, depth + 1) for c in node.children if isinstance(c, Tree))
    return deepest


@functools.cache
def _grammar(kind: str) -> _Grammar:
    return _Grammar(kind)


_LONG_WORD = re.compile(f"[A-Za-z0-9_]{{{MAX_NAME + 1},}}")
_NESTING = re.compile(r'"[^"\n]*"?|[()]')


def _too_large(source: Source, base: int, text: str) -> Diagnostic | None:
    """A statement that exceeds a limit before it is parsed: a name longer than `MAX_NAME`, a string
    longer than `MAX_PATH`, or parentheses nested deeper than `MAX_DEPTH` (each adds a level to the
    parse tree). Checked first, so that the parser and its error messages only ever see bounded words
    and nesting."""
    for m in _LONG_WORD.finditer(text):
        if not m.group().isdigit():      # a long number is read, and refused for its value
            start = base + m.start()
            return Diagnostic.error(
                LIMIT_CODE, f"name too long ({len(m.group()):,} characters)",
                Label(source.span(start, start + MAX_NAME), f"names have at most {MAX_NAME} characters"),
                help="use a shorter name")
    depth = 0
    for m in _NESTING.finditer(text):
        ch = m.group()
        if len(ch) > MAX_PATH + 2:
            start = base + m.start()
            return Diagnostic.error(
                LIMIT_CODE, f"file name too long ({len(ch) - 2:,} characters)",
                Label(source.span(start, start + MAX_PATH), f"at most {MAX_PATH:,} characters"),
                help="use a shorter path")
        depth += (ch == "(") - (ch == ")")
        if depth > MAX_DEPTH:
            return _too_deep(source, base, text)
    return None


def _too_deep(source: Source, base: int, text: str) -> Diagnostic:
    return Diagnostic.error(
        "E0002", "this statement is nested too deeply",
        Label(source.span(base, base + len(text.rstrip())), "too deep to compile"),
        help="split it into several sentences, or remove redundant parentheses and `not`s")


def _parse(grammar: _Grammar, builder, source: Source):
    split = split_statements(source)
    problems: list[Diagnostic] = list(split.diagnostics)
    items = []
    for chunk in split.chunks:
        refused = _too_large(source, chunk.base, chunk.text)
        if refused is not None:
            problems.append(refused)
            continue
        result = grammar.parse_chunk(chunk.text)
        if isinstance(result, Failure):
            problems.append(diagnose(grammar.errors, source, chunk.base, chunk.text, result))
            continue
        if _depth(result) > MAX_DEPTH:
            problems.append(_too_deep(source, chunk.base, chunk.text))
            continue
        build = builder(source, chunk.base)
        try:
            items.append(build.transform(result))
        except VisitError as e:  # a bug in a builder, not a user error: show the original exception
            raise e.orig_exc from None
        problems.extend(build.problems)
    if problems:
        problems.sort(key=lambda d: d.primary.start if d.primary else 0)
        raise DiagnosticError(problems)
    return tuple(items), split.comments
