"""A second checker of explicit machines: strategies and counterstrategies against the spec *before*
its binary encoding, with nothing of the solver's (docs/synthesis.md, "The checkers").

`check.py` translates the bit-encoded spec into BDDs of its own; this module shares neither the
encoding nor BDDs with the solver. It decodes each node's bits itself (an enumeration `v` with k values
has bits `v@0.0.<k-1>`, `v@1`, ...; bit 0 least significant; the value is the one at that index of the
domain, and a code beyond the domain is a problem), evaluates the IR formulas with a plain evaluator on
numpy arrays (one entry per node, per edge, or per (state, next input) pair), and judges liveness on the
explicit graph with strongly connected components (scipy). What it checks of a strategy:

1. every initial node satisfies θe ∧ θs; with the default semantics every input allowed by θe has an
   initial node, with `robotics_init` every state allowed by θe ∧ θs has one;
2. every edge satisfies ρs; every edge satisfies ρe, or the machine has recovery and the edge breaks
   only the formulas `recover` names (the mined assumptions), keeping every other assumption;
3. no node has two successors for one next input, and for every next input that ρe allows a node has
   a successor with it;
4. liveness over the edges that keep ρe: for every system goal, no strongly connected set of edges
   missing it has internal edges meeting every environment goal.

Of a counterstrategy: its initial input satisfies θe and its initial nodes are exactly the outputs θs
allows with it (with `robotics_init`, initial nodes satisfy θe ∧ θs); every node's move satisfies ρe,
its successors follow that move, satisfy ρs and are every answer ρs allows, once each; no cycle misses
an environment goal, and none meets every system goal.

Coverage and completeness enumerate valuations (per group of conjuncts that read the same free
variables); beyond `MAX_GRID` entries they are left out and the report says so (`skipped`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..ir import ENV, And, Const, Eq, Expr, Formula, Iff, Implies, Next, Not, Or, Spec, Var
from .machine import STRATEGY, Machine, node_arrays

SMALL = 1 << 16        # a group of formulas whose variables have at most this many valuations is tabulated
MAX_GRID = 60_000_000   # entries of an enumeration (states × next inputs) checked at once
LIMIT = 20              # problems kept in a report


@dataclass(frozen=True)
class PlainReport:
    ok: bool
    problems: tuple[str, ...]
    skipped: tuple[str, ...]
    nodes: int
    edges: int
    seconds: float


class _Values:
    """Variable values as integer arrays (a Boolean is 0/1, an enumeration its index), current and
    next; evaluation broadcasts, so current and next may have different shapes."""

    def __init__(self, spec: Spec, current: dict, following: dict):
        self.variables = {v.name: v for v in spec.variables}
        self.current, self.following = current, following

    def eval(self, e: Expr, nxt: bool = False):
        values = self.following if nxt else self.current
        if isinstance(e, Const):
            return np.bool_(e.value)
        if isinstance(e, Var):
            return values[e.name] == 1
        if isinstance(e, Eq):
            return values[e.name] == self.variables[e.name].index(e.value)
        if isinstance(e, Not):
            return ~self.eval(e.arg, nxt)
        if isinstance(e, Next):
            assert not nxt, "nested Next"
            return self.eval(e.arg, True)
        if isinstance(e, And):
            out = np.bool_(True)
            for a in e.args:
                out = out & self.eval(a, nxt)
            return out
        if isinstance(e, Or):
            out = np.bool_(False)
            for a in e.args:
                out = out | self.eval(a, nxt)
            return out
        if isinstance(e, Implies):
            return ~self.eval(e.lhs, nxt) | self.eval(e.rhs, nxt)
        if isinstance(e, Iff):
            return self.eval(e.lhs, nxt) == self.eval(e.rhs, nxt)
        raise TypeError(f"internal error: no evaluation of {type(e).__name__}")

    def all(self, formulas, shape) -> np.ndarray:
        out = np.ones(shape, dtype=bool)
        for f in formulas:
            out &= self.eval(f.expr)
        return out


def _width(var) -> int:
    """How many values a variable has."""
    return 2 if var.domain is None else len(var.domain)


def _bits(var) -> list[str]:
    if var.domain is None:
        return [var.name]
    count = max(1, (len(var.domain) - 1).bit_length())
    return [f"{var.name}@0.0.{len(var.domain) - 1}"] + [f"{var.name}@{i}" for i in range(1, count)]


def _grid(variables) -> dict:
    """Every valuation of `variables`, as arrays of one row."""
    sizes = [_width(v) for v in variables]
    total = int(np.prod(sizes)) if sizes else 1
    codes = np.arange(total)
    out = {}
    for v, size in zip(variables, sizes):
        out[v.name] = codes % size
        codes = codes // size
    return out


def _size(variables) -> float:
    return float(np.prod([_width(v) for v in variables], dtype=float))


def _ids(columns: list[np.ndarray]) -> np.ndarray:
    """Integers equal exactly where the rows of `columns` (non-negative integer arrays) are equal."""
    if not columns:
        return np.zeros(0, dtype=np.int64)
    widths = [int(c.max()) + 1 if c.size else 1 for c in columns]
    if np.prod(widths, dtype=float) < 2.0 ** 62:
        code, scale = np.zeros(columns[0].shape, dtype=np.int64), 1
        for c, w in zip(columns, widths):
            code += c.astype(np.int64) * scale
            scale *= w
        return code
    return np.unique(np.stack(columns, axis=1), axis=0, return_inverse=True)[1].reshape(-1)


def _repeated(columns: list[np.ndarray]) -> bool:
    """Whether two rows of `columns` are equal."""
    ordered = np.sort(_ids(columns))
    return bool((ordered[1:] == ordered[:-1]).any())


def _code(variables, values: dict) -> np.ndarray:
    """The index of each valuation in `_grid(variables)` (only for variables `_grid` can enumerate)."""
    code = 0
    scale = 1
    for v in variables:
        code = code + values[v.name].astype(np.int64) * scale
        scale *= _width(v)
    return np.asarray(code)


def check_plain(machine: Machine, spec: Spec, recover: tuple[Formula, ...] = ()) -> PlainReport:
    """Check a strategy or a counterstrategy for `spec` (the spec the machine's bits encode, with
    enumerations); on the recovery edges of a strategy, tolerate the breaking of the env safety
    formulas in `recover` only."""
    t0 = time.perf_counter()
    problems: list[str] = []
    skipped: list[str] = []

    def problem(text: str) -> None:
        if len(problems) < LIMIT:
            problems.append(text)

    n = len(machine.nodes)
    position = {name: k for k, name in enumerate(machine.variables)}
    arrays = node_arrays(machine)
    values = _decode(spec, position, arrays.valuations.astype(np.int64), problem, "node")
    if problems:
        return PlainReport(False, tuple(problems), (), n, 0, time.perf_counter() - t0)
    src, dst = arrays.sources, arrays.successors
    if machine.kind == STRATEGY:
        _strategy(machine, spec, values, src, dst, recover, problem, skipped)
    else:
        _counterstrategy(machine, spec, values, src, dst, problem, skipped)
    return PlainReport(not problems, tuple(problems), tuple(skipped), n, int(dst.size), time.perf_counter() - t0)


def _decode(spec: Spec, position: dict, table: np.ndarray, problem, what: str,
            only: set[str] | None = None) -> dict[str, np.ndarray]:
    """The value (index) of every variable of `spec` (or of those in `only`) in each row of bits."""
    values: dict[str, np.ndarray] = {}
    for v in spec.variables:
        if only is not None and v.name not in only:
            continue
        names = _bits(v)
        missing = [b for b in names if b not in position]
        if missing:
            problem(f"the machine has no bit {missing[0]} of variable {v.name}")
            continue
        code = sum(table[:, position[b]] << i for i, b in enumerate(names))
        if v.domain is not None and (bad := np.flatnonzero(code >= len(v.domain))).size:
            problem(f"{what} {bad[0]}: {v.name} has code {code[bad[0]]}, which stands for no value")
        # the narrowest type: edges gather these values millions of times
        values[v.name] = code.astype(np.uint8 if _width(v) <= 256 else np.int32)
    return values


def _components(n: int, src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """The strongly connected component of each node of the graph of these edges."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    graph = csr_matrix((np.ones(src.size, dtype=np.int8), (src, dst)), shape=(n, n))
    return connected_components(graph, directed=True, connection="strong")[1]


