"""Revision of the environment's deadlock assumptions: Algorithm 1 and Eq. (6) (Sect. 4.2;
docs/deadlock.md).

A driver loop around one BDD game (`_Game`: the spec's game is built once; mined assumptions join it
as extra environment safety, each translated once). While the game is unrealizable, its *cut
transitions* are found symbolically (`synth.cuts`): the moves of the environment's ranking
counterstrategies that raise a deadlock input x (θ, a rising edge) where the environment cannot win
without raising one, from the states those moves reach. Each becomes a candidate safety assumption,
Eq. (6) generalized from the full states p, q to the motion state of the robots the input concerns:

    □( ∧_t (π^t_α ∧ π^t_act,β ∧ ○π^t_α [∧ ∨_k y^t_k]) ⇒ ¬○x )

for each robot t of x, in region α heading for β in p and still in α in q; the bracket is there for
the robots that remember a deadlock in p (some memory y^t_k set). A candidate whose robots remember
nothing is of kind `never` (the environment must not block that transition at all); otherwise it is
of kind `again` (it must not block the robot once more after it was already blocked in α and turned
away, which could leave it no exit), and it names only the robots that remember: what makes a second
deadlock harmful is the remembering robot's lack of exits, not where the other robot is. A candidate
that names both robots of a pairwise input names their regions only, not their targets (`synth.cuts`):
"r1 and r2 should not block each other when r1 is in α and r2 is in γ". Memories are
generalized to "some memory is set" so that every candidate is one of two per transition and reads as
one sentence. `again` candidates are preferred: they are tried first, and `never` ones only when no
`again` candidate is new. A batch of candidates is kept when it keeps the environment able to move
(decided in the game; z3 certifies the final set, `consistency`) and able to keep its promises (its
liveness, `_Game.promises_kept`), and the kept ones are conjoined to the environment's safety. Cut
transitions on which no robot of x stays put are not candidates: a deadlock there sets no memory, so
forbidding it would change nothing.

When the revised spec is realizable, the assumptions are pruned: one by one (`never` ones first, each
kind in reverse order), each is dropped if the spec stays realizable without it, so every reported
assumption is needed given the others, and a weaker `again` assumption survives where it suffices.
Each trial starts νZ from the winning region of the last realizable set (a trial only removes
assumptions, so its winning region lies within it). Iterations of the mining loop cannot reuse a
winning region (an added assumption makes the system win more), only the game and the translations.
Then each `never` assumption is weakened while the spec stays realizable (`_weaken`): to its `again`
form, then conditioned on the regions of the robots it does not name; and `forbidden` measures what
the final set forbids (`Revision.forbidden`, reported as the forbidden fraction).
When the loop cannot go on, `Revision.problem` says why: the mission is unrealizable even
without any deadlock (E0901, naming a smallest set of goals that cannot be met together, through the
provenance of their sentences), no new consistent candidate exists (E0902), or the iteration bound
was reached (E0903).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Callable

from ..diagnostics import Diagnostic, Label
from ..encoding import decode
from ..ir import And, Eq, Expr, Formula, Implies, Next, Not, Provenance, Spec, Var, conj, disj
from ..synth.machine import MAX_EDGES, MAX_STATES

NEVER = "never"
AGAIN = "again"
ORIGIN = "revise"
DEFAULT_MAX_ITERATIONS = 20
CERTIFY_MS = 10_000     # z3's time for the certificate of the final set (`consistency`)


@dataclass(frozen=True, slots=True)
class MotionState:
    """One robot's part of a cut transition: where it is, where it heads, what it remembers."""

    robot: str
    region: str
    target: str | None        # None: whatever it heads for (two robots of a pairwise input, `synth.cuts`)
    remembers: bool = False   # some deadlock memory of the robot is set (it was blocked here before)
    # the spec carries memories into the region a robot backs off into (`detour`): remembering may
    # also mean it backed off into this region (for the sentence only)
    carried: bool = field(default=False, compare=False)


