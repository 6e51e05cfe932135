"""End to end: every example compiled, imported and simulated; safety and deadlock resolution in runs.

Hard thresholds (issue acceptance): no collision with the true radii, and no robot leaving the regions,
over 20 seeds per example with dynamic obstacles that cooperate or keep a constant velocity (slower
than the robots); with deadlock resolution, more deadlocks resolved than without on the same seeds.
"""

from __future__ import annotations

import contextlib
import io
import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from rmc.compiler.cli import main
from rmc.runtime import models as md
from rmc.runtime.simulator import simulate
from conftest import EXAMPLES

MISSIONS = {p.stem: p for p in sorted(EXAMPLES.glob("*/*.rml"))}
SEEDS = 20
# simulated seconds and dynamic obstacles per example (the humanoids walk at 0.1 m/s)
RUNS = {"example1": (40.0, 1), "garbage_collection": (40.0, 2), "quadrotors": (30.0, 1), "ring5": (40.0, 1)}


@pytest.fixture(scope="session")
def packages(tmp_path_factory):
    out = tmp_path_factory.mktemp("packages")
    built = {}
    for name, mission in MISSIONS.items():
        with contextlib.redirect_stdout(io.StringIO()):
            assert main(["compile", str(mission), "-o", str(out), "--json"]) == 0, name
        built[name] = out / f"{name}_controller"
    return built


def _metrics(job):
    """A run's metrics, with `sent_seconds`: the time its robots were sent to another region, summed."""
    package, seed, options = job
    r = simulate(package, seed=seed, **options)
    dt = float(r.times[1] - r.times[0])
    sent = sum(sum(a != b for a, b in zip(r.regions[n], r.targets[n])) for n in r.robots) * dt
    return {**r.metrics, "sent_seconds": sent}, r.contacts


def _runs(package: Path, options: dict, seeds) -> list:
    with ProcessPoolExecutor(max_workers=2) as pool:
        return list(pool.map(_metrics, [(str(package), s, options) for s in seeds]))


