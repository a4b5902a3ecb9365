"""Tests of the registration of the polyworld environments (polyworld._registration)."""

from __future__ import annotations

import subprocess
import sys
import warnings

import gymnasium as gym
import pytest

import polyworld
from polyworld._registration import CONFIGS, DYNAMIC_IDS, ENTRY_POINT, ENV_IDS, LEVEL_IDS, VECTOR_ENTRY_POINT, register_all


def test_every_id_is_registered_lazily_and_versioned():
    assert ENV_IDS == list(CONFIGS) and len(ENV_IDS) == len(set(ENV_IDS)) >= 8
    assert "polyworld/Navigate-v0" == ENV_IDS[0]
    for env_id in ENV_IDS:
        spec = gym.spec(env_id)
        # v1: the corridor and the maze observing the pose; every other ID (and their v0) is v0
        assert spec.namespace == "polyworld" and spec.version == (1 if spec.kwargs.get("observe_pose") else 0)
        assert isinstance(spec.entry_point, str) and spec.entry_point == ENTRY_POINT
        assert spec.max_episode_steps == CONFIGS[env_id][1] > 0
        assert spec.kwargs == CONFIGS[env_id][0]


def test_import_registers_without_numba_or_the_env_module():
    code = (
        "import sys, polyworld, gymnasium as gym\n"
        "assert 'polyworld/Navigate-v0' in gym.registry\n"
        "bad = [m for m in ('numba', 'polyworld.envs.navigate', 'pygame', 'torch') if m in sys.modules]\n"
        "print(bad)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr


def test_register_envs_and_idempotence():
    gym.register_envs(polyworld)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # re-registering would warn "Overriding environment"
        register_all()
        register_all()
    assert sum(1 for k in gym.registry if k.startswith("polyworld/")) == len(ENV_IDS) + len(DYNAMIC_IDS) + len(LEVEL_IDS)


def test_every_id_has_the_native_vector_entry_point():
    assert VECTOR_ENTRY_POINT == "polyworld.envs.vector:NavigateVectorEnv"
    assert all(gym.spec(i).vector_entry_point == VECTOR_ENTRY_POINT for i in ENV_IDS)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_make_and_time_limit(env_id):
    env = gym.make(env_id)
    assert type(env.unwrapped).__name__ in ("NavigateEnv", "NavigateGoalEnv")
    assert env.spec.max_episode_steps == CONFIGS[env_id][1]
    env.reset(seed=0)
    zero = env.action_space.sample() * 0
    for n in range(1, CONFIGS[env_id][1] + 1):  # noqa: B007  (n: the steps taken, read after the loop)
        _, _, term, trunc, _ = env.step(zero)  # standing still: neither success nor collision
        assert not term
        if trunc:
            break
    assert trunc and n == CONFIGS[env_id][1]


def test_docstring_table_lists_every_id():
    from polyworld.envs.navigate import NavigateEnv

    doc = NavigateEnv.__doc__
    for env_id in ENV_IDS:
        assert f"`{env_id}`" in doc, env_id


def test_doctests_of_envs_import_the_installed_modules():
    # pytest names envs/*.py "envs.<name>"; the root conftest.py maps those names to the
    # installed polyworld.envs modules, so no kernel is ever compiled (and cached) under "envs".
    import polyworld.envs._kernels

    assert sys.modules["envs._kernels"] is polyworld.envs._kernels
    copies = [m for m in sys.modules if m.split(".")[0] == "envs" and sys.modules[m] is not sys.modules.get("polyworld." + m)]
    assert copies == []
    assert polyworld.envs._kernels._navigate_step.py_func.__module__ == "polyworld.envs._kernels"
