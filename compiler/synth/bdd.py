"""Symbolic encoding of a Boolean GR(1) spec in CUDD (through `dd.cudd`) (docs/synthesis.md).

References
----------
- R. Bloem, B. Jobstmann, N. Piterman, A. Pnueli, Y. Sa'ar, *Synthesis of Reactive(1) Designs*,
  JCSS 78(3), 2012: the game structure (θe, θs, ρe, ρs, J^e_i, J^s_j) and cpre (Sect. 3–4).
- J. R. Burch, E. M. Clarke, D. E. Long, *Symbolic model checking with partitioned transition
  relations*, VLSI 1991, and R. K. Ranjan et al., *Efficient BDD algorithms for FSM synthesis and
  verification*, IWLS 1995: conjunctive partitioning with early quantification, used in `cpre`.

Every Boolean variable `v` of the spec gets two BDD variables, its current value and its next value,
adjacent in the initial order (declaration order, as slugs). BDD variables are named by position
(`v3`, `v3'`), so spec names need no quoting. Safety is kept as a list of clusters per side (a
conjunctive partition), ordered so that many next-state variables can be quantified early; `cpre`
conjoins them one by one and quantifies each next-state variable as soon as no later cluster
mentions it. CUDD reorders variables dynamically (group sifting, with a low growth bound).
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass, field

from .cudd import cudd as _cudd

from ..ir import (ENV, SYS, And, Const, Expr, Iff, Implies, Next, Not, Or, Spec, Var, fold)

Function = _cudd.Function

# A cluster stops growing once its BDD has this many nodes (see `_cluster`).
CLUSTER_NODES = 2000
# CUDD's bound on the growth of the BDD while one variable is sifted (its default is 1.2): lower
# bounds give shorter reorderings, which on the heavy corpus files pays more than the orders lost.
REORDER_MAX_GROWTH = 1.05


@dataclass
class Game:
    """A Boolean GR(1) spec as BDDs: the paper's θe, θs, ρe, ρs (partitioned), J^e_i (`env_goals`,
    called A_i below) and J^s_j (`sys_goals`, G_j), over current and next copies of every bit.

    `inputs`/`outputs` are the spec's bit names in declaration order; `x`, `y` the BDD names of their
    current copies and `xp`, `yp` of their next copies.
    """

    bdd: _cudd.BDD
    spec: Spec
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    x: tuple[str, ...]
    y: tuple[str, ...]
    xp: tuple[str, ...]
    yp: tuple[str, ...]
    env_init: Function = None
    sys_init: Function = None
    env_trans: list[Function] = field(default_factory=list)
    sys_trans: list[Function] = field(default_factory=list)
    env_goals: list[Function] = field(default_factory=list)
    sys_goals: list[Function] = field(default_factory=list)
    # cpre schedules: per cluster, the next-state variables quantified right after it
    _sys_schedule: list[frozenset[str]] = field(default_factory=list)
    _env_schedule: list[frozenset[str]] = field(default_factory=list)
    _sys_rest: frozenset[str] = frozenset()
    _env_rest: frozenset[str] = frozenset()
    names: dict[str, tuple[str, str]] = field(default_factory=dict)  # spec bit -> (current, next)
    _swap: dict[str, str] = field(default_factory=dict)

    def translate(self, expr: Expr) -> Function:
        """A BDD of an expression over the spec's bits (current and next)."""
        return _Translator(self.bdd, self.names).expr(expr)

    def with_env_safety(self, extra: list[Function]) -> Game:
        """The same game with more environment safety (conjuncts over current and next bits), in the
        same BDD manager, so fixpoints of the two games can be compared and reused."""
        from dataclasses import replace

        parts = [e for e in extra if e != self.bdd.true]
        if not parts:
            return self
        added = self.bdd.true
        for e in parts:
            added &= e
        trans = _quantification_order(self.bdd, list(self.env_trans) + [added], set(self.xp))
        game = replace(self, env_trans=trans)
        game._env_schedule, game._env_rest = _schedule(self.bdd, trans, set(self.xp))
        return game

    # ------------------------------------------------------------------ construction

    @classmethod
    def build(cls, spec: Spec, *, reordering: bool = True, group_pairs: bool = False,
              cluster_nodes: int = CLUSTER_NODES) -> Game:
        """The game of a Boolean spec (every variable Boolean, formulas without `Eq`)."""
        assert all(v.is_bool for v in spec.variables), "encode_spec first"
        bdd = _cudd.BDD()
        bdd.configure(reordering=False)
        names = [v.name for v in spec.variables]
        bdd_name = {}
        for k, v in enumerate(spec.variables):
            bdd.declare(f"v{k}", f"v{k}'")
            bdd_name[v.name] = (f"v{k}", f"v{k}'")
        if group_pairs:
            for k in range(len(names)):
                bdd.group({f"v{k}": 2})
        inputs = tuple(v.name for v in spec.variables if v.owner == ENV)
        outputs = tuple(v.name for v in spec.variables if v.owner == SYS)
        game = cls(bdd, spec, inputs, outputs,
                   tuple(bdd_name[n][0] for n in inputs), tuple(bdd_name[n][0] for n in outputs),
                   tuple(bdd_name[n][1] for n in inputs), tuple(bdd_name[n][1] for n in outputs))
        game.names = bdd_name
        game._swap = {bdd_name[n][0]: bdd_name[n][1] for n in names}
        if reordering:
            bdd.configure(reordering=True)
        tr = _Translator(bdd, bdd_name)
        game.env_init = tr.conj(f.expr for f in spec.env_init)
        game.sys_init = tr.conj(f.expr for f in spec.sys_init)
        game.env_trans = _cluster(bdd, [tr.expr(f.expr) for f in spec.env_safety], cluster_nodes)
        game.sys_trans = _cluster(bdd, [tr.expr(f.expr) for f in spec.sys_safety], cluster_nodes)
        game.env_goals = [tr.expr(f.expr) for f in spec.env_liveness] or [bdd.true]
        game.sys_goals = [tr.expr(f.expr) for f in spec.sys_liveness] or [bdd.true]
        game.sys_trans = _quantification_order(bdd, game.sys_trans, set(game.yp))
        game.env_trans = _quantification_order(bdd, game.env_trans, set(game.xp))
        game._sys_schedule, game._sys_rest = _schedule(bdd, game.sys_trans, set(game.yp))
        game._env_schedule, game._env_rest = _schedule(bdd, game.env_trans, set(game.xp))
        if reordering:
            bdd.configure(max_growth=REORDER_MAX_GROWTH)
            # one sifting pass over the finished relations before any fixpoint: the order then fits
            # ρe and ρs rather than whatever the translation happened to build last (three_robots_three_items:
            # 78 s → 32 s; smaller gains on most LTLMoP and generated files)
            bdd.reorder()
        return game

    # ------------------------------------------------------------------ operators

    def prime(self, u: Function) -> Function:
        """u(x, y) ↦ u(x', y') for a predicate over current variables."""
        return self.bdd._swap(u, self._swap)

    def unprime(self, u: Function) -> Function:
        """u(x', y') ↦ u(x, y) for a predicate over next variables."""
        return self.bdd._swap(u, self._swap)

    def sys_step(self, target: Function) -> Function:
        """∃y'. ρs ∧ target: for (x, y, x'), some legal next output reaching `target`."""
        u = target
        for cluster, quantified in zip(self.sys_trans, self._sys_schedule):
            u = _cudd.and_exists(u, cluster, quantified) if quantified else u & cluster
        if self._sys_rest:
            u = self.bdd.quantify(u, self._sys_rest)
        return u

    def env_forall(self, u: Function) -> Function:
        """∀x'. ρe ⇒ u, for u over (x, y, x')."""
        for cluster, quantified in zip(self.env_trans, self._env_schedule):
            u = _cudd.or_forall(~cluster, u, quantified) if quantified else u | ~cluster
        if self._env_rest:
            u = self.bdd.quantify(u, self._env_rest, forall=True)
        return u

    def cpre(self, target: Function) -> Function:
        """The controllable predecessor of a set of transitions (BJPPS 2012, with slugs's
        transition-based targets): cpre(T) = ∀x'. (ρe ⇒ ∃y'. ρs ∧ T)."""
        return self.env_forall(self.sys_step(target))

    def env_trans_all(self) -> Function:
        u = self.bdd.true
        for c in self.env_trans:
            u &= c
        return u

    def sys_trans_all(self) -> Function:
        u = self.bdd.true
        for c in self.sys_trans:
            u &= c
        return u

    def peak_nodes(self) -> int:
        return int(self.bdd.statistics()["peak_live_nodes"])

    @contextmanager
    def reordering_paused(self):
        """CUDD's automatic reordering off for the block (and back as it was after it), for BDDs that
        are thrown away soon after: a reordering then fits the order to them, not to the game."""
        was = self.bdd.configure(reordering=False)["reordering"]
        try:
            yield
        finally:
            self.bdd.configure(reordering=was)


