"""Tests of moving obstacles (polyworld/sim/moving.py), the relative-motion sweep (polyworld/sim/sweep.py)
and NavigateDynamic-v0 (envs/dynamic.py, envs/_dynamic.py).

Every overlap and tunnelling check is judged by tests/naive.py (edge-by-edge tests in
plain Python), independently of the GJK and contact kernels under test: each step's
continuous motion (the robot along its line up to its stop fraction, each obstacle
along its script up to its halt) is sampled finely and every sample must be free.
"""

from __future__ import annotations

import json
import math
import pickle
import warnings

import gymnasium as gym
import naive
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from rollouts import lockstep, run_equivalence

import polyworld  # noqa: F401  (registers the IDs)
from polyworld._registration import DYNAMIC_IDS
from polyworld.envs.dynamic import NavigateDynamicEnv, NavigateDynamicVectorEnv
from polyworld.envs.navigate import NavigateEnv
from polyworld.geometry.polygon import Polygon
from polyworld.sim.moving import MovingObstacle, _mover_closing, _mover_pose, moving_from_dict, pack_moving
from polyworld.sim.sweep import advance_moving
from polyworld.sim.world import World

ENV_ID = "polyworld/NavigateDynamic-v0"
ROBOT = Polygon.box(0.5, 0.3)
SAMPLES = 400  # sub-samples of each step's motion for the naive overlap check
UNBOUNDED = (-math.inf, -math.inf, math.inf, math.inf)


def _placed(V, pose):
    return naive.transform(np.asarray(V), pose)


def sampled_overlap(robot, q0, q1, t_robot, movers, clk0, clk1, dtau, bounds, samples=SAMPLES):
    """First sample fraction at which the robot meets a moving obstacle along the step's motion (None: never).

    Robot: ``q0 + (s / t_robot) (q1 - q0)`` for ``s <= t_robot``, then ``q1``; obstacle m:
    script time ``clk0[m] + s dtau`` up to ``clk1[m]``.
    """
    R = robot.vertices
    for k in range(samples + 1):
        s = k / samples
        f = 1.0 if t_robot <= 0.0 else min(1.0, s / t_robot)
        q = q0 + f * (q1 - q0)
        V = _placed(R, q)
        for m, mo in enumerate(movers):
            tau = min(clk1[m], clk0[m] + s * dtau)
            if naive.polygons_intersect(V, mo.polygon_at(tau, bounds)):
                return s
    return None


# ----------------------------------------------------------------------------- trajectories
def test_bounce_reflects_inside_the_bounds():
    b = (0.0, 0.0, 4.0, 3.0)
    m = MovingObstacle.bounce(Polygon.box(1.0, 0.5, center=(2.0, 1.5)).vertices, (3.7, -2.3))
    for tau in np.linspace(0.0, 20.0, 2001):
        V = m.polygon_at(float(tau), b)
        assert V[:, 0].min() >= -1e-12 and V[:, 0].max() <= 4.0 + 1e-12
        assert V[:, 1].min() >= -1e-12 and V[:, 1].max() <= 3.0 + 1e-12
    # first reflection on x: the box's right side (half width 0.5) reaches x = 4 at tau = 1.5 / 3.7
    t1 = 1.5 / 3.7
    assert m.pose_at(t1 - 0.01, b)[0] == pytest.approx(3.5 - 0.037)
    assert m.pose_at(t1 + 0.01, b)[0] == pytest.approx(3.5 - 0.037)


