"""Pass `add-deadlock-memory`: deadlock memories and their rules, Eqs. (2)–(5) of Sect. 4.1
(docs/deadlock.md).

Inputs (declared by the lowering): x^i = `R.blocked` (singleton deadlock, with `dynamic obstacles`) and
x^ij = `Ri.Rj.blocked` (pairwise deadlock). Outputs added here: d = max_α |Adj(α)| memories per robot,
`R.memory.k`, one per local slot (`Motion.slots`: slot 0 is the robot's own region α, slot k its k-th
neighbour), so the count does not grow with the map. With θ^i = ¬x^i ∧ ○x^i, θ^ij = ¬x^ij ∧ ○x^ij,
stay^i_α = π^i_α ∧ ○π^i_α and ψ^i_αβ = stay^i_α ∧ π^i_act,β:

- (2)  □(○π^i_α ∧ ○y^i_k ⇒ ¬○π^i_act,α ∧ ¬○π^i_act,β)       β the target of slot k in α: while the
       memory is set the robot may head neither for β nor stay (it reacts in the step that sets it);
       slots beyond |Adj(α)| are off in α: □(○π^i_α ⇒ ¬○y^i_k);
       in a dead end (α's only neighbour is β) that leaves the robot no move at all, so the environment
       must never block it there. With `dead_end_wait` the rule for that slot is instead
       □(○π^i_α ∧ ○y^i_k ⇒ (∨_x ○x ⇔ ○π^i_act,α)) over the robot's deadlock inputs x: it backs off
       into α while it is blocked and heads out again once no input is up;
- (3)  □(θ^i ∧ ψ^i_αβ ⇒ ○y^i_k)   set on a rising edge;   □(y^i_k ⇒ (stay^i ⇔ ○y^i_k))   held while
       the robot stays in α, cleared when it leaves;
- detour (an option, not the paper's): a robot that remembers being blocked in α toward β ≠ α and
       moves into a third region γ with an exit other than α carries the memory there, as slot j of γ
       (the one that points back at α), and marks it carried with one more output b^i (`R.memory.back`):
       □(π^i_α ∧ ¬b^i ∧ y^i_k ∧ ○π^i_γ ⇒ ○y^i_j ∧ ○b^i). By (2) it then leaves γ at once and not back
       into α: it goes around instead of retrying the door where it was blocked as soon as it has
       backed off (with the paper's rule the memory is gone in γ, and a strategy that goes the
       shortest way sends it straight back). A carried memory is not carried again (b^i), so the
       detour ends one region on; b^i holds while the robot stays and is set only by a carry. The
       hold of (3) and the rule (5) let the carried memory through;
- (4)  □(θ^ij ⇒ ∨_{t∈{i,j}} ∧_{α,β} (ψ^t_αβ ⇒ ○y^t_k))     at least one of the two robots remembers;
- (5)  □(¬y^i_k ∧ ¬θ^i ∧ ∧_j ¬θ^ij ⇒ ¬○y^i_k)               memories are set on rising edges only;
- sys init: every memory false (the lowering makes every x false initially).

Environment side: pairwise deadlock only when the two robots are in the same or adjacent regions,
□(○x^ij ⇒ ∨_α ○π^i_α ∧ ∨_{β∈Adj(α)} ○π^j_β); at most one deadlock input true at a time (as the
authors' encoding); and deadlocks are not permanent, □◇¬x for every x.

A mission without deadlock inputs (deadlock resolution off) passes through unchanged.

>>> from rmc.compiler.ir import Spec, Variable, Motion, RobotMotion, ENV, SYS
>>> regions = ("a", "b")
>>> spec = Spec("tiny", (Variable("r.region", ENV, regions), Variable("r.blocked", ENV),
...                      Variable("r.target", SYS, regions)),
...             motion=Motion(robots=(RobotMotion("r", "r.region", "r.target", "r.blocked"),),
...                           regions=regions, adjacency=(("a", ("a", "b")), ("b", ("a", "b")))))
>>> out = AddDeadlockMemory().apply(spec)
>>> out.motion.robots[0].memory, [v.name for v in out.variables if v not in spec.variables]
(('r.memory.0', 'r.memory.1'), ['r.memory.0', 'r.memory.1'])
>>> {k: v for k, v in out.formula_count().items() if v}
{'env_liveness': 1, 'sys_init': 2, 'sys_safety': 12}
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from itertools import combinations

from ..ir import (SYS, And, Eq, Expr, Formula, Iff, Implies, Motion, Next, Not, Provenance,
                  RobotMotion, Spec, Var, Variable, conj, disj)

NAME = "add-deadlock-memory"


def memory_names(robot: str, d: int) -> tuple[str, ...]:
    return tuple(f"{robot}.memory.{k}" for k in range(d))


def rising(x: str) -> Expr:
    """θ = ¬x ∧ ○x: the rising edge of a deadlock input."""
    return And((Not(Var(x)), Next(Var(x))))


def stay(m: Motion, robot: RobotMotion, alpha: str | None = None) -> Expr:
    """The robot is in α now and next (any α when None)."""
    regions = m.regions if alpha is None else (alpha,)
    return disj(And((Eq(robot.region, a), Next(Eq(robot.region, a)))) for a in regions)


def blocked_transitions(m: Motion, robot: RobotMotion) -> list[tuple[str, str, int]]:
    """Every (α, β, k): the robot in α heading for β, which is slot k of α."""
    return [(alpha, beta, k) for alpha in m.regions for k, beta in enumerate(m.slots(alpha))]


def remembers(m: Motion, robot: RobotMotion) -> Expr:
    """∧_{α,β} (ψ_αβ ⇒ ○y_k): whatever transition the robot is stuck on, it sets that slot."""
    return conj(Implies(And((Eq(robot.region, alpha), Next(Eq(robot.region, alpha)), Eq(robot.target, beta))),
                        Next(Var(robot.memory[k])))
                for alpha, beta, k in blocked_transitions(m, robot))


def detours(m: Motion, robot: RobotMotion) -> list[tuple[str, int, str, int]]:
    """Every (α, k, γ, j) of the detour: the robot remembers in α being blocked toward β (slot k,
    β ≠ α) and moves into γ, a third region with an exit other than α; α is slot j of γ."""
    out = []
    for alpha in m.regions:
        slots = m.slots(alpha)
        for k, beta in enumerate(slots):
            if k == 0:
                continue
            for gamma in slots[1:]:
                there = m.slots(gamma)
                if gamma != beta and len(there) > 2:
                    out.append((alpha, k, gamma, there.index(alpha)))
    return out


def back_name(robot: str) -> str:
    """b^i of the detour: the robot's memory was carried into the region it is in."""
    return f"{robot}.memory.back"


