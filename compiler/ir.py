"""The GR(1) intermediate representation (docs/design.md, "The IR"; Definition 1 of the paper).

A `Spec` holds finite-domain variables, each owned by the environment (inputs X) or the system
(outputs Y), and six tuples of formulas: env init, env safety, env liveness, sys init, sys safety,
sys liveness. Safety formulas are the bodies of `[]` (they may use `Next` once deep); liveness
formulas are the bodies of `[]<>`. Every formula carries `Provenance`, which never affects equality.

Expressions are frozen, slotted dataclasses; `And`/`Or` are n-ary so generated specs stay shallow.

>>> v = Variable("nao1.region", ENV, ("bedroom", "hall"))
>>> e = Implies(Eq("nao1.region", "hall"), Next(Eq("nao1.region", "hall")))
>>> sorted(free_vars(e)), next_depth(e)
(['nao1.region'], 1)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable, Iterable, Iterator, Mapping, TypeVar

from .diagnostics import Span

ENV = "env"
SYS = "sys"


# ---------------------------------------------------------------------------------------- variables

@dataclass(frozen=True, slots=True)
class Variable:
    """A finite-domain variable: Boolean when `domain` is None, else an enumeration of names."""

    name: str
    owner: str
    domain: tuple[str, ...] | None = None
    _positions: Mapping[str, int] | None = field(init=False, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        assert self.owner in (ENV, SYS), self.owner
        assert self.domain is None or len(self.domain) >= 1, self.name
        positions = None if self.domain is None else {value: i for i, value in enumerate(self.domain)}
        assert positions is None or len(positions) == len(self.domain), self.domain
        object.__setattr__(self, "_positions", positions)

    @property
    def is_bool(self) -> bool:
        return self.domain is None

    @property
    def bits(self) -> int:
        """Number of Boolean bits in the binary encoding."""
        if self.domain is None:
            return 1
        return max(1, math.ceil(math.log2(len(self.domain))))

    def index(self, value: str) -> int:
        assert self._positions is not None and value in self._positions, (self.name, value)
        return self._positions[value]

    def has_value(self, value: str) -> bool:
        """Whether `value` is in the domain (False for a Boolean)."""
        return self._positions is not None and value in self._positions


# -------------------------------------------------------------------------------------- expressions

class Expr:
    """Base of all IR expressions."""

    __slots__ = ()

    def children(self) -> tuple[Expr, ...]:
        return ()


@dataclass(frozen=True, slots=True)
class Const(Expr):
    value: bool


TRUE = Const(True)
FALSE = Const(False)


@dataclass(frozen=True, slots=True)
class Var(Expr):
    """A Boolean variable."""

    name: str


@dataclass(frozen=True, slots=True)
class Eq(Expr):
    """An enumerated variable equals one of its values."""

    name: str
    value: str


@dataclass(frozen=True, slots=True)
class Not(Expr):
    arg: Expr

    def children(self) -> tuple[Expr, ...]:
        return (self.arg,)


@dataclass(frozen=True, slots=True)
class And(Expr):
    args: tuple[Expr, ...]

    def children(self) -> tuple[Expr, ...]:
        return self.args


@dataclass(frozen=True, slots=True)
class Or(Expr):
    args: tuple[Expr, ...]

    def children(self) -> tuple[Expr, ...]:
        return self.args


@dataclass(frozen=True, slots=True)
class Implies(Expr):
    lhs: Expr
    rhs: Expr

    def children(self) -> tuple[Expr, ...]:
        return (self.lhs, self.rhs)


@dataclass(frozen=True, slots=True)
class Iff(Expr):
    lhs: Expr
    rhs: Expr

    def children(self) -> tuple[Expr, ...]:
        return (self.lhs, self.rhs)


@dataclass(frozen=True, slots=True)
class Next(Expr):
    arg: Expr

    def children(self) -> tuple[Expr, ...]:
        return (self.arg,)


def conj(args: Iterable[Expr]) -> Expr:
    """n-ary conjunction, flattened, with the neutral element dropped."""
    flat: list[Expr] = []
    for a in args:
        if isinstance(a, And):
            flat.extend(a.args)
        elif a == TRUE:
            continue
        elif a == FALSE:
            return FALSE
        else:
            flat.append(a)
    if not flat:
        return TRUE
    return flat[0] if len(flat) == 1 else And(tuple(flat))


def disj(args: Iterable[Expr]) -> Expr:
    """n-ary disjunction, flattened, with the neutral element dropped."""
    flat: list[Expr] = []
    for a in args:
        if isinstance(a, Or):
            flat.extend(a.args)
        elif a == FALSE:
            continue
        elif a == TRUE:
            return TRUE
        else:
            flat.append(a)
    if not flat:
        return FALSE
    return flat[0] if len(flat) == 1 else Or(tuple(flat))


def neg(e: Expr) -> Expr:
    if isinstance(e, Not):
        return e.arg
    if isinstance(e, Const):
        return Const(not e.value)
    return Not(e)


def nxt(e: Expr) -> Expr:
    return e if isinstance(e, Const) else Next(e)


def walk(e: Expr) -> Iterator[Expr]:
    """Pre-order traversal (iterative: generated formulas can be wide)."""
    stack = [e]
    while stack:
        node = stack.pop()
        yield node
        stack.extend(reversed(node.children()))


def free_vars(e: Expr) -> set[str]:
    return {n.name for n in walk(e) if isinstance(n, (Var, Eq))}


def next_depth(e: Expr) -> int:
    """Largest nesting depth of `Next` (iterative: formulas read from files can be deep)."""
    deepest = 0
    stack: list[tuple[Expr, int]] = [(e, 0)]
    while stack:
        node, depth = stack.pop()
        if isinstance(node, Next):
            depth += 1
            deepest = max(deepest, depth)
        stack.extend((c, depth) for c in node.children())
    return deepest


def occurrences(e: Expr) -> set[tuple[str, bool]]:
    """(variable, under-next) pairs of all variable occurrences (for formulas of next-depth <= 1)."""
    found: set[tuple[str, bool]] = set()
    stack: list[tuple[Expr, bool]] = [(e, False)]
    while stack:
        node, primed = stack.pop()
        if isinstance(node, (Var, Eq)):
            found.add((node.name, primed))
        elif isinstance(node, Next):
            stack.append((node.arg, True))
        else:
            stack.extend((c, primed) for c in node.children())
    return found


R = TypeVar("R")


def fold(root: Expr, visit: Callable[[Expr, bool, list], R], memo: dict[tuple[int, bool], R] | None = None) -> R:
    """The one traversal of the IR: a post-order fold, iterative (generated formulas are wide, formulas
    read from files deep) and memoized by (node identity, under `Next`), so a sub-expression shared by
    identity is visited once per context (formulas read from slugsin are DAGs whose tree expansion can
    be exponential). `visit(node, primed, results)` gets the results of the node's children in order;
    a `Next`'s child is folded with `primed=True` (a `Next` visited with `primed` is nested in another,
    which only the visitor can call an error). A `memo` kept
    across calls must come with the nodes kept alive (identities are only unique while they live)."""
    memo = {} if memo is None else memo
    stack: list[tuple[Expr, bool, bool]] = [(root, False, False)]
    while stack:
        node, primed, ready = stack.pop()
        key = (id(node), primed)
        if key in memo:
            continue
        inner = primed or isinstance(node, Next)
        kids = node.children()
        if not ready and kids:
            stack.append((node, primed, True))
            stack.extend((c, inner, False) for c in reversed(kids) if (id(c), inner) not in memo)
            continue
        memo[key] = visit(node, primed, [memo[(id(c), inner)] for c in kids])
    return memo[(id(root), False)]


def evaluate(e: Expr, current: Mapping[str, object], following: Mapping[str, object] | None = None) -> bool:
    """Truth value under a valuation (Boolean vars map to bool, enums to a value name)."""
    def visit(node: Expr, primed: bool, k: list[bool]) -> bool:
        if isinstance(node, Const):
            return node.value
        if isinstance(node, (Var, Eq)):
            assert following is not None or not primed, "Next needs the following state"
            value = (following if primed else current)[node.name]
            return bool(value) if isinstance(node, Var) else value == node.value
        assert not (primed and isinstance(node, Next)), "`next` nested twice"
        logic = _LOGIC.get(type(node))
        assert logic is not None, f"unknown expression node {node!r}"
        return logic(k)

    return fold(e, visit)


_LOGIC: dict[type, Callable[[list[bool]], bool]] = {
    Next: lambda k: k[0],
    Not: lambda k: not k[0],
    And: all,
    Or: any,
    Implies: lambda k: (not k[0]) or k[1],
    Iff: lambda k: k[0] == k[1],
}


# ------------------------------------------------------------------------------------ formulas, spec

@dataclass(frozen=True, slots=True)
class Provenance:
    """Where a formula came from: a source span (if any), the pass that made it, and a short note."""

    span: Span | None = None
    origin: str = "source"
    note: str = ""


@dataclass(frozen=True, slots=True)
class Formula:
    expr: Expr
    provenance: Provenance = field(default_factory=Provenance, compare=False, hash=False)


SECTIONS = ("env_init", "env_safety", "env_liveness", "sys_init", "sys_safety", "sys_liveness")

SECTION_TITLES = {
    "env_init": "env init",
    "env_safety": "env safety",
    "env_liveness": "env liveness",
    "sys_init": "sys init",
    "sys_safety": "sys safety",
    "sys_liveness": "sys liveness",
}


@dataclass(frozen=True, slots=True)
class RobotMotion:
    """The motion variables of one robot: completion (env) and activation (sys) enumerations, its
    singleton deadlock input (env, with `dynamic obstacles`) and its deadlock memories (sys, by local
    slot: see `Motion.slots`; added by the pass `add-deadlock-memory`)."""

    name: str
    region: str
    target: str
    blocked: str | None = None
    memory: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True)
class PairDeadlock:
    """The pairwise deadlock input of two robots (Sect. 4.1: x^ij, both blocked near each other)."""

    first: str
    second: str
    blocked: str


@dataclass(frozen=True, slots=True)
class ActionPair:
    """An action's activation (sys) and completion (env) Booleans."""

    name: str
    activation: str
    completion: str