def test_bounce_bound_at_a_reflection_instant():
    """Regression: an interval starting exactly at a reflection takes the sign of the motion that follows.

    The box (1 wide, x in [0.5, 3.5] for its centre) starts at x = 2 at 3 units/s and meets
    the right wall at tau = 0.5 exactly; over [0.5, 0.6] it moves along -x at 3 units/s, so
    its closing speed along -n for n = (1, 0) is 3 (the first version took the sign
    before the reflection and gave -3).
    """
    m = MovingObstacle.bounce(Polygon.box(1.0, 1.0, center=(2.0, 2.0)).vertices, (3.0, 0.0))
    pm = pack_moving([m], (0.0, 0.0, 4.0, 4.0))
    assert m.pose_at(0.5, (0.0, 0.0, 4.0, 4.0))[0] == 3.5
    assert _mover_closing(pm.params, pm.waypoints, 0, 0.5, 0.6, 1.0, 0.0) == 3.0
    assert _mover_closing(pm.params, pm.waypoints, 0, 0.4, 0.5, -1.0, 0.0) == 3.0  # before it: along +x


def test_patrol_and_rotate_positions():
    sq = [(0, 0), (1, 0), (1, 1), (0, 1)]
    m = MovingObstacle.patrol(sq, [(0.5, 0.5), (3.5, 0.5), (3.5, 4.5)], 1.0)
    assert np.allclose(m.pose_at(0.0), [0.5, 0.5, 0.0])
    assert np.allclose(m.pose_at(2.0), [2.5, 0.5, 0.0])
    assert np.allclose(m.pose_at(5.0), [3.5, 2.5, 0.0])
    assert np.allclose(m.pose_at(12.0), [0.5, 0.5, 0.0])  # loop length 3 + 4 + 5
    assert np.allclose(m.pose_at(12.0 + 9.5), [2.0, 2.5, 0.0])  # 2.5 along the last side, (3.5, 4.5) -> (0.5, 0.5)
    r = MovingObstacle.rotate(Polygon.box(2.0, 0.1, center=(1.0, 0.0)).vertices, (0.0, 0.0), 0.5)
    assert r.rho == pytest.approx(math.hypot(2.0, 0.05))
    V = r.polygon_at(math.pi)  # half a turn after 2 pi / 0.5 / 2 = pi seconds: pointing up
    assert V[:, 1].max() == pytest.approx(math.hypot(2.0, 0.05) * math.sin(math.pi / 2 + math.atan2(0.05, 2.0)), abs=1e-9)
    assert r.max_point_speed == pytest.approx(0.5 * r.rho)


@pytest.mark.parametrize("kind", ["bounce", "patrol", "small_patrol", "rotate"])
def test_closing_bound_is_conservative(kind):
    """``_mover_closing`` bounds every vertex's speed along -n over the interval (finite differences, many n)."""
    rng = np.random.default_rng(1)
    b = (0.0, 0.0, 6.0, 5.0)
    V = Polygon.box(0.8, 0.4, center=(3.0, 2.5)).vertices
    m = {
        "bounce": MovingObstacle.bounce(V, (2.9, -1.7)),
        "patrol": MovingObstacle.patrol(V, [(3.0, 2.5), (4.5, 2.5), (3.0, 3.7), (1.0, 1.0)], 1.3),
        # a loop of 0.8 at 1.3 units/s: intervals up to 0.6 s travel up to 0.78 of it, some from late in one side
        # back into it (regression: the first version then took that one side only)
        "small_patrol": MovingObstacle.patrol(V, [(3.0, 2.5), (3.2, 2.5), (3.2, 2.7), (3.0, 2.7)], 1.3),
        "rotate": MovingObstacle.rotate(V, (2.6, 2.4), -2.2),
    }[kind]
    pm = pack_moving([m], b)
    for _ in range(300):
        ta = float(rng.uniform(0.0, 10.0))
        tb = ta + float(rng.uniform(0.01, 0.6))
        a = rng.uniform(0, 2 * math.pi)
        nx, ny = math.cos(a), math.sin(a)
        bound = _mover_closing(pm.params, pm.waypoints, 0, ta, tb, nx, ny)
        taus = np.linspace(ta, tb, 41)
        for t0, t1 in zip(taus[:-1], taus[1:]):
            P0, P1 = m.polygon_at(float(t0), b), m.polygon_at(float(t1), b)
            rate = (-(P1 - P0) @ np.array([nx, ny])) / (t1 - t0)
            assert rate.max() <= bound + 1e-9, (kind, ta, tb, a, rate.max(), bound)
    # and the bound is not vacuous: for the direction of motion it equals the speed somewhere
    if kind not in ("rotate", "small_patrol"):
        x, y, _c, _s = _mover_pose(pm.params, pm.waypoints, 0, 0.0)
        x2, y2, _c, _s = _mover_pose(pm.params, pm.waypoints, 0, 0.01)
        d = np.array([x - x2, y - y2]) / math.hypot(x - x2, y - y2)
        assert _mover_closing(pm.params, pm.waypoints, 0, 0.0, 0.01, d[0], d[1]) == pytest.approx(m.max_point_speed)


