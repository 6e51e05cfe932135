"""Reading input files into `Source`s, safely: what may be read, from where, and how much.

A mission names its map (`use map "..."`) and a map names its meshes (`mesh "..."`); those paths come
from files a user may have received from someone else. `Folders` confines them: a named file must
resolve (symbolic links followed) inside the folder of the file that names it, or inside a folder the
user allowed (`--allow-path DIR`). Only regular files are read (no devices, FIFOs or sockets), and at
most `MAX_TEXT_BYTES` of text (`MAX_MESH_BYTES` for meshes).
"""

from __future__ import annotations

import errno
import os
import stat
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

from ..diagnostics import Diagnostic, DiagnosticError, Label, Source, Span

MAX_TEXT_BYTES = 8 * 1024 * 1024      # missions, maps and spec files
MAX_MESH_BYTES = 64 * 1024 * 1024     # STL, OBJ or PLY meshes


@dataclass(frozen=True)
class Folders:
    """The folders a referenced file may resolve into: the referring file's own folder and `allowed`."""

    allowed: tuple[Path, ...] = ()

    @classmethod
    def of(cls, allowed: Iterable[str | Path] = ()) -> Folders:
        return cls(tuple(Path(os.path.realpath(p)) for p in allowed))

    def resolve(self, base_dir: Path, name: str, *, what: str, code: str, span: Span | None) -> Path:
        """`name` relative to `base_dir`; a DiagnosticError when it leads outside the permitted folders."""
        path = Path(base_dir) / name
        real = Path(os.path.realpath(path))
        roots = (Path(os.path.realpath(base_dir)),) + self.allowed
        if any(real == root or root in real.parents for root in roots):
            return path
        labels = (Label(span, "outside the folder of this file"),) if span is not None else ()
        raise DiagnosticError(Diagnostic.error(
            code, f"the {what} `{name}` is outside the folder of the file that names it", *labels,
            notes=(f"it resolves to `{real}`",),
            help=f"move the {what} next to the file that names it (or below it), or allow its folder "
                 f"with `--allow-path {real.parent}`"))


def read_bytes(path: Path, *, what: str, code: str, limit: int,
               referenced_from: Span | None = None) -> bytes:
    """The bytes of the regular file `path`, at most `limit` of them; a DiagnosticError otherwise."""
    labels = (Label(referenced_from, f"the {what} named here"),) if referenced_from else ()
    where = " (it is relative to the file that names it)" if labels else ""

    def fail(message: str, help: str, *notes: str) -> DiagnosticError:
        return DiagnosticError(Diagnostic.error(code, message, *labels, help=help, notes=notes))

    try:
        # O_NONBLOCK: opening a FIFO must not wait for a writer; the type is checked right after
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise fail(f"{what} `{path}` does not exist", "check the path" + where) from None
    except IsADirectoryError:
        raise fail(f"{what} `{path}` is a directory", f"name a {what}, not a folder") from None
    except OSError as exc:
        raise fail(f"cannot read {what} `{path}`: {exc.strerror or exc}", "check the file's permissions") from None
    try:
        mode = os.fstat(fd).st_mode
        if stat.S_ISDIR(mode):
            raise fail(f"{what} `{path}` is a directory", f"name a {what}, not a folder")
        if not stat.S_ISREG(mode):
            raise fail(f"{what} `{path}` is not a regular file", f"name a {what} saved on disk, not a device, "
                       "pipe or socket")
        os.set_blocking(fd, True)
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        if size > limit:
            raise fail(f"{what} `{path}` is larger than {limit // (1024 * 1024)} MiB",
                       f"rmc reads {what}s of at most {limit:,} bytes")
        return b"".join(chunks)
    except OSError as exc:
        if exc.errno == errno.EISDIR:
            raise fail(f"{what} `{path}` is a directory", f"name a {what}, not a folder") from None
        raise fail(f"cannot read {what} `{path}`: {exc.strerror or exc}", "check the file's permissions") from None
    finally:
        os.close(fd)


def read_source(path: Path, *, what: str, code: str = "E0500",
                referenced_from: Span | None = None) -> Source:
    """The text of `path` as a Source; a DiagnosticError when it cannot be read as UTF-8 text."""
    data = read_bytes(Path(path), what=what, code=code, limit=MAX_TEXT_BYTES, referenced_from=referenced_from)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        # the text up to the bad byte locates it; the byte itself is shown as U+FFFD
        before = data[:exc.start].decode("utf-8")
        line_end = data.find(b"\n", exc.start)
        rest = data[exc.start:len(data) if line_end < 0 else line_end].decode("utf-8", "replace")
        source = Source(str(path), before + rest)
        labels = (Label(source.span(len(before), len(before) + 1), "not UTF-8"),)
        if referenced_from:
            labels += (Label(referenced_from, f"the {what} named here"),)
        raise DiagnosticError(Diagnostic.error(
            code, f"{what} `{path}` is not UTF-8 text (byte {exc.start})", *labels,
            help="save the file as UTF-8")) from None
    return Source(str(path), text.removeprefix("\ufeff"))
