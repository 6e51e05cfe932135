"""What every part of the geometry shares: coordinates, frozen arrays, the tolerance rule
(`negligible`) and why a shape is degenerate (`Degeneracy`)."""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np


Vector = tuple[float, ...]
DEFAULT_TOL = 1e-9
_CHUNK = 1 << 20       # largest pairwise array built at once (elements)


def _coords(p: Any, n: int | None = None) -> Vector:
    t = tuple(float(x) for x in p)
    if n is not None and len(t) != n:
        raise ValueError(f"expected a point with {n} coordinates, got {t}")
    if not all(math.isfinite(x) for x in t):
        raise ValueError(f"point {t} has a non-finite coordinate")
    return t


def _frozen_array(a: Any, dtype=float) -> np.ndarray:
    arr = np.array(a, dtype=dtype)
    arr.flags.writeable = False
    return arr


def negligible(value: float, k: int, tol: float, size: float) -> bool:
    """True when a k-dimensional measure is no more than a sliver of thickness `tol` and size `size`."""
    return value <= tol * size ** (k - 1)


class Degeneracy(NamedTuple):
    """Why a shape cannot be a region: `kind` is "few_points", "self_intersecting", "empty" or
    "open_mesh"; `reason` completes "this <shape> ..." (e.g. "has zero area")."""

    kind: str
    reason: str
