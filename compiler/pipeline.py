"""The compile pipeline in one place: mission file → spec → revision → strategy → package.

    from rmc.compiler.pipeline import Options, compile
    result = compile("examples/garbage_collection/garbage_collection.rml", "build")
    print(result.package, result.timings)

Stages, each timed in `timings` and announced through one `progress(stage, message)` callback:
`front` (read, parse, lower, run the passes: `driver.compile_spec`), `encode` (the binary encoding of
the enumerations the BDD game of Algorithm 1 is built on, `encoding.boolean_spec`; skipped when the
revision comes from the cache), `revise` (Algorithm 1,
`revise.revise`, ending with one more solve of the revised spec that extracts the strategy when one is
wanted; replayed from the stage cache when an entry matches, `compiler.cache`), `check` (the
independent checkers on every extracted machine) and `package` (`codegen.write_package`). `rmc check`,
`rmc explain` and `rmc compile` run this pipeline to different stages. Errors that are the user's are
`DiagnosticError`s; a strategy a checker rejects is an internal error (AssertionError).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from .cache import Cache, Record, revision_key
from .diagnostics import Diagnostic, DiagnosticError
from .frontend.driver import Compiled, compile_spec
from .frontend.lower import LowerOptions
from .ir import Spec
from .passes import BASELINES, default_pipeline
from .revision.revise import DEFAULT_MAX_ITERATIONS, Revision, StaleRevision, replay, revise
from .synth.machine import MAX_STATES

Progress = Callable[[str, str], None]      # (stage, message)


@dataclass(frozen=True)
class Options:
    """What `rmc compile`'s flags choose (the same names without dashes)."""

    deadlock_resolution: bool = True     # declare deadlock inputs (Sect. 4.1); False: Fig. 1b
    baseline: str | None = None          # "separation": the baseline of Fig. 1a instead
    baseline_obstacles: int = 0          # dynamic obstacles the separation baseline models
    dead_end_wait: bool = False          # the dead-end variant of Eq. (2) (docs/deadlock.md)
    detour: bool = False                 # memory carried into the region backed off into
    robotics_init: bool = False          # slugs's --sysInitRoboticsSemantics
    max_iterations: int = DEFAULT_MAX_ITERATIONS
    weaken: bool = True                  # search for weaker assumptions after pruning
    max_states: int = MAX_STATES         # largest strategy extracted (transitions up to 10×)
    check: bool = True                   # run the independent checkers on extracted machines
    allow: tuple[str, ...] = ()          # folders `use map` and `mesh` may lead into

    def __post_init__(self) -> None:
        if self.baseline is not None and self.baseline not in BASELINES:
            raise ValueError(f"baseline must be one of {', '.join(BASELINES)}, not {self.baseline!r}")
        if self.baseline_obstacles < 0:
            raise ValueError(f"baseline_obstacles counts obstacles, not {self.baseline_obstacles}")
        if self.baseline_obstacles and self.baseline is None:
            raise ValueError("baseline_obstacles is a count of the separation baseline's obstacles: "
                             "set baseline='separation'")
        for name in ("dead_end_wait", "detour"):
            if getattr(self, name) and not self.resolves_deadlocks:
                raise ValueError(f"{name} changes how blocked robots react, which needs deadlock resolution")
        if self.max_iterations < 1 or self.max_states < 1:
            raise ValueError("max_iterations and max_states are at least 1")

    @property
    def resolves_deadlocks(self) -> bool:
        return self.deadlock_resolution and self.baseline is None

    def revision_options(self) -> dict:
        """The options the revision's outcome depends on (part of its cache key)."""
        return {"robotics_init": self.robotics_init, "max_iterations": self.max_iterations, "weaken": self.weaken}

    def package_options(self) -> dict:
        """The options a package records."""
        return {"deadlock_resolution": self.resolves_deadlocks, "baseline": self.baseline,
                "robotics_init": self.robotics_init, "dead_end_wait": self.dead_end_wait, "detour": self.detour}


def too_large(big) -> Diagnostic:
    """E0803 for an explicit machine beyond its limit (`synth.MachineTooLarge`)."""
    return Diagnostic.error(
        "E0803", f"{big}, so it is not written",
        help="run without --strategy to decide realizability only; raise the limit with "
             f"--max-states N (transitions up to 10 N; now {big.max_states:,})")


