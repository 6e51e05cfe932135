"""Source spans and the one diagnostic type of rmc, rendered rustc-style.

Every user-facing error or warning is a `Diagnostic`; functions that find errors raise
`DiagnosticError` carrying one or more of them. Rendering is plain text here (golden-testable);
the command line adds colour.

>>> src = Source("m.rml", "nao1 patrols kitchn\\n")
>>> d = Diagnostic.error("E0102", "unknown region `kitchn`",
...                      Label(src.span(13, 19), "not a region of map `house`"),
...                      help="did you mean `kitchen`?")
>>> print(d.render())
error[E0102]: unknown region `kitchn`
 --> m.rml:1:14
  |
1 | nao1 patrols kitchn
  |              ^^^^^^ not a region of map `house`
  = help: did you mean `kitchen`?
"""

from __future__ import annotations

import bisect
import difflib
import re
from dataclasses import dataclass, field
from typing import Iterable, Sequence

ISSUE_TRACKER = "https://github.com/rmc-project/rmc/issues"


@dataclass(frozen=True, eq=False, slots=True)
class Source:
    """The text of one input file, with a line index for span rendering."""

    path: str
    text: str
    _line_starts: tuple[int, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        starts = [0]
        for i, ch in enumerate(self.text):
            if ch == "\n":
                starts.append(i + 1)
        object.__setattr__(self, "_line_starts", tuple(starts))

    def span(self, start: int, end: int) -> Span:
        return Span(self, start, max(start, end))

    def line_col(self, offset: int) -> tuple[int, int]:
        """1-based line and column of a character offset."""
        line = bisect.bisect_right(self._line_starts, offset) - 1
        return line + 1, offset - self._line_starts[line] + 1

    def line_text(self, line: int) -> str:
        start = self._line_starts[line - 1]
        end = self.text.find("\n", start)
        return self.text[start:] if end < 0 else self.text[start:end]

    @property
    def line_count(self) -> int:
        return len(self._line_starts)


@dataclass(frozen=True, slots=True)
class Span:
    """A half-open character range [start, end) of a `Source`."""

    source: Source = field(compare=False, hash=False)
    start: int
    end: int
    path: str = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", self.source.path)

    @property
    def line(self) -> int:
        return self.source.line_col(self.start)[0]

    @property
    def column(self) -> int:
        return self.source.line_col(self.start)[1]

    @property
    def text(self) -> str:
        return self.source.text[self.start:self.end]

    def to(self, other: Span) -> Span:
        """The smallest span covering both."""
        return Span(self.source, min(self.start, other.start), max(self.end, other.end))

    def location(self) -> str:
        return f"{self.path}:{self.line}:{self.column}"

    def __repr__(self) -> str:
        return f"Span({self.location()}..{self.end - self.start})"


@dataclass(frozen=True, slots=True)
class Label:
    span: Span
    message: str = ""


SEVERITIES = ("error", "warning", "note")


@dataclass(frozen=True, slots=True)
class Diagnostic:
    """One message to the user: severity, stable code, message, labelled spans, help."""

    severity: str
    code: str
    message: str
    labels: tuple[Label, ...] = ()
    help: str | None = None
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        assert self.severity in SEVERITIES, self.severity

    @classmethod
    def error(cls, code: str, message: str, *labels: Label, help: str | None = None,
              notes: Sequence[str] = ()) -> Diagnostic:
        return cls("error", code, message, tuple(labels), help, tuple(notes))

    @classmethod
    def warning(cls, code: str, message: str, *labels: Label, help: str | None = None,
                notes: Sequence[str] = ()) -> Diagnostic:
        return cls("warning", code, message, tuple(labels), help, tuple(notes))

    @property
    def is_error(self) -> bool:
        return self.severity == "error"

    @property
    def primary(self) -> Span | None:
        return self.labels[0].span if self.labels else None

    def render(self) -> str:
        return render(self)


class DiagnosticError(Exception):
    """Raised when input is rejected; carries the diagnostics that explain why."""

    def __init__(self, diagnostics: Diagnostic | Iterable[Diagnostic]):
        if isinstance(diagnostics, Diagnostic):
            diagnostics = [diagnostics]
        self.diagnostics: tuple[Diagnostic, ...] = tuple(diagnostics)
        assert self.diagnostics, "DiagnosticError needs at least one diagnostic"
        super().__init__("\n".join(d.render() for d in self.diagnostics))


class Reporter:
    """Collects diagnostics during one phase; `check()` raises if any error was reported."""

    def __init__(self) -> None:
        self.diagnostics: list[Diagnostic] = []

    def report(self, diagnostic: Diagnostic) -> None:
        self.diagnostics.append(diagnostic)

    def error(self, *args, **kwargs) -> None:
        self.report(Diagnostic.error(*args, **kwargs))

    def warning(self, *args, **kwargs) -> None:
        self.report(Diagnostic.warning(*args, **kwargs))

    @property
    def has_errors(self) -> bool:
        return any(d.is_error for d in self.diagnostics)

    @property
    def warnings(self) -> tuple[Diagnostic, ...]:
        return tuple(d for d in self.diagnostics if not d.is_error)

    def check(self) -> None:
        if self.has_errors:
            raise DiagnosticError(self.diagnostics)


def did_you_mean(name: str, candidates: Iterable[str]) -> str | None:
    """A help text naming the closest candidate, or None when nothing is close."""
    pool = sorted(set(candidates))
    close = difflib.get_close_matches(name, pool, n=1, cutoff=0.6)
    if not close:
        lowered = {c.lower(): c for c in pool}
        if name.lower() in lowered:
            close = [lowered[name.lower()]]
    return f"did you mean `{close[0]}`?" if close else None


def known_names_help(kind: str, name: str, candidates: Iterable[str]) -> str:
    """`did you mean` when something is close, else the list of known names."""
    pool = sorted(set(candidates))
    suggestion = did_you_mean(name, pool)
    if suggestion:
        return suggestion
    if not pool:
        return f"no {kind} is declared"
    shown = ", ".join(f"`{c}`" for c in pool[:12]) + (", ..." if len(pool) > 12 else "")
    return f"known {kind}s: {shown}"


# control characters (but the newline; a tab is shown as a space), bidirectional overrides and lone surrogates: shown as U+FFFD,
# so that a source cannot drive the terminal (escape sequences) or reorder what the user reads
_UNPRINTABLE = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u200e\u200f\u202a-\u202e\u2066-\u2069\ud800-\udfff]")


