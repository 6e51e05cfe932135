"""Pass `separate`: the baseline of Fig. 1a and Sect. 7.2, with k dynamic obstacles modelled explicitly.

No local planner resolves conflicts, so no two agents may share a region (mutual exclusion, Fig. 1a),
and the k dynamic obstacles are modelled as environment variables: obstacle o's region `obstacle.o.region`
(an input enumeration over the map's regions), moving at most to an adjacent region per step and
starting outside every robot's start region. For every pair of agents a ≠ b (robots and obstacles,
not two obstacles) and region α: □¬(○π^a_α ∧ ○π^b_α), a system guarantee. An obstacle next to a robot
can always step into its region, so with one or more obstacles the baseline is unrealizable, as the
paper reports; its proposition count grows with k while `add-deadlock-memory`'s does not. Run on a
spec lowered without deadlock inputs (deadlock resolution off).

>>> from rmc.compiler.ir import Spec, Variable, Motion, RobotMotion, ENV, SYS
>>> regions = ("a", "b")
>>> spec = Spec("tiny", (Variable("r.region", ENV, regions), Variable("r.target", SYS, regions)),
...             motion=Motion(robots=(RobotMotion("r", "r.region", "r.target"),), regions=regions,
...                           adjacency=(("a", ("a", "b")), ("b", ("a", "b")))))
>>> out = Separate(obstacles=1).apply(spec)
>>> [v.name for v in out.inputs]
['r.region', 'obstacle.1.region']
>>> {k: v for k, v in out.formula_count().items() if v}
{'env_init': 1, 'env_safety': 1, 'sys_safety': 1}
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from itertools import combinations

from ..ir import ENV, And, Eq, Formula, Implies, Next, Not, Provenance, Spec, Variable, conj, disj


def obstacle_region(i: int) -> str:
    return f"obstacle.{i}.region"


@dataclass(frozen=True, slots=True)
class Separate:
    obstacles: int = 0
    name: str = "separate"

    def apply(self, spec: Spec) -> Spec:
        m = spec.motion
        assert not m.deadlock_inputs, "the separation baseline runs without deadlock inputs"

        def prov(note: str) -> Provenance:
            return Provenance(None, self.name, note)

        obstacles = [obstacle_region(i) for i in range(1, self.obstacles + 1)]
        new_vars = [Variable(o, ENV, m.regions) for o in obstacles]
        env_init, env_safety, sys_safety = [], [], []
        for o in obstacles:
            env_init.append(Formula(conj(Not(And((Eq(r.region, alpha), Eq(o, alpha))))
                                         for r in m.robots for alpha in m.regions),
                                    prov(f"{o} starts away from every robot")))
            env_safety.append(Formula(conj(Implies(Eq(o, alpha), disj(Next(Eq(o, beta)) for beta in m.adj(alpha)))
                                           for alpha in m.regions),
                                      prov(f"{o} moves to an adjacent region at most")))
        agents = [(r.name, r.region) for r in m.robots] + [(o, o) for o in obstacles]
        for (a, va), (b, vb) in combinations(agents, 2):
            if va in obstacles and vb in obstacles:
                continue
            sys_safety.append(Formula(conj(Not(And((Next(Eq(va, alpha)), Next(Eq(vb, alpha))))) for alpha in m.regions),
                                      prov(f"{a} and {b} are never in the same region (Fig. 1a)")))
        out = spec.with_variables(new_vars).with_added(env_init=env_init, env_safety=env_safety,
                                                       sys_safety=sys_safety)
        return replace(out, passes=out.passes + (self.name,))
