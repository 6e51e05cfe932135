"""The local planner (rmc.runtime.planner) and the guarantees of Sect. 6 on random encounters."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from rmc.runtime import models as md
from rmc.runtime.agents import Agent
from rmc.runtime.controller import approach_speed
from rmc.runtime.geometry import Box, vertices
from rmc.runtime.planner import BRAKING, FEASIBLE, LocalPlanner, Settings

SET = Settings(tau=2.0, epsilon=0.1, dt=0.1)


def scene(n, rng):
    box = vertices(Box((-0.4, 0.6) + ((0.0,) if n == 3 else ()), (0.4, 1.2) + ((3.0,) if n == 3 else ())))
    A = np.vstack([np.eye(n), -np.eye(n)])
    b = np.r_[np.full(n, 6.0), np.full(n, 6.0)] if n == 2 else np.r_[6.0, 6.0, 4.0, 6.0, 6.0, 0.0]
    return [box], (A, b)


def start_state(m, p, v, heading=0.0):
    n = m.dimension
    return md.State(tuple(p), tuple(v), heading, (0.0,) * n if n == 3 else None)


def scaled_scene(n, k):
    """`scene` with the obstacle's plan view scaled by k about the origin (the bounds stay)."""
    lo, hi = np.array([-0.4, 0.6]) * k, np.array([0.4, 1.2]) * k
    box = vertices(Box(tuple(lo) + ((0.0,) if n == 3 else ()), tuple(hi) + ((3.0,) if n == 3 else ())))
    return [box], scene(n, None)[1]


# per model: the settings and the scale of the encounter (distances ∝ speed · τ). The humanoid walks
# at 0.1 m/s at most, so it gets a longer horizon, a tighter ε and a scene a third the size.
GUARANTEE = {
    "holonomic": (SET, 1.0),
    "differential_drive": (SET, 1.0),
    "quadrotor": (SET, 1.0),
    "humanoid": (Settings(tau=6.0, epsilon=0.05, dt=0.2, repulsion_distance=0.1), 0.3),
}


@pytest.mark.parametrize("name", sorted(GUARANTEE))
def test_guarantee_on_random_two_agent_encounters(name):
    """One planning step each for two robots on a collision course beside an obstacle: both executed
    trajectories (the controller f over τ) stay within ε of their references and the true shapes never
    touch each other or the obstacle (Sect. 6)."""
    m = md.model(name)
    n = m.dimension
    st, k = GUARANTEE[name]
    rng = np.random.default_rng(7)
    obs, bounds = scaled_scene(n, k)
    hit = 0
    for trial in range(12):
        ang = rng.uniform(-0.4, 0.4)
        p1 = np.zeros(n)
        p1[:2] = [-1.6 * k, (-0.2 + rng.uniform(-0.2, 0.2)) * k]
        p2 = np.zeros(n)
        p2[:2] = [1.6 * k * math.cos(ang), (-0.2 + 1.6 * math.sin(ang)) * k]
        if n == 3:
            p1[2] = p2[2] = 1.5
        sp = 0.5 * m.max_speed
        v1 = np.zeros(n)
        v1[0] = sp
        v2 = -v1
        z = [start_state(m, p1, v1, 0.0), start_state(m, p2, v2, math.pi)]
        goals = [p2 + np.r_[2.0 * k, np.zeros(n - 1)], p1 - np.r_[2.0 * k, np.zeros(n - 1)]]
        cmds = []
        for i in range(2):
            j = 1 - i
            pl = LocalPlanner(m, (obs, bounds), st)
            nb = [Agent(z[j].position, z[j].velocity, m.radius, m.height, st.epsilon, True, "other")]
            cmds.append(pl.step(z[i], goals[i], nb, ()))
        if any(c.status != FEASIBLE for c in cmds):
            continue
        hit += 1
        paths = []
        for i in range(2):
            P = md.simulate(m, z[i], cmds[i].velocity, st.tau)
            t = np.arange(len(P))[:, None] * md.DT
            ref = np.asarray(z[i].position) + cmds[i].velocity * t
            assert np.max(np.linalg.norm(P - ref, axis=1)) <= st.epsilon + 1e-9
            paths.append(P)
        d = paths[0] - paths[1]
        horiz = np.linalg.norm(d[:, :2], axis=1)
        assert np.all(horiz >= 2 * m.radius - 1e-9) if n == 2 else \
            np.all((horiz >= 2 * m.radius - 1e-9) | (np.abs(d[:, 2]) >= m.height - 1e-9))
        lo, hi = obs[0].min(axis=0), obs[0].max(axis=0)
        for P in paths:
            gap = np.maximum(lo[:2] - P[:, :2], 0) + np.maximum(P[:, :2] - hi[:2], 0)
            assert np.all(np.linalg.norm(gap, axis=1) >= m.radius - 1e-9)
    assert hit >= 6