def _strategy(machine: Machine, spec: Spec, values: dict, src, dst, recover, problem, skipped) -> None:
    n = len(machine.nodes)
    inputs = [v for v in spec.variables if v.owner == ENV]
    # nodes that differ only in their memory (rank) are one state
    _, first, state_of = np.unique(_ids([values[v.name] for v in spec.variables]), return_index=True,
                                   return_inverse=True)
    state_of = state_of.reshape(-1)
    at_states = {k: a[first] for k, a in values.items()}
    at_nodes = _Values(spec, values, values)

    def on_edges(formulas) -> np.ndarray:
        return _on_edges(spec, values, src, dst, formulas)

    # 1. initial nodes
    init = np.array(machine.initial, dtype=np.int64)
    holds = at_nodes.all(spec.env_init + spec.sys_init, (n,))[init]
    for k in np.flatnonzero(~holds)[:3]:
        problem(f"initial node {init[k]} breaks the initial condition")
    if machine.robotics_init:
        everything = list(spec.variables)
        if _size(everything) > MAX_GRID:
            skipped.append("coverage of the initial states (too many valuations to enumerate)")
        else:
            grid = _grid(everything)
            allowed = _Values(spec, grid, grid).all(spec.env_init + spec.sys_init, grid[everything[0].name].shape)
            have = np.zeros(allowed.shape, dtype=bool)
            have[_code(everything, {k: a[init] for k, a in values.items()})] = True
            if (missing := np.flatnonzero(allowed & ~have)).size:
                problem(f"{missing.size} initial state(s) allowed by θe ∧ θs have no initial node")
    elif _size(inputs) > MAX_GRID:
        skipped.append("coverage of the initial inputs (too many valuations to enumerate)")
    else:
        grid = _grid(inputs)
        allowed = _Values(spec, grid, grid).all(spec.env_init, grid[inputs[0].name].shape if inputs else ())
        have = np.zeros(np.shape(allowed) or (1,), dtype=bool)
        have[_code(inputs, {k: a[init] for k, a in values.items()})] = True
        if (missing := np.flatnonzero(np.atleast_1d(allowed) & ~have)).size:
            problem(f"{missing.size} initial input(s) allowed by θe have no initial node")

    # 2. safety on every edge
    sys_ok = on_edges(spec.sys_safety)
    for k in np.flatnonzero(~sys_ok)[:3]:
        problem(f"edge {src[k]} → {dst[k]} breaks the system's safety")
    mined = set(recover)
    user_ok = on_edges([f for f in spec.env_safety if f not in mined])
    env_ok = user_ok & on_edges([f for f in spec.env_safety if f in mined])
    broken = np.flatnonzero(~env_ok & ~(user_ok if machine.recovery else np.zeros_like(env_ok)))
    for k in broken[:3]:
        problem(f"edge {src[k]} → {dst[k]} answers an input the environment's "
                + ("own assumptions" if machine.recovery else "assumptions") + " forbid")

    # 3. one successor per next input, and one for every input ρe allows
    if _repeated([src] + [values[v.name][dst] for v in inputs]):
        problem("a node has two successors for the same next input")
    legal = _count_next(spec, spec.env_safety, inputs, {k: a[:, None] for k, a in at_states.items()}, {},
                        first.size)
    if legal is None:
        skipped.append("completeness (too many states × next inputs to enumerate)")
    else:
        answered = np.zeros(n, dtype=np.int64)
        np.add.at(answered, src[env_ok], 1)
        for u in np.flatnonzero(answered != legal[state_of])[:3]:
            problem(f"node {u} has no successor for some next input the environment may give")

    # 4. liveness on the edges that keep the assumptions
    keep = env_ok
    env_goals = [on_edges([f]) & keep for f in spec.env_liveness] or [keep]
    for j, g in enumerate(spec.sys_liveness):
        missing_goal = keep & ~on_edges([g])
        s, d = src[missing_goal], dst[missing_goal]
        component = _components(n, s, d)
        inside = component[s] == component[d]
        covered = np.ones(n, dtype=bool)
        for a in env_goals:
            met = np.zeros(n, dtype=bool)
            met[component[s[inside & a[missing_goal]]]] = True
            covered &= met
        if covered.any():
            problem(f"system goal {j + 1} can be missed forever on a cycle that meets every environment goal "
                    f"(nodes {np.flatnonzero(component == component[np.flatnonzero(covered)[0]])[:8].tolist()})")


