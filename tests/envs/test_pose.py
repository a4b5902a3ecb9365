"""The pose observation (``observe_pose=True``) and the ``-v1`` IDs that observe it."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from rollouts import run_equivalence  # tests/ is on sys.path (tests/conftest.py)

import polyworld  # noqa: F401  (registers the IDs)
from polyworld._registration import CONFIGS
from polyworld.envs.dynamic import NavigateDynamicEnv
from polyworld.envs.navigate import NavigateEnv
from polyworld.envs.vector import NavigateVectorEnv
from polyworld.sim.world import World

#: a world with no obstacles whose bounds are neither square nor at the origin: centre (2, 3), half sides (4, 2)
BOUNDS = (-2.0, 1.0, 6.0, 5.0)


def _world(robot="box"):
    return World((), bounds=BOUNDS, robot=robot)


def test_pose_entries_by_hand():
    """x, y mapped from the bounds onto [-1, 1], then cos and sin of the heading, after the other entries."""
    env = NavigateEnv(world=_world(), observe_pose=True)
    plain = NavigateEnv(world=_world())
    task = {"start": (0.0, 4.0, 2.5), "goal": (4.0, 2.0)}
    obs, _ = env.reset(seed=0, options=task)
    ref, _ = plain.reset(seed=0, options=task)
    assert obs.shape == (ref.shape[0] + 4,) == env.observation_space.shape
    # (0 - 2) / 4 = -0.5 and (4 - 3) / 2 = 0.5
    np.testing.assert_array_equal(obs[-4:], np.array([-0.5, 0.5, math.cos(2.5), math.sin(2.5)], dtype=np.float32))
    np.testing.assert_array_equal(obs[:-4], ref)
    rng = np.random.default_rng(0)
    for _ in range(60):  # every step: the pose of the state, and the other entries as without the flag
        a = rng.uniform(-1.0, 1.0, size=3).astype(np.float32)
        obs, *_ = env.step(a)
        ref, *_ = plain.step(a)
        x, y, th = env.unwrapped.pose
        want = np.array([(x - 2.0) / 4.0, (y - 3.0) / 2.0, math.cos(th), math.sin(th)], dtype=np.float32)
        np.testing.assert_allclose(obs[-4:], want, rtol=0, atol=1e-6)
        np.testing.assert_array_equal(obs[:-4], ref)
        assert env.observation_space.contains(obs)


def test_pose_is_clipped_when_the_reference_point_leaves_the_bounds():
    """A robot ahead of its reference point can stand with that point outside the bounds: x is clipped to -1."""
    robot = [(1.0, -0.1), (1.4, -0.1), (1.4, 0.1), (1.0, 0.1)]
    env = NavigateEnv(world=_world(robot), observe_pose=True)
    obs, _ = env.reset(seed=0, options={"start": (-2.5, 3.0, 0.0), "goal": (4.0, 3.0)})
    np.testing.assert_array_equal(obs[-4:], np.array([-1.0, 0.0, 1.0, 0.0], dtype=np.float32))
    assert env.observation_space.contains(obs)


def test_observation_space_bounds_of_the_pose():
    env = NavigateEnv(world="cluttered", observe_pose=True, lidar_rays=4)
    plain = NavigateEnv(world="cluttered", lidar_rays=4)
    sp, ref = env.observation_space, plain.observation_space
    np.testing.assert_array_equal(sp.low[:-4], ref.low)
    np.testing.assert_array_equal(sp.high[:-4], ref.high)
    np.testing.assert_array_equal(sp.low[-4:], -np.ones(4, dtype=np.float32))
    np.testing.assert_array_equal(sp.high[-4:], np.ones(4, dtype=np.float32))
    obs, _ = env.reset(seed=1)
    assert sp.contains(obs)
    gc = NavigateEnv(world="cluttered", observe_pose=True, goal_conditioned=True)
    assert gc.observation_space["observation"].shape == (2 + 3 + 3 * 8 + 4,)


@pytest.mark.parametrize("bad", [1, 0, "yes", None, 1.0, np.float64(0.0), [True]])
def test_bad_observe_pose_names_the_value(bad):
    with pytest.raises(ValueError, match=r"observe_pose \(current value: .*\) must be True or False"):
        NavigateEnv(world="empty", observe_pose=bad)
    with pytest.raises(ValueError, match="observe_pose"):
        NavigateVectorEnv(num_envs=2, world="empty", observe_pose=bad)


def test_numpy_bool_is_accepted_and_the_vector_env_reports_the_flag():
    assert NavigateEnv(world="empty", observe_pose=np.bool_(True)).observe_pose is True
    venv = NavigateVectorEnv(num_envs=2, world="empty", observe_pose=True)
    assert venv.observe_pose is True and venv.single_observation_space.shape == (5 + 3 + 3 * 8 + 4,)


def test_dynamic_env_refuses_the_pose():
    with pytest.raises(ValueError, match=r"observe_pose \(current value: True\) must be False in NavigateDynamicEnv"):
        NavigateDynamicEnv(world="dynamic", observe_pose=True)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_vector_equals_single_with_the_pose(mode):
    term, trunc = run_equivalence(
        "polyworld/Navigate-v0", steps=600, mode=mode, observe_pose=True, success_radius=2.2, terminate_on_collision=True
    )
    assert term >= 10


@pytest.mark.parametrize("env_id", ["polyworld/NavigateCorridor-v1", "polyworld/NavigateMaze-v1"])
def test_v1_ids_observe_the_pose_and_v0_does_not(env_id):
    v0 = env_id.replace("-v1", "-v0")
    kw1, steps1 = CONFIGS[env_id]
    kw0, steps0 = CONFIGS[v0]
    assert kw1 == dict(kw0, observe_pose=True) and steps1 == steps0
    e1, e0 = gym.make(env_id), gym.make(v0)
    assert e1.observation_space.shape[0] == e0.observation_space.shape[0] + 4
    assert e1.unwrapped.observe_pose and not e0.unwrapped.observe_pose
    o1, _ = e1.reset(seed=5)
    o0, _ = e0.reset(seed=5)  # the same task: the v0 entries agree, the pose is the state's
    np.testing.assert_array_equal(o1[:-4], o0)
    x, y, th = e1.unwrapped.pose
    b = e1.unwrapped.world.bounds
    u = (x - 0.5 * (b[0] + b[2])) / (0.5 * (b[2] - b[0]))
    v = (y - 0.5 * (b[1] + b[3])) / (0.5 * (b[3] - b[1]))
    np.testing.assert_allclose(o1[-4:], [u, v, math.cos(th), math.sin(th)], rtol=0, atol=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("env_id", ["polyworld/NavigateCorridor-v1", "polyworld/NavigateMaze-v1"])
def test_vector_equals_single_on_the_v1_ids(env_id):
    term, trunc = run_equivalence(env_id, n=3, steps=600, success_radius=1.5)
    assert term + trunc >= 3


def test_level_families_observe_each_level_in_its_bounds():
    """The level environments take the flag too: each level's pose in its own bounds, vector == single bit for bit."""
    from polyworld.envs.levels import NavigateLevelsEnv

    env = NavigateLevelsEnv(family="clutter", observe_pose=True)
    obs, _ = env.reset(seed=0)
    x, y, th = env.pose
    b = env.world.bounds
    want = [(x - 0.5 * (b[0] + b[2])) / (0.5 * (b[2] - b[0])), (y - 0.5 * (b[1] + b[3])) / (0.5 * (b[3] - b[1])),
            math.cos(th), math.sin(th)]
    np.testing.assert_allclose(obs[-4:], want, rtol=0, atol=1e-6)
    venv = gym.make_vec("polyworld/NavigateLevels-v0", num_envs=2, vectorization_mode="vector_entry_point", observe_pose=True)
    single = gym.make("polyworld/NavigateLevels-v0", observe_pose=True)
    vo, _ = venv.reset(seed=0)
    so, _ = single.reset(seed=0)
    assert vo.shape == (2, so.shape[0]) and np.array_equal(vo[0], so)
    rng = np.random.default_rng(0)
    for _ in range(100):
        a = rng.uniform(-1.0, 1.0, (2, 3)).astype(np.float32)
        vo, vr, vte, vtr, _ = venv.step(a)
        so, sr, ste, st, _ = single.step(a[0])
        assert np.array_equal(vo[0], so) and vr[0] == sr and (vte[0], vtr[0]) == (ste, st)
        if ste or st:
            break
