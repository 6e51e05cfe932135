"""Benchmark of the local planner's two solves, fast path beside the cvxpy reference in the same run.

    python bench/planner.py [--json | --markdown] [--repeats N] [--ref-repeats N]

(a) Eq. (7) for one robot with 10 neighbours (plus its motion and free-space rows) in 2D and 3D:
    `qp.solve` (active set), `qp.solve_clarabel` (Clarabel's own API) and `qp.solve_reference` (cvxpy).
(b) `iris.free_polytope` among 50 and 500 random boxes in 2D and 3D: cold (from the seed) and warm
    (from the previous ellipsoid), beside `iris.free_polytope_reference` (cvxpy QPs and log-det).
(c) `navigable.Blocked` on the example maps: the build (`nav_<map>_ms`) and `pieces()` for the first
    two regions (`nav_<map>_pieces_ms`).
Medians in milliseconds over `--repeats` solves (default 200) of the fast paths and `--ref-repeats`
(default 200 for the QP, and 20 for the IRIS reference, which takes a second or so per call).
`--markdown` prints the table of docs/planner.md ("## Benchmark"); its label and target columns are
fixed (`ROWS`) and `tests/docs/test_docs_planner.py` compares them with the docs.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))   # run from a checkout without installing

from rmc.compiler.diagnostics import Reporter  # noqa: E402
from rmc.compiler.frontend.maps import load_workspace  # noqa: E402
from rmc.runtime import agents as ag, iris, models as md, qp  # noqa: E402
from rmc.runtime.geometry import Box, bounding_box, vertices  # noqa: E402
from rmc.runtime.navigable import Blocked  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

HEADER = ("| | fast | cvxpy reference | ratio | target |\n"
          "|---|---|---|---|---|")
# The table's rows: label, then the measurement keys of the fast, reference and ratio columns (several
# keys make one cell, "a / b"), then the target; labels and targets are the docs' fixed columns.
ROWS = [
    ("QP 2D, 10 neighbours (`qp2d_ms`)", ("qp2d_ms",), ("qp2d_ref_ms",), ("qp2d_ratio",), "≤ 0.2 ms, ≥ 10×"),
    ("QP 3D, 10 neighbours (`qp3d_ms`)", ("qp3d_ms",), ("qp3d_ref_ms",), ("qp3d_ratio",), "≤ 0.2 ms, ≥ 10×"),
    ("IRIS 2D, 500 boxes, cold / warm", ("iris2d_500_ms", "iris2d_500_warm_ms"), ("iris2d_500_ref_ms",),
     ("iris2d_500_ratio",), "≤ 10 / ≤ 3 ms"),
    ("IRIS 3D, 500 boxes, cold / warm", ("iris3d_500_ms", "iris3d_500_warm_ms"), ("iris3d_500_ref_ms",),
     ("iris3d_500_ratio",), "≤ 10 / ≤ 3 ms"),
    ("IRIS 2D / 3D, 50 boxes, cold", ("iris2d_50_ms", "iris3d_50_ms"), ("iris2d_50_ref_ms", "iris3d_50_ref_ms"),
     ("iris2d_50_ratio", "iris3d_50_ratio"), ""),
]


def median_ms(fn, repeats: int) -> float:
    out = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return statistics.median(out) * 1e3


def qp_instance(n: int, rng):
    m = md.model("holonomic" if n == 2 else "quadrotor")
    v = rng.uniform(-0.5, 0.5, n) * m.max_speed
    z = md.State((0.0,) * n, tuple(v), 0.0, (0.0,) * n if n == 3 else None)
    S = md.motion_set(m, z, 0.1)
    others = [ag.Agent(tuple(rng.uniform(-3, 3, n)), tuple(rng.uniform(-0.5, 0.5, n)), m.radius, m.height, 0.1)
              for _ in range(10)]
    hp = ag.velocity_obstacle_constraints(np.zeros(n), v, m.radius + 0.1, m.half_height + 0.1, others, 2.0)
    box = np.vstack([np.eye(n), -np.eye(n)])
    G = np.vstack([S.G, hp.G, box * 2.0])
    h = np.concatenate([S.h, hp.h, np.full(2 * n, 3.0)])
    w = rng.uniform(-1, 1, n) * m.max_speed
    return v, w, G, h


def boxes(n: int, count: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    L = 20.0
    obs = []
    while len(obs) < count:
        c = rng.uniform(0, L, n)
        if np.linalg.norm(c - L / 2) < 1.5:
            continue
        h = rng.uniform(0.1, 0.5, n)
        obs.append(vertices(Box(tuple(c - h), tuple(c + h))))
    bounds = (np.vstack([np.eye(n), -np.eye(n)]), np.r_[np.full(n, L), np.zeros(n)])
    return obs, bounds, np.full(n, L / 2)


def measure(repeats: int = 200, ref_repeats: int | None = None) -> dict[str, float]:
    """Every median (ms) and reference/fast ratio, keyed as `--json` prints them."""
    rng = np.random.default_rng(0)
    res: dict[str, float] = {}
    for n in (2, 3):
        inst = [qp_instance(n, rng) for _ in range(20)]
        k = iter(range(10**9))
        res[f"qp{n}d_ms"] = median_ms(lambda: qp.solve(*_args(inst, k)), repeats)
        res[f"qp{n}d_clarabel_ms"] = median_ms(lambda: qp.solve_clarabel(*_args(inst, k)), repeats)
        res[f"qp{n}d_ref_ms"] = median_ms(lambda: qp.solve_reference(*_args(inst, k)), ref_repeats or repeats)
        for count in (50, 500):
            obs, bounds, seed = boxes(n, count)
            P = iris.free_polytope(obs, bounds, seed)
            res[f"iris{n}d_{count}_ms"] = median_ms(lambda: iris.free_polytope(obs, bounds, seed), repeats)
            res[f"iris{n}d_{count}_warm_ms"] = median_ms(lambda: iris.free_polytope(obs, bounds, seed, start=P),
                                                         repeats)
            res[f"iris{n}d_{count}_ref_ms"] = median_ms(lambda: iris.free_polytope_reference(obs, bounds, seed),
                                                        ref_repeats or 20)
    for path in sorted(EXAMPLES.glob("*/*.rmap")):
        ws = load_workspace(path, Reporter())
        blocked, box, names = Blocked(ws), bounding_box(ws.boundary), ws.region_names[:2]
        res[f"nav_{ws.name}_ms"] = median_ms(lambda: Blocked(ws), 20)
        res[f"nav_{ws.name}_pieces_ms"] = median_ms(lambda: blocked.pieces(names, box.lo, box.hi), repeats)
    for key in list(res):
        if key.endswith("_ref_ms"):
            fast = key.replace("_ref_ms", "_ms")
            res[key.replace("_ref_ms", "_ratio")] = res[key] / res[fast]
    return res


def number(x: float) -> str:
    """Two significant digits, and no decimals from 10 on: 0.042, 6.2, 4.0, 65, 147."""
    if x >= 9.95 or x <= 0:
        return f"{x:.0f}"
    exponent = math.floor(math.log10(x))
    text = f"{x:.{1 - exponent}f}"
    if float(text) >= 10.0 ** (exponent + 1):   # rounding carried a digit: 0.0996 is 0.10, not 0.100
        text = f"{x:.{-exponent}f}"
    return text


def _cells(*cells: str) -> str:
    return "|" + "|".join(f" {c} " if c else " " for c in cells) + "|"


def row(label: str, fast: tuple, ref: tuple, ratio: tuple, target: str, measurements: dict) -> str:
    """One line of the table from the measurements (`measure()` or the object `--json` prints)."""
    def cell(keys, unit=""):
        return " / ".join(number(measurements[k]) + unit for k in keys)
    return _cells(label, cell(fast), cell(ref), cell(ratio, "×"), target)


def table(measurements: dict) -> str:
    """The table of docs/planner.md, header included, one row per entry of `ROWS`."""
    return "\n".join([HEADER] + [row(*spec, measurements) for spec in ROWS])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    out = ap.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    out.add_argument("--markdown", action="store_true", help="print the table of docs/planner.md")
    ap.add_argument("--repeats", type=int, default=200)
    ap.add_argument("--ref-repeats", type=int, default=None)
    args = ap.parse_args(argv)
    res = measure(args.repeats, args.ref_repeats)
    if args.json:
        print(json.dumps({k: round(v, 4) for k, v in res.items()}, indent=1, sort_keys=True))
    elif args.markdown:
        print(table(res))
    else:
        for k, v in res.items():
            print(f"{k:24s} {v:10.4f}")
    return 0


def _args(inst, k):
    v, w, G, h = inst[next(k) % len(inst)]
    return v, w, 0.5, G, h


if __name__ == "__main__":
    raise SystemExit(main())