def test_non_cooperative_obstacle_is_avoided_with_full_responsibility():
    m = md.model("holonomic")
    pl = LocalPlanner(m, None, SET)
    z = start_state(m, (0.0, 0.0), (0.5, 0.0))
    ob = Agent((2.5, 0.6), (-0.4, 0.0), 0.3, epsilon=0.0, cooperative=False, name="walker")
    c = pl.step(z, (5.0, 0.0), (), [ob])
    assert c.status == FEASIBLE and "agent:walker" in c.active
    P = md.simulate(m, z, c.velocity, SET.tau)
    q = np.array(ob.position) + np.outer(np.arange(len(P)) * md.DT, ob.velocity)
    assert np.all(np.linalg.norm(P - q, axis=1) >= m.radius + 0.3 - 1e-9)


def test_deterministic_for_a_seed():
    m = md.model("holonomic")
    obs, bounds = scene(2, None)
    runs = []
    for _ in range(2):
        pl = LocalPlanner(m, (obs, bounds), Settings(seed=5))
        z = start_state(m, (-2.0, 0.0), (0.0, 0.0))
        out = []
        for _ in range(5):
            c = pl.step(z, (2.0, 1.0))
            z, _ = md.advance(m, z, c.velocity, 0.1)
            out.append(c.velocity.copy())
        runs.append(np.array(out))
    np.testing.assert_array_equal(runs[0], runs[1])


def test_infeasible_step_brakes_along_the_last_velocity():
    m = md.model("holonomic")
    pl = LocalPlanner(m, None, SET)
    z = start_state(m, (0.0, 0.0), (0.5, 0.0))
    first = pl.step(z, (5.0, 0.0))
    assert first.status == FEASIBLE
    # two robots already overlapping from both sides and approaching: no velocity satisfies both
    boxed = [Agent((0.3, 0.0), (-1.0, 0.0), 0.35, cooperative=False, name="a"),
             Agent((-0.3, 0.0), (1.0, 0.0), 0.35, cooperative=False, name="b")]
    c = pl.step(z, (5.0, 0.0), (), boxed)
    assert c.status == BRAKING and c.reason
    assert np.linalg.norm(c.velocity) < np.linalg.norm(first.velocity)
    assert c.velocity @ first.velocity > 0


@pytest.mark.parametrize("name,steps", [("holonomic", 120), ("humanoid", 200)])
def test_closed_loop_swap_keeps_true_shapes_apart(name, steps):
    """Two robots swap places past the obstacle, replanning every dt: the true shapes never touch
    each other or the obstacle, and the first one arrives."""
    m = md.model(name)
    st, k = GUARANTEE[name]
    obs, bounds = scaled_scene(2, k)
    lo, hi = obs[0].min(axis=0), obs[0].max(axis=0)
    pls = [LocalPlanner(m, (obs, bounds), st) for _ in range(2)]
    z = [start_state(m, (-3.0 * k, -0.3 * k), (0.0, 0.0), 0.0),
         start_state(m, (3.0 * k, -0.2 * k), (0.0, 0.0), math.pi)]
    goals = [(3.0 * k, -0.3 * k), (-3.0 * k, -0.3 * k)]
    for _ in range(steps):
        cmds = [pls[i].step(z[i], goals[i], [Agent(z[1 - i].position, z[1 - i].velocity, m.radius,
                                                    epsilon=st.epsilon)]) for i in range(2)]
        paths = []
        for i in range(2):
            z[i], P = md.advance(m, z[i], cmds[i].velocity, st.dt)
            paths.append(P)
            gap = np.maximum(lo - P, 0) + np.maximum(P - hi, 0)
            assert np.all(np.linalg.norm(gap, axis=1) >= m.radius)
        assert np.min(np.linalg.norm(paths[0] - paths[1], axis=1)) >= 2 * m.radius
    assert np.linalg.norm(np.subtract(z[0].position, goals[0])) < 0.5 * k