def _cluster(bdd: _cudd.BDD, parts: list[Function], limit: int) -> list[Function]:
    """Greedy conjunctive clustering: conjoin parts in order while the cluster stays below `limit`
    nodes (Ranjan et al. 1995). Constant-true parts vanish; a false part makes the relation false."""
    clusters: list[Function] = []
    current = None
    for p in parts:
        if p == bdd.true:
            continue
        if p == bdd.false:
            return [bdd.false]
        if current is None:
            current = p
            continue
        joined = current & p
        if len(joined) <= limit:
            current = joined
        else:
            clusters.append(current)
            current = p
    if current is not None:
        clusters.append(current)
    return clusters


def _quantification_order(bdd: _cudd.BDD, clusters: list[Function], quantified: set[str]
                          ) -> list[Function]:
    """Clusters in the order that quantifies the most variables early (Ranjan et al. 1995, greedy):
    next comes the cluster with the most variables of `quantified` that no other remaining cluster
    mentions (ties keep the given order)."""
    supports = [bdd.support(c) & quantified for c in clusters]
    remaining = list(range(len(clusters)))
    order = []
    while remaining:
        def private(k: int) -> int:
            others = set().union(*(supports[o] for o in remaining if o != k))
            return len(supports[k] - others)

        best = max(remaining, key=private)
        order.append(best)
        remaining.remove(best)
    return [clusters[k] for k in order]


