"""dd's CUDD binding (`dd.cudd`), the only way rmc imports dd.

dd imports networkx, when it is installed, for drawing BDDs as graphs, which rmc never does; loading
networkx is a tenth of a second of every `rmc` process. It is kept out while dd loads (an entry of
None in `sys.modules` makes that import fail, and dd then leaves its graph output unavailable); code
that imports networkx later gets it as usual.
"""

from __future__ import annotations

import sys


def _load():
    if "dd.cudd" in sys.modules:
        return sys.modules["dd.cudd"]
    hide = "networkx" not in sys.modules
    if hide:
        sys.modules["networkx"] = None
    try:
        import dd.cudd as module
    finally:
        if hide:
            del sys.modules["networkx"]
    return module


cudd = _load()