def test_a_robot_drifted_into_its_margin_backs_off_instead_of_braking_forever():
    """Within ε of a wall (closer than r + ε, as tracking may leave it) with the goal behind the
    wall: every look-ahead point fails, and the last try, q = p, must require only the true shape
    (it used to require the dilated one again, so the robot braked for good)."""
    m = md.model("holonomic")
    wall = vertices(Box((1.0, -2.0), (1.4, 2.0)))
    bounds = (np.vstack([np.eye(2), -np.eye(2)]), np.full(4, 6.0))
    gap = 0.05                                           # < ε = 0.1
    z = start_state(m, (1.0 - m.radius - gap, 0.0), (0.0, 0.0))
    for goal in [(3.0, 0.0), (3.0, 1.5)]:
        pl = LocalPlanner(m, ([wall], bounds), SET)
        c = pl.step(z, goal)
        assert c.status == FEASIBLE and "recovering" in c.reason
        P = md.simulate(m, z, c.velocity, SET.tau)
        assert np.all(1.0 - P[:, 0] >= m.radius + gap - 1e-9)          # never nearer the wall
        assert 1.0 - P[-1, 0] - m.radius >= SET.epsilon - 1e-9          # the margin is back at τ
    assert c.velocity[1] > 0                                          # and it slides toward the goal


def test_braking_before_any_feasible_step_slows_the_robot_down_from_its_own_velocity():
    m = md.model("holonomic")
    pl = LocalPlanner(m, None, SET)
    v = np.array([0.6, 0.0])
    z = start_state(m, (0.0, 0.0), v)
    boxed = [Agent((0.3, 0.0), (-1.0, 0.0), 0.35, cooperative=False, name="a"),
             Agent((-0.3, 0.0), (1.0, 0.0), 0.35, cooperative=False, name="b")]
    c = pl.step(z, (5.0, 0.0), (), boxed)
    assert c.status == BRAKING
    np.testing.assert_allclose(c.velocity, v * (1 - m.max_acceleration * SET.dt / 0.6))
    P = md.simulate(m, z, c.velocity, SET.tau)
    ref = np.asarray(z.position) + c.velocity * (np.arange(len(P))[:, None] * md.DT)
    assert np.max(np.linalg.norm(P - ref, axis=1)) <= SET.epsilon


def test_a_unicycle_at_rest_facing_a_wall_inside_its_margin_turns_on_the_spot_and_leaves():
    """A humanoid stopped within ε of the wall it faces, its goal behind it: no reference of Eq. (7)
    exists at that heading (a unicycle at rest cannot track one behind it, and none beside it restores
    the margin), so it used to brake for good. It must turn on the spot (footprint unchanged), then
    walk off with its true shape clear of the wall all along and its margin back."""
    m = md.model("humanoid")
    wall = vertices(Box((1.0, -2.0), (1.4, 2.0)))
    bounds = (np.vstack([np.eye(2), -np.eye(2)]), np.full(4, 6.0))
    gap = 0.05                                           # < ε = 0.1
    z = start_state(m, (1.0 - m.radius - gap, 0.0), (0.0, 0.0), heading=0.0)
    pl = LocalPlanner(m, ([wall], bounds), SET)
    first = pl.step(z, (-2.0, 0.0))
    assert first.status == BRAKING and first.heading is not None and "turning" in first.reason
    turned = moved = False
    for _ in range(200):
        c = pl.step(z, (-2.0, 0.0))
        before = z
        z, P = md.advance(m, z, c.velocity, SET.dt, heading=c.heading)
        assert np.all(1.0 - P[:, 0] >= m.radius - 1e-9)                # the true shape never meets the wall
        if c.heading is not None:
            turned = True
            np.testing.assert_allclose(z.position, before.position, atol=1e-9)   # on the spot
        moved = moved or c.status == FEASIBLE
    assert turned and moved
    assert 1.0 - z.position[0] - m.radius >= SET.epsilon                # the margin is back


def test_a_turn_on_the_spot_closes_the_heading_error_at_the_turn_rate_without_overshoot():
    m = md.model("differential_drive")
    rate = md.dynamics(m).turn_rate
    z = start_state(m, (0.5, -0.5), (0.0, 0.0), heading=2.0)
    z1, P = md.advance(m, z, (0.0, 0.0), 0.2, heading=-2.0)              # the short way: through ±π
    assert math.isclose(z1.heading, 2.0 + 0.2 * rate, abs_tol=1e-9)
    z2, _ = md.advance(m, z1, (0.0, 0.0), 2.0, heading=-2.0)
    assert math.isclose(math.remainder(z2.heading + 2.0, 2 * math.pi), 0.0, abs_tol=1e-9)
    np.testing.assert_allclose(P, np.tile([0.5, -0.5], (len(P), 1)))