@dataclass(frozen=True, slots=True)
class Assumption:
    """A mined environment assumption: deadlock input `blocked` must not rise in this motion state."""

    kind: str
    blocked: str
    robots: tuple[MotionState, ...]
    concerns: tuple[str, ...] = field(default=(), compare=False)   # the robot(s) of `blocked`
    goals: tuple[int, ...] = field(default=(), compare=False)   # sys goals it protects (indices)
    iteration: int = field(default=0, compare=False)
    # (robot, regions): the assumption holds only while each such other robot is in one of its regions
    context: tuple[tuple[str, tuple[str, ...]], ...] = ()
    map_regions: tuple[str, ...] = field(default=(), compare=False)   # every region (for the sentence)

    def expr(self, spec: Spec) -> Expr:
        """The LTL body of the assumption (an env safety formula)."""
        parts: list[Expr] = []
        for s in self.robots:
            r = spec.motion.robot(s.robot)
            heading = [] if s.target is None else [Eq(r.target, s.target)]
            parts += [Eq(r.region, s.region), *heading, Next(Eq(r.region, s.region))]
            if s.remembers:
                parts.append(disj(Var(y) for y in r.memory))
        for name, regions in self.context:
            parts.append(disj(Eq(spec.motion.robot(name).region, g) for g in regions))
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
    forbidden: Forbidden | None = None   # how much the assumptions forbid (None when unrealizable)

    @property
    def mined(self) -> tuple[Formula, ...]:
        """The mined assumptions as they stand in `spec`'s env safety (for recovery, `synthesize(...,
        recover=revision.mined)`)."""
        return _mined(self.spec)


Progress = Callable[[str], None]


def _mined(spec: Spec) -> tuple[Formula, ...]:
    return tuple(f for f in spec.env_safety if f.provenance.origin == ORIGIN)


class RevisionInterrupted(KeyboardInterrupt):
    """The revision was interrupted (Ctrl-C); carries what was mined so far."""

    def __init__(self, iterations: int, assumptions: tuple[Assumption, ...]):
        super().__init__(f"revision interrupted in iteration {iterations}")
        self.iterations = iterations
        self.assumptions = assumptions


def _watches(spec: Spec):
    """The deadlock inputs of `spec` and the bits of their robots' motion state, for `synth.cuts`."""
    from ..encoding import bit_names
    from ..synth.cuts import Watch, WatchedRobot

    m = spec.motion

    def robot(name: str) -> WatchedRobot:
        r = m.robot(name)
        return WatchedRobot(name, bit_names(spec.var(r.region)), bit_names(spec.var(r.target)), tuple(r.memory))

    watches = [Watch(r.blocked, (robot(r.name),)) for r in m.robots if r.blocked]
    watches += [Watch(p.blocked, (robot(p.first), robot(p.second))) for p in m.pairs]
    return tuple(watches)


def _decode_bits(spec: Spec, name: str, bits: tuple[bool, ...]) -> str:
    from ..encoding import bit_names

    var = spec.var(name)
    value = decode(var, dict(zip(bit_names(var), bits)))
    assert value is not None, (name, bits)    # the environment's moves keep every enumeration in its domain
    return value


def symbolic_candidates(spec: Spec, cuts, iteration: int = 0) -> list[Assumption]:
    """The candidate assumptions of the symbolic cut transitions (`synth.cuts.cuts`), in their order."""
    m = spec.motion
    concerns = {r.blocked: (r.name,) for r in m.robots if r.blocked}
    concerns.update({p.blocked: (p.first, p.second) for p in m.pairs})
    from ..passes.add_deadlock_memory import back_name

    found: dict[Assumption, set[int]] = {}
    names = {v.name for v in spec.variables}
    for cut in cuts:
        states = tuple(MotionState(name, _decode_bits(spec, m.robot(name).region, region),
                                   None if target is None else _decode_bits(spec, m.robot(name).target, target),
                                   remembers,
                                   remembers and back_name(name) in names)
                       for name, region, target, remembers in cut.robots)
        kind = AGAIN if any(s.remembers for s in states) else NEVER
        a = Assumption(kind, cut.input, states, concerns[cut.input], iteration=iteration)
        found.setdefault(a, set()).update(cut.goals)
    return [replace(a, goals=tuple(sorted(goals))) for a, goals in found.items()]