def _counterstrategy(machine: Machine, spec: Spec, values: dict, src, dst, problem, skipped) -> None:
    """The promises of a counterstrategy (`machine.py`): initial nodes, a legal environment move at
    every node, every legal answer of the system listed, every run meeting every environment goal and
    missing some system goal forever."""
    n = len(machine.nodes)
    inputs = [v for v in spec.variables if v.owner == ENV]
    outputs = [v for v in spec.variables if v.owner != ENV]
    input_names = {v.name for v in inputs}
    position = {name: k for k, name in enumerate(machine.inputs)}

    def moves(rows, what):
        return _decode(spec, position, np.array(rows, dtype=np.int64).reshape(len(rows), len(machine.inputs)),
                       problem, what, input_names)

    lacking = [k for k, node in enumerate(machine.nodes) if node.env_move is None]
    for k in lacking[:3]:
        problem(f"node {k} has no move of the environment")
    if lacking:
        return
    move = moves([node.env_move for node in machine.nodes], "the move of node")
    at_nodes = _Values(spec, values, {**values, **move})
    init = np.array(machine.initial, dtype=np.int64)

    # initial nodes
    if machine.robotics_init:
        if init.size == 0:
            problem("no initial node")
        holds = at_nodes.all(spec.env_init + spec.sys_init, (n,))[init]
        for k in np.flatnonzero(~holds)[:3]:
            problem(f"initial node {init[k]} breaks the initial condition")
    else:
        if machine.initial_input is None:
            problem("no initial input")
            return
        x0 = moves([machine.initial_input], "the initial input")
        if not bool(np.all(_Values(spec, x0, x0).all(spec.env_init, (1,)))):
            problem("the initial input breaks θe")
        for k in init:
            if any(values[v.name][k] != x0[v.name][0] for v in inputs):
                problem(f"initial node {k} does not have the initial input")
                break
        holds = at_nodes.all(spec.sys_init, (n,))[init]
        for k in np.flatnonzero(~holds)[:3]:
            problem(f"initial node {init[k]} breaks θs")
        answers = _count_next(spec, spec.sys_init, outputs, {k: a[:, None] for k, a in x0.items()}, {}, 1,
                              current_values=True)
        if answers is None:
            skipped.append("coverage of the initial outputs (too many valuations to enumerate)")
        elif np.unique(_ids([values[v.name][init] for v in outputs])).size != answers[0]:
            problem("the initial nodes are not every output θs allows with the initial input")

    # the environment's moves and the system's answers
    legal = at_nodes.all(spec.env_safety, (n,))
    for k in np.flatnonzero(~legal)[:3]:
        problem(f"the move of node {k} breaks the environment's assumptions")
    for k in np.flatnonzero(np.any([values[v.name][dst] != move[v.name][src] for v in inputs], axis=0)
                            if inputs else np.zeros(dst.size, dtype=bool))[:3]:
        problem(f"edge {src[k]} → {dst[k]} does not follow the environment's move")
    sys_ok = _on_edges(spec, values, src, dst, spec.sys_safety)
    for k in np.flatnonzero(~sys_ok)[:3]:
        problem(f"edge {src[k]} → {dst[k]} is no legal answer of the system")
    if _repeated([src] + [values[v.name][dst] for v in outputs]):
        problem("a node lists the same answer twice")
    answers = _count_next(spec, spec.sys_safety, outputs, {k: a[:, None] for k, a in values.items()},
                          {k: a[:, None] for k, a in move.items()}, n)
    if answers is None:
        skipped.append("completeness of the answers (too many valuations to enumerate)")
    else:
        listed = np.bincount(src, minlength=n)
        for u in np.flatnonzero(listed != answers)[:3]:
            problem(f"node {u} lists {listed[u]} answer(s) of the system, the system has {answers[u]}")

    # liveness: no cycle misses an environment goal, none meets every system goal
    for i, a in enumerate(spec.env_liveness):
        missing = ~_on_edges(spec, values, src, dst, [a])
        s, d = src[missing], dst[missing]
        component = _components(n, s, d)
        if (component[s] == component[d]).any():
            problem(f"a cycle misses environment goal {i + 1}")
    component = _components(n, src, dst)
    inside = component[src] == component[dst]
    covered = np.zeros(n, dtype=bool)
    covered[component[src[inside]]] = True
    for g in spec.sys_liveness:
        met = np.zeros(n, dtype=bool)
        met[component[src[inside & _on_edges(spec, values, src, dst, [g])]]] = True
        covered &= met
    if covered.any():
        problem("a cycle meets every system goal")


