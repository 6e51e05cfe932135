"""Strategy extraction: the rings as a symbolic strategy, and the explicit Mealy machine.

References
----------
- R. Bloem, B. Jobstmann, N. Piterman, A. Pnueli, Y. Sa'ar, *Synthesis of Reactive(1) Designs*,
  JCSS 78(3), 2012, Sect. 5: the strategy with memory j (the system goal pursued) that moves down
  the rings of Y towards goal j, or stays in X while the environment misses its goal i.
- slugs's explicit strategy (Ehlers, Raman, *Slugs: Extensible GR(1) Synthesis*, CAV 2016): the
  transition choice per (state, next input) from the first ring that offers one, and the goal
  counter that skips every goal the transition satisfies ("stuttering avoidance").

The machine is built symbolically, then listed: the relation F_j(s, x', y') of each goal is made
functional in y', the reachable (state, goal) pairs are computed by breadth-first image
computation, and nodes and edges are enumerated in bulk (`enumerate.models`).
"""

from __future__ import annotations

import numpy as np

from .bdd import Function, Game
from .enumerate import models
from .gr1 import Rings
from .machine import MAX_EDGES, MAX_STATES, STRATEGY, Machine, MachineTooLarge, NodeArrays, NodeTable


# list an edge's two states in one word when they fit (else as two words each, as wide specs are)
ONE_WORD_EDGES = True


class SymbolicStrategy:
    """The system's winning strategy as BDDs: the winning region `Z` and, per system goal j, the
    `rings[j]` (Y and X iterates of the last Z iteration, see `gr1.Rings`).

    `relation(j)` is the strategy for goal j as a BDD over (x, y, x', y') (BDD names of
    `game.x`, `game.y`, `game.xp`, `game.yp`): for every state in Z and every next input allowed
    by ρe exactly one next output, legal for ρs and taken from the first ring (m, i) that offers
    a move to (G_j ∧ Z') ∨ Y[m]' ∨ (¬A_i ∧ X[m][i]'). `next_goal(j, k)` is the set of
    transitions after which goal k is pursued; `move` evaluates the strategy on one state.

    Recovery (Sect. 3.2 of DeCastro et al. 2015, after Wong, Ehlers, Kress-Gazit 2014): with
    `tolerated`, a weaker environment relation (ρe without some assumptions), the strategy also
    answers the inputs that only `tolerated` allows, with the first ring move that exists, so a
    play that breaks those assumptions now and then stays in Z whenever it can.
    """

    def __init__(self, game: Game, Z: Function, rings: list[Rings], tolerated: Function | None = None):
        assert len(rings) == len(game.sys_goals)
        self.game = game
        self.Z = Z
        self.rings = rings
        self.tolerated = tolerated
        self._relation: dict[int, Function] = {}
        self._env = None

    @property
    def env_trans(self) -> Function:
        """ρe, the environment moves the strategy must answer."""
        if self._env is None:
            self._env = self.game.env_trans_all()
        return self._env

    @property
    def answered(self) -> Function:
        """The environment moves the strategy answers: ρe, and with recovery also the moves of the
        weaker `tolerated` relation (ρe without the assumptions that may be violated) wherever a
        legal move back into Z exists."""
        return self.env_trans if self.tolerated is None else self.env_trans | self.tolerated

    def relation(self, j: int) -> Function:
        """F_j(x, y, x', y'): deterministic in y', defined on Z ∧ ρe (cached)."""
        found = self._relation.get(j)
        if found is None:
            found = self._relation[j] = self._build(j)
        return found

    def _build(self, j: int) -> Function:
        g = self.game
        bdd = g.bdd
        reached = g.sys_goals[j] & g.prime(self.Z)
        ring = self.rings[j]
        covered = bdd.false
        choice = bdd.false
        not_A = [~a for a in g.env_goals]
        for m, row in enumerate(ring.X):
            base = reached | g.prime(ring.Y[m]) if m else reached
            for i, X in enumerate(row):
                target = base | (not_A[i] & g.prime(X))
                offered = g.sys_step(target) & ~covered
                if offered == bdd.false:
                    continue
                choice |= offered & target
                covered |= offered
        domain = self.Z & self.env_trans
        assert (domain & ~covered) == bdd.false, "every state of Z has a move for every input"
        if self.tolerated is not None:
            # recovery: moves that break an assumption get an answer where some ring offers one
            domain = domain | (self.Z & self.tolerated & ~self.env_trans & covered)
        choice = choice & domain
        for c in g.sys_trans:
            choice &= c
        return determinize(bdd, choice, g.yp)

    def next_goal(self, j: int, k: int) -> Function:
        """The transitions after which goal k follows goal j: j is met and so are j+1, ..., k-1
        (cyclically), but k is not; k = j also when no goal or every goal is met (slugs)."""
        goals = self.game.sys_goals
        n = len(goals)
        bdd = self.game.bdd
        if k == j:
            every = bdd.true
            for G in goals:
                every &= G
            return ~goals[j] | every
        u = bdd.true
        t = j
        while t != k:
            u &= goals[t]
            t = (t + 1) % n
        return u & ~goals[k]

    def move(self, state: dict[str, bool], j: int, next_inputs: dict[str, bool]
             ) -> tuple[dict[str, bool], int] | None:
        """The next outputs and next goal for one state (spec bit names), goal j and next input;
        None if the state is outside Z or the input is not allowed by ρe."""
        g = self.game
        values = {g.names[n][0]: bool(v) for n, v in state.items()}
        values.update({g.names[n][1]: bool(v) for n, v in next_inputs.items()})
        u = g.bdd.let(values, self.relation(j))
        if u == g.bdd.false:
            return None
        pick = g.bdd.pick(u, care_vars=set(g.yp))
        assert pick is not None
        outputs = {n: pick[g.names[n][1]] for n in g.outputs}
        full = dict(values)
        full.update({g.names[n][1]: v for n, v in outputs.items()})
        for k in range(len(g.sys_goals)):
            if g.bdd.let(full, self.next_goal(j, k)) == g.bdd.true:
                return outputs, k
        raise AssertionError("the next-goal partition covers every transition")