class _Game:
    """The one BDD game of a revision: the spec's game built once; assumptions join it as extra
    environment safety, each translated once, so every iteration and every pruning trial solves in the
    same manager."""

    def __init__(self, spec: Spec, robotics_init: bool, boolean: Spec | None = None):
        from ..encoding import boolean_spec
        from ..synth.bdd import Game

        self.spec = spec
        self.boolean = boolean if boolean is not None else boolean_spec(spec)
        self.game = Game.build(self.boolean)
        self.robotics_init = robotics_init
        self.parts: dict[Assumption, object] = {}
        self.watches = _watches(spec)
        self.lost: int | None = None

    def part(self, a: Assumption):
        from ..encoding import encode_expr

        if a not in self.parts:
            self.parts[a] = self.game.translate(encode_expr(a.expr(self.spec), self.spec))
        return self.parts[a]

    def with_assumptions(self, assumptions):
        return self.game.with_env_safety([self.part(a) for a in assumptions])

    def solve(self, assumptions, *, complete: bool, warm=None):
        """Solve with these assumptions, warmed by `warm` (a complete solution with a superset of
        them, see `gr1.solve`); an incomplete solve starts with the goal that lost the last one that
        stopped early (pruning trials often fail on the same goal)."""
        from ..synth.gr1 import solve

        solution = solve(self.with_assumptions(assumptions), robotics_init=self.robotics_init,
                         stop_early=not complete, warm=warm, first_goal=None if complete else self.lost)
        self.lost = solution.stats.get("lost_at_goal", self.lost)
        return solution

    def candidates(self, assumptions, solution, iteration: int) -> tuple[list[Assumption], int]:
        """The candidates of the cut transitions of an unrealizable game with these assumptions, and
        the size (BDD nodes) of the environment's moves they were read from."""
        from ..synth.cuts import cuts, environment_moves

        game = self.with_assumptions(assumptions)
        env = environment_moves(game, solution, tuple(w.input for w in self.watches),
                                robotics_init=self.robotics_init)
        found = cuts(game, env, self.watches)
        return symbolic_candidates(self.spec, found, iteration), env.size()

    def keeps_environment_moving(self, assumptions, candidates) -> bool:
        """Whether adding `candidates` to `assumptions` leaves the environment a move in every state
        where it had one (the question of `consistency.keeps_environment_moving`, in this game)."""
        game = self.with_assumptions(assumptions)
        bdd = game.bdd
        rho = game.env_trans_all()
        added = bdd.true
        for c in candidates:
            added &= self.part(c)
        can = bdd.quantify(rho, game.xp)
        still = bdd.quantify(rho & added, game.xp)
        return (can & ~still) == bdd.false and game.env_init != bdd.false

    def promises_kept(self, assumptions):
        """The initial states from which the environment can keep all its promises with these
        assumptions: keep its safety and meet every liveness goal A_i infinitely often, whatever
        legal moves the system makes. The environment's generalized Büchi game, with epre(T) =
        ¬cpre(¬T) (some legal input after which every legal output reaches T):
        W = νZ. ∧_i μY. epre((A_i ∧ Z') ∨ Y'). A system whose winning strategy drives the
        environment out of W wins by making it break its promises (vacuously)."""
        g = self.with_assumptions(assumptions)
        bdd, prime = g.bdd, g.prime
        Z = bdd.true
        while True:
            Z_next = Z
            for A in g.env_goals:
                target = A & prime(Z_next)
                Y = bdd.false
                while True:
                    Y_next = ~g.cpre(~(target | prime(Y)))
                    if Y_next == Y:
                        break
                    Y = Y_next
                Z_next = Z_next & Y
            if Z_next == Z:
                return g.env_init & g.sys_init & Z
            Z = Z_next

    @cached_property
    def promised(self):
        """`promises_kept` before the revision."""
        return self.promises_kept([])

    def keeps_promises(self, assumptions, candidates) -> bool:
        """Whether adding `candidates` to `assumptions` leaves the environment able to keep its
        promises (`promises_kept`) from every initial state where it could before the revision."""
        after = self.promises_kept(list(assumptions) + list(candidates))
        return (self.promised & ~after) == self.game.bdd.false

    @cached_property
    def calm_plays(self):
        """The states of the plays when nothing blocks the robots (every deadlock input held false,
        the system keeping to its winning region then); None when the mission is unrealizable so."""
        from ..encoding import encode_expr
        from ..synth.gr1 import solve

        held = [self.game.translate(encode_expr(Not(Next(Var(x))), self.spec))
                for x in self.spec.motion.deadlock_inputs]
        g = self.game.with_env_safety(held)
        solution = solve(g, robotics_init=self.robotics_init, stop_early=False)
        return _winning_plays(g, solution.Z) if solution.realizable else None

    def peak_nodes(self) -> int:
        return self.game.peak_nodes()

    def synthesis(self, assumptions, solution, revised: Spec, *, strategy: bool, robotics_init: bool,
                  max_states: int, max_edges: int):
        """The `Synthesis` of the revised spec (`revised`, this spec with `assumptions`) from the
        revision's own complete `solution` with them, in this game: with `strategy`, one more pass
        warmed by it keeps the rings and the strategy is extracted here, with recovery from the
        assumptions. The rings are those a solve from scratch ends with (the same Z, and each νX a
        greatest fixpoint whatever start above it), so the strategy is the same machine."""
        from ..encoding import boolean_spec
        from ..synth import conclude
        from ..synth.gr1 import solve

        assert solution.complete, "the revision ends with a complete solve"
        g = replace(self.with_assumptions(assumptions), spec=boolean_spec(revised))
        t0 = time.perf_counter()
        if strategy and solution.realizable:
            solution = solve(g, robotics_init=robotics_init, rings=True, stop_early=False, warm=solution)
        else:       # `seconds` counts the last solve, which is the revision's
            t0 -= solution.stats.get("solve_seconds", 0.0)
        tolerated = self.game.env_trans_all() if assumptions else None
        return conclude(g, solution, started=t0, robotics_init=robotics_init, strategy=strategy,
                        max_states=max_states, max_edges=max_edges, tolerated=tolerated)


