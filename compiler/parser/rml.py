"""Mission (`.rml`) and map (`.rmap`) files to `rmc.compiler.ast` trees, with the lark grammars."""

from __future__ import annotations

import functools

from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedInput, VisitError

from .. import ast
from ..diagnostics import Diagnostic, DiagnosticError, Label, Source
from .build import MapBuilder, MissionBuilder
from .errors import ErrorContext, Failure, diagnose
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


def _parse(grammar: _Grammar, builder, source: Source):
    split = split_statements(source)
    problems: list[Diagnostic] = list(split.diagnostics)
    items = []
    for chunk in split.chunks:
        result = grammar.parse_chunk(chunk.text)
        if isinstance(result, Failure):
            problems.append(diagnose(grammar.errors, source, chunk.base, chunk.text, result))
            continue
        if _depth(result) > MAX_DEPTH:
            problems.append(Diagnostic.error(
                "E0002", "this statement is nested too deeply",
                Label(source.span(chunk.base, chunk.base + len(chunk.text.rstrip())), "too deep to compile"),
                help="split it into several sentences, or remove redundant parentheses and `not`s"))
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
