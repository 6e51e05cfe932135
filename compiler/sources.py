"""Reading input files into `Source`s, with diagnostics for missing or unreadable files."""

from __future__ import annotations

from pathlib import Path

from .diagnostics import Diagnostic, DiagnosticError, Label, Source, Span


def read_source(path: Path, *, what: str, code: str = "E0500",
                referenced_from: Span | None = None) -> Source:
    """The text of `path` as a Source; a DiagnosticError when it cannot be read as UTF-8."""
    labels = (Label(referenced_from, f"the {what} named here"),) if referenced_from else ()
    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        raise DiagnosticError(Diagnostic.error(
            code, f"{what} `{path}` does not exist", *labels,
            help="check the path" + (" (it is relative to the file that names it)" if labels else "")))
    except IsADirectoryError:
        raise DiagnosticError(Diagnostic.error(code, f"{what} `{path}` is a directory", *labels,
                                               help=f"name a {what}, not a folder"))
    except OSError as exc:
        raise DiagnosticError(Diagnostic.error(code, f"cannot read {what} `{path}`: {exc.strerror}",
                                               *labels, help="check the file's permissions"))
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise DiagnosticError(Diagnostic.error(
            code, f"{what} `{path}` is not UTF-8 text (byte {exc.start})", *labels,
            help="save the file as UTF-8"))
    return Source(str(path), text.removeprefix("\ufeff"))
