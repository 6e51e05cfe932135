"""Splitting an RML file into statements, before the grammar sees them.

One statement per line; a line continues while a parenthesis is open. Comments (`#` to the end of the
line, outside strings) are collected here and masked with spaces, and a statement's optional trailing
`.` is dropped. Errors found at this level (unterminated string E0003, unbalanced parenthesis E0004)
are reported per statement, so the rest of the file is still parsed.

A statement whose `(` is never closed would run to the end of the file; it is reported at that `(`
and reading resumes on the line after it. To keep that linear when many lines leave a `(` open, the
parentheses of the whole file are counted once beforehand (`_Parens`): from the depth profile, the
`(` at which a statement starting at a given place is doomed is known before it is scanned, so the
scan stops at the end of that `(`'s line instead of at the end of the file.
"""

from __future__ import annotations

import bisect
import re
from array import array
from dataclasses import dataclass

from ..ast import Comment
from ...diagnostics import Diagnostic, Label, Source

_BLANK = " \t\r\f\v"


@dataclass(frozen=True, slots=True)
class Chunk:
    """One statement: the text that lark parses starts at offset `base` of the source."""

    base: int
    text: str


@dataclass(frozen=True, slots=True)
class Split:
    chunks: tuple[Chunk, ...]
    comments: tuple[Comment, ...]
    diagnostics: tuple[Diagnostic, ...]


def split_statements(source: Source) -> Split:
    """The statements, comments and lexical errors of a file, in source order."""
    text = source.text
    chunks: list[Chunk] = []
    comments: list[Comment] = []
    problems: list[Diagnostic] = []
    parens = _Parens(text)
    pos = 0
    while pos < len(text):
        pos = _statement(source, pos, chunks, comments, problems, parens.doomed(pos))
    return Split(tuple(chunks), tuple(comments), tuple(problems))


# What the statement scanner skips over, line by line: comments, strings (closed on their line, or
# running to its end when unterminated), and the parentheses it counts.
_LEXEMES = re.compile(r'#[^\n]*|"[^"\n]*"?|[()]')


class _Parens:
    """The parentheses of a file outside comments and strings, and for each of them where the depth
    profile has its last minimum from there on.

    A statement scanned from offset `pos` starts at depth 0 and ignores a `)` at depth 0, so its
    depth after the k-th parenthesis is S[k] - min(S[a..k]) (S the running sum of +1 for `(` and -1
    for `)`, a the number of parentheses before `pos`). The depth is 0 for the last time at the last
    index z >= a where S attains its minimum over S[a..]; if z is not the end, the parenthesis after
    it is a `(` that stays open to the end of the file: the statement is doomed there unless a line
    ends at depth 0 before it."""

    def __init__(self, text: str):
        self.offsets = array("q")
        depth = array("q", [0])
        for m in _LEXEMES.finditer(text):
            ch = m.group()
            if ch == "(" or ch == ")":
                self.offsets.append(m.start())
                depth.append(depth[-1] + (1 if ch == "(" else -1))
        last = array("q", bytes(8 * len(depth)))
        best = len(depth) - 1
        for k in range(len(depth) - 1, -1, -1):
            if depth[k] < depth[best]:
                best = k
            last[k] = best
        self.last_minimum = last

    def doomed(self, pos: int) -> int | None:
        """The offset of the `(` that a statement scanned from `pos` never closes, if any."""
        z = self.last_minimum[bisect.bisect_left(self.offsets, pos)]
        return self.offsets[z] if z < len(self.offsets) else None


def _statement(source: Source, pos: int, chunks: list[Chunk], comments: list[Comment],
               problems: list[Diagnostic], doomed: int | None = None) -> int:
    """Scans one statement from `pos`; returns where the next one starts. `doomed` is the offset of
    a `(` that stays open to the end of the file (`_Parens.doomed`): once the scan gets there, only
    the comments of that line are still read."""
    text = source.text
    n = len(text)
    start = pos
    opened: list[int] = []       # offsets of the open parentheses
    masked: list[tuple[int, int]] = []
    found: list[Comment] = []
    first = last = -1            # first and last code character
    reported = len(problems)
    line_has_code = False
    failed = False
    i = pos
    while i < n:
        ch = text[i]
        if ch == "\n":
            if not opened or opened[0] == doomed:
                break
            line_has_code = False
            i += 1
            continue
        if ch in _BLANK:
            i += 1
            continue
        if ch == "#":
            end = text.find("\n", i)
            end = n if end < 0 else end
            found.append(Comment(text[i:end].rstrip(), source.line_col(i)[0], line_has_code))
            masked.append((i, end))
            i = end
            continue
        if first < 0:
            first = i
        last = i
        line_has_code = True
        if ch == '"':
            close = text.find('"', i + 1)
            eol = text.find("\n", i + 1)
            eol = n if eol < 0 else eol
            if close < 0 or close > eol:
                problems.append(Diagnostic.error(
                    "E0003", "unterminated string", Label(source.span(i, eol), "this string is not closed"),
                    help='strings end on the line where they start: write `"house.rmap"`'))
                failed = True
                last = eol - 1
                i = eol
                continue
            last = close
            i = close + 1
            continue
        if ch == "(":
            opened.append(i)
        elif ch == ")":
            if opened:
                opened.pop()
            elif not failed:
                problems.append(Diagnostic.error(
                    "E0004", "unmatched closing parenthesis", Label(source.span(i, i + 1), "no `(` opens this"),
                    help="remove it, or add the `(` it closes"))
                failed = True
        i += 1

    if opened:
        # The end of the file comes inside parentheses: report the outermost open one and resume after
        # its line, so the statements below it are still checked (and report their own errors).
        where = opened[0]
        del problems[reported:]
        problems.append(Diagnostic.error(
            "E0004", "unclosed parenthesis", Label(source.span(where, where + 1), "this `(` is never closed"),
            help="add the missing `)`; a statement may continue on the next line only inside parentheses"))
        eol = text.find("\n", where)
        eol = n if eol < 0 else eol
        where_line = source.line_col(where)[0]
        comments.extend(c for c in found if c.line <= where_line)
        return eol + 1

    comments.extend(found)
    if first >= 0 and not failed:
        end = last + 1
        if text[last] == "." and last > first:
            end = last
        body = list(text[first:end])
        for a, b in masked:
            for k in range(max(a, first), min(b, end)):
                body[k - first] = " "
        chunks.append(Chunk(first, "".join(body)))
    return i + 1 if i < n else n
