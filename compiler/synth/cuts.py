"""Cut transitions of Eq. (6) computed symbolically from the environment's fixpoint (Algorithm 1).

References
----------
- J. A. DeCastro, J. Alonso-Mora, V. Raman, D. Rus, H. Kress-Gazit, *Collision-Free Reactive
  Mission and Motion Planning for Multi-Robot Systems*, ISRR 2015, Sect. 4.2, Algorithm 1, Eq. (6):
  the counterstrategy's transitions (p, q) on which the environment raises a deadlock input.
- R. Bloem et al., *Synthesis of Reactive(1) Designs*, JCSS 78(3), 2012, Sect. 4: the environment's
  winning region W (the complement of the system's Z) and its ranking (`counter.env_solve`).

Instead of listing an explicit counterstrategy and walking its nodes, the moves of every
counterstrategy of the ranking kind `counter` builds are taken at once, as a BDD over (x, y, x'):

- from a state of W with an input the system cannot answer, that input (a dead end);
- else, from a state in ring r of the attractor X[j][i] of level L, every legal input after which
  every legal answer of the system lands in `((¬G_j ∨ Z_(L-1)') ∧ Y_j' ∧ (A_i ∨ X[r-1]'))`: the
  moves ecpre keeps inside the ranking (the explicit counterstrategy takes one of them);

restricted to the states those moves reach from the environment's winning initial states. A cut
transition is such a move that raises a deadlock input x (¬x ∧ x') while the robots of x stay in
their regions. The cuts are projected (∃) onto the motion state of those robots — region, target,
and whether some deadlock memory is set — and read off the cubes of the projection. The cost follows
the size of the BDDs, not the number of states of a counterstrategy.

A cut that names both robots of a pairwise input is projected onto their two regions alone: the
environment may raise the input wherever the two are in the same or adjacent regions, whatever they
head for, so over both targets the cubes multiply (three robots on the 4×4 grid: 592 of one
iteration's candidates for 80 region pairs) without a sentence the user would tell apart.
"""

from __future__ import annotations

from dataclasses import dataclass

from .bdd import Function, Game
from .cudd import cudd as _cudd
from .counter import env_solve
from .gr1 import Solution


@dataclass(frozen=True)
class WatchedRobot:
    """One robot of a deadlock input: the spec bits of its region, target and memories."""

    name: str
    region: tuple[str, ...]
    target: tuple[str, ...]
    memory: tuple[str, ...]


@dataclass(frozen=True)
class Watch:
    """A deadlock input (its spec bit) and the robots it concerns."""

    input: str
    robots: tuple[WatchedRobot, ...]


@dataclass(frozen=True)
class Cut:
    """The motion state of a set of cut transitions: per named robot, its region and target bits
    (bit 0 first; the target None when two robots are named) and whether it remembers a deadlock;
    `goals`: the system goals kept unmet there."""

    input: str
    robots: tuple[tuple[str, tuple[bool, ...], tuple[bool, ...] | None, bool], ...]
    goals: tuple[int, ...]


@dataclass
class EnvironmentMoves:
    """The environment's winning region W and, per strategy memory (j, i) — the system goal kept
    unmet and the environment goal pursued — the moves (over current bits and next inputs) of the
    ranking counterstrategies from the states they reach with that memory (`moves[j][i]`)."""

    W: Function
    moves: list[list[Function]]

    def size(self) -> int:
        return sum(len(m) for row in self.moves for m in row)


def environment_moves(game: Game, solution: Solution, deadlock_inputs: tuple[str, ...] = (), *,
                      robotics_init: bool = False) -> EnvironmentMoves:
    """The moves described in the module docstring, for an unrealizable game whose `solution` is
    complete (its Z exact). The environment's strategy memory is kept exactly, as the explicit
    counterstrategy keeps it (`counter`): a state of level L is played for the goal j it was played
    for while it stays in Y_j of its level (else the first j whose Y holds it), and the environment
    goal i advances past every A_i an edge meets. Where a state offers a ranking move that raises
    none of `deadlock_inputs` (spec bits), only such moves are kept: a deadlock the environment does
    not need there is no cut; along those moves the ranking still makes progress, so a deadlock is
    raised exactly where the environment cannot win without one."""
    assert solution.complete and not solution.realizable, "a complete solution of an unrealizable game"
    W, levels = env_solve(game, ~solution.Z)
    # the moves live for one iteration: a reordering while they are built fits the order to them
    # (three robots on the 4×4 grid: 265 → 74 s in the third iteration; the ring of 8 and garbage
    # collection no slower, docs/deadlock.md)
    with game.reordering_paused():
        return EnvironmentMoves(W, _reached_moves(game, W, levels, deadlock_inputs, robotics_init))


