"""Revision of deadlock assumptions (Algorithm 1): the corridor, the examples, the authors' ring5
encoding, the CLI (`rmc check`, `rmc explain`, the figure), and the diagnostics when revision cannot help.
Every revised spec's strategy is extracted and passed through the independent checker."""

from __future__ import annotations

import json
from dataclasses import replace
from functools import lru_cache

import pytest

from rmc.compiler.cli import main
from rmc.compiler.revision.consistency import implies, keeps_environment_moving
from rmc.compiler.frontend.driver import compile_spec
from rmc.compiler.revision.explain import GREEN, RED, YELLOW, place, sentence, transition_colours
from rmc.compiler.ir import And, Eq, Formula, Implies, Next, Not, Var, conj, disj
from rmc.compiler.passes.add_deadlock_memory import stay
from rmc.compiler.revision.revise import AGAIN, NEVER, revise, without_deadlock
from rmc.compiler.synth import synthesize
from rmc.compiler.synth.check import check
from conftest import EXAMPLES, REPO

CORRIDOR = REPO / "tests" / "data" / "corridor"


@pytest.fixture(autouse=True)
def at_repository_root(monkeypatch):
    monkeypatch.chdir(REPO)


@lru_cache(maxsize=None)
def revised(path: str):
    compiled = compile_spec(path)
    return compiled, revise(compiled.spec)


def strategy_is_checked(spec) -> int:
    result = synthesize(spec, strategy=True)
    assert result.realizable
    report = check(result.strategy)
    assert report.ok, report.problems[:3]
    return len(result.strategy)


# ------------------------------------------------------------------------------------ the corridor

def test_corridor_needs_revision_and_names_the_corridor():
    compiled, r = revised(str(CORRIDOR / "corridor.rml"))
    assert not r.realizable_before and r.realizable and r.problem is None
    texts = [sentence(a) for a in r.assumptions]
    assert texts and all("the corridor" in t for t in texts), texts
    assert {(a.robots[0].region, a.robots[0].target) for a in r.assumptions} >= {
        ("corridor", "room_b"), ("corridor", "room_a")}
    assert strategy_is_checked(r.spec) > 0


def test_progress_tells_of_every_pruning_trial_and_every_assumption_weakened():
    import re

    heard: list[str] = []
    r = revise(compile_spec(EXAMPLES / "ring5" / "ring5.rml").spec, progress=heard.append)
    trials = [int(m.group(1)) for m in map(re.compile(r"pruning: trial (\d+), without \d+ of \d+").match, heard) if m]
    assert trials == list(range(1, len(trials) + 1)) and trials
    weakening = [line for line in heard if line.startswith("weakening: assumption ")]
    assert 0 < len(weakening) <= len(r.assumptions)      # the `never` ones before weakening, each once
    assert weakening[-1].startswith(f"weakening: assumption {len(weakening)} of {len(weakening)} ")
    assert heard.index(next(line for line in heard if line.startswith("pruning"))) < heard.index(weakening[0])


def test_corridor_assumptions_are_all_needed():
    compiled, r = revised(str(CORRIDOR / "corridor.rml"))
    for a in r.assumptions:
        rest = [b.formula(compiled.spec) for b in r.assumptions if b != a]
        assert not synthesize(compiled.spec.with_added(env_safety=rest)).realizable, sentence(a)