# ----------------------------------------------------------------------------- the sweep
@pytest.mark.parametrize("offset", [-0.6, -0.3, -0.1, 0.0, 0.12, 0.35, 0.55, 0.8])
def test_head_on_at_full_speed_never_overlaps(offset):
    """Robot at 2 units/step into a 0.05-thick bar at 2 units/step: 4 units of relative motion per step."""
    dtau = 0.1
    bar = MovingObstacle.bounce(Polygon.box(0.05, 1.0, center=(5.0, offset)).vertices, (-20.0, 0.0))
    q = np.array([0.0, 0.0, 0.0])
    clk = np.zeros(1)
    hits = 0
    for _ in range(4):
        r = advance_moving(ROBOT, [], [bar], q, (2.0, 0.0, 0.0), dtau, clocks=clk)
        assert sampled_overlap(ROBOT, q, r.pose, r.t, [bar], clk, r.clocks, dtau, UNBOUNDED) is None
        assert r.clearance > 0.0
        hits += r.collided
        # the order along x is kept: the robot never passes the bar while their y ranges overlap
        if abs(offset) < 0.15 + 0.5:
            xb = bar.pose_at(float(r.clocks[0]))[0]
            assert r.pose[0] + 0.25 <= xb - 0.025 + 1e-12
        q, clk = r.pose, r.clocks
    if abs(offset) < 0.65:
        assert hits >= 1  # they meet, then rest in contact: the robot pushing, the bar blocked
    else:
        assert hits == 0 and q[0] > 5.0  # they miss each other: the robot passed the bar


def test_crossing_at_full_speed_never_overlaps():
    """A bar crosses the (turning) robot's path, both at 2 units per step, at several offsets along the path."""
    dtau = 0.1
    collided = 0
    for offset in (-1.2, -0.8, -0.4, -0.15, 0.0, 0.2, 0.45, 0.8, 1.2, 1.6):
        bar = MovingObstacle.bounce(Polygon.box(1.0, 0.05, center=(3.0 + offset, 4.0)).vertices, (0.0, -20.0))
        q = np.array([0.0, 0.0, 0.3])
        clk = np.zeros(1)
        hit = False
        for _ in range(4):
            r = advance_moving(ROBOT, [], [bar], q, (2.0 * math.cos(0.3), 2.0 * math.sin(0.3), 0.4), dtau, clocks=clk)
            assert sampled_overlap(ROBOT, q, r.pose, r.t, [bar], clk, r.clocks, dtau, UNBOUNDED) is None, offset
            hit |= r.collided
            q, clk = r.pose, r.clocks
        collided += hit
    assert 0 < collided < 10  # some offsets meet, some miss


