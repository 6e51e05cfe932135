"""Revision of the environment's deadlock assumptions: Algorithm 1 and Eq. (6) (Sect. 4.2, DESIGN.md §7).

A driver loop around synthesis. While the spec is unrealizable, the environment's counterstrategy is
searched for *cut transitions*: steps (p, q) on which it raises a deadlock input (θ, a rising edge of
some x). Each becomes a candidate safety assumption, Eq. (6) generalized from the full states p, q to
the motion state of the robots the input concerns:

    □( ∧_t (π^t_α ∧ π^t_act,β ∧ ○π^t_α [∧ ∨_k y^t_k]) ⇒ ¬○x )

for each robot t of x, in region α heading for β in p and still in α in q; the bracket is there for
the robots that remember a deadlock in p (some memory y^t_k set). A candidate whose robots remember
nothing is of kind `never` (the environment must not block that transition at all); otherwise it is
of kind `again` (it must not block the robot once more after it was already blocked in α and turned
away, which could leave it no exit), and it names only the robots that remember: what makes a second
deadlock harmful is the remembering robot's lack of exits, not where the other robot is. Memories are
generalized to "some memory is set" so that every candidate is one of two per transition and reads as
one sentence. `again` candidates are preferred: they are tried first, and `never` ones only when no
`again` candidate is new. A candidate
is kept when z3 shows it keeps the environment able to move (`consistency`), and the kept ones are
conjoined to the environment's safety. Cut transitions on which no robot of x stays put are not
candidates: a deadlock there sets no memory, so forbidding it would change nothing.

When the revised spec is realizable, the assumptions are pruned: one by one (`never` ones first, each
kind in reverse order), each is dropped if the spec stays realizable without it, so every reported
assumption is needed given the others, and a weaker `again` assumption survives where it suffices.
When the loop cannot go on, `Revision.problem` says why: the mission is unrealizable even
without any deadlock (E0901, naming a smallest set of goals that cannot be met together, through the
provenance of their sentences), no new consistent candidate exists (E0902), or the iteration bound
was reached (E0903).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Callable

from .diagnostics import Diagnostic, Label
from .encoding import decode
from .ir import Eq, Expr, Formula, Implies, Next, Not, Provenance, Spec, Var, conj, disj

NEVER = "never"
AGAIN = "again"
ORIGIN = "revise"
DEFAULT_MAX_ITERATIONS = 20


@dataclass(frozen=True, slots=True)
class MotionState:
    """One robot's part of a cut transition: where it is, where it heads, what it remembers."""

    robot: str
    region: str
    target: str
    remembers: bool = False   # some deadlock memory of the robot is set (it was blocked here before)


@dataclass(frozen=True, slots=True)
class Assumption:
    """A mined environment assumption: deadlock input `blocked` must not rise in this motion state."""

    kind: str
    blocked: str
    robots: tuple[MotionState, ...]
    concerns: tuple[str, ...] = field(default=(), compare=False)   # the robot(s) of `blocked`
    goals: tuple[int, ...] = field(default=(), compare=False)   # sys goals it protects (indices)
    iteration: int = field(default=0, compare=False)

    def expr(self, spec: Spec) -> Expr:
        """The LTL body of the assumption (an env safety formula)."""
        parts: list[Expr] = []
        for s in self.robots:
            r = spec.motion.robot(s.robot)
            parts += [Eq(r.region, s.region), Eq(r.target, s.target), Next(Eq(r.region, s.region))]
            if s.remembers:
                parts.append(disj(Var(y) for y in r.memory))
        return Implies(conj(parts), Not(Next(Var(self.blocked))))

    def formula(self, spec: Spec, text: str = "") -> Formula:
        return Formula(self.expr(spec), Provenance(None, ORIGIN, text or f"mined assumption ({self.kind})"))


@dataclass(frozen=True)
class Revision:
    """The outcome of Algorithm 1 on a spec."""

    spec: Spec                       # the revised spec (the input spec when nothing was added)
    realizable_before: bool
    realizable: bool
    iterations: int
    assumptions: tuple[Assumption, ...]
    rejected: tuple[tuple[Assumption, str], ...]
    pruned: tuple[Assumption, ...]
    synthesis: object                # the last `Synthesis`, of `spec`
    problem: Diagnostic | None
    seconds: float

    @property
    def mined(self) -> tuple[Formula, ...]:
        """The mined assumptions as they stand in `spec`'s env safety (for recovery, `synthesize(...,
        recover=revision.mined)`)."""
        return tuple(f for f in self.spec.env_safety if f.provenance.origin == ORIGIN)