def _prune(game: _Game, kept: list[Assumption], solution, say: Progress = lambda _m: None,
           ) -> tuple[list[Assumption], list[Assumption], object]:
    """The assumptions left after dropping every one the others make unnecessary, those dropped, and
    the complete solution with the ones left.

    `never` ones are tried first (dropping them keeps the weaker `again` ones where both would do),
    each kind newest first. First, and after every drop, the assumptions that forbid nothing the
    environment could do in a play the system can keep in its winning region are dropped without
    solving (`_unused`). Then a group is dropped whole when the rest stays realizable, else its halves
    are tried in turn: one realizable trial then drops many. An assumption kept stays needed as more
    are dropped (fewer assumptions never help the system), so every one left is needed given the
    others. Each trial is warmed by the last realizable solution (`solution`, complete): a trial only
    removes assumptions from its set, so its winning region and νX iterates lie within that one's.
    `say` hears of every trial."""
    order = [a for a in reversed(kept) if a.kind == NEVER] + [a for a in reversed(kept) if a.kind == AGAIN]
    current = list(kept)
    dropped: list[Assumption] = []
    trials = 0

    def sweep() -> None:
        nonlocal current
        unused = _unused(game, current, [a for a in order if a in current], solution.Z)
        if unused:
            gone = set(unused)
            current = [b for b in current if b not in gone]
            dropped.extend(unused)

    def drop(group: list[Assumption]) -> None:
        nonlocal current, solution, trials
        group = [a for a in group if a in current]
        if not group:
            return
        gone = set(group)
        trial = [b for b in current if b not in gone]
        trials += 1
        say(f"pruning: trial {trials}, without {len(group)} of {len(current)} assumption(s) "
            f"({len(dropped)} dropped so far)")
        attempt = game.solve(trial, complete=False, warm=solution)
        if attempt.realizable:
            current, solution = trial, attempt
            dropped.extend(group)
            sweep()
        elif len(group) > 1:
            half = len(group) // 2
            drop(group[:half])
            drop(group[half:])

    sweep()
    for kind in (NEVER, AGAIN):
        drop([a for a in order if a.kind == kind])
    if not solution.complete:
        solution = game.solve(current, complete=True, warm=solution)
    return current, dropped, solution