def determinize(bdd, relation: Function, choose: tuple[str, ...]) -> Function:
    """The largest function inside `relation` that picks, for every assignment of the other
    variables, the least value of the `choose` variables (in the given order, false first)."""
    u = relation
    rest = set(choose)
    for v in choose:
        # where v = false is possible, forbid v = true
        can_false = bdd.quantify(u & ~bdd.var(v), rest)
        u = u & (~bdd.var(v) | ~can_false)
    return u


def initial_states(strategy: SymbolicStrategy, robotics_init: bool) -> Function:
    """The machine's initial states (x, y): all of θe ∧ θs with `robotics_init`, else one y (the
    least) for every x ⊨ θe."""
    g = strategy.game
    init = g.env_init & g.sys_init & strategy.Z
    if robotics_init:
        return init
    return determinize(g.bdd, init, g.y)


def extract(strategy: SymbolicStrategy, *, robotics_init: bool = False, max_states: int = MAX_STATES,
            max_edges: int = MAX_EDGES, stats: dict | None = None) -> Machine:
    """The explicit strategy of machine.py: nodes (state, (j,)) reachable from the initial states
    under `relation(j)`, the goal counter advancing as slugs's.

    The sizes are counted symbolically first: `MachineTooLarge` when they exceed the limits.
    With recovery, `stats["recovery_edges"]` receives the number of transitions that answer an
    input ρe forbids."""
    g = strategy.game
    bdd = g.bdd
    n_goals = len(g.sys_goals)
    current = g.x + g.y
    nxt = g.xp + g.yp
    cur_set = set(current)
    # per (j, k): the transitions that pursue j now and k next
    steps: dict[tuple[int, int], Function] = {}
    for j in range(n_goals):
        F = strategy.relation(j) & strategy.answered
        for k in range(n_goals):
            T = F & strategy.next_goal(j, k) if n_goals > 1 else F
            if T != bdd.false:
                steps[(j, k)] = T
    # breadth-first reachability over (state, goal) pairs
    reach = [bdd.false] * n_goals
    frontier = [bdd.false] * n_goals
    frontier[0] = initial_states(strategy, robotics_init)
    layers: list[list[Function]] = []
    while any(f != bdd.false for f in frontier):
        layers.append(frontier)
        for j in range(n_goals):
            reach[j] = reach[j] | frontier[j]
        new = [bdd.false] * n_goals
        for (j, k), T in steps.items():
            if frontier[j] == bdd.false:
                continue
            image = g.unprime(bdd.quantify(frontier[j] & T, cur_set))
            new[k] = new[k] | image
        frontier = [new[k] & ~reach[k] for k in range(n_goals)]

    width = len(current)
    # the transitions taken from the reached states, per (j, k): counted now, listed below
    taken = {jk: reach[jk[0]] & T for jk, T in steps.items()}
    taken = {jk: E for jk, E in taken.items() if E != bdd.false}
    states = sum(_count(bdd, r, width) for r in reach)
    edges = sum(_count(bdd, E, 2 * width) for E in taken.values())
    if states > max_states or edges > max_edges:
        raise MachineTooLarge(STRATEGY, states, edges, max_states, max_edges)
    if stats is not None and strategy.tolerated is not None:
        stats["recovery_edges"] = sum(_count(bdd, E & ~strategy.env_trans, 2 * width) for E in taken.values())

    # list nodes: layer by layer, goal by goal, states in increasing order of their bits
    columns = {v: c for c, v in enumerate(current)}
    words = max(1, (width + 63) // 64)
    keys = []
    n_init = 0
    for layer in layers:
        for j in range(n_goals):
            if layer[j] == bdd.false:
                continue
            rows = models(bdd, layer[j], columns, width)
            rows = _sorted_rows(rows)
            keys.append(np.concatenate((rows, np.full((len(rows), 1), j, dtype=np.uint64)), axis=1))
            if layer is layers[0]:
                n_init += len(rows)
    node_keys = np.concatenate(keys) if keys else np.zeros((0, words + 1), dtype=np.uint64)
    count = len(node_keys)
    index = _KeyIndex(node_keys, width)

    # list edges per (j, k) from the reached states; successors ordered by their key
    succ_src, succ_dst = [], []
    # both states of an edge in one word when they fit (next bits from `width`), else words each
    one_word = ONE_WORD_EDGES and index.shift is not None and 2 * width <= 64
    offset = width if one_word else words * 64
    pair_columns = {**columns, **{v: offset + c for c, v in enumerate(nxt)}}
    if one_word:
        mask = np.uint64((1 << width) - 1)
        for (j, k), E in taken.items():
            rows = models(bdd, E, pair_columns, 2 * width)[:, 0]
            succ_src.append(index.lookup_states(rows & mask, j))
            succ_dst.append(index.lookup_states(rows >> np.uint64(width), k))
    else:
        for (j, k), E in taken.items():
            rows = models(bdd, E, pair_columns, 2 * words * 64)
            src = np.concatenate((rows[:, :words], np.full((len(rows), 1), j, dtype=np.uint64)), axis=1)
            dst = np.concatenate((rows[:, words:], np.full((len(rows), 1), k, dtype=np.uint64)), axis=1)
            succ_src.append(index.lookup(src))
            succ_dst.append(index.lookup(dst))
    # sorted by (source, successor) as one integer key: count² is far below 2⁶³
    edge_keys = np.concatenate(succ_src) * count + np.concatenate(succ_dst) if succ_src \
        else np.zeros(0, dtype=np.int64)
    edge_keys.sort()
    src, dst = np.divmod(edge_keys, max(count, 1))
    offsets = np.zeros(count + 1, dtype=np.int64)
    np.cumsum(np.bincount(src, minlength=count), out=offsets[1:])

    arrays = NodeArrays(_valuations(node_keys[:, :words], width), node_keys[:, words:].astype(np.int64),
                        offsets, dst.astype(np.int64, copy=False))   # no copy of the millions of edges
    return Machine(STRATEGY, g.spec, g.inputs, g.outputs, NodeTable(arrays), tuple(range(n_init)),
                   robotics_init=robotics_init, recovery=strategy.tolerated is not None)


def _count(bdd, u: Function, nvars: int) -> int:
    return 0 if u == bdd.false else int(round(bdd.count(u, nvars=nvars)))


def _sorted_rows(rows: np.ndarray) -> np.ndarray:
    if len(rows) < 2:
        return rows
    order = np.lexsort(rows.T[::-1])
    return rows[order]


class _KeyIndex:
    """Positions of multi-word keys in a table of distinct keys (vectorized binary search). Keys
    that fit in 63 bits (state bits and goal) are searched as integers, others bytewise."""

    def __init__(self, table: np.ndarray, width: int):
        self.shift = None
        goal_bits = int(table[:, -1].max()).bit_length() if len(table) else 0
        if table.shape[1] == 2 and width + goal_bits <= 63:
            self.shift = np.uint64(goal_bits)
        packed = self._pack(table)
        self.order = np.argsort(packed, kind="stable")
        self.sorted = packed[self.order]
        assert len(np.unique(self.sorted)) == len(self.sorted), "node keys are distinct"

    def _pack(self, keys: np.ndarray) -> np.ndarray:
        if self.shift is not None:
            return ((keys[:, 0] << self.shift) | keys[:, 1]).astype(np.int64)
        dtype = np.dtype((np.void, 8 * keys.shape[1]))
        return np.ascontiguousarray(_big_endian(keys)).view(dtype).ravel()

    def lookup(self, keys: np.ndarray) -> np.ndarray:
        return self._find(self._pack(keys))

    def lookup_states(self, states: np.ndarray, goal: int) -> np.ndarray:
        """`lookup` of keys given as one word of state bits each and one goal for all (integer keys only)."""
        return self._find(((states << self.shift) | np.uint64(goal)).astype(np.int64))

    def _find(self, packed: np.ndarray) -> np.ndarray:
        at = np.searchsorted(self.sorted, packed)
        assert np.all(at < len(self.sorted)) and np.all(self.sorted[np.minimum(at, len(self.sorted) - 1)] == packed), \
            "every successor is a node"
        return self.order[at]


def _big_endian(a: np.ndarray) -> np.ndarray:
    # byte order that makes bytewise comparison of rows agree with numeric order
    return a.astype(">u8")


def _valuations(words: np.ndarray, width: int) -> np.ndarray:
    bits = np.zeros((len(words), width), dtype=bool)
    for c in range(width):
        bits[:, c] = (words[:, c // 64] >> np.uint64(c % 64)) & np.uint64(1)
    return bits