def test_dead_end_wait_frees_the_rooms_of_the_corridor(capsys):
    """The rooms are dead ends: under Eq. (2) a robot blocked there has no move, so leaving them must
    be assumed free of deadlock; with the dead-end variant it waits, so a first deadlock on leaving a
    room is allowed (only a second one in the same visit is assumed away), the corridor's two
    transitions stay assumed, and the strategy still checks."""
    from rmc.compiler.passes import default_pipeline

    compiled = compile_spec(CORRIDOR / "corridor.rml", passes=default_pipeline(dead_end_wait=True))
    r = revise(compiled.spec)
    assert r.realizable and r.problem is None
    never = {(a.robots[0].region, a.robots[0].target) for a in r.assumptions if not a.robots[0].remembers}
    again = {(a.robots[0].region, a.robots[0].target) for a in r.assumptions if a.robots[0].remembers}
    assert never == {("corridor", "room_b"), ("corridor", "room_a")}
    assert again <= {("room_a", "corridor"), ("room_b", "corridor")}
    assert strategy_is_checked(r.spec) > 0
    _plain, paper = revised(str(CORRIDOR / "corridor.rml"))
    assert {("room_a", "corridor"), ("room_b", "corridor")} <= {
        (a.robots[0].region, a.robots[0].target) for a in paper.assumptions}
    code, out, _err = run(capsys, "check", CORRIDOR / "corridor.rml", "--dead-end-wait", "--json")
    assert code == 0 and json.loads(out)["revisions"] == len(r.assumptions)


@pytest.mark.parametrize("flag", ["--dead-end-wait", "--detour"])
def test_the_encoding_variants_need_deadlock_resolution(capsys, flag):
    code, _out, err = run(capsys, "check", CORRIDOR / "corridor.rml", flag, "--no-deadlock-resolution")
    assert code == 1 and flag in err and "Traceback" not in err


def test_corridor_without_dynamic_obstacles_needs_nothing():
    compiled, r = revised(str(CORRIDOR / "corridor_no_obstacles.rml"))
    assert compiled.spec.motion.deadlock_inputs == ()
    assert r.realizable_before and r.realizable and r.assumptions == () and r.iterations == 0
    assert all(not robot.memory for robot in compiled.spec.motion.robots)


@lru_cache(maxsize=None)
def ring5_both_ways():
    compiled = compile_spec(EXAMPLES / "ring5" / "ring5.rml")
    return compiled.spec, revise(compiled.spec, weaken=False), revise(compiled.spec)


def test_weakening_replaces_assumptions_by_weaker_ones_that_are_all_needed():
    """ring5: each assumption after the search is implied by the one it replaced (z3), some are
    strictly weaker (conditioned on the other robot's region), the spec stays realizable with a checked
    strategy, every assumption is still needed, and the measure of what they forbid went down."""
    spec, strong, weak = ring5_both_ways()
    assert strong.realizable and weak.realizable and len(weak.assumptions) == len(strong.assumptions)
    changed = 0
    for a, w in zip(strong.assumptions, weak.assumptions):
        assert implies(spec, a.expr(spec), w.expr(spec)), (sentence(a), sentence(w))
        if a != w:
            changed += 1
            assert not implies(spec, w.expr(spec), a.expr(spec)), sentence(w)
            assert w.context and ("while" in sentence(w) or "unless" in sentence(w)), sentence(w)
    assert changed > 0
    for a in weak.assumptions:
        rest = [b.formula(spec) for b in weak.assumptions if b != a]
        assert not synthesize(spec.with_added(env_safety=rest)).realizable, sentence(a)
    assert strategy_is_checked(weak.spec) > 0
    assert 0 < weak.forbidden.fraction < strong.forbidden.fraction
    assert weak.forbidden.pairs == strong.forbidden.pairs     # the reference does not depend on them


def test_forbidden_fraction_counts_never_assumptions_in_full_and_again_ones_not_at_all():
    """The corridor's four `never` assumptions forbid every first deadlock on the four transitions
    they name, the only ones the robot takes; `again` forms of them forbid no first deadlock."""
    compiled, r = revised(str(CORRIDOR / "corridor.rml"))
    f = r.forbidden
    assert all(a.kind == NEVER and not a.context for a in r.assumptions)
    assert f.touched == f.pairs == len(r.assumptions) and f.fraction == 1.0
    spec = compiled.spec
    again = [replace(a, kind=AGAIN, robots=tuple(replace(s, remembers=True) for s in a.robots))
             for a in r.assumptions]
    from rmc.compiler.revision.revise import _Game, forbidden

    assert forbidden(_Game(spec, False), again).fraction == 0.0