def _weaker(a: Assumption, spec: Spec):
    """Weaker forms of a `never` assumption, weakest first, each implied by `a`: the `again` forms
    (every robot of `a` remembering, then each one alone)."""
    if a.kind != NEVER:
        return
    robots = a.robots
    choices = [tuple(range(len(robots)))] + ([(k,) for k in range(len(robots))] if len(robots) > 1 else [])
    for chosen in choices:
        yield replace(a, kind=AGAIN, robots=tuple(replace(s, remembers=s.remembers or k in chosen)
                                                  for k, s in enumerate(robots)))


def _weaken(game: _Game, kept: list[Assumption], solution, say: Progress = lambda _m: None,
            ) -> tuple[list[Assumption], object, int]:
    """Each kept `never` assumption replaced by a weaker one while the spec stays realizable: first its
    `again` form where one suffices (`_weaker`), then conditioned on where each robot it does not
    name is, with as few of that robot's regions as a deletion search keeps (a region dropped costs no
    solve when the plays of the winning region never meet it). Returns the assumptions, the complete
    solution with them, and how many were weakened.

    A weaker assumption lets the environment do more, so, as for pruning, each trial is warmed by the
    last realizable solution. Every kept assumption stays needed: dropping one was unrealizable with
    the stronger set, so it is with the weaker one; and the weakened one is needed, since dropping it
    leaves the set that was already unrealizable. `say` hears of every assumption taken up."""
    spec = game.spec
    current = list(kept)
    weakened = 0
    plays = None     # of the winning region of `current`; the same after a replacement that is free

    def attempt(old: Assumption, new: Assumption) -> bool:
        nonlocal current, solution, plays
        trial = [new if b == old else b for b in current]
        if plays is None:
            plays = _winning_plays(game.with_assumptions(current), solution.Z)
        if not _free(game, current, old, new, plays):
            result = game.solve(trial, complete=False, warm=solution)
            if not result.realizable:
                return False
            solution, plays = result, None
        current = trial
        return True

    nevers = [b for b in reversed(kept) if b.kind == NEVER]
    for number, a in enumerate(nevers, 1):
        say(f"weakening: assumption {number} of {len(nevers)} ({weakened} weakened so far)")
        best = a
        for w in _weaker(a, spec):
            if attempt(best, w):
                best = w
                break
        for other in (r.name for r in spec.motion.robots if r.name not in best.concerns):
            regions = list(spec.motion.regions)
            for g in list(regions):
                rest = tuple(x for x in regions if x != g)
                if not rest:
                    break
                w = replace(best, context=tuple(c for c in best.context if c[0] != other) + ((other, rest),),
                            map_regions=spec.motion.regions)
                if attempt(best, w):
                    best, regions = w, list(rest)
        weakened += best != a
    if not solution.complete:
        solution = game.solve(current, complete=True, warm=solution)
    return current, solution, weakened


def _free(game: _Game, current: list[Assumption], old: Assumption, new: Assumption, plays) -> bool:
    """Whether replacing `old` by the weaker `new` allows no environment move, from the states of
    `plays` (the winning plays of `current`), that the set `current` forbade: the plays, and the
    strategy that won them, stay what they were."""
    g = game.with_assumptions([b for b in current if b != old])
    extra = plays & g.env_trans_all() & game.part(new) & ~game.part(old)
    return extra == g.bdd.false


def _unused(game: _Game, current: list[Assumption], candidates: list[Assumption], Z) -> list[Assumption]:
    """Assumptions of `candidates` (in order, greedily) that can be dropped from `current` together
    without a solve: from every state of the plays where the system keeps to `Z` (a superset of the
    winning region of `current`, which its winning strategy never leaves), starting from the initial
    states, they forbid no move the others allow. Those plays then stay what they were, so the
    strategy that won still wins."""
    g = game.with_assumptions(current)
    bdd = g.bdd
    base = _winning_plays(g, Z) & game.game.env_trans_all()
    others = _Conjunction(bdd, [game.part(b) for b in current])
    position = {b: k for k, b in enumerate(current)}
    chosen: list[Assumption] = []
    forbidden = bdd.true        # the conjunction of the chosen ones
    for a in candidates:
        trial = forbidden & game.part(a)
        allowed = base & others.without(position[a])     # the chosen ones are already gone
        if (allowed & ~trial) == bdd.false:
            chosen.append(a)
            forbidden = trial
            others.remove(position[a])
    return chosen


