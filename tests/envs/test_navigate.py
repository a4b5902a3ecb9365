"""Tests of the Navigate environments, parametrized over every registered ID.

Overlap, clearance and nearest-obstacle checks are made with tests/naive.py (edge by
edge, plain Python), independently of the kernels under test.
"""

from __future__ import annotations

import math
import pickle
import warnings

import gymnasium as gym
import naive
import numpy as np
import pytest

import polyworld  # noqa: F401  (registers the IDs)
from polyworld._registration import ENV_IDS
from polyworld.envs.navigate import DISCRETE_ACTIONS, ArgumentError, NavigateEnv
from polyworld.geometry.lidar import _cast_rays, cast_rays, ray_angles
from polyworld.geometry.polygon import Polygon
from polyworld.sim.world import World

#: Warnings tolerated from the checkers, each with the reason.
ALLOWED_WARNINGS = (
    # gymnasium's checker asks for render_mode-specific checks we skip (render is
    # tested separately below with render_mode="rgb_array")
    "skip_render_check",
    # the checkers record every warning ("always"), Gymnasium's "out of date" of a v0 kept beside its v1 too
    "is out of date. You should consider upgrading to version `v1`",
)


def _allowed(w) -> bool:
    return any(a in str(w.message) for a in ALLOWED_WARNINGS)


def rollout(env, seed, n, actions_seed=None):
    """Observations, rewards, flags and infos of ``n`` random steps (reset at episode ends)."""
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed if actions_seed is None else actions_seed)
    out = [(obs, 0.0, False, False, info)]
    for _ in range(n):
        o, r, te, tr, inf = env.step(env.action_space.sample())
        out.append((o, r, te, tr, inf))
        if te or tr:
            o, inf = env.reset()
            out.append((o, 0.0, False, False, inf))
    return out


