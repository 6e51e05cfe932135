"""Independent checker of explicit strategies and counterstrategies (docs/synthesis.md, "The checker").

It certifies a `Machine` against the promises of `rmc.compiler.synth.machine` without re-running the
fixpoint and without sharing code with the solver: formulas get their own small BDD translation
(`dd`), transitions are checked node by node on restrictions of ρe and ρs, and liveness is checked
on the explicit graph with strongly connected components.

Liveness in a finite graph: an infinite run eventually stays inside one strongly connected set of
edges and uses each of them infinitely often. So a strategy is live iff, for every system goal g,
no SCC of the edges *not* satisfying g has internal edges satisfying every environment goal; a
counterstrategy is winning iff, for every environment goal i, the edges not satisfying i form no
cycle, and no SCC has internal edges satisfying every system goal. Goals are judged on edges
(current node, successor), so goals with `Next` need no special case. All cycles are checked, not
only those reachable from the initial nodes.

>>> from rmc.compiler.ir import Formula, Iff, Next, Spec, Var, Variable, ENV, SYS
>>> from rmc.compiler.synth.machine import Machine, Node
>>> spec = Spec("echo", (Variable("r", ENV), Variable("g", SYS)),
...             sys_safety=(Formula(Iff(Next(Var("g")), Next(Var("r")))),))
>>> nodes = (Node((False, False), (0,), (0, 1)), Node((True, True), (0,), (0, 1)))
>>> check(Machine("strategy", spec, ("r",), ("g",), nodes, (0, 1))).ok
True
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass
from typing import Iterable, Sequence

from ..ir import SECTION_TITLES, And, Const, Eq, Expr, Formula, Iff, Implies, Next, Not, Or, Var
from .machine import COUNTERSTRATEGY, STRATEGY, Machine

from .cudd import cudd as _dd

LIMIT = 20          # problems kept in a report
BULK_EDGES = 4096   # strategies with more edges are first checked in bulk (`bulkcheck`)
SHOW_NODES = 8      # node indices shown for a strongly connected component
SHOW_CYCLE = 12     # nodes shown of a witness cycle
SHOW_BITS = 8       # inputs (or outputs) beyond which only the set bits are shown
PRIME = "'"

Edge = tuple[int, int, int, int]   # source, target, env goal mask, sys goal mask
ENV_MASK, SYS_MASK = 2, 3          # positions of the masks in an Edge


@dataclass(frozen=True)
class CheckReport:
    """The verdict of a check: `ok` when `problems` is empty."""

    ok: bool
    problems: tuple[str, ...]
    nodes: int
    edges: int
    seconds: float

    def raise_if_failed(self) -> None:
        if not self.ok:
            raise AssertionError("machine check failed:\n  " + "\n  ".join(self.problems))

    def __str__(self) -> str:
        verdict = "ok" if self.ok else f"{len(self.problems)} problem(s)"
        return f"{verdict}: {self.nodes} nodes, {self.edges} edges, {self.seconds:.3f} s"


def check(machine: Machine) -> CheckReport:
    """Check a strategy or a counterstrategy, by `machine.kind`."""
    if machine.kind == COUNTERSTRATEGY:
        return check_counterstrategy(machine)
    return check_strategy(machine)


def check_strategy(machine: Machine) -> CheckReport:
    """Check the system's Mealy machine: initial coverage, safety for every env move, liveness."""
    return _run(machine, STRATEGY)


def check_counterstrategy(machine: Machine) -> CheckReport:
    """Check the environment's strategy: initial states, legal env moves, all sys answers, liveness."""
    return _run(machine, COUNTERSTRATEGY)


# ------------------------------------------------------------------------------------ bookkeeping

class _Stop(Exception):
    """Raised when later checks would be meaningless (the problem is already recorded)."""


class _Problems:
    def __init__(self, limit: int = LIMIT):
        self.kept: list[str] = []
        self.total = 0
        self.limit = limit
        self.stopped = False

    def add(self, text: str) -> None:
        self.total += 1
        if len(self.kept) < self.limit:
            self.kept.append(text)

    @property
    def full(self) -> bool:
        return len(self.kept) >= self.limit

    def result(self) -> tuple[str, ...]:
        extra = self.total - len(self.kept)
        tail = (f"... and {extra} more problem(s)",) if extra else ()
        if self.stopped:
            tail += (f"(checking stopped after the first {self.limit} problems)",)
        return tuple(self.kept) + tail