def test_spinning_rod_against_a_resting_robot():
    """A 2-unit rod spinning at 30 rad/s (3 rad per step, tips at 30 units/s) never sweeps through a resting box."""
    dtau = 0.1
    rod = MovingObstacle.rotate(Polygon.box(2.0, 0.04, center=(0.0, 0.0)).vertices, (0.0, 0.0), 30.0)
    q = np.array([0.75, 0.4, 0.2])  # inside the rod's disc, clear of the rod at tau = 0
    clk = np.zeros(1)
    assert not naive.polygons_intersect(_placed(ROBOT.vertices, q), rod.polygon_at(0.0))
    hits = 0
    for _ in range(6):
        r = advance_moving(ROBOT, [], [rod], q, (0.0, 0.0, 0.0), dtau, clocks=clk)
        assert np.allclose(r.pose, q, rtol=0.0, atol=1e-12)  # at rest (the heading re-wrapped)
        assert sampled_overlap(ROBOT, q, r.pose, r.t, [rod], clk, r.clocks, dtau, UNBOUNDED, samples=2000) is None
        hits += r.collided
        clk = r.clocks
    assert hits == 6  # blocked by the robot: it waits against it and every step reports the collision
    assert 0.0 < clk[0] < 0.1  # it ran until it met the robot, then halted
    # the rod's tip at the halt: at distance about CONTACT_SKIN from the box
    assert naive.polygon_distance(_placed(ROBOT.vertices, q), rod.polygon_at(float(clk[0]))) < 1e-5


def test_robot_moving_away_frees_a_blocked_obstacle():
    dtau = 0.1
    bar = MovingObstacle.bounce(Polygon.box(0.05, 1.0, center=(2.0, 0.0)).vertices, (-5.0, 0.0))
    q, clk = np.zeros(3), np.zeros(1)
    for _ in range(5):  # the robot rests: the bar reaches it and waits
        r = advance_moving(ROBOT, [], [bar], q, (0.0, 0.0, 0.0), dtau, clocks=clk)
        q, clk = r.pose, r.clocks
    assert r.collided
    blocked = float(clk[0])
    r = advance_moving(ROBOT, [], [bar], q, (-1.0, 0.0, 0.0), dtau, clocks=clk)  # away faster than the bar (0.5/step)
    assert not r.collided and r.clocks[0] == pytest.approx(blocked + dtau)


def test_static_walls_still_stop_the_robot():
    wall = Polygon.box(0.01, 4.0, center=(1.0, 0.0))
    far = MovingObstacle.rotate(Polygon.box(0.4, 0.1, center=(0.0, 5.0)).vertices, (0.0, 5.0), 1.0)
    r = advance_moving(ROBOT, [wall], [far], (0, 0, 0), (3.0, 0.0, 0.0), 0.1)
    assert r.collided and r.pose[0] + 0.25 <= 1.0 - 0.005 and r.pose[0] > 0.7
    assert r.clocks[0] == pytest.approx(0.1)  # the far obstacle ran its whole step