def same(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and np.array_equal(a, b)
    if isinstance(a, float) and math.isnan(a):
        return isinstance(b, float) and math.isnan(b)
    return a == b


def robot_overlaps(world: World, pose) -> bool:
    """The robot at ``pose`` meets an obstacle or wall (naive, with a bounding-box prefilter)."""
    V = naive.transform(world.robot.vertices, pose)
    lo, hi = V.min(axis=0), V.max(axis=0)
    for O in world.all_obstacles:
        b = O.bounds
        if b[0] > hi[0] or b[2] < lo[0] or b[1] > hi[1] or b[3] < lo[1]:
            continue
        if naive.polygons_intersect(V, np.asarray(O.vertices)):
            return True
    return False


# ----------------------------------------------------------------------------- checkers
def _gymnasium_check(env):
    from gymnasium.utils.env_checker import check_env

    check_env(env, skip_render_check=True)


def _sb3_check(env):
    from stable_baselines3.common.env_checker import check_env

    check_env(env, warn=True)


@pytest.mark.parametrize("checker", [_gymnasium_check, _sb3_check], ids=["gymnasium", "sb3"])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_check_env(env_id, checker):
    """Gymnasium's and stable-baselines3's checkers pass, with no warning outside ALLOWED_WARNINGS."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        checker(gym.make(env_id).unwrapped)
    bad = [str(w.message) for w in caught if not _allowed(w)]
    assert not bad, bad


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_same_seed_same_rollout(env_id):
    a = rollout(gym.make(env_id), 7, 120)
    b = rollout(gym.make(env_id), 7, 120)
    assert same(a, b)
    c = rollout(gym.make(env_id), 8, 120)
    assert not same(a[0][0], c[0][0])  # another seed, another task


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_pickle_round_trip(env_id):
    env = gym.make(env_id).unwrapped
    rollout(env, 3, 20)
    clone = pickle.loads(pickle.dumps(env))
    assert type(clone) is type(env) and clone.world == env.world
    assert same(rollout(env, 5, 60), rollout(clone, 5, 60))


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_observations_inside_space(env_id):
    env = gym.make(env_id)
    space = env.observation_space
    for o, *_ in rollout(env, 11, 300):
        assert space.contains(o), o
    # the expert drives near obstacles and reaches goals: other corners of the space
    obs, _ = env.reset(seed=12)
    for _ in range(150):
        obs, _, te, tr, _ = env.step(env.unwrapped.expert_action())
        assert space.contains(obs)
        if te or tr:
            obs, _ = env.reset()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_expert_reaches_the_goal(env_id):
    """The scripted expert follows the planner's certified path (the piano included)."""
    env = gym.make(env_id)
    wins = 0
    for ep in range(4):
        env.reset(seed=100 + ep)
        start = env.unwrapped.pose[:2]
        for _ in range(env.spec.max_episode_steps):
            _, _, te, tr, info = env.step(env.unwrapped.expert_action())
            if te or tr:
                break
        wins += info["is_success"]
        # No path to the goal's disc is shorter than the straight line to it.  (The
        # planner's shortest_path_length is an upper estimate (lattice A* plus
        # shortcuts): a driven path may beat it.)
        line = float(np.hypot(*(env.unwrapped.goal - start)))
        if info["is_success"]:
            assert info["path_length"] >= line - env.unwrapped.success_radius - 1e-9
    assert wins >= 3


# ----------------------------------------------------------------------------- collisions
@pytest.mark.slow
def test_100k_random_steps_never_overlap():
    """After every one of 100,000 random steps across the IDs, the robot overlaps nothing."""
    per = 100_000 // len(ENV_IDS) + 1
    total = 0
    for k, env_id in enumerate(ENV_IDS):
        env = gym.make(env_id)
        world = env.unwrapped.world
        env.reset(seed=1000 + k)
        env.action_space.seed(1000 + k)
        collisions = 0
        for _ in range(per):
            _, _, te, tr, info = env.step(env.action_space.sample())
            collisions += info["collided"]
            assert not robot_overlaps(world, env.unwrapped.pose), (env_id, env.unwrapped.pose)
            total += 1
            if te or tr:
                env.reset()
        assert collisions > 0  # random driving does hit things: the check was exercised
    assert total >= 100_000


WALL = 0.005


def thin_wall_world(robot="box"):
    return World([Polygon.box(WALL, 8.0, center=(5.0, 5.0))], robot=robot, name="thin wall")


@pytest.mark.parametrize("dynamics, action_type", [("holonomic", "continuous"), ("unicycle", "continuous"),
                                                   ("holonomic", "discrete"), ("unicycle", "discrete")])  # fmt: skip
@pytest.mark.parametrize("robot", ["box", "rod", "lshape"])
def test_thin_wall_at_full_speed(dynamics, action_type, robot):
    """Driven at full speed into a wall 0.005 thick, the robot never ends on the far side or in it."""
    env = NavigateEnv(world=thin_wall_world(robot), dynamics=dynamics, action_type=action_type, max_speed=5.0)
    for y0, th in [(5.0, 0.0), (3.0, 0.4), (7.0, -0.6)]:
        env.reset(seed=0, options={"start": (3.5, y0, th), "goal": (8.0, 5.0)})
        if action_type == "continuous":
            a = np.ones(env.action_space.shape, dtype=np.float32)
            if dynamics == "holonomic":
                a[1] = 0.0
        else:
            a = [n for n, _ in DISCRETE_ACTIONS[dynamics]].index("forward + rotate left")
        hits = 0
        for _ in range(60):
            _, _, te, _, info = env.step(a)
            hits += info["collided"]
            x = env.unwrapped.pose[0]
            assert x < 5.0, "the reference point crossed the wall"
            assert not robot_overlaps(env.world, env.pose)
            assert info["min_clearance"] > 0.0
            assert not te
        assert hits > 0


def test_collision_stops_and_penalizes():
    env = NavigateEnv(world=thin_wall_world(), collision_penalty=2.5, clearance_weight=0.0, time_penalty=0.0)
    env.reset(seed=0, options={"start": (4.5, 5.0, 0.0), "goal": (8.0, 5.0)})
    rewards, poses = [], []
    for _ in range(10):
        obs, r, te, _, info = env.step(np.array([1.0, 0.0, 0.0]))
        rewards.append(r)
        poses.append(env.pose)
        if info["collided"]:
            break
    assert info["collided"] and not te
    assert np.all(obs[5:8] == 0.0)  # at rest after a collision
    assert info["min_clearance"] < 1e-5
    # pushing on changes nothing and costs the penalty each time
    obs2, r2, _, _, info2 = env.step(np.array([1.0, 0.0, 0.0]))
    assert info2["collided"] and np.allclose(env.pose, poses[-1], atol=1e-9)
    # standing still: gamma Phi - Phi = (1 - gamma) w d (the shaping's discount drift), minus the penalty
    d = float(np.hypot(*(env.goal - env.pose[:2])))
    assert math.isclose(r2, -2.5 + (1 - 0.99) * env.weights["progress_weight"] * d, abs_tol=1e-9)
    # backing off works
    _, _, _, _, info3 = env.step(np.array([-1.0, 0.0, 0.0]))
    assert not info3["collided"]
    # terminate_on_collision ends the episode instead
    env = NavigateEnv(world=thin_wall_world(), terminate_on_collision=True)
    env.reset(seed=0, options={"start": (4.5, 5.0, 0.0), "goal": (8.0, 5.0)})
    for _ in range(10):
        _, _, te, _, info = env.step(np.array([1.0, 0.0, 0.0]))
        if te:
            break
    assert te and info["collided"] and not info["is_success"]
    with pytest.raises(gym.error.ResetNeeded):
        env.step(np.array([1.0, 0.0, 0.0]))


# ----------------------------------------------------------------------------- content
def test_observation_content_against_naive():
    env = NavigateEnv(world="cluttered", k_nearest=5, lidar_rays=12)
    env.reset(seed=4)
    world = env.world
    for t in range(40):
        obs, _, te, tr, info = env.step(env.expert_action() if t % 2 else env.action_space.sample())
        x, y, th = env.pose
        g = env.goal
        c, s = math.cos(th), math.sin(th)
        local = np.array([c * (g[0] - x) + s * (g[1] - y), -s * (g[0] - x) + c * (g[1] - y)])
        D = env._goal_scale
        assert np.allclose(obs[:2], local / D, atol=1e-6)
        assert np.allclose(obs[2:4], local / np.linalg.norm(local), atol=1e-6)
        V = naive.transform(world.robot.vertices, env.pose)
        d = sorted(naive.polygon_distance(V, np.asarray(O.vertices)) for O in world.all_obstacles)
        # min_clearance is exact up to max(sensor_range, clearance_margin) and capped there
        assert math.isclose(info["min_clearance"], min(d[0], env.sensor_range), abs_tol=1e-9)
        assert math.isclose(info["cost"], max(0.0, 0.2 - d[0]), abs_tol=1e-9)
        assert math.isclose(obs[4], min(1.0, np.linalg.norm(local) / env.sensor_range), abs_tol=1e-6)
        k = obs[8 : 8 + 15].reshape(5, 3)
        assert np.allclose(k[:, 0], np.minimum(np.array(d[:5]) / env.sensor_range, 1.0), atol=1e-6)
        # sensed obstacles (within sensor_range) have a unit direction; the others are (1, 0, 0)
        sensed = np.array(d[:5]) < env.sensor_range - 1e-9
        far = np.array(d[:5]) > env.sensor_range + 1e-9
        assert np.allclose(np.hypot(k[sensed, 1], k[sensed, 2]), 1.0, atol=1e-6)
        assert np.all(k[far] == [1.0, 0.0, 0.0])
        ranges = cast_rays(world.all_obstacles, env.pose, ray_angles(12), env.lidar_range)
        assert np.allclose(obs[23:], ranges / env.lidar_range, atol=1e-6)
        # the env's culled lidar equals the brute force over every edge, bit for bit
        brute = np.empty(12)
        _cast_rays(env._W, env._woff, x, y, th, ray_angles(12), env.lidar_range, brute)
        np.testing.assert_array_equal(obs[23:], (brute / env.lidar_range).astype(np.float32))
        if te or tr:
            break


def test_fewer_obstacles_than_k_pads():
    env = NavigateEnv(world="empty", k_nearest=6)
    obs, _ = env.reset(seed=0)
    k = obs[8:].reshape(6, 3)
    assert np.all(k[4:] == [1.0, 0.0, 0.0])  # 4 walls only
    assert np.all(k[:4, 0] <= 1.0)


def test_shaping_telescopes():
    """With gamma = 1 and no other terms, the rewards sum to Phi(s_T) - Phi(s_0)."""
    kw = dict(gamma=1.0, clearance_weight=0.0, collision_penalty=0.0, success_bonus=0.0, time_penalty=0.0)
    for world, geodesic in [("cluttered", False), ("maze", True)]:
        env = NavigateEnv(world=world, **kw)
        assert env._geodesic == geodesic
        env.reset(seed=1)
        phi0 = env._state[7]
        if not geodesic:  # Phi = -|goal - p|
            assert math.isclose(phi0, -float(np.hypot(*(env.goal - env.pose[:2]))), rel_tol=1e-12)
        total = 0.0
        for _ in range(80):
            _, r, te, tr, info = env.step(env.expert_action())
            total += r
            if te:
                break
        phiT = 0.0 if info["is_success"] else env._state[7]
        assert math.isclose(total, phiT - phi0, abs_tol=1e-9)


@pytest.mark.parametrize("world, robot", [("maze", None), ("corridor", None), ("piano", "rod")])
def test_geodesic_potential_is_the_goal_cell_field(world, robot):
    """Phi is minus the goal cell's table field, which agrees with the fine planner's geodesic."""
    env = NavigateEnv(world=world, robot=robot)
    T = env.task_tables
    for seed in range(4):
        env.reset(seed=seed)
        row = int(env._state[11])
        assert row == T.row_of(*env.goal) and row >= 0
        v = T.field_value(row, env.pose)
        assert env._state[7] == -v
        f = env.planner.distance_field(env._goal_pose)
        fine = f.value(env.pose)
        # the goal cell is h = 0.25 across and the coarse lattice has 8 headings
        assert abs(v - fine) <= 0.05 * fine + 0.3, (seed, v, fine)
        euclid = float(np.hypot(*(env.goal - env.pose[:2])))
        assert v >= euclid - 2 * T.lattice.resolution  # a geodesic is never (much) shorter than the straight line


def test_success_and_bonus():
    env = NavigateEnv(world="empty", success_bonus=7.0, clearance_weight=0.0)
    env.reset(seed=0, options={"start": (5.0, 5.0, 0.0), "goal": (5.35, 5.0)})
    _, r, te, _, info = env.step(np.array([1.0, 0.0, 0.0]))
    assert te and info["is_success"]
    assert math.isclose(r, 7.0 + 0.35, abs_tol=1e-9)  # gamma * 0 - Phi(s) + bonus


def test_reset_options():
    env = NavigateEnv(world="cluttered")
    obs, info = env.reset(seed=0)
    assert "shortest_path_length" not in info  # a drawn task: planned only when asked for
    length = env.shortest_path_length()
    assert length >= float(np.hypot(*(env.goal - env.pose[:2]))) - 1e-9
    start, goal = env.pose, env._goal_pose
    assert env.step(np.zeros(3))[4]["shortest_path_length"] == length  # known for the rest of the episode
    obs2, info2 = env.reset(seed=0, options={"start": start, "goal": goal})  # the same task, planned at reset
    assert np.allclose(obs, obs2) and math.isclose(length, info2["shortest_path_length"], rel_tol=1e-9)
    with pytest.raises(ValueError, match="contact"):
        env.reset(options={"start": (0.0, 0.0, 0.0)})  # against the wall corner
    with pytest.raises(ValueError, match="bounds"):
        env.reset(options={"goal": (20.0, 5.0)})
    with pytest.raises(ValueError, match=r"must be a finite pose"):
        env.reset(options={"start": (1.0, np.nan, 0.0)})
    with pytest.raises(ValueError, match=r"\['goal', 'start'\]"):
        env.reset(options={"begin": (1, 1, 0)})


# ----------------------------------------------------------------------------- bad input
def test_action_validation_and_clipping():
    env = gym.make("polyworld/Navigate-v0")
    env.reset(seed=0)
    for bad in ([np.nan, 0, 0], [0, np.inf, 0], [0, 0, -np.inf]):
        with pytest.raises(ValueError, match="action"):
            env.step(np.array(bad, dtype=np.float32))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(2, dtype=np.float32))
    # an action outside the box is clipped: same as the clipped one
    a = rollout(gym.make("polyworld/Navigate-v0"), 1, 0)
    e1, e2 = gym.make("polyworld/Navigate-v0").unwrapped, gym.make("polyworld/Navigate-v0").unwrapped
    e1.reset(seed=1)
    e2.reset(seed=1)
    big = np.array([3.0, -7.0, 2.0])
    assert same(e1.step(big), e2.step(np.clip(big, -1, 1)))
    assert a
    d = gym.make("polyworld/NavigateDiscrete-v0").unwrapped
    d.reset(seed=0)
    for bad in (9, -1, 1.5, "forward"):
        with pytest.raises(ValueError, match="action"):
            d.step(bad)
    d.step(np.int64(3))