def _run(machine: Machine, kind: str) -> CheckReport:
    start = time.perf_counter()
    problems = _Problems()
    edges = sum(len(n.successors) for n in machine.nodes)
    try:
        if machine.kind != kind:
            problems.add(f"machine kind is {machine.kind!r}, expected {kind!r}")
            raise _Stop
        checker = _Checker(machine, problems)
        checker.structure()
        if kind == STRATEGY:
            checker.strategy()
        else:
            checker.counterstrategy()
    except _Stop:
        problems.stopped = problems.full
    seconds = time.perf_counter() - start
    found = problems.result()
    return CheckReport(not found, found, len(machine.nodes), edges, seconds)


def _describe(section: str, k: int, formula: Formula) -> str:
    text = f"{SECTION_TITLES[section]} #{k + 1}"
    prov = formula.provenance
    if prov.span is not None:
        text += f" at {prov.span.location()}"
    if prov.note:
        text += f" ({prov.note})"
    return text


# --------------------------------------------------------------------------------- BDD translation

class _Bdd:
    """Formulas over the machine's bits as BDDs: bit i is `c{i}` now and `n{i}` next (interleaved)."""

    def __init__(self, names: Sequence[str]):
        # CUDD's default cache costs ~10 ms to allocate, a lot for tiny machines; it grows as needed.
        self.manager = _dd.BDD(initial_cache_size=1 << 12)
        self.index = {name: i for i, name in enumerate(names)}
        self.cur = [f"c{i}" for i in range(len(names))]
        self.nxt = [f"n{i}" for i in range(len(names))]
        for c, n in zip(self.cur, self.nxt):
            self.manager.declare(c, n)
        self.manager.configure(reordering=True)
        self.true_id, self.false_id = int(self.manager.true), int(self.manager.false)
        self.memo: dict[tuple[int, bool], object] = {}
        self.keep: list[Expr] = []   # keeps translated expressions alive so their ids stay unique

    def expr(self, e: Expr):
        """The BDD of `e` (iterative, memoized by node identity: slugsin formulas are DAGs)."""
        bdd, memo = self.manager, self.memo
        self.keep.append(e)
        stack: list[tuple[Expr, bool, bool]] = [(e, False, False)]
        while stack:
            node, primed, ready = stack.pop()
            key = (id(node), primed)
            if key in memo:
                continue
            if isinstance(node, Const):
                memo[key] = bdd.true if node.value else bdd.false
                continue
            if isinstance(node, Var):
                if node.name not in self.index:
                    raise _SpecError(f"a formula mentions `{node.name}`, which is no bit of the machine")
                i = self.index[node.name]
                memo[key] = bdd.var(self.nxt[i] if primed else self.cur[i])
                continue
            if isinstance(node, Eq):
                raise _SpecError(f"a formula tests enumeration `{node.name}`: the machine's spec must be "
                                 "the Boolean encoding (encode_spec)")
            inner = primed
            if isinstance(node, Next):
                if primed:
                    raise _SpecError("a formula nests `next`")
                inner = True
            kids = node.children()
            if not ready:
                stack.append((node, primed, True))
                stack.extend((c, inner, False) for c in kids if (id(c), inner) not in memo)
                continue
            vals = [memo[(id(c), inner)] for c in kids]
            if isinstance(node, (Next,)):
                memo[key] = vals[0]
            elif isinstance(node, Not):
                memo[key] = ~vals[0]
            elif isinstance(node, And):
                acc = bdd.true
                for v in vals:
                    acc &= v
                memo[key] = acc
            elif isinstance(node, Or):
                acc = bdd.false
                for v in vals:
                    acc |= v
                memo[key] = acc
            elif isinstance(node, Implies):
                memo[key] = ~vals[0] | vals[1]
            elif isinstance(node, Iff):
                memo[key] = bdd.apply("<=>", vals[0], vals[1])
            else:
                raise _SpecError(f"unknown expression node {type(node).__name__}")
        return memo[(id(e), False)]

    def holds(self, u, assignment: dict) -> bool:
        """The value of `u` under `assignment`, which sets every variable of u's support.

        A walk from the root (complemented edges flip the value): far cheaper than `let`, which
        builds the restricted BDD."""
        true_id, false_id = self.true_id, self.false_id
        flip = False
        while True:
            key = int(u)
            if key == true_id:
                return not flip
            if key == false_id:
                return flip
            if u.negated:
                flip = not flip
            u = u.high if assignment[u.var] else u.low

    def conj(self, bdds: Iterable):
        acc = self.manager.true
        for b in bdds:
            acc &= b
        return acc

    def count(self, u, nvars: int) -> int:
        if u == self.manager.false:
            return 0
        if u == self.manager.true:
            return 1 << nvars
        return int(round(self.manager.count(u, nvars=nvars)))


