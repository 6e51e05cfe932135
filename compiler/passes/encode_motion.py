"""Pass `encode-motion`: the LTL encoding of motion of Definition 2 (paper Sect. 2.2; docs/language.md).

For each robot i with completion enumeration π^i (env, "robot i is in α") and activation enumeration
π^i_act (sys, "robot i is heading for α"), and Adj(α) ∋ α:

- sys safety  ψ^i_s: □(○π^i_α ⇒ ∨_{β∈Adj(α)} ○π^i_act,β)                 one formula per region α
- env safety  ψ^i_e: □(π^i_α ∧ π^i_act,β ⇒ ○π^i_α ∨ ○π^i_β)             one per α and β ∈ Adj(α)
- env liveness ψ^i_g: □◇ ∨_α π^i_act,α ∧ (○π^i_α ∨ ¬○π^i_act,α)         one per robot

Actions are the two-valued case (done / not done) of the same encoding:
env safety □(a ∧ d ⇒ ○d), □(¬a ∧ ¬d ⇒ ¬○d) and env liveness
□◇((a ∧ ○(d ∨ ¬a)) ∨ (¬a ∧ ○(¬d ∨ a))).

>>> from rmc.compiler.ir import Spec, Variable, Motion, RobotMotion, ENV, SYS
>>> regions = ("a", "b")
>>> spec = Spec("tiny", (Variable("r.region", ENV, regions), Variable("r.target", SYS, regions)),
...             motion=Motion(robots=(RobotMotion("r", "r.region", "r.target"),), regions=regions,
...                           adjacency=(("a", ("a", "b")), ("b", ("a", "b")))))
>>> out = EncodeMotion().apply(spec)
>>> {k: v for k, v in out.formula_count().items() if v}
{'env_safety': 4, 'env_liveness': 1, 'sys_safety': 2}
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from ..ir import (And, Eq, Formula, Implies, Next, Not, Or, Provenance, Spec, Var, conj, disj)


@dataclass(frozen=True, slots=True)
class EncodeMotion:
    name: str = "encode-motion"

    def apply(self, spec: Spec) -> Spec:
        m = spec.motion
        env_safety: list[Formula] = []
        sys_safety: list[Formula] = []
        env_liveness: list[Formula] = []

        def prov(note: str) -> Provenance:
            return Provenance(None, self.name, note)

        for robot in m.robots:
            at, to = robot.region, robot.target
            for alpha in m.regions:
                adj = m.adj(alpha)
                sys_safety.append(Formula(
                    Implies(Next(Eq(at, alpha)), disj(Next(Eq(to, beta)) for beta in adj)),
                    prov(f"{robot.name} in {alpha} may only head for {', '.join(adj)} (ψs, Def. 2)")))
                for beta in adj:
                    stays = Next(Eq(at, alpha))
                    outcome = stays if beta == alpha else Or((stays, Next(Eq(at, beta))))
                    env_safety.append(Formula(
                        Implies(And((Eq(at, alpha), Eq(to, beta))), outcome),
                        prov(f"{robot.name} heading from {alpha} to {beta} ends in one of them (ψe, Def. 2)")))
            env_liveness.append(Formula(
                disj(And((Eq(to, alpha), Or((Next(Eq(at, alpha)), Not(Next(Eq(to, alpha)))))))
                     for alpha in m.regions),
                prov(f"every motion of {robot.name} completes unless withdrawn (ψg, Def. 2)")))

        for action in m.actions:
            a, d = Var(action.activation), Var(action.completion)
            env_safety.append(Formula(Implies(conj((a, d)), Next(d)),
                                      prov(f"{action.name} stays done while activated (Def. 2)")))
            env_safety.append(Formula(Implies(conj((Not(a), Not(d))), Not(Next(d))),
                                      prov(f"{action.name} is not done unless activated (Def. 2)")))
            env_liveness.append(Formula(
                Or((And((a, Next(Or((d, Not(a)))))), And((Not(a), Next(Or((Not(d), a))))))),
                prov(f"{action.name} completes unless withdrawn (ψg, Def. 2)")))

        out = spec.with_added(env_safety=env_safety, sys_safety=sys_safety, env_liveness=env_liveness)
        return replace(out, passes=out.passes + (self.name,))
