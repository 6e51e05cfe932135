"""The strategy check of `check` in bulk: its verdict for a whole machine, computed on arrays.

The node-by-node check of `check._Checker.strategy` walks every edge in Python and explains each
problem it finds; on a strategy with recovery of some 10^4 nodes and 10^6–10^7 edges that walk is
most of the compile time. This module decides the same questions at once with numpy and scipy, on
the checker's own BDDs (nothing is shared with the solver):

- each formula's BDD is flattened into arrays and evaluated on all the distinct assignments of its
  support that occur on edges (`Evaluator`), by walking every assignment's path in lockstep;
- env moves (ρe), sys answers (ρs), determinism per input and completeness per node are decided on
  edge arrays; env and sys goals become bit masks per edge;
- liveness: per system goal j, the strongly connected components of the edges that miss j
  (`scipy.sparse.csgraph`), none of which may have internal edges meeting every environment goal.

`verdict` returns True only when the machine passes every transition and liveness check;
otherwise the node-by-node check runs and says what is wrong.
"""

from __future__ import annotations

from itertools import chain

import numpy as np

CUR, NXT = 0, 1


class Evaluator:
    """A BDD of the checker (`check._Bdd`: bit i is `c{i}` now, `n{i}` next) as arrays: per regular
    node its variable (side, column) and its two children (index, complemented). Index 0 is the
    constant true; a path ends there, complemented an odd number of times for false."""

    def __init__(self, b, u):
        index = {b.true_id: 0}
        nodes = []                      # the regular nodes below u, in the order they are indexed
        stack = [u]
        while stack:
            f = stack.pop()
            key = int(f) & ~1
            if key not in index:
                index[key] = len(nodes) + 1
                nodes.append(f)
                stack += (f.low, f.high)

        def child(f) -> tuple[int, bool]:
            return index[int(f) & ~1], bool(f.negated)

        low = [child(f.low) for f in nodes]
        high = [child(f.high) for f in nodes]
        self.side = np.array([-1] + [CUR if f.var[0] == "c" else NXT for f in nodes], dtype=np.int8)
        self.col = np.array([0] + [int(f.var[1:]) for f in nodes], dtype=np.int64)
        self.lo = np.array([0] + [k for k, _ in low], dtype=np.int64)
        self.hi = np.array([0] + [k for k, _ in high], dtype=np.int64)
        self.lo_neg = np.array([False] + [neg for _, neg in low], dtype=bool)
        self.hi_neg = np.array([False] + [neg for _, neg in high], dtype=bool)
        self.root, self.root_neg = child(u)
        self.constant = None if self.root else not self.root_neg
        cur = self.col[1:][self.side[1:] == CUR]
        nxt = self.col[1:][self.side[1:] == NXT]
        self.cur_support = np.unique(cur)
        self.next_support = np.unique(nxt)

    def at(self, values: np.ndarray, src: np.ndarray, dst: np.ndarray) -> np.ndarray:
        """The value on each pair (values[src[e]] now, values[dst[e]] next), one per e."""
        n = len(src)
        if self.constant is not None:
            return np.full(n, self.constant, dtype=bool)
        node = np.full(n, self.root, dtype=np.int64)
        flip = np.full(n, self.root_neg, dtype=bool)
        active = np.arange(n)
        while active.size:
            k = node[active]
            rows = np.where(self.side[k] == CUR, src[active], dst[active])
            bit = values[rows, self.col[k]]
            node[active] = nxt = np.where(bit, self.hi[k], self.lo[k])
            flip[active] ^= np.where(bit, self.hi_neg[k], self.lo_neg[k])
            active = active[nxt != 0]
        return ~flip

    def on_edges(self, values: np.ndarray, src: np.ndarray, dst: np.ndarray) -> np.ndarray:
        """`at` on edges, each distinct assignment of the support evaluated once."""
        if self.constant is not None:
            return np.full(len(src), self.constant, dtype=bool)
        cur_id, cur_count = _row_ids(values[:, self.cur_support])
        nxt_id, nxt_count = _row_ids(values[:, self.next_support])
        key = cur_id[src] * nxt_count + nxt_id[dst]
        first, inverse = _distinct(key, cur_count * nxt_count)
        return self.at(values, src[first], dst[first])[inverse]


def _row_ids(rows: np.ndarray) -> tuple[np.ndarray, int]:
    """An id per row, equal for equal rows (0 for all when there are no columns), and the count of ids."""
    if rows.shape[1] == 0:
        return np.zeros(len(rows), dtype=np.int64), 1
    packed = np.packbits(rows, axis=1)
    _rows, inverse = np.unique(packed, axis=0, return_inverse=True)
    return inverse.reshape(-1).astype(np.int64), len(_rows)