class _SpecError(Exception):
    pass


# -------------------------------------------------------------------------------------- the checks

class _Checker:
    def __init__(self, machine: Machine, problems: _Problems):
        self.m = machine
        self.p = problems
        spec = machine.spec
        self.n_in = len(machine.inputs)
        self.n_out = len(machine.outputs)
        self.width = self.n_in + self.n_out
        if any(not v.is_bool for v in spec.variables):
            self.p.add("the machine's spec has enumerations: it must be the Boolean encoding (encode_spec)")
            raise _Stop
        if machine.inputs != tuple(v.name for v in spec.inputs) or \
                machine.outputs != tuple(v.name for v in spec.outputs):
            self.p.add(f"machine bits inputs={list(machine.inputs)} outputs={list(machine.outputs)} differ "
                       f"from the spec's inputs={[v.name for v in spec.inputs]} "
                       f"outputs={[v.name for v in spec.outputs]}")
            raise _Stop
        self.b = _Bdd(machine.variables)
        try:
            self.f = {s: [self.b.expr(f.expr) for f in fs] for s, fs in spec.sections()}
        except _SpecError as err:
            self.p.add(f"cannot translate the spec: {err}")
            raise _Stop
        self.theta_e = self.b.conj(self.f["env_init"])
        self.theta_s = self.b.conj(self.f["sys_init"])
        self.rho_e = self.b.conj(self.f["env_safety"])
        self.rho_s = self.b.conj(self.f["sys_safety"])
        self.b.manager.configure(reordering=False)   # the checks below only restrict and evaluate
        true = self.b.manager.true
        self.env_goals = self.f["env_liveness"] or [true]
        self.sys_goals = self.f["sys_liveness"] or [true]
        self._seen: dict[tuple, bool] = {}
        self.env_eval = _Goals(self.b, self.env_goals)
        self.sys_eval = _Goals(self.b, self.sys_goals)
        self._check_supports()

    # ---------------------------------------------------------------------------- display helpers

    def show(self, values: Sequence[bool], names: Sequence[str], prime: str = "") -> str:
        """`a=1 b=0`; for more than SHOW_BITS bits only the ones that are set."""
        if len(names) <= SHOW_BITS:
            return " ".join(f"{n}{prime}={int(bool(v))}" for n, v in zip(names, values))
        on = [f"{n}{prime}=1" for n, v in zip(names, values) if v]
        return " ".join(on) + ", others 0" if on else "all 0"

    def node(self, u: int) -> str:
        val = self.m.nodes[u].valuation
        return (f"node {u} [{self.show(val[:self.n_in], self.m.inputs)} | "
                f"{self.show(val[self.n_in:], self.m.outputs)}]")

    def pick(self, u, bdd_names: Sequence[str]) -> tuple[bool, ...]:
        """One satisfying assignment of `u` over `bdd_names`."""
        found = self.b.manager.pick(u, care_vars=set(bdd_names))
        return tuple(bool(found.get(n, False)) for n in bdd_names)

    def violated(self, section: str, assignment: dict) -> str:
        """Names of the formulas of `section` false under a complete current+next assignment."""
        bdd = self.b.manager
        bad = [_describe(section, k, f) for k, (f, u) in
               enumerate(zip(self.m.spec.section(section), self.f[section]))
               if bdd.let(assignment, u) != bdd.true]
        return ", ".join(bad[:3]) + (f" and {len(bad) - 3} more" if len(bad) > 3 else "")

    # --------------------------------------------------------------------------------- structure

    def _check_supports(self) -> None:
        b = self.b
        cur_in = set(b.cur[:self.n_in])
        allowed = {
            "env_init": cur_in,
            "sys_init": set(b.cur),
            "env_safety": set(b.cur) | set(b.nxt[:self.n_in]),
        }
        bad = False
        for section, names in allowed.items():
            for k, u in enumerate(self.f[section]):
                extra = self.b.manager.support(u) - names
                if extra:
                    self.p.add(f"{_describe(section, k, self.m.spec.section(section)[k])} mentions "
                               f"{self._bit_names(extra)}, which it may not")
                    bad = True
        if bad:
            raise _Stop

    def _bit_names(self, bdd_names: Iterable[str]) -> str:
        out = []
        for n in sorted(bdd_names):
            name = self.m.variables[int(n[1:])]
            out.append(name + ("'" if n[0] == "n" else ""))
        return ", ".join(f"`{n}`" for n in out)

    def structure(self) -> None:
        """Widths, indices and rank shapes; stops when nodes cannot be read at all."""
        m, n = self.m, len(self.m.nodes)
        rank_len = 1 if m.kind == STRATEGY else 3
        bounds = (len(self.sys_goals),) if m.kind == STRATEGY else (len(self.sys_goals), len(self.env_goals))
        fatal = False
        for u, node in enumerate(m.nodes):
            if len(node.valuation) != self.width:
                self.p.add(f"node {u} has {len(node.valuation)} values, expected {self.width}")
                fatal = True
            bad = [s for s in node.successors if not 0 <= s < n]
            if bad:
                self.p.add(f"node {u} has successor indices {bad} outside 0..{n - 1}")
                fatal = True
            if len(node.rank) != rank_len or any(not 0 <= r < hi for r, hi in zip(node.rank, bounds)) \
                    or any(r < 0 for r in node.rank):
                self.p.add(f"node {u} has rank {node.rank}, expected {rank_len} number(s) with goal indices "
                           f"below {bounds}")
            if m.kind == COUNTERSTRATEGY and (node.env_move is None or len(node.env_move) != self.n_in):
                self.p.add(f"node {u} has env move {node.env_move}, expected {self.n_in} input values")
                fatal = True
        bad = [i for i in m.initial if not 0 <= i < n]
        if bad:
            self.p.add(f"initial node indices {bad} outside 0..{n - 1}")
            fatal = True
        if fatal:
            raise _Stop

    # ---------------------------------------------------------------------------------- strategies

    def strategy(self) -> None:
        m, b, bdd = self.m, self.b, self.b.manager
        vals = [tuple(map(bool, node.valuation)) for node in m.nodes]
        both = self.theta_e & self.theta_s
        good = [i for i in m.initial if self._initial_ok(i, vals[i], both)]
        if m.robotics_init:
            covered = self._cubes(b.cur, (vals[i] for i in good))
            missing = both & ~covered
            if missing != bdd.false:
                x = self.pick(missing, b.cur)
                self.p.add(f"no initial node for [{self.show(x[:self.n_in], m.inputs)} | "
                           f"{self.show(x[self.n_in:], m.outputs)}], which satisfies env and sys init "
                           f"({b.count(missing, self.width)} such states uncovered)")
        else:
            covered = self._cubes(b.cur[:self.n_in], (vals[i][:self.n_in] for i in good))
            missing = self.theta_e & ~covered
            if missing != bdd.false:
                x = self.pick(missing, b.cur[:self.n_in])
                self.p.add(f"no initial node for input [{self.show(x, m.inputs)}], which satisfies env "
                           f"init ({b.count(missing, self.n_in)} such inputs uncovered)")
        if sum(len(node.successors) for node in m.nodes) > BULK_EDGES:
            from .bulkcheck import verdict

            if verdict(self):
                return      # the walk would find nothing; it runs to say what is wrong
        self.strategy_transitions(vals)

    def strategy_transitions(self, vals: list[tuple[bool, ...]]) -> None:
        """Node by node: a legal successor for every env move, safe answers, then liveness."""
        m, b, bdd = self.m, self.b, self.b.manager
        cache: dict[tuple[bool, ...], tuple] = {}
        next_assign: dict[int, dict] = {}
        edges: list[Edge] = []
        next_in = b.nxt[:self.n_in]
        for u, node in enumerate(m.nodes):
            v = vals[u]
            entry = cache.get(v)
            if entry is None:
                cur = self._cur(v)
                entry = (bdd.let(cur, self.rho_e), bdd.let(cur, self.rho_s),
                         self.env_eval.at_source(v, cur), self.sys_eval.at_source(v, cur))
                cache[v] = entry
            moves, answers, env_g, sys_g = entry
            seen: dict[tuple[bool, ...], int] = {}
            legal = 0
            for s in node.successors:
                nx = next_assign.get(s)
                if nx is None:
                    nx = next_assign[s] = dict(zip(b.nxt, vals[s]))
                edges.append((u, s, self.env_eval.on_edge(env_g, vals[s], nx),
                              self.sys_eval.on_edge(sys_g, vals[s], nx)))
                x2 = vals[s][:self.n_in]
                if x2 in seen:
                    self.p.add(f"{self.node(u)} has two successors, {seen[x2]} and {s}, for env move "
                               f"[{self.show(x2, m.inputs, PRIME)}]")
                    continue
                seen[x2] = s
                if not self._holds(moves, vals[s], nx):
                    if m.recovery:   # an answer to a broken assumption: no run that counts uses it
                        edges.pop()
                    else:
                        self.p.add(f"{self.node(u)} has successor {s} for env move "
                                   f"[{self.show(x2, m.inputs, PRIME)}], which env safety forbids")
                else:
                    legal += 1
                if not self._holds(answers, vals[s], nx):
                    full = {**self._cur(v), **nx}
                    self.p.add(f"{self.node(u)} → successor {self.node(s)} violates "
                               + self.violated("sys_safety", full))
            allowed = b.count(moves, self.n_in)
            if allowed > legal:
                missing = moves & ~self._cubes(next_in, seen)
                x2 = self.pick(missing, next_in)
                more = f" (and {allowed - legal - 1} more)" if allowed - legal > 1 else ""
                self.p.add(f"{self.node(u)} has no successor for env move "
                           f"[{self.show(x2, m.inputs, PRIME)}]{more}, which env safety allows")
            if self.p.full:
                raise _Stop
        self._strategy_liveness(len(m.nodes), edges)

    def _strategy_liveness(self, n: int, edges: list[Edge]) -> None:
        for j in range(len(self.sys_goals)):
            sub = [e for e in edges if not e[SYS_MASK] >> j & 1]
            for comp, c, cycle in _covering_cycles(n, sub, ENV_MASK, len(self.env_goals)):
                members = sorted(u for u in range(n) if comp[u] == c)
                self.p.add(f"a cycle satisfies every env goal but never "
                           f"{self._goal('sys_liveness', j)}: {_cycle_text(cycle)}; its component has "
                           f"{len(members)} node(s) {_few(members)}, first {self.node(cycle[0])}")
                if self.p.full:
                    raise _Stop

    # ------------------------------------------------------------------------------ counterstrategies

    def counterstrategy(self) -> None:
        m, b, bdd = self.m, self.b, self.b.manager
        vals = [tuple(map(bool, node.valuation)) for node in m.nodes]
        if m.robotics_init:
            if len(m.initial) != 1:
                self.p.add(f"robotics semantics needs exactly one initial node, found {len(m.initial)}")
            both = self.theta_e & self.theta_s
            for i in m.initial:
                self._initial_ok(i, vals[i], both)
        elif m.initial_input is None or len(m.initial_input) != self.n_in:
            self.p.add(f"initial input is {m.initial_input}, expected {self.n_in} input values")
        else:
            x0 = tuple(map(bool, m.initial_input))
            cur0 = dict(zip(b.cur, x0))
            if bdd.let(cur0, self.theta_e) != bdd.true:
                self.p.add(f"initial input [{self.show(x0, m.inputs)}] violates "
                           f"{self.violated('env_init', cur0)}")
            answers = bdd.let(cur0, self.theta_s)
            outs = set()
            for i in m.initial:
                if vals[i][:self.n_in] != x0:
                    self.p.add(f"initial {self.node(i)} does not have the initial input "
                               f"[{self.show(x0, m.inputs)}]")
                elif bdd.let(self._cur(vals[i]), self.theta_s) != bdd.true:
                    self.p.add(f"initial {self.node(i)} violates "
                               f"{self.violated('sys_init', self._cur(vals[i]))}")
                else:
                    outs.add(vals[i][self.n_in:])
            if b.count(answers, self.n_out) > len(outs):
                y = self.pick(answers & ~self._cubes(b.cur[self.n_in:], outs), b.cur[self.n_in:])
                self.p.add(f"no initial node for [{self.show(x0, m.inputs)} | {self.show(y, m.outputs)}], "
                           f"which satisfies sys init")

        cache: dict[tuple, tuple] = {}
        next_assign: dict[int, dict] = {}
        edges: list[Edge] = []
        next_out = b.nxt[self.n_in:]
        for u, node in enumerate(m.nodes):
            v, move = vals[u], tuple(map(bool, node.env_move))
            key = (v, move)
            entry = cache.get(key)
            if entry is None:
                cur = self._cur(v)
                both = {**cur, **dict(zip(b.nxt, move))}
                entry = (bdd.let(both, self.rho_e), bdd.let(both, self.rho_s),
                         self.env_eval.at_source(v, cur), self.sys_eval.at_source(v, cur))
                cache[key] = entry
            legal, answers, env_g, sys_g = entry
            if legal != bdd.true:
                both = {**self._cur(v), **dict(zip(b.nxt, move))}
                self.p.add(f"{self.node(u)} makes env move [{self.show(move, m.inputs, PRIME)}], "
                           f"which violates {self.violated('env_safety', both)}")
            seen: dict[tuple[bool, ...], int] = {}
            for s in node.successors:
                nx = next_assign.get(s)
                if nx is None:
                    nx = next_assign[s] = dict(zip(b.nxt, vals[s]))
                edges.append((u, s, self.env_eval.on_edge(env_g, vals[s], nx),
                              self.sys_eval.on_edge(sys_g, vals[s], nx)))
                if vals[s][:self.n_in] != move:
                    self.p.add(f"{self.node(u)} has successor {self.node(s)}, whose inputs are not its "
                               f"env move [{self.show(move, m.inputs, PRIME)}]")
                    continue
                y2 = vals[s][self.n_in:]
                if y2 in seen:
                    self.p.add(f"{self.node(u)} lists the sys answer [{self.show(y2, m.outputs, PRIME)}] "
                               f"twice, as successors {seen[y2]} and {s}")
                    continue
                if not self._holds(answers, vals[s], nx):
                    full = {**self._cur(v), **nx}
                    self.p.add(f"{self.node(u)} → successor {self.node(s)} violates "
                               + self.violated("sys_safety", full))
                    continue
                seen[y2] = s
            if b.count(answers, self.n_out) > len(seen):
                missing = answers & ~self._cubes(next_out, seen)
                y2 = self.pick(missing, next_out)
                total = b.count(answers, self.n_out) - len(seen)
                more = f" (and {total - 1} more)" if total > 1 else ""
                self.p.add(f"{self.node(u)} misses the sys answer [{self.show(y2, m.outputs, PRIME)}]"
                           f"{more} to env move [{self.show(move, m.inputs, PRIME)}], which sys safety "
                           f"allows")
            if self.p.full:
                raise _Stop
        self._counter_liveness(len(m.nodes), edges)

    def _counter_liveness(self, n: int, edges: list[Edge]) -> None:
        for i in range(len(self.env_goals)):
            sub = [e for e in edges if not e[ENV_MASK] >> i & 1]
            comp = _sccs(n, sub)
            done = set()
            for e in sub:
                c = comp[e[0]]
                if c == comp[e[1]] and c not in done:
                    done.add(c)
                    inside = [f for f in sub if comp[f[0]] == c and comp[f[1]] == c]
                    cycle = _witness(inside, [e])
                    self.p.add(f"a cycle never satisfies {self._goal('env_liveness', i)}: "
                               f"{_cycle_text(cycle)}; first {self.node(cycle[0])}")
                    if self.p.full:
                        raise _Stop
        for _, _, cycle in _covering_cycles(n, edges, SYS_MASK, len(self.sys_goals)):
            self.p.add(f"a cycle satisfies every sys goal: {_cycle_text(cycle)}; "
                       f"first {self.node(cycle[0])}")
            if self.p.full:
                raise _Stop

    # ------------------------------------------------------------------------------------- helpers

    def _initial_ok(self, i: int, v: tuple[bool, ...], both) -> bool:
        bdd, cur = self.b.manager, self._cur(v)
        if bdd.let(cur, both) == bdd.true:
            return True
        why = [w for w in (self.violated("env_init", cur), self.violated("sys_init", cur)) if w]
        self.p.add(f"initial {self.node(i)} violates {', '.join(why)}")
        return False

    def _holds(self, u, target: tuple[bool, ...], nx: dict) -> bool:
        """Does `u`, a BDD over next bits, hold at `target` (whose next assignment is `nx`)?

        Restrictions of ρe and ρs to different current states are often the same BDD, so results
        are remembered per (BDD, target)."""
        bdd = self.b.manager
        if u == bdd.true:
            return True
        key = (u, target)
        value = self._seen.get(key)
        if value is None:
            value = self._seen[key] = self.b.holds(u, nx)
        return value

    def _cur(self, v: Sequence[bool]) -> dict:
        return dict(zip(self.b.cur, v))

    def _cubes(self, names: Sequence[str], rows: Iterable[Sequence[bool]]):
        bdd = self.b.manager
        acc = bdd.false
        for row in rows:
            acc |= bdd.cube(dict(zip(names, row)))
        return acc

    def _goal(self, section: str, k: int) -> str:
        formulas = self.m.spec.section(section)
        if not formulas:
            return f"{SECTION_TITLES[section]} (none: `true`)"
        return _describe(section, k, formulas[k])


