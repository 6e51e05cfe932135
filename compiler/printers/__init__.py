"""Printers of the GR(1) IR: canonical LTL text, slugs input (`.slugsin`) and JSON (docs/synthesis.md).

`FORMATS` maps a format name to its printer `(Spec) -> str`; the readers are
`rmc.compiler.frontend.parser.ltl.read_ltl`, `rmc.compiler.frontend.parser.slugsin.read_slugsin` and
`rmc.compiler.printers.json.read_json`.
"""

from __future__ import annotations

from typing import Callable

from ..ir import Spec
from .json import print_json
from .ltl import print_ltl
from .slugsin import print_slugsin

FORMATS: dict[str, Callable[[Spec], str]] = {
    "ltl": print_ltl,
    "slugsin": print_slugsin,
    "json": print_json,
}

__all__ = ["FORMATS", "print_json", "print_ltl", "print_slugsin"]