def check_machines(synthesis, spec, recover=(), *, enabled: bool = True) -> dict:
    """The sizes of a synthesis's explicit machines and the checkers' verdict on each (unless not
    `enabled`): the plain checker on `spec` (which tolerates on a strategy's recovery edges the breaking
    of `recover` only), and the BDD checker on the encoded spec as well where the plain one left a part
    out for size. A machine a checker rejects is an internal error."""
    out: dict = {}
    for name, machine in (("strategy", synthesis.strategy), ("counterstrategy", synthesis.counterstrategy)):
        if machine is None:
            continue
        out[f"{name}_states"] = len(machine)
        if not enabled:
            continue
        from .synth.plaincheck import check_plain

        plain = check_plain(machine, spec, tuple(recover) if machine is synthesis.strategy else ())
        problems, seconds = list(plain.problems), plain.seconds
        if plain.skipped:
            from .synth.check import check

            out.setdefault("check_skipped", []).extend(plain.skipped)
            report = check(machine)
            problems += [f"(BDD checker) {p}" for p in report.problems]
            seconds += report.seconds
        out[f"{name}_checked"] = not problems
        out["check_seconds"] = round(out.get("check_seconds", 0.0) + seconds, 6)
        if problems:
            raise AssertionError(f"the extracted {name} fails the independent checker: " + "; ".join(problems[:5]))
    return out


@dataclass(frozen=True)
class Result:
    """What `compile` made: every stage's artifact, the time each took, and which came from the cache."""

    compiled: Compiled                   # the mission and its spec after the passes
    encoded: Spec | None                 # its binary encoding (None when the revision came from the cache)
    revision: Revision                   # `revision.synthesis.strategy` is the checked strategy
    checks: dict                         # the checkers' fields (`check_machines`)
    package: Path | None                 # the package project; None when unrealizable
    timings: dict[str, float]
    reused: tuple[str, ...] = ()         # stages read from the cache

    @property
    def realizable(self) -> bool:
        return self.revision.realizable

    @property
    def strategy(self):
        return self.revision.synthesis.strategy

    @property
    def problem(self) -> Diagnostic | None:
        """Why no revision makes the mission realizable (None when it is)."""
        return self.revision.problem


