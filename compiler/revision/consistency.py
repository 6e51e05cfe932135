"""Does a candidate assumption falsify the environment? Checked with z3 (Sect. 4.2, Algorithm 1 line 6).

The paper keeps a mined conjunct when it is satisfiable together with the environment's safety. rmc
asks for more: the conjunct must leave the environment a move wherever it had one,

    ∀s. (∃s'. ρe(s, s')) ⇒ (∃s'. ρe(s, s') ∧ c(s, s')),

over every state s (inputs and outputs) and next inputs s', with ρe the environment's safety so far,
and the environment's initial condition must stay satisfiable. A candidate that fails would let the
system win by making the environment unable to move, which is no promise a user can keep. Both
questions go to z3 over the Boolean encoding of the spec (`encoding.encode_spec`); the first is tried
without a quantifier before, with the move that lowers every deadlock input standing for s'. z3 enters the
project only here. Each question gets a z3 context of its own: z3's shared default context is not
safe to use from two threads (the revision certifies in a thread, `revise._Certificate`), and even
the release of a stale expression by the garbage collector touches the context it belongs to.

>>> from rmc.compiler.ir import Spec, Variable, Formula, Var, Next, Not, Implies, ENV, SYS
>>> s = Spec("s", (Variable("x", ENV), Variable("y", SYS)),
...          env_safety=(Formula(Implies(Var("y"), Next(Var("x")))),))
>>> keeps_environment_moving(s, Not(Next(Var("x")))).ok
False
>>> keeps_environment_moving(s, Implies(Not(Var("y")), Not(Next(Var("x"))))).ok
True
"""

from __future__ import annotations

from dataclasses import dataclass

from ..encoding import encode_expr, encode_spec
from ..ir import And, Const, Expr, Iff, Implies, Next, Not, Or, Spec, Var, fold


@dataclass(frozen=True)
class Verdict:
    ok: bool
    reason: str = ""
    witness: dict | None = None   # a state (bits) where the environment would be stuck
    undecided: bool = False       # z3 gave up (timeout): `ok` is False but nothing was shown


def _translate(expr: Expr, current: dict, following: dict, z3, ctx):
    """A Boolean expression over bits as a z3 term (`ir.fold`: shared sub-expressions translated once)."""
    def visit(e: Expr, primed: bool, k: list):
        if isinstance(e, Const):
            return z3.BoolVal(e.value, ctx)
        if isinstance(e, Var):
            return (following if primed else current)[e.name]
        if isinstance(e, Next):
            assert not primed, "next nested twice"
            return k[0]
        if isinstance(e, Not):
            return z3.Not(k[0], ctx)
        if isinstance(e, And):
            return z3.And(k) if k else z3.BoolVal(True, ctx)
        if isinstance(e, Or):
            return z3.Or(k) if k else z3.BoolVal(False, ctx)
        if isinstance(e, Implies):
            return z3.Implies(k[0], k[1], ctx)
        if isinstance(e, Iff):
            return k[0] == k[1]
        raise AssertionError(f"not a Boolean expression: {e!r}")

    return fold(expr, visit)


def keeps_environment_moving(spec: Spec, candidate: Expr, timeout_ms: int = 60_000) -> Verdict:
    """Whether conjoining `candidate` (an env safety formula of `spec`) keeps the environment able
    to move in every state where it could, and its initial condition satisfiable."""
    import z3

    ctx = z3.Context()
    boolean = encode_spec(spec)
    cand = encode_expr(candidate, spec)
    inputs = [v.name for v in boolean.inputs]
    current = {v.name: z3.Bool(v.name, ctx) for v in boolean.variables}
    moved_a = {x: z3.Bool(f"{x}'a", ctx) for x in inputs}
    moved_b = {x: z3.Bool(f"{x}'b", ctx) for x in inputs}

    def rho(nxt: dict, extra: Expr | None = None):
        parts = [_translate(f.expr, current, nxt, z3, ctx) for f in boolean.env_safety]
        if extra is not None:
            parts.append(_translate(extra, current, nxt, z3, ctx))
        return z3.And(parts) if parts else z3.BoolVal(True, ctx)

    init = [_translate(f.expr, current, {}, z3, ctx) for f in boolean.env_init]
    solver = z3.Solver(ctx=ctx)
    solver.set("timeout", timeout_ms)
    solver.add(*init)
    if solver.check() != z3.sat:
        return Verdict(False, "the environment's initial condition is unsatisfiable")

    # First a move chosen in advance: every move under ρe with each deadlock input lowered. When
    # that move always stays legal and keeps the candidate (mined assumptions only forbid a deadlock
    # input to rise), the environment keeps a move, and no quantifier is needed.
    legal = rho(moved_a)
    lowered = set(spec.motion.deadlock_inputs) & set(inputs)
    if lowered:
        solver = z3.Solver(ctx=ctx)
        solver.set("timeout", timeout_ms)
        solver.add(legal)
        solver.add(z3.Not(rho({x: z3.BoolVal(False, ctx) if x in lowered else v for x, v in moved_a.items()}, cand)))
        if solver.check() == z3.unsat:
            return Verdict(True)

    # A counterexample: a state with some move under ρe but none under ρe ∧ candidate.
    solver = z3.Solver(ctx=ctx)
    solver.set("timeout", timeout_ms)
    solver.add(legal)
    solver.add(z3.ForAll(list(moved_b.values()), z3.Not(rho(moved_b, cand))))
    answer = solver.check()
    if answer == z3.unsat:
        return Verdict(True)
    if answer == z3.unknown:
        return Verdict(False, f"z3 could not decide ({solver.reason_unknown()})", undecided=True)
    model = solver.model()
    witness = {name: bool(z3.is_true(model.eval(v, model_completion=True))) for name, v in current.items()}
    return Verdict(False, "it leaves the environment no legal move in some state", witness)


def implies(spec: Spec, a: Expr, b: Expr, timeout_ms: int = 60_000) -> bool:
    """Whether `a` implies `b` for every current and next valuation of `spec`'s variables (within
    their domains). Used to compare sets of assumptions: the weaker one is implied by the other."""
    import z3

    from ..encoding import domain_constraint

    ctx = z3.Context()
    boolean = encode_spec(spec)
    current = {v.name: z3.Bool(v.name, ctx) for v in boolean.variables}
    following = {v.name: z3.Bool(v.name + "'", ctx) for v in boolean.variables}
    domains = [d for v in spec.variables if (d := domain_constraint(v)) is not None]
    solver = z3.Solver(ctx=ctx)
    solver.set("timeout", timeout_ms)

    def translate(e: Expr):
        return _translate(e, current, following, z3, ctx)

    for d in domains:   # already over the bits
        solver.add(translate(d), translate(Next(d)))
    solver.add(translate(encode_expr(a, spec)))
    solver.add(z3.Not(translate(encode_expr(b, spec)), ctx))
    answer = solver.check()
    assert answer != z3.unknown, f"z3 could not decide an implication: {solver.reason_unknown()}"
    return answer == z3.unsat