class _Goals:
    """Liveness goals on edges as bit masks (bit k: goal k holds).

    Goals over current bits only are evaluated once per source valuation, goals over next bits
    only once per target valuation; only goals mixing both cost an evaluation per edge.
    """

    def __init__(self, b: _Bdd, goals: list):
        self.b = b
        self.bdd = bdd = b.manager
        cur = set(b.cur)
        self.now: list = []
        self.then: list = []
        self.mixed: list = []
        for k, g in enumerate(goals):
            support = bdd.support(g)
            (self.now if support <= cur else self.then if not support & cur else self.mixed).append((k, g))
        self._source: dict[tuple[bool, ...], tuple[int, list]] = {}
        self._target: dict[tuple[bool, ...], int] = {}
        self._pairs: dict[tuple, bool] = {}

    def _holds(self, assignment: dict, g) -> bool:
        bdd = self.bdd
        return g == bdd.true or (g != bdd.false and self.b.holds(g, assignment))

    def at_source(self, v: tuple[bool, ...], cur: dict) -> tuple[int, list]:
        """Mask of the current-state goals and the mixed goals restricted to `v`."""
        found = self._source.get(v)
        if found is None:
            bdd = self.bdd
            mask = sum(1 << k for k, g in self.now if self._holds(cur, g))
            rest = []
            for k, g in self.mixed:
                g = bdd.let(cur, g)
                if g == bdd.true:
                    mask |= 1 << k
                elif g != bdd.false:
                    rest.append((k, g))
            found = self._source[v] = (mask, rest)
        return found

    def on_edge(self, source: tuple[int, list], target: tuple[bool, ...], nx: dict) -> int:
        mask = self._target.get(target)
        if mask is None:
            mask = self._target[target] = sum(1 << k for k, g in self.then if self._holds(nx, g))
        mask |= source[0]
        # Restrictions of a goal to different sources are often the same BDD: remember its value.
        pairs = self._pairs
        for k, g in source[1]:
            key = (g, target)
            value = pairs.get(key)
            if value is None:
                value = pairs[key] = self.b.holds(g, nx)
            if value:
                mask |= 1 << k
        return mask