def test_mined_assumptions_keep_the_environment_moving():
    compiled, r = revised(str(CORRIDOR / "corridor.rml"))
    for a in r.assumptions:
        assert keeps_environment_moving(compiled.spec, a.expr(compiled.spec)).ok


def test_an_assumption_that_stops_the_environment_is_rejected():
    compiled = compile_spec(CORRIDOR / "corridor.rml")
    spec = compiled.spec
    forced = spec.with_added(env_safety=[Formula(Implies(Eq("bot.region", "corridor"), Next(Var("bot.blocked"))))])
    verdict = keeps_environment_moving(forced, Not(Next(Var("bot.blocked"))))
    assert not verdict.ok and verdict.witness is not None


def test_a_set_of_mined_assumptions_is_certified_without_a_quantifier(monkeypatch):
    """Mined assumptions only forbid a deadlock input to rise: the move with every deadlock input
    lowered answers z3's question without the quantified query, which stays for the other cases."""
    import z3

    compiled, r = revised(str(CORRIDOR / "corridor.rml"))
    spec = compiled.spec
    everything = conj(a.expr(spec) for a in r.assumptions)
    quantified = []
    original = z3.ForAll
    monkeypatch.setattr(z3, "ForAll", lambda *args, **kw: quantified.append(1) or original(*args, **kw))
    assert keeps_environment_moving(spec, everything).ok and not quantified
    forced = spec.with_added(env_safety=[Formula(Implies(Eq("bot.region", "corridor"), Next(Var("bot.blocked"))))])
    assert not keeps_environment_moving(forced, Not(Next(Var("bot.blocked")))).ok and quantified


def test_the_strategy_extracted_in_the_revision_s_game_is_a_fresh_solve_s():
    compiled = compile_spec(EXAMPLES / "ring5" / "ring5.rml")
    r = revise(compiled.spec, strategy=True)
    fresh = synthesize(r.spec, strategy=True, recover=r.mined)
    mine = r.synthesis.strategy
    assert mine.recovery and fresh.strategy.recovery and r.synthesis.stats["recovery_edges"] > 0
    assert r.synthesis.stats["recovery_edges"] == fresh.stats["recovery_edges"]
    assert mine.initial == fresh.strategy.initial and tuple(mine.nodes) == tuple(fresh.strategy.nodes)
    assert mine.spec == fresh.strategy.spec


def test_a_certificate_z3_cannot_decide_leaves_the_games_exact_answer(monkeypatch):
    """Hundreds of assumptions (an iteration bound on three robots) made z3 time out and the
    revision stop on an assertion; the game's own answer over the same relation now stands."""
    from rmc.compiler.revision import consistency
    from rmc.compiler.revision.consistency import Verdict

    calls = []

    def gives_up(spec, candidate, timeout_ms=0):
        calls.append(timeout_ms)
        return Verdict(False, "z3 could not decide (timeout)", undecided=True)

    monkeypatch.setattr(consistency, "keeps_environment_moving", gives_up)
    compiled = compile_spec(CORRIDOR / "corridor.rml")
    r = revise(compiled.spec)
    assert calls and r.realizable and r.assumptions
    reference = revised(str(CORRIDOR / "corridor.rml"))[1]
    assert [sentence(a) for a in r.assumptions] == [sentence(a) for a in reference.assumptions]


def test_a_certificate_that_rejects_stops_the_revision(monkeypatch):
    """The certificate runs beside the last solve; its verdict (and any error it meets) still
    decides: a rejection stops the revision rather than passing unseen."""
    from rmc.compiler.revision import consistency
    from rmc.compiler.revision.consistency import Verdict

    monkeypatch.setattr(consistency, "keeps_environment_moving",
                        lambda spec, candidate, timeout_ms=0: Verdict(False, "stuck somewhere"))
    compiled = compile_spec(CORRIDOR / "corridor.rml")
    with pytest.raises(AssertionError, match="stuck somewhere"):
        revise(compiled.spec)

    def breaks(spec, candidate, timeout_ms=0):
        raise RuntimeError("z3 went away")

    monkeypatch.setattr(consistency, "keeps_environment_moving", breaks)
    with pytest.raises(RuntimeError, match="z3 went away"):
        revise(compiled.spec)


