"""Bulk enumeration of the satisfying assignments of a BDD into a numpy array of packed bits.

Models are computed bottom-up over the BDD's nodes (memoized by node, complement edges handled),
so the work is proportional to the nodes plus the volume of the answer, with one numpy operation
per node instead of Python work per model. Column `c` of the answer is bit `c % 64` of word
`c // 64` of a row. Reordering must not happen during a call (no BDD operation is made).
"""

from __future__ import annotations

import numpy as np

from .bdd import Function


def models(bdd, u: Function, columns: dict[str, int], width: int) -> np.ndarray:
    """All assignments of the variables in `columns` (BDD name -> column) that satisfy `u`, as an
    array of shape (count, words) of uint64, words = ceil(width / 64).

    Every variable of u's support must have a column; columns not in the support are expanded
    (each model is listed once per value of them)."""
    words = max(1, (width + 63) // 64)
    support = bdd.support(u)
    assert support <= set(columns), sorted(support - set(columns))
    # the care variables in level order, with their column bit
    order = sorted(columns, key=bdd.level_of_var)
    pos_of_level = {bdd.level_of_var(v): p for p, v in enumerate(order)}
    n = len(order)
    word_of = np.array([columns[v] // 64 for v in order], dtype=np.int64)
    bit_of = np.array([np.uint64(1) << np.uint64(columns[v] % 64) for v in order], dtype=np.uint64)

    true_id = int(bdd.true)
    false_id = int(bdd.false)
    empty = np.zeros((0, words), dtype=np.uint64)
    memo: dict[int, tuple[int, np.ndarray]] = {}

    def expand(rows: np.ndarray, lo: int, hi: int) -> np.ndarray:
        # positions lo..hi-1 are don't-cares: list both values of each
        for p in range(lo, hi):
            if not len(rows):
                return rows
            on = rows.copy()
            on[:, word_of[p]] |= bit_of[p]
            rows = np.concatenate((rows, on))
        return rows

    def position(f: Function) -> int:
        key = int(f)
        if key == true_id or key == false_id:
            return n
        return pos_of_level[f.level]

    def rows_of(f: Function) -> np.ndarray:
        """Models of f over the positions from f's own position on."""
        key = int(f)
        if key == true_id:
            return np.zeros((1, words), dtype=np.uint64)
        if key == false_id:
            return empty
        hit = memo.get(key)
        if hit is not None:
            return hit[1]
        p = pos_of_level[f.level]
        lo, hi = f.low, f.high
        if f.negated:
            lo, hi = ~lo, ~hi
        low_rows = expand(rows_of(lo), p + 1, position(lo))
        high_rows = expand(rows_of(hi), p + 1, position(hi))
        if len(high_rows):
            high_rows = high_rows.copy()
            high_rows[:, word_of[p]] |= bit_of[p]
        out = np.concatenate((low_rows, high_rows)) if len(low_rows) else high_rows
        memo[key] = (p, out)
        return out

    import sys

    limit = sys.getrecursionlimit()
    if limit < 4 * n + 100:
        sys.setrecursionlimit(4 * n + 100)
    try:
        cfg = bdd.configure(reordering=False)
        try:
            result = expand(rows_of(u), 0, position(u))
        finally:
            bdd.configure(reordering=cfg["reordering"])
    finally:
        sys.setrecursionlimit(limit)
    return result