@pytest.mark.parametrize("name", sorted(RUNS))
def test_no_collision_over_twenty_seeds(packages, name):
    duration, obstacles = RUNS[name]
    runs = []
    for kind, seeds in (("cooperative", range(0, SEEDS // 2)), ("constant", range(SEEDS // 2, SEEDS))):
        runs += _runs(packages[name], {"duration": duration, "obstacles": obstacles, "kind": kind}, seeds)
    assert len(runs) == SEEDS
    for metrics, contacts in runs:
        assert metrics["collisions"] == 0, (metrics["seed"], contacts)
        assert metrics["static_collisions"] == 0, (metrics["seed"], contacts)
        assert metrics["min_clearance"] >= 0
    # the robots went about their task meanwhile: the runs are not safe by standing still
    assert all(m["distance_travelled"] > 1.0 for m, _ in runs), [m["distance_travelled"] for m, _ in runs]
    # nor are they safe because the obstacles stood still: each walks at least half of what its speed
    # allows (before obstacles turned away from robots they waited for, one walked 3% of it). In the
    # two-floor building a fifth: a planned obstacle climbs the stairs at a fraction of its speed,
    # and the robots use the opening it heads for.
    share = 0.2 if name == "quadrotors" else 0.5
    for m, _ in runs:
        allowed = m["obstacle_speed"] * duration
        assert len(m["obstacle_distance"]) == obstacles
        assert all(d >= share * allowed for d in m["obstacle_distance"]), (m["seed"], m["obstacle_distance"], allowed)
    if name == "garbage_collection":
        # the humanoids (0.1 m/s) need minutes to reach a goal (see the test below); in these runs
        # they walk, nearly all the time they are sent somewhere at top speed, rather than wait for
        # the people to pass (a robot told to stay holds a point)
        speed = md.model("humanoid").max_speed
        assert all(m["distance_travelled"] >= 0.8 * speed * m["sent_seconds"] for m, _ in runs), \
            [(m["distance_travelled"], m["sent_seconds"]) for m, _ in runs]
    else:
        assert sum(m["goals_reached"] for m, _ in runs) >= SEEDS


def test_the_humanoids_reach_their_goals_among_people(packages):
    """The garbage collection mission over runs long enough for humanoids at 0.1 m/s to walk their
    patrol legs: each run reaches goals (3 and 4 in 240 s when this test was written), with no
    collision."""
    runs = _runs(packages["garbage_collection"], {"duration": 240.0, "obstacles": 2, "kind": "cooperative"},
                 range(2))
    for metrics, contacts in runs:
        assert metrics["collisions"] == 0 and metrics["static_collisions"] == 0, contacts
        assert metrics["goals_reached"] >= 2, metrics


def test_deadlock_resolution_resolves_more_than_none(packages, tmp_path):
    # ring5: a blocker stands in the narrow region D; with resolution the strategy sends the robot the
    # other way round the ring, without it the robot waits for the blocker to leave
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["compile", str(MISSIONS["ring5"]), "-o", str(tmp_path), "--no-deadlock-resolution",
                     "--json"]) == 0
    options = {"duration": 90.0, "obstacles": 1, "kind": "blocker"}
    seeds = range(6)
    with_resolution = _runs(packages["ring5"], options, seeds)
    without = _runs(tmp_path / "ring5_controller", options, seeds)
    resolved = sum(m["deadlocks_resolved"] for m, _ in with_resolution)
    resolved_without = sum(m["deadlocks_resolved"] for m, _ in without)
    assert resolved > resolved_without, (resolved, resolved_without)
    assert sum(m["deadlocks_answered"] for m, _ in without) == 0        # nothing to answer them with
    assert all(m["collisions"] == 0 for m, _ in with_resolution + without)


def test_deadlock_events_break_down_the_time_to_resolution(packages):
    """Each event: sensing (the dwell), redirect (detection to the strategy's new target), motion (to
    entering the region); resolved events add up to resolution_seconds from onset."""
    events = []
    for seed in range(6):      # the seeds of the test above, until one has a resolved deadlock
        events += simulate(packages["ring5"], seed=seed, duration=90.0, obstacles=1, kind="blocker").events
        if any(e["resolved"] for e in events):
            break
    for e in events:
        assert e["onset"] <= e["time"] and e["sensing_seconds"] == pytest.approx(e["time"] - e["onset"])
        assert e["sensing_seconds"] >= 3.0 - 1e-6                     # the sensor's dwell
        if e["answered"]:
            assert e["redirect_seconds"] is not None and e["redirect_seconds"] >= 0
        if e["resolved"]:
            before = e["sensing_seconds"] + (e["redirect_seconds"] or 0.0)
            assert e["resolution_seconds"] == pytest.approx(before + e["motion_seconds"], abs=0.11)
        else:
            assert e["resolution_seconds"] is None
    assert any(e["resolved"] for e in events)


def test_rmc_simulate_json_and_plot(packages, tmp_path, capsys):
    plot = tmp_path / "run.png"
    code = main(["simulate", str(packages["example1"]), "--duration", "5", "--seed", "3", "--json",
                 "--plot", str(plot)])
    out = capsys.readouterr().out
    assert code == 0
    metrics = json.loads(out)
    assert {"collisions", "min_clearance", "deadlocks", "deadlocks_resolved", "assumption_violations",
            "goals_reached", "steps", "planner_ms_median"} <= set(metrics)
    assert metrics["steps"] == 50 and metrics["seed"] == 3 and isinstance(metrics["events"], list)
    assert plot.stat().st_size > 10_000


def test_runs_are_deterministic(packages):
    a = simulate(packages["example1"], seed=5, duration=10.0, obstacles=1)
    b = simulate(packages["example1"], seed=5, duration=10.0, obstacles=1)
    strip = lambda m: {k: v for k, v in m.items() if k != "planner_ms_median"}  # noqa: E731
    assert strip(a.metrics) == strip(b.metrics)
    assert all((a.robots[r] == b.robots[r]).all() for r in a.robots)


def test_rmc_simulate_compiles_a_mission_first(capsys):
    code = main(["simulate", str(MISSIONS["example1"]), "--duration", "3", "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert json.loads(captured.out)["steps"] == 30


def test_rmc_simulate_rejects_what_is_not_a_package(tmp_path, capsys):
    assert main(["simulate", str(tmp_path)]) == 1
    assert "is not a controller package" in capsys.readouterr().err
    assert main(["simulate", str(EXAMPLES / "example1" / "example1.rmap")]) == 1
    assert "takes a mission (.rml) or a package" in capsys.readouterr().err


def test_animation_gif_and_a_clear_error_for_mp4_without_ffmpeg(packages, tmp_path):
    import shutil

    from rmc.runtime.controller import ControllerError
    from rmc.runtime.simulator import animate

    run = simulate(packages["example1"], seed=0, duration=3.0)
    gif = animate(run, tmp_path / "run.gif")
    assert gif.read_bytes()[:6] in (b"GIF87a", b"GIF89a")
    with pytest.raises(ControllerError, match="write .gif or .mp4"):
        animate(run, tmp_path / "run.avi")
    if shutil.which("ffmpeg") is None:
        with pytest.raises(ControllerError, match="needs ffmpeg"):
            animate(run, tmp_path / "run.mp4")


@pytest.fixture(scope="module")
def example1_with_obstacles(tmp_path_factory):
    """Example1 with `dynamic obstacles` (Fig. 1c of bench/paper.py), compiled with Eq. (2) and with
    the detour: the two packages by option."""
    src = tmp_path_factory.mktemp("example1")
    for f in (EXAMPLES / "example1").iterdir():
        text = f.read_text() + ("dynamic obstacles\n" if f.suffix == ".rml" else "")
        (src / f.name).write_text(text)
    built = {}
    for name, flags in (("eq2", []), ("detour", ["--detour"])):
        with contextlib.redirect_stdout(io.StringIO()):
            assert main(["compile", str(src / "example1.rml"), "-o", str(src / name), "--json", *flags]) == 0
        built[name] = src / name / "example1_controller"
    return built


def test_a_held_deadlock_input_is_not_counted_as_a_violation_on_every_step(example1_with_obstacles):
    """Example1 with a blocker in the passage, seed 2: a robot is blocked again and again. An answered
    input is held up for the sensing hold; after the strategy has turned the robot round in the
    passage, a `never` assumption forbids that input's value there, and the held input used to break
    it on each step (27 violations for 14 deadlocks). It now falls instead: each deadlock breaks an
    assumption at most once."""
    m = simulate(example1_with_obstacles["eq2"], seed=2, duration=120.0, obstacles=1, kind="blocker").metrics
    assert m["deadlocks"] >= 5 and m["collisions"] == 0
    assert m["assumption_violations"] <= m["deadlocks"], m


def test_a_blocker_kept_from_the_passage_by_robots_stands_where_it_is_then_walks_on(example1_with_obstacles):
    """Example1 with a blocker, seed 1: both robots queue in the passage behind the blocker on its way
    to the passage's middle. It waited for them, giving up only to head for the same point, and they
    for it, to the end of the run (1 goal in 120 s). Giving up, it now stands where it is for the
    blocker's hold, then walks on; and the two robots, one stuck behind the other, are sensed as a
    pairwise deadlock rather than as two singletons reported in turn."""
    r = simulate(example1_with_obstacles["eq2"], seed=1, duration=120.0, obstacles=1, kind="blocker")
    (blocker,) = r.obstacles
    moved = np.linalg.norm(np.diff(blocker, axis=0), axis=1) > 1e-9
    last_move = r.times[1:][moved].max()
    assert last_move > 60.0, last_move           # it walked on after standing
    assert any(e["robots"] == ("blue", "green") for e in r.events), r.events
    assert r.metrics["goals_reached"] >= 3 and r.metrics["collisions"] == 0, r.metrics


def test_a_robot_behind_one_that_brakes_takes_all_of_the_avoidance(example1_with_obstacles):
    """Example1 with a blocker, seed 4: green, ahead in the passage, braked (Eq. (7) infeasible at the
    passage's end) while blue, behind it, kept its reciprocal half of the avoidance and went on
    accelerating: blue ran into green at 103.3 s (2.4 cm deep), the one collision of bench/paper.py's
    Fig. 1 (c). A robot that braked at the last step keeps no share, so the others take all of it."""
    from rmc.runtime import controller as executor

    seen = []
    plan = executor.Controller._plan

    def watched(self, obs, regions):
        before = self._braked
        commands = plan(self, obs, regions)
        seen.append((before, {n for n, c in commands.items() if c.status == "braking"}))
        return commands

    executor.Controller._plan = watched
    try:
        r = simulate(example1_with_obstacles["eq2"], seed=4, duration=110.0, obstacles=1, kind="blocker")
    finally:
        executor.Controller._plan = plan
    assert r.metrics["collisions"] == 0 and r.metrics["min_clearance"] > 0, (r.contacts, r.metrics["min_clearance"])
    # each step's non-cooperative robots are the ones that braked at the step before
    assert all(now_braked == seen[k + 1][0] for k, (_b, now_braked) in enumerate(seen[:-1]))
    assert any(b for b, _ in seen)


def test_going_round_an_obstacle_along_a_boundary_does_not_carry_a_robot_into_a_third_region(
        example1_with_obstacles):
    """Example1 with the detour, a blocker, seed 0: blue heads from G1 through the north west toward
    the north east and meets the blocker just inside the north west; avoiding it along the boundary
    its centre used to dip back into G1 (free space to its shape, which overlaps G1): the strategy's
    assumption that a robot ends where it is or where it is sent broke 21 times and blue patrolled
    nothing. The planner now keeps its reference off regions it overlaps but is not sent to."""
    r = simulate(example1_with_obstacles["detour"], seed=0, duration=60.0, obstacles=1, kind="blocker")
    m = r.metrics
    assert m["collisions"] == 0 and m["static_collisions"] == 0
    assert m["assumption_violations"] <= m["deadlocks"], (m, r.violations[:3])


def test_the_detour_package_records_its_option_and_says_what_its_memories_mean(example1_with_obstacles):
    """With the detour a memory in G1 may have been carried there (blue backed off into G1 after being
    blocked in the passage): its `again` sentences say so; the paper's encoding never does."""
    manifests = {name: json.loads((pkg / "example1_controller" / "data" / "manifest.json").read_text())
                 for name, pkg in example1_with_obstacles.items()}
    assert manifests["detour"]["options"]["detour"] is True and manifests["eq2"]["options"]["detour"] is False
    backed = [t for t in manifests["detour"]["revisions"] if "or has backed off into it" in t]
    assert backed and all(" again " in t for t in backed)
    assert not any("backed off" in t for t in manifests["eq2"]["revisions"])


def test_a_quadrotor_above_the_opening_descends_into_it(tmp_path):
    """The quadrotors without deadlock resolution, a blocker, seed 1: quad2 comes down from the upper
    floor toward the opening, whose slab is 0.2 m thick, so the ground floor below is within a step
    of its centre. The row that keeps a robot off a third region used to forbid every move toward it
    (n·u ≥ 0): quad2 hovered above the opening for the rest of the run (1 goal in 90 s, 6 without
    the row). The row now bounds the speed toward the region by the room to stop short of it."""
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["compile", str(MISSIONS["quadrotors"]), "-o", str(tmp_path), "--no-deadlock-resolution",
                     "--json"]) == 0
    r = simulate(tmp_path / "quadrotors_controller", seed=1, duration=20.0, obstacles=1, kind="blocker")
    assert "ground_floor" in r.regions["quad2"], sorted(set(r.regions["quad2"]))
    assert r.metrics["collisions"] == 0 and r.metrics["assumption_violations"] == 0, r.metrics


def test_contacts_tell_robots_from_obstacles_by_kind_not_by_name():
    """A robot named like an obstacle (`obstacle_bot`) used to have its contacts with the obstacles
    left uncounted (agents were told apart by the prefix of their names)."""
    from rmc.runtime.simulator.metrics import Body, Kind, watched_pairs

    def body(name, kind):
        return Body(name, kind, np.zeros(2), 0.3, 0.0)

    bodies = [body("obstacle_bot", Kind.ROBOT), body("blue", Kind.ROBOT), body("obstacle1", Kind.OBSTACLE),
              body("obstacle2", Kind.OBSTACLE)]
    pairs = {(a.name, b.name) for a, b in watched_pairs(bodies)}
    assert pairs == {("obstacle_bot", "blue"), ("obstacle_bot", "obstacle1"), ("obstacle_bot", "obstacle2"),
                     ("blue", "obstacle1"), ("blue", "obstacle2")}