RACE = """
import sys, threading, z3
from rmc.compiler.revision.consistency import implies, keeps_environment_moving
from rmc.compiler.ir import ENV, SYS, And, Formula, Implies, Next, Not, Or, Spec, Var, Variable

n = 12
spec = Spec("s", tuple(Variable(f"x{i}", ENV) for i in range(n)) + tuple(Variable(f"y{i}", SYS) for i in range(n)),
            env_safety=tuple(Formula(Implies(Var(f"y{i}"), Or((Next(Var(f"x{i}")), Next(Var(f"x{(i + 1) % n}"))))))
                             for i in range(n)))
stuck = And(tuple(Implies(Var(f"y{i}"), Not(Next(Var(f"x{i}")))) for i in range(n)))
answers = []

def certify():
    for _ in range(10):
        answers.append((keeps_environment_moving(spec, stuck).ok, implies(spec, stuck, stuck)))

thread = threading.Thread(target=certify)
thread.start()
while thread.is_alive():   # the main thread keeps making and dropping expressions of z3's default context
    names = [z3.Bool(f"m{i}") for i in range(50)]
    both = z3.And(names)
    del names, both
print(sorted(set(answers)))
"""


def test_z3_questions_asked_in_a_thread_are_safe_beside_z3_work_in_the_main_thread(tmp_path):
    """The certificate runs in a thread (`revise._Certificate`); z3's default context shared with
    the main thread crashed the interpreter (a segmentation fault in `Z3_solver_assert`) or failed
    with 'ast is not an expression'. Each question now has a context of its own."""
    import subprocess
    import sys

    try:   # the shared context could also hang; a few seconds of work get minutes
        out = subprocess.run([sys.executable, "-c", RACE], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    except subprocess.TimeoutExpired:
        pytest.fail("z3 in a thread beside the main thread's z3 work did not finish")
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "[(False, True)]"


# ------------------------------------------------------------------------------------ examples

@pytest.mark.parametrize("name", ["example1", "quadrotors", "garbage_collection"])
def test_examples_are_realizable_after_revision_with_checked_strategies(name):
    compiled, r = revised(str(EXAMPLES / name / f"{name}.rml"))
    assert r.realizable and r.problem is None
    assert r.realizable_before == (name == "example1")
    strategy_is_checked(r.spec)
    colours = transition_colours(r, compiled.spec)
    assert set(colours.values()) <= {GREEN, YELLOW, RED}
    if r.assumptions:
        assert RED in colours.values() or YELLOW in colours.values()
        assert all(a.kind in (NEVER, AGAIN) for a in r.assumptions)
        # the paper's example of Sect. 3.1 is of this shape: a robot in the hall, heading for a room
        assert any("is in the hall moving toward the" in sentence(a) for a in r.assumptions) \
            or name != "garbage_collection"


def test_unrealizable_without_any_deadlock_names_the_goal(tmp_path):
    (tmp_path / "corridor.rmap").write_text((CORRIDOR / "corridor.rmap").read_text())
    mission = tmp_path / "stuck.rml"
    mission.write_text("mission stuck\nuse map \"corridor.rmap\"\nrobot bot is a holonomic starting in room_a\n"
                       "dynamic obstacles\nbot patrols room_a and room_b\nbot avoids corridor\n")
    compiled = compile_spec(mission)
    r = revise(compiled.spec)
    assert not r.realizable and r.problem is not None and r.problem.code == "E0901"
    text = r.problem.render()
    assert "stuck.rml:5" in text and "cannot be met" in text
    assert not synthesize(without_deadlock(compiled.spec)).realizable


# ------------------------------------------------------------------------------------ the CLI

def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_explain_json(capsys):
    code, out, err = run(capsys, "explain", CORRIDOR / "corridor.rml", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["realizable"] is True and data["realizable_before_revision"] is False
    assert data["iterations"] >= 1 and data["memory_propositions"] == 3
    for r in data["revisions"]:
        assert set(r) >= {"text", "robot", "region", "target", "kind"}
        assert r["robot"] == "bot" and r["kind"] in ("never", "again") and r["protects"]


def test_explain_table(capsys):
    code, out, err = run(capsys, "explain", CORRIDOR / "corridor.rml")
    assert code == 0, err
    assert "Mined assumptions" in out and "Deadlock should not occur" in out and "not allowed" in out
    assert "forbidden fraction 1.00" in out


def test_check_reports_revision_fields(capsys):
    code, out, err = run(capsys, "check", CORRIDOR / "corridor.rml", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["realizable_before_revision"] is False and data["realizable"] is True
    assert data["revisions"] == len(data["revision_sentences"]) > 0
    assert data["memory_propositions"] == 3
    assert data["propositions"] == {"env": 3, "sys": 5, "total": 8}
    assert data["forbidden_fraction"] == 1.0 and data["forbidden_pairs"] == {"pairs": 4, "touched": 4}


def test_explain_unrealizable_is_a_diagnostic(capsys, tmp_path):
    (tmp_path / "corridor.rmap").write_text((CORRIDOR / "corridor.rmap").read_text())
    mission = tmp_path / "stuck.rml"
    mission.write_text("mission stuck\nuse map \"corridor.rmap\"\nrobot bot is a holonomic starting in room_a\n"
                       "dynamic obstacles\nbot patrols room_a and room_b\nbot avoids corridor\n")
    code, out, err = run(capsys, "explain", mission)
    assert code == 1 and "E0901" in err and "Traceback" not in err


@pytest.mark.parametrize("suffix", [".png", ".svg"])
def test_figure_is_written(capsys, tmp_path, suffix):
    target = tmp_path / f"revisions{suffix}"
    code, out, err = run(capsys, "explain", CORRIDOR / "corridor.rml", "--figure", target)
    assert code == 0, err
    data = target.read_bytes()
    assert len(data) > 5_000
    assert data.startswith(b"\x89PNG") if suffix == ".png" else b"<svg" in data[:2000]
    if suffix == ".svg":   # red markers for the corridor transitions, and the same file every time
        assert b"#d62728" in data
        again = tmp_path / "again.svg"
        assert run(capsys, "explain", CORRIDOR / "corridor.rml", "--figure", again)[0] == 0
        assert again.read_bytes() == data


def test_figure_format_is_checked(capsys, tmp_path):
    code, out, err = run(capsys, "explain", CORRIDOR / "corridor.rml", "--figure", tmp_path / "x.gif")
    assert code == 1 and ".png" in err and "Traceback" not in err


def test_obstacles_need_the_baseline(capsys):
    code, out, err = run(capsys, "check", CORRIDOR / "corridor.rml", "--obstacles", "2")
    assert code == 1 and "--baseline separation" in err


# ------------------------------------------------------------------------ the authors' ring5 encoding

def ring5_theirs(spec):
    """The authors' added assumptions in rmc's names: no singleton deadlock in L, D or R."""
    return [Formula(Implies(Next(Eq(f"{r}.region", q)), Not(Next(Var(f"{r}.blocked")))))
            for r in ("rob1", "rob2") for q in "LDR"]


def ring5_implicit(spec):
    """What the authors' encoding builds in: a robot that remembers a deadlock in a region is not
    blocked again (alone or with the other robot) until it leaves that region."""
    m = spec.motion
    out = []
    for r in m.robots:
        xs = [r.blocked] + [p.blocked for p in m.pairs if r.name in (p.first, p.second)]
        out.append(Formula(Implies(And((stay(m, r), disj(Var(y) for y in r.memory))),
                                   conj(Not(Next(Var(x))) for x in xs))))
    return out


def test_ring5_against_the_authors_encoding(shared):
    from rmc.compiler.frontend.parser.slugsin import read_slugsin_file

    folder = shared / "benchmarks" / "deadlock"
    assert not synthesize(read_slugsin_file(folder / "two_robots_ring5.slugsin")).realizable
    assert synthesize(read_slugsin_file(folder / "two_robots_ring5_with_added_assumptions.slugsin")).realizable

    compiled, r = revised(str(EXAMPLES / "ring5" / "ring5.rml"))
    spec = compiled.spec
    assert not r.realizable_before and r.realizable
    strategy_is_checked(r.spec)
    ours = conj(a.expr(spec) for a in r.assumptions)
    theirs = conj(f.expr for f in ring5_theirs(spec))
    built_in = conj(f.expr for f in ring5_theirs(spec) + ring5_implicit(spec))
    # Their assumptions do not suffice in rmc's encoding, where a second deadlock in the same region
    # visit is the environment's to cause; with what their encoding builds in, they do.
    assert not synthesize(spec.with_added(env_safety=ring5_theirs(spec))).realizable
    assert synthesize(spec.with_added(env_safety=ring5_theirs(spec) + ring5_implicit(spec))).realizable
    # Neither set implies the other: rmc allows deadlock in L, D and R on some transitions, the
    # authors allow it anywhere in B and T.
    assert not implies(spec, theirs, ours) and not implies(spec, ours, theirs)
    assert not implies(spec, built_in, ours) and not implies(spec, ours, built_in)


# ------------------------------------------------------------------------------------ recovery

def test_recovery_answers_a_broken_assumption():
    compiled, r = revised(str(CORRIDOR / "corridor.rml"))
    plain = synthesize(r.spec, strategy=True).strategy
    machine = synthesize(r.spec, strategy=True, recover=r.mined).strategy
    assert machine.recovery and not plain.recovery
    assert check(machine).ok
    assert len(r.mined) == len(r.assumptions)
    # the robot in the corridor heading for room_b gets blocked although it was promised not to be:
    # the recovering strategy still answers (it turns back), the plain one has no move for that input
    from rmc.compiler.encoding import decode_valuation

    def broken_answers(m):
        found = 0
        for node in m.nodes:
            now = decode_valuation(r.spec, m.assignment(m.nodes.index(node)))
            if not (now["bot.region"] == "corridor" and now["bot.target"] == "room_b" and not now["bot.blocked"]):
                continue
            for s in node.successors:
                nxt = decode_valuation(r.spec, m.assignment(s))
                if nxt["bot.blocked"] and nxt["bot.region"] == "corridor":
                    assert nxt["bot.target"] == "room_a"
                    found += 1
        return found

    assert broken_answers(machine) > 0 and broken_answers(plain) == 0


def test_explain_writes_the_recovering_strategy(capsys, tmp_path):
    target = tmp_path / "strategy.json"
    code, out, err = run(capsys, "explain", CORRIDOR / "corridor.rml", "--strategy", target, "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["strategy_checked"] is True and data["recovery_edges"] > 0
    assert json.loads(target.read_text())["recovery"] is True


# ------------------------------------------------------------------------------------ symbolic mining

def test_every_mined_assumption_of_ring5_is_needed():
    compiled, r = revised(str(EXAMPLES / "ring5" / "ring5.rml"))
    assert r.realizable and r.assumptions
    for a in r.assumptions:
        rest = [b.formula(compiled.spec) for b in r.assumptions if b != a]
        assert not synthesize(compiled.spec.with_added(env_safety=rest)).realizable, sentence(a)


@pytest.mark.parametrize("path", [CORRIDOR / "corridor.rml", EXAMPLES / "ring5" / "ring5.rml"])
def test_the_environments_moves_are_legal_and_keep_it_winning(path):
    from rmc.compiler.revision.revise import _Game
    from rmc.compiler.synth.cuts import environment_moves

    spec = compile_spec(path).spec
    game = _Game(spec, False)
    solution = game.solve([], complete=True)
    assert not solution.realizable
    g = game.game
    env = environment_moves(g, solution, tuple(w.input for w in game.watches))
    bdd = g.bdd
    rho_e, rho_s = g.env_trans_all(), g.sys_trans_all()
    some = bdd.false
    for row in env.moves:
        for m in row:
            assert (m & ~(env.W & rho_e)) == bdd.false          # legal moves from the env's region
            assert (m & rho_s & ~g.prime(env.W)) == bdd.false    # every legal answer stays in it
            some |= m
    assert some != bdd.false
    # the environment's winning initial states move
    start = g.env_init & ~bdd.quantify(g.sys_init & ~env.W, g.y) & g.sys_init
    assert (start & ~bdd.quantify(some, g.xp)) == bdd.false


def test_symbolic_cuts_of_the_corridor_are_the_robots_own_deadlocks():
    from rmc.compiler.revision.revise import _Game

    spec = compile_spec(CORRIDOR / "corridor.rml").spec
    game = _Game(spec, False)
    candidates, size = game.candidates([], game.solve([], complete=True), 1)
    assert size > 0 and candidates
    assert all(a.blocked == "bot.blocked" and a.robots[0].robot == "bot" for a in candidates)
    m = spec.motion
    assert all(s.target in m.slots(s.region) for a in candidates for s in a.robots)


def test_pairwise_candidates_that_name_both_robots_name_their_regions_only(monkeypatch):
    from rmc.compiler.revision import revise as revision

    seen = []
    mine = revision._Game.candidates

    def recorded(self, *args):
        found, size = mine(self, *args)
        seen.extend(found)
        return found, size

    monkeypatch.setattr(revision._Game, "candidates", recorded)
    spec = compile_spec(EXAMPLES / "ring5" / "ring5.rml").spec
    assert revise(spec).realizable
    m = spec.motion
    both = [a for a in seen if len(a.robots) == 2]
    assert both
    for a in both:
        first, second = a.robots
        assert first.target is None and second.target is None
        assert second.region in m.adj(first.region) or second.region == first.region
        assert "target" not in str(a.expr(spec))
    assert all(s.target in m.slots(s.region) for a in seen if a not in both for s in a.robots)
    same = next(a for a in both if a.robots[0].region == a.robots[1].region)
    assert sentence(same).endswith(f"when rob1 and rob2 are both in {place(same.robots[0].region)}.")


def test_an_assumption_on_two_robots_regions_colours_every_transition_out_of_them():
    from types import SimpleNamespace

    from rmc.compiler.revision.revise import Assumption, MotionState

    spec = compile_spec(EXAMPLES / "ring5" / "ring5.rml").spec
    m = spec.motion
    alpha = m.regions[0]
    gamma = m.adj(alpha)[-1]
    a = Assumption(NEVER, "rob1.rob2.blocked", (MotionState("rob1", alpha, None), MotionState("rob2", gamma, None)),
                   ("rob1", "rob2"))
    colours = transition_colours(SimpleNamespace(assumptions=(a,)), spec)
    red = {k for k, c in colours.items() if c == RED}
    assert red == {("rob1", alpha, beta) for beta in m.slots(alpha)} | {("rob2", gamma, beta) for beta in m.slots(gamma)}
    assert sentence(a) == (f"rob1 and rob2 should not block each other when rob1 is in {alpha} "
                           f"and rob2 is in {gamma}.")


def test_an_interrupt_stops_the_revision_with_what_was_mined(monkeypatch, capsys):
    from rmc.compiler.revision import revise as revision

    calls = []
    original = revision._Game.candidates

    def candidates(self, *args):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return original(self, *args)

    monkeypatch.setattr(revision._Game, "candidates", candidates)
    compiled = compile_spec(CORRIDOR / "corridor.rml")
    with pytest.raises(revision.RevisionInterrupted) as stop:
        revise(compiled.spec)
    assert stop.value.iterations == 2 and stop.value.assumptions
    calls.clear()
    code, out, err = run(capsys, "check", CORRIDOR / "corridor.rml")
    assert code == 130 and "mined so far" in err and "Deadlock should not occur" in err


def test_pruning_without_solving_drops_only_what_no_play_of_the_system_meets():
    from rmc.compiler.revision import revise as revision

    compiled = compile_spec(EXAMPLES / "ring5" / "ring5.rml")
    game = revision._Game(compiled.spec, False)
    kept, solution = [], game.solve([], complete=True)
    while not solution.realizable:
        found, _size = game.candidates(kept, solution, 1)
        kept += [c for c in found if c not in kept]
        solution = game.solve(kept, complete=True)
    unused = revision._unused(game, kept, list(kept), solution.Z)
    assert unused and len(unused) < len(kept)
    rest = [a for a in kept if a not in unused]
    assert game.solve(rest, complete=True).realizable


def test_the_hall_exits_toward_the_patrol_rooms_admit_no_further_weakening():
    """Garbage collection: of the hall's exits toward the patrol rooms, hall → living room carries no
    `never` assumption and hall → bedroom (the bedroom is a dead end) one per robot, conditioned on the
    other robot's region. None of those admits a weaker form of the kinds the search tries: its
    `again` form, one region fewer in its condition, or no assumption at all each leave the spec
    unrealizable (the rest of the set unchanged)."""
    compiled, r = revised(str(EXAMPLES / "garbage_collection" / "garbage_collection.rml"))
    spec = compiled.spec
    exits = [a for a in r.assumptions if a.kind == NEVER and a.robots[0].region == "hall"
             and a.robots[0].target in ("bedroom", "living_room")]
    assert {(a.robots[0].robot, a.robots[0].target) for a in exits} == {("nao1", "bedroom"), ("nao2", "bedroom")}
    for a in exits:
        weaker = [replace(a, kind=AGAIN, robots=tuple(replace(s, remembers=True) for s in a.robots))]
        for k, (other, regions) in enumerate(a.context):
            for g in regions if len(regions) > 1 else ():
                narrower = tuple(x for x in regions if x != g)
                weaker.append(replace(a, context=a.context[:k] + ((other, narrower),) + a.context[k + 1:]))
        for w in weaker + [None]:
            assert w is None or implies(spec, a.expr(spec), w.expr(spec)), sentence(w)
            trial = [b.formula(spec) for b in r.assumptions if b != a] + ([w.formula(spec)] if w else [])
            assert not synthesize(spec.with_added(env_safety=trial)).realizable, (sentence(a), w and sentence(w))


def _promising_ring5(tmp_path):
    """ring5 with a user assumption on a deadlock input: the environment promises to block rob1
    infinitely often."""
    (tmp_path / "ring5.rmap").write_text((EXAMPLES / "ring5" / "ring5.rmap").read_text())
    text = (EXAMPLES / "ring5" / "ring5.rml").read_text() + "assume infinitely often rob1 is blocked\n"
    (tmp_path / "m.rml").write_text(text)
    return compile_spec(tmp_path / "m.rml").spec


def test_mined_assumptions_leave_the_environment_able_to_keep_its_promises(tmp_path, monkeypatch):
    """With `assume infinitely often rob1 is blocked`, mined assumptions that forbid rob1's deadlock
    wherever the system can keep rob1 let the system win by keeping the environment from its promise
    (a vacuous strategy). Every candidate is checked against the environment's generalized Büchi
    game: from every initial state where the environment could keep its promises before the revision
    it still can with the revised spec. Without that check (the mutation below) the revision ends
    with a set under which it cannot."""
    from rmc.compiler.revision import revise as R

    spec = _promising_ring5(tmp_path)
    r = revise(spec)
    assert r.realizable and r.assumptions
    game = R._Game(spec, False)
    before = game.promises_kept([])
    assert before != game.game.bdd.false
    assert (before & ~game.promises_kept(list(r.assumptions))) == game.game.bdd.false

    monkeypatch.setattr(R._Game, "keeps_promises", lambda self, assumptions, candidates: True)
    unchecked = revise(spec)
    assert unchecked.realizable
    assert (before & ~game.promises_kept(list(unchecked.assumptions))) != game.game.bdd.false
