"""GR(1) game solving: the system's winning region and its rings (docs/synthesis.md).

References
----------
- R. Bloem, B. Jobstmann, N. Piterman, A. Pnueli, Y. Sa'ar, *Synthesis of Reactive(1) Designs*,
  JCSS 78(3), 2012, Sect. 4, Eq. (1): Z = νZ. ∧_j μY. ∨_i νX. cpre((J^s_j ∧ Z) ∨ Y ∨ (¬J^e_i ∧ X)).
  As slugs, the targets are sets of *transitions* (goals may mention next values, sets are primed):
  Z = νZ. ∧_j μY. ∨_i νX. cpre((G_j ∧ Z') ∨ Y' ∨ (¬A_i ∧ X')).
- E. Firman, S. Maoz, J. O. Ringert, *Performance heuristics for GR(1) synthesis and related
  algorithms*, Acta Informatica 57, 2020: fixed-point recycling and early fixed-point detection.
- A. Browne, E. M. Clarke, S. Jha, D. E. Long, W. Marrero, *An improved algorithm for the evaluation
  of fixpoint expressions*, TCS 178, 1997: starting a greatest fixpoint from any post-fixpoint above it.

Engineering (each a measured win, see the issue report):
- the X iteration starts from Z ∧ X_prev, where X_prev is the X of the same (j, m, i) in the previous
  Z iteration (a superset, by monotonicity in Z; Firman et al.); Z bounds every X because
  Y_j(Z) ⊆ Z for every Z the iteration produces. Any start between the greatest fixpoint and `true`
  reaches it in at most as many steps as `true` does (the iterates are sandwiched), and any
  fixpoint reached from above the greatest one is the greatest one;
- Gauss–Seidel update of Z: goal j uses Z ∧ Y_0 ∧ … ∧ Y_(j-1) of the same pass (still above the
  greatest fixpoint); a pass that changes nothing proves the fixpoint, and its rings are all
  computed with the final Z;
- the μY iteration stops as soon as Y = Z (Y can grow no further);
- realizability-only queries stop as soon as an initial state is lost (Z only shrinks).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from .bdd import Function, Game


# νX targets split into their constant part and the part that changes with X (see `solve`)
SPLIT_X_TARGET = True


@dataclass
class Rings:
    """The Y and X iterates of one system goal j in the last Z iteration.

    `Y[0]` is false and `Y[m+1] = Y[m] ∨ ∨_i X[m][i]` with
    `X[m][i] = νX. cpre((G_j ∧ Z') ∨ Y[m]' ∨ (¬A_i ∧ X'))`; the last Y is Z.
    """

    Y: list[Function]
    X: list[list[Function]]


@dataclass
class Solution:
    """The result of `solve`: the winning region Z (exact when `complete`). `rows`: per system goal,
    the νX iterates of its last pass and whether their last row used the final Y (for `warm`)."""

    Z: Function
    realizable: bool
    complete: bool
    rings: list[Rings] | None
    stats: dict = field(default_factory=dict)
    rows: list | None = None


def initial_ok(game: Game, Z: Function, robotics_init: bool) -> bool:
    """Whether the initial condition is won from Z.

    Default (slugs): ∀x. θe ⇒ ∃y. θs ∧ Z. Robotics (`--sysInitRoboticsSemantics`): every state
    satisfying θe ∧ θs is in Z."""
    bdd = game.bdd
    if robotics_init:
        return (game.env_init & game.sys_init & ~Z) == bdd.false
    some_y = bdd.quantify(game.sys_init & Z, game.y)
    return bdd.quantify(~game.env_init | some_y, game.x, forall=True) == bdd.true


def solve(game: Game, *, robotics_init: bool = False, rings: bool = False,
          stop_early: bool = True, recycle: bool = True, start: Function | None = None,
          first_goal: int | None = None, warm: Solution | None = None) -> Solution:
    """The system's winning region (Eq. (1) of BJPPS 2012, transition-based as slugs).

    With `rings`, keep the Y and X iterates of the last Z iteration (the strategy's memory).
    With `stop_early`, return as soon as Z loses an initial state (`complete` is then False).
    Without `recycle`, every νX starts from Z (the textbook iteration, for comparison).
    `start` (default true) is where νZ starts: the winning region of the same game with a stronger
    environment assumption (more env safety) contains this game's, and every Y_j of this game at it
    lies within it, so the iteration from there reaches the same greatest fixpoint, usually sooner
    (Browne et al.).
    `first_goal` is the system goal processed first in each Z pass (without `rings`): with
    `stop_early`, the goal that lost an initial state in a similar game (`stats["lost_at_goal"]`)
    usually loses it again at once. The order changes the iterates, not the fixpoint.
    With `stop_early` and a `start`, the goal passes are preceded by the system's safety game within
    `start` (`_safe_within`), which bounds the winning region and often loses an initial state at
    once.
    `warm` is a complete solution of the same game with more environment safety, same goals: its
    winning region and νX iterates contain this game's (cpre only shrinks when the environment may
    do more, and every iterate is monotone in cpre, Z and the Y below it), so νZ starts from its Z
    and every νX of the first pass from the X of the same (j, m, i) there, as later passes start
    from the pass before.
    """
    bdd = game.bdd
    prime = game.prime
    cpre = game.cpre
    true, false = bdd.true, bdd.false
    not_A = [~a for a in game.env_goals]
    stats = {"z_iterations": 0, "y_iterations": 0, "x_iterations": 0}
    t0 = time.perf_counter()

    if warm is not None:
        assert warm.complete and warm.rows is not None, "a complete solution warms a solve"
        start = warm.Z if start is None else start & warm.Z
    Z = true if start is None else start
    if stop_early and start is not None:
        Z = _safe_within(game, Z, robotics_init, stats)
        if Z is None:
            stats["solve_seconds"] = time.perf_counter() - t0
            stats["stopped_early"] = True
            return Solution(start, False, False, None, stats)
    order = list(range(len(game.sys_goals)))
    if first_goal is not None and not rings and 0 <= first_goal < len(order):
        order.remove(first_goal)
        order.insert(0, first_goal)
    # previous pass: per goal j, (rows of X per m, whether the last row used the final Y of j)
    previous: list[tuple[list[list[Function]], bool] | None] = \
        list(warm.rows) if warm is not None and recycle else [None] * len(game.sys_goals)
    while True:
        stats["z_iterations"] += 1
        changed = False
        pass_rings: list[Rings] = []
        for j in order:
            G = game.sys_goals[j]
            goal_reached = G & prime(Z)
            old = previous[j] if recycle else None
            Y = false
            Ys = [Y]
            rows: list[list[Function]] = []
            confirmed = False
            while True:
                stats["y_iterations"] += 1
                m = len(rows)
                base = goal_reached | prime(Y) if Y != false else goal_reached
                # ∃y' distributes over ∨: the part of every νX target that does not change with X
                base_step = game.sys_step(base) if SPLIT_X_TARGET else None
                row = []
                Y_new = Y
                for i, nA in enumerate(not_A):
                    start = Z
                    if old is not None:
                        old_rows, old_confirmed = old
                        if m < len(old_rows):
                            start = start & old_rows[m][i]
                        elif old_confirmed:
                            start = start & old_rows[-1][i]
                    X = start
                    while True:
                        stats["x_iterations"] += 1
                        if base_step is None:
                            X_next = cpre(base | (nA & prime(X)))
                        else:
                            X_next = game.env_forall(base_step | game.sys_step(nA & prime(X)))
                        if X_next == X:
                            break
                        X = X_next
                    row.append(X)
                    Y_new = Y_new | X
                rows.append(row)
                if Y_new == Y:
                    confirmed = True
                    break
                Y = Y_new
                Ys.append(Y)
                if Y == Z:
                    break
            assert Y == Z or (Y & ~Z) == false, "Y_j(Z) is within Z"
            previous[j] = (rows, confirmed)
            if confirmed:
                rows = rows[:-1]  # the confirming row adds nothing to Y
            pass_rings.append(Rings(Ys, rows))
            if Y != Z:
                Z = Z & Y
                changed = True
                if stop_early and not initial_ok(game, Z, robotics_init):
                    stats["solve_seconds"] = time.perf_counter() - t0
                    stats["stopped_early"] = True
                    stats["lost_at_goal"] = j
                    return Solution(Z, False, False, None, stats)
        if not changed:
            break
    realizable = initial_ok(game, Z, robotics_init)
    stats["solve_seconds"] = time.perf_counter() - t0
    return Solution(Z, realizable, True, pass_rings if rings else None, stats, previous)


def _safe_within(game: Game, Z: Function, robotics_init: bool, stats: dict) -> Function | None:
    """νS. Z ∧ cpre(S'): the states from which the system can keep within Z forever, or None as soon
    as that set loses an initial state. The winning region W lies within it whenever W ⊆ Z, since
    W ⊆ cpre(W') (every νX iterate is a cpre of targets within Z'); so the νZ iteration may start
    there, and when an initial state is lost the game is. In the trials of a revision, where a weaker
    assumption lets the environment force a blocked robot out of its moves, this answers a good part
    of the failing ones for a few cpre steps instead of a goal pass."""
    stats.setdefault("safety_iterations", 0)
    while True:
        stats["safety_iterations"] += 1
        S = Z & game.cpre(game.prime(Z))
        if S == Z:
            return Z
        if not initial_ok(game, S, robotics_init):
            return None
        Z = S