def _reached_moves(game: Game, W: Function, levels, deadlock_inputs: tuple[str, ...],
                   robotics_init: bool) -> list[list[Function]]:
    """`EnvironmentMoves.moves` of the environment's winning region W and its levels."""
    bdd = game.bdd
    n_j, n_i = len(game.sys_goals), len(game.env_goals)
    rho_e = game.env_trans_all()
    rho_s = game.sys_trans_all()
    dead = rho_e & ~game.sys_step(bdd.true)          # inputs the system cannot answer at all
    has_dead = bdd.quantify(W & dead, game.xp)
    quiet = bdd.true
    for x in deadlock_inputs:
        current, following = game.names[x]
        quiet &= bdd.var(current) | ~bdd.var(following)

    # the ranking moves of each memory (j, i): per cell of a ring, the cell and the inputs after
    # which some answer misses the ring's target; built on the states a round reaches only, since
    # ρe ∧ ¬step over all of W is far larger than over the few states a play meets
    dead_moves = W & dead
    pieces: list[list[list[tuple[Function, Function]]]] = [[[] for _i in range(n_i)] for _j in range(n_j)]
    for level in levels:
        for j in range(n_j):
            Y = level.Y[j] & ~level.below & ~has_dead
            for i in range(n_i):
                rings = level.X[j][i]
                for r in range(1, len(rings)):
                    cell = rings[r] & ~rings[r - 1] & Y
                    if cell != bdd.false:
                        pieces[j][i].append((cell, level.steps[j][i][r]))

    def ranking_moves(states: Function, j: int, i: int) -> Function:
        """The moves of memory (j, i) from `states`: every answer reaches ((¬G_j ∨ Z_(L-1)') ∧ Y_j' ∧
        (A_i ∨ X[r-1]')), and only deadlock-free ones where a state offers one."""
        m = states & dead_moves
        for cell, step in pieces[j][i]:
            here = states & cell
            if here != bdd.false:
                m |= here & ~step
        m &= rho_e
        return m & (quiet | ~bdd.quantify(m & quiet, game.xp))

    # where each state of W is played: its level, and the first goal whose Y holds it there
    at_level, first_goal = [], []
    for level in levels:
        here = bdd.false
        for Y in level.Y:
            here |= Y
        here &= ~level.below
        at_level.append(here)
        taken = bdd.false
        firsts = []
        for Y in level.Y:
            firsts.append(here & Y & ~taken)
            taken |= Y
        first_goal.append(firsts)
    if robotics_init:
        start = game.env_init & game.sys_init & W
    else:
        start = game.env_init & ~bdd.quantify(game.sys_init & ~W, game.y) & game.sys_init
    reached = [[bdd.false] * n_i for _j in range(n_j)]
    moves = [[bdd.false] * n_i for _j in range(n_j)]
    frontier = [[bdd.false] * n_i for _j in range(n_j)]
    for L in range(len(levels)):
        for j in range(n_j):
            frontier[j][0] |= start & first_goal[L][j]
    current = set(game.x) | set(game.y)
    while any(f != bdd.false for row in frontier for f in row):
        for j in range(n_j):
            for i in range(n_i):
                reached[j][i] |= frontier[j][i]
        following = [[bdd.false] * n_i for _j in range(n_j)]
        for j in range(n_j):
            for i in range(n_i):
                if frontier[j][i] == bdd.false:
                    continue
                taken = ranking_moves(frontier[j][i], j, i)
                moves[j][i] |= taken
                # split by the goal pursued next before the answers join: ρs ∧ moves is far larger
                for nxt, part in _by_next_goal(bdd, taken, game.env_goals, i):
                    succ = game.unprime(_cudd.and_exists(part, rho_s, current))
                    for L in range(len(levels)):
                        there = succ & at_level[L]
                        if there == bdd.false:
                            continue
                        stays = there & levels[L].Y[j]
                        following[j][nxt] |= stays
                        rest = there & ~stays
                        for jj in range(n_j):
                            following[jj][nxt] |= rest & first_goal[L][jj]
        frontier = [[following[j][i] & ~reached[j][i] for i in range(n_i)] for j in range(n_j)]
    return moves


