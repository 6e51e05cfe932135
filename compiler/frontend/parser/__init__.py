"""The RML front end: mission (`.rml`) and map (`.rmap`) files to `rmc.compiler.frontend.ast` trees.

>>> from rmc.compiler.diagnostics import Source
>>> from rmc.compiler.frontend.parser import parse_mission
>>> tree = parse_mission(Source("m.rml", "robot nao1 is a humanoid\\nnao1 patrols hall and kitchen.\\n"))
>>> [type(item).__name__ for item in tree.items]
['RobotDecl', 'Patrols']
>>> [name.text for name in tree.items[1].regions]
['hall', 'kitchen']

Each statement is parsed on its own (see `lines`), with the LALR grammars `grammar/mission.lark` and
`grammar/map.lark`, so a file reports the first syntax error of every statement at once. Syntax errors
are `DiagnosticError`s (codes E0001 to E0005, see `errors`, and E0006 for a statement beyond the
bounds of `limits`); no lark exception leaves this package.

`parse_mission` and `parse_map` live in `rml`; the spec readers in `ltl` and `slugsin`. They are
imported on first use, so reading a `.slugsin` file does not load lark.
"""

from __future__ import annotations

__all__ = ["parse_mission", "parse_map"]


def __getattr__(name: str):
    if name in __all__:
        from . import rml

        return getattr(rml, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
