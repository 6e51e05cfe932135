"""GR(1) synthesis with BDDs (docs/synthesis.md): realizability, strategies and counterstrategies.

>>> from rmc.compiler.frontend.parser.slugsin import read_slugsin
>>> spec = read_slugsin("[INPUT]\\na\\n[OUTPUT]\\nb\\n[ENV_LIVENESS]\\na\\n[SYS_TRANS]\\n! ^ b' a'\\n[SYS_LIVENESS]\\nb\\n")
>>> r = synthesize(spec, strategy=True)
>>> r.realizable, len(r.strategy), r.strategy.initial
(True, 3, (0, 1))
>>> [(n.valuation, n.rank, n.successors) for n in r.strategy.nodes]
[((False, False), (0,), (0, 2)), ((True, False), (0,), (0, 2)), ((True, True), (0,), (0, 2))]

`synthesize` is the only entry point; the game semantics are slugs's (see `gr1`), the machines are
documented in `machine`. dd enters the project only through this package.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

from ..ir import Formula, Spec
from .machine import (COUNTERSTRATEGY, MAX_EDGES, MAX_STATES, STRATEGY, Machine, MachineTooLarge,
                      Node)

__all__ = ["synthesize", "conclude", "Synthesis", "SymbolicStrategy", "Machine", "MachineTooLarge", "Node",
           "STRATEGY", "COUNTERSTRATEGY"]


def __getattr__(name: str):
    if name == "SymbolicStrategy":
        from .strategy import SymbolicStrategy

        return SymbolicStrategy
    raise AttributeError(name)


@dataclass(frozen=True)
class Synthesis:
    """What `synthesize` found.

    `seconds` is the wall-clock time of solving plus the extraction asked for (not reading or
    encoding); `bdd_nodes_peak` is CUDD's peak number of live nodes; `stats` has the iteration
    counts (`z_iterations`, `y_iterations`, `x_iterations`), `reorderings`, `reordering_seconds` and
    phase times (`build_seconds`, `solve_seconds`, `extract_seconds`, `counter_seconds`), and the
    machine sizes (`strategy_states`, `counterstrategy_states`, and `recovery_edges` with recovery).
    """

    realizable: bool
    seconds: float
    bdd_nodes_peak: int
    strategy: Machine | None = None
    counterstrategy: Machine | None = None
    symbolic: object | None = None  # SymbolicStrategy
    stats: dict = field(default_factory=dict)


def synthesize(spec: Spec, *, robotics_init: bool = False, strategy: bool = False,
               counterstrategy: bool = False, max_states: int = MAX_STATES,
               max_edges: int = MAX_EDGES, recover: tuple[Formula, ...] = ()) -> Synthesis:
    """Solve the GR(1) game of `spec` (enumerations allowed) and extract what is asked.

    `robotics_init` is slugs's `--sysInitRoboticsSemantics`: every state allowed by both initial
    conditions must be winning (default: for every initial input, some initial output).
    With `strategy`, a realizable spec gets an explicit `Machine` of kind "strategy" and its
    `SymbolicStrategy`; with `counterstrategy`, an unrealizable one gets the environment's machine.
    An explicit machine beyond `max_states` states or `max_edges` transitions raises
    `MachineTooLarge` (nothing else is lost: solve again without extraction).
    `recover` names env safety formulas of `spec` whose violation the strategy should also answer
    where it can (recovery, see `SymbolicStrategy`); the machine then has `recovery` set.
    """
    from ..encoding import boolean_spec
    from .bdd import Game
    from .gr1 import solve

    boolean = boolean_spec(spec)
    t0 = time.perf_counter()
    game = Game.build(boolean)
    t1 = time.perf_counter()
    solution = solve(game, robotics_init=robotics_init, rings=strategy,
                     stop_early=not (strategy or counterstrategy))
    tolerated = None
    if recover and solution.realizable and strategy:
        from ..encoding import encode_expr

        skip = {encode_expr(f.expr, spec) if boolean is not spec else f.expr for f in recover}
        tolerated = game.bdd.true
        for f in boolean.env_safety:
            if f.expr not in skip:
                tolerated &= game.translate(f.expr)
    return conclude(game, solution, started=t0, robotics_init=robotics_init, strategy=strategy,
                    counterstrategy=counterstrategy, max_states=max_states, max_edges=max_edges,
                    tolerated=tolerated, stats={"build_seconds": t1 - t0})


def conclude(game, solution, *, started: float, robotics_init: bool = False, strategy: bool = False,
             counterstrategy: bool = False, max_states: int = MAX_STATES, max_edges: int = MAX_EDGES,
             tolerated=None, stats: dict | None = None) -> Synthesis:
    """The `Synthesis` of a solved game (`gr1.solve`; with its rings when a `strategy` is asked for),
    extracting what is asked as `synthesize` does, timed from `started` (`time.perf_counter()`).
    `tolerated` is the weaker environment relation the strategy also answers (recovery, see
    `SymbolicStrategy`); `stats` are kept beside the solve's."""
    stats = {**solution.stats, **(stats or {})}
    machine = counter = symbolic = None
    if solution.realizable and strategy:
        from .strategy import SymbolicStrategy, extract

        assert solution.rings is not None, "a strategy is read off the rings of the solve"
        t2 = time.perf_counter()
        symbolic = SymbolicStrategy(game, solution.Z, solution.rings, tolerated)
        machine = extract(symbolic, robotics_init=robotics_init, max_states=max_states,
                          max_edges=max_edges, stats=stats)
        stats["extract_seconds"] = time.perf_counter() - t2
        stats["strategy_states"] = len(machine)
    if not solution.realizable and counterstrategy:
        from .counter import extract_counterstrategy

        t2 = time.perf_counter()
        counter = extract_counterstrategy(game, solution, robotics_init=robotics_init,
                                          max_states=max_states, max_edges=max_edges)
        stats["counter_seconds"] = time.perf_counter() - t2
        stats["counterstrategy_states"] = len(counter)
    seconds = time.perf_counter() - started
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # dd 0.6 warns that the unit of `mem` changed
        bstats = game.bdd.statistics()
    stats["reorderings"] = int(bstats["n_reorderings"])
    stats["reordering_seconds"] = float(bstats["reordering_time"])
    stats["bdd_variables"] = int(bstats["n_vars"])
    return Synthesis(solution.realizable, seconds, int(bstats["peak_live_nodes"]), machine, counter,
                     symbolic, stats)
