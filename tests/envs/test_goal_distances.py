"""Tests of ``set_goal_distances``: the straight-line start-goal distance bounds of drawn
tasks changed after construction (the knob of agents/train.py's goal curriculum), on the
single, the vector and the moving-obstacle environments.

The reference is construction: bounds set later must give the tasks that an environment
built with those bounds gives, bit for bit, from the same seed.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import polyworld  # noqa: F401  (registers the IDs)
from polyworld.errors import InfeasibleError


def _dist(pose, goal) -> float:
    return math.hypot(float(pose[0] - goal[0]), float(pose[1] - goal[1]))


@pytest.mark.parametrize("env_id", ["polyworld/NavigateMaze-v0", "polyworld/NavigateDynamic-v0"])
def test_single_env_later_bounds_draw_what_construction_draws(env_id):
    late = gym.make(env_id).unwrapped
    late.set_goal_distances(2.5, 3.5)
    assert (late.min_goal_distance, late.max_goal_distance) == (2.5, 3.5)
    built = gym.make(env_id, min_goal_distance=2.5, max_goal_distance=3.5).unwrapped
    for seed in range(40):
        late.reset(seed=seed)
        built.reset(seed=seed)
        assert np.array_equal(late.pose, built.pose) and np.array_equal(late.goal, built.goal)
        assert 2.5 <= _dist(late.pose, late.goal) <= 3.5
    late.set_goal_distances(2.0)  # back to no cap: the default distribution again
    default = gym.make(env_id).unwrapped
    for seed in range(10):
        late.reset(seed=seed)
        default.reset(seed=seed)
        assert np.array_equal(late.pose, default.pose) and np.array_equal(late.goal, default.goal)


@pytest.mark.parametrize("env_id", ["polyworld/NavigateMaze-v0", "polyworld/NavigateDynamic-v0"])
def test_vector_env_later_bounds_match_construction_through_autoresets(env_id):
    n, steps = 8, 120
    kw = {"num_envs": n, "vectorization_mode": "vector_entry_point", "max_episode_steps": 25}
    late = gym.make_vec(env_id, **kw)
    built = gym.make_vec(env_id, min_goal_distance=2.0, max_goal_distance=3.0, **kw)
    late.set_goal_distances(2.0, 3.0)
    assert (late.min_goal_distance, late.max_goal_distance) == (2.0, 3.0)
    oa, _ = late.reset(seed=7)
    ob, _ = built.reset(seed=7)
    assert np.array_equal(oa, ob)
    rng = np.random.default_rng(0)
    starts = 0
    for _ in range(steps):
        a = rng.uniform(-1, 1, size=late.action_space.shape)
        ra = late.step(a)
        rb = built.step(a)
        for x, y in zip(ra[:4], rb[:4]):
            assert np.array_equal(x, y)
        assert np.array_equal(late.goal_poses, built.goal_poses)
        starts += int((ra[2] | ra[3]).sum())
    d = np.hypot(*(late.goal_poses[:, :2] - late._drawn[:, :2]).T)
    assert ((d >= 2.0) & (d <= 3.0)).all()
    assert starts > 0  # episodes ended, so autoresets drew under the new bounds too


def test_vector_bounds_reach_each_environment_at_its_next_reset():
    envs = gym.make_vec("polyworld/NavigateMaze-v0", num_envs=16, vectorization_mode="vector_entry_point")
    envs.reset(seed=0)
    before = envs.goal_poses
    envs.set_goal_distances(6.0, 7.0)
    envs.step(np.zeros(envs.action_space.shape))
    assert np.array_equal(envs.goal_poses, before)  # episodes under way keep their tasks
    envs.reset(seed=1)
    d = np.hypot(*(envs.goal_poses[:, :2] - envs._drawn[:, :2]).T)
    assert ((d >= 6.0) & (d <= 7.0)).all()


@pytest.mark.parametrize(
    "lo, hi, match",
    [
        (-1.0, None, "min_goal_distance"),
        (float("nan"), None, "min_goal_distance"),
        (True, None, "min_goal_distance"),
        (2.0, 0.0, "max_goal_distance"),
        (3.0, 2.5, "max_goal_distance .* must be at least min_goal_distance"),
        (2.0, float("inf"), "max_goal_distance"),
        (2.0, "far", "max_goal_distance"),
    ],
)
def test_bad_bounds_are_refused_and_change_nothing(lo, hi, match):
    env = gym.make("polyworld/NavigateMaze-v0").unwrapped
    envs = gym.make_vec("polyworld/NavigateMaze-v0", num_envs=2, vectorization_mode="vector_entry_point")
    for e in (env, envs):
        with pytest.raises(ValueError, match=match):
            e.set_goal_distances(lo, hi)
        assert (e.min_goal_distance, e.max_goal_distance) == (2.0, None)


def test_infeasible_bounds_raise_and_the_kernel_keeps_the_old_ones():
    envs = gym.make_vec("polyworld/NavigateMaze-v0", num_envs=4, vectorization_mode="vector_entry_point")
    ref = gym.make_vec("polyworld/NavigateMaze-v0", num_envs=4, vectorization_mode="vector_entry_point")
    with pytest.raises(InfeasibleError, match="min_distance=500.0"):
        envs.set_goal_distances(500.0, 600.0)  # the maze is 10 x 10
    assert (envs.min_goal_distance, envs.max_goal_distance) == (2.0, None)
    envs.reset(seed=3)
    ref.reset(seed=3)
    assert np.array_equal(envs.goal_poses, ref.goal_poses) and np.array_equal(envs.poses, ref.poses)


def test_a_task_set_env_refuses_distance_bounds():
    env = gym.make("polyworld/Navigate-v0", task_set="benchmark").unwrapped
    with pytest.raises(ValueError, match="task_set='benchmark'"):
        env.set_goal_distances(2.0, 3.0)
    assert env.max_goal_distance is None


def test_sb3_adapter_forwards_the_call_to_every_environment():
    pytest.importorskip("stable_baselines3")
    from polyworld.envs.vector import SB3VecEnv

    venv = SB3VecEnv(gym.make_vec("polyworld/NavigateMaze-v0", num_envs=4, vectorization_mode="vector_entry_point"))
    venv.env_method("set_goal_distances", 2.0, 2.5)
    assert venv.get_attr("max_goal_distance") == [2.5] * 4
    venv.seed(0)
    venv.reset()
    d = np.hypot(*(venv.venv.goal_poses[:, :2] - venv.venv._drawn[:, :2]).T)
    assert ((d >= 2.0) & (d <= 2.5)).all()