# keys below this bound are deduplicated with a table instead of a sort
DENSE_KEYS = 1 << 26


def _distinct(key: np.ndarray, bound: int) -> tuple[np.ndarray, np.ndarray]:
    """For keys in [0, bound): the position of one occurrence of each distinct key, and for every
    key the index of its distinct key in that list."""
    if bound > DENSE_KEYS:
        order = np.argsort(key, kind="stable")
        ordered = key[order]
        starts = np.ones(len(key), dtype=bool)
        starts[1:] = ordered[1:] != ordered[:-1]
        inverse = np.empty(len(key), dtype=np.int64)
        inverse[order] = np.cumsum(starts) - 1
        return order[starts], inverse
    where = np.full(bound, -1, dtype=np.int64)
    where[key] = np.arange(len(key))               # the last occurrence of each key
    first = where[where >= 0]
    slot = np.full(bound, -1, dtype=np.int64)
    slot[key[first]] = np.arange(len(first))
    return first, slot[key]


def goal_masks(b, goals, values, src, dst) -> np.ndarray:
    """Per edge, bit k set when goal k holds on it."""
    mask = np.zeros(len(src), dtype=np.int64)
    for k, g in enumerate(goals):
        mask |= Evaluator(b, g).on_edges(values, src, dst).astype(np.int64) << k
    return mask


def verdict(checker) -> bool:
    """Whether the strategy of `checker` (a `check._Checker`) passes the transition and liveness
    checks of `_Checker.strategy` (its initial-node checks are cheap and stay there)."""
    m, b = checker.m, checker.b
    n = len(m.nodes)
    if n == 0:
        return True
    values = np.array([node.valuation for node in m.nodes], dtype=bool).reshape(n, checker.width)
    counts = np.fromiter((len(node.successors) for node in m.nodes), dtype=np.int64, count=n)
    src = np.repeat(np.arange(n, dtype=np.int64), counts)
    dst = np.fromiter(chain.from_iterable(node.successors for node in m.nodes), dtype=np.int64,
                      count=int(counts.sum()))

    # at most one successor per (node, next input)
    input_id, inputs = _row_ids(values[:, :checker.n_in])
    pairs = np.sort(src * inputs + input_id[dst])
    if (pairs[1:] == pairs[:-1]).any():
        return False

    rho_e = Evaluator(b, checker.rho_e)
    legal = rho_e.on_edges(values, src, dst)
    if not m.recovery and not legal.all():
        return False
    if not Evaluator(b, checker.rho_s).on_edges(values, src, dst).all():
        return False

    # every env move ρe allows has its successor
    source_id, sources = _row_ids(values[:, rho_e.cur_support])
    source_rep, _ = _distinct(source_id, sources)
    allowed_of = np.zeros(sources, dtype=np.int64)
    for node in source_rep:
        cur = {b.cur[c]: bool(values[node, c]) for c in rho_e.cur_support}
        allowed_of[source_id[node]] = b.count(b.manager.let(cur, checker.rho_e), checker.n_in)
    answered = np.bincount(src[legal], minlength=n)
    if not np.array_equal(answered, allowed_of[source_id]):
        return False

    # liveness on the edges that count (with recovery, those ρe allows)
    src, dst = src[legal], dst[legal]
    env = goal_masks(b, checker.env_goals, values, src, dst)
    sys = goal_masks(b, checker.sys_goals, values, src, dst)
    every_env = (1 << len(checker.env_goals)) - 1
    for j in range(len(checker.sys_goals)):
        keep = (sys >> j & 1) == 0
        if _covering_component(n, src[keep], dst[keep], env[keep], every_env):
            return False
    return True


def _covering_component(n: int, src: np.ndarray, dst: np.ndarray, masks: np.ndarray, every: int) -> bool:
    """Whether some strongly connected component of the edges has internal edges whose masks
    together cover `every`."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    if len(src) == 0:
        return False
    graph = csr_matrix((np.ones(len(src), dtype=bool), (src, dst)), shape=(n, n))
    count, label = connected_components(graph, directed=True, connection="strong")
    inside = label[src] == label[dst]
    covered = np.zeros(count, dtype=np.int64)
    np.bitwise_or.at(covered, label[src[inside]], masks[inside])
    return bool((covered == every).any())
