"""Counterstrategies: the environment's winning strategy for an unrealizable spec (docs/synthesis.md).

References
----------
- R. Bloem, B. Jobstmann, N. Piterman, A. Pnueli, Y. Sa'ar, *Synthesis of Reactive(1) Designs*,
  JCSS 78(3), 2012, Sect. 4: by determinacy the environment wins exactly outside the system's Z;
  its region is the dual fixpoint
  W = μZ. ∨_j νY. ∧_i μX. ecpre((¬G_j ∨ Z') ∧ Y' ∧ (A_i ∨ X')),
  with ecpre(T) = ∃x'. ρe ∧ ∀y'. (ρs ⇒ T) (transition-based, as slugs's `--counterStrategy`).
- V. Raman, H. Kress-Gazit, *Explaining impossible high-level robot behaviors*, IEEE T-RO 29(1),
  2013: the explicit counterstrategy with ranks (system goal kept unmet, environment goal pursued).

Levels: Z_0 = ∅, Z_(k+1) = ∨_j Y_j(Z_k). A state s of level L (s ∈ Z_L ∖ Z_(L-1)) lies in some
Y_j(Z_(L-1)); there the environment keeps goal j unmet, or pushes the play down to Z_(L-1) when
the system meets it, while visiting every A_i along the attractor rings X^r of μX. The level never
grows along a play and drops finitely often, so eventually j is kept unmet forever while every
environment goal recurs. Each νY starts from the complement of the system's Z (it contains W).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from .bdd import Function, Game
from .enumerate import models
from .gr1 import Solution
from .machine import COUNTERSTRATEGY, MAX_EDGES, MAX_STATES, Machine, MachineTooLarge, Node


@dataclass
class EnvLevel:
    """Level k+1 of the environment's μZ: per system goal j, Y[j] = Y_j(Z_k) and, per environment
    goal i, the rings X[j][i] (X[j][i][0] = ∅, increasing, the last one the first to contain Y[j]:
    rings beyond it rank no state of Y[j]).

    `steps[j][i][r]` (r ≥ 1) is ∃y'. ρs ∧ ¬((¬G_j ∨ Z_k') ∧ Y[j]' ∧ (A_i ∨ X[j][i][r-1]')) over
    (x, y, x'): the inputs after which some answer leaves the target of ring r, so ring r is
    X[j][i][r] = ¬∀x'. (ρe ⇒ steps[j][i][r]) (kept for the ranking moves of `cuts`)."""

    below: Function          # Z_k
    Y: list[Function]
    X: list[list[list[Function]]]
    steps: list[list[list[Function | None]]]


def env_solve(game: Game, start: Function) -> tuple[Function, list[EnvLevel]]:
    """The environment's winning region W (the dual fixpoint above) and its levels.

    `start` must contain W (the complement of the system's Z, or true). Three shortcuts, each
    leaving W, the levels and every Y_j as the textbook iteration has them: νY starts at the
    environment's safety fixpoint (`_keep_unmet`), μX stops at the first ring that contains Y, and
    no level is computed once Z reaches `start`."""
    bdd = game.bdd
    prime = game.prime
    not_G = [~g for g in game.sys_goals]
    levels: list[EnvLevel] = []
    Z = bdd.false
    while True:
        Z_next = Z
        Zp = prime(Z)
        Ys, Xs, Ss = [], [], []
        for j, nG in enumerate(not_G):
            escape = nG | Zp
            Y = _keep_unmet(game, escape, start)
            while True:
                live = escape & prime(Y)
                # ecpre(live ∧ (A ∨ X')) = ¬∀x'(ρe ⇒ ∃y'. ρs ∧ (¬live ∨ (¬A ∧ ¬X'))), and ∃y'
                # distributes over ∨: the ¬live part is the same for every X
                dead_step = game.sys_step(~live)
                rings_j, steps_j = [], []
                Y_new = Y
                for A in game.env_goals:
                    X = bdd.false
                    rings, steps = [X], [None]
                    not_A = ~A
                    while True:
                        step = dead_step | game.sys_step(not_A & ~prime(X))
                        X_next = ~game.env_forall(step)
                        if X_next == X:
                            break
                        X = X_next
                        rings.append(X)
                        steps.append(step)
                        if (Y & ~X) == bdd.false:
                            # rings beyond Y rank no state of Y, and X ∧ Y is Y either way
                            break
                    rings_j.append(rings)
                    steps_j.append(steps)
                    Y_new = Y_new & X
                if Y_new == Y:
                    break
                Y = Y_new
            Ys.append(Y)
            Xs.append(rings_j)
            Ss.append(steps_j)
            Z_next = Z_next | Y
        if Z_next == Z:
            return Z, levels
        levels.append(EnvLevel(Z, Ys, Xs, Ss))
        Z = Z_next
        if Z == start:
            return Z, levels     # Z ⊆ W ⊆ start: no level can add a state


def _keep_unmet(game: Game, escape: Function, start: Function) -> Function:
    """νY. ecpre(escape ∧ Y'), from `start`: where the environment can keep every transition in
    `escape` (goal j unmet, or a drop below the level) forever, whatever its own goals. Every Y_j of
    the level is a post-fixpoint of this map (its μX targets lie within escape ∧ Y_j'), so this
    greatest fixpoint contains Y_j, and it is itself a post-fixpoint of Y_j's map: Y_j's νY may start
    here instead of at `start` (Browne et al.), with fewer passes of the inner μX."""
    Y = start
    while True:
        Y_next = Y & ~game.env_forall(game.sys_step(~(escape & game.prime(Y))))
        if Y_next == Y:
            return Y
        Y = Y_next


def extract_counterstrategy(game: Game, solution: Solution, *, robotics_init: bool = False,
                            max_states: int = MAX_STATES, max_edges: int = MAX_EDGES) -> Machine:
    """The explicit counterstrategy of machine.py, explored from the initial nodes
    (`MachineTooLarge` beyond the limits)."""
    bdd = game.bdd
    start = ~solution.Z if solution.complete else bdd.true
    W, levels = env_solve(game, start)
    assert not solution.complete or W == ~solution.Z, "determinacy: the environment wins outside Z"
    return _Explorer(game, W, levels, robotics_init, max_states, max_edges).run()


class _Explorer:
    def __init__(self, game: Game, W: Function, levels: list[EnvLevel], robotics_init: bool,
                 max_states: int = MAX_STATES, max_edges: int = MAX_EDGES):
        self.max_states, self.max_edges = max_states, max_edges
        self.g = game
        self.bdd = game.bdd
        self.W = W
        self.levels = levels
        self.robotics = robotics_init
        self.rho_e = game.env_trans_all()
        self.rho_s = game.sys_trans_all()
        self.cur = game.x + game.y
        self.width = len(self.cur)
        n = len(game.x)
        self.n_in = n
        self.cols_xp = {v: c for c, v in enumerate(game.xp)}
        self.cols_yp = {v: c for c, v in enumerate(game.yp)}
        self.cols_x = {v: c for c, v in enumerate(game.x)}
        self.cols_y = {v: c for c, v in enumerate(game.y)}

    # ---------------------------------------------------------------- helpers

    def cube(self, names: tuple[str, ...], values: tuple[bool, ...]) -> Function:
        return self.bdd.cube(dict(zip(names, values)))

    def holds(self, u: Function, cube: Function) -> bool:
        return (u & cube) != self.bdd.false

    def pick(self, u: Function, names: tuple[str, ...], cols: dict[str, int]) -> tuple[bool, ...]:
        """The least assignment of `names` (in order, false first) satisfying u."""
        values = []
        for v in names:
            low = u & ~self.bdd.var(v)
            if low != self.bdd.false:
                u = low
                values.append(False)
            else:
                u = u & self.bdd.var(v)
                values.append(True)
        return tuple(values)

    def all_of(self, u: Function, names: tuple[str, ...], cols: dict[str, int]) -> list[tuple[bool, ...]]:
        rows = models(self.bdd, u, cols, len(names))
        out = []
        for r in rows.tolist():
            word = r  # a list of words
            out.append(tuple(bool(word[c // 64] >> (c % 64) & 1) for c in range(len(names))))
        return sorted(out)

    def level_of(self, s_cube: Function) -> int:
        for L, lev in enumerate(self.levels):
            if any(self.holds(Y, s_cube) for Y in lev.Y):
                return L
        raise AssertionError("a state of W lies in some level")

    def goal_for(self, L: int, s_cube: Function, j: int | None) -> int:
        lev = self.levels[L]
        if j is not None and self.holds(lev.Y[j], s_cube):
            return j
        for jj, Y in enumerate(lev.Y):
            if self.holds(Y, s_cube):
                return jj
        raise AssertionError("the state lies in Y of some goal at its level")

    def ring_of(self, L: int, j: int, i: int, s_cube: Function) -> int:
        rings = self.levels[L].X[j][i]
        for r, X in enumerate(rings):
            if r and self.holds(X, s_cube):
                return r
        raise AssertionError("the state lies in some ring")

    # ---------------------------------------------------------------- exploration

    def run(self) -> Machine:
        g, bdd = self.g, self.bdd
        initial_input = None
        if self.robotics:
            init = g.env_init & g.sys_init & self.W
            assert init != bdd.false
            s = self.pick(init, self.cur, {})
            starts = [s]
        else:
            # an initial input from which every initial output loses
            good = bdd.quantify(g.sys_init & ~self.W, g.y)
            choices = g.env_init & ~good
            assert choices != bdd.false
            x0 = self.pick(choices, g.x, {})
            initial_input = x0
            outs = g.sys_init & self.cube(g.x, x0)
            starts = [x0 + y for y in self.all_of(bdd.quantify(outs, g.x), g.y, self.cols_y)] \
                if outs != bdd.false else []
        index: dict[tuple, int] = {}
        entries: list[list] = []  # [valuation, rank, successors, env_move]
        todo: deque[int] = deque()

        def node(s: tuple[bool, ...], j: int | None, i: int) -> int:
            s_cube = self.cube(self.cur, s)
            L = self.level_of(s_cube)
            j = self.goal_for(L, s_cube, j)
            key = (s, j, i)
            found = index.get(key)
            if found is not None:
                return found
            index[key] = len(entries)
            entries.append([s, (j, i, L), None, None, s_cube])
            todo.append(len(entries) - 1)
            return len(entries) - 1

        initial = tuple(node(s, None, 0) for s in starts)
        n_goals_env = len(g.env_goals)
        n_edges = 0
        while todo:
            if len(entries) > self.max_states or n_edges > self.max_edges:
                raise MachineTooLarge(COUNTERSTRATEGY, len(entries), n_edges, self.max_states,
                                      self.max_edges)
            k = todo.popleft()
            s, (j, i, L), _, _, s_cube = entries[k]
            lev = self.levels[L]
            moves = self.rho_e & s_cube
            # a dead end first: an input to which the system has no legal answer
            no_answer = bdd.quantify(moves & ~bdd.quantify(self.rho_s & s_cube, g.yp), self.cur)
            if no_answer != bdd.false:
                x_next = self.pick(no_answer, g.xp, self.cols_xp)
                entries[k][1] = (j, i, 0)
                entries[k][2] = ()
                entries[k][3] = x_next
                continue
            r = self.ring_of(L, j, i, s_cube)
            target = ((~g.sys_goals[j] | g.prime(lev.below)) & g.prime(lev.Y[j])
                      & (g.env_goals[i] | g.prime(lev.X[j][i][r - 1])))
            forced = bdd.quantify(moves & ~bdd.quantify(self.rho_s & s_cube & ~target, g.yp,
                                                         forall=False), self.cur)
            assert forced != bdd.false, "the ring offers the environment a move"
            x_next = self.pick(forced, g.xp, self.cols_xp)
            xp_cube = self.cube(g.xp, x_next)
            answers = bdd.quantify(self.rho_s & s_cube & xp_cube, self.cur + g.xp)
            succ = []
            for y_next in self.all_of(answers, g.yp, self.cols_yp):
                edge = s_cube & xp_cube & self.cube(g.yp, y_next)
                i_next = i
                first = True
                while (i_next != i or first) and self.holds(g.env_goals[i_next], edge):
                    i_next = (i_next + 1) % n_goals_env
                    first = False
                succ.append(node(x_next + y_next, j, i_next))
            n_edges += len(succ)
            entries[k][1] = (j, i, r)
            entries[k][2] = tuple(succ)
            entries[k][3] = x_next
        nodes = tuple(Node(e[0], e[1], e[2], e[3]) for e in entries)
        return Machine(COUNTERSTRATEGY, g.spec, g.inputs, g.outputs, nodes, initial,
                       robotics_init=self.robotics, initial_input=initial_input)