# --------------------------------------------------------------------------------------- graphs

def _sccs(n: int, edges: Sequence[Edge]) -> list[int]:
    """Component number of every node (Tarjan's algorithm, iterative)."""
    adj: list[list[int]] = [[] for _ in range(n)]
    for e in edges:
        adj[e[0]].append(e[1])
    index = [-1] * n
    low = [0] * n
    on_stack = [False] * n
    comp = [-1] * n
    stack: list[int] = []
    counter = components = 0
    for root in range(n):
        if index[root] != -1:
            continue
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack[root] = True
        work = [(root, 0)]
        while work:
            u, i = work[-1]
            succ = adj[u]
            if i < len(succ):
                work[-1] = (u, i + 1)
                v = succ[i]
                if index[v] == -1:
                    index[v] = low[v] = counter
                    counter += 1
                    stack.append(v)
                    on_stack[v] = True
                    work.append((v, 0))
                elif on_stack[v] and index[v] < low[u]:
                    low[u] = index[v]
                continue
            work.pop()
            if work:
                p = work[-1][0]
                if low[u] < low[p]:
                    low[p] = low[u]
            if low[u] == index[u]:
                while True:
                    w = stack.pop()
                    on_stack[w] = False
                    comp[w] = components
                    if w == u:
                        break
                components += 1
    return comp