def _by_next_goal(bdd, edges: Function, goals: list[Function], i: int):
    """`edges` (moves, or moves with answers) split by the environment goal pursued after them,
    starting at i: past every goal an edge meets, in turn (back at i after meeting them all), as the
    explicit counterstrategy counts. Yields (next goal, edges); the edges still to split shrink at
    every goal, so the split usually ends after one or two."""
    n = len(goals)
    rest = edges
    for k in range(n):
        nxt = (i + k) % n
        part = rest & ~goals[nxt]
        rest &= goals[nxt]
        if part != bdd.false:
            yield nxt, part
        if rest == bdd.false:
            return
    yield i, rest


def cuts(game: Game, env: EnvironmentMoves, watches: tuple[Watch, ...]) -> list[Cut]:
    """The cut transitions of each watched deadlock input, projected onto the motion state of its
    robots: for each assignment of "remembers" to the robots, the robots named are those that
    remember (all of them when none does), two of them by their regions alone (module docstring);
    `goals` are the memories' system goals j of the cuts with that motion state."""
    bdd = game.bdd
    cur = {b: names[0] for b, names in game.names.items()}
    nxt = {b: names[1] for b, names in game.names.items()}
    by_goal = []
    for row in env.moves:
        u = bdd.false
        for m in row:
            u |= m
        by_goal.append(u)
    everything = bdd.false
    for u in by_goal:
        everything |= u
    out: list[Cut] = []
    for w in watches:
        stay = bdd.true
        for r in w.robots:
            for b in r.region:
                stay &= bdd.var(cur[b]).equiv(bdd.var(nxt[b]))
        rising = ~bdd.var(cur[w.input]) & bdd.var(nxt[w.input])
        C = everything & rising & stay
        if C == bdd.false:
            continue
        remembers = []
        for r in w.robots:
            some = bdd.false
            for y in r.memory:
                some |= bdd.var(cur[y])
            remembers.append(some)
        n = len(w.robots)
        for flags in range(1 << n):
            chosen = tuple(bool(flags >> k & 1) for k in range(n))
            part = C
            for k in range(n):
                part &= remembers[k] if chosen[k] else ~remembers[k]
            if part == bdd.false:
                continue
            named = [k for k in range(n) if chosen[k]] or list(range(n))
            with_target = len(named) == 1
            keep = [cur[b] for k in named
                    for b in w.robots[k].region + (w.robots[k].target if with_target else ())]
            projected = bdd.quantify(part, set(bdd.support(part)) - set(keep))
            for model in sorted(_cubes(bdd, projected, keep)):
                cube = bdd.cube(dict(zip(keep, model)))
                goals = tuple(j for j, u in enumerate(by_goal) if (part & cube & u) != bdd.false)
                robots, at = [], 0
                for k in named:
                    r = w.robots[k]
                    region = model[at:at + len(r.region)]
                    at += len(r.region)
                    target = None
                    if with_target:
                        target = model[at:at + len(r.target)]
                        at += len(r.target)
                    robots.append((r.name, region, target, chosen[k]))
                out.append(Cut(w.input, tuple(robots), goals))
    return out


def _cubes(bdd, u: Function, names: list[str]) -> list[tuple[bool, ...]]:
    """Every assignment of `names` (in that order) satisfying u, whose support lies within them."""
    return [tuple(bool(m[v]) for v in names) for m in bdd.pick_iter(u, care_vars=set(names))]