def _count_next(spec: Spec, formulas, free, current: dict, fixed: dict, count: int, *,
                current_values: bool = False) -> np.ndarray | None:
    """For each of `count` entries, how many valuations of the variables `free` satisfy `formulas`
    (their next values, or with `current_values` their current ones), the other variables given by
    `current` (current values) and `fixed` (next values), arrays of one column. The formulas are
    grouped by the free variables they read (connected when they share one), and the count is the
    product of the counts of the groups, each enumerated over its own variables only; None when a
    group is too large."""
    names = {v.name for v in free}

    def reads(f) -> set[str]:
        return {name for name, nxt in _support(f.expr) if nxt != current_values and name in names}

    groups: list[tuple[set[str], list[Formula]]] = []
    for f in formulas:
        mentioned = reads(f)
        merged = (set(mentioned), [f])
        for group in [g for g in groups if g[0] & mentioned or not mentioned and not g[0]]:
            groups.remove(group)
            merged = (merged[0] | group[0], merged[1] + group[1])
        groups.append(merged)
    total = np.ones(count, dtype=np.int64)
    for support, group in groups:
        variables = [v for v in free if v.name in support]
        grid = {k: a[None, :] for k, a in _grid(variables).items()}
        width = next(iter(grid.values())).size if grid else 1
        if count * width > MAX_GRID:
            return None
        values = _Values(spec, {**current, **grid}, fixed) if current_values else \
            _Values(spec, current, {**fixed, **grid})
        total *= values.all(group, (count, width)).sum(axis=1)
    for v in free:
        if not any(v.name in g[0] for g in groups):
            total *= _width(v)
    return total