def printable(text: str) -> str:
    """`text` safe for a terminal: every character that is not printable becomes one U+FFFD (one
    column each, so carets stay under what they mark)."""
    return _UNPRINTABLE.sub("\ufffd", text.replace("\t", " "))


def render(diagnostic: Diagnostic) -> str:
    """Plain-text rustc-style rendering of one diagnostic (terminal-safe: see `printable`)."""
    return printable(_render(diagnostic))


def _render(diagnostic: Diagnostic) -> str:
    d = diagnostic
    out = [f"{d.severity}[{d.code}]: {d.message}"]
    width = 1
    if d.labels:
        width = len(str(max(label.span.source.line_col(label.span.end)[0] for label in d.labels)))
        pad = " " * width
        out.append(f"{pad}--> {d.labels[0].span.location()}")
        out.append(f"{pad} |")
        for i, label in enumerate(d.labels):
            if i and label.span.path != d.labels[i - 1].span.path:
                out.append(f"{pad}::: {label.span.location()}")
                out.append(f"{pad} |")
            out.extend(_render_label(label, width, primary=(i == 0)))
    pad = " " * width
    out.extend(f"{pad} = note: {note}" for note in d.notes)
    if d.help:
        out.append(f"{pad} = help: {d.help}")
    return "\n".join(out)


def _render_label(label: Label, width: int, primary: bool) -> list[str]:
    span = label.span
    src = span.source
    line, col = src.line_col(span.start)
    end_line, end_col = src.line_col(max(span.start, span.end - 1) if span.end > span.start else span.start)
    text = src.line_text(line) if line <= src.line_count else ""
    marker = "^" if primary else "-"
    if end_line == line:
        length = max(1, span.end - span.start)
    else:
        length = max(1, len(text) - col + 1)
    length = min(length, max(1, len(text) - col + 1))
    lines = [f"{line:>{width}} | {text}".rstrip()]
    underline = " " * (col - 1) + marker * length
    lines.append(f"{' ' * width} | {underline}{(' ' + label.message) if label.message else ''}")
    if end_line > line:
        lines.append(f"{' ' * width} | ... (continues to line {end_line})")
    return lines


class InternalError(Exception):
    """An rmc bug, not a user error: reported with exit code 2."""


def internal_error_text(exc: BaseException) -> str:
    where = ""
    tb = exc.__traceback__
    while tb is not None and tb.tb_next is not None:
        tb = tb.tb_next
    if tb is not None:
        frame = tb.tb_frame
        where = f" (in {frame.f_code.co_name}, {frame.f_code.co_filename.rsplit('/', 1)[-1]}:{tb.tb_lineno})"
    return printable(f"internal error[E9999]: {type(exc).__name__}: {exc}{where}\n"
                     f"  = note: this is a bug in rmc, not in your input\n"
                     f"  = help: please report it at {ISSUE_TRACKER} with the command and input files")
