"""``seed_stride`` of NavigateVectorEnv: ``reset(seed=s)`` seeds environment i with ``s * seed_stride + i``.

RLlib seeds its EnvRunner k with ``seed + k``; with ``seed_stride >= num_envs`` the
vector environments of different runners share no seed.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import polyworld  # noqa: F401  (registers the IDs)

ID = "polyworld/Navigate-v0"


def test_stride_seeds_env_i_with_s_times_stride_plus_i():
    venv = gym.make_vec(ID, num_envs=3, vectorization_mode="vector_entry_point", seed_stride=3)
    assert venv.unwrapped.seed_stride == 3
    obs, _ = venv.reset(seed=2)
    single = gym.make(ID)
    for i in range(3):
        o, _ = single.reset(seed=2 * 3 + i)
        assert np.array_equal(obs[i], o)
    venv.close()


def test_runners_share_no_seed():
    """Vector envs reset with seeds 0 and 1 (two runners) start on the seeds 0..3 and 4..7."""
    a = gym.make_vec(ID, num_envs=4, vectorization_mode="vector_entry_point", seed_stride=4)
    b = gym.make_vec(ID, num_envs=4, vectorization_mode="vector_entry_point")
    oa, _ = a.reset(seed=1)
    ob, _ = b.reset(seed=4)
    assert np.array_equal(oa, ob)
    a.close()
    b.close()


def test_default_is_plus_i():
    venv = gym.make_vec(ID, num_envs=2, vectorization_mode="vector_entry_point")
    assert venv.unwrapped.seed_stride is None
    obs, _ = venv.reset(seed=5)
    o, _ = gym.make(ID).reset(seed=6)
    assert np.array_equal(obs[1], o)


@pytest.mark.parametrize("bad", [1, 0, -3, 2.5, True, "4"])
def test_bad_stride_names_the_value(bad):
    with pytest.raises(ValueError, match=r"seed_stride \(current value: .*\) must be None or an integer >= num_envs \(2\)"):
        gym.make_vec(ID, num_envs=2, vectorization_mode="vector_entry_point", seed_stride=bad)
