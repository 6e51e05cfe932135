"""Bounds on what rmc reads, in one table: far above any real mission or map, low enough that parsing,
checking, lowering and printing stay within seconds on every input inside them.

| limit             | value | what exceeds it                                                   | code  |
|-------------------|-------|-------------------------------------------------------------------|-------|
| `MAX_NAME`        | 256   | characters of a name (or any word) in a `.rml` or `.rmap` file    | E0006 |
| `MAX_PATH`        | 4,096 | characters of a quoted file name (`use map`, `mesh`)              | E0006 |
| `MAX_NUMBER`      | 1e6   | magnitude of a number (coordinates, dimension, model parameters)  | E0005 |
| `MIN_MAP_SIZE`    | 1e-3  | metres of a map's extent (the diagonal of its bounding box)       | E0006 |
| `MAX_POINTS`      | 1,000 | points of one polygon or polyhedron                               | E0006 |
| `MAX_POINT_PAIRS` | 5e6   | pairs of points the checks of a map compare (see below)           | E0006 |
| `MAX_REGIONS`     | 2,000 | regions of a map                                                  | E0006 |
| `MAX_OBSTACLES`   | 2,000 | static obstacles of a map                                         | E0006 |
| `MAX_ROBOTS`      | 32    | robots of a mission                                               | E0006 |
| `MAX_SENSORS`     | 1,000 | sensor propositions of a mission (`sensor s for r1, r2` counts 2) | E0006 |
| `MAX_ACTIONS`     | 1,000 | action propositions of a mission (counted likewise)               | E0006 |
| `rml.MAX_DEPTH`   | 300   | parse-tree depth of one statement (about 90 nested parentheses)   | E0002 |

Why these values: no file name is longer than 256 characters, nor a path Linux opens longer than
4,096; 1e6 m is a thousand kilometres, and a map smaller than a millimetre leaves no room for its
geometric tolerance (1e-6 of its size). The checks of shapes are quadratic in their points: a
1,000-point polygon takes a third of a second alone, and 3 s against another one whose bounding box
it meets. So a map is refused when its regions and obstacles, each counted as its points squared
plus its points times those of every later shape whose bounding box meets its own, add up to more
than `MAX_POINT_PAIRS`: that bounds its checks to about 20 s (a grid of 2,000 squares counts
160,000). The deadlock encoding grows with the fourth power of the number of robots: 32 robots on
four regions give 126,000 formulas over 656 variables, already far beyond what GR(1) synthesis
solves. The other counts bound the size of the spec linearly. Files are at most 8 MiB
(`rmc.compiler.frontend.sources`).
"""

from __future__ import annotations

MAX_NAME = 256
MAX_PATH = 4_096
MAX_NUMBER = 1e6
MIN_MAP_SIZE = 1e-3
MAX_POINTS = 1_000
MAX_POINT_PAIRS = 5_000_000
MAX_REGIONS = 2_000
MAX_OBSTACLES = 2_000
MAX_ROBOTS = 32
MAX_SENSORS = 1_000
MAX_ACTIONS = 1_000

LIMIT_CODE = "E0006"