def _winning_plays(g, Z):
    """The states of the plays from the initial states in which the system keeps to `Z` (each legal
    input answered by any move into `Z`): every state a winning strategy that never leaves `Z` can
    reach, and more."""
    bdd = g.bdd
    rho_e = g.env_trans_all()
    moves = g.sys_trans_all() & g.prime(Z)
    reached = frontier = g.env_init & g.sys_init & Z
    here = set(g.x) | set(g.y)
    while frontier != bdd.false:
        image = g.unprime(bdd.quantify(frontier & rho_e & moves, here))
        frontier = image & ~reached
        reached |= frontier
    return reached


@dataclass(frozen=True)
class Forbidden:
    """How much a set of mined assumptions forbids. Reference: the plays of the mission when nothing
    blocks the robots (every deadlock input held false, the system keeping to its winning region).
    Over the (deadlock input, robot, transition) triples of those plays on which the input could rise
    (a robot of the input in α heading for β ≠ α and staying in α), `fraction` is the mean share of
    the triple's states in which the assumptions forbid the rise; `pairs` counts the triples,
    `touched` those forbidden in some state. The reference does not depend
    on the assumptions, so a weaker set never scores higher; `again` assumptions forbid only a second
    deadlock and count for nothing here."""

    fraction: float
    pairs: int
    touched: int


def forbidden(game: _Game, kept: list[Assumption]) -> Forbidden | None:
    """`Forbidden` of `kept`; None when the mission is unrealizable even when nothing blocks."""
    from ..encoding import encode_expr
    from ..passes.add_deadlock_memory import rising, stay

    plays = game.calm_plays
    if plays is None:
        return None
    spec, base = game.spec, game.game
    g = game.with_assumptions(kept)
    bdd = g.bdd
    width = len(g.x) + len(g.y)
    rho_base, rho_kept = base.env_trans_all(), g.env_trans_all()
    m = spec.motion
    shares: list[float] = []
    for x, r in ((x, r) for r in m.robots for x in m.inputs_of(r.name)):
        rise = base.translate(encode_expr(And((stay(m, r), rising(x))), spec))
        can = bdd.quantify(rho_base & rise, g.xp)
        still = bdd.quantify(rho_kept & rise, g.xp)
        for alpha in m.regions:
            for beta in m.slots(alpha)[1:]:
                here = plays & can & base.translate(encode_expr(And((Eq(r.region, alpha), Eq(r.target, beta))), spec))
                if here == bdd.false:
                    continue
                shares.append(bdd.count(here & ~still, nvars=width) / bdd.count(here, nvars=width))
    if not shares:
        return Forbidden(0.0, 0, 0)
    return Forbidden(sum(shares) / len(shares), len(shares), sum(x > 0 for x in shares))


class _Conjunction:
    """The conjunction of a list of BDDs as a balanced tree: the conjunction of all but one, and
    removing one, cost a logarithmic number of conjunctions."""

    def __init__(self, bdd, parts: list):
        self.true = bdd.true
        self.size = 1
        while self.size < len(parts):
            self.size *= 2
        self.tree = [bdd.true] * (2 * self.size)
        self.tree[self.size:self.size + len(parts)] = parts
        for k in range(self.size - 1, 0, -1):
            self.tree[k] = self.tree[2 * k] & self.tree[2 * k + 1]

    def without(self, index: int):
        """The conjunction of every part but `index`."""
        u = self.true
        k = self.size + index
        while k > 1:
            u &= self.tree[k ^ 1]
            k //= 2
        return u

    def remove(self, index: int) -> None:
        k = self.size + index
        self.tree[k] = self.true
        while k > 1:
            k //= 2
            self.tree[k] = self.tree[2 * k] & self.tree[2 * k + 1]