Progress = Callable[[str], None]


def cut_candidates(machine, spec: Spec, iteration: int = 0) -> list[Assumption]:
    """The candidate assumptions of a counterstrategy's cut transitions, merged, in node order."""
    m = spec.motion
    robot_of = {r.blocked: (r.name,) for r in m.robots if r.blocked}
    robot_of.update({p.blocked: (p.first, p.second) for p in m.pairs})
    found: dict[Assumption, set[int]] = {}
    for index, node in enumerate(machine.nodes):
        if node.env_move is None:
            continue
        now_bits = machine.assignment(index)
        next_bits = dict(zip(machine.inputs, node.env_move))
        now = {v.name: decode(v, now_bits) for v in spec.variables}
        nxt = {v.name: decode(v, next_bits) for v in spec.inputs}
        for x, robots in robot_of.items():
            if now[x] or not nxt[x]:
                continue
            states = []
            for name in robots:
                r = m.robot(name)
                alpha = now[r.region]
                if nxt[r.region] != alpha:
                    break
                states.append(MotionState(name, alpha, now[r.target], any(now[y] for y in r.memory)))
            else:
                kind = AGAIN if any(s.remembers for s in states) else NEVER
                if kind == AGAIN:
                    states = [s for s in states if s.remembers]
                a = Assumption(kind, x, tuple(states), robots, iteration=iteration)
                found.setdefault(a, set()).add(node.rank[0])
    return [replace(a, goals=tuple(sorted(goals))) for a, goals in found.items()]


def _with_assumptions(spec: Spec, assumptions, texts: Callable[[Assumption], str] | None) -> Spec:
    return spec.with_added(env_safety=[a.formula(spec, texts(a) if texts else "") for a in assumptions])


def revise(spec: Spec, *, robotics_init: bool = False, max_iterations: int = DEFAULT_MAX_ITERATIONS,
           prune: bool = True, progress: Progress | None = None,
           describe: Callable[[Assumption], str] | None = None) -> Revision:
    """Run Algorithm 1 on `spec` (after the pass pipeline). `describe` gives each kept assumption the
    note of its provenance (the English sentence); `progress` receives one line per step."""
    from .consistency import keeps_environment_moving
    from .synth import synthesize

    t0 = time.perf_counter()
    say = progress or (lambda _msg: None)

    def solve(s: Spec, **kw):
        return synthesize(s, robotics_init=robotics_init, **kw)

    result = solve(spec, counterstrategy=True)
    realizable_before = result.realizable
    say("realizable" if result.realizable else "unrealizable: mining deadlock assumptions")
    kept: list[Assumption] = []
    rejected: list[tuple[Assumption, str]] = []
    tried: set[Assumption] = set()
    iterations = 0
    problem = None
    while not result.realizable:
        if iterations >= max_iterations:
            problem = Diagnostic.error(
                "E0903", f"no realizable revision within {max_iterations} iterations",
                help=f"{len(kept)} assumption(s) were added so far; raise --max-iterations to go on")
            break
        iterations += 1
        candidates = [c for c in cut_candidates(result.counterstrategy, spec, iterations) if c not in tried]
        accepted: list[Assumption] = []
        for kind in (AGAIN, NEVER):
            batch = [c for c in candidates if c.kind == kind]
            tried.update(batch)
            if not batch:
                continue
            base = _with_assumptions(spec, kept, None)
            if keeps_environment_moving(base, conj(c.expr(spec) for c in batch)).ok:
                accepted = batch
            else:
                for c in batch:
                    verdict = keeps_environment_moving(_with_assumptions(spec, kept + accepted, None),
                                                       c.expr(spec))
                    if verdict.ok:
                        accepted.append(c)
                    else:
                        rejected.append((c, verdict.reason))
            if accepted:
                break
        size = len(result.counterstrategy)
        say(f"iteration {iterations}: {len(candidates)} new candidate(s) from a counterstrategy of "
            f"{size:,} states, {len(accepted)} added")
        if not accepted:
            problem = _diagnose(spec, robotics_init, rejected)
            break
        kept += accepted
        result = solve(_with_assumptions(spec, kept, None), counterstrategy=True)
        say(f"iteration {iterations}: " + ("realizable" if result.realizable else "still unrealizable"))

    pruned: list[Assumption] = []
    if result.realizable and prune and kept:
        trials = _Trials(spec, kept, robotics_init)
        everything = trials.realizable(kept)   # also the warm start of the first trial
        assert everything, "the revised spec was realizable"
        # `never` ones first: dropping them keeps the weaker `again` ones where both would do
        order = [a for a in reversed(kept) if a.kind == NEVER] + [a for a in reversed(kept) if a.kind == AGAIN]
        for a in order:
            trial = [b for b in kept if b != a]
            if trials.realizable(trial):
                kept = trial
                pruned.append(a)
        if pruned:
            say(f"pruned {len(pruned)} assumption(s) the others make unnecessary")
    final = _with_assumptions(spec, kept, describe)
    if pruned:   # `result` is of the spec before pruning; provenance notes alone change nothing
        result = solve(final)
    return Revision(final, realizable_before, result.realizable, iterations, tuple(kept), tuple(rejected),
                    tuple(pruned), result, problem, time.perf_counter() - t0)