# ----------------------------------------------------------------------------- validation
@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: MovingObstacle.bounce([(0, 0), (1, 0), (0, 1)], (1.0, math.nan)), r"velocity \(current value"),
        (lambda: MovingObstacle.bounce([(0, 0), (1, 0), (0, 1)], 3.0), r"velocity .* two finite numbers"),
        (lambda: MovingObstacle.patrol([(0, 0), (1, 0), (0, 1)], [(1, 1), (2, 2)], -0.5),
         r"speed \(current value: -0.5\) must be a positive"),
        (lambda: MovingObstacle.patrol([(0, 0), (1, 0), (0, 1)], [(1, 1), (2, 2)], 0.0), r"speed \(current value: 0.0\)"),
        (lambda: MovingObstacle.patrol([(0, 0), (1, 0), (0, 1)], [(1, 1)], 1.0), r"waypoints .* at least two"),
        (lambda: MovingObstacle.patrol([(0, 0), (1, 0), (0, 1)], [(1, 1), (1, 1), (2, 2)], 1.0), r"waypoint 0 equals waypoint 1"),
        (lambda: MovingObstacle.rotate([(0, 0), (1, 0), (0, 1)], (0, 0), math.inf), r"rate \(current value: inf\)"),
        (lambda: MovingObstacle.rotate([(0, 0), (1, 0), (0, 1)], (0, 0), True), r"rate \(current value: True\)"),
        (lambda: MovingObstacle.rotate([(0, 0), (1, 0)], (0, 0), 1.0), r"vertices .* is not a polygon"),
        (lambda: moving_from_dict({"kind": "spin", "vertices": []}), r"key 'kind' \(current value: 'spin'\) must be one of"),
        (lambda: moving_from_dict({"kind": "bounce", "vertices": [[0, 0], [1, 0], [0, 1]]}), r"missing: \['velocity'\]"),
        (lambda: moving_from_dict({"kind": "rotate", "vertices": [[0, 0], [1, 0], [0, 1]], "pivot": [0, 0], "rate": 1, "speed": 2}),
         r"unknown: \['speed'\]"),
        (lambda: moving_from_dict([1, 2]), r"must be a table"),
    ],
)
def test_bad_trajectories_raise_naming_the_value(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_world_checks_trajectories_inside_the_bounds():
    box = Polygon.box(0.5, 0.5, center=(1.0, 1.0)).vertices
    with pytest.raises(ValueError, match=r"'moving\[0\]': waypoint 1 .* outside the bounds"):
        World((), bounds=(0, 0, 5, 5), moving=[MovingObstacle.patrol(box, [(1, 1), (4.9, 1)], 1.0)])
    with pytest.raises(ValueError, match=r"'moving\[1\]': the disc swept about pivot"):
        World((), bounds=(0, 0, 5, 5), moving=[
            MovingObstacle.bounce(box, (1, 0)), MovingObstacle.rotate(Polygon.box(3, 0.1).vertices + 1.0, (1.0, 1.0), 1.0)])  # fmt: skip
    with pytest.raises(ValueError, match=r"'moving\[0\]' .* must lie inside the bounds"):
        World((), bounds=(0, 0, 5, 5), moving=[MovingObstacle.bounce(box - 1.0, (1, 0))])
    with pytest.raises(ValueError, match=r"key 'moving\[0\]': key 'kind'"):
        World.from_dict({"bounds": [0, 0, 5, 5], "moving": [{"kind": "fly"}]})
    with pytest.raises(ValueError, match=r"key 'moving' \(current value: 3\)"):
        World.from_dict({"bounds": [0, 0, 5, 5], "moving": 3})


@pytest.mark.parametrize("suffix", [".json", ".toml"])
def test_world_files_round_trip(tmp_path, suffix):
    w = World.layout("empty")
    w = World(w.obstacles, w.bounds, "triangle", "mine", moving=[
        MovingObstacle.bounce(Polygon.box(0.5, 0.5, center=(2.0, 2.0)).vertices, (0.5, -0.25)),
        MovingObstacle.patrol(Polygon.box(0.5, 0.3, center=(3.0, 3.0)).vertices, [(3, 3), (7, 3)], 0.8),
        MovingObstacle.rotate(Polygon.box(1.0, 0.1, center=(6.0, 6.0)).vertices, (6.0, 6.0), -1),
    ])  # fmt: skip
    p = w.save(tmp_path / f"w{suffix}")
    back = World.load(p)
    assert back == w and hash(back) == hash(w) and back.moving == w.moving
    assert pickle.loads(pickle.dumps(w)) == w
    if suffix == ".json":
        assert json.loads(p.read_text())["moving"][1]["kind"] == "patrol"
    # a static world's file and key are unchanged (no "moving" key)
    assert "moving" not in World.layout("cluttered").to_dict()


def test_env_argument_errors():
    with pytest.raises(ValueError, match=r"moving obstacles: NavigateEnv steps static worlds only"):
        NavigateEnv(world="dynamic")
    for kw, match in (
        ({"lidar_rays": 4}, r"lidar_rays \(current value: 4\) must be 0"),
        ({"observation_mode": "image"}, r"observation_mode \(current value: 'image'\) must be 'vector'"),
        ({"goal_conditioned": True}, r"goal_conditioned \(current value: True\) must be False"),
        ({"task_set": "benchmark"}, r"task_set \(current value: 'benchmark'\) must be None"),
    ):
        with pytest.raises(ValueError, match=match):
            NavigateDynamicEnv(world="dynamic", **kw)


def test_start_option_must_be_clear_of_the_swept_volume():
    env = NavigateDynamicEnv(world="dynamic")
    m = env.world.moving[3]  # the spinning rod about (5, 5): a start at its tip's reach is refused
    with pytest.raises(ValueError, match=r"start \(current value: \(5.0, 5.9, 0.0\)\) is not clear of the moving obstacles"):
        env.reset(seed=0, options={"start": (5.0, 5.9, 0.0)})
    assert m.rho < 0.9
    obs, _ = env.reset(seed=0)
    # the drawn start is certified: distance to every obstacle beyond its reach over 10 steps
    Rw = _placed(env.world.robot.vertices, env.pose)
    for mo, V in zip(env.world.moving, env.moving_obstacles()):
        assert naive.polygon_distance(Rw, V) > 10 * env.dt * mo.max_point_speed


# ----------------------------------------------------------------------------- the environment
def test_moving_obstacles_accessor_and_motion():
    env = gym.make(ENV_ID)
    env.reset(seed=1)
    u = env.unwrapped
    P0 = u.moving_obstacles()
    assert isinstance(P0, list) and len(P0) == 4 and all(p.shape == (4, 2) and p.dtype == np.float64 for p in P0)
    for p, mo in zip(P0, u.world.moving):
        assert np.allclose(p, mo.polygon)  # script time 0 at reset: where the world file puts them
    env.step(np.zeros(3, dtype=np.float32))
    P1 = u.moving_obstacles()
    for p0, p1, mo in zip(P0, P1, u.world.moving):
        moved = np.abs(p1 - p0).max()
        assert 0.0 < moved <= mo.max_point_speed * u.dt + 1e-12


def test_observation_relative_velocities():
    """A robot at rest beside the patrolling bar: the slot of the bar reports the bar's velocity, robot frame."""
    w = World((), bounds=(0, 0, 10, 10), robot="box", name="one", moving=[
        MovingObstacle.patrol(Polygon.box(0.6, 0.3, center=(3.0, 5.0)).vertices, [(3, 5), (8, 5)], 0.8)])  # fmt: skip
    env = NavigateDynamicEnv(world=w, k_nearest=5)
    obs, _ = env.reset(seed=0, options={"start": (3.0, 6.4, math.pi / 2), "goal": (1.0, 1.0)})
    slots = obs[8:].reshape(5, 5)
    vs = env._movers.vel_scale
    # nearest within 2 units: the bar (distance 1.5 - 0.15 - half the box's width) and the top wall?
    bar = [s for s in slots if s[0] < 1.0 and abs(s[3]) + abs(s[4]) > 0]
    assert len(bar) == 1
    # bar velocity (0.8, 0) world = (0, -0.8) in the frame of a robot heading +y
    assert bar[0][3] == pytest.approx(0.0, abs=1e-6) and bar[0][4] == pytest.approx(-0.8 / vs, rel=1e-6)
    assert bar[0][1] == pytest.approx(-1.0, abs=1e-6) and bar[0][2] == pytest.approx(0.0, abs=1e-6)  # straight behind the robot
    assert env.observation_space.contains(obs)


def test_random_steps_never_overlap():
    """4,000 random steps of NavigateDynamic-v0 (resets included): the robot never ends a step overlapping anything."""
    env = gym.make(ENV_ID)
    u = env.unwrapped
    env.reset(seed=11)
    env.action_space.seed(11)
    collisions = moving_hits = 0
    for _ in range(4000):
        clk0 = u.clocks
        _o, _r, te, tr, info = env.step(env.action_space.sample())
        q = u.pose
        assert not naive.robot_collides(u.world, q), q
        Rw = _placed(u.world.robot.vertices, q)
        for V in u.moving_obstacles():
            assert not naive.polygons_intersect(Rw, V)
        collisions += info["collided"]
        moving_hits += bool(np.any(u.clocks - clk0 < u.dt - 1e-12))
        assert info["min_clearance"] > 0.0
        if te or tr:
            env.reset()
    assert collisions > 0 and moving_hits > 0  # the test met both kinds of contact


def test_fast_env_sweep_judged_by_naive():
    """The env at 5x speed (robot 5 units/s, the obstacles' scripts as given): sampled continuous motion never overlaps."""
    env = NavigateDynamicEnv(world="dynamic", max_speed=5.0, max_turn_rate=6.0)
    env.reset(seed=3)
    env.action_space.seed(3)
    rng = np.random.default_rng(3)
    w = env.world
    for _ in range(300):
        q0, clk0 = env.pose, env.clocks
        a = np.clip(rng.normal(0.0, 1.0, 3), -1, 1).astype(np.float32)
        _o, _r, te, tr, info = env.step(a)
        q1, clk1 = env.pose, env.clocks
        t = float(env._out[6])
        dq = q1 - q0
        dq[2] = (dq[2] + math.pi) % (2 * math.pi) - math.pi
        assert sampled_overlap(w.robot, q0, q0 + dq, t, w.moving, clk0, clk1, env.dt, w.bounds, samples=60) is None
        if te or tr:
            env.reset()


def test_gymnasium_check_env():
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(gym.make(ENV_ID).unwrapped, skip_render_check=True)
    bad = [str(w.message) for w in caught if "skip_render_check" not in str(w.message)]
    assert not bad, bad


def test_sb3_check_env():
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(gym.make(ENV_ID).unwrapped, warn=True)
    bad = [str(w.message) for w in caught]
    assert not bad, bad


def test_registration_and_pickle():
    assert DYNAMIC_IDS == [ENV_ID]
    spec = gym.spec(ENV_ID)
    assert spec.entry_point == "polyworld.envs.dynamic:NavigateDynamicEnv"
    assert spec.vector_entry_point == "polyworld.envs.dynamic:NavigateDynamicVectorEnv"
    assert spec.max_episode_steps == 300
    env = gym.make(ENV_ID).unwrapped
    env.reset(seed=2)
    clone = pickle.loads(pickle.dumps(env))
    assert type(clone) is NavigateDynamicEnv and clone.world == env.world
    a, b = [], []
    for e, out in ((env, a), (clone, b)):
        e.reset(seed=5)
        for k in range(50):
            out.append(e.step(np.array([1.0, 0.2 * (k % 3), -0.5], dtype=np.float32))[0])
    assert all(np.array_equal(x, y) for x, y in zip(a, b))


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_single_equals_vector_bit_for_bit(mode):
    collided = 0

    def same_movers(t, i, venv, e, info):
        nonlocal collided
        assert isinstance(venv.unwrapped, NavigateDynamicVectorEnv)
        assert all(np.array_equal(p, q) for p, q in zip(venv.unwrapped.moving_obstacles(i), e.unwrapped.moving_obstacles())), (t, i)
        collided += bool(info.get("collided"))

    term, trunc = run_equivalence(ENV_ID, n=4, steps=700, seed=3, mode=mode, check=same_movers)
    assert term + trunc > 0 and collided > 0  # autoresets and contacts were exercised


def test_parallel_vector_kernel_equals_serial():
    a = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point", parallel=True)
    b = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point", parallel=False)
    for _, ra, rb in lockstep(a, b, seed=9, steps=200, action_seed=9):
        assert np.array_equal(ra[0], rb[0]) and np.array_equal(ra[1], rb[1])


def test_render_draws_the_moving_obstacles(tmp_path):
    from polyworld.view.render import COLORS, save_png

    env = gym.make(ENV_ID, render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(5):
        env.step(env.action_space.sample())
    frame = env.render()
    assert frame.ndim == 3 and frame.dtype == np.uint8
    hits = np.all(frame == np.array(COLORS["moving"], dtype=np.uint8), axis=-1)
    assert hits.sum() > 200  # four obstacles drawn in their colour
    save_png(frame, tmp_path / "dynamic.png")
    assert (tmp_path / "dynamic.png").stat().st_size > 1000
    venv = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="vector_entry_point", render_mode="rgb_array")
    venv.reset(seed=0)
    tile = venv.render()
    assert np.all(tile == np.array(COLORS["moving"], dtype=np.uint8), axis=-1).sum() > 200


def test_witnesses_include_moving_obstacles():
    env = NavigateDynamicEnv(world="dynamic", info_witnesses=True)
    _o, info = env.reset(seed=4)
    W = info["witnesses"]
    assert len(W) == env.k_nearest
    d = [float(np.hypot(*(b - a))) for a, b in W]
    assert d == sorted(d)
    Rw = _placed(env.world.robot.vertices, env.pose)
    dmov = min(naive.polygon_distance(Rw, V) for V in env.moving_obstacles())
    assert dmov <= d[-1]  # the nearest moving obstacle is among the k nearest (14 obstacles, k = 8) ...
    assert any(abs(x - dmov) < 1e-9 for x in d)  # ... and its pair is reported


@pytest.mark.parametrize("kw", [{"dynamics": "unicycle"}, {"action_type": "discrete"}])
def test_other_dynamics_and_actions_never_overlap(kw):
    env = NavigateDynamicEnv(world="dynamic", **kw)
    env.reset(seed=21)
    env.action_space.seed(21)
    for _ in range(400):
        _o, _r, te, tr, _info = env.step(env.action_space.sample())
        assert env.observation_space.contains(_o)
        Rw = _placed(env.world.robot.vertices, env.pose)
        assert not naive.robot_collides(env.world, env.pose)
        assert not any(naive.polygons_intersect(Rw, V) for V in env.moving_obstacles())
        if te or tr:
            env.reset()


def test_time_of_contact_of_two_moving_bodies():
    """Two bodies each on its own SE(2) line (the robot-robot building block), fast and spinning: never overlap before t."""
    from polyworld.errors import GeometryError
    from polyworld.sim.sweep import time_of_contact

    rng = np.random.default_rng(5)
    rod = Polygon.box(1.6, 0.04)
    met = 0
    for _ in range(40):
        qa = np.array([0.0, rng.uniform(-0.5, 0.5), rng.uniform(-3, 3)])
        qb = np.array([3.0, rng.uniform(-0.5, 0.5), rng.uniform(-3, 3)])
        da = np.array([rng.uniform(1.0, 3.0), rng.uniform(-0.5, 0.5), rng.uniform(-4, 4)])
        db = np.array([-rng.uniform(1.0, 3.0), rng.uniform(-0.5, 0.5), rng.uniform(-4, 4)])
        if naive.polygons_intersect(_placed(ROBOT.vertices, qa), _placed(rod.vertices, qb)):
            continue
        t, hit = time_of_contact(ROBOT, rod, qa, da, qb, db)
        for s in np.linspace(0.0, t, 300):
            assert not naive.polygons_intersect(_placed(ROBOT.vertices, qa + s * da), _placed(rod.vertices, qb + s * db))
        if hit:
            met += 1
            assert naive.polygon_distance(_placed(ROBOT.vertices, qa + t * da), _placed(rod.vertices, qb + t * db)) < 1e-3
        else:
            assert t == 1.0
    assert met > 10
    with pytest.raises(GeometryError, match="must be convex"):
        time_of_contact(Polygon([(0, 0), (2, 0), (2, 2), (1, 0.5), (0, 2)]), rod, (0, 0, 0), (1, 0, 0), (3, 0, 0), (0, 0, 0))
    with pytest.raises(GeometryError, match=r"delta_b \(current value"):
        time_of_contact(ROBOT, rod, (0, 0, 0), (1, 0, 0), (3, 0, 0), (0, math.nan, 0))