def test_step_before_reset_raises():
    env = NavigateEnv(world="empty")
    with pytest.raises(gym.error.ResetNeeded):
        env.step(np.zeros(3))
    with pytest.raises(gym.error.ResetNeeded):
        env.expert_action()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(world="labyrinth"), r"'labyrinth'.*\['empty', 'cluttered', 'corridor', 'maze', 'piano'\]"),
        (dict(robot="hexapod"), r"hexapod"),
        (dict(dynamics="ackermann"), r"'ackermann'.*\['holonomic', 'unicycle'\]"),
        (dict(action_type="binary"), r"'binary'.*\['continuous', 'discrete'\]"),
        (dict(shaping="manhattan"), r"'manhattan'.*\['auto', 'euclidean', 'geodesic'\]"),
        (dict(render_mode="ascii"), r"'ascii'.*\['human', 'rgb_array'\]"),
        (dict(k_nearest=-1), r"k_nearest \(current value: -1\)"),
        (dict(lidar_rays=2.5), r"lidar_rays \(current value: 2.5\)"),
        (dict(dt=0.0), r"dt \(current value: 0.0\)"),
        (dict(max_speed=math.nan), r"max_speed"),
        (dict(gamma=1.5), r"gamma \(current value: 1.5\)"),
        (dict(collision_penalty=-1.0), r"collision_penalty"),
        (dict(max_goal_distance=1.0), r"max_goal_distance"),
    ],
)
def test_bad_arguments_name_value_and_choices(kwargs, match):
    with pytest.raises(ValueError, match=match):
        NavigateEnv(**kwargs)