class _Trials:
    """Realizability of the spec under subsets of a set of assumptions, in one BDD manager: the game
    is built once, each assumption translated once, and each νZ starts from the winning region of the
    last realizable trial. Valid when every trial's set is within that trial's set (pruning only
    removes), since a weaker environment has a smaller winning region."""

    def __init__(self, spec: Spec, assumptions, robotics_init: bool):
        from .encoding import encode_expr, encode_spec
        from .synth.bdd import Game

        boolean = spec if all(v.is_bool for v in spec.variables) else encode_spec(spec)
        self.game = Game.build(boolean)
        self.parts = {a: self.game.translate(encode_expr(a.expr(spec), spec)) for a in assumptions}
        self.robotics_init = robotics_init
        self.Z = None

    def realizable(self, subset) -> bool:
        from .synth.gr1 import solve

        game = self.game.with_env_safety([self.parts[a] for a in subset])
        solution = solve(game, robotics_init=self.robotics_init, start=self.Z)
        if solution.realizable:
            self.Z = solution.Z
        return solution.realizable


# ------------------------------------------------------------------------------------ diagnosis

def without_deadlock(spec: Spec) -> Spec:
    """The spec with every deadlock input held false: the mission as if nothing ever blocked."""
    return spec.with_added(env_safety=[
        Formula(Not(Next(Var(x))), Provenance(None, ORIGIN, f"{x} never rises (diagnosis)"))
        for x in spec.motion.deadlock_inputs])


def unmet_goals(spec: Spec, robotics_init: bool = False) -> tuple[int, ...] | None:
    """A smallest set of system goals that cannot be met together (deletion-based), as indices into
    `spec.sys_liveness`; None when the spec is realizable. An empty tuple means the safety and initial
    conditions alone cannot be kept."""
    from .synth import synthesize

    if synthesize(spec, robotics_init=robotics_init).realizable:
        return None
    core = list(range(len(spec.sys_liveness)))
    for j in list(core):
        trial = [i for i in core if i != j]
        s = replace(spec, sys_liveness=tuple(spec.sys_liveness[i] for i in trial))
        if not synthesize(s, robotics_init=robotics_init).realizable:
            core = trial
    return tuple(core)


def _diagnose(spec: Spec, robotics_init: bool, rejected) -> Diagnostic:
    core = unmet_goals(without_deadlock(spec), robotics_init)
    if core is None:
        extra = f" ({len(rejected)} candidate(s) would leave the environment no legal move)" if rejected else ""
        return Diagnostic.error(
            "E0902", "no deadlock assumption found makes the mission realizable" + extra,
            help="the mission is realizable when nothing blocks the robots; give the robots another way "
                 "around (a region or a connection on the map), or state the promise yourself with "
                 "`assume always ...`")
    if not core:
        labels = tuple(Label(f.provenance.span, "this sentence") for f in spec.sys_safety + spec.sys_init
                       if f.provenance.span is not None)[:3]
        return Diagnostic.error(
            "E0901", "the mission is unrealizable even when nothing blocks the robots: its safety "
                     "and initial conditions cannot be kept", *labels,
            help="check `always`/`never` sentences and start regions against the map")
    goals = [spec.sys_liveness[j] for j in core]
    labels = tuple(Label(f.provenance.span, "this goal") for f in goals if f.provenance.span is not None)
    notes = "; ".join(f.provenance.note for f in goals if f.provenance.span is None and f.provenance.note)
    return Diagnostic.error(
        "E0901", "the mission is unrealizable even when nothing blocks the robots: "
                 f"{'this goal' if len(goals) == 1 else 'these goals'} cannot be met together"
                 + (f" ({notes})" if notes else ""), *labels,
        help="deadlock assumptions cannot help; check the goals against the map and the safety sentences")