class _Certificate:
    """z3's certificate that the kept assumptions keep the environment moving
    (`consistency.keeps_environment_moving`), computed in a thread while the revised spec is solved
    once more: z3 works outside the interpreter lock, so on a second core it costs no wall time. It
    certifies what the game decided: the kept set lies within every accepted batch, so it keeps the
    environment moving if they did."""

    def __init__(self, spec: Spec, kept: list[Assumption]):
        import threading

        self._result: list = []
        expr = conj(a.expr(spec) for a in kept)
        self._thread = threading.Thread(target=self._run, args=(spec, expr), daemon=True,
                                        name="rmc-certificate")
        self._thread.start()

    def _run(self, spec: Spec, expr: Expr) -> None:
        from .consistency import keeps_environment_moving

        try:
            self._result.append(keeps_environment_moving(spec, expr, timeout_ms=CERTIFY_MS))
        except BaseException as error:      # re-raised in the caller's thread
            self._result.append(error)

    def verdict(self):
        self._thread.join()
        (result,) = self._result
        if isinstance(result, BaseException):
            raise result
        return result


def _with_assumptions(spec: Spec, assumptions, texts: Callable[[Assumption], str] | None) -> Spec:
    return spec.with_added(env_safety=[a.formula(spec, texts(a) if texts else "") for a in assumptions])


def revise(spec: Spec, *, robotics_init: bool = False, max_iterations: int = DEFAULT_MAX_ITERATIONS,
           prune: bool = True, weaken: bool = True, progress: Progress | None = None,
           describe: Callable[[Assumption], str] | None = None, strategy: bool = False,
           max_states: int = MAX_STATES, max_edges: int = MAX_EDGES, boolean: Spec | None = None) -> Revision:
    """Run Algorithm 1 on `spec` (after the pass pipeline), then prune (`prune`) and weaken (`weaken`)
    the assumptions; the game is built on `boolean`, the spec's binary encoding (`encoding.boolean_spec`,
    computed here when not given). `describe` gives each kept assumption the note of its provenance (the English
    sentence); `progress` receives one line per step. `Revision.synthesis` is the revised spec's,
    from the revision's last solve (`_Game.synthesis`); with `strategy` it has the strategy, with
    recovery from the mined assumptions (as `synthesize(..., strategy=True, recover=...)`; raises
    `MachineTooLarge` beyond `max_states` or `max_edges`)."""
    t0 = time.perf_counter()
    say = progress or (lambda _msg: None)
    game = _Game(spec, robotics_init, boolean)
    solution = game.solve([], complete=True)
    realizable_before = solution.realizable
    say("realizable" if solution.realizable else "unrealizable: mining deadlock assumptions")
    kept: list[Assumption] = []
    rejected: list[tuple[Assumption, str]] = []
    tried: set[Assumption] = set()
    iterations = 0
    problem = None
    try:
        while not solution.realizable:
            if iterations >= max_iterations:
                problem = Diagnostic.error(
                    "E0903", f"no realizable revision within {max_iterations} iterations",
                    help=f"{len(kept)} assumption(s) were added so far; raise --max-iterations to go on")
                break
            iterations += 1
            found, size = game.candidates(kept, solution, iterations)
            candidates = [c for c in found if c not in tried]
            accepted: list[Assumption] = []
            for kind in (AGAIN, NEVER):
                batch = [c for c in candidates if c.kind == kind]
                tried.update(batch)
                if not batch:
                    continue
                if game.keeps_environment_moving(kept, batch) and game.keeps_promises(kept, batch):
                    accepted = batch
                else:
                    for c in batch:
                        if not game.keeps_environment_moving(kept + accepted, [c]):
                            rejected.append((c, "it leaves the environment no legal move in some state"))
                        elif not game.keeps_promises(kept + accepted, [c]):
                            rejected.append((c, "it keeps the environment from meeting its `infinitely often` "
                                                "assumptions"))
                        else:
                            accepted.append(c)
                if accepted:
                    break
            say(f"iteration {iterations}: {len(candidates)} new candidate(s) from the environment's moves "
                f"({size:,} BDD nodes), {len(accepted)} added")
            if not accepted:
                problem = _diagnose(spec, robotics_init, rejected)
                break
            kept += accepted
            solution = game.solve(kept, complete=True)
            say(f"iteration {iterations}: " + ("realizable" if solution.realizable else "still unrealizable"))

        pruned: list[Assumption] = []
        if solution.realizable and prune and kept:
            kept, pruned, solution = _prune(game, kept, solution, say)
            if pruned:
                say(f"pruned {len(pruned)} assumption(s) the others make unnecessary")
        if solution.realizable and weaken and kept:
            kept, solution, weakened = _weaken(game, kept, solution, say)
            if weakened:
                say(f"weakened {weakened} assumption(s)")
        measure = forbidden(game, kept) if solution.realizable else None
    except KeyboardInterrupt:
        raise RevisionInterrupted(iterations, tuple(kept)) from None
    final, result, verdict = _conclude(spec, kept, describe, say, robotics_init=robotics_init, strategy=strategy,
                                       max_states=max_states, max_edges=max_edges, game=game, solution=solution)
    if verdict is not None:
        if verdict.undecided:
            # z3 gave up (hundreds of assumptions, as an iteration bound can leave): the game's
            # answer, exact over the same relation, stands alone
            assert game.keeps_environment_moving([], kept), "the mined assumptions stop the environment"
        else:
            assert verdict.ok, f"z3 finds the mined assumptions stop the environment: {verdict.reason}"
    return Revision(final, realizable_before, result.realizable, iterations, tuple(kept), tuple(rejected),
                    tuple(pruned), result, problem, time.perf_counter() - t0, measure)