def _schedule(bdd: _cudd.BDD, clusters: list[Function], quantified: set[str]
              ) -> tuple[list[frozenset[str]], frozenset[str]]:
    """Early quantification: after cluster k, quantify the variables of `quantified` that occur in
    cluster k and in no later one; the variables in no cluster are quantified at the end."""
    supports = [bdd.support(c) & quantified for c in clusters]
    seen_later: set[str] = set()
    schedule: list[frozenset[str]] = [frozenset()] * len(clusters)
    for k in range(len(clusters) - 1, -1, -1):
        schedule[k] = frozenset(supports[k] - seen_later)
        seen_later |= supports[k]
    return schedule, frozenset(quantified - seen_later)


class _Translator:
    """IR expressions to BDDs (`ir.fold`: iterative, memoized by node identity across calls; slugsin
    formulas are DAGs)."""

    def __init__(self, bdd: _cudd.BDD, names: dict[str, tuple[str, str]]):
        self.bdd = bdd
        self.names = names
        self.memo: dict[tuple[int, bool], Function] = {}
        self.keep: list[Expr] = []  # keeps translated nodes alive so their ids stay unique

    def conj(self, exprs) -> Function:
        u = self.bdd.true
        for e in exprs:
            u &= self.expr(e)
        return u

    def expr(self, root: Expr) -> Function:
        self.keep.append(root)
        return fold(root, self._visit, self.memo)

    def _visit(self, node: Expr, primed: bool, vals: list[Function]) -> Function:
        if isinstance(node, Var):
            return self.bdd.var(self.names[node.name][1 if primed else 0])
        if isinstance(node, Const):
            return self.bdd.true if node.value else self.bdd.false
        if isinstance(node, Next):
            assert not primed, "`next` nested twice"
            return vals[0]
        if isinstance(node, Not):
            return ~vals[0]
        if isinstance(node, And):
            return _fold(vals, True) if vals else self.bdd.true
        if isinstance(node, Or):
            return _fold(vals, False) if vals else self.bdd.false
        if isinstance(node, Implies):
            return ~vals[0] | vals[1]
        if isinstance(node, Iff):
            return vals[0].equiv(vals[1])
        raise AssertionError(f"unexpected node {node!r} (Eq must be encoded first)")


def _fold(vals: list[Function], conjunction: bool) -> Function:
    """Balanced n-ary conjunction or disjunction (balanced trees keep intermediate BDDs small)."""
    assert vals
    while len(vals) > 1:
        nxt = []
        for k in range(0, len(vals) - 1, 2):
            nxt.append(vals[k] & vals[k + 1] if conjunction else vals[k] | vals[k + 1])
        if len(vals) % 2:
            nxt.append(vals[-1])
        vals = nxt
    return vals[0]
