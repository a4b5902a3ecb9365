"""The argument bundles of the step kernels (polyworld.envs._kernels): what each holds."""

from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import numpy as np

import polyworld  # noqa: F401  (registers the IDs)
from polyworld.envs._kernels import N_PARAMS, N_STATE, Buffers, Scene
from polyworld.envs.navigate import NavigateEnv
from polyworld.sim.motion import DYNAMICS, part_bounds


def test_scene_holds_the_bounds_and_the_integer_settings():
    env = NavigateEnv(world="maze", dynamics="unicycle", k_nearest=5, goal_conditioned=True)
    s = env._scene
    assert isinstance(s, Scene) and env._scene_args == tuple(s)
    assert s.params is env._params and s.params.shape == (N_PARAMS,)  # nothing appended after N_PARAMS
    assert np.array_equal(s.part_bounds, part_bounds(env._W, env._woff))
    assert (s.dynamics, s.k_nearest, s.goal_conditioned, s.geodesic) == (DYNAMICS["unicycle"], 5, True, True)
    assert all(type(v) is t for v, t in ((s.dynamics, int), (s.k_nearest, int), (s.goal_conditioned, bool)))
    env.reset(seed=0)  # the field table and its lattice arrive with the task tables
    tables = env.task_tables
    assert env._scene.fields is tables.fields and env._scene.field_n_theta == tables.lattice.n_theta
    assert env._scene_args == tuple(env._scene)


def test_buffers_are_the_environment_arrays():
    env = NavigateEnv()
    b = Buffers(*env._buffers)
    assert b.state is env._state and b.state.shape == (N_STATE,)
    assert b.cache is env._cache and b.RW is env._RW and b.obs is env._obs and b.out is env._out


def test_the_vector_env_shares_the_scene_with_its_own_params():
    venv = gym.make_vec("polyworld/NavigateMaze-v0", num_envs=2).unwrapped
    tpl = venv._template._scene
    scene = Scene(*venv._kernel_args[1])
    assert scene.params is not tpl.params and np.array_equal(scene.params, tpl.params)
    assert scene._replace(params=tpl.params) == tpl
    b = Buffers(*venv._kernel_args[0])
    assert b.state is venv._states and b.cache.shape == (2,) + venv._template._cache.shape


def test_the_warm_up_compiles_each_kernel_once():
    """Every kernel the warm-up's environment groups reach (vector and single env, task tables, planner) has one
    compiled signature: call sites pass no literal constants (``0``, ``True``) and no mix of
    read-only and writable arrays, and the bundles come either named or plain, not both; each
    extra signature is a compilation of its own on a cold start.  In a fresh process, so that
    only the warm-up's calls count (loading from the cache lists the same signatures)."""
    code = (
        "import sys, polyworld.warmup as w\n"
        "assert not w._run_here(['navigate', 'navigate-vector', 'planner'], None)\n"
        "from numba.core.registry import CPUDispatcher\n"
        "many = {f'{m.__name__}.{k}': [str(s) for s in v.signatures] for n, m in list(sys.modules.items())\n"
        "        if n.startswith('polyworld') for k, v in vars(m).items()\n"
        "        if isinstance(v, CPUDispatcher) and len(v.signatures) > 1}\n"
        "print(many)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip().splitlines()[-1] == "{}"