def carries(m: Motion, robot: RobotMotion) -> dict[int, Expr]:
    """Per memory slot j: when the robot's move carries a memory into it (π_α ∧ ¬b ∧ y_k ∧ ○π_γ)."""
    moves: dict[int, list[Expr]] = {}
    for alpha, k, gamma, j in detours(m, robot):
        moves.setdefault(j, []).append(And((Eq(robot.region, alpha), Not(Var(back_name(robot.name))),
                                            Var(robot.memory[k]), Next(Eq(robot.region, gamma)))))
    return {j: disj(es) for j, es in sorted(moves.items())}


@dataclass(frozen=True, slots=True)
class AddDeadlockMemory:
    """`dead_end_wait`: the variant of Eq. (2) in regions with a single exit; `detour`: the memory
    carried into the region a robot backs off into (see the module text)."""

    dead_end_wait: bool = False
    detour: bool = False
    name: str = NAME

    def apply(self, spec: Spec) -> Spec:
        m = spec.motion
        if not m.deadlock_inputs:
            return replace(spec, passes=spec.passes + (self.name,))
        d = m.slot_count
        robots = tuple(replace(r, memory=memory_names(r.name, d)) for r in m.robots)
        m = replace(m, robots=robots)
        new_vars = [Variable(y, SYS) for r in robots for y in r.memory]
        new_vars += [Variable(back_name(r.name), SYS) for r in robots] if self.detour else []

        def prov(note: str) -> Provenance:
            return Provenance(None, self.name, note)

        inputs = {r.name: m.inputs_of(r.name) for r in robots}
        carries_of = {r.name: carries(m, r) if self.detour else {} for r in robots}
        env_safety: list[Formula] = []
        env_liveness: list[Formula] = []
        sys_safety: list[Formula] = []
        sys_init = [Formula(Not(Var(v.name)), prov("no deadlock remembered initially (Sect. 4.1)")) for v in new_vars]

        for r in robots:
            for alpha in m.regions:
                slots = m.slots(alpha)
                for k in range(d):
                    y = r.memory[k]
                    here = Next(Eq(r.region, alpha))
                    if k >= len(slots):
                        sys_safety.append(Formula(Implies(here, Not(Next(Var(y)))),
                                                  prov(f"{y} is not used in {alpha}")))
                        continue
                    beta = slots[k]
                    if self.dead_end_wait and beta != alpha and len(slots) == 2:
                        # the variant: α's only exit is β; the robot backs off into α while it is
                        # blocked (pressing on toward β would keep it stuck in the doorway) and heads
                        # out again once none of its deadlock inputs is up
                        sys_safety.append(Formula(
                            Implies(And((here, Next(Var(y)))),
                                    Iff(disj(Next(Var(x)) for x in inputs[r.name]), Next(Eq(r.target, alpha)))),
                            prov(f"{r.name} blocked in {alpha}, a dead end, waits there while it is blocked "
                                 "(Eq. 2, dead-end variant)")))
                        continue
                    banned = (alpha,) if beta == alpha else (alpha, beta)
                    sys_safety.append(Formula(
                        Implies(And((here, Next(Var(y)))), conj(Not(Next(Eq(r.target, b))) for b in banned)),
                        prov(f"{r.name} blocked in {alpha} " + (f"while staying leaves {alpha}" if beta == alpha
                             else f"toward {beta} heads elsewhere") + " (Eq. 2)")))
            if r.blocked is not None:
                for alpha, beta, k in blocked_transitions(m, r):
                    sys_safety.append(Formula(
                        Implies(And((rising(r.blocked), Eq(r.region, alpha), Next(Eq(r.region, alpha)),
                                     Eq(r.target, beta))), Next(Var(r.memory[k]))),
                        prov(f"{r.name} remembers being blocked in {alpha} toward {beta} (Eq. 3)")))
            carried = carries_of[r.name]
            for j, y in enumerate(r.memory):
                if j in carried:
                    sys_safety.append(Formula(Implies(Var(y), conj((Implies(stay(m, r), Next(Var(y))),
                                                                   Implies(Not(disj((stay(m, r), carried[j]))),
                                                                           Not(Next(Var(y))))))),
                                              prov(f"{y} holds while {r.name} stays, clears when it leaves "
                                                   "unless carried (Eq. 3, detour)")))
                else:
                    sys_safety.append(Formula(Implies(Var(y), Iff(stay(m, r), Next(Var(y)))),
                                              prov(f"{y} holds while {r.name} stays, clears when it leaves (Eq. 3)")))
            if self.detour:
                b = back_name(r.name)
                for alpha, k, gamma, j in detours(m, r):
                    sys_safety.append(Formula(
                        Implies(And((Eq(r.region, alpha), Not(Var(b)), Var(r.memory[k]), Next(Eq(r.region, gamma)))),
                                And((Next(Var(r.memory[j])), Next(Var(b))))),
                        prov(f"{r.name} backing off from {alpha} into {gamma} takes another exit of {gamma} "
                             "(detour)")))
                sys_safety.append(Formula(Implies(Var(b), Iff(stay(m, r), Next(Var(b)))),
                                          prov(f"{b} holds while {r.name} stays, clears when it leaves (detour)")))
                sys_safety.append(Formula(Implies(And((Not(Var(b)), Not(disj(carried.values())))), Not(Next(Var(b)))),
                                          prov(f"{b} is set only when {r.name} backs off (detour)")))

        for p in m.pairs:
            a, b = m.robot(p.first), m.robot(p.second)
            sys_safety.append(Formula(
                Implies(rising(p.blocked), disj((remembers(m, a), remembers(m, b)))),
                prov(f"one of {a.name}, {b.name} remembers their pairwise deadlock (Eq. 4)")))

        for r in robots:
            edges = [rising(x) for x in inputs[r.name]]
            carried = carries_of[r.name]
            for j, y in enumerate(r.memory):
                unless = [Not(carried[j])] if j in carried else []
                sys_safety.append(Formula(
                    Implies(conj([Not(Var(y))] + [Not(e) for e in edges] + unless), Not(Next(Var(y)))),
                    prov(f"{y} is set only when {r.name} becomes blocked" + (" or backs off" if unless else "")
                         + " (Eq. 5)")))

        for p in m.pairs:
            a, b = m.robot(p.first), m.robot(p.second)
            near = disj(And((Next(Eq(a.region, alpha)), disj(Next(Eq(b.region, beta)) for beta in m.adj(alpha))))
                        for alpha in m.regions)
            env_safety.append(Formula(Implies(Next(Var(p.blocked)), near),
                                      prov(f"{a.name} and {b.name} block each other only in the same or "
                                           "adjacent regions (Sect. 4.1)")))
        for x1, x2 in combinations(m.deadlock_inputs, 2):
            env_safety.append(Formula(Not(And((Next(Var(x1)), Next(Var(x2))))),
                                      prov(f"{x1} and {x2} are not both true (one deadlock at a time)")))
        for x in m.deadlock_inputs:
            env_liveness.append(Formula(Not(Var(x)), prov(f"{x} is not permanent (Sect. 4.1)")))

        out = spec.with_variables(new_vars).with_added(
            env_safety=env_safety, env_liveness=env_liveness, sys_init=sys_init, sys_safety=sys_safety)
        out = replace(out, motion=m, passes=out.passes + (self.name,))
        return out