def _support(e: Expr, under: bool = False) -> set[tuple[str, bool]]:
    """The (variable, next?) pairs an expression reads."""
    if isinstance(e, (Var, Eq)):
        return {(e.name, under)}
    if isinstance(e, Const):
        return set()
    inner = under or isinstance(e, Next)
    return set().union(*(_support(c, inner) for c in e.children()))


def _on_edges(spec: Spec, values: dict, src: np.ndarray, dst: np.ndarray, formulas) -> np.ndarray:
    """The conjunction of `formulas` on every edge (src → dst): formulas that read the same few
    variables are tabulated once over the valuations of those variables, and each edge looks its
    entry up by a code made of one part per node at each end."""
    variables = {v.name: v for v in spec.variables}

    def valuations(support) -> float:
        return _size([variables[name] for name, _ in support])

    # formulas go together while the variables they read together have few valuations
    groups: list[tuple[frozenset, list[Formula]]] = []
    for f in sorted(formulas, key=lambda f: valuations(_support(f.expr))):
        support = frozenset(_support(f.expr))
        for k, (joint, group) in enumerate(groups):
            if valuations(joint | support) <= SMALL:
                groups[k] = (joint | support, group + [f])
                break
        else:
            groups.append((support, [f]))
    out = np.ones(src.size, dtype=bool)
    for support, group in groups:
        keys = sorted(support, key=lambda key: (key[1], key[0]))
        widths = [_width(variables[name]) for name, _ in keys]
        if valuations(support) > SMALL:
            names = {name for name, _ in keys}
            direct = _Values(spec, {k: values[k][src] for k in names}, {k: values[k][dst] for k in names})
            out &= np.broadcast_to(direct.all(group, src.shape), src.shape)
            continue
        codes = np.arange(int(np.prod(widths, dtype=np.int64)))
        current, following = {}, {}
        here = np.zeros(len(next(iter(values.values()))), dtype=np.int32)
        there = np.zeros_like(here)
        scale = 1
        for (name, nxt), width in zip(keys, widths):
            (following if nxt else current)[name] = codes // scale % width
            if nxt:
                there += values[name].astype(np.int32) * scale
            else:
                here += values[name].astype(np.int32) * scale
            scale *= width
        table = _Values(spec, current, following).all(group, codes.shape)
        if not any(nxt for _, nxt in keys):
            out &= table[here][src]
        elif all(nxt for _, nxt in keys):
            out &= table[there][dst]
        else:
            out &= table[here[src] + there[dst]]
    return out