def test_unknown_argument_names_it_and_the_choices():
    with pytest.raises(ArgumentError, match=r"'speed'.*accepts \[.*'max_speed'") as e:
        gym.make("polyworld/Navigate-v0", speed=2.0)
    assert isinstance(e.value, TypeError) and isinstance(e.value, ValueError)


# ----------------------------------------------------------------------------- variants
def test_goal_conditioned_compute_reward_matches_steps():
    env = gym.make("polyworld/NavigateGoal-v0")
    u = env.unwrapped
    obs, _ = env.reset(seed=3)
    assert set(obs) == {"observation", "achieved_goal", "desired_goal"}
    AG, DG, R, INFO = [], [], [], []
    for t in range(200):
        obs, r, te, tr, info = env.step(u.expert_action() if t % 3 else env.action_space.sample())
        AG.append(obs["achieved_goal"])
        DG.append(obs["desired_goal"])
        R.append(r)
        INFO.append(info)
        assert r == u.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)
        if te or tr:
            break
    assert INFO[-1]["is_success"] and R[-1] == 0.0
    batch = u.compute_reward(np.array(AG), np.array(DG), np.array(INFO))
    assert batch.shape == (len(R),) and np.array_equal(batch, np.array(R))
    # relabelled goals (HER): reaching the achieved goal gives 0
    assert np.all(u.compute_reward(np.array(AG), np.array(AG), None) == 0.0)


