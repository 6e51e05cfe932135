"""A readable, deterministic dump of syntax trees with their spans (for golden tests and debugging).

>>> from rmc.compiler.diagnostics import Source
>>> from rmc.compiler.frontend.parser import parse_mission
>>> print(dump(parse_mission(Source("m.rml", "nao1 avoids hall"))), end="")
MissionFile m.rml
  Avoids [1:1-1:17]
    subject: Subject [1:1-1:5] name=Name 'nao1' [1:1-1:5]
    regions:
      Name 'hall' [1:13-1:17]
"""

from __future__ import annotations

import dataclasses

from .. import ast
from ...diagnostics import Span


def dump(tree: ast.MissionFile | ast.MapFile) -> str:
    """One line per node, children indented; spans as [line:col-line:col], end exclusive."""
    lines = [f"{type(tree).__name__} {tree.path}"]
    for item in tree.items:
        _node(item, 1, lines)
    if tree.comments:
        lines.append("  comments:")
        for c in tree.comments:
            lines.append(f"    line {c.line}{' trailing' if c.trailing else ''} {c.text!r}")
    return "\n".join(lines) + "\n"


def _where(span: Span | None) -> str:
    if span is None:
        return "[no span]"
    line, col = span.source.line_col(span.start)
    end_line, end_col = span.source.line_col(span.end)
    return f"[{line}:{col}-{end_line}:{end_col}]"


def _is_node(value) -> bool:
    return dataclasses.is_dataclass(value) and not isinstance(value, type)


def _inline(value) -> str | None:
    """A one-line rendering for leaves (names, scalars) or None for nodes that need their own lines."""
    if isinstance(value, ast.Name):
        return f"Name {value.text!r} {_where(value.span)}"
    if isinstance(value, ast.Subject) and (value.name is None):
        return f"Subject each {_where(value.span)}"
    if isinstance(value, ast.Subject):
        return f"Subject {_where(value.span)} name={_inline(value.name)}"
    if isinstance(value, ast.Point):
        return f"Point {value.coords!r} {_where(value.span)}"
    if _is_node(value):
        return None
    if isinstance(value, tuple):
        return "()" if not value else None
    return repr(value)


def _node(node, depth: int, lines: list[str]) -> None:
    pad = "  " * depth
    scalars, children = [], []
    for f in dataclasses.fields(node):
        if f.name == "span":
            continue
        value = getattr(node, f.name)
        text = _inline(value)
        if text is not None and not _is_node(value):
            scalars.append(f"{f.name}={text}")
        else:
            children.append((f.name, value, text))
    lines.append(" ".join([f"{pad}{type(node).__name__}", _where(node.span)] + scalars))
    for name, value, text in children:
        if text is not None:
            lines.append(f"{pad}  {name}: {text}")
        elif isinstance(value, tuple):
            lines.append(f"{pad}  {name}:")
            for v in value:
                inline = _inline(v)
                if inline is not None:
                    lines.append(f"{pad}    {inline}")
                else:
                    _node(v, depth + 2, lines)
        else:
            lines.append(f"{pad}  {name}:")
            _node(value, depth + 2, lines)