def _covering_cycles(n: int, edges: Sequence[Edge], field: int, goals: int):
    """(components, component, witness cycle) for every strongly connected component of `edges`
    whose internal edges together meet all `goals` goals of mask `field` (ENV_MASK or SYS_MASK)."""
    comp = _sccs(n, edges)
    found: dict[int, int] = {}
    for e in edges:
        if comp[e[0]] == comp[e[1]]:
            found[comp[e[0]]] = found.get(comp[e[0]], 0) | e[field]
    for c, mask in sorted(found.items()):
        if mask == (1 << goals) - 1:
            inside = [e for e in edges if comp[e[0]] == c and comp[e[1]] == c]
            through = [next(e for e in inside if e[field] >> k & 1) for k in range(goals)]
            yield comp, c, _witness(inside, through)


def _witness(inside: Sequence[Edge], through: Sequence[Edge]) -> list[int]:
    """A closed walk over the edges `inside` (one strongly connected set) using every edge of `through`."""
    adj: dict[int, list[int]] = {}
    for e in inside:
        adj.setdefault(e[0], []).append(e[1])

    def path(a: int, b: int) -> list[int]:
        """Nodes a .. b (a == b gives [a])."""
        parent = {a: a}
        queue = deque([a])
        while queue and b not in parent:
            u = queue.popleft()
            for v in adj.get(u, ()):
                if v not in parent:
                    parent[v] = u
                    queue.append(v)
        assert b in parent, (a, b)
        out = [b]
        while out[-1] != a:
            out.append(parent[out[-1]])
        return out[::-1]

    start = through[0][0]
    walk = [start]
    for e in through:
        walk += path(walk[-1], e[0])[1:]
        walk.append(e[1])
    walk += path(walk[-1], start)[1:]
    return walk


def _cycle_text(walk: list[int]) -> str:
    if len(walk) > SHOW_CYCLE:
        return "nodes " + " → ".join(map(str, walk[:SHOW_CYCLE])) + f" → … ({len(walk) - 1} steps)"
    return "nodes " + " → ".join(map(str, walk))


def _few(nodes: list[int]) -> str:
    shown = ", ".join(map(str, nodes[:SHOW_NODES]))
    return f"[{shown}{', …' if len(nodes) > SHOW_NODES else ''}]"


__all__ = ["CheckReport", "check", "check_strategy", "check_counterstrategy"]