def test_goal_conditioned_works_with_her():
    from stable_baselines3 import SAC, HerReplayBuffer

    env = gym.make("polyworld/NavigateGoal-v0", max_episode_steps=40)
    model = SAC("MultiInputPolicy", env, replay_buffer_class=HerReplayBuffer, learning_starts=100, buffer_size=500,
                batch_size=16, policy_kwargs=dict(net_arch=[16]), seed=0)  # fmt: skip
    model.learn(160)
    assert model.replay_buffer.size() > 0


def test_discrete_and_unicycle_spaces():
    assert gym.make("polyworld/NavigateDiscrete-v0").action_space == gym.spaces.Discrete(9)
    assert NavigateEnv(dynamics="unicycle", action_type="discrete").action_space == gym.spaces.Discrete(7)
    u = NavigateEnv(dynamics="unicycle")
    assert u.action_space.shape == (2,)
    u.reset(seed=0)
    for _ in range(20):
        obs, *_ = u.step(u.action_space.sample())
        assert obs[6] == 0.0  # no sideways velocity


def test_render_rgb_array_and_cobstacles():
    env = gym.make("polyworld/Navigate-v0", render_mode="rgb_array", render_cobstacles=True)
    env.reset(seed=0)
    for _ in range(3):
        env.step(env.action_space.sample())
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert env.unwrapped.metadata["render_fps"] > 0
    env.close()
    plain = NavigateEnv(world="empty")
    plain.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert plain.render() is None