@pytest.mark.parametrize("room", [0.0, 0.01, 0.12, 0.5, 3.0])
def test_the_approach_speed_to_a_third_region_leaves_room_to_stop_short_of_it(room):
    """A robot heading toward a region it is not sent to at `approach_speed` stops within the room it
    has (braking at its limit one period late: s·dt + s²/(2a)), and no faster speed does; with no room
    it may not move toward it at all."""
    m, dt = md.model("quadrotor"), SET.dt

    def kinematic_stop(speed):
        return speed * dt + speed * speed / (2 * m.max_acceleration)

    s = approach_speed(room, m.max_acceleration, dt)
    assert s >= 0 and math.isclose(kinematic_stop(s), room, abs_tol=1e-9)
    assert room > 0 or s == 0
    assert kinematic_stop(s + 1e-3) > room


@pytest.mark.parametrize("name", ["holonomic", "differential_drive", "humanoid", "quadrotor"])
@pytest.mark.parametrize("fraction", [0.0, 0.3, 0.7, 1.0])
def test_a_braking_robot_stops_within_its_stopping_distance(name, fraction):
    """`stopping_distance` bounds how far the closed loop gets when the robot, moving steadily, brakes
    from the next planning period on (in every direction of the plane, and upward in 3D), and it is
    more than the kinematic bound the tracking lag makes too short."""
    m = md.model(name)
    speed = fraction * m.max_speed
    n = m.dimension
    directions = [np.r_[math.cos(a), math.sin(a), np.zeros(n - 2)] for a in np.linspace(0, math.pi, 5)]
    directions += [np.eye(n)[-1]] if n == 3 else []
    for d in directions:
        u = speed * d
        z = md.State(tuple(np.zeros(n)), tuple(u), math.atan2(d[1], d[0]), tuple(np.zeros(n)) if n == 3 else None)
        planner = LocalPlanner(m, None, SET)
        planner._last = u.copy()
        room = planner.stopping_distance(u)
        farthest = 0.0
        for k in range(200):
            if k:
                cmd = planner._brake(np.asarray(z.velocity), "test", {}, u, time.perf_counter())
                u = cmd.velocity
            z, path = md.advance(m, z, u, SET.dt)
            farthest = max(farthest, float(np.max(np.linalg.norm(path, axis=1))))
        assert float(np.linalg.norm(z.velocity)) < 1e-2 * max(m.max_speed, 1e-9)
        assert farthest <= room + 0.02 * speed + 1e-9
    if speed > 0:
        assert room > speed * SET.dt + speed * speed / (2 * m.max_acceleration)


def test_away_keeps_the_reference_off_a_region_the_robot_overlaps_but_is_not_sent_to():
    """An agent coming down on a robot that stands just above a boundary pushes it down, across the
    boundary into a third region; with that region's normal in `away` the reference keeps off it
    where avoiding the agent allows (the strategy's assumptions say a robot ends where it is or where
    it is sent), and gives way where only going down avoids the agent (a collision is worse)."""
    m = md.model("holonomic")
    z = start_state(m, (0.0, 0.06), (0.0, 0.0))
    down = np.array([0.0, 1.0])
    for y, speed, yields in [(2.0, -0.3, False), (1.2, -0.5, True)]:
        walker = Agent((0.05, y), (0.0, speed), 0.3, epsilon=0.0, cooperative=False, name="walker")
        c = LocalPlanner(m, None, SET).step(z, (3.0, 0.3), (), [walker], away=[(down, 0.0)])
        assert c.status == FEASIBLE and (c.velocity[1] < -1e-3) == yields
        P = md.simulate(m, z, c.velocity, SET.tau)
        q = np.array(walker.position) + np.outer(np.arange(len(P)) * md.DT, walker.velocity)
        assert np.all(np.linalg.norm(P - q, axis=1) >= m.radius + 0.3 - 1e-9)    # clear of the agent
    walker = Agent((-0.3, 1.4), (0.0, -0.4), 0.3, epsilon=0.0, cooperative=False, name="walker")
    free = LocalPlanner(m, None, SET).step(z, (3.0, -0.5), (), [walker])      # a goal beyond the boundary
    kept = LocalPlanner(m, None, SET).step(z, (3.0, -0.5), (), [walker], away=[(down, 0.0)])
    assert free.velocity[1] < -1e-3 and kept.status == FEASIBLE and "region" in kept.active
    assert abs(kept.velocity[1]) <= 1e-9 and kept.velocity[0] > 0.1          # it slides along instead