@dataclass(frozen=True, slots=True)
class Motion:
    """What the motion passes need beyond formulas: robots, actions and region adjacency.

    `adjacency` maps each region to the sorted regions reachable in one step, itself included
    (Adj(α) ∋ α, docs/language.md, "What the compiler adds").
    """

    robots: tuple[RobotMotion, ...] = ()
    actions: tuple[ActionPair, ...] = ()
    regions: tuple[str, ...] = ()
    adjacency: tuple[tuple[str, tuple[str, ...]], ...] = ()
    pairs: tuple[PairDeadlock, ...] = ()
    _adjacent: dict[str, tuple[str, ...]] = field(init=False, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_adjacent", dict(self.adjacency))

    def adj(self, region: str) -> tuple[str, ...]:
        return self._adjacent[region]

    def slots(self, region: str) -> tuple[str, ...]:
        """The targets of a robot's deadlock memory slots while it is in `region`: slot 0 is the
        region itself, slot k its k-th neighbour (docs/deadlock.md, "The encoding")."""
        return (region,) + tuple(r for r in self.adj(region) if r != region)

    @property
    def slot_count(self) -> int:
        """d = max |Adj(α)|: memories per robot that cover every region's slots (Sect. 4.1)."""
        return max((len(ns) for _, ns in self.adjacency), default=0)

    def robot(self, name: str) -> RobotMotion:
        for r in self.robots:
            if r.name == name:
                return r
        raise KeyError(name)

    @property
    def deadlock_inputs(self) -> tuple[str, ...]:
        """All deadlock inputs: singleton ones in robot order, then pairwise ones."""
        return tuple(r.blocked for r in self.robots if r.blocked) + tuple(p.blocked for p in self.pairs)

    def inputs_of(self, robot: str) -> tuple[str, ...]:
        """The deadlock inputs that concern one robot: its singleton one, then its pairwise ones."""
        single = tuple(r.blocked for r in self.robots if r.name == robot and r.blocked)
        return single + tuple(p.blocked for p in self.pairs if robot in (p.first, p.second))


@dataclass(frozen=True, slots=True)
class Spec:
    """A GR(1) specification (Definition 1) over finite-domain variables."""

    name: str
    variables: tuple[Variable, ...]
    env_init: tuple[Formula, ...] = ()
    env_safety: tuple[Formula, ...] = ()
    env_liveness: tuple[Formula, ...] = ()
    sys_init: tuple[Formula, ...] = ()
    sys_safety: tuple[Formula, ...] = ()
    sys_liveness: tuple[Formula, ...] = ()
    motion: Motion = field(default_factory=Motion)
    passes: tuple[str, ...] = ()
    _by_name: dict[str, Variable] = field(init=False, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        by_name = {v.name: v for v in self.variables}
        assert len(by_name) == len(self.variables), \
            f"duplicate variables in {[v.name for v in self.variables]}"
        object.__setattr__(self, "_by_name", by_name)

    def var(self, name: str) -> Variable:
        return self._by_name[name]

    @property
    def variable_table(self) -> Mapping[str, Variable]:
        """The variables by name."""
        return self._by_name

    @property
    def inputs(self) -> tuple[Variable, ...]:
        return tuple(v for v in self.variables if v.owner == ENV)

    @property
    def outputs(self) -> tuple[Variable, ...]:
        return tuple(v for v in self.variables if v.owner == SYS)

    def section(self, name: str) -> tuple[Formula, ...]:
        assert name in SECTIONS, name
        return getattr(self, name)

    def sections(self) -> Iterator[tuple[str, tuple[Formula, ...]]]:
        for name in SECTIONS:
            yield name, getattr(self, name)

    def with_added(self, **added: Iterable[Formula]) -> Spec:
        """A copy with formulas appended to the named sections."""
        changes = {}
        for name, formulas in added.items():
            assert name in SECTIONS, name
            changes[name] = getattr(self, name) + tuple(formulas)
        return replace(self, **changes)

    def with_variables(self, extra: Iterable[Variable]) -> Spec:
        return replace(self, variables=self.variables + tuple(extra))

    def formula_count(self) -> dict[str, int]:
        return {name: len(fs) for name, fs in self.sections()}

    def bit_count(self, owner: str) -> int:
        return sum(v.bits for v in self.variables if v.owner == owner)


# ------------------------------------------------------------------------------------- validation

def section_problems(spec: Spec | Mapping[str, Variable], section: str, expr: Expr) -> list[str]:
    """Why `expr` cannot stand in `section` of a GR(1) spec (empty when it can).

    `spec` is the spec, or its variables by name (a table built once for many formulas: the cost is
    then linear in the size of `expr`). Rules follow slugs: init formulas have no `Next`; env init is
    over inputs only; safety and liveness use `Next` at most once deep; env safety does not
    constrain next outputs.
    """
    problems: list[str] = []
    table = spec.variable_table if isinstance(spec, Spec) else spec
    for node in walk(expr):
        if isinstance(node, (Var, Eq)):
            v = table.get(node.name)
            if v is None:
                problems.append(f"unknown variable `{node.name}`")
                continue
            if isinstance(node, Var) and not v.is_bool:
                problems.append(f"`{node.name}` is an enumeration, not a Boolean")
            if isinstance(node, Eq) and not v.has_value(node.value):
                problems.append(f"`{node.value}` is not a value of `{node.name}`")
    depth = next_depth(expr)
    if section.endswith("init") and depth:
        problems.append("initial conditions cannot use `next`")
    elif depth > 1:
        problems.append("`next` may be nested at most once")
    occ = occurrences(expr) if depth <= 1 else set()
    if section == "env_init":
        for name, _ in occ:
            if name in table and table[name].owner == SYS:
                problems.append(f"environment initial condition mentions system variable `{name}`")
    if section == "env_safety":
        for name, primed in occ:
            if primed and name in table and table[name].owner == SYS:
                problems.append(f"environment safety mentions the next value of system variable `{name}`")
    return sorted(set(problems))


def validate(spec: Spec) -> list[tuple[str, Formula, str]]:
    """All (section, formula, problem) triples of a spec; empty for a well-formed GR(1) spec."""
    found = []
    table = spec.variable_table
    for section, formulas in spec.sections():
        for f in formulas:
            for problem in section_problems(table, section, f.expr):
                found.append((section, f, problem))
    return found