def test_info_witnesses():
    env = NavigateEnv(world="cluttered", info_witnesses=True, k_nearest=3)
    _, info = env.reset(seed=0)
    W = info["witnesses"]
    assert len(W) == 3
    d = [float(np.linalg.norm(b - a)) for a, b in W]
    assert d == sorted(d) and math.isclose(d[0], info["min_clearance"], rel_tol=1e-9)


def test_pymunk_check_mode():
    env = NavigateEnv(world="cluttered", check_pymunk=True)
    env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(200):
        _, _, te, tr, _ = env.step(env.action_space.sample())
        if te or tr:
            env.reset()
    # a disagreement raises: claim a small positive distance for a pose that overlaps
    env.reset(seed=0)
    O = env.world.obstacles[0]
    cx, cy = O.centroid
    env._state[:3] = (cx, cy, 0.0)
    from polyworld.envs._kernels import _sense_cutoff
    from polyworld.sim.motion import _pair_distances_near, _place

    _place(env._R, cx, cy, 0.0, env._RW)
    # the cache's slots at the new pose (the parts near it), then a small positive distance claimed for all
    _pair_distances_near((env._R, env._roff, env._radius), (env._W, env._woff, env._wb, env._grid, env._grid_cells), cx, cy,
                         _sense_cutoff(env._params), (env._cache, env._near, env._RW))  # fmt: skip
    assert env._near[0] > 0
    env._cache[:, 0] = 1e-3
    with pytest.raises(AssertionError, match="pymunk"):
        env._check_pymunk()


def test_render_human_mode():
    """render_mode="human" draws to a window (SDL dummy driver in tests) and returns None."""
    env = gym.make("polyworld/NavigatePiano-v0", render_mode="human")
    env.reset(seed=0)
    for _ in range(3):
        env.step(env.unwrapped.expert_action())
    assert env.render() is None
    env.close()


def test_discrete_action_accepts_zero_d_array():
    """SB3's predict returns a 0-d integer array: the same step as the plain integer."""
    a = gym.make("polyworld/NavigateDiscrete-v0")
    b = gym.make("polyworld/NavigateDiscrete-v0")
    a.reset(seed=3)
    b.reset(seed=3)
    for act in (6, 1, 3, 0):
        oa = a.step(np.array(act))[0]
        ob = b.step(act)[0]
        assert np.array_equal(oa, ob)
    with pytest.raises(ValueError, match="must be an integer in"):
        a.step(np.array(9))


def test_the_signature_is_the_one_list_of_arguments():
    """ARGUMENTS comes from the signature; the docstring's table, pickling and the
    goal-conditioned subclass all follow it."""
    import pickle
    import re

    from polyworld.envs.navigate import ARGUMENTS, NavigateEnv, NavigateGoalEnv

    doc = NavigateEnv.__doc__
    table = doc[doc.index("| Parameter |"):]
    rows = re.findall(r"^\s*\| `(\w+)` \|", table, flags=re.M)
    assert tuple(rows[: len(ARGUMENTS)]) == ARGUMENTS
    pos = ["empty", None, 0, "holonomic", "continuous", 8, 0, True]  # goal_conditioned passed by position
    assert list(ARGUMENTS[: len(pos)])[-1] == "goal_conditioned"
    env = NavigateEnv(*pos)
    assert type(env) is NavigateGoalEnv and env.goal_conditioned
    back = pickle.loads(pickle.dumps(NavigateEnv(world="empty", max_speed=0.5, goal_conditioned=True)))
    assert type(back) is NavigateGoalEnv and back.max_speed == 0.5
    with pytest.raises(ValueError, match=r"max_speed \(current value: -1\) must be a positive finite number"):
        NavigateEnv(world="empty", max_speed=-1)