@dataclass
class Pipeline:
    """The stages of one mission, each run at most once and kept (`front`, `revision`, `checks`,
    `package`). With a `cache`, the revision is looked up there first and kept there after."""

    mission: str | Path
    options: Options = Options()
    progress: Progress | None = None
    cache: Cache | None = None
    timings: dict[str, float] = field(default_factory=dict)
    reused: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.mission = Path(self.mission)
        self._front: Compiled | None = None
        self._revision: Revision | None = None
        self._encoded: Spec | None = None
        self._checks: tuple[Revision, dict] | None = None   # the last revision checked, its fields

    def say(self, stage: str, message: str) -> None:
        if self.progress is not None:
            self.progress(stage, message)

    def _timed(self, stage: str, started: float) -> None:
        self.timings[stage] = self.timings.get(stage, 0.0) + time.perf_counter() - started

    @property
    def front(self) -> Compiled:
        """The mission read, lowered and run through the passes."""
        if self._front is None:
            from .frontend.sources import Folders

            t0 = time.perf_counter()
            o = self.options
            self.say("front", f"reading {self.mission}")
            self._front = compile_spec(self.mission, LowerOptions(deadlock_resolution=o.resolves_deadlocks),
                                       passes=default_pipeline(o.baseline, o.baseline_obstacles,
                                                               dead_end_wait=o.dead_end_wait, detour=o.detour),
                                       allow=Folders.of(o.allow))
            self._timed("front", t0)
        return self._front

    @property
    def encoded(self) -> Spec:
        """The spec after the passes in binary encoding (`encoding.boolean_spec`): the game Algorithm 1
        solves is built on it."""
        if self._encoded is None:
            from .encoding import boolean_spec

            spec = self.front.spec
            t0 = time.perf_counter()
            self._encoded = boolean_spec(spec)
            self.say("encode", f"{len(spec.variables)} variables as {len(self._encoded.variables)} Boolean ones")
            self._timed("encode", t0)
        return self._encoded

    def revision(self, *, strategy: bool = False) -> Revision:
        """Algorithm 1 on the mission (one solve when it is realizable as it is); with `strategy`, its
        last solve extracts the strategy with recovery from the mined assumptions."""
        held = self._revision
        if held is not None and (not strategy or held.synthesis.strategy is not None or held.problem is not None):
            return held
        from .revision.explain import sentence
        from .synth import MachineTooLarge

        spec = self.front.spec
        o = self.options
        solve = {"robotics_init": o.robotics_init, "strategy": strategy, "max_states": o.max_states,
                 "max_edges": 10 * o.max_states, "describe": sentence, "progress": lambda m: self.say("revise", m)}
        t0 = time.perf_counter()
        try:
            revision = None
            if held is not None:          # the same revision again, now extracting the strategy
                revision = self._replay(Record.of(held), solve)
            elif self.cache is not None:
                key = revision_key(spec, o.revision_options())
                record = self.cache.load(key, spec)
                if record is not None:
                    try:
                        revision = self._replay(record, solve)
                    except StaleRevision as stale:
                        self.cache.warn(f"ignored the cache entry `{self.cache.path(key)}`: {stale}")
                        self.cache.discard(key)
                    else:
                        self.reused.append("revise")
                        self.say("revise", f"reused the revision kept in the cache `{self.cache.path(key)}`")
                if revision is None:
                    revision = self._revise(solve)
                    if revision.problem is None and self.cache.store(key, Record.of(revision)) is not None:
                        self.say("revise", f"kept the revision in the cache `{self.cache.path(key)}`")
            else:
                revision = self._revise(solve)
        except MachineTooLarge as big:
            raise DiagnosticError(too_large(big)) from None
        self._timed("revise", t0)
        self._revision = revision
        return revision

    def _revise(self, solve: dict) -> Revision:
        o = self.options
        return revise(self.front.spec, max_iterations=o.max_iterations, weaken=o.weaken, boolean=self.encoded,
                      **solve)

    def _replay(self, record: Record, solve: dict) -> Revision:
        return replay(self.front.spec, record.assumptions, realizable_before=record.realizable_before,
                      iterations=record.iterations, rejected=record.rejected, pruned=record.pruned,
                      forbidden_measure=record.forbidden, **solve)

    def checks(self, revision: Revision) -> dict:
        """The checkers' fields on the revision's extracted machines (`check_machines`), computed once
        for the last revision asked about (held with it, so a revision freed since is never confused
        with a new one)."""
        if self._checks is None or self._checks[0] is not revision:
            t0 = time.perf_counter()
            self._checks = (revision, check_machines(revision.synthesis, revision.spec, revision.mined,
                                                     enabled=self.options.check))
            self._timed("check", t0)
        return self._checks[1]

    def package(self, out: str | Path) -> tuple[Path | None, dict]:
        """The package written under `out` (None when no revision makes the mission realizable) and its
        figures: `package` (import name), `strategy_transitions`, `recovery_edges`."""
        from .backend.codegen import PackageWriteError, automaton_of, package_name, write_package
        from .revision.explain import sentence

        revision = self.revision(strategy=True)
        if revision.problem is not None:
            return None, {}
        self.checks(revision)
        t0 = time.perf_counter()
        self.say("package", "writing the package")
        result = revision.synthesis
        automaton = automaton_of(result.strategy, revision.spec)
        recovery_edges = int(result.stats.get("recovery_edges", 0))
        compiled = self.front
        try:
            root = write_package(out, compiled.mission, revision.spec, automaton,
                                 options=self.options.package_options(),
                                 revisions=[sentence(a) for a in revision.assumptions],
                                 stats={"recovery_edges": recovery_edges})
        except PackageWriteError as exc:
            raise DiagnosticError(Diagnostic.error("E0508", str(exc))) from None
        self._timed("package", t0)
        return root, {"package": package_name(compiled.mission.name), "strategy_transitions": automaton.edges,
                      "recovery_edges": recovery_edges}

    def result(self, package: Path | None = None) -> Result:
        revision = self.revision()
        return Result(self.front, self._encoded, revision, self.checks(revision), package, dict(self.timings),
                      tuple(self.reused))


def compile(mission: str | Path, out: str | Path = "build", options: Options = Options(), *,
            progress: Progress | None = None, cache: Cache | None = None) -> Result:
    """Compile a mission file into a controller package under `out` (what `rmc compile` does). The
    result's `package` is None when no revision makes the mission realizable (`result.problem` says
    why). `cache`: a `compiler.cache.Cache` to look the revision up in and keep it in (none by default)."""
    pipeline = Pipeline(mission, options, progress, cache)
    root, _ = pipeline.package(out)
    return pipeline.result(root)