def _conclude(spec: Spec, kept, describe, say: Progress, *, game: _Game | None = None, solution=None, **solve):
    """The revised spec's `Synthesis` (extracting the strategy with recovery when `solve["strategy"]`)
    beside z3's certificate of `kept` in a thread: (revised spec, its `Synthesis`, z3's verdict or
    None when nothing was kept). With the revision's `game` and its last complete `solution`, the
    synthesis comes from them (`_Game.synthesis`); without (a recorded revision), the revised spec is
    solved in a fresh manager."""
    from ..synth import synthesize

    certificate = _Certificate(spec, list(kept)) if kept else None
    final = _with_assumptions(spec, kept, describe)
    if solve.get("strategy"):
        say("extracting the strategy")
    if game is None:
        result = synthesize(final, recover=_mined(final), **solve)
    else:
        result = game.synthesis(kept, solution, final, **solve)
    return final, result, None if certificate is None else certificate.verdict()


class StaleRevision(Exception):
    """A recorded revision that does not hold for the spec it is replayed on (`replay`)."""


def replay(spec: Spec, kept: tuple[Assumption, ...], *, realizable_before: bool, iterations: int,
           rejected=(), pruned=(), forbidden_measure: Forbidden | None = None, robotics_init: bool = False,
           progress: Progress | None = None, describe: Callable[[Assumption], str] | None = None,
           strategy: bool = False, max_states: int = MAX_STATES, max_edges: int = MAX_EDGES) -> Revision:
    """A revision recorded earlier (a cache entry, `compiler.cache`) applied to `spec` without mining:
    the revised spec is solved once more, as at the end of `revise`, and the record is trusted only as
    far as that goes. Raises `StaleRevision` when the revised spec is unrealizable or z3 finds the
    assumptions stop the environment."""
    t0 = time.perf_counter()
    say = progress or (lambda _msg: None)
    final, result, verdict = _conclude(spec, kept, describe, say, robotics_init=robotics_init, strategy=strategy,
                                       max_states=max_states, max_edges=max_edges)
    if not result.realizable:
        raise StaleRevision("the recorded assumptions do not make the mission realizable")
    if verdict is not None and not verdict.undecided and not verdict.ok:
        raise StaleRevision(f"the recorded assumptions stop the environment: {verdict.reason}")
    return Revision(final, realizable_before, True, iterations, tuple(kept), tuple(rejected), tuple(pruned),
                    result, None, time.perf_counter() - t0, forbidden_measure)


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
    from ..synth import synthesize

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
        reasons = sorted({reason for _c, reason in rejected})
        extra = f" ({len(rejected)} candidate(s) rejected: {'; '.join(reasons)})" if rejected else ""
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
